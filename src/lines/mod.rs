//! Line constraints (chapter 10): which lines of a moving body stay tangent to a fixed
//! curve, or pass through a fixed point, over a task motion.
//!
//! A body line `(cos β, sin β, l)` — the points `x cos β + y sin β = l` of the moving frame —
//! is placed at each pose by eq. 10.1 ([`Line::transformed`]). It follows a *line
//! constraint* when every placed line touches one fixed curve: a circle, an ellipse, or,
//! in the degenerate case, a point it passes through (the dual of a point on a circle or
//! line, chapter 10.1).
//!
//! A circle constraint is never unique: if the body line `(β, l)` stays tangent to the
//! circle `(c, r)`, its parallel `(β, l + t)` stays tangent to the concentric circle of
//! radius `|r ± t|`, and one parallel passes through `c` itself. The motion cannot tell
//! these apart, so they are reported once, as that [`point`](TangentCurve::Point)
//! constraint; [`LineConstraint::parallel`] turns it into the circle of any parallel.

pub mod conic;
pub mod explicit;
pub mod identify;
pub mod implicit;
pub mod least_squares;
pub mod map;
pub mod pencil;
pub mod synthetic;

use crate::identify::motion_scale;
use crate::kinematics::geom::{Line, Point, Pose};
use crate::kinematics::motion::Motion;

/// The fixed curve a body line stays tangent to (DESIGN constraint fields).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum TangentCurve {
    /// The line passes through a fixed point (a block pivoted there, the body sliding
    /// through it).
    Point {
        /// The point, fixed frame.
        point: [f64; 2],
    },
    /// The line stays tangent to a circle.
    Circle {
        /// Centre, fixed frame.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// The line stays tangent to an ellipse.
    Ellipse {
        /// Centre, fixed frame.
        center: [f64; 2],
        /// Semi-axes `[a, b]`, `a >= b`.
        semi_axes: [f64; 2],
        /// Direction of the `a` axis, radians.
        angle: f64,
    },
    /// The line stays tangent to a hyperbola `(x/a)² − (y/b)² = 1` in the frame of its
    /// centre and axes (Fig. 10.1 c).
    Hyperbola {
        /// Centre, fixed frame.
        center: [f64; 2],
        /// Semi-axes `[a, b]`: `a` along the transverse axis (through the vertices).
        semi_axes: [f64; 2],
        /// Direction of the transverse axis, radians.
        angle: f64,
    },
    /// The line stays tangent to a parabola `y = x² / (4 f)` in the frame of its vertex and
    /// axis (Fig. 10.1 d).
    Parabola {
        /// The vertex, fixed frame.
        vertex: [f64; 2],
        /// Direction of the axis from the vertex into the parabola (toward the focus),
        /// radians.
        angle: f64,
        /// The focal length `f`: the focus is `f` from the vertex along the axis.
        focal_length: f64,
    },
}

