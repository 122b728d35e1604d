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
//! use kinatlas::kinematics::linkage::{Branch, FourBar};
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
mod library;
mod report;
mod search;

pub use fourier_synthesis::{DesignPoint, ReferenceParameters, SynthesizedDesign, TimedTask};
pub use library::{drive_seeds, driven_from_other_pivot, library_seeds, seed_of, LIBRARY_RESULTS};
pub use report::{fit_error, InputAngles, MechanismReport, SynthResult, Synthesis, TaskReport};
pub(crate) use search::nelder_mead;

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::limits::{within, RESULTS};
use crate::shape::curve::Closure;
use crate::shape::curve::{rms_radius, Curve};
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
    /// Harmonic order `p` of the fits, 2 to 20; by default (`None`) each of
    /// [`AUTO_HARMONICS`] the points allow is tried and the best fitting kept.
    pub harmonics: Option<usize>,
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
            harmonics: None,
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
    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<()> {
        if let Some(p) = self.harmonics {
            within("--harmonics", p, 2..=20)?;
        }
        if !(self.kmax.is_finite() && self.kmax > 1.0) {
            return Err(Error::option(
                "kmax",
                format!(
                    "(the largest link ratio) must be above 1, got {}",
                    self.kmax
                ),
            ));
        }
        within("-k", self.results, RESULTS)?;
        if self.kmax > 1e6 {
            return Err(Error::option(
                "kmax",
                format!(
                    "(the largest link ratio) must be at most 1e6, got {}",
                    self.kmax
                ),
            ));
        }
        if let Some(range) = self.input_range {
            if !(range > 0.0 && range <= TAU + 1e-12) {
                return Err(Error::option(
                    "range",
                    format!("(the input range) must be in (0, 2π], got {range}"),
                ));
            }
        }
        Ok(())
    }
}

/// Synthesizes four-bars whose coupler point follows the time-prescribed path `points`
/// (chapter 6.2.3), ranked by structural error.
///
/// Errors with [`Error::Option`] for options out of range, [`Error::Degenerate`]
/// for a path of zero length or too few points for the harmonics, and
/// [`Error::Degenerate`] when no feasible design is found.
pub fn synthesize(points: &[Point], options: &SynthOptions) -> Result<Synthesis> {
    let started = Instant::now();
    options.validate()?;
    if options.harmonics.is_some() {
        return synthesize_at(points, options, started);
    }
    // Each order fits the task's own Fourier approximation, so their structural errors do
    // not compare; the designs' fit to the task points does.
    let mut best: Option<Synthesis> = None;
    let (mut evaluations, mut tried) = (0, Vec::new());
    for p in AUTO_HARMONICS {
        let at = SynthOptions {
            harmonics: Some(p),
            ..options.clone()
        };
        let Ok(synthesis) = synthesize_at(points, &at, started) else {
            continue;
        };
        tried.push(p);
        evaluations += synthesis.evaluations;
        let fit = |s: &Synthesis| s.results.first().map_or(f64::INFINITY, |r| r.fit_error);
        if best.as_ref().is_none_or(|b| fit(&synthesis) < fit(b)) {
            best = Some(synthesis);
        }
    }
    let Some(mut synthesis) = best else {
        // None served: the error of the lowest order says why.
        return synthesize_at(
            points,
            &SynthOptions {
                harmonics: Some(*AUTO_HARMONICS.start()),
                ..options.clone()
            },
            started,
        );
    };
    synthesis.evaluations = evaluations;
    synthesis.elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    if tried.len() < AUTO_HARMONICS.count() {
        synthesis.note = Some(format!(
            "harmonic orders {tried:?} were tried (the points allow no more), {} fits best",
            synthesis.task.harmonics
        ));
    }
    Ok(synthesis)
}

/// The harmonic orders tried when none is given.
pub const AUTO_HARMONICS: std::ops::RangeInclusive<usize> = 2..=5;

