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
//!    ([`crate::mechanism::fit::refine`]) and ranked by its information criterion
//!    ([`crate::query::Criterion`]: the fit against the curve's dimensions); near-duplicates
//!    are merged.

mod candidates;
mod refine;

use std::time::Instant;

use num_complex::Complex64;
use serde::Serialize;

use super::{damaged_note, is_zero, Criterion};
use crate::error::Result;
use crate::kinematics::geom::{from_complex, to_complex, Point};
use crate::library::atlas::Atlas;
use crate::library::family::FamilyKind;
use crate::library::mechanism::Mechanism;
use crate::limits::{task_size, within, MIN_PATH_POINTS, RESULTS};
use crate::mechanism::bounds::{figures, DesignBounds, DesignFigures};
use crate::mechanism::fit::{fit_error, refine, RefineOptions};
use crate::shape::curve::Closure;
use crate::shape::curve::{rms_radius, Curve};
use crate::shape::descriptor::DescriptorKind;
use crate::shape::spline::{described_curve, SPARSE_PATH_POINTS};

use candidates::{aligned_candidates, realigned, redescribed, Candidate};
use refine::{
    best_distinct, placed_results, ranking_criterion, refine_in_two_rounds, Within, FULLY_REFINED,
    FULL_REFINEMENT, SPARSE_FULL_REFINEMENT, SPARSE_REFINEMENT_FACTOR,
};
pub use refine::{path_dimensions, refine_placed};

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
    /// The information criterion it is ranked by: its fit over the task's points against
    /// its curve's dimensions (the path guide's "How path results are ranked").
    pub criterion: Criterion,
    /// Whether the task's points follow its curve in their order: no [`Self::jumps`]. Every
    /// result that passed ranks above every one that did not.
    pub passed: bool,
    /// How many times a task point's nearest place on the curve jumps along it from the
    /// last point's, farther than a mechanism moving through the points could (absent when
    /// zero).
    #[serde(skip_serializing_if = "is_zero")]
    pub jumps: usize,
    /// The mechanism, in the task's coordinates; a revolute one with its `linkage` (the
    /// general form, [`crate::mechanism::general`]) beside its named fields.
    #[serde(serialize_with = "crate::mechanism::general::serialize_with_linkage")]
    pub mechanism: Mechanism,
    /// For a four-bar: its two Roberts–Chebyshev cognates, tracing the same curve, each
    /// with its `linkage`.
    #[serde(
        skip_serializing_if = "Vec::is_empty",
        serialize_with = "crate::mechanism::general::serialize_with_linkages"
    )]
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
    /// Of the `skipped`, the candidates whose library entry could not be read or
    /// regenerated from its stored parameters: the library looks damaged, and a note says
    /// to run `kinatlas verify`. Omitted when none.
    #[serde(skip_serializing_if = "is_zero")]
    pub damaged: usize,
    /// Ranked answers.
    pub results: Vec<PathResult>,
}

/// An open path's nearest neighbours are this many times [`PathQueryOptions::candidates`].
const OPEN_CANDIDATE_FACTOR: usize = 3;

/// An open path's candidates are this many times [`PathQueryOptions::refined`] refined, and
/// fully refined, as a sparse path's are.
const OPEN_REFINEMENT_FACTOR: usize = 3;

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
    let report = |results, note: Option<String>, skipped, damaged| PathReport {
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
        note: match (note, damaged) {
            (note, 0) => note,
            (None, n) => Some(damaged_note(n)),
            (Some(note), n) => Some(format!("{note}; {}", damaged_note(n))),
        },
        skipped,
        damaged,
        results,
    };
    let bounds = &options.bounds;
    if is_straight(&task.points) && bounds.allows_type("slider") {
        let note = "the points lie on a straight line: a slider realizes it, no four-bar is needed";
        return Ok(report(
            vec![slider_answer(atlas, points, &task, closure.closed)?],
            Some(note.to_string()),
            0,
            0,
        ));
    }
    let sparse = points.len() < SPARSE_PATH_POINTS;
    let description = described_curve(&task.points, closure.closed)?;
    // An open task's arc is matched by an arc of many shapes of coupler curve, and the
    // refinement reaches the exact one from few of them: more are taken and refined.
    let open = !closure.closed && !sparse;
    let widened = PathQueryOptions {
        candidates: options.candidates * OPEN_CANDIDATE_FACTOR,
        ..options.clone()
    };
    let retrieval = if open { &widened } else { options };
    let (candidates, mut unusable, mut damaged) =
        aligned_candidates(atlas, &task, &description, retrieval)?;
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
    let factor = if sparse {
        SPARSE_REFINEMENT_FACTOR
    } else if open {
        OPEN_REFINEMENT_FACTOR
    } else {
        1
    };
    let wanted = factor * options.refined.max(options.results);
    let samples = atlas.info().samples;
    let choose = |candidates| {
        realigned(
            &task,
            within.chosen(candidates, wanted),
            samples,
            !closure.closed,
        )
    };
    let mut refined = refine_in_two_rounds(&within, choose(&candidates), factor * FULLY_REFINED)?;
    // A sparse loop's spline guesses the curve across its gaps; the best four-bars found
    // trace curves through its points that are better guesses, and the library is asked
    // again with them, twice.
    let redescribe = |refined: &[(Candidate, Mechanism, f64)], previous: f64| {
        if sparse && closure.closed {
            redescribed(atlas, &task, refined, previous, options)
        } else {
            (Vec::new(), 0, 0, previous)
        }
    };
    let (again, skipped, bad, fit) = redescribe(&refined, f64::INFINITY);
    unusable += skipped;
    damaged += bad;
    refined.extend(refine_in_two_rounds(
        &within,
        choose(&again),
        factor * FULLY_REFINED,
    )?);
    let (third, skipped, bad, _) = redescribe(&refined, fit);
    unusable += skipped;
    damaged += bad;
    refined.extend(refine_in_two_rounds(
        &within,
        choose(&third),
        factor * FULLY_REFINED,
    )?);
    let ranking = |m: &Mechanism, e: f64| ranking_criterion(m, e, points.len(), closure.closed);
    let admitted = refined
        .into_iter()
        .filter(|(_, m, _)| within.admits(m))
        .collect();
    let kept = best_distinct(
        admitted,
        options.results,
        &ranking,
        &task.points,
        closure.closed,
    );
    let (results, unplaced) = placed_results(
        points,
        &task,
        kept,
        &ranking,
        &options.bounds,
        closure.closed,
    )?;
    let note =
        (!bounds.is_empty() && results.len() < options.results).then(|| match results.len() {
            0 => "no mechanism found within the design bounds".to_string(),
            n => format!("only {n} mechanisms found within the design bounds"),
        });
    Ok(report(results, note, unusable + unplaced, damaged))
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
        criterion: ranking_criterion(&slider, fit_error(points, &slider), points.len(), closed),
        passed: true,
        jumps: 0,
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
