//! Six-bar path benchmark: seeded random Stephenson III linkages (a dyad from a four-bar's
//! coupler point to a third fixed pivot, the point traced on that dyad's link) and Watt I
//! linkages (a dyad joining a four-bar's coupler and rocker, the point on it), built in the
//! general linkage form, the crank turning fully round, degenerate and near-toggle members
//! rejected, traced with `Linkage::circuit`; moved by a random similarity; closed loops of
//! 100 points and 40% portions, noise-free; queried through the library API the path
//! command uses. Beside them the same kinds of path from random four-bars, and the
//! published path-synthesis targets of `--literature DIR` (four-bar-rs' test set): the best
//! fit per problem against the best published one.
//!
//! Each answer's fit is measured again on its own `linkage` where it has one (the README's
//! general form, re-simulated densely), else on the reported fit.
//!
//! cargo run --release --example sixbar_bench -- --library FILE [--cases 30] [--seed 34]
//!     [--literature ../shared/data/literature] [--quiet]

#[path = "common.rs"]
mod common;

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;
use common::{median, noisy_portion};
use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::linkage::Linkage;
use kinatlas::library::atlas::Atlas;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{query_path, PathQueryOptions, PathResult};
use kinatlas::shape::curve::{rms_radius, Curve};
use kinatlas::shape::distance::rms_distance;

/// Points per task.
const POINTS: usize = 100;

/// Crank steps per turn of the traces.
const TRACE: usize = 2048;

/// The least transmission angle a generated linkage keeps at every dyad over its turn
/// (radians, 20°): nearer a toggle, a member is rejected as near-toggle.
const MIN_TRANSMISSION: f64 = 0.349;

/// Six-bar path benchmark (see the file's docs).
#[derive(Parser)]
struct Args {
    /// The library queried (e.g. the default preset's file).
    #[arg(long, value_name = "FILE")]
    library: PathBuf,
    /// Cases per family and kind.
    #[arg(long, default_value_t = 30)]
    cases: usize,
    /// Seed of the cases.
    #[arg(long, default_value_t = 34)]
    seed: u64,
    /// The folder of published targets (`*.closed.csv`, `*.partial.csv`); none without it.
    #[arg(long, value_name = "DIR")]
    literature: Option<PathBuf>,
    /// Print only the summary lines.
    #[arg(long)]
    quiet: bool,
}

/// The generated families.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Family {
    StephensonIII,
    WattI,
    FourBar,
}

impl Family {
    fn label(self) -> &'static str {
        match self {
            Family::StephensonIII => "stephenson-iii",
            Family::WattI => "watt-i",
            Family::FourBar => "four-bar",
        }
    }
}

