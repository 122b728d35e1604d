//! The library-seeded start: a path query ([`crate::query::query_path`]) finds four-bars
//! whose coupler curve has the task's shape, and each becomes design points of `S̄1`
//! (eq. 6.30) for [`super::Start::Seeds`].
//!
//! A path query matches the shape only, while the chapter 6 task also prescribes the
//! timing, by the input angle of the driving link. That timing may belong to any of the
//! three Roberts–Chebyshev cognates (they trace the same curve, each with its own input
//! angle), and to each of them driven from either fixed pivot; so every four-bar found
//! gives up to six seeds: the cognate triple, each driven from `A0` and from `B0`
//! ([`driven_from_other_pivot`]).

use std::f64::consts::TAU;

use super::fourier_synthesis::DesignPoint;
use super::same_point;
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::FourBar;
use crate::library::atlas::Atlas;
use crate::library::mechanism::Mechanism;
use crate::query::{query_path, PathQueryOptions};
use crate::shape::distance::rms_distance;

/// Path-query results taken by default ([`library_seeds`]'s `count`): each gives up to
/// six seeds, so this keeps the start at a few dozen local refinements.
pub const LIBRARY_RESULTS: usize = 8;

/// Samples per circuit when locating the task's first point on a seed linkage.
const CIRCUIT_SAMPLES: usize = 1024;

/// Seeds closer than this (in every `ln` ratio and in `φ0`) are merged.
const SEED_TOLERANCE: f64 = 1e-2;

/// The same linkage driven from its other fixed pivot: pivots `[B0, A0]`, crank and rocker
/// exchanged, and the coupler point re-expressed in the frame at `B` with its x-axis toward
/// `A`. With `P = A + (u + jv) e^{jλ}` and `A - B = -l3 e^{jλ}`,
/// `P = B + ((l3 - u) - jv) · (A - B)/l3`, so the coupler point is `(l3 - u, -v)`.
///
/// Its input angle is the rocker's angle from `B0 → A0`; every position of one is a
/// position of the other with the joints `A` and `B` exchanged.
pub fn driven_from_other_pivot(m: &FourBar) -> Result<FourBar> {
    let [u, v] = m.coupler_point;
    FourBar::new(
        [m.ground[1], m.ground[0]],
        m.rocker,
        m.coupler,
        m.crank,
        [m.coupler - u, -v],
    )
}

/// The design point at which `linkage`, placed on the task `points`, starts the task:
/// ratios `(l2, l3, l4) / l1`, and the input angle `φ0` (relative to the ground line, eq.
/// 6.1) and branch of the circuit sample nearest the first task point, on the circuit
/// nearest the task.
///
/// `None` when the linkage cannot be assembled, or when at that sample a growing input
/// angle moves the coupler point against the task's direction: eq. 6.1 drives the input
/// forward (`ωt = φ - φ0` grows with the task), and a linkage run backwards is not a
/// design point of its own ratios.
pub fn seed_of(linkage: &FourBar, points: &[Point]) -> Option<DesignPoint> {
    let first = *points.first()?;
    let circuit = linkage
        .circuits(CIRCUIT_SAMPLES)
        .into_iter()
        .map(|c| (rms_distance(points, &c.points, true), c))
        .min_by(|a, b| a.0.total_cmp(&b.0))?
        .1;
    let i = (0..circuit.points.len()).min_by(|&a, &b| {
        let d = |k: usize| (circuit.points[k] - first).norm();
        d(a).total_cmp(&d(b))
    })?;
    let (phi, branch) = (circuit.input_angles[i], circuit.branches[i]);
    if let (Some(next), Some(&second)) = (
        linkage.position(phi + 1e-3, branch),
        points.iter().find(|p| (**p - first).norm() > 0.0),
    ) {
        let forward = next.coupler_point - circuit.points[i];
        if forward.dot(&(second - first)) < 0.0 {
            return None;
        }
    }
    let l1 = linkage.ground_length();
    Some(DesignPoint {
        ratios: [
            linkage.crank / l1,
            linkage.coupler / l1,
            linkage.rocker / l1,
        ],
        phi0: phi.rem_euclid(TAU),
        branch,
    })
}

/// The seeds of one placed four-bar: [`seed_of`] for it driven from either pivot.
pub fn drive_seeds(linkage: &FourBar, points: &[Point]) -> Vec<DesignPoint> {
    std::iter::once(Ok(*linkage))
        .chain(std::iter::once(driven_from_other_pivot(linkage)))
        .filter_map(|m| seed_of(&m.ok()?, points))
        .collect()
}

