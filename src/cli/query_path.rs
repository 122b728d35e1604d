//! `kinatlas query path`: mechanisms whose point traces a path.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_path;
use kinatlas::mechanism::bounds::PATH_TYPES;
use kinatlas::query::{query_path, PathQueryOptions};
use kinatlas::report::svg::path_query_svg;

use super::bounds::DesignArgs;
use super::library::open_library;
use super::output::{closure_flag, print, write_dxf};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct QueryPathArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Treat the path as open (a portion to follow), overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed, overriding detection.
    #[arg(long)]
    closed: bool,
    /// Descriptor whose k-d tree gives the candidates.
    #[arg(long, default_value = "position", value_parser = ["position", "centroid-distance", "curvature", "cumulative-angle"])]
    descriptor: String,
    /// Number of results, 1 to 1000.
    #[arg(short = 'k', default_value_t = 5)]
    k: usize,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    json: bool,
    /// Also draw the task and the results into this SVG file.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Also write the best (rank-1) mechanism to this DXF file for CAD: a layer per link
    /// with its plate outline, a hole at every joint, and the traced curve.
    #[arg(long, value_name = "OUT")]
    dxf: Option<PathBuf>,
    #[command(flatten)]
    design: DesignArgs,
}

pub fn run(args: &QueryPathArgs, out: &mut impl Write) -> Result<()> {
    let options = PathQueryOptions {
        closed: closure_flag(args.open, args.closed),
        descriptor: args.descriptor.parse()?,
        results: args.k,
        bounds: args.design.bounds(&PATH_TYPES)?,
        ..Default::default()
    };
    options.validate()?;
    let points = read_path(&args.file)?;
    let atlas = open_library(&args.library)?;
    let report = query_path(&atlas, &points, &options)
        .with_context(|| format!("cannot query with {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        std::fs::write(svg, path_query_svg(&points, &report))
            .with_context(|| format!("cannot write {}", svg.display()))?;
    }
    if let Some(dxf) = &args.dxf {
        write_dxf(dxf, report.results.first().map(|r| &r.mechanism))?;
    }
    print(out, args.json, &report, || report.to_table())
}
