//! `kinatlas synth 6r`: planar 6R closed chains whose constraint manifolds contain a
//! motion's image curve (chapter 5).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::{display_name, read_timed_poses};
use kinatlas::manifold::{synthesize_6r, task_image_curve};
use kinatlas::report::manifold::write_6r_plots;
use kinatlas::task::six_r::SixRRequest;
use kinatlas::task::Limits;

use super::output::{check_folder_output, print};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct SixRArgs {
    /// Motion file: CSV `x,y,theta` (`theta_deg` for degrees) with an optional column `u`,
    /// or JSON {"poses": [...], "u": [...]}; `-` reads stdin. With `u`, the motion is the
    /// cubic C2 B-spline that passes through each position at its `u`; without, the poses
    /// as given (or, with --bspline, the control positions of a uniform B-spline motion).
    file: PathBuf,
    #[command(flatten)]
    request: SixRRequest,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write pictures into this folder: the image curve and each chain's hyperboloid pair
    /// in (z1, z2, z3) projections, and the mechanism along the motion.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

pub fn run(args: &SixRArgs, out: &mut impl Write) -> Result<()> {
    let options = args.request.options(&Limits::cli())?;
    let checked = args.request.checked_chains().context("--check")?;
    check_folder_output(args.plot.as_deref())?;
    let name = display_name(&args.file);
    let (poses, times) = read_timed_poses(&args.file)?;
    let curve = task_image_curve(poses, times.as_deref(), args.request.bspline)
        .with_context(|| format!("{}: not a motion", name.display()))?;
    let report = synthesize_6r(&curve, &options, &checked)
        .with_context(|| format!("cannot synthesize a 6R chain for {}", name.display()))?;
    if let Some(dir) = &args.plot {
        let files = write_6r_plots(dir, &report, &curve)
            .with_context(|| format!("cannot write the pictures into {}", dir.display()))?;
        eprintln!(
            "kinatlas: wrote {} pictures into {}",
            files.len(),
            dir.display()
        );
    }
    print(out, args.json, &report, || report.to_table())
}
