//! The point pairs of the catalogue (Table 8.1): a driver pin on a circle, arc, line, ellipse
//! or coupler curve and a follower pin on a circle, arc or line make a `four-bar`,
//! `slider-crank`, `elliptical-trammel`, `geared-2r` or `six-bar`, verified by placing the
//! follower on its guide at the coupler's distance from the driver.

use crate::identify::{FixedCurve, PointConstraint};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::{FourBar, Trammel};
use crate::kinematics::motion::Motion;
use nalgebra::Vector2;

use super::{body_pose, follow, foot, pt, Assembled, Projector, Verification};

/// The role a constraint can play.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Revolute,
    Slider,
    Ellipse,
    Coupler,
}

fn role(c: &PointConstraint) -> Role {
    match c.fixed {
        FixedCurve::Circle { .. } | FixedCurve::Arc { .. } => Role::Revolute,
        FixedCurve::Line { .. } => Role::Slider,
        FixedCurve::Ellipse { .. } => Role::Ellipse,
        FixedCurve::FourBar { .. } => Role::Coupler,
    }
}

/// The driver `P` and follower `Q` of a pair: the driver is the pin whose curve the
/// follower cannot be — coupler curve, ellipse, then a full circle (a crank) before an arc,
/// before a slider; `None` when the follower is not on a circle, arc or line.
pub(super) fn driver_and_follower<'a>(
    a: &'a PointConstraint,
    b: &'a PointConstraint,
) -> Option<(&'a PointConstraint, &'a PointConstraint)> {
    use Role::*;
    let rank = |c: &PointConstraint| match (role(c), c.family) {
        (Coupler, _) => 0,
        (Ellipse, _) => 1,
        (Revolute, "circle") => 2,
        (Revolute, _) => 3,
        (Slider, _) => 4,
    };
    let (p, q) = if rank(b) < rank(a) { (b, a) } else { (a, b) };
    matches!(role(q), Revolute | Slider).then_some((p, q))
}

/// The coupler `|P Q|` and the moving-frame origin in the frame at `P` with x toward `Q`:
/// `(−P)·e` and `(−P)·e⊥`; `None` when the pins coincide.
pub(super) fn coupler_link(p: &PointConstraint, q: &PointConstraint) -> Option<(f64, [f64; 2])> {
    let (bp, bq) = (pt(p.body_point), pt(q.body_point));
    let coupler = (bq - bp).norm();
    if !(coupler > 0.0 && coupler.is_finite()) {
        return None;
    }
    let e = (bq - bp) / coupler;
    Some((coupler, [-bp.coords.dot(&e), bp.x * e.y - bp.y * e.x]))
}

/// The catalogue (Table 8.1): the mechanism whose driver pin is on `p` and follower pin on
/// `q`, joined by the coupler; `None` for a pair the catalogue does not hold.
pub(super) fn catalogue_entry(
    p: &FixedCurve,
    q: &FixedCurve,
    coupler: f64,
    coupler_point: [f64; 2],
) -> Option<Assembled> {
    Some(match (p, q) {
        (
            FixedCurve::Circle {
                center: a0,
                radius: r0,
            }
            | FixedCurve::Arc {
                center: a0,
                radius: r0,
                ..
            },
            FixedCurve::Circle {
                center: b0,
                radius: r1,
            }
            | FixedCurve::Arc {
                center: b0,
                radius: r1,
                ..
            },
        ) => {
            let linkage =
                FourBar::new([pt(*a0), pt(*b0)], *r0, coupler, *r1, coupler_point).ok()?;
            Assembled::FourBar {
                grashof: linkage.grashof(),
                linkage,
            }
        }
        (
            FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
            FixedCurve::Line { point, direction },
        ) => Assembled::SliderCrank {
            crank_pivot: *center,
            crank: *radius,
            coupler,
            slider_point: *point,
            slider_direction: *direction,
            coupler_point,
        },
        (
            FixedCurve::Line {
                point: p0,
                direction: d0,
            },
            FixedCurve::Line {
                point: p1,
                direction: d1,
            },
        ) => Assembled::EllipticalTrammel {
            slider_points: [*p0, *p1],
            slider_directions: [*d0, *d1],
            coupler,
            coupler_point,
        },
        (
            FixedCurve::Ellipse {
                center,
                semi_axes,
                angle,
            },
            guide,
        ) => Assembled::Geared2R {
            center: *center,
            semi_axes: *semi_axes,
            angle: *angle,
            links: [
                0.5 * (semi_axes[0] + semi_axes[1]),
                0.5 * (semi_axes[0] - semi_axes[1]),
            ],
            guide: guide.clone(),
            coupler,
            coupler_point,
        },
        (FixedCurve::FourBar { mechanism }, guide) => Assembled::SixBar {
            four_bar: mechanism.clone(),
            guide: guide.clone(),
            coupler,
            coupler_point,
        },
        _ => return None,
    })
}

