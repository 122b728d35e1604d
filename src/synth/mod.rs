//! Four-bar synthesis for time-prescribed paths by finite Fourier series (reference
//! chapter 6).
//!
//! The task is a path whose points are given at equal steps of the input angle,
//! `ωt = φ - φ0` (eq. 6.1), over an input range `Δφ`: `2π` for a closed path, a given
//! range for an open one. Task and coupler curve are both finite Fourier series in `ωt`
//! (eqs. 6.16, 6.17; least squares over a partial range, chapter 3.3), so matching them
//! coefficient by coefficient (eqs. 6.18–6.21) decouples the ten design variables: the
//! coupler point, crank pivot, crank length and ground angle follow in closed form
//! (eqs. 6.25, 6.26, 6.29) from the four variables `S̄1 = {l2/l1, l3/l1, l4/l1, φ0}`
//! (eq. 6.30), which are searched — on both assembly configurations, subject to the
//! link-ratio bound (eq. 6.32) and the feasibility test over the whole input range
//! (eq. 6.31) — for the least structural error `I` (eq. 6.27).
//!
//! ```
//! use kinatlas::linkage::{Branch, FourBar};
//! use kinatlas::synth::{synthesize, SynthOptions};
//!
//! # fn main() -> kinatlas::Result<()> {
//! // The reference's Table 6.2 crank-rocker, its coupler point at 60 equal crank steps.
//! let m = FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981)?;
//! let tau = std::f64::consts::TAU;
//! let task: Vec<_> = (0..60)
//!     .map(|i| m.position(tau * i as f64 / 60.0, Branch::Minus).unwrap().coupler_point)
//!     .collect();
//! let found = synthesize(&task, &SynthOptions::default())?;
//! // The generating linkage is found, and so is its timing cognate (same path, same timing).
//! let generator = found.results.iter().find(|r| (r.parameters.l1 - 11.0).abs() < 1e-3);
//! assert!(generator.is_some_and(|r| r.fit_error < 1e-4 && r.structural_error < 1e-9));
//! assert!(found.results[..2].iter().all(|r| r.structural_error < 1e-9));
//! # Ok(())
//! # }
//! ```
//!
//! The solution of a time-prescribed task is not unique: besides the assembly branch,
//! every design has a *timing cognate* ([`SynthesizedDesign::timing_cognate`]), the
//! Roberts–Chebyshev cognate driven from the third pivot by a link that stays parallel to
//! the crank. It traces the same path with the same timing, so both are reported.
//!
//! [`TimedTask`] holds the fitted task and evaluates `I` at any [`DesignPoint`];
//! [`synthesize`] runs a [`Start`] and reports a [`Synthesis`].

mod fourier_synthesis;
mod report;
mod search;

pub use fourier_synthesis::{DesignPoint, ReferenceParameters, SynthesizedDesign, TimedTask};
pub use report::{fit_error, MechanismReport, SynthResult, Synthesis, TaskReport};

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use serde::Serialize;

use crate::curve::{rms_radius, Curve};
use crate::describe::Closure;
use crate::error::{Error, Result};
use crate::geom::Point;
use search::{AnnealSchedule, Candidate, GridResolution, Searcher};

/// Default input range of an open task: `π`, the reference's eq. 6.33 example.
pub const DEFAULT_OPEN_RANGE: f64 = PI;

/// How the task points are spread over the input range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Timing {
    /// The points are at equal steps of the input angle, as given (the reference's
    /// time-prescribed task).
    InputAngle,
    /// The timing is unknown: the path is resampled to the same number of points at equal
    /// arc-length steps, and those are taken at equal steps of the input angle. A
    /// reasonable approximation when the crank should traverse the path at a roughly
    /// uniform speed; the structural error then also measures the timing mismatch.
    ArcLength,
}

impl Timing {
    /// The option name (`input-angle`, `arc-length`).
    pub fn name(&self) -> &'static str {
        match self {
            Timing::InputAngle => "input-angle",
            Timing::ArcLength => "arc-length",
        }
    }
}

/// Where the search starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// The reference's direct search: a grid over the ratios (and `φ0` for open tasks).
    Grid,
    /// Simulated annealing with a seeded generator ([`SynthOptions::seed`]).
    Anneal,
    /// Given design points, e.g. library candidates, each refined as given.
    Seeds(Vec<DesignPoint>),
}

