//! Path-query benchmark: seeded paths from random four-bars (link ratios within 5, 100
//! points, random similarity and start, a random circuit), queried against a library: closed
//! loops, open 40% and 20% portions with noise 0.2% of the path size, and 20% portions
//! without noise, where the generating four-bar fits exactly. Each returned mechanism is
//! re-simulated from its JSON alone, by code independent of the query, and its fit measured.
//!
//! cargo run --release --example path_bench -- [--library FILE (default: build the default
//!     preset, or the preset file --preset names, into a temporary folder)] [--cases 30] [--seed 11]
//!     [--kinds closed,open40,open20,exact20] [--dump DIR] [--quiet]

#[path = "common.rs"]
mod common;
#[path = "resimulate.rs"]
mod resimulate;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use common::{median, noisy_portion};
use kinatlas::library::atlas::Atlas;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{query_path, PathQueryOptions};
use resimulate::resimulated_fit;

/// The kinds of path, in the order their cases are drawn from the seed: name, label,
/// fraction of the circuit (1: the closed loop), noise over the path's RMS radius.
const KINDS: [(&str, &str, f64, f64); 4] = [
    ("closed", "closed", 1.0, 0.002),
    ("open40", "open 40%", 0.4, 0.002),
    ("open20", "open 20%", 0.2, 0.002),
    ("exact20", "exact 20%", 0.2, 0.0),
];

/// Path-query benchmark on coupler paths of random four-bars.
#[derive(Parser)]
struct Args {
    /// The library queried [default: the default preset, built into a temporary folder].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Without --library: the preset TOML file built and queried [default: the default
    /// preset].
    #[arg(long, value_name = "FILE", conflicts_with = "library")]
    preset: Option<PathBuf>,
    /// Cases per kind.
    #[arg(long, default_value_t = 30)]
    cases: usize,
    /// Seed of the cases.
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// The kinds run (closed, open40, open20, exact20); the others' cases are drawn and
    /// skipped, so each kind's cases do not depend on this choice.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "closed,open40,open20,exact20"
    )]
    kinds: Vec<String>,
    /// Write each case's points to DIR/KIND-CASE.csv, to query them again.
    #[arg(long, value_name = "DIR")]
    dump: Option<PathBuf>,
    /// Print only the summary lines.
    #[arg(long)]
    quiet: bool,
}

fn main() -> anyhow::Result<()> {
    let Args {
        library,
        preset,
        cases,
        seed,
        kinds,
        dump,
        quiet,
    } = Args::parse();
    if let Some(bad) = kinds.iter().find(|k| !KINDS.iter().any(|(n, ..)| n == k)) {
        anyhow::bail!("--kinds: unknown kind `{bad}`; expected closed, open40, open20 or exact20");
    }
    let dir = tempfile::tempdir()?;
    let file = match library {
        Some(f) => f,
        None => {
            use kinatlas::library::preset::Preset;
            let preset = match &preset {
                Some(f) => {
                    Preset::from_toml(&std::fs::read_to_string(f)?, &f.display().to_string())?
                }
                None => Preset::named("default")?,
            };
            let file = dir.path().join("default.sqlite");
            let t = Instant::now();
            kinatlas::library::build::build(&preset, &file, &|_| {})?;
            println!(
                "built     preset {} in {:.1} s, {:.0} MB",
                preset.name,
                t.elapsed().as_secs_f64(),
                std::fs::metadata(&file)?.len() as f64 / 1e6
            );
            file
        }
    };
    let t = Instant::now();
    let atlas = Atlas::open(&file)?;
    atlas.load_indexes()?;
    println!(
        "library   {} entries, loaded in {:.2} s",
        atlas.info().entries,
        t.elapsed().as_secs_f64()
    );
    let mut rng = SplitMix64::new(seed);
    for (name, label, fraction, noise) in KINDS {
        let run = kinds.iter().any(|k| k == name);
        let closed = fraction >= 1.0;
        let (mut fits, mut times, mut within, mut exact) = (Vec::new(), Vec::new(), 0, 0);
        let mut agree = 0.0f64;
        for case in 0..cases {
            let points = noisy_portion(&mut rng, fraction, noise);
            if !run {
                continue;
            }
            if let Some(dir) = &dump {
                let mut csv = String::from("x,y\n");
                for p in &points {
                    csv += &format!("{},{}\n", p.x, p.y);
                }
                std::fs::write(dir.join(format!("{name}-{case}.csv")), csv)?;
            }
            let options = PathQueryOptions {
                closed: Some(closed),
                ..PathQueryOptions::default()
            };
            let t = Instant::now();
            let report = query_path(&atlas, &points, &options)?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            let top = report.results.first();
            let json = top
                .map(|r| serde_json::to_value(&r.mechanism))
                .transpose()?;
            let fit = json
                .as_ref()
                .map_or(f64::INFINITY, |m| resimulated_fit(&points, m));
            let reported = top.map_or(f64::NAN, |r| r.fit_error);
            agree = agree.max((fit - reported).abs() / fit.max(1e-12));
            within += usize::from(fit <= 0.01);
            exact += usize::from(fit <= 0.001);
            if !quiet {
                let kind = top.map_or("none", |r| r.mechanism.type_name());
                println!("  {label:<9} case {case:>3}: top {kind:<16} fit {:>7.3}% (reported {:>7.3}%) {ms:>7.1} ms", 100.0 * fit, 100.0 * reported);
            }
            fits.push(fit);
            times.push(ms);
        }
        if !run {
            continue;
        }
        // Without noise the generator fits exactly: say too how often the answer is as good.
        let exact = if noise == 0.0 {
            format!(", within 0.1%: {exact}/{cases}")
        } else {
            String::new()
        };
        println!(
            "{label:<9} median fit_error {:.3}%, within 1%: {within}/{cases} ({:.0}%){exact}, median query {:.1} ms (max {:.1} ms); re-simulated vs reported fit differ by at most {:.1}%",
            100.0 * median(&mut fits),
            100.0 * within as f64 / cases as f64,
            median(&mut times.clone()),
            times.iter().cloned().fold(0.0, f64::max),
            100.0 * agree
        );
    }
    Ok(())
}
