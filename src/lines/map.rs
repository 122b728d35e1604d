//! Line error maps (chapter 10.2 with the machinery of chapter 8.5): for every body line of
//! a grid over normal angles `β ∈ [0, π)` and offsets `l`, how well its motion follows each
//! line-constraint family.
//!
//! - `point`: the body line through a fixed point. For a given line the best fixed point is
//!   linear least squares; the map shows its RMS distance to the placed lines over the
//!   motion size (the constraint error itself).
//! - `circle` and `ellipse`: the line's envelope (eqs. 10.8–10.9) is matched against the
//!   library's circle and ellipse families like a point trajectory (the descriptor's
//!   candidates aligned exactly, [`crate::shape::align`]); the map shows the alignment error.
//!   Lines whose envelope shrinks to a point are the `point` family's and are marked
//!   degenerate; lines that stop turning somewhere have an envelope point at infinity and
//!   are undefined.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use nalgebra::{Matrix2, Vector2};
use rayon::prelude::*;

use super::TangentCurve;
use crate::error::{Error, Result};
use crate::identify::error_map::{chunks, path_length, Matcher};
use crate::identify::motion_scale;
use crate::kinematics::geom::{Line, Point};
use crate::kinematics::motion::Motion;
use crate::library::atlas::Atlas;
use crate::limits::GRID;
use crate::shape::curve::Curve;
use crate::shape::descriptor::DescriptorKind;

/// The library families an envelope is matched against.
const ENVELOPE_FAMILIES: &[&str] = &["circle", "ellipse"];
/// Library entries aligned per envelope beyond each simple family's nearest.
const NEAREST: usize = 1;
/// An envelope shorter than this many motion sizes is a point.
const STILL: f64 = 1e-6;

/// The best line of one family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestLine {
    /// The body line.
    pub line: Line,
    /// Its grid cell `[i_angle, i_offset]`.
    pub cell: [usize; 2],
    /// The map's value there.
    pub error: f64,
}

/// Line errors over a grid of body lines, one grid per family.
#[derive(Clone, Debug, PartialEq)]
pub struct LineMap {
    /// Body-line offsets `[l0, l1)`.
    pub offsets: [f64; 2],
    /// Angles and offsets per side: angles `π i / grid` over `[0, π)`, offsets
    /// `l0 + (l1 − l0) j / grid` over `[l0, l1)` (so a symmetric range has `l = 0`).
    pub grid: usize,
    /// The descriptor kind that chose the envelopes' candidates.
    pub kind: DescriptorKind,
    /// Family → values at the grid lines, index `i_offset * grid + i_angle`. NaN where
    /// undefined, infinite where the family had no candidate.
    pub errors: BTreeMap<&'static str, Vec<f64>>,
    /// Lines whose envelope is (nearly) a point.
    pub degenerate: Vec<bool>,
    /// Family → its best line.
    pub best: BTreeMap<&'static str, BestLine>,
}

impl LineMap {
    /// The body line of cell `(i_angle, i_offset)`.
    pub fn line(&self, i: usize, j: usize) -> Line {
        grid_line(self.offsets, self.grid, i, j)
    }

    /// The map's region as a picture: `[0°, l0, last angle in degrees, last offset]`.
    pub fn region_degrees(&self) -> [f64; 4] {
        let last = self.line(self.grid - 1, self.grid - 1);
        [0.0, self.offsets[0], last.beta.to_degrees(), last.l]
    }

