//! Automatic dimensional synthesis of planar 6R closed chains (chapter 5.2, done here by a
//! search instead of by hand): each 3R chain's manifold must contain the whole image
//! curve, as tightly as the motion allows.
//!
//! For a body point `C`, the chain with the least spread of `F` over the motion is the
//! least-area annulus about its trajectory ([`least_area_annulus`]): its centre is the
//! fixed pivot and its radii are the reach of the chain, `a + b` and `|a - b|` (twice the
//! image radii `r_max`, `r_min` of Table 5.1, so `a = r_max + r_min` as eq. 5.9 has it);
//! the spread of `F`, `r_max² - r_min²`, is `a b`, the annulus area over 4π. What remains
//! is a search over the body point: a grid over a region of the moving body, whose best
//! points, each at least [`SixROptions::separation`] from the better ones, are refined by
//! Nelder–Mead within a quarter of it. Distinct chains are ranked by their spread; pairs
//! of them pinned at distinct points to distinct pivots make the 6R solutions.

use rayon::prelude::*;
use serde::Serialize;

use super::annulus::{least_area_annulus, Annulus};
use super::chain::{ConstraintManifold, ReferenceParameters, ThreeRChain};
use super::task::ImageCurve;
use crate::error::{Error, Result};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::angle_difference;
use crate::limits::{within, GRID, RESULTS};
use crate::synth::nelder_mead;

/// Options of [`synthesize_6r`].
#[derive(Clone, Debug, PartialEq)]
pub struct SixROptions {
    /// Body region searched for end pivots, moving frame `[x0, y0, x1, y1]`; `None`: the
    /// square of half-side 2 × the motion size about the frame origin.
    pub region: Option<[f64; 4]>,
    /// Grid points per side of the region (default 24).
    pub grid: usize,
    /// Number of 6R solutions reported (default 3).
    pub results: usize,
    /// Room left between the image curve and each bound, as a fraction of the motion size
    /// (default 0.01): the chain then never reaches a stretched or folded configuration,
    /// so its joint angles stay on one branch.
    pub clearance: f64,
    /// How far apart the searches for distinct chains start, as a fraction of the motion
    /// size (default 0.5): each start is refined within a quarter of it, and chains whose
    /// end pivots or fixed pivots are closer than half of it count as one (a 6R pairs only
    /// distinct chains).
    pub separation: f64,
}

impl Default for SixROptions {
    fn default() -> Self {
        Self {
            region: None,
            grid: 24,
            results: 3,
            clearance: 0.01,
            separation: 0.5,
        }
    }
}

