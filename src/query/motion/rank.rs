//! A motion query's mechanisms (step 3 of [`super`]): pairs of distinct, separated
//! constraints assembled, verified on the task, and ranked: every mechanism that passes its
//! verification ([`failures`]) above every one that fails, each group by its information
//! criterion ([`crate::query::Criterion`]) over its pose residuals.

use rayon::prelude::*;

use crate::error::Result;
use crate::identify::{parameters, PointConstraint};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::angle_difference;
use crate::kinematics::motion::Motion;
use crate::lines::identify::Generator;
use crate::lines::LineConstraint;
use crate::mechanism::assembly::{
    assemble, assemble_conic_swivel, assemble_crank_conic, assemble_inverted, reassembled,
    Assembled, Assembly, Constraint,
};
use crate::mechanism::defects::defects;
use crate::mechanism::pose_fit::{pose_residuals, refine, spread};
use crate::query::Criterion;

/// Pins closer than this fraction of the motion size do not make a mechanism.
const PIN_SEPARATION: f64 = 0.05;

/// Constraints paired into mechanisms, best first.
const PAIRED: usize = 16;

/// A task whose estimated noise exceeds this (of the motion size) is noisy.
const NOISY: f64 = 1e-4;

/// Six-bars fitted to a noisy task's poses, at most ([`mechanisms`]).
const FITTED_SIX_BARS: usize = 4;

/// On a noisy task, one pose in this many may be out of a mechanism's reach.
const UNREACHED: usize = 25;

/// How many times its constraints' errors a mechanism's body may deviate from the task
/// before the deviation counts as unexplained, over `sqrt(2 ln n)` for `n` poses (see
/// [`unexplained`]): a pin's distance from its curve moves the body at most this many times
/// as far while the transmission angle stays above 6° (`1 / sin 6° ≈ 10`).
const AMPLIFICATION: f64 = 10.0;

/// A mechanism of a motion query, verified and ranked.
pub(super) struct Ranked {
    /// The mechanism, its constraints and their verification.
    pub(super) assembly: Assembly,
    /// Why it fails its verification ([`failures`]); empty when it passes.
    pub(super) failures: Vec<&'static str>,
    /// Its information criterion over its pose residuals.
    pub(super) criterion: Criterion,
}

