//! Line constraints of a task motion, found three ways (chapter 10) and ranked:
//!
//! 1. **Map** ([`line_map`]): every body line of a grid over angles and offsets; its
//!    envelope matched against the library's circles and ellipses, and its best fixed
//!    point. Each family's separated minima are refined: ellipses on the exact tangency
//!    gap ([`tangent_line_from`], started from a direct ellipse fit of the envelope), and
//!    points (or circles, which are points for a parallel line) in closed form.
//! 2. **Explicit** least squares with the shift search (eqs. 10.15–10.26,
//!    [`explicit_constraint`]) for ellipse shapes of axis ratios 0.05–0.9, the best few then
//!    refined with the ratio free; along the directions of the best ellipse lines, the
//!    offset whose envelope is exactly an ellipse ([`ellipse_line_at`]).
//! 3. **Implicit** dual-conic search by simulated annealing with restarts (eqs.
//!    10.30–10.35, [`implicit_constraints`]), with the shape of the best ellipse so far.
//!
//! Plus the closed-form line through a fixed point over all body lines
//! ([`best_point_line`]), and **pencils**: if the body line `L_E` stays tangent to an
//! ellipse and `L_P` passes through a fixed point, every body line through their meeting
//! point, `a L_E + b L_P` in homogeneous coordinates, stays tangent to the ellipse scaled by
//! `|a|`, turned and moved ([`pencil_member`]) — the several solutions of chapter 10.6
//! (Figs. 10.3–10.6) are members of one pencil. The member through the moving-frame origin
//! is reported too. Each constraint comes with the dyad that realizes it ([`Generator`],
//! Fig. 10.1). Constraints of equal error (at the numerical floor) are ranked simpler first,
//! then by how close their line passes to the moving-frame origin.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::Serialize;

use super::conic;
use super::explicit::explicit_constraint;
use super::implicit::{conic_matrix, implicit_constraints, AnnealOptions};
use super::least_squares::{best_point_line, ellipse_line_at, point_line_near, tangent_line_from};
use super::map::{envelope, line_map, BestLine, LineMap};
use super::pencil::{pencil, Pencil, Ranked};
use super::{LineConstraint, TangentCurve};
use crate::error::Result;
use crate::identify::ellipse::algebraic_ellipse;
use crate::identify::motion_scale;
use crate::kinematics::motion::Motion;
use crate::library::atlas::Atlas;
use crate::shape::descriptor::DescriptorKind;

/// Ellipses whose axes differ by less than this fraction are circles.
const ROUND: f64 = 1e-3;
/// Ellipses larger than this many motion sizes, or smaller than its inverse, are lines or
/// points in all but name.
const LARGEST: f64 = 100.0;
/// Two line constraints are the same when their lines and curves agree to this fraction
/// of the motion size (and radians).
const SAME: f64 = 1e-3;
/// Restarts of the implicit search.
const RESTARTS: usize = 20;
/// Start angles of the explicit search.
const STARTS: usize = 36;
/// Axis ratios of the explicit search's shapes.
const RATIOS: [f64; 18] = [
    0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85,
    0.9,
];
/// Directions of ellipse lines searched along their offsets.
const DIRECTIONS: usize = 6;
/// Explicit results refined with every parameter free.
const REFINED: usize = 6;
/// Errors below this rank as equal (the numerical floor).
const ERROR_FLOOR: f64 = 1e-9;
/// Map minima refined per family, at least this many cells apart.
const SEPARATION: usize = 3;

/// How each line constraint was found.
#[derive(Clone, Debug, Serialize)]
pub struct FoundLine {
    /// `map`, `least-squares`, `explicit`, `implicit`, `conic` (the general dual conic) or
    /// `pencil`.
    pub method: &'static str,
    /// The map's value at the seed line, for map results.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_error: Option<f64>,
    /// The constraint.
    pub constraint: LineConstraint,
}

