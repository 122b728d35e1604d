//! A motion query's constraints (steps 1 and 2 of [`super`]): each family's separated minima
//! of the error map seed exact least-squares fits, beside the region-wide searches and the
//! closed-form dyads of all the poses ([`exact_dyads`]: every body point on an exact circle
//! or line, however little of it the motion sweeps); repeats are merged.

use std::sync::atomic::{AtomicUsize, Ordering};

use num_complex::Complex64;

use rayon::prelude::*;

use crate::error::Result;
use crate::identify::{
    best_circle_point, best_coupler_point, best_ellipse_point, circle_point_from, constraint_error,
    ellipse_points, exact_dyads, line_point_from, line_points, motion_scale, ErrorMap, FixedCurve,
    PointConstraint,
};
use crate::kinematics::geom::{Equiform, Point};
use crate::kinematics::motion::Motion;
use crate::library::atlas::{Atlas, Directions};
use crate::library::family::FamilyKind;
use crate::library::mechanism::Mechanism;
use crate::mechanism::fit::{refine, RefineOptions};
use crate::query::path::normalize;
use crate::shape::align::{align, curve_spectrum, AlignOptions};
use crate::shape::curve::Curve;
use crate::shape::descriptor::index_vector;
use crate::shape::descriptor::DescriptorOptions;

use super::{Identified, MapBest, MotionQueryOptions};

/// Circle and arc minima refined on an open motion, at least.
const OPEN_ARC_MINIMA: usize = 8;

/// Map minima closer than this fraction of the region's diagonal are one.
const MINIMA_SEPARATION: f64 = 0.05;

/// Constraints whose body points are closer than this fraction of the motion size are one.
pub(super) const SAME_POINT: f64 = 1e-3;

/// Line points of separated directions searched over the region ([`line_points`]).
const LINE_POINTS: usize = 2;

/// Refinement steps of a coupler-curve constraint's four-bar.
const FOUR_BAR_ITERATIONS: usize = 20;

/// Circles and ellipses larger than this many motion sizes are lines in all but name.
const LARGEST: f64 = 100.0;

/// Ellipses whose axes differ by less than this fraction are circles.
const ROUND: f64 = 1e-3;

