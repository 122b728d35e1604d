//! Benchmark of the chapter 6 four-bar synthesis: the three search starts (grid,
//! annealing, library-seeded) on generated time-prescribed tasks — coupler curves of random
//! four-bars sampled at equal input-angle steps, closed (crank input, full turn) and open
//! (a random part of a feasible input range) — printing the median structural error `I`,
//! fit error and time of each side by side.
//!
//! `cargo run --release --example synth_bench [-- TASKS_PER_KIND] [--library FILE |
//! --preset tiny|default]` (default 12 tasks per kind; without `--library` the preset,
//! `tiny` unless given, is built into a temporary directory first). The library start's
//! time includes its path query; opening the library and loading its index is reported
//! apart.

#[path = "common.rs"]
mod common;

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use common::median;
use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::linkage::{Branch, FourBar};
use kinatlas::library::atlas::Atlas;
use kinatlas::library::preset::Preset;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::synth::{library_seeds, synthesize, Start, SynthOptions, LIBRARY_RESULTS};

/// A task: its points, closed or open, and its input range.
struct Task {
    points: Vec<Point>,
    closed: bool,
    range: f64,
}

/// A random four-bar with all link ratios within 4 (inside K_max = 5), placed anywhere, and a timed task on it.
fn random_task(rng: &mut SplitMix64, closed: bool) -> Task {
    loop {
        let l1 = 1.0;
        let [l2, l3, l4] = [0; 3].map(|_| (rng.range(-4f64.ln(), 4f64.ln())).exp());
        let (lo, hi) = [l1, l2, l3, l4]
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &l| {
                (lo.min(l), hi.max(l))
            });
        if hi / lo > 4.0 {
            continue;
        }
        let (r, alpha) = (rng.range(0.2, 1.5) * l3, rng.range(-PI, PI));
        let (x0, y0, theta1) = (
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-PI, PI),
        );
        let Ok(m) = FourBar::from_reference(x0, y0, theta1, l1, l2, l3, l4, r, alpha) else {
            continue;
        };
        let branch = if rng.uniform() < 0.5 {
            Branch::Plus
        } else {
            Branch::Minus
        };
        let ranges = m.input_ranges();
        let Some(feasible) = ranges.first() else {
            continue;
        };
        let (lo, range, n) = if closed {
            if !feasible.is_full() {
                continue;
            }
            (0.0, TAU, 72)
        } else {
            let width = feasible.width().min(TAU);
            let range = rng.range(0.5 * PI, 1.25 * PI).min(0.9 * width);
            if range < 0.4 * PI {
                continue;
            }
            (feasible.lo + rng.range(0.0, width - range), range, 60)
        };
        let step = range / if closed { n } else { n - 1 } as f64;
        let points: Option<Vec<Point>> = (0..n)
            .map(|i| {
                m.position(lo + step * i as f64, branch)
                    .map(|p| p.coupler_point)
            })
            .collect();
        if let Some(points) = points {
            return Task {
                points,
                closed,
                range,
            };
        }
    }
}

/// Median I, fit error, milliseconds and the share of tasks with fit error below 1e-3.
struct Row {
    error: f64,
    fit: f64,
    ms: f64,
    solved: f64,
}

/// A search start of the benchmark: one of the synthesis's own, or the library-seeded one.
enum Method<'a> {
    Own(Start),
    Library(&'a Atlas),
}

