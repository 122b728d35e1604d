//! Motion analysis: which body points of a given motion stay on which constraint curves
//! (reference chapters 7.5 and 8.5).
//!
//! - [`least_squares`] identifies, in closed form or by a seeded least-squares search, the
//!   body point whose trajectory best fits a circle or a line (chapter 7.5, eqs. 7.5–7.11
//!   specialized to those curves).
//! - [`mod@ellipse`] finds, by a seeded Levenberg–Marquardt search started from direct
//!   ellipse fits, the body points whose trajectories best fit an ellipse (eqs. 7.5–7.10
//!   with the exact point-to-ellipse distance).
//! - [`mod@error_map`] samples a region of the moving body and, for every point, aligns its
//!   trajectory with its nearest library curves, keeping the best error per family
//!   (chapter 8.5: the error map).
//! - [`coupler`] finds the body point whose trajectory is a similar copy of a given
//!   four-bar's coupler curve (chapter 7.5).
//! - [`dyads`] finds, in closed form, every body point whose trajectory is an exact circle
//!   or line (an RR or PR dyad): the null vectors of one linear system over all the poses
//!   that lie on the dyad quadric, seeds of the circle and line fits.
//! - [`burmester`] answers four or five precision poses with their circle and centre points
//!   (Burmester theory).
//!
//! Every constraint carries the DESIGN `error`: the RMS over the poses of the distance from
//! the body point to its fixed curve, divided by the RMS radius of the moving-frame
//! origin's trajectory ([`constraint_error`]).

pub mod burmester;
pub mod coupler;
pub mod dyads;
pub mod ellipse;
pub mod error_map;
pub mod least_squares;

pub use coupler::best_coupler_point;
pub use dyads::{dyad_seeds, exact_dyads};
pub use ellipse::{best_ellipse_point, ellipse_points};
pub use error_map::{error_map, BestPoint, ErrorMap};
pub use least_squares::{
    best_circle_point, best_line_point, circle_point_from, line_point_from, line_points,
};

use std::f64::consts::TAU;

use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;
use crate::library::mechanism::Mechanism;
use crate::shape::curve::rms_radius;

/// The fixed curve a body point stays on (DESIGN constraint fields).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum FixedCurve {
    /// A full circle: the point turns on a revolute crank.
    Circle {
        /// Centre, fixed frame.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// A circular arc: the point swings on a rocker.
    Arc {
        /// Centre, fixed frame.
        center: [f64; 2],
        /// Radius.
        radius: f64,
        /// The arc's angular range `[a0, a1]`, `a0 < a1 < a0 + 2π`, radians.
        angles: [f64; 2],
    },
    /// A straight line (a slider).
    Line {
        /// A point of the line, fixed frame.
        point: [f64; 2],
        /// Unit direction.
        direction: [f64; 2],
    },
    /// An ellipse (a trammel or geared 2R dyad).
    Ellipse {
        /// Centre, fixed frame.
        center: [f64; 2],
        /// Semi-axes `[a, b]`, `a >= b`.
        semi_axes: [f64; 2],
        /// Direction of the `a` axis, radians.
        angle: f64,
    },
    /// The coupler curve of a four-bar (the body point is pinned to its coupler point).
    FourBar {
        /// The four-bar, its circuit traced.
        mechanism: Mechanism,
    },
}

impl FixedCurve {
    /// The distance from each fixed-frame point of `qs` to the curve (a four-bar's curve is
    /// its circuit traced by [`Mechanism::fit_curve`]; infinite if it does not assemble).
    pub fn distances(&self, qs: &[Point]) -> Vec<f64> {
        let pt = |a: [f64; 2]| Point::new(a[0], a[1]);
        match self {
            FixedCurve::Circle { center, radius } => qs
                .iter()
                .map(|q| ((q - pt(*center)).norm() - radius).abs())
                .collect(),
            FixedCurve::Arc {
                center,
                radius,
                angles,
            } => {
                let end = |a: f64| pt(*center) + nalgebra::Vector2::new(a.cos(), a.sin()) * *radius;
                qs.iter()
                    .map(|q| {
                        let v = q - pt(*center);
                        let into = (v.y.atan2(v.x) - angles[0]).rem_euclid(TAU);
                        if into <= angles[1] - angles[0] {
                            (v.norm() - radius).abs()
                        } else {
                            (q - end(angles[0])).norm().min((q - end(angles[1])).norm())
                        }
                    })
                    .collect()
            }
            FixedCurve::Line { point, direction } => {
                let norm = direction[0].hypot(direction[1]);
                qs.iter()
                    .map(|q| {
                        let (dx, dy) = (q.x - point[0], q.y - point[1]);
                        (dx * direction[1] - dy * direction[0]).abs() / norm
                    })
                    .collect()
            }
            FixedCurve::Ellipse {
                center,
                semi_axes,
                angle,
            } => qs
                .iter()
                .map(|q| ellipse::distance(*q, *center, *semi_axes, *angle))
                .collect(),
            FixedCurve::FourBar { mechanism } => match mechanism.fit_curve() {
                Some((curve, closed)) => crate::shape::distance::distances(qs, &curve, closed),
                None => vec![f64::INFINITY; qs.len()],
            },
        }
    }
}