/// The catalogue's mechanisms from pairs of the best constraints, ranked.
pub(super) fn mechanisms(
    motion: &Motion,
    distinct: &[PointConstraint],
    lines: &[LineConstraint],
    scale: f64,
    noise: Option<f64>,
) -> Result<Vec<Ranked>> {
    // Pairs of the best distinct constraints.
    let paired = &distinct[..distinct.len().min(PAIRED)];
    let pairs: Vec<(usize, usize)> = (0..paired.len())
        .flat_map(|i| (i + 1..paired.len()).map(move |j| (i, j)))
        .collect();
    let mut assemblies: Vec<Assembly> = pairs
        .par_iter()
        .map(|&(i, j)| {
            crate::cancel::check()?;
            let (a, b) = (&paired[i], &paired[j]);
            let gap = (Point::new(a.body_point[0], a.body_point[1])
                - Point::new(b.body_point[0], b.body_point[1]))
            .norm();
            Ok((gap >= PIN_SEPARATION * scale)
                .then(|| assemble(motion, a, b))
                .flatten())
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();
    // Cranks and sliders with lines through fixed points (inverted slider-cranks,
    // slider-swivels) and cranks with conic tangents (crank-conic generators).
    let lines = &lines[..lines.len().min(PAIRED)];
    let with_lines: Vec<(usize, usize)> = (0..paired.len())
        .flat_map(|i| (0..lines.len()).map(move |j| (i, j)))
        .collect();
    assemblies.extend(
        with_lines
            .par_iter()
            .map(|&(i, j)| {
                crate::cancel::check()?;
                let (p, l) = (&paired[i], &lines[j]);
                Ok(assemble_inverted(motion, p, l).or_else(|| assemble_crank_conic(motion, p, l)))
            })
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten(),
    );
    // Two line constraints: a conic generator with a swivel block (chapter 10.6), in the
    // lines' rank order.
    let line_pairs: Vec<(usize, usize)> = (0..lines.len())
        .flat_map(|i| (i + 1..lines.len()).map(move |j| (i, j)))
        .collect();
    assemblies.extend(
        line_pairs
            .par_iter()
            .filter_map(|&(i, j)| assemble_conic_swivel(motion, &lines[i], &lines[j]))
            .collect::<Vec<_>>(),
    );
    for a in assemblies.iter_mut() {
        crate::cancel::check()?;
        a.defects = defects(motion, a);
    }
    let poses = motion.poses().len();
    let noisy = noise.is_some_and(|n| n > NOISY);
    // On a noisy task the four-bars, slider-cranks, trammels, geared 2Rs and six-bars get
    // the dimensions of the maximum-likelihood fit of their motion to the poses (`pose_fit`)
    // before they are ranked: the pair is found on the evidence of its constraints fitted
    // separately, and the refined mechanism explains the poses better, which is what the
    // criterion weighs. A six-bar's fit (16 dimensions) costs several four-bars': only the
    // `FITTED_SIX_BARS` six-bars of the best criteria before it are fitted. A refinement is
    // kept only when its defects are no worse. An exact task's constraints are exact
    // already.
    if noisy {
        let flaws = |a: &Assembly| {
            a.defects
                .as_ref()
                .map(|d| (d.order_defect, d.branch_defect))
        };
        let mut six_bars: Vec<(f64, usize)> = assemblies
            .par_iter()
            .enumerate()
            .filter(|(_, a)| matches!(a.mechanism, Assembled::SixBar { .. }))
            .map(|(i, a)| (pose_criterion(motion, a, scale).value, i))
            .collect();
        six_bars.sort_by(|a, b| a.0.total_cmp(&b.0));
        let unfitted: Vec<usize> = six_bars
            .iter()
            .skip(FITTED_SIX_BARS)
            .map(|(_, i)| *i)
            .collect();
        assemblies
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(i, a)| {
                crate::cancel::check()?;
                if unfitted.contains(&i) {
                    return Ok(());
                }
                if let Some(mut refined) = refine(motion, a) {
                    refined.defects = defects(motion, &refined);
                    let no_worse = match (flaws(&refined), flaws(a)) {
                        (Some((o, b)), Some((o0, b0))) => o <= o0 && b <= b0,
                        (None, None) => true,
                        _ => false,
                    };
                    if no_worse {
                        *a = refined;
                    }
                }
                Ok::<(), crate::error::Error>(())
            })?;
    }
    let mut ranked: Vec<Ranked> = assemblies
        .into_par_iter()
        .map(|assembly| {
            crate::cancel::check()?;
            let criterion = pose_criterion(motion, &assembly, scale);
            let failures = failures(&assembly, noisy, poses, noise);
            Ok(Ranked {
                assembly,
                failures,
                criterion,
            })
        })
        .collect::<Result<_>>()?;
    // On a noisy task, a mechanism whose pose residuals the task's pose noise does not
    // explain deviates too ([`pose_noise`], [`beyond_noise`]).
    if noisy {
        if let Some(sigma) = pose_noise(&ranked) {
            for r in ranked.iter_mut() {
                if beyond_noise(&r.criterion, sigma) && !r.failures.contains(&"deviation") {
                    let at = r
                        .failures
                        .iter()
                        .position(|f| *f == "undetermined")
                        .unwrap_or(r.failures.len());
                    r.failures.insert(at, "deviation");
                }
            }
        }
    }
    // At equal criteria (errors at the numerical floor, equal dimensions) the pins farther
    // apart win: a longer coupler base is the better conditioned mechanism.
    let gap = |a: &Assembly| match (&a.constraints, &a.mechanism) {
        ([Constraint::Point(p), Constraint::Point(q)], _) => {
            -(p.body_point[0] - q.body_point[0]).hypot(p.body_point[1] - q.body_point[1])
        }
        (
            _,
            Assembled::InvertedSliderCrank {
                crank_pivot,
                swivel,
                ..
            },
        ) => -(crank_pivot[0] - swivel[0]).hypot(crank_pivot[1] - swivel[1]),
        (
            _,
            Assembled::CrankConicGenerator {
                crank_pivot,
                generator: Generator::ConicGenerator { crank_pivot: c, .. },
                ..
            },
        ) => -(crank_pivot[0] - c[0]).hypot(crank_pivot[1] - c[1]),
        // Two line constraints keep the lines' order: exact ties go to the line nearest
        // the frame origin (see `lines::identify`).
        _ => 0.0,
    };
    // Passed first, then determined first (an undetermined mechanism fails, and ranks after
    // the determined ones that fail too), then by the criterion.
    let key = |r: &Ranked| {
        (
            !r.failures.is_empty(),
            r.assembly.undetermined,
            r.criterion.value,
        )
    };
    ranked.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0)
            .then(ka.1.cmp(&kb.1))
            .then(ka.2.total_cmp(&kb.2))
            .then(gap(&a.assembly).total_cmp(&gap(&b.assembly)))
    });
    // Each four-bar and slider-crank that follows a noisy task reports how closely the poses
    // fix its pivots.
    if noisy {
        ranked.par_iter_mut().try_for_each(|r| {
            crate::cancel::check()?;
            if follows(&r.assembly, noisy, poses) {
                r.assembly.spread = spread(motion, &r.assembly);
            }
            Ok::<(), crate::error::Error>(())
        })?;
    }
    Ok(ranked)
}

