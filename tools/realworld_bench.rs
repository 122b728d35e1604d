//! Real-world motion tasks (issue 15): few precision poses, noisy poses, partial cycles.
//! Seeded; every answer is read back from its JSON document and re-simulated here, by code
//! independent of the query, and the rate at which the top result is right is printed per
//! task kind:
//!
//! - **5 poses** of random crank-rockers (crank angles increasing, 40°–330° in all): right
//!   when the top result is a four-bar or slider-crank whose joints reach every pose (each
//!   pin at its link length from its pivot and from the other pin, error ≤ 1e-6 of the
//!   motion size), whose input (either link) turns one way through the poses in order on
//!   one branch, and no undetermined result ranks above a determined one;
//! - **4 poses**: right when both generating pivots lie within 0.5% of the motion size of
//!   the reported centre-point curve (and every reported sample is re-checked: its four
//!   positions at one distance from its centre);
//! - **100 poses with 0.3% noise** (four-bar, slider-crank, elliptical trammel; Gaussian
//!   noise of 0.3% of the motion size on each origin coordinate and 0.003 rad on each
//!   angle): right when the top is the generating type with its pivots (guides) within 3%
//!   of the motion size;
//! - **40% of a cycle** (100 poses, open): right when the top is the generating type, its
//!   error at most 1e-6 and its pivots within 0.5%;
//! - **design bounds** on noisy coupler paths (closed, and 40% open; random link-ratio,
//!   transmission, Grashof and pivot-box bounds, four-bars only): right when every result
//!   is within every bound, recomputed here from its JSON — links from the pivots, the
//!   Grashof class from `s + l` against `p + q`, the transmission angle at the circuit
//!   position nearest each task point;
//! - **sparse paths** (`--rows sparse`): 15 (`--sparse-points`) unevenly spaced points of a
//!   random four-bar's coupler loop, and of 20% of a loop, at sorted uniform random
//!   arc-length fractions, with 0.2% noise: right when the top result's fit, re-simulated
//!   from its JSON, is at most 1.5 times the fit of the generating four-bar itself to the
//!   same noisy points, measured the same way (RMS distance to the traced curve, both
//!   assembly branches, over the points' RMS radius).
//! - **types** (`--rows types`, `--type-cases` per row): motions of every type — four-bar,
//!   slider-crank, trammel, geared 2R, six-bar, inverted slider-crank — at noise 0, 0.1%,
//!   0.3%, 0.5% and 40% open portions: right when the top result is the generating type
//!   (noise-free: exact), cases the Cramér–Rao bound cannot decide counted apart (see
//!   `realworld_types.rs`).
//! - **path-types** (`--rows path-types`): noisy paths (0.1%, 0.3%) of a four-bar's coupler
//!   point, an ellipse (a trammel's point), a conic generator's hyperbola or parabola arc, a
//!   slider's segment and a slider-crank's coupler point: right when the top path result is
//!   of the source's type and fits as well as the generating curve (`realworld_types.rs`).
//!
//! cargo run --release --example realworld_bench -- --library FILE [--cases 20] [--seed 15]
//!     [--grid 100] [--rows 5,4,noise,partial,bounds,sparse,types,path-types] [--sparse-points 15]
//!     [--type-cases 2] [--types four-bar,six-bar,...] [--type-tasks 0,0.1,0.3,0.5,open]

#[path = "common.rs"]
mod common;
#[path = "cramer_rao.rs"]
mod cramer_rao;
#[path = "realworld_types.rs"]
mod realworld_types;
#[path = "resimulate.rs"]
mod resimulate;

use std::f64::consts::TAU;
use std::time::Instant;

use clap::Parser;
use common::{
    cross, cycle, four_bar_motion, median, noisy, noisy_path, random_four_bar, slider_crank_motion,
    trammel_motion, unit, MotionBenchArgs, Truth,
};
use cramer_rao::{form_spread, point_spread, Distance, Model};
use kinatlas::identify::motion_scale;
use kinatlas::kinematics::geom::{Point, Pose};
use kinatlas::kinematics::motion::{angle_difference, Motion};
use kinatlas::library::atlas::Atlas;
use kinatlas::library::mechanism::Mechanism;
use kinatlas::mechanism::bounds::DesignBounds;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{query_motion, query_path, MotionQueryOptions, PathQueryOptions};
use nalgebra::Vector2;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use resimulate::resimulated_fit;
use serde_json::Value;

