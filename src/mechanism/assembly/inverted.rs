//! A crank or slider pin with a body line through a swivel block: the
//! `inverted-slider-crank` and the `slider-swivel`.

use crate::identify::{motion_scale, FixedCurve, PointConstraint};
use crate::kinematics::geom::Pose;
use crate::kinematics::motion::Motion;
use crate::lines::{LineConstraint, TangentCurve};

use super::{
    body_pose, follow, foot, line_frame, pt, Assembled, Assembly, Constraint, Projector,
    Verification,
};

/// The `inverted-slider-crank` of a crank constraint `p` (circle or arc) and a line through
/// a fixed point `l`, verified on `motion`; `None` for other pairs, or when the pivot lies
/// on the crank circle (the pin would pass through the block).
pub fn assemble_inverted(
    motion: &Motion,
    p: &PointConstraint,
    l: &LineConstraint,
) -> Option<Assembly> {
    let TangentCurve::Point { point: swivel } = l.fixed else {
        return None;
    };
    let line = l.line();
    let pin = pt(p.body_point);
    let pin_offset = pin.x * line.beta.cos() + pin.y * line.beta.sin() - line.l;
    let coupler_point = line_frame(pin, &line);
    let mechanism = match p.fixed {
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
            if ((pt(swivel) - pt(center)).norm() - radius).abs() <= PIN_ON_CIRCLE * radius {
                return None;
            }
            Assembled::InvertedSliderCrank {
                crank_pivot: center,
                crank: radius,
                swivel,
                body_line: l.body_line,
                pin_offset,
                coupler_point,
            }
        }
        FixedCurve::Line { point, direction } => {
            // The pin would pass through the block when the pivot is on the slider line.
            let scale = motion_scale(motion);
            if (foot(point, direction, pt(swivel)) - pt(swivel)).norm() <= PIN_ON_CIRCLE * scale {
                return None;
            }
            Assembled::SliderSwivel {
                slider_point: point,
                slider_direction: direction,
                swivel,
                body_line: l.body_line,
                pin_offset,
                coupler_point,
            }
        }
        _ => return None,
    };
    Some(Assembly {
        type_name: mechanism.type_name(),
        error: p.error.max(l.error),
        verification: verify_inverted(motion, p, l),
        constraints: [Constraint::Point(p.clone()), Constraint::Line(l.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: p.undetermined,
    })
}

/// Pivots closer to the crank circle than this fraction of the crank do not make an
/// inverted slider-crank.
const PIN_ON_CIRCLE: f64 = 1e-6;

/// Assembles the inverted slider-crank of crank constraint `p` and line constraint `l` at
/// every pose of `motion`: the crank pin at its circle's point nearest the task, then the
/// body angle `θ` that makes the body line pass through the pivot `B0`,
/// `n(β + θ)·(B0 − P) = l − n(β)·p` (the line's offset with the pin's part taken out), on
/// the branch nearest the task. The branch is the sign of the sine of `β + θ − arg(B0 − P)`;
/// it changes only away from the fold where the line is perpendicular to `P B0`.
pub fn verify_inverted(motion: &Motion, p: &PointConstraint, l: &LineConstraint) -> Verification {
    follow(motion, inverted_placer(p, l))
}

/// Where the inverted slider-crank of `p` and `l` puts the body near a task pose (see
/// [`verify_inverted`]), with its branch.
pub(super) fn inverted_placer<'a>(
    p: &'a PointConstraint,
    l: &'a LineConstraint,
) -> impl Fn(&Pose) -> Option<(Pose, f64)> + 'a {
    let driver = Projector::new(&p.fixed);
    let (pin, line) = (pt(p.body_point), l.line());
    let swivel = l.fixed.center();
    let k = line.l - (pin.x * line.beta.cos() + pin.y * line.beta.sin());
    move |pose| {
        let at_p = driver.nearest(pose.apply(pin));
        let w = swivel - at_p;
        let (dist, arg) = (w.norm(), w.y.atan2(w.x));
        if dist == 0.0 || k.abs() > dist * (1.0 + 1e-12) {
            return None;
        }
        let spread = (k / dist).clamp(-1.0, 1.0).acos();
        let (theta, branch) = [1.0, -1.0]
            .iter()
            .map(|&s| {
                let theta = arg + s * spread - line.beta;
                let turn = crate::kinematics::motion::angle_difference(theta, pose.theta);
                (pose.theta + turn, s * spread.sin())
            })
            .min_by(|a, b| {
                (a.0 - pose.theta)
                    .abs()
                    .total_cmp(&(b.0 - pose.theta).abs())
            })?;
        Some((body_pose(at_p, pin, theta), branch))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanism::assembly::{assemble_inverted, verify_inverted};

    use super::super::testing::line;
    use crate::identify::circle_or_arc;
    use crate::kinematics::geom::{Line, Point};

    #[test]
    fn slider_swivel_reassembles_exactly() {
        use crate::lines::synthetic::slider_and_swivel;
        let (point, direction) = (Point::new(-1.0, 0.5), nalgebra::Vector2::new(0.8, 0.6));
        let (line, pivot) = (Line::new(0.7, 0.3), Point::new(1.0, 3.0));
        let motion =
            slider_and_swivel(point, direction, 2.0, Point::origin(), line, pivot, 60).unwrap();
        let slider = line_of(&motion, [0.0, 0.0], [-1.0, 0.5], [0.8, 0.6]);
        let guide = LineConstraint::new(
            &motion,
            line,
            TangentCurve::Point {
                point: [pivot.x, pivot.y],
            },
        );
        assert!(
            slider.error < 1e-12 && guide.error < 1e-12,
            "{slider:?} {guide:?}"
        );
        let found = assemble_inverted(&motion, &slider, &guide).unwrap();
        assert_eq!(found.type_name, "slider-swivel");
        let v = found.verification;
        assert!(
            v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
            "{v:?}"
        );
        let moved = LineConstraint::new(&motion, line, TangentCurve::Point { point: [1.2, 3.0] });
        let v = verify_inverted(&motion, &slider, &moved);
        assert!(v.orientation_deviation > 1e-3 || v.unassembled > 0, "{v:?}");
    }

    fn line_of(motion: &Motion, body: [f64; 2], point: [f64; 2], d: [f64; 2]) -> PointConstraint {
        line(body, point, d, motion)
    }

    #[test]
    fn inverted_slider_crank_reassembles_on_both_kinds_of_guide() {
        use crate::lines::synthetic::crank_and_tangent;
        // Pivot inside the crank circle (the guide turns round) and outside (it rocks).
        for (pivot, line) in [
            ([0.3, 0.2], Line::new(0.4, 0.1)),
            ([2.5, -0.5], Line::new(2.0, 0.5)),
        ] {
            let fixed = TangentCurve::Point { point: pivot };
            let motion = crank_and_tangent(
                Point::origin(),
                1.0,
                Point::new(0.0, 0.0),
                line,
                &fixed,
                1.0,
                72,
            )
            .unwrap();
            let crank = circle_or_arc(&motion, Point::origin(), Point::origin(), 1.0);
            let guide = LineConstraint::new(&motion, line, fixed);
            let found = assemble_inverted(&motion, &crank, &guide).unwrap();
            assert_eq!(found.type_name, "inverted-slider-crank");
            let v = found.verification;
            assert!(v.follows() && v.position_deviation < 1e-9, "{found:?}");
            assert!(found.error < 1e-9);
            let Assembled::InvertedSliderCrank { pin_offset, .. } = found.mechanism else {
                unreachable!()
            };
            assert!((pin_offset + line.l).abs() < 1e-12);
            // A pivot moved off the true one no longer follows (the body origin is the
            // crank pin, so it shows in the body's angle).
            let wrong = LineConstraint::new(
                &motion,
                line,
                TangentCurve::Point {
                    point: [pivot[0] + 0.2, pivot[1]],
                },
            );
            let v = verify_inverted(&motion, &crank, &wrong);
            assert!(v.orientation_deviation > 1e-2 || v.unassembled > 0, "{v:?}");
        }
        // Not a crank with a point line: no inverted slider-crank.
        let motion = crate::identify::testing::crank_rocker().1;
        let crank = circle_or_arc(&motion, Point::origin(), Point::origin(), 2.4);
        let ellipse = LineConstraint::new(
            &motion,
            Line::new(0.0, 0.0),
            TangentCurve::Ellipse {
                center: [0.0, 0.0],
                semi_axes: [2.0, 1.0],
                angle: 0.0,
            },
        );
        assert!(assemble_inverted(&motion, &crank, &ellipse).is_none());
    }
}
