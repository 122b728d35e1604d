//! A motion query's mechanisms (step 3 of [`super`]): pairs of distinct, separated
//! constraints assembled, verified on the task and ranked by their constraint errors, with
//! penalties for broken or loose answers (simpler mechanisms win near-ties).

use rayon::prelude::*;

use crate::error::Result;
use crate::identify::{parameters, PointConstraint};
use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;
use crate::lines::identify::Generator;
use crate::lines::LineConstraint;
use crate::mechanism::assembly::{
    assemble, assemble_conic_swivel, assemble_crank_conic, assemble_inverted, Assembled, Assembly,
    Constraint,
};
use crate::mechanism::defects::defects;
use crate::mechanism::pose_fit::{refine_slider_crank, spread};

/// Pins closer than this fraction of the motion size do not make a mechanism.
const PIN_SEPARATION: f64 = 0.05;

/// Constraints paired into mechanisms, best first.
const PAIRED: usize = 16;

/// Errors below this count as equal when ranking (the numerical floor).
const ERROR_FLOOR: f64 = 1e-7;

/// Each step of mechanism complexity multiplies the ranking error by this.
const COMPLEXITY_STEP: f64 = 2.0;

/// A mechanism that does not follow the task on one branch, or whose input cannot take it
/// through the poses in order, multiplies it by this.
const BROKEN: f64 = 10.0;

/// A task whose estimated noise exceeds this (of the motion size) is noisy.
const NOISY: f64 = 1e-4;

/// On a noisy task, one pose in this many may be out of a mechanism's reach.
const UNREACHED: usize = 25;

/// The catalogue's mechanisms from pairs of the best constraints, ranked.
pub(super) fn mechanisms(
    motion: &Motion,
    distinct: &[PointConstraint],
    lines: &[LineConstraint],
    scale: f64,
    noise: Option<f64>,
) -> Result<Vec<Assembly>> {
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
    // Ranked by the information criterion of the pair (`penalized_error`); each step of
    // complexity doubles it, and a mechanism that cannot follow the whole task on one branch
    // or through the poses in order counts ten times worse. Undetermined ones come last.
    let key = |a: &Assembly| {
        let broken = if follows(a, noisy, poses) {
            1.0
        } else {
            BROKEN
        };
        // Each constraint's curve parameters and its body point's two.
        let fitted = |c: &Constraint| (c.error(), parameters(c.family()) + 2);
        let criterion = penalized_error(
            [fitted(&a.constraints[0]), fitted(&a.constraints[1])],
            poses,
        );
        let key = criterion.max(ERROR_FLOOR)
            * COMPLEXITY_STEP.powi(a.mechanism.complexity() as i32)
            * broken;
        (a.undetermined, key)
    };
    // At equal keys (errors at the numerical floor) the pins farther apart win: a longer
    // coupler base is the better conditioned mechanism.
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
    assemblies.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(gap(a).total_cmp(&gap(b)))
    });
    // On a noisy task the slider-cranks get the dimensions of the maximum-likelihood fit of
    // their motion to the poses (`pose_fit`), in their ranks: the pair is chosen on the
    // evidence of its constraints fitted separately, and a refined constraint fits its own
    // pin's trajectory a little worse than that optimum, so ranking refined slider-cranks by
    // their constraints would put them below unrefined rivals. A refinement is kept only
    // when its defects are no worse. An exact task's constraints are exact already. Each
    // four-bar and slider-crank then reports how closely the poses fix its pivots.
    if noisy {
        let flaws = |a: &Assembly| {
            a.defects
                .as_ref()
                .map(|d| (d.order_defect, d.branch_defect))
        };
        assemblies.par_iter_mut().try_for_each(|a| {
            crate::cancel::check()?;
            if let Some(mut refined) = refine_slider_crank(motion, a) {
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
            if follows(a, noisy, poses) {
                a.spread = spread(motion, a);
            }
            Ok::<(), crate::error::Error>(())
        })?;
    }
    Ok(assemblies)
}

/// Whether the mechanism `a` follows the task of `poses` poses (`noisy` or not). With its
/// defects known (four-bars, slider-cranks), it does when some input takes it through the
/// poses in order on one branch: the branch changes `verify` counts with the crank driving
/// are toggles when the rocker drives. On a noisy task a pose near a dead centre may lie
/// just beyond the mechanism's reach: a few such poses are noise, not a broken mechanism.
pub(super) fn follows(a: &Assembly, noisy: bool, poses: usize) -> bool {
    let v = &a.verification;
    let assembles = v.unassembled == 0 || (noisy && v.unassembled * UNREACHED <= poses);
    match &a.defects {
        Some(d) => assembles && !v.change_point && !d.order_defect,
        None => assembles && v.branch_changes == 0 && !v.change_point,
    }
}

/// The error a pair of constraints is ranked by: each constraint's RMS error `e` (over the
/// motion size) penalized by its own Bayesian information criterion (Schwarz 1978) for its
/// `k` fitted parameters (its curve's and its body point's two) over its `n` residuals, one
/// a pose, and the two combined as their RMS. Each constraint has a noise level of its own
/// (the noise on the pose angles moves a body point in proportion to its distance from the
/// frame origin), so each is weighed against its own: under Gaussian noise `BIC = n ln(RSS /
/// n) + k ln n`, and comparing `BIC`s is comparing `e · n^(k / 2n)`. A parameter more must
/// lower a constraint's RMS error by the factor `n^(1/2n)` (2.3% at 100 poses), well beyond
/// the 0.5% one extra parameter gains by fitting noise, so a noisy slider's line beats the
/// long rocker's arc, large circle or ellipse that fits its noise a little better.
pub fn penalized_error(constraints: [(f64, usize); 2], poses: usize) -> f64 {
    let n = poses.max(1) as f64;
    let [a, b] = constraints.map(|(e, k)| e * n.powf(k as f64 / (2.0 * n)));
    (0.5 * (a * a + b * b)).sqrt()
}
