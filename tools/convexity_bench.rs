//! Kinematic convexity benchmark (chapter 4), seeded.
//!
//! Separation: random Bézier motions (4–7 Bézier displacements) and open and periodic
//! cubic B-spline motions (6–10 control positions) against random obstacles. The truth is
//! the best of 200,001 evenly spaced poses refined by golden-section search; reported are
//! the subdivision levels whose estimate (a lower bound) and whose nearest pose are within
//! 1e-3 and 1e-6 of it (relative), and the time of one separation at the default tolerance.
//!
//! Hull: random sets of displacements, the chapter's naive algorithm against quickhull
//! (agreement on the extreme displacements, time of each), and quickhull alone on large sets.
//!
//! cargo run --release --example convexity_bench -- [--cases 40] [--seed 11]

#[path = "common.rs"]
mod common;

use std::time::Instant;

use clap::Parser;
use common::median;
use kinatlas::convexity::hull::{extreme_naive, extreme_quickhull};
use kinatlas::convexity::separation::MAX_LEVELS;
use kinatlas::convexity::{
    separation, ImageMotion, ImagePoint, ImageSpace, SeparationOptions, Stop,
};
use kinatlas::kinematics::motion::BSplineMotion;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::Pose;

fn random_controls(rng: &mut SplitMix64, n: usize, periodic: bool) -> Vec<Pose> {
    (0..n)
        .map(|i| {
            let (x, y) = if periodic {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                (
                    3.0 * a.cos() + rng.range(-0.8, 0.8),
                    2.0 * a.sin() + rng.range(-0.8, 0.8),
                )
            } else {
                (1.5 * i as f64 + rng.range(-1.0, 1.0), rng.range(-2.0, 2.0))
            };
            Pose::new(
                x,
                y,
                0.35 * i as f64 * if periodic { 0.0 } else { 1.0 } + rng.range(-0.5, 0.5),
            )
        })
        .collect()
}

/// The best of `n` evenly spaced poses refined by golden-section search in its bracket.
fn truth(motion: &ImageMotion, p: &ImagePoint, n: usize) -> f64 {
    let d = |t: f64| ImageSpace::distance(&motion.image(t), p);
    let ts = motion.parameters(n);
    let k = (0..ts.len())
        .min_by(|&a, &b| d(ts[a]).total_cmp(&d(ts[b])))
        .unwrap_or(0);
    let (mut a, mut b) = (ts[k.saturating_sub(1)], ts[(k + 1).min(ts.len() - 1)]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let (c, e) = (b - g * (b - a), a + g * (b - a));
        if d(c) < d(e) {
            b = e;
        } else {
            a = c;
        }
    }
    d(0.5 * (a + b)).min(d(ts[k]))
}

fn first_level(values: &[f64], truth: f64, tolerance: f64) -> Option<usize> {
    values
        .iter()
        .position(|v| (v - truth).abs() <= tolerance * truth)
}

/// Kinematic convexity benchmark (chapter 4): separations and hulls.
#[derive(Parser)]
struct Args {
    /// Cases per kind.
    #[arg(long, default_value_t = 40)]
    cases: usize,
    /// Seed of the cases.
    #[arg(long, default_value_t = 11)]
    seed: u64,
}

