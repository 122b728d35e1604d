//! A path's descriptors and spectra (`kinatlas describe`, `POST /api/describe`,
//! `kinatlas.describe`).

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{to_value, Body, ClosureFlags, Limits};
use crate::error::Result;
use crate::limits::within;
use crate::shape::curve::Closure;
use crate::shape::descriptor::DescriptorOptions;

/// What a description asks besides its points.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct DescribeRequest {
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub closure: ClosureFlags,
    /// Arc-length samples of the closed curve (even, 8 to 1048576).
    #[arg(long, default_value_t = DescribeRequest::default().samples)]
    pub samples: usize,
    /// Harmonics per descriptor (1 to samples / 2 - 1).
    #[arg(long, default_value_t = DescribeRequest::default().harmonics)]
    pub harmonics: usize,
}

impl Default for DescribeRequest {
    fn default() -> Self {
        let defaults = DescriptorOptions::default();
        DescribeRequest {
            closure: ClosureFlags::default(),
            samples: defaults.samples,
            harmonics: defaults.harmonics,
        }
    }
}

impl DescribeRequest {
    /// The descriptor options, checked against `limits`.
    pub fn options(&self, limits: &Limits) -> Result<DescriptorOptions> {
        let options = DescriptorOptions {
            samples: within("samples", self.samples, 8..=limits.max_samples)?,
            harmonics: self.harmonics,
        };
        options.validate()?;
        Ok(options)
    }
}

/// The `describe --json` document for a request body `{"points", "options"}`.
pub fn answer(body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["points", "options"])?;
    let request: DescribeRequest = body.options()?;
    let options = request.options(limits)?;
    let points = body.points(limits)?;
    let closure = Closure::of(&points, request.closure.closed()?);
    to_value(&crate::report::describe::describe(
        &points, closure, &options,
    )?)
}
