//! In-process path-query throughput: the Rust figure the Python package's benchmark
//! (`tools/python/bench_query.py`) sets its own beside. Reads a task list, opens the library
//! with its trees loaded, warms up on every task once, then answers every task `--rounds`
//! times from each of `--threads` threads sharing the one opened library, timing each
//! `query_path` call. Prints one JSON document: per-query latencies (median, mean) and
//! queries per second over the whole run.
//!
//! cargo run --release --example query_throughput -- --library FILE --tasks TASKS.json
//!     [--threads 1] [--rounds 3]
//!
//! TASKS.json: `[{"points": [[x, y], ...], "closed": true}, ...]`.

#[path = "common.rs"]
mod common;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Parser;
use common::median;
use kinatlas::kinematics::geom::Point;
use kinatlas::library::atlas::Atlas;
use kinatlas::query::{query_path, PathQueryOptions};
use serde::Deserialize;
use serde_json::json;

#[derive(Deserialize)]
struct Task {
    points: Vec<[f64; 2]>,
    closed: Option<bool>,
}

/// In-process path-query throughput over a task list.
#[derive(Parser)]
struct Args {
    /// The library queried.
    #[arg(long, value_name = "FILE")]
    library: PathBuf,
    /// The task list: `[{"points": [[x, y], ...], "closed": true}, ...]`.
    #[arg(long, value_name = "TASKS.json")]
    tasks: PathBuf,
    /// Threads sharing the one opened library.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Rounds of every task per thread.
    #[arg(long, default_value_t = 3)]
    rounds: usize,
}

fn main() -> anyhow::Result<()> {
    let Args {
        library,
        tasks: tasks_file,
        threads,
        rounds,
    } = Args::parse();
    if threads == 0 || rounds == 0 {
        bail!("--threads and --rounds must be at least 1");
    }
    let text = std::fs::read_to_string(&tasks_file)
        .with_context(|| format!("cannot read {}", tasks_file.display()))?;
    let tasks: Vec<(Vec<Point>, PathQueryOptions)> = serde_json::from_str::<Vec<Task>>(&text)
        .with_context(|| format!("{}: not a task list", tasks_file.display()))?
        .into_iter()
        .map(|t| {
            let points = t.points.iter().map(|p| Point::new(p[0], p[1])).collect();
            let options = PathQueryOptions {
                closed: t.closed,
                ..PathQueryOptions::default()
            };
            (points, options)
        })
        .collect();
    let atlas = Atlas::open(&library)?;
    atlas.load_indexes()?;
    for (points, options) in &tasks {
        query_path(&atlas, points, options)?;
    }

    let total = tasks.len() * rounds;
    let next = AtomicUsize::new(0);
    let start = Instant::now();
    let per_thread: Vec<anyhow::Result<Vec<f64>>> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| -> anyhow::Result<Vec<f64>> {
                    let mut times = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= total {
                            return Ok(times);
                        }
                        let (points, options) = &tasks[i % tasks.len()];
                        let t = Instant::now();
                        query_path(&atlas, points, options)?;
                        times.push(t.elapsed().as_secs_f64() * 1e3);
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| {
                w.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a worker panicked")))
            })
            .collect()
    });
    let wall = start.elapsed().as_secs_f64();
    let mut times = Vec::with_capacity(total);
    for t in per_thread {
        times.extend(t?);
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    let doc = json!({
        "threads": threads,
        "queries": times.len(),
        "median_ms": median(&mut times),
        "mean_ms": mean,
        "queries_per_second": times.len() as f64 / wall,
        "wall_seconds": wall,
        "entries": atlas.info().entries,
    });
    println!("{doc}");
    Ok(())
}
