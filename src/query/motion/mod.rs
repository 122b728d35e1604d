//! Motion queries (chapters 7 and 8): which body points of a task motion follow
//! mechanically realizable constraint curves, and which pairs of them make 1-dof mechanisms.
//!
//! 1. An [error map](crate::identify::error_map) over a body region matches every grid
//!    point's trajectory against every library family.
//! 2. Each family's best separated minima of the map seed least-squares fits of the exact
//!    constraint (chapter 7.5): circle or arc, line, ellipse, or a placed and refined
//!    four-bar coupler curve. The region-wide least-squares searches of
//!    [`crate::identify`] (circle, line, ellipse, and the map's best coupler curve) run
//!    too, without the map's grid, and both are reported.
//! 3. Pairs of distinct, separated constraints become mechanisms of the
//!    [catalogue](crate::mechanism::assembly), verified by assembling them at every task
//!    pose, and are ranked: those that pass their verification first, each group by the
//!    information criterion of its pose residuals ([`Criterion`]).

mod gather;
mod rank;

use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::identify::burmester::{burmester, BurmesterReport};
use crate::identify::least_squares::{check_region, check_scale};
use crate::identify::{
    constraints_near, error_map, motion_scale, parameters, ErrorMap, PointConstraint,
};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::Linkage;
use crate::kinematics::motion::{BSplineMotion, Motion};
use crate::library::atlas::Atlas;
use crate::limits::{task_size, within, GRID, MAX_TASK_POINTS, MIN_MOTION_POSES, RESULTS};
use crate::lines::identify::{identify_lines, LineOptions, LineReport};
use crate::lines::LineConstraint;
use crate::mechanism::assembly::{assemble, Assembly};
use crate::mechanism::bounds::{assembly_figures, DesignBounds, DesignFigures};
use crate::mechanism::general::of_assembly;
use crate::shape::curve::Closure;
use crate::shape::descriptor::DescriptorKind;

use super::path::LibrarySummary;
use super::{damaged_note, is_zero, Criterion};
use gather::{constraints, identify_report, same_constraint, SAME_POINT};
pub use rank::{dimensions, pose_criterion, RESIDUALS_PER_POSE};
use rank::{mechanisms, Ranked};

/// Options of a motion query.
#[derive(Clone, Debug)]
pub struct MotionQueryOptions {
    /// Body region `[x0, y0, x1, y1]` (moving frame) the maps cover; by default the square
    /// of half-side 3 × the motion size about the moving-frame origin.
    pub region: Option<[f64; 4]>,
    /// Grid points per side of the maps. Default 100 (the reference's).
    pub grid: usize,
    /// Descriptor whose tree gives each point's candidates. Default position.
    pub descriptor: DescriptorKind,
    /// Mechanisms wanted. Default 10.
    pub results: usize,
    /// Nearest library entries aligned per grid point (for the position descriptor, by the
    /// nearer traversal direction). Default 2.
    pub candidates: usize,
    /// Map minima refined per family (circles and arcs: at least 8 on an open motion).
    /// Default 3.
    pub minima: usize,
    /// Also identify line constraints (chapter 10) and pair them with cranks. Default off.
    pub lines: bool,
    /// Design constraints every mechanism answered must satisfy.
    pub bounds: DesignBounds,
}

impl MotionQueryOptions {
    /// Checks the documented ranges ([`crate::limits`]).
    pub fn validate(&self) -> Result<()> {
        if let Some(region) = self.region {
            check_region(region)?;
        }
        within("--grid", self.grid, GRID)?;
        within("-k", self.results, RESULTS)?;
        within("candidates", self.candidates, 1..=1_000)?;
        within("minima", self.minima, 1..=100)?;
        self.bounds.validate()
    }
}

impl Default for MotionQueryOptions {
    fn default() -> Self {
        Self {
            region: None,
            grid: 100,
            descriptor: DescriptorKind::Position,
            results: 10,
            candidates: 2,
            minima: 3,
            lines: false,
            bounds: DesignBounds::default(),
        }
    }
}