/// Assembles the mechanism of driver `p` and follower `q` at every pose of `motion` (see
/// the module docs) and measures how far it is from the task.
pub fn verify(motion: &Motion, p: &PointConstraint, q: &PointConstraint) -> Verification {
    follow(motion, pair_placer(p, q))
}

/// A placement of the body near a task pose, with its branch's signed offset.
pub(super) type Placer<'a> = Box<dyn Fn(&Pose) -> Option<(Pose, f64)> + 'a>;

/// Where the mechanism of driver `p` and follower `q` puts the body near a task pose: the
/// driver pin at its curve's point nearest the task, the follower pin on the branch nearest
/// the task; with the branch's signed offset from the dead centre. An elliptical trammel
/// is placed on its loop of configurations instead ([`Trammel`]), which has no branches
/// and no stroke end a noisy pose could lie beyond.
pub(super) fn pair_placer<'a>(p: &'a PointConstraint, q: &'a PointConstraint) -> Placer<'a> {
    if let Some(trammel) = trammel_of(p, q) {
        return Box::new(move |pose| Some((trammel.pose(trammel.angle_near(pose)), 1.0)));
    }
    let (bp, bq) = (pt(p.body_point), pt(q.body_point));
    let coupler = (bq - bp).norm();
    let body_angle = (bq.y - bp.y).atan2(bq.x - bp.x);
    let driver = Projector::new(&p.fixed);
    Box::new(move |pose| {
        let at_p = driver.nearest(pose.apply(bp));
        let (at_q, branch) = follower_position(&q.fixed, at_p, coupler, pose.apply(bq))?;
        let theta = (at_q.y - at_p.y).atan2(at_q.x - at_p.x) - body_angle;
        Some((body_pose(at_p, bp, theta), branch))
    })
}

/// The elliptical trammel of two line constraints, `None` for other pairs or parallel lines.
fn trammel_of(p: &PointConstraint, q: &PointConstraint) -> Option<Trammel> {
    let (
        FixedCurve::Line {
            point: p0,
            direction: d0,
        },
        FixedCurve::Line {
            point: p1,
            direction: d1,
        },
    ) = (&p.fixed, &q.fixed)
    else {
        return None;
    };
    Trammel::new(
        [pt(*p0), pt(*p1)],
        [Vector2::from(*d0), Vector2::from(*d1)],
        [pt(p.body_point), pt(q.body_point)],
    )
}

