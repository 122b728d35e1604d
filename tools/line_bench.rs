//! Line-constraint benchmark (chapter 10): seeded closed motions (100 poses, one crank
//! turn) of a crank whose body also carries a line that passes through a fixed pivot (an
//! inverted slider-crank), stays tangent to a fixed circle, or stays tangent to a fixed
//! ellipse — each in a random body frame and placed randomly in the plane — queried with
//! `--lines` against a library. A case succeeds when the top line constraint is the
//! generating one: the same body line and fixed curve within 0.5% of the motion size
//! (0.005 rad for angles). A line tangent to a circle is the same constraint as its parallel
//! through the centre (the motion cannot tell them apart), which is how it is reported.
//! The reported line errors are recomputed here from the poses, independently.
//!
//! cargo run --release --example line_bench -- --library FILE [--cases 20] [--seed 7]
//!     [--grid 100] [--only ellipse|circle|inverted]

#[path = "common.rs"]
mod common;

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use clap::Parser;
use common::{median, MotionBenchArgs};
use kinatlas::identify::motion_scale;
use kinatlas::kinematics::geom::{Line, Point, Pose};
use kinatlas::kinematics::motion::Motion;
use kinatlas::library::atlas::Atlas;
use kinatlas::lines::identify::{identify_lines, LineOptions};
use kinatlas::lines::synthetic::{crank_and_tangent, rebased, rebased_line};
use kinatlas::lines::{LineConstraint, TangentCurve};
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{query_motion, MotionQueryOptions};

const POSES: usize = 100;
/// Curves and lines must be found within this fraction of the motion size.
const TOLERANCE: f64 = 0.005;

struct Case {
    motion: Motion,
    /// The generating body line (in the motion's body frame) and its fixed curve.
    line: Line,
    fixed: TangentCurve,
}

/// A crank of radius 1 about a random centre turns the body point `pin`; `fixed` is made
/// relative to that centre by `make`, and the body line is random with offset from `pin`
/// within `reach`. Retried until the mechanism assembles over the whole turn.
fn crank_case(
    rng: &mut SplitMix64,
    make: fn(&mut SplitMix64, Point) -> (TangentCurve, f64),
) -> Case {
    loop {
        let centre = Point::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        let (fixed, reach) = make(rng, centre);
        let line = Line::new(rng.range(0.0, TAU), rng.range(-reach, reach));
        let side = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
        let Ok(motion) = crank_and_tangent(centre, 1.0, Point::origin(), line, &fixed, side, POSES)
        else {
            continue;
        };
        let frame = Pose::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(0.0, TAU),
        );
        let Ok(motion) = rebased(&motion, &frame) else {
            continue;
        };
        return Case {
            motion,
            line: rebased_line(line, &frame),
            fixed,
        };
    }
}

/// A pivot at 0.3–0.8 (the body turns round) or 1.5–3.5 crank lengths (it rocks).
fn pivot_offset(rng: &mut SplitMix64, centre: Point) -> (Point, f64) {
    let d = if rng.uniform() < 0.5 {
        rng.range(0.3, 0.8)
    } else {
        rng.range(1.5, 3.5)
    };
    let a = rng.range(0.0, TAU);
    (
        centre + nalgebra::Vector2::new(a.cos(), a.sin()) * d,
        0.8 * (d - 1.0).abs(),
    )
}

fn inverted(rng: &mut SplitMix64, centre: Point) -> (TangentCurve, f64) {
    let (p, reach) = pivot_offset(rng, centre);
    (TangentCurve::Point { point: [p.x, p.y] }, reach)
}

fn circle(rng: &mut SplitMix64, centre: Point) -> (TangentCurve, f64) {
    let (p, reach) = pivot_offset(rng, centre);
    let radius = rng.range(0.2, 1.0) * reach;
    (
        TangentCurve::Circle {
            center: [p.x, p.y],
            radius,
        },
        reach,
    )
}

fn ellipse(rng: &mut SplitMix64, centre: Point) -> (TangentCurve, f64) {
    let a = rng.range(0.4, 1.0);
    let d = rng.range(2.5, 4.0);
    let at = rng.range(0.0, TAU);
    (
        TangentCurve::Ellipse {
            center: [centre.x + d * at.cos(), centre.y + d * at.sin()],
            semi_axes: [a, a * rng.range(0.3, 0.9)],
            angle: rng.range(0.0, PI),
        },
        0.5,
    )
}