/// The task motion as the report describes it.
#[derive(Clone, Debug, Serialize)]
pub struct MotionTaskSummary {
    /// Always `motion`.
    pub kind: &'static str,
    /// Poses.
    pub poses: usize,
    /// The poses the constraints were identified, ranked and verified on: all of them up to
    /// [`IDENTIFY_POSES`], else that many evenly spaced ([`identification_poses`]).
    pub identified_on: usize,
    /// Whether the motion is periodic.
    pub closed: bool,
    /// The size constraint errors are divided by: the RMS radius of the moving-frame
    /// origin's trajectory.
    pub scale: f64,
}

/// A map's best point of one family.
#[derive(Clone, Debug, Serialize)]
pub struct MapBest {
    /// The body point (a grid point).
    pub body_point: [f64; 2],
    /// Its alignment error with the family's best library entry.
    pub alignment_error: f64,
}

/// One family's best point found two ways: from the error map (then refined), and by the
/// region-wide least-squares search without a grid (chapter 7.5).
#[derive(Clone, Debug, Serialize)]
pub struct Identified {
    /// Constraint family.
    pub family: &'static str,
    /// The map's best grid point of the family.
    pub map: Option<MapBest>,
    /// The best constraint refined from the map's minima.
    pub refined: Option<PointConstraint>,
    /// The least-squares search's constraint.
    pub least_squares: Option<PointConstraint>,
    /// Distance between the two methods' body points over the motion size.
    pub agreement: Option<f64>,
}

/// One ranked mechanism. Its JSON is the assembly's fields beside the rank and the rest,
/// with the `linkage` inside the `mechanism` object (as a path answer's), not beside it.
#[derive(Clone, Debug)]
pub struct MotionResult {
    /// 1-based rank.
    pub rank: usize,
    /// The mechanism, its constraints and their verification.
    pub assembly: Assembly,
    /// Whether it passed its verification: it assembles near every task pose (on a noisy
    /// task, all but one in 25), follows them on one branch in order, is no change-point
    /// linkage, deviates from the task no farther than its constraints' errors and the
    /// noise explain, and its constraints are determined by the poses. Every result that passed ranks above every one that did not.
    pub passed: bool,
    /// Why it did not pass, in this order: `unassembled`, `order-defect`, `branch-changes`,
    /// `change-point`, `deviation`, `undetermined` (the guide's "How motion results are
    /// ranked"). Omitted when it passed.
    pub failures: Vec<&'static str>,
    /// The information criterion it is ranked by within its group.
    pub criterion: Criterion,
    /// Its figures against the design bounds (whether or not any were given).
    pub design: DesignFigures,
    /// A revolute mechanism (a four-bar; a six-bar whose follower is on a circle or arc) in
    /// the general linkage form at the first task pose where it assembles
    /// ([`crate::mechanism::general::of_assembly`]), serialized inside the `mechanism`
    /// object; omitted for the others and where it assembles at no task pose.
    pub linkage: Option<Linkage>,
}

impl Serialize for MotionResult {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        use crate::mechanism::assembly::{Assembled, Constraint, Defects, Spread, Verification};
        /// The mechanism object: its dimensions, then its general form.
        #[derive(Serialize)]
        struct WithLinkage<'a> {
            #[serde(flatten)]
            mechanism: &'a Assembled,
            #[serde(skip_serializing_if = "Option::is_none")]
            linkage: Option<&'a Linkage>,
        }
        /// The assembly's fields (every one: the pattern below names them all), its
        /// mechanism with the linkage, and the result's own.
        #[derive(Serialize)]
        struct Document<'a> {
            rank: usize,
            #[serde(rename = "type")]
            type_name: &'static str,
            error: f64,
            constraints: &'a [Constraint; 2],
            mechanism: WithLinkage<'a>,
            verification: &'a Verification,
            #[serde(skip_serializing_if = "Option::is_none")]
            defects: Option<&'a Defects>,
            #[serde(skip_serializing_if = "Option::is_none")]
            spread: Option<&'a Spread>,
            #[serde(skip_serializing_if = "std::ops::Not::not")]
            undetermined: bool,
            passed: bool,
            #[serde(skip_serializing_if = "<[_]>::is_empty")]
            failures: &'a [&'static str],
            criterion: &'a Criterion,
            design: &'a DesignFigures,
        }
        let Assembly {
            type_name,
            error,
            constraints,
            mechanism,
            verification,
            defects,
            spread,
            undetermined,
        } = &self.assembly;
        Document {
            rank: self.rank,
            type_name,
            error: *error,
            constraints,
            mechanism: WithLinkage {
                mechanism,
                linkage: self.linkage.as_ref(),
            },
            verification,
            defects: defects.as_ref(),
            spread: spread.as_ref(),
            undetermined: *undetermined,
            passed: self.passed,
            failures: &self.failures,
            criterion: &self.criterion,
            design: &self.design,
        }
        .serialize(serializer)
    }
}

