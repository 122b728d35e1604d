//! Motions with known line constraints: the reference's chapter 10.6 example, and the
//! generators the tests and benchmarks draw seeded cases from.

use std::f64::consts::{FRAC_PI_2, TAU};

use nalgebra::Vector2;

use super::TangentCurve;
use crate::error::{Error, Result};
use crate::kinematics::geom::{Line, Point, Pose};
use crate::kinematics::motion::Motion;

/// The chapter 10.6 ellipse: semi-axes 2.5 and 1.5, centre (−1.5, 1.0), major axis at 30°.
pub const CH10_6_ELLIPSE: TangentCurve = TangentCurve::Ellipse {
    center: [-1.5, 1.0],
    semi_axes: [2.5, 1.5],
    angle: std::f64::consts::FRAC_PI_6,
};

/// The chapter 10.6 circle: centre (2, −3), radius 1.5.
pub const CH10_6_CIRCLE: TangentCurve = TangentCurve::Circle {
    center: [2.0, -3.0],
    radius: 1.5,
};

/// The chapter 10.6 motion (63 poses, closed): the moving x-axis `(0, 1, 0)` stays tangent
/// to [`CH10_6_ELLIPSE`], touching it at 63 points evenly spaced in the ellipse's
/// parameter, while the body line `(−0.8090, 0.5878, 0)` stays tangent to
/// [`CH10_6_CIRCLE`]. The frame's x-axis runs along the ellipse's tangent, counter-clockwise,
/// and the circle lies on the side of the second line's normal.
pub fn ch10_6() -> Result<Motion> {
    let [(_, ellipse), (second, circle)] = ch10_6_constraints();
    tangent_pair(&ellipse, second.beta, &circle, 63)
}

/// The two line constraints of [`ch10_6`]: `(body line, fixed curve)`.
pub fn ch10_6_constraints() -> [(Line, TangentCurve); 2] {
    [
        (Line::new(std::f64::consts::FRAC_PI_2, 0.0), CH10_6_ELLIPSE),
        (Line::new(0.5878f64.atan2(-0.8090), 0.0), CH10_6_CIRCLE),
    ]
}

/// A closed motion of `n` poses whose x-axis stays tangent to `ellipse` (a circle or an
/// ellipse), touching it at `n` points evenly spaced in its parameter, with the frame's
/// x-axis along the tangent (counter-clockwise); the origin slides along that tangent so
/// that the body line through the origin with normal angle `beta` stays tangent to
/// `second` (on the side its normal points to, or through it for a point).
/// [`Error::Degenerate`] when that line is parallel to the x-axis, or `ellipse` is a point.
pub fn tangent_pair(
    ellipse: &TangentCurve,
    beta: f64,
    second: &TangentCurve,
    n: usize,
) -> Result<Motion> {
    // The first curve's point and tangent at parameter t: a full turn of an ellipse; to and
    // fro along a hyperbola's branch (`(a cosh s, b sinh s)`, `s = sin t`) or a parabola
    // (`(2 f s, f s²)` in its vertex frame, `s = 2 sin t`).
    let (c, [a, b], angle, kind) = match *ellipse {
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => (center, semi_axes, angle, 0),
        TangentCurve::Circle { center, radius } => (center, [radius, radius], 0.0, 0),
        TangentCurve::Hyperbola {
            center,
            semi_axes,
            angle,
        } => (center, semi_axes, angle, 1),
        TangentCurve::Parabola {
            vertex,
            angle,
            focal_length,
        } => (vertex, [focal_length, focal_length], angle - FRAC_PI_2, 2),
        TangentCurve::Point { .. } => {
            return Err(Error::Degenerate(
                "the first curve of a tangent pair must have tangents".into(),
            ))
        }
    };
    if beta.sin().abs() < 1e-6 {
        return Err(Error::Degenerate(format!(
            "the second body line (normal angle {beta}) is parallel to the x-axis"
        )));
    }
    let (u, v) = (
        Vector2::new(angle.cos(), angle.sin()),
        Vector2::new(-angle.sin(), angle.cos()),
    );
    let poses = (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            let centre = Point::new(c[0], c[1]);
            let (p, tangent) = match kind {
                0 => (
                    centre + u * (a * t.cos()) + v * (b * t.sin()),
                    u * (-a * t.sin()) + v * (b * t.cos()),
                ),
                1 => {
                    let s = t.sin();
                    (
                        centre + u * (a * s.cosh()) + v * (b * s.sinh()),
                        u * (a * s.sinh()) + v * (b * s.cosh()),
                    )
                }
                _ => {
                    // Here `u` is across the axis and `v` along it.
                    let s = 2.0 * t.sin();
                    (
                        centre + u * (2.0 * a * s) + v * (a * s * s),
                        u * (2.0 * a) + v * (2.0 * a * s),
                    )
                }
            };
            let tangent = tangent.normalize();
            let theta = tangent.y.atan2(tangent.x);
            // The second line's fixed normal m; its offset m·O must be m·centre − h(m).
            let g = beta + theta;
            let m = Vector2::new(g.cos(), g.sin());
            let target = second.tangent_offset(g, -1.0).ok_or_else(|| {
                Error::Degenerate(format!("the second curve has no tangent of normal {g:.3}"))
            })?;
            let s = (target - m.dot(&p.coords)) / m.dot(&tangent);
            let origin = p + tangent * s;
            Ok(Pose::new(origin.x, origin.y, theta))
        })
        .collect::<Result<Vec<Pose>>>()?;
    Motion::new(poses, true)
}