/// Where the follower pin is when the driver pin is at `at_p`: the meeting point of the
/// circle of radius `coupler` about `at_p` with the follower's guide nearest `near`, and
/// its signed offset from the dead centre (where the two meeting points coincide) over
/// `coupler`: the sign tells the branch. `None` when they do not meet.
fn follower_position(
    guide: &FixedCurve,
    at_p: Point,
    coupler: f64,
    near: Point,
) -> Option<(Point, f64)> {
    let (candidates, h) = match guide {
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
            let c = pt(*center);
            let d = (c - at_p).norm();
            if d == 0.0 {
                return None;
            }
            // Along P→C at distance x, then ±h across.
            let x = (d * d + coupler * coupler - radius * radius) / (2.0 * d);
            let h2 = coupler * coupler - x * x;
            if h2 < -1e-9 * coupler * coupler {
                return None;
            }
            let h = h2.max(0.0).sqrt();
            let u = (c - at_p) / d;
            let w = nalgebra::Vector2::new(-u.y, u.x);
            ([at_p + u * x + w * h, at_p + u * x - w * h], h)
        }
        FixedCurve::Line { point, direction } => {
            let d = nalgebra::Vector2::new(direction[0], direction[1]).normalize();
            let foot = foot(*point, *direction, at_p);
            let off2 = (at_p - foot).norm_squared();
            let h2 = coupler * coupler - off2;
            if h2 < -1e-9 * coupler * coupler {
                return None;
            }
            let h = h2.max(0.0).sqrt();
            ([foot + d * h, foot - d * h], h)
        }
        _ => return None,
    };
    let h = h / coupler;
    Some(
        if (candidates[0] - near).norm() <= (candidates[1] - near).norm() {
            (candidates[0], h)
        } else {
            (candidates[1], -h)
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::circle_or_arc;
    use crate::identify::testing::{crank_rocker, slider_crank};
    use crate::mechanism::assembly::assemble;

    use super::super::testing::line;

    #[test]
    fn the_crank_rocker_reassembles_exactly() {
        let (linkage, motion) = crank_rocker();
        let a = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 2.4);
        let b = circle_or_arc(&motion, Point::new(5.0, 0.0), Point::new(3.8, 0.0), 4.6);
        assert_eq!((a.family, b.family), ("circle", "arc"));
        // Either order: the crank drives.
        let found = assemble(&motion, &b, &a).unwrap();
        assert_eq!(found.type_name, "four-bar");
        let Assembled::FourBar { linkage: got, .. } = &found.mechanism else {
            unreachable!()
        };
        assert!((got.ground[0] - linkage.ground[0]).norm() < 1e-12);
        assert!((got.ground[1] - linkage.ground[1]).norm() < 1e-12);
        assert!((got.crank - 2.4).abs() < 1e-12 && (got.rocker - 4.6).abs() < 1e-12);
        assert!((got.coupler - 5.0).abs() < 1e-12);
        // The body origin is the crank pin A itself.
        assert!(got.coupler_point[0].abs() < 1e-12 && got.coupler_point[1].abs() < 1e-12);
        let v = found.verification;
        assert!(
            v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
            "{v:?}"
        );
    }

    #[test]
    fn a_wrong_rocker_shows_in_the_verification() {
        let (_, motion) = crank_rocker();
        let a = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 2.4);
        let b = circle_or_arc(&motion, Point::new(5.0, 0.0), Point::new(3.8, 0.1), 4.6);
        let found = assemble(&motion, &a, &b).unwrap();
        // The origin is the crank pin, which stays right; the body turns wrongly.
        let v = found.verification;
        assert!(
            v.position_deviation < 1e-12 && v.orientation_deviation > 1e-2,
            "{v:?}"
        );
    }

    #[test]
    fn slider_crank_and_trammel_from_their_motions() {
        let motion = slider_crank(90);
        let crank = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 1.0);
        let slider = line([3.0, 0.0], [0.0, 0.0], [1.0, 0.0], &motion);
        let found = assemble(&motion, &slider, &crank).unwrap();
        assert_eq!(found.type_name, "slider-crank");
        assert!(found.verification.follows() && found.verification.position_deviation < 1e-9);
        let json = serde_json::to_value(&found.mechanism).unwrap();
        assert_eq!(json["type"], "slider-crank");
        assert!((json["coupler"].as_f64().unwrap() - 3.0).abs() < 1e-12);

        // Trammel: A on the x-axis, B on the y-axis, |A B| = 2, the body frame at A with
        // x toward B.
        let poses: Vec<Pose> = (0..80)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 80.0;
                let (a, b) = (
                    Point::new(2.0 * t.cos(), 0.0),
                    Point::new(0.0, 2.0 * t.sin()),
                );
                Pose::new(a.x, a.y, (b.y - a.y).atan2(b.x - a.x))
            })
            .collect();
        let motion = Motion::new(poses, true).unwrap();
        let a = line([0.0, 0.0], [0.0, 0.0], [1.0, 0.0], &motion);
        let b = line([2.0, 0.0], [0.0, 0.0], [0.0, 1.0], &motion);
        let found = assemble(&motion, &a, &b).unwrap();
        assert_eq!(found.type_name, "elliptical-trammel");
        assert!(found.error < 1e-12);
        // The trammel passes its dead centres (the body along a slider) twice a turn.
        let v = found.verification;
        assert!(v.follows() && v.position_deviation < 1e-9, "{found:?}");

        // The midpoint of A B turns on a unit circle about the origin (the Cardan motion):
        // with A's slider it makes an isosceles slider-crank, exact but a change-point
        // linkage (it folds onto its slider line).
        let mid = circle_or_arc(&motion, Point::new(1.0, 0.0), Point::new(0.0, 0.0), 1.0);
        let found = assemble(&motion, &mid, &a).unwrap();
        assert_eq!(found.type_name, "slider-crank");
        let v = found.verification;
        assert!(
            found.error < 1e-12 && v.position_deviation < 1e-9,
            "{found:?}"
        );
        assert!(v.change_point && !v.follows(), "{v:?}");
    }
}
