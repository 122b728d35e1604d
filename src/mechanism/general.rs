//! Every revolute answer in the general linkage form ([`Linkage`], the README's "The
//! general linkage form"): a path answer's four-bar at its circuit's start, a motion
//! answer's four-bar or circle-guided six-bar at the task's first pose, a synthesized
//! four-bar at the start of its input range. Mechanisms that are not revolute (sliders,
//! trammels, conic generators, a line-guided six-bar) have none.

use serde::{Serialize, Serializer};

use super::assembly::{Assembled, Assembly, Constraint};
use crate::identify::FixedCurve;
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::{Branch, FourBar, Linkage};
use crate::library::mechanism::Mechanism;

/// Samples a circuit is searched on for the reference nearest a task pose; the nearest
/// sample is then the reference itself (it lies on the circuit exactly).
const REFERENCE_SAMPLES: usize = 2048;

fn xy(p: Point) -> [f64; 2] {
    [p.x, p.y]
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// A placed library mechanism in the general form: a four-bar at the first sample of its
/// circuit (input angle 0 on its branch when the crank turns fully; on a rocking circuit,
/// the sample a quarter of the way round, clear of both toggles), a six-bar at input angle
/// 0 ([`crate::kinematics::linkage::SixBar::to_linkage`]). `None` for every other type, and
/// for a linkage whose circuit does not assemble.
pub fn of_mechanism(mechanism: &Mechanism) -> Option<Linkage> {
    match mechanism {
        Mechanism::FourBar {
            linkage, circuit, ..
        } => {
            let c = linkage.circuit(*circuit, REFERENCE_SAMPLES)?;
            let k = if c.full_rotation {
                0
            } else {
                c.points.len() / 4
            };
            Linkage::of_four_bar(linkage, *c.input_angles.get(k)?, *c.branches.get(k)?)
        }
        // At input angle 0, where its circuit starts.
        Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
            mechanism.six_bar()?.to_linkage()
        }
        _ => None,
    }
}

/// A motion answer's mechanism in the general form at the task pose `pose` (the task's
/// first): a four-bar (joints `[A0, B0, P, Q, O]`, `O` the moving frame's origin) or a
/// six-bar whose follower is on a circle or arc (`[A0, B0, A, B, P, C, Q, O]`: the
/// four-bar `A0 A B B0` carries the driver pin `P` as its coupler point, and the dyad
/// `P Q C` ends at the guide's centre `C`, a Stephenson-type six-bar). The crank angle and
/// branches are those of the mechanism's configuration nearest the pose. `None` for
/// mechanisms with a slider or a non-circular guide.
pub fn of_assembly(assembly: &Assembly, pose: &Pose) -> Option<Linkage> {
    let [Constraint::Point(p), Constraint::Point(q)] = &assembly.constraints else {
        return None;
    };
    let (task_p, task_q) = (pose.apply(pt(p.body_point)), pose.apply(pt(q.body_point)));
    let origin = pose.apply(Point::new(0.0, 0.0));
    match &assembly.mechanism {
        Assembled::FourBar { linkage, .. } => {
            let [a0, b0] = linkage.ground;
            let ground = b0 - a0;
            let crank = task_p - a0;
            let phi = crank.y.atan2(crank.x) - ground.y.atan2(ground.x);
            let (_, general) = [Branch::Plus, Branch::Minus]
                .into_iter()
                .filter_map(|branch| {
                    let at = linkage.position(phi, branch)?;
                    Some((
                        (at.b - task_q).norm(),
                        Linkage::of_four_bar(linkage, phi, branch)?,
                    ))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))?;
            Some(general)
        }
        Assembled::SixBar {
            four_bar: Mechanism::FourBar {
                linkage, circuit, ..
            },
            guide: FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
            coupler,
            coupler_point,
        } => six_bar(
            linkage,
            *circuit,
            pt(*center),
            [*radius, *coupler],
            pt(*coupler_point),
            [task_p, task_q, origin],
        ),
        _ => None,
    }
}

