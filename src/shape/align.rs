//! Exact alignment of two closed curves from their complex Fourier coefficients: the
//! similarity `z -> s z + c`, start shift and traversal direction that bring a candidate
//! (library) curve closest to a target (task) curve in the least-squares sense.
//!
//! With `a_i = sum_n A_n e^{2 pi j n i / N}` and the candidate shifted by `tau` samples,
//! `b_{i + tau}` has coefficients `B_n e^{2 pi j n tau / N}`. For each `tau` the best
//! translation is `c = A_0 - s B_0` and the best scale-rotation is
//! `s = corr(tau) / |B|^2` with `corr(tau) = sum_{n != 0} A_n conj(B_n) e^{-2 pi j n tau / N}`,
//! leaving the residual `N (|A|^2 - |corr(tau)|^2 / |B|^2)`. `corr` at every integer shift is
//! one FFT; Newton's method on the trigonometric polynomial refines the shift between
//! samples. A reversed candidate has coefficients `B_{-n}`.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::kinematics::geom::{to_complex, Equiform, Point};
use crate::numeric::fourier::Spectrum;
use crate::shape::curve::Curve;

/// Options for [`align`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AlignOptions {
    /// Harmonics `|n| <= h` compared; 0 compares all. Default 0.
    pub harmonics: usize,
    /// Also try the candidate traversed the other way. Default true.
    pub reversal: bool,
    /// Refine the start shift between samples. Default true.
    pub subsample: bool,
}

impl Default for AlignOptions {
    fn default() -> Self {
        Self {
            harmonics: 0,
            reversal: true,
            subsample: true,
        }
    }
}

/// The best placement of a candidate curve onto a target curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alignment {
    /// The similarity `z -> s z + c` (eq. 7.2) taking candidate points onto the target.
    pub transform: Equiform,
    /// Start shift `tau` in samples, in `[0, N)`: target sample `i` matches candidate sample
    /// `i + tau`, or `tau - i` when reversed.
    pub shift: f64,
    /// Whether the candidate is traversed the other way.
    pub reversed: bool,
    /// RMS residual over the compared harmonics divided by the target's RMS radius: the sine
    /// of the angle between the two coefficient vectors, 0 for a perfect match.
    pub error: f64,
}

/// The coefficients of a closed curve's complex coordinates at `n` points evenly spaced by
/// arc length (open curves double traced): what [`align`] compares.
pub fn curve_spectrum(curve: &Curve, n: usize) -> Result<Spectrum> {
    let samples = curve.closed_samples(n)?;
    let z: Vec<Complex64> = samples.points().iter().map(|p| to_complex(*p)).collect();
    Ok(Spectrum::of(&z))
}

/// The least-squares alignment of `candidate` onto `target` (both spectra of `N` samples).
pub fn align(target: &Spectrum, candidate: &Spectrum, options: &AlignOptions) -> Result<Alignment> {
    let n = target.len();
    if n != candidate.len() || n < 3 {
        return Err(Error::InvalidOption(format!(
            "aligned curves need the same number of samples (at least 3), got {} and {}",
            n,
            candidate.len()
        )));
    }
    let harmonics = Harmonics::compared(n, options.harmonics);
    let ea = harmonics.energy(target);
    let eb = harmonics.energy(candidate);
    if ea <= 0.0 || eb <= 0.0 {
        return Err(Error::Degenerate(
            "a curve of a single point has no shape to align".into(),
        ));
    }
    let directions: &[bool] = if options.reversal {
        &[false, true]
    } else {
        &[false]
    };
    let mut best: Option<Alignment> = None;
    for &reversed in directions {
        let x = harmonics.cross_spectrum(target, candidate, reversed);
        let (tau, corr) = best_shift(&x, options.subsample);
        let s = corr / eb;
        let c = target.get(0) - s * candidate.get(0);
        let error = (1.0 - corr.norm_sqr() / (ea * eb)).max(0.0).sqrt();
        // In the reversed search the shift found is for b_{-i}: b_{-(i + t)} = b_{(-t) - i}.
        let shift = if reversed { -tau } else { tau }.rem_euclid(n as f64);
        let candidate_alignment = Alignment {
            transform: Equiform::from_scale_rotation(s, c),
            shift,
            reversed,
            error,
        };
        if best.is_none_or(|b| error < b.error) {
            best = Some(candidate_alignment);
        }
    }
    best.ok_or_else(|| Error::Degenerate("nothing to align".into()))
}