impl Start {
    /// The method name used in reports (`grid`, `anneal`, `seeds`).
    pub fn name(&self) -> &'static str {
        match self {
            Start::Grid => "grid",
            Start::Anneal => "anneal",
            Start::Seeds(_) => "seeds",
        }
    }
}

/// Options of [`synthesize`], with documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// `Some(true)` closed, `Some(false)` open, `None` (default) detected from the gap
    /// between the ends ([`Closure::of`]).
    pub closed: Option<bool>,
    /// How the points are timed; default [`Timing::InputAngle`].
    pub timing: Timing,
    /// Input range `Δφ` of an open task, in `(0, 2π]`; default [`DEFAULT_OPEN_RANGE`].
    /// A closed task always spans `2π` (giving another range is an error).
    pub input_range: Option<f64>,
    /// Harmonic order `p` of the fits, at least 2; default 3.
    pub harmonics: usize,
    /// Largest ratio between any two links, `K_max` of eq. 6.32, above 1; default 5.
    pub kmax: f64,
    /// The search start; default [`Start::Anneal`].
    pub start: Start,
    /// How many distinct designs to report, at least 1; default 5.
    pub results: usize,
    /// Seed of the annealing generator; default 1.
    pub seed: u64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            closed: None,
            timing: Timing::InputAngle,
            input_range: None,
            harmonics: 3,
            kmax: 5.0,
            start: Start::Anneal,
            results: 5,
            seed: 1,
        }
    }
}

/// Grid resolution of [`Start::Grid`]: ratio values per axis, closed and open.
const GRID_CLOSED: GridResolution = GridResolution {
    ratios: 18,
    phases: 1,
};
const GRID_OPEN: GridResolution = GridResolution {
    ratios: 11,
    phases: 36,
};
/// Annealing chains (alternating branches) and steps per chain.
const ANNEAL_CHAINS: usize = 6;
const ANNEAL_STEPS: usize = 2500;
/// Grid points refined per branch.
const GRID_REFINED: usize = 4;

impl SynthOptions {
    fn validate(&self) -> Result<()> {
        if !(2..=20).contains(&self.harmonics) {
            return Err(Error::InvalidOption(format!(
                "harmonics must be between 2 and 20, got {}",
                self.harmonics
            )));
        }
        if !(self.kmax.is_finite() && self.kmax > 1.0) {
            return Err(Error::InvalidOption(format!(
                "the maximum link ratio must be finite and above 1, got {}",
                self.kmax
            )));
        }
        if self.results == 0 {
            return Err(Error::InvalidOption(
                "at least one result must be asked for".into(),
            ));
        }
        if let Some(range) = self.input_range {
            if !(range > 0.0 && range <= TAU + 1e-12) {
                return Err(Error::InvalidOption(format!(
                    "the input range must be in (0, 2π], got {range}"
                )));
            }
        }
        Ok(())
    }
}

