//! Path queries: from a task path to ranked mechanisms with real dimensions, placed in the
//! task's coordinates.
//!
//! 1. The task is centred and scaled to unit RMS radius, resampled by arc length (open
//!    paths double traced) and described; a sparse task (fewer than
//!    [`SPARSE_PATH_POINTS`] points) by its interpolating spline
//!    ([`crate::shape::spline`]), not by the polygon of its points.
//! 2. The chosen descriptor's k-d tree gives candidates (the position descriptor is queried
//!    in both traversal directions: reversal swaps its harmonics `n` and `-n`).
//! 3. Each candidate's curve is regenerated and aligned exactly to the task on the complex
//!    coefficients ([`crate::shape::align`]): the alignment error ranks them, and the alignment
//!    places the candidate's mechanism on the task. All are ordered at a coarse resolution;
//!    the ones chosen for refinement are aligned again at the library's own.
//! 4. The best distinct candidates are refined on the true point-to-curve fit
//!    ([`crate::mechanism::fit::refine`]) and ranked by it; near-duplicates are merged.

use std::sync::Arc;
use std::time::Instant;

use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::{from_complex, to_complex, Point};
use crate::library::atlas::{Atlas, Directions, Entry};
use crate::library::family::FamilyKind;
use crate::library::mechanism::Mechanism;
use crate::limits::{task_size, within, MIN_PATH_POINTS, RESULTS};
use crate::mechanism::bounds::{figures, DesignBounds, DesignFigures};
use crate::mechanism::fit::{fit_error, quick_fit_error, refine, refine_penalized, RefineOptions};
use crate::numeric::fourier::Spectrum;
use crate::shape::align::{align, curve_spectrum, fit_to_points, AlignOptions};
use crate::shape::curve::Closure;
use crate::shape::curve::{rms_radius, Curve};
use crate::shape::descriptor::index_vector;
use crate::shape::descriptor::DescriptorKind;
use crate::shape::spline::{described_curve, SPARSE_PATH_POINTS};

/// Options of a path query.
#[derive(Clone, Debug)]
pub struct PathQueryOptions {
    /// Closed or open; detected from the points when `None`.
    pub closed: Option<bool>,
    /// Descriptor whose tree gives the candidates. Default position.
    pub descriptor: DescriptorKind,
    /// Results wanted. Default 5.
    pub results: usize,
    /// Nearest neighbours taken from the tree (per traversal direction). Default 300.
    pub candidates: usize,
    /// Candidates refined on the point-to-curve fit (at least `results`). Default 14.
    pub refined: usize,
    /// Design constraints every answer must satisfy.
    pub bounds: DesignBounds,
}

impl PathQueryOptions {
    /// Checks the documented ranges ([`crate::limits`]).
    pub fn validate(&self) -> Result<()> {
        within("-k", self.results, RESULTS)?;
        within("candidates", self.candidates, 1..=100_000)?;
        within("refined candidates", self.refined, 1..=*RESULTS.end())?;
        self.bounds.validate()
    }
}

impl Default for PathQueryOptions {
    fn default() -> Self {
        Self {
            closed: None,
            descriptor: DescriptorKind::Position,
            results: 5,
            candidates: 300,
            refined: 14,
            bounds: DesignBounds::default(),
        }
    }
}

/// The task as the report describes it.
#[derive(Clone, Debug, Serialize)]
pub struct TaskSummary {
    /// Always `path`.
    pub kind: &'static str,
    /// Points given.
    pub points: usize,
    /// Treated as closed.
    pub closed: bool,
    /// Whether closed/open was detected rather than given.
    pub closure_detected: bool,
}

/// The library a query ran against.
#[derive(Clone, Debug, Serialize)]
pub struct LibrarySummary {
    /// The file.
    pub file: String,
    /// Its entries.
    pub entries: usize,
}

