//! `kinatlas query motion`: mechanisms whose coupler follows a motion.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::{display_name, read_poses};
use kinatlas::library::output::OutputKind;
use kinatlas::query::query_motion;
use kinatlas::report::maps::write_maps;
use kinatlas::report::svg::Drawable;
use kinatlas::task::motion::MotionQueryRequest;
use kinatlas::task::Limits;

use super::library::{library_file, open_library};
use super::output::{check_folder_output, check_outputs, print, write_dxf};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct QueryMotionArgs {
    /// Motion file: CSV `x,y,theta` (`theta_deg` in the header for degrees) or JSON
    /// {"poses": [[x, y, theta], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write the error maps (one PNG per family) and a picture of the best points'
    /// trajectories and spectra into this folder (with --lines, the line maps too).
    #[arg(long, value_name = "DIR")]
    maps: Option<PathBuf>,
    /// Also write the best mechanism with a revolute linkage (the first such result) to this
    /// DXF file for CAD, at the first pose where it assembles: a layer per link with its
    /// plate outline, a hole at every joint, and the traced curve.
    #[arg(long, value_name = "OUT")]
    dxf: Option<PathBuf>,
    #[command(flatten)]
    request: MotionQueryRequest,
}

pub fn run(args: &QueryMotionArgs, out: &mut impl Write) -> Result<()> {
    let limits = Limits::cli();
    let options = args.request.options(&limits)?;
    check_folder_output(args.maps.as_deref())?;
    check_outputs(
        &[args.dxf.as_deref()],
        OutputKind::Drawing,
        &[&args.file, &library_file(&args.library)],
    )?;
    let poses = read_poses(&args.file)?;
    let motion = args
        .request
        .motion
        .motion(poses, &limits)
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
    if let Some(dxf) = &args.dxf {
        let best = report.results.iter().find(|r| r.linkage.is_some());
        let drawn = best.and_then(|r| r.linkage.clone()).map(Drawable::Linkage);
        write_dxf(dxf, drawn, &[])?;
        if let Some(r) = best {
            eprintln!(
                "kinatlas: drew result {} ({}) into {}",
                r.rank,
                r.assembly.type_name,
                dxf.display()
            );
        }
    }
    if args.json && !options.bounds.is_empty() {
        // Each result's active bounds (`design.active`), as the task layer answers.
        let mut doc = serde_json::to_value(&report)?;
        options.bounds.mark_active(&mut doc);
        return print(out, true, &doc, String::new);
    }
    print(out, args.json, &report, || report.to_table())
}
