//! A crank pin with a body line held tangent to a conic: the `crank-conic-generator`.

use crate::identify::{parameters, FixedCurve, PointConstraint};
use crate::kinematics::geom::Pose;
use crate::kinematics::motion::Motion;
use crate::lines::identify::Generator;
use crate::lines::{LineConstraint, TangentCurve};

use super::conic_drive::ConicDrive;
use super::{
    body_pose, follow_circuits, line_frame, pt, Assembled, Assembly, Constraint, Projector,
    Verification,
};

/// The `crank-conic-generator` of a crank constraint `p` (circle or arc) and a body line
/// tangent to a conic `l`, verified on `motion`; `None` for other pairs.
pub fn assemble_crank_conic(
    motion: &Motion,
    p: &PointConstraint,
    l: &LineConstraint,
) -> Option<Assembly> {
    let (FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. }) = p.fixed
    else {
        return None;
    };
    let generator = Generator::of(&l.fixed);
    ConicDrive::of(&generator)?;
    let line = l.line();
    let pin = pt(p.body_point);
    let pin_offset = pin.x * line.beta.cos() + pin.y * line.beta.sin() - line.l;
    let mechanism = Assembled::CrankConicGenerator {
        crank_pivot: center,
        crank: radius,
        generator,
        body_line: l.body_line,
        pin_offset,
        coupler_point: line_frame(pin, &line),
    };
    Some(Assembly {
        type_name: mechanism.type_name(),
        error: p.error.max(l.error),
        verification: verify_crank_conic(motion, p, l)?,
        constraints: [Constraint::Point(p.clone()), Constraint::Line(l.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: p.undetermined || motion.poses().len() <= parameters(l.family),
    })
}

/// Assembles the crank-conic generator of `p` and `l` at every pose of `motion`: the crank
/// pin at its circle's point nearest the task, then the body angle `θ` at which the body
/// line, at its fixed distance from the pin, touches the conic — a root of
/// `k + n(β + θ)·P − T_s(β + θ)`, `k = l − n(β)·p` (the line's offset with the pin's part
/// taken out) and `T_s` the offset of the conic's tangent of that normal on side `s`
/// ([`TangentCurve::tangent_offset`]) — the root nearest the task. The branch is the sign
/// of that function's slope there (the roots of one side meet where it vanishes, the dead
/// centre); the side is the circuit, which cannot change. `None` when `l` is a point line.
pub fn verify_crank_conic(
    motion: &Motion,
    p: &PointConstraint,
    l: &LineConstraint,
) -> Option<Verification> {
    Some(follow_circuits(motion, crank_conic_placer(p, l)?))
}

/// Steps of the scan for the body angles of a crank-conic generator over a full turn.
const TANGENT_STEPS: usize = 240;

/// Where the crank-conic generator of `p` and `l` puts the body near a task pose (see
/// [`verify_crank_conic`]), with its branch and circuit.
pub(super) fn crank_conic_placer<'a>(
    p: &'a PointConstraint,
    l: &'a LineConstraint,
) -> Option<impl Fn(&Pose) -> Option<(Pose, f64, i8)> + 'a> {
    let size = match l.fixed {
        TangentCurve::Circle { radius, .. } => radius,
        TangentCurve::Ellipse { semi_axes, .. } | TangentCurve::Hyperbola { semi_axes, .. } => {
            semi_axes[0]
        }
        TangentCurve::Parabola { focal_length, .. } => focal_length,
        TangentCurve::Point { .. } => return None,
    };
    let driver = Projector::new(&p.fixed);
    let (pin, line) = (pt(p.body_point), l.line());
    let k = line.l - (pin.x * line.beta.cos() + pin.y * line.beta.sin());
    let centre = l.fixed.center();
    Some(move |pose: &Pose| {
        let at_p = driver.nearest(pose.apply(pin));
        let norm = (at_p - centre).norm() + size;
        let gap = |theta: f64, side: f64| -> Option<f64> {
            let g = line.beta + theta;
            let offset = k + g.cos() * at_p.x + g.sin() * at_p.y;
            Some((offset - l.fixed.tangent_offset(g, side)?) / norm)
        };
        let step = std::f64::consts::TAU / TANGENT_STEPS as f64;
        let start = pose.theta - std::f64::consts::PI;
        let mut best: Option<(f64, f64, i8)> = None;
        for side in [1.0, -1.0] {
            for i in 0..TANGENT_STEPS {
                let (t0, t1) = (start + step * i as f64, start + step * (i + 1) as f64);
                let (Some(g0), Some(g1)) = (gap(t0, side), gap(t1, side)) else {
                    continue;
                };
                if g0.signum() == g1.signum() && g0 != 0.0 {
                    continue;
                }
                let (mut lo, mut hi, mut glo) = (t0, t1, g0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let Some(gm) = gap(mid, side) else { break };
                    if gm != 0.0 && gm.signum() == glo.signum() {
                        (lo, glo) = (mid, gm);
                    } else {
                        hi = mid;
                    }
                }
                let root = 0.5 * (lo + hi);
                // The slope there, per radian: the branch.
                let slope = (g1 - g0) / step;
                if best.is_none_or(|(b, _, _)| (root - pose.theta).abs() < (b - pose.theta).abs()) {
                    best = Some((root, slope, side as i8));
                }
            }
        }
        let (theta, slope, side) = best?;
        Some((body_pose(at_p, pin, theta), slope, side))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanism::assembly::assemble_crank_conic;

    use crate::identify::circle_or_arc;
    use crate::kinematics::geom::{Line, Point};

    #[test]
    fn crank_conic_generator_reassembles_exactly() {
        use crate::lines::synthetic::crank_and_tangent;
        for (line, ellipse) in [
            (
                Line::new(1.2, 0.3),
                TangentCurve::Ellipse {
                    center: [3.0, 0.5],
                    semi_axes: [1.2, 0.5],
                    angle: 0.4,
                },
            ),
            (
                Line::new(2.0, -0.5),
                TangentCurve::Circle {
                    center: [4.0, 1.0],
                    radius: 0.7,
                },
            ),
        ] {
            let motion = crank_and_tangent(
                Point::new(0.5, -0.5),
                1.0,
                Point::origin(),
                line,
                &ellipse,
                1.0,
                80,
            )
            .unwrap();
            let crank = circle_or_arc(&motion, Point::origin(), Point::new(0.5, -0.5), 1.0);
            let tangent = LineConstraint::new(&motion, line, ellipse);
            assert!(crank.error < 1e-12 && tangent.error < 1e-12);
            let found = assemble_crank_conic(&motion, &crank, &tangent).unwrap();
            assert_eq!(found.type_name, "crank-conic-generator");
            let v = found.verification;
            assert!(
                v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
                "{v:?}"
            );
            // A wrong conic shows: the body turns otherwise.
            let TangentCurve::Ellipse { .. } = ellipse else {
                assert_eq!(found.mechanism.complexity(), 0);
                continue;
            };
            assert_eq!(found.mechanism.complexity(), 2);
            let wrong = LineConstraint::new(
                &motion,
                line,
                TangentCurve::Ellipse {
                    center: [3.0, 0.6],
                    semi_axes: [1.2, 0.5],
                    angle: 0.4,
                },
            );
            let v = verify_crank_conic(&motion, &crank, &wrong).unwrap();
            assert!(v.orientation_deviation > 1e-3 || v.unassembled > 0, "{v:?}");
            // A point line with a crank is the inverted slider-crank's, not this.
            let point = LineConstraint::new(&motion, line, TangentCurve::Point { point: [0.0; 2] });
            assert!(assemble_crank_conic(&motion, &crank, &point).is_none());
        }
    }
}
