//! Any answer's mechanism in the general linkage form, re-simulated as the designer edits it
//! (`POST /api/linkage/frames`), and a four-bar's edit refined on its path task as the path
//! query refines (`POST /api/linkage/refine`): what the explorer's editing asks of the
//! engine, so the page computes nothing itself.

use std::f64::consts::TAU;
use std::path::Path;

use serde::Serialize;
use serde_json::{json, Value};

use super::analyze::linkage_of;
use super::explore::MAX_FRAMES;
use super::{invalid, to_value, Body, Limits};
use crate::analysis::{analyze, AnalysisOptions};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::{Branch, FourBar, Grashof, Linkage};
use crate::library::mechanism::{Mechanism, FIT_SAMPLES};
use crate::mechanism::fit::fit_error;
use crate::mechanism::general::{of_mechanism, serialize_with_linkage};
use crate::query::refine_placed;
use crate::shape::curve::rms_radius;
use crate::shape::distance::rms_distance;

/// Where a request's linkage comes from, in error messages.
const SOURCE: &str = "request";

/// Crank steps per turn of the drawn curve and of the transmission angles.
const DRAWN_SAMPLES: usize = 720;

/// Frames of an animation unless the request says.
const DEFAULT_FRAMES: usize = 120;

/// A link's largest relative change of length over the circuit that still verifies: the
/// dyad solver places joints to round-off, far below it.
pub const VERIFIED_LINK_ERROR: f64 = 1e-9;

/// Most rounds of the path query's full refinement "refine from here" runs.
const REFINE_ROUNDS: usize = 4;

/// How far the edited linkage's re-simulation holds together.
#[derive(Clone, Debug, Serialize)]
pub struct Verification {
    /// Every link keeps its reference length to [`VERIFIED_LINK_ERROR`] at every frame, and
    /// the circuit returns to the reference.
    pub verified: bool,
    /// The largest relative change of any link's length over the circuit.
    pub link_length_error: f64,
    /// Whether the crank turns fully round (else it rocks between toggles).
    pub full_rotation: bool,
}

/// One loop's transmission angle range over the circuit.
#[derive(Clone, Debug, Serialize)]
pub struct LoopTransmission {
    /// The dyad's index in `dyads`.
    pub dyad: usize,
    /// Its new joint, where the angle is.
    pub joint: usize,
    /// The least and greatest angle, radians.
    pub range: [f64; 2],
}

/// `linkage` as a four-bar when it has the four-bar's general form (`[A0, B0, A, B, P]`,
/// or four joints with the traced point on `A` or `B`): the four-bar, and its input `φ` and
/// branch at the reference.
pub fn four_bar_of(linkage: &Linkage) -> Option<(FourBar, f64, Branch)> {
    let standard = linkage.fixed == [0, 1] && linkage.crank == [0, 2];
    let shape = match (linkage.joints.len(), linkage.dyads.as_slice()) {
        (5, [[3, 2, 1], [4, 2, 3]]) if linkage.point == 4 => true,
        (4, [[3, 2, 1]]) => linkage.point == 2 || linkage.point == 3,
        _ => false,
    };
    if !(standard && shape) {
        return None;
    }
    let p = |i: usize| Point::new(linkage.joints[i][0], linkage.joints[i][1]);
    let (a0, b0, a, b) = (p(0), p(1), p(2), p(3));
    let traced = p(linkage.point);
    let e = (b - a).normalize();
    let rel = traced - a;
    let coupler_point = [rel.dot(&e), e.x * rel.y - e.y * rel.x];
    let four_bar = FourBar::new(
        [a0, b0],
        (a - a0).norm(),
        (b - a).norm(),
        (b - b0).norm(),
        coupler_point,
    )
    .ok()?;
    let (ground, crank) = (b0 - a0, a - a0);
    let phi = (crank.y.atan2(crank.x) - ground.y.atan2(ground.x)).rem_euclid(TAU);
    let scale = (b - a).norm() + (a - a0).norm() + (b - b0).norm() + ground.norm();
    let branch = [Branch::Plus, Branch::Minus]
        .into_iter()
        .filter_map(|branch| Some((branch, (four_bar.position(phi, branch)?.b - b).norm())))
        .filter(|(_, miss)| *miss <= 1e-6 * scale)
        .min_by(|x, y| x.1.total_cmp(&y.1))?
        .0;
    Some((four_bar, phi, branch))
}