impl SixROptions {
    /// Checks every option against its documented range.
    pub fn validate(&self) -> Result<()> {
        within("--grid", self.grid, GRID)?;
        within("-k", self.results, RESULTS)?;
        within("--clearance", self.clearance, 0.0..=1.0)?;
        within("--separation", self.separation, 0.0..=10.0)?;
        if let Some([x0, y0, x1, y1]) = self.region {
            let finite = [x0, y0, x1, y1]
                .iter()
                .all(|v| v.is_finite() && v.abs() <= 1e50);
            if !(finite && x0 < x1 && y0 < y1) {
                return Err(Error::option(
                    "region",
                    format!(
                        "needs X0 < X1 and Y0 < Y1, finite, got {x0},{y0},{x1},{y1} (X0,Y0,X1,Y1)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Where the image curve is outside a manifold: consecutive samples past one bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Excursion {
    /// `inner` (`F` below `((a - b)/2)²`) or `outer` (above `((a + b)/2)²`).
    pub bound: &'static str,
    /// The parameters where the curve leaves and comes back (interpolated between
    /// samples; the end of the curve when it does not come back).
    pub from: f64,
    /// See `from`.
    pub to: f64,
    /// The pose farthest outside.
    pub worst_pose: [f64; 3],
    /// How far outside it is, as a distance: `|2 sqrt(F) - 2 r|`, the distance from the
    /// fixed pivot to the end pivot against the reach `a ± b`.
    pub distance: f64,
}

/// The containment test of one chain (eqs. 5.1, 5.4).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Containment {
    /// Whether every sample of the image curve satisfies the inequalities.
    pub contained: bool,
    /// `F` over the curve, `[min, max]`.
    pub f_range: [f64; 2],
    /// The bounds of eq. 5.1.
    pub bounds: [f64; 2],
    /// The least room left, as a distance (`2 sqrt(F)` against the reach; negative when
    /// outside).
    pub clearance: f64,
    /// Where the curve leaves the manifold.
    pub excursions: Vec<Excursion>,
}

/// The inverse-kinematics check of one chain through the motion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChainMotion {
    /// The elbow branch used, +1 or -1 (the other one works alike).
    pub branch: i32,
    /// Poses the chain reaches (its forward kinematics from the inverse kinematics' joint
    /// angles gives the pose back within 1e-9 of the motion size).
    pub reached: usize,
    /// Poses of the motion.
    pub poses: usize,
    /// The largest distance between a pose and the one the joint angles give back.
    pub max_error: f64,
    /// The smallest and largest elbow angle `|θ2|`; strictly inside `(0, π)` the chain
    /// never stretches or folds, so it stays on its branch.
    pub elbow_range: [f64; 2],
    /// The largest change of any joint angle between consecutive poses, radians.
    pub max_joint_step: f64,
    /// Every pose reached on this one branch with the elbow never straight.
    pub continuous: bool,
}

/// One 3R chain as reported.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChainReport {
    /// The reference's `(x, y, h, α, a, b)`.
    pub reference: ReferenceParameters,
    /// The fixed pivot `A`.
    pub fixed_pivot: [f64; 2],
    /// `[a, b]`: the link at the fixed pivot, then the one at the body.
    pub links: [f64; 2],
    /// The end pivot in moving-frame coordinates.
    pub body_point: [f64; 2],
    /// The manifold: `sigma`, `tau` (eq. 5.3), `r_min`, `r_max`.
    pub manifold: ConstraintManifold,
    /// Table 5.1: centre `(τ1, τ2, 0)` and axis `(σ1, σ2, 1)` of the hyperboloid pair.
    pub center: [f64; 3],
    /// See `center`.
    pub orientation: [f64; 3],
    /// `a b = r_max² - r_min²`, the spread of the bounds on `F`.
    pub spread: f64,
    /// The spread over the squared motion size.
    pub relative_spread: f64,
    /// The containment test.
    pub containment: Containment,
    /// The inverse-kinematics check.
    pub motion: ChainMotion,
}

/// A 6R closed chain: two 3R chains on the same body.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SixRSolution {
    /// 1 for the best.
    pub rank: usize,
    /// The larger of the two chains' relative spreads, what the ranking uses.
    pub relative_spread: f64,
    /// Both chains contain the curve and follow the motion continuously.
    pub verified: bool,
    /// Left and right chain (in order of spread).
    pub chains: [ChainReport; 2],
}

/// What [`synthesize_6r`] found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SixRReport {
    /// The motion: its source, samples and size.
    pub motion: MotionSummary,
    /// The body region searched and its grid.
    pub region: [f64; 4],
    /// See `region`.
    pub grid: usize,
    /// The clearance, as a distance.
    pub clearance: f64,
    /// The distinct chains found, least spread first.
    pub chains: Vec<ChainReport>,
    /// The ranked 6R solutions.
    pub results: Vec<SixRSolution>,
    /// Given chains checked against the same curve (`--check`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub checked: Vec<ChainReport>,
    /// Wall time.
    pub elapsed_ms: f64,
}

/// The motion of a report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionSummary {
    /// `interpolating B-spline` or `poses`.
    pub source: String,
    /// Samples of the image curve.
    pub samples: usize,
    /// Its parameter range.
    pub domain: [f64; 2],
    /// The motion size: the RMS distance of the frame origins from their centroid.
    pub scale: f64,
}

