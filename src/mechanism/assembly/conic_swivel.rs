//! A body line held tangent to a conic with a second body line through a swivel block: the
//! `conic-generator-swivel` of chapter 10.6.

use crate::identify::parameters;
use crate::kinematics::geom::Line;
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::Motion;
use crate::lines::identify::Generator;
use crate::lines::{LineConstraint, TangentCurve};

use super::conic_drive::ConicDrive;
use super::{follow_circuits, line_frame, pt, Assembled, Assembly, Constraint, Verification};

/// The `conic-generator-swivel` of two line constraints (chapter 10.6): one body line
/// tangent to a conic, held by its conic generator, and one through a fixed
/// point, sliding through a swivel block there; either order. Verified on `motion`; `None`
/// for other pairs or parallel body lines.
pub fn assemble_conic_swivel(
    motion: &Motion,
    a: &LineConstraint,
    b: &LineConstraint,
) -> Option<Assembly> {
    let (e, s) = match (&a.fixed, &b.fixed) {
        (TangentCurve::Point { .. }, TangentCurve::Point { .. }) => return None,
        (_, TangentCurve::Point { .. }) => (a, b),
        (TangentCurve::Point { .. }, _) => (b, a),
        _ => return None,
    };
    let TangentCurve::Point { point: swivel } = s.fixed else {
        return None;
    };
    let generator = Generator::of(&e.fixed);
    ConicDrive::of(&generator)?;
    let (le, ls) = (e.line(), s.line());
    let meet = meeting_point(&le, &ls)?;
    let mechanism = Assembled::ConicGeneratorSwivel {
        generator,
        tangent_line: e.body_line,
        swivel,
        swivel_line: s.body_line,
        coupler_point: line_frame(meet, &le),
    };
    let poses = motion.poses().len();
    Some(Assembly {
        type_name: mechanism.type_name(),
        error: e.error.max(s.error),
        verification: verify_conic_swivel(motion, e, s)?,
        constraints: [Constraint::Line(e.clone()), Constraint::Line(s.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: poses <= parameters(e.family) || poses <= parameters(s.family),
    })
}

/// Body lines whose directions differ by less than this (the sine of their angle) are
/// parallel: their meeting point, and the swivel's hold along the tangent, are lost.
const PARALLEL: f64 = 1e-6;

/// Where two body lines meet; `None` when they are parallel.
pub(crate) fn meeting_point(a: &Line, b: &Line) -> Option<Point> {
    let det = (b.beta - a.beta).sin();
    if det.abs() < PARALLEL {
        return None;
    }
    // x cos βa + y sin βa = la, x cos βb + y sin βb = lb.
    let (sa, ca) = a.beta.sin_cos();
    let (sb, cb) = b.beta.sin_cos();
    Some(Point::new(
        (a.l * sb - b.l * sa) / det,
        (ca * b.l - cb * a.l) / det,
    ))
}

/// Assembles the conic-generator-swivel of the tangent line `e` and the swivel line `s` at
/// every pose of `motion`: the generator's crank pin where it holds the task's placed
/// tangent line most nearly (the foot of the perpendicular from the focus, moved onto the
/// crank circle); the held tangent `n·x = o` fixes the body angle, `β_e + θ` the direction of `σ n` (`σ = ±1`, the orientation nearest the
/// task: two circuits that never meet); then the body origin `d` solves the two linear
/// conditions `n(β_e + θ)·d = σ o − l_e` (the tangent) and `n(β_s + θ)·d = n(β_s + θ)·B0 −
/// l_s` (the swivel line through its pivot `B0`). There is no other branch: the mechanism
/// has no dead centre while the body lines are not parallel. `None` when `e` is a point
/// line, `s` not one, or the lines are parallel.
pub fn verify_conic_swivel(
    motion: &Motion,
    e: &LineConstraint,
    s: &LineConstraint,
) -> Option<Verification> {
    Some(follow_circuits(motion, conic_swivel_placer(e, s)?))
}

/// Where the conic-generator-swivel of `e` and `s` puts the body near a task pose (see
/// [`verify_conic_swivel`]), with its circuit.
pub(super) fn conic_swivel_placer<'a>(
    e: &'a LineConstraint,
    s: &'a LineConstraint,
) -> Option<impl Fn(&Pose) -> Option<(Pose, f64, i8)> + 'a> {
    let drive = ConicDrive::of(&Generator::of(&e.fixed))?;
    let TangentCurve::Point { point: pivot } = s.fixed else {
        return None;
    };
    let (le, ls) = (e.line(), s.line());
    meeting_point(&le, &ls)?;
    let pivot = pt(pivot);
    Some(move |pose: &Pose| {
        let placed = le.transformed(pose);
        let a = drive.input_near(&placed);
        let (n, o) = drive.tangent(a)?;
        let (theta, sigma) = [1.0, -1.0]
            .iter()
            .map(|&sigma| {
                let theta = (sigma * n.y).atan2(sigma * n.x) - le.beta;
                let turn = crate::kinematics::motion::angle_difference(theta, pose.theta);
                (pose.theta + turn, sigma)
            })
            .min_by(|x, y| {
                (x.0 - pose.theta)
                    .abs()
                    .total_cmp(&(y.0 - pose.theta).abs())
            })?;
        let (ge, gs) = (le.beta + theta, ls.beta + theta);
        let (me, ms) = (
            nalgebra::Vector2::new(ge.cos(), ge.sin()),
            nalgebra::Vector2::new(gs.cos(), gs.sin()),
        );
        let m = nalgebra::Matrix2::new(me.x, me.y, ms.x, ms.y);
        let rhs = nalgebra::Vector2::new(sigma * o - le.l, ms.dot(&pivot.coords) - ls.l);
        let d = m.try_inverse()? * rhs;
        Some((Pose::new(d.x, d.y, theta), 1.0, sigma as i8))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanism::assembly::{assemble_conic_swivel, reassembled};

    use crate::kinematics::geom::Line;

    /// The chapter 10.6 line constraints: the x-axis on the ellipse, and the circle's line
    /// as its parallel through the centre (a swivel block there).
    fn ch10_6_lines(motion: &Motion) -> (LineConstraint, LineConstraint) {
        use crate::lines::synthetic::ch10_6_constraints;
        let [(x_axis, ellipse), (line, circle)] = ch10_6_constraints();
        let tangent = LineConstraint::new(motion, x_axis, ellipse);
        let circle = LineConstraint::new(motion, line, circle);
        let TangentCurve::Circle { radius, .. } = circle.fixed else {
            unreachable!()
        };
        // The circle lies on the side of the line's normal: the parallel through the centre
        // is `radius` further along it.
        let swivel = circle.parallel(motion, radius).unwrap();
        assert_eq!(swivel.family, "point");
        (tangent, swivel)
    }

    #[test]
    fn ch10_6_conic_generator_and_swivel_reassemble_exactly() {
        let motion = crate::lines::synthetic::ch10_6().unwrap();
        let (tangent, swivel) = ch10_6_lines(&motion);
        assert!(tangent.error < 1e-12 && swivel.error < 1e-12);
        // Either order: the conic line drives.
        let found = assemble_conic_swivel(&motion, &swivel, &tangent).unwrap();
        assert_eq!(found.type_name, "conic-generator-swivel");
        let v = found.verification;
        assert!(
            v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
            "{v:?}"
        );
        let Assembled::ConicGeneratorSwivel {
            generator:
                Generator::ConicGenerator {
                    crank_pivot,
                    crank,
                    focus,
                },
            swivel: pivot,
            ..
        } = found.mechanism
        else {
            panic!("{found:?}")
        };
        // The crank turns about the ellipse's centre with the semi-major axis; the focus is
        // c = 2 from it along the 30° major axis; the block is at the circle's centre.
        assert!((pt(crank_pivot) - Point::new(-1.5, 1.0)).norm() < 1e-12);
        assert!((crank - 2.5).abs() < 1e-12);
        let f = Point::new(-1.5 + 2.0 * 30f64.to_radians().cos(), 1.0 + 1.0);
        assert!((pt(focus) - f).norm() < 1e-12, "{focus:?}");
        assert!((pt(pivot) - Point::new(2.0, -3.0)).norm() < 1e-12);
        assert_eq!(found.mechanism.complexity(), 2);
        // Re-assembled poses are the task's.
        for (at, pose) in reassembled(&motion, &found).iter().zip(motion.poses()) {
            let at = at.unwrap();
            assert!((at.x - pose.x).hypot(at.y - pose.y) < 1e-9);
        }
        // A swivel moved off its pivot no longer follows.
        let moved = LineConstraint::new(
            &motion,
            swivel.line(),
            TangentCurve::Point { point: [2.1, -3.0] },
        );
        let v = verify_conic_swivel(&motion, &tangent, &moved).unwrap();
        assert!(v.position_deviation > 1e-2, "{v:?}");
        // Two swivels, or parallel lines, make no such mechanism.
        assert!(assemble_conic_swivel(&motion, &swivel, &swivel).is_none());
        let parallel =
            LineConstraint::new(&motion, Line::new(tangent.line().beta, 0.5), swivel.fixed);
        assert!(assemble_conic_swivel(&motion, &tangent, &parallel).is_none());
    }
}