/// A motion query's answer (DESIGN JSON contract).
#[derive(Clone, Debug, Serialize)]
pub struct MotionReport {
    /// The task.
    pub query: MotionTaskSummary,
    /// Body region of the maps.
    pub region: [f64; 4],
    /// Grid points per side.
    pub grid: usize,
    /// Descriptor of the maps.
    pub descriptor: &'static str,
    /// The library.
    pub library: LibrarySummary,
    /// Wall time (library open), milliseconds.
    pub elapsed_ms: f64,
    /// Each family's best point, by map and by least squares.
    pub identified: Vec<Identified>,
    /// Ranked mechanisms.
    pub results: Vec<MotionResult>,
    /// Line constraints, with `--lines`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lines: Option<LineReport>,
    /// Precision poses (4 or 5): the Burmester curves or points ([`crate::identify::burmester`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub burmester: Option<BurmesterReport>,
    /// The noise of the task estimated from the residuals: the smallest RMS constraint error
    /// of a determined constraint, corrected for its fitted parameters (see [`noise_estimate`]);
    /// over the motion size. Absent when no constraint is determined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<f64>,
    /// Remarks on the answer: undetermined constraints, precision poses, a best mechanism
    /// whose error is large ([`LARGE_ERROR`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Candidate library entries that could not be read or regenerated from their stored
    /// parameters and were left out (the library looks damaged: a note says to run
    /// `kinatlas verify`). Omitted when none.
    #[serde(skip_serializing_if = "is_zero")]
    pub damaged: usize,
    /// The error map.
    #[serde(skip)]
    pub map: ErrorMap,
}

/// A best mechanism whose error exceeds this (1% of the motion size) gets a note: it follows
/// the task only roughly, several times the 0.1–0.5% noise of measured poses.
pub const LARGE_ERROR: f64 = 0.01;

/// A best mechanism whose pivots' spread on a noisy task exceeds this (1% of the motion
/// size) gets a note: the poses fix them only to a few percent (three spreads).
pub const LOOSE_PIVOTS: f64 = 0.01;

/// Most poses a motion query works on: a longer motion is identified, ranked and verified on
/// this many evenly spaced of its poses ([`identification_poses`]). The work of every step
/// (error-map trajectories, least-squares fits, four-bar refinement, assembly at every
/// pose) grows with the poses — a query of 100,000 poses took 254 s at `--grid 10` — while
/// 1,000 poses already sample a smooth motion far finer than its constraints' shapes, and the
/// error map's trajectories of 4,096 grid points at a time stay within 66 MB.
pub const IDENTIFY_POSES: usize = 1_000;

/// The indexes of the poses a query of `n` poses works on: all when `n <=`
/// [`IDENTIFY_POSES`], else that many evenly spaced, the first included (and the last on
/// an open motion; a closed one is spaced evenly over its cycle).
pub fn identification_poses(n: usize, closed: bool) -> Vec<usize> {
    if n <= IDENTIFY_POSES {
        return (0..n).collect();
    }
    let m = IDENTIFY_POSES;
    if closed {
        (0..m).map(|i| i * n / m).collect()
    } else {
        (0..m).map(|i| i * (n - 1) / (m - 1)).collect()
    }
}

