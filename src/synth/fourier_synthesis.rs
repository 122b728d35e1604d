//! The chapter 6 formulation: the task and the coupler curve as finite Fourier series in
//! the input angle (eqs. 6.12–6.17), the closed forms that remove six of the ten design
//! variables (eqs. 6.25, 6.26, 6.29), the structural error `I` (eq. 6.27) and the
//! feasibility test over the input range (eq. 6.31).

use std::f64::consts::TAU;

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::{to_complex, Point};
use crate::kinematics::linkage::{Branch, FourBar};

/// A point of the reduced search space `S̄1` (eq. 6.30) with its assembly configuration:
/// the link ratios `l2/l1, l3/l1, l4/l1`, the initial input angle `φ0` and the `±` of eq.
/// 6.8. Library candidates enter the search as such points ([`super::Start::Seeds`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignPoint {
    /// `[l2/l1, l3/l1, l4/l1]`.
    pub ratios: [f64; 3],
    /// Initial input angle `φ0` (eq. 6.1), radians relative to the ground line.
    pub phi0: f64,
    /// Assembly configuration.
    pub branch: Branch,
}

/// Least-squares finite Fourier series on a fixed parameter grid (eqs. 3.10–3.20),
/// precomputed as the matrix `W` with `alpha_k = Σ_i W_{ki} z_i`.
///
/// The weighted problem `min Σ_i q_i |z_i - Σ_k alpha_k e^{jkθ_i}|²` is solved once by the
/// SVD of `Q^{1/2} V` (`V_{ik} = e^{jkθ_i}`): the same solution as the normal equations
/// `Ω X = Y` of eq. 3.17 (equal to them for equal weights), without squaring the
/// condition number, which grows quickly for short input ranges and several harmonics.
#[derive(Clone, Debug)]
pub(crate) struct FourierBasis {
    order: usize,
    samples: usize,
    /// Row-major `(2p + 1) × M`.
    w: Vec<Complex64>,
}

impl FourierBasis {
    /// The basis of order `p` on parameters `theta` with weights `q`.
    pub(crate) fn new(theta: &[f64], q: &[f64], p: usize) -> Result<Self> {
        let (m, dim) = (theta.len(), 2 * p + 1);
        if m < dim {
            return Err(Error::Degenerate(format!(
                "{p} harmonics need at least {dim} task points, got {m}"
            )));
        }
        let a = DMatrix::from_fn(m, dim, |i, k| {
            Complex64::from_polar(q[i].sqrt(), (k as f64 - p as f64) * theta[i])
        });
        let singular = || {
            Error::Degenerate(format!(
                "{p} harmonics cannot be fitted over this input range (the least-squares \
                 system is singular); use fewer harmonics or a longer range"
            ))
        };
        let svd = nalgebra::SVD::try_new(
            a,
            true,
            true,
            crate::numeric::SVD_EPSILON,
            crate::numeric::DECOMPOSITION_SWEEPS,
        )
        .ok_or_else(singular)?;
        let (max, min) = svd
            .singular_values
            .iter()
            .fold((0.0f64, f64::INFINITY), |(hi, lo), &s| {
                (hi.max(s), lo.min(s))
            });
        if min.is_nan() || min <= 1e-12 * max {
            return Err(singular());
        }
        let pinv = svd
            .pseudo_inverse(0.0)
            .map_err(|e| Error::Degenerate(format!("Fourier least squares: {e}")))?;
        let mut w = Vec::with_capacity(dim * m);
        for k in 0..dim {
            for (i, qi) in q.iter().enumerate() {
                w.push(pinv[(k, i)] * qi.sqrt());
            }
        }
        Ok(FourierBasis {
            order: p,
            samples: m,
            w,
        })
    }

    /// Uniform samples over one full period, `θ_i = 2π i / M` (the fit is the DFT).
    pub(crate) fn period(m: usize, p: usize) -> Result<(Self, Vec<f64>)> {
        let theta: Vec<f64> = (0..m).map(|i| TAU * i as f64 / m as f64).collect();
        Ok((Self::new(&theta, &vec![1.0; m], p)?, theta))
    }

