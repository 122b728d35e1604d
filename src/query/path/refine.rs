//! A path query's refinement: the best distinct candidates refined on the true
//! point-to-curve fit, in two rounds, ranked by it and near-duplicates merged (step 4 of
//! [`super`]).

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::Result;
use crate::kinematics::geom::{to_complex, Point};
use crate::library::mechanism::Mechanism;
use crate::mechanism::assembly::path_jumps;
use crate::mechanism::bounds::{figures, DesignBounds};
use crate::mechanism::fit::{fit_error, quick_fit_error, refine, refine_penalized, RefineOptions};

use super::candidates::{distinct_candidates, Candidate};
use super::{denormalize, Normalized, PathResult};
use crate::query::Criterion;

/// How many of the refined six-bars get the full refinement, at most (and the first of each
/// six-bar family).
const SIX_BARS_FULLY_REFINED: usize = 2;

/// How many of the refined candidates get the full refinement (the rest get a few steps).
pub(super) const FULLY_REFINED: usize = 3;

/// A sparse path's spline only approximates the curve between its points, so the retrieved
/// shapes are less sure: this many times the candidates are refined, and fully refined.
pub(super) const SPARSE_REFINEMENT_FACTOR: usize = 3;

/// The full refinement of a sparse path's best candidates: with few points each one's
/// residual weighs more, and the curve is followed more finely (the chord error of 256
/// samples is near the noise at a coupler curve's sharp turns) and for longer.
pub(super) const SPARSE_FULL_REFINEMENT: RefineOptions = RefineOptions {
    iterations: 120,
    samples: 512,
    ..FULL_REFINEMENT
};

/// The full refinement of a path's candidates. It stops once a step gains less than 1e-5
/// of the squared distances, a change of 5e-6 in the RMS fit: far below the fit errors
/// reported.
pub(super) const FULL_REFINEMENT: RefineOptions = RefineOptions {
    iterations: 40,
    samples: 256,
    stop_gain: 1e-5,
};

/// The design bounds in the normalized task's coordinates, and the task they apply over.
pub(super) struct Within<'a> {
    pub(super) bounds: DesignBounds,
    pub(super) task: &'a [Point],
    pub(super) closed: bool,
    /// The full refinement's options.
    pub(super) full: RefineOptions,
}

impl Within<'_> {
    /// The `wanted` best distinct candidates to refine; with bounds, those within them
    /// first, then the best of the rest, which the penalized refinement may bring inside.
    pub(super) fn chosen<'a>(
        &self,
        candidates: &'a [Candidate],
        wanted: usize,
    ) -> Vec<&'a Candidate> {
        if self.bounds.is_empty() {
            return distinct_candidates(candidates, wanted);
        }
        let (inside, outside): (Vec<&Candidate>, Vec<&Candidate>) =
            candidates.iter().partition(|c| self.admits(&c.mechanism));
        let mut chosen = distinct_candidates(inside, wanted);
        chosen.extend(distinct_candidates(outside, wanted / 2));
        chosen
    }

    pub(super) fn admits(&self, m: &Mechanism) -> bool {
        self.bounds.is_empty()
            || self
                .bounds
                .admits(m.type_name(), &figures(m, self.task, self.closed))
    }

    /// Refines `m` under the bounds' penalties, their weight raised tenfold per round.
    fn refine(&self, m: &Mechanism, options: &RefineOptions) -> Mechanism {
        if self.bounds.is_empty() {
            return refine(self.task, m, options);
        }
        let round = RefineOptions {
            iterations: options.iterations.div_ceil(3),
            ..*options
        };
        [1.0, 10.0, 100.0].iter().fold(m.clone(), |m, &weight| {
            let penalties =
                |m: &Mechanism| self.bounds.penalties(m, self.task, self.closed, weight);
            refine_penalized(self.task, &m, &round, &penalties)
        })
    }
}