/// The distinct constraints of the motion, best first: refined from the map's minima and
/// found by the region-wide searches (the latter also returned alone).
pub(super) fn constraints(
    atlas: &Atlas,
    motion: &Motion,
    map: &ErrorMap,
    region: [f64; 4],
    options: &MotionQueryOptions,
    unusable: &AtomicUsize,
) -> Result<(Vec<PointConstraint>, Vec<PointConstraint>)> {
    let scale = motion_scale(motion);
    let diagonal = (region[2] - region[0]).hypot(region[3] - region[1]);
    let separation = MINIMA_SEPARATION * diagonal;
    let seeds = |family: &str| minima(map, family, options.minima, separation);

    // Constraints refined from the map's minima, each family in parallel. On an open motion
    // a rocker that swings little has a long, flat valley of near-arcs in its map, whose
    // grid minima are many: more of them seed the circle and arc fits.
    let arcs = if motion.is_closed() {
        options.minima
    } else {
        options.minima.max(OPEN_ARC_MINIMA)
    };
    let circle_seeds: Vec<Point> = minima(map, "circle", arcs, separation)
        .into_iter()
        .chain(minima(map, "arc", arcs, separation))
        .collect();
    let four_bar_seeds: Vec<Point> = seeds(FamilyKind::FourBar.name());
    // Each seed's fit is one step of cancellable work (`crate::cancel`).
    let each = |fit: &dyn Fn(Point) -> Option<PointConstraint>, seeds: &[Point]| {
        let mut found = Vec::new();
        for p in seeds {
            crate::cancel::check()?;
            found.extend(fit(*p));
        }
        Ok(found)
    };
    type Job<'a> = Box<dyn Fn() -> Result<Vec<PointConstraint>> + Sync + Send + 'a>;
    let refine_from_map = || -> Result<Vec<PointConstraint>> {
        let jobs: Vec<Job<'_>> = vec![
            Box::new(|| each(&|p| circle_point_from(motion, p).ok(), &circle_seeds)),
            Box::new(|| each(&|p| line_point_from(motion, p).ok(), &seeds("line"))),
            // The map's minima of a rocker that swings little lie along a long, flat valley
            // and may all miss its pin; the closed-form dyads do not depend on the map.
            Box::new(|| {
                crate::cancel::check()?;
                Ok(exact_dyads(motion))
            }),
            Box::new(|| {
                crate::cancel::check()?;
                Ok(ellipse_points(motion, &seeds("ellipse")).unwrap_or_default())
            }),
            Box::new(|| {
                four_bar_seeds
                    .par_iter()
                    .map(|p| {
                        crate::cancel::check()?;
                        Ok(four_bar_point(atlas, motion, *p, options, unusable)
                            .ok()
                            .flatten())
                    })
                    .collect::<Result<Vec<_>>>()
                    .map(|found| found.into_iter().flatten().collect())
            }),
        ];
        let found = jobs
            .par_iter()
            .map(|job| job())
            .collect::<Result<Vec<_>>>()?;
        Ok(found.into_iter().flatten().collect())
    };
    // The least-squares searches over the region, without the map.
    let search_region = || -> Result<Vec<PointConstraint>> {
        // The coupler curve given to its search is the map's best four-bar, unplaced.
        let coupler = || {
            let entry = atlas
                .entry(map.best.get(FamilyKind::FourBar.name())?.entry)
                .inspect_err(|_| {
                    unusable.fetch_add(1, Ordering::Relaxed);
                })
                .ok()?;
            let curve =
                Mechanism::place(entry.family, &entry.params, &Equiform::identity()).ok()?;
            best_coupler_point(motion, &curve, region).ok()
        };
        // Two lines: an elliptical trammel has a line point in every direction, and its
        // two sliders must be found apart (`line_points`).
        let searches: [&(dyn Fn() -> Vec<PointConstraint> + Sync); 4] = [
            &|| best_circle_point(motion, region).into_iter().collect(),
            &|| line_points(motion, LINE_POINTS).unwrap_or_default(),
            &|| {
                best_ellipse_point(motion, region, &[])
                    .into_iter()
                    .collect()
            },
            &|| coupler().into_iter().collect(),
        ];
        searches
            .par_iter()
            .map(|search| {
                crate::cancel::check()?;
                Ok(search())
            })
            .collect::<Result<Vec<_>>>()
            .map(|found| found.into_iter().flatten().collect::<Vec<_>>())
    };
    let (pool, least_squares) = rayon::join(refine_from_map, search_region);
    let (mut pool, least_squares) = (pool?, least_squares?);
    crate::cancel::check()?;
    pool.extend(least_squares.iter().cloned());
    // A least-squares fit may run away from the region (a circle point running off to
    // a huge radius is a line point): keep body points near the region and curves of the
    // motion's size; an ellipse with equal axes is a circle, found as one.
    let near = |p: [f64; 2]| {
        let (cx, cy) = (0.5 * (region[0] + region[2]), 0.5 * (region[1] + region[3]));
        (p[0] - cx).hypot(p[1] - cy) <= diagonal
    };
    pool.retain(|c| {
        let sized = match c.fixed {
            FixedCurve::Circle { radius, .. } | FixedCurve::Arc { radius, .. } => {
                radius <= LARGEST * scale
            }
            FixedCurve::Ellipse {
                semi_axes: [a, b], ..
            } => a <= LARGEST * scale && b < a * (1.0 - ROUND),
            _ => true,
        };
        c.error.is_finite() && sized && near(c.body_point)
    });
    pool.sort_by(|a, b| a.error.total_cmp(&b.error));
    let mut distinct: Vec<PointConstraint> = Vec::new();
    for c in pool {
        if !distinct
            .iter()
            .any(|d| same_constraint(d, &c, SAME_POINT * scale))
        {
            distinct.push(c);
        }
    }
    Ok((distinct, least_squares))
}

/// Up to `count` local minima of `family`'s map (no smaller neighbour), smallest first, at
/// least `separation` apart.
pub(super) fn minima(map: &ErrorMap, family: &str, count: usize, separation: f64) -> Vec<Point> {
    let Some(errors) = map.errors.get(family) else {
        return Vec::new();
    };
    let n = map.grid;
    let mut cells: Vec<(f64, usize, usize)> = Vec::new();
    for iy in 0..n {
        for ix in 0..n {
            let e = errors[iy * n + ix];
            if !e.is_finite() {
                continue;
            }
            let lower = (iy.saturating_sub(1)..(iy + 2).min(n)).any(|jy| {
                (ix.saturating_sub(1)..(ix + 2).min(n)).any(|jx| errors[jy * n + jx] < e)
            });
            if !lower {
                cells.push((e, ix, iy));
            }
        }
    }
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<Point> = Vec::new();
    for (_, ix, iy) in cells {
        let p = map.body_point(ix, iy);
        if out.iter().all(|q| (p - q).norm() >= separation) {
            out.push(p);
            if out.len() == count {
                break;
            }
        }
    }
    out
}

