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
//!    [catalogue](crate::mechanism::assembly), verified by assembling them at every task pose, and are
//!    ranked by their constraint errors (simpler mechanisms win near-ties).

use crate::mechanism::bounds::{assembly_figures, DesignBounds, DesignFigures};
use std::time::Instant;

use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;

use super::path::{normalize, LibrarySummary};
use crate::error::{Error, Result};
use crate::identify::burmester::{burmester, BurmesterReport};
use crate::identify::least_squares::{check_region, check_scale};
use crate::identify::{
    best_circle_point, best_coupler_point, best_ellipse_point, circle_point_from, constraint_error,
    ellipse_points, error_map, line_point_from, line_points, motion_scale, parameters, ErrorMap,
    FixedCurve, PointConstraint,
};
use crate::kinematics::geom::{Equiform, Point, Pose};
use crate::kinematics::motion::{BSplineMotion, Motion};
use crate::library::atlas::{Atlas, Directions};
use crate::library::family::FamilyKind;
use crate::library::mechanism::Mechanism;
use crate::limits::{task_size, within, GRID, MAX_TASK_POINTS, MIN_MOTION_POSES, RESULTS};
use crate::lines::identify::{identify_lines, Generator, LineOptions, LineReport};
use crate::lines::LineConstraint;
use crate::mechanism::assembly::{
    assemble, assemble_conic_swivel, assemble_crank_conic, assemble_inverted, Assembled, Assembly,
    Constraint, Spread,
};
use crate::mechanism::defects::defects;
use crate::mechanism::fit::{refine, RefineOptions};
use crate::mechanism::pose_fit::{refine_slider_crank, spread};
use crate::shape::align::{align, curve_spectrum, AlignOptions};
use crate::shape::curve::{Closure, Curve};
use crate::shape::descriptor::index_vector;
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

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
pub struct MotionSummary {
    /// Always `motion`.
    pub kind: &'static str,
    /// Poses.
    pub poses: usize,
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

/// One ranked mechanism.
#[derive(Clone, Debug, Serialize)]
pub struct MotionResult {
    /// 1-based rank.
    pub rank: usize,
    /// The mechanism, its constraints and their verification.
    #[serde(flatten)]
    pub assembly: Assembly,
    /// Its figures against the design bounds (whether or not any were given).
    pub design: DesignFigures,
}

/// A motion query's answer (DESIGN JSON contract).
#[derive(Clone, Debug, Serialize)]
pub struct MotionReport {
    /// The task.
    pub query: MotionSummary,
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
    /// The error map.
    #[serde(skip)]
    pub map: ErrorMap,
}

/// Circle and arc minima refined on an open motion, at least.
const OPEN_ARC_MINIMA: usize = 8;
/// Map minima closer than this fraction of the region's diagonal are one.
const MINIMA_SEPARATION: f64 = 0.05;
/// Constraints whose body points are closer than this fraction of the motion size are one.
const SAME_POINT: f64 = 1e-3;
/// Pins closer than this fraction of the motion size do not make a mechanism.
const PIN_SEPARATION: f64 = 0.05;
/// Line points of separated directions searched over the region ([`line_points`]).
const LINE_POINTS: usize = 2;
/// Refinement steps of a coupler-curve constraint's four-bar.
const FOUR_BAR_ITERATIONS: usize = 20;
/// Constraints paired into mechanisms, best first.
const PAIRED: usize = 16;
/// Circles and ellipses larger than this many motion sizes are lines in all but name.
const LARGEST: f64 = 100.0;
/// Ellipses whose axes differ by less than this fraction are circles.
const ROUND: f64 = 1e-3;
/// Errors below this count as equal when ranking (the numerical floor).
const ERROR_FLOOR: f64 = 1e-7;
/// Each step of mechanism complexity multiplies the ranking error by this.
const COMPLEXITY_STEP: f64 = 2.0;
/// A mechanism that does not follow the task on one branch, or whose input cannot take it
/// through the poses in order, multiplies it by this.
const BROKEN: f64 = 10.0;
/// A best mechanism whose error exceeds this (1% of the motion size) gets a note: it follows
/// the task only roughly, several times the 0.1–0.5% noise of measured poses.
pub const LARGE_ERROR: f64 = 0.01;
/// A best mechanism whose pivots' spread on a noisy task exceeds this (1% of the motion
/// size) gets a note: the poses fix them only to a few percent (three spreads).
pub const LOOSE_PIVOTS: f64 = 0.01;
/// A task whose estimated noise exceeds this (of the motion size) is noisy.
const NOISY: f64 = 1e-4;
/// On a noisy task, one pose in this many may be out of a mechanism's reach.
const UNREACHED: usize = 25;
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
            let spline = if closed.unwrap_or(true) {
                BSplineMotion::periodic(&poses)
            } else {
                BSplineMotion::open(&poses)
            };
            spline
                .map_err(|e| {
                    Error::Degenerate(format!(
                        "not the control positions of a B-spline motion: {e}"
                    ))
                })?
                .sample(n)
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
    let (mut distinct, mut least_squares) = constraints(atlas, motion, &map, region, options);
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