impl TangentCurve {
    /// The DESIGN family name: `point`, `circle`, `ellipse`, `hyperbola` or `parabola`.
    pub fn family(&self) -> &'static str {
        match self {
            TangentCurve::Point { .. } => "point",
            TangentCurve::Circle { .. } => "circle",
            TangentCurve::Ellipse { .. } => "ellipse",
            TangentCurve::Hyperbola { .. } => "hyperbola",
            TangentCurve::Parabola { .. } => "parabola",
        }
    }

    /// The centre (the point itself for a point, the vertex of a parabola).
    pub fn center(&self) -> Point {
        let c = match self {
            TangentCurve::Point { point } => point,
            TangentCurve::Circle { center, .. }
            | TangentCurve::Ellipse { center, .. }
            | TangentCurve::Hyperbola { center, .. } => center,
            TangentCurve::Parabola { vertex, .. } => vertex,
        };
        Point::new(c[0], c[1])
    }

    /// The support function `h(n)`: the tangent lines with unit normal `n = (cos g, sin g)`
    /// are `n·x = n·center ± h(n)`. For the ellipse of semi-axes `a, b` along `u, v`,
    /// `h(n) = sqrt(a² (n·u)² + b² (n·v)²)`; `r` for a circle, 0 for a point. For a
    /// hyperbola `sqrt(a² (n·u)² − b² (n·v)²)` where that is real, else 0 (no tangent has
    /// that normal); 0 for a parabola, which has one tangent per normal
    /// ([`TangentCurve::tangent_offset`]).
    pub fn support(&self, g: f64) -> f64 {
        match *self {
            TangentCurve::Point { .. } | TangentCurve::Parabola { .. } => 0.0,
            TangentCurve::Circle { radius, .. } => radius.abs(),
            TangentCurve::Ellipse {
                semi_axes, angle, ..
            } => {
                let (s, c) = (g - angle).sin_cos();
                (semi_axes[0] * c).hypot(semi_axes[1] * s)
            }
            TangentCurve::Hyperbola {
                semi_axes, angle, ..
            } => hyperbola_support(semi_axes, g - angle).max(0.0).sqrt(),
        }
    }

    /// The offset `o` of the tangent `n·x = o` with unit normal `n = (cos g, sin g)` on side
    /// `side`: `+1` for the tangent the curve lies behind (its normal points away from the
    /// curve), `−1` for the one it lies in front of; `n·c ± h(n)` for a circle or an
    /// ellipse, `n·c` for a point.
    ///
    /// A hyperbola has the two tangents `n·c ± sqrt(a² (n·u)² − b² (n·v)²)` where that is
    /// real, one on each branch, and none where the line is steeper than an asymptote. A
    /// parabola has one tangent per normal, `n·x = n·V − f (n·u)² / (n·v)` (from the dual
    /// conic `f u² − v w = 0` of `y = x²/(4f)`, the line `u x + v y + w = 0` in the
    /// vertex frame), on side `+1` when the normal points away from the inside
    /// (`n·v < 0`), and none for a normal across the axis.
    pub fn tangent_offset(&self, g: f64, side: f64) -> Option<f64> {
        let c = self.center();
        let (s, co) = g.sin_cos();
        let along = co * c.x + s * c.y;
        match *self {
            TangentCurve::Hyperbola {
                semi_axes, angle, ..
            } => {
                let h2 = hyperbola_support(semi_axes, g - angle);
                (h2 >= 0.0).then(|| along + side.signum() * h2.sqrt())
            }
            TangentCurve::Parabola {
                angle,
                focal_length,
                ..
            } => {
                let (nu, nv) = ((g - angle).sin(), (g - angle).cos());
                (side.signum() * nv < 0.0)
                    .then(|| along - focal_length * nu * nu / nv)
                    .filter(|o| o.is_finite())
            }
            _ => Some(along + side.signum() * self.support(g)),
        }
    }

    /// How far the fixed line `line` is from touching the curve: the distance along its
    /// normal to the nearest parallel tangent, `| |n·c − l| − h(n) |`. For a line that
    /// misses the curve this is the distance between them; for a point, the distance from
    /// the point to the line.
    ///
    /// A hyperbola without a tangent parallel to the line (steeper than an asymptote) is
    /// `sqrt(o'² + b² (n·v)² − a² (n·u)²)` from it, `o'` the line's offset from the centre:
    /// the gap to the asymptote as the tangents approach it, growing with the angle
    /// beyond. A line parallel to a parabola's axis is infinitely far from touching it.
    pub fn distance(&self, line: &Line) -> f64 {
        let c = self.center();
        match *self {
            TangentCurve::Hyperbola {
                semi_axes, angle, ..
            } => {
                let h2 = hyperbola_support(semi_axes, line.beta - angle);
                let o = line.distance_to(c);
                if h2 >= 0.0 {
                    (o.abs() - h2.sqrt()).abs()
                } else {
                    (o * o - h2).sqrt()
                }
            }
            TangentCurve::Parabola { .. } => [1.0, -1.0]
                .iter()
                .filter_map(|&side| self.tangent_offset(line.beta, side))
                .map(|o| (line.l - o).abs())
                .fold(f64::INFINITY, f64::min),
            _ => (line.distance_to(c).abs() - self.support(line.beta)).abs(),
        }
    }
}

