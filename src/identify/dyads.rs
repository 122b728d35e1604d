//! The exact dyads of a motion in closed form: every body point whose trajectory is a circle
//! (an RR dyad) or a line (a PR dyad), found by linear algebra on all the poses at once.
//!
//! A body point `p` (moving frame) is at `V_i = R_i p + d_i` in pose `i` (eq. 7.1). It stays
//! on the circle of centre `c` and radius `r` when `|V_i − c|² = r²` for every pose — the RR
//! dyad's constraint manifold, eq. 5.1–5.2 with equality (one link: `F = r²/4`), in pose
//! coordinates. In complex numbers (`E_i = e^{jα_i}`, `D_i = d_{x,i} + j d_{y,i}` as in
//! eq. 7.12) this expands to
//!
//! ```text
//! λ |D_i|² + 2 Re(E_i D̄_i P) − 2 Re(E_i W) − 2 Re(D_i C̄) − K = 0,
//! ```
//!
//! with `λ = 1`, `P = p`, `C = c`, `W = p c̄` and `K = r² − |p|² − |c|²`: **linear** in the
//! eight real numbers `z = (λ, P, W, C, K)`, one equation per pose, homogeneous in `z`. Every
//! exact dyad of the motion is a null vector of the `N × 8` matrix of these rows that also
//! lies on the quadric
//!
//! ```text
//! λ W = P C̄          (two real equations),
//! ```
//!
//! which the scaled dyad `μ z` satisfies for every `μ`; its body point is `p = P / λ = W / C̄`.
//! A slider (a PR dyad, the circle's centre gone to infinity) is the limit `λ = 0`, `P = 0`:
//! `Re(E_i W) + Re(D_i C̄) + K/2 = 0` says that `p = W / C̄` stays on the line of normal `C`.
//!
//! A four-bar's coupler motion has exactly two such null vectors, its two dyads (its image
//! curve is the intersection of their two constraint quadrics; every quadric of the pencil
//! they span contains it): the null space is a pencil, and the dyads are the points of the
//! pencil on the quadric. This holds on any portion of the motion, however short, since the
//! rows are analytic in the motion's parameter. So the smallest right singular vectors of
//! the matrix (the null space, or under noise the nearest to it) are searched for the
//! points where `λ W − P C̄` vanishes, or is least: each is an exact dyad of an exact motion,
//! and a seed in the basin of the geometric least-squares fit
//! ([`super::circle_point_from`], [`super::line_point_from`]) of a noisy one. The search
//! runs in the net of the three smallest vectors (two conics in the projective plane meet in
//! up to four points, among them the pencil's two), so that a third small singular value —
//! a short or noisy portion, or a motion with more dyads — does not hide one.
//!
//! Everything is computed in coordinates centred on the frame origin's path and divided by
//! the motion size (as [`super::burmester`] does), with the matrix's columns equilibrated,
//! so tasks at any scale and place give the same seeds.

use nalgebra::{DMatrix, Vector2, Vector3};

use super::least_squares::{circle_point_from, line_point_from};
use super::PointConstraint;
use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;
use crate::shape::curve::rms_radius;

/// Right singular vectors spanning the searched net: the smallest three.
const NET: usize = 3;

/// Starting directions of the search on the net's unit sphere (a hemisphere suffices: the
/// net is projective).
const STARTS: usize = 48;

/// Gauss–Newton steps per start.
const STEPS: usize = 40;

/// Net points closer than this (as unit vectors, up to sign) are one.
const SAME_DIRECTION: f64 = 1e-6;

/// A point of the net is a candidate when `|λ W − P C̄|` is at most this (the net's vectors
/// are unit vectors of equilibrated coordinates): a near-miss of the quadric under noise is
/// kept, a point far from it is no dyad.
const ON_QUADRIC: f64 = 0.05;

/// Body points farther than this many motion sizes from the frame origin are dropped.
const FAR_POINT: f64 = 100.0;

/// Centres farther than this many motion sizes: the dyad is a slider's, and its line is
/// fitted too.
const FAR_CENTRE: f64 = 10.0;