/// The containment test of `manifold` on `curve`.
pub fn containment(manifold: &ConstraintManifold, curve: &ImageCurve) -> Containment {
    let [lo, hi] = manifold.bounds();
    let values: Vec<f64> = curve
        .quaternions
        .iter()
        .map(|z| manifold.value(z))
        .collect();
    let f_range = values
        .iter()
        .fold([f64::INFINITY, f64::NEG_INFINITY], |[a, b], &v| {
            [a.min(v), b.max(v)]
        });
    // Room to each bound as a distance: the reach 2 sqrt(F) against a ± b.
    let room = |f: f64| -> (f64, &'static str) {
        let d = 2.0 * f.max(0.0).sqrt();
        let inner = d - 2.0 * manifold.r_min;
        let outer = 2.0 * manifold.r_max - d;
        if inner < outer {
            (inner, "inner")
        } else {
            (outer, "outer")
        }
    };
    let mut excursions: Vec<Excursion> = Vec::new();
    let mut open: Option<Excursion> = None;
    let u = &curve.parameters;
    for (i, &f) in values.iter().enumerate() {
        let (r, bound) = room(f);
        let outside = f < lo || f > hi;
        let level = if bound == "inner" { lo } else { hi };
        // Where F crosses the bound between samples i - 1 and i.
        let crossing = |i: usize| -> f64 {
            if i == 0 {
                return u[0];
            }
            let (f0, f1) = (values[i - 1] - level, values[i] - level);
            if f0 == f1 {
                u[i]
            } else {
                u[i - 1] + (u[i] - u[i - 1]) * f0 / (f0 - f1)
            }
        };
        match (&mut open, outside) {
            (None, true) => {
                open = Some(Excursion {
                    bound,
                    from: crossing(i),
                    to: u[i],
                    worst_pose: curve.poses[i].to_array(),
                    distance: -r,
                });
            }
            (Some(e), true) => {
                e.to = u[i];
                if -r > e.distance {
                    e.distance = -r;
                    e.worst_pose = curve.poses[i].to_array();
                }
            }
            (Some(_), false) => {
                if let Some(mut e) = open.take() {
                    let level = if e.bound == "inner" { lo } else { hi };
                    let (f0, f1) = (values[i - 1] - level, values[i] - level);
                    e.to = if f0 == f1 {
                        u[i]
                    } else {
                        u[i - 1] + (u[i] - u[i - 1]) * f0 / (f0 - f1)
                    };
                    excursions.push(e);
                }
            }
            (None, false) => {}
        }
    }
    excursions.extend(open);
    let clearance = values
        .iter()
        .map(|&f| room(f).0)
        .fold(f64::INFINITY, f64::min);
    Containment {
        contained: excursions.is_empty(),
        f_range,
        bounds: [lo, hi],
        clearance,
        excursions,
    }
}

/// The inverse-kinematics check of `chain` through `curve`'s poses on the better branch.
pub fn follow(chain: &ThreeRChain, curve: &ImageCurve) -> ChainMotion {
    let scale = curve.scale();
    let tolerance = 1e-9 * scale.max(1.0);
    let run = |branch: f64| -> ChainMotion {
        let mut reached = 0;
        let mut max_error = 0.0f64;
        let mut elbow_range = [f64::INFINITY, 0.0f64];
        let mut max_step = 0.0f64;
        let mut previous: Option<[f64; 3]> = None;
        for pose in &curve.poses {
            let (angles, error) = chain.inverse_kinematics(pose, branch);
            if error <= tolerance {
                reached += 1;
            }
            max_error = max_error.max(error);
            let elbow = angles[1].abs();
            elbow_range = [elbow_range[0].min(elbow), elbow_range[1].max(elbow)];
            if let Some(prev) = previous {
                for (a, b) in angles.iter().zip(prev) {
                    max_step = max_step.max(angle_difference(*a, b).abs());
                }
            }
            previous = Some(angles);
        }
        let straight = 1e-9;
        ChainMotion {
            branch: branch as i32,
            reached,
            poses: curve.poses.len(),
            max_error,
            elbow_range,
            max_joint_step: max_step,
            continuous: reached == curve.poses.len()
                && elbow_range[0] > straight
                && elbow_range[1] < std::f64::consts::PI - straight,
        }
    };
    let (plus, minus) = (run(1.0), run(-1.0));
    if minus.reached > plus.reached {
        minus
    } else {
        plus
    }
}