/// Whether the mechanism `a` follows the task of `poses` poses (`noisy` or not). With its
/// defects known (four-bars, slider-cranks), it does when some input takes it through the
/// poses in order on one branch: the branch changes `verify` counts with the crank driving
/// are toggles when the rocker drives. On a noisy task a pose near a dead centre may lie
/// just beyond the mechanism's reach: a few such poses are noise, not a broken mechanism.
pub(super) fn follows(a: &Assembly, noisy: bool, poses: usize) -> bool {
    following_failures(a, noisy, poses).is_empty()
}

/// The ways `a` fails to follow the task (see [`follows`]).
fn following_failures(a: &Assembly, noisy: bool, poses: usize) -> Vec<&'static str> {
    let v = &a.verification;
    let mut out = Vec::new();
    let reached = v.unassembled == 0 || (noisy && v.unassembled * UNREACHED <= poses);
    if !reached {
        out.push("unassembled");
    }
    match &a.defects {
        Some(d) if d.order_defect => out.push("order-defect"),
        Some(_) => {}
        None if v.branch_changes > 0 => out.push("branch-changes"),
        None => {}
    }
    if v.driver_jumps > 0 {
        out.push("driver-jumps");
    }
    if v.change_point {
        out.push("change-point");
    }
    out
}

/// Why the mechanism `a` fails its verification on a task of `poses` poses whose estimated
/// noise is `noise` (`noisy` when above [`NOISY`]); empty when it passes. In this order:
///
/// - `unassembled`: it cannot be assembled near some task pose (on a noisy task, near more
///   than one pose in [`UNREACHED`]);
/// - `order-defect` (four-bars, slider-cranks): no input, turning one way, takes it through
///   the poses in order on one branch;
/// - `branch-changes` (the others): it changes assembly branch between poses;
/// - `driver-jumps` (geared 2Rs, six-bars): its driver pin jumps along its ellipse or
///   coupler curve between poses (`assembly::driver_jumps`);
/// - `change-point`: it can switch branch where it folds;
/// - `deviation`: its body deviates from the task farther than its constraints' errors and
///   the noise explain ([`unexplained`]), or, on a noisy task, its pose residuals exceed
///   what the task's pose noise explains ([`beyond_noise`] at [`pose_noise`]; added by
///   [`mechanisms`], which sees every mechanism of the task);
/// - `undetermined`: a constraint of it has too few poses for its family's parameters, so
///   that following them is no evidence.
pub(super) fn failures(
    a: &Assembly,
    noisy: bool,
    poses: usize,
    noise: Option<f64>,
) -> Vec<&'static str> {
    let mut out = following_failures(a, noisy, poses);
    if unexplained(a, poses, noise) {
        out.push("deviation");
    }
    if a.undetermined {
        out.push("undetermined");
    }
    out
}

