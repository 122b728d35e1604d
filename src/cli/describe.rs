//! `kinatlas describe`: a path's four Fourier descriptors and spectra.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_path;
use kinatlas::report::describe::describe;
use kinatlas::shape::curve::Closure;
use kinatlas::shape::descriptor::DescriptorOptions;

use super::output::{closure_flag, print};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct DescribeArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Treat the path as open (double traced), overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed, overriding detection.
    #[arg(long)]
    closed: bool,
    /// Arc-length samples of the closed curve (even, 8 to 1048576).
    #[arg(long, default_value_t = DescriptorOptions::default().samples)]
    samples: usize,
    /// Harmonics per descriptor (1 to samples / 2 - 1).
    #[arg(long, default_value_t = DescriptorOptions::default().harmonics)]
    harmonics: usize,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &DescribeArgs, out: &mut impl Write) -> Result<()> {
    let options = DescriptorOptions {
        samples: args.samples,
        harmonics: args.harmonics,
    };
    options.validate()?;
    let points = read_path(&args.file)?;
    let closure = Closure::of(&points, closure_flag(args.open, args.closed));
    let description = describe(&points, closure, &options)
        .with_context(|| format!("cannot describe {}", args.file.display()))?;
    print(out, args.json, &description, || description.to_table())
}