fn xy(v: &Value) -> Option<Point> {
    Some(Point::new(v[0].as_f64()?, v[1].as_f64()?))
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// The largest distance between the reported and the generating pivots (guides), from the
/// mechanism's JSON, over the motion size `scale` (a slider direction off by δ counts as
/// δ · scale); infinite for another type.
fn pivot_distance(truth: &Truth, m: &Value, scale: f64) -> f64 {
    let d = || -> Option<f64> {
        Some(match (truth, m["type"].as_str()?) {
            (Truth::FourBar { pivots: [a, b], .. }, "four-bar") => {
                let (c, d) = (xy(&m["ground"][0])?, xy(&m["ground"][1])?);
                let same = (a - c).norm().max((b - d).norm());
                let swapped = (a - d).norm().max((b - c).norm());
                same.min(swapped)
            }
            (Truth::SliderCrank { pivot, line, .. }, "slider-crank") => {
                let dir = xy(&m["slider_direction"])?.coords.normalize();
                let parallel = cross(dir, line.1).abs() * scale;
                let offset = cross(xy(&m["slider_point"])? - line.0, line.1).abs();
                (xy(&m["crank_pivot"])? - pivot)
                    .norm()
                    .max(parallel)
                    .max(offset)
            }
            (Truth::Trammel { center }, "elliptical-trammel") => {
                let (a, b) = (xy(&m["slider_points"][0])?, xy(&m["slider_points"][1])?);
                let (u, v) = (
                    xy(&m["slider_directions"][0])?.coords,
                    xy(&m["slider_directions"][1])?.coords,
                );
                let s = cross(b - a, v) / cross(u, v);
                (a + u * s - center).norm()
            }
            _ => return None,
        })
    };
    d().unwrap_or(f64::INFINITY) / scale
}

/// The largest spread of a bound's covariance, in the task's units.
type Spread = Box<dyn Fn(&DMatrix<f64>) -> f64>;

/// The rate at which an efficient unbiased estimate from the poses of `clean` with the
/// noise `noisy` adds at `level` would put the generating pivots (guides) within
/// `tolerance` of the motion size, as `pivot_distance` measures it: the Gaussian of the
/// Cramér–Rao bound, sampled; and the bound's largest spread of a pivot (or of the slider
/// line's offset at the slider point, or its direction times the motion size), over the
/// motion size. `None` for a trammel, or where the information is singular.
fn attainable(
    truth: &Truth,
    clean: &Motion,
    level: f64,
    tolerance: f64,
    rng: &mut SplitMix64,
) -> Option<(f64, f64)> {
    let s = motion_scale(clean);
    let poses = clean.poses();
    let (model, x, distance, spread): (Model, Vec<f64>, Distance, Spread) = match *truth {
        Truth::FourBar { .. } => {
            let x = truth.model_dimensions(&poses[0])?;
            let distance = |x: &[f64], y: &[f64]| {
                let d = |i: usize| (x[i] - y[i]).hypot(x[i + 1] - y[i + 1]);
                d(0).max(d(2))
            };
            let spread = |c: &DMatrix<f64>| point_spread(c, 0).max(point_spread(c, 2));
            (Model::FourBar, x, Box::new(distance), Box::new(spread))
        }
        Truth::SliderCrank { pins: [_, pb], .. } => {
            let x = truth.model_dimensions(&poses[0])?;
            // The reported slider point is the slider pin's centroid on the line.
            let centroid = poses
                .iter()
                .fold(Vector2::zeros(), |c, p| c + p.apply(pb).coords)
                / poses.len() as f64;
            let distance = move |x: &[f64], y: &[f64]| {
                let (n, m) = (unit(x[3]), unit(y[3]));
                let on = centroid + m * (y[4] - m.dot(&centroid));
                let offset = (n.dot(&on) - x[4]).abs();
                let parallel = cross(n, m).abs() * s;
                (x[0] - y[0]).hypot(x[1] - y[1]).max(parallel).max(offset)
            };
            // The offset at the centroid `c` moves by `δh − δγ n'(γ)·c`.
            let mut w = DVector::zeros(9);
            w[3] = -Vector2::new(-x[3].sin(), x[3].cos()).dot(&centroid);
            w[4] = 1.0;
            let spread = move |c: &DMatrix<f64>| {
                point_spread(c, 0)
                    .max(form_spread(c, &w))
                    .max(c[(3, 3)].sqrt() * s)
            };
            (Model::SliderCrank, x, Box::new(distance), Box::new(spread))
        }
        Truth::Trammel { .. } => return None,
    };
    let inputs: Vec<(f64, f64)> = poses.iter().map(|p| model.input(&x, p)).collect();
    // The model must take the generating poses at their inputs.
    for (pose, &(phi, sign)) in poses.iter().zip(&inputs) {
        let at = model
            .pose(&x, phi, sign)
            .expect("the generating mechanism closes");
        let miss =
            (at.x - pose.x).hypot(at.y - pose.y) / s + angle_difference(at.theta, pose.theta).abs();
        assert!(
            miss < 1e-9,
            "the bound's model misses a generating pose by {miss:e}"
        );
    }
    let cov = model.covariance(&x, &inputs, level * s, level)?;
    Some((
        model.attainable(&x, &cov, tolerance * s, 4000, rng, &*distance),
        spread(&cov) / s,
    ))
}

/// A result's reported largest spread (`spread`) over the motion size `scale`, as
/// `attainable` measures the bound's.
fn reported_spread(result: &Value, scale: f64) -> Option<f64> {
    let spread = &result["spread"];
    if let Some(ground) = spread["ground"].as_array() {
        return Some(ground.iter().filter_map(num).fold(0.0, f64::max) / scale);
    }
    let length = num(&spread["crank_pivot"])?.max(num(&spread["slider_point"])?);
    Some((length / scale).max(num(&spread["slider_direction"])?))
}

/// The pins' fixed curves from a result's constraints: body point, and a circle
/// (centre, radius) or a line (point, unit direction).
enum Guide {
    Circle(Point, f64),
    Line(Point, Vector2<f64>),
}

fn guides(result: &Value) -> Option<[(Point, Guide); 2]> {
    let one = |c: &Value| -> Option<(Point, Guide)> {
        let body = xy(&c["body_point"])?;
        Some(match c["family"].as_str()? {
            "circle" | "arc" => (body, Guide::Circle(xy(&c["center"])?, num(&c["radius"])?)),
            "line" => (
                body,
                Guide::Line(xy(&c["point"])?, xy(&c["direction"])?.coords.normalize()),
            ),
            _ => return None,
        })
    };
    Some([
        one(&result["constraints"][0])?,
        one(&result["constraints"][1])?,
    ])
}

/// Re-simulation of a four-bar or slider-crank from its JSON through every pose: the
/// largest, over the poses, of each pin's distance from its guide and the change of the
/// pins' distance, over the motion size.
fn through_every_pose(poses: &[Pose], result: &Value, scale: f64) -> f64 {
    let Some([(bp, gp), (bq, gq)]) = guides(result) else {
        return f64::INFINITY;
    };
    let off = |g: &Guide, x: Point| match g {
        Guide::Circle(c, r) => ((x - c).norm() - r).abs(),
        Guide::Line(a, d) => cross(x - a, *d).abs(),
    };
    let coupler = num(&result["mechanism"]["coupler"]).unwrap_or(f64::NAN);
    poses
        .iter()
        .map(|pose| {
            let (p, q) = (pose.apply(bp), pose.apply(bq));
            off(&gp, p)
                .max(off(&gq, q))
                .max(((p - q).norm() - coupler).abs())
        })
        .fold(0.0, f64::max)
        / scale
}

/// Whether some input (either pin's link, for a circle guide) turning one way takes the
/// mechanism from pose to pose in order, the other pin tracked continuously on one branch
/// (steps of 0.25°): the independent order and branch check.
fn in_order(poses: &[Pose], result: &Value) -> bool {
    let Some([a, b]) = guides(result) else {
        return false;
    };
    [(&a, &b), (&b, &a)].iter().any(|(driver, follower)| {
        let (bp, Guide::Circle(c, r)) = driver else {
            return false;
        };
        let (bq, guide) = follower;
        let len = (bq - bp).norm();
        let places = |p: Point| -> Option<[Point; 2]> {
            match guide {
                Guide::Circle(c2, r2) => {
                    let d = (c2 - p).norm();
                    let x = (d * d + len * len - r2 * r2) / (2.0 * d);
                    let h2 = len * len - x * x;
                    (h2 >= 0.0 && d > 0.0).then(|| {
                        let u = (c2 - p) / d;
                        let w = Vector2::new(-u.y, u.x) * h2.sqrt();
                        [p + u * x + w, p + u * x - w]
                    })
                }
                Guide::Line(a, dir) => {
                    let foot = a + dir * (p - a).dot(dir);
                    let o = (p - foot).norm();
                    (o <= len).then(|| {
                        let h = (len * len - o * o).sqrt();
                        [foot + dir * h, foot - dir * h]
                    })
                }
            }
        };
        let angle = |pose: &Pose| {
            let p = pose.apply(*bp);
            (p.y - c.y).atan2(p.x - c.x)
        };
        let at = |phi: f64| c + Vector2::new(phi.cos(), phi.sin()) * *r;
        [1.0, -1.0].iter().any(|&sense| {
            let mut q = poses[0].apply(*bq);
            let mut phi = angle(&poses[0]);
            for pose in &poses[1..] {
                let target = angle(pose);
                let mut delta = (sense * (target - phi)).rem_euclid(TAU);
                if delta > TAU - 1e-9 {
                    delta = 0.0;
                }
                let steps = (delta / 0.25f64.to_radians()).ceil().max(1.0) as usize;
                for k in 1..=steps {
                    let Some(two) = places(at(phi + sense * delta * k as f64 / steps as f64))
                    else {
                        return false;
                    };
                    q = if (two[0] - q).norm() <= (two[1] - q).norm() {
                        two[0]
                    } else {
                        two[1]
                    };
                }
                phi = target;
                if (q - pose.apply(*bq)).norm() > 1e-6 * len {
                    return false;
                }
            }
            true
        })
    })
}

/// Distance from `x` to the polylines `lines`.
fn to_polylines(x: Point, lines: &[Vec<Point>]) -> f64 {
    let mut best = f64::INFINITY;
    for line in lines {
        for w in line.windows(2) {
            let (a, b) = (w[0], w[1]);
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((x - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            best = best.min((x - (a + ab * t)).norm());
        }
    }
    best
}

struct Row {
    label: String,
    cases: usize,
    right: usize,
    times: Vec<f64>,
    failures: Vec<String>,
    /// Per case, the rate an efficient unbiased estimate would be right at (noisy rows).
    attainable: Vec<f64>,
    /// Per case of a top result of the generating type: its reported largest spread over
    /// the bound's at the generator, and its pivot distance over its reported spread.
    spreads: Vec<(f64, f64)>,
}

impl Row {
    fn new(label: &str) -> Row {
        Row {
            label: label.into(),
            cases: 0,
            right: 0,
            times: Vec::new(),
            failures: Vec::new(),
            attainable: Vec::new(),
            spreads: Vec::new(),
        }
    }
}

/// Real-world motion tasks: few precision poses, noisy poses, partial cycles.
#[derive(Parser)]
struct Args {
    #[command(flatten)]
    common: MotionBenchArgs,
    /// Seed of the cases.
    #[arg(long, default_value_t = 15)]
    seed: u64,
    /// Points of each sparse path.
    #[arg(long, default_value_t = 15)]
    sparse_points: usize,
    /// The rows to run, comma separated.
    #[arg(long, default_value = "5,4,noise,partial,bounds,sparse")]
    rows: String,
    /// Cases per type row (each type at each noise level and its open portion).
    #[arg(long, default_value_t = 2)]
    type_cases: usize,
    /// Only these generating types in the type rows (comma separated; default all).
    #[arg(long, value_delimiter = ',')]
    types: Vec<String>,
    /// Only these tasks in the type rows: noise levels in percent (0, 0.1, 0.3, 0.5) and
    /// `open` (comma separated; default all).
    #[arg(long, value_delimiter = ',')]
    type_tasks: Vec<String>,
}

/// With `REALWORLD_DUMP=DIR`, the motion written to `DIR/NAME.csv` (`x,y,theta`, radians)
/// for a look with the command line; the file when it was.
fn dump(motion: &Motion, name: &str) -> std::io::Result<Option<std::path::PathBuf>> {
    let Some(dir) = std::env::var_os("REALWORLD_DUMP") else {
        return Ok(None);
    };
    // `{}` writes the shortest text that reads back as the same number: the replay's poses
    // are the benchmark's bit for bit.
    let mut csv = String::from("x,y,theta\n");
    for p in motion.poses() {
        csv += &format!("{},{},{}\n", p.x, p.y, p.theta);
    }
    let file = std::path::Path::new(&dir).join(format!("{name}.csv"));
    std::fs::write(&file, csv)?;
    Ok(Some(file))
}

fn main() -> anyhow::Result<()> {
    let Args {
        common:
            MotionBenchArgs {
                library: file,
                cases,
                grid,
            },
        seed,
        sparse_points,
        rows: rows_wanted,
        type_cases,
        types: only_types,
        type_tasks,
    } = Args::parse();
    let wanted: Vec<&str> = rows_wanted.split(',').collect();
    let options = MotionQueryOptions {
        grid,
        ..MotionQueryOptions::default()
    };
    let atlas = Atlas::open(&file)?;
    atlas.load_indexes()?;
    println!(
        "library {} entries; {cases} cases per row, seed {seed}, grid {grid}\n",
        atlas.info().entries
    );
    let query = |motion: &Motion| -> anyhow::Result<(Value, f64)> {
        let t = Instant::now();
        let report = query_motion(&atlas, motion, &options)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        Ok((serde_json::to_value(&report)?, ms))
    };
    let mut rows: Vec<Row> = Vec::new();

    if wanted.contains(&"5") {
        let mut rng = SplitMix64::new(seed);
        let mut row = Row::new("5 poses of random four-bars");
        // Five increasing crank angles spread over 40°–330°.
        let angles = |rng: &mut SplitMix64| {
            let start = rng.range(0.0, TAU);
            let spread = rng.range(40f64.to_radians(), 330f64.to_radians());
            let mut t: Vec<f64> = (0..3).map(|_| rng.uniform()).collect();
            t.sort_by(f64::total_cmp);
            let mut out = vec![start];
            out.extend(t.iter().map(|u| start + spread * (0.1 + 0.8 * u)));
            out.push(start + spread);
            out
        };
        for case in 0..cases {
            let (motion, truth) = four_bar_motion(&mut rng, &angles, false);
            let (json, ms) = query(&motion)?;
            row.times.push(ms);
            row.cases += 1;
            let scale = motion_scale(&motion);
            let results = json["results"].as_array().cloned().unwrap_or_default();
            let undetermined = |r: &Value| r["undetermined"].as_bool().unwrap_or(false);
            let ordered = results
                .windows(2)
                .all(|w| !undetermined(&w[0]) || undetermined(&w[1]));
            let Some(top) = results.first() else {
                row.failures.push(format!("case {case}: no result"));
                continue;
            };
            let kind = top["type"].as_str().unwrap_or("");
            let through = through_every_pose(motion.poses(), top, scale);
            let order = in_order(motion.poses(), top);
            let ok = matches!(kind, "four-bar" | "slider-crank")
                && !undetermined(top)
                && ordered
                && through <= 1e-6
                && order;
            if ok {
                row.right += 1;
            } else {
                row.failures.push(format!(
                    "case {case}: top {kind}, through every pose {through:.1e}, in order {order}, \
                     undetermined ranked first {}; {} Burmester points; generating pivot \
                     distance {:.2e}",
                    !ordered || undetermined(top),
                    json["burmester"]["points"]
                        .as_array()
                        .map_or(0, |p| p.len()),
                    pivot_distance(&truth, &top["mechanism"], scale)
                ));
                if std::env::var_os("REALWORLD_DEBUG").is_some() {
                    println!("{:?}\n{}", motion.poses(), serde_json::to_string(top)?);
                }
            }
        }
        rows.push(row);
    }

    if wanted.contains(&"4") {
        let mut rng = SplitMix64::new(seed + 1);
        let mut row = Row::new("4 poses: pivots on the centre-point curve");
        let angles = |rng: &mut SplitMix64| {
            let start = rng.range(0.0, TAU);
            let spread = rng.range(40f64.to_radians(), 330f64.to_radians());
            let (a, b) = (rng.uniform(), rng.uniform());
            let (a, b) = (a.min(b), a.max(b));
            vec![
                start,
                start + spread * (0.1 + 0.8 * a),
                start + spread * (0.1 + 0.8 * b),
                start + spread,
            ]
        };
        let (mut bad_samples, mut samples) = (0usize, 0usize);
        for case in 0..cases {
            let (motion, truth) = four_bar_motion(&mut rng, &angles, false);
            let (json, ms) = query(&motion)?;
            row.times.push(ms);
            row.cases += 1;
            let scale = motion_scale(&motion);
            let branches = json["burmester"]["center_point_curve"]
                .as_array()
                .cloned()
                .unwrap_or_default();
            let mut lines: Vec<Vec<Point>> = Vec::new();
            for b in &branches {
                let centers: Vec<Point> = b["centers"]
                    .as_array()
                    .map(|v| v.iter().filter_map(xy).collect())
                    .unwrap_or_default();
                let circle_points: Vec<Point> = b["circle_points"]
                    .as_array()
                    .map(|v| v.iter().filter_map(xy).collect())
                    .unwrap_or_default();
                // Re-check every tenth sample: four positions at one distance from the centre.
                for (p, c) in circle_points.iter().zip(&centers).step_by(10) {
                    let d: Vec<f64> = motion
                        .poses()
                        .iter()
                        .map(|pose| (pose.apply(*p) - c).norm())
                        .collect();
                    let (lo, hi) = d
                        .iter()
                        .fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(*x), h.max(*x)));
                    samples += 1;
                    if hi - lo > 1e-6 * hi.max(scale) {
                        bad_samples += 1;
                    }
                }
                lines.push(centers);
            }
            let Truth::FourBar { pivots, .. } = truth else {
                unreachable!()
            };
            let worst = pivots
                .iter()
                .map(|p| to_polylines(*p, &lines) / scale)
                .fold(0.0, f64::max);
            if worst <= 0.005 {
                row.right += 1;
            } else {
                row.failures.push(format!(
                    "case {case}: a generating pivot is {:.3}% of the motion size off the curve \
                     ({} branches)",
                    100.0 * worst,
                    lines.len()
                ));
                if std::env::var_os("REALWORLD_DEBUG").is_some() {
                    println!(
                        "{:?}\npivots {pivots:?} fixed region {}",
                        motion.poses(),
                        json["burmester"]["fixed_region"]
                    );
                }
            }
        }
        row.failures.push(format!(
            "(re-checked samples: {samples}, of which {bad_samples} not circle points to 1e-6)"
        ));
        rows.push(row);
    }

    if wanted.contains(&"noise") {
        let mut rng = SplitMix64::new(seed + 2);
        let mut draws = SplitMix64::new(seed + 12);
        for kind in ["four-bar", "slider-crank", "elliptical-trammel"] {
            let mut row = Row::new(&format!("100 poses, 0.3% noise: {kind}"));
            for case in 0..cases {
                let full = cycle(100, 1.0, 0.0);
                let (clean, truth) = match kind {
                    "four-bar" => four_bar_motion(&mut rng, &|_| cycle(100, 1.0, 0.0), true),
                    "slider-crank" => slider_crank_motion(&mut rng, &full, true),
                    _ => trammel_motion(&mut rng, &full, true),
                };
                let motion = noisy(&mut rng, &clean, 0.003);
                let bound = attainable(&truth, &clean, 0.003, 0.03, &mut draws);
                row.attainable.extend(bound.map(|b| b.0));
                let (json, ms) = query(&motion)?;
                row.times.push(ms);
                row.cases += 1;
                let scale = motion_scale(&motion);
                let top = &json["results"][0];
                let d = pivot_distance(&truth, &top["mechanism"], scale);
                if let (Some(reported), Some((_, bound))) = (reported_spread(top, scale), bound) {
                    if top["type"] == truth.type_name() {
                        row.spreads.push((reported / bound, d / reported));
                    }
                }
                if top["type"] == truth.type_name() && d <= 0.03 {
                    row.right += 1;
                } else {
                    let own = json["results"]
                        .as_array()
                        .and_then(|r| r.iter().position(|x| x["type"] == truth.type_name()))
                        .map_or("absent".into(), |i| {
                            let r = &json["results"][i];
                            format!(
                                "rank {} errors {:.2e} {:.2e}",
                                i + 1,
                                num(&r["constraints"][0]["error"]).unwrap_or(f64::NAN),
                                num(&r["constraints"][1]["error"]).unwrap_or(f64::NAN)
                            )
                        });
                    if std::env::var_os("REALWORLD_DEBUG").is_some() {
                        for r in json["results"].as_array().into_iter().flatten() {
                            println!(
                                "    {} {} {} {} {:?} {}",
                                r["type"],
                                r["constraints"][0]["family"],
                                r["constraints"][0]["error"],
                                r["constraints"][1]["error"],
                                r["defects"],
                                r["verification"]
                            );
                        }
                    }
                    row.failures.push(format!(
                        "case {case}: top {} ({} + {}) error {:.2e}, pivots {:.2}%; {kind} {own}; \
                         attainable {}",
                        top["type"],
                        top["constraints"][0]["family"],
                        top["constraints"][1]["family"],
                        num(&top["error"]).unwrap_or(f64::NAN),
                        100.0 * d,
                        bound.map_or("-".into(), |b| format!("{:.0}%", 100.0 * b.0))
                    ));
                }
            }
            rows.push(row);
        }
    }

    if wanted.contains(&"partial") {
        let mut rng = SplitMix64::new(seed + 3);
        for kind in ["four-bar", "slider-crank", "elliptical-trammel"] {
            let mut row = Row::new(&format!("40% of a cycle: {kind}"));
            for case in 0..cases {
                let start = rng.range(0.0, TAU);
                let part = cycle(100, 0.4, start);
                let (motion, truth) = match kind {
                    "four-bar" => {
                        four_bar_motion(&mut rng, &|r| cycle(100, 0.4, r.range(0.0, TAU)), false)
                    }
                    "slider-crank" => slider_crank_motion(&mut rng, &part, false),
                    _ => trammel_motion(&mut rng, &part, false),
                };
                let (json, ms) = query(&motion)?;
                row.times.push(ms);
                row.cases += 1;
                let scale = motion_scale(&motion);
                let top = &json["results"][0];
                let d = pivot_distance(&truth, &top["mechanism"], scale);
                let exact = through_every_pose(motion.poses(), top, scale);
                if top["type"] == truth.type_name() && exact <= 1e-6 && d <= 0.005 {
                    row.right += 1;
                } else {
                    row.failures.push(format!(
                        "case {case}: top {} ({} + {}) error {:.2e}, re-simulated {:.1e}, pivots {:.2}%",
                        top["type"],
                        top["constraints"][0]["family"],
                        top["constraints"][1]["family"],
                        num(&top["error"]).unwrap_or(f64::NAN),
                        exact,
                        100.0 * d
                    ));
                    if dump(&motion, &format!("partial-{kind}-{case}"))?.is_some() {
                        if let Truth::FourBar { pivots, pins } = truth {
                            println!("case {case}: pivots {pivots:?}, pins {pins:?}");
                        }
                    }
                }
            }
            rows.push(row);
        }
    }

    let types = if wanted.contains(&"types") {
        realworld_types::types_rows(
            &atlas,
            &options,
            type_cases,
            seed + 20,
            &only_types,
            &type_tasks,
        )?
    } else {
        Vec::new()
    };
    let path_types = if wanted.contains(&"path-types") {
        realworld_types::path_type_rows(&atlas, type_cases, seed + 30)?
    } else {
        Vec::new()
    };

    if wanted.contains(&"bounds") {
        rows.push(bounds_row(&atlas, cases, seed + 9)?);
    }

    if wanted.contains(&"sparse") {
        rows.push(sparse_row(&atlas, cases, seed + 10, sparse_points, None)?);
        rows.push(sparse_row(
            &atlas,
            cases,
            seed + 11,
            sparse_points,
            Some(0.2),
        )?);
    }

    if !rows.is_empty() {
        print_rows(&rows);
    }
    if !types.is_empty() {
        let title = "motion: generating type, task";
        realworld_types::print_types(title, &types, realworld_types::MOTION_NOTE);
    }
    if !path_types.is_empty() {
        let title = "path: source, noise";
        realworld_types::print_types(title, &path_types, realworld_types::PATH_NOTE);
    }
    Ok(())
}

/// Prints the rows' table, the spreads' comparison and the failures.
fn print_rows(rows: &[Row]) {
    println!(
        "{:<46} {:>5} {:>7} {:>10} {:>9} {:>9}",
        "task kind", "cases", "right", "attainable", "med ms", "max ms"
    );
    for r in rows {
        let attainable = if r.attainable.is_empty() {
            "-".to_string()
        } else {
            let mean = r.attainable.iter().sum::<f64>() / r.attainable.len() as f64;
            format!("{:.0}%", 100.0 * mean)
        };
        println!(
            "{:<46} {:>5} {:>6.0}% {:>10} {:>9.0} {:>9.0}",
            r.label,
            r.cases,
            100.0 * r.right as f64 / r.cases.max(1) as f64,
            attainable,
            median(&mut r.times.clone()),
            r.times.iter().cloned().fold(0.0, f64::max)
        );
    }
    println!(
        "(target: >= 95% per row; 100% for portions of a loop. attainable: the mean rate an \
         efficient unbiased estimate would reach, by the Cramér–Rao bound)"
    );
    for r in rows.iter().filter(|r| !r.spreads.is_empty()) {
        let mut ratio: Vec<f64> = r.spreads.iter().map(|s| s.0).collect();
        let within = |k: f64| r.spreads.iter().filter(|s| s.1 <= k).count();
        println!(
            "{}: reported spread / the bound's at the generator: median {:.2}, {:.2}-{:.2}; \
             pivots within 1, 2, 3 reported spreads: {}, {}, {} of {}",
            r.label,
            median(&mut ratio),
            ratio.iter().cloned().fold(f64::INFINITY, f64::min),
            ratio.iter().cloned().fold(0.0, f64::max),
            within(1.0),
            within(2.0),
            within(3.0),
            r.spreads.len()
        );
    }
    for r in rows {
        if r.failures.is_empty() {
            continue;
        }
        println!("\n{}", r.label);
        r.failures.iter().for_each(|f| println!("  {f}"));
    }
}

/// Why a path result breaks `bounds`, recomputed from its JSON alone (empty when it does not).
fn broken_bounds(result: &Value, task: &[Point], bounds: &DesignBounds) -> Vec<String> {
    let Ok(m) = serde_json::from_value::<Mechanism>(result["mechanism"].clone()) else {
        return vec!["unreadable mechanism".into()];
    };
    let Mechanism::FourBar {
        linkage: l,
        circuit,
        ..
    } = m
    else {
        return vec![format!("type {}", m.type_name())];
    };
    let mut broken = Vec::new();
    let links = [
        (l.ground[1] - l.ground[0]).norm(),
        l.crank,
        l.coupler,
        l.rocker,
    ];
    let mut sorted = links;
    sorted.sort_by(f64::total_cmp);
    if let Some(k) = bounds.max_link_ratio {
        if sorted[3] / sorted[0] > k * (1.0 + 1e-9) {
            broken.push(format!("link ratio {:.3} > {k}", sorted[3] / sorted[0]));
        }
    }
    if !bounds.grashof.is_empty() {
        let (s, l_, p, q) = (sorted[0], sorted[3], sorted[1], sorted[2]);
        let grashof = s + l_ < p + q;
        let shortest = links.iter().position(|&x| x == s).unwrap_or(0);
        let class = match (grashof, shortest) {
            (false, _) => "triple-rocker",
            (true, 0) => "double-crank",
            (true, 1) => "crank-rocker",
            (true, 2) => "double-rocker",
            _ => "rocker-crank",
        };
        if !bounds.grashof.iter().any(|g| g == class) {
            broken.push(format!("class {class}"));
        }
    }
    if let Some([x0, y0, x1, y1]) = bounds.pivots_in {
        for p in l.ground {
            if p.x < x0 || p.x > x1 || p.y < y0 || p.y > y1 {
                broken.push(format!("pivot ({:.3}, {:.3}) outside", p.x, p.y));
            }
        }
    }
    if let Some(d) = bounds.min_transmission_deg {
        let Some(c) = l.circuit(circuit, 2048) else {
            return vec!["circuit does not assemble".into()];
        };
        for t in task {
            let i = (0..c.points.len())
                .min_by(|&i, &j| {
                    (c.points[i] - t)
                        .norm()
                        .total_cmp(&(c.points[j] - t).norm())
                })
                .unwrap_or(0);
            let Some(at) = l.position(c.input_angles[i], c.branches[i]) else {
                continue;
            };
            let (u, v) = (at.a - at.b, l.ground[1] - at.b);
            let mu = (u.dot(&v) / (u.norm() * v.norm()))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            if mu < d - 0.2 || mu > 180.0 - d + 0.2 {
                broken.push(format!("transmission {mu:.1} deg"));
                break;
            }
        }
    }
    broken
}

/// Noisy coupler paths under random design bounds: every result must be within them.
fn bounds_row(atlas: &Atlas, cases: usize, seed: u64) -> anyhow::Result<Row> {
    let mut rng = SplitMix64::new(seed);
    let mut row = Row::new("design bounds: every result within");
    let (mut answered, mut fits) = (0, Vec::new());
    for case in 0..cases {
        let closed = case % 2 == 0;
        let task = noisy_path(&mut rng, closed);
        let (mut lo, mut hi) = (
            Point::new(f64::MAX, f64::MAX),
            Point::new(f64::MIN, f64::MIN),
        );
        for p in &task {
            lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let grow = rng.range(0.5, 2.0) * (hi - lo).norm();
        let classes = [
            "crank-rocker",
            "double-crank",
            "double-rocker",
            "rocker-crank",
            "triple-rocker",
        ];
        let bounds = DesignBounds {
            max_link_ratio: Some(rng.range(2.0, 5.0)),
            pivots_in: Some([lo.x - grow, lo.y - grow, hi.x + grow, hi.y + grow]),
            grashof: classes
                .iter()
                .filter(|_| rng.uniform() < 0.6)
                .map(|c| c.to_string())
                .collect(),
            min_transmission_deg: Some(rng.range(15.0, 40.0)),
            types: vec!["four-bar".into()],
        };
        let options = PathQueryOptions {
            closed: Some(closed),
            bounds: bounds.clone(),
            ..PathQueryOptions::default()
        };
        let t = Instant::now();
        let report = serde_json::to_value(query_path(atlas, &task, &options)?)?;
        row.times.push(t.elapsed().as_secs_f64() * 1e3);
        row.cases += 1;
        let results = report["results"].as_array().cloned().unwrap_or_default();
        let broken: Vec<String> = results
            .iter()
            .flat_map(|r| broken_bounds(r, &task, &bounds))
            .collect();
        if let Some(top) = results.first() {
            answered += 1;
            fits.push(num(&top["fit_error"]).unwrap_or(f64::NAN));
        }
        if broken.is_empty() {
            row.right += 1;
        } else {
            row.failures
                .push(format!("case {case}: {}", broken.join("; ")));
        }
    }
    println!(
        "design bounds: {answered}/{cases} tasks answered within the bounds, median top fit {:.3}%",
        100.0 * median(&mut fits)
    );
    Ok(row)
}

/// A sparse task: `n` points at sorted uniform random arc-length fractions of a random
/// four-bar's loop (`portion: None`: the whole loop from a random start; `Some(f)`: a
/// fraction `f` of it, its ends included), moved by a random similarity, with Gaussian
/// noise of 0.2% of the points' RMS radius; and the generating four-bar, placed with them,
/// as DESIGN JSON.
fn sparse_path(rng: &mut SplitMix64, n: usize, portion: Option<f64>) -> (Vec<Point>, Value) {
    loop {
        let m = random_four_bar(rng, 5.0);
        let circuits = m.circuits(4096);
        let k = (rng.next_u64() % circuits.len() as u64) as usize;
        let loop_points = &circuits[k].points;
        let count = loop_points.len();
        let mut cumulative = vec![0.0];
        for i in 0..count {
            let step = (loop_points[(i + 1) % count] - loop_points[i]).norm();
            cumulative.push(cumulative[i] + step);
        }
        let total = cumulative[count];
        let at = |fraction: f64| {
            let arc = fraction.rem_euclid(1.0) * total;
            let i = cumulative
                .partition_point(|&c| c <= arc)
                .saturating_sub(1)
                .min(count - 1);
            let span = cumulative[i + 1] - cumulative[i];
            let t = if span > 0.0 {
                (arc - cumulative[i]) / span
            } else {
                0.0
            };
            let (a, b) = (loop_points[i], loop_points[(i + 1) % count]);
            a + (b - a) * t
        };
        let start = rng.uniform();
        let mut t: Vec<f64> = match portion {
            None => (0..n).map(|_| rng.uniform()).collect(),
            Some(_) => {
                let mut inner: Vec<f64> = (0..n - 2).map(|_| rng.uniform()).collect();
                inner.extend([0.0, 1.0]);
                inner
            }
        };
        t.sort_by(f64::total_cmp);
        let span = portion.unwrap_or(1.0);
        let points: Vec<Point> = t.iter().map(|u| at(start + span * u)).collect();
        let s = Complex64::from_polar(10f64.powf(rng.range(-1.0, 1.0)), rng.range(0.0, TAU));
        let c = Complex64::new(rng.range(-10.0, 10.0), rng.range(-10.0, 10.0));
        let moved: Vec<Point> = points
            .iter()
            .map(|p| {
                let z = s * Complex64::new(p.x, p.y) + c;
                Point::new(z.re, z.im)
            })
            .collect();
        let Ok(placed) = m.transformed(s, c) else {
            continue;
        };
        let sigma = 0.002 * kinatlas::shape::curve::rms_radius(&moved);
        let noisy = moved
            .iter()
            .map(|p| Point::new(p.x + sigma * rng.normal(), p.y + sigma * rng.normal()))
            .collect();
        let truth = Mechanism::FourBar {
            grashof: placed.grashof(),
            linkage: placed,
            circuit: k,
        };
        if let Ok(json) = serde_json::to_value(&truth) {
            return (noisy, json);
        }
    }
}

/// Sparse uneven points of coupler loops (or of portions of them): right when the top
/// result's re-simulated fit is at most 1.5 times the generating four-bar's own.
fn sparse_row(
    atlas: &Atlas,
    cases: usize,
    seed: u64,
    n: usize,
    portion: Option<f64>,
) -> anyhow::Result<Row> {
    let mut rng = SplitMix64::new(seed);
    let label = match portion {
        None => format!("{n} uneven points of a loop, 0.2% noise"),
        Some(f) => format!("{n} uneven points of {:.0}% of a loop", 100.0 * f),
    };
    let mut row = Row::new(&label);
    let (mut ratios, mut own_fits, mut top_fits) = (Vec::new(), Vec::new(), Vec::new());
    for case in 0..cases {
        let (task, truth) = sparse_path(&mut rng, n, portion);
        let options = PathQueryOptions {
            closed: Some(portion.is_none()),
            ..PathQueryOptions::default()
        };
        let t = Instant::now();
        let report = serde_json::to_value(query_path(atlas, &task, &options)?)?;
        row.times.push(t.elapsed().as_secs_f64() * 1e3);
        row.cases += 1;
        let own = resimulated_fit(&task, &truth);
        let top = &report["results"][0];
        let fit = if top.is_null() {
            f64::INFINITY
        } else {
            resimulated_fit(&task, &top["mechanism"])
        };
        let ratio = fit / own;
        ratios.push(ratio);
        own_fits.push(own);
        top_fits.push(fit);
        if ratio <= 1.5 {
            row.right += 1;
        } else {
            row.failures.push(format!(
                "case {case}: top {} fit {:.3}% (reported {:.3}%), generating four-bar's {:.3}%: \
                 {ratio:.2}x",
                top["mechanism"]["type"],
                100.0 * fit,
                100.0 * num(&top["fit_error"]).unwrap_or(f64::NAN),
                100.0 * own
            ));
            if std::env::var_os("REALWORLD_DEBUG").is_some() {
                println!("{label} case {case}: task {task:?}\ntruth {truth}\ntop {top}");
            }
        }
    }
    println!(
        "{label}: median top fit {:.3}%, generating four-bar's {:.3}%, ratio median {:.2}, \
         worst {:.2}",
        100.0 * median(&mut top_fits),
        100.0 * median(&mut own_fits),
        median(&mut ratios.clone()),
        ratios.iter().cloned().fold(0.0, f64::max)
    );
    Ok(row)
}