/// The candidate body points of exact dyads (moving frame, real coordinates): the points of
/// the net of the smallest right singular vectors on the dyad quadric (see the module
/// docs), each with whether its centre is far enough to be a slider's. Empty when the motion
/// has fewer than eight poses (the rows then have a null space of their own) or its frame
/// origin does not move.
pub fn dyad_seeds(motion: &Motion) -> Vec<(Point, bool)> {
    let poses = motion.poses();
    if poses.len() < 8 {
        return Vec::new();
    }
    let origins = motion.trajectory(Point::origin());
    let scale = rms_radius(&origins);
    if !(scale > 0.0 && scale.is_finite()) {
        return Vec::new();
    }
    let n = origins.len() as f64;
    let mean = origins
        .iter()
        .fold(Vector2::zeros(), |s, q| s + q.coords / n);
    let mut rows = DMatrix::<f64>::zeros(poses.len(), 8);
    for (i, pose) in poses.iter().enumerate() {
        let (dx, dy) = ((pose.x - mean.x) / scale, (pose.y - mean.y) / scale);
        let (s, c) = pose.theta.sin_cos();
        // E D̄ = (c dx + s dy) + j (s dx − c dy).
        let (qr, qi) = (c * dx + s * dy, s * dx - c * dy);
        let row = [
            dx * dx + dy * dy,
            2.0 * qr,
            -2.0 * qi,
            -2.0 * c,
            2.0 * s,
            -2.0 * dx,
            -2.0 * dy,
            -1.0,
        ];
        for (k, v) in row.into_iter().enumerate() {
            rows[(i, k)] = v;
        }
    }
    // Equilibrated columns: z = D z' with D the columns' inverse RMS.
    let mut weights = [1.0; 8];
    for (k, w) in weights.iter_mut().enumerate() {
        let rms = (rows.column(k).norm_squared() / n).sqrt();
        if rms > 0.0 && rms.is_finite() {
            *w = 1.0 / rms;
            rows.column_mut(k).scale_mut(*w);
        }
    }
    let gram = rows.transpose() * &rows;
    let Some(eigen) = nalgebra::SymmetricEigen::try_new(
        gram,
        crate::numeric::SVD_EPSILON,
        crate::numeric::DECOMPOSITION_SWEEPS,
    ) else {
        return Vec::new();
    };
    let mut order: Vec<usize> = (0..8).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    // The net's basis in real (unequilibrated) coordinates.
    let basis: Vec<[f64; 8]> = order[..NET]
        .iter()
        .map(|&k| {
            let v = eigen.eigenvectors.column(k);
            std::array::from_fn(|j| v[j] * weights[j])
        })
        .collect();
    let quadric = Quadric::new(&basis);
    let mut found: Vec<Vector3<f64>> = Vec::new();
    for start in hemisphere(STARTS) {
        let Some(a) = quadric.solve(start) else {
            continue;
        };
        if quadric.residual(&a) > ON_QUADRIC
            || found
                .iter()
                .any(|b| (b - a).norm().min((b + a).norm()) <= SAME_DIRECTION)
        {
            continue;
        }
        found.push(a);
    }
    let mut seeds = Vec::new();
    for a in found {
        let z: [f64; 8] = std::array::from_fn(|j| (0..NET).map(|k| a[k] * basis[k][j]).sum());
        let (lambda, p, w, c) = (
            z[0],
            Vector2::new(z[1], z[2]),
            Vector2::new(z[3], z[4]),
            Vector2::new(z[5], z[6]),
        );
        // p from λ p = P and C̄ p = W together, by least squares: (λ P + C W) / (λ² + |C|²)
        // in complex numbers.
        let cw = Vector2::new(c.x * w.x - c.y * w.y, c.x * w.y + c.y * w.x);
        let denominator = lambda * lambda + c.norm_squared();
        if denominator.is_nan() || denominator <= 0.0 {
            continue;
        }
        let body = (p * lambda + cw) / denominator;
        if !(body.norm() <= FAR_POINT && body.x.is_finite() && body.y.is_finite()) {
            continue;
        }
        let far = c.norm() >= FAR_CENTRE * lambda.abs();
        seeds.push((Point::new(body.x * scale, body.y * scale), far));
    }
    seeds
}

/// The exact dyads of the motion: each seed of [`dyad_seeds`] refined by the geometric
/// least-squares circle fit (and line fit when its centre is far), those that converge.
pub fn exact_dyads(motion: &Motion) -> Vec<PointConstraint> {
    let mut out = Vec::new();
    for (seed, far) in dyad_seeds(motion) {
        out.extend(circle_point_from(motion, seed).ok());
        if far {
            out.extend(line_point_from(motion, seed).ok());
        }
    }
    out.retain(|c| c.error.is_finite());
    out
}