/// The harmonics an alignment compares: `±1..=h`, and the Nyquist term once when comparing
/// everything of an even `N`.
struct Harmonics {
    n: usize,
    numbers: Vec<i64>,
    nyquist: bool,
}

impl Harmonics {
    /// `wanted` harmonics each way (0 or too many: all of them) of `n` samples.
    fn compared(n: usize, wanted: usize) -> Harmonics {
        let h = if wanted == 0 || 2 * wanted >= n {
            (n - 1) / 2
        } else {
            wanted
        };
        Harmonics {
            n,
            numbers: (-(h as i64)..=h as i64).filter(|&k| k != 0).collect(),
            nyquist: wanted == 0 && n.is_multiple_of(2),
        }
    }

    /// The energy of the compared harmonics (the translation `k = 0` left out).
    fn energy(&self, s: &Spectrum) -> f64 {
        self.numbers
            .iter()
            .map(|&k| s.get(k).norm_sqr())
            .sum::<f64>()
            + if self.nyquist {
                s.get(self.n as i64 / 2).norm_sqr()
            } else {
                0.0
            }
    }

    /// `X_k = A_k conj(B_{sign k})` at index `k mod N`, zero elsewhere: the correlation
    /// over start shifts is `corr(tau) = sum_k X_k e^{-2 pi j k tau / N}`.
    fn cross_spectrum(
        &self,
        target: &Spectrum,
        candidate: &Spectrum,
        reversed: bool,
    ) -> Vec<Complex64> {
        let n = self.n;
        let sign = if reversed { -1 } else { 1 };
        let mut x = vec![Complex64::new(0.0, 0.0); n];
        for &k in &self.numbers {
            x[k.rem_euclid(n as i64) as usize] = target.get(k) * candidate.get(sign * k).conj();
        }
        if self.nyquist {
            let k = n as i64 / 2;
            x[k as usize] = target.get(k) * candidate.get(k).conj();
        }
        x
    }
}

/// The start shift `tau` of largest `|corr(tau)|` and `corr` there: the best whole sample by
/// one FFT, then (`subsample`) Newton's method on `d|corr|^2/dt` within a sample of it.
fn best_shift(x: &[Complex64], subsample: bool) -> (f64, Complex64) {
    let n = x.len();
    let corr_all = Spectrum::of(x);
    let corr_at = |tau: usize| corr_all.coeffs()[tau] * n as f64;
    let tau0 = (0..n)
        .max_by(|&a, &b| corr_at(a).norm_sqr().total_cmp(&corr_at(b).norm_sqr()))
        .unwrap_or(0);
    let (tau, corr) = (tau0 as f64, corr_at(tau0));
    if !subsample {
        return (tau, corr);
    }
    let mut t = tau;
    for _ in 0..12 {
        let [c, d1, d2] = correlation_derivatives(x, t);
        let slope = 2.0 * (c.conj() * d1).re;
        let curvature = 2.0 * (d1.norm_sqr() + (c.conj() * d2).re);
        if curvature >= 0.0 {
            break;
        }
        let next = (t - slope / curvature).clamp(tau - 1.0, tau + 1.0);
        let done = (next - t).abs() < 1e-10;
        t = next;
        if done {
            break;
        }
    }
    let [c, _, _] = correlation_derivatives(x, t);
    if c.norm_sqr() > corr.norm_sqr() {
        (t, c)
    } else {
        (tau, corr)
    }
}

