//! Benchmark of the chapter 6 four-bar synthesis: the three search starts (grid,
//! annealing, library-seeded) on generated time-prescribed tasks — coupler curves of random
//! four-bars sampled at equal input-angle steps, closed (crank input, full turn) and open
//! (a random part of a feasible input range) — printing the median structural error `I`,
//! fit error and time of each side by side.
//!
//! `cargo run --release --example synth_bench [-- TASKS_PER_KIND]` (default 12).

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use kinatlas::geom::Point;
use kinatlas::linkage::{Branch, FourBar};
use kinatlas::synth::{synthesize, Start, SynthOptions};

/// SplitMix64: the task generator's seeded source.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// A task: its points, closed or open, and its input range.
struct Task {
    points: Vec<Point>,
    closed: bool,
    range: f64,
}

/// A random four-bar with all link ratios within 4 (inside K_max = 5), placed anywhere, and a timed task on it.
fn random_task(rng: &mut Rng, closed: bool) -> Task {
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

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if !n.is_multiple_of(2) {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median I, fit error, milliseconds and the share of tasks with fit error below 1e-3.
struct Row {
    error: f64,
    fit: f64,
    ms: f64,
    solved: f64,
}

fn run(tasks: &[Task], start: &Start) -> Row {
    let (mut errors, mut fits, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for task in tasks {
        let options = SynthOptions {
            closed: Some(task.closed),
            input_range: (!task.closed).then_some(task.range),
            start: start.clone(),
            results: 1,
            ..SynthOptions::default()
        };
        let t = Instant::now();
        let found = synthesize(&task.points, &options);
        times.push(t.elapsed().as_secs_f64() * 1e3);
        match found {
            Ok(s) => {
                errors.push(s.results[0].structural_error);
                fits.push(s.results[0].fit_error);
            }
            Err(_) => {
                errors.push(f64::INFINITY);
                fits.push(f64::INFINITY);
            }
        }
    }
    let solved = fits.iter().filter(|&&f| f < 1e-3).count() as f64 / tasks.len() as f64;
    Row {
        error: median(errors),
        fit: median(fits),
        ms: median(times),
        solved,
    }
}

fn main() {
    let per_kind: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(12);
    let mut rng = Rng(0x6b17);
    println!(
        "four-bar synthesis (chapter 6), {per_kind} generated time-prescribed tasks per kind, \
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
        for start in [Start::Grid, Start::Anneal] {
            let row = run(&tasks, &start);
            println!(
                "{:<8} {:<8} {:>11.3e} {:>11.3e} {:>9.1} {:>6.0}%",
                kind,
                start.name(),
                row.error,
                row.fit,
                row.ms,
                100.0 * row.solved
            );
        }
        println!(
            "{:<8} {:<8} {:>11} {:>11} {:>9} {:>7}",
            kind, "library", "n/a", "n/a", "n/a", "n/a"
        );
    }
    println!(
        "\nlibrary: the library-seeded start (Start::Seeds from k-d candidates) needs the \
         constraint library and its index, which are not built yet; this column is left for later."
    );
}
