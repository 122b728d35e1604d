//! `kinatlas compare`: the four descriptor kinds measured against each other (chapter 9).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::compare::{compare_document, MapsOptions};
use kinatlas::input::read_poses;
use kinatlas::kinematics::motion::Motion;
use kinatlas::library::atlas::Atlas;
use kinatlas::library::output::OutputKind;
use kinatlas::task::compare::CompareRequest;
use kinatlas::task::motion::MotionRequest;
use kinatlas::task::{ClosureFlags, Corners, Limits};

use super::output::{check_folder_output, check_outputs, print, write_drawing};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// Also measure retrieval through this library's k-d trees (at its harmonic count).
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    #[command(flatten)]
    request: CompareRequest,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write an SVG picture to this file: top-1 accuracy against noise per descriptor under
    /// both protocols, and the per-family confusion matrices.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Write the 4 x 4 descriptor error maps (constraints by rows, descriptors by columns)
    /// of the --motion into this folder as descriptor-maps.png.
    #[arg(long, value_name = "DIR", requires = "motion")]
    maps: Option<PathBuf>,
    /// Motion of the maps: control positions of a periodic B-spline motion (chapter 9.7
    /// uses library/examples/table9.1-control-positions.csv); needs --maps.
    #[arg(long, value_name = "FILE", requires = "maps")]
    motion: Option<PathBuf>,
    /// Poses the B-spline motion is sampled at, the --motion poses its control positions
    /// (with --maps).
    #[arg(long, value_name = "N", default_value_t = 100, requires = "maps")]
    bspline: usize,
    /// Treat the --motion poses as positions to interpolate instead (chapter 9.7 states
    /// Table 9.1 so): the periodic B-spline motion through every pose, sampled at N poses
    /// (with --maps).
    #[arg(long, value_name = "N", conflicts_with = "bspline", requires = "maps")]
    interpolate: Option<usize>,
    /// Body region of the maps (with --maps).
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        allow_hyphen_values = true,
        default_value = "-6,-3,6,3",
        requires = "maps"
    )]
    region: Corners,
    /// Grid points per side of the maps (with --maps).
    #[arg(long, default_value_t = 100, requires = "maps")]
    grid: usize,
    /// Harmonics of the maps' descriptors (chapter 9.7: the three lowest; with --maps).
    #[arg(long, value_name = "H", default_value_t = 3, requires = "maps")]
    map_harmonics: usize,
}

pub fn run(args: &CompareArgs, out: &mut impl Write) -> Result<()> {
    let options = args.request.options(&Limits::cli())?;
    let inputs: Vec<&Path> = [args.library.as_deref(), args.motion.as_deref()]
        .into_iter()
        .flatten()
        .collect();
    check_outputs(&[args.plot.as_deref()], OutputKind::Drawing, &inputs)?;
    check_folder_output(args.maps.as_deref())?;
    let atlas = args
        .library
        .as_ref()
        .map(|f| Atlas::open(f).with_context(|| format!("cannot open {}", f.display())))
        .transpose()?;
    let motion = match (&args.maps, &args.motion) {
        (Some(_), Some(file)) => Some(maps_motion(file, args.bspline, args.interpolate)?),
        _ => None,
    };
    let maps = MapsOptions {
        region: args.region.0,
        grid: args.grid,
        harmonics: args.map_harmonics,
    };
    let doc = compare_document(&options, atlas.as_ref(), motion.as_ref().map(|m| (m, maps)))?;
    if let Some(plot) = &args.plot {
        write_drawing(plot, &doc.report.plot_svg())?;
    }
    if let (Some(dir), Some(maps)) = (&args.maps, &doc.maps) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let png = dir.join("descriptor-maps.png");
        maps.write_png(&png)
            .with_context(|| format!("cannot write {}", png.display()))?;
        eprintln!("kinatlas: wrote {}", png.display());
    }
    let name = args.motion.as_ref().map(|f| f.display().to_string());
    // As a `Value`, with the key order `serve` answers.
    let json = serde_json::to_value(&doc)?;
    print(out, args.json, &json, || {
        doc.to_table(name.as_deref().unwrap_or_default())
    })
}

/// The motion of the maps: the periodic B-spline motion `file`'s poses control (or, with
/// `interpolate`, pass through), sampled at that many poses, by the task layer's rule.
fn maps_motion(file: &Path, bspline: usize, interpolate: Option<usize>) -> Result<Motion> {
    let poses = read_poses(file)?;
    let request = MotionRequest {
        bspline: interpolate.is_none().then_some(bspline),
        interpolate,
        closure: ClosureFlags {
            open: None,
            closed: Some(true),
        },
    };
    request.motion(poses, &Limits::cli()).with_context(|| {
        format!(
            "{}: not the poses of a periodic B-spline motion",
            file.display()
        )
    })
}