    /// Up to `count` local minima of `family`, best first, farther apart than
    /// `separation` cells.
    pub fn minima(&self, family: &str, count: usize, separation: usize) -> Vec<BestLine> {
        let Some(errors) = self.errors.get(family) else {
            return Vec::new();
        };
        let n = self.grid;
        let at = |i: usize, j: usize| errors[j * n + i];
        let mut cells: Vec<(f64, usize, usize)> = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let e = at(i, j);
                if !e.is_finite() {
                    continue;
                }
                // Angles wrap: (β + π, −l) is the same line, so across the seam the
                // neighbour has the mirrored offset (on the grid when the offsets are
                // symmetric: l_{n−j} = −l_j).
                let lower = [-1i64, 0, 1].iter().any(|&di| {
                    (j.saturating_sub(1)..(j + 2).min(n)).any(|jj| {
                        let ii = i as i64 + di;
                        let (ii, jj) = if ii < 0 {
                            (n - 1, n - jj)
                        } else if ii as usize >= n {
                            (0, n - jj)
                        } else {
                            (ii as usize, jj)
                        };
                        jj < n && at(ii, jj) < e
                    })
                });
                if !lower {
                    cells.push((e, i, j));
                }
            }
        }
        cells.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut out: Vec<BestLine> = Vec::new();
        for (error, i, j) in cells {
            let far = |b: &BestLine| {
                let di = b.cell[0].abs_diff(i).min(n - b.cell[0].abs_diff(i));
                di.max(b.cell[1].abs_diff(j)) >= separation
            };
            if out.iter().all(far) {
                out.push(BestLine {
                    line: self.line(i, j),
                    cell: [i, j],
                    error,
                });
                if out.len() == count {
                    break;
                }
            }
        }
        out
    }
}

/// Body line `(i, j)` of the grid: normal angle `π i / grid`, offset
/// `l0 + (l1 − l0) j / grid`.
fn grid_line(offsets: [f64; 2], grid: usize, i: usize, j: usize) -> Line {
    let t = |k: usize| k as f64 / grid as f64;
    Line::new(PI * t(i), offsets[0] + (offsets[1] - offsets[0]) * t(j))
}