/// The four-bar of `linkage` as a mechanism on the circuit through its reference.
fn four_bar_mechanism(linkage: &Linkage) -> Option<Mechanism> {
    let (four_bar, phi, branch) = four_bar_of(linkage)?;
    let at = four_bar.position(phi, branch)?;
    let circuit = four_bar
        .circuits(DRAWN_SAMPLES)
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let miss = c
                .input_angles
                .iter()
                .zip(&c.branches)
                .filter_map(|(&phi, &branch)| four_bar.position(phi, branch))
                .map(|q| (q.b - at.b).norm() + (q.coupler_point - at.coupler_point).norm())
                .fold(f64::INFINITY, f64::min);
            (k, miss)
        })
        .min_by(|x, y| x.1.total_cmp(&y.1))?
        .0;
    Some(Mechanism::FourBar {
        grashof: four_bar.grashof(),
        linkage: four_bar,
        circuit,
    })
}

/// The request's linkage (any document `analyze` reads), checked.
fn body_linkage(body: &Body<'_>) -> Result<Linkage> {
    let document = body.get("linkage").ok_or_else(|| {
        invalid("linkage must be a linkage in the general form (or a document holding one)")
    })?;
    linkage_of(document, 1, Path::new(SOURCE))
}

/// DESIGN `fit_error` of a linkage: a four-bar's exactly as a path answer's is measured
/// ([`fit_error`] of the four-bar on the circuit through its reference), any other
/// linkage's the RMS distance from `points` to the traced point's closed circuit
/// ([`FIT_SAMPLES`] crank steps per turn) over the points' RMS radius. Infinite where the
/// reference does not close.
pub fn linkage_fit_error(points: &[Point], linkage: &Linkage) -> f64 {
    if let Some(four_bar) = four_bar_mechanism(linkage) {
        return fit_error(points, &four_bar);
    }
    match linkage.circuit(FIT_SAMPLES) {
        Some(trace) => {
            rms_distance(points, &trace.points(linkage.point), true) / rms_radius(points)
        }
        None => f64::INFINITY,
    }
}

fn xy(p: Point) -> [f64; 2] {
    [p.x, p.y]
}

/// The rigid triangles of `linkage` (a coupler with its coupler point, a ternary link): the
/// dyads whose two known joints are themselves joined by a link placed before, `[from, to,
/// new]`.
fn plates(linkage: &Linkage) -> Vec<[usize; 3]> {
    let links = linkage.links();
    let joined = |a: usize, b: usize| {
        links
            .iter()
            .any(|&[i, j]| (i, j) == (a, b) || (i, j) == (b, a))
    };
    linkage
        .dyads
        .iter()
        .filter(|&&[_, from, to]| joined(from, to))
        .map(|&[new, from, to]| [from, to, new])
        .collect()
}

/// `POST /api/linkage/frames` (`{"linkage", "points", "frames"}`): the linkage re-simulated
/// over its circuit — every joint at `frames` (2–2000, default 120) evenly spaced samples,
/// the traced `curve`, its `links` and rigid `plates`, each loop's `transmission` range,
/// a four-bar's `grashof` class, the `verification`, and with a path task `points` its
/// `fit_error` (as a path answer's).
pub fn frames(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["linkage", "points", "frames"])?;
    let linkage = body_linkage(&body)?;
    let count = match body.get("frames") {
        None => DEFAULT_FRAMES,
        Some(v) => v
            .as_u64()
            .filter(|n| (2..=MAX_FRAMES as u64).contains(n))
            .ok_or_else(|| {
                invalid(format!(
                    "frames must be an integer between 2 and {MAX_FRAMES}"
                ))
            })? as usize,
    };
    let points = match body.get("points") {
        Some(_) => Some(body.points(limits)?),
        None => None,
    };
    let trace = linkage.circuit(DRAWN_SAMPLES).ok_or_else(|| {
        Error::InvalidMechanism(
            "the linkage does not assemble at its reference: some dyad's two links cannot \
             reach"
                .into(),
        )
    })?;
    crate::cancel::check()?;
    let n = trace.positions.len();
    let frames: Vec<Value> = (0..count.min(n))
        .map(|k| {
            let i = k * n / count.min(n);
            json!({
                "input": trace.input_angles[i],
                "joints": trace.positions[i].iter().map(|&p| xy(p)).collect::<Vec<_>>(),
            })
        })
        .collect();
    let p = |i: usize| Point::new(linkage.joints[i][0], linkage.joints[i][1]);
    let links = linkage.links();
    let link_length_error = trace
        .positions
        .iter()
        .flat_map(|at| {
            links.iter().map(move |&[i, j]| {
                let reference = (p(i) - p(j)).norm();
                ((at[i] - at[j]).norm() - reference).abs() / reference
            })
        })
        .fold(0.0, f64::max);
    let analysis = analyze(
        &linkage,
        None,
        &AnalysisOptions {
            samples: DRAWN_SAMPLES,
            ..AnalysisOptions::default()
        },
    )?;
    let transmission: Vec<LoopTransmission> = analysis
        .transmission
        .iter()
        .map(|t| LoopTransmission {
            dyad: t.dyad,
            joint: t.joint,
            range: t.range,
        })
        .collect();
    let grashof: Option<Grashof> = four_bar_of(&linkage).map(|(f, _, _)| f.grashof());
    let fit_error = points
        .as_ref()
        .map(|task| linkage_fit_error(task, &linkage));
    let verification = Verification {
        verified: link_length_error <= VERIFIED_LINK_ERROR,
        link_length_error,
        full_rotation: trace.full_rotation,
    };
    Ok(json!({
        "type": if grashof.is_some() { "four-bar" } else { "linkage" },
        "linkage": to_value(&linkage)?,
        "links": links,
        "plates": plates(&linkage),
        "frames": frames,
        "curve": trace.points(linkage.point).into_iter().map(xy).collect::<Vec<_>>(),
        "closed": true,
        "transmission": to_value(&transmission)?,
        "grashof": to_value(&grashof)?,
        "fit_error": fit_error.map(|e| if e.is_finite() { json!(e) } else { Value::Null }),
        "verification": to_value(&verification)?,
    }))
}

