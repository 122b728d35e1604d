//! `kinatlas query motion`: mechanisms whose coupler follows a motion.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::{display_name, read_poses};
use kinatlas::mechanism::bounds::MOTION_TYPES;
use kinatlas::query::{query_motion, task_motion, MotionQueryOptions};
use kinatlas::report::maps::write_maps;

use super::bounds::DesignArgs;
use super::library::open_library;
use super::output::{closure_flag, print, region};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct QueryMotionArgs {
    /// Motion file: CSV `x,y,theta` (`theta_deg` in the header for degrees) or JSON
    /// {"poses": [[x, y, theta], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Treat the poses as control positions of a uniform rational cubic B-spline motion
    /// (chapter 2.4; periodic unless --open) sampled at N poses, 3 to 100000.
    #[arg(long, value_name = "N")]
    bspline: Option<usize>,
    /// Treat the motion as open, overriding detection (B-spline motions: not periodic).
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the motion as closed (periodic), overriding detection.
    #[arg(long)]
    closed: bool,
    /// Body region of the error maps, moving frame [default: a square of half-side 3 x
    /// the motion size about the frame origin].
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    region: Option<Vec<f64>>,
    /// Grid points per side of the error maps, 2 to 1000.
    #[arg(long, default_value_t = 100)]
    grid: usize,
    /// Descriptor whose k-d tree gives each body point's candidates.
    #[arg(long, default_value = "position", value_parser = ["position", "centroid-distance", "curvature", "cumulative-angle"])]
    descriptor: String,
    /// Number of mechanisms, 1 to 1000.
    #[arg(short = 'k', default_value_t = 10)]
    k: usize,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write the error maps (one PNG per family) and a picture of the best points'
    /// trajectories and spectra into this folder (with --lines, the line maps too).
    #[arg(long, value_name = "DIR")]
    maps: Option<PathBuf>,
    /// Also identify line constraints: body lines tangent to circles or ellipses, or
    /// through fixed points, by error map, explicit and implicit least squares.
    #[arg(long)]
    lines: bool,
    #[command(flatten)]
    design: DesignArgs,
}

pub fn run(args: &QueryMotionArgs, out: &mut impl Write) -> Result<()> {
    let options = MotionQueryOptions {
        region: args.region.as_deref().map(region).transpose()?,
        grid: args.grid,
        descriptor: args.descriptor.parse()?,
        results: args.k,
        lines: args.lines,
        bounds: args.design.bounds(&MOTION_TYPES)?,
        ..Default::default()
    };
    options.validate()?;
    let poses = read_poses(&args.file)?;
    let motion = task_motion(poses, closure_flag(args.open, args.closed), args.bspline)
        .with_context(|| format!("{}: not a motion", display_name(&args.file).display()))?;
    let atlas = open_library(&args.library)?;
    let report = query_motion(&atlas, &motion, &options)
        .with_context(|| format!("cannot query with {}", args.file.display()))?;
    if let Some(dir) = &args.maps {
        let files = write_maps(&report, &motion, dir)
            .with_context(|| format!("cannot write the maps into {}", dir.display()))?;
        eprintln!(
            "kinatlas: wrote {} pictures into {}",
            files.len(),
            dir.display()
        );
    }
    print(out, args.json, &report, || report.to_table())
}
