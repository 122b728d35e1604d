//! `kinatlas query path`: mechanisms whose point traces a path.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_path;
use kinatlas::library::output::OutputKind;
use kinatlas::query::query_path;
use kinatlas::report::svg::{path_query_svg, Drawable};
use kinatlas::task::path::PathRequest;
use kinatlas::task::Limits;

use super::library::{library_file, open_library};
use super::output::{check_outputs, print, write_drawing, write_dxf};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct QueryPathArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    json: bool,
    /// Also draw the task and the results into this SVG file.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Also write the best (rank-1) mechanism to this DXF file for CAD: a layer per link
    /// with its plate outline, a hole at every joint, the traced curve and the task's points.
    #[arg(long, value_name = "OUT")]
    dxf: Option<PathBuf>,
    #[command(flatten)]
    request: PathRequest,
}

pub fn run(args: &QueryPathArgs, out: &mut impl Write) -> Result<()> {
    let options = args.request.options(&Limits::cli())?;
    let library = library_file(&args.library);
    check_outputs(
        &[args.svg.as_deref(), args.dxf.as_deref()],
        OutputKind::Drawing,
        &[&args.file, &library],
    )?;
    let points = read_path(&args.file)?;
    let atlas = open_library(&args.library)?;
    let report = query_path(&atlas, &points, &options)
        .with_context(|| format!("cannot query with {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        write_drawing(svg, &path_query_svg(&points, &report))?;
    }
    if let Some(dxf) = &args.dxf {
        let best = report.results.first();
        write_dxf(
            dxf,
            best.map(|r| Drawable::Mechanism(r.mechanism.clone())),
            &points,
        )?;
    }
    if args.json && !options.bounds.is_empty() {
        // Each result's active bounds (`design.active`), as the task layer answers.
        let mut doc = serde_json::to_value(&report)?;
        options.bounds.mark_active(&mut doc);
        return print(out, true, &doc, String::new);
    }
    print(out, args.json, &report, || report.to_table())
}
