//! Defects of a four-bar or slider-crank over its motion task (the classic defects of
//! precision-pose synthesis; Waldron 1975, Chase and Mirth 1993; Sandor and Erdman ch. 8):
//!
//! - **order**: turning its input one way, the mechanism must reach the poses in the given
//!   order. The input is swept from the first pose's angle toward each next pose's, in steps
//!   of at most [`STEP`], the follower pin tracked continuously; it fails when the linkage
//!   stops assembling on the way (the input would have to turn back) or arrives in the
//!   other assembly branch than the task's, or needs more than one turn to reach the last
//!   pose. Both turning senses are tried, and for a four-bar both links as the input;
//! - **branch**: whether the task's poses lie on both assembly branches (the follower pin on
//!   both sides of the line from the driver pin to the follower's pivot, or of the
//!   driver pin's foot on the slider line);
//! - the **transmission angle** `μ` over the swept task: for a four-bar the angle at the
//!   follower pin between the coupler and the rocker (90° best, 0° and 180° lock); for a
//!   slider-crank the angle between the coupler and the slider line's normal, in `[0°, 90°]`
//!   (90° when the coupler pushes along the slider).

use std::f64::consts::TAU;

use crate::identify::{FixedCurve, PointConstraint};
use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;
pub use crate::mechanism::assembly::Defects;
use crate::mechanism::assembly::{Assembled, Assembly, Constraint};

/// Largest input step of the sweep, radians (half a degree).
pub const STEP: f64 = std::f64::consts::PI / 360.0;

/// The defects of a four-bar or slider-crank assembled from two point constraints; `None`
/// for other mechanisms.
pub fn defects(motion: &Motion, assembly: &Assembly) -> Option<Defects> {
    let [Constraint::Point(p), Constraint::Point(q)] = &assembly.constraints else {
        return None;
    };
    let tries: Vec<(&PointConstraint, &PointConstraint, &'static str)> = match assembly.mechanism {
        Assembled::FourBar { .. } => vec![(p, q, "crank"), (q, p, "rocker")],
        Assembled::SliderCrank { .. } => vec![(p, q, "crank")],
        _ => return None,
    };
    let mut first: Option<Defects> = None;
    for (driver, follower, input) in tries {
        let d = sweep(motion, driver, follower, input)?;
        if !d.order_defect {
            return Some(d);
        }
        first.get_or_insert(d);
    }
    first
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// The two places of the follower pin when the driver pin is at `at_p` (none where the
/// linkage does not assemble), and the transmission angle of each.
fn follower_places(guide: &FixedCurve, at_p: Point, coupler: f64) -> Option<[(Point, f64); 2]> {
    match guide {
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
            let c = pt(*center);
            let d = (c - at_p).norm();
            if d == 0.0 {
                return None;
            }
            let x = (d * d + coupler * coupler - radius * radius) / (2.0 * d);
            let h2 = coupler * coupler - x * x;
            if h2 < 0.0 {
                return None;
            }
            let h = h2.sqrt();
            let u = (c - at_p) / d;
            let w = nalgebra::Vector2::new(-u.y, u.x);
            let place = |q: Point| {
                let (a, b) = (at_p - q, c - q);
                let mu = (a.x * b.y - a.y * b.x).abs().atan2(a.dot(&b));
                (q, mu)
            };
            Some([place(at_p + u * x + w * h), place(at_p + u * x - w * h)])
        }
        FixedCurve::Line { point, direction } => {
            let d = nalgebra::Vector2::new(direction[0], direction[1]).normalize();
            let foot = pt(*point) + d * (at_p - pt(*point)).dot(&d);
            let off = (at_p - foot).norm();
            if off > coupler {
                return None;
            }
            let h = (coupler * coupler - off * off).sqrt();
            // |cos| of the coupler against the normal is off / coupler.
            let mu = (off / coupler).clamp(0.0, 1.0).acos();
            Some([(foot + d * h, mu), (foot - d * h, mu)])
        }
        _ => None,
    }
}

/// The side of the follower pin `q` relative to the driver pin `p` and the guide: the sign
/// of its offset from the line through `p` and the follower's pivot, or along the slider
/// from `p`'s foot.
fn side(guide: &FixedCurve, p: Point, q: Point) -> f64 {
    match guide {
        FixedCurve::Circle { center, .. } | FixedCurve::Arc { center, .. } => {
            let (a, b) = (pt(*center) - p, q - p);
            a.x * b.y - a.y * b.x
        }
        // The driver pin's foot on the slider line is `p` moved across the line, so the
        // offset along the line from it is the offset from `p`.
        FixedCurve::Line { direction, .. } => {
            (q - p).dot(&nalgebra::Vector2::new(direction[0], direction[1]))
        }
        _ => 0.0,
    }
}

