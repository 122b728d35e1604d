//! Least-squares line constraints: the body line through a fixed point in closed form, and
//! the refinement of a line tangent to an ellipse on the exact tangency gap.

use nalgebra::{SVector, Vector2, Vector3};

use super::{LineConstraint, TangentCurve};
use crate::error::Result;
use crate::identify::ellipse::algebraic_ellipse;
use crate::identify::least_squares::{
    check_scale, golden_section, levenberg_marquardt, linear_least_squares,
};
use crate::kinematics::geom::Line;
use crate::kinematics::motion::Motion;

/// Most restarts of the tangent refinement.
const RESTARTS: usize = 50;
/// Normal angles tried before the golden-section refinement of [`best_point_line`].
const ANGLES: usize = 180;

/// The body line through a fixed point that the motion keeps closest to one (the dual of
/// the best circle point, chapter 10.1): for each normal angle `β` the point `p` and offset
/// `l` minimizing `Σ (n_i·p − l − n_i·d_i)²`, `n_i = n(β + θ_i)`, are linear least
/// squares; `β` is searched over `[0, π)` (a grid, then golden section about its best
/// three). The residual is the exact distance from `p` to the placed line.
///
/// [`crate::error::Error::Degenerate`] when the moving-frame origin does not move.
pub fn best_point_line(motion: &Motion) -> Result<LineConstraint> {
    check_scale(motion)?;
    let cost = |beta: f64| point_fit(motion, beta).1;
    let step = std::f64::consts::PI / ANGLES as f64;
    let costs: Vec<f64> = (0..ANGLES).map(|k| cost(step * k as f64)).collect();
    let mut best: Option<(f64, f64)> = None;
    // Refine every local minimum of the grid (cyclic in β with period π).
    for k in 0..ANGLES {
        let (before, after) = (costs[(k + ANGLES - 1) % ANGLES], costs[(k + 1) % ANGLES]);
        if costs[k] <= before && costs[k] <= after {
            let centre = step * k as f64;
            let beta = golden_section(cost, centre - step, centre + step);
            let c = cost(beta);
            if best.is_none_or(|(_, b)| c < b) {
                best = Some((beta, c));
            }
        }
    }
    let beta = best.map_or(0.0, |(b, _)| b);
    let (x, _) = point_fit(motion, beta);
    Ok(LineConstraint::new(
        motion,
        Line::new(beta, x.z),
        TangentCurve::Point { point: [x.x, x.y] },
    ))
}

/// The line through a fixed point nearest the normal angle `beta`: [`best_point_line`]'s
/// search confined to `beta ± half_width`.
pub fn point_line_near(motion: &Motion, beta: f64, half_width: f64) -> Result<LineConstraint> {
    check_scale(motion)?;
    let beta = golden_section(
        |b| point_fit(motion, b).1,
        beta - half_width,
        beta + half_width,
    );
    let (x, _) = point_fit(motion, beta);
    Ok(LineConstraint::new(
        motion,
        Line::new(beta, x.z),
        TangentCurve::Point { point: [x.x, x.y] },
    ))
}

/// For the body-line normal angle `beta`: the least-squares `(px, py, l)` of a line through
/// a fixed point, and its sum of squared distances. Minimum-norm when the motion does not
/// determine the point (a pure translation).
fn point_fit(motion: &Motion, beta: f64) -> (Vector3<f64>, f64) {
    let rows: Vec<(Vector3<f64>, f64)> = motion
        .poses()
        .iter()
        .map(|pose| {
            let g = beta + pose.theta;
            let n = Vector2::new(g.cos(), g.sin());
            (Vector3::new(n.x, n.y, -1.0), n.x * pose.x + n.y * pose.y)
        })
        .collect();
    linear_least_squares(&rows)
}

/// The line constraint refined from `line` tangent to `seed` (a circle or an ellipse) by
/// Levenberg–Marquardt on the exact tangency gaps `σ (o_i − n_i·c) − h(n_i)` (see
/// [`TangentCurve::distance`]; `σ` is the side the curve starts on) over the body line and
/// the ellipse's centre, semi-axes and angle (a circle seed is refined as an ellipse).
/// [`crate::error::Error::InvalidOption`] for a point seed ([`best_point_line`] solves those).
pub fn tangent_line_from(
    motion: &Motion,
    line: Line,
    seed: &TangentCurve,
) -> Result<LineConstraint> {
    check_scale(motion)?;
    let poses = motion.poses();
    let c = seed.center();
    let (axes, angle) = match *seed {
        TangentCurve::Point { .. } => {
            return Err(crate::error::Error::InvalidOption(
                "a line through a point is refined by best_point_line, not as a tangent".into(),
            ))
        }
        TangentCurve::Circle { radius, .. } => ([radius, radius], 0.0),
        TangentCurve::Ellipse {
            semi_axes, angle, ..
        } => (semi_axes, angle),
        TangentCurve::Hyperbola { .. } | TangentCurve::Parabola { .. } => {
            return Err(crate::error::Error::InvalidOption(
                "a hyperbola or parabola seed is refined by lines::conic::refine".into(),
            ))
        }
    };
    let side = {
        let first = line.transformed(&poses[0]);
        if first.distance_to(c) >= 0.0 {
            -1.0
        } else {
            1.0
        }
    };
    let gaps = |x: &SVector<f64, 7>| -> Vec<f64> {
        let curve = ellipse(x);
        let centre = curve.center();
        poses
            .iter()
            .map(|p| {
                let placed = Line::new(x[0], x[1]).transformed(p);
                side * -placed.distance_to(centre) - curve.support(placed.beta)
            })
            .collect()
    };
    let x0 = SVector::<f64, 7>::from([line.beta, line.l, c.x, c.y, axes[0], axes[1], angle]);
    // Restarted while it still gains: a line that rocks through a small angle touches a
    // short arc, and the fit creeps along a shallow valley of near-solutions.
    let x = minimize_restarted(x0, &gaps, RESTARTS);
    Ok(LineConstraint::new(
        motion,
        Line::new(x[0], x[1]),
        ellipse(&x),
    ))
}

