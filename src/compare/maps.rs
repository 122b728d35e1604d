//! The descriptor error maps of chapter 9.7 (Figs. 9.9–9.12): for every point of a grid over
//! the moving body, the chapter 9 distance between its trajectory's descriptor and that of
//! each of four constraint curves, one map per curve and descriptor kind.

use rayon::prelude::*;
use serde::Serialize;

use super::{kind_name, median};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;
use crate::library::family::FamilyKind;
use crate::shape::curve::Curve;
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions};

/// The four constraint curves of chapter 9.7, in the rows' order: the unit circle, a
/// circular arc of central angle 2 rad, the ellipse of semi-axes 1 and 0.6, a segment.
pub fn chapter_9_constraints() -> Result<Vec<(FamilyKind, Curve)>> {
    Ok(vec![
        (FamilyKind::Circle, FamilyKind::Circle.curve(&[])?),
        (FamilyKind::Arc, FamilyKind::Arc.curve(&[2.0])?),
        (FamilyKind::Ellipse, FamilyKind::Ellipse.curve(&[0.6])?),
        (FamilyKind::Line, FamilyKind::Line.curve(&[])?),
    ])
}

/// One error map of [`descriptor_maps`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DescriptorMap {
    /// The constraint curve's family.
    pub constraint: FamilyKind,
    /// The descriptor kind.
    #[serde(serialize_with = "kind_name")]
    pub descriptor: DescriptorKind,
    /// Distances, index `iy * grid + ix`; NaN where the trajectory has no descriptor.
    #[serde(skip)]
    pub values: Vec<f64>,
    /// The grid point of the smallest distance and that distance.
    pub best: Option<([f64; 2], f64)>,
    /// The median distance over the grid.
    pub median: Option<f64>,
    /// The map's contrast `(median - best) / (median + best)`: near 1 when the best point
    /// stands out from the rest of the body, near 0 when the map is flat.
    pub contrast: Option<f64>,
}

/// Descriptor distance maps (Figs. 9.9–9.12): for every point of a `grid` x `grid` lattice
/// spanning the body `region` corner to corner, the chapter 9 distance
/// `min_lambda |FD_a - lambda FD_b|` (eq. 9.10, [`Descriptor::distance`]) between the
/// constraint curve's descriptor `a` and the point's trajectory's descriptor `b`, with
/// `harmonics` harmonics; for the position kind the smaller of both trajectory directions.
/// Constraints by rows ([`chapter_9_constraints`]), kinds in [`DescriptorKind::ALL`] order.
/// Grid points run in parallel, collected by index.
pub fn descriptor_maps(
    motion: &Motion,
    region: [f64; 4],
    grid: usize,
    harmonics: usize,
) -> Result<Vec<DescriptorMap>> {
    let [x0, y0, x1, y1] = region;
    let fine = region.iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1;
    if !(fine && (2..=1000).contains(&grid)) {
        return Err(Error::InvalidOption(format!(
            "maps need a region x0 < x1, y0 < y1 and 2 to 1000 grid points per side, got {region:?}, {grid}"
        )));
    }
    let options = DescriptorOptions {
        samples: 256,
        harmonics,
    };
    options.validate()?;
    let constraints = chapter_9_constraints()?;
    let standard: Vec<Vec<Descriptor>> = constraints
        .iter()
        .map(|(_, c)| {
            DescriptorKind::ALL
                .iter()
                .map(|&k| Descriptor::of(k, c, &options))
                .collect::<Result<_>>()
        })
        .collect::<Result<_>>()?;
    let at = |i: usize| {
        let (ix, iy) = (i % grid, i / grid);
        let t = |k: usize| k as f64 / (grid - 1) as f64;
        Point::new(x0 + (x1 - x0) * t(ix), y0 + (y1 - y0) * t(iy))
    };
    // Per grid point: distances [row][kind].
    let cells: Vec<[[f64; 4]; 4]> = (0..grid * grid)
        .into_par_iter()
        .map(|i| {
            crate::cancel::check()?;
            let mut out = [[f64::NAN; 4]; 4];
            let Ok(curve) = Curve::new(motion.trajectory(at(i)), motion.is_closed()) else {
                return Ok(out);
            };
            for (ki, &kind) in DescriptorKind::ALL.iter().enumerate() {
                let Ok(fd) = Descriptor::of(kind, &curve, &options) else {
                    continue;
                };
                if fd.values.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                for (row, std) in standard.iter().enumerate() {
                    let mut d = std[ki].distance(&fd);
                    if kind == DescriptorKind::Position {
                        let rev = Descriptor {
                            values: fd.values.iter().rev().copied().collect(),
                            ..fd.clone()
                        };
                        d = d.min(std[ki].distance(&rev));
                    }
                    out[row][ki] = d;
                }
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    let mut maps = Vec::new();
    for (row, (family, _)) in constraints.iter().enumerate() {
        for (ki, &kind) in DescriptorKind::ALL.iter().enumerate() {
            let values: Vec<f64> = cells.iter().map(|c| c[row][ki]).collect();
            let best = values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
                .map(|(i, v)| {
                    let p = at(i);
                    ([p.x, p.y], *v)
                });
            let median = median(values.iter().copied().filter(|v| v.is_finite()).collect());
            let contrast = match (best, median) {
                (Some((_, b)), Some(m)) if m + b > 0.0 => Some((m - b) / (m + b)),
                _ => None,
            };
            maps.push(DescriptorMap {
                constraint: *family,
                descriptor: kind,
                values,
                best,
                median,
                contrast,
            });
        }
    }
    Ok(maps)
}
