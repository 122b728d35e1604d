//! `kinatlas verify`: the full check of a library file.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use kinatlas::library::atlas::default_library_path;
use kinatlas::library::verify::{verify, DEFAULT_SAMPLE};
use kinatlas::limits::within;

use super::output::print;

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct VerifyArgs {
    /// Library file [default: $KINATLAS_LIBRARY or the default library path].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Random entries to regenerate and re-describe (besides each family's first and
    /// last), 0 to 1000000.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_SAMPLE)]
    sample: usize,
    /// Seed choosing the sampled entries.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON document.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &VerifyArgs, out: &mut impl Write) -> Result<()> {
    let sample = within("--sample", args.sample, 0..=1_000_000)?;
    let file = args.library.clone().unwrap_or_else(default_library_path);
    let report = verify(&file, sample, args.seed)?;
    print(out, args.json, &report, || report.to_table())?;
    let failed = report.checks.iter().filter(|c| !c.ok).count();
    if failed > 0 {
        anyhow::bail!(
            "{}: the library is damaged ({failed} of {} checks failed); rebuild it with `kinatlas build`",
            file.display(),
            report.checks.len()
        );
    }
    Ok(())
}