    let assemblies = mechanisms(motion, &distinct, &line_constraints, scale, noise);
    let mut notes = notes(poses, &distinct, &assemblies, burmester.as_ref(), scale);
    let results: Vec<MotionResult> = assemblies
        .into_iter()
        .map(|assembly| (assembly_figures(&assembly), assembly))
        .filter(|(design, a)| options.bounds.admits(a.type_name, design))
        .take(options.results)
        .enumerate()
        .map(|(i, (design, assembly))| MotionResult {
            rank: i + 1,
            assembly,
            design,
        })
        .collect();
    if !options.bounds.is_empty() && results.len() < options.results {
        notes.push(format!(
            "{} mechanisms assembled from the task's constraints are within the design bounds",
            results.len()
        ));
    }

    Ok(MotionReport {
        query: MotionSummary {
            kind: "motion",
            poses: motion.poses().len(),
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
    assemblies: &[Assembly],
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
    if let Some(best) = assemblies.first() {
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

impl MotionReport {
    /// The report as plain-text tables.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let q = &self.query;
        let _ = writeln!(
            s,
            "motion: {} poses, {}, size {:.4}; region [{:.3}, {:.3}, {:.3}, {:.3}], {} x {} grid, \
             descriptor {}; {:.0} ms",
            q.poses,
            if q.closed { "closed" } else { "open" },
            q.scale,
            self.region[0],
            self.region[1],
            self.region[2],
            self.region[3],
            self.grid,
            self.grid,
            self.descriptor,
            self.elapsed_ms
        );
        let _ = writeln!(
            s,
            "\nbest points (error: RMS distance to the curve / motion size)"
        );
        let _ = writeln!(
            s,
            "{:<9} {:>22} {:>10}   {:>22} {:>10}   {:>22} {:>10}",
            "family", "map point", "map err", "refined point", "error", "least squares", "error"
        );
        let point = |p: [f64; 2]| format!("({:.4}, {:.4})", p[0], p[1]);
        for id in &self.identified {
            let map = id.map.as_ref().map_or(("-".into(), "-".into()), |m| {
                (point(m.body_point), format!("{:.2e}", m.alignment_error))
            });
            let c = |c: &Option<PointConstraint>| {
                c.as_ref().map_or(("-".into(), "-".into()), |c| {
                    (point(c.body_point), format!("{:.2e}", c.error))
                })
            };
            let (r, l) = (c(&id.refined), c(&id.least_squares));
            let _ = writeln!(
                s,
                "{:<9} {:>22} {:>10}   {:>22} {:>10}   {:>22} {:>10}",
                id.family, map.0, map.1, r.0, r.1, l.0, l.1
            );
        }
        let _ = writeln!(s, "\nmechanisms");
        if self.results.is_empty() {
            let _ = writeln!(
                s,
                "  none: no two separated constraints make a catalogued mechanism"
            );
        }
        for r in &self.results {
            let a = &r.assembly;
            let v = &a.verification;
            let _ = writeln!(
                s,
                "{:>2}. {:<19} error {:.2e}   re-assembled: position {:.2e}, angle {:.2e} rad{}",
                r.rank,
                a.type_name,
                a.error,
                v.position_deviation,
                v.orientation_deviation,
                if v.follows() {
                    String::new()
                } else {
                    format!(
                        ", {} poses unassembled, {} branch changes",
                        v.unassembled, v.branch_changes
                    )
                }
            );
            for c in &a.constraints {
                let (body, fixed) = match c {
                    Constraint::Point(c) => (point(c.body_point), describe_fixed(&c.fixed)),
                    Constraint::Line(c) => (line(c.body_line), describe_tangent(&c.fixed)),
                };
                let _ = writeln!(
                    s,
                    "      {:<8} body {:>22}  {}  error {:.2e}",
                    c.family(),
                    body,
                    fixed,
                    c.error()
                );
            }
            if let Some(spread) = &a.spread {
                let _ = writeln!(s, "      spread   {}", describe_spread(spread));
            }
        }
        if let Some(lines) = &self.lines {
            let _ = writeln!(
                s,
                "\nline constraints (body line [cos b, sin b, l]; error: RMS gap to the curve / motion size)"
            );
            if lines.constraints.is_empty() {
                let _ = writeln!(s, "  none");
            }
            for r in lines.constraints.iter().take(LINES_SHOWN) {
                let c = &r.constraint;
                let _ = writeln!(
                    s,
                    "{:>2}. {:<8} body {:>28}  {}  error {:.2e}  ({})",
                    r.rank,
                    c.family,
                    line(c.body_line),
                    describe_tangent(&c.fixed),
                    c.error,
                    r.methods.join(", ")
                );
            }
        }
        s
    }
}

/// Line constraints listed in the table.
const LINES_SHOWN: usize = 10;

fn line(l: [f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", l[0], l[1], l[2])
}

/// A line constraint's fixed curve in words.
fn describe_tangent(fixed: &crate::lines::TangentCurve) -> String {
    use crate::lines::TangentCurve;
    let p = |a: &[f64; 2]| format!("({:.4}, {:.4})", a[0], a[1]);
    match fixed {
        TangentCurve::Point { point } => format!("through {}", p(point)),
        TangentCurve::Circle { center, radius } => {
            format!(
                "tangent to circle centre {} radius {:.4}",
                p(center),
                radius
            )
        }
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => format!(
            "tangent to ellipse centre {} semi-axes {:.4}, {:.4} at {:.4} rad",
            p(center),
            semi_axes[0],
            semi_axes[1],
            angle
        ),
        TangentCurve::Hyperbola {
            center,
            semi_axes,
            angle,
        } => format!(
            "tangent to hyperbola centre {} semi-axes {:.4}, {:.4} at {:.4} rad",
            p(center),
            semi_axes[0],
            semi_axes[1],
            angle
        ),
        TangentCurve::Parabola {
            vertex,
            angle,
            focal_length,
        } => format!(
            "tangent to parabola vertex {} focal length {:.4}, axis at {:.4} rad",
            p(vertex),
            focal_length,
            angle
        ),
    }
}

/// The fixed curve in words.
fn describe_fixed(fixed: &FixedCurve) -> String {
    let p = |a: &[f64; 2]| format!("({:.4}, {:.4})", a[0], a[1]);
    match fixed {
        FixedCurve::Circle { center, radius } => {
            format!("circle centre {} radius {:.4}", p(center), radius)
        }
        FixedCurve::Arc {
            center,
            radius,
            angles,
        } => format!(
            "arc centre {} radius {:.4} over [{:.3}, {:.3}]",
            p(center),
            radius,
            angles[0],
            angles[1]
        ),
        FixedCurve::Line { point, direction } => {
            format!("line through {} along {}", p(point), p(direction))
        }
        FixedCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => format!(
            "ellipse centre {} semi-axes {:.4}, {:.4} at {:.4} rad",
            p(center),
            semi_axes[0],
            semi_axes[1],
            angle
        ),
        FixedCurve::FourBar { mechanism } => {
            format!("coupler curve of {}", super::describe_mechanism(mechanism))
        }
    }
}

/// The distinct constraints of the motion, best first: refined from the map's minima and
/// found by the region-wide searches (the latter also returned alone).
fn constraints(
    atlas: &Atlas,
    motion: &Motion,
    map: &ErrorMap,
    region: [f64; 4],
    options: &MotionQueryOptions,
) -> (Vec<PointConstraint>, Vec<PointConstraint>) {
    let scale = motion_scale(motion);
    let diagonal = (region[2] - region[0]).hypot(region[3] - region[1]);
    let separation = MINIMA_SEPARATION * diagonal;
    let seeds = |family: &str| minima(map, family, options.minima, separation);

    // Constraints refined from the map's minima, each family in parallel. On an open motion
    // a rocker that swings little has a long, flat valley of near-arcs in its map, whose
    // grid minima are many: more of them seed the circle and arc fits.
    let arcs = if motion.is_closed() {
        options.minima
    } else {
        options.minima.max(OPEN_ARC_MINIMA)
    };
    let circle_seeds: Vec<Point> = minima(map, "circle", arcs, separation)
        .into_iter()
        .chain(minima(map, "arc", arcs, separation))
        .collect();
    let four_bar_seeds: Vec<Point> = seeds(FamilyKind::FourBar.name());
    let refine_from_map = || -> Vec<PointConstraint> {
        let jobs: Vec<Box<dyn Fn() -> Vec<PointConstraint> + Sync + Send + '_>> = vec![
            Box::new(|| {
                circle_seeds
                    .iter()
                    .filter_map(|p| circle_point_from(motion, *p).ok())
                    .collect()
            }),
            Box::new(|| {
                seeds("line")
                    .iter()
                    .filter_map(|p| line_point_from(motion, *p).ok())
                    .collect()
            }),
            Box::new(|| ellipse_points(motion, &seeds("ellipse")).unwrap_or_default()),
            Box::new(|| {
                four_bar_seeds
                    .par_iter()
                    .filter_map(|p| four_bar_point(atlas, motion, *p, options).ok().flatten())
                    .collect()
            }),
        ];
        jobs.par_iter().flat_map(|job| job()).collect()
    };
    // The least-squares searches over the region, without the map.
    let search_region = || -> Vec<PointConstraint> {
        // The coupler curve given to its search is the map's best four-bar, unplaced.
        let coupler = || {
            let entry = atlas
                .entry(map.best.get(FamilyKind::FourBar.name())?.entry)
                .ok()?;
            let curve =
                Mechanism::place(entry.family, &entry.params, &Equiform::identity()).ok()?;
            best_coupler_point(motion, &curve, region).ok()
        };
        // Two lines: an elliptical trammel has a line point in every direction, and its
        // two sliders must be found apart (`line_points`).
        let searches: [&(dyn Fn() -> Vec<PointConstraint> + Sync); 4] = [
            &|| best_circle_point(motion, region).into_iter().collect(),
            &|| line_points(motion, LINE_POINTS).unwrap_or_default(),
            &|| {
                best_ellipse_point(motion, region, &[])
                    .into_iter()
                    .collect()
            },
            &|| coupler().into_iter().collect(),
        ];
        searches.par_iter().flat_map(|search| search()).collect()
    };
    let (mut pool, least_squares) = rayon::join(refine_from_map, search_region);
    pool.extend(least_squares.iter().cloned());
    // A least-squares fit may run away from the region (a circle point running off to
    // a huge radius is a line point): keep body points near the region and curves of the
    // motion's size; an ellipse with equal axes is a circle, found as one.
    let near = |p: [f64; 2]| {
        let (cx, cy) = (0.5 * (region[0] + region[2]), 0.5 * (region[1] + region[3]));
        (p[0] - cx).hypot(p[1] - cy) <= diagonal
    };
    pool.retain(|c| {
        let sized = match c.fixed {
            FixedCurve::Circle { radius, .. } | FixedCurve::Arc { radius, .. } => {
                radius <= LARGEST * scale
            }
            FixedCurve::Ellipse {
                semi_axes: [a, b], ..
            } => a <= LARGEST * scale && b < a * (1.0 - ROUND),
            _ => true,
        };
        c.error.is_finite() && sized && near(c.body_point)
    });
    pool.sort_by(|a, b| a.error.total_cmp(&b.error));
    let mut distinct: Vec<PointConstraint> = Vec::new();
    for c in pool {
        if !distinct
            .iter()
            .any(|d| same_constraint(d, &c, SAME_POINT * scale))
        {
            distinct.push(c);
        }
    }
    (distinct, least_squares)
}

/// The catalogue's mechanisms from pairs of the best constraints, ranked.
fn mechanisms(
    motion: &Motion,
    distinct: &[PointConstraint],
    lines: &[LineConstraint],
    scale: f64,
    noise: Option<f64>,
) -> Vec<Assembly> {
    // Pairs of the best distinct constraints.
    let paired = &distinct[..distinct.len().min(PAIRED)];
    let pairs: Vec<(usize, usize)> = (0..paired.len())
        .flat_map(|i| (i + 1..paired.len()).map(move |j| (i, j)))
        .collect();
    let mut assemblies: Vec<Assembly> = pairs
        .par_iter()
        .filter_map(|&(i, j)| {
            let (a, b) = (&paired[i], &paired[j]);
            let gap = (Point::new(a.body_point[0], a.body_point[1])
                - Point::new(b.body_point[0], b.body_point[1]))
            .norm();
            (gap >= PIN_SEPARATION * scale)
                .then(|| assemble(motion, a, b))
                .flatten()
        })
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
            .filter_map(|&(i, j)| {
                let (p, l) = (&paired[i], &lines[j]);
                assemble_inverted(motion, p, l).or_else(|| assemble_crank_conic(motion, p, l))
            })
            .collect::<Vec<_>>(),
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
        assemblies.par_iter_mut().for_each(|a| {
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
        });
    }
    assemblies
}

/// How closely the poses fix a mechanism's pivots, for the table.
fn describe_spread(spread: &Spread) -> String {
    match spread {
        Spread::FourBar { ground: [a, b] } => {
            format!("pivots ±{a:.3e}, ±{b:.3e} (one standard deviation)")
        }
        Spread::SliderCrank {
            crank_pivot,
            slider_point,
            slider_direction,
        } => format!(
            "crank pivot ±{crank_pivot:.3e}, slider line ±{slider_point:.3e} across, \
             ±{:.3}° in direction (one standard deviation)",
            slider_direction.to_degrees()
        ),
    }
}

/// Whether the mechanism `a` follows the task of `poses` poses (`noisy` or not). With its
/// defects known (four-bars, slider-cranks), it does when some input takes it through the
/// poses in order on one branch: the branch changes `verify` counts with the crank driving
/// are toggles when the rocker drives. On a noisy task a pose near a dead centre may lie
/// just beyond the mechanism's reach: a few such poses are noise, not a broken mechanism.
fn follows(a: &Assembly, noisy: bool, poses: usize) -> bool {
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

/// Up to `count` local minima of `family`'s map (no smaller neighbour), smallest first, at
/// least `separation` apart.
fn minima(map: &ErrorMap, family: &str, count: usize, separation: f64) -> Vec<Point> {
    let Some(errors) = map.errors.get(family) else {
        return Vec::new();
    };
    let n = map.grid;
    let mut cells: Vec<(f64, usize, usize)> = Vec::new();
    for iy in 0..n {
        for ix in 0..n {
            let e = errors[iy * n + ix];
            if !e.is_finite() {
                continue;
            }
            let lower = (iy.saturating_sub(1)..(iy + 2).min(n)).any(|jy| {
                (ix.saturating_sub(1)..(ix + 2).min(n)).any(|jx| errors[jy * n + jx] < e)
            });
            if !lower {
                cells.push((e, ix, iy));
            }
        }
    }
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<Point> = Vec::new();
    for (_, ix, iy) in cells {
        let p = map.body_point(ix, iy);
        if out.iter().all(|q| (p - q).norm() >= separation) {
            out.push(p);
            if out.len() == count {
                break;
            }
        }
    }
    out
}

/// The four-bar coupler curve that body point `p`'s trajectory follows: its nearest library
/// four-bars aligned, the best placed and refined on the trajectory. `None` when no
/// four-bar entry is among the candidates.
fn four_bar_point(
    atlas: &Atlas,
    motion: &Motion,
    p: Point,
    options: &MotionQueryOptions,
) -> Result<Option<PointConstraint>> {
    let path = motion.trajectory(p);
    let task = normalize(&path);
    let curve = Curve::new(task.points.clone(), motion.is_closed())?;
    let info = atlas.info();
    let descriptor_options = DescriptorOptions {
        samples: info.samples,
        harmonics: info.harmonics,
    };
    let Some(query) = index_vector(&curve, options.descriptor, &descriptor_options) else {
        return Ok(None);
    };
    let target = curve_spectrum(&curve, info.samples)?;
    let mut best: Option<(f64, Mechanism)> = None;
    for id in atlas.candidates(options.descriptor, &query, 8, Directions::Each, 0, None)? {
        let Ok(entry) = atlas.entry(id) else {
            continue;
        };
        if entry.family != FamilyKind::FourBar {
            continue;
        }
        let Ok(found) = entry
            .curve()
            .and_then(|c| curve_spectrum(&c, info.samples))
            .and_then(|s| align(&target, &s, &AlignOptions::default()))
        else {
            continue;
        };
        if best.as_ref().is_none_or(|b| found.error < b.0) {
            if let Ok(m) = Mechanism::place(entry.family, &entry.params, &found.transform) {
                best = Some((found.error, m));
            }
        }
    }
    let Some((_, mechanism)) = best else {
        return Ok(None);
    };
    let options = RefineOptions {
        iterations: FOUR_BAR_ITERATIONS,
        ..RefineOptions::default()
    };
    let refined = refine(&task.points, &mechanism, &options);
    let placed = refined.transformed(Complex64::new(task.scale, 0.0), task.center)?;
    let mut constraint = PointConstraint {
        family: FamilyKind::FourBar.name(),
        body_point: [p.x, p.y],
        fixed: FixedCurve::FourBar { mechanism: placed },
        error: 0.0,
        undetermined: false,
    };
    constraint.error = constraint_error(motion, &constraint);
    Ok(Some(constraint))
}

/// Whether two constraints are the same: one family, body points within `tol`.
fn same_constraint(a: &PointConstraint, b: &PointConstraint, tol: f64) -> bool {
    let family = |c: &PointConstraint| {
        if c.family == "arc" {
            "circle"
        } else {
            c.family
        }
    };
    family(a) == family(b)
        && (a.body_point[0] - b.body_point[0]).hypot(a.body_point[1] - b.body_point[1]) <= tol
}

fn identify_report(
    map: &ErrorMap,
    constraints: &[PointConstraint],
    least_squares: &[PointConstraint],
    scale: f64,
) -> Vec<Identified> {
    ["circle", "arc", "line", "ellipse", "four-bar"]
        .into_iter()
        .map(|family| {
            let refined = constraints.iter().find(|c| c.family == family).cloned();
            let ls = least_squares.iter().find(|c| c.family == family).cloned();
            let agreement = refined.as_ref().zip(ls.as_ref()).map(|(a, b)| {
                (a.body_point[0] - b.body_point[0]).hypot(a.body_point[1] - b.body_point[1]) / scale
            });
            Identified {
                family,
                map: map.best.get(family).map(|b| MapBest {
                    body_point: b.body_point,
                    alignment_error: b.alignment.error,
                }),
                refined,
                least_squares: ls,
                agreement,
            }
        })
        .collect()
}
