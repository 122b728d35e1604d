//! The `kinatlas` command line: a thin layer over the library.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use kinatlas::describe::{describe, Closure};
use kinatlas::descriptor::DescriptorOptions;
use kinatlas::input::read_path;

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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let result = match &cli.command {
        Command::Describe(args) => run_describe(args, &mut out),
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