/// One ranked answer.
#[derive(Clone, Debug, Serialize)]
pub struct PathResult {
    /// 1-based rank.
    pub rank: usize,
    /// The library family it came from.
    pub family: &'static str,
    /// Alignment error of the library curve before refinement (shape only).
    pub shape_error: f64,
    /// RMS distance from the task points to the mechanism's own curve over the task's RMS
    /// radius (DESIGN `fit_error`).
    pub fit_error: f64,
    /// The mechanism, in the task's coordinates.
    pub mechanism: Mechanism,
    /// For a four-bar: its two Roberts–Chebyshev cognates, tracing the same curve.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cognates: Vec<Mechanism>,
    /// The library entry it was seeded from.
    pub library_entry: u32,
    /// Its figures against the design bounds (whether or not any were given).
    pub design: DesignFigures,
}

/// A path query's answer (DESIGN JSON contract).
#[derive(Clone, Debug, Serialize)]
pub struct PathReport {
    /// The task.
    pub query: TaskSummary,
    /// Descriptor used for retrieval.
    pub descriptor: &'static str,
    /// The library.
    pub library: LibrarySummary,
    /// Wall time of the query (library already open), milliseconds.
    pub elapsed_ms: f64,
    /// Something the user should know (e.g. the path is a straight line).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Candidates left out because they could not be used: an unreadable library entry, a
    /// curve that cannot be regenerated, or a mechanism that cannot be placed on the task
    /// (e.g. pivots that coincide at the task's coordinates). Omitted when none.
    #[serde(skip_serializing_if = "is_zero")]
    pub skipped: usize,
    /// Ranked answers.
    pub results: Vec<PathResult>,
}

/// Nearest entries of each simple (non-four-bar) family always considered.
const SIMPLE_PER_FAMILY: usize = 3;

/// How many of the refined candidates get the full refinement (the rest get a few steps).
const FULLY_REFINED: usize = 3;

/// A sparse path's spline only approximates the curve between its points, so the retrieved
/// shapes are less sure: this many times the candidates are refined, and fully refined.
const SPARSE_REFINEMENT_FACTOR: usize = 3;

/// The full refinement of a sparse path's best candidates: with few points each one's
/// residual weighs more, and the curve is followed more finely (the chord error of 256
/// samples is near the noise at a coupler curve's sharp turns) and for longer.
const SPARSE_FULL_REFINEMENT: RefineOptions = RefineOptions {
    iterations: 120,
    samples: 512,
    ..FULL_REFINEMENT
};

/// The full refinement of a path's candidates. It stops once a step gains less than 1e-5
/// of the squared distances, a change of 5e-6 in the RMS fit: far below the fit errors
/// reported.
const FULL_REFINEMENT: RefineOptions = RefineOptions {
    iterations: 40,
    samples: 256,
    stop_gain: 1e-5,
};

/// How many of the best distinct four-bars describe a sparse loop anew.
const REDESCRIBED_FROM: usize = 2;

/// Closest-point steps placing each candidate's curve on a sparse path's points.
const SPARSE_PLACEMENT_STEPS: usize = 10;

/// Relative deviation from the best-fit line below which a path counts as straight.
pub const STRAIGHT_TOLERANCE: f64 = 1e-6;

/// The task normalized: `z -> (z - center) / scale`.
pub(super) struct Normalized {
    pub(super) center: Complex64,
    pub(super) scale: f64,
    pub(super) points: Vec<Point>,
}

pub(super) fn normalize(points: &[Point]) -> Normalized {
    let n = points.len() as f64;
    let center = points.iter().map(|p| to_complex(*p)).sum::<Complex64>() / n;
    let scale = rms_radius(points);
    let points = points
        .iter()
        .map(|p| from_complex((to_complex(*p) - center) / scale))
        .collect();
    Normalized {
        center,
        scale,
        points,
    }
}

/// Whether normalized points lie on one line: the smaller principal axis's RMS is tiny.
fn is_straight(points: &[Point]) -> bool {
    let n = points.len() as f64;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        sxx += p.x * p.x;
        sxy += p.x * p.y;
        syy += p.y * p.y;
    }
    let (a, b, c) = (sxx / n, sxy / n, syy / n);
    let minor = 0.5 * (a + c) - (0.25 * (a - c) * (a - c) + b * b).sqrt();
    minor.max(0.0).sqrt() < STRAIGHT_TOLERANCE
}

struct Candidate {
    entry: Entry,
    /// The spectrum, at the library's resolution, of the curve it was aligned to.
    described: Arc<Spectrum>,
    shape_error: f64,
    /// What candidates are ordered by: the shape error, or for a sparse path the RMS
    /// distance of its points to the candidate's curve placed on them.
    order: f64,
    mechanism: Mechanism,
}

