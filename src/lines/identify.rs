//! Line constraints of a task motion, found three ways (chapter 10) and ranked:
//!
//! 1. **Map** ([`line_map`]): every body line of a grid over angles and offsets; its
//!    envelope matched against the library's circles and ellipses, and its best fixed
//!    point. Each family's separated minima are refined: ellipses on the exact tangency
//!    gap ([`tangent_line_from`], started from a direct ellipse fit of the envelope), and
//!    points (or circles, which are points for a parallel line) in closed form.
//! 2. **Explicit** least squares with the shift search (eqs. 10.15–10.26,
//!    [`explicit_constraint`]), given the shape of the map's best ellipse.
//! 3. **Implicit** dual-conic search by simulated annealing with restarts (eqs.
//!    10.30–10.35, [`implicit_constraints`]), with the same shape.
//!
//! Plus the closed-form line through a fixed point over all body lines
//! ([`best_point_line`]). Each constraint comes with the dyad that realizes it
//! ([`Generator`], Fig. 10.1).

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::Serialize;

use super::explicit::explicit_constraint;
use super::implicit::{conic_matrix, implicit_constraints, AnnealOptions};
use super::least_squares::{best_point_line, point_line_near, tangent_line_from};
use super::map::{envelope, line_map, LineMap};
use super::{LineConstraint, TangentCurve};
use crate::atlas::Atlas;
use crate::descriptor::DescriptorKind;
use crate::identify::ellipse::algebraic_ellipse;
use crate::identify::motion_scale;
use crate::motion::Motion;
use crate::Result;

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
/// Map minima refined per family, at least this many cells apart.
const SEPARATION: usize = 3;

/// How each line constraint was found.
#[derive(Clone, Debug, Serialize)]
pub struct FoundLine {
    /// `map`, `least-squares`, `explicit` or `implicit`.
    pub method: &'static str,
    /// The map's value at the seed line, for map results.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_error: Option<f64>,
    /// The constraint.
    pub constraint: LineConstraint,
}

/// The single dyad that keeps a body line on its constraint (Fig. 10.1; README names).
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
/// [`crate::Error::Degenerate`] when the moving-frame origin does not move;
/// [`crate::Error::InvalidOption`] for a bad grid or offsets.
pub fn identify_lines(atlas: &Atlas, motion: &Motion, options: &LineOptions) -> Result<LineReport> {
    let scale = motion_scale(motion);
    let offsets = options
        .offsets
        .unwrap_or([-3.0 * scale, 3.0 * scale]);
    let map = line_map(atlas, motion, offsets, options.grid, options.descriptor)?;
    let half_cell = PI / options.grid as f64;

    let mut found: Vec<FoundLine> = Vec::new();
    if let Ok(c) = best_point_line(motion) {
        found.push(FoundLine {
            method: "least-squares",
            map_error: None,
            constraint: c,
        });
    }
    let seeds: Vec<(&'static str, super::map::BestLine)> = ["point", "circle", "ellipse"]
        .into_iter()
        .flat_map(|f| {
            map.minima(f, options.minima, SEPARATION)
                .into_iter()
                .map(move |b| (f, b))
        })
        .collect();
    let from_map: Vec<FoundLine> = seeds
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
                method: "map",
                map_error: Some(best.error),
                constraint,
            })
        })
        .collect();
    found.extend(from_map);

    // The shape of the best ellipse so far drives the explicit and implicit searches.
    let shape = found
        .iter()
        .filter(|f| plausible(&f.constraint, scale))
        .filter(|f| f.constraint.family == "ellipse")
        .min_by(|a, b| a.constraint.error.total_cmp(&b.constraint.error))
        .map(|f| f.constraint.fixed);
    if let Some(shape) = shape {
        let (explicit, implicit) = rayon::join(
            || explicit_constraint(motion, &shape, STARTS).ok(),
            || {
                let anneal = AnnealOptions {
                    restarts: RESTARTS,
                    seed: options.seed,
                    ..AnnealOptions::default()
                };
                conic_matrix(&shape)
                    .and_then(|c| implicit_constraints(motion, &c, &anneal))
                    .unwrap_or_default()
            },
        );
        found.extend(explicit.map(|c| FoundLine {
            method: "explicit",
            map_error: None,
            constraint: c,
        }));
        found.extend(implicit.into_iter().map(|c| FoundLine {
            method: "implicit",
            map_error: None,
            constraint: c,
        }));
    }
    // Round ellipses are circles, which are points for a parallel line.
    for f in &mut found {
        if is_round(&f.constraint) {
            if let Ok(c) = point_line_near(motion, f.constraint.line().beta, half_cell) {
                f.constraint = c;
            }
        }
    }
    let constraints = rank(&found, scale);
    Ok(LineReport {
        offsets,
        grid: options.grid,
        found,
        constraints,
        map,
    })
}

fn is_round(c: &LineConstraint) -> bool {
    match c.fixed {
        TangentCurve::Circle { .. } => true,
        TangentCurve::Ellipse {
            semi_axes: [a, b], ..
        } => b >= a * (1.0 - ROUND),
        TangentCurve::Point { .. } => false,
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
        c.error.max(1e-9) * simple
    };
    order.sort_by(|a, b| key(&a.constraint).total_cmp(&key(&b.constraint)));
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
        _ => false,
    };
    lines && curves
}
