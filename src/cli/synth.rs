//! `kinatlas synth fourbar`: four-bars for a time-prescribed path (chapter 6).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use kinatlas::input::read_path;
use kinatlas::report::svg::synthesis_svg;
use kinatlas::shape::curve::Closure;
use kinatlas::synth::{library_seeds, synthesize, Start, SynthOptions, Timing, LIBRARY_RESULTS};

use super::library::open_library;
use super::output::{closure_flag, print, write_dxf};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct FourbarArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Treat the path as open, overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed (input range 2π), overriding detection.
    #[arg(long)]
    closed: bool,
    /// How the points are timed: at equal input-angle steps as given, or re-spaced at
    /// equal arc-length steps (when the timing is unknown).
    #[arg(long, value_enum, default_value_t = TimingArg::InputAngle)]
    timing: TimingArg,
    /// Input range of an open path, radians in (0, 2π] (default π; a closed path spans 2π).
    #[arg(long, value_name = "RAD")]
    range: Option<f64>,
    /// Harmonic order of the Fourier fits, 2 to 20 [default: each of 2 to 5 the points
    /// allow, the best fitting kept].
    #[arg(long, value_name = "P")]
    harmonics: Option<usize>,
    /// Largest ratio between any two links, above 1 and at most 1e6.
    #[arg(long, value_name = "K", default_value_t = SynthOptions::default().kmax)]
    kmax: f64,
    /// Search start: annealing, the direct grid search, or library candidates.
    #[arg(long, value_enum, default_value_t = MethodArg::Anneal)]
    method: MethodArg,
    /// Number of distinct designs to report, 1 to 1000.
    #[arg(short = 'k', value_name = "N", default_value_t = SynthOptions::default().results)]
    k: usize,
    /// Seed of the annealing generator.
    #[arg(long, default_value_t = SynthOptions::default().seed)]
    seed: u64,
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
    /// per link with its plate outline, a hole at every joint, and the traced curve.
    #[arg(long, value_name = "OUT")]
    dxf: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum TimingArg {
    InputAngle,
    ArcLength,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Anneal,
    Grid,
    Library,
}

pub fn run_fourbar(args: &FourbarArgs, out: &mut impl Write) -> Result<()> {
    let closed = closure_flag(args.open, args.closed);
    let mut options = SynthOptions {
        closed,
        timing: match args.timing {
            TimingArg::InputAngle => Timing::InputAngle,
            TimingArg::ArcLength => Timing::ArcLength,
        },
        input_range: args.range,
        harmonics: args.harmonics,
        kmax: args.kmax,
        start: Start::Anneal,
        results: args.k,
        seed: args.seed,
    };
    options.validate()?;
    let points = read_path(&args.file)?;
    options.start = match args.method {
        MethodArg::Anneal => Start::Anneal,
        MethodArg::Grid => Start::Grid,
        MethodArg::Library => {
            let atlas = open_library(&args.library)?;
            let closed = Closure::of(&points, closed).closed;
            let seeds =
                library_seeds(&atlas, &points, closed, LIBRARY_RESULTS).with_context(|| {
                    format!(
                        "cannot seed the synthesis from the library {}",
                        atlas.path().display()
                    )
                })?;
            Start::Seeds(seeds)
        }
    };
    let synthesis = synthesize(&points, &options)
        .with_context(|| format!("cannot synthesize a four-bar for {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        std::fs::write(svg, synthesis_svg(&synthesis))
            .with_context(|| format!("cannot write {}", svg.display()))?;
    }
    if let Some(dxf) = &args.dxf {
        let drawn = synthesis.drawn();
        write_dxf(dxf, drawn.first().map(|(_, m)| m))?;
    }
    print(out, args.json, &synthesis, || synthesis.to_table())
}