/// A point constraint: the body point (moving frame) and the fixed curve it stays on.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PointConstraint {
    /// Constraint family name (DESIGN contract): `"circle"`, `"arc"`, `"line"`,
    /// `"ellipse"` or `"four-bar"`.
    pub family: &'static str,
    /// The body point, moving-frame coordinates.
    pub body_point: [f64; 2],
    /// The fixed curve.
    #[serde(flatten)]
    pub fixed: FixedCurve,
    /// The DESIGN error, see [`constraint_error`].
    pub error: f64,
    /// Whether the task has too few poses to identify the fixed curve: no more than its
    /// free parameters ([`parameters`]), so some curve of the family fits any body point's
    /// positions and a small error says nothing. Serialized only when true.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub undetermined: bool,
}

/// The free parameters of a constraint family's fixed curve: a line 2, a circle or arc 3,
/// an ellipse 5, a four-bar coupler curve 9 (two pivots, three link lengths, the coupler
/// point's two coordinates). A curve of `p` parameters is identified by more than `p`
/// positions of its body point; with `p` or fewer an exact fit exists for almost any point.
pub fn parameters(family: &str) -> usize {
    match family {
        "line" | "point" => 2,
        "circle" | "arc" => 3,
        "ellipse" | "parabola" | "hyperbola" => 5,
        _ => 9,
    }
}