/// The body line of normal angle `beta` whose envelope is most nearly an ellipse, searched
/// over the offsets `[l0, l1]`: each offset's envelope (eqs. 10.8–10.9) gets a direct
/// ellipse fit, measured by its exact tangency error, on a grid of 61 offsets;
/// the best few are refined by golden section and then by [`tangent_line_from`]. The
/// envelope of a line that stays tangent to an ellipse is an arc of it, which the direct
/// fit recovers exactly, while its parallels' envelopes (offset curves) are not ellipses:
/// this finds the right offset even when the line rocks through a small angle and many
/// ellipses nearly fit the short arc it touches. Envelope points where the line barely
/// turns (within 5% of its fastest turning) are left out of the fits: there the contact
/// point is a ratio of small rates. `None` when no offset's envelope fits an ellipse.
pub fn ellipse_line_at(motion: &Motion, beta: f64, offsets: [f64; 2]) -> Option<LineConstraint> {
    let fit = |l: f64| -> Option<LineConstraint> {
        let line = Line::new(beta, l);
        let points = turning_envelope(motion, line)?;
        let (center, semi_axes, angle) = algebraic_ellipse(&points)?;
        let fixed = TangentCurve::Ellipse {
            center: [center.x, center.y],
            semi_axes,
            angle,
        };
        let c = LineConstraint::new(motion, line, fixed);
        c.error.is_finite().then_some(c)
    };
    let cost = |l: f64| fit(l).map_or(f64::INFINITY, |c| c.error);
    let step = (offsets[1] - offsets[0]) / (OFFSETS - 1) as f64;
    let grid: Vec<f64> = (0..OFFSETS)
        .map(|k| cost(offsets[0] + step * k as f64))
        .collect();
    let mut minima: Vec<(f64, usize)> = (0..OFFSETS)
        .filter(|&k| {
            grid[k].is_finite()
                && (k == 0 || grid[k] <= grid[k - 1])
                && (k + 1 == OFFSETS || grid[k] <= grid[k + 1])
        })
        .map(|k| (grid[k], k))
        .collect();
    minima.sort_by(|a, b| a.0.total_cmp(&b.0));
    minima
        .iter()
        .take(OFFSET_MINIMA)
        .filter_map(|&(_, k)| {
            let centre = offsets[0] + step * k as f64;
            let l = golden_section(cost, centre - step, centre + step);
            let seed = fit(l)?;
            let refined = tangent_line_from(motion, seed.line(), &seed.fixed).ok()?;
            Some(if refined.error < seed.error {
                refined
            } else {
                seed
            })
        })
        .min_by(|a, b| a.error.total_cmp(&b.error))
}

/// Offsets scanned by [`ellipse_line_at`], and local minima refined.
const OFFSETS: usize = 61;
const OFFSET_MINIMA: usize = 3;

/// The envelope points of `line` where it turns at least 5% as fast as its fastest.
fn turning_envelope(motion: &Motion, line: Line) -> Option<Vec<crate::kinematics::geom::Point>> {
    let thetas: Vec<f64> = motion.poses().iter().map(|p| p.theta).collect();
    let n = thetas.len();
    let rate: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = if motion.is_closed() {
                ((i + n - 1) % n, (i + 1) % n)
            } else {
                (i.saturating_sub(1), (i + 1).min(n - 1))
            };
            crate::kinematics::motion::angle_difference(thetas[b], thetas[a]).abs()
        })
        .collect();
    let fastest = rate.iter().cloned().fold(0.0, f64::max);
    let points: Vec<crate::kinematics::geom::Point> = motion
        .envelope(line)
        .into_iter()
        .zip(&rate)
        .filter(|(_, r)| **r >= 0.05 * fastest)
        .filter_map(|(p, _)| p)
        .collect();
    (points.len() >= 6).then_some(points)
}