/// The quadric `λ W − P C̄` on the net `z = Σ a_k v_k`: a complex quadratic form in `a`.
struct Quadric {
    /// `q[j][k] = B(v_j, v_k)`, `B` the symmetric bilinear form of `λ W − P C̄`.
    q: [[(f64, f64); NET]; NET],
}

impl Quadric {
    fn new(basis: &[[f64; 8]]) -> Quadric {
        // λ W − P C̄ = (λ Wx − Px Cx − Py Cy) + j (λ Wy − Py Cx + Px Cy).
        let form = |u: &[f64; 8], v: &[f64; 8]| {
            let re = u[0] * v[3] - u[1] * v[5] - u[2] * v[6];
            let im = u[0] * v[4] - u[2] * v[5] + u[1] * v[6];
            (re, im)
        };
        let q = std::array::from_fn(|j| {
            std::array::from_fn(|k| {
                let (a, b) = (form(&basis[j], &basis[k]), form(&basis[k], &basis[j]));
                (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1))
            })
        });
        Quadric { q }
    }

    /// The form's value at `a` and its gradient (real and imaginary parts).
    fn value(&self, a: &Vector3<f64>) -> (Vector2<f64>, [Vector3<f64>; 2]) {
        let mut g = Vector2::zeros();
        let mut grad = [Vector3::zeros(), Vector3::zeros()];
        for j in 0..NET {
            for k in 0..NET {
                let (re, im) = self.q[j][k];
                g += Vector2::new(re, im) * a[j] * a[k];
                grad[0][j] += 2.0 * re * a[k];
                grad[1][j] += 2.0 * im * a[k];
            }
        }
        (g, grad)
    }

    /// `|λ W − P C̄|` at the unit vector `a`.
    fn residual(&self, a: &Vector3<f64>) -> f64 {
        self.value(a).0.norm()
    }

    /// Gauss–Newton on the unit sphere from `a`: a zero of the form, or where it is least.
    fn solve(&self, start: Vector3<f64>) -> Option<Vector3<f64>> {
        let mut a = start.normalize();
        for _ in 0..STEPS {
            let (g, grad) = self.value(&a);
            // A basis of the tangent plane at `a`.
            let helper = if a.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let e1 = a.cross(&helper).normalize();
            let e2 = a.cross(&e1);
            let j = nalgebra::Matrix2::new(
                grad[0].dot(&e1),
                grad[0].dot(&e2),
                grad[1].dot(&e1),
                grad[1].dot(&e2),
            );
            // Damped least squares: a zero where the conics cross, the least value where
            // noise has moved them apart.
            let jt = j.transpose();
            let damping = 1e-12 * (jt * j).trace().max(1e-300);
            let step = (jt * j + nalgebra::Matrix2::identity() * damping)
                .try_inverse()
                .map(|m| -(m * (jt * g)))?;
            let step = if step.norm() > 0.5 {
                step * (0.5 / step.norm())
            } else {
                step
            };
            a = (a + e1 * step.x + e2 * step.y).normalize();
            if !a.iter().all(|v| v.is_finite()) {
                return None;
            }
            if step.norm() <= 1e-14 {
                break;
            }
        }
        Some(a)
    }
}

