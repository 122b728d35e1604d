//! `kinatlas hull`: the extreme displacements of a set of poses (chapter 4.2).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_poses;
use kinatlas::task::convexity::HullRequest;

use super::output::print;

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct HullArgs {
    /// Poses file: CSV `x,y,theta` (`theta_deg` in the header for degrees) or JSON
    /// {"poses": [[x, y, theta], ...]}; `-` reads stdin. The angles as given set each
    /// displacement's sense.
    file: PathBuf,
    #[command(flatten)]
    request: HullRequest,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &HullArgs, out: &mut impl Write) -> Result<()> {
    args.request.check()?;
    let poses = read_poses(&args.file)?;
    let hull = args
        .request
        .hull(&poses)
        .with_context(|| format!("cannot hull {}", args.file.display()))?;
    print(out, args.json, &hull, || hull.to_table())
}
