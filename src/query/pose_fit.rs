//! The maximum-likelihood slider-crank of a noisy motion: the mechanism's dimensions fitted
//! to the task poses themselves, not to its pins' trajectories one at a time.
//!
//! Each constraint of a pair is its own least-squares optimum over its body point's
//! positions (chapter 7.5), but those positions are not the measurements: the poses are,
//! and a pose's angle noise moves a body point in proportion to its distance from the frame
//! origin, the same angle error moving both pins at once. With Gaussian noise of standard
//! deviation `σ_x` on each origin coordinate and `σ_θ` on each angle, the likelihood of a
//! 1-dof mechanism is that of its nearest reachable pose to each task pose, one input `φ_i`
//! per pose. Maximizing it is the errors-in-variables (orthogonal distance) regression of
//! Boggs, Byrd and Schnabel (1987, "A stable and efficient algorithm for nonlinear
//! orthogonal distance regression", SIAM J. Sci. Stat. Comput. 8), with residuals
//!
//! `(x(φ_i) − x_i) / σ_x,  (y(φ_i) − y_i) / σ_x,  (θ(φ_i) − θ_i) / σ_θ`.
//!
//! The noise we expect of measured poses is a fraction of the motion size `s` on the
//! coordinates and the same fraction in radians on the angles (`σ_x = σ_θ s`, the
//! benchmark's 0.3% and 0.003 rad), so the angle errors are weighted by `s`. Each input
//! `φ_i` is eliminated by a 1-D Gauss–Newton search from the crank angle of the task's own
//! crank pin, and the dimensions are fitted by Levenberg–Marquardt on the projected
//! Jacobian `(I − g gᵀ / gᵀg) J` (`g = ∂r/∂φ_i`): variable projection (Golub and Pereyra
//! 1973, "The differentiation of pseudo-inverses and nonlinear least squares problems
//! whose variables separate", SIAM J. Numer. Anal. 10).
//!
//! The dimensions are the crank pivot, the crank, the two pins in the body and the slider
//! line (its normal angle and offset). Each task pose keeps the assembly branch the starting
//! mechanism puts it on.
//!
//! Four-bars are not refined: the same fit with a rocker for the slider moved the pivots of
//! the benchmark's noisy four-bars farther from the generating ones in 12 of 20 cases (its
//! Cramér–Rao spread of a long rocker's pivot reaches 4% of the motion size), so it is left
//! until measured over repeated noise.

use nalgebra::{SVector, Vector2, Vector3};

use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::{angle_difference, Motion};
use crate::query::assembly::{assemble, Assembled, Assembly, Constraint};
use crate::query::identify::least_squares::{levenberg_marquardt, line_constraint};
use crate::query::identify::{circle_or_arc, motion_scale, FixedCurve};

/// Steps of the 1-D search for each pose's input.
const INPUT_STEPS: usize = 12;

/// Relative step of the central differences.
const STEP: f64 = 1e-6;

/// The task in units of its motion size about its origins' centroid (`X' = (X − c) / s`),
/// so that the residuals are pose errors over `σ_x` up to one common factor.
struct Normalized {
    center: Vector2<f64>,
    scale: f64,
    poses: Vec<Pose>,
}

impl Normalized {
    fn of(motion: &Motion) -> Option<Normalized> {
        let scale = motion_scale(motion);
        let poses = motion.poses();
        if !(scale > 0.0 && scale.is_finite()) || poses.is_empty() {
            return None;
        }
        let center = poses
            .iter()
            .fold(Vector2::zeros(), |s, p| s + Vector2::new(p.x, p.y))
            / poses.len() as f64;
        let poses = poses
            .iter()
            .map(|p| Pose::new((p.x - center.x) / scale, (p.y - center.y) / scale, p.theta))
            .collect();
        Some(Normalized {
            center,
            scale,
            poses,
        })
    }

    fn fixed(&self, a: [f64; 2]) -> Vector2<f64> {
        (Vector2::new(a[0], a[1]) - self.center) / self.scale
    }