/// The motion a query works on ([`identification_poses`]): `motion` itself when short.
fn identification_motion(motion: &Motion) -> Result<std::borrow::Cow<'_, Motion>> {
    let all = motion.poses();
    if all.len() <= IDENTIFY_POSES {
        return Ok(std::borrow::Cow::Borrowed(motion));
    }
    let poses = identification_poses(all.len(), motion.is_closed())
        .into_iter()
        .map(|i| all[i])
        .collect();
    Ok(std::borrow::Cow::Owned(Motion::new(
        poses,
        motion.is_closed(),
    )?))
}

/// Tasks of at most this many poses are precision poses: open unless said otherwise.
pub const PRECISION_POSES: usize = 5;

/// The task motion from its poses: as given (closed when `closed` says so, else as the
/// frame origin's path looks), or with `bspline = Some(n)` the uniform rational cubic
/// B-spline motion they control (chapter 2.4; periodic unless `closed == Some(false)`)
/// sampled at `n` poses.
pub fn task_motion(
    poses: Vec<Pose>,
    closed: Option<bool>,
    bspline: Option<usize>,
) -> Result<Motion> {
    match bspline {
        Some(n) => {
            within("--bspline", n, MIN_MOTION_POSES..=MAX_TASK_POINTS)?;
            BSplineMotion::of_controls(&poses, closed.unwrap_or(true))?.sample(n)
        }
        // A handful of precision poses is a sequence, not a cycle: open unless told.
        None if poses.len() <= PRECISION_POSES => {
            let closed = closed.unwrap_or(false);
            Motion::new(poses, closed)
        }
        None => {
            let origins: Vec<Point> = poses.iter().map(|p| Point::new(p.x, p.y)).collect();
            Motion::new(poses, Closure::of(&origins, closed).closed)
        }
    }
}

/// The default body region: the square of half-side 3 × `scale` about the origin.
pub fn default_region(scale: f64) -> [f64; 4] {
    let h = 3.0 * scale;
    [-h, -h, h, h]
}