/// The single dyad that keeps a body line on its constraint (Fig. 10.1; named as in library/guide/lines.md).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Generator {
    /// A block pivoted at `pivot`; the body slides through it along its line.
    SwivelBlock {
        /// The block's fixed pivot.
        pivot: [f64; 2],
    },
    /// A line tangent to an ellipse, by the pedal property (the foot of the perpendicular
    /// from a focus to a tangent lies on the auxiliary circle): a crank of length `a`
    /// about the centre, a guide pinned to its crank pin and sliding through a block
    /// pivoted at the focus, and the body sliding along the guide's perpendicular through
    /// the pin.
    ConicGenerator {
        /// The crank's pivot: the ellipse's centre.
        crank_pivot: [f64; 2],
        /// The crank: the semi-major axis.
        crank: f64,
        /// The block's pivot: a focus.
        focus: [f64; 2],
    },
    /// A line tangent to a parabola (Fig. 10.1 d), by its pedal property (the foot of the
    /// perpendicular from the focus to a tangent lies on the tangent at the vertex): a
    /// slider on the vertex tangent, a guide pinned to it and sliding through a block
    /// pivoted at the focus, and the body sliding along the guide's perpendicular through
    /// the pin. A hyperbola's generator is the ellipse's, the focus outside the crank
    /// circle.
    #[serde(rename = "conic-generator")]
    SlidingConicGenerator {
        /// A point of the slider's line: the vertex.
        slider_point: [f64; 2],
        /// Unit direction of the slider's line (the tangent at the vertex).
        slider_direction: [f64; 2],
        /// The block's pivot: the focus.
        focus: [f64; 2],
    },
}

impl Generator {
    /// The dyad of `fixed`.
    pub fn of(fixed: &TangentCurve) -> Generator {
        match *fixed {
            TangentCurve::Point { point } => Generator::SwivelBlock { pivot: point },
            TangentCurve::Circle { center, radius } => Generator::ConicGenerator {
                crank_pivot: center,
                crank: radius,
                focus: center,
            },
            TangentCurve::Ellipse {
                center,
                semi_axes: [a, b],
                angle,
            } => {
                let c = (a * a - b * b).max(0.0).sqrt();
                Generator::ConicGenerator {
                    crank_pivot: center,
                    crank: a,
                    focus: [center[0] + c * angle.cos(), center[1] + c * angle.sin()],
                }
            }
            TangentCurve::Hyperbola {
                center,
                semi_axes: [a, b],
                angle,
            } => {
                let c = a.hypot(b);
                Generator::ConicGenerator {
                    crank_pivot: center,
                    crank: a,
                    focus: [center[0] + c * angle.cos(), center[1] + c * angle.sin()],
                }
            }
            TangentCurve::Parabola {
                vertex,
                angle,
                focal_length,
            } => {
                let (s, c) = angle.sin_cos();
                Generator::SlidingConicGenerator {
                    slider_point: vertex,
                    slider_direction: [-s, c],
                    focus: [vertex[0] + focal_length * c, vertex[1] + focal_length * s],
                }
            }
        }
    }
}

/// A ranked line constraint.
#[derive(Clone, Debug, Serialize)]
pub struct RankedLine {
    /// 1-based rank.
    pub rank: usize,
    /// The constraint.
    #[serde(flatten)]
    pub constraint: LineConstraint,
    /// How it was found (the methods that found it, best first).
    pub methods: Vec<&'static str>,
    /// The dyad that realizes it.
    pub generator: Generator,
}

/// The line constraints of a motion.
#[derive(Clone, Debug, Serialize)]
pub struct LineReport {
    /// Body-line offsets of the map.
    pub offsets: [f64; 2],
    /// Angles and offsets per side of the map.
    pub grid: usize,
    /// Everything each method found.
    pub found: Vec<FoundLine>,
    /// The distinct constraints, best first.
    pub constraints: Vec<RankedLine>,
    /// The pencil the exact constraints form, when they do ([`pencil`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pencil: Option<Pencil>,
    /// The map.
    #[serde(skip)]
    pub map: LineMap,
}

/// Options of [`identify_lines`].
#[derive(Clone, Debug)]
pub struct LineOptions {
    /// Body-line offsets the map covers; by default ±3 motion sizes.
    pub offsets: Option<[f64; 2]>,
    /// Angles and offsets per side of the map.
    pub grid: usize,
    /// Descriptor of the envelopes' candidates.
    pub descriptor: DescriptorKind,
    /// Map minima refined per family.
    pub minima: usize,
    /// Seed of the implicit search.
    pub seed: u64,
}