/// The report of `chain` on `curve` (its containment and inverse-kinematics checks).
pub fn chain_report(chain: &ThreeRChain, curve: &ImageCurve) -> ChainReport {
    let manifold = chain.manifold();
    let scale = curve.scale();
    let spread = chain.a * chain.b;
    ChainReport {
        reference: chain.reference(),
        fixed_pivot: chain.pivot,
        links: [chain.a, chain.b],
        body_point: chain.body_point,
        manifold,
        center: manifold.center(),
        orientation: manifold.orientation(),
        spread,
        relative_spread: spread / (scale * scale),
        containment: containment(&manifold, curve),
        motion: follow(chain, curve),
    }
}

/// Poses used while searching (every pose enters the final chains).
const SEARCH_POSES: usize = 240;
/// Grid points refined, per requested solution (at least `MIN_STARTS`).
const STARTS_PER_RESULT: usize = 4;
const MIN_STARTS: usize = 12;
/// Nelder–Mead evaluations per start.
const REFINE_EVALS: usize = 160;

/// Synthesizes 6R closed chains whose two 3R chains contain `curve` (see the module docs);
/// `checked` chains are reported beside, tested on the same curve.
/// [`Error::InvalidOption`] for bad options; [`Error::Degenerate`] when no two distinct
/// chains are found.
pub fn synthesize_6r(
    curve: &ImageCurve,
    options: &SixROptions,
    checked: &[ThreeRChain],
) -> Result<SixRReport> {
    let started = std::time::Instant::now();
    options.validate()?;
    if curve.poses.len() < 3 {
        return Err(Error::Degenerate(
            "a 6R synthesis needs a motion of at least 3 poses".into(),
        ));
    }
    let scale = curve.scale();
    let region = options
        .region
        .unwrap_or([-2.0 * scale, -2.0 * scale, 2.0 * scale, 2.0 * scale]);
    let step = curve.poses.len().div_ceil(SEARCH_POSES);
    let search: Vec<Pose> = curve.poses.iter().step_by(step).copied().collect();
    let spread_at = |c: [f64; 2], poses: &[Pose]| -> Option<Annulus> {
        let body = Point::new(c[0], c[1]);
        let points: Vec<Point> = poses.iter().map(|p| p.apply(body)).collect();
        least_area_annulus(&points).ok()
    };
    // The grid.
    let g = options.grid;
    let at = |i: usize, j: usize| -> [f64; 2] {
        let fx = if g > 1 {
            i as f64 / (g - 1) as f64
        } else {
            0.5
        };
        let fy = if g > 1 {
            j as f64 / (g - 1) as f64
        } else {
            0.5
        };
        [
            region[0] + (region[2] - region[0]) * fx,
            region[1] + (region[3] - region[1]) * fy,
        ]
    };
    let values: Vec<f64> = (0..g * g)
        .into_par_iter()
        .map(|k| {
            spread_at(at(k % g, k / g), &search)
                .map(|a| a.spread())
                .unwrap_or(f64::INFINITY)
        })
        .collect();
    // Starts: the best grid points, each at least `separation` from the ones before.
    let apart = options.separation * scale;
    let mut order: Vec<usize> = (0..g * g).filter(|&k| values[k].is_finite()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let wanted = (STARTS_PER_RESULT * options.results).max(MIN_STARTS);
    let mut starts: Vec<[f64; 2]> = Vec::new();
    for k in order {
        let c = at(k % g, k / g);
        if starts
            .iter()
            .all(|s| (s[0] - c[0]).hypot(s[1] - c[1]) >= apart)
        {
            starts.push(c);
            if starts.len() == wanted {
                break;
            }
        }
    }
    let cell = [
        (region[2] - region[0]) / g as f64,
        (region[3] - region[1]) / g as f64,
    ];
    // Each refined within a quarter of the separation of its start, so the chains stay
    // distinct: a minimum of the whole region is found from its nearest start, and the
    // others give the best chains away from it.
    let reach = 0.25 * apart;
    let refined: Vec<[f64; 2]> = starts
        .par_iter()
        .map(|&x0| {
            let (x, _) = nelder_mead(
                |c| {
                    let away = (c[0] - x0[0]).hypot(c[1] - x0[1]);
                    if away > reach {
                        return f64::INFINITY;
                    }
                    spread_at([c[0], c[1]], &search)
                        .map(|a| a.spread())
                        .unwrap_or(f64::INFINITY)
                },
                &x0,
                &[cell[0].min(reach), cell[1].min(reach)],
                REFINE_EVALS,
            );
            [x[0], x[1]]
        })
        .collect();
    // Final chains on every pose, with the clearance.
    let margin = options.clearance * scale;
    let mut chains: Vec<ThreeRChain> = Vec::new();
    for c in refined {
        let Some(annulus) = spread_at(c, &curve.poses) else {
            continue;
        };
        // The annulus radii are the reach |a - b| .. a + b (distances, twice the image
        // radii of Table 5.1).
        let inner = (annulus.r_min - margin).max(0.0);
        let outer = annulus.r_max + margin;
        let Ok(chain) = ThreeRChain::new(
            [annulus.center.x, annulus.center.y],
            c,
            (outer + inner) / 2.0,
            (outer - inner) / 2.0,
        ) else {
            continue;
        };
        chains.push(chain);
    }
    chains.sort_by(|a, b| (a.a * a.b).total_cmp(&(b.a * b.b)));
    let distinct_by = 0.5 * apart;
    let distinct = |p: &ThreeRChain, q: &ThreeRChain| {
        let d = |u: [f64; 2], v: [f64; 2]| (u[0] - v[0]).hypot(u[1] - v[1]);
        d(p.body_point, q.body_point) >= distinct_by && d(p.pivot, q.pivot) >= distinct_by
    };
    let mut kept: Vec<ThreeRChain> = Vec::new();
    for c in chains {
        if kept.iter().all(|k| distinct(k, &c)) {
            kept.push(c);
        }
    }
    let reports: Vec<ChainReport> = kept.iter().map(|c| chain_report(c, curve)).collect();
    let mut pairs: Vec<(usize, usize, f64)> = Vec::new();
    for i in 0..kept.len() {
        for j in i + 1..kept.len() {
            let s = reports[i].relative_spread.max(reports[j].relative_spread);
            pairs.push((
                i,
                j,
                s + 1e-9 * reports[i].relative_spread.min(reports[j].relative_spread),
            ));
        }
    }
    pairs.sort_by(|a, b| a.2.total_cmp(&b.2));
    if pairs.is_empty() {
        return Err(Error::Degenerate(format!(
            "found {} distinct chain(s) in the region {region:?}, and a 6R needs two; try a \
             larger --region or a smaller --separation",
            kept.len()
        )));
    }
    let results = pairs
        .iter()
        .take(options.results)
        .enumerate()
        .map(|(rank, &(i, j, _))| {
            let chains = [reports[i].clone(), reports[j].clone()];
            SixRSolution {
                rank: rank + 1,
                relative_spread: chains[0].relative_spread.max(chains[1].relative_spread),
                verified: chains
                    .iter()
                    .all(|c| c.containment.contained && c.motion.continuous),
                chains,
            }
        })
        .collect();
    let domain = [
        curve.parameters.first().copied().unwrap_or(0.0),
        curve.parameters.last().copied().unwrap_or(0.0),
    ];
    Ok(SixRReport {
        motion: MotionSummary {
            source: curve.source.clone(),
            samples: curve.poses.len(),
            domain,
            scale,
        },
        region,
        grid: g,
        clearance: margin,
        chains: reports,
        results,
        checked: checked.iter().map(|c| chain_report(c, curve)).collect(),
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::geom::PlanarQuaternion;
    use crate::numeric::rng::SplitMix64;

    fn curve_of(poses: &[Pose]) -> ImageCurve {
        ImageCurve::from_poses(poses).unwrap()
    }

    /// The coupler motion of a four-bar: each of its two pins stays on a circle, so the
    /// synthesis must find both as chains of (nearly) zero spread.
    #[test]
    fn a_four_bar_motion_gives_back_its_two_dyads() {
        let (a0, b0) = (Point::new(0.0, 0.0), Point::new(3.0, 0.5));
        let (crank, coupler, rocker) = (1.0, 3.2, 2.6);
        let (pin_a, pin_b) = ([0.0, 0.0], [coupler, 0.0]);
        let mut poses = Vec::new();
        for k in 0..200 {
            let t = std::f64::consts::TAU * k as f64 / 200.0;
            let a = Point::new(a0.x + crank * t.cos(), a0.y + crank * t.sin());
            let d = (b0 - a).norm();
            let cos = (coupler * coupler + d * d - rocker * rocker) / (2.0 * coupler * d);
            let phi = (b0.y - a.y).atan2(b0.x - a.x) + cos.clamp(-1.0, 1.0).acos();
            poses.push(Pose::new(a.x, a.y, phi));
        }
        let curve = curve_of(&poses);
        let options = SixROptions {
            region: Some([-1.0, -1.5, 4.0, 1.5]),
            clearance: 0.0,
            ..SixROptions::default()
        };
        let report = synthesize_6r(&curve, &options, &[]).unwrap();
        let best = &report.results[0];
        let scale = curve.scale();
        for (pin, pivot) in [(pin_a, a0), (pin_b, b0)] {
            let found = best.chains.iter().find(|c| {
                (c.body_point[0] - pin[0]).hypot(c.body_point[1] - pin[1]) < 1e-4 * scale
            });
            let found = found.unwrap_or_else(|| panic!("no chain at {pin:?}: {best:?}"));
            assert!((found.fixed_pivot[0] - pivot.x).hypot(found.fixed_pivot[1] - pivot.y) < 1e-4);
            assert!(found.relative_spread < 1e-6, "{}", found.relative_spread);
        }
    }

    /// F over the curve is what the chain's Cartesian distance says, and a chain that
    /// misses part of the curve reports where.
    #[test]
    fn containment_finds_where_the_curve_leaves() {
        let poses: Vec<Pose> = (0..100)
            .map(|k| {
                let t = k as f64 / 99.0;
                Pose::new(3.0 * t, 0.0, 0.0)
            })
            .collect();
        let curve = curve_of(&poses);
        // Body point at the origin runs along x from 0 to 3; pivot at the origin.
        let chain = ThreeRChain::new([0.0, 0.0], [0.0, 0.0], 1.5, 0.5).unwrap();
        let c = containment(&chain.manifold(), &curve);
        assert!(!c.contained);
        assert_eq!(c.excursions.len(), 2);
        assert_eq!(c.excursions[0].bound, "inner");
        assert!(
            (c.excursions[0].to - 33.0).abs() < 0.5,
            "{:?}",
            c.excursions[0]
        );
        assert_eq!(c.excursions[1].bound, "outer");
        assert!(
            (c.excursions[1].from - 66.0).abs() < 0.5,
            "{:?}",
            c.excursions[1]
        );
        assert!((c.excursions[1].distance - 1.0).abs() < 1e-9);
        assert!((c.f_range[1] - 2.25).abs() < 1e-12);
        let fine = ThreeRChain::new([0.0, 0.0], [0.0, 0.0], 1.6, 1.6).unwrap();
        let c = containment(&fine.manifold(), &curve);
        assert!(c.contained && c.excursions.is_empty());
        let _ = PlanarQuaternion::from_pose(&poses[0]);
    }

    /// A 6R driven through random joint motions: its own chains contain the motion, and
    /// the synthesis returns chains at least as tight that contain it and follow it.
    #[test]
    fn a_generated_6r_motion_is_recovered() {
        let mut rng = SplitMix64::new(77);
        for case in 0..3 {
            let (curve, truth) = generated_6r_motion(&mut rng);
            for c in &truth {
                let r = chain_report(c, &curve);
                assert!(r.containment.contained, "case {case}: {:?}", r.containment);
                assert!(r.motion.reached == r.motion.poses);
            }
            let report = synthesize_6r(&curve, &SixROptions::default(), &[]).unwrap();
            let best = &report.results[0];
            assert!(best.verified, "case {case}: {best:?}");
            let truth_spread =
                truth.iter().map(|c| c.a * c.b).fold(0.0, f64::max) / curve.scale().powi(2);
            assert!(
                best.relative_spread <= truth_spread * 1.05 + 0.02,
                "case {case}: {} against {truth_spread}",
                best.relative_spread
            );
        }
    }

    fn table_5_2_curve() -> ImageCurve {
        use crate::manifold::InterpolatingSpline;
        let rows: [(f64, f64, f64, f64); 5] = [
            (2.0448, -0.1940, 0.0, 0.0),
            (1.9067, 1.5029, 30.0, 0.2),
            (-0.8894, 3.4852, -15.0, 0.5),
            (-0.7851, 3.2652, 15.0, 0.75),
            (-2.3005, 3.1448, 31.0, 1.0),
        ];
        let poses: Vec<Pose> = rows
            .iter()
            .map(|r| Pose::new(r.0, r.1, r.2.to_radians()))
            .collect();
        let u: Vec<f64> = rows.iter().map(|r| r.3).collect();
        InterpolatingSpline::new(&poses, &u)
            .unwrap()
            .image_curve(400)
            .unwrap()
    }

    /// The reference's Table 5.3 chains against the Table 5.2 motion, and Table 5.4 against
    /// eqs. 5.3 and 5.9: the right chain agrees throughout and contains the curve; the left
    /// chain's Table 5.4 coefficients give back its h and α (by the consistent eq. 5.9) and
    /// x = -1.6, but y = σ1 + τ2 = 0.7 where Table 5.3 prints 1.7; with y = 0.7 it contains
    /// the curve, as printed it leaves it.
    #[test]
    fn table_5_3_chains_contain_the_table_5_2_motion_with_y1_from_table_5_4() {
        let curve = table_5_2_curve();
        let deg = f64::to_radians;
        let right = ThreeRChain::from_reference(-0.8, -0.22, 0.8297, deg(164.6), 3.7, 0.7).unwrap();
        let printed_left =
            ThreeRChain::from_reference(-1.6, 1.7, 2.9682, deg(122.6), 5.5, 0.3).unwrap();
        let left = ThreeRChain::from_reference(-1.6, 0.7, 2.9682, deg(122.6), 5.5, 0.3).unwrap();
        for chain in [right, left] {
            let r = chain_report(&chain, &curve);
            assert!(r.containment.contained, "{chain:?}: {:?}", r.containment);
            assert!(r.motion.continuous && r.motion.reached == curve.poses.len());
        }
        let r = chain_report(&printed_left, &curve);
        assert!(!r.containment.contained);
        assert_eq!(r.containment.excursions[0].bound, "inner");
        // Table 5.4 (its last two columns are r_min = (a - b)/2 and r_max = (a + b)/2, not
        // a - b and a + b as headed) through eq. 5.9.
        let table_5_4 = [
            (
                [1.6, 0.0],
                [-1.6, -0.9],
                2.6,
                2.9,
                (-1.6, 0.7, 2.9682, 122.6, 5.5, 0.3),
            ),
            (
                [0.0, 0.0],
                [-0.8, -0.22],
                1.5,
                2.2,
                (-0.8, -0.22, 0.8297, 164.6, 3.7, 0.7),
            ),
        ];
        for (sigma, tau, r_min, r_max, (x, y, h, alpha, a, b)) in table_5_4 {
            let m = ConstraintManifold {
                sigma,
                tau,
                r_min,
                r_max,
            };
            let p = m.chain().unwrap().reference();
            for (found, printed, tol) in [
                (p.x, x, 1e-12),
                (p.y, y, 1e-12),
                (p.h, h, 1e-4),
                (p.alpha_deg, alpha, 0.05),
                (p.a, a, 1e-12),
                (p.b, b, 1e-12),
            ] {
                assert!((found - printed).abs() < tol, "{found} against {printed}");
            }
            // And eq. 5.3 takes Table 5.3's values (y = 0.7) back to Table 5.4 to its
            // printed precision.
            let back = ThreeRChain::from_reference(x, y, h, alpha.to_radians(), a, b)
                .unwrap()
                .manifold();
            for (u, v) in back
                .sigma
                .iter()
                .chain(&back.tau)
                .zip(sigma.iter().chain(&tau))
            {
                assert!((u - v).abs() < 5e-4, "{u} against {v}");
            }
        }
        // The printed h of eq. 5.9, sqrt(σ1² + σ2² + τ1² + τ2²), is not Table 5.3's h.
        let printed_h = (1.6f64 * 1.6 + 1.6 * 1.6 + 0.9 * 0.9).sqrt();
        assert!((printed_h - 2.9682).abs() > 0.5);
    }

    /// The synthesis on the Table 5.2 motion: every solution's chains contain the curve,
    /// reach every pose on one branch, and are tighter than the reference's.
    #[test]
    fn table_5_2_synthesis_contains_and_reaches() {
        let curve = table_5_2_curve();
        let report = synthesize_6r(&curve, &SixROptions::default(), &[]).unwrap();
        assert_eq!(report.results.len(), 3);
        for solution in &report.results {
            assert!(solution.verified);
            for c in &solution.chains {
                assert!(c.containment.contained && c.containment.clearance > 0.0);
                assert_eq!(c.motion.reached, curve.poses.len());
            }
        }
        let reference_spread = (5.5f64 * 0.3).max(3.7 * 0.7) / curve.scale().powi(2);
        assert!(report.results[0].relative_spread < reference_spread);
    }

    /// Two random 3R chains on one body, the first chain's joints driven by smooth
    /// periodic inputs and the second's elbow; the body pose follows by loop closure.
    pub(crate) fn generated_6r_motion(rng: &mut SplitMix64) -> (ImageCurve, [ThreeRChain; 2]) {
        loop {
            let a1 = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
            let a2 = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
            let c1 = [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)];
            let c2 = [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)];
            let (la, lb) = (rng.range(1.0, 3.0), rng.range(0.1, 0.5));
            let (ra, rb) = (rng.range(1.0, 3.0), rng.range(0.1, 0.5));
            let (p1, p2, p3) = (
                rng.range(0.0, 6.0),
                rng.range(0.0, 6.0),
                rng.range(0.0, 6.0),
            );
            let (c1p, c2p) = (Point::new(c1[0], c1[1]), Point::new(c2[0], c2[1]));
            let pin = (c2p - c1p).norm();
            if pin < 0.3 {
                continue;
            }
            let mut poses = Vec::new();
            let mut ok = true;
            for k in 0..300 {
                let t = std::f64::consts::TAU * k as f64 / 300.0;
                // End pivot 1 on its workspace: d1 from the elbow, direction swinging.
                let e1 = 1.2 + 0.8 * (t + p1).sin();
                let d1 = (la * la + lb * lb + 2.0 * la * lb * e1.cos()).sqrt();
                let dir = 0.6 * (t + p2).sin() + 0.3 * t.sin();
                let cp1 = Point::new(a1[0] + d1 * dir.cos(), a1[1] + d1 * dir.sin());
                let e2 = 1.2 + 0.8 * (2.0 * t + p3).sin();
                let d2 = (ra * ra + rb * rb + 2.0 * ra * rb * e2.cos()).sqrt();
                // End pivot 2 at distance `pin` from end pivot 1 and d2 from A2.
                let a2p = Point::new(a2[0], a2[1]);
                let l = (a2p - cp1).norm();
                let cos = (pin * pin + l * l - d2 * d2) / (2.0 * pin * l);
                if !(-0.98..=0.98).contains(&cos) {
                    ok = false;
                    break;
                }
                let ang = (a2p.y - cp1.y).atan2(a2p.x - cp1.x) + cos.acos();
                let cp2 = Point::new(cp1.x + pin * ang.cos(), cp1.y + pin * ang.sin());
                // The body: C1 and C2 at their moving-frame points.
                let theta =
                    (cp2.y - cp1.y).atan2(cp2.x - cp1.x) - (c2p.y - c1p.y).atan2(c2p.x - c1p.x);
                let rc1 = Pose::new(0.0, 0.0, theta).apply(c1p);
                poses.push(Pose::new(cp1.x - rc1.x, cp1.y - rc1.y, theta));
            }
            if !ok {
                continue;
            }
            let margin = 1e-9;
            let chain = |a: [f64; 2], c: [f64; 2], x: f64, y: f64| {
                ThreeRChain::new(a, c, x + margin, y + margin)
            };
            let (Ok(first), Ok(second)) = (chain(a1, c1, la, lb), chain(a2, c2, ra, rb)) else {
                continue;
            };
            let curve = curve_of(&poses);
            return (curve, [first, second]);
        }
    }
}
