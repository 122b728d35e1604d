//! Library benchmark: builds a preset (release, all cores), then prints its build rate, file
//! size, the open time of one CLI call (process start to first answer), index load time, and
//! top-10 k-NN latency of each tree against a linear scan over the same vectors, in the same
//! run.
//!
//! cargo run --release --example library_bench -- [--preset default] [--queries 2000]
//!     [--scan-queries 40] [--library FILE (reuse, skip the build)] [--seed 1]

#[path = "common.rs"]
mod common;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use common::{median, random_four_bar};
use kinatlas::library::atlas::Atlas;
use kinatlas::library::build::build;
use kinatlas::library::candidates::{index_vectors, vector_range};
use kinatlas::library::family::Generated;
use kinatlas::library::index::linear_scan;
use kinatlas::library::preset::Preset;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::shape::curve::Curve;
use kinatlas::shape::descriptor::DescriptorKind;

/// The closest public peer's build rate on this machine (DESIGN performance notes).
const PEER_CURVES_PER_SECOND: f64 = 4300.0;

/// Library build, open, load and k-NN benchmark.
#[derive(Parser)]
struct Args {
    /// The preset built.
    #[arg(long, default_value = "default")]
    preset: String,
    /// k-NN queries per tree.
    #[arg(long, default_value_t = 2000)]
    queries: usize,
    /// Queries of the linear scan each tree is compared with.
    #[arg(long, default_value_t = 40)]
    scan_queries: usize,
    /// Reuse this library and skip the build.
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Seed of the queries.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let Args {
        preset: preset_name,
        queries,
        scan_queries,
        library,
        seed,
    } = Args::parse();
    let dir = tempfile::tempdir()?;
    let file = match library {
        Some(f) => f,
        None => {
            let file = dir.path().join(format!("{preset_name}.sqlite"));
            let preset = Preset::named(&preset_name)?;
            let summary = build(&preset, &file, &|_| {})?;
            let rate = summary.entries as f64 / summary.seconds;
            println!(
                "build     preset {preset_name}: {} entries in {:.2} s on {} threads",
                summary.entries, summary.seconds, summary.threads
            );
            println!("          {rate:.0} curves/s (all four descriptors, stored and indexed) = {:.1}x the peer's {PEER_CURVES_PER_SECOND:.0}/s", rate / PEER_CURVES_PER_SECOND);
            file
        }
    };

    let entries = Atlas::open(&file)?.info().entries;
    let bytes = std::fs::metadata(&file)?.len();
    println!(
        "file      {:.1} MB, {:.0} bytes per entry",
        bytes as f64 / 1e6,
        bytes as f64 / entries as f64
    );
    first_answer(&file)?;

    let mut loads = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let atlas = Atlas::open(&file)?;
        atlas.load_indexes()?;
        loads.push(t.elapsed().as_secs_f64());
    }
    println!(
        "load      open + all four trees: median {:.3} s over 5",
        median(&mut loads)
    );

    let atlas = Atlas::open(&file)?;
    atlas.load_indexes()?;
    let options = kinatlas::shape::descriptor::DescriptorOptions {
        samples: atlas.info().samples,
        harmonics: atlas.info().harmonics,
    };
    // Queries: coupler curves of random four-bars (not library entries).
    let mut rng = SplitMix64::new(seed);
    let mut query_vectors = Vec::with_capacity(queries);
    while query_vectors.len() < queries {
        let m = random_four_bar(&mut rng, 5.0);
        for c in m.circuits(256) {
            let Ok(curve) = Curve::closed(c.points) else {
                continue;
            };
            let g = Generated {
                params: vec![],
                class: None,
                curve,
            };
            if let Some(v) = index_vectors(&g, &options) {
                query_vectors.push(v);
            }
        }
    }
    query_vectors.truncate(queries);
    println!("k-NN      top-10, {} entries, {queries} tree queries, {scan_queries} scans per kind (medians)", atlas.info().entries);
    println!(
        "          {:<18} {:>10} {:>12} {:>9} {:>8}",
        "descriptor", "tree µs", "scan µs", "speedup", "agree"
    );
    for kind in DescriptorKind::ALL {
        let vectors = atlas.vectors(kind)?;
        let range = vector_range(kind);
        let mut tree_times = Vec::new();
        for q in &query_vectors {
            let t = Instant::now();
            let r = atlas.nearest(kind, &q[range.clone()], 10)?;
            tree_times.push(t.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(r);
        }
        let (mut scan_times, mut agree) = (Vec::new(), 0);
        for q in query_vectors.iter().take(scan_queries) {
            let t = Instant::now();
            let slow = linear_scan(kind, &vectors, &q[range.clone()], 10);
            scan_times.push(t.elapsed().as_secs_f64() * 1e6);
            let fast = atlas.nearest(kind, &q[range.clone()], 10)?;
            let same = fast
                .iter()
                .zip(&slow)
                .all(|(a, b)| (a.distance - b.distance).abs() <= 1e-6 * b.distance.max(1e-3));
            agree += usize::from(same);
        }
        let (tree, scan) = (median(&mut tree_times), median(&mut scan_times));
        println!(
            "          {:<18} {tree:>10.1} {scan:>12.0} {:>8.0}x {agree:>5}/{scan_queries}",
            kind.name(),
            scan / tree
        );
    }
    Ok(())
}

/// Whole-process wall time of one path query on the shipped Table 6.2 example, five runs
/// after one warm-up (the file in the page cache, as after any recent use).
fn first_answer(file: &std::path::Path) -> anyhow::Result<()> {
    // The examples are built beside the `kinatlas` binary's folder (`target/release/examples`).
    let exe = std::env::current_exe()?;
    let Some(cli) = exe
        .parent()
        .and_then(|d| d.parent())
        .map(|d| d.join("kinatlas"))
        .filter(|p| p.exists())
    else {
        println!("open      skipped: build the command line first (cargo build --release)");
        return Ok(());
    };
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/table6.2-closed.csv"
    );
    let mut times = Vec::new();
    for run in 0..6 {
        let t = Instant::now();
        let out = std::process::Command::new(&cli)
            .args(["query", "path", example, "--library"])
            .arg(file)
            .output()?;
        anyhow::ensure!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        if run > 0 {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    let median = median(&mut times);
    println!(
        "open      one CLI call, start to first answer (query path table6.2-closed.csv): {:.3} / {:.3} / {:.3} s min / median / max of 5",
        times[0],
        median,
        times[times.len() - 1]
    );
    Ok(())
}
