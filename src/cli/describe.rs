//! `kinatlas describe`: a path's four Fourier descriptors and spectra.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_path;
use kinatlas::report::describe::describe;
use kinatlas::shape::curve::Closure;
use kinatlas::task::describe::DescribeRequest;
use kinatlas::task::Limits;

use super::output::print;

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct DescribeArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    #[command(flatten)]
    request: DescribeRequest,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &DescribeArgs, out: &mut impl Write) -> Result<()> {
    let options = args.request.options(&Limits::cli())?;
    let points = read_path(&args.file)?;
    let closure = Closure::of(&points, args.request.closure.closed()?);
    let description = describe(&points, closure, &options)
        .with_context(|| format!("cannot describe {}", args.file.display()))?;
    print(out, args.json, &description, || description.to_table())
}