    /// Uniform samples over `[0, range]`, both ends included, with trapezoid weights so
    /// that the fit approximates the continuous least squares whatever the sample count.
    pub(crate) fn segment(m: usize, range: f64, p: usize) -> Result<(Self, Vec<f64>)> {
        if m < 2 {
            return Err(Error::Degenerate(
                "an open task needs at least 2 points".into(),
            ));
        }
        let theta: Vec<f64> = (0..m).map(|i| range * i as f64 / (m - 1) as f64).collect();
        let mut q = vec![1.0; m];
        q[0] = 0.5;
        q[m - 1] = 0.5;
        Ok((Self::new(&theta, &q, p)?, theta))
    }

    /// Coefficients `alpha_{-p..=p}` of samples `z` (one per grid parameter).
    pub(crate) fn fit_into(&self, z: &[Complex64], out: &mut [Complex64]) {
        debug_assert_eq!(z.len(), self.samples);
        for (row, o) in self.w.chunks_exact(self.samples).zip(out.iter_mut()) {
            *o = row.iter().zip(z).map(|(w, z)| w * z).sum();
        }
    }

    pub(crate) fn order(&self) -> usize {
        self.order
    }
}

/// `e^{jλ}` of eq. 6.8 in ratio form (`l1 = 1`), in the geometric form of
/// [`FourBar::coupler_angle`]: with `w = l2 e^{jφ} - 1`, `d = |w|`,
/// `e^{jλ} = (-w/d) e^{∓jγ}`, `cos γ = (l3² + d² - l4²) / (2 l3 d)`.
///
/// Beyond a toggle (`Δ1 Δ2 > 0`, eq. 6.11) the triangle angle `γ` is clamped to 0 or π:
/// a continuous extension used only by the penalized refinement, never reported.
/// `None` where `A` lands on `B0` and `λ` is undetermined.
#[inline]
pub(crate) fn coupler_direction(r: &[f64; 3], phi: f64, branch: Branch) -> Option<Complex64> {
    let [l2, l3, l4] = *r;
    let w = Complex64::from_polar(l2, phi) - 1.0;
    let d = w.norm();
    if d.is_nan() || d <= 1e-12 {
        return None;
    }
    let cos_g = ((l3 * l3 + d * d - l4 * l4) / (2.0 * l3 * d)).clamp(-1.0, 1.0);
    // -Δ1 Δ2 in factored form (accurate near the toggles), clamped at zero beyond them.
    let neg_disc = ((l3 + l4 - d) * (d - l3 + l4) * (d + l3 - l4) * (d + l3 + l4)).max(0.0);
    let sin_g = neg_disc.sqrt() / (2.0 * l3 * d);
    let sign = if branch == Branch::Plus { 1.0 } else { -1.0 };
    let turn = Complex64::new(cos_g, -sign * sin_g);
    Some(-w / d * (turn / turn.norm()))
}

/// Feasible input angles of ratios `r` (eq. 6.11 solved for `φ`, as in
/// [`FourBar::input_ranges`]): `cos φ ∈ [c_min, c_max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Feasible {
    /// Cannot be assembled.
    Never,
    /// The input is a crank.
    Always,
    /// Up to two intervals `(lo, hi)`, each bounded by toggle positions.
    Within([(f64, f64); 2], usize),
}

impl Feasible {
    pub(crate) fn of(r: &[f64; 3]) -> Feasible {
        let [l2, l3, l4] = *r;
        let denom = 2.0 * l2;
        let c_min = (1.0 + l2 * l2 - (l3 + l4) * (l3 + l4)) / denom;
        let c_max = (1.0 + l2 * l2 - (l3 - l4) * (l3 - l4)) / denom;
        if !(c_min <= 1.0 && c_max >= -1.0) {
            return Feasible::Never;
        }
        let acos = |c: f64| c.clamp(-1.0, 1.0).acos();
        match (c_max >= 1.0, c_min <= -1.0) {
            (true, true) => Feasible::Always,
            (false, true) => {
                let a = acos(c_max);
                Feasible::Within([(a, TAU - a), (0.0, 0.0)], 1)
            }
            (true, false) => {
                let b = acos(c_min);
                Feasible::Within([(-b, b), (0.0, 0.0)], 1)
            }
            (false, false) => {
                let (a, b) = (acos(c_max), acos(c_min));
                Feasible::Within([(a, b), (-b, -a)], 2)
            }
        }
    }

