//! Kinematic separation (chapter 4.4): the location on a Bézier or B-spline motion nearest
//! to a fixed displacement `P`, by the nearest point of each piece's convex hull
//! (eqs. 4.6–4.12) and recursive subdivision.
//!
//! The hull of a piece's Bézier points contains the piece (chapter 4.3), so the hull's
//! nearest point to `P` bounds the piece's distance from below, and the pose the hull point
//! stands for bounds it from above. Subdividing halves every piece whose lower bound does
//! not exceed the best upper bound found; the lower bounds rise to the true minimum.

use nalgebra::{DMatrix, DVector};

use super::bezier::{BezierCurve, ImageMotion};
use super::combinations;
use super::image::{angle_of_cosine, ImagePoint, ImageSpace};
use crate::error::{Error, Result};
use crate::kinematics::geom::Pose;
use crate::limits::{MAX_SEPARATION_SOLVES, MAX_TASK_POINTS};

/// Most subdivision levels one separation may take.
pub const MAX_LEVELS: usize = 30;
/// Most hull pieces kept at one level; past it subdivision stops (the bounds stay valid).
const MAX_PIECES: usize = 1 << 14;

/// When subdivision stops.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stop {
    /// After exactly this many subdivision levels (0: the hulls of the motion's pieces only).
    Levels(usize),
    /// At the first level whose estimate is within this fraction of the distance of the
    /// nearest pose found — the chapter's relative-improvement bound, in the form that
    /// bounds every further improvement (an estimate can stall for a level while the pose
    /// is still far, e.g. when the hull's nearest point lies on the tangent at an end).
    /// At most [`MAX_LEVELS`].
    Tolerance(f64),
}

/// Options of [`separation`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeparationOptions {
    /// When to stop subdividing. Default: `Tolerance(1e-4)`.
    pub stop: Stop,
    /// Parameters of the dense-sampling check reported beside the answer
    /// ([`Separation::sampled`]); 0 leaves it out, at most [`MAX_TASK_POINTS`]. Default 1000.
    pub samples: usize,
    /// Most face systems solved over all levels ([`face_systems`] per piece); past it
    /// subdivision stops. At most (and by default) [`MAX_SEPARATION_SOLVES`].
    pub max_solves: usize,
}

impl Default for SeparationOptions {
    fn default() -> Self {
        Self {
            stop: Stop::Tolerance(1e-4),
            samples: 1000,
            max_solves: MAX_SEPARATION_SOLVES,
        }
    }
}

/// The pose of a motion nearest to the obstacle.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Nearest {
    /// Its parameter.
    pub t: f64,
    /// The pose `[x, y, theta]`, `theta` in `(-pi, pi]`.
    pub pose: [f64; 3],
}

/// The best of a motion's poses at evenly spaced parameters: the slow check.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Sampled {
    /// How many parameters (ends included).
    pub samples: usize,
    /// The best one.
    pub t: f64,
    /// Its distance, never below [`Separation::distance`] by more than rounding when the
    /// subdivision has converged.
    pub distance: f64,
}

/// How a separation's characteristic length was chosen. The default is taken from the
/// motion alone, never from the obstacle, so distances to different obstacles of one motion
/// are measured in one metric and compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LengthSource {
    /// Given (`--length`).
    Given,
    /// The largest distance of a control position of the motion from the fixed origin.
    ControlPositions,
    /// The largest distance of a position the motion interpolates from the fixed origin.
    Positions,
}

/// What [`separation`] found. Distances are angles of the image space
/// ([`ImageSpace::distance`]) for its characteristic length.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Separation {
    /// The fixed displacement `[x, y, theta]`.
    pub obstacle: [f64; 3],
    /// The characteristic length `R` of the metric.
    pub length: f64,
    /// How [`length`](Self::length) was chosen, when the caller says
    /// ([`LengthSource`]; every front end does).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length_from: Option<LengthSource>,
    /// The distance from the obstacle to [`nearest`](Self::nearest).
    pub distance: f64,
    /// The nearest pose found.
    pub nearest: Nearest,
    /// The estimate after each level (level 0 first): the distance to the nearest of the
    /// kept hulls, a lower bound of the true minimum, non-decreasing.
    pub levels: Vec<f64>,
    /// Hull pieces kept at each level.
    pub pieces: Vec<usize>,
    /// The dense-sampling check, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampled: Option<Sampled>,
    /// The Bézier points of the kept pieces at each level (for drawing).
    #[serde(skip)]
    pub hulls: Vec<Vec<Vec<ImagePoint>>>,
}