fn xy(p: Point) -> [f64; 2] {
    [p.x, p.y]
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// A point at `r_from` from `from` and `r_to` from `to`, left of `from → to`.
fn meet(from: Point, to: Point, r_from: f64, r_to: f64) -> Option<Point> {
    let ab = to - from;
    let d2 = ab.norm_squared();
    let along = (d2 + r_from * r_from - r_to * r_to) / (2.0 * d2);
    let h2 = r_from * r_from / d2 - along * along;
    (d2 > 0.0 && h2 > 0.0)
        .then(|| from + ab * along + nalgebra::Vector2::new(-ab.y, ab.x) * h2.sqrt())
}

/// A length `10^U(-log k, log k)` of `unit`.
fn length(rng: &mut SplitMix64, unit: f64, k: f64) -> f64 {
    unit * k.powf(rng.range(-1.0, 1.0))
}

/// A random six-bar of `family` in the general form, at a random reference: a four-bar of
/// ground length 1 (common's generator, link ratios within 4) whose crank turns fully, then
/// the family's dyad and traced point. `None` when this draw does not assemble.
fn draw_six_bar(rng: &mut SplitMix64, family: Family) -> Option<Linkage> {
    let f = common::random_four_bar(rng, 4.0);
    let circuits = f.circuits(64);
    let c = circuits.iter().find(|c| c.full_rotation)?;
    let phi = rng.range(0.0, TAU);
    let four = Linkage::of_four_bar(&f, phi, c.branches[0])?;
    let j = |i: usize| pt(four.joints[i]);
    let (a0, b0, a, b, p) = (j(0), j(1), j(2), j(3), j(4));
    let mut joints: Vec<Point> = vec![a0, b0, a, b, p];
    let (fixed, dyads) = match family {
        Family::StephensonIII => {
            // The third pivot C about the four-bar, Q left or right of P → C.
            let c = Point::new(rng.range(-1.5, 2.5), rng.range(-2.0, 2.0));
            let reach = (c - p).norm();
            let (l_p, l_c) = (length(rng, reach, 2.0), length(rng, reach, 2.0));
            let q = if rng.uniform() < 0.5 {
                meet(p, c, l_p, l_c)?
            } else {
                meet(c, p, l_c, l_p)?
            };
            joints.extend([c, q]);
            (vec![0, 1, 5], vec![[3, 2, 1], [4, 2, 3], [6, 4, 5]])
        }
        Family::WattI => {
            // R on the rocker's link (the ternary B0 B R): B turned about B0 and scaled.
            let (turn, grow) = (rng.range(-1.2, 1.2), rng.range(0.5, 1.5));
            let arm = (b - b0) * grow;
            let r = b0
                + nalgebra::Vector2::new(
                    turn.cos() * arm.x - turn.sin() * arm.y,
                    turn.sin() * arm.x + turn.cos() * arm.y,
                );
            let reach = (r - p).norm();
            let (l_p, l_r) = (length(rng, reach, 2.0), length(rng, reach, 2.0));
            let q = if rng.uniform() < 0.5 {
                meet(p, r, l_p, l_r)?
            } else {
                meet(r, p, l_r, l_p)?
            };
            joints.extend([r, q]);
            (vec![0, 1], vec![[3, 2, 1], [4, 2, 3], [5, 1, 3], [6, 4, 5]])
        }
        Family::FourBar => return None,
    };
    // The traced point T on the last dyad's link P Q, in its frame.
    let q = joints[6];
    let e = (q - p) / (q - p).norm();
    let (u, v) = (rng.range(-0.5, 1.5), rng.range(-1.0, 1.0));
    let t = p + (q - p) * u + nalgebra::Vector2::new(-e.y, e.x) * (v * (q - p).norm());
    joints.push(t);
    let mut dyads = dyads;
    dyads.push([7, 4, 6]);
    Some(Linkage {
        joints: joints.into_iter().map(xy).collect(),
        fixed,
        crank: [0, 2],
        dyads,
        point: 7,
    })
}

/// The least sine of any dyad's angle at its new joint over the trace (1 at right angles,
/// 0 at a toggle).
fn least_transmission(l: &Linkage, positions: &[Vec<Point>]) -> f64 {
    positions
        .iter()
        .flat_map(|at| {
            l.dyads.iter().map(move |&[n, a, b]| {
                let (u, w) = (at[a] - at[n], at[b] - at[n]);
                (u.perp(&w) / (u.norm() * w.norm())).abs()
            })
        })
        .fold(1.0, f64::min)
}

/// A generated six-bar's traced loop: the crank turns fully round without a toggle, every
/// dyad keeps [`MIN_TRANSMISSION`], and the path is not degenerate (its RMS radius at
/// least 5% of the linkage's size, no two joints closer than 1% of it).
fn six_bar_loop(rng: &mut SplitMix64, family: Family) -> (Linkage, Vec<Point>) {
    loop {
        let Some(l) = draw_six_bar(rng, family) else {
            continue;
        };
        if l.validate().is_err() {
            continue;
        }
        let Some(trace) = l.circuit(TRACE) else {
            continue;
        };
        if !trace.full_rotation || least_transmission(&l, &trace.positions) < MIN_TRANSMISSION.sin()
        {
            continue;
        }
        let size = l
            .joints
            .iter()
            .map(|a| (pt(*a) - pt(l.joints[0])).norm())
            .fold(0.0, f64::max);
        let apart = (0..l.joints.len())
            .flat_map(|i| (0..i).map(move |j| (i, j)))
            .map(|(i, j)| (pt(l.joints[i]) - pt(l.joints[j])).norm())
            .fold(f64::INFINITY, f64::min);
        let path = trace.points(l.point);
        if rms_radius(&path) < 0.05 * size || apart < 0.01 * size {
            continue;
        }
        return (l, path);
    }
}

/// `fraction` of a traced loop (the whole loop when 1, evenly spaced by arc length from a
/// random start), moved by a random similarity, as the four-bar benchmarks draw them.
fn task_of(rng: &mut SplitMix64, path: &[Point], fraction: f64) -> Option<Vec<Point>> {
    let curve = Curve::closed(path.to_vec()).ok()?;
    let start = rng.uniform();
    let points: Vec<Point> = if fraction >= 1.0 {
        let shifted = curve
            .portion(start, 0.999_999, TRACE)
            .ok()?
            .points()
            .to_vec();
        Curve::closed(shifted)
            .ok()?
            .resample(POINTS)
            .ok()?
            .points()
            .to_vec()
    } else {
        curve
            .portion(start, fraction, POINTS)
            .ok()?
            .points()
            .to_vec()
    };
    let (scale, angle) = (10f64.powf(rng.range(-1.0, 1.0)), rng.range(0.0, TAU));
    let (tx, ty) = (rng.range(-10.0, 10.0), rng.range(-10.0, 10.0));
    Some(
        points
            .iter()
            .map(|p| {
                Point::new(
                    scale * (angle.cos() * p.x - angle.sin() * p.y) + tx,
                    scale * (angle.sin() * p.x + angle.cos() * p.y) + ty,
                )
            })
            .collect(),
    )
}

/// The top answer's fit: re-simulated from its `linkage` when it has one (dense circuit
/// through the reference, point-to-polyline RMS over the task's RMS radius), else as
/// reported. With its type name and whether it came from the linkage.
fn top_fit(points: &[Point], top: Option<&PathResult>) -> anyhow::Result<(f64, String, bool)> {
    let Some(top) = top else {
        return Ok((f64::INFINITY, "none".into(), false));
    };
    let doc = serde_json::to_value(&top.mechanism)?;
    let kind = doc["type"].as_str().unwrap_or("?").to_string();
    if let Some(l) = doc.get("linkage") {
        let l: Linkage = serde_json::from_value(l.clone())?;
        if let Some(trace) = l.circuit(1 << 14) {
            let curve = trace.points(l.point);
            return Ok((
                rms_distance(points, &curve, true) / rms_radius(points),
                kind,
                true,
            ));
        }
    }
    Ok((top.fit_error, kind, false))
}

/// The published targets and their best published SSE (the folder's README).
const PUBLISHED: [(&str, f64); 9] = [
    ("mcgarva", 103.49),
    ("mkh1", 4.9606e-3),
    ("mkh2", 1.4944e-4),
    ("mkh3", 3.873e-2),
    ("ullah", 0.9748),
    ("yu1", 3.430),
    ("yu2", 18.63),
    ("wu3", 227.9),
    ("triangle", f64::NAN),
];

fn literature(atlas: &Atlas, dir: &Path) -> anyhow::Result<()> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    if files.is_empty() {
        anyhow::bail!("--literature {}: no .csv targets there", dir.display());
    }
    println!("literature (best fit, % of the path's RMS radius; SSE = sum of squared distances):");
    for file in files {
        let name = file
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        let problem = name.split('.').next().unwrap_or_default();
        let closed = name.contains(".closed.");
        let points = kinatlas::input::read_path(&file)?;
        let options = PathQueryOptions {
            closed: Some(closed),
            ..PathQueryOptions::default()
        };
        let report = query_path(atlas, &points, &options)?;
        let (fit, kind, _) = top_fit(&points, report.results.first())?;
        let sse = (fit * rms_radius(&points)).powi(2) * points.len() as f64;
        let published = PUBLISHED
            .iter()
            .find(|(p, _)| *p == problem)
            .map_or(f64::NAN, |(_, v)| *v);
        println!(
            "  {problem:<9} {:>3} points: top {kind:<10} fit {:>7.3}%, SSE {sse:>10.4e} (best published {published:.4e})",
            points.len(),
            100.0 * fit
        );
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let Args {
        library,
        cases,
        seed,
        literature: targets,
        quiet,
    } = Args::parse();
    let t = Instant::now();
    let atlas = Atlas::open(&library)?;
    atlas.load_indexes()?;
    println!(
        "library   {} entries, loaded in {:.2} s",
        atlas.info().entries,
        t.elapsed().as_secs_f64()
    );
    for (s, family) in [Family::StephensonIII, Family::WattI, Family::FourBar]
        .into_iter()
        .enumerate()
    {
        for (kind, fraction) in [("closed", 1.0), ("open40", 0.4)] {
            // Each family and kind its own stream: its cases do not depend on the others.
            let mut rng = SplitMix64::stream(seed, 2 * s as u64 + u64::from(fraction < 1.0));
            let (mut fits, mut times, mut six_bars) = (Vec::new(), Vec::new(), 0);
            for case in 0..cases {
                let points = match family {
                    Family::FourBar => noisy_portion(&mut rng, fraction, 0.0),
                    _ => loop {
                        let (_, path) = six_bar_loop(&mut rng, family);
                        if let Some(points) = task_of(&mut rng, &path, fraction) {
                            break points;
                        }
                    },
                };
                let options = PathQueryOptions {
                    closed: Some(fraction >= 1.0),
                    ..PathQueryOptions::default()
                };
                let t = Instant::now();
                let report = query_path(&atlas, &points, &options)?;
                let ms = t.elapsed().as_secs_f64() * 1e3;
                let (fit, top, from_linkage) = top_fit(&points, report.results.first())?;
                six_bars += usize::from(
                    top.starts_with("six-bar")
                        || top.contains("stephenson")
                        || top.contains("watt"),
                );
                if !quiet {
                    println!(
                        "  {:<14} {kind:<6} case {case:>3}: top {top:<12} fit {:>7.3}%{} {ms:>7.1} ms",
                        family.label(),
                        100.0 * fit,
                        if from_linkage { " (from its linkage)" } else { "" }
                    );
                }
                fits.push(fit);
                times.push(ms);
            }
            let within = fits.iter().filter(|f| **f <= 0.01).count();
            println!(
                "{:<14} {kind:<6} median fit {:.3}%, within 1%: {within}/{cases} ({:.0}%), six-bar answers {six_bars}/{cases}, median query {:.1} ms",
                family.label(),
                100.0 * median(&mut fits),
                100.0 * within as f64 / cases.max(1) as f64,
                median(&mut times)
            );
        }
    }
    if let Some(dir) = targets {
        literature(&atlas, &dir)?;
    }
    Ok(())
}