/// What one grid line gave.
enum Cell {
    Degenerate(f64),
    Values(f64, Vec<(&'static str, f64)>),
}

/// The line map of `motion` over `grid` angles × `grid` offsets in `offsets`, envelope
/// candidates by `kind` (see the module docs). Lines are evaluated in parallel and
/// collected by index.
///
/// [`Error::InvalidOption`] for `grid` outside `2..=1000` or offsets not finite and
/// increasing; store errors are passed on.
pub fn line_map(
    atlas: &Atlas,
    motion: &Motion,
    offsets: [f64; 2],
    grid: usize,
    kind: DescriptorKind,
) -> Result<LineMap> {
    if !GRID.contains(&grid) {
        return Err(Error::InvalidOption(format!(
            "a line map needs {} to {} lines per side, got {grid}",
            GRID.start(),
            GRID.end()
        )));
    }
    if !(offsets.iter().all(|v| v.is_finite()) && offsets[0] < offsets[1]) {
        return Err(Error::InvalidOption(format!(
            "line offsets are [l0, l1] with finite l0 < l1, got {offsets:?}"
        )));
    }
    crate::identify::least_squares::check_scale(motion)?;
    let scale = motion_scale(motion);
    let matcher = Matcher::new(atlas, kind, NEAREST, true, Some(ENVELOPE_FAMILIES))?;
    let closed = motion.is_closed();
    let mut cells = Vec::with_capacity(grid * grid);
    for chunk in chunks(grid * grid, motion.poses().len()) {
        // Each line's point error and envelope: `None` if it shrinks to a point, else its
        // curve if it has one.
        let described: Vec<(f64, Option<Option<Curve>>)> = chunk
            .into_par_iter()
            .map(|cell| {
                crate::cancel::check()?;
                let line = grid_line(offsets, grid, cell % grid, cell / grid);
                let point = point_error(motion, line) / scale;
                let curve = match envelope(motion, line) {
                    None => Some(None),
                    Some(e) if path_length(&e, closed) <= STILL * scale => None,
                    Some(e) => Some(Curve::new(e, closed).ok()),
                };
                Ok((point, curve))
            })
            .collect::<Result<_>>()?;
        let curves: Vec<Curve> = described
            .iter()
            .filter_map(|d| d.1.clone().flatten())
            .collect();
        let mut matched = matcher.matches_many(&curves)?.into_iter();
        cells.extend(described.into_iter().map(|(point, curve)| match curve {
            None => Cell::Degenerate(point),
            Some(None) => Cell::Values(point, Vec::new()),
            Some(Some(_)) => {
                let found = matched
                    .next()
                    .flatten()
                    .map(|m| m.into_iter().map(|(f, (e, _, _))| (f, e)).collect());
                Cell::Values(point, found.unwrap_or_default())
            }
        }));
    }

    let mut errors: BTreeMap<&'static str, Vec<f64>> = ["point", "circle", "ellipse"]
        .into_iter()
        .map(|f| (f, vec![f64::NAN; grid * grid]))
        .collect();
    let mut degenerate = vec![false; grid * grid];
    for (k, cell) in cells.into_iter().enumerate() {
        match cell {
            Cell::Degenerate(point) => {
                degenerate[k] = true;
                errors.entry("point").or_default()[k] = point;
            }
            Cell::Values(point, found) => {
                errors.entry("point").or_default()[k] = point;
                for f in ENVELOPE_FAMILIES {
                    let v = found
                        .iter()
                        .find(|(g, _)| g == f)
                        .map_or(f64::INFINITY, |(_, e)| *e);
                    errors.entry(f).or_default()[k] = v;
                }
            }
        }
    }
    // Undefined envelope: leave NaN in the envelope families.
    let best = errors
        .iter()
        .filter_map(|(&family, values)| {
            let (k, &error) = values
                .iter()
                .enumerate()
                .filter(|(_, e)| e.is_finite())
                .min_by(|a, b| a.1.total_cmp(b.1))?;
            let (i, j) = (k % grid, k / grid);
            Some((
                family,
                BestLine {
                    line: grid_line(offsets, grid, i, j),
                    cell: [i, j],
                    error,
                },
            ))
        })
        .collect();
    Ok(LineMap {
        offsets,
        grid,
        kind,
        errors,
        degenerate,
        best,
    })
}

/// The RMS distance from the best fixed point to the placed `line` (least squares over the
/// point, the line fixed).
pub fn point_error(motion: &Motion, line: Line) -> f64 {
    let placed: Vec<Line> = motion.line_trajectory(line);
    let (mut m, mut v) = (Matrix2::zeros(), Vector2::zeros());
    for l in &placed {
        let n = Vector2::new(l.beta.cos(), l.beta.sin());
        m += n * n.transpose();
        v += n * l.l;
    }
    let p = m
        .try_inverse()
        .map(|inv| inv * v)
        .unwrap_or_else(Vector2::zeros);
    let fixed = TangentCurve::Point { point: [p.x, p.y] };
    (placed
        .iter()
        .map(|l| fixed.distance(l).powi(2))
        .sum::<f64>()
        / placed.len() as f64)
        .sqrt()
}

/// The envelope of `line` with its points, if it is finite everywhere.
pub fn envelope(motion: &Motion, line: Line) -> Option<Vec<Point>> {
    motion.envelope(line).into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::super::synthetic;
    use super::*;

    #[test]
    fn ch10_6_map_finds_the_ellipse_and_the_circle_lines() {
        let (_dir, atlas) = super::super::testing::test_atlas();
        let motion = synthetic::ch10_6().unwrap();
        // 9° steps: the x-axis is cell (10, 10), the circle's line (144°, 0) cell (16, 10).
        let map = line_map(&atlas, &motion, [-2.0, 2.0], 20, DescriptorKind::Position).unwrap();
        let minima = map.minima("ellipse", 5, 2);
        assert_eq!(minima[0].cell, [10, 10], "{minima:?}");
        assert!(minima[0].error < 1e-3, "{minima:?}");
        assert_eq!(map.best["ellipse"], minima[0]);
        assert!(minima.windows(2).all(|w| w[0].error <= w[1].error));
        // Every parallel of the circle's line envelops a concentric circle...
        let column: Vec<f64> = (0..20).map(|j| map.errors["circle"][j * 20 + 16]).collect();
        let round = column.iter().filter(|e| **e < 1e-2).count();
        assert!(round >= 15, "{column:?}");
        // ... and the one through the centre passes through a point: l = n·d at the offset
        // whose placed lines meet (2, −3), 1.5 from the body origin's parallel.
        let point = map.best["point"];
        assert_eq!(point.cell[0], 16, "{point:?}");
        assert!((point.line.l.abs() - 1.5).abs() < 0.11, "{point:?}");
        assert!(point.error < 0.05, "{point:?}");

        assert!(line_map(&atlas, &motion, [1.0, 1.0], 20, DescriptorKind::Position).is_err());
        assert!(line_map(&atlas, &motion, [0.0, 1.0], 1, DescriptorKind::Position).is_err());
    }
}
