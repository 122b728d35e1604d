//! The design-constraint options shared by the query commands.

use anyhow::{bail, Result};
use clap::Args;
use kinatlas::mechanism::bounds::DesignBounds;

#[derive(Args)]
#[command(next_help_heading = "Design constraints")]
pub struct DesignArgs {
    /// Longest link over shortest at most K (four-bars; trammels: a/b).
    #[arg(long, value_name = "K")]
    max_link_ratio: Option<f64>,
    /// Every fixed pivot inside this box, task coordinates.
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pivots_in: Option<Vec<f64>>,
    /// Grashof classes allowed (four-bars): crank-rocker, double-crank, double-rocker,
    /// rocker-crank, triple-rocker, change-point.
    #[arg(long, value_name = "CLASS[,CLASS]")]
    grashof: Option<String>,
    /// Transmission angle kept within [DEG, 180 - DEG] over the task (four-bars).
    #[arg(long, value_name = "DEG")]
    min_transmission: Option<f64>,
    /// Mechanism types wanted, e.g. four-bar,crank.
    #[arg(long, value_name = "TYPE[,TYPE]")]
    types: Option<String>,
}

impl DesignArgs {
    /// The bounds, checked; `types` lists the type names the command answers with.
    pub fn bounds(&self, types: &[&str]) -> Result<DesignBounds> {
        let pivots_in = match self.pivots_in.as_deref() {
            None => None,
            Some(&[x0, y0, x1, y1]) => Some([x0, y0, x1, y1]),
            Some(v) => bail!(
                "--pivots-in takes four numbers X0,Y0,X1,Y1, got {}",
                v.len()
            ),
        };
        let bounds = DesignBounds {
            max_link_ratio: self.max_link_ratio,
            pivots_in,
            grashof: match &self.grashof {
                Some(list) => DesignBounds::parse_grashof(list)?,
                None => Vec::new(),
            },
            min_transmission_deg: self.min_transmission,
            types: match &self.types {
                Some(list) => DesignBounds::parse_types(list, types)?,
                None => Vec::new(),
            },
        };
        bounds.validate()?;
        Ok(bounds)
    }
}