    fn unfixed(&self, a: Vector2<f64>) -> Point {
        Point::from(a * self.scale + self.center)
    }
}

/// The body pose the slider-crank `x` (`[a0x, a0y, r, bpx, bpy, bqx, bqy, γ, h]`: crank
/// pivot, crank, the pins in the body, the slider line `(cos γ, sin γ)·X = h`) takes at
/// input `phi` on the branch `sigma` (±1). The slider is clamped at its dead centre where
/// the input puts it out of reach.
fn placed(x: &[f64], phi: f64, sigma: f64) -> Pose {
    let p = Vector2::new(x[0], x[1]) + x[2] * Vector2::new(phi.cos(), phi.sin());
    let (bp, bq) = (Vector2::new(x[3], x[4]), Vector2::new(x[5], x[6]));
    let pq = bq - bp;
    let l = pq.norm();
    // The coupler's direction α from P toward Q.
    let (g, h) = (x[7], x[8]);
    let c = (h - (g.cos() * p.x + g.sin() * p.y)) / l;
    let alpha = g + sigma * c.clamp(-1.0, 1.0).acos();
    let theta = alpha - pq.y.atan2(pq.x);
    let (s, c) = theta.sin_cos();
    Pose::new(
        p.x - (c * bp.x - s * bp.y),
        p.y - (s * bp.x + c * bp.y),
        theta,
    )
}

/// The weighted pose error of the mechanism `x` at input `phi` against `target`.
fn pose_error(x: &[f64], phi: f64, sigma: f64, target: &Pose) -> Vector3<f64> {
    let at = placed(x, phi, sigma);
    Vector3::new(
        at.x - target.x,
        at.y - target.y,
        angle_difference(at.theta, target.theta),
    )
}

/// The input nearest `target` on branch `sigma`: Gauss–Newton in `φ` from the crank angle
/// of the target's own crank pin, each step halved until it lowers the error.
fn nearest_input(x: &[f64], sigma: f64, target: &Pose) -> f64 {
    let pin = target.apply(Point::new(x[3], x[4]));
    let mut phi = (pin.y - x[1]).atan2(pin.x - x[0]);
    let error = |phi: f64| pose_error(x, phi, sigma, target);
    let mut r = error(phi);
    for _ in 0..INPUT_STEPS {
        let g = (error(phi + STEP) - error(phi - STEP)) / (2.0 * STEP);
        let gg = g.norm_squared();
        if !gg.is_finite() || gg <= 1e-300 {
            break;
        }
        let mut step = -g.dot(&r) / gg;
        let mut moved = false;
        for _ in 0..20 {
            let r2 = error(phi + step);
            if r2.norm_squared() < r.norm_squared() {
                (phi, r, moved) = (phi + step, r2, true);
                break;
            }
            step *= 0.5;
        }
        if !moved || step.abs() < 1e-12 {
            break;
        }
    }
    phi
}

/// Each pose's residuals `r_i` at its nearest input, with the gradients of the projected
/// Jacobian.
fn residuals<const N: usize>(
    x: &SVector<f64, N>,
    task: &[(Pose, f64)],
) -> (Vec<f64>, Vec<SVector<f64, N>>) {
    let xs = x.as_slice();
    let mut out = (
        Vec::with_capacity(3 * task.len()),
        Vec::with_capacity(3 * task.len()),
    );
    let mut shifted = xs.to_vec();
    for (target, sigma) in task {
        let phi = nearest_input(xs, *sigma, target);
        let r = pose_error(xs, phi, *sigma, target);
        let g = (pose_error(xs, phi + STEP, *sigma, target)
            - pose_error(xs, phi - STEP, *sigma, target))
            / (2.0 * STEP);
        let gg = g.norm_squared();
        let mut jacobian = [SVector::<f64, N>::zeros(); 3];
        for k in 0..N {
            let h = STEP * (1.0 + xs[k].abs());
            shifted[k] = xs[k] + h;
            let up = pose_error(&shifted, phi, *sigma, target);
            shifted[k] = xs[k] - h;
            let down = pose_error(&shifted, phi, *sigma, target);
            shifted[k] = xs[k];
            let mut column = (up - down) / (2.0 * h);
            if gg > 1e-300 {
                column -= g * (g.dot(&column) / gg);
            }
            for (row, value) in jacobian.iter_mut().zip(column.iter()) {
                row[k] = *value;
            }
        }
        for (value, row) in r.iter().zip(jacobian) {
            out.0.push(*value);
            out.1.push(row);
        }
    }
    out
}

