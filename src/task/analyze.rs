//! A mechanism's motion, transmission, forces and tolerance band over its circuit
//! (`kinatlas analyze`, `POST /api/analyze`; library/guide/analysis.md).
//!
//! The mechanism is a linkage in the general form, given bare, as a mechanism object (its
//! `linkage`, or a four-bar's named fields), or as an answer document (its first result,
//! or the `result`th).

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use clap::Args;
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;

use super::{invalid, to_value, Body, Limits, List};
use crate::analysis::{analyze, Analysis, AnalysisOptions};
use crate::error::{Error, Result};
use crate::input::parse_path;
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;
use crate::library::mechanism::Mechanism;
use crate::limits::{
    within, ANALYSIS_SAMPLES, MAX_ANALYSIS_SPEED, MAX_COORDINATE, MAX_TIMING_POINTS,
    MAX_TOLERANCE_FRACTION,
};

/// A force `FX,FY`; in JSON `[fx, fy]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Force(pub [f64; 2]);

impl Force {
    fn of(values: &[f64]) -> std::result::Result<Force, String> {
        match *values {
            [x, y] => Ok(Force([x, y])),
            _ => Err(format!("takes two numbers FX,FY, got {}", values.len())),
        }
    }
}

impl FromStr for Force {
    type Err = String;
    fn from_str(text: &str) -> std::result::Result<Self, String> {
        let List(values) = text.parse::<List<f64>>()?;
        Force::of(&values)
    }
}

impl Display for Force {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.0[0], self.0[1])
    }
}

impl<'de> Deserialize<'de> for Force {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let List(values) = List::<f64>::deserialize(d)?;
        Force::of(&values).map_err(serde::de::Error::custom)
    }
}

/// What an analysis asks besides its mechanism.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct AnalyzeRequest {
    /// Which result of an answer document, 1 for the first.
    #[arg(long, value_name = "N", default_value_t = AnalyzeRequest::default().result)]
    pub result: usize,
    /// The input's constant speed, revolutions per minute (nonzero, at most 1e6 either
    /// way; negative turns it clockwise).
    #[arg(long, value_name = "RPM", default_value_t = AnalyzeRequest::default().speed)]
    pub speed: f64,
    /// A static load FX,FY at the traced point: the input torque and link forces that
    /// hold it.
    #[arg(long, value_name = "FX,FY", allow_hyphen_values = true)]
    pub load: Option<Force>,
    /// The tolerance band: how far the path moves when every link length and pivot
    /// coordinate is made within ±D (above 0, at most a tenth of the shortest link).
    #[arg(long, value_name = "D")]
    pub tolerance: Option<f64>,
    /// Crank steps per turn of the traced circuit, 8 to 16384.
    #[arg(long, value_name = "N", default_value_t = AnalyzeRequest::default().samples)]
    pub samples: usize,
}

impl Default for AnalyzeRequest {
    fn default() -> Self {
        let defaults = AnalysisOptions::default();
        AnalyzeRequest {
            result: 1,
            speed: defaults.speed_rpm,
            load: None,
            tolerance: None,
            samples: defaults.samples,
        }
    }
}

