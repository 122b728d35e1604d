//! Fourier analysis of sampled periodic signals (reference chapter 3): the DFT by FFT and
//! its naive oracle (eqs. 3.7, 3.9), and least-squares finite Fourier series for open or
//! partial ranges (eqs. 3.10–3.20).

use std::cell::RefCell;
use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::error::{Error, Result};

thread_local! {
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

fn plan(n: usize, inverse: bool) -> Arc<dyn Fft<f64>> {
    PLANNER.with(|p| {
        let mut p = p.borrow_mut();
        if inverse {
            p.plan_fft_inverse(n)
        } else {
            p.plan_fft_forward(n)
        }
    })
}

/// The Fourier coefficients `alpha_n` of `N` uniform samples of one period (eq. 3.9):
/// `signal_i = sum_n alpha_n e^{2 pi j n i / N}`. Stored in FFT order; [`Spectrum::get`]
/// takes signed harmonic numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    coeffs: Vec<Complex64>,
}

impl Spectrum {
    /// The spectrum of uniformly spaced samples of one period, by FFT.
    pub fn of(signal: &[Complex64]) -> Spectrum {
        let n = signal.len();
        let mut coeffs = signal.to_vec();
        if n > 0 {
            plan(n, false).process(&mut coeffs);
            let scale = 1.0 / n as f64;
            coeffs.iter_mut().for_each(|c| *c *= scale);
        }
        Spectrum { coeffs }
    }

    /// The spectrum of a real signal.
    pub fn of_real(signal: &[f64]) -> Spectrum {
        let z: Vec<Complex64> = signal.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        Spectrum::of(&z)
    }

    /// Wraps coefficients given in FFT order.
    pub fn from_fft_order(coeffs: Vec<Complex64>) -> Spectrum {
        Spectrum { coeffs }
    }

    /// Number of samples (and coefficients).
    pub fn len(&self) -> usize {
        self.coeffs.len()
    }

    /// Whether there are no coefficients.
    pub fn is_empty(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// The coefficient of harmonic `n` (negative `n` counts from the end, as the DFT aliases).
    pub fn get(&self, n: i64) -> Complex64 {
        let len = self.coeffs.len() as i64;
        self.coeffs[n.rem_euclid(len) as usize]
    }

    /// The coefficients in FFT order.
    pub fn coeffs(&self) -> &[Complex64] {
        &self.coeffs
    }

    /// The samples back (inverse DFT, eq. 3.8).
    pub fn signal(&self) -> Vec<Complex64> {
        let mut z = self.coeffs.clone();
        if !z.is_empty() {
            plan(z.len(), true).process(&mut z);
        }
        z
    }
}

/// The derivative, with respect to the sample index, of the trigonometric interpolant of
/// one period of uniform samples (spectral differentiation: each harmonic `n` times
/// `2πjn/N`, the Nyquist term of an even `N` dropped). Exact for band-limited signals.
pub fn periodic_derivative(samples: &[f64]) -> Vec<f64> {
    let n = samples.len();
    let mut spectrum = Spectrum::of_real(samples);
    for (k, c) in spectrum.coeffs.iter_mut().enumerate() {
        let harmonic = if 2 * k < n {
            k as f64
        } else if 2 * k == n {
            0.0
        } else {
            k as f64 - n as f64
        };
        *c *= Complex64::new(0.0, std::f64::consts::TAU * harmonic / n as f64);
    }
    spectrum.signal().iter().map(|z| z.re).collect()
}

/// The slow oracle of eq. 3.7 for samples at parameters `t_i` of period `period`, each
/// weighted by its interval `dt_i / T`: `alpha_n = sum_i z_i e^{-2 pi j n t_i / T} dt_i / T`.
pub fn naive_dft(signal: &[Complex64], t: &[f64], dt: &[f64], period: f64, n: i64) -> Complex64 {
    signal
        .iter()
        .zip(t)
        .zip(dt)
        .map(|((z, ti), dti)| {
            z * Complex64::from_polar(dti / period, -2.0 * PI * n as f64 * ti / period)
        })
        .sum()
}

/// A finite Fourier series `z(theta) = sum_{k=-p}^{p} alpha_k e^{j k theta}` (eq. 3.10).
#[derive(Clone, Debug, PartialEq)]
pub struct FourierSeries {
    /// Coefficients for `k = -p..=p`.
    pub coeffs: Vec<Complex64>,
}

impl FourierSeries {
    /// The highest harmonic order `p`.
    pub fn order(&self) -> usize {
        self.coeffs.len() / 2
    }