impl Method<'_> {
    fn name(&self) -> &'static str {
        match self {
            Method::Own(start) => start.name(),
            Method::Library(_) => "library",
        }
    }

    /// The best design's `I` and fit error (or the error), timed with the library query.
    fn solve(&self, task: &Task, harmonics: usize) -> (kinatlas::Result<(f64, f64)>, f64) {
        let t = Instant::now();
        let found = (|| {
            let start = match self {
                Method::Own(start) => start.clone(),
                Method::Library(atlas) => Start::Seeds(library_seeds(
                    atlas,
                    &task.points,
                    task.closed,
                    LIBRARY_RESULTS,
                )?),
            };
            let options = SynthOptions {
                closed: Some(task.closed),
                input_range: (!task.closed).then_some(task.range),
                harmonics: Some(harmonics),
                start,
                results: 1,
                ..SynthOptions::default()
            };
            let s = synthesize(&task.points, &options)?;
            Ok((s.results[0].structural_error, s.results[0].fit_error))
        })();
        (found, t.elapsed().as_secs_f64() * 1e3)
    }
}

fn run(tasks: &[Task], method: &Method) -> Row {
    let (mut errors, mut fits, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for task in tasks {
        let (found, ms) = method.solve(task, 3);
        times.push(ms);
        let (error, fit) = found.unwrap_or((f64::INFINITY, f64::INFINITY));
        errors.push(error);
        fits.push(fit);
    }
    let solved = fits.iter().filter(|&&f| f < 1e-3).count() as f64 / tasks.len() as f64;
    Row {
        error: median(&mut errors),
        fit: median(&mut fits),
        ms: median(&mut times),
        solved,
    }
}

/// The reference's four chapter 6 problems: name, task, and reference `I` and time.
fn reference_problems() -> Vec<(&'static str, Task, usize, &'static str)> {
    let timed = |p: [f64; 9], lo: f64, range: f64, n: usize, closed: bool| -> Vec<Point> {
        let m = FourBar::from_reference(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8])
            .expect("valid");
        let step = range / if closed { n } else { n - 1 } as f64;
        (0..n)
            .map(|i| {
                let phi = lo + step * i as f64;
                m.position(phi, Branch::Minus)
                    .expect("feasible")
                    .coupler_point
            })
            .collect()
    };
    let table_6_4 = [-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3];
    let b = FourBar::from_reference(-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3)
        .expect("valid")
        .input_ranges()[0];
    let eq_6_33: Vec<Point> = (0..100)
        .map(|i| {
            let t = -PI / 2.0 + PI * i as f64 / 99.0;
            let (c, s) = (t.cos(), t.sin());
            let (c2, s2) = ((2.0 * t).cos(), (2.0 * t).sin());
            // (10+2i) + (2+1.4i)e^{-it} + (6-3i)e^{it} + (0.2+0.4i)e^{-2it} + (0.9-0.5i)e^{2it}
            let x = 10.0
                + (2.0 * c + 1.4 * s)
                + (6.0 * c + 3.0 * s)
                + (0.2 * c2 + 0.4 * s2)
                + (0.9 * c2 + 0.5 * s2);
            let y = 2.0
                + (1.4 * c - 2.0 * s)
                + (-3.0 * c + 6.0 * s)
                + (0.4 * c2 - 0.2 * s2)
                + (-0.5 * c2 + 0.9 * s2);
            Point::new(x, y)
        })
        .collect();
    let line: Vec<Point> = (0..100)
        .map(|i| Point::new(0.5 + 0.43 * i as f64 / 99.0, 0.25 * i as f64 / 99.0))
        .collect();
    let open = |points, range| Task {
        points,
        closed: false,
        range,
    };
    vec![
        (
            "Table 6.2",
            Task {
                points: timed(
                    [10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981],
                    0.0,
                    TAU,
                    100,
                    true,
                ),
                closed: true,
                range: TAU,
            },
            3,
            "I 1.6e-5, 22 s",
        ),
        (
            "Table 6.4",
            open(timed(table_6_4, b.lo, b.width(), 120, false), b.width()),
            3,
            "I 1.2e-7",
        ),
        ("eq. 6.33", open(eq_6_33, PI), 2, "I 0.0016, 28.5 s"),
        (
            "line",
            open(line.clone(), 0.75 * PI),
            3,
            "I 0.0015-0.0017, 52-179 s",
        ),
        (
            "line",
            open(line, 0.75 * PI),
            5,
            "I 0.0015-0.0017, 52-179 s",
        ),
    ]
}