    /// How much of the input range `[φ0, φ0 + Δφ]` lies outside the feasible interval
    /// that covers most of it (radians; zero iff eq. 6.31 holds over the whole range on
    /// one branch).
    pub(crate) fn violation(&self, phi0: f64, range: f64) -> f64 {
        match self {
            Feasible::Always => 0.0,
            Feasible::Never => range,
            Feasible::Within(intervals, n) => {
                let a = phi0.rem_euclid(TAU);
                let mut best = 0.0f64;
                for &(lo, hi) in &intervals[..*n] {
                    for shift in [-TAU, 0.0, TAU, 2.0 * TAU] {
                        let overlap = (a + range).min(hi + shift) - a.max(lo + shift);
                        best = best.max(overlap);
                    }
                }
                (range - best).max(0.0)
            }
        }
    }
}

/// A time-prescribed task (chapter 6.2): the task's Fourier coefficients `T_k` in
/// `ωt = φ - φ0` (eq. 6.16), and everything needed to evaluate the structural error of a
/// [`DesignPoint`] quickly.
#[derive(Clone, Debug)]
pub struct TimedTask {
    /// Task points at equal steps of `ωt`.
    pub(crate) points: Vec<Point>,
    pub(crate) closed: bool,
    pub(crate) range: f64,
    /// `T_k`, `k = -p..=p`.
    pub(crate) coeffs: Vec<Complex64>,
    /// Least squares for `e^{jλ}` samples at `φ0 + θ_i` (closed: `φ0 = 0`).
    basis: FourierBasis,
    grid: Vec<f64>,
    /// `ln K_max` (eq. 6.32).
    pub(crate) log_kmax: f64,
    /// `Σ_{k≠0,1} |T_k|²`: the structural error of a coupler point at `A` (`z = 0`).
    pub(crate) shape_energy: f64,
}

/// Largest sample grid for the coupler's `e^{jλ}` on open tasks: a denser task is fitted on
/// its own points, the coupler on this many.
pub(crate) const MAX_SEGMENT_SAMPLES: usize = 256;
/// Samples of `e^{jλ}` over a full turn for closed tasks (its DFT).
pub(crate) const PERIOD_SAMPLES: usize = 128;

/// The structural error and closed-form variables of one evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Evaluation {
    /// `I` of eq. 6.27.
    pub(crate) error: f64,
    /// `𝐂 + j𝐒` of eq. 6.29.
    pub(crate) z: Complex64,
}

impl TimedTask {
    /// The task from points at equal steps of the input angle over `range` (`2π` and the
    /// first point not repeated when `closed`), fitted with `p` harmonics.
    pub(crate) fn new(
        points: Vec<Point>,
        closed: bool,
        range: f64,
        p: usize,
        kmax: f64,
    ) -> Result<Self> {
        let n = points.len();
        let z: Vec<Complex64> = points.iter().map(|&q| to_complex(q)).collect();
        let (task_basis, _) = if closed {
            FourierBasis::period(n, p)?
        } else {
            FourierBasis::segment(n, range, p)?
        };
        let mut coeffs = vec![Complex64::new(0.0, 0.0); 2 * p + 1];
        task_basis.fit_into(&z, &mut coeffs);
        let (basis, grid) = if closed {
            FourierBasis::period(PERIOD_SAMPLES.max(4 * p + 4), p)?
        } else if n <= MAX_SEGMENT_SAMPLES {
            // The task's own grid: at the generating linkage the two fits agree exactly.
            let grid: Vec<f64> = (0..n).map(|i| range * i as f64 / (n - 1) as f64).collect();
            (task_basis, grid)
        } else {
            FourierBasis::segment(MAX_SEGMENT_SAMPLES, range, p)?
        };
        let shape_energy = (-(p as i64)..=p as i64)
            .filter(|&k| k != 0 && k != 1)
            .map(|k| coeffs[(k + p as i64) as usize].norm_sqr())
            .sum();
        Ok(TimedTask {
            points,
            closed,
            range,
            coeffs,
            basis,
            grid,
            log_kmax: kmax.ln(),
            shape_energy,
        })
    }