/// The constraint of body point `p` on the circle `(center, radius)`: a full `circle` (a
/// crank) when its trajectory goes round the centre, else the `arc` it sweeps (a rocker).
pub fn circle_or_arc(motion: &Motion, p: Point, center: Point, radius: f64) -> PointConstraint {
    let path = motion.trajectory(p);
    let angle = |q: &Point| (q.y - center.y).atan2(q.x - center.x);
    let (mut lo, mut hi, mut at) = (0.0f64, 0.0f64, 0.0);
    let mut previous = path.first().map(angle).unwrap_or(0.0);
    let mut steps: Vec<&Point> = path.iter().skip(1).collect();
    if motion.is_closed() {
        steps.extend(path.first());
    }
    for q in steps {
        let a = angle(q);
        at += (a - previous + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
        previous = a;
        (lo, hi) = (lo.min(at), hi.max(at));
    }
    let start = path.first().map(angle).unwrap_or(0.0);
    // A closed motion goes round when it winds once; an open one when it sweeps 2π.
    let round = if motion.is_closed() {
        at.abs() > std::f64::consts::PI
    } else {
        hi - lo >= TAU
    };
    let (family, fixed) = if round {
        (
            "circle",
            FixedCurve::Circle {
                center: [center.x, center.y],
                radius,
            },
        )
    } else {
        let a0 = (start + lo + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
        (
            "arc",
            FixedCurve::Arc {
                center: [center.x, center.y],
                radius,
                angles: [a0, a0 + (hi - lo)],
            },
        )
    };
    let mut constraint = PointConstraint {
        family,
        body_point: [p.x, p.y],
        fixed,
        error: 0.0,
        undetermined: false,
    };
    constraint.error = constraint_error(motion, &constraint);
    constraint
}

/// The constraints found from a body point (chapter 7.5): circle or arc, line and ellipse,
/// each refined by least squares from it; those that do not converge are left out.
pub fn constraints_near(motion: &Motion, seed: Point) -> Vec<PointConstraint> {
    let ellipse = ellipse_points(motion, &[seed])
        .ok()
        .and_then(|e| e.into_iter().next());
    [
        circle_point_from(motion, seed).ok(),
        line_point_from(motion, seed).ok(),
        ellipse,
    ]
    .into_iter()
    .flatten()
    .filter(|c| c.error.is_finite())
    .collect()
}

/// The size every constraint error is divided by: the RMS radius of the moving-frame
/// origin's trajectory about its centroid. Zero when the origin does not move.
pub fn motion_scale(motion: &Motion) -> f64 {
    rms_radius(&motion.trajectory(Point::origin()))
}

/// The DESIGN constraint error, as an outside tool computes it from the motion and the
/// constraint alone: the RMS over the poses of the distance from the body point's position
/// to the fixed curve, divided by [`motion_scale`]. Not finite when the moving-frame origin
/// does not move (the normalization is then undefined).
pub fn constraint_error(motion: &Motion, constraint: &PointConstraint) -> f64 {
    let p = Point::new(constraint.body_point[0], constraint.body_point[1]);
    let path = motion.trajectory(p);
    let d = constraint.fixed.distances(&path);
    let mean_sq = d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64;
    mean_sq.sqrt() / motion_scale(motion)
}

#[cfg(test)]
pub mod testing {
    //! Motions with known constraints, shared by the tests of this module.

    use crate::kinematics::geom::{Point, Pose};
    use crate::kinematics::linkage::{Branch, FourBar};
    use crate::kinematics::motion::Motion;
    use std::f64::consts::TAU;

    /// The chapter 7.6 crank-rocker's coupler motion (`A0 B0 = 3.8`, crank 2.4, coupler 5,
    /// rocker 4.6), 100 poses over a crank turn: origin at `A`, x-axis toward `B`, so the
    /// joints are the body points `(0, 0)` and `(5, 0)`.
    pub fn crank_rocker() -> (FourBar, Motion) {
        let linkage = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(3.8, 0.0)],
            2.4,
            5.0,
            4.6,
            [0.0, 0.0],
        )
        .unwrap();
        let poses = (0..100)
            .map(|i| {
                let at = linkage
                    .position(TAU * i as f64 / 100.0, Branch::Minus)
                    .unwrap();
                let ab = at.b - at.a;
                Pose::new(at.a.x, at.a.y, ab.y.atan2(ab.x))
            })
            .collect();
        (linkage, Motion::new(poses, true).unwrap())
    }

    /// A slider-crank's coupler motion: crank pivot `(0, 0)`, crank 1, coupler 3, the
    /// slider `B` on the x-axis; origin at `A`, x-axis toward `B` (so `B` is `(3, 0)`).
    pub fn slider_crank(n: usize) -> Motion {
        let poses = (0..n)
            .map(|i| {
                let phi = TAU * i as f64 / n as f64;
                let a = Point::new(phi.cos(), phi.sin());
                let b = Point::new(a.x + (9.0 - a.y * a.y).sqrt(), 0.0);
                Pose::new(a.x, a.y, (b.y - a.y).atan2(b.x - a.x))
            })
            .collect();
        Motion::new(poses, true).unwrap()
    }

    /// Poses turning by `thetas` about the fixed point `c` (so the body point `c` stays put).
    pub fn rotation_about(c: Point, thetas: impl Iterator<Item = f64>) -> Vec<Pose> {
        thetas
            .map(|t| {
                let rc = Pose::new(0.0, 0.0, t).apply(c);
                Pose::new(c.x - rc.x, c.y - rc.y, t)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn joints_of_the_crank_rocker_have_zero_error() {
        let (linkage, motion) = crank_rocker();
        let a = PointConstraint {
            family: "circle",
            body_point: [0.0, 0.0],
            fixed: FixedCurve::Circle {
                center: [0.0, 0.0],
                radius: linkage.crank,
            },
            error: 0.0,
            undetermined: false,
        };
        assert!(constraint_error(&motion, &a) < 1e-12);
        let b = PointConstraint {
            body_point: [5.0, 0.0],
            fixed: FixedCurve::Circle {
                center: [3.8, 0.0],
                radius: 4.6,
            },
            ..a.clone()
        };
        assert!(constraint_error(&motion, &b) < 1e-12);
        // The origin traces the crank circle: the scale is the crank length.
        assert!((motion_scale(&motion) - 2.4).abs() < 1e-12);
    }

    #[test]
    fn undefined_when_the_origin_does_not_move() {
        let poses = rotation_about(Point::origin(), (0..10).map(|i| 0.1 * i as f64));
        let motion = Motion::new(poses, false).unwrap();
        let c = PointConstraint {
            family: "line",
            body_point: [1.0, 0.0],
            fixed: FixedCurve::Line {
                point: [0.0, 0.0],
                direction: [1.0, 0.0],
            },
            error: 0.0,
            undetermined: false,
        };
        assert!(!constraint_error(&motion, &c).is_finite());
    }
}
