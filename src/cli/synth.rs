//! `kinatlas synth fourbar`: four-bars for a time-prescribed path (chapter 6).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_path;
use kinatlas::library::output::OutputKind;
use kinatlas::report::svg::{synthesis_svg, Drawable};
use kinatlas::task::synth::SynthRequest;
use kinatlas::task::{Limits, Method};

use super::library::{library_file, open_library};
use super::output::{check_outputs, print, write_drawing, write_dxf};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct FourbarArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    #[command(flatten)]
    request: SynthRequest,
    /// Library for --method library [default: $KINATLAS_LIBRARY or the default library,
    /// built on first use].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Also draw the best design and the task to this SVG file.
    #[arg(long, value_name = "OUT")]
    svg: Option<PathBuf>,
    /// Also write the best design, placed on its circuit, to this DXF file for CAD: a layer
    /// per link with its plate outline, a hole at every joint, the traced curve and the
    /// task's points.
    #[arg(long, value_name = "OUT")]
    dxf: Option<PathBuf>,
}

pub fn run_fourbar(args: &FourbarArgs, out: &mut impl Write) -> Result<()> {
    let options = args.request.options(&Limits::cli())?;
    let library = library_file(&args.library);
    check_outputs(
        &[args.svg.as_deref(), args.dxf.as_deref()],
        OutputKind::Drawing,
        &[&args.file, &library],
    )?;
    let points = read_path(&args.file)?;
    let atlas = match args.request.method {
        Method::Library => Some(open_library(&args.library)?),
        Method::Anneal | Method::Grid => None,
    };
    let synthesis = args
        .request
        .synthesize(&points, options, atlas.as_ref())
        .with_context(|| format!("cannot synthesize a four-bar for {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        write_drawing(svg, &synthesis_svg(&synthesis))?;
    }
    if let Some(dxf) = &args.dxf {
        let drawn = synthesis.drawn();
        let best = drawn.first().map(|(_, m)| Drawable::Mechanism(m.clone()));
        write_dxf(dxf, best, &points)?;
    }
    print(out, args.json, &synthesis, || synthesis.to_table())
}