/// Whether the largest deviation of `a`'s body origin from the task (over the motion size,
/// `position_deviation`) exceeds `AMPLIFICATION · sqrt(2 ln n) · max(e, σ, floor)` for its
/// larger constraint error `e` and the task's noise `σ` over `n` poses: the largest of `n`
/// Gaussian residuals is within `sqrt(2 ln n)` times their RMS (3.0 at 100 poses), and a pin
/// off its curve by `e` moves the body at most [`AMPLIFICATION`] times as far on a mechanism
/// that transmits its input.
fn unexplained(a: &Assembly, poses: usize, noise: Option<f64>) -> bool {
    let n = poses.max(2) as f64;
    let explained = a
        .error
        .max(noise.unwrap_or(0.0))
        .max(crate::query::RESIDUAL_FLOOR);
    let deviation = a.verification.position_deviation;
    // A deviation that is not a number (no pose assembled) is unexplained too.
    let bound = AMPLIFICATION * (2.0 * n.ln()).sqrt() * explained;
    !matches!(
        deviation.partial_cmp(&bound),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

/// The task's pose noise as the mechanisms explain it: the smallest unbiased residual
/// standard deviation `e √(n / (n − k))` (`e` the RMS of the `n` pose residuals, `k` the
/// mechanism's dimensions; [`Criterion`]) among the determined mechanisms that follow the
/// task. `None` when none does, or none has spare residuals.
fn pose_noise(ranked: &[Ranked]) -> Option<f64> {
    ranked
        .iter()
        .filter(|r| !r.assembly.undetermined && r.failures.is_empty())
        .filter_map(|r| unbiased(&r.criterion))
        .min_by(f64::total_cmp)
}

/// The unbiased residual standard deviation of a criterion's fit (see [`pose_noise`]).
fn unbiased(c: &Criterion) -> Option<f64> {
    (c.residuals > c.dimensions && c.noise.is_finite())
        .then(|| c.noise * (c.residuals as f64 / (c.residuals - c.dimensions) as f64).sqrt())
}

/// One-sided standard normal quantile of the deviation test: a right mechanism fails it by
/// chance once in a thousand tasks.
const DEVIATION_Z: f64 = 3.09;

/// Whether the pose residuals of a fit (`c`) exceed what Gaussian pose noise of standard
/// deviation `sigma` explains: their sum of squares `n e²` beyond `sigma²` times the
/// `1 − 10⁻³` quantile of χ² with `n − k` degrees of freedom ([`chi_square_quantile`]).
/// At 100 poses (200 degrees of freedom) that is an RMS about 13% above `sigma`.
fn beyond_noise(c: &Criterion, sigma: f64) -> bool {
    if c.residuals <= c.dimensions {
        return false;
    }
    let dof = (c.residuals - c.dimensions) as f64;
    let sum = c.residuals as f64 * c.noise * c.noise;
    // A sum that is not a number (no pose reached) is beyond any noise.
    !matches!(
        sum.partial_cmp(&(sigma * sigma * chi_square_quantile(dof, DEVIATION_Z))),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

/// The quantile of χ² with `dof` degrees of freedom at the standard normal quantile `z`:
/// Wilson and Hilferty's cube-root approximation (1931, "The distribution of chi-square",
/// PNAS 17), within 0.1% of it beyond 30 degrees of freedom.
fn chi_square_quantile(dof: f64, z: f64) -> f64 {
    let v = 2.0 / (9.0 * dof);
    dof * (1.0 - v + z * v.sqrt()).powi(3)
}

/// The mechanism's fitted dimensions: each constraint's curve parameters and its body
/// point's (or body line's) two, less those that do not change its motion. An elliptical
/// trammel's motion is the Cardan motion, whose moving circle through its two pins is all
/// points that trace lines: either pin slides along that circle, to another line through
/// the lines' meeting point, and the motion stays the same (the trammel's motions are 6
/// dimensional, its parameters 8). Counted at 8 it would lose to the geared 2Rs that trace
/// the same motion with an ellipse for one line, on poses a trammel moves.
pub fn dimensions(a: &Assembly) -> usize {
    let count: usize = a
        .constraints
        .iter()
        .map(|c| parameters(c.family()) + 2)
        .sum();
    match a.mechanism {
        Assembled::EllipticalTrammel { .. } => count - 2,
        _ => count,
    }
}

/// The degrees of freedom a task pose leaves to the criterion: its three errors less the
/// input at which the mechanism comes nearest, fitted to it. Counted as three, the noise
/// estimated from the residuals' sum of squares `S` (`S / 3m` over `m` poses, where
/// `S ≈ 2m σ²`) is two thirds of the true one, and the likelihood ratio of two nested fits
/// `3m ln(S₀ / S₁)` half as large again as the χ² it should follow (the Neyman–Scott
/// problem of one nuisance parameter per observation; Neyman & Scott 1948,
/// Econometrica 16): a slider-crank then lost to the geared 2R nesting it, which fits two
/// dimensions more of noise, in 2.2% of noisy tasks rather than 0.5%.
pub const RESIDUALS_PER_POSE: usize = 2;

/// The [`Criterion`] of `a` over its pose residuals, three a task pose: the weighted
/// distance `(Δx / s, Δy / s, Δθ)` (`s` the motion size `scale`) from each task pose to the
/// mechanism's motion. For a four-bar, slider-crank, elliptical trammel, geared 2R or
/// six-bar (with a crank that turns fully) that is its nearest pose, the input searched (`pose_fit`); for the others the motion is
/// interpolated through the poses it takes near the task poses
/// ([`reassembled`]; `nearest_on_motion`), so that only the distance across the motion
/// counts, as in the maximum-likelihood fit (`pose_fit`), not the placement's slip along
/// it. A task pose it does not reach counts at the RMS of those it reaches (at most one in
/// `UNREACHED` on a mechanism that passes; one that fails ranks after those anyway).
pub fn pose_criterion(motion: &Motion, a: &Assembly, scale: f64) -> Criterion {
    let task = motion.poses();
    if let Some(r) = pose_residuals(motion, a) {
        let n = RESIDUALS_PER_POSE * r.len() / 3;
        let rms = (r.iter().map(|v| v * v).sum::<f64>() / n.max(1) as f64).sqrt();
        return Criterion::bic(rms, n, dimensions(a));
    }
    let at = reassembled(motion, a);
    let n = task.len();
    let closed = motion.is_closed();
    // The weighted offset of `p` from the task pose `t`, the angle unwrapped about `t`'s.
    let offset = |p: &Pose, t: &Pose| {
        [
            (p.x - t.x) / scale,
            (p.y - t.y) / scale,
            angle_difference(p.theta, t.theta),
        ]
    };
    let (mut sum, mut reached) = (0.0, 0usize);
    for (i, t) in task.iter().enumerate() {
        let Some(own) = &at[i] else { continue };
        let neighbour = |j: Option<usize>| {
            j.filter(|&j| j != i)
                .and_then(|j| at[j].as_ref())
                .map(|p| offset(p, t))
        };
        let before = neighbour((i > 0 || closed).then(|| (i + n - 1) % n));
        let after = neighbour((i + 1 < n || closed).then(|| (i + 1) % n));
        sum += nearest_on_motion(offset(own, t), before, after);
        reached += 1;
    }
    let rms = if reached > 0 {
        (sum / (RESIDUALS_PER_POSE * reached) as f64).sqrt()
    } else {
        f64::INFINITY
    };
    Criterion::bic(rms, RESIDUALS_PER_POSE * n, dimensions(a))
}

/// The smallest squared distance from the origin (the task pose) to the mechanism's motion
/// near the pose `own` it takes there, both as weighted offsets from the task pose: on the
/// parabola through `own` and its neighbours `before`, `after` (parametrized by chord
/// length, between the neighbours), or the segment to the one neighbour there is. A chord
/// alone would leave its sag, `h² κ / 8` at the middle of a step `h` — of the noise's size at
/// 100 poses — to the mechanisms whose placement slips along the motion.
fn nearest_on_motion(own: [f64; 3], before: Option<[f64; 3]>, after: Option<[f64; 3]>) -> f64 {
    let norm2 = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>();
    let gap = |a: [f64; 3], b: [f64; 3]| norm2([a[0] - b[0], a[1] - b[1], a[2] - b[2]]).sqrt();
    let mut best = norm2(own);
    // Points of the curve at parameters over `[lo, hi]`, sampled finely.
    let mut search = |at: &dyn Fn(f64) -> [f64; 3], lo: f64, hi: f64| {
        const SAMPLES: usize = 64;
        for k in 0..=SAMPLES {
            let u = lo + (hi - lo) * k as f64 / SAMPLES as f64;
            best = best.min(norm2(at(u)));
        }
    };
    match (before, after) {
        (Some(b), Some(a)) => {
            let (h0, h1) = (gap(own, b), gap(own, a));
            if h0 > 0.0 && h1 > 0.0 {
                // Lagrange's parabola through (−h0, b), (0, own), (h1, a).
                let at = |u: f64| {
                    let lb = u * (u - h1) / (h0 * (h0 + h1));
                    let lo = (u + h0) * (u - h1) / (-h0 * h1);
                    let la = (u + h0) * u / (h1 * (h0 + h1));
                    [0, 1, 2].map(|k| lb * b[k] + lo * own[k] + la * a[k])
                };
                search(&at, -h0, h1);
            }
        }
        (Some(other), None) | (None, Some(other)) => {
            let at = |u: f64| [0, 1, 2].map(|k| own[k] + u * (other[k] - own[k]));
            search(&at, 0.0, 1.0);
        }
        (None, None) => {}
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::constraints_near;
    use crate::numeric::rng::SplitMix64;

    /// Crank 1 about the origin, coupler 3, slider on the x-axis: the body frame at the crank
    /// pin, x toward the slider pin (3, 0); 100 poses over a turn with Gaussian noise of 0.3%
    /// of the crank on the origin and 0.003 rad on the angle.
    fn noisy_slider_crank(seed: u64) -> Motion {
        let mut rng = SplitMix64::new(seed);
        let poses = (0..100)
            .map(|i| {
                let phi = std::f64::consts::TAU * i as f64 / 100.0;
                let a = Point::new(phi.cos(), phi.sin());
                let b = Point::new(a.x + (9.0 - a.y * a.y).sqrt(), 0.0);
                let theta = (b.y - a.y).atan2(b.x - a.x);
                Pose::new(
                    a.x + 0.003 * rng.normal(),
                    a.y + 0.003 * rng.normal(),
                    theta + 0.003 * rng.normal(),
                )
            })
            .collect();
        Motion::new(poses, true).unwrap()
    }

    /// Wilson–Hilferty's χ² quantile is within 0.1% of the tabulated ones, and the deviation
    /// test lets a fit at the noise through and stops one 20% above it.
    #[test]
    fn pose_residuals_beyond_the_noise_are_a_deviation() {
        // χ² quantiles at 1 − 10⁻³ (z = 3.0902): 100 and 300 degrees of freedom.
        for (dof, table) in [(100.0, 149.449), (300.0, 381.425)] {
            let q = chi_square_quantile(dof, 3.0902);
            assert!((q / table - 1.0).abs() < 1e-3, "{dof}: {q} {table}");
        }
        let sigma = 3e-3;
        let fit = |rms: f64| Criterion::bic(rms, 200, 9);
        assert!(!beyond_noise(&fit(sigma), sigma));
        assert!(!beyond_noise(&fit(1.08 * sigma), sigma));
        assert!(beyond_noise(&fit(1.2 * sigma), sigma));
        assert!(beyond_noise(&fit(f64::NAN), sigma));
    }

    /// The distance to a circle through three of its points is found across the chord's sag.
    #[test]
    fn the_motion_between_its_poses_is_interpolated_past_the_chord() {
        // The unit circle about (0, −1) through (−sin h, cos h − 1), (0, 0), (sin h, ...):
        // the task pose (the origin) lies on it at (0, 0) shifted along by half a step.
        let h: f64 = 0.2;
        let c = [0.0, -1.0, 0.0];
        let on = |a: f64| [c[0] + a.sin(), c[1] + a.cos(), 0.0];
        let shift = |p: [f64; 3]| [p[0] - (0.5 * h).sin(), p[1] - ((0.5 * h).cos() - 1.0), 0.0];
        let (b, own, a) = (shift(on(-h)), shift(on(0.0)), shift(on(h)));
        let chord = {
            // The origin is the circle's point halfway from `own` to `a`: a chord leaves its
            // sag, the parabola a tenth of it.
            let m = [0.5 * (own[0] + a[0]), 0.5 * (own[1] + a[1])];
            m[0].hypot(m[1])
        };
        let found = nearest_on_motion(own, Some(b), Some(a)).sqrt();
        assert!(chord > 2e-3, "{chord}");
        assert!(found < 0.15 * chord, "{found} {chord}");
        assert!(
            (nearest_on_motion(own, None, None) - (own[0] * own[0] + own[1] * own[1])).abs()
                < 1e-15
        );
    }

    /// A slider-crank with 0.3% pose noise outranks the geared 2R made of its crank and an
    /// ellipse that fits its slider pin's noisy line a little better: the ellipse's three
    /// dimensions more do not explain the poses better by enough.
    #[test]
    fn a_noisy_slider_crank_outranks_the_geared_2r_that_fits_its_noise_a_little_better() {
        for seed in [15, 16, 17] {
            let motion = noisy_slider_crank(seed);
            let scale = crate::identify::motion_scale(&motion);
            let near = |p: Point, family: &str| {
                constraints_near(&motion, p)
                    .into_iter()
                    .find(|c| c.family == family || (family == "circle" && c.family == "arc"))
                    .unwrap_or_else(|| panic!("no {family} near {p:?}"))
            };
            let crank = near(Point::new(0.0, 0.0), "circle");
            let line = near(Point::new(3.0, 0.0), "line");
            let ellipse = near(Point::new(3.0, 0.0), "ellipse");
            // Fitted on its own, the ellipse follows the slider pin's noisy line closer.
            assert!(ellipse.error < line.error, "{seed}: {ellipse:?} {line:?}");
            let slider_crank = assemble(&motion, &crank, &line).unwrap();
            let geared = assemble(&motion, &ellipse, &crank).unwrap();
            assert_eq!(slider_crank.type_name, "slider-crank");
            assert_eq!(geared.type_name, "geared-2r");
            let (s, g) = (
                pose_criterion(&motion, &slider_crank, scale),
                pose_criterion(&motion, &geared, scale),
            );
            assert!(s.value < g.value, "{seed}: {s:?} {g:?}");
        }
    }
}