/// A few iterations for every choice, then the full refinement for the best `fully`
/// overall and the best of each other family; best quick fit first within each round.
pub(super) fn refine_in_two_rounds(
    within: &Within<'_>,
    chosen: Vec<Candidate>,
    fully: usize,
) -> Result<Vec<(Candidate, Mechanism, f64)>> {
    let first = RefineOptions {
        iterations: 6,
        ..FULL_REFINEMENT
    };
    let refined = refine_all(
        within,
        chosen
            .into_iter()
            .map(|c| {
                let m = c.mechanism.clone();
                (c, m)
            })
            .collect(),
        first,
    )?;
    let mut best = Vec::new();
    let mut rest = Vec::new();
    let leader = refined.first().map_or(f64::INFINITY, |r| r.2);
    // Six-bars are counted apart: they never take a simpler mechanism's full refinement.
    let (mut six_bars, mut others) = (0, 0);
    for (c, m, e) in refined.into_iter() {
        let six_bar = c.entry.family.six_bar().is_some();
        let count = if six_bar { &mut six_bars } else { &mut others };
        let i = *count;
        *count += 1;
        let fully = if six_bar {
            SIX_BARS_FULLY_REFINED
        } else {
            fully
        };
        // Families far behind after the first steps are not worth the full refinement.
        let first_of_family = e < 10.0 * leader
            && !best
                .iter()
                .any(|(k, _, _): &(Candidate, Mechanism, f64)| k.entry.family == c.entry.family);
        if i < fully || first_of_family {
            best.push((c, m, e));
        } else {
            rest.push((c, m, e));
        }
    }
    let mut refined = rest;
    let best: Vec<_> = best.into_iter().map(|(c, m, _)| (c, m)).collect();
    refined.extend(refine_all(within, best, within.full)?);
    Ok(refined)
}

/// The full refinement of a path query started at `mechanism`, placed in the task's own
/// coordinates (the explorer's "refine from here"): the task normalized as the query
/// normalizes it, the mechanism refined there and placed back, with its honest fit
/// (DESIGN `fit_error`). The refinement keeps a four-bar's circuit.
pub fn refine_placed(points: &[Point], mechanism: &Mechanism) -> Result<(Mechanism, f64)> {
    let task = super::normalize(points);
    let inverse = Complex64::new(1.0 / task.scale, 0.0);
    let start = mechanism.transformed(inverse, -task.center * inverse)?;
    let options = if points.len() < crate::shape::spline::SPARSE_PATH_POINTS {
        SPARSE_FULL_REFINEMENT
    } else {
        FULL_REFINEMENT
    };
    let refined = denormalize(&task, &refine(&task.points, &start, &options))?;
    let error = fit_error(points, &refined);
    Ok((refined, error))
}

/// The [`Criterion`] a path's mechanism is ranked by: its fit error `error` (the RMS of its
/// `points` residuals over the task's size) against its curve's dimensions
/// ([`path_dimensions`]).
pub(super) fn ranking_criterion(
    m: &Mechanism,
    error: f64,
    points: usize,
    closed: bool,
) -> Criterion {
    Criterion::bic(error, points, path_dimensions(m, closed))
}

/// The dimensions of a mechanism's curve fitted to a path: a crank's or rocker's circle 3, a
/// slider's line 2, a trammel's ellipse 5, a conic generator's parabola 4 (vertex, axis,
/// scale) or hyperbola 5 (and its shape), a four-bar 9, a six-bar 15. A closed path is best traced by a
/// mechanism that goes round: one whose curve is open (a rocker, a slider, a conic arc, a
/// four-bar's open branch) counts the two ends of its stroke too, where it must turn back.
pub fn path_dimensions(m: &Mechanism, closed: bool) -> usize {
    use crate::library::mechanism::Conic;
    let curve = match m {
        Mechanism::Crank { .. } | Mechanism::Rocker { .. } => 3,
        Mechanism::Slider { .. } => 2,
        Mechanism::Trammel { .. } => 5,
        Mechanism::ConicGenerator { conic, .. } => match conic {
            Conic::Parabola { .. } => 4,
            Conic::Hyperbola { .. } => 5,
        },
        Mechanism::FourBar { .. } => 9,
        // The base four-bar's nine, the dyad's anchor (two), its two links and the traced
        // point on its link (two).
        Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => SIX_BAR_DIMENSIONS,
    };
    let open = matches!(m.curve(3), Some((_, false)));
    curve + if closed && open { 2 } else { 0 }
}