/// The resolution of a candidate's alignment: arc-length samples of both curves, and the
/// input positions a four-bar's circuit is traced at (`None`: as the library stores it).
#[derive(Clone, Copy)]
struct Resolution {
    samples: usize,
    trace: Option<usize>,
}

/// Every candidate is ordered by an alignment at this resolution, and the ones chosen for
/// refinement aligned again at the library's own: an order needs the curves' shapes, not
/// their finest detail.
const ORDERING: Resolution = Resolution {
    samples: 64,
    trace: Some(64),
};

/// Answers a path query against an opened library.
pub fn query_path(
    atlas: &Atlas,
    points: &[Point],
    options: &PathQueryOptions,
) -> Result<PathReport> {
    let start = Instant::now();
    options.validate()?;
    task_size("points", points.len(), MIN_PATH_POINTS)?;
    let closure = Closure::of(points, options.closed);
    Curve::new(points.to_vec(), closure.closed)?;
    let task = normalize(points);
    let report = |results, note, skipped| PathReport {
        query: TaskSummary {
            kind: "path",
            points: points.len(),
            closed: closure.closed,
            closure_detected: closure.detected,
        },
        descriptor: options.descriptor.name(),
        library: LibrarySummary {
            file: atlas.path().display().to_string(),
            entries: atlas.info().entries,
        },
        elapsed_ms: start.elapsed().as_secs_f64() * 1e3,
        note,
        skipped,
        results,
    };
    let bounds = &options.bounds;
    if is_straight(&task.points) && bounds.allows_type("slider") {
        let note = "the points lie on a straight line: a slider realizes it, no four-bar is needed";
        return Ok(report(
            vec![slider_answer(atlas, points, &task, closure.closed)?],
            Some(note.to_string()),
            0,
        ));
    }
    let sparse = points.len() < SPARSE_PATH_POINTS;
    let description = described_curve(&task.points, closure.closed)?;
    let (candidates, mut unusable) = aligned_candidates(atlas, &task, &description, options)?;
    let within = Within {
        bounds: bounds.normalized(from_complex(task.center), task.scale),
        task: &task.points,
        closed: closure.closed,
        full: if sparse {
            SPARSE_FULL_REFINEMENT
        } else {
            FULL_REFINEMENT
        },
    };
    let factor = if sparse { SPARSE_REFINEMENT_FACTOR } else { 1 };
    let wanted = factor * options.refined.max(options.results);
    let samples = atlas.info().samples;
    let choose = |candidates| realigned(&task, within.chosen(candidates, wanted), samples);
    let mut refined = refine_in_two_rounds(&within, choose(&candidates), factor * FULLY_REFINED);
    // A sparse loop's spline guesses the curve across its gaps; the best four-bars found
    // trace curves through its points that are better guesses, and the library is asked
    // again with them, twice.
    let redescribe = |refined: &[(Candidate, Mechanism, f64)], previous: f64| {
        if sparse && closure.closed {
            redescribed(atlas, &task, refined, previous, options)
        } else {
            (Vec::new(), 0, previous)
        }
    };
    let (again, skipped, fit) = redescribe(&refined, f64::INFINITY);
    unusable += skipped;
    refined.extend(refine_in_two_rounds(
        &within,
        choose(&again),
        factor * FULLY_REFINED,
    ));
    let (third, skipped, _) = redescribe(&refined, fit);
    unusable += skipped;
    refined.extend(refine_in_two_rounds(
        &within,
        choose(&third),
        factor * FULLY_REFINED,
    ));
    let ranking = |m: &Mechanism, e: f64| ranking_error(m, e, closure.closed);
    let admitted = refined
        .into_iter()
        .filter(|(_, m, _)| within.admits(m))
        .collect();
    let kept = best_distinct(admitted, options.results, &ranking);
    let (results, unplaced) = placed_results(
        points,
        &task,
        kept,
        &ranking,
        &options.bounds,
        closure.closed,
    );
    let note =
        (!bounds.is_empty() && results.len() < options.results).then(|| match results.len() {
            0 => "no mechanism found within the design bounds".to_string(),
            n => format!("only {n} mechanisms found within the design bounds"),
        });
    Ok(report(results, note, unusable + unplaced))
}