/// Whether `found` is the generating constraint `(line, fixed)`.
fn is_generating(found: &LineConstraint, case: &Case, motion: &Motion) -> bool {
    let scale = motion_scale(motion);
    let tol = TOLERANCE * scale;
    let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) <= tol;
    // The found line turned to face the generating one's way.
    let (mut beta, mut l) = (found.line().beta, found.line().l);
    if kinatlas::kinematics::motion::angle_difference(beta, case.line.beta).abs() > PI / 2.0 {
        (beta, l) = (beta + PI, -l);
    }
    let parallel =
        kinatlas::kinematics::motion::angle_difference(beta, case.line.beta).abs() <= TOLERANCE;
    match (case.fixed, found.fixed) {
        (TangentCurve::Point { point: p }, TangentCurve::Point { point: q }) => {
            parallel && (l - case.line.l).abs() <= tol && close(p, q)
        }
        (TangentCurve::Circle { center, radius }, TangentCurve::Point { point: q }) => {
            // The generating line is the found one moved by ±radius.
            parallel && ((l - case.line.l).abs() - radius).abs() <= tol && close(center, q)
        }
        (
            TangentCurve::Ellipse {
                center: c0,
                semi_axes: s0,
                angle: a0,
            },
            TangentCurve::Ellipse {
                center: c1,
                semi_axes: s1,
                angle: a1,
            },
        ) => {
            let turn = (a0 - a1).rem_euclid(PI);
            parallel
                && (l - case.line.l).abs() <= tol
                && close(c0, c1)
                && close(s0, s1)
                && turn.min(PI - turn) <= TOLERANCE
        }
        _ => false,
    }
}

