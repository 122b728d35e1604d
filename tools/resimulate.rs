//! Re-simulation of a mechanism from its DESIGN JSON alone, by code independent of the
//! query: the curve it traces and the fit of task points to that curve. Shared by the
//! benchmarks that check path answers.
#![allow(dead_code)]

use std::f64::consts::TAU;

use kinatlas::kinematics::geom::Point;
use serde_json::Value;

/// The curve a mechanism given as DESIGN JSON traces, densely, as polyline pieces: every
/// assembly branch of a four-bar, joined where the branches meet at the toggles.
pub fn simulate(m: &Value) -> Vec<Vec<[f64; 2]>> {
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    let p2 = |v: &Value| [f(&v[0]), f(&v[1])];
    let steps = 20_000;
    let param = |lo: f64, hi: f64, g: &dyn Fn(f64) -> [f64; 2]| -> Vec<[f64; 2]> {
        (0..=steps)
            .map(|i| g(lo + (hi - lo) * i as f64 / steps as f64))
            .collect()
    };
    match m["type"].as_str().unwrap_or("") {
        "four-bar" => {
            let (a0, b0) = (p2(&m["ground"][0]), p2(&m["ground"][1]));
            let (l2, l3, l4) = (f(&m["crank"]), f(&m["coupler"]), f(&m["rocker"]));
            let [u, v] = p2(&m["coupler_point"]);
            // Both assembly branches over the crank angle; a piece ends where the loop no
            // longer closes, and the two branches' pieces meet there (a toggle).
            let slack = 1e-9 * (l3 + l4);
            let position = |phi: f64, sign: f64| -> Option<[f64; 2]> {
                let a = [a0[0] + l2 * phi.cos(), a0[1] + l2 * phi.sin()];
                let (dx, dy) = (b0[0] - a[0], b0[1] - a[1]);
                let d = dx.hypot(dy);
                if d == 0.0 || d > l3 + l4 + slack || d < (l3 - l4).abs() - slack {
                    return None;
                }
                let along = (l3 * l3 - l4 * l4 + d * d) / (2.0 * d);
                let h = (l3 * l3 - along * along).max(0.0).sqrt();
                let b = [
                    a[0] + (along * dx - sign * h * dy) / d,
                    a[1] + (along * dy + sign * h * dx) / d,
                ];
                let (ex, ey) = ((b[0] - a[0]) / l3, (b[1] - a[1]) / l3);
                Some([a[0] + u * ex - v * ey, a[1] + u * ey + v * ex])
            };
            let mut pieces = Vec::new();
            let (mut plus, mut minus) = (Vec::new(), Vec::new());
            // Crank angles: an even grid plus the toggles, where |A B0| = l3 + l4 or |l3 - l4|
            // (cos of the angle at A0 between the crank and the ground by the cosine rule).
            let l1 = (b0[0] - a0[0]).hypot(b0[1] - a0[1]);
            let ground = (b0[1] - a0[1]).atan2(b0[0] - a0[0]);
            let mut angles: Vec<f64> = (0..=steps * 5)
                .map(|i| TAU * i as f64 / (steps * 5) as f64)
                .collect();
            for d in [l3 + l4, (l3 - l4).abs()] {
                let c = (l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2);
                if c.abs() <= 1.0 {
                    for t in [ground + c.acos(), ground - c.acos()] {
                        angles.push(t.rem_euclid(TAU));
                    }
                }
            }
            angles.sort_by(f64::total_cmp);
            for phi in angles {
                match (position(phi, 1.0), position(phi, -1.0)) {
                    (Some(p), Some(q)) => {
                        plus.push(p);
                        minus.push(q);
                    }
                    _ => {
                        if let (Some(p), Some(q)) = (plus.last(), minus.last()) {
                            pieces.push(vec![*p, *q]);
                        }
                        pieces.push(std::mem::take(&mut plus));
                        pieces.push(std::mem::take(&mut minus));
                    }
                }
            }
            pieces.push(plus);
            pieces.push(minus);
            // Runs that start a toggle: join the branches' first points too.
            let starts: Vec<Vec<[f64; 2]>> = pieces
                .chunks(3)
                .filter_map(|c| Some(vec![*c.get(1)?.first()?, *c.get(2)?.first()?]))
                .collect();
            pieces.extend(starts);
            pieces.retain(|p| !p.is_empty());
            pieces
        }
        "crank" | "rocker" => {
            let (c, r) = (p2(&m["center"]), f(&m["radius"]));
            vec![param(0.0, TAU, &|t| {
                [c[0] + r * t.cos(), c[1] + r * t.sin()]
            })]
        }
        "slider" => {
            let (p, d, e) = (p2(&m["point"]), p2(&m["direction"]), p2(&m["extent"]));
            vec![vec![
                [p[0] + e[0] * d[0], p[1] + e[0] * d[1]],
                [p[0] + e[1] * d[0], p[1] + e[1] * d[1]],
            ]]
        }
        "trammel" => {
            let (c, ab, g) = (p2(&m["center"]), p2(&m["semi_axes"]), f(&m["angle"]));
            vec![param(0.0, TAU, &|t| {
                let (x, y) = (ab[0] * t.cos(), ab[1] * t.sin());
                [
                    c[0] + x * g.cos() - y * g.sin(),
                    c[1] + x * g.sin() + y * g.cos(),
                ]
            })]
        }
        "conic-generator" => {
            let (o, g, k, r) = (
                p2(&m["origin"]),
                f(&m["angle"]),
                f(&m["scale"]),
                p2(&m["range"]),
            );
            let beta = f(&m["beta"]);
            let parabola = m["conic"] == "parabola";
            vec![param(r[0], r[1], &|t| {
                let (x, y) = if parabola {
                    (t, t * t)
                } else {
                    (t.cosh(), beta * t.sinh())
                };
                [
                    o[0] + k * (x * g.cos() - y * g.sin()),
                    o[1] + k * (x * g.sin() + y * g.cos()),
                ]
            })]
        }
        // Any other revolute linkage (a six-bar): its general form.
        _ => m
            .get("linkage")
            .map_or(Vec::new(), |l| linkage_pieces(l, steps)),
    }
}

