//! Structured fuzzing of task files, option values and damaged libraries (see
//! `fuzz_cases.rs`), against a tiny library built once into a temporary folder.
//!
//! cargo run --release --example fuzz -- [CASES] [SEED]   (default 1000000 cases, seed 1)

mod fuzz_cases;

use std::time::Instant;

use clap::Parser;

/// Structured fuzzing against a tiny library.
#[derive(Parser)]
struct Args {
    /// Cases to run.
    #[arg(default_value_t = 1_000_000)]
    cases: usize,
    /// Seed of the cases.
    #[arg(default_value_t = 1)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let Args { cases, seed } = Args::parse();
    let dir = tempfile::tempdir()?;
    let library = dir.path().join("tiny.sqlite");
    kinatlas::library::build::build(&kinatlas::Preset::named("tiny")?, &library, &|_| {})?;
    let start = Instant::now();
    let progress = |t: &fuzz_cases::Tally| {
        eprint!(
            "\r{:>9} cases, {} failures, {:.0} s",
            t.cases,
            t.failures.len(),
            start.elapsed().as_secs_f64()
        );
    };
    let tally = fuzz_cases::run(cases, seed, &library, dir.path(), 200, &progress);
    eprintln!();
    println!(
        "{} cases in {:.0} s (seed {seed}): {} task files parsed, {} paths described, \
         {} queries answered, {} damaged libraries, {} clear errors; slowest {:.2} s ({})",
        tally.cases,
        start.elapsed().as_secs_f64(),
        tally.parsed,
        tally.described,
        tally.answered,
        tally.libraries,
        tally.errors,
        tally.slowest.0.as_secs_f64(),
        tally.slowest.1
    );
    println!("{} failures", tally.failures.len());
    for f in tally.failures.iter().take(20) {
        println!("  {f}");
    }
    anyhow::ensure!(tally.failures.is_empty(), "fuzzing found failures");
    Ok(())
}
