//! `kinatlas hull`: the extreme displacements of a set of poses (chapter 4.2).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::convexity::{hull_of_poses, HullMethod, ImageSpace};
use kinatlas::input::read_poses;

use super::output::print;

#[derive(Args)]
pub struct HullArgs {
    /// Poses file: CSV `x,y,theta` (`theta_deg` in the header for degrees) or JSON
    /// {"poses": [[x, y, theta], ...]}; `-` reads stdin. The angles as given set each
    /// displacement's sense.
    file: PathBuf,
    /// Algorithm: the chapter's naive one, quickhull, or auto (naive up to 16 poses).
    #[arg(long, default_value = "auto", value_parser = ["auto", "naive", "quickhull"])]
    method: String,
    /// Characteristic length R of the image space [default: the largest distance of a
    /// pose from the origin].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    length: Option<f64>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &HullArgs, out: &mut impl Write) -> Result<()> {
    let poses = read_poses(&args.file)?;
    let space = match args.length {
        Some(r) => ImageSpace::new(r)?,
        None => ImageSpace::for_poses(&poses),
    };
    let method = match args.method.as_str() {
        "naive" => Some(HullMethod::Naive),
        "quickhull" => Some(HullMethod::Quickhull),
        _ => None,
    };
    let hull = hull_of_poses(&poses, space, method)
        .with_context(|| format!("cannot hull {}", args.file.display()))?;
    print(out, args.json, &hull, || hull.to_table())
}