/// Answers a task motion with ranked mechanisms (see the module docs).
///
/// [`crate::error::Error::Degenerate`] when the moving-frame origin does not move (constraint errors
/// are divided by its RMS radius); [`crate::error::Error::InvalidOption`] for a bad region or grid.
pub fn query_motion(
    atlas: &Atlas,
    motion: &Motion,
    options: &MotionQueryOptions,
) -> Result<MotionReport> {
    let start = Instant::now();
    options.validate()?;
    task_size("poses", motion.poses().len(), MIN_MOTION_POSES)?;
    check_scale(motion)?;
    let given = motion.poses().len();
    let motion = &*identification_motion(motion)?;
    let scale = motion_scale(motion);
    let region = options.region.unwrap_or_else(|| default_region(scale));
    let map = error_map(
        atlas,
        motion,
        region,
        options.grid,
        options.descriptor,
        options.candidates,
    )?;
    let unusable = std::sync::atomic::AtomicUsize::new(map.unusable);
    let (mut distinct, mut least_squares) =
        constraints(atlas, motion, &map, region, options, &unusable)?;
    let damaged = unusable.into_inner();
    let burmester = burmester(motion, region)?;
    if let Some(b) = &burmester {
        // Five poses: the Burmester points are the exact circle points; searches may find
        // them too.
        let mut exact = b.points.clone();
        exact.retain(|c| c.error.is_finite());
        distinct.retain(|c| {
            !exact
                .iter()
                .any(|e| same_constraint(e, c, SAME_POINT * scale))
        });
        exact.append(&mut distinct);
        distinct = exact;
    }
    let poses = motion.poses().len();
    for c in distinct.iter_mut().chain(least_squares.iter_mut()) {
        c.undetermined = poses <= parameters(c.family);
    }
    // Determined constraints first, each group by error.
    distinct.sort_by(|a, b| {
        a.undetermined
            .cmp(&b.undetermined)
            .then(a.error.total_cmp(&b.error))
    });
    let noise = noise_estimate(&distinct, poses);
    let identified = identify_report(&map, &distinct, &least_squares, scale);
    let lines = if options.lines {
        let line_options = LineOptions {
            grid: options.grid,
            descriptor: options.descriptor,
            minima: options.minima,
            ..LineOptions::default()
        };
        Some(identify_lines(atlas, motion, &line_options)?)
    } else {
        None
    };
    let line_constraints: Vec<LineConstraint> = lines
        .iter()
        .flat_map(|l| l.constraints.iter().map(|r| r.constraint.clone()))
        .collect();

    let ranked = mechanisms(motion, &distinct, &line_constraints, scale, noise)?;
    let mut notes = notes(poses, &distinct, &ranked, burmester.as_ref(), scale);
    if given > poses {
        notes.push(format!(
            "{given} poses: the constraints were identified, ranked and verified on {poses} \
             evenly spaced of them (at most {IDENTIFY_POSES})"
        ));
    }
    let results: Vec<MotionResult> = ranked
        .into_iter()
        .map(|r| (assembly_figures(&r.assembly), r))
        .filter(|(design, r)| options.bounds.admits(r.assembly.type_name, design))
        .take(options.results)
        .enumerate()
        .map(|(i, (design, r))| MotionResult {
            rank: i + 1,
            passed: r.failures.is_empty(),
            failures: r.failures,
            criterion: r.criterion,
            // At the first task pose where it assembles (a six-bar's follower dyad may not
            // close at the first: its pin's nearest point on the coupler curve lies too
            // near the guide's centre there).
            linkage: motion
                .poses()
                .iter()
                .find_map(|pose| of_assembly(&r.assembly, pose)),
            assembly: r.assembly,
            design,
        })
        .collect();
    if let Some(note) = failed_note(&results) {
        notes.push(note);
    }
    if !options.bounds.is_empty() && results.len() < options.results {
        notes.push(format!(
            "{} mechanisms assembled from the task's constraints are within the design bounds",
            results.len()
        ));
    }
    if damaged > 0 {
        notes.push(damaged_note(damaged));
    }

    Ok(MotionReport {
        query: MotionTaskSummary {
            kind: "motion",
            poses: given,
            identified_on: poses,
            closed: motion.is_closed(),
            scale,
        },
        region,
        grid: options.grid,
        descriptor: options.descriptor.name(),
        library: LibrarySummary {
            file: atlas.path().display().to_string(),
            entries: atlas.info().entries,
        },
        elapsed_ms: start.elapsed().as_secs_f64() * 1e3,
        identified,
        results,
        lines,
        burmester,
        noise,
        notes,
        damaged,
        map,
    })
}

/// The noise of the task from the residuals: the best determined constraint's RMS error
/// `e` with `p` curve parameters and the body point's two, `e √(n / (n − p − 2))` — the
/// unbiased estimate of the residual standard deviation (each fitted parameter takes one
/// degree of freedom). `None` when no determined constraint has spare poses.
pub fn noise_estimate(constraints: &[PointConstraint], poses: usize) -> Option<f64> {
    constraints
        .iter()
        .filter(|c| !c.undetermined && c.error.is_finite())
        .filter_map(|c| {
            let k = parameters(c.family) + 2;
            (poses > k).then(|| c.error * (poses as f64 / (poses - k) as f64).sqrt())
        })
        .min_by(f64::total_cmp)
}

