//! The descriptor comparison of chapter 9 (`kinatlas compare`, `POST /api/compare`).

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{to_value, Body, Limits, List};
use crate::compare::{compare_document, CompareOptions};
use crate::error::{Error, Result};
use crate::library::atlas::Atlas;
use crate::limits::within;

/// What the benchmark measures.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct CompareRequest {
    /// Benchmark cases per family and noise level, 1 to 10000.
    #[arg(long, value_name = "N", default_value_t = CompareRequest::default().cases)]
    pub cases: usize,
    /// Seed of the benchmark and the reference set; the same seed gives the same numbers.
    #[arg(long, value_name = "S", default_value_t = CompareRequest::default().seed)]
    pub seed: u64,
    /// Harmonic counts to measure, comma separated.
    #[arg(long, value_name = "LIST", default_value_t = CompareRequest::default().harmonics)]
    pub harmonics: List<usize>,
    /// Reference entries per family (circle and line have one), 1 to 100000.
    #[arg(long, value_name = "N", default_value_t = CompareRequest::default().references)]
    pub references: usize,
    /// Noise levels, percent of the RMS radius (0 to 100), comma separated.
    #[arg(long, value_name = "LIST", default_value_t = CompareRequest::default().noise)]
    pub noise: List<f64>,
}

impl Default for CompareRequest {
    fn default() -> Self {
        let defaults = CompareOptions::default();
        CompareRequest {
            cases: defaults.cases,
            seed: defaults.seed,
            harmonics: List(defaults.harmonics),
            references: defaults.references,
            noise: List(defaults.noise.iter().map(|n| n * 100.0).collect()),
        }
    }
}

impl CompareRequest {
    /// The benchmark's options, checked against `limits`.
    pub fn options(&self, limits: &Limits) -> Result<CompareOptions> {
        if let Some(h) = self.harmonics.0.iter().find(|h| **h == 0) {
            return Err(Error::option(
                "harmonics",
                format!("counts must each be at least 1, got {h}"),
            ));
        }
        let options = CompareOptions {
            cases: within("cases", self.cases, 1..=limits.max_cases)?,
            seed: self.seed,
            harmonics: self.harmonics.0.clone(),
            references: within("references", self.references, 1..=limits.max_references)?,
            noise: self.noise.0.iter().map(|p| p / 100.0).collect(),
            ..Default::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// The compare body's options: the request and `library`, which also measures retrieval
/// through the served library's trees.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(default)]
struct CompareBody {
    #[serde(flatten)]
    request: CompareRequest,
    library: bool,
}

/// The `compare --json` document for a request body `{"options"}`.
pub fn answer(atlas: &Atlas, body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["options"])?;
    let given: CompareBody = body.options()?;
    let options = given.request.options(limits)?;
    to_value(&compare_document(
        &options,
        given.library.then_some(atlas),
        None,
    )?)
}