/// The sum of squared weighted pose errors of the mechanism `x` (each pose at its nearest
/// input).
fn cost(x: &[f64], task: &[(Pose, f64)]) -> f64 {
    task.iter()
        .map(|(target, sigma)| {
            let phi = nearest_input(x, *sigma, target);
            pose_error(x, phi, *sigma, target).norm_squared()
        })
        .sum()
}

/// The branch the slider-crank `x` puts the task pose `target` on: the side of the
/// coupler `P Q` from the slider line's normal.
fn branch(x: &[f64], target: &Pose) -> f64 {
    let (p, q) = (
        target.apply(Point::new(x[3], x[4])),
        target.apply(Point::new(x[5], x[6])),
    );
    let alpha = (q.y - p.y).atan2(q.x - p.x);
    if angle_difference(alpha, x[7]) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The slider-crank `assembly` with its dimensions refined by the maximum-likelihood fit
/// of its motion to the task poses (see the module docs); `None` for another mechanism,
/// when the fit degenerates or does not lower the pose errors, or when the refined
/// mechanism does not assemble on the task as well as the given one.
pub(crate) fn refine_slider_crank(motion: &Motion, assembly: &Assembly) -> Option<Assembly> {
    let [Constraint::Point(p), Constraint::Point(q)] = &assembly.constraints else {
        return None;
    };
    let (
        Assembled::SliderCrank { .. },
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
        FixedCurve::Line { point, direction },
    ) = (&assembly.mechanism, &p.fixed, &q.fixed)
    else {
        return None;
    };
    let task = Normalized::of(motion)?;
    let a0 = task.fixed(*center);
    let (bp, bq) = (
        Vector2::from(p.body_point) / task.scale,
        Vector2::from(q.body_point) / task.scale,
    );
    let gamma = direction[1].atan2(direction[0]) + std::f64::consts::FRAC_PI_2;
    let h = Vector2::new(gamma.cos(), gamma.sin()).dot(&task.fixed(*point));
    let x0 = SVector::<f64, 9>::from([
        a0.x,
        a0.y,
        radius / task.scale,
        bp.x,
        bp.y,
        bq.x,
        bq.y,
        gamma,
        h,
    ]);
    let x = fit(x0, &task)?;
    let scale = task.scale;
    let offset = x[8] * scale + Vector2::new(x[7].cos(), x[7].sin()).dot(&task.center);
    let pin = |i: usize| Point::new(x[i] * scale, x[i + 1] * scale);
    let mut driver = circle_or_arc(
        motion,
        pin(3),
        task.unfixed(Vector2::new(x[0], x[1])),
        x[2] * scale,
    );
    let mut slider = line_constraint(motion, pin(5), x[7], offset);
    driver.undetermined = p.undetermined;
    slider.undetermined = q.undetermined;
    if !(driver.error.is_finite() && slider.error.is_finite()) {
        return None;
    }
    let out = assemble(motion, &driver, &slider)?;
    let (old, new) = (&assembly.verification, &out.verification);
    let keeps = out.type_name == assembly.type_name
        && new.unassembled <= old.unassembled
        && new.branch_changes <= old.branch_changes
        && new.change_point == old.change_point;
    keeps.then_some(out)
}

/// The fitted slider-crank from `x0`, when every dimension is finite, the links are not
/// degenerate and the fit lowers the pose errors.
fn fit(x0: SVector<f64, 9>, task: &Normalized) -> Option<SVector<f64, 9>> {
    let sides: Vec<(Pose, f64)> = task
        .poses
        .iter()
        .map(|pose| (*pose, branch(x0.as_slice(), pose)))
        .collect();
    let before = cost(x0.as_slice(), &sides);
    let (x, after) = levenberg_marquardt(x0, |x| residuals(x, &sides));
    let links = x[2] > 0.0 && (Vector2::new(x[5], x[6]) - Vector2::new(x[3], x[4])).norm() > 0.0;
    (x.iter().all(|v| v.is_finite()) && links && after < before).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;
    use crate::query::identify::{circle_point_from, line_point_from};

    /// A slider-crank's motion (crank 1 about the origin, coupler 3, the slider on the line
    /// `y = 0.5`) with its body frame far from both pins: the pose angles' noise then moves
    /// the pins most, and the separate fits are off by up to 4.6% of the motion size.
    fn far_frame_slider_crank() -> (Vec<Pose>, [Point; 2]) {
        let (e, l) = (0.5, 3.0);
        let body = Pose::new(1.0, -3.5, 0.3);
        let poses = (0..100)
            .map(|i| {
                let phi = std::f64::consts::TAU * i as f64 / 100.0;
                let a = Point::new(phi.cos(), phi.sin());
                let bx = a.x + (l * l - (e - a.y).powi(2)).sqrt();
                Pose::new(a.x, a.y, (e - a.y).atan2(bx - a.x)).compose(&body)
            })
            .collect();
        let inv = body.inverse();
        (
            poses,
            [inv.apply(Point::origin()), inv.apply(Point::new(l, 0.0))],
        )
    }

    /// The benchmark's distance of a slider-crank from the generating one over the motion
    /// size `s`: crank pivot, slider direction (times `s`) and the slider point's offset
    /// from the line `y = 0.5`, the largest.
    fn distance(a: &Assembly, s: f64) -> f64 {
        let Assembled::SliderCrank {
            crank_pivot,
            slider_point,
            slider_direction,
            ..
        } = a.mechanism
        else {
            return f64::INFINITY;
        };
        let pivot = crank_pivot[0].hypot(crank_pivot[1]) / s;
        let direction =
            (slider_direction[1] / slider_direction[0].hypot(slider_direction[1])).abs();
        let offset = (slider_point[1] - 0.5).abs() / s;
        pivot.max(direction).max(offset)
    }

    #[test]
    fn the_pose_fit_brings_a_noisy_slider_crank_closer_to_the_generating_one() {
        let (clean, [bp, bq]) = far_frame_slider_crank();
        let s = motion_scale(&Motion::new(clean.clone(), true).unwrap());
        let mut rng = SplitMix64::new(15);
        let (mut separate, mut fitted) = (Vec::new(), Vec::new());
        for _ in 0..12 {
            let noisy = clean
                .iter()
                .map(|p| {
                    Pose::new(
                        p.x + 0.003 * s * rng.normal(),
                        p.y + 0.003 * s * rng.normal(),
                        p.theta + 0.003 * rng.normal(),
                    )
                })
                .collect();
            let motion = Motion::new(noisy, true).unwrap();
            let crank = circle_point_from(&motion, bp).unwrap();
            let slider = line_point_from(&motion, bq).unwrap();
            let assembly = assemble(&motion, &crank, &slider).unwrap();
            let refined = refine_slider_crank(&motion, &assembly).unwrap();
            assert_eq!(refined.type_name, "slider-crank");
            separate.push(distance(&assembly, s));
            fitted.push(distance(&refined, s));
        }
        // Over these 12 draws: RMS 2.2% separately, 1.7% fitted; 10 and 11 within 3%.
        let rms = |d: &[f64]| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        let within = |d: &[f64]| d.iter().filter(|x| **x <= 0.03).count();
        assert!(
            rms(&fitted) < 0.8 * rms(&separate),
            "{separate:.4?} {fitted:.4?}"
        );
        assert!(
            within(&fitted) > within(&separate),
            "{separate:.4?} {fitted:.4?}"
        );
    }
}