    /// The coefficient `alpha_k`, zero outside `-p..=p`.
    pub fn coeff(&self, k: i64) -> Complex64 {
        let p = self.order() as i64;
        if k.abs() > p {
            Complex64::new(0.0, 0.0)
        } else {
            self.coeffs[(k + p) as usize]
        }
    }

    /// The series at `theta = omega_0 t`.
    pub fn eval(&self, theta: f64) -> Complex64 {
        let p = self.order() as i64;
        (-p..=p)
            .map(|k| self.coeff(k) * Complex64::from_polar(1.0, k as f64 * theta))
            .sum()
    }

    /// The least-squares fit of order `p` to samples `z_i` at angles `theta_i = omega_0 t_i`
    /// (eqs. 3.11–3.20): solves `Omega X = Y` with
    /// `Omega_{mk} = sum_i e^{j (k - m) theta_i}` and `Y_m = sum_i z_i e^{-j m theta_i}`.
    /// Over a full period of uniform samples this gives the DFT coefficients; over a partial
    /// range (an open curve, a rocking input) it is the best finite series there.
    pub fn fit(z: &[Complex64], theta: &[f64], p: usize) -> Result<FourierSeries> {
        let dim = 2 * p + 1;
        if z.len() != theta.len() {
            return Err(Error::InvalidOption(format!(
                "{} samples but {} parameters",
                z.len(),
                theta.len()
            )));
        }
        if z.len() < dim {
            return Err(Error::Degenerate(format!(
                "a Fourier series of order {p} needs at least {dim} samples, got {}",
                z.len()
            )));
        }
        // Omega = V^H V with V_ik = e^{j k theta_i}: regular iff at least 2p + 1 of the
        // e^{j theta_i} differ.
        let mut angles: Vec<f64> = theta.iter().map(|t| t.rem_euclid(2.0 * PI)).collect();
        angles.sort_by(f64::total_cmp);
        let distinct = 1 + angles.windows(2).filter(|w| w[1] - w[0] > 1e-9).count()
            - usize::from(
                angles.len() > 1 && angles[0] + 2.0 * PI - angles[angles.len() - 1] <= 1e-9,
            );
        if distinct < dim {
            return Err(Error::Degenerate(format!(
                "a Fourier series of order {p} needs {dim} distinct parameters, got {distinct}"
            )));
        }
        let p = p as i64;
        let omega = DMatrix::from_fn(dim, dim, |m, k| {
            theta
                .iter()
                .map(|&t| Complex64::from_polar(1.0, (k as i64 - m as i64) as f64 * t))
                .sum::<Complex64>()
        });
        let y = DVector::from_fn(dim, |m, _| {
            let m = m as i64 - p;
            z.iter()
                .zip(theta)
                .map(|(zi, &t)| zi * Complex64::from_polar(1.0, -(m as f64) * t))
                .sum::<Complex64>()
        });
        let x = omega
            .lu()
            .solve(&y)
            .filter(|x| x.iter().all(|c| c.re.is_finite() && c.im.is_finite()))
            .ok_or_else(|| {
                Error::Degenerate("the Fourier least-squares system is singular".into())
            })?;
        Ok(FourierSeries {
            coeffs: x.iter().copied().collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn series(theta: f64) -> Complex64 {
        Complex64::new(10.0, 2.0)
            + Complex64::new(2.0, 1.4) * Complex64::from_polar(1.0, -theta)
            + Complex64::new(6.0, -3.0) * Complex64::from_polar(1.0, theta)
            + Complex64::new(0.2, 0.4) * Complex64::from_polar(1.0, -2.0 * theta)
            + Complex64::new(0.9, -0.5) * Complex64::from_polar(1.0, 2.0 * theta)
    }

    #[test]
    fn periodic_derivative_is_exact_for_trigonometric_samples() {
        for n in [7usize, 8, 63] {
            let t = |i: usize| std::f64::consts::TAU * i as f64 / n as f64;
            let f: Vec<f64> = (0..n)
                .map(|i| 1.0 + (2.0 * t(i)).sin() - 0.5 * t(i).cos())
                .collect();
            let d = periodic_derivative(&f);
            for (i, v) in d.iter().enumerate() {
                let exact = (2.0 * (2.0 * t(i)).cos() + 0.5 * t(i).sin()) * std::f64::consts::TAU
                    / n as f64;
                assert!((v - exact).abs() < 1e-12, "n {n}, i {i}: {v} vs {exact}");
            }
        }
    }

    #[test]
    fn fft_equals_naive_dft() {
        let n = 64;
        let z: Vec<Complex64> = (0..n)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / n as f64;
                series(t) + Complex64::new((3.0 * t).sin() * 0.1, (i as f64 * 0.37).cos())
            })
            .collect();
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let dt = vec![1.0; n];
        let spec = Spectrum::of(&z);
        for k in -(n as i64) / 2..(n as i64) / 2 {
            let naive = naive_dft(&z, &t, &dt, n as f64, k);
            assert_relative_eq!((spec.get(k) - naive).norm(), 0.0, epsilon = 1e-12);
        }
        let back = spec.signal();
        for (a, b) in back.iter().zip(&z) {
            assert_relative_eq!((a - b).norm(), 0.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn least_squares_recovers_an_open_two_harmonic_segment() {
        // Eq. 6.33's target over omega t in [-pi/2, pi/2]: exactly representable, so the
        // open-range fit must return its coefficients.
        let theta: Vec<f64> = (0..60).map(|i| -PI / 2.0 + PI * i as f64 / 59.0).collect();
        let z: Vec<Complex64> = theta.iter().map(|&t| series(t)).collect();
        let fit = FourierSeries::fit(&z, &theta, 2).unwrap();
        assert_relative_eq!(
            (fit.coeff(0) - Complex64::new(10.0, 2.0)).norm(),
            0.0,
            epsilon = 1e-9
        );
        assert_relative_eq!(
            (fit.coeff(1) - Complex64::new(6.0, -3.0)).norm(),
            0.0,
            epsilon = 1e-9
        );
        assert_relative_eq!(
            (fit.coeff(-2) - Complex64::new(0.2, 0.4)).norm(),
            0.0,
            epsilon = 1e-9
        );
        assert_relative_eq!((fit.eval(0.3) - series(0.3)).norm(), 0.0, epsilon = 1e-9);
    }

    #[test]
    fn least_squares_over_a_full_period_is_the_dft() {
        let n = 32;
        let theta: Vec<f64> = (0..n).map(|i| 2.0 * PI * i as f64 / n as f64).collect();
        let z: Vec<Complex64> = theta
            .iter()
            .map(|&t| series(t) + Complex64::new(0.05 * (5.0 * t).cos(), 0.0))
            .collect();
        let fit = FourierSeries::fit(&z, &theta, 3).unwrap();
        let spec = Spectrum::of(&z);
        for k in -3..=3 {
            assert_relative_eq!((fit.coeff(k) - spec.get(k)).norm(), 0.0, epsilon = 1e-10);
        }
    }

    #[test]
    fn too_few_samples_is_an_error_not_a_panic() {
        let z = vec![Complex64::new(0.0, 0.0); 3];
        assert!(FourierSeries::fit(&z, &[0.0, 0.1, 0.2], 2).is_err());
        let same = vec![Complex64::new(1.0, 0.0); 6];
        assert!(FourierSeries::fit(&same, &[0.5; 6], 2).is_err());
    }
}