/// The point of the spherical simplex spanned by some vertices that is nearest to a point.
#[derive(Clone, Debug, PartialEq)]
pub struct SimplexNearest {
    /// `|G · P|` for the unit `G` found and unit `P`: the cosine of the distance.
    pub cosine: f64,
    /// The unit point `G`, a positive combination of the vertices.
    pub point: ImagePoint,
    /// The coefficients of `G` on the vertices as given (zero off the supporting face).
    pub weights: Vec<f64>,
}

/// The nearest point to `p` of the spherical simplex of `vertices` (eqs. 4.6–4.12): the
/// unit `G = Σ alpha_i G_i`, `alpha_i >= 0`, maximizing `<G, P>^2` (eq. 4.7). On a face
/// with vertices `S`, eq. 4.10 gives `A alpha = m / (2 lambda)` with the Gram matrix
/// `A_ij = G_i · G_j` and `m_i = G_i · P` (eq. 4.12; eq. 4.11 writes its solution by
/// Cramer's rule), `lambda` normalizing `G`. A face whose solution has a negative
/// coefficient does not hold the optimum, which is then on another face, edge or vertex;
/// as the chapter leaves these out, every face of at most four vertices (the optimum's
/// face, by Carathéodory) is solved and the best kept. `P` and `-P` are the same
/// displacement, so both are tried.
///
/// Eq. 4.11's `lambda` as printed sums only two components of `Σ c_i G_i`; the constraint
/// `||G|| = 1` it comes from needs all four, `lambda = ||Σ c_i G_i|| / 2`, used here.
/// Vertices that are zero or not finite are refused with [`Error::Degenerate`].
pub fn nearest_on_simplex(vertices: &[ImagePoint], p: &ImagePoint) -> Result<SimplexNearest> {
    if vertices.is_empty()
        || vertices
            .iter()
            .chain(std::iter::once(p))
            .any(|v| !(v.iter().all(|x| x.is_finite()) && v.norm() > 0.0))
    {
        return Err(Error::Degenerate(
            "the nearest point of a simplex needs finite nonzero vertices and point".into(),
        ));
    }
    let norms: Vec<f64> = vertices.iter().map(|v| v.norm()).collect();
    let units: Vec<ImagePoint> = vertices.iter().zip(&norms).map(|(v, n)| v / *n).collect();
    let p = p.normalize();
    let (plus, minus) = (nearest_oriented(&units, &p), nearest_oriented(&units, &-p));
    let (cosine, support) = if plus.0 >= minus.0 { plus } else { minus };
    let mut weights = vec![0.0; vertices.len()];
    let mut point = ImagePoint::zeros();
    for &(i, a) in &support {
        point += units[i] * a;
        weights[i] = a / norms[i];
    }
    let length = point.norm();
    for w in &mut weights {
        *w /= length;
    }
    Ok(SimplexNearest {
        cosine,
        point: point / length,
        weights,
    })
}

/// The largest `G · p` over unit `G` in the cone of the unit `units`, and the supporting
/// coefficients.
fn nearest_oriented(units: &[ImagePoint], p: &ImagePoint) -> (f64, Vec<(usize, f64)>) {
    let m: Vec<f64> = units.iter().map(|g| g.dot(p)).collect();
    let first = (0..m.len()).fold(0, |b, i| if m[i] > m[b] { i } else { b });
    let mut best = (m[first], vec![(first, 1.0)]);
    for size in 2..=units.len().min(4) {
        for face in combinations(units.len(), size) {
            let gram = DMatrix::from_fn(size, size, |r, c| units[face[r]].dot(&units[face[c]]));
            // Unit diagonal, so the determinant measures how far the face is from flat.
            let det = gram.determinant();
            if det.is_nan() || det <= 1e-12 {
                continue;
            }
            let rhs = DVector::from_iterator(size, face.iter().map(|&i| m[i]));
            let Some(alpha) = gram.cholesky().map(|c| c.solve(&rhs)) else {
                continue;
            };
            if alpha.iter().all(|&a| a > 0.0) {
                // G = Σ alpha_i G_i / |.|, and G · P = sqrt(alpha · m) there.
                let value = alpha.dot(&rhs).max(0.0).sqrt();
                if value > best.0 {
                    best = (
                        value,
                        face.iter().copied().zip(alpha.iter().copied()).collect(),
                    );
                }
            }
        }
    }
    best
}

