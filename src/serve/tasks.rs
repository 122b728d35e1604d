//! What each API route computes: the request's task read by the task-file reader, its
//! options checked as the CLI checks them, then one library call whose answer is serialized
//! exactly as `--json` prints it.

use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::compare::{compare_document, CompareOptions};
use crate::error::{Error, Result};
use crate::input::{parse_path, parse_poses};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::Motion;
use crate::library::atlas::Atlas;
use crate::query::assembly::{assemble, reassembled, Assembly};
use crate::query::bounds::{DesignBounds, MOTION_TYPES, PATH_TYPES};
use crate::query::frames::frames;
use crate::query::identify::{circle_point_from, ellipse_points, line_point_from, PointConstraint};
use crate::query::mechanism::Mechanism;
use crate::query::{query_motion, query_path, task_motion, MotionQueryOptions, PathQueryOptions};
use crate::report::describe::describe;
use crate::shape::align::curve_spectrum;
use crate::shape::curve::{Closure, Curve};
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};
use crate::synth::{library_seeds, synthesize, Start, SynthOptions, Timing, LIBRARY_RESULTS};

use super::Limits;

/// Where a request's task comes from, in error messages.
const SOURCE: &str = "request";

fn invalid(message: impl Into<String>) -> Error {
    Error::InvalidOption(message.into())
}

/// A request's `options`, each key a CLI long option (`-` written `_`); unknown keys refused.
fn options<O: DeserializeOwned + Default>(body: &Value) -> Result<O> {
    match body.get("options") {
        None | Some(Value::Null) => Ok(O::default()),
        Some(o) => serde_json::from_value(o.clone()).map_err(|e| invalid(format!("options: {e}"))),
    }
}

/// `--open` / `--closed` as the JSON options `open` and `closed`.
fn closure(closed: Option<bool>, open: Option<bool>) -> Result<Option<bool>> {
    match (closed, open) {
        (Some(c), Some(o)) if c == o => Err(invalid(
            "options: `open` and `closed` contradict each other",
        )),
        (Some(c), _) => Ok(Some(c)),
        (None, Some(o)) => Ok(Some(!o)),
        (None, None) => Ok(None),
    }
}

/// `-k`: at least 1, at most `limit`.
fn results(k: Option<usize>, default: usize, limit: usize) -> Result<usize> {
    match k.unwrap_or(default) {
        0 => Err(invalid("-k must be at least 1")),
        k if k > limit => Err(invalid(format!("-k must be at most {limit}, got {k}"))),
        k => Ok(k),
    }
}

fn descriptor(name: &Option<String>) -> Result<DescriptorKind> {
    name.as_deref().unwrap_or("position").parse()
}

/// A path task (`{"points": ...}`), checked as a task file is and bounded by `limits`.
fn points(body: &Value, limits: &Limits) -> Result<Vec<Point>> {
    let points = parse_path(&task_text(body, "points")?, SOURCE.as_ref())?;
    limits.check_points(points.len())?;
    Ok(points)
}

/// A motion task (`{"poses": ...}`), checked as a task file is and bounded by `limits`.
fn poses(body: &Value, limits: &Limits) -> Result<Vec<Pose>> {
    let poses = parse_poses(&task_text(body, "poses")?, SOURCE.as_ref())?;
    limits.check_points(poses.len())?;
    Ok(poses)
}

/// A motion task: its poses, or with `bspline` the B-spline motion they control.
fn motion(
    body: &Value,
    limits: &Limits,
    bspline: Option<usize>,
    closed: Option<bool>,
) -> Result<Motion> {
    if let Some(n) = bspline {
        limits.check_points(n)?;
    }
    task_motion(poses(body, limits)?, closed, bspline)
}

