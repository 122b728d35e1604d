//! The `kinatlas` command line: a thin layer over the library.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

use kinatlas::describe::{describe, Closure};
use kinatlas::descriptor::DescriptorOptions;
use kinatlas::input::read_path;
use kinatlas::synth::{synthesize, Start, SynthOptions, Timing};

/// Task-centred mechanism design: match a task path or motion against a library of
/// mechanically realizable constraint curves.
#[derive(Parser)]
#[command(name = "kinatlas", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a path's four Fourier descriptors and its amplitude and phase spectra.
    ///
    /// Example: kinatlas describe library/examples/crank-rocker.csv --json
    Describe(DescribeArgs),
    /// Synthesize a mechanism for a task.
    #[command(subcommand)]
    Synth(SynthCommand),
}

#[derive(Subcommand)]
enum SynthCommand {
    /// Four-bars whose coupler point follows a time-prescribed path (chapter 6): the
    /// points are at equal steps of the input angle over the input range.
    ///
    /// Example: kinatlas synth fourbar library/examples/table6.2-closed.csv --json
    Fourbar(FourbarArgs),
}

#[derive(Args)]
struct FourbarArgs {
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
    /// Input range of an open path, radians (default π; a closed path spans 2π).
    #[arg(long, value_name = "RAD")]
    range: Option<f64>,
    /// Harmonic order of the Fourier fits.
    #[arg(long, value_name = "P", default_value_t = SynthOptions::default().harmonics)]
    harmonics: usize,
    /// Largest ratio between any two links.
    #[arg(long, value_name = "K", default_value_t = SynthOptions::default().kmax)]
    kmax: f64,
    /// Search start: annealing, the direct grid search, or library candidates.
    #[arg(long, value_enum, default_value_t = MethodArg::Anneal)]
    method: MethodArg,
    /// Number of distinct designs to report.
    #[arg(short = 'k', value_name = "N", default_value_t = SynthOptions::default().results)]
    k: usize,
    /// Seed of the annealing generator.
    #[arg(long, default_value_t = SynthOptions::default().seed)]
    seed: u64,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Also draw the best design and the task to this SVG file.
    #[arg(long, value_name = "OUT")]
    svg: Option<PathBuf>,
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

#[derive(Args)]
struct DescribeArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Treat the path as open (double traced), overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed, overriding detection.
    #[arg(long)]
    closed: bool,
    /// Arc-length samples of the closed curve (even).
    #[arg(long, default_value_t = DescriptorOptions::default().samples)]
    samples: usize,
    /// Harmonics per descriptor.
    #[arg(long, default_value_t = DescriptorOptions::default().harmonics)]
    harmonics: usize,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
}

fn closure_flag(open: bool, closed: bool) -> Option<bool> {
    match (open, closed) {
        (true, _) => Some(false),
        (_, true) => Some(true),
        _ => None,
    }
}

fn run_describe(args: &DescribeArgs, out: &mut impl Write) -> Result<()> {
    let points = read_path(&args.file)?;
    let options = DescriptorOptions {
        samples: args.samples,
        harmonics: args.harmonics,
    };
    let closure = Closure::of(&points, closure_flag(args.open, args.closed));
    let description = describe(&points, closure, &options)
        .with_context(|| format!("cannot describe {}", args.file.display()))?;
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &description)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", description.to_table())?;
    }
    Ok(())
}

fn run_synth_fourbar(args: &FourbarArgs, out: &mut impl Write) -> Result<()> {
    let start = match args.method {
        MethodArg::Anneal => Start::Anneal,
        MethodArg::Grid => Start::Grid,
        MethodArg::Library => anyhow::bail!(
            "--method library needs a library: library-seeded synthesis is not available \
             yet; use --method anneal or --method grid"
        ),
    };
    let options = SynthOptions {
        closed: closure_flag(args.open, args.closed),
        timing: match args.timing {
            TimingArg::InputAngle => Timing::InputAngle,
            TimingArg::ArcLength => Timing::ArcLength,
        },
        input_range: args.range,
        harmonics: args.harmonics,
        kmax: args.kmax,
        start,
        results: args.k,
        seed: args.seed,
    };
    let points = read_path(&args.file)?;
    let synthesis = synthesize(&points, &options)
        .with_context(|| format!("cannot synthesize a four-bar for {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        std::fs::write(svg, synthesis.to_svg())
            .with_context(|| format!("cannot write {}", svg.display()))?;
    }
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &synthesis)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", synthesis.to_table())?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let result = match &cli.command {
        Command::Describe(args) => run_describe(args, &mut out),
        Command::Synth(SynthCommand::Fourbar(args)) => run_synth_fourbar(args, &mut out),
    }
    .and_then(|()| out.flush().map_err(Into::into));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