/// The design bounds in the normalized task's coordinates, and the task they apply over.
struct Within<'a> {
    bounds: DesignBounds,
    task: &'a [Point],
    closed: bool,
    /// The full refinement's options.
    full: RefineOptions,
}

impl Within<'_> {
    /// The `wanted` best distinct candidates to refine; with bounds, those within them
    /// first, then the best of the rest, which the penalized refinement may bring inside.
    fn chosen<'a>(&self, candidates: &'a [Candidate], wanted: usize) -> Vec<&'a Candidate> {
        if self.bounds.is_empty() {
            return distinct_candidates(candidates, wanted);
        }
        let (inside, outside): (Vec<&Candidate>, Vec<&Candidate>) =
            candidates.iter().partition(|c| self.admits(&c.mechanism));
        let mut chosen = distinct_candidates(inside, wanted);
        chosen.extend(distinct_candidates(outside, wanted / 2));
        chosen
    }

    fn admits(&self, m: &Mechanism) -> bool {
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

/// The normalized task's mechanism placed back in the task's coordinates.
fn denormalize(task: &Normalized, m: &Mechanism) -> Result<Mechanism> {
    m.transformed(Complex64::new(task.scale, 0.0), task.center)
}

/// The answer to a straight path: the slider, fitted to the points.
fn slider_answer(
    atlas: &Atlas,
    points: &[Point],
    task: &Normalized,
    closed: bool,
) -> Result<PathResult> {
    let slider = Mechanism::Slider {
        point: [0.0, 0.0],
        direction: [1.0, 0.0],
        extent: [0.0, 0.0],
    };
    let slider = denormalize(
        task,
        &refine(&task.points, &slider, &RefineOptions::default()),
    )?;
    Ok(PathResult {
        rank: 1,
        family: FamilyKind::Line.name(),
        shape_error: 0.0,
        fit_error: fit_error(points, &slider),
        design: figures(&slider, points, closed),
        mechanism: slider,
        cognates: Vec::new(),
        library_entry: atlas
            .info()
            .families
            .iter()
            .find(|f| f.name == "line")
            .map_or(0, |f| f.first_entry),
    })
}

/// The k-d tree's candidates for the task described by `curve` (and every simple family's
/// nearest), each regenerated, aligned exactly to the curve at the [`ORDERING`] resolution
/// and placed on the task; best alignment (for a sparse task: best fit to its points)
/// first, and how many could not be used.
fn aligned_candidates(
    atlas: &Atlas,
    task: &Normalized,
    curve: &Curve,
    options: &PathQueryOptions,
) -> Result<(Vec<Candidate>, usize)> {
    let info = atlas.info();
    let samples = info.samples;
    let descriptor_options = crate::shape::descriptor::DescriptorOptions {
        samples,
        harmonics: info.harmonics,
    };
    let query = index_vector(curve, options.descriptor, &descriptor_options)
        .ok_or_else(|| Error::Degenerate("the path's descriptors are not finite".into()))?;
    let ids = atlas.candidates(
        options.descriptor,
        &query,
        options.candidates,
        Directions::Each,
        SIMPLE_PER_FAMILY,
        None,
    )?;
    let described = Arc::new(curve_spectrum(curve, samples)?);
    let ordering = Resolution {
        samples: ORDERING.samples.min(samples),
        ..ORDERING
    };
    let coarse = curve_spectrum(curve, ordering.samples)?;
    let entries = atlas.entries(&ids);
    let wanted = |e: &Entry| options.bounds.allows_type(Mechanism::type_of(e.family));
    let unwanted = entries.iter().filter(|e| !wanted(e)).count();
    let mut candidates: Vec<Candidate> = entries
        .into_par_iter()
        .filter(wanted)
        .filter_map(|entry| aligned(entry, described.clone(), &coarse, task, ordering))
        .collect();
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    let unusable = ids.len() - unwanted - candidates.len();
    Ok((candidates, unusable))
}

/// An entry's curve regenerated and aligned at `resolution` to the curve of spectrum
/// `spectrum` (at that resolution; `described` at the library's), and placed on the task:
/// ordered by its shape error, or for a sparse path by its fit to the task's points, not
/// to their spline.
fn aligned(
    entry: Entry,
    described: Arc<Spectrum>,
    spectrum: &Spectrum,
    task: &Normalized,
    resolution: Resolution,
) -> Option<Candidate> {
    let c = match resolution.trace {
        Some(trace) => entry.family.curve_traced(&entry.params, trace),
        None => entry.curve(),
    }
    .ok()?;
    let exact_shifts = AlignOptions {
        subsample: false,
        ..AlignOptions::default()
    };
    let samples = resolution.samples;
    let alignment = align(spectrum, &curve_spectrum(&c, samples).ok()?, &exact_shifts).ok()?;
    let (transform, order) = if task.points.len() < SPARSE_PATH_POINTS {
        fit_to_points(
            &task.points,
            &c,
            &alignment.transform,
            SPARSE_PLACEMENT_STEPS,
        )
    } else {
        (alignment.transform, alignment.error)
    };
    let mechanism = Mechanism::place(entry.family, &entry.params, &transform).ok()?;
    Some(Candidate {
        entry,
        described,
        shape_error: alignment.error,
        order,
        mechanism,
    })
}

/// The chosen candidates aligned again at the library's own resolution (leaving out any
/// that no longer align or place), in their new order.
fn realigned(task: &Normalized, chosen: Vec<&Candidate>, samples: usize) -> Vec<Candidate> {
    let full = Resolution {
        samples,
        trace: None,
    };
    let mut candidates: Vec<Candidate> = chosen
        .into_par_iter()
        .filter_map(|c| {
            aligned(
                c.entry.clone(),
                c.described.clone(),
                &c.described,
                task,
                full,
            )
        })
        .collect();
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    candidates
}

/// The candidates for the task described anew by the curves of the two best distinct
/// four-bars refined so far, how many could not be used, and the best one's fit; none when
/// it does not improve on `previous` by 1%.
fn redescribed(
    atlas: &Atlas,
    task: &Normalized,
    refined: &[(Candidate, Mechanism, f64)],
    previous: f64,
    options: &PathQueryOptions,
) -> (Vec<Candidate>, usize, f64) {
    let mut four_bars: Vec<&(Candidate, Mechanism, f64)> = refined
        .iter()
        .filter(|(_, m, e)| e.is_finite() && matches!(m, Mechanism::FourBar { .. }))
        .collect();
    four_bars.sort_by(|a, b| a.2.total_cmp(&b.2));
    let Some(fit) = four_bars
        .first()
        .map(|b| b.2)
        .filter(|&f| f < 0.99 * previous)
    else {
        return (Vec::new(), 0, previous);
    };
    let mut seeds: Vec<&Mechanism> = Vec::new();
    for (_, m, _) in four_bars {
        if seeds.len() == REDESCRIBED_FROM {
            break;
        }
        if !seeds.iter().any(|k| same_solution(k, m, 0.03)) {
            seeds.push(m);
        }
    }
    let (mut candidates, mut skipped) = (Vec::new(), 0);
    for m in seeds {
        let found = m
            .curve(atlas.info().samples)
            .and_then(|(points, closed)| Curve::new(points, closed).ok())
            .and_then(|curve| aligned_candidates(atlas, task, &curve, options).ok());
        if let Some((c, k)) = found {
            candidates.extend(c);
            skipped += k;
        }
    }
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    (candidates, skipped, fit)
}

/// The best `wanted` distinct candidates (cognates count as one: they share their fixed
/// pivots), and the best of every family besides, so each stays in play.
fn distinct_candidates<'a>(
    candidates: impl IntoIterator<Item = &'a Candidate>,
    wanted: usize,
) -> Vec<&'a Candidate> {
    let mut chosen: Vec<&Candidate> = Vec::new();
    for c in candidates {
        let new_type = !chosen.iter().any(|k| k.entry.family == c.entry.family);
        let distinct = !chosen
            .iter()
            .any(|k| same_solution(&k.mechanism, &c.mechanism, 0.03));
        if new_type || (chosen.len() < wanted && distinct) {
            chosen.push(c);
        }
    }
    chosen
}