/// A closed motion of `n` poses driven by a crank: the body point `pin` turns once about
/// `crank_center` at radius `crank` (evenly in the crank angle), while the body line
/// `line` stays tangent to `fixed` (through it, for a point), the curve on the side the
/// line's normal points away from when `side` is `1` and toward when `-1`. The body angle
/// is followed continuously from the solution nearest zero.
/// [`Error::Degenerate`] when the mechanism cannot be assembled, or would have to jump
/// branch, at some crank angle.
pub fn crank_and_tangent(
    crank_center: Point,
    crank: f64,
    pin: Point,
    line: Line,
    fixed: &TangentCurve,
    side: f64,
    n: usize,
) -> Result<Motion> {
    const STEPS: usize = 720;
    let n_at = |g: f64| Vector2::new(g.cos(), g.sin());
    let pin_offset = n_at(line.beta).dot(&pin.coords);
    let mut previous: Option<f64> = None;
    let mut poses = Vec::with_capacity(n);
    for i in 0..n {
        let phi = TAU * i as f64 / n as f64;
        let a = crank_center + n_at(phi) * crank;
        // Placed line's offset minus the tangent's: zero when the line touches `fixed`
        // (NaN where the curve has no tangent of that normal on that side).
        let gap = |theta: f64| {
            let g = line.beta + theta;
            let m = n_at(g);
            fixed
                .tangent_offset(g, side)
                .map_or(f64::NAN, |t| line.l + m.dot(&a.coords) - pin_offset - t)
        };
        let mut roots = Vec::new();
        for k in 0..STEPS {
            let (t0, t1) = (
                TAU * k as f64 / STEPS as f64,
                TAU * (k + 1) as f64 / STEPS as f64,
            );
            let (g0, g1) = (gap(t0), gap(t1));
            if g0.is_nan() || g1.is_nan() {
                continue;
            }
            if g0 == 0.0 || g0.signum() != g1.signum() {
                let (mut lo, mut hi, mut glo) = (t0, t1, g0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let gm = gap(mid);
                    if gm.is_nan() {
                        break;
                    }
                    if gm.signum() == glo.signum() && gm != 0.0 {
                        (lo, glo) = (mid, gm);
                    } else {
                        hi = mid;
                    }
                }
                roots.push(0.5 * (lo + hi));
            }
        }
        let reference = previous.unwrap_or(0.0);
        let nearest = roots
            .into_iter()
            .map(|t| reference + crate::kinematics::motion::angle_difference(t, reference))
            .min_by(|x, y| (x - reference).abs().total_cmp(&(y - reference).abs()));
        let Some(theta) = nearest else {
            return Err(Error::Degenerate(format!(
                "the line cannot touch the curve at crank angle {phi:.3}"
            )));
        };
        if previous.is_some() && (theta - reference).abs() > 0.5 {
            return Err(Error::Degenerate(format!(
                "the mechanism jumps branch at crank angle {phi:.3}"
            )));
        }
        previous = Some(theta);
        let placed = Pose::new(0.0, 0.0, theta).apply(pin);
        poses.push(Pose::new(a.x - placed.x, a.y - placed.y, theta));
    }
    Motion::new(poses, true)
}

