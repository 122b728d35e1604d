//! Two point constraints of a motion make a 1-dof mechanism (Table 8.1, Figs. 7.9,
//! 8.15–8.21): the catalogue of pairs, the assembled mechanism's dimensions, and its
//! verification by assembling it at every task pose.
//!
//! The body carries two pins, `P` and `Q`. `P` is the *driver*: its fixed curve is any
//! constraint curve, and the mechanism's input puts `P` at a point of it. `Q` is guided by a
//! revolute (circle or arc) or a slider (line), so for each position of `P` the body is
//! fixed by where the circle of radius `|P Q|` about `P` meets `Q`'s guide — one of (at
//! most) two assembly branches. That is what [`verify`] does at every task pose: the input
//! nearest the task puts `P` on its curve, `Q` is assembled on the branch nearest the task,
//! and the body pose that results is compared with the task's.
//!
//! | `P` on | `Q` on | mechanism |
//! |---|---|---|
//! | circle or arc | circle or arc | `four-bar` (the body is the coupler) |
//! | circle or arc | line | `slider-crank` |
//! | line | line | `elliptical-trammel` |
//! | ellipse | circle, arc or line | `geared-2r` (`P` driven by a geared 2R dyad) |
//! | four-bar coupler curve | circle, arc or line | `six-bar` (`P` pinned to the coupler point) |
//!
//! A line constraint (chapter 10) pairs with a crank: the body carries the crank pin `P`
//! and a line that slides through a block pivoted at a fixed point `B0` (a `point` line
//! constraint) — the `inverted-slider-crank` (slotted link). For each crank angle the body
//! angle follows in closed form, on one of two branches ([`verify_inverted`]). With the pin
//! on a slider instead it is the `slider-swivel`.
//!
//! A body line tangent to a conic is held by a *conic generator* (Fig. 10.1): by the pedal
//! property, the foot of the perpendicular from a focus `F` to a tangent lies on the
//! auxiliary circle (centre `c`, radius `a`), so a crank of length `a` about `c` carries a
//! guide that slides through a block pivoted at `F`, and the body slides along the guide's
//! perpendicular through the crank pin `A`: the tangent `n·x = n·A`, `n = (A − F)/|A − F|`.
//! Such a line pairs with a crank pin (`crank-conic-generator`: the body angle solves the
//! tangency for each crank angle, [`verify_crank_conic`]) or with a second body line through
//! a swivel block (`conic-generator-swivel`, the chapter 10.6 mechanism: the generator's
//! crank angle fixes the body angle, and the swivel fixes where the body is along the
//! tangent, [`verify_conic_swivel`]).

mod conic_drive;
mod conic_swivel;
mod crank_conic;
mod document;
mod inverted;
mod jumps;
mod pair;

pub use conic_drive::generator_pin;
pub(crate) use conic_swivel::meeting_point;
pub use conic_swivel::{assemble_conic_swivel, verify_conic_swivel};
pub use crank_conic::{assemble_crank_conic, verify_crank_conic};
pub use document::{assembled_from, constraints_of};
pub use inverted::{assemble_inverted, verify_inverted};
pub use jumps::{driver_jumps, path_jumps};
pub use pair::verify;

use serde::Serialize;

use crate::identify::{ellipse, motion_scale, FixedCurve, PointConstraint};
use crate::kinematics::geom::Line;
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::{FourBar, Grashof};
use crate::kinematics::motion::Motion;
use crate::library::mechanism::Mechanism;
use crate::lines::identify::Generator;
use crate::lines::LineConstraint;

use conic_swivel::conic_swivel_placer;
use crank_conic::crank_conic_placer;
use inverted::inverted_placer;
use pair::{catalogue_entry, coupler_link, driver_and_follower, pair_placer};

