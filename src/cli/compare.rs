//! `kinatlas compare`: the four descriptor kinds measured against each other (chapter 9).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_poses;
use kinatlas::kinematics::motion::BSplineMotion;
use kinatlas::library::atlas::Atlas;
use kinatlas::report::compare::{compare, descriptor_maps, maps_table, write_maps_png};
use kinatlas::task::compare::CompareRequest;
use kinatlas::task::{Corners, Limits};

use super::output::print;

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
    /// uses library/examples/table9.1-control-positions.csv).
    #[arg(long, value_name = "FILE")]
    motion: Option<PathBuf>,
    /// Poses the B-spline motion is sampled at.
    #[arg(long, value_name = "N", default_value_t = 100)]
    bspline: usize,
    /// Body region of the maps.
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        allow_hyphen_values = true,
        default_value = "-6,-3,6,3"
    )]
    region: Corners,
    /// Grid points per side of the maps.
    #[arg(long, default_value_t = 100)]
    grid: usize,
    /// Harmonics of the maps' descriptors (chapter 9.7: the three lowest).
    #[arg(long, value_name = "H", default_value_t = 3)]
    map_harmonics: usize,
}

pub fn run(args: &CompareArgs, out: &mut impl Write) -> Result<()> {
    let options = args.request.options(&Limits::cli())?;
    let region = args.region.0;
    let atlas = args
        .library
        .as_ref()
        .map(|f| Atlas::open(f).with_context(|| format!("cannot open {}", f.display())))
        .transpose()?;
    let report = compare(&options, atlas.as_ref())?;
    if let Some(plot) = &args.plot {
        std::fs::write(plot, report.plot_svg())
            .with_context(|| format!("cannot write {}", plot.display()))?;
    }
    let mut doc = serde_json::to_value(&report)?;
    let mut maps_text = String::new();
    if let (Some(dir), Some(file)) = (&args.maps, &args.motion) {
        let poses = read_poses(file)?;
        let motion = BSplineMotion::periodic(&poses)
            .with_context(|| {
                format!(
                    "{}: not the control positions of a B-spline motion",
                    file.display()
                )
            })?
            .sample(args.bspline)
            .with_context(|| format!("{}: cannot sample {} poses", file.display(), args.bspline))?;
        let maps = descriptor_maps(&motion, region, args.grid, args.map_harmonics)?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let png = dir.join("descriptor-maps.png");
        write_maps_png(&png, &maps, region, args.grid)
            .with_context(|| format!("cannot write {}", png.display()))?;
        eprintln!("kinatlas: wrote {}", png.display());
        doc["maps"] = serde_json::to_value(&maps)?;
        maps_text = maps_table(&maps, &file.display().to_string(), args.map_harmonics);
    }
    print(out, args.json, &doc, || report.to_table() + &maps_text)
}