/// `corr(t) = sum_k X_k w^k` with `w = e^{-2 pi j t / N}` (negative `k`: `conj(w^|k|)`),
/// and its first two derivatives in `t`.
fn correlation_derivatives(x: &[Complex64], t: f64) -> [Complex64; 3] {
    let n = x.len();
    let step = -2.0 * std::f64::consts::PI / n as f64;
    let w = Complex64::from_polar(1.0, step * t);
    let mut wk = Complex64::new(1.0, 0.0);
    let mut sum = [x[0], Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0)];
    let mut add = |k: f64, term: Complex64| {
        let d = Complex64::new(0.0, step * k);
        sum[0] += term;
        sum[1] += d * term;
        sum[2] += d * d * term;
    };
    for k in 1..n.div_ceil(2) {
        wk *= w;
        add(k as f64, x[k] * wk);
        add(-(k as f64), x[n - k] * wk.conj());
    }
    if n.is_multiple_of(2) {
        add((n / 2) as f64, x[n / 2] * wk * w);
    }
    sum
}

/// The similarity, from `start`, that brings the polyline `curve` (closed or open as it
/// says) closest to `points` in the least-squares sense of the true point-to-curve
/// distance, and that RMS distance: iterative closest points (Besl and McKay 1992). Each
/// step pairs every point with its foot on the placed polyline and solves the similarity
/// `z -> s z + c` (eq. 7.2) of those pairs exactly, `s = sum (p - p_m) conj(y - y_m) /
/// sum |y - y_m|^2`; the RMS distance never grows. For a few points the spectra of
/// [`align`] see the curve between them only through an interpolant; this sees the points.
pub fn fit_to_points(
    points: &[Point],
    curve: &Curve,
    start: &Equiform,
    iterations: usize,
) -> (Equiform, f64) {
    let vertices: Vec<Complex64> = curve.points().iter().map(|p| to_complex(*p)).collect();
    let closed = curve.is_closed();
    let targets: Vec<Complex64> = points.iter().map(|p| to_complex(*p)).collect();
    let mut transform = *start;
    let (mut feet, mut rms) = feet_on(&targets, &vertices, closed, &transform);
    for _ in 0..iterations {
        let n = targets.len() as f64;
        let (pm, ym) = (
            targets.iter().sum::<Complex64>() / n,
            feet.iter().sum::<Complex64>() / n,
        );
        let spread: f64 = feet.iter().map(|y| (y - ym).norm_sqr()).sum();
        if spread <= 0.0 || !spread.is_finite() {
            break;
        }
        let s = targets
            .iter()
            .zip(&feet)
            .map(|(p, y)| (p - pm) * (y - ym).conj())
            .sum::<Complex64>()
            / spread;
        let next = Equiform::from_scale_rotation(s, pm - s * ym);
        let (next_feet, next_rms) = feet_on(&targets, &vertices, closed, &next);
        if next_rms >= rms || next_rms.is_nan() {
            break;
        }
        let gain = (rms - next_rms) / rms.max(f64::MIN_POSITIVE);
        (transform, feet, rms) = (next, next_feet, next_rms);
        if gain < 1e-6 {
            break;
        }
    }
    (transform, rms)
}