/// [`synthesize`] at the harmonic order `options` gives.
fn synthesize_at(points: &[Point], options: &SynthOptions, started: Instant) -> Result<Synthesis> {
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
            return Err(Error::option(
                "range",
                format!("{r} applies to open paths; a closed path spans the full input range 2π"),
            ))
        }
        (true, _) => TAU,
        (false, r) => r.unwrap_or(DEFAULT_OPEN_RANGE),
    };
    TimedTask::new(
        points,
        closed,
        range,
        options.harmonics.unwrap_or(*AUTO_HARMONICS.start()),
        options.kmax,
    )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::{Branch, FourBar};
    use num_complex::Complex64;

    /// Table 6.2's crank-rocker and Table 6.4's triple rocker, `(x0, y0, θ1, l1, l2, l3,
    /// l4, r, α)`.
    const TABLE_6_2: [f64; 9] = [10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981];
    const TABLE_6_4: [f64; 9] = [-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3];

    fn linkage(p: [f64; 9]) -> FourBar {
        FourBar::from_reference(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8]).unwrap()
    }

    /// The coupler point at `n` equal steps of the input angle from `lo` over `range`
    /// (`closed`: the end not repeated).
    fn timed_path(m: &FourBar, lo: f64, range: f64, n: usize, closed: bool) -> Vec<Point> {
        let step = range / if closed { n } else { n - 1 } as f64;
        (0..n)
            .map(|i| {
                m.position(lo + step * i as f64, Branch::Minus)
                    .expect("feasible")
                    .coupler_point
            })
            .collect()
    }

    /// Largest relative error over the nine design values.
    fn worst_relative_error(p: &ReferenceParameters, truth: [f64; 9]) -> f64 {
        let found = [p.x0, p.y0, p.theta1, p.l1, p.l2, p.l3, p.l4, p.r, p.alpha];
        found
            .iter()
            .zip(truth)
            .map(|(f, t)| (f - t).abs() / t.abs())
            .fold(0.0, f64::max)
    }

    /// Checks that `truth` is among the results (every value within 0.5%) and that its
    /// timing cognate is too; returns the generator's worst relative error.
    fn assert_recovered(found: &Synthesis, truth: [f64; 9]) -> f64 {
        let best = found
            .results
            .iter()
            .map(|r| (worst_relative_error(&r.parameters, truth), r))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("results");
        assert!(best.0 < 5e-3, "worst relative error {}", best.0);
        assert!(best.1.rank <= 2, "the generator ranks {}", best.1.rank);
        assert!(best.1.fit_error < 1e-4 && best.1.timing_error < 1e-4);
        // The other exact solution is the timing cognate pivoted at C0 and B0.
        let m = linkage(truth);
        let [_, second] = m.cognates().unwrap();
        let cognate = found
            .results
            .iter()
            .find(|r| r.rank <= 2 && r.rank != best.1.rank)
            .expect("two exact designs");
        let g = cognate.mechanism.linkage.ground;
        assert!((g[0] - second.ground[1]).norm() < 1e-3 * m.ground_length());
        assert!((g[1] - second.ground[0]).norm() < 1e-3 * m.ground_length());
        assert!(cognate.structural_error < 1e-9 && cognate.fit_error < 1e-4);
        best.0
    }

    #[test]
    fn table_6_2_is_recovered_from_its_closed_path() {
        let m = linkage(TABLE_6_2);
        let path = timed_path(&m, 0.0, TAU, 100, true);
        for start in [Start::Anneal, Start::Grid] {
            let options = SynthOptions {
                start: start.clone(),
                ..SynthOptions::default()
            };
            let found = synthesize(&path, &options).unwrap();
            assert!(found.task.closure.closed && found.task.closure.detected);
            let worst = assert_recovered(&found, TABLE_6_2);
            eprintln!(
                "Table 6.2 ({}): worst relative error {worst:.2e}, I = {:.2e}",
                start.name(),
                found.results[0].structural_error
            );
        }
    }

    #[test]
    fn table_6_4_is_recovered_from_its_open_path() {
        // One branch over the whole feasible input range of the triple rocker.
        let m = linkage(TABLE_6_4);
        let range = m.input_ranges()[0];
        let path = timed_path(&m, range.lo, range.width(), 120, false);
        for start in [Start::Anneal, Start::Grid] {
            let options = SynthOptions {
                closed: Some(false),
                input_range: Some(range.width()),
                start: start.clone(),
                ..SynthOptions::default()
            };
            let found = synthesize(&path, &options).unwrap();
            let worst = assert_recovered(&found, TABLE_6_4);
            let best = &found.results[0];
            assert!((best.input_angle.range - range.width()).abs() < 1e-12);
            eprintln!(
                "Table 6.4 ({}): worst relative error {worst:.2e}, I = {:.2e}",
                start.name(),
                best.structural_error
            );
        }
    }

    /// Eq. 6.33's two-harmonic target at `n` equal steps of `ωt ∈ [-π/2, π/2]`.
    fn eq_6_33(n: usize) -> Vec<Point> {
        let terms = [
            (0, Complex64::new(10.0, 2.0)),
            (-1, Complex64::new(2.0, 1.4)),
            (1, Complex64::new(6.0, -3.0)),
            (-2, Complex64::new(0.2, 0.4)),
            (2, Complex64::new(0.9, -0.5)),
        ];
        (0..n)
            .map(|i| {
                let t = -PI / 2.0 + PI * i as f64 / (n - 1) as f64;
                let z: Complex64 = terms
                    .iter()
                    .map(|&(k, c)| c * Complex64::from_polar(1.0, k as f64 * t))
                    .sum();
                Point::new(z.re, z.im)
            })
            .collect()
    }

    #[test]
    fn eq_6_33_segment_reaches_the_reference_error() {
        let options = SynthOptions {
            closed: Some(false),
            input_range: Some(PI),
            harmonics: Some(2),
            ..SynthOptions::default()
        };
        let found = synthesize(&eq_6_33(100), &options).unwrap();
        let best = &found.results[0];
        eprintln!(
            "eq. 6.33: I = {:.3e} (reference 0.0016), fit_error {:.2e}",
            best.structural_error, best.fit_error
        );
        assert!(best.structural_error <= 0.0016);
        assert!(best.mechanism.linkage.validate().is_ok());
        let ratios = best.ratios.iter().chain([&1.0]);
        let (lo, hi) = ratios.fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
        assert!(hi / lo <= 5.0 + 1e-9, "eq. 6.32");
    }

    #[test]
    fn the_default_order_fits_best_and_few_points_lower_it() {
        let path = eq_6_33(100);
        let open = |harmonics| SynthOptions {
            closed: Some(false),
            input_range: Some(PI),
            harmonics,
            ..SynthOptions::default()
        };
        let chosen = synthesize(&path, &open(None)).unwrap();
        for p in AUTO_HARMONICS {
            let at = synthesize(&path, &open(Some(p))).unwrap();
            assert!(
                chosen.results[0].fit_error <= at.results[0].fit_error,
                "order {p}"
            );
        }
        assert!(chosen.note.is_none());
        // Seven points allow orders 2 and 3 only (2p + 1 coefficients each).
        let seven: Vec<Point> = path.iter().step_by(16).copied().collect();
        assert_eq!(seven.len(), 7);
        let few = synthesize(&seven, &open(None)).unwrap();
        let note = few.note.unwrap();
        assert!(note.contains("[2, 3]"), "{note}");
        assert!(synthesize(&seven, &open(Some(5))).is_err());
    }

    #[test]
    fn straight_line_reaches_the_reference_error() {
        // From (0.5, 0) to (0.93, 0.25) at equal steps over an input range of 0.75π.
        let line: Vec<Point> = (0..100)
            .map(|i| {
                let s = i as f64 / 99.0;
                Point::new(0.5 + 0.43 * s, 0.25 * s)
            })
            .collect();
        for harmonics in [3, 4, 5] {
            let options = SynthOptions {
                closed: Some(false),
                input_range: Some(0.75 * PI),
                harmonics: Some(harmonics),
                ..SynthOptions::default()
            };
            let found = synthesize(&line, &options).unwrap();
            let best = &found.results[0];
            eprintln!(
                "straight line, {harmonics} harmonics: I = {:.3e} (reference 0.0015-0.0017), \
                 fit_error {:.2e}",
                best.structural_error, best.fit_error
            );
            assert!(best.structural_error <= 0.0017);
        }
    }

    #[test]
    fn seeds_refine_to_the_nearby_design() {
        let m = linkage(TABLE_6_2);
        let path = timed_path(&m, 0.0, TAU, 64, true);
        let seed = DesignPoint {
            ratios: [0.57, 0.70, 0.95],
            phi0: 0.2,
            branch: Branch::Minus,
        };
        let options = SynthOptions {
            start: Start::Seeds(vec![seed]),
            ..SynthOptions::default()
        };
        let found = synthesize(&path, &options).unwrap();
        assert_eq!(found.method, "seeds");
        assert!(found
            .results
            .iter()
            .any(|r| worst_relative_error(&r.parameters, TABLE_6_2) < 5e-3));
    }

    #[test]
    fn arc_length_timing_recovers_a_uniformly_traced_circle() {
        // A circle sampled at unequal steps: as timed, no crank traces it so; re-spaced by
        // arc length, the crank itself (coupler point at A) does.
        let path: Vec<Point> = (0..80)
            .map(|i| {
                let u = i as f64 / 80.0;
                let t = TAU * (u + 0.04 * (TAU * u).sin());
                Point::new(1.0 + 2.0 * t.cos(), -1.0 + 2.0 * t.sin())
            })
            .collect();
        let run = |timing| {
            let options = SynthOptions {
                timing,
                results: 1,
                ..SynthOptions::default()
            };
            synthesize(&path, &options).unwrap().results[0].clone()
        };
        let (given, arc) = (run(Timing::InputAngle), run(Timing::ArcLength));
        eprintln!(
            "circle: I as timed {:.2e}, by arc length {:.2e}",
            given.structural_error, arc.structural_error
        );
        assert!(arc.structural_error < 1e-6 && given.structural_error > 1e-4);
        assert!(arc.fit_error < 1e-3);
    }

    #[test]
    fn timing_cognate_traces_the_same_path_at_the_same_input_angles() {
        let m = linkage(TABLE_6_2);
        let path = timed_path(&m, 0.0, TAU, 100, true);
        let options = SynthOptions::default();
        let task = TimedTask::from_points(&path, &options).unwrap();
        let x = DesignPoint {
            ratios: [6.0 / 11.0, 8.0 / 11.0, 10.0 / 11.0],
            phi0: 0.0,
            branch: Branch::Minus,
        };
        let design = task.design(&x).unwrap();
        let cognate = task.design(&design.timing_cognate().unwrap()).unwrap();
        assert!(cognate.structural_error < 1e-9);
        for i in 0..12 {
            let t = TAU * i as f64 / 12.0;
            let p = m.position(t, Branch::Minus).unwrap().coupler_point;
            let q = cognate
                .linkage
                .position(cognate.parameters.phi0 + t, cognate.point.branch)
                .unwrap()
                .coupler_point;
            assert!((p - q).norm() < 1e-6, "at {t}: {p} vs {q}");
        }
    }

    #[test]
    fn bad_options_are_errors_not_panics() {
        let m = linkage(TABLE_6_2);
        let path = timed_path(&m, 0.0, TAU, 30, true);
        let bad = [
            SynthOptions {
                harmonics: Some(1),
                ..SynthOptions::default()
            },
            SynthOptions {
                kmax: 1.0,
                ..SynthOptions::default()
            },
            SynthOptions {
                results: 0,
                ..SynthOptions::default()
            },
            SynthOptions {
                closed: Some(false),
                input_range: Some(0.0),
                ..SynthOptions::default()
            },
            SynthOptions {
                closed: Some(true),
                input_range: Some(1.0),
                ..SynthOptions::default()
            },
        ];
        for (i, options) in bad.iter().enumerate() {
            assert!(
                matches!(synthesize(&path, options), Err(Error::Option { .. })),
                "case {i}"
            );
        }
        let few = SynthOptions {
            harmonics: Some(10),
            ..SynthOptions::default()
        };
        assert!(matches!(
            synthesize(&path[..12], &few),
            Err(Error::Degenerate(_))
        ));
        let same = vec![Point::new(1.0, 1.0); 10];
        assert!(matches!(
            synthesize(&same, &SynthOptions::default()),
            Err(Error::Degenerate(_))
        ));
        let nan = vec![Point::new(f64::NAN, 1.0); 10];
        assert!(synthesize(&nan, &SynthOptions::default()).is_err());
    }
}