/// Sweeps the input (the driver's link) through the task, see the module docs.
fn sweep(
    motion: &Motion,
    driver: &PointConstraint,
    follower: &PointConstraint,
    input: &'static str,
) -> Option<Defects> {
    let (FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. }) =
        driver.fixed
    else {
        return None;
    };
    let (c, r) = (pt(center), radius);
    let (bp, bq) = (pt(driver.body_point), pt(follower.body_point));
    let coupler = (bq - bp).norm();
    if !(coupler > 0.0 && r > 0.0) {
        return None;
    }
    let guide = &follower.fixed;
    let poses = motion.poses();
    let ps: Vec<Point> = poses.iter().map(|pose| pose.apply(bp)).collect();
    let qs: Vec<Point> = poses.iter().map(|pose| pose.apply(bq)).collect();
    let angles: Vec<f64> = ps.iter().map(|p| (p.y - c.y).atan2(p.x - c.x)).collect();
    let at = |phi: f64| c + nalgebra::Vector2::new(phi.cos(), phi.sin()) * r;

    // Branch: the task's follower pins on both sides (away from the fold).
    let sides: Vec<f64> = ps
        .iter()
        .zip(&qs)
        .map(|(p, q)| side(guide, *p, *q))
        .filter(|s| s.abs() > 1e-9 * coupler * coupler.max(r))
        .collect();
    let branch_defect = sides.iter().any(|s| *s > 0.0) && sides.iter().any(|s| *s < 0.0);

    let mut fallback: Option<Defects> = None;
    for sense in [1.0, -1.0] {
        let start = follower_places(guide, at(angles[0]), coupler)?;
        let nearest = |places: &[(Point, f64); 2], to: Point| {
            if (places[0].0 - to).norm() <= (places[1].0 - to).norm() {
                places[0]
            } else {
                places[1]
            }
        };
        let (mut q, mu0) = nearest(&start, qs[0]);
        let (mut lo, mut hi) = (mu0, mu0);
        let (mut phi, mut swept, mut ok) = (angles[0], 0.0, true);
        'poses: for (&target, &task_q) in angles.iter().zip(&qs).skip(1) {
            let mut delta = (sense * (target - phi)).rem_euclid(TAU);
            if delta > TAU - 1e-9 {
                delta = 0.0;
            }
            let steps = (delta / STEP).ceil().max(1.0) as usize;
            for k in 1..=steps {
                let a = phi + sense * delta * k as f64 / steps as f64;
                let Some(places) = follower_places(guide, at(a), coupler) else {
                    ok = false;
                    break 'poses;
                };
                let (next, mu) = nearest(&places, q);
                q = next;
                lo = lo.min(mu);
                hi = hi.max(mu);
            }
            phi = target;
            swept += sense * delta;
            // Arrived on the task's branch?
            let Some(places) = follower_places(guide, at(target), coupler) else {
                ok = false;
                break;
            };
            if (nearest(&places, task_q).0 - q).norm() > 1e-9 * coupler {
                ok = false;
                break;
            }
        }
        // Within one turn of the input: a crank that must turn round again to reach the next
        // pose has passed it out of order.
        ok &= swept.abs() < TAU;
        let found = Defects {
            input,
            order_defect: !ok,
            branch_defect,
            transmission_deg: [lo.to_degrees(), hi.to_degrees()],
            input_sweep: swept,
        };
        if ok {
            return Some(found);
        }
        fallback.get_or_insert(found);
    }
    fallback
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::circle_or_arc;
    use crate::kinematics::geom::Pose;
    use crate::kinematics::linkage::{Branch, FourBar};
    use crate::mechanism::assembly::assemble;

    fn motion_at(linkage: &FourBar, angles: &[f64], branch: Branch) -> Motion {
        let poses = angles
            .iter()
            .map(|&a| {
                let at = linkage.position(a, branch).unwrap();
                let ab = at.b - at.a;
                Pose::new(at.a.x, at.a.y, ab.y.atan2(ab.x))
            })
            .collect();
        Motion::new(poses, false).unwrap()
    }

    fn four_bar(motion: &Motion) -> Assembly {
        let a = circle_or_arc(motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 2.4);
        let b = circle_or_arc(motion, Point::new(5.0, 0.0), Point::new(3.8, 0.0), 4.6);
        assemble(motion, &a, &b).unwrap()
    }

    #[test]
    fn poses_in_order_have_no_defect_and_swapped_ones_do() {
        let linkage = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(3.8, 0.0)],
            2.4,
            5.0,
            4.6,
            [0.0, 0.0],
        )
        .unwrap();
        let ordered = motion_at(&linkage, &[0.2, 1.5, 2.9, 4.4, 5.8], Branch::Minus);
        let d = defects(&ordered, &four_bar(&ordered)).unwrap();
        assert!(!d.order_defect && !d.branch_defect, "{d:?}");
        assert_eq!(d.input, "crank");
        assert!((d.input_sweep - 5.6).abs() < 1e-9, "{d:?}");
        // The slow oracle: the transmission angle at many crank angles between the poses.
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..=10_000 {
            let at = linkage
                .position(0.2 + 5.6 * i as f64 / 10_000.0, Branch::Minus)
                .unwrap();
            let (u, v) = (at.a - at.b, Point::new(3.8, 0.0) - at.b);
            let mu = (u.dot(&v) / (u.norm() * v.norm())).acos().to_degrees();
            (lo, hi) = (lo.min(mu), hi.max(mu));
        }
        assert!((d.transmission_deg[0] - lo).abs() < 0.05, "{d:?} {lo}");
        assert!((d.transmission_deg[1] - hi).abs() < 0.05, "{d:?} {hi}");

        // Poses 2 and 3 swapped: the crank would have to turn back.
        let swapped = motion_at(&linkage, &[0.2, 2.9, 1.5, 4.4, 5.8], Branch::Minus);
        let d = defects(&swapped, &four_bar(&swapped)).unwrap();
        assert!(d.order_defect && !d.branch_defect, "{d:?}");

        // One pose on the other branch.
        let mut poses = ordered.poses().to_vec();
        let other = motion_at(&linkage, &[2.9, 3.0], Branch::Plus);
        poses[2] = other.poses()[0];
        let mixed = Motion::new(poses, false).unwrap();
        let d = defects(&mixed, &four_bar(&mixed)).unwrap();
        assert!(d.order_defect && d.branch_defect, "{d:?}");
    }
}