/// A few iterations for every choice, then the full refinement for the best `fully`
/// overall and the best of each other family; best quick fit first within each round.
fn refine_in_two_rounds(
    within: &Within<'_>,
    chosen: Vec<Candidate>,
    fully: usize,
) -> Vec<(Candidate, Mechanism, f64)> {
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
    );
    let mut best = Vec::new();
    let mut rest = Vec::new();
    let leader = refined.first().map_or(f64::INFINITY, |r| r.2);
    for (i, (c, m, e)) in refined.into_iter().enumerate() {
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
    refined.extend(refine_all(within, best, within.full));
    refined
}

/// The fit error a mechanism is ranked by: simpler mechanisms win near-ties, each step of
/// complexity costing 20% of fit error. A closed path is best traced by a mechanism that
/// goes round: a rocker, slider or conic arc (an open curve) counts as one step more there.
fn ranking_error(m: &Mechanism, error: f64, closed: bool) -> f64 {
    let open = matches!(m.curve(3), Some((_, false)));
    let steps = m.complexity() + usize::from(closed && open);
    error * (1.0 + 0.2 * steps as f64)
}

/// The `results` best of the refined, by `ranking`, leaving out near-duplicates.
fn best_distinct(
    refined: Vec<(Candidate, Mechanism, f64)>,
    results: usize,
    ranking: &impl Fn(&Mechanism, f64) -> f64,
) -> Vec<(Candidate, Mechanism)> {
    let mut ranked: Vec<(Candidate, Mechanism, f64)> =
        refined.into_iter().filter(|r| r.2.is_finite()).collect();
    ranked.sort_by(|a, b| ranking(&a.1, a.2).total_cmp(&ranking(&b.1, b.2)));
    let mut kept: Vec<(Candidate, Mechanism)> = Vec::new();
    for (candidate, mechanism, _) in ranked {
        if kept.len() == results {
            break;
        }
        if !kept
            .iter()
            .any(|(_, k)| same_solution(k, &mechanism, 0.005))
        {
            kept.push((candidate, mechanism));
        }
    }
    kept
}