/// `a² (n·u)² − b² (n·v)²` for the normal at angle `t` from a hyperbola's transverse axis:
/// the squared offset of its tangents of that normal from the centre, negative where it has
/// none.
fn hyperbola_support(semi_axes: [f64; 2], t: f64) -> f64 {
    let (s, c) = t.sin_cos();
    (semi_axes[0] * c).powi(2) - (semi_axes[1] * s).powi(2)
}

/// A line constraint: the body line (moving frame) and the fixed curve it stays tangent
/// to.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LineConstraint {
    /// Constraint family name (DESIGN contract): `"point"`, `"circle"`, `"ellipse"`,
    /// `"hyperbola"` or `"parabola"`.
    pub family: &'static str,
    /// The body line `[cos β, sin β, l]`: the moving-frame points `x cos β + y sin β = l`.
    pub body_line: [f64; 3],
    /// The fixed curve.
    #[serde(flatten)]
    pub fixed: TangentCurve,
    /// The DESIGN error, see [`line_constraint_error`].
    pub error: f64,
}

impl LineConstraint {
    /// The constraint of body line `line` on `fixed`, its error measured on `motion`.
    pub fn new(motion: &Motion, line: Line, fixed: TangentCurve) -> Self {
        let mut constraint = Self {
            family: fixed.family(),
            body_line: body_line(line),
            fixed,
            error: 0.0,
        };
        constraint.error = line_constraint_error(motion, &constraint);
        constraint
    }

    /// The body line.
    pub fn line(&self) -> Line {
        let [c, s, l] = self.body_line;
        Line::new(s.atan2(c), l / c.hypot(s))
    }

    /// The same constraint for the parallel body line `(β, l + t)`: a point or circle
    /// constraint becomes the concentric circle (or point) that parallel stays tangent to;
    /// `None` for an ellipse, whose parallels' envelopes are not ellipses. The circle's
    /// radius is the distance of the moving line from the centre, averaged over the poses;
    /// the error is remeasured on `motion`.
    pub fn parallel(&self, motion: &Motion, t: f64) -> Option<LineConstraint> {
        let center = match self.fixed {
            TangentCurve::Point { .. } | TangentCurve::Circle { .. } => self.fixed.center(),
            _ => return None,
        };
        let line = self.line();
        let moved = Line::new(line.beta, line.l + t);
        let radius = mean(
            motion
                .poses()
                .iter()
                .map(|p| moved.transformed(p).distance_to(center).abs()),
        );
        let fixed = if radius <= 1e-12 * motion_scale(motion) {
            TangentCurve::Point {
                point: [center.x, center.y],
            }
        } else {
            TangentCurve::Circle {
                center: [center.x, center.y],
                radius,
            }
        };
        Some(LineConstraint::new(motion, moved, fixed))
    }
}

/// `[cos β, sin β, l]` of `line`.
pub fn body_line(line: Line) -> [f64; 3] {
    let (s, c) = line.beta.sin_cos();
    [c, s, line.l]
}

/// The DESIGN error of a line constraint, as an outside tool computes it from the motion
/// and the constraint alone: the RMS over the poses of [`TangentCurve::distance`] from the
/// fixed curve to the placed body line, divided by the motion size ([`motion_scale`]).
pub fn line_constraint_error(motion: &Motion, constraint: &LineConstraint) -> f64 {
    rms_distance(motion.poses(), constraint.line(), &constraint.fixed) / motion_scale(motion)
}