    /// The harmonic order `p`.
    pub fn harmonics(&self) -> usize {
        self.basis.order()
    }

    /// Whether the task is a closed path (input range `2π`).
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The input range `Δφ` the task spans.
    pub fn input_range(&self) -> f64 {
        self.range
    }

    /// The task's coefficients `T_k` for `k = -p..=p` (eq. 6.16).
    pub fn coefficients(&self) -> &[Complex64] {
        &self.coeffs
    }

    /// The number of coefficients, `2p + 1`.
    pub(crate) fn dim(&self) -> usize {
        self.coeffs.len()
    }

    /// Whether all link ratios, ground included, lie within `[1/K_max, K_max]` (eq. 6.32).
    pub(crate) fn ratios_allowed(&self, r: &[f64; 3]) -> bool {
        let (lo, hi) = r
            .iter()
            .fold((1.0f64, 1.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        lo > 0.0 && (hi / lo).ln() <= self.log_kmax + 1e-12
    }

    /// How far the design violates eq. 6.31 over the task's input range (radians).
    pub(crate) fn violation(&self, x: &DesignPoint) -> f64 {
        Feasible::of(&x.ratios).violation(x.phi0, self.range)
    }

    /// The coefficients of `e^{jλ}` over the task's parameter, `D_k = C_k e^{jkφ0}`
    /// (eqs. 6.12, 6.15), into `out`. Closed tasks: the DFT over a full turn, turned by
    /// `e^{jkφ0}`; open tasks: the least-squares fit over `[φ0, φ0 + Δφ]` (chapter 3.3).
    /// Samples beyond a toggle use the clamped extension of [`coupler_direction`].
    pub(crate) fn lambda_coefficients(
        &self,
        x: &DesignPoint,
        samples: &mut Vec<Complex64>,
        out: &mut [Complex64],
    ) -> bool {
        samples.clear();
        let base = if self.closed { 0.0 } else { x.phi0 };
        for &t in &self.grid {
            match coupler_direction(&x.ratios, base + t, x.branch) {
                Some(e) => samples.push(e),
                None => return false,
            }
        }
        self.basis.fit_into(samples, out);
        if self.closed {
            self.turn(out, x.phi0);
        }
        true
    }

    /// `C_k ← C_k e^{jkφ0}`.
    pub(crate) fn turn(&self, c: &mut [Complex64], phi0: f64) {
        let p = self.harmonics() as f64;
        for (i, ck) in c.iter_mut().enumerate() {
            *ck *= Complex64::from_polar(1.0, (i as f64 - p) * phi0);
        }
    }

    /// Eq. 6.29 for `𝐂 + j𝐒` and eq. 6.27 for `I`, from `D_k = C_k e^{jkφ0}`.
    pub(crate) fn solve(&self, d: &[Complex64]) -> Evaluation {
        let p = self.harmonics();
        let (mut num, mut den) = (Complex64::new(0.0, 0.0), 0.0);
        for (i, (dk, tk)) in d.iter().zip(&self.coeffs).enumerate() {
            if i != p && i != p + 1 {
                num += tk * dk.conj();
                den += dk.norm_sqr();
            }
        }
        let z = if den > 0.0 {
            num / den
        } else {
            Complex64::new(0.0, 0.0)
        };
        let error = d
            .iter()
            .zip(&self.coeffs)
            .enumerate()
            .filter(|(i, _)| *i != p && *i != p + 1)
            .map(|(_, (dk, tk))| (dk * z - tk).norm_sqr())
            .sum();
        Evaluation { error, z }
    }

    /// For a closed task: the `φ0` minimizing `I` given `C_k` (at `φ0 = 0`), i.e. the
    /// maximum of `|Σ_{k≠0,1} T_k C_k^* e^{-jkφ0}|` (eqs. 6.27, 6.29 with
    /// `Σ |D_k|² = Σ |C_k|²`): a scan, then golden-section refinement.
    pub(crate) fn best_phase(&self, c: &[Complex64]) -> f64 {
        let p = self.harmonics();
        // a_k = T_k C_k^* for k = -p..=p, zero at k = 0, 1.
        let terms: Vec<Complex64> = c
            .iter()
            .zip(&self.coeffs)
            .enumerate()
            .map(|(i, (ck, tk))| {
                if i == p || i == p + 1 {
                    Complex64::new(0.0, 0.0)
                } else {
                    tk * ck.conj()
                }
            })
            .collect();
        // |Σ a_k w^k|² with w = e^{-jφ}, by powers from w^{-p}.
        let gain = |phi: f64| -> f64 {
            let w = Complex64::from_polar(1.0, -phi);
            let mut power = Complex64::from_polar(1.0, p as f64 * phi);
            let mut sum = Complex64::new(0.0, 0.0);
            for a in &terms {
                sum += a * power;
                power *= w;
            }
            sum.norm_sqr()
        };
        let n = (8 * p).max(64);
        let h = TAU / n as f64;
        let (mut best, mut best_gain) = (0.0, f64::NEG_INFINITY);
        for i in 0..n {
            let phi = h * i as f64;
            let g = gain(phi);
            if g > best_gain {
                (best, best_gain) = (phi, g);
            }
        }
        let (mut a, mut b) = (best - h, best + h);
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (b - ratio * (b - a), a + ratio * (b - a));
        let (mut g1, mut g2) = (gain(x1), gain(x2));
        for _ in 0..32 {
            if g1 > g2 {
                (b, x2, g2) = (x2, x1, g1);
                x1 = b - ratio * (b - a);
                g1 = gain(x1);
            } else {
                (a, x1, g1) = (x1, x2, g2);
                x2 = a + ratio * (b - a);
                g2 = gain(x2);
            }
        }
        (0.5 * (a + b)).rem_euclid(TAU)
    }

    /// The structural error `I` (eq. 6.27) of a design point, or `None` when it fails the
    /// link-ratio condition (eq. 6.32) or the feasibility test over the input range
    /// (eq. 6.31), or its position is undetermined somewhere on the range.
    pub fn structural_error(&self, x: &DesignPoint) -> Option<f64> {
        if !self.ratios_allowed(&x.ratios) || self.violation(x) > 0.0 {
            return None;
        }
        let mut d = vec![Complex64::new(0.0, 0.0); self.dim()];
        let mut samples = Vec::with_capacity(self.grid.len());
        self.lambda_coefficients(x, &mut samples, &mut d)
            .then(|| self.solve(&d).error)
    }

    /// The linkage of a design point, placed by eqs. 6.25, 6.26 and 6.29.
    ///
    /// Errors with [`Error::Degenerate`] when the design is undetermined (the fitted crank
    /// `l2` vanishes) and [`Error::InvalidMechanism`] when it is not a valid four-bar.
    pub fn design(&self, x: &DesignPoint) -> Result<SynthesizedDesign> {
        let mut d = vec![Complex64::new(0.0, 0.0); self.dim()];
        let mut samples = Vec::new();
        if !self.ratios_allowed(&x.ratios) || !self.lambda_coefficients(x, &mut samples, &mut d) {
            return Err(Error::Degenerate(
                "design point outside the link-ratio bounds or undetermined".into(),
            ));
        }
        let eval = self.solve(&d);
        let p = self.harmonics();
        // Eq. 6.25: x0 + j y0 = T_0 - C_0 (𝐂 + j𝐒) (C_0 = D_0).
        let a0 = self.coeffs[p] - d[p] * eval.z;
        // Eq. 6.26: l2 e^{jθ1} = T_1 e^{-jφ0} - C_1 (𝐂 + j𝐒), with C_1 = D_1 e^{-jφ0}.
        let crank = (self.coeffs[p + 1] - d[p + 1] * eval.z) * Complex64::from_polar(1.0, -x.phi0);
        let l2 = crank.norm();
        if l2.is_nan() || l2 <= 1e-12 * self.coeffs[p + 1].norm() {
            return Err(Error::Degenerate(
                "the fitted crank length l2 vanishes (eq. 6.26)".into(),
            ));
        }
        let theta1 = crank.arg();
        let l1 = l2 / x.ratios[0];
        let (l3, l4) = (x.ratios[1] * l1, x.ratios[2] * l1);
        let (r, alpha) = (eval.z.norm(), eval.z.arg() - theta1);
        let alpha = (alpha + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
        let linkage = FourBar::from_reference(a0.re, a0.im, theta1, l1, l2, l3, l4, r, alpha)?;
        Ok(SynthesizedDesign {
            point: *x,
            structural_error: eval.error,
            feasible: self.violation(x) == 0.0,
            input_range: self.range,
            parameters: ReferenceParameters {
                x0: a0.re,
                y0: a0.im,
                theta1,
                l1,
                l2,
                l3,
                l4,
                r,
                alpha,
                phi0: normalized_angle(x.phi0),
            },
            linkage,
        })
    }
}

/// `a` in `[0, 2π)`, with round-off just below `2π` reported as 0.
fn normalized_angle(a: f64) -> f64 {
    let a = a.rem_euclid(TAU);
    if TAU - a < 1e-9 {
        0.0
    } else {
        a
    }
}

/// The reference's ten design variables `{l1, l2, l3, l4, x0, y0, θ1, r, α, φ0}`
/// (chapter 6.2), recovered from a [`DesignPoint`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReferenceParameters {
    /// Crank pivot `A0 = (x0, y0)`.
    pub x0: f64,
    /// Crank pivot `A0 = (x0, y0)`.
    pub y0: f64,
    /// Ground-link angle `θ1`.
    pub theta1: f64,
    /// Ground length.
    pub l1: f64,
    /// Crank length.
    pub l2: f64,
    /// Coupler length.
    pub l3: f64,
    /// Rocker length.
    pub l4: f64,
    /// Coupler point distance from `A`.
    pub r: f64,
    /// Coupler point angle from `A → B`, in `[-π, π)`.
    pub alpha: f64,
    /// Initial input angle, in `[0, 2π)`.
    pub phi0: f64,
}

/// A design point with its placed linkage (before the fit error is measured).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthesizedDesign {
    /// The search-space point.
    pub point: DesignPoint,
    /// `I` of eq. 6.27.
    pub structural_error: f64,
    /// Whether eq. 6.31 holds over the whole input range.
    pub feasible: bool,
    /// The input range `Δφ` it runs over from `φ0`.
    pub input_range: f64,
    /// The reference's parameters.
    pub parameters: ReferenceParameters,
    /// The placed four-bar.
    pub linkage: FourBar,
}

impl SynthesizedDesign {
    /// The design point of this design's timing cognate: the Roberts–Chebyshev cognate
    /// pivoted at `B0` and `C0` ([`FourBar::cognates`]), driven from `C0`, where its link
    /// `(1 - ζ)(A - A0)` stays parallel to this crank. It traces the same coupler point
    /// at the same input angles, so it is an equally good solution of the same timed task
    /// (with the same `I`): time-prescribed synthesis is unique only up to this pair and
    /// the assembly branch. `None` when the coupler point lies on a coupler joint.
    pub fn timing_cognate(&self) -> Option<DesignPoint> {
        let m = &self.linkage;
        let [_, second] = m.cognates().ok()?;
        let [b0, c0] = second.ground;
        let [u, v] = second.coupler_point;
        let driven = FourBar::new(
            [c0, b0],
            second.rocker,
            second.coupler,
            second.crank,
            [second.coupler - u, -v],
        )
        .ok()?;
        // Compare mid-range, where the branches differ (at a toggle they coincide).
        let half = 0.5 * self.input_range;
        let pos = m.position(self.point.phi0 + half, self.point.branch)?;
        let zeta = Complex64::new(m.coupler_point[0], m.coupler_point[1]) / m.coupler;
        let crank = (1.0 - zeta) * (to_complex(pos.a) - to_complex(m.ground[0]));
        let mid = (crank / (to_complex(b0) - to_complex(c0))).arg();
        let phi0 = (mid - half).rem_euclid(TAU);
        let miss = |branch| {
            driven.position(mid, branch).map_or(f64::INFINITY, |q| {
                (q.coupler_point - pos.coupler_point).norm()
            })
        };
        let branch = if miss(Branch::Plus) <= miss(Branch::Minus) {
            Branch::Plus
        } else {
            Branch::Minus
        };
        let l1 = driven.ground_length();
        Some(DesignPoint {
            ratios: [driven.crank / l1, driven.coupler / l1, driven.rocker / l1],
            phi0,
            branch,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn ratio_form_matches_the_linkage() {
        let m =
            FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap();
        let r = [6.0 / 11.0, 8.0 / 11.0, 10.0 / 11.0];
        for branch in [Branch::Plus, Branch::Minus] {
            for phi in [0.0, 0.7, 2.0, 3.3, 5.5] {
                let e = coupler_direction(&r, phi, branch).unwrap();
                assert_relative_eq!(
                    e.arg(),
                    m.coupler_angle(phi, branch).unwrap(),
                    epsilon = 1e-12
                );
            }
        }
        assert_eq!(Feasible::of(&r), Feasible::Always);
        let rocker = FourBar::from_reference(0.0, 0.0, 0.0, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3).unwrap();
        let ranges = rocker.input_ranges();
        match Feasible::of(&[1.0 / 3.0, 2.0 / 3.0, 1.6 / 3.0]) {
            Feasible::Within(iv, 1) => {
                assert_relative_eq!(iv[0].0, ranges[0].lo, epsilon = 1e-12);
                assert_relative_eq!(iv[0].1, ranges[0].hi, epsilon = 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn violation_measures_the_part_outside() {
        let f = Feasible::Within([(-1.0, 1.0), (0.0, 0.0)], 1);
        assert_eq!(f.violation(-1.0, 2.0), 0.0);
        assert_relative_eq!(f.violation(-0.5, 2.0), 0.5, epsilon = 1e-12);
        assert_relative_eq!(f.violation(TAU - 1.0, 1.5), 0.0, epsilon = 1e-12);
        assert_relative_eq!(f.violation(2.0, 1.0), 1.0, epsilon = 1e-12);
        assert_eq!(Feasible::Always.violation(3.0, TAU), 0.0);
    }

    #[test]
    fn basis_with_equal_weights_is_eq_3_17() {
        let theta: Vec<f64> = (0..40).map(|i| 0.75 * PI * i as f64 / 39.0).collect();
        let z: Vec<Complex64> = theta
            .iter()
            .map(|&t| Complex64::new(t.cos() + 0.3 * t * t, (2.0 * t).sin() - t))
            .collect();
        let basis = FourierBasis::new(&theta, &[1.0; 40], 3).unwrap();
        let mut ours = vec![Complex64::new(0.0, 0.0); 7];
        basis.fit_into(&z, &mut ours);
        let theirs = crate::numeric::fourier::FourierSeries::fit(&z, &theta, 3).unwrap();
        for (k, c) in (-3..=3).zip(&ours) {
            assert!(
                (c - theirs.coeff(k)).norm() < 1e-6 * (1.0 + c.norm()),
                "k = {k}"
            );
        }
    }
}