/// The four-bar coupler curve that body point `p`'s trajectory follows: its nearest library
/// four-bars aligned, the best placed and refined on the trajectory. `None` when no
/// four-bar entry is among the candidates.
fn four_bar_point(
    atlas: &Atlas,
    motion: &Motion,
    p: Point,
    options: &MotionQueryOptions,
    unusable: &AtomicUsize,
) -> Result<Option<PointConstraint>> {
    let path = motion.trajectory(p);
    let task = normalize(&path);
    let curve = Curve::new(task.points.clone(), motion.is_closed())?;
    let info = atlas.info();
    let descriptor_options = DescriptorOptions {
        samples: info.samples,
        harmonics: info.harmonics,
    };
    let Some(query) = index_vector(&curve, options.descriptor, &descriptor_options) else {
        return Ok(None);
    };
    let target = curve_spectrum(&curve, info.samples)?;
    let mut best: Option<(f64, Mechanism)> = None;
    for id in atlas.candidates(options.descriptor, &query, 8, Directions::Each, 0, None)? {
        let Ok(entry) = atlas.entry(id) else {
            unusable.fetch_add(1, Ordering::Relaxed);
            continue;
        };
        if entry.family != FamilyKind::FourBar {
            continue;
        }
        let Ok(curve) = entry.curve() else {
            unusable.fetch_add(1, Ordering::Relaxed);
            continue;
        };
        let Ok(found) = curve_spectrum(&curve, info.samples)
            .and_then(|s| align(&target, &s, &AlignOptions::default()))
        else {
            continue;
        };
        if best.as_ref().is_none_or(|b| found.error < b.0) {
            if let Ok(m) = Mechanism::place(entry.family, &entry.params, &found.transform) {
                best = Some((found.error, m));
            }
        }
    }
    let Some((_, mechanism)) = best else {
        return Ok(None);
    };
    let options = RefineOptions {
        iterations: FOUR_BAR_ITERATIONS,
        ..RefineOptions::default()
    };
    let refined = refine(&task.points, &mechanism, &options);
    let placed = refined.transformed(Complex64::new(task.scale, 0.0), task.center)?;
    let mut constraint = PointConstraint {
        family: FamilyKind::FourBar.name(),
        body_point: [p.x, p.y],
        fixed: FixedCurve::FourBar { mechanism: placed },
        error: 0.0,
        undetermined: false,
    };
    constraint.error = constraint_error(motion, &constraint);
    Ok(Some(constraint))
}

/// Whether two constraints are the same: one family, body points within `tol`.
pub(super) fn same_constraint(a: &PointConstraint, b: &PointConstraint, tol: f64) -> bool {
    let family = |c: &PointConstraint| {
        if c.family == "arc" {
            "circle"
        } else {
            c.family
        }
    };
    family(a) == family(b)
        && (a.body_point[0] - b.body_point[0]).hypot(a.body_point[1] - b.body_point[1]) <= tol
}

pub(super) fn identify_report(
    map: &ErrorMap,
    constraints: &[PointConstraint],
    least_squares: &[PointConstraint],
    scale: f64,
) -> Vec<Identified> {
    ["circle", "arc", "line", "ellipse", "four-bar"]
        .into_iter()
        .map(|family| {
            let refined = constraints.iter().find(|c| c.family == family).cloned();
            let ls = least_squares.iter().find(|c| c.family == family).cloned();
            let agreement = refined.as_ref().zip(ls.as_ref()).map(|(a, b)| {
                (a.body_point[0] - b.body_point[0]).hypot(a.body_point[1] - b.body_point[1]) / scale
            });
            Identified {
                family,
                map: map.best.get(family).map(|b| MapBest {
                    body_point: b.body_point,
                    alignment_error: b.alignment.error,
                }),
                refined,
                least_squares: ls,
                agreement,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::identify::testing::crank_rocker;
    use crate::shape::descriptor::DescriptorKind;

    /// An open 40% of the chapter 7.6 crank-rocker's motion and a map that offers no minima
    /// (as when every grid minimum of a rocker's long, flat valley misses its pin): both
    /// pins are still among the constraints, exact, each on its pivot.
    #[test]
    fn both_pins_are_found_without_the_maps_minima() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("tiny.kinatlas");
        let preset = crate::library::preset::Preset::named("tiny").unwrap();
        crate::library::build::build(&preset, &file, &|_| {}).unwrap();
        let atlas = Atlas::open(&file).unwrap();
        let (_, closed) = crank_rocker();
        let motion = Motion::new(closed.poses()[..40].to_vec(), false).unwrap();
        let region = [-1.0, -2.0, 6.0, 2.0];
        let map = ErrorMap {
            region,
            grid: 10,
            kind: DescriptorKind::Position,
            errors: BTreeMap::new(),
            degenerate: vec![false; 100],
            best: BTreeMap::new(),
            unusable: 0,
        };
        let unusable = AtomicUsize::new(0);
        let (distinct, _) = constraints(
            &atlas,
            &motion,
            &map,
            region,
            &MotionQueryOptions::default(),
            &unusable,
        )
        .unwrap();
        for (pin, pivot) in [([0.0, 0.0], [0.0, 0.0]), ([5.0, 0.0], [3.8, 0.0])] {
            let found = distinct.iter().find(|c| {
                let center = match c.fixed {
                    FixedCurve::Circle { center, .. } | FixedCurve::Arc { center, .. } => center,
                    _ => return false,
                };
                let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
                d(c.body_point, pin) < 1e-6 && d(center, pivot) < 1e-6
            });
            let found = found.unwrap_or_else(|| panic!("pin {pin:?} not in {distinct:#?}"));
            assert!(found.error < 1e-9, "{found:?}");
        }
    }
}