/// The separation of `motion` from the fixed displacement `obstacle` (chapter 4.4's
/// algorithm): locate `P` against each piece's hull (a hull holding `P` gives 0), take the
/// hull's nearest point, subdivide the pieces that may still hold the minimum, and repeat
/// until `options.stop`.
///
/// The nearest pose of a piece's hull point is at the parameter its coefficients give on
/// the Greville abscissae `i/n` of the Bézier points (the curve's linear precision), and
/// the piece's ends are tried too; [`Separation::distance`] is the best of those.
/// Subdivision also stops before a level would keep more than `MAX_PIECES` pieces or take
/// the face systems solved past `options.max_solves` ([`face_systems`] a piece); the
/// levels reached are reported and their bounds stay valid.
/// [`Error::InvalidOption`] for a non-finite obstacle, more than [`MAX_LEVELS`] levels, a
/// tolerance that is not finite and positive, or more than [`MAX_TASK_POINTS`] samples.
pub fn separation(
    motion: &ImageMotion,
    obstacle: &Pose,
    options: &SeparationOptions,
) -> Result<Separation> {
    if !obstacle.is_finite() {
        return Err(Error::InvalidOption(format!(
            "the obstacle must be a finite displacement, got {obstacle:?}"
        )));
    }
    let max_levels = match options.stop {
        Stop::Levels(n) if n <= MAX_LEVELS => n,
        Stop::Levels(n) => {
            return Err(Error::InvalidOption(format!(
                "at most {MAX_LEVELS} subdivision levels, got {n}"
            )))
        }
        Stop::Tolerance(t) if t.is_finite() && t > 0.0 => MAX_LEVELS,
        Stop::Tolerance(t) => {
            return Err(Error::InvalidOption(format!(
                "the tolerance must be finite and positive, got {t}"
            )))
        }
    };
    if options.samples > MAX_TASK_POINTS {
        return Err(Error::InvalidOption(format!(
            "at most {MAX_TASK_POINTS} sampled poses, got {}",
            options.samples
        )));
    }
    let space = motion.space();
    let p = space.image(obstacle);
    let mut pieces: Vec<BezierCurve> = motion.pieces().to_vec();
    let mut best = (f64::INFINITY, motion.domain().0);
    let (mut levels, mut counts, mut hulls) = (Vec::new(), Vec::new(), Vec::new());
    let mut solved = 0;
    for level in 0..=max_levels {
        if level > 0 {
            pieces = pieces
                .iter()
                .flat_map(|piece| {
                    let (a, b) = piece.halves();
                    [a, b]
                })
                .collect();
        }
        let mut bounds = Vec::with_capacity(pieces.len());
        for piece in &pieces {
            crate::cancel::check()?;
            solved += face_systems(piece.controls().len());
            let near = nearest_on_simplex(piece.controls(), &p)?;
            let (t0, t1) = piece.range();
            let n = piece.degree() as f64;
            let total: f64 = near.weights.iter().sum();
            let greville: f64 = near
                .weights
                .iter()
                .enumerate()
                .map(|(i, w)| w * i as f64 / n)
                .sum::<f64>()
                / total;
            for t in [t0 + (t1 - t0) * greville, t0, t1] {
                let d = ImageSpace::distance(&piece.point(t), &p);
                if d < best.0 {
                    best = (d, t);
                }
            }
            bounds.push(angle_of_cosine(near.cosine));
        }
        // Rounding can put a bound a hair above the pose that realizes it.
        let estimate = bounds
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .min(best.0);
        let keep: Vec<bool> = bounds
            .iter()
            .map(|&b| b <= best.0 + 1e-12 * best.0.max(1e-12))
            .collect();
        let mut kept = keep.iter();
        pieces.retain(|_| *kept.next().unwrap_or(&true));
        levels.push(estimate);
        counts.push(pieces.len());
        hulls.push(pieces.iter().map(|c| c.controls().to_vec()).collect());
        let done = match options.stop {
            Stop::Levels(n) => level == n,
            Stop::Tolerance(t) => best.0 - estimate <= t * best.0,
        };
        let next: usize = pieces
            .iter()
            .map(|c| 2 * face_systems(c.controls().len()))
            .sum();
        if done
            || best.0 == 0.0
            || pieces.len() * 2 > MAX_PIECES
            || solved + next > options.max_solves.min(MAX_SEPARATION_SOLVES)
        {
            break;
        }
    }
    let pose = motion.pose(best.1);
    let sampled = (options.samples > 0).then(|| {
        let (t, distance) = sampled_separation(motion, obstacle, options.samples);
        Sampled {
            samples: options.samples.max(2),
            t,
            distance,
        }
    });
    Ok(Separation {
        obstacle: [obstacle.x, obstacle.y, obstacle.theta],
        length: space.length(),
        length_from: None,
        distance: best.0,
        nearest: Nearest {
            t: best.1,
            pose: [pose.x, pose.y, pose.theta],
        },
        levels,
        pieces: counts,
        sampled,
        hulls,
    })
}

