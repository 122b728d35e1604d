//! The task layer, under every front end: one request type per task kind, filled alike by
//! the command line (clap), an HTTP body's `options` and Python's keyword arguments (serde),
//! with its defaults in one place and one validation into the engine's options. The keys
//! are the CLI's long option names with `-` written `_`; an unknown key is refused.
//!
//! A JSON request body holds the task (`points` or `poses`, read by the one task-file
//! reader, [`crate::input`]) and its `options`; [`Body`] checks its keys and reads both.
//! The HTTP server and the Python extension answer bodies with the same functions
//! (`answer` in each task's module); the CLI reads task files and calls the same
//! validations and engine calls.

pub mod analyze;
pub mod compare;
pub mod convexity;
pub mod describe;
pub mod explore;
pub mod linkage;
pub mod motion;
mod options;
pub mod path;
pub mod six_r;
pub mod synth;

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{json, Map, Value};

use crate::error::{Error, Result};
use crate::input::{parse_path, parse_poses};
use crate::kinematics::geom::{Point, Pose};
use crate::limits::{GRID, MAX_TASK_POINTS, RESULTS, SAMPLES};

pub use options::{ClosureFlags, Corners, DesignRequest, List, Method};

/// The bounds every request is held to: the command line's documented ones
/// ([`Limits::cli`]), or a server's tighter ones ([`Limits::server`]).
#[derive(Clone, Debug)]
pub struct Limits {
    /// Largest request body, bytes (413 beyond). Server 8 MiB.
    pub max_body_bytes: usize,
    /// Most points or poses in a task, and B-spline samples (413 beyond). Server 20,000.
    pub max_points: usize,
    /// Largest error-map grid per side. Server 200.
    pub max_grid: usize,
    /// Most results (`k`). Server 100.
    pub max_results: usize,
    /// Most arc-length samples of `describe`. Server 65,536.
    pub max_samples: usize,
    /// Most comparison cases per family and noise level. Server 100.
    pub max_cases: usize,
    /// Most comparison reference entries per family. Server 2,000.
    pub max_references: usize,
    /// Longest a request may compute (503 beyond). Server 120 s.
    pub timeout: std::time::Duration,
    /// Requests admitted at once, computing (four per core) or queued (503 beyond). Server 32.
    pub max_concurrent: usize,
}

impl Limits {
    /// The bounds of `kinatlas serve`.
    pub fn server() -> Limits {
        Limits {
            max_body_bytes: 8 << 20,
            max_points: 20_000,
            max_grid: 200,
            max_results: 100,
            max_samples: 65_536,
            max_cases: 100,
            max_references: 2_000,
            timeout: std::time::Duration::from_secs(120),
            max_concurrent: 32,
        }
    }

    /// The command line's bounds (README, "Limits"): a script asks what the CLI may ask.
    pub fn cli() -> Limits {
        Limits {
            max_points: MAX_TASK_POINTS,
            max_grid: *GRID.end(),
            max_results: *RESULTS.end(),
            max_samples: *SAMPLES.end(),
            max_cases: 10_000,
            max_references: 100_000,
            ..Limits::server()
        }
    }

    /// [`Error::TooLarge`] for a task of more than [`Limits::max_points`] points or poses.
    pub fn check_points(&self, n: usize) -> Result<()> {
        if n > self.max_points {
            return Err(Error::TooLarge(format!(
                "{n} points or poses; at most {} are accepted here",
                self.max_points
            )));
        }
        Ok(())
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits::server()
    }
}

/// Where a request's task comes from, in error messages.
const SOURCE: &str = "request";

/// A JSON request body: an object whose keys are the task's (`points`, `poses`, ...) and
/// `options`; any other key is refused.
pub struct Body<'a> {
    fields: &'a Map<String, Value>,
}

impl<'a> Body<'a> {
    /// `body` when it is an object holding only `keys`.
    pub fn new(body: &'a Value, keys: &[&str]) -> Result<Body<'a>> {
        let fields = body
            .as_object()
            .ok_or_else(|| invalid("the request body must be a JSON object"))?;
        if let Some(key) = fields.keys().find(|k| !keys.contains(&k.as_str())) {
            return Err(invalid(format!(
                "the request has an unknown key `{}`; it takes {}",
                crate::error::echo(key),
                keys.join(", ")
            )));
        }
        Ok(Body { fields })
    }

    /// The value of `key`, if given.
    pub fn get(&self, key: &str) -> Option<&'a Value> {
        self.fields.get(key).filter(|v| !v.is_null())
    }

    /// The request's `options` as the request type `R` (its defaults where absent).
    pub fn options<R: DeserializeOwned + Serialize + Default>(&self) -> Result<R> {
        options(self.get("options"))
    }