impl Default for LineOptions {
    fn default() -> Self {
        Self {
            offsets: None,
            grid: 100,
            descriptor: DescriptorKind::Position,
            minima: 3,
            seed: 1,
        }
    }
}

/// The line constraints of `motion` (see the module docs).
///
/// [`crate::error::Error::Degenerate`] when the moving-frame origin does not move;
/// [`crate::error::Error::InvalidOption`] for a bad grid or offsets.
pub fn identify_lines(atlas: &Atlas, motion: &Motion, options: &LineOptions) -> Result<LineReport> {
    let scale = motion_scale(motion);
    let offsets = options.offsets.unwrap_or([-3.0 * scale, 3.0 * scale]);
    let map = line_map(atlas, motion, offsets, options.grid, options.descriptor)?;

    let mut found: Vec<FoundLine> = best_point_line(motion)
        .into_iter()
        .map(|c| FoundLine::new("least-squares", c))
        .collect();
    found.extend(from_map(motion, &map, options));
    found.extend(explicit_search(motion, scale));
    found.extend(along_directions(motion, &found, offsets, scale));
    found.extend(implicit_search(motion, &found, options.seed, scale));
    found.extend(conic_search(motion, offsets, scale));
    found.extend(pencil_members(motion, &found));
    // Round ellipses are circles, which are points for a parallel line.
    let half_cell = PI / options.grid as f64;
    for f in &mut found {
        if is_round(&f.constraint) {
            if let Ok(c) = point_line_near(motion, f.constraint.line().beta, half_cell) {
                f.constraint = c;
            }
        }
    }
    let constraints = rank(&found, scale);
    let ranked: Vec<Ranked<'_>> = constraints
        .iter()
        .map(|r| (r.rank, &r.constraint, r.methods.as_slice()))
        .collect();
    let pencil = pencil(&ranked, scale);
    Ok(LineReport {
        offsets,
        grid: options.grid,
        found,
        constraints,
        pencil,
        map,
    })
}

impl FoundLine {
    fn new(method: &'static str, constraint: LineConstraint) -> Self {
        Self {
            method,
            map_error: None,
            constraint,
        }
    }
}

