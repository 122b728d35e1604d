//! What noisy poses can tell of a mechanism at best: the Cramér–Rao bound of a 1-dof
//! mechanism's dimensions fitted to its poses (Kay 1993, "Fundamentals of Statistical Signal
//! Processing: Estimation Theory", ch. 3), by code of its own, and the rate at which an
//! efficient unbiased estimate would put the pivots within a tolerance.
//!
//! Each pose `i` is the mechanism's pose at an unknown input `φ_i` plus Gaussian noise
//! (`σ_x` on each origin coordinate, `σ_θ` on the angle). With residuals weighted to unit
//! variance, `J` the Jacobian in the dimensions and `g_i` that in `φ_i`, the Fisher
//! information of the dimensions, the inputs eliminated, is
//! `F = Σ_i J_iᵀ (I − g_i g_iᵀ / g_iᵀ g_i) J_i`; any unbiased estimate has covariance at
//! least `F⁻¹`, and the maximum-likelihood estimate reaches it as the noise gets small.
#![allow(dead_code)]

use kinatlas::kinematics::geom::{Point, Pose};
use kinatlas::kinematics::motion::angle_difference;
use nalgebra::{DMatrix, DVector, Vector2};

use kinatlas::numeric::rng::SplitMix64;

/// How far an estimate's pivots are from the true dimensions'.
pub type Distance = Box<dyn Fn(&[f64], &[f64]) -> f64>;

/// A 1-dof mechanism whose body poses are a function of its dimensions and its input.
#[derive(Clone, Copy)]
pub enum Model {
    /// `[a0x, a0y, b0x, b0y, crank, rocker, pax, pay, pbx, pby]`: the pivots, the two
    /// links and the two pins in the body frame.
    FourBar,
    /// `[a0x, a0y, crank, γ, h, pax, pay, pbx, pby]`: the crank pivot, the crank, the
    /// slider line `(cos γ, sin γ)·X = h` and the two pins in the body frame.
    SliderCrank,
    /// `[cx, cy, r1, r2, α2, c0x, c0y, r, pax, pay, pbx, pby]`: the pin `P` driven by a
    /// geared 2R dyad, `c + r1 e^{iψ} + r2 e^{i(α2 − ψ)}` (an ellipse of semi-axes
    /// `r1 ± r2`), `Q` on a rocker of radius `r` about `c0`, and the pins in the body frame.
    Geared2R,
    /// `[cx, cy, r1, r2, α2, γ, h, pax, pay, pbx, pby]`: `P` on the geared 2R's ellipse as
    /// in [`Model::Geared2R`], `Q` on the slider line `(cos γ, sin γ)·X = h`; with `r2 = 0`
    /// it is the [`Model::SliderCrank`] of the same numbers (less `r2` and `α2`).
    GearedSlider,
    /// `[a0x, a0y, b0x, b0y, l2, l3, l4, u, v, c0x, c0y, r, pax, pay, pbx, pby]`: `P`
    /// pinned to the coupler point `(u, v)` (coupler frame) of the four-bar of pivots `A0`,
    /// `B0`, links `l2, l3, l4`, assembled on branch `inner`; `Q` on a rocker of radius `r`
    /// about `c0`; the pins in the body frame.
    SixBar { inner: f64 },
}

fn unit(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}

fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// Where the circle of radius `l` about `p` meets the circle of radius `r` about `c`, on
/// branch `sign`.
fn meet(p: Vector2<f64>, l: f64, c: Vector2<f64>, r: f64, sign: f64) -> Option<Vector2<f64>> {
    let d = c - p;
    let dd = d.norm();
    let along = (l * l - r * r + dd * dd) / (2.0 * dd);
    let h2 = l * l - along * along;
    (dd > 0.0 && h2 >= 0.0).then(|| p + (d * along + perp(d) * (sign * h2.sqrt())) / dd)
}

/// Where the circle of radius `l` about `p` meets the line `(cos γ, sin γ)·X = h`, on
/// branch `sign`.
fn on_line(p: Vector2<f64>, l: f64, gamma: f64, h: f64, sign: f64) -> Option<Vector2<f64>> {
    let n = unit(gamma);
    let off = h - n.dot(&p);
    let h2 = l * l - off * off;
    (h2 >= 0.0).then(|| p + n * off + perp(n) * (sign * h2.sqrt()))
}

