//! Planar 6R closed chains for a motion (`kinatlas synth 6r`, chapter 5).

use clap::Args;
use serde::{Deserialize, Serialize};

use super::options::Corners;
use super::{Limits, List};
use crate::error::{echo, Error, Result};
use crate::limits::{within, MAX_COORDINATE};
use crate::manifold::{SixROptions, ThreeRChain};

/// What a 6R synthesis asks besides its motion.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct SixRRequest {
    /// Sample the B-spline motion at N poses, 3 to 100000 (default 200 with `u`).
    #[arg(long, value_name = "N")]
    pub bspline: Option<usize>,
    /// Number of 6R solutions, 1 to 1000.
    #[arg(short = 'k', value_name = "N", default_value_t = SixRRequest::default().k)]
    pub k: usize,
    /// Body region searched for the chains' end pivots, moving frame [default: a square of
    /// half-side 2 x the motion size about the frame origin].
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    pub region: Option<Corners>,
    /// Grid points per side of the region, 2 to 1000.
    #[arg(long, default_value_t = SixRRequest::default().grid)]
    pub grid: usize,
    /// Room between the image curve and each bound, as a fraction of the motion size, 0 to 1.
    #[arg(long, default_value_t = SixRRequest::default().clearance)]
    pub clearance: f64,
    /// Also test a given chain on the motion: the reference's x,y,h,alpha (degrees),a,b
    /// (Table 5.3); repeatable.
    #[arg(long, value_name = "X,Y,H,ALPHA_DEG,A,B", allow_hyphen_values = true)]
    pub check: Vec<List<f64>>,
}

impl Default for SixRRequest {
    fn default() -> Self {
        let defaults = SixROptions::default();
        SixRRequest {
            bspline: None,
            k: defaults.results,
            region: defaults.region.map(Corners),
            grid: defaults.grid,
            clearance: defaults.clearance,
            check: Vec::new(),
        }
    }
}

impl SixRRequest {
    /// The engine's options, checked against `limits`.
    pub fn options(&self, limits: &Limits) -> Result<SixROptions> {
        let options = SixROptions {
            region: self.region.map(|c| c.0),
            grid: within("grid", self.grid, 2..=limits.max_grid)?,
            results: within("k", self.k, 1..=limits.max_results)?,
            clearance: self.clearance,
            ..SixROptions::default()
        };
        options.validate()?;
        Ok(options)
    }

    /// The chains to test (`--check`), each from the reference's six parameters.
    pub fn checked_chains(&self) -> Result<Vec<ThreeRChain>> {
        self.check
            .iter()
            .map(|List(c)| match c[..] {
                [x, y, h, alpha_deg, a, b] => {
                    if !c.iter().all(|v| v.abs() <= MAX_COORDINATE) {
                        return Err(Error::option(
                            "check",
                            format!(
                                "takes finite numbers of magnitude at most {MAX_COORDINATE:e}, \
                                 got {}",
                                echo(&List(c.clone()).to_string())
                            ),
                        ));
                    }
                    ThreeRChain::from_reference(x, y, h, alpha_deg.to_radians(), a, b)
                }
                _ => Err(Error::option(
                    "check",
                    format!(
                        "takes six numbers X,Y,H,ALPHA_DEG,A,B per chain, got {}",
                        c.len()
                    ),
                )),
            })
            .collect()
    }
}
