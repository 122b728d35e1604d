//! Motion-query benchmark: seeded closed motions (100 poses, one input cycle) of random
//! crank-rocker four-bars, slider-cranks and elliptical trammels, each carried by a random
//! body frame and placed randomly in the plane, queried against a library. A case succeeds
//! when the top mechanism is of the generating type, its error is at most 1e-3 and its fixed
//! pivots (or guides) are the generating ones within 0.5% of the motion size. The top
//! result's constraint errors are recomputed here, independently of the query.
//!
//! cargo run --release --example motion_bench -- --library FILE [--cases 20] [--seed 7]
//!     [--descriptor position] [--grid 100]

#[path = "common.rs"]
mod common;

use std::time::Instant;

use clap::Parser;
use common::{
    cross, cycle, four_bar_motion, median, slider_crank_motion, trammel_motion, MotionBenchArgs,
    Truth,
};
use kinatlas::identify::{error_map, motion_scale, FixedCurve};
use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::motion::Motion;
use kinatlas::library::atlas::Atlas;
use kinatlas::mechanism::assembly::{Assembled, Constraint};
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{default_region, query_motion, MotionQueryOptions};
use kinatlas::shape::descriptor::DescriptorKind;
use nalgebra::Vector2;

const POSES: usize = 100;
/// Pivots must be found within this fraction of the motion size.
const PIVOT_TOLERANCE: f64 = 0.005;
/// The top result's error must not exceed this.
const ERROR_TOLERANCE: f64 = 1e-3;

type Generator = fn(&mut SplitMix64) -> Case;

struct Case {
    motion: Motion,
    truth: Truth,
}

/// A random crank-rocker driven through a full crank turn ([`four_bar_motion`]).
fn four_bar_case(rng: &mut SplitMix64) -> Case {
    let (motion, truth) = four_bar_motion(rng, &|_| cycle(POSES, 1.0, 0.0), true);
    Case { motion, truth }
}

/// A random slider-crank driven through a full crank turn ([`slider_crank_motion`]).
fn slider_crank_case(rng: &mut SplitMix64) -> Case {
    let (motion, truth) = slider_crank_motion(rng, &cycle(POSES, 1.0, 0.0), true);
    Case { motion, truth }
}

/// A random elliptical trammel over a full turn ([`trammel_motion`]).
fn trammel_case(rng: &mut SplitMix64) -> Case {
    let (motion, truth) = trammel_motion(rng, &cycle(POSES, 1.0, 0.0), true);
    Case { motion, truth }
}