/// The library to seed from: `--library FILE`, else the `--preset` built into `dir`.
fn library(args: &Args, dir: &std::path::Path) -> PathBuf {
    if let Some(file) = &args.library {
        println!("library: {}", file.display());
        return file.clone();
    }
    let name = args.preset.as_str();
    let file = dir.join(format!("{name}.sqlite"));
    let t = Instant::now();
    let preset = Preset::named(name).expect("a known preset");
    let summary =
        kinatlas::library::build::build(&preset, &file, &|_| {}).expect("the library builds");
    println!(
        "library: the {name} preset, built for this run in {:.1} s ({} entries)",
        t.elapsed().as_secs_f64(),
        summary.entries
    );
    file
}

/// Four-bar synthesis benchmark: grid, annealing and library-seeded starts side by side.
#[derive(Parser)]
struct Args {
    /// Tasks per kind (closed, open).
    #[arg(default_value_t = 12)]
    tasks_per_kind: usize,
    /// The library the library start seeds from.
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// The preset built into a temporary folder when no library is given.
    #[arg(long, default_value = "tiny")]
    preset: String,
}

fn main() {
    let args = Args::parse();
    let per_kind = args.tasks_per_kind;
    let dir = tempfile::tempdir().expect("a temporary directory");
    let file = library(&args, dir.path());
    let t = Instant::now();
    let atlas = Atlas::open(&file).expect("the library opens");
    atlas.load_indexes().expect("the index loads");
    println!(
        "library load (open and index): {:.1} ms, {} entries; the library start's time \
         below includes its path query ({LIBRARY_RESULTS} results, each with its cognates, \
         each driven from either pivot)",
        t.elapsed().as_secs_f64() * 1e3,
        atlas.info().entries
    );
    let methods = [
        Method::Own(Start::Grid),
        Method::Own(Start::Anneal),
        Method::Library(&atlas),
    ];
    let mut rng = SplitMix64::new(0x6b17);
    println!(
        "\nfour-bar synthesis (chapter 6), {per_kind} generated time-prescribed tasks per kind, \
         3 harmonics, K_max 5"
    );
    println!("medians per task; 'solved' = fit_error below 1e-3\n");
    println!(
        "{:<8} {:<8} {:>11} {:>11} {:>9} {:>7}",
        "tasks", "start", "median I", "fit_error", "ms", "solved"
    );
    for closed in [true, false] {
        let tasks: Vec<Task> = (0..per_kind)
            .map(|_| random_task(&mut rng, closed))
            .collect();
        let kind = if closed { "closed" } else { "open" };
        for method in &methods {
            let row = run(&tasks, method);
            println!(
                "{:<8} {:<8} {:>11.3e} {:>11.3e} {:>9.1} {:>6.0}%",
                kind,
                method.name(),
                row.error,
                row.fit,
                row.ms,
                100.0 * row.solved
            );
        }
    }
    println!("\nthe reference's problems (best design; the reference's MATLAB figures beside):");
    println!(
        "{:<10} {:>2} {:<8} {:>11} {:>11} {:>9}   reference",
        "problem", "p", "start", "I", "fit_error", "ms"
    );
    for (name, task, harmonics, reference) in reference_problems() {
        for method in &methods {
            let (found, ms) = method.solve(&task, harmonics);
            match found {
                Ok((error, fit)) => println!(
                    "{:<10} {:>2} {:<8} {:>11.3e} {:>11.3e} {:>9.1}   {}",
                    name,
                    harmonics,
                    method.name(),
                    error,
                    fit,
                    ms,
                    reference
                ),
                Err(e) => println!(
                    "{:<10} {:>2} {:<8} {:>33.1}   {} ({e})",
                    name,
                    harmonics,
                    method.name(),
                    ms,
                    reference
                ),
            }
        }
    }
}