/// The report's notes.
fn notes(
    poses: usize,
    constraints: &[PointConstraint],
    ranked: &[Ranked],
    burmester: Option<&BurmesterReport>,
    scale: f64,
) -> Vec<String> {
    let mut out = Vec::new();
    let mut loose: Vec<&str> = constraints
        .iter()
        .filter(|c| c.undetermined)
        .map(|c| c.family)
        .collect();
    loose.sort_unstable();
    loose.dedup();
    if !loose.is_empty() {
        out.push(format!(
            "{poses} poses do not determine {} constraints (a family of p parameters needs \
             more than p poses): they are marked undetermined and rank after the others",
            loose.join(", ")
        ));
    }
    if let Some(b) = burmester {
        if b.poses == 4 {
            out.push(
                "4 precision poses: every circle point of `burmester.circle_point_curve` is \
                 exact with its centre; any two make a four-bar through the poses"
                    .into(),
            );
        } else {
            out.push(format!(
                "5 precision poses: {} real Burmester points",
                b.points.len()
            ));
        }
    }
    if let Some(best) = ranked.first().map(|r| &r.assembly) {
        if best.error > LARGE_ERROR {
            out.push(format!(
                "the best mechanism's constraint error is {:.2}% of the motion size, above \
                 the {:.0}% counted as large: it follows the task only roughly",
                100.0 * best.error,
                100.0 * LARGE_ERROR
            ));
        }
        let loose = best.spread.as_ref().map_or(0.0, |s| s.largest(scale));
        if loose > LOOSE_PIVOTS {
            out.push(format!(
                "the poses fix the best mechanism's pivots only to {:.1}% of the motion size \
                 (one standard deviation, the Cramér–Rao bound at the estimated noise; \
                 `spread`): more poses, or poses over more of its motion, fix them closer",
                100.0 * loose
            ));
        }
    }
    out
}

/// The note of results some of which failed their verification: how many, and why.
fn failed_note(results: &[MotionResult]) -> Option<String> {
    let failed: Vec<&MotionResult> = results.iter().filter(|r| !r.passed).collect();
    if failed.is_empty() {
        return None;
    }
    let mut reasons: Vec<(&str, usize)> = Vec::new();
    for f in failed.iter().flat_map(|r| &r.failures) {
        match reasons.iter_mut().find(|(name, _)| name == f) {
            Some((_, n)) => *n += 1,
            None => reasons.push((f, 1)),
        }
    }
    let reasons: Vec<String> = reasons
        .iter()
        .map(|(name, n)| format!("{n} {name}"))
        .collect();
    Some(format!(
        "{} of the {} mechanisms failed their verification ({}) and rank after every one that \
         passed (`passed`, `failures`)",
        failed.len(),
        results.len(),
        reasons.join(", ")
    ))
}

/// The mechanism two body points make (the explorer's two pins): each point's best
/// constraint ([`constraints_near`]), paired by the catalogue and verified.
pub fn assemble_pins(motion: &Motion, pins: [Point; 2]) -> Result<Assembly> {
    let best = |i: usize| -> Result<PointConstraint> {
        constraints_near(motion, pins[i])
            .into_iter()
            .min_by(|a, b| a.error.total_cmp(&b.error))
            .ok_or_else(|| {
                Error::Degenerate(format!("no constraint fits the trajectory of points[{i}]"))
            })
    };
    let (a, b) = (best(0)?, best(1)?);
    assemble(motion, &a, &b).ok_or_else(|| {
        Error::Degenerate(format!(
            "a {} pin and a {} pin make no mechanism of the catalogue (or the pins coincide)",
            a.family, b.family
        ))
    })
}

#[cfg(test)]
mod identification_tests {
    use super::*;

    /// A long motion is worked on at most [`IDENTIFY_POSES`] evenly spaced poses: the first,
    /// the last of an open motion, steps that differ by at most one.
    #[test]
    fn identification_subset_is_bounded_and_even() {
        assert_eq!(
            identification_poses(500, true),
            (0..500).collect::<Vec<_>>()
        );
        for (n, closed) in [
            (1_001, false),
            (100_000, true),
            (100_000, false),
            (2_345, true),
        ] {
            let picked = identification_poses(n, closed);
            assert_eq!(picked.len(), IDENTIFY_POSES, "{n}");
            assert_eq!(picked[0], 0);
            if !closed {
                assert_eq!(picked[IDENTIFY_POSES - 1], n - 1);
            }
            let steps: Vec<usize> = picked.windows(2).map(|w| w[1] - w[0]).collect();
            let (lo, hi) = (steps.iter().min().unwrap(), steps.iter().max().unwrap());
            assert!(*lo >= 1 && hi - lo <= 1, "{n}: steps {lo}..{hi}");
            assert!(*picked.last().unwrap() < n);
        }
    }
}