/// Seeds of the library-seeded start: the four-bars among the best `count` results of a
/// path query on `points` (closed or open as given), each with its two cognates, each
/// driven from either pivot ([`drive_seeds`]); near-duplicates merged, in the query's
/// rank order.
///
/// Errors as [`query_path`] does, and with [`Error::Degenerate`] when the query returns
/// no four-bar (e.g. a straight path, which a slider realizes).
pub fn library_seeds(
    atlas: &Atlas,
    points: &[Point],
    closed: bool,
    count: usize,
) -> Result<Vec<DesignPoint>> {
    let options = PathQueryOptions {
        closed: Some(closed),
        results: count.max(1),
        ..PathQueryOptions::default()
    };
    let report = query_path(atlas, points, &options)?;
    let linkages: Vec<FourBar> = report
        .results
        .iter()
        .flat_map(|r| std::iter::once(&r.mechanism).chain(&r.cognates))
        .filter_map(|m| match m {
            Mechanism::FourBar { linkage, .. } => Some(*linkage),
            _ => None,
        })
        .collect();
    if linkages.is_empty() {
        let found: Vec<&str> = report
            .results
            .iter()
            .map(|r| r.mechanism.type_name())
            .collect();
        return Err(Error::Degenerate(format!(
            "the library query found no four-bar for this path (only: {}){}",
            if found.is_empty() {
                "nothing".to_string()
            } else {
                found.join(", ")
            },
            report.note.map(|n| format!("; {n}")).unwrap_or_default()
        )));
    }
    let mut seeds: Vec<DesignPoint> = Vec::new();
    for seed in linkages.iter().flat_map(|m| drive_seeds(m, points)) {
        if !seeds.iter().any(|s| same_point(s, &seed, SEED_TOLERANCE)) {
            seeds.push(seed);
        }
    }
    Ok(seeds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::Branch;

    fn table_6_2() -> FourBar {
        FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap()
    }

    #[test]
    fn other_pivot_driving_is_the_same_linkage() {
        // A crank-rocker and a triple rocker, both branches, across their input ranges.
        let rocker = FourBar::from_reference(-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3);
        for m in [table_6_2(), rocker.unwrap()] {
            let s = driven_from_other_pivot(&m).unwrap();
            assert_eq!(s.ground, [m.ground[1], m.ground[0]]);
            let back = driven_from_other_pivot(&s).unwrap();
            assert_eq!(
                (back.ground, back.crank, back.rocker),
                (m.ground, m.crank, m.rocker)
            );
            let [u, v] = back.coupler_point;
            assert!((u - m.coupler_point[0]).abs() + (v - m.coupler_point[1]).abs() < 1e-12);
            let range = m.input_ranges()[0];
            for branch in [Branch::Plus, Branch::Minus] {
                for k in 0..=16 {
                    let phi = range.lo + range.width() * k as f64 / 16.0;
                    let p = m.position(phi, branch).unwrap();
                    // The rocker's angle from B0 → A0 is the other drive's input angle.
                    let (b0, a0) = (m.ground[1], m.ground[0]);
                    let (r, g) = (p.b - b0, a0 - b0);
                    let psi = (g.x * r.y - g.y * r.x).atan2(g.dot(&r));
                    let q = [Branch::Plus, Branch::Minus]
                        .into_iter()
                        .filter_map(|b| s.position(psi, b))
                        .min_by(|x, y| {
                            // Both branches put its crank end at B; the coupler end picks one.
                            let d = |q: &crate::kinematics::linkage::FourBarPosition| {
                                (q.b - p.a).norm()
                            };
                            d(x).total_cmp(&d(y))
                        })
                        .unwrap();
                    let scale = m.ground_length();
                    assert!((q.a - p.b).norm() < 1e-9 * scale, "B at {phi}");
                    assert!((q.b - p.a).norm() < 1e-9 * scale, "A at {phi}");
                    assert!(
                        (q.coupler_point - p.coupler_point).norm() < 1e-9 * scale,
                        "P at {phi}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_linkage_on_its_own_task_seeds_its_own_design_point() {
        let m = table_6_2();
        let phi0 = 0.4;
        let task: Vec<Point> = (0..60)
            .map(|i| {
                let phi = phi0 + TAU * i as f64 / 60.0;
                m.position(phi, Branch::Minus).unwrap().coupler_point
            })
            .collect();
        let seeds = drive_seeds(&m, &task);
        let expected = [6.0 / 11.0, 8.0 / 11.0, 10.0 / 11.0];
        let own = seeds
            .iter()
            .find(|s| (s.ratios[0] - expected[0]).abs() < 1e-12)
            .unwrap();
        assert_eq!(own.branch, Branch::Minus);
        for (r, e) in own.ratios.iter().zip(expected) {
            assert!((r - e).abs() < 1e-12);
        }
        assert!((own.phi0 - phi0).abs() < TAU / CIRCUIT_SAMPLES as f64);
        // Run backwards, the task is not the crank's.
        let reversed: Vec<Point> = task.iter().rev().copied().collect();
        assert!(seed_of(&m, &reversed).is_none());
    }
}