/// The ellipse of the unknowns `[β, l, cx, cy, a, b, angle]`, axes ordered `a >= b`.
fn ellipse(x: &SVector<f64, 7>) -> TangentCurve {
    let (a, b) = (x[4].abs(), x[5].abs());
    let (semi_axes, angle) = if a >= b {
        ([a, b], x[6])
    } else {
        ([b, a], x[6] + std::f64::consts::FRAC_PI_2)
    };
    TangentCurve::Ellipse {
        center: [x[2], x[3]],
        semi_axes,
        angle: angle.rem_euclid(std::f64::consts::PI),
    }
}

/// Residuals and their central-difference gradients.
/// Levenberg–Marquardt on `gaps` from `x0`, restarted (at most `restarts` times) while a
/// restart still lowers the cost by a tenth.
pub(crate) fn minimize_restarted<const N: usize>(
    x0: SVector<f64, N>,
    gaps: &impl Fn(&SVector<f64, N>) -> Vec<f64>,
    restarts: usize,
) -> SVector<f64, N> {
    let f = |x: &SVector<f64, N>| numeric_jacobian(x, gaps);
    let (mut x, mut cost) = levenberg_marquardt(x0, f);
    for _ in 0..restarts {
        let (y, c) = levenberg_marquardt(x, f);
        let gain = c < 0.9 * cost;
        if c < cost {
            (x, cost) = (y, c);
        }
        if !gain {
            break;
        }
    }
    x
}

pub(crate) fn numeric_jacobian<const N: usize>(
    x: &SVector<f64, N>,
    f: &impl Fn(&SVector<f64, N>) -> Vec<f64>,
) -> (Vec<f64>, Vec<SVector<f64, N>>) {
    let r = f(x);
    let mut jac = vec![SVector::<f64, N>::zeros(); r.len()];
    for k in 0..N {
        let h = 1e-7 * (1.0 + x[k].abs());
        let (mut up, mut down) = (*x, *x);
        up[k] += h;
        down[k] -= h;
        let (ru, rd) = (f(&up), f(&down));
        for (row, (u, d)) in jac.iter_mut().zip(ru.iter().zip(&rd)) {
            row[k] = (u - d) / (2.0 * h);
        }
    }
    (r, jac)
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::{crank_and_tangent, rebased, rebased_line};
    use super::*;
    use crate::kinematics::geom::{Point, Pose};

    /// Whether two body lines are the same, either way round.
    fn same_line(a: [f64; 3], b: Line, tol: f64) -> bool {
        let b = super::super::body_line(b);
        let d = |s: f64| (0..3).map(|k| (a[k] - s * b[k]).abs()).fold(0.0, f64::max);
        d(1.0).min(d(-1.0)) < tol
    }

    #[test]
    fn inverted_slider_crank_pivot_is_found_in_closed_form() {
        let frame = Pose::new(0.4, 1.1, -0.8);
        let (line, pivot) = (Line::new(0.3, 0.2), [4.0, 1.0]);
        let motion = crank_and_tangent(
            Point::new(0.5, -0.5),
            1.0,
            Point::origin(),
            line,
            &TangentCurve::Point { point: pivot },
            1.0,
            60,
        )
        .unwrap();
        let motion = rebased(&motion, &frame).unwrap();
        let found = best_point_line(&motion).unwrap();
        assert!(found.error < 1e-9, "{found:?}");
        assert!(
            same_line(found.body_line, rebased_line(line, &frame), 1e-7),
            "{found:?}"
        );
        let p = found.fixed.center();
        assert!(
            (p - Point::new(pivot[0], pivot[1])).norm() < 1e-7,
            "{found:?}"
        );
    }

    #[test]
    fn ellipse_tangent_is_refined_from_a_rough_seed() {
        let (line, ellipse) = (
            Line::new(1.2, 0.0),
            TangentCurve::Ellipse {
                center: [5.0, 0.0],
                semi_axes: [1.2, 0.5],
                angle: 0.4,
            },
        );
        let motion = crank_and_tangent(
            Point::new(0.5, -0.5),
            1.0,
            Point::origin(),
            line,
            &ellipse,
            1.0,
            60,
        )
        .unwrap();
        let seed = TangentCurve::Ellipse {
            center: [5.2, 0.1],
            semi_axes: [1.1, 0.6],
            angle: 0.5,
        };
        let found = tangent_line_from(&motion, Line::new(1.25, 0.05), &seed).unwrap();
        assert!(found.error < 1e-9, "{found:?}");
        assert!(same_line(found.body_line, line, 1e-6), "{found:?}");
        let TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } = found.fixed
        else {
            panic!("{found:?}")
        };
        assert!(
            (center[0] - 5.0).abs() < 1e-6 && center[1].abs() < 1e-6,
            "{found:?}"
        );
        assert!((semi_axes[0] - 1.2).abs() < 1e-6 && (semi_axes[1] - 0.5).abs() < 1e-6);
        assert!((angle - 0.4).abs() < 1e-6, "{angle}");
        assert!(
            tangent_line_from(&motion, line, &TangentCurve::Point { point: [0.0; 2] }).is_err()
        );
    }
}
