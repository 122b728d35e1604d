//! Path-query benchmark: seeded paths from random four-bars (link ratios within 5, 100
//! points, random similarity and start, noise 0.2% of the path size), closed loops and open
//! 40% portions, queried against a library. Each returned mechanism is re-simulated from its
//! JSON alone, by code independent of the query, and its fit measured.
//!
//! cargo run --release --example path_bench -- [--library FILE (default: build the default
//!     preset into a temporary folder)] [--cases 30] [--seed 11] [--quiet]

#[path = "common.rs"]
mod common;
#[path = "resimulate.rs"]
mod resimulate;

use std::path::PathBuf;
use std::time::Instant;

use common::{median, noisy_path, Rng};
use kinatlas::library::atlas::Atlas;
use kinatlas::query::{query_path, PathQueryOptions};
use resimulate::resimulated_fit;

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let cases: usize = arg(&args, "--cases").map_or(Ok(30), |s| s.parse())?;
    let seed: u64 = arg(&args, "--seed").map_or(Ok(11), |s| s.parse())?;
    let quiet = args.iter().any(|a| a == "--quiet");
    let dir = tempfile::tempdir()?;
    let file = match arg(&args, "--library") {
        Some(f) => PathBuf::from(f),
        None => {
            let file = dir.path().join("default.sqlite");
            kinatlas::library::build::build(
                &kinatlas::library::preset::Preset::named("default")?,
                &file,
                &|_| {},
            )?;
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
    let mut rng = Rng::new(seed);
    for (label, closed) in [("closed", true), ("open 40%", false)] {
        let (mut fits, mut times, mut within) = (Vec::new(), Vec::new(), 0);
        let mut agree = 0.0f64;
        for case in 0..cases {
            let points = noisy_path(&mut rng, closed);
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
            if !quiet {
                let kind = top.map_or("none", |r| r.mechanism.type_name());
                println!("  {label:<9} case {case:>3}: top {kind:<16} fit {:>7.3}% (reported {:>7.3}%) {ms:>7.1} ms", 100.0 * fit, 100.0 * reported);
            }
            fits.push(fit);
            times.push(ms);
        }
        println!(
            "{label:<9} median fit_error {:.3}%, within 1%: {within}/{cases} ({:.0}%), median query {:.1} ms (max {:.1} ms); re-simulated vs reported fit differ by at most {:.1}%",
            100.0 * median(&mut fits),
            100.0 * within as f64 / cases as f64,
            median(&mut times.clone()),
            times.iter().cloned().fold(0.0, f64::max),
            100.0 * agree
        );
    }
    Ok(())
}