/// The DESIGN error of a line constraint, recomputed here from the poses: RMS over the
/// poses of the gap between the placed body line and its curve's nearest parallel tangent,
/// over the RMS radius of the origin's path.
fn recomputed_error(motion: &Motion, c: &LineConstraint) -> f64 {
    let [cb, sb, l] = c.body_line;
    let norm = cb.hypot(sb);
    let (nx, ny, l) = (cb / norm, sb / norm, l / norm);
    let gaps: Vec<f64> = motion
        .poses()
        .iter()
        .map(|p| {
            // Placed: normal rotated by theta, offset l + n·d.
            let (s, co) = p.theta.sin_cos();
            let (mx, my) = (co * nx - s * ny, s * nx + co * ny);
            let offset = l + mx * p.x + my * p.y;
            let (centre, support) = match c.fixed {
                TangentCurve::Point { point } => (point, 0.0),
                TangentCurve::Circle { center, radius } => (center, radius),
                TangentCurve::Ellipse {
                    center,
                    semi_axes: [a, b],
                    angle,
                } => {
                    let (u, v) = (
                        mx * angle.cos() + my * angle.sin(),
                        -mx * angle.sin() + my * angle.cos(),
                    );
                    (center, ((a * u).powi(2) + (b * v).powi(2)).sqrt())
                }
                TangentCurve::Hyperbola {
                    center,
                    semi_axes: [a, b],
                    angle,
                } => {
                    let (u, v) = (
                        mx * angle.cos() + my * angle.sin(),
                        -mx * angle.sin() + my * angle.cos(),
                    );
                    let h2 = (a * u).powi(2) - (b * v).powi(2);
                    let o = offset - (mx * center[0] + my * center[1]);
                    if h2 < 0.0 {
                        // No parallel tangent: the gap to the asymptote, widened.
                        return (o * o - h2).sqrt();
                    }
                    (center, h2.sqrt())
                }
                TangentCurve::Parabola {
                    vertex,
                    angle,
                    focal_length,
                } => {
                    // The one tangent of normal m: m·V − f (m·u)² / (m·v), v along the axis.
                    let (across, along) = (
                        -mx * angle.sin() + my * angle.cos(),
                        mx * angle.cos() + my * angle.sin(),
                    );
                    let tangent =
                        mx * vertex[0] + my * vertex[1] - focal_length * across * across / along;
                    return (offset - tangent).abs();
                }
            };
            ((mx * centre[0] + my * centre[1] - offset).abs() - support).abs()
        })
        .collect();
    let origin: Vec<(f64, f64)> = motion.poses().iter().map(|p| (p.x, p.y)).collect();
    let n = origin.len() as f64;
    let (mx, my) = origin
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let rms_radius = (origin
        .iter()
        .map(|(x, y)| (x - mx).powi(2) + (y - my).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (gaps.iter().map(|g| g * g).sum::<f64>() / n).sqrt() / rms_radius
}

type Make = fn(&mut SplitMix64, Point) -> (TangentCurve, f64);

/// Line-constraint benchmark (chapter 10) on cranks carrying a line.
#[derive(Parser)]
struct Args {
    #[command(flatten)]
    common: MotionBenchArgs,
    /// Seed of the cases.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Only the kinds whose label contains this (ellipse, circle, inverted).
    #[arg(long)]
    only: Option<String>,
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
        only,
    } = Args::parse();

    let t = Instant::now();
    let atlas = Atlas::open(&file)?;
    atlas.load_indexes()?;
    println!(
        "library {} entries, loaded in {:.2} s; {cases} cases per type, seed {seed}, grid {grid}\n",
        atlas.info().entries,
        t.elapsed().as_secs_f64()
    );
    let query_options = MotionQueryOptions {
        grid,
        lines: true,
        ..MotionQueryOptions::default()
    };
    let line_options = LineOptions {
        grid,
        ..LineOptions::default()
    };

    let mut rng = SplitMix64::new(seed);
    let kinds: [(&str, Make, &str); 3] = [
        ("inverted slider-crank", inverted, "inverted-slider-crank"),
        ("tangent to a circle", circle, "inverted-slider-crank"),
        ("tangent to an ellipse", ellipse, "crank-conic-generator"),
    ];
    let (mut rows, mut failures) = (Vec::new(), Vec::new());
    let (mut worst, mut checked) = (0.0f64, 0usize);
    for (label, make, mechanism) in kinds {
        if only.as_ref().is_some_and(|o| !label.contains(o.as_str())) {
            continue;
        }
        let (mut found, mut top_mechanism) = (0, 0);
        let (mut line_ms, mut query_ms, mut errors) = (Vec::new(), Vec::new(), Vec::new());
        for case_no in 0..cases {
            let case = crank_case(&mut rng, make);
            let t = Instant::now();
            let lines = identify_lines(&atlas, &case.motion, &line_options)?;
            line_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let report = query_motion(&atlas, &case.motion, &query_options)?;
            query_ms.push(t.elapsed().as_secs_f64() * 1e3);
            for r in &lines.constraints {
                let e = recomputed_error(&case.motion, &r.constraint);
                worst = worst.max((e - r.constraint.error).abs() / r.constraint.error.max(1e-9));
                checked += 1;
            }
            let top = lines.constraints.first();
            errors.push(top.map_or(f64::INFINITY, |r| r.constraint.error));
            if top.is_some_and(|r| is_generating(&r.constraint, &case, &case.motion)) {
                found += 1;
            } else {
                let own = lines
                    .constraints
                    .iter()
                    .find(|r| is_generating(&r.constraint, &case, &case.motion))
                    .map_or("not found".to_string(), |r| {
                        format!("found at rank {}", r.rank)
                    });
                failures.push(format!(
                    "  {label:<22} case {case_no:>2}: top {:?}; generating {own}",
                    top.map(|r| (
                        &r.constraint.family,
                        r.constraint.body_line,
                        r.constraint.error
                    ))
                ));
            }
            if !mechanism.is_empty()
                && report
                    .results
                    .first()
                    .is_some_and(|r| r.assembly.type_name == mechanism)
            {
                top_mechanism += 1;
            }
        }
        rows.push(format!(
            "| {label} | {found}/{cases} | {} | {:.2e} | {:.0} ms | {:.0} ms |",
            if mechanism.is_empty() {
                "-".to_string()
            } else {
                format!("{top_mechanism}/{cases}")
            },
            median(&mut errors),
            median(&mut line_ms),
            median(&mut query_ms),
        ));
    }
    println!("| motion | top line is the generating one | rank-1 mechanism is the generating type | median top error | median line identification | median query (--lines) |");
    println!("|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
    println!(
        "\nline errors recomputed independently: {checked} constraints, largest difference \
         {worst:.1e} relative (to errors of at least 1e-9)"
    );
    if !failures.is_empty() {
        println!("\nmisses:");
        for f in failures {
            println!("{f}");
        }
    }
    Ok(())
}