fn main() -> kinatlas::Result<()> {
    let Args { cases, seed } = Args::parse();
    let mut rng = SplitMix64::new(seed);

    println!("separation: {cases} seeded motions and obstacles");
    let (mut lower3, mut lower6, mut pose3, mut times, mut default_levels) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut worst_default = 0.0f64;
    for case in 0..cases {
        let kind = case % 3;
        let controls = match kind {
            0 => random_controls(&mut rng, 4 + case % 4, false),
            1 => random_controls(&mut rng, 6 + case % 5, false),
            _ => random_controls(&mut rng, 6 + case % 5, true),
        };
        let obstacle = Pose::new(
            rng.range(-3.0, 6.0),
            rng.range(-3.0, 3.0),
            rng.range(-1.5, 1.5),
        );
        // The characteristic length of the motion alone, as the task layer's default.
        let space = ImageSpace::for_poses(&controls);
        let motion = match kind {
            0 => ImageMotion::bezier(&controls, space)?,
            1 => ImageMotion::bspline(&BSplineMotion::open(&controls)?, space)?,
            _ => ImageMotion::bspline(&BSplineMotion::periodic(&controls)?, space)?,
        };
        let p = space.image(&obstacle);
        let best = truth(&motion, &p, 200_001);
        // Every level's estimate and nearest pose, from runs of increasing depth.
        let mut estimates = Vec::new();
        let mut poses = Vec::new();
        for levels in 0..=MAX_LEVELS.min(24) {
            let options = SeparationOptions {
                stop: Stop::Levels(levels),
                samples: 0,
                ..Default::default()
            };
            let found = separation(&motion, &obstacle, &options)?;
            estimates = found.levels.clone();
            poses.push(found.distance);
            if found.distance - found.levels[found.levels.len() - 1] <= 1e-9 * found.distance {
                break;
            }
        }
        let start = Instant::now();
        let found = separation(
            &motion,
            &obstacle,
            &SeparationOptions {
                samples: 0,
                ..Default::default()
            },
        )?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        default_levels.push((found.levels.len() - 1) as f64);
        worst_default = worst_default.max((found.distance - best).abs() / best);
        let at = |v: Option<usize>| v.map_or(f64::NAN, |l| l as f64);
        lower3.push(at(first_level(&estimates, best, 1e-3)));
        lower6.push(at(first_level(&estimates, best, 1e-6)));
        pose3.push(at(first_level(&poses, best, 1e-3)));
    }
    let summary = |name: &str, v: &[f64]| {
        let missing = v.iter().filter(|x| x.is_nan()).count();
        let mut found: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
        let max = found.iter().copied().fold(0.0, f64::max);
        println!(
            "  {name}: median {:.1}, max {max:.0} levels ({} of {} reached)",
            median(&mut found),
            found.len(),
            found.len() + missing
        );
    };
    summary("estimate within 1e-3 of the truth", &lower3);
    summary("estimate within 1e-6 of the truth", &lower6);
    summary("nearest pose within 1e-3 of the truth", &pose3);
    println!(
        "  default tolerance 1e-4: median {:.1} levels, worst relative error {worst_default:.1e}, median {:.3} ms, max {:.3} ms",
        median(&mut default_levels),
        median(&mut times.clone()),
        times.iter().copied().fold(0.0, f64::max)
    );

    println!("hull: naive (chapter 4.2) against quickhull");
    let space = ImageSpace::new(2.0)?;
    let random_set = |rng: &mut SplitMix64, n: usize| -> Vec<ImagePoint> {
        (0..n)
            .map(|_| {
                space.image(&Pose::new(
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                    rng.range(-1.5, 1.5),
                ))
            })
            .collect()
    };
    for (n, sets) in [(8, 200), (12, 200), (16, 100), (30, 10), (40, 3)] {
        let (mut agree, mut extreme, mut naive_ms, mut quick_ms) = (0, 0, 0.0, 0.0);
        for _ in 0..sets {
            let points = random_set(&mut rng, n);
            let start = Instant::now();
            let naive = extreme_naive(&points)?;
            naive_ms += start.elapsed().as_secs_f64() * 1e3;
            let start = Instant::now();
            let quick = extreme_quickhull(&points)?;
            quick_ms += start.elapsed().as_secs_f64() * 1e3;
            agree += usize::from(naive.extreme == quick.extreme);
            extreme += naive.extreme.len();
        }
        println!(
            "  {n:>3} displacements: {agree} of {sets} sets agree, {:.1} extreme on average; naive {:.3} ms, quickhull {:.3} ms per set",
            extreme as f64 / sets as f64,
            naive_ms / sets as f64,
            quick_ms / sets as f64
        );
    }
    for n in [1_000, 10_000, 100_000] {
        let points = random_set(&mut rng, n);
        let start = Instant::now();
        let quick = extreme_quickhull(&points)?;
        println!(
            "  {n:>6} displacements: quickhull {:.1} ms, {} extreme",
            start.elapsed().as_secs_f64() * 1e3,
            quick.extreme.len()
        );
    }
    Ok(())
}
