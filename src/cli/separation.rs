//! `kinatlas separation`: the location on a Bézier or B-spline motion nearest to a fixed
//! displacement (chapter 4.4).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_poses;
use kinatlas::library::output::OutputKind;
use kinatlas::report::separation::separation_png;
use kinatlas::task::convexity::SeparationRequest;

use super::output::{check_outputs, print};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct SeparationArgs {
    /// Motion file: the control positions, CSV `x,y,theta` (`theta_deg` in the header for
    /// degrees) or JSON {"poses": [[x, y, theta], ...]}; `-` reads stdin.
    file: PathBuf,
    #[command(flatten)]
    request: SeparationRequest,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Draw the motion, the hulls of each level and the nearest location (Figs. 4.4–4.5).
    #[arg(long, value_name = "OUT.png")]
    plot: Option<PathBuf>,
}

pub fn run(args: &SeparationArgs, out: &mut impl Write) -> Result<()> {
    let obstacle = args.request.obstacle()?;
    check_outputs(&[args.plot.as_deref()], OutputKind::Drawing, &[&args.file])?;
    let poses = read_poses(&args.file)?;
    let name = args.file.display();
    let motion = args
        .request
        .motion(&poses)
        .with_context(|| format!("{name}: not the control positions of a motion"))?;
    let found = args
        .request
        .separation(&motion, &obstacle)
        .with_context(|| format!("cannot separate {name} from the obstacle"))?;
    if let Some(file) = &args.plot {
        separation_png(file, &motion, &found)
            .with_context(|| format!("cannot write {}", file.display()))?;
    }
    print(out, args.json, &found, || found.to_table())
}