/// A closed motion of `n` poses of a slider-swivel: the body point `pin` slides along the
/// fixed line through `point` with unit direction `direction`, to and fro over
/// `±stroke` (`stroke cos t`, `t` evenly over a turn), while the body line `line` passes
/// through the fixed `pivot`. The body angle is followed continuously from the solution
/// nearest zero. [`Error::Degenerate`] when the line cannot reach the pivot at some pin
/// position.
pub fn slider_and_swivel(
    point: Point,
    direction: Vector2<f64>,
    stroke: f64,
    pin: Point,
    line: Line,
    pivot: Point,
    n: usize,
) -> Result<Motion> {
    let k = line.l - (pin.x * line.beta.cos() + pin.y * line.beta.sin());
    let mut previous: Option<f64> = None;
    let mut poses = Vec::with_capacity(n);
    for i in 0..n {
        let t = TAU * i as f64 / n as f64;
        let a = point + direction * (stroke * t.cos());
        // n(β + θ)·(pivot − a) = k.
        let w = pivot - a;
        let (dist, arg) = (w.norm(), w.y.atan2(w.x));
        if dist.is_nan() || dist <= k.abs() {
            return Err(Error::Degenerate(format!(
                "the body line cannot reach the pivot at slider parameter {t:.3}"
            )));
        }
        let spread = (k / dist).acos();
        let reference = previous.unwrap_or(0.0);
        let theta = [arg + spread - line.beta, arg - spread - line.beta]
            .into_iter()
            .map(|t| reference + crate::kinematics::motion::angle_difference(t, reference))
            .min_by(|x, y| (x - reference).abs().total_cmp(&(y - reference).abs()))
            .unwrap_or(reference);
        previous = Some(theta);
        let placed = Pose::new(0.0, 0.0, theta).apply(pin);
        poses.push(Pose::new(a.x - placed.x, a.y - placed.y, theta));
    }
    Motion::new(poses, true)
}

/// The same motion described in another body frame: `frame` places the new frame in the
/// old one, so each pose becomes `pose ∘ frame`, an old body point `p` becomes
/// `frame⁻¹(p)` and an old body line `l` becomes [`rebased_line`]`(l, frame)`.
pub fn rebased(motion: &Motion, frame: &Pose) -> Result<Motion> {
    let poses = motion.poses().iter().map(|p| p.compose(frame)).collect();
    Motion::new(poses, motion.is_closed())
}

/// An old body line in the new frame of [`rebased`].
pub fn rebased_line(line: Line, frame: &Pose) -> Line {
    line.transformed(&frame.inverse())
}

#[cfg(test)]
mod tests {
    use super::super::LineConstraint;
    use super::*;

    #[test]
    fn the_shipped_example_is_the_chapter_10_6_motion() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("library/examples/ch10.6-tangent-lines-motion.csv");
        let shipped = crate::input::read_poses(&file).unwrap();
        let motion = ch10_6().unwrap();
        assert_eq!(shipped.len(), motion.poses().len());
        for (a, b) in shipped.iter().zip(motion.poses()) {
            let d = (a.x - b.x).abs().max((a.y - b.y).abs());
            let turn = crate::kinematics::motion::angle_difference(a.theta, b.theta).abs();
            assert!(d < 1e-12 && turn < 1e-12, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn crank_driven_lines_follow_their_curves_in_any_body_frame() {
        let (center, pin) = (Point::new(0.5, -0.5), Point::new(0.0, 0.0));
        let cases = [
            (
                Line::new(0.3, 0.2),
                TangentCurve::Point { point: [4.0, 1.0] },
            ),
            (
                Line::new(2.0, -0.5),
                TangentCurve::Circle {
                    center: [4.0, 1.0],
                    radius: 0.7,
                },
            ),
            (
                Line::new(1.2, 0.0),
                TangentCurve::Ellipse {
                    center: [5.0, 0.0],
                    semi_axes: [1.2, 0.5],
                    angle: 0.4,
                },
            ),
        ];
        let frame = Pose::new(1.3, -0.7, 2.2);
        for (line, fixed) in cases {
            let motion = crank_and_tangent(center, 1.0, pin, line, &fixed, 1.0, 60).unwrap();
            let c = LineConstraint::new(&motion, line, fixed);
            assert!(c.error < 1e-9, "{c:?}");
            for q in motion.trajectory(pin) {
                assert!(((q - center).norm() - 1.0).abs() < 1e-12);
            }
            let moved = rebased(&motion, &frame).unwrap();
            let c = LineConstraint::new(&moved, rebased_line(line, &frame), fixed);
            assert!(c.error < 1e-9, "{c:?}");
        }
        // A pivot the line can never reach.
        assert!(crank_and_tangent(
            center,
            1.0,
            pin,
            Line::new(0.0, 5.0),
            &TangentCurve::Point { point: [0.5, -0.5] },
            1.0,
            20
        )
        .is_err());
    }
}