    /// The path task `points`, read as a task file is and bounded by `limits`.
    pub fn points(&self, limits: &Limits) -> Result<Vec<Point>> {
        let points = parse_path(&self.task_text("points", limits)?, Path::new(SOURCE))?;
        limits.check_points(points.len())?;
        Ok(points)
    }

    /// The motion task `poses`, read as a task file is and bounded by `limits`.
    pub fn poses(&self, limits: &Limits) -> Result<Vec<Pose>> {
        let poses = parse_poses(&self.task_text("poses", limits)?, Path::new(SOURCE))?;
        limits.check_points(poses.len())?;
        Ok(poses)
    }

    /// The task under `key` as the task-file JSON the reader takes, its item count bounded
    /// by `limits` before it is read (one limit and one message, however many items).
    fn task_text(&self, key: &str, limits: &Limits) -> Result<String> {
        let task = self
            .get(key)
            .ok_or_else(|| invalid(format!("the request has no \"{key}\" array")))?;
        if let Some(items) = task.as_array() {
            limits.check_points(items.len())?;
        }
        Ok(json!({ key: task }).to_string())
    }
}

fn invalid(message: impl Into<String>) -> Error {
    Error::InvalidOption(message.into())
}

/// Options given as a JSON object (an HTTP body's `options`, Python's keywords) as the
/// request type `R`; absent keys take `R`'s defaults. A refusal names the key.
pub fn options<R: DeserializeOwned + Serialize + Default>(given: Option<&Value>) -> Result<R> {
    let map = match given {
        None | Some(Value::Null) => return Ok(R::default()),
        Some(Value::Object(map)) => map,
        Some(_) => return Err(invalid("options must be an object of option values")),
    };
    let known = known_keys::<R>();
    if let Some(key) = map.keys().find(|k| !known.contains(k)) {
        return Err(invalid(format!(
            "unknown option `{}`; the options here are {}",
            crate::error::echo(key),
            known.join(", ")
        )));
    }
    let whole = match serde_json::from_value::<R>(Value::Object(map.clone())) {
        Ok(request) => return Ok(request),
        Err(e) => e,
    };
    // Which key is at fault: each one alone.
    for (key, value) in map {
        if let Err(e) = serde_json::from_value::<R>(json!({ key: value })) {
            return Err(option_error(key, value, &e.to_string()));
        }
    }
    Err(invalid(format!("options: {whole}")))
}

/// The keys a request type takes: those of its defaults, serialized.
fn known_keys<R: Serialize + Default>() -> Vec<String> {
    match serde_json::to_value(R::default()) {
        Ok(Value::Object(o)) => o.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// The refusal of `value` for `key`, in the words of the option, not of Rust's types.
fn option_error(key: &str, value: &Value, serde: &str) -> Error {
    let expected = serde
        .split_once(", expected ")
        .filter(|_| serde.starts_with("invalid type") || serde.starts_with("invalid value"));
    let problem = match expected {
        Some((_, wanted)) => format!("must be {}, got {value}", expectation(wanted)),
        None => serde.to_string(),
    };
    Error::option(key, problem)
}

/// serde's name of what a field takes, in a user's words.
fn expectation(serde: &str) -> String {
    match serde {
        "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number, at least 0".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" => "true or false".into(),
        "a string" => "text".into(),
        s if s.starts_with("a sequence") || s.starts_with("an array") => "a list".into(),
        s => s.to_string(),
    }
}

/// `doc` as a JSON value.
pub(crate) fn to_value(doc: &impl Serialize) -> Result<Value> {
    serde_json::to_value(doc).map_err(|e| Error::Io(std::io::Error::other(e)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Wording;

    #[test]
    fn options_name_the_key_and_its_problem_not_rust_types() {
        let bad = |v: Value| {
            options::<path::PathRequest>(Some(&v))
                .err()
                .map(|e| e.worded(Wording::Keys))
                .unwrap_or_default()
        };
        assert_eq!(
            bad(json!({"k": -1})),
            "invalid option: k must be a whole number, at least 0, got -1"
        );
        assert_eq!(
            bad(json!({"open": 3})),
            "invalid option: open must be true or false, got 3"
        );
        let m = bad(json!({"option": {"k": 1}}));
        assert!(
            m.contains("unknown option `option`") && m.contains("descriptor"),
            "{m}"
        );
        let m = bad(json!({"descriptor": "shape"}));
        assert!(m.starts_with("invalid option: descriptor "), "{m}");
        assert!(m.contains("cumulative-angle"), "{m}");
        assert!(options::<path::PathRequest>(Some(&json!({"k": 3}))).is_ok());
    }

    #[test]
    fn a_body_refuses_keys_it_does_not_take() {
        let body = json!({"points": [[0, 0]], "option": {}});
        let e = Body::new(&body, &["points", "options"]).err().unwrap();
        assert!(e.to_string().contains("unknown key `option`"), "{e}");
    }
}
