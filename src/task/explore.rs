//! What the explorer adds to the queries: a task file read by the engine, one body point's
//! trajectory and constraints, two pins assembled into a mechanism, a motion answer's
//! mechanism moving through its task, and any path answer's mechanism moving or drawn for
//! CAD (`POST /api/task/read`, `/api/motion/point`, `/api/motion/assemble`,
//! `/api/motion/frames`, `/api/mechanism/frames`, `/api/export/dxf`).

use std::path::Path;

use serde_json::{json, Value};

use super::motion::MotionRequest;
use super::{invalid, to_value, Body, Limits};
use crate::error::Result;
use crate::identify::constraints_near;
use crate::input::{parse_task, TaskFile};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::Linkage;
use crate::kinematics::motion::Motion;
use crate::library::mechanism::Mechanism;
use crate::limits::MAX_COORDINATE;
use crate::mechanism::assembly::{assembled_from, constraints_of, reassembled, Constraint};
use crate::mechanism::frames::{constraint_frames, frames, motion_frames as mechanism_moving};
use crate::query::assemble_pins;
use crate::report::svg::Drawable;
use crate::shape::align::curve_spectrum;
use crate::shape::curve::Curve;

/// Most frames of a mechanism's animation.
pub(crate) const MAX_FRAMES: usize = 2_000;

/// `POST /api/task/read` (`{"text", "name", "kind"}`): a task file's text read by the one
/// task-file reader, `{"kind": "path", "points"}` or `{"kind": "motion", "poses"}` with
/// angles in radians; `kind` (`path` or `motion`) says which the file must be.
pub fn read(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["text", "name", "kind"])?;
    let text = body
        .get("text")
        .and_then(Value::as_str)
        .ok_or_else(|| invalid("text must be the task file's text"))?;
    let name = match body.get("name") {
        None => "task",
        Some(v) => v
            .as_str()
            .ok_or_else(|| invalid("name must be the task file's name"))?,
    };
    let kind = match body.get("kind") {
        None => None,
        Some(v) => Some(
            v.as_str()
                .and_then(|k| k.parse().ok())
                .ok_or_else(|| invalid("kind must be `path` or `motion`"))?,
        ),
    };
    let task = parse_task(text, Path::new(name), kind)?;
    limits.check_points(task.len())?;
    Ok(task_document(&task))
}

/// A task as the JSON document the API takes: `{"kind", "points"}` or `{"kind", "poses"}`.
pub fn task_document(task: &TaskFile) -> Value {
    match task {
        TaskFile::Path(points) => json!({
            "kind": "path",
            "points": points.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        }),
        TaskFile::Motion(poses) => json!({
            "kind": "motion",
            "poses": poses.iter().map(Pose::to_array).collect::<Vec<_>>(),
        }),
    }
}

/// The task motion of a body `{"poses", "options": {bspline, open, closed}, ...}`.
fn body_motion(body: &Body<'_>, limits: &Limits) -> Result<Motion> {
    let request: MotionRequest = body.options()?;
    request.motion(body.poses(limits)?, limits)
}

/// A body point `[x, y]` of the request, its coordinates bounded as a task's are.
fn body_point(value: Option<&Value>, what: &str) -> Result<Point> {
    let xy: [f64; 2] = value
        .and_then(|v| serde_json::from_value(v.clone()).ok())
        .filter(|p: &[f64; 2]| p.iter().all(|c| c.abs() <= MAX_COORDINATE))
        .ok_or_else(|| {
            invalid(format!(
                "{what} must be [x, y] of numbers of magnitude at most {MAX_COORDINATE:e}"
            ))
        })?;
    Ok(Point::new(xy[0], xy[1]))
}

/// `POST /api/motion/point` (`{"poses", "point": [x, y], "options"}`): what chapter 8's
/// designer sees of one body point — its trajectory, its position spectrum (harmonics
/// −8..8) and its best constraint of each family — and the task motion's `poses` as the
/// engine samples them.
pub fn motion_point(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["poses", "point", "options"])?;
    let motion = body_motion(&body, limits)?;
    let p = body_point(body.get("point"), "point")?;
    let trajectory = motion.trajectory(p);
    let spectrum: Vec<f64> = Curve::new(trajectory.clone(), motion.is_closed())
        .and_then(|c| curve_spectrum(&c, 64))
        .map(|s| (-8..=8).map(|n| s.get(n).norm()).collect())
        .unwrap_or_default();
    Ok(json!({
        "body_point": [p.x, p.y],
        "poses": motion.poses().iter().map(Pose::to_array).collect::<Vec<_>>(),
        "trajectory": trajectory.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>(),
        "spectrum": {"harmonics": [-8, 8], "amplitudes": spectrum},
        "constraints": to_value(&constraints_near(&motion, p))?,
    }))
}

