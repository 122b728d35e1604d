//! `kinatlas synth 6r`: planar 6R closed chains whose constraint manifolds contain a
//! motion's image curve (chapter 5).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::{display_name, read_timed_poses};
use kinatlas::manifold::{synthesize_6r, task_image_curve, SixROptions, ThreeRChain};
use kinatlas::report::manifold::write_6r_plots;

use super::output::{print, region};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct SixRArgs {
    /// Motion file: CSV `x,y,theta` (`theta_deg` for degrees) with an optional column `u`,
    /// or JSON {"poses": [...], "u": [...]}; `-` reads stdin. With `u`, the motion is the
    /// cubic C2 B-spline that passes through each position at its `u`; without, the poses
    /// as given (or, with --bspline, the control positions of a uniform B-spline motion).
    file: PathBuf,
    /// Sample the B-spline motion at N poses, 3 to 100000 (default 200 with `u`).
    #[arg(long, value_name = "N")]
    bspline: Option<usize>,
    /// Number of 6R solutions, 1 to 1000.
    #[arg(short = 'k', value_name = "N", default_value_t = SixROptions::default().results)]
    k: usize,
    /// Body region searched for the chains' end pivots, moving frame [default: a square of
    /// half-side 2 x the motion size about the frame origin].
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    region: Option<Vec<f64>>,
    /// Grid points per side of the region, 2 to 1000.
    #[arg(long, default_value_t = SixROptions::default().grid)]
    grid: usize,
    /// Room between the image curve and each bound, as a fraction of the motion size, 0 to 1.
    #[arg(long, default_value_t = SixROptions::default().clearance)]
    clearance: f64,
    /// Also test a given chain on the motion: the reference's x,y,h,alpha (degrees),a,b
    /// (Table 5.3); repeatable.
    #[arg(long, value_name = "X,Y,H,ALPHA_DEG,A,B", value_delimiter = ',', allow_hyphen_values = true, action = clap::ArgAction::Append)]
    check: Vec<f64>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write pictures into this folder: the image curve and each chain's hyperboloid pair
    /// in (z1, z2, z3) projections, and the mechanism along the motion.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

pub fn run(args: &SixRArgs, out: &mut impl Write) -> Result<()> {
    let options = SixROptions {
        region: args.region.as_deref().map(region).transpose()?,
        grid: args.grid,
        results: args.k,
        clearance: args.clearance,
        ..SixROptions::default()
    };
    options.validate()?;
    if !args.check.len().is_multiple_of(6) {
        anyhow::bail!(
            "--check takes six numbers X,Y,H,ALPHA_DEG,A,B per chain, got {}",
            args.check.len()
        );
    }
    let checked = args
        .check
        .chunks(6)
        .map(|c| ThreeRChain::from_reference(c[0], c[1], c[2], c[3].to_radians(), c[4], c[5]))
        .collect::<kinatlas::Result<Vec<_>>>()
        .context("--check")?;
    let name = display_name(&args.file);
    let (poses, times) = read_timed_poses(&args.file)?;
    let curve = task_image_curve(poses, times.as_deref(), args.bspline)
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