/// Each target's nearest point on the polyline `vertices` placed by `transform`, in the
/// polyline's own coordinates, and the RMS of those distances in the targets' coordinates.
fn feet_on(
    targets: &[Complex64],
    vertices: &[Complex64],
    closed: bool,
    transform: &Equiform,
) -> (Vec<Complex64>, f64) {
    let (s, c) = (transform.scale_rotation(), transform.translation());
    let m = vertices.len();
    if m == 0 {
        return (vec![Complex64::default(); targets.len()], f64::INFINITY);
    }
    let segments = if closed { m } else { m.saturating_sub(1) };
    let placed: Vec<Complex64> = vertices.iter().map(|v| s * v + c).collect();
    let mut sum = 0.0;
    let feet = targets
        .iter()
        .map(|p| {
            let (mut best, mut foot) = (f64::INFINITY, vertices[0]);
            for i in 0..segments.max(1) {
                let j = (i + 1) % m;
                let (a, b) = (placed[i], placed[j]);
                let ab = b - a;
                let len2 = ab.norm_sqr();
                let t = if len2 > 0.0 {
                    ((p - a) * ab.conj()).re / len2
                } else {
                    0.0
                }
                .clamp(0.0, 1.0);
                let d = (p - (a + ab * t)).norm_sqr();
                if d < best {
                    best = d;
                    foot = vertices[i] + (vertices[j] - vertices[i]) * t;
                }
            }
            sum += best;
            foot
        })
        .collect();
    (feet, (sum / targets.len().max(1) as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::geom::{from_complex, Point};
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};
    use std::f64::consts::PI;

    const N: usize = 128;

    /// An asymmetric closed curve's evenly spaced samples.
    fn shape() -> Vec<Complex64> {
        let pts: Vec<Point> = (0..400)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 400.0;
                let r = 2.0 + 0.6 * (2.0 * t + 0.3).cos() + 0.25 * (3.0 * t).sin();
                Point::new(r * t.cos() + 1.0, 0.7 * r * t.sin())
            })
            .collect();
        let c = Curve::closed(pts).unwrap().resample(N).unwrap();
        c.points().iter().map(|p| to_complex(*p)).collect()
    }

    /// The slow oracle: every integer shift and both directions, fitted on the points.
    fn brute_force(a: &[Complex64], b: &[Complex64]) -> (f64, usize, bool) {
        let n = a.len();
        let mean = |z: &[Complex64]| z.iter().sum::<Complex64>() / n as f64;
        let (ma, mb) = (mean(a), mean(b));
        let ea: f64 = a.iter().map(|z| (z - ma).norm_sqr()).sum();
        let mut best = (f64::INFINITY, 0, false);
        for reversed in [false, true] {
            for tau in 0..n {
                let bt: Vec<Complex64> = (0..n)
                    .map(|i| {
                        let j = if reversed {
                            tau as i64 - i as i64
                        } else {
                            (i + tau) as i64
                        };
                        b[j.rem_euclid(n as i64) as usize] - mb
                    })
                    .collect();
                let cross: Complex64 = a.iter().zip(&bt).map(|(x, y)| (x - ma) * y.conj()).sum();
                let eb: f64 = bt.iter().map(|z| z.norm_sqr()).sum();
                let s = cross / eb;
                let res: f64 = a
                    .iter()
                    .zip(&bt)
                    .map(|(x, y)| (x - ma - s * y).norm_sqr())
                    .sum();
                let err = (res / ea).sqrt();
                if err < best.0 {
                    best = (err, tau, reversed);
                }
            }
        }
        best
    }

    #[test]
    fn integer_alignment_equals_brute_force_search() {
        let a = shape();
        // A different shape, so that the optimum is not a perfect match.
        let b: Vec<Complex64> = a
            .iter()
            .enumerate()
            .map(|(i, z)| z * Complex64::from_polar(1.3, 0.4) + 0.3 * (i as f64 * 0.21).sin())
            .collect();
        let options = AlignOptions {
            subsample: false,
            ..AlignOptions::default()
        };
        let fast = align(&Spectrum::of(&a), &Spectrum::of(&b), &options).unwrap();
        let (err, tau, reversed) = brute_force(&a, &b);
        assert_relative_eq!(fast.error, err, epsilon = 1e-9);
        assert_eq!((fast.shift as usize, fast.reversed), (tau, reversed));
        let refined = align(
            &Spectrum::of(&a),
            &Spectrum::of(&b),
            &AlignOptions::default(),
        )
        .unwrap();
        assert!(refined.error <= fast.error + 1e-15);
    }

    fn config() -> Config {
        Config {
            cases: 64,
            failure_persistence: None,
            rng_seed: RngSeed::Fixed(0xa119e),
            ..Config::default()
        }
    }

    proptest! {
        #![proptest_config(config())]

        /// A random similarity, start shift and direction applied to a curve are recovered.
        #[test]
        fn alignment_recovers_a_similarity_shift_and_direction(
            scale in 0.05f64..20.0,
            angle in -PI..PI,
            cx in -100.0f64..100.0,
            cy in -100.0f64..100.0,
            tau in 0usize..N,
            reversed in any::<bool>(),
        ) {
            let b = shape();
            let s = Complex64::from_polar(scale, angle);
            let c = Complex64::new(cx, cy);
            let a: Vec<Complex64> = (0..N)
                .map(|i| {
                    let j = if reversed { tau as i64 - i as i64 } else { (i + tau) as i64 };
                    s * b[j.rem_euclid(N as i64) as usize] + c
                })
                .collect();
            let found = align(&Spectrum::of(&a), &Spectrum::of(&b), &AlignOptions::default()).unwrap();
            prop_assert!(found.error < 1e-7, "error {}", found.error);
            prop_assert_eq!(found.reversed, reversed);
            let d = (found.shift - tau as f64).rem_euclid(N as f64);
            prop_assert!(d.min(N as f64 - d) < 1e-5, "shift {} vs {}", found.shift, tau);
            prop_assert!((found.transform.scale_rotation() - s).norm() < 1e-7 * scale);
            prop_assert!((found.transform.translation() - c).norm() < 1e-6 * (1.0 + c.norm()));
        }
    }

    #[test]
    fn subsample_shift_is_recovered_from_a_resampled_curve() {
        // Start the target a third of a sample later along the curve.
        let b = shape();
        let pts: Vec<Point> = b.iter().map(|z| from_complex(*z)).collect();
        let dense = Curve::closed(pts).unwrap().resample(N * 30).unwrap();
        let mut moved = dense.points().to_vec();
        moved.rotate_left(10 * 30 + 10);
        let a = curve_spectrum(&Curve::closed(moved).unwrap(), N).unwrap();
        let found = align(&a, &Spectrum::of(&b), &AlignOptions::default()).unwrap();
        assert!(
            (found.shift - (10.0 + 1.0 / 3.0)).abs() < 0.05,
            "{}",
            found.shift
        );
        assert!(found.error < 1e-3);
    }

    #[test]
    fn mismatched_or_degenerate_inputs_are_errors() {
        let a = Spectrum::of(&shape());
        let b = Spectrum::of(&shape()[..N - 2]);
        assert!(align(&a, &b, &AlignOptions::default()).is_err());
        let dot = Spectrum::of(&vec![Complex64::new(1.0, 1.0); N]);
        assert!(matches!(
            align(&a, &dot, &AlignOptions::default()),
            Err(Error::Degenerate(_))
        ));
    }

    #[test]
    fn a_few_points_pull_a_curve_onto_them() {
        // Seven uneven points of the shape moved by a similarity; from a start 5% off in
        // scale, 0.1 rad in rotation and 0.1 in translation, the fit finds the similarity.
        let curve: Vec<Point> = shape().iter().map(|z| from_complex(*z)).collect();
        let curve = Curve::closed(curve).unwrap();
        let truth = Equiform::from_scale_rotation(
            Complex64::from_polar(1.7, 0.4),
            Complex64::new(2.0, -1.0),
        );
        let points: Vec<Point> = [0, 9, 13, 40, 41, 70, 100]
            .iter()
            .map(|&i| truth.apply(curve.points()[i]))
            .collect();
        let start = Equiform::from_scale_rotation(
            Complex64::from_polar(1.7 * 1.05, 0.5),
            Complex64::new(2.1, -0.9),
        );
        let (before, _) = fit_to_points(&points, &curve, &start, 0);
        assert_eq!(before, start);
        let (got, rms) = fit_to_points(&points, &curve, &start, 200);
        assert!(rms < 1e-3, "rms {rms}");
        assert_relative_eq!(got.scale(), 1.7, max_relative = 1e-3);
        assert!((got.translation() - truth.translation()).norm() < 1e-2);
    }
}