/// The body pose with pins `pa`, `pb` (body frame) at `a`, `b` (fixed frame).
fn pose_through(pa: Vector2<f64>, pb: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> Pose {
    let (body, fixed) = (pb - pa, b - a);
    let theta = fixed.y.atan2(fixed.x) - body.y.atan2(body.x);
    let (s, c) = theta.sin_cos();
    let origin = a - Vector2::new(c * pa.x - s * pa.y, s * pa.x + c * pa.y);
    Pose::new(origin.x, origin.y, theta)
}

impl Model {
    pub fn dimensions(self) -> usize {
        match self {
            Model::FourBar => 10,
            Model::SliderCrank => 9,
            Model::Geared2R => 12,
            Model::GearedSlider => 11,
            Model::SixBar { .. } => 16,
        }
    }

    /// The body pose at input `phi` on branch `sign` (±1), `None` where it does not close.
    pub fn pose(self, x: &[f64], phi: f64, sign: f64) -> Option<Pose> {
        let v = |i: usize| Vector2::new(x[i], x[i + 1]);
        match self {
            Model::FourBar => {
                let (pa, pb) = (v(6), v(8));
                let a = v(0) + unit(phi) * x[4];
                let (l3, l4) = ((pb - pa).norm(), x[5]);
                let d = v(2) - a;
                let dd = d.norm();
                let along = (l3 * l3 - l4 * l4 + dd * dd) / (2.0 * dd);
                let h2 = l3 * l3 - along * along;
                (dd > 0.0 && h2 >= 0.0).then(|| {
                    let b = a + (d * along + perp(d) * (sign * h2.sqrt())) / dd;
                    pose_through(pa, pb, a, b)
                })
            }
            Model::SliderCrank => {
                let (pa, pb) = (v(5), v(7));
                let a = v(0) + unit(phi) * x[2];
                let b = on_line(a, (pb - pa).norm(), x[3], x[4], sign)?;
                Some(pose_through(pa, pb, a, b))
            }
            Model::GearedSlider => {
                let (pa, pb) = (v(7), v(9));
                let a = v(0) + unit(phi) * x[2] + unit(x[4] - phi) * x[3];
                let b = on_line(a, (pb - pa).norm(), x[5], x[6], sign)?;
                Some(pose_through(pa, pb, a, b))
            }
            Model::Geared2R => {
                let (pa, pb) = (v(8), v(10));
                let a = v(0) + unit(phi) * x[2] + unit(x[4] - phi) * x[3];
                let b = meet(a, (pb - pa).norm(), v(5), x[7], sign)?;
                Some(pose_through(pa, pb, a, b))
            }
            Model::SixBar { inner } => {
                let (pa, pb) = (v(12), v(14));
                let a = v(0) + unit(phi) * x[4];
                let b = meet(a, x[5], v(2), x[6], inner)?;
                let e = (b - a) / x[5];
                let p = a + e * x[7] + perp(e) * x[8];
                let q = meet(p, (pb - pa).norm(), v(9), x[11], sign)?;
                Some(pose_through(pa, pb, p, q))
            }
        }
    }

    /// The covariance bound `F⁻¹` of the dimensions `x` from the poses it takes at
    /// `inputs` (`(φ_i, branch)`), noise `sigma_x` and `sigma_theta`; `None` when the
    /// information is singular.
    pub fn covariance(
        self,
        x: &[f64],
        inputs: &[(f64, f64)],
        sigma_x: f64,
        sigma_theta: f64,
    ) -> Option<DMatrix<f64>> {
        let p = self.dimensions();
        // The weighted difference of two poses, angles wrapped.
        let difference = |a: Option<Pose>, b: Option<Pose>| -> Option<DVector<f64>> {
            let (a, b) = (a?, b?);
            Some(DVector::from_vec(vec![
                (a.x - b.x) / sigma_x,
                (a.y - b.y) / sigma_x,
                angle_difference(a.theta, b.theta) / sigma_theta,
            ]))
        };
        let mut info = DMatrix::<f64>::zeros(p, p);
        let mut shifted = x.to_vec();
        for &(phi, sign) in inputs {
            let h = 1e-6;
            let g =
                difference(self.pose(x, phi + h, sign), self.pose(x, phi - h, sign))? / (2.0 * h);
            let mut jacobian = DMatrix::<f64>::zeros(3, p);
            for k in 0..p {
                let step = 1e-6 * (1.0 + x[k].abs());
                shifted[k] = x[k] + step;
                let up = self.pose(&shifted, phi, sign);
                shifted[k] = x[k] - step;
                let down = self.pose(&shifted, phi, sign);
                shifted[k] = x[k];
                jacobian.set_column(k, &(difference(up, down)? / (2.0 * step)));
            }
            let projector = DMatrix::<f64>::identity(3, 3) - &g * g.transpose() / g.norm_squared();
            info += jacobian.transpose() * projector * &jacobian;
        }
        info.try_inverse()
    }

    /// The fraction of `draws` Gaussian estimates about `x` with covariance `cov` whose
    /// pivots are within `tolerance` by `distance(x, estimate)`.
    pub fn attainable(
        self,
        x: &[f64],
        cov: &DMatrix<f64>,
        tolerance: f64,
        draws: usize,
        rng: &mut SplitMix64,
        distance: &dyn Fn(&[f64], &[f64]) -> f64,
    ) -> f64 {
        let p = self.dimensions();
        let Some(cholesky) = cov.clone().cholesky() else {
            return 0.0;
        };
        let l = cholesky.l();
        let truth = DVector::from_column_slice(x);
        let within = (0..draws)
            .filter(|_| {
                let z = DVector::from_fn(p, |_, _| rng.normal());
                let estimate = &truth + &l * z;
                distance(x, estimate.as_slice()) <= tolerance
            })
            .count();
        within as f64 / draws.max(1) as f64
    }
}

/// The RMS length of the deviation of the point at dimensions `i, i + 1` (`sqrt(tr Σ)`).
pub fn point_spread(cov: &DMatrix<f64>, i: usize) -> f64 {
    (cov[(i, i)] + cov[(i + 1, i + 1)]).sqrt()
}

/// The standard deviation of the linear form `w` of the dimensions.
pub fn form_spread(cov: &DMatrix<f64>, w: &DVector<f64>) -> f64 {
    w.dot(&(cov * w)).sqrt()
}

impl Model {
    /// Where the pins lie in the body: the dimensions' indices of the crank pin's `x`.
    fn pins(self) -> [usize; 2] {
        match self {
            Model::FourBar => [6, 8],
            Model::SliderCrank => [5, 7],
            Model::Geared2R => [8, 10],
            Model::GearedSlider => [7, 9],
            Model::SixBar { .. } => [12, 14],
        }
    }

    /// The input and branch at which the mechanism `x` takes the body pose `pose`: the
    /// crank pin's angle about the crank pivot, and the branch putting the other pin
    /// nearest its place.
    pub fn input(self, x: &[f64], pose: &Pose) -> (f64, f64) {
        if matches!(
            self,
            Model::Geared2R | Model::GearedSlider | Model::SixBar { .. }
        ) {
            return self.searched_input(x, pose);
        }
        let [i, j] = self.pins().map(|k| Point::new(x[k], x[k + 1]));
        let (a, b) = (pose.apply(i), pose.apply(j));
        let phi = (a.y - x[1]).atan2(a.x - x[0]);
        let miss = |sign: f64| {
            self.pose(x, phi, sign)
                .map_or(f64::INFINITY, |p| (p.apply(j) - b).norm())
        };
        (phi, if miss(1.0) <= miss(-1.0) { 1.0 } else { -1.0 })
    }

    /// The input and branch at which the mechanism `x` comes nearest the body pose `pose`,
    /// by search: a grid of 3600 inputs on both branches, then golden-section refinement.
    fn searched_input(self, x: &[f64], pose: &Pose) -> (f64, f64) {
        let (phi, sign, _) = self.nearest(x, pose, 1.0, 1.0);
        (phi, sign)
    }

    /// The input, branch and weighted squared miss `(Δx² + Δy²) / σ_x² + Δθ² / σ_θ²` of
    /// the pose of the mechanism `x` nearest `pose`: a grid of 3600 inputs on both
    /// branches, then golden-section refinement.
    fn nearest(self, x: &[f64], pose: &Pose, sigma_x: f64, sigma_theta: f64) -> (f64, f64, f64) {
        let miss = |phi: f64, sign: f64| {
            self.pose(x, phi, sign).map_or(f64::INFINITY, |p| {
                ((p.x - pose.x).powi(2) + (p.y - pose.y).powi(2)) / (sigma_x * sigma_x)
                    + (angle_difference(p.theta, pose.theta) / sigma_theta).powi(2)
            })
        };
        let step = std::f64::consts::TAU / 3600.0;
        let (mut best, mut sign, mut low) = (f64::INFINITY, 1.0, 0.0);
        for s in [1.0, -1.0] {
            for k in 0..3600 {
                let m = miss(k as f64 * step, s);
                if m < best {
                    (best, sign, low) = (m, s, k as f64 * step);
                }
            }
        }
        let (mut a, mut b) = (low - step, low + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if miss(c, sign) < miss(d, sign) {
                b = d;
            } else {
                a = c;
            }
        }
        let phi = 0.5 * (a + b);
        (phi, sign, miss(phi, sign).min(best))
    }

    /// The weighted residual sum of squares of `poses` against the mechanism `x`, each pose
    /// against the nearest pose the mechanism reaches ([`Model::nearest`]).
    pub fn residual(self, x: &[f64], poses: &[Pose], sigma_x: f64, sigma_theta: f64) -> f64 {
        poses
            .iter()
            .map(|p| self.nearest(x, p, sigma_x, sigma_theta).2)
            .sum()
    }
}

impl Model {
    /// The maximum-likelihood dimensions of this type on `poses` from `x0`, and their
    /// weighted residual sum of squares (as [`Model::residual`]): Levenberg–Marquardt on
    /// the dimensions and every pose's input together, each pose on the branch it starts
    /// on. `None` where `x0` does not reach every pose.
    pub fn fit(
        self,
        x0: &[f64],
        poses: &[Pose],
        sigma_x: f64,
        sigma_theta: f64,
    ) -> Option<(Vec<f64>, f64)> {
        let (n, p) = (poses.len(), self.dimensions());
        let mut x = x0.to_vec();
        let mut inputs: Vec<(f64, f64)> = poses
            .iter()
            .map(|q| {
                let (phi, sign, _) = self.nearest(&x, q, sigma_x, sigma_theta);
                (phi, sign)
            })
            .collect();
        let residuals = |x: &[f64], inputs: &[(f64, f64)]| -> Option<DVector<f64>> {
            let mut r = DVector::zeros(3 * n);
            for (i, (q, &(phi, sign))) in poses.iter().zip(inputs).enumerate() {
                let a = self.pose(x, phi, sign)?;
                r[3 * i] = (a.x - q.x) / sigma_x;
                r[3 * i + 1] = (a.y - q.y) / sigma_x;
                r[3 * i + 2] = angle_difference(a.theta, q.theta) / sigma_theta;
            }
            Some(r)
        };
        let mut r = residuals(&x, &inputs)?;
        let mut damping = 1e-3;
        for _ in 0..200 {
            // The Jacobian in (dimensions, inputs): the inputs' columns are one pose each.
            let mut jacobian = DMatrix::<f64>::zeros(3 * n, p + n);
            let mut shifted = x.clone();
            for k in 0..p {
                let step = 1e-7 * (1.0 + x[k].abs());
                shifted[k] = x[k] + step;
                let up = residuals(&shifted, &inputs);
                shifted[k] = x[k] - step;
                let down = residuals(&shifted, &inputs);
                shifted[k] = x[k];
                let (Some(up), Some(down)) = (up, down) else {
                    return Some((x.clone(), r.norm_squared()));
                };
                jacobian.set_column(k, &((up - down) / (2.0 * step)));
            }
            for (i, &(phi, sign)) in inputs.iter().enumerate() {
                let h = 1e-7;
                let (Some(up), Some(down)) =
                    (self.pose(&x, phi + h, sign), self.pose(&x, phi - h, sign))
                else {
                    return Some((x.clone(), r.norm_squared()));
                };
                jacobian[(3 * i, p + i)] = (up.x - down.x) / (2.0 * h * sigma_x);
                jacobian[(3 * i + 1, p + i)] = (up.y - down.y) / (2.0 * h * sigma_x);
                jacobian[(3 * i + 2, p + i)] =
                    angle_difference(up.theta, down.theta) / (2.0 * h * sigma_theta);
            }
            let normal = jacobian.transpose() * &jacobian;
            let gradient = jacobian.transpose() * &r;
            let before = r.norm_squared();
            let mut improved = false;
            while damping < 1e12 {
                let mut damped = normal.clone();
                for d in 0..p + n {
                    damped[(d, d)] += damping * normal[(d, d)].max(1e-12);
                }
                let Some(step) = damped.cholesky().map(|c| c.solve(&(-&gradient))) else {
                    damping *= 4.0;
                    continue;
                };
                let trial_x: Vec<f64> = x.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
                let trial_inputs: Vec<(f64, f64)> = inputs
                    .iter()
                    .zip(step.iter().skip(p))
                    .map(|(&(phi, sign), d)| (phi + d, sign))
                    .collect();
                match residuals(&trial_x, &trial_inputs) {
                    Some(trial) if trial.norm_squared() < before => {
                        (x, inputs, r) = (trial_x, trial_inputs, trial);
                        damping = (damping / 3.0).max(1e-12);
                        improved = true;
                        break;
                    }
                    _ => damping *= 4.0,
                }
            }
            if !improved || before - r.norm_squared() <= 1e-12 * before.max(1e-300) {
                break;
            }
        }
        // The inputs searched again over the whole cycle, on either branch.
        let searched = self.residual(&x, poses, sigma_x, sigma_theta);
        Some((x, r.norm_squared().min(searched)))
    }
}