/// The kept mechanisms in the task's own coordinates, ranked by their honest fit there, and
/// how many could not be placed there.
fn placed_results(
    points: &[Point],
    task: &Normalized,
    kept: Vec<(Candidate, Mechanism)>,
    ranking: &impl Fn(&Mechanism, f64) -> f64,
    bounds: &DesignBounds,
    closed: bool,
) -> (Vec<PathResult>, usize) {
    let wanted = kept.len();
    let mut results: Vec<PathResult> = kept
        .into_par_iter()
        .filter_map(|(candidate, mechanism)| {
            let placed = denormalize(task, &mechanism).ok()?;
            let fit_error = fit_error(points, &placed);
            let design = figures(&placed, points, closed);
            // Checked again where the designer stated them.
            if !bounds.admits(placed.type_name(), &design) {
                return None;
            }
            fit_error.is_finite().then(|| PathResult {
                design,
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
        })
        .collect();
    let unplaced = wanted - results.len();
    results.sort_by(|a, b| {
        ranking(&a.mechanism, a.fit_error).total_cmp(&ranking(&b.mechanism, b.fit_error))
    });
    for (i, r) in results.iter_mut().enumerate() {
        r.rank = i + 1;
    }
    (results, unplaced)
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Refines each chosen candidate's mechanism by `options`; best fit first.
fn refine_all(
    within: &Within<'_>,
    chosen: Vec<(Candidate, Mechanism)>,
    options: RefineOptions,
) -> Vec<(Candidate, Mechanism, f64)> {
    let points = within.task;
    let out: Vec<(Candidate, Mechanism, f64)> = chosen
        .into_par_iter()
        .map(|(c, m)| {
            let m = within.refine(&m, &options);
            let e = quick_fit_error(points, &m, 512);
            (c, m, e)
        })
        .collect();
    // Within the bounds first: the full refinement goes to what can be answered.
    let mut keyed: Vec<_> = out.into_iter().map(|r| (!within.admits(&r.1), r)).collect();
    keyed.sort_by(|(a, ra), (b, rb)| a.cmp(b).then(ra.2.total_cmp(&rb.2)));
    keyed.into_iter().map(|(_, r)| r).collect()
}

/// Whether two mechanisms (of a unit-size task) are the same solution to within `tol`:
/// equal dimensions, and for four-bars the same fixed-pivot triangle `A0, B0, C0`, which a
/// linkage shares with its cognates and with itself driven from the other pivot.
fn same_solution(a: &Mechanism, b: &Mechanism, tol: f64) -> bool {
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

impl PathReport {
    /// The readable table.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let how = if self.query.closure_detected {
            "detected"
        } else {
            "given"
        };
        let kind = if self.query.closed { "closed" } else { "open" };
        let _ = writeln!(
            out,
            "{} points, {kind} ({how}); {} descriptor, {} entries in {}; {:.1} ms",
            self.query.points,
            self.descriptor,
            self.library.entries,
            self.library.file,
            self.elapsed_ms
        );
        if let Some(note) = &self.note {
            let _ = writeln!(out, "note: {note}");
        }
        if self.skipped > 0 {
            let _ = writeln!(
                out,
                "note: {} candidates could not be used and were left out",
                self.skipped
            );
        }
        let _ = writeln!(
            out,
            "{:>4}  {:<16} {:>9} {:>9}  mechanism",
            "rank", "type", "fit", "shape"
        );
        for r in &self.results {
            let transmission = r
                .design
                .transmission_deg
                .map(|[lo, hi]| format!(", transmission {lo:.0}-{hi:.0} deg"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "{:>4}  {:<16} {:>8.3}% {:>8.3}%  {}{transmission}",
                r.rank,
                r.mechanism.type_name(),
                100.0 * r.fit_error,
                100.0 * r.shape_error,
                describe_mechanism(&r.mechanism)
            );
            for (i, c) in r.cognates.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "{:>4}  {:<16} {:>9} {:>9}  {}",
                    "",
                    format!("  cognate {}", i + 1),
                    "",
                    "",
                    describe_mechanism(c)
                );
            }
        }
        out
    }
}

fn f2(p: [f64; 2]) -> String {
    format!("({:.4}, {:.4})", p[0], p[1])
}

/// One line of dimensions.
pub fn describe_mechanism(m: &Mechanism) -> String {
    match m {
        Mechanism::FourBar {
            linkage: l,
            grashof,
            ..
        } => format!(
            "A0 {} B0 {} crank {:.4} coupler {:.4} rocker {:.4} point {} {}",
            f2([l.ground[0].x, l.ground[0].y]),
            f2([l.ground[1].x, l.ground[1].y]),
            l.crank,
            l.coupler,
            l.rocker,
            f2(l.coupler_point),
            grashof.name()
        ),
        Mechanism::Crank { center, radius } => {
            format!("centre {} radius {:.4}", f2(*center), radius)
        }
        Mechanism::Rocker {
            center,
            radius,
            angles,
        } => {
            format!(
                "centre {} radius {:.4} angles [{:.4}, {:.4}]",
                f2(*center),
                radius,
                angles[0],
                angles[1]
            )
        }
        Mechanism::Slider {
            point,
            direction,
            extent,
        } => format!(
            "through {} direction {} stroke [{:.4}, {:.4}]",
            f2(*point),
            f2(*direction),
            extent[0],
            extent[1]
        ),
        Mechanism::Trammel {
            center,
            semi_axes,
            angle,
        } => {
            format!(
                "centre {} semi-axes {:.4} x {:.4} angle {:.4}",
                f2(*center),
                semi_axes[0],
                semi_axes[1],
                angle
            )
        }
        Mechanism::ConicGenerator {
            conic,
            origin,
            angle,
            scale,
        } => {
            let arc = match conic {
                crate::library::mechanism::Conic::Parabola { range } => {
                    format!("parabola y = x^2, x in [{:.4}, {:.4}]", range[0], range[1])
                }
                crate::library::mechanism::Conic::Hyperbola { beta, range } => format!(
                    "hyperbola (cosh t, {beta:.4} sinh t), t in [{:.4}, {:.4}]",
                    range[0], range[1]
                ),
            };
            format!(
                "{arc}; frame origin {} angle {:.4} scale {:.4}",
                f2(*origin),
                angle,
                scale
            )
        }
    }
}