/// The circle-guided six-bar at the configuration nearest the task's `[P, Q, O]`:
/// the four-bar at its circuit's sample nearest `P`, then `Q` from `P` and the guide's
/// centre `C` (`lengths = [|C Q|, |P Q|]`) on the side nearer the task's `Q`, then `O` on
/// the link `P Q` at `coupler_point` (frame origin `P`, x-axis toward `Q`).
fn six_bar(
    four_bar: &FourBar,
    circuit: usize,
    center: Point,
    lengths: [f64; 2],
    coupler_point: Point,
    task: [Point; 3],
) -> Option<Linkage> {
    let c = four_bar.circuit(circuit, REFERENCE_SAMPLES)?;
    let k = (0..c.points.len()).min_by(|&i, &j| {
        (c.points[i] - task[0])
            .norm()
            .total_cmp(&(c.points[j] - task[0]).norm())
    })?;
    // The nearest point between the neighbouring samples, on the sample's branch (golden
    // section on the input angle), as the verification places the driver pin.
    let n = c.points.len();
    let branch = c.branches[k];
    let distance = |phi: f64| {
        four_bar
            .position(phi, branch)
            .map_or(f64::INFINITY, |at| (at.coupler_point - task[0]).norm())
    };
    let neighbour = |j: usize| {
        let phi = c.input_angles[j];
        let here = c.input_angles[k];
        // Unwrapped next to the sample (a full turn wraps at 2π).
        here + (phi - here + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI
    };
    let (mut lo, mut hi) = (neighbour((k + n - 1) % n), neighbour((k + 1) % n));
    if lo > hi {
        std::mem::swap(&mut lo, &mut hi);
    }
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let (m1, m2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        if distance(m1) <= distance(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let best = 0.5 * (lo + hi);
    let phi = if distance(best) <= distance(c.input_angles[k]) {
        best
    } else {
        c.input_angles[k]
    };
    let at = four_bar.position(phi, branch)?;
    let p = at.coupler_point;
    let [guide, coupler] = lengths;
    let q = [1.0, -1.0]
        .into_iter()
        .filter_map(|side| dyad(p, center, coupler, guide, side))
        .min_by(|a, b| (a - task[1]).norm().total_cmp(&(b - task[1]).norm()))?;
    let axis = (q - p) / (q - p).norm();
    let o = p + axis * coupler_point.x + nalgebra::Vector2::new(-axis.y, axis.x) * coupler_point.y;
    let [a0, b0] = four_bar.ground;
    Some(
        Linkage {
            joints: [a0, b0, at.a, at.b, p, center, q, o].map(xy).to_vec(),
            fixed: vec![0, 1, 5],
            crank: [0, 2],
            dyads: vec![[3, 2, 1], [4, 2, 3], [6, 4, 5], [7, 4, 6]],
            point: 7,
        }
        .with_coincident_point_merged(),
    )
}

/// The point at `r_from` from `from` and `r_to` from `to`, left (`side > 0`) or right of
/// the line `from → to`; `None` where the circles do not meet.
fn dyad(from: Point, to: Point, r_from: f64, r_to: f64, side: f64) -> Option<Point> {
    let ab = to - from;
    let d2 = ab.norm_squared();
    if d2 == 0.0 {
        return None;
    }
    let along = (d2 + r_from * r_from - r_to * r_to) / (2.0 * d2);
    let mut h2 = r_from * r_from / d2 - along * along;
    if h2 < 0.0 {
        // Stretched straight (a dead centre) to within the verification's own tolerance.
        if h2 < -1e-6 * (r_from + r_to).powi(2) / d2 {
            return None;
        }
        h2 = 0.0;
    }
    Some(from + ab * along + nalgebra::Vector2::new(-ab.y, ab.x) * (side * h2.sqrt()))
}

/// A placed mechanism with its general form beside its named fields (the JSON of a path
/// answer's cognates).
#[derive(Serialize)]
struct WithLinkage<'a> {
    #[serde(flatten)]
    mechanism: &'a Mechanism,
    #[serde(skip_serializing_if = "Option::is_none")]
    linkage: Option<Linkage>,
}

/// Serializes mechanisms each with its `linkage` ([`of_mechanism`]) beside its named
/// fields: `#[serde(serialize_with = "…")]` on a `Vec<Mechanism>`.
pub fn serialize_with_linkages<S: Serializer>(
    mechanisms: &[Mechanism],
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    serializer.collect_seq(mechanisms.iter().map(|m| WithLinkage {
        mechanism: m,
        linkage: of_mechanism(m),
    }))
}

/// Serializes a mechanism with its `linkage` ([`of_mechanism`]) beside its named fields:
/// `#[serde(serialize_with = "…")]` on a `Mechanism`.
pub fn serialize_with_linkage<S: Serializer>(
    mechanism: &Mechanism,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    WithLinkage {
        mechanism,
        linkage: of_mechanism(mechanism),
    }
    .serialize(serializer)
}
