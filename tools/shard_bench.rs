//! Sharded vs single-file query latency: the same path and motion queries against one
//! library file and against the same library split into shards, in one run, with the
//! median latency of each and their ratio (target: the shard set within 1.3x the file).
//! The answers are checked equal as they are timed.
//!
//! cargo run --release --example shard_bench -- [--preset default] [--library FILE]
//!     [--set MANIFEST] [--shards 4] [--dir DIR] [--cases 30] [--seed 11]
//!
//! Without `--library` the preset is built into DIR (default: a temporary folder); without
//! `--set`, DIR/set.toml and its shards are built (or reused when they exist).

#[path = "common.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;
use common::{median, noisy_path};
use kinatlas::input::read_poses;
use kinatlas::library::atlas::Atlas;
use kinatlas::library::build::{build, build_shard_set};
use kinatlas::library::preset::Preset;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{
    query_motion, query_path, task_motion, MotionQueryOptions, PathQueryOptions,
};

/// Opens `file`, loading its trees, and says how long that took.
fn open(file: &Path) -> anyhow::Result<Atlas> {
    let t = Instant::now();
    let atlas = Atlas::open(file)?;
    atlas.load_indexes()?;
    println!(
        "{:<48} {} entries in {} part(s), loaded in {:.2} s",
        file.display(),
        atlas.info().entries,
        atlas.shards().len(),
        t.elapsed().as_secs_f64()
    );
    Ok(atlas)
}

/// Times `query` on both libraries, alternating which goes first; the median milliseconds
/// of each. The two answers must be the same document (apart from timings and paths).
fn time_both(
    single: &Atlas,
    set: &Atlas,
    cases: usize,
    query: &dyn Fn(&Atlas, usize) -> anyhow::Result<serde_json::Value>,
) -> anyhow::Result<(f64, f64)> {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for case in 0..cases {
        let mut answers = Vec::new();
        for i in 0..2 {
            let which = (i + case) % 2;
            let atlas = if which == 0 { single } else { set };
            let t = Instant::now();
            let doc = query(atlas, case)?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if which == 0 {
                a.push(ms)
            } else {
                b.push(ms)
            }
            answers.push((which, doc["results"].clone()));
        }
        answers.sort_by_key(|(w, _)| *w);
        anyhow::ensure!(
            answers[0].1 == answers[1].1,
            "case {case}: the shard set's answer differs from the single file's"
        );
    }
    Ok((median(&mut a), median(&mut b)))
}

/// Sharded against single-file query latency.
#[derive(Parser)]
struct Args {
    /// The preset built when no library or set is given.
    #[arg(long, default_value = "default")]
    preset: String,
    /// The single-file library [default: the preset, built into DIR].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// The shard set's manifest [default: DIR/set.toml, built unless it exists].
    #[arg(long, value_name = "MANIFEST")]
    set: Option<PathBuf>,
    /// Shards of a built set.
    #[arg(long, default_value_t = 4)]
    shards: u32,
    /// Folder of the built files [default: a temporary folder].
    #[arg(long, value_name = "DIR")]
    dir: Option<PathBuf>,
    /// Cases per kind.
    #[arg(long, default_value_t = 30)]
    cases: usize,
    /// Seed of the cases.
    #[arg(long, default_value_t = 11)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let preset = Preset::named(&args.preset)?;
    let (cases, seed, count) = (args.cases, args.seed, args.shards);
    let temp = tempfile::tempdir()?;
    let dir = args.dir.unwrap_or_else(|| temp.path().to_path_buf());
    std::fs::create_dir_all(&dir)?;
    let file = match args.library {
        Some(f) => f,
        None => {
            let file = dir.join(format!("{}.sqlite", preset.name));
            let t = Instant::now();
            build(&preset, &file, &|_| {})?;
            println!(
                "built {} in {:.1} s",
                file.display(),
                t.elapsed().as_secs_f64()
            );
            file
        }
    };
    let manifest = match args.set {
        Some(f) => f,
        None => {
            let manifest = dir.join("set.toml");
            if !manifest.exists() {
                let t = Instant::now();
                build_shard_set(&preset, count, &manifest, &|_| {})?;
                println!(
                    "built {} ({count} shards) in {:.1} s",
                    manifest.display(),
                    t.elapsed().as_secs_f64()
                );
            }
            manifest
        }
    };
    let single = open(&file)?;
    let set = open(&manifest)?;
    anyhow::ensure!(
        single.info().entries == set.info().entries,
        "the shard set holds {} entries, the file {}",
        set.info().entries,
        single.info().entries
    );

    let mut rng = SplitMix64::new(seed);
    let paths: Vec<_> = (0..cases)
        .map(|i| noisy_path(&mut rng, i.is_multiple_of(2)))
        .collect();
    let path = |atlas: &Atlas, case: usize| -> anyhow::Result<serde_json::Value> {
        let options = PathQueryOptions {
            closed: Some(case.is_multiple_of(2)),
            ..PathQueryOptions::default()
        };
        Ok(serde_json::to_value(query_path(
            atlas,
            &paths[case],
            &options,
        )?)?)
    };
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    let motions = [
        task_motion(
            read_poses(&examples.join("ch7.6-crank-rocker-motion.csv"))?,
            None,
            None,
        )?,
        task_motion(
            read_poses(&examples.join("table8.2-control-positions.csv"))?,
            None,
            Some(100),
        )?,
    ];
    let motion_cases = cases.div_ceil(3).max(2);
    let motion = |atlas: &Atlas, case: usize| -> anyhow::Result<serde_json::Value> {
        let options = MotionQueryOptions {
            grid: 40,
            ..MotionQueryOptions::default()
        };
        let m = &motions[case % motions.len()];
        Ok(serde_json::to_value(query_motion(atlas, m, &options)?)?)
    };
    println!();
    for (label, n, query) in [
        (
            "path",
            cases,
            &path as &dyn Fn(&Atlas, usize) -> anyhow::Result<serde_json::Value>,
        ),
        ("motion", motion_cases, &motion),
    ] {
        let (a, b) = time_both(&single, &set, n, query)?;
        println!(
            "{label:<7} {n:>3} queries: median single file {a:>8.2} ms, shard set ({} shards) {b:>8.2} ms, ratio {:.2}x (target <= 1.3x); answers identical",
            set.shards().len(),
            b / a
        );
    }
    Ok(())
}
