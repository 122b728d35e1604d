//! Path queries (`kinatlas query path`, `POST /api/query/path`, `Library.query_path`).

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{to_value, Body, ClosureFlags, DesignRequest, Limits};
use crate::error::Result;
use crate::library::atlas::Atlas;
use crate::limits::within;
use crate::mechanism::bounds::PATH_TYPES;
use crate::query::{query_path, PathQueryOptions};
use crate::shape::descriptor::DescriptorKind;

/// What a path query asks besides its points.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct PathRequest {
    /// Whether the task closes, when not detected.
    #[command(flatten)]
    #[serde(flatten)]
    pub closure: ClosureFlags,
    /// Descriptor whose k-d tree gives the candidates: position, centroid-distance,
    /// curvature or cumulative-angle.
    #[arg(long, default_value_t = PathRequest::default().descriptor)]
    pub descriptor: DescriptorKind,
    /// Number of results, 1 to 1000.
    #[arg(short = 'k', default_value_t = PathRequest::default().k)]
    pub k: usize,
    /// The design constraints.
    #[command(flatten)]
    #[serde(flatten)]
    pub design: DesignRequest,
}

impl Default for PathRequest {
    fn default() -> Self {
        PathRequest {
            closure: ClosureFlags::default(),
            descriptor: DescriptorKind::Position,
            k: 5,
            design: DesignRequest::default(),
        }
    }
}

impl PathRequest {
    /// The engine's options, checked against `limits`.
    pub fn options(&self, limits: &Limits) -> Result<PathQueryOptions> {
        let options = PathQueryOptions {
            closed: self.closure.closed()?,
            descriptor: self.descriptor,
            results: within("k", self.k, 1..=limits.max_results)?,
            bounds: self.design.bounds(&PATH_TYPES)?,
            ..Default::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// The `query path --json` document for a request body `{"points", "options"}`.
pub fn answer(atlas: &Atlas, body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["points", "options"])?;
    let options = body.options::<PathRequest>()?.options(limits)?;
    let mut doc = to_value(&query_path(atlas, &body.points(limits)?, &options)?)?;
    options.bounds.mark_active(&mut doc);
    Ok(doc)
}
