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

use serde::Serialize;

use crate::identify::{ellipse, motion_scale, parameters, FixedCurve, PointConstraint};
use crate::kinematics::geom::Line;
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::{FourBar, Grashof};
use crate::kinematics::motion::Motion;
use crate::library::mechanism::Mechanism;
use crate::lines::identify::Generator;
use crate::lines::{LineConstraint, TangentCurve};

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
}

impl Verification {
    /// Whether the mechanism follows the whole task on one branch.
    pub fn follows(&self) -> bool {
        self.unassembled == 0 && self.branch_changes == 0 && !self.change_point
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
/// noise its own pose residuals give (`src/query/pose_fit.rs`). In the task's units, the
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

/// The role a constraint can play.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Revolute,
    Slider,
    Ellipse,
    Coupler,
}

fn role(c: &PointConstraint) -> Role {
    match c.fixed {
        FixedCurve::Circle { .. } | FixedCurve::Arc { .. } => Role::Revolute,
        FixedCurve::Line { .. } => Role::Slider,
        FixedCurve::Ellipse { .. } => Role::Ellipse,
        FixedCurve::FourBar { .. } => Role::Coupler,
    }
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
    let assembly = Assembly {
        type_name: mechanism.type_name(),
        error: p.error.max(q.error),
        verification,
        constraints: [Constraint::Point(p.clone()), Constraint::Point(q.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: p.undetermined || q.undetermined,
    };
    Some(assembly)
}

/// The driver `P` and follower `Q` of a pair: the driver is the pin whose curve the
/// follower cannot be — coupler curve, ellipse, then a full circle (a crank) before an arc,
/// before a slider; `None` when the follower is not on a circle, arc or line.
fn driver_and_follower<'a>(
    a: &'a PointConstraint,
    b: &'a PointConstraint,
) -> Option<(&'a PointConstraint, &'a PointConstraint)> {
    use Role::*;
    let rank = |c: &PointConstraint| match (role(c), c.family) {
        (Coupler, _) => 0,
        (Ellipse, _) => 1,
        (Revolute, "circle") => 2,
        (Revolute, _) => 3,
        (Slider, _) => 4,
    };
    let (p, q) = if rank(b) < rank(a) { (b, a) } else { (a, b) };
    matches!(role(q), Revolute | Slider).then_some((p, q))
}

/// The coupler `|P Q|` and the moving-frame origin in the frame at `P` with x toward `Q`:
/// `(−P)·e` and `(−P)·e⊥`; `None` when the pins coincide.
fn coupler_link(p: &PointConstraint, q: &PointConstraint) -> Option<(f64, [f64; 2])> {
    let (bp, bq) = (pt(p.body_point), pt(q.body_point));
    let coupler = (bq - bp).norm();
    if !(coupler > 0.0 && coupler.is_finite()) {
        return None;
    }
    let e = (bq - bp) / coupler;
    Some((coupler, [-bp.coords.dot(&e), bp.x * e.y - bp.y * e.x]))
}

/// The catalogue (Table 8.1): the mechanism whose driver pin is on `p` and follower pin on
/// `q`, joined by the coupler; `None` for a pair the catalogue does not hold.
fn catalogue_entry(
    p: &FixedCurve,
    q: &FixedCurve,
    coupler: f64,
    coupler_point: [f64; 2],
) -> Option<Assembled> {
    Some(match (p, q) {
        (
            FixedCurve::Circle {
                center: a0,
                radius: r0,
            }
            | FixedCurve::Arc {
                center: a0,
                radius: r0,
                ..
            },
            FixedCurve::Circle {
                center: b0,
                radius: r1,
            }
            | FixedCurve::Arc {
                center: b0,
                radius: r1,
                ..
            },
        ) => {
            let linkage =
                FourBar::new([pt(*a0), pt(*b0)], *r0, coupler, *r1, coupler_point).ok()?;
            Assembled::FourBar {
                grashof: linkage.grashof(),
                linkage,
            }
        }
        (
            FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
            FixedCurve::Line { point, direction },
        ) => Assembled::SliderCrank {
            crank_pivot: *center,
            crank: *radius,
            coupler,
            slider_point: *point,
            slider_direction: *direction,
            coupler_point,
        },
        (
            FixedCurve::Line {
                point: p0,
                direction: d0,
            },
            FixedCurve::Line {
                point: p1,
                direction: d1,
            },
        ) => Assembled::EllipticalTrammel {
            slider_points: [*p0, *p1],
            slider_directions: [*d0, *d1],
            coupler,
            coupler_point,
        },
        (
            FixedCurve::Ellipse {
                center,
                semi_axes,
                angle,
            },
            guide,
        ) => Assembled::Geared2R {
            center: *center,
            semi_axes: *semi_axes,
            angle: *angle,
            links: [
                0.5 * (semi_axes[0] + semi_axes[1]),
                0.5 * (semi_axes[0] - semi_axes[1]),
            ],
            guide: guide.clone(),
            coupler,
            coupler_point,
        },
        (FixedCurve::FourBar { mechanism }, guide) => Assembled::SixBar {
            four_bar: mechanism.clone(),
            guide: guide.clone(),
            coupler,
            coupler_point,
        },
        _ => return None,
    })
}

/// Assembles the mechanism of driver `p` and follower `q` at every pose of `motion` (see
/// the module docs) and measures how far it is from the task.
pub fn verify(motion: &Motion, p: &PointConstraint, q: &PointConstraint) -> Verification {
    follow(motion, pair_placer(p, q))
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

/// Where the mechanism of driver `p` and follower `q` puts the body near a task pose: the
/// driver pin at its curve's point nearest the task, the follower pin on the branch nearest
/// the task; with the branch's signed offset from the dead centre.
fn pair_placer<'a>(
    p: &'a PointConstraint,
    q: &'a PointConstraint,
) -> impl Fn(&Pose) -> Option<(Pose, f64)> + 'a {
    let (bp, bq) = (pt(p.body_point), pt(q.body_point));
    let coupler = (bq - bp).norm();
    let body_angle = (bq.y - bp.y).atan2(bq.x - bp.x);
    let driver = Projector::new(&p.fixed);
    move |pose| {
        let at_p = driver.nearest(pose.apply(bp));
        let (at_q, branch) = follower_position(&q.fixed, at_p, coupler, pose.apply(bq))?;
        let theta = (at_q.y - at_p.y).atan2(at_q.x - at_p.x) - body_angle;
        Some((body_pose(at_p, bp, theta), branch))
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

/// The `inverted-slider-crank` of a crank constraint `p` (circle or arc) and a line through
/// a fixed point `l`, verified on `motion`; `None` for other pairs, or when the pivot lies
/// on the crank circle (the pin would pass through the block).
pub fn assemble_inverted(
    motion: &Motion,
    p: &PointConstraint,
    l: &LineConstraint,
) -> Option<Assembly> {
    let TangentCurve::Point { point: swivel } = l.fixed else {
        return None;
    };
    let line = l.line();
    let pin = pt(p.body_point);
    let pin_offset = pin.x * line.beta.cos() + pin.y * line.beta.sin() - line.l;
    let coupler_point = line_frame(pin, &line);
    let mechanism = match p.fixed {
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
            if ((pt(swivel) - pt(center)).norm() - radius).abs() <= PIN_ON_CIRCLE * radius {
                return None;
            }
            Assembled::InvertedSliderCrank {
                crank_pivot: center,
                crank: radius,
                swivel,
                body_line: l.body_line,
                pin_offset,
                coupler_point,
            }
        }
        FixedCurve::Line { point, direction } => {
            // The pin would pass through the block when the pivot is on the slider line.
            let scale = motion_scale(motion);
            if (foot(point, direction, pt(swivel)) - pt(swivel)).norm() <= PIN_ON_CIRCLE * scale {
                return None;
            }
            Assembled::SliderSwivel {
                slider_point: point,
                slider_direction: direction,
                swivel,
                body_line: l.body_line,
                pin_offset,
                coupler_point,
            }
        }
        _ => return None,
    };
    Some(Assembly {
        type_name: mechanism.type_name(),
        error: p.error.max(l.error),
        verification: verify_inverted(motion, p, l),
        constraints: [Constraint::Point(p.clone()), Constraint::Line(l.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: p.undetermined,
    })
}

/// The moving-frame origin in the frame at `pin` with its x-axis along `line`'s direction
/// (the normal turned +90°).
fn line_frame(pin: Point, line: &Line) -> [f64; 2] {
    let e = line.direction();
    [-pin.coords.dot(&e), pin.x * e.y - pin.y * e.x]
}

/// Pivots closer to the crank circle than this fraction of the crank do not make an
/// inverted slider-crank.
const PIN_ON_CIRCLE: f64 = 1e-6;

/// Assembles the inverted slider-crank of crank constraint `p` and line constraint `l` at
/// every pose of `motion`: the crank pin at its circle's point nearest the task, then the
/// body angle `θ` that makes the body line pass through the pivot `B0`,
/// `n(β + θ)·(B0 − P) = l − n(β)·p` (the line's offset with the pin's part taken out), on
/// the branch nearest the task. The branch is the sign of the sine of `β + θ − arg(B0 − P)`;
/// it changes only away from the fold where the line is perpendicular to `P B0`.
pub fn verify_inverted(motion: &Motion, p: &PointConstraint, l: &LineConstraint) -> Verification {
    follow(motion, inverted_placer(p, l))
}

/// Where the inverted slider-crank of `p` and `l` puts the body near a task pose (see
/// [`verify_inverted`]), with its branch.
fn inverted_placer<'a>(
    p: &'a PointConstraint,
    l: &'a LineConstraint,
) -> impl Fn(&Pose) -> Option<(Pose, f64)> + 'a {
    let driver = Projector::new(&p.fixed);
    let (pin, line) = (pt(p.body_point), l.line());
    let swivel = l.fixed.center();
    let k = line.l - (pin.x * line.beta.cos() + pin.y * line.beta.sin());
    move |pose| {
        let at_p = driver.nearest(pose.apply(pin));
        let w = swivel - at_p;
        let (dist, arg) = (w.norm(), w.y.atan2(w.x));
        if dist == 0.0 || k.abs() > dist * (1.0 + 1e-12) {
            return None;
        }
        let spread = (k / dist).clamp(-1.0, 1.0).acos();
        let (theta, branch) = [1.0, -1.0]
            .iter()
            .map(|&s| {
                let theta = arg + s * spread - line.beta;
                let turn = crate::kinematics::motion::angle_difference(theta, pose.theta);
                (pose.theta + turn, s * spread.sin())
            })
            .min_by(|a, b| {
                (a.0 - pose.theta)
                    .abs()
                    .total_cmp(&(b.0 - pose.theta).abs())
            })?;
        Some((body_pose(at_p, pin, theta), branch))
    }
}

/// The input of a conic generator and the focus its guide slides through (see the module
/// docs): the tangent it holds as its pin moves.
struct ConicDrive {
    /// The pin's path: the crank circle, or the slider's line of a parabola's generator.
    input: FixedCurve,
    /// A length of the generator (its crank), for tolerances.
    radius: f64,
    focus: Point,
}

impl ConicDrive {
    /// The drive of `generator`; `None` for a swivel block.
    fn of(generator: &Generator) -> Option<Self> {
        match *generator {
            Generator::ConicGenerator {
                crank_pivot,
                crank,
                focus,
            } => Some(Self {
                input: FixedCurve::Circle {
                    center: crank_pivot,
                    radius: crank,
                },
                radius: crank,
                focus: pt(focus),
            }),
            Generator::SlidingConicGenerator {
                slider_point,
                slider_direction,
                focus,
            } => Some(Self {
                input: FixedCurve::Line {
                    point: slider_point,
                    direction: slider_direction,
                },
                radius: (pt(focus) - pt(slider_point)).norm(),
                focus: pt(focus),
            }),
            Generator::SwivelBlock { .. } => None,
        }
    }

    /// The pin position nearest to holding the fixed line `line`: the foot of the
    /// perpendicular from the focus on it (on the auxiliary circle, or a parabola's vertex
    /// tangent, when `line` is a tangent: the pedal property), moved onto the pin's path.
    fn input_near(&self, line: &Line) -> Point {
        let n = nalgebra::Vector2::new(line.beta.cos(), line.beta.sin());
        let foot = self.focus - n * line.distance_to(self.focus);
        Projector::Curve(self.input.clone()).nearest(foot)
    }

    /// The tangent held with the pin at `a`: unit normal `(a − F)/|a − F|` and offset
    /// `n·a`. For a circle (focus at the pivot) the guide is the crank itself. `None` when
    /// the pin is at the focus.
    fn tangent(&self, a: Point) -> Option<(nalgebra::Vector2<f64>, f64)> {
        let w = a - self.focus;
        let d = w.norm();
        (d > 1e-12 * self.radius.max(1e-300)).then(|| {
            let n = w / d;
            (n, n.dot(&a.coords))
        })
    }
}

/// Where the pin of `generator` is when it holds the fixed line `held` (see
/// `ConicDrive::input_near`): on its crank circle, or its slider's line for a parabola's;
/// `None` for a swivel block.
pub fn generator_pin(generator: &Generator, held: &Line) -> Option<Point> {
    ConicDrive::of(generator).map(|drive| drive.input_near(held))
}

/// The `crank-conic-generator` of a crank constraint `p` (circle or arc) and a body line
/// tangent to a conic `l`, verified on `motion`; `None` for other pairs.
pub fn assemble_crank_conic(
    motion: &Motion,
    p: &PointConstraint,
    l: &LineConstraint,
) -> Option<Assembly> {
    let (FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. }) = p.fixed
    else {
        return None;
    };
    let generator = Generator::of(&l.fixed);
    ConicDrive::of(&generator)?;
    let line = l.line();
    let pin = pt(p.body_point);
    let pin_offset = pin.x * line.beta.cos() + pin.y * line.beta.sin() - line.l;
    let mechanism = Assembled::CrankConicGenerator {
        crank_pivot: center,
        crank: radius,
        generator,
        body_line: l.body_line,
        pin_offset,
        coupler_point: line_frame(pin, &line),
    };
    Some(Assembly {
        type_name: mechanism.type_name(),
        error: p.error.max(l.error),
        verification: verify_crank_conic(motion, p, l)?,
        constraints: [Constraint::Point(p.clone()), Constraint::Line(l.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: p.undetermined || motion.poses().len() <= parameters(l.family),
    })
}

/// Assembles the crank-conic generator of `p` and `l` at every pose of `motion`: the crank
/// pin at its circle's point nearest the task, then the body angle `θ` at which the body
/// line, at its fixed distance from the pin, touches the conic — a root of
/// `k + n(β + θ)·P − T_s(β + θ)`, `k = l − n(β)·p` (the line's offset with the pin's part
/// taken out) and `T_s` the offset of the conic's tangent of that normal on side `s`
/// ([`TangentCurve::tangent_offset`]) — the root nearest the task. The branch is the sign
/// of that function's slope there (the roots of one side meet where it vanishes, the dead
/// centre); the side is the circuit, which cannot change. `None` when `l` is a point line.
pub fn verify_crank_conic(
    motion: &Motion,
    p: &PointConstraint,
    l: &LineConstraint,
) -> Option<Verification> {
    Some(follow_circuits(motion, crank_conic_placer(p, l)?))
}

/// Steps of the scan for the body angles of a crank-conic generator over a full turn.
const TANGENT_STEPS: usize = 240;

/// Where the crank-conic generator of `p` and `l` puts the body near a task pose (see
/// [`verify_crank_conic`]), with its branch and circuit.
fn crank_conic_placer<'a>(
    p: &'a PointConstraint,
    l: &'a LineConstraint,
) -> Option<impl Fn(&Pose) -> Option<(Pose, f64, i8)> + 'a> {
    let size = match l.fixed {
        TangentCurve::Circle { radius, .. } => radius,
        TangentCurve::Ellipse { semi_axes, .. } | TangentCurve::Hyperbola { semi_axes, .. } => {
            semi_axes[0]
        }
        TangentCurve::Parabola { focal_length, .. } => focal_length,
        TangentCurve::Point { .. } => return None,
    };
    let driver = Projector::new(&p.fixed);
    let (pin, line) = (pt(p.body_point), l.line());
    let k = line.l - (pin.x * line.beta.cos() + pin.y * line.beta.sin());
    let centre = l.fixed.center();
    Some(move |pose: &Pose| {
        let at_p = driver.nearest(pose.apply(pin));
        let norm = (at_p - centre).norm() + size;
        let gap = |theta: f64, side: f64| -> Option<f64> {
            let g = line.beta + theta;
            let offset = k + g.cos() * at_p.x + g.sin() * at_p.y;
            Some((offset - l.fixed.tangent_offset(g, side)?) / norm)
        };
        let step = std::f64::consts::TAU / TANGENT_STEPS as f64;
        let start = pose.theta - std::f64::consts::PI;
        let mut best: Option<(f64, f64, i8)> = None;
        for side in [1.0, -1.0] {
            for i in 0..TANGENT_STEPS {
                let (t0, t1) = (start + step * i as f64, start + step * (i + 1) as f64);
                let (Some(g0), Some(g1)) = (gap(t0, side), gap(t1, side)) else {
                    continue;
                };
                if g0.signum() == g1.signum() && g0 != 0.0 {
                    continue;
                }
                let (mut lo, mut hi, mut glo) = (t0, t1, g0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let Some(gm) = gap(mid, side) else { break };
                    if gm != 0.0 && gm.signum() == glo.signum() {
                        (lo, glo) = (mid, gm);
                    } else {
                        hi = mid;
                    }
                }
                let root = 0.5 * (lo + hi);
                // The slope there, per radian: the branch.
                let slope = (g1 - g0) / step;
                if best.is_none_or(|(b, _, _)| (root - pose.theta).abs() < (b - pose.theta).abs()) {
                    best = Some((root, slope, side as i8));
                }
            }
        }
        let (theta, slope, side) = best?;
        Some((body_pose(at_p, pin, theta), slope, side))
    })
}

/// The `conic-generator-swivel` of two line constraints (chapter 10.6): one body line
/// tangent to a conic, held by its conic generator, and one through a fixed
/// point, sliding through a swivel block there; either order. Verified on `motion`; `None`
/// for other pairs or parallel body lines.
pub fn assemble_conic_swivel(
    motion: &Motion,
    a: &LineConstraint,
    b: &LineConstraint,
) -> Option<Assembly> {
    let (e, s) = match (&a.fixed, &b.fixed) {
        (TangentCurve::Point { .. }, TangentCurve::Point { .. }) => return None,
        (_, TangentCurve::Point { .. }) => (a, b),
        (TangentCurve::Point { .. }, _) => (b, a),
        _ => return None,
    };
    let TangentCurve::Point { point: swivel } = s.fixed else {
        return None;
    };
    let generator = Generator::of(&e.fixed);
    ConicDrive::of(&generator)?;
    let (le, ls) = (e.line(), s.line());
    let meet = meeting_point(&le, &ls)?;
    let mechanism = Assembled::ConicGeneratorSwivel {
        generator,
        tangent_line: e.body_line,
        swivel,
        swivel_line: s.body_line,
        coupler_point: line_frame(meet, &le),
    };
    let poses = motion.poses().len();
    Some(Assembly {
        type_name: mechanism.type_name(),
        error: e.error.max(s.error),
        verification: verify_conic_swivel(motion, e, s)?,
        constraints: [Constraint::Line(e.clone()), Constraint::Line(s.clone())],
        mechanism,
        defects: None,
        spread: None,
        undetermined: poses <= parameters(e.family) || poses <= parameters(s.family),
    })
}

/// Body lines whose directions differ by less than this (the sine of their angle) are
/// parallel: their meeting point, and the swivel's hold along the tangent, are lost.
const PARALLEL: f64 = 1e-6;

/// Where two body lines meet; `None` when they are parallel.
pub(crate) fn meeting_point(a: &Line, b: &Line) -> Option<Point> {
    let det = (b.beta - a.beta).sin();
    if det.abs() < PARALLEL {
        return None;
    }
    // x cos βa + y sin βa = la, x cos βb + y sin βb = lb.
    let (sa, ca) = a.beta.sin_cos();
    let (sb, cb) = b.beta.sin_cos();
    Some(Point::new(
        (a.l * sb - b.l * sa) / det,
        (ca * b.l - cb * a.l) / det,
    ))
}

/// Assembles the conic-generator-swivel of the tangent line `e` and the swivel line `s` at
/// every pose of `motion`: the generator's crank pin where it holds the task's placed
/// tangent line most nearly (the foot of the perpendicular from the focus, moved onto the
/// crank circle); the held tangent `n·x = o` fixes the body angle, `β_e + θ` the direction of `σ n` (`σ = ±1`, the orientation nearest the
/// task: two circuits that never meet); then the body origin `d` solves the two linear
/// conditions `n(β_e + θ)·d = σ o − l_e` (the tangent) and `n(β_s + θ)·d = n(β_s + θ)·B0 −
/// l_s` (the swivel line through its pivot `B0`). There is no other branch: the mechanism
/// has no dead centre while the body lines are not parallel. `None` when `e` is a point
/// line, `s` not one, or the lines are parallel.
pub fn verify_conic_swivel(
    motion: &Motion,
    e: &LineConstraint,
    s: &LineConstraint,
) -> Option<Verification> {
    Some(follow_circuits(motion, conic_swivel_placer(e, s)?))
}

/// Where the conic-generator-swivel of `e` and `s` puts the body near a task pose (see
/// [`verify_conic_swivel`]), with its circuit.
fn conic_swivel_placer<'a>(
    e: &'a LineConstraint,
    s: &'a LineConstraint,
) -> Option<impl Fn(&Pose) -> Option<(Pose, f64, i8)> + 'a> {
    let drive = ConicDrive::of(&Generator::of(&e.fixed))?;
    let TangentCurve::Point { point: pivot } = s.fixed else {
        return None;
    };
    let (le, ls) = (e.line(), s.line());
    meeting_point(&le, &ls)?;
    let pivot = pt(pivot);
    Some(move |pose: &Pose| {
        let placed = le.transformed(pose);
        let a = drive.input_near(&placed);
        let (n, o) = drive.tangent(a)?;
        let (theta, sigma) = [1.0, -1.0]
            .iter()
            .map(|&sigma| {
                let theta = (sigma * n.y).atan2(sigma * n.x) - le.beta;
                let turn = crate::kinematics::motion::angle_difference(theta, pose.theta);
                (pose.theta + turn, sigma)
            })
            .min_by(|x, y| {
                (x.0 - pose.theta)
                    .abs()
                    .total_cmp(&(y.0 - pose.theta).abs())
            })?;
        let (ge, gs) = (le.beta + theta, ls.beta + theta);
        let (me, ms) = (
            nalgebra::Vector2::new(ge.cos(), ge.sin()),
            nalgebra::Vector2::new(gs.cos(), gs.sin()),
        );
        let m = nalgebra::Matrix2::new(me.x, me.y, ms.x, ms.y);
        let rhs = nalgebra::Vector2::new(sigma * o - le.l, ms.dot(&pivot.coords) - ls.l);
        let d = m.try_inverse()? * rhs;
        Some((Pose::new(d.x, d.y, theta), 1.0, sigma as i8))
    })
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
    let n = points.len();
    let segments = if closed { n } else { n.saturating_sub(1) };
    let mut best = (f64::INFINITY, x);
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
        if d < best.0 {
            best = (d, y);
        }
    }
    best.1
}