/// The refined mechanism as an answer shows it, with its `linkage`.
#[derive(Serialize)]
struct Refined<'a> {
    #[serde(serialize_with = "serialize_with_linkage")]
    mechanism: &'a Mechanism,
}

/// `POST /api/linkage/refine` (`{"linkage", "points"}`): a four-bar's linkage (an answer's,
/// edited) refined on the path task `points` by the path query's full Levenberg–Marquardt
/// refinement started there: the `mechanism` (with its `linkage`), its `fit_error`, the
/// edited one's `start_fit_error`, and `improved` (false when the refinement found nothing
/// better, the edited four-bar then answered unchanged).
pub fn refine(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["linkage", "points"])?;
    let linkage = body_linkage(&body)?;
    let points = body.points(limits)?;
    let start = four_bar_mechanism(&linkage).ok_or_else(|| {
        Error::InvalidMechanism(format!(
            "refine takes a four-bar in the general form (joints [A0, B0, A, B, P], fixed \
             [0, 1], crank [0, 2], dyads [[3, 2, 1], [4, 2, 3]], point 4); this linkage has \
             {} joints and {} dyads",
            linkage.joints.len(),
            linkage.dyads.len()
        ))
    })?;
    let start_fit_error = linkage_fit_error(&points, &linkage);
    // Rounds of the query's refinement while they still gain: an edit starts further from
    // the optimum than a library candidate, and one round stops at its step gain.
    let mut best = refine_placed(&points, &start)?;
    for _ in 1..REFINE_ROUNDS {
        let again = refine_placed(&points, &best.0)?;
        let gained = again.1 < best.1 * (1.0 - 1e-9);
        if again.1 <= best.1 {
            best = again;
        }
        if !gained {
            break;
        }
    }
    let refined = best.0;
    let refined_linkage = of_mechanism(&refined)
        .ok_or_else(|| Error::InvalidMechanism("the refined four-bar does not assemble".into()))?;
    let fit_error = linkage_fit_error(&points, &refined_linkage);
    let (mechanism, linkage_out, fit_error, improved) = if fit_error < start_fit_error {
        (refined, refined_linkage, fit_error, true)
    } else {
        (start, linkage, start_fit_error, false)
    };
    let mut doc = to_value(&Refined {
        mechanism: &mechanism,
    })?;
    doc["mechanism"]["linkage"] = to_value(&linkage_out)?;
    doc["linkage"] = to_value(&linkage_out)?;
    doc["fit_error"] = json!(fit_error);
    doc["start_fit_error"] = json!(start_fit_error);
    doc["improved"] = json!(improved);
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn four_bar() -> FourBar {
        crate::kinematics::linkage::fixtures::crank_rocker([1.5, 1.2])
    }

    #[test]
    fn a_four_bars_general_form_reads_back_as_the_four_bar() {
        let f = four_bar();
        for branch in [Branch::Plus, Branch::Minus] {
            let linkage = Linkage::of_four_bar(&f, 0.7, branch).unwrap();
            let (g, phi, b) = four_bar_of(&linkage).unwrap();
            assert_eq!(b, branch);
            assert!((phi - 0.7).abs() < 1e-12, "{phi}");
            for (x, y) in [
                (g.crank, f.crank),
                (g.coupler, f.coupler),
                (g.rocker, f.rocker),
                (g.coupler_point[0], f.coupler_point[0]),
                (g.coupler_point[1], f.coupler_point[1]),
            ] {
                assert!((x - y).abs() < 1e-12, "{x} {y}");
            }
        }
    }

    #[test]
    fn a_linkage_that_is_no_four_bar_is_not_read_as_one() {
        let mut linkage = Linkage::of_four_bar(&four_bar(), 0.7, Branch::Plus).unwrap();
        linkage.dyads[1] = [4, 3, 2];
        assert!(four_bar_of(&linkage).is_none());
    }

    #[test]
    fn a_four_bars_linkage_fits_as_its_mechanism_and_any_linkage_as_its_circuit() {
        let f = four_bar();
        let m = Mechanism::FourBar {
            grashof: f.grashof(),
            linkage: f,
            circuit: 0,
        };
        let linkage = of_mechanism(&m).unwrap();
        let (curve, _) = m.fit_curve().unwrap();
        // Points near the curve, off it by a known wobble.
        let points: Vec<Point> = (0..40)
            .map(|k| {
                let p = curve[k * curve.len() / 40];
                Point::new(p.x + 0.01 * (k as f64).sin(), p.y + 0.01 * (k as f64).cos())
            })
            .collect();
        let engine = fit_error(&points, &m);
        // The four-bar read back from the joints, to round-off.
        let exact = linkage_fit_error(&points, &linkage);
        assert!((exact - engine).abs() <= 1e-12 * engine, "{engine} {exact}");
        // The same four-bar with its coupler point solved from B and A (no four-bar's form):
        // its circuit's fit, to the sampling's chord error.
        let mut general = linkage.clone();
        general.dyads[1] = [4, 3, 2];
        assert!(four_bar_of(&general).is_none());
        let here = linkage_fit_error(&points, &general);
        assert!((engine - here).abs() <= 1e-3 * engine, "{engine} {here}");
    }

    #[test]
    fn refining_an_edited_four_bar_finds_its_curve_again() {
        let f = four_bar();
        let m = Mechanism::FourBar {
            grashof: f.grashof(),
            linkage: f,
            circuit: 0,
        };
        let linkage = of_mechanism(&m).unwrap();
        let trace = linkage.circuit(360).unwrap();
        let points: Vec<[f64; 2]> = (0..36).map(|k| xy(trace.points(4)[k * 10])).collect();
        let mut edited = linkage.clone();
        edited.joints[1][0] += 0.15;
        let body = json!({"linkage": edited, "points": points});
        let answer = refine(&body, &Limits::server()).unwrap();
        let (start, fit) = (
            answer["start_fit_error"].as_f64().unwrap(),
            answer["fit_error"].as_f64().unwrap(),
        );
        assert!(answer["improved"].as_bool().unwrap());
        assert!(fit < 0.1 * start, "{start} -> {fit}");
        assert_eq!(answer["mechanism"]["type"], "four-bar");
    }

    #[test]
    fn frames_answer_a_six_bar_with_its_plates_and_two_loops() {
        // A Watt-type chain: the four-bar A0 A B B0 with a ternary rocker B0 B C, and the
        // dyad C D C0 closing a second loop to the pivot C0, D traced.
        let linkage = Linkage {
            joints: vec![
                [0.0, 0.0],
                [4.0, 0.0],
                [1.0, 0.0],
                [3.4, 2.9],
                [5.0, 2.0],
                [7.0, 3.0],
                [8.0, 0.0],
            ],
            fixed: vec![0, 1, 6],
            crank: [0, 2],
            dyads: vec![[3, 2, 1], [4, 3, 1], [5, 4, 6]],
            point: 5,
        };
        linkage.validate().unwrap();
        let body = json!({"linkage": linkage, "frames": 30});
        let answer = frames(&body, &Limits::server()).unwrap();
        assert_eq!(answer["type"], "linkage");
        assert_eq!(answer["frames"].as_array().unwrap().len(), 30);
        assert_eq!(answer["plates"], json!([[3, 1, 4]]));
        assert_eq!(answer["transmission"].as_array().unwrap().len(), 2);
        assert!(answer["grashof"].is_null());
        assert_eq!(answer["verification"]["verified"], true);
    }

    #[test]
    fn bad_requests_are_named() {
        let limits = Limits::server();
        let e = frames(&json!({}), &limits).unwrap_err().to_string();
        assert!(e.contains("linkage must be"), "{e}");
        let linkage = Linkage::of_four_bar(&four_bar(), 0.7, Branch::Plus).unwrap();
        let e = frames(&json!({"linkage": linkage, "frames": 1}), &limits)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("frames must be an integer between 2 and 2000"),
            "{e}"
        );
        let mut broken = linkage.clone();
        broken.joints[3] = [f64::NAN, 0.0];
        let e = frames(&json!({"linkage": broken}), &limits)
            .unwrap_err()
            .to_string();
        assert!(e.contains("request"), "{e}");
        let mut six = linkage.clone();
        six.dyads[1] = [4, 3, 2];
        let e = refine(
            &json!({"linkage": six, "points": [[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 2]]}),
            &limits,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("refine takes a four-bar"), "{e}");
    }
}