/// A mechanism assembled from two constraints (DESIGN mechanism names). Every variant
/// carries the body (coupler) link: `coupler = |P Q|` and `coupler_point`, the moving-frame
/// origin in the coupler frame (origin at `P`, x-axis toward `Q`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Assembled {
    /// `P` on a crank (`A0`, `crank`), `Q` on a rocker (`B0`, `rocker`).
    FourBar {
        /// The linkage (DESIGN four-bar fields).
        #[serde(flatten)]
        linkage: FourBar,
        /// Its Grashof class.
        grashof: Grashof,
    },
    /// `P` on a crank, `Q` on a slider.
    SliderCrank {
        /// Crank pivot.
        crank_pivot: [f64; 2],
        /// Crank length.
        crank: f64,
        /// `|P Q|`.
        coupler: f64,
        /// A point of the slider's line.
        slider_point: [f64; 2],
        /// Unit direction of the slider's line.
        slider_direction: [f64; 2],
        /// The moving-frame origin in the coupler frame.
        coupler_point: [f64; 2],
    },
    /// `P` and `Q` both on sliders.
    EllipticalTrammel {
        /// A point of each slider's line.
        slider_points: [[f64; 2]; 2],
        /// Unit direction of each slider's line.
        slider_directions: [[f64; 2]; 2],
        /// `|P Q|`.
        coupler: f64,
        /// The moving-frame origin in the coupler frame.
        coupler_point: [f64; 2],
    },
    /// `P` on an ellipse traced by a geared 2R dyad, `Q` on `guide`.
    #[serde(rename = "geared-2r")]
    Geared2R {
        /// Centre of the ellipse (the dyad's fixed pivot).
        center: [f64; 2],
        /// Semi-axes `[a, b]`.
        semi_axes: [f64; 2],
        /// Direction of the `a` axis, radians.
        angle: f64,
        /// The dyad's links `[(a + b) / 2, (a − b) / 2]`, geared to turn at equal and
        /// opposite rates.
        links: [f64; 2],
        /// `Q`'s fixed curve.
        guide: FixedCurve,
        /// `|P Q|`.
        coupler: f64,
        /// The moving-frame origin in the coupler frame.
        coupler_point: [f64; 2],
    },
    /// `P` on a crank; the body line slides through a block pivoted at `swivel`.
    InvertedSliderCrank {
        /// Crank pivot.
        crank_pivot: [f64; 2],
        /// Crank length.
        crank: f64,
        /// The block's fixed pivot.
        swivel: [f64; 2],
        /// The body line `[cos β, sin β, l]` that slides through the block.
        body_line: [f64; 3],
        /// Signed distance from the crank pin to the body line (0: the line passes through
        /// the pin).
        pin_offset: f64,
        /// The moving-frame origin in the coupler frame (origin at `P`, x-axis along the
        /// body line's direction).
        coupler_point: [f64; 2],
    },
    /// `P` on a slider; the body line slides through a block pivoted at `swivel`.
    SliderSwivel {
        /// A point of the slider's line.
        slider_point: [f64; 2],
        /// Unit direction of the slider's line.
        slider_direction: [f64; 2],
        /// The block's fixed pivot.
        swivel: [f64; 2],
        /// The body line `[cos β, sin β, l]` that slides through the block.
        body_line: [f64; 3],
        /// Signed distance from the slider pin to the body line.
        pin_offset: f64,
        /// The moving-frame origin in the coupler frame (origin at `P`, x-axis along the
        /// body line's direction).
        coupler_point: [f64; 2],
    },
    /// `P` on a crank; the body line `body_line` stays tangent to a conic, held by the
    /// conic generator `generator` (Fig. 10.1) along which the body slides.
    CrankConicGenerator {
        /// Crank pivot.
        crank_pivot: [f64; 2],
        /// Crank length.
        crank: f64,
        /// The dyad holding the tangent line.
        generator: Generator,
        /// The body line `[cos β, sin β, l]` held tangent.
        body_line: [f64; 3],
        /// Signed distance from the crank pin to the body line.
        pin_offset: f64,
        /// The moving-frame origin in the coupler frame (origin at `P`, x-axis along the
        /// body line's direction).
        coupler_point: [f64; 2],
    },
    /// Two line constraints (chapter 10.6): the body line `tangent_line` held tangent to a
    /// conic by the conic generator `generator`, along which the body slides, and the body
    /// line `swivel_line` sliding through a block pivoted at `swivel`.
    ConicGeneratorSwivel {
        /// The dyad holding the tangent line (its crank is the input).
        generator: Generator,
        /// The body line `[cos β, sin β, l]` held tangent to the conic.
        tangent_line: [f64; 3],
        /// The block's fixed pivot.
        swivel: [f64; 2],
        /// The body line that slides through the block.
        swivel_line: [f64; 3],
        /// The moving-frame origin in the coupler frame: origin where the two body lines
        /// meet, x-axis along the tangent line's direction.
        coupler_point: [f64; 2],
    },
    /// `P` pinned to the coupler point of `four_bar`, `Q` on `guide`.
    SixBar {
        /// The four-bar whose coupler point carries `P`.
        four_bar: Mechanism,
        /// `Q`'s fixed curve.
        guide: FixedCurve,
        /// `|P Q|`.
        coupler: f64,
        /// The moving-frame origin in the coupler frame.
        coupler_point: [f64; 2],
    },
}