/// The dimensions of a six-bar's curve ([`path_dimensions`]).
pub const SIX_BAR_DIMENSIONS: usize = 15;

/// The `results` best of the refined, by `ranking`, leaving out near-duplicates: those
/// whose curve the task's points follow in order first ([`jumps`] zero), then the rest
/// (at most as many again are checked).
pub(super) fn best_distinct(
    refined: Vec<(Candidate, Mechanism, f64)>,
    results: usize,
    ranking: &impl Fn(&Mechanism, f64) -> Criterion,
    points: &[Point],
    closed: bool,
) -> Vec<Kept> {
    let mut ranked: Vec<(Candidate, Mechanism, f64)> =
        refined.into_iter().filter(|r| r.2.is_finite()).collect();
    ranked.sort_by(|a, b| {
        ranking(&a.1, a.2)
            .value
            .total_cmp(&ranking(&b.1, b.2).value)
    });
    let (mut followed, mut jumped): (Vec<Kept>, Vec<Kept>) = (Vec::new(), Vec::new());
    for (candidate, mechanism, error) in ranked {
        if followed.len() == results || followed.len() + jumped.len() == 2 * results {
            break;
        }
        if followed
            .iter()
            .chain(&jumped)
            .any(|k| same_solution(&k.1, &mechanism, 0.005))
        {
            continue;
        }
        let n = jumps(points, closed, &mechanism, error);
        let kept = if n == 0 { &mut followed } else { &mut jumped };
        kept.push((candidate, mechanism, n));
    }
    followed.extend(jumped);
    followed.truncate(results);
    followed
}

/// A kept candidate: its refined mechanism and its [`jumps`].
pub(super) type Kept = (Candidate, Mechanism, usize);

/// How many times the task's `points` jump along the curve of `m` (fit `error`, over their
/// RMS radius) between consecutive points ([`path_jumps`]). Zero for the mechanisms whose
/// curve has no two passes near each other (a crank's circle, a rocker's arc, a slider's
/// line, a conic generator's arc); an ellipse cannot cross itself, a coupler curve can.
pub(super) fn jumps(points: &[Point], closed: bool, m: &Mechanism, error: f64) -> usize {
    let crosses = match m {
        Mechanism::Trammel { .. } => false,
        Mechanism::FourBar { .. } | Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
            true
        }
        _ => return 0,
    };
    let Some(curve) = m.fit_curve() else {
        return 0;
    };
    let rms = error * crate::shape::curve::rms_radius(points);
    path_jumps(points, closed, &curve, crosses, rms)
}

/// The kept mechanisms in the task's own coordinates, ranked by their honest fit there, and
/// how many could not be placed there.
pub(super) fn placed_results(
    points: &[Point],
    task: &Normalized,
    kept: Vec<Kept>,
    ranking: &impl Fn(&Mechanism, f64) -> Criterion,
    bounds: &DesignBounds,
    closed: bool,
) -> Result<(Vec<PathResult>, usize)> {
    let wanted = kept.len();
    let results: Vec<Option<PathResult>> = kept
        .into_par_iter()
        .map(|kept| {
            crate::cancel::check()?;
            Ok(placed_result(points, task, kept, bounds, closed))
        })
        .collect::<Result<_>>()?;
    let mut results: Vec<PathResult> = results.into_iter().flatten().collect();
    let unplaced = wanted - results.len();
    for r in results.iter_mut() {
        r.criterion = ranking(&r.mechanism, r.fit_error);
    }
    results.sort_by(|a, b| {
        (!a.passed)
            .cmp(&!b.passed)
            .then(a.criterion.value.total_cmp(&b.criterion.value))
    });
    for (i, r) in results.iter_mut().enumerate() {
        r.rank = i + 1;
    }
    Ok((results, unplaced))
}