/// Each family's separated map minima, refined: an ellipse from a direct fit of the
/// line's envelope, a point (or circle) as the line through a fixed point near that angle.
fn from_map(motion: &Motion, map: &LineMap, options: &LineOptions) -> Vec<FoundLine> {
    let half_cell = PI / options.grid as f64;
    let seeds: Vec<(&'static str, BestLine)> = ["point", "circle", "ellipse"]
        .into_iter()
        .flat_map(|f| {
            map.minima(f, options.minima, SEPARATION)
                .into_iter()
                .map(move |b| (f, b))
        })
        .collect();
    seeds
        .par_iter()
        .filter_map(|(family, best)| {
            let constraint = match *family {
                "ellipse" => {
                    let points = envelope(motion, best.line)?;
                    let (center, semi_axes, angle) = algebraic_ellipse(&points)?;
                    let seed = TangentCurve::Ellipse {
                        center: [center.x, center.y],
                        semi_axes,
                        angle,
                    };
                    tangent_line_from(motion, best.line, &seed).ok()?
                }
                _ => point_line_near(motion, best.line.beta, half_cell).ok()?,
            };
            Some(FoundLine {
                map_error: Some(best.error),
                ..FoundLine::new("map", constraint)
            })
        })
        .collect()
}

/// The explicit method for ellipse shapes over a grid of axis ratios (a line that rocks
/// through a small angle touches a short arc, which many ellipses nearly fit), the best
/// few refined with every parameter free.
fn explicit_search(motion: &Motion, scale: f64) -> Vec<FoundLine> {
    let mut explicit: Vec<LineConstraint> = RATIOS
        .par_iter()
        .filter_map(|&ratio| {
            let shape = TangentCurve::Ellipse {
                center: [0.0, 0.0],
                semi_axes: [1.0, ratio],
                angle: 0.0,
            };
            explicit_constraint(motion, &shape, STARTS).ok()
        })
        .filter(|c| plausible(c, scale))
        .collect();
    explicit.sort_by(|a, b| a.error.total_cmp(&b.error));
    explicit.truncate(REFINED);
    explicit
        .par_iter()
        .map(|c| match tangent_line_from(motion, c.line(), &c.fixed) {
            Ok(r) if r.error < c.error => r,
            _ => c.clone(),
        })
        .map(|c| FoundLine::new("explicit", c))
        .collect()
}

/// Along the directions of the best ellipse lines found so far, the offset whose envelope
/// is an ellipse ([`ellipse_line_at`]).
fn along_directions(
    motion: &Motion,
    found: &[FoundLine],
    offsets: [f64; 2],
    scale: f64,
) -> Vec<FoundLine> {
    let mut ellipses: Vec<&LineConstraint> = ellipses(found, scale).collect();
    ellipses.sort_by(|a, b| a.error.total_cmp(&b.error));
    let mut directions: Vec<f64> = Vec::new();
    for c in ellipses {
        let beta = c.line().beta.rem_euclid(PI);
        let near = |b: &f64| {
            let d = (b - beta).rem_euclid(PI);
            d.min(PI - d) < SAME
        };
        if !directions.iter().any(near) && directions.len() < DIRECTIONS {
            directions.push(beta);
        }
    }
    directions
        .par_iter()
        .filter_map(|&beta| ellipse_line_at(motion, beta, offsets))
        .map(|c| FoundLine::new("least-squares", c))
        .collect()
}

/// Angles and offsets of the general dual-conic search's grid.
const CONIC_GRID: [usize; 2] = [36, 31];
/// Its separated minima refined.
const CONIC_SEEDS: usize = 4;

/// Body lines tangent to a hyperbola or a parabola, by the general dual conic
/// ([`super::conic`]): the algebraic fit of every body line of a grid (normal angles over
/// `[0, π)`, offsets over `offsets`), its separated local minima (at least 2 cells apart)
/// refined with the body line free, with `F` free and as a parabola. Refined fits that are
/// ellipses are left to the ellipse methods above.
fn conic_search(motion: &Motion, offsets: [f64; 2], scale: f64) -> Vec<FoundLine> {
    let [na, no] = CONIC_GRID;
    let line = |i: usize, j: usize| {
        crate::kinematics::geom::Line::new(
            PI * i as f64 / na as f64,
            offsets[0] + (offsets[1] - offsets[0]) * j as f64 / (no - 1) as f64,
        )
    };
    let residuals: Vec<f64> = (0..na * no)
        .into_par_iter()
        .map(|k| {
            conic::algebraic_conic(motion, line(k % na, k / na), false)
                .map_or(f64::INFINITY, |(r, _)| r)
        })
        .collect();
    let at = |i: usize, j: usize| residuals[j * na + i];
    let mut cells: Vec<(f64, usize, usize)> = Vec::new();
    for j in 0..no {
        for i in 0..na {
            let e = at(i, j);
            let lower = (j.saturating_sub(1)..(j + 2).min(no))
                .any(|jj| [na - 1, 0, 1].iter().any(|di| at((i + di) % na, jj) < e));
            if e.is_finite() && !lower {
                cells.push((e, i, j));
            }
        }
    }
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut seeds: Vec<(usize, usize)> = Vec::new();
    for (_, i, j) in cells {
        let far = |&(a, b): &(usize, usize)| {
            let di = a.abs_diff(i).min(na - a.abs_diff(i));
            di.max(b.abs_diff(j)) >= 2
        };
        if seeds.iter().all(far) {
            seeds.push((i, j));
            if seeds.len() == CONIC_SEEDS {
                break;
            }
        }
    }
    seeds
        .par_iter()
        .flat_map(|&(i, j)| conic::conic_lines(motion, line(i, j)))
        .filter(|c| matches!(c.family, "hyperbola" | "parabola") && plausible(c, scale))
        .map(|c| FoundLine::new("conic", c))
        .collect()
}

/// The implicit method with the shape of the best ellipse found so far.
fn implicit_search(motion: &Motion, found: &[FoundLine], seed: u64, scale: f64) -> Vec<FoundLine> {
    let Some(best) = ellipses(found, scale).min_by(|a, b| a.error.total_cmp(&b.error)) else {
        return Vec::new();
    };
    let anneal = AnnealOptions {
        restarts: RESTARTS,
        seed,
        ..AnnealOptions::default()
    };
    conic_matrix(&best.fixed)
        .and_then(|c| implicit_constraints(motion, &c, &anneal))
        .unwrap_or_default()
        .into_iter()
        .map(|c| FoundLine::new("implicit", c))
        .collect()
}

/// The plausible ellipse constraints among `found`.
fn ellipses(found: &[FoundLine], scale: f64) -> impl Iterator<Item = &LineConstraint> {
    found
        .iter()
        .map(|f| &f.constraint)
        .filter(move |c| c.family == "ellipse" && plausible(c, scale))
}

/// The pencils of the best line through a point with each ellipse line: their members
/// through the moving-frame origin.
fn pencil_members(motion: &Motion, found: &[FoundLine]) -> Vec<FoundLine> {
    let Some(point) = found
        .iter()
        .map(|f| &f.constraint)
        .filter(|c| c.family == "point")
        .min_by(|a, b| a.error.total_cmp(&b.error))
    else {
        return Vec::new();
    };
    found
        .iter()
        .map(|f| &f.constraint)
        .filter(|c| c.family == "ellipse")
        // (a, b) ∝ (l_P, −l_E) zeroes the offset.
        .filter_map(|e| pencil_member(motion, e, point, point.body_line[2], -e.body_line[2]))
        .map(|c| FoundLine::new("pencil", c))
        .collect()
}

/// The member `a L_E + b L_P` of the pencil of an ellipse constraint `e` and a point
/// constraint `p` (module docs), normalized to a unit normal: the ellipse scaled by `|a|`
/// (after normalization), turned by the angle between the member and `L_E`, and centred
/// where the placed lines say. `None` when `a n_E + b n_P` vanishes or either constraint
/// is of another family.
pub fn pencil_member(
    motion: &Motion,
    e: &LineConstraint,
    p: &LineConstraint,
    a: f64,
    b: f64,
) -> Option<LineConstraint> {
    let (
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        },
        TangentCurve::Point { point },
    ) = (e.fixed, p.fixed)
    else {
        return None;
    };
    let (le, lp) = (e.line(), p.line());
    let n = |g: f64| nalgebra::Vector2::new(g.cos(), g.sin());
    let normal = n(le.beta) * a + n(lp.beta) * b;
    let norm = normal.norm();
    if !(norm > 1e-12 && norm.is_finite()) {
        return None;
    }
    let (a, b) = (a / norm, b / norm);
    let beta = normal.y.atan2(normal.x);
    let line = crate::kinematics::geom::Line::new(beta, a * le.l + b * lp.l);
    // The centre c' with n(β + θ)·c' = a n(β_E + θ)·c_E + b n(β_P + θ)·c for all θ: at
    // θ = 0 and θ = π/2.
    let (ce, cp) = (
        nalgebra::Vector2::new(center[0], center[1]),
        nalgebra::Vector2::new(point[0], point[1]),
    );
    let along = |t: f64| a * n(le.beta + t).dot(&ce) + b * n(lp.beta + t).dot(&cp);
    let c = n(beta) * along(0.0)
        + n(beta + std::f64::consts::FRAC_PI_2) * along(std::f64::consts::FRAC_PI_2);
    let fixed = TangentCurve::Ellipse {
        center: [c.x, c.y],
        semi_axes: [a.abs() * semi_axes[0], a.abs() * semi_axes[1]],
        angle: (angle + beta - le.beta).rem_euclid(PI),
    };
    Some(LineConstraint::new(motion, line, fixed))
}