impl Assembled {
    /// The DESIGN `type` name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Assembled::FourBar { .. } => "four-bar",
            Assembled::SliderCrank { .. } => "slider-crank",
            Assembled::EllipticalTrammel { .. } => "elliptical-trammel",
            Assembled::Geared2R { .. } => "geared-2r",
            Assembled::SixBar { .. } => "six-bar",
            Assembled::InvertedSliderCrank { .. } => "inverted-slider-crank",
            Assembled::SliderSwivel { .. } => "slider-swivel",
            Assembled::CrankConicGenerator { .. } => "crank-conic-generator",
            Assembled::ConicGeneratorSwivel { .. } => "conic-generator-swivel",
        }
    }

    /// Whether it can switch branch where it folds (see [`Verification::change_point`]);
    /// lengths compare to within `tol` relative.
    pub fn is_change_point(&self, tol: f64) -> bool {
        match self {
            Assembled::FourBar { grashof, .. } => *grashof == Grashof::ChangePoint,
            Assembled::SliderCrank {
                crank_pivot,
                crank,
                coupler,
                slider_point,
                slider_direction,
                ..
            } => {
                // Folded (|coupler − crank| from the pivot) on the slider line.
                let slider = FixedCurve::Line {
                    point: *slider_point,
                    direction: *slider_direction,
                };
                let offset = slider.distances(&[pt(*crank_pivot)])[0];
                ((coupler - crank).abs() - offset).abs() <= tol * crank.max(*coupler)
            }
            _ => false,
        }
    }

    /// How many links beyond a four-bar's four it takes: simpler mechanisms win near-ties.
    /// A conic generator adds a crank, a guide and the focus block (three links; a circle's,
    /// whose focus is the crank pivot, only the crank with the guide fixed to it), so the
    /// chapter 10.6 mechanism has six links, like a six-bar.
    pub fn complexity(&self) -> usize {
        let generator = |g: &Generator| match g {
            Generator::ConicGenerator {
                crank_pivot, focus, ..
            } if crank_pivot == focus => 1,
            _ => 3,
        };
        match self {
            Assembled::FourBar { .. }
            | Assembled::SliderCrank { .. }
            | Assembled::EllipticalTrammel { .. }
            | Assembled::InvertedSliderCrank { .. }
            | Assembled::SliderSwivel { .. } => 0,
            Assembled::Geared2R { .. } => 1,
            Assembled::SixBar { .. } => 2,
            // Ground, crank, body and the generator.
            Assembled::CrankConicGenerator { generator: g, .. } => generator(g) - 1,
            // Ground, body, swivel block and the generator.
            Assembled::ConicGeneratorSwivel { generator: g, .. } => generator(g) - 1,
        }
    }
}

/// How the assembled mechanism follows the task, from [`verify`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Verification {
    /// Largest distance between the body origin as assembled and as the task puts it,
    /// over the task poses, divided by the motion size ([`motion_scale`]).
    pub position_deviation: f64,
    /// Largest difference of body orientation, radians.
    pub orientation_deviation: f64,
    /// Task poses at which the mechanism cannot be assembled near the task.
    pub unassembled: usize,
    /// How often the assembly branch changes between consecutive task poses away from the
    /// dead centre (where the two branches meet and a mechanism passes from one to the
    /// other): a real mechanism would have to be taken apart there.
    pub branch_changes: usize,
    /// Whether the mechanism is a change-point linkage (a four-bar of Grashof sum equal to
    /// zero; a slider-crank whose crank and coupler fold onto the slider line): it can
    /// switch branch where it folds, so it does not follow the task unguided.
    pub change_point: bool,
    /// How often its driver pin jumps along its ellipse or coupler curve between
    /// consecutive poses ([`driver_jumps`]; geared 2Rs and six-bars). Serialized only when
    /// not zero.
    #[serde(skip_serializing_if = "is_zero")]
    pub driver_jumps: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Verification {
    /// Whether the mechanism follows the whole task on one branch.
    pub fn follows(&self) -> bool {
        self.unassembled == 0
            && self.branch_changes == 0
            && !self.change_point
            && self.driver_jumps == 0
    }
}