/// The task part of the body as the task-file JSON the reader takes.
fn task_text(body: &Value, key: &str) -> Result<String> {
    let task = body
        .get(key)
        .ok_or_else(|| invalid(format!("the request has no \"{key}\" array")))?;
    Ok(json!({ key: task }).to_string())
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathOptions {
    closed: Option<bool>,
    open: Option<bool>,
    descriptor: Option<String>,
    k: Option<usize>,
    #[serde(flatten)]
    design: DesignOptions,
}

/// The design-constraint options (`--max-link-ratio`, ...); a list is a comma-separated
/// string as on the command line, or an array of names.
#[derive(Default, Deserialize)]
struct DesignOptions {
    max_link_ratio: Option<f64>,
    pivots_in: Option<[f64; 4]>,
    grashof: Option<Names>,
    min_transmission: Option<f64>,
    types: Option<Names>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Names {
    Text(String),
    List(Vec<String>),
}

impl Names {
    fn joined(&self) -> String {
        match self {
            Names::Text(t) => t.clone(),
            Names::List(l) => l.join(","),
        }
    }
}

impl DesignOptions {
    fn bounds(&self, types: &[&str]) -> Result<DesignBounds> {
        let bounds = DesignBounds {
            max_link_ratio: self.max_link_ratio,
            pivots_in: self.pivots_in,
            grashof: match &self.grashof {
                Some(g) => DesignBounds::parse_grashof(&g.joined())?,
                None => Vec::new(),
            },
            min_transmission_deg: self.min_transmission,
            types: match &self.types {
                Some(t) => DesignBounds::parse_types(&t.joined(), types)?,
                None => Vec::new(),
            },
        };
        bounds.validate()?;
        Ok(bounds)
    }
}

/// `POST /api/query/path`: the `query path --json` document.
pub fn path_query(atlas: &Atlas, body: &Value, limits: &Limits) -> Result<Value> {
    let o: PathOptions = options(body)?;
    let options = PathQueryOptions {
        closed: closure(o.closed, o.open)?,
        descriptor: descriptor(&o.descriptor)?,
        results: results(o.k, 5, limits.max_results)?,
        bounds: o.design.bounds(&PATH_TYPES)?,
        ..Default::default()
    };
    let points = points(body, limits)?;
    to_value(&query_path(atlas, &points, &options)?)
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotionOptions {
    bspline: Option<usize>,
    closed: Option<bool>,
    open: Option<bool>,
    region: Option<Vec<f64>>,
    grid: Option<usize>,
    descriptor: Option<String>,
    k: Option<usize>,
    lines: Option<bool>,
    maps: Option<bool>,
    #[serde(flatten)]
    design: DesignOptions,
}

/// `POST /api/query/motion`: the `query motion --json` document; with `"maps": true` also
/// `maps`, the error maps as numeric grids.
pub fn motion_query(atlas: &Atlas, body: &Value, limits: &Limits) -> Result<Value> {
    let o: MotionOptions = options(body)?;
    let region = match o.region.as_deref() {
        None => None,
        Some(&[x0, y0, x1, y1]) => Some([x0, y0, x1, y1]),
        Some(r) => {
            return Err(invalid(format!(
                "--region takes four numbers X0,Y0,X1,Y1, got {}",
                r.len()
            )))
        }
    };
    let grid = o.grid.unwrap_or(100);
    if !(2..=limits.max_grid).contains(&grid) {
        return Err(invalid(format!(
            "--grid must be between 2 and {}, got {grid}",
            limits.max_grid
        )));
    }
    let options = MotionQueryOptions {
        region,
        grid,
        descriptor: descriptor(&o.descriptor)?,
        results: results(o.k, 10, limits.max_results)?,
        lines: o.lines.unwrap_or(false),
        bounds: o.design.bounds(&MOTION_TYPES)?,
        ..Default::default()
    };
    let motion = motion(body, limits, o.bspline, closure(o.closed, o.open)?)?;
    let report = query_motion(atlas, &motion, &options)?;
    let mut doc = to_value(&report)?;
    if o.maps.unwrap_or(false) {
        let map = &report.map;
        doc["maps"] = json!({
            "region": map.region,
            "grid": map.grid,
            "descriptor": report.descriptor,
            "errors": map.errors,
            "degenerate": map.degenerate,
        });
    }
    Ok(doc)
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointOptions {
    bspline: Option<usize>,
    closed: Option<bool>,
    open: Option<bool>,
}

impl PointOptions {
    fn motion(&self, body: &Value, limits: &Limits) -> Result<Motion> {
        motion(body, limits, self.bspline, closure(self.closed, self.open)?)
    }
}

/// A body point `[x, y]` of the request.
fn body_point(value: Option<&Value>, what: &str) -> Result<Point> {
    let xy: [f64; 2] = value
        .and_then(|v| serde_json::from_value(v.clone()).ok())
        .filter(|p: &[f64; 2]| p.iter().all(|c| c.is_finite()))
        .ok_or_else(|| invalid(format!("{what} must be [x, y] of finite numbers")))?;
    Ok(Point::new(xy[0], xy[1]))
}

/// The constraints found from a body point (chapter 7.5): circle or arc, line and ellipse,
/// each refined by least squares from it; those that do not converge are left out.
fn constraints_near(motion: &Motion, seed: Point) -> Vec<PointConstraint> {
    let ellipse = ellipse_points(motion, &[seed])
        .ok()
        .and_then(|e| e.into_iter().next());
    [
        circle_point_from(motion, seed).ok(),
        line_point_from(motion, seed).ok(),
        ellipse,
    ]
    .into_iter()
    .flatten()
    .filter(|c| c.error.is_finite())
    .collect()
}

/// `POST /api/motion/point` (`{"poses", "point": [x, y]}`): what chapter 8's designer sees
/// of one body point — its trajectory, its position spectrum (harmonics −8..8) and its best
/// constraint of each family.
pub fn motion_point(body: &Value, limits: &Limits) -> Result<Value> {
    let o: PointOptions = options(body)?;
    let motion = o.motion(body, limits)?;
    let p = body_point(body.get("point"), "point")?;
    let trajectory = motion.trajectory(p);
    let spectrum: Vec<f64> = Curve::new(trajectory.clone(), motion.is_closed())
        .and_then(|c| curve_spectrum(&c, 64))
        .map(|s| (-8..=8).map(|n| s.get(n).norm()).collect())
        .unwrap_or_default();
    Ok(json!({
        "body_point": [p.x, p.y],
        "trajectory": trajectory.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>(),
        "spectrum": {"harmonics": [-8, 8], "amplitudes": spectrum},
        "constraints": to_value(&constraints_near(&motion, p))?,
    }))
}

/// `POST /api/motion/assemble` (`{"poses", "points": [[x, y], [x, y]]}`): the best
/// constraint found from each point, the mechanism of the catalogue they make, verified,
/// and its body pose re-assembled at every task pose (`null` where it does not assemble).
pub fn motion_assemble(body: &Value, limits: &Limits) -> Result<Value> {
    let o: PointOptions = options(body)?;
    let motion = o.motion(body, limits)?;
    let pins = body
        .get("points")
        .and_then(|v| v.as_array())
        .filter(|a| a.len() == 2);
    let pins = pins.ok_or_else(|| invalid("points must be two body points [[x, y], [x, y]]"))?;
    let best = |i: usize| -> Result<PointConstraint> {
        let p = body_point(pins.get(i), &format!("points[{i}]"))?;
        constraints_near(&motion, p)
            .into_iter()
            .min_by(|a, b| a.error.total_cmp(&b.error))
            .ok_or_else(|| {
                Error::Degenerate(format!("no constraint fits the trajectory of points[{i}]"))
            })
    };
    let (a, b) = (best(0)?, best(1)?);
    let assembly: Assembly = assemble(&motion, &a, &b).ok_or_else(|| {
        Error::Degenerate(format!(
            "a {} pin and a {} pin make no mechanism of the catalogue (or the pins coincide)",
            a.family, b.family
        ))
    })?;
    let frames: Vec<Option<[f64; 3]>> = reassembled(&motion, &assembly)
        .into_iter()
        .map(|pose| pose.map(|p| [p.x, p.y, p.theta]))
        .collect();
    let mut doc = to_value(&assembly)?;
    doc["poses"] = json!(motion
        .poses()
        .iter()
        .map(|p| [p.x, p.y, p.theta])
        .collect::<Vec<_>>());
    doc["frames"] = json!(frames);
    Ok(doc)
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SynthRequestOptions {
    closed: Option<bool>,
    open: Option<bool>,
    timing: Option<String>,
    range: Option<f64>,
    harmonics: Option<usize>,
    kmax: Option<f64>,
    method: Option<String>,
    k: Option<usize>,
    seed: Option<u64>,
}

/// `POST /api/synth/fourbar`: the `synth fourbar --json` document. Only `"method":
/// "library"` reads `atlas`; without one that method is refused.
pub fn synth_fourbar(atlas: Option<&Atlas>, body: &Value, limits: &Limits) -> Result<Value> {
    let o: SynthRequestOptions = options(body)?;
    let points = points(body, limits)?;
    let closed = closure(o.closed, o.open)?;
    let defaults = SynthOptions::default();
    let start = match o.method.as_deref().unwrap_or("anneal") {
        "anneal" => Start::Anneal,
        "grid" => Start::Grid,
        "library" => {
            let atlas =
                atlas.ok_or_else(|| invalid("--method library needs a library to seed from"))?;
            let closed = Closure::of(&points, closed).closed;
            Start::Seeds(library_seeds(atlas, &points, closed, LIBRARY_RESULTS)?)
        }
        other => {
            return Err(invalid(format!(
                "--method: `{other}` is not one of anneal, grid, library"
            )))
        }
    };
    let timing = match o.timing.as_deref().unwrap_or("input-angle") {
        "input-angle" => Timing::InputAngle,
        "arc-length" => Timing::ArcLength,
        other => {
            return Err(invalid(format!(
                "--timing: `{other}` is not one of input-angle, arc-length"
            )))
        }
    };
    let options = SynthOptions {
        closed,
        timing,
        input_range: o.range,
        harmonics: o.harmonics,
        kmax: o.kmax.unwrap_or(defaults.kmax),
        start,
        results: results(o.k, defaults.results, limits.max_results)?,
        seed: o.seed.unwrap_or(defaults.seed),
    };
    to_value(&synthesize(&points, &options)?)
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DescribeOptions {
    closed: Option<bool>,
    open: Option<bool>,
    samples: Option<usize>,
    harmonics: Option<usize>,
}

/// `POST /api/describe`: the `describe --json` document.
pub fn describe_path(body: &Value, limits: &Limits) -> Result<Value> {
    let o: DescribeOptions = options(body)?;
    let defaults = DescriptorOptions::default();
    let samples = o.samples.unwrap_or(defaults.samples);
    if !(8..=limits.max_samples).contains(&samples) {
        return Err(invalid(format!(
            "--samples must be between 8 and {}, got {samples}",
            limits.max_samples
        )));
    }
    let options = DescriptorOptions {
        samples,
        harmonics: o.harmonics.unwrap_or(defaults.harmonics),
    };
    let points = points(body, limits)?;
    let closure = Closure::of(&points, closure(o.closed, o.open)?);
    to_value(&describe(&points, closure, &options)?)
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CompareRequestOptions {
    cases: Option<usize>,
    seed: Option<u64>,
    harmonics: Option<Vec<usize>>,
    references: Option<usize>,
    noise: Option<Vec<f64>>,
    library: Option<bool>,
}

/// `POST /api/compare`: the `compare --json` document (`"library": true` also measures
/// retrieval through the served library's trees).
pub fn compare_descriptors(atlas: &Atlas, body: &Value, limits: &Limits) -> Result<Value> {
    let o: CompareRequestOptions = options(body)?;
    let defaults = CompareOptions::default();
    let cases = o.cases.unwrap_or(defaults.cases);
    let references = o.references.unwrap_or(defaults.references);
    if cases > limits.max_cases || references > limits.max_references {
        return Err(invalid(format!(
            "--cases must be at most {} and --references at most {}",
            limits.max_cases, limits.max_references
        )));
    }
    let harmonics = o.harmonics.unwrap_or(vec![3, 5, 8]);
    if let Some(h) = harmonics.iter().find(|h| **h == 0) {
        return Err(invalid(format!(
            "--harmonics: every harmonic count is at least 1, got {h}"
        )));
    }
    let options = CompareOptions {
        cases,
        seed: o.seed.unwrap_or(defaults.seed),
        harmonics,
        references,
        noise: o
            .noise
            .unwrap_or(vec![0.0, 0.5, 1.0, 2.0, 5.0])
            .into_iter()
            .map(|p| p / 100.0)
            .collect(),
        ..Default::default()
    };
    options.validate()?;
    let library = o.library.unwrap_or(false).then_some(atlas);
    to_value(&compare_document(&options, library, None)?)
}

/// The request's `mechanism`: a path answer's mechanism document, checked.
fn mechanism(body: &Value) -> Result<Mechanism> {
    let mechanism: Mechanism = body
        .get("mechanism")
        .and_then(|m| serde_json::from_value(m.clone()).ok())
        .ok_or_else(|| invalid("mechanism must be a mechanism document of a path answer"))?;
    mechanism.validated()
}

/// `POST /api/mechanism/frames` (`{"mechanism": ..., "frames": N}`): a path answer's
/// mechanism moving along its curve, for drawing and animating it.
pub fn mechanism_frames(body: &Value) -> Result<Value> {
    let mechanism = mechanism(body)?;
    let count = match body.get("frames") {
        None => 120,
        Some(v) => v
            .as_u64()
            .filter(|n| (2..=2000).contains(n))
            .ok_or_else(|| invalid("frames must be an integer between 2 and 2000"))?
            as usize,
    };
    to_value(&frames(&mechanism, count)?)
}

/// `POST /api/export/dxf` (`{"mechanism": ...}`): `{"dxf": text}`, the mechanism as
/// `--dxf` writes it (link plates with pivot holes, one layer per link, the curve).
pub fn mechanism_dxf(body: &Value) -> Result<Value> {
    Ok(json!({ "dxf": crate::report::dxf::mechanism_dxf(&mechanism(body)?)? }))
}

fn to_value(doc: &impl serde::Serialize) -> Result<Value> {
    serde_json::to_value(doc).map_err(|e| Error::Io(std::io::Error::other(e)))
}