/// Where the follower pin is when the driver pin is at `at_p`: the meeting point of the
/// circle of radius `coupler` about `at_p` with the follower's guide nearest `near`, and
/// its signed offset from the dead centre (where the two meeting points coincide) over
/// `coupler`: the sign tells the branch. `None` when they do not meet.
fn follower_position(
    guide: &FixedCurve,
    at_p: Point,
    coupler: f64,
    near: Point,
) -> Option<(Point, f64)> {
    let (candidates, h) = match guide {
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
            let c = pt(*center);
            let d = (c - at_p).norm();
            if d == 0.0 {
                return None;
            }
            // Along P→C at distance x, then ±h across.
            let x = (d * d + coupler * coupler - radius * radius) / (2.0 * d);
            let h2 = coupler * coupler - x * x;
            if h2 < -1e-9 * coupler * coupler {
                return None;
            }
            let h = h2.max(0.0).sqrt();
            let u = (c - at_p) / d;
            let w = nalgebra::Vector2::new(-u.y, u.x);
            ([at_p + u * x + w * h, at_p + u * x - w * h], h)
        }
        FixedCurve::Line { point, direction } => {
            let d = nalgebra::Vector2::new(direction[0], direction[1]).normalize();
            let foot = foot(*point, *direction, at_p);
            let off2 = (at_p - foot).norm_squared();
            let h2 = coupler * coupler - off2;
            if h2 < -1e-9 * coupler * coupler {
                return None;
            }
            let h = h2.max(0.0).sqrt();
            ([foot + d * h, foot - d * h], h)
        }
        _ => return None,
    };
    let h = h / coupler;
    Some(
        if (candidates[0] - near).norm() <= (candidates[1] - near).norm() {
            (candidates[0], h)
        } else {
            (candidates[1], -h)
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::testing::{crank_rocker, slider_crank};
    use crate::identify::{circle_or_arc, constraint_error};
    use crate::kinematics::geom::Line;

    fn line(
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

    #[test]
    fn the_crank_rocker_reassembles_exactly() {
        let (linkage, motion) = crank_rocker();
        let a = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 2.4);
        let b = circle_or_arc(&motion, Point::new(5.0, 0.0), Point::new(3.8, 0.0), 4.6);
        assert_eq!((a.family, b.family), ("circle", "arc"));
        // Either order: the crank drives.
        let found = assemble(&motion, &b, &a).unwrap();
        assert_eq!(found.type_name, "four-bar");
        let Assembled::FourBar { linkage: got, .. } = &found.mechanism else {
            unreachable!()
        };
        assert!((got.ground[0] - linkage.ground[0]).norm() < 1e-12);
        assert!((got.ground[1] - linkage.ground[1]).norm() < 1e-12);
        assert!((got.crank - 2.4).abs() < 1e-12 && (got.rocker - 4.6).abs() < 1e-12);
        assert!((got.coupler - 5.0).abs() < 1e-12);
        // The body origin is the crank pin A itself.
        assert!(got.coupler_point[0].abs() < 1e-12 && got.coupler_point[1].abs() < 1e-12);
        let v = found.verification;
        assert!(
            v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
            "{v:?}"
        );
    }

    #[test]
    fn a_wrong_rocker_shows_in_the_verification() {
        let (_, motion) = crank_rocker();
        let a = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 2.4);
        let b = circle_or_arc(&motion, Point::new(5.0, 0.0), Point::new(3.8, 0.1), 4.6);
        let found = assemble(&motion, &a, &b).unwrap();
        // The origin is the crank pin, which stays right; the body turns wrongly.
        let v = found.verification;
        assert!(
            v.position_deviation < 1e-12 && v.orientation_deviation > 1e-2,
            "{v:?}"
        );
    }

    #[test]
    fn slider_crank_and_trammel_from_their_motions() {
        let motion = slider_crank(90);
        let crank = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 1.0);
        let slider = line([3.0, 0.0], [0.0, 0.0], [1.0, 0.0], &motion);
        let found = assemble(&motion, &slider, &crank).unwrap();
        assert_eq!(found.type_name, "slider-crank");
        assert!(found.verification.follows() && found.verification.position_deviation < 1e-9);
        let json = serde_json::to_value(&found.mechanism).unwrap();
        assert_eq!(json["type"], "slider-crank");
        assert!((json["coupler"].as_f64().unwrap() - 3.0).abs() < 1e-12);

        // Trammel: A on the x-axis, B on the y-axis, |A B| = 2, the body frame at A with
        // x toward B.
        let poses: Vec<Pose> = (0..80)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 80.0;
                let (a, b) = (
                    Point::new(2.0 * t.cos(), 0.0),
                    Point::new(0.0, 2.0 * t.sin()),
                );
                Pose::new(a.x, a.y, (b.y - a.y).atan2(b.x - a.x))
            })
            .collect();
        let motion = Motion::new(poses, true).unwrap();
        let a = line([0.0, 0.0], [0.0, 0.0], [1.0, 0.0], &motion);
        let b = line([2.0, 0.0], [0.0, 0.0], [0.0, 1.0], &motion);
        let found = assemble(&motion, &a, &b).unwrap();
        assert_eq!(found.type_name, "elliptical-trammel");
        assert!(found.error < 1e-12);
        // The trammel passes its dead centres (the body along a slider) twice a turn.
        let v = found.verification;
        assert!(v.follows() && v.position_deviation < 1e-9, "{found:?}");

        // The midpoint of A B turns on a unit circle about the origin (the Cardan motion):
        // with A's slider it makes an isosceles slider-crank, exact but a change-point
        // linkage (it folds onto its slider line).
        let mid = circle_or_arc(&motion, Point::new(1.0, 0.0), Point::new(0.0, 0.0), 1.0);
        let found = assemble(&motion, &mid, &a).unwrap();
        assert_eq!(found.type_name, "slider-crank");
        let v = found.verification;
        assert!(
            found.error < 1e-12 && v.position_deviation < 1e-9,
            "{found:?}"
        );
        assert!(v.change_point && !v.follows(), "{v:?}");
    }

    /// The chapter 10.6 line constraints: the x-axis on the ellipse, and the circle's line
    /// as its parallel through the centre (a swivel block there).
    fn ch10_6_lines(motion: &Motion) -> (LineConstraint, LineConstraint) {
        use crate::lines::synthetic::ch10_6_constraints;
        let [(x_axis, ellipse), (line, circle)] = ch10_6_constraints();
        let tangent = LineConstraint::new(motion, x_axis, ellipse);
        let circle = LineConstraint::new(motion, line, circle);
        let TangentCurve::Circle { radius, .. } = circle.fixed else {
            unreachable!()
        };
        // The circle lies on the side of the line's normal: the parallel through the centre
        // is `radius` further along it.
        let swivel = circle.parallel(motion, radius).unwrap();
        assert_eq!(swivel.family, "point");
        (tangent, swivel)
    }

    #[test]
    fn ch10_6_conic_generator_and_swivel_reassemble_exactly() {
        let motion = crate::lines::synthetic::ch10_6().unwrap();
        let (tangent, swivel) = ch10_6_lines(&motion);
        assert!(tangent.error < 1e-12 && swivel.error < 1e-12);
        // Either order: the conic line drives.
        let found = assemble_conic_swivel(&motion, &swivel, &tangent).unwrap();
        assert_eq!(found.type_name, "conic-generator-swivel");
        let v = found.verification;
        assert!(
            v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
            "{v:?}"
        );
        let Assembled::ConicGeneratorSwivel {
            generator:
                Generator::ConicGenerator {
                    crank_pivot,
                    crank,
                    focus,
                },
            swivel: pivot,
            ..
        } = found.mechanism
        else {
            panic!("{found:?}")
        };
        // The crank turns about the ellipse's centre with the semi-major axis; the focus is
        // c = 2 from it along the 30° major axis; the block is at the circle's centre.
        assert!((pt(crank_pivot) - Point::new(-1.5, 1.0)).norm() < 1e-12);
        assert!((crank - 2.5).abs() < 1e-12);
        let f = Point::new(-1.5 + 2.0 * 30f64.to_radians().cos(), 1.0 + 1.0);
        assert!((pt(focus) - f).norm() < 1e-12, "{focus:?}");
        assert!((pt(pivot) - Point::new(2.0, -3.0)).norm() < 1e-12);
        assert_eq!(found.mechanism.complexity(), 2);
        // Re-assembled poses are the task's.
        for (at, pose) in reassembled(&motion, &found).iter().zip(motion.poses()) {
            let at = at.unwrap();
            assert!((at.x - pose.x).hypot(at.y - pose.y) < 1e-9);
        }
        // A swivel moved off its pivot no longer follows.
        let moved = LineConstraint::new(
            &motion,
            swivel.line(),
            TangentCurve::Point { point: [2.1, -3.0] },
        );
        let v = verify_conic_swivel(&motion, &tangent, &moved).unwrap();
        assert!(v.position_deviation > 1e-2, "{v:?}");
        // Two swivels, or parallel lines, make no such mechanism.
        assert!(assemble_conic_swivel(&motion, &swivel, &swivel).is_none());
        let parallel =
            LineConstraint::new(&motion, Line::new(tangent.line().beta, 0.5), swivel.fixed);
        assert!(assemble_conic_swivel(&motion, &tangent, &parallel).is_none());
    }

    #[test]
    fn crank_conic_generator_reassembles_exactly() {
        use crate::lines::synthetic::crank_and_tangent;
        for (line, ellipse) in [
            (
                Line::new(1.2, 0.3),
                TangentCurve::Ellipse {
                    center: [3.0, 0.5],
                    semi_axes: [1.2, 0.5],
                    angle: 0.4,
                },
            ),
            (
                Line::new(2.0, -0.5),
                TangentCurve::Circle {
                    center: [4.0, 1.0],
                    radius: 0.7,
                },
            ),
        ] {
            let motion = crank_and_tangent(
                Point::new(0.5, -0.5),
                1.0,
                Point::origin(),
                line,
                &ellipse,
                1.0,
                80,
            )
            .unwrap();
            let crank = circle_or_arc(&motion, Point::origin(), Point::new(0.5, -0.5), 1.0);
            let tangent = LineConstraint::new(&motion, line, ellipse);
            assert!(crank.error < 1e-12 && tangent.error < 1e-12);
            let found = assemble_crank_conic(&motion, &crank, &tangent).unwrap();
            assert_eq!(found.type_name, "crank-conic-generator");
            let v = found.verification;
            assert!(
                v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
                "{v:?}"
            );
            // A wrong conic shows: the body turns otherwise.
            let TangentCurve::Ellipse { .. } = ellipse else {
                assert_eq!(found.mechanism.complexity(), 0);
                continue;
            };
            assert_eq!(found.mechanism.complexity(), 2);
            let wrong = LineConstraint::new(
                &motion,
                line,
                TangentCurve::Ellipse {
                    center: [3.0, 0.6],
                    semi_axes: [1.2, 0.5],
                    angle: 0.4,
                },
            );
            let v = verify_crank_conic(&motion, &crank, &wrong).unwrap();
            assert!(v.orientation_deviation > 1e-3 || v.unassembled > 0, "{v:?}");
            // A point line with a crank is the inverted slider-crank's, not this.
            let point = LineConstraint::new(&motion, line, TangentCurve::Point { point: [0.0; 2] });
            assert!(assemble_crank_conic(&motion, &crank, &point).is_none());
        }
    }

    #[test]
    fn slider_swivel_reassembles_exactly() {
        use crate::lines::synthetic::slider_and_swivel;
        let (point, direction) = (Point::new(-1.0, 0.5), nalgebra::Vector2::new(0.8, 0.6));
        let (line, pivot) = (Line::new(0.7, 0.3), Point::new(1.0, 3.0));
        let motion =
            slider_and_swivel(point, direction, 2.0, Point::origin(), line, pivot, 60).unwrap();
        let slider = line_of(&motion, [0.0, 0.0], [-1.0, 0.5], [0.8, 0.6]);
        let guide = LineConstraint::new(
            &motion,
            line,
            TangentCurve::Point {
                point: [pivot.x, pivot.y],
            },
        );
        assert!(
            slider.error < 1e-12 && guide.error < 1e-12,
            "{slider:?} {guide:?}"
        );
        let found = assemble_inverted(&motion, &slider, &guide).unwrap();
        assert_eq!(found.type_name, "slider-swivel");
        let v = found.verification;
        assert!(
            v.follows() && v.position_deviation < 1e-9 && v.orientation_deviation < 1e-9,
            "{v:?}"
        );
        let moved = LineConstraint::new(&motion, line, TangentCurve::Point { point: [1.2, 3.0] });
        let v = verify_inverted(&motion, &slider, &moved);
        assert!(v.orientation_deviation > 1e-3 || v.unassembled > 0, "{v:?}");
    }

    fn line_of(motion: &Motion, body: [f64; 2], point: [f64; 2], d: [f64; 2]) -> PointConstraint {
        line(body, point, d, motion)
    }

    #[test]
    fn inverted_slider_crank_reassembles_on_both_kinds_of_guide() {
        use crate::lines::synthetic::crank_and_tangent;
        // Pivot inside the crank circle (the guide turns round) and outside (it rocks).
        for (pivot, line) in [
            ([0.3, 0.2], Line::new(0.4, 0.1)),
            ([2.5, -0.5], Line::new(2.0, 0.5)),
        ] {
            let fixed = TangentCurve::Point { point: pivot };
            let motion = crank_and_tangent(
                Point::origin(),
                1.0,
                Point::new(0.0, 0.0),
                line,
                &fixed,
                1.0,
                72,
            )
            .unwrap();
            let crank = circle_or_arc(&motion, Point::origin(), Point::origin(), 1.0);
            let guide = LineConstraint::new(&motion, line, fixed);
            let found = assemble_inverted(&motion, &crank, &guide).unwrap();
            assert_eq!(found.type_name, "inverted-slider-crank");
            let v = found.verification;
            assert!(v.follows() && v.position_deviation < 1e-9, "{found:?}");
            assert!(found.error < 1e-9);
            let Assembled::InvertedSliderCrank { pin_offset, .. } = found.mechanism else {
                unreachable!()
            };
            assert!((pin_offset + line.l).abs() < 1e-12);
            // A pivot moved off the true one no longer follows (the body origin is the
            // crank pin, so it shows in the body's angle).
            let wrong = LineConstraint::new(
                &motion,
                line,
                TangentCurve::Point {
                    point: [pivot[0] + 0.2, pivot[1]],
                },
            );
            let v = verify_inverted(&motion, &crank, &wrong);
            assert!(v.orientation_deviation > 1e-2 || v.unassembled > 0, "{v:?}");
        }
        // Not a crank with a point line: no inverted slider-crank.
        let motion = crate::identify::testing::crank_rocker().1;
        let crank = circle_or_arc(&motion, Point::origin(), Point::origin(), 2.4);
        let ellipse = LineConstraint::new(
            &motion,
            Line::new(0.0, 0.0),
            TangentCurve::Ellipse {
                center: [0.0, 0.0],
                semi_axes: [2.0, 1.0],
                angle: 0.0,
            },
        );
        assert!(assemble_inverted(&motion, &crank, &ellipse).is_none());
    }
}