fn is_round(c: &LineConstraint) -> bool {
    match c.fixed {
        TangentCurve::Circle { .. } => true,
        TangentCurve::Ellipse {
            semi_axes: [a, b], ..
        } => b >= a * (1.0 - ROUND),
        _ => false,
    }
}

/// Whether a constraint is of the motion's size: finite, its curve neither huge nor a
/// point in disguise.
fn plausible(c: &LineConstraint, scale: f64) -> bool {
    let sized = match c.fixed {
        TangentCurve::Ellipse {
            semi_axes: [a, _], ..
        } => a <= LARGEST * scale && a >= scale / LARGEST,
        TangentCurve::Circle { radius, .. } => radius <= LARGEST * scale,
        TangentCurve::Point { point } => point[0].hypot(point[1]).is_finite(),
        TangentCurve::Hyperbola {
            semi_axes: [a, b], ..
        } => a.max(b) <= LARGEST * scale && a >= scale / LARGEST,
        TangentCurve::Parabola { focal_length, .. } => {
            focal_length <= LARGEST * scale && focal_length >= scale / LARGEST
        }
    };
    c.error.is_finite() && sized
}

/// The distinct plausible constraints, best first; near-equal errors go to the simpler
/// (a point before an ellipse).
fn rank(found: &[FoundLine], scale: f64) -> Vec<RankedLine> {
    let mut order: Vec<&FoundLine> = found
        .iter()
        .filter(|f| plausible(&f.constraint, scale))
        .collect();
    let key = |c: &LineConstraint| {
        let simple = if c.family == "point" { 1.0 } else { 2.0 };
        c.error.max(ERROR_FLOOR) * simple
    };
    order.sort_by(|a, b| {
        key(&a.constraint).total_cmp(&key(&b.constraint)).then(
            a.constraint.body_line[2]
                .abs()
                .total_cmp(&b.constraint.body_line[2].abs()),
        )
    });
    let mut out: Vec<RankedLine> = Vec::new();
    for f in order {
        if let Some(same) = out
            .iter_mut()
            .find(|r| same_constraint(&r.constraint, &f.constraint, SAME * scale))
        {
            if !same.methods.contains(&f.method) {
                same.methods.push(f.method);
            }
            continue;
        }
        out.push(RankedLine {
            rank: out.len() + 1,
            constraint: f.constraint.clone(),
            methods: vec![f.method],
            generator: Generator::of(&f.constraint.fixed),
        });
    }
    out
}

