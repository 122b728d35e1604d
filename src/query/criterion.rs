//! The information criterion path and motion results are ranked by: how well a mechanism
//! explains the task against how many dimensions it took to do so.
//!
//! A mechanism of `k` fitted dimensions leaves `n` residuals of RMS `e` (over the task's
//! size), `n` their degrees of freedom: for a path, each task point's distance to the
//! mechanism's curve (one a point); for a motion, each task pose's three errors
//! `(Δx / s, Δy / s, Δθ)` against the nearest pose the mechanism takes (two a pose: the input
//! is fitted to it; `s` the motion size, so that measured poses' noise of a fraction `f` of
//! `s` on the coordinates and `f` radians on the angle weighs the same on each), and `e` the
//! square root of their sum of squares over `n`. Under Gaussian noise of a standard
//! deviation fitted to them (`σ = e`), the
//! Bayesian information criterion (Schwarz 1978, "Estimating the dimension of a model",
//! Ann. Statist. 6) is, up to a constant common to every mechanism of the task,
//!
//! `BIC = n ln σ² + k ln n`,
//!
//! and the lower wins: a dimension more must lower the residuals' RMS by the factor
//! `n^(−1/2n)` (2.3% at 100 residuals), far beyond the `1/n` share of their squares one
//! more parameter gains by fitting noise. `σ` is floored at [`RESIDUAL_FLOOR`], the
//! numerical floor of the fits: on an exact task every exact mechanism has the same
//! likelihood and the one of fewest dimensions ranks first.

use serde::Serialize;

/// Residual RMS below which a fit counts as exact (over the task's size).
pub const RESIDUAL_FLOOR: f64 = 1e-7;

/// A result's information criterion (JSON `criterion`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Criterion {
    /// Always `bic`.
    pub name: &'static str,
    /// `n ln σ² + k ln n`: lower is better; comparable between the results of one task.
    /// `null` when the mechanism reaches no task pose.
    pub value: f64,
    /// The noise `σ` it assumed: `√(S / n)` of the residuals' sum of squares `S`, over the
    /// task's size, at least [`RESIDUAL_FLOOR`]. `null` when the mechanism reaches no task pose.
    pub noise: f64,
    /// The mechanism's fitted dimensions `k`.
    pub dimensions: usize,
    /// The residuals' degrees of freedom `n`: one a path point, two a task pose.
    pub residuals: usize,
}

impl Criterion {
    /// The BIC of a fit of `dimensions` leaving `residuals` residuals of RMS `rms`
    /// (infinite when there are none, or `rms` is not finite).
    pub fn bic(rms: f64, residuals: usize, dimensions: usize) -> Criterion {
        let n = residuals as f64;
        let (value, noise) = if residuals > 0 && rms.is_finite() {
            let noise = rms.max(RESIDUAL_FLOOR);
            (n * (noise * noise).ln() + dimensions as f64 * n.ln(), noise)
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        Criterion {
            name: "bic",
            value,
            noise,
            dimensions,
            residuals,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At exactness the dimensions decide; a dimension more is worth a 2.3% lower RMS at 100
    /// residuals and no less.
    #[test]
    fn exact_fits_rank_by_dimensions_and_a_dimension_costs_its_share() {
        let simple = Criterion::bic(0.0, 100, 9);
        let rich = Criterion::bic(1e-12, 100, 10);
        assert!(simple.value < rich.value);
        assert_eq!(rich.noise, RESIDUAL_FLOOR);
        let noisy = Criterion::bic(3e-3, 100, 9);
        let factor = 100f64.powf(-1.0 / 200.0);
        let barely_better = Criterion::bic(3e-3 * factor * 0.999, 100, 10);
        let not_enough = Criterion::bic(3e-3 * factor * 1.001, 100, 10);
        assert!(barely_better.value < noisy.value, "{barely_better:?}");
        assert!(not_enough.value > noisy.value, "{not_enough:?}");
        assert!(Criterion::bic(f64::NAN, 100, 9).value.is_infinite());
        assert!(Criterion::bic(0.1, 0, 9).value.is_infinite());
    }
}