/// `POST /api/motion/assemble` (`{"poses", "points": [[x, y], [x, y]], "options"}`): the
/// best constraint found from each point, the mechanism of the catalogue they make,
/// verified, and its body pose re-assembled at every task pose (`null` where it does not
/// assemble).
pub fn motion_assemble(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["poses", "points", "options"])?;
    let motion = body_motion(&body, limits)?;
    let pins = body
        .get("points")
        .and_then(|v| v.as_array())
        .filter(|a| a.len() == 2)
        .ok_or_else(|| invalid("points must be two body points [[x, y], [x, y]]"))?;
    let pin = |i: usize| body_point(pins.get(i), &format!("points[{i}]"));
    let assembly = assemble_pins(&motion, [pin(0)?, pin(1)?])?;
    let frames: Vec<Option<[f64; 3]>> = reassembled(&motion, &assembly)
        .into_iter()
        .map(|pose| pose.map(|p| p.to_array()))
        .collect();
    let mut doc = to_value(&assembly)?;
    doc["poses"] = json!(motion
        .poses()
        .iter()
        .map(Pose::to_array)
        .collect::<Vec<_>>());
    doc["frames"] = json!(frames);
    Ok(doc)
}

/// `POST /api/motion/frames` (`{"poses", "options", "result"}`): the mechanism of a motion
/// answer (`result`: a result of `query motion` or the answer of `/api/motion/assemble`,
/// read by its two constraints) at every task pose, every joint placed by the engine and
/// its links named, `{"type", "links", "frames"}` with `null` frames where it does not
/// assemble. A result of one constraint (a line constraint of the query) is its joints with
/// the body at the task poses.
pub fn motion_frames(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["poses", "options", "result"])?;
    let motion = body_motion(&body, limits)?;
    let result = body
        .get("result")
        .ok_or_else(|| invalid("result must be a motion answer's result document"))?;
    let moving = match <[Constraint; 2]>::try_from(constraints_of(result)?) {
        Ok(pair) => mechanism_moving(&motion, &assembled_from(&motion, &pair)?),
        Err(alone) => constraint_frames(&motion, &alone[0]),
    };
    to_value(&moving)
}

/// The request's `mechanism`: a path answer's mechanism document, checked.
fn mechanism(body: &Body<'_>) -> Result<Mechanism> {
    let mechanism: Mechanism = body
        .get("mechanism")
        .and_then(|m| serde_json::from_value(m.clone()).ok())
        .ok_or_else(|| invalid("mechanism must be a mechanism document of a path answer"))?;
    mechanism.validated()
}

/// `POST /api/mechanism/frames` (`{"mechanism": ..., "frames": N}`): a path answer's
/// mechanism moving along its curve, for drawing and animating it.
pub fn mechanism_frames(body: &Value) -> Result<Value> {
    let body = Body::new(body, &["mechanism", "frames"])?;
    let mechanism = mechanism(&body)?;
    let count = match body.get("frames") {
        None => 120,
        Some(v) => v
            .as_u64()
            .filter(|n| (2..=MAX_FRAMES as u64).contains(n))
            .ok_or_else(|| {
                invalid(format!(
                    "frames must be an integer between 2 and {MAX_FRAMES}"
                ))
            })? as usize,
    };
    to_value(&frames(&mechanism, count)?)
}

/// `POST /api/export/dxf` (`{"mechanism": ..., "points"}`): `{"dxf": text}`, the
/// mechanism as `--dxf` writes it (link plates with pivot holes, one layer per link, the
/// curve, and the path task's `points` when given); any answer's mechanism with a
/// `linkage` is drawn from that alone ([`drawable`]).
pub fn mechanism_dxf(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["mechanism", "points"])?;
    let mechanism = body
        .get("mechanism")
        .ok_or_else(|| invalid("mechanism must be a mechanism document of an answer"))?;
    let points = match body.get("points") {
        Some(_) => body.points(limits)?,
        None => Vec::new(),
    };
    Ok(json!({ "dxf": crate::report::dxf::drawable_dxf(&drawable(mechanism)?, &points)? }))
}

/// What the drawings (SVG, DXF) show of a mechanism document: its `linkage` (the general
/// form every revolute answer carries: a path answer's, a motion answer's, a synthesized
/// design's) when it has one, checked, its joints within the coordinate limit; otherwise
/// the path answer's mechanism it must be.
pub fn drawable(document: &Value) -> Result<Drawable> {
    let Some(linkage) = document.get("linkage") else {
        let mechanism: Mechanism = serde_json::from_value(document.clone()).map_err(|_| {
            invalid(
                "mechanism must be a mechanism document of a path answer, or one with a linkage",
            )
        })?;
        return Ok(Drawable::Mechanism(mechanism.validated()?));
    };
    let linkage: Linkage = serde_json::from_value(linkage.clone()).map_err(|e| {
        invalid(format!(
            "mechanism.linkage must be a linkage (joints, fixed, crank, dyads, point): {e}"
        ))
    })?;
    linkage.validate()?;
    if let Some(i) = linkage
        .joints
        .iter()
        .position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE))
    {
        return Err(invalid(format!(
            "mechanism.linkage: joint {i} is beyond the coordinate limit {MAX_COORDINATE:e}"
        )));
    }
    Ok(Drawable::Linkage(linkage))
}