/// A kept mechanism in the task's own coordinates with its honest fit there; `None` when it
/// cannot be placed there or is outside the designer's bounds.
fn placed_result(
    points: &[Point],
    task: &Normalized,
    (candidate, mechanism, jumps): Kept,
    bounds: &DesignBounds,
    closed: bool,
) -> Option<PathResult> {
    {
        {
            let placed = denormalize(task, &mechanism).ok()?;
            let fit_error = fit_error(points, &placed);
            let design = figures(&placed, points, closed);
            // Checked again where the designer stated them.
            if !bounds.admits(placed.type_name(), &design) {
                return None;
            }
            fit_error.is_finite().then(|| PathResult {
                design,
                passed: jumps == 0,
                jumps,
                // Set by the ranking.
                criterion: Criterion::bic(fit_error, points.len(), 0),
                rank: 0,
                family: candidate.entry.family.name(),
                shape_error: candidate.shape_error,
                fit_error,
                // A cognate traces the same curve with other links: listed if it too is
                // within the bounds.
                cognates: placed
                    .cognates()
                    .map(Vec::from)
                    .unwrap_or_default()
                    .into_iter()
                    .filter(|c| {
                        bounds.is_empty()
                            || bounds.admits(c.type_name(), &figures(c, points, closed))
                    })
                    .collect(),
                mechanism: placed,
                library_entry: candidate.entry.id,
            })
        }
    }
}

/// Refines each chosen candidate's mechanism by `options`; best fit first.
fn refine_all(
    within: &Within<'_>,
    chosen: Vec<(Candidate, Mechanism)>,
    options: RefineOptions,
) -> Result<Vec<(Candidate, Mechanism, f64)>> {
    let points = within.task;
    let out: Vec<(Candidate, Mechanism, f64)> = chosen
        .into_par_iter()
        .map(|(c, m)| {
            crate::cancel::check()?;
            let m = within.refine(&m, &options);
            let e = quick_fit_error(points, &m, 512);
            Ok((c, m, e))
        })
        .collect::<Result<_>>()?;
    // Within the bounds first: the full refinement goes to what can be answered.
    let mut keyed: Vec<_> = out.into_iter().map(|r| (!within.admits(&r.1), r)).collect();
    keyed.sort_by(|(a, ra), (b, rb)| a.cmp(b).then(ra.2.total_cmp(&rb.2)));
    Ok(keyed.into_iter().map(|(_, r)| r).collect())
}

/// Whether two mechanisms (of a unit-size task) are the same solution to within `tol`:
/// equal dimensions, and for four-bars the same fixed-pivot triangle `A0, B0, C0`, which a
/// linkage shares with its cognates and with itself driven from the other pivot.
pub(super) fn same_solution(a: &Mechanism, b: &Mechanism, tol: f64) -> bool {
    if a.type_name() != b.type_name() {
        return false;
    }
    if let (Some(ta), Some(tb)) = (pivot_triangle(a), pivot_triangle(b)) {
        const ORDERS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        return ORDERS
            .iter()
            .any(|o| (0..3).all(|i| (ta[i] - tb[o[i]]).norm() <= tol));
    }
    let (pa, pb) = (
        crate::mechanism::fit::params(a),
        crate::mechanism::fit::params(b),
    );
    pa.len() == pb.len() && pa.iter().zip(&pb).all(|(x, y)| (x - y).abs() <= tol)
}

/// A four-bar's fixed pivots `A0`, `B0` and its cognates' third pivot
/// `C0 = A0 + zeta (B0 - A0)`, `zeta = (u + jv) / coupler`.
fn pivot_triangle(m: &Mechanism) -> Option<[Complex64; 3]> {
    let Mechanism::FourBar { linkage: l, .. } = m else {
        return None;
    };
    let (a0, b0) = (to_complex(l.ground[0]), to_complex(l.ground[1]));
    let zeta = Complex64::new(l.coupler_point[0], l.coupler_point[1]) / l.coupler;
    Some([a0, b0, a0 + zeta * (b0 - a0)])
}