fn p(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// Distance of `q` from the line through `a` along the unit `d`.
fn line_distance(q: Point, a: Point, d: Vector2<f64>) -> f64 {
    cross(q - a, d).abs()
}

/// The largest distance, over the motion size, between the found and the generating
/// pivots (guides); infinite when the top mechanism is of another type.
fn pivot_distance(truth: &Truth, found: &Assembled, scale: f64) -> f64 {
    let d = match (truth, found) {
        (Truth::FourBar { pivots: [a, b], .. }, Assembled::FourBar { linkage, .. }) => {
            let [c, d] = linkage.ground;
            let same = (a - c).norm().max((b - d).norm());
            let swapped = (a - d).norm().max((b - c).norm());
            same.min(swapped)
        }
        (
            Truth::SliderCrank { pivot, line, .. },
            Assembled::SliderCrank {
                crank_pivot,
                slider_point,
                slider_direction,
                ..
            },
        ) => {
            let dir = p(*slider_direction).coords.normalize();
            // A direction off by angle δ moves points at the motion size by about δ·size.
            let parallel = cross(dir, line.1).abs() * scale;
            let offset = line_distance(p(*slider_point), line.0, line.1);
            (p(*crank_pivot) - pivot).norm().max(parallel).max(offset)
        }
        (
            Truth::Trammel { center },
            Assembled::EllipticalTrammel {
                slider_points: [a, b],
                slider_directions: [u, v],
                ..
            },
        ) => {
            let (a, b, u, v) = (p(*a), p(*b), p(*u).coords, p(*v).coords);
            // a + s u = b + t v  =>  s = cross(b - a, v) / cross(u, v).
            let s = cross(b - a, v) / cross(u, v);
            (a + u * s - center).norm()
        }
        _ => f64::INFINITY,
    };
    d / scale
}

/// For a trammel motion answered by a slider-crank: how it relates to the trammel (the
/// Cardan motion is also that of the isosceles slider-crank about the trammel's centre).
fn trammel_note(truth: &Truth, found: &Assembled, scale: f64) -> String {
    match (truth, found) {
        (
            Truth::Trammel { center },
            Assembled::SliderCrank {
                crank_pivot,
                crank,
                coupler,
                slider_point,
                slider_direction,
                ..
            },
        ) => format!(
            "; its crank pivot {:.3}% and slider line {:.3}% of size from the trammel centre, \
             crank / coupler {:.6}",
            100.0 * (p(*crank_pivot) - center).norm() / scale,
            100.0
                * line_distance(
                    *center,
                    p(*slider_point),
                    p(*slider_direction).coords.normalize()
                )
                / scale,
            crank / coupler
        ),
        _ => String::new(),
    }
}

/// The constraint error recomputed from the motion and the fixed curve alone: RMS over the
/// poses of the body point's distance to its circle or line, over the RMS radius of the
/// frame origin's trajectory about its centroid. `None` for other curves.
fn recomputed_error(motion: &Motion, body_point: [f64; 2], fixed: &FixedCurve) -> Option<f64> {
    let distance: Box<dyn Fn(Point) -> f64> = match fixed {
        FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
            let (c, r) = (p(*center), *radius);
            Box::new(move |q| ((q - c).norm() - r).abs())
        }
        FixedCurve::Line { point, direction } => {
            let (a, d) = (p(*point), p(*direction).coords.normalize());
            Box::new(move |q| line_distance(q, a, d))
        }
        _ => return None,
    };
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let poses = motion.poses();
    let d: Vec<f64> = poses
        .iter()
        .map(|pose| distance(pose.apply(p(body_point))))
        .collect();
    let n = poses.len() as f64;
    let (cx, cy) = (
        poses.iter().map(|q| q.x).sum::<f64>() / n,
        poses.iter().map(|q| q.y).sum::<f64>() / n,
    );
    let radii: Vec<f64> = poses.iter().map(|q| (q.x - cx).hypot(q.y - cy)).collect();
    Some(rms(&d) / rms(&radii))
}