/// The curve the traced joint of a linkage in the general form (README) draws over a full
/// turn of its crank, as pieces: each dyad's joint is the meeting point of the circles about
/// its two known joints (radii from the reference positions) on the side of their line the
/// reference puts it; a piece ends where a dyad does not close.
fn linkage_pieces(l: &Value, steps: usize) -> Vec<Vec<[f64; 2]>> {
    let index = |v: &Value| v.as_u64().map(|i| i as usize);
    let Some(joints) = l["joints"].as_array().map(|j| {
        j.iter()
            .map(|p| {
                [
                    p[0].as_f64().unwrap_or(f64::NAN),
                    p[1].as_f64().unwrap_or(f64::NAN),
                ]
            })
            .collect::<Vec<[f64; 2]>>()
    }) else {
        return Vec::new();
    };
    let (Some(pivot), Some(pin), Some(point)) = (
        index(&l["crank"][0]),
        index(&l["crank"][1]),
        index(&l["point"]),
    ) else {
        return Vec::new();
    };
    let dyads: Vec<[usize; 3]> = l["dyads"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|d| Some([index(&d[0])?, index(&d[1])?, index(&d[2])?]))
        .collect();
    let n = joints.len();
    if [pivot, pin, point]
        .iter()
        .chain(dyads.iter().flatten())
        .any(|&i| i >= n)
    {
        return Vec::new();
    }
    let (sub, cross) = (
        |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]],
        |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0],
    );
    let norm = |a: [f64; 2]| a[0].hypot(a[1]);
    // Each dyad's two radii and side at the reference.
    let shape: Vec<(f64, f64, f64)> = dyads
        .iter()
        .map(|&[j, a, b]| {
            let (pa, pb, pj) = (joints[a], joints[b], joints[j]);
            let side = cross(sub(pb, pa), sub(pj, pa)).signum();
            (norm(sub(pj, pa)), norm(sub(pj, pb)), side)
        })
        .collect();
    let crank = sub(joints[pin], joints[pivot]);
    let (radius, start) = (norm(crank), crank[1].atan2(crank[0]));
    let mut pieces = vec![Vec::new()];
    for k in 0..=steps {
        let angle = start + TAU * k as f64 / steps as f64;
        let mut at = joints.clone();
        at[pin] = [
            at[pivot][0] + radius * angle.cos(),
            at[pivot][1] + radius * angle.sin(),
        ];
        let closes = dyads
            .iter()
            .zip(&shape)
            .all(|(&[j, a, b], &(ra, rb, side))| {
                let (pa, pb) = (at[a], at[b]);
                let ab = sub(pb, pa);
                let d = norm(ab);
                let along = (ra * ra - rb * rb + d * d) / (2.0 * d);
                let h2 = ra * ra - along * along;
                if d == 0.0 || h2 < 0.0 {
                    return false;
                }
                let (ux, uy) = (ab[0] / d, ab[1] / d);
                let h = side * h2.sqrt();
                at[j] = [pa[0] + along * ux - h * uy, pa[1] + along * uy + h * ux];
                true
            });
        match (closes, pieces.last_mut()) {
            (true, Some(piece)) => piece.push(at[point]),
            (false, Some(piece)) if !piece.is_empty() => pieces.push(Vec::new()),
            _ => {}
        }
    }
    pieces.retain(|p| !p.is_empty());
    pieces
}

fn segment_distance2(p: &Point, a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        (((p.x - a[0]) * abx + (p.y - a[1]) * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.x - a[0] - t * abx).powi(2) + (p.y - a[1] - t * aby).powi(2)
}

/// RMS distance from the task to the simulated curve over the task's RMS radius.
pub fn resimulated_fit(task: &[Point], mechanism: &Value) -> f64 {
    let pieces = simulate(mechanism);
    if pieces.is_empty() {
        return f64::INFINITY;
    }
    let n = task.len() as f64;
    let (cx, cy) = (
        task.iter().map(|p| p.x).sum::<f64>() / n,
        task.iter().map(|p| p.y).sum::<f64>() / n,
    );
    let radius = (task
        .iter()
        .map(|p| (p.x - cx).powi(2) + (p.y - cy).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let sq: f64 = task
        .iter()
        .map(|p| {
            pieces
                .iter()
                .flat_map(|piece| {
                    let single =
                        (piece.len() == 1).then(|| segment_distance2(p, piece[0], piece[0]));
                    piece
                        .windows(2)
                        .map(|w| segment_distance2(p, w[0], w[1]))
                        .chain(single)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    (sq / n).sqrt() / radius
}