/// Synthesizes four-bars whose coupler point follows the time-prescribed path `points`
/// (chapter 6.2.3), ranked by structural error.
///
/// Errors with [`Error::InvalidOption`] for options out of range, [`Error::Degenerate`]
/// for a path of zero length or too few points for the harmonics, and
/// [`Error::Degenerate`] when no feasible design is found.
pub fn synthesize(points: &[Point], options: &SynthOptions) -> Result<Synthesis> {
    let started = Instant::now();
    options.validate()?;
    let closure = Closure::of(points, options.closed);
    let task = timed_task(points, closure.closed, options)?;
    let mut searcher = Searcher::new(&task);
    let starts: Vec<DesignPoint> = match &options.start {
        Start::Grid => {
            let resolution = if task.closed { GRID_CLOSED } else { GRID_OPEN };
            let found = searcher.grid(resolution);
            distinct_starts(found, GRID_REFINED)
        }
        Start::Anneal => {
            let schedule = AnnealSchedule {
                chains: ANNEAL_CHAINS,
                steps: ANNEAL_STEPS,
                seed: options.seed,
            };
            searcher.anneal(schedule).into_iter().map(|c| c.x).collect()
        }
        Start::Seeds(seeds) => seeds.clone(),
    };
    let mut refined: Vec<Candidate> = starts.iter().filter_map(|&x| searcher.refine(x)).collect();
    // Each design's timing cognate solves the same task equally well: add those of the
    // best, refined from there (which also restores feasibility lost to round-off when
    // the task ends at toggle positions).
    refined.sort_by(|a, b| a.error.total_cmp(&b.error));
    let cognates: Vec<Candidate> = refined
        .iter()
        .take(options.results)
        .filter_map(|c| task.design(&c.x).ok()?.timing_cognate())
        .filter_map(|x| searcher.refine(x))
        .collect();
    refined.extend(cognates);
    refined.sort_by(|a, b| a.error.total_cmp(&b.error));
    let mut designs: Vec<SynthesizedDesign> = Vec::new();
    for c in refined {
        if designs.len() == options.results {
            break;
        }
        if designs.iter().any(|d| same_point(&d.point, &c.x, 1e-4)) {
            continue;
        }
        if let Ok(d) = task.design(&c.x) {
            designs.push(d);
        }
    }
    if designs.is_empty() {
        return Err(Error::Degenerate(format!(
            "no feasible four-bar found for this task within the link ratio {} \
             (over an input range of {:.4} rad); try a larger --kmax or another range",
            options.kmax, task.range
        )));
    }
    let evaluations = searcher.evaluations;
    Ok(Synthesis::new(
        points,
        &task,
        closure,
        options,
        designs,
        evaluations,
        started.elapsed().as_secs_f64() * 1e3,
    ))
}

impl TimedTask {
    /// The timed task [`synthesize`] works on: `points` closed or open (given or
    /// detected), timed and fitted as `options` say.
    pub fn from_points(points: &[Point], options: &SynthOptions) -> Result<TimedTask> {
        options.validate()?;
        timed_task(points, Closure::of(points, options.closed).closed, options)
    }
}

/// The task's points at equal steps of the input angle, and its fit.
fn timed_task(points: &[Point], closed: bool, options: &SynthOptions) -> Result<TimedTask> {
    let mut points = points.to_vec();
    let curve = Curve::new(points.clone(), closed)?;
    if closed {
        // A closing point repeated at the end would be a sample at 2π.
        let scale = rms_radius(&points);
        if points.len() > 2 && (points[points.len() - 1] - points[0]).norm() <= 1e-9 * scale {
            points.pop();
        }
    }
    if options.timing == Timing::ArcLength {
        points = Curve::new(points, closed)?
            .resample(curve.len())?
            .points()
            .to_vec();
    }
    let range = match (closed, options.input_range) {
        (true, Some(r)) if (r - TAU).abs() > 1e-9 => {
            return Err(Error::InvalidOption(format!(
                "a closed path spans the full input range 2π; --range {r} applies to open paths"
            )))
        }
        (true, _) => TAU,
        (false, r) => r.unwrap_or(DEFAULT_OPEN_RANGE),
    };
    TimedTask::new(points, closed, range, options.harmonics, options.kmax)
}

/// Up to `per_branch` grid points per branch, best first, skipping near neighbours.
fn distinct_starts(mut found: Vec<Candidate>, per_branch: usize) -> Vec<DesignPoint> {
    found.sort_by(|a, b| a.error.total_cmp(&b.error));
    let mut out: Vec<DesignPoint> = Vec::new();
    for c in found {
        let same_branch = out.iter().filter(|x| x.branch == c.x.branch).count();
        if same_branch < per_branch && !out.iter().any(|x| same_point(x, &c.x, 0.3)) {
            out.push(c.x);
        }
    }
    out
}

/// Same branch, and within `tol` in every `ln` ratio and in `φ0` (modulo `2π`).
fn same_point(a: &DesignPoint, b: &DesignPoint, tol: f64) -> bool {
    let dphi = (a.phi0 - b.phi0).rem_euclid(TAU);
    a.branch == b.branch
        && dphi.min(TAU - dphi) <= tol
        && a.ratios
            .iter()
            .zip(&b.ratios)
            .all(|(x, y)| (x / y).ln().abs() <= tol)
}