/// Motion-query benchmark on random four-bars, slider-cranks and elliptical trammels.
#[derive(Parser)]
struct Args {
    #[command(flatten)]
    common: MotionBenchArgs,
    /// Seed of the cases.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Descriptor of the queries.
    #[arg(long, default_value = "position")]
    descriptor: DescriptorKind,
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
        descriptor,
    } = Args::parse();
    let options = MotionQueryOptions {
        descriptor,
        grid,
        ..MotionQueryOptions::default()
    };

    let t = Instant::now();
    let atlas = Atlas::open(&file)?;
    atlas.load_indexes()?;
    println!(
        "library {} entries, loaded in {:.2} s; {cases} cases per type, seed {seed}, descriptor {}, grid {grid}\n",
        atlas.info().entries,
        t.elapsed().as_secs_f64(),
        descriptor.name()
    );

    let mut rng = SplitMix64::new(seed);
    let generators: [(&str, Generator); 3] = [
        ("four-bar", four_bar_case),
        ("slider-crank", slider_crank_case),
        ("elliptical-trammel", trammel_case),
    ];
    let (mut all_times, mut disagreement, mut checked) = (Vec::new(), 0.0f64, 0);
    let mut four_bar_motions = Vec::new();
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for (label, generate) in generators {
        let (mut errors, mut times, mut successes) = (Vec::new(), Vec::new(), 0);
        for case in 0..cases {
            let Case { motion, truth } = generate(&mut rng);
            let t = Instant::now();
            let report = query_motion(&atlas, &motion, &options)?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            let scale = motion_scale(&motion);
            let top = report.results.first().map(|r| &r.assembly);
            let error = top.map_or(f64::INFINITY, |a| a.error);
            let pivots = top.map_or(f64::INFINITY, |a| {
                pivot_distance(&truth, &a.mechanism, scale)
            });
            let kind = top.map_or("none", |a| a.type_name);
            for c in top.iter().flat_map(|a| a.constraints.iter()) {
                let Constraint::Point(c) = c else { continue };
                if let Some(e) = recomputed_error(&motion, c.body_point, &c.fixed) {
                    disagreement = disagreement.max((e - c.error).abs() / c.error.max(1e-12));
                    checked += 1;
                }
            }
            if kind == truth.type_name() && error <= ERROR_TOLERANCE && pivots <= PIVOT_TOLERANCE {
                successes += 1;
            } else {
                let pair = top.map_or(String::new(), |a| {
                    format!(
                        " ({} + {})",
                        a.constraints[0].family(),
                        a.constraints[1].family()
                    )
                });
                // Where the generating type ranks, if at all.
                let own = report
                    .results
                    .iter()
                    .find(|r| r.assembly.type_name == truth.type_name())
                    .map_or(format!("no {label} among the results"), |r| {
                        let d = pivot_distance(&truth, &r.assembly.mechanism, scale);
                        format!(
                            "{label} at rank {}, error {:.2e}, pivot distance {:.3}%",
                            r.rank,
                            r.assembly.error,
                            100.0 * d
                        )
                    });
                let note = top.map_or(String::new(), |a| trammel_note(&truth, &a.mechanism, scale));
                failures.push(format!(
                    "  {label:<18} case {case:>2}: top {kind}{pair} error {error:.2e}, pivot \
                     distance {:.3}%; {own}{note}",
                    100.0 * pivots
                ));
            }
            errors.push(error);
            times.push(ms);
            all_times.push(ms);
            if label == "four-bar" {
                four_bar_motions.push(motion);
            }
        }
        let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
        rows.push(format!(
            "{label:<18} {cases:>5} {:>8.0}% {:>11.2e} {:>11.2e} {:>10.0} {:>10.0}",
            100.0 * successes as f64 / cases as f64,
            median(&mut errors.clone()),
            max(&errors),
            median(&mut times.clone()),
            max(&times)
        ));
    }
    println!(
        "{:<18} {:>5} {:>9} {:>11} {:>11} {:>10} {:>10}",
        "type", "cases", "success", "med error", "max error", "med ms", "max ms"
    );
    rows.iter().for_each(|r| println!("{r}"));
    println!("(target: success >= 95% per type)");
    if !failures.is_empty() {
        println!("\nfailures");
        failures.iter().for_each(|f| println!("{f}"));
    }
    println!(
        "\nconstraint errors recomputed independently: {checked} constraints, largest \
         |recomputed - reported| / max(reported, 1e-12) {disagreement:.1e}"
    );

    println!("\ntiming (median per motion)");
    println!(
        "  full query, descriptor {:<17} {:>8.0} ms   (target <= 1000 ms)",
        descriptor.name(),
        median(&mut all_times)
    );
    let k = MotionQueryOptions::default().candidates;
    let sample = &four_bar_motions[..four_bar_motions.len().min(5)];
    let mut sum = 0.0;
    for kind in DescriptorKind::ALL {
        let mut times: Vec<f64> = sample
            .iter()
            .map(|m| {
                let region = default_region(motion_scale(m));
                let t = Instant::now();
                error_map(&atlas, m, region, grid, kind, k).map(|_| t.elapsed().as_secs_f64() * 1e3)
            })
            .collect::<Result<_, _>>()?;
        let ms = median(&mut times);
        sum += ms;
        println!("  error map alone, {:<18} {:>8.0} ms", kind.name(), ms);
    }
    println!(
        "  error maps, all four {:<14} {sum:>8.0} ms   (target <= 3000 ms with all four)",
        ""
    );
    println!(
        "  ({} four-bar motions, grid {grid}, k = {k})",
        sample.len()
    );
    Ok(())
}