/// RMS of the distances from `fixed` to `line` placed at each pose (not normalized).
pub fn rms_distance(poses: &[Pose], line: Line, fixed: &TangentCurve) -> f64 {
    mean(
        poses
            .iter()
            .map(|p| fixed.distance(&line.transformed(p)).powi(2)),
    )
    .sqrt()
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

#[cfg(test)]
pub mod testing {
    //! A library for the tests of this module.

    /// A small library of circles and ellipses (the chapter 10.6 ratio 0.6 among them), built
    /// in a temporary folder.
    pub fn test_atlas() -> (tempfile::TempDir, crate::library::atlas::Atlas) {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("lines.kinatlas");
        let text = "name = \"lines\"\ndescription = \"test\"\n[descriptors]\nsamples = 256\n\
                    harmonics = 5\n[circle]\n[ellipse]\naxis_ratio = { from = 0.1, to = 0.9, count = 9 }\n";
        let preset = crate::library::preset::Preset::from_toml(text, "test").unwrap();
        crate::library::build::build(&preset, &file, &|_| {}).unwrap();
        let atlas = crate::library::atlas::Atlas::open(&file).unwrap();
        (dir, atlas)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::{FRAC_PI_2, TAU};

    #[test]
    fn distance_is_the_gap_to_the_nearest_parallel_tangent() {
        let ellipse = TangentCurve::Ellipse {
            center: [1.0, 2.0],
            semi_axes: [3.0, 1.0],
            angle: 0.0,
        };
        // Horizontal lines y = 2 ± 1 touch; y = 4.5 is 1.5 above the top.
        for (l, d) in [(3.0, 0.0), (1.0, 0.0), (4.5, 1.5), (2.0, 1.0), (-0.5, 1.5)] {
            assert_relative_eq!(
                ellipse.distance(&Line::new(FRAC_PI_2, l)),
                d,
                epsilon = 1e-12
            );
        }
        // Every tangent of the ellipse, at every angle, by its parametric form.
        for i in 0..36 {
            let t = TAU * i as f64 / 36.0;
            let (p, tangent) = (
                Point::new(1.0 + 3.0 * t.cos(), 2.0 + t.sin()),
                t.cos().atan2(-3.0 * t.sin()),
            );
            let line = Line::through(p, tangent);
            assert!(ellipse.distance(&line) < 1e-12, "{t}");
        }
        // A point: the distance from it to the line.
        let point = TangentCurve::Point { point: [0.0, 2.0] };
        assert_relative_eq!(point.distance(&Line::new(0.0, -1.5)), 1.5, epsilon = 1e-12);
    }

    #[test]
    fn ch10_6_lines_follow_their_constraints() {
        let motion = synthetic::ch10_6().unwrap();
        assert_eq!(motion.poses().len(), 63);
        for (line, fixed) in synthetic::ch10_6_constraints() {
            let c = LineConstraint::new(&motion, line, fixed);
            assert!(c.error < 1e-12, "{c:?}");
        }
        // The circle constraint is the point constraint of the parallel through the centre.
        let [_, (line, circle)] = synthetic::ch10_6_constraints();
        let c = LineConstraint::new(&motion, line, circle);
        let TangentCurve::Circle { radius, .. } = circle else {
            unreachable!()
        };
        let sides: Vec<f64> = motion
            .poses()
            .iter()
            .map(|p| line.transformed(p).distance_to(c.fixed.center()).signum())
            .collect();
        let through = c.parallel(&motion, sides[0] * radius).unwrap();
        assert_eq!(through.family, "point");
        assert!(through.error < 1e-12, "{through:?}");
        let back = through.parallel(&motion, -sides[0] * radius).unwrap();
        assert_eq!(back.family, "circle");
        assert_relative_eq!(back.body_line[2], 0.0, epsilon = 1e-12);
        assert!(back.error < 1e-12);
    }
}
