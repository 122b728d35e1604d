//! Four-bar synthesis for a time-prescribed path (`kinatlas synth fourbar`,
//! `POST /api/synth/fourbar`, `kinatlas.synth_fourbar`).

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{invalid, to_value, Body, ClosureFlags, Limits, Method};
use crate::error::Result;
use crate::kinematics::geom::Point;
use crate::library::atlas::Atlas;
use crate::limits::within;
use crate::shape::curve::Closure;
use crate::synth::LIBRARY_RESULTS;
use crate::synth::{library_seeds, synthesize, Start, SynthOptions, Synthesis, Timing};

/// What a four-bar synthesis asks besides its points.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct SynthRequest {
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub closure: ClosureFlags,
    /// How the points are timed: input-angle (at equal input-angle steps, as given) or
    /// arc-length (re-spaced at equal arc-length steps, when the timing is unknown).
    #[arg(long, default_value_t = SynthRequest::default().timing)]
    pub timing: Timing,
    /// Input range of an open path, radians in (0, 2π] (default π; a closed path spans 2π).
    #[arg(long, value_name = "RAD")]
    pub range: Option<f64>,
    /// Harmonic order of the Fourier fits, 2 to 20 [default: each of 2 to 5 the points
    /// allow, the best fitting kept].
    #[arg(long, value_name = "P")]
    pub harmonics: Option<usize>,
    /// Largest ratio between any two links, above 1 and at most 1e6.
    #[arg(long, value_name = "K", default_value_t = SynthRequest::default().kmax)]
    pub kmax: f64,
    /// Search start: anneal (annealing), grid (the direct grid search) or library (the
    /// library's candidates).
    #[arg(long, default_value_t = SynthRequest::default().method)]
    pub method: Method,
    /// Number of distinct designs to report, 1 to 1000.
    #[arg(short = 'k', value_name = "N", default_value_t = SynthRequest::default().k)]
    pub k: usize,
    /// Seed of the annealing generator.
    #[arg(long, default_value_t = SynthRequest::default().seed)]
    pub seed: u64,
}

impl Default for SynthRequest {
    fn default() -> Self {
        let defaults = SynthOptions::default();
        SynthRequest {
            closure: ClosureFlags::default(),
            timing: defaults.timing,
            range: defaults.input_range,
            harmonics: defaults.harmonics,
            kmax: defaults.kmax,
            method: Method::Anneal,
            k: defaults.results,
            seed: defaults.seed,
        }
    }
}

impl SynthRequest {
    /// The engine's options, checked against `limits` (a `library` start is filled in by
    /// [`SynthRequest::synthesize`]).
    pub fn options(&self, limits: &Limits) -> Result<SynthOptions> {
        let options = SynthOptions {
            closed: self.closure.closed()?,
            timing: self.timing,
            input_range: self.range,
            harmonics: self.harmonics,
            kmax: self.kmax,
            start: match self.method {
                Method::Grid => Start::Grid,
                Method::Anneal | Method::Library => Start::Anneal,
            },
            results: within("k", self.k, 1..=limits.max_results)?,
            seed: self.seed,
        };
        options.validate()?;
        Ok(options)
    }

    /// Synthesizes four-bars for `points` with `options`; the `library` method seeds the
    /// search from `library`, which it needs.
    pub fn synthesize(
        &self,
        points: &[Point],
        mut options: SynthOptions,
        library: Option<&Atlas>,
    ) -> Result<Synthesis> {
        if self.method == Method::Library {
            let atlas = library.ok_or_else(|| {
                invalid("the method `library` needs a library to seed the search from")
            })?;
            let closed = Closure::of(points, options.closed).closed;
            options.start = Start::Seeds(library_seeds(atlas, points, closed, LIBRARY_RESULTS)?);
        }
        synthesize(points, &options)
    }
}

/// The `synth fourbar --json` document for a request body `{"points", "options"}`; the
/// `library` method seeds from `atlas`.
pub fn answer(atlas: Option<&Atlas>, body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["points", "options"])?;
    let request: SynthRequest = body.options()?;
    let options = request.options(limits)?;
    to_value(&request.synthesize(&body.points(limits)?, options, atlas)?)
}