/// `count` roughly even directions on the upper unit hemisphere (a Fibonacci spiral).
fn hemisphere(count: usize) -> impl Iterator<Item = Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count).map(move |i| {
        let z = (i as f64 + 0.5) / count as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        Vector3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use crate::identify::FixedCurve;
    use crate::kinematics::geom::Pose;
    use crate::kinematics::linkage::{Branch, FourBar, Grashof};
    use crate::numeric::rng::SplitMix64;
    use std::f64::consts::TAU;

    fn has(found: &[PointConstraint], p: Point, tol: f64) -> Option<&PointConstraint> {
        found
            .iter()
            .filter(|c| (Point::new(c.body_point[0], c.body_point[1]) - p).norm() <= tol)
            .min_by(|a, b| a.error.total_cmp(&b.error))
    }

    #[test]
    fn chapter_7_6_crank_rocker_has_both_pins() {
        let (linkage, motion) = crank_rocker();
        let found = exact_dyads(&motion);
        let a = has(&found, Point::new(0.0, 0.0), 1e-6).expect("crank pin");
        let b = has(&found, Point::new(5.0, 0.0), 1e-6).expect("rocker pin");
        assert!(a.error < 1e-9 && b.error < 1e-9, "{a:?} {b:?}");
        // The rocker swings: an arc about the rocker pivot.
        let FixedCurve::Arc { center, radius, .. } = b.fixed else {
            panic!("{b:?}")
        };
        assert!((center[0] - 3.8).abs() < 1e-6 && center[1].abs() < 1e-6);
        assert!((radius - linkage.rocker).abs() < 1e-6);
    }

    #[test]
    fn slider_crank_has_its_crank_pin_and_slider() {
        let motion = slider_crank(100);
        let found = exact_dyads(&motion);
        let a = has(&found, Point::new(0.0, 0.0), 1e-6).expect("crank pin");
        assert!(a.error < 1e-9, "{a:?}");
        let slider = found
            .iter()
            .find(|c| c.family == "line")
            .expect("a line point");
        assert!(
            (Point::new(slider.body_point[0], slider.body_point[1]) - Point::new(3.0, 0.0)).norm()
                < 1e-6
                && slider.error < 1e-9,
            "{slider:?}"
        );
    }

    /// A random crank-rocker (ground 1, links within a factor 4) and a branch.
    fn random_crank_rocker(rng: &mut SplitMix64) -> (FourBar, Branch) {
        loop {
            let mut len = || 4f64.powf(rng.range(-1.0, 1.0));
            let (l2, l3, l4) = (len(), len(), len());
            let ground = [Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
            let Ok(linkage) = FourBar::new(ground, l2, l3, l4, [0.0, 0.0]) else {
                continue;
            };
            if linkage.grashof() == Grashof::CrankRocker {
                let branch = if rng.uniform() < 0.5 {
                    Branch::Plus
                } else {
                    Branch::Minus
                };
                return (linkage, branch);
            }
        }
    }

    /// 40% open portions of random crank-rockers' coupler motions (100 poses), in random
    /// body frames at random places and scales: both pins are found to 1e-6 of the motion
    /// size, each with an error below 1e-9.
    #[test]
    fn partial_crank_rocker_motions_have_both_pins() {
        let mut rng = SplitMix64::new(33);
        for case in 0..40 {
            let (linkage, branch) = random_crank_rocker(&mut rng);
            let start = rng.range(0.0, TAU);
            let body = Pose::new(
                rng.range(-1.0, 2.0),
                rng.range(-1.0, 1.0),
                rng.range(0.0, TAU),
            );
            let place = Pose::new(
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(0.0, TAU),
            );
            let size = 10f64.powf(rng.range(-2.0, 3.0));
            let poses: Vec<Pose> = (0..100)
                .map(|i| {
                    let at = linkage
                        .position(start + 0.4 * TAU * i as f64 / 99.0, branch)
                        .expect("a crank-rocker assembles at every crank angle");
                    let ab = at.b - at.a;
                    let coupler = Pose::new(at.a.x, at.a.y, ab.y.atan2(ab.x));
                    let p = place.compose(&coupler.compose(&body));
                    Pose::new(p.x * size, p.y * size, p.theta)
                })
                .collect();
            let motion = Motion::new(poses, false).unwrap();
            let scale = crate::identify::motion_scale(&motion);
            let inv = body.inverse();
            let pins =
                [Point::origin(), Point::new(linkage.coupler, 0.0)].map(|q| inv.apply(q) * size);
            let found = exact_dyads(&motion);
            for (k, pin) in pins.iter().enumerate() {
                let c = has(&found, *pin, 1e-6 * scale)
                    .unwrap_or_else(|| panic!("case {case}: pin {k} {pin:?} not in {found:?}"));
                assert!(c.error < 1e-9, "case {case}: pin {k}: {c:?}");
            }
        }
    }

    #[test]
    fn too_few_poses_or_no_motion_give_no_seeds() {
        let (_, motion) = crank_rocker();
        let short = Motion::new(motion.poses()[..7].to_vec(), false).unwrap();
        assert!(dyad_seeds(&short).is_empty());
        let still = rotation_about(Point::origin(), (0..20).map(|i| 0.1 * i as f64));
        assert!(dyad_seeds(&Motion::new(still, false).unwrap()).is_empty());
    }
}