/// A point or a line constraint (DESIGN: point constraints carry `body_point`, line
/// constraints `body_line`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Constraint {
    /// A body point on a fixed curve.
    Point(PointConstraint),
    /// A body line tangent to a fixed curve or through a fixed point.
    Line(LineConstraint),
}

impl Constraint {
    /// The DESIGN family name.
    pub fn family(&self) -> &'static str {
        match self {
            Constraint::Point(c) => c.family,
            Constraint::Line(c) => c.family,
        }
    }

    /// The DESIGN error.
    pub fn error(&self) -> f64 {
        match self {
            Constraint::Point(c) => c.error,
            Constraint::Line(c) => c.error,
        }
    }
}

/// The defects of one mechanism over the task (`defects` in the JSON), found by the
/// `defects` module's sweep of its input.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Defects {
    /// The link whose rotation drives the mechanism through the task: `crank` (about
    /// `ground[0]` or `crank_pivot`) or `rocker` (about `ground[1]`).
    pub input: &'static str,
    /// Whether no input, turning one way, takes the mechanism through the poses in the
    /// given order on one branch.
    pub order_defect: bool,
    /// Whether the task's poses lie on both assembly branches.
    pub branch_defect: bool,
    /// The transmission angle's minimum and maximum over the swept task, degrees.
    pub transmission_deg: [f64; 2],
    /// The input's signed rotation from the first pose to the last, radians (positive
    /// counter-clockwise).
    pub input_sweep: f64,
}

/// How closely the task poses fix a four-bar's or slider-crank's pivots and slider line:
/// the Cramér–Rao standard deviations (Kay 1993, "Fundamentals of Statistical Signal
/// Processing: Estimation Theory", ch. 3) of its dimensions fitted to the poses, at the
/// noise its own pose residuals give (`src/mechanism/pose_fit.rs`). In the task's units, the
/// slider's direction in radians; a pivot's is the RMS length of its deviation
/// (`sqrt(tr Σ)`), the slider point's that of its offset across the line.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Spread {
    /// A four-bar's.
    FourBar {
        /// The two fixed pivots', the driver's first.
        ground: [f64; 2],
    },
    /// A slider-crank's.
    SliderCrank {
        /// The crank pivot's.
        crank_pivot: f64,
        /// The slider line's offset at the slider point.
        slider_point: f64,
        /// The slider line's direction, in radians.
        slider_direction: f64,
    },
}

impl Spread {
    /// The largest spread over the motion size `scale`, the direction's counted as its
    /// angle times `scale`.
    pub fn largest(&self, scale: f64) -> f64 {
        match *self {
            Spread::FourBar { ground: [a, b] } => a.max(b) / scale,
            Spread::SliderCrank {
                crank_pivot,
                slider_point,
                slider_direction,
            } => (crank_pivot.max(slider_point) / scale).max(slider_direction),
        }
    }
}