impl AnalyzeRequest {
    /// The engine's options for `linkage`, checked against `limits`.
    pub fn options(&self, linkage: &Linkage, limits: &Limits) -> Result<AnalysisOptions> {
        let samples_end = (*ANALYSIS_SAMPLES.end()).min(limits.max_samples);
        let samples = within(
            "samples",
            self.samples,
            *ANALYSIS_SAMPLES.start()..=samples_end,
        )?;
        let speed = self.speed;
        if !(speed.is_finite() && speed != 0.0 && speed.abs() <= MAX_ANALYSIS_SPEED) {
            return Err(Error::option(
                "speed",
                format!(
                    "must be a nonzero number of revolutions per minute, at most \
                     {MAX_ANALYSIS_SPEED} either way, got {speed}"
                ),
            ));
        }
        if let Some(Force(load)) = self.load {
            if !load
                .iter()
                .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE)
            {
                return Err(Error::option(
                    "load",
                    format!(
                        "must be two finite numbers of at most {MAX_COORDINATE:e}, got {},{}",
                        load[0], load[1]
                    ),
                ));
            }
        }
        if let Some(d) = self.tolerance {
            let shortest = shortest_link(linkage);
            let most = MAX_TOLERANCE_FRACTION * shortest;
            if !(d.is_finite() && d > 0.0 && d <= most) {
                return Err(Error::option(
                    "tolerance",
                    format!(
                        "must be above 0 and at most {MAX_TOLERANCE_FRACTION} of the shortest \
                         link ({shortest:.6}), so at most {most:.6}, got {d}"
                    ),
                ));
            }
        }
        Ok(AnalysisOptions {
            samples,
            speed_rpm: speed,
            load: self.load.map(|f| f.0),
            tolerance: self.tolerance,
        })
    }

    /// Analyses the mechanism of `document` (read from `source`), timing `task` when given
    /// or when the document has `points`.
    pub fn analyze(
        &self,
        document: &Value,
        source: &Path,
        task: Option<Vec<Point>>,
        limits: &Limits,
    ) -> Result<Analysis> {
        let linkage = linkage_of(document, self.result, source)?;
        let options = self.options(&linkage, limits)?;
        let task = match task {
            Some(points) => Some(points),
            None => document_points(document, source, limits)?,
        };
        if let Some(points) = &task {
            if points.len() > MAX_TIMING_POINTS {
                return Err(Error::TooLarge(format!(
                    "{} task points to time; at most {MAX_TIMING_POINTS} are timed",
                    points.len()
                )));
            }
        }
        analyze(&linkage, task.as_deref(), &options)
    }
}

/// The shortest link of a valid `linkage`.
fn shortest_link(linkage: &Linkage) -> f64 {
    let p = |i: usize| Point::new(linkage.joints[i][0], linkage.joints[i][1]);
    linkage
        .links()
        .iter()
        .map(|&[i, j]| (p(i) - p(j)).norm())
        .fold(f64::INFINITY, f64::min)
}

fn bad_input(source: &Path, problem: impl Into<String>) -> Error {
    Error::Input {
        file: source.to_path_buf(),
        line: None,
        problem: problem.into(),
    }
}

/// The linkage a document gives: a bare linkage (`joints`, ...), a mechanism object (its
/// `linkage`, or a four-bar's named fields), a result (its `linkage` or `mechanism`), or an
/// answer document (its `result`th result, 1 for the first). Errors name `source` and the
/// key at fault.
pub fn linkage_of(document: &Value, result: usize, source: &Path) -> Result<Linkage> {
    let object = document
        .as_object()
        .ok_or_else(|| bad_input(source, "the mechanism document must be a JSON object"))?;
    if let Some(results) = object.get("results") {
        let results = results
            .as_array()
            .ok_or_else(|| bad_input(source, "`results` must be a list of results"))?;
        if results.is_empty() {
            return Err(bad_input(source, "the answer has no results to analyse"));
        }
        let chosen = result
            .checked_sub(1)
            .and_then(|i| results.get(i))
            .ok_or_else(|| {
                Error::option(
                    "result",
                    format!(
                        "must be between 1 and {} (the results in {}), got {result}",
                        results.len(),
                        source.display()
                    ),
                )
            })?;
        return linkage_of(chosen, 1, source).map_err(|e| relabel(e, source, result));
    }
    if result != 1 {
        return Err(Error::option(
            "result",
            format!(
                "chooses among an answer's `results`, and {} has none, got {result}",
                source.display()
            ),
        ));
    }
    let linkage = if let Some(linkage) = object.get("linkage") {
        parse_linkage(linkage, source, "linkage")?
    } else if object.contains_key("joints") {
        parse_linkage(document, source, "the linkage")?
    } else if let Some(mechanism) = object.get("mechanism") {
        return linkage_of(mechanism, 1, source);
    } else if object.contains_key("type") {
        of_mechanism(document, source)?
    } else {
        return Err(bad_input(
            source,
            "no mechanism found: give a linkage (`joints`, `fixed`, `crank`, `dyads`, \
             `point`), a mechanism (`type`), a result (`mechanism`) or an answer (`results`)",
        ));
    };
    if let Some(i) = linkage
        .joints
        .iter()
        .position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE))
    {
        return Err(bad_input(
            source,
            format!("linkage: joint {i} is beyond the coordinate limit {MAX_COORDINATE:e}"),
        ));
    }
    linkage
        .validate()
        .map_err(|e| bad_input(source, e.to_string()))?;
    Ok(linkage)
}