/// Whether two constraints are one: the same family and curve, and the same body line
/// (either way round; for a point any parallel offset is the same line family only if
/// the offset agrees too).
pub fn same_constraint(a: &LineConstraint, b: &LineConstraint, tol: f64) -> bool {
    let close = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| (p - q).abs() <= tol);
    let flipped = [-b.body_line[0], -b.body_line[1], -b.body_line[2]];
    let lines = close(&a.body_line, &b.body_line) || close(&a.body_line, &flipped);
    let curves = match (a.fixed, b.fixed) {
        (TangentCurve::Point { point: p }, TangentCurve::Point { point: q }) => close(&p, &q),
        (
            TangentCurve::Ellipse {
                center: c0,
                semi_axes: s0,
                ..
            },
            TangentCurve::Ellipse {
                center: c1,
                semi_axes: s1,
                ..
            },
        ) => close(&c0, &c1) && close(&s0, &s1),
        (
            TangentCurve::Hyperbola {
                center: c0,
                semi_axes: s0,
                ..
            },
            TangentCurve::Hyperbola {
                center: c1,
                semi_axes: s1,
                ..
            },
        ) => close(&c0, &c1) && close(&s0, &s1),
        (
            TangentCurve::Parabola {
                vertex: v0,
                focal_length: f0,
                ..
            },
            TangentCurve::Parabola {
                vertex: v1,
                focal_length: f1,
                ..
            },
        ) => close(&v0, &v1) && (f0 - f1).abs() <= tol,
        _ => false,
    };
    lines && curves
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::{self, CH10_6_ELLIPSE};
    use super::*;
    use crate::kinematics::geom::Point;

    /// Whether `c` is the moving x-axis tangent to the chapter 10.6 ellipse, within 0.5% of
    /// the motion size (0.005 rad for angles).
    fn is_chapter_ellipse(c: &LineConstraint, scale: f64) -> bool {
        let TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } = c.fixed
        else {
            return false;
        };
        let TangentCurve::Ellipse {
            center: c0,
            semi_axes: s0,
            angle: a0,
        } = CH10_6_ELLIPSE
        else {
            unreachable!()
        };
        let tol = 0.005 * scale;
        let turn = (angle - a0).rem_euclid(PI);
        let x_axis = [0.0, 1.0, 0.0];
        let line = (0..3).all(|k| (c.body_line[k] - x_axis[k]).abs() < 0.005)
            || (0..3).all(|k| (c.body_line[k] + x_axis[k]).abs() < 0.005);
        line && (center[0] - c0[0]).hypot(center[1] - c0[1]) < tol
            && (semi_axes[0] - s0[0]).abs() < tol
            && (semi_axes[1] - s0[1]).abs() < tol
            && turn.min(PI - turn) < 0.005
    }

    #[test]
    fn ch10_6_constraints_by_every_method() {
        let motion = synthetic::ch10_6().unwrap();
        let scale = motion_scale(&motion);
        let tol = 0.005 * scale;

        // The circle's line, as its parallel through the centre (closed-form least squares).
        let point = best_point_line(&motion).unwrap();
        assert!(point.error < 1e-9, "{point:?}");
        let p = point.fixed.center();
        assert!((p - Point::new(2.0, -3.0)).norm() < tol, "{point:?}");
        let [c, s, _] = point.body_line;
        assert!((c.abs() - 0.8090).abs() < 0.005 && (s.abs() - 0.5878).abs() < 0.005);
        // Its parallel through the body origin is the chapter's line on the radius-1.5 circle.
        let chapter = point.parallel(&motion, -point.body_line[2]).unwrap();
        let TangentCurve::Circle { radius, .. } = chapter.fixed else {
            panic!("{chapter:?}")
        };
        assert!(
            (radius - 1.5).abs() < tol && chapter.error < 1e-9,
            "{chapter:?}"
        );

        // Every line through the meeting point of the x-axis and the point's line is tangent
        // to a similar ellipse: each method finds one of them, exact, and the pencil's member
        // through the origin is the chapter's.
        let shape = TangentCurve::Ellipse {
            center: [0.0, 0.0],
            semi_axes: [1.0, 0.6],
            angle: 0.0,
        };
        let explicit = explicit_constraint(&motion, &shape, STARTS).unwrap();
        let anneal = AnnealOptions::default();
        let implicit = implicit_constraints(&motion, &conic_matrix(&shape).unwrap(), &anneal)
            .unwrap()
            .remove(0);
        for e in [explicit, implicit] {
            assert!(e.error < 1e-6, "{e:?}");
            let (a, b) = (point.body_line[2], -e.body_line[2]);
            let member = pencil_member(&motion, &e, &point, a, b).unwrap();
            assert!(member.error < 1e-6, "{member:?}");
            assert!(is_chapter_ellipse(&member, scale), "{e:?} -> {member:?}");
        }

        // The whole identification, on a grid with the x-axis on it: the map finds it
        // directly, and it ranks right after the exact point constraint.
        let (_dir, atlas) = super::super::testing::test_atlas();
        let options = LineOptions {
            offsets: Some([-2.0, 2.0]),
            grid: 20,
            ..LineOptions::default()
        };
        let report = identify_lines(&atlas, &motion, &options).unwrap();
        let by_map = report
            .found
            .iter()
            .find(|f| f.method == "map" && is_chapter_ellipse(&f.constraint, scale));
        assert!(by_map.is_some(), "{:#?}", report.found);
        let top = &report.constraints;
        assert_eq!(top[0].constraint.family, "point", "{top:#?}");
        assert!(is_chapter_ellipse(&top[1].constraint, scale), "{top:#?}");
        assert!(top[1].methods.contains(&"map"), "{top:#?}");
        assert!(
            matches!(top[1].generator, Generator::ConicGenerator { crank, .. } if (crank - 2.5).abs() < tol)
        );
        // Ranks are consecutive and errors recomputable.
        for (k, r) in top.iter().enumerate() {
            assert_eq!(r.rank, k + 1);
            assert_eq!(
                r.constraint.error,
                super::super::line_constraint_error(&motion, &r.constraint)
            );
        }
    }
}