/// A mechanism made of two constraints, verified on the task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Assembly {
    /// Mechanism type (DESIGN name).
    #[serde(rename = "type")]
    pub type_name: &'static str,
    /// The larger of the two constraint errors.
    pub error: f64,
    /// The driver `P`'s constraint, then the follower's.
    pub constraints: [Constraint; 2],
    /// The mechanism's dimensions.
    pub mechanism: Assembled,
    /// Its re-assembly through the task.
    pub verification: Verification,
    /// Its order and branch defects and transmission angle over the task (four-bars and
    /// slider-cranks; [`crate::mechanism::defects`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub defects: Option<Defects>,
    /// How closely noisy task poses fix its pivots (four-bars and slider-cranks on a noisy
    /// task; [`Spread`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread: Option<Spread>,
    /// Whether a constraint of it is undetermined by the task (too few poses for its
    /// family's parameters): such a mechanism is no evidence, and ranks after every
    /// determined one. Serialized only when true.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub undetermined: bool,
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// The mechanism of the catalogue that the two constraints make, verified on `motion`;
/// `None` when the pair is not in the catalogue or its pins coincide.
pub fn assemble(motion: &Motion, a: &PointConstraint, b: &PointConstraint) -> Option<Assembly> {
    let (p, q) = driver_and_follower(a, b)?;
    let (coupler, coupler_point) = coupler_link(p, q)?;
    let mechanism = catalogue_entry(&p.fixed, &q.fixed, coupler, coupler_point)?;
    let verification = Verification {
        change_point: mechanism.is_change_point(CHANGE_POINT),
        ..verify(motion, p, q)
    };
    let mut assembly = Assembly {
        type_name: mechanism.type_name(),
        error: p.error.max(q.error),
        verification,
        constraints: [Constraint::Point(p.clone()), Constraint::Point(q.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: p.undetermined || q.undetermined,
    };
    assembly.verification.driver_jumps = driver_jumps(motion, &assembly);
    Some(assembly)
}

/// Where a mechanism with circuits puts the body near a task pose: the pose, its branch and
/// its circuit (see [`follow_circuits`]).
type CircuitPlacer<'a> = dyn Fn(&Pose) -> Option<(Pose, f64, i8)> + 'a;

/// The body pose of assembly's mechanism near each task pose, as [`verify`] and
/// [`verify_inverted`] find it (`None` where it does not assemble): the mechanism moving
/// through the task.
pub fn reassembled(motion: &Motion, assembly: &Assembly) -> Vec<Option<Pose>> {
    let poses = motion.poses();
    let placed = |placer: &dyn Fn(&Pose) -> Option<(Pose, f64)>| {
        poses
            .iter()
            .map(|pose| placer(pose).map(|(at, _)| at))
            .collect()
    };
    let circuits = |placer: &CircuitPlacer| {
        poses
            .iter()
            .map(|pose| placer(pose).map(|(at, _, _)| at))
            .collect()
    };
    match (&assembly.constraints, &assembly.mechanism) {
        ([Constraint::Point(p), Constraint::Point(q)], _) => placed(&pair_placer(p, q)),
        ([Constraint::Point(p), Constraint::Line(l)], Assembled::CrankConicGenerator { .. }) => {
            match crank_conic_placer(p, l) {
                Some(placer) => circuits(&placer),
                None => vec![None; poses.len()],
            }
        }
        ([Constraint::Point(p), Constraint::Line(l)], _) => placed(&inverted_placer(p, l)),
        ([Constraint::Line(e), Constraint::Line(s)], _) => match conic_swivel_placer(e, s) {
            Some(placer) => circuits(&placer),
            None => vec![None; poses.len()],
        },
        _ => vec![None; poses.len()],
    }
}

/// The body pose that puts body point `pin` at `at` turned by `theta`.
fn body_pose(at: Point, pin: Point, theta: f64) -> Pose {
    let turned = Pose::new(0.0, 0.0, theta).apply(pin);
    Pose::new(at.x - turned.x, at.y - turned.y, theta)
}

/// Re-assembles a mechanism at every task pose: `assemble_at` gives the body pose it takes
/// near the task pose, and the signed offset of its branch from the dead centre (`None`
/// where it cannot be assembled). Deviations, unassembled poses and branch changes away
/// from the dead centre are counted.
fn follow(motion: &Motion, assemble_at: impl Fn(&Pose) -> Option<(Pose, f64)>) -> Verification {
    follow_circuits(motion, |pose| {
        assemble_at(pose).map(|(at, branch)| (at, branch, 0))
    })
}

/// [`follow`] for mechanisms with separate circuits besides their branches: `assemble_at`
/// also labels the circuit it took, and a change of circuit between consecutive poses
/// counts as a branch change wherever it happens (the circuits never meet).
fn follow_circuits(
    motion: &Motion,
    assemble_at: impl Fn(&Pose) -> Option<(Pose, f64, i8)>,
) -> Verification {
    let scale = motion_scale(motion);
    let mut out = Verification {
        position_deviation: 0.0,
        orientation_deviation: 0.0,
        unassembled: 0,
        branch_changes: 0,
        change_point: false,
        driver_jumps: 0,
    };
    let mut previous: Option<(f64, i8)> = None;
    for pose in motion.poses() {
        let Some((at, branch, circuit)) = assemble_at(pose) else {
            out.unassembled += 1;
            previous = None;
            continue;
        };
        if previous.is_some_and(|(b, c)| {
            c != circuit || (b * branch < 0.0 && b.abs().min(branch.abs()) > DEAD_CENTRE)
        }) {
            out.branch_changes += 1;
        }
        previous = Some((branch, circuit));
        let dev = (at.x - pose.x).hypot(at.y - pose.y) / scale;
        let turn = crate::kinematics::motion::angle_difference(at.theta, pose.theta);
        out.position_deviation = out.position_deviation.max(dev);
        out.orientation_deviation = out.orientation_deviation.max(turn.abs());
    }
    out
}

/// The moving-frame origin in the frame at `pin` with its x-axis along `line`'s direction
/// (the normal turned +90°).
fn line_frame(pin: Point, line: &Line) -> [f64; 2] {
    let e = line.direction();
    [-pin.coords.dot(&e), pin.x * e.y - pin.y * e.x]
}

/// Relative tolerance of the change-point test.
const CHANGE_POINT: f64 = 1e-6;

/// Branches closer than this (as the follower's offset from the dead centre over the
/// coupler length) may be passed between smoothly.
const DEAD_CENTRE: f64 = 0.25;

/// The nearest point of a driver's curve.
enum Projector {
    Curve(FixedCurve),
    Polyline(Vec<Point>, bool),
}

impl Projector {
    fn new(fixed: &FixedCurve) -> Projector {
        match fixed {
            FixedCurve::FourBar { mechanism } => match mechanism.fit_curve() {
                Some((points, closed)) => Projector::Polyline(points, closed),
                None => Projector::Polyline(Vec::new(), false),
            },
            other => Projector::Curve(other.clone()),
        }
    }

    fn nearest(&self, x: Point) -> Point {
        match self {
            Projector::Curve(
                FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
            ) => {
                let v = x - pt(*center);
                let n = v.norm();
                if n > 0.0 {
                    pt(*center) + v * (radius / n)
                } else {
                    pt(*center) + nalgebra::Vector2::new(*radius, 0.0)
                }
            }
            Projector::Curve(FixedCurve::Line { point, direction }) => foot(*point, *direction, x),
            Projector::Curve(FixedCurve::Ellipse {
                center,
                semi_axes,
                angle,
            }) => ellipse::nearest(x, *center, *semi_axes, *angle),
            Projector::Curve(FixedCurve::FourBar { .. }) => x,
            Projector::Polyline(points, closed) => nearest_on_polyline(points, *closed, x),
        }
    }
}

/// The foot of the perpendicular from `x` on the line through `point` along `direction`.
fn foot(point: [f64; 2], direction: [f64; 2], x: Point) -> Point {
    let d = nalgebra::Vector2::new(direction[0], direction[1]).normalize();
    pt(point) + d * (x - pt(point)).dot(&d)
}

fn nearest_on_polyline(points: &[Point], closed: bool, x: Point) -> Point {
    nearest_segment(points, closed, x).map_or(x, |(_, _, y)| y)
}

/// The polyline's segment nearest `x` (from point `i`), the fraction `t` along it and the
/// nearest point; `None` for a polyline without segments.
fn nearest_segment(points: &[Point], closed: bool, x: Point) -> Option<(usize, f64, Point)> {
    let n = points.len();
    let segments = if closed { n } else { n.saturating_sub(1) };
    let mut best: Option<(f64, (usize, f64, Point))> = None;
    for i in 0..segments {
        let (a, b) = (points[i], points[(i + 1) % n]);
        let ab = b - a;
        let t = if ab.norm_squared() > 0.0 {
            ((x - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let y = a + ab * t;
        let d = (x - y).norm_squared();
        if best.is_none_or(|(e, _)| d < e) {
            best = Some((d, (i, t, y)));
        }
    }
    best.map(|(_, found)| found)
}

#[cfg(test)]
mod testing {
    use super::*;
    use crate::identify::constraint_error;

    pub(super) fn line(
        body: [f64; 2],
        point: [f64; 2],
        direction: [f64; 2],
        motion: &Motion,
    ) -> PointConstraint {
        let mut c = PointConstraint {
            family: "line",
            body_point: body,
            fixed: FixedCurve::Line { point, direction },
            error: 0.0,
            undetermined: false,
        };
        c.error = constraint_error(motion, &c);
        c
    }
}