/// The face systems [`nearest_on_simplex`] solves for `n` vertices: one per subset of at
/// most four, `C(n, 1) + … + C(n, 4)`.
pub fn face_systems(n: usize) -> usize {
    (1..=n.min(4))
        .map(|k| (0..k).fold(1, |c, i| c * (n - i) / (i + 1)))
        .sum()
}

/// The slow oracle: the distance at `samples` evenly spaced parameters (ends included),
/// the best `(t, distance)`.
pub fn sampled_separation(motion: &ImageMotion, obstacle: &Pose, samples: usize) -> (f64, f64) {
    let p = motion.space().image(obstacle);
    motion
        .parameters(samples)
        .into_iter()
        .map(|t| (t, ImageSpace::distance(&motion.image(t), &p)))
        .fold((0.0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::motion::BSplineMotion;
    use crate::numeric::rng::SplitMix64;
    use approx::assert_relative_eq;
    use nalgebra::Matrix4;

    fn random_pose(rng: &mut SplitMix64) -> Pose {
        Pose::new(
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-1.5, 1.5),
        )
    }

    fn random_controls(rng: &mut SplitMix64, n: usize) -> Vec<Pose> {
        (0..n)
            .map(|i| {
                let mut p = random_pose(rng);
                p.theta = 0.3 * i as f64 + rng.range(-0.4, 0.4);
                p
            })
            .collect()
    }

    /// Eqs. 4.11–4.12 as printed for a tetrahedron of unit vertices: `c_i` are Cramer's
    /// determinants of the Gram system, and `lambda` normalizes `G` (with all four
    /// components, see [`nearest_on_simplex`]).
    #[test]
    fn interior_solution_is_eqs_4_11_and_4_12() {
        let mut rng = SplitMix64::new(8);
        let space = ImageSpace::new(2.0).unwrap();
        let g: Vec<ImagePoint> = (0..4)
            .map(|_| space.image(&random_pose(&mut rng)))
            .collect();
        let p = (g[0] * 0.3
            + g[1] * 0.2
            + g[2] * 0.4
            + g[3] * 0.1
            + ImagePoint::new(0.0, 0.05, 0.0, 0.0))
        .normalize();
        let m: Vec<f64> = g.iter().map(|gi| gi.dot(&p)).collect();
        let f = |i: usize, j: usize| g[i].dot(&g[j]);
        let gram = Matrix4::from_fn(f);
        let c: Vec<f64> = (0..4)
            .map(|i| {
                let mut a = gram;
                for r in 0..4 {
                    a[(r, i)] = m[r];
                }
                a.determinant()
            })
            .collect();
        let sum: ImagePoint = (0..4).map(|i| g[i] * c[i]).sum();
        let lambda = 0.5 * sum.norm();
        let alphas: Vec<f64> = c.iter().map(|ci| ci / (2.0 * lambda)).collect();
        let near = nearest_on_simplex(&g, &p).unwrap();
        if alphas.iter().all(|&a| a >= 0.0) {
            for (a, w) in alphas.iter().zip(&near.weights) {
                assert_relative_eq!(a, w, epsilon = 1e-10);
            }
        }
        // P inside the tetrahedron: the projective test's case, distance zero.
        let inside = (g[0] + g[1] * 2.0 + g[2] + g[3]).normalize();
        let near = nearest_on_simplex(&g, &inside).unwrap();
        assert_relative_eq!(near.cosine, 1.0, epsilon = 1e-12);
        assert_relative_eq!(near.weights[1] / near.weights[0], 2.0, epsilon = 1e-9);
    }

    /// The simplex's nearest point against dense sampling of the simplex itself, including
    /// points whose optimum is on a face, an edge or a vertex.
    #[test]
    fn nearest_on_simplex_beats_every_sampled_combination() {
        let mut rng = SplitMix64::new(31);
        let space = ImageSpace::new(1.5).unwrap();
        for case in 0..40 {
            let k = 2 + case % 4;
            let vertices: Vec<ImagePoint> = (0..k)
                .map(|_| space.image(&random_pose(&mut rng)) * rng.range(0.5, 2.0))
                .collect();
            let p = space.image(&random_pose(&mut rng));
            let near = nearest_on_simplex(&vertices, &p).unwrap();
            assert!(near.weights.iter().all(|&w| w >= 0.0));
            let rebuilt: ImagePoint = vertices
                .iter()
                .zip(&near.weights)
                .map(|(v, w)| v * *w)
                .sum();
            assert_relative_eq!(rebuilt, near.point, epsilon = 1e-9);
            assert_relative_eq!(near.point.dot(&p).abs(), near.cosine, epsilon = 1e-9);
            // Random combinations, then a shrinking random search from the best one.
            let value = |w: &[f64]| {
                let g: ImagePoint = vertices.iter().zip(w).map(|(v, a)| v * *a).sum();
                g.normalize().dot(&p).abs()
            };
            let mut best: Vec<f64> = vec![1.0; k];
            let mut sampled = value(&best);
            for step in 0..6000 {
                let sigma = if step < 1000 {
                    f64::INFINITY
                } else {
                    0.3 * 0.998f64.powi(step - 1000)
                };
                let w: Vec<f64> = best
                    .iter()
                    .map(|&b| {
                        if sigma.is_finite() {
                            (b + sigma * rng.normal()).max(0.0)
                        } else {
                            rng.uniform().powi(3)
                        }
                    })
                    .collect();
                if w.iter().any(|&a| a > 0.0) && value(&w) > sampled {
                    sampled = value(&w);
                    best = w;
                }
            }
            assert!(
                near.cosine >= sampled - 1e-12,
                "case {case}: {} < {sampled}",
                near.cosine
            );
            assert!(
                near.cosine - sampled < 1e-6,
                "case {case}: {} vs {sampled}",
                near.cosine
            );
        }
        assert!(nearest_on_simplex(&[], &ImagePoint::x()).is_err());
        assert!(nearest_on_simplex(&[ImagePoint::x()], &ImagePoint::zeros()).is_err());
    }

    /// Subdivision against dense sampling on seeded Bézier and B-spline motions.
    #[test]
    fn separation_converges_to_the_sampled_minimum() {
        let mut rng = SplitMix64::new(4);
        for case in 0..24 {
            let controls = random_controls(&mut rng, 4 + case % 3);
            let space = ImageSpace::for_poses(&controls);
            let motion = if case % 2 == 0 {
                ImageMotion::bezier(&controls, space).unwrap()
            } else {
                ImageMotion::bspline(&BSplineMotion::open(&controls).unwrap(), space).unwrap()
            };
            let obstacle = random_pose(&mut rng);
            let found = separation(&motion, &obstacle, &SeparationOptions::default()).unwrap();
            let (t, sampled) = sampled_separation(&motion, &obstacle, 20_001);
            let last = *found.levels.last().unwrap();
            // The estimate bounds the true minimum, hence the sampled one, from below; the
            // nearest pose is within the tolerance of the estimate.
            assert!(
                last <= sampled + 1e-12,
                "case {case}: {last} > {sampled} (t {t})"
            );
            assert!(found.distance - last <= 1e-4 * found.distance);
            assert!(
                found.levels.windows(2).all(|w| w[1] >= w[0] - 1e-12),
                "{:?}",
                found.levels
            );
            assert!(
                (found.distance - sampled).abs() <= 1e-3 * sampled,
                "case {case}"
            );
            let pose = motion.pose(found.nearest.t);
            assert_relative_eq!(pose.x, found.nearest.pose[0]);
            let d = ImageSpace::distance(&space.image(&pose), &space.image(&obstacle));
            assert_relative_eq!(d, found.distance, epsilon = 1e-12);
        }
    }

    #[test]
    fn obstacle_on_the_motion_is_at_distance_zero() {
        let mut rng = SplitMix64::new(6);
        let controls = random_controls(&mut rng, 4);
        let motion = ImageMotion::bezier(&controls, ImageSpace::for_poses(&controls)).unwrap();
        let on = motion.pose(0.37);
        let found = separation(
            &motion,
            &on,
            &SeparationOptions {
                stop: Stop::Levels(12),
                samples: 0,
                ..Default::default()
            },
        )
        .unwrap();
        // The first level's hull holds P (the projective test's zero), and the hull
        // point's Greville parameter is exactly the curve parameter (linear precision).
        assert!(found.distance < 1e-7, "{}", found.distance);
        assert!((found.nearest.t - 0.37).abs() < 1e-6, "{}", found.nearest.t);
        assert!(found.levels[0] < 1e-7, "{:?}", found.levels);
        assert!(found.levels.len() <= 13);
    }

    /// One system per face of at most four vertices; the largest Bézier motion's level-0
    /// hull fits the work bound many times over, and the bound stops subdivision of a
    /// motion whose pieces multiply.
    #[test]
    fn face_systems_bound_the_work() {
        assert_eq!(face_systems(1), 1);
        assert_eq!(face_systems(4), 15);
        assert_eq!(face_systems(16), 16 + 120 + 560 + 1820);
        let per_piece = face_systems(crate::limits::MAX_BEZIER_CONTROLS);
        assert!(MAX_SEPARATION_SOLVES / per_piece >= 1_000);
        // An obstacle at the centre of a symmetric arc: every piece stays a candidate, so
        // only the bounds stop the doubling.
        let controls: Vec<Pose> = (0..16)
            .map(|i| {
                let a = std::f64::consts::PI * i as f64 / 15.0;
                Pose::new(a.cos(), a.sin(), a - std::f64::consts::FRAC_PI_2)
            })
            .collect();
        let motion = ImageMotion::bezier(&controls, ImageSpace::new(1.0).unwrap()).unwrap();
        let found = separation(
            &motion,
            &Pose::new(0.0, 0.0, 0.0),
            &SeparationOptions {
                stop: Stop::Levels(MAX_LEVELS),
                samples: 0,
                ..Default::default()
            },
        )
        .unwrap();
        let solved: usize = found.pieces.iter().sum::<usize>() * per_piece;
        // The bound, not the level count, ends it: the 30th level would pass it.
        assert!(solved <= MAX_SEPARATION_SOLVES, "{:?}", found.pieces);
        assert!(found.levels.len() <= MAX_LEVELS, "{:?}", found.pieces);
        // A smaller bound stops it early, at the level whose doubling would pass it.
        let bounded = separation(
            &motion,
            &Pose::new(0.0, 0.0, 0.0),
            &SeparationOptions {
                stop: Stop::Levels(MAX_LEVELS),
                samples: 0,
                max_solves: 100 * per_piece,
            },
        )
        .unwrap();
        let solved: usize = bounded.pieces.iter().sum::<usize>() * per_piece;
        assert!(solved <= 100 * per_piece, "{:?}", bounded.pieces);
        assert!(bounded.levels.len() < MAX_LEVELS, "{:?}", bounded.pieces);
        assert!(*bounded.levels.last().unwrap() <= found.distance + 1e-12);
    }

    #[test]
    fn refuses_bad_options() {
        let controls = [
            Pose::new(0.0, 0.0, 0.0),
            Pose::new(1.0, 0.0, 0.2),
            Pose::new(2.0, 1.0, 0.3),
        ];
        let motion = ImageMotion::bezier(&controls, ImageSpace::for_poses(&controls)).unwrap();
        let p = Pose::new(1.0, 1.0, 0.0);
        let run = |stop| {
            separation(
                &motion,
                &p,
                &SeparationOptions {
                    stop,
                    samples: 0,
                    ..Default::default()
                },
            )
        };
        assert!(matches!(
            run(Stop::Levels(MAX_LEVELS + 1)),
            Err(Error::InvalidOption(_))
        ));
        assert!(matches!(
            run(Stop::Tolerance(0.0)),
            Err(Error::InvalidOption(_))
        ));
        assert!(matches!(
            run(Stop::Tolerance(f64::NAN)),
            Err(Error::InvalidOption(_))
        ));
        let samples = |samples| {
            separation(
                &motion,
                &p,
                &SeparationOptions {
                    stop: Stop::Levels(2),
                    samples,
                    ..Default::default()
                },
            )
        };
        assert!(samples(MAX_TASK_POINTS).is_ok());
        assert!(matches!(
            samples(MAX_TASK_POINTS + 1),
            Err(Error::InvalidOption(_))
        ));
        let bad = Pose::new(f64::INFINITY, 0.0, 0.0);
        assert!(separation(&motion, &bad, &SeparationOptions::default()).is_err());
        assert_eq!(run(Stop::Levels(0)).unwrap().levels.len(), 1);
    }
}