/// `e` with the path of the chosen result written as words after the file's name.
fn relabel(e: Error, source: &Path, result: usize) -> Error {
    match e {
        Error::Input { problem, line, .. } => Error::Input {
            file: source.to_path_buf(),
            line,
            problem: format!("result {result}: {problem}"),
        },
        e => e,
    }
}

fn parse_linkage(value: &Value, source: &Path, what: &str) -> Result<Linkage> {
    Linkage::deserialize(value).map_err(|e| bad_input(source, format!("{what}: {e}")))
}

/// A mechanism object without a `linkage`: a four-bar in the general form, placed on its
/// circuit at the circuit's first sample.
fn of_mechanism(value: &Value, source: &Path) -> Result<Linkage> {
    let mechanism = Mechanism::deserialize(value)
        .map_err(|e| bad_input(source, format!("the mechanism: {e}")))?
        .validated()
        .map_err(|e| bad_input(source, e.to_string()))?;
    match mechanism {
        Mechanism::FourBar {
            linkage, circuit, ..
        } => {
            let c = linkage.circuit(circuit, 360).ok_or_else(|| {
                bad_input(source, format!("the four-bar has no circuit {circuit}"))
            })?;
            let (phi, branch) = (c.input_angles[0], c.branches[0]);
            Linkage::of_four_bar(&linkage, phi, branch)
                .ok_or_else(|| bad_input(source, "the four-bar does not assemble on its circuit"))
        }
        Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => mechanism
            .six_bar()
            .and_then(|s| s.to_linkage())
            .ok_or_else(|| {
                bad_input(
                    source,
                    format!(
                        "the {} does not assemble at input angle 0",
                        mechanism.type_name()
                    ),
                )
            }),
        other => Err(bad_input(
            source,
            format!(
                "a {} is no linkage of revolute joints with a crank; analyse a four-bar, or \
                 a document with a `linkage`",
                other.type_name()
            ),
        )),
    }
}

/// The document's own path task (`points`), if it has one.
fn document_points(document: &Value, source: &Path, limits: &Limits) -> Result<Option<Vec<Point>>> {
    let Some(points) = document.get("points").filter(|v| !v.is_null()) else {
        return Ok(None);
    };
    if let Some(items) = points.as_array() {
        limits.check_points(items.len())?;
    }
    let text = serde_json::json!({ "points": points }).to_string();
    Ok(Some(parse_path(&text, source)?))
}

/// Where a request body's mechanism comes from, in error messages.
const SOURCE: &str = "request";

/// `POST /api/analyze` (`{"mechanism", "points", "options"}`): the `analyze --json`
/// document; `mechanism` is any document `kinatlas analyze` reads, `points` an optional
/// path task to time.
pub fn answer(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["mechanism", "points", "options"])?;
    let request: AnalyzeRequest = body.options()?;
    let document = body
        .get("mechanism")
        .ok_or_else(|| invalid("the request has no \"mechanism\""))?;
    let task = match body.get("points") {
        Some(_) => Some(body.points(limits)?),
        None => None,
    };
    to_value(&request.analyze(document, &PathBuf::from(SOURCE), task, limits)?)
}
