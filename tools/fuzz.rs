//! Structured fuzzing of task files, option values, convexity and 6R requests, damaged
//! libraries and shard sets, and HTTP requests to a live server (see `fuzz_cases.rs`),
//! against a tiny library built once into a temporary folder. Prints the process's peak
//! memory, which bounds every case's.
//!
//! cargo run --release --example fuzz -- [CASES] [SEED] [--from N] [--trace]
//! (default 1000000 cases from case 0, seed 1; `--trace` names each case before it runs, so
//! one that aborts the process — an allocation failure — is named)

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
    /// Number of the first case (`1 SEED --from N` reruns case N alone).
    #[arg(long, default_value_t = 0)]
    from: usize,
    /// Name each case on stderr before it runs.
    #[arg(long)]
    trace: bool,
}

fn main() -> anyhow::Result<()> {
    let Args {
        cases,
        seed,
        from,
        trace,
    } = Args::parse();
    let dir = tempfile::tempdir()?;
    let library = dir.path().join("tiny.sqlite");
    kinatlas::library::build::build(&kinatlas::Preset::named("tiny")?, &library, &|_| {})?;
    let start = Instant::now();
    let progress = |i: usize, t: &fuzz_cases::Tally| {
        if trace {
            eprintln!("case {i}");
        } else if i.is_multiple_of(10_000) {
            eprint!(
                "\r{:>9} cases, {} failures, {:.0} s",
                t.cases,
                t.failures.len(),
                start.elapsed().as_secs_f64()
            );
        }
    };
    let tally = fuzz_cases::run(
        from..from + cases,
        seed,
        &library,
        dir.path(),
        200,
        &progress,
    );
    eprintln!();
    println!(
        "{} cases in {:.0} s (seed {seed}): {} task files parsed, {} paths described, \
         {} queries answered, {} damaged libraries, {} convexity and 6R cases, {} shard sets, \
         {} HTTP requests, {} clear errors; slowest {:.2} s ({}); peak memory {}",
        tally.cases,
        start.elapsed().as_secs_f64(),
        tally.parsed,
        tally.described,
        tally.answered,
        tally.libraries,
        tally.convexity,
        tally.shard_sets,
        tally.requests,
        tally.errors,
        tally.slowest.0.as_secs_f64(),
        tally.slowest.1,
        peak_memory()
    );
    println!("{} failures", tally.failures.len());
    for f in tally.failures.iter().take(200) {
        println!("  {f}");
    }
    anyhow::ensure!(tally.failures.is_empty(), "fuzzing found failures");
    Ok(())
}

/// The process's peak resident memory as `/proc` reports it (`VmHWM`).
fn peak_memory() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            Some(line.trim_start_matches("VmHWM:").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}
