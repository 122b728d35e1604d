//! Fourier descriptors (chapter 9.3): amplitudes of the low harmonics of a signature, the
//! chapter 9 distance with its optimal scale (eqs. 9.10–9.11), and vectors for indexing.
//!
//! Each descriptor kind implements [`ShapeDescriptor`] with a stable name and version, as
//! stored in library files; [`DescriptorKind`] is the registry that maps names to them.

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};
use crate::limits::{within, SAMPLES};
use crate::numeric::fourier::Spectrum;
use crate::shape::curve::Curve;
use crate::shape::signature::{Signature, SignatureKind};

/// One kind of Fourier descriptor: a signature and the harmonics whose amplitudes describe it.
pub trait ShapeDescriptor: Send + Sync {
    /// Stable name, as written in library files and on the command line.
    fn name(&self) -> &'static str;
    /// Version of the computation; bumped whenever the stored numbers would change.
    fn version(&self) -> u32;
    /// The signature transformed.
    fn signature(&self) -> SignatureKind;
    /// The harmonic numbers `n` whose amplitudes `|alpha_n|` form the descriptor for
    /// `harmonics` harmonics.
    fn harmonic_numbers(&self, harmonics: usize) -> Vec<i64>;
    /// Whether the descriptor is proportional to the curve's size, so that comparisons
    /// resize one curve (eq. 9.11); the cumulative angle is not (`lambda = 1`).
    fn scales_with_size(&self) -> bool {
        true
    }
}

/// Complex coordinates: amplitudes of `n = -h..-1` and `1..h` (`alpha_0 = 0` about the
/// centroid); the only signature whose phases also place the curve.
pub struct Position;
/// Centroid distance: a real signal, so `|alpha_-n| = |alpha_n|`; `n = 0..h`.
///
/// An open curve symmetric about its midpoint (a circular arc, a parabola arc about its
/// vertex) has a double-traced centroid distance that repeats every half perimeter, as a
/// centrally symmetric closed curve's does: only even harmonics, so an arc and an ellipse can
/// share this descriptor (see [`crate::compare`]).
pub struct CentroidDistance;
/// Curvature: a real signal; `n = 0..h` (`alpha_0` is the mean curvature).
pub struct Curvature;
/// Cumulative angle: `n = 1..h`, since `FD_0` depends on the start point (chapter 9.3).
pub struct CumulativeAngle;

impl ShapeDescriptor for Position {
    fn name(&self) -> &'static str {
        "position"
    }
    fn version(&self) -> u32 {
        1
    }
    fn signature(&self) -> SignatureKind {
        SignatureKind::Position
    }
    fn harmonic_numbers(&self, h: usize) -> Vec<i64> {
        let h = h as i64;
        (-h..=-1).chain(1..=h).collect()
    }
}

impl ShapeDescriptor for CentroidDistance {
    fn name(&self) -> &'static str {
        "centroid-distance"
    }
    fn version(&self) -> u32 {
        1
    }
    fn signature(&self) -> SignatureKind {
        SignatureKind::CentroidDistance
    }
    fn harmonic_numbers(&self, h: usize) -> Vec<i64> {
        (0..=h as i64).collect()
    }
}

impl ShapeDescriptor for Curvature {
    fn name(&self) -> &'static str {
        "curvature"
    }
    fn version(&self) -> u32 {
        1
    }
    fn signature(&self) -> SignatureKind {
        SignatureKind::Curvature
    }
    fn harmonic_numbers(&self, h: usize) -> Vec<i64> {
        (0..=h as i64).collect()
    }
}

impl ShapeDescriptor for CumulativeAngle {
    fn name(&self) -> &'static str {
        "cumulative-angle"
    }
    fn version(&self) -> u32 {
        1
    }
    fn signature(&self) -> SignatureKind {
        SignatureKind::CumulativeAngle
    }
    fn harmonic_numbers(&self, h: usize) -> Vec<i64> {
        (1..=h as i64).collect()
    }
    fn scales_with_size(&self) -> bool {
        false
    }
}

/// The registry of descriptor kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DescriptorKind {
    /// [`Position`].
    Position,
    /// [`CentroidDistance`].
    CentroidDistance,
    /// [`Curvature`].
    Curvature,
    /// [`CumulativeAngle`].
    CumulativeAngle,
}

impl DescriptorKind {
    /// Every kind, in the order reports list them.
    pub const ALL: [DescriptorKind; 4] = [
        DescriptorKind::Position,
        DescriptorKind::CentroidDistance,
        DescriptorKind::Curvature,
        DescriptorKind::CumulativeAngle,
    ];

    /// The implementation.
    pub fn descriptor(self) -> &'static dyn ShapeDescriptor {
        match self {
            DescriptorKind::Position => &Position,
            DescriptorKind::CentroidDistance => &CentroidDistance,
            DescriptorKind::Curvature => &Curvature,
            DescriptorKind::CumulativeAngle => &CumulativeAngle,
        }
    }

    /// The stable name.
    pub fn name(self) -> &'static str {
        self.descriptor().name()
    }

    /// The kind with this stable name.
    pub fn from_name(name: &str) -> Option<DescriptorKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl fmt::Display for DescriptorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for DescriptorKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::from_name(s).ok_or_else(|| {
            let names: Vec<_> = Self::ALL.iter().map(|k| k.name()).collect();
            Error::option(
                "descriptor",
                format!(
                    "must be one of {}, got `{}`",
                    names.join(", "),
                    crate::error::echo(s)
                ),
            )
        })
    }
}

/// How curves are turned into descriptors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DescriptorOptions {
    /// Points of the closed, arc-length-resampled curve the FFT runs over (even, so that
    /// an open curve can be double traced). Default 256.
    pub samples: usize,
    /// Harmonics per descriptor. Default 8.
    pub harmonics: usize,
}

impl Default for DescriptorOptions {
    fn default() -> Self {
        Self {
            samples: 256,
            harmonics: 8,
        }
    }
}

impl DescriptorOptions {
    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<()> {
        within("samples", self.samples, SAMPLES)?;
        if !self.samples.is_multiple_of(2) {
            return Err(Error::option(
                "samples",
                format!("must be even, got {}", self.samples),
            ));
        }
        if self.harmonics == 0 || self.harmonics >= self.samples / 2 {
            return Err(Error::option(
                "harmonics",
                format!(
                    "must be between 1 and {} for {} samples, got {}",
                    self.samples / 2 - 1,
                    self.samples,
                    self.harmonics
                ),
            ));
        }
        Ok(())
    }
}

/// A curve's Fourier descriptor of one kind: `FD_n = |alpha_n|` at the kind's harmonics.
#[derive(Clone, Debug, PartialEq)]
pub struct Descriptor {
    /// The kind.
    pub kind: DescriptorKind,
    /// The harmonic numbers, in the order of `values`.
    pub harmonics: Vec<i64>,
    /// The amplitudes.
    pub values: Vec<f64>,
}

impl Descriptor {
    /// The descriptor of a signature's spectrum.
    pub fn from_spectrum(kind: DescriptorKind, spectrum: &Spectrum, harmonics: usize) -> Self {
        let numbers = kind.descriptor().harmonic_numbers(harmonics);
        let values = numbers.iter().map(|&n| spectrum.get(n).norm()).collect();
        Descriptor {
            kind,
            harmonics: numbers,
            values,
        }
    }

    /// The descriptor of `curve` (closed or open; open curves are double traced).
    pub fn of(kind: DescriptorKind, curve: &Curve, options: &DescriptorOptions) -> Result<Self> {
        let spectrum = SignatureSpectrum::of(kind.descriptor().signature(), curve, options)?;
        Ok(Self::from_spectrum(
            kind,
            &spectrum.spectrum,
            options.harmonics,
        ))
    }

    /// The chapter 9 distance `min_lambda |FD_a - lambda FD_b|` (eq. 9.10) with `self` as
    /// the standard shape `a`; `lambda` by eq. 9.11, or 1 for size-free kinds.
    pub fn distance(&self, other: &Descriptor) -> f64 {
        let lambda = self.optimal_scale(other);
        self.values
            .iter()
            .zip(&other.values)
            .map(|(a, b)| (a - lambda * b).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The scale `lambda` of eq. 9.11 that brings `other` closest to `self`.
    pub fn optimal_scale(&self, other: &Descriptor) -> f64 {
        if !self.kind.descriptor().scales_with_size() {
            return 1.0;
        }
        let ab: f64 = self
            .values
            .iter()
            .zip(&other.values)
            .map(|(a, b)| a * b)
            .sum();
        let bb: f64 = other.values.iter().map(|b| b * b).sum();
        if bb > 0.0 {
            ab / bb
        } else {
            0.0
        }
    }

    /// The vector indexed in the k-d trees. Size-proportional kinds are unit-normalized: the
    /// eq. 9.10 distance after the optimal scale is `|a| sin(angle)`, a monotone function of
    /// the angle, which the Euclidean distance of unit vectors (`2 sin(angle / 2)`) ranks the
    /// same way. The cumulative angle is already size-free and kept as it is (a circle's is
    /// the zero vector, which has no direction).
    pub fn index_vector(&self) -> Vec<f64> {
        if !self.kind.descriptor().scales_with_size() {
            return self.values.clone();
        }
        let norm = self.values.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            self.values.iter().map(|v| v / norm).collect()
        } else {
            self.values.clone()
        }
    }
}

/// A curve's signature and its spectrum, computed on the descriptor samples.
#[derive(Clone, Debug)]
pub struct SignatureSpectrum {
    /// The signature samples.
    pub signature: Signature,
    /// Their DFT over the arc-length parameter (eq. 3.7 with eq. 9.9).
    pub spectrum: Spectrum,
}

impl SignatureSpectrum {
    /// Resamples `curve` per `options` and transforms its `kind` signature.
    pub fn of(kind: SignatureKind, curve: &Curve, options: &DescriptorOptions) -> Result<Self> {
        options.validate()?;
        let samples = curve.closed_samples(options.samples)?;
        let signature = Signature::of_uniform(kind, &samples);
        let spectrum = Spectrum::of(&signature.values);
        Ok(Self {
            signature,
            spectrum,
        })
    }
}

/// The `kind` index vector of one curve alone (what [`crate::library::candidates::index_vectors`] holds
/// at [`crate::library::candidates::vector_range`]`(kind)`), `None` if it is not finite.
pub fn index_vector(
    curve: &Curve,
    kind: DescriptorKind,
    options: &DescriptorOptions,
) -> Option<Vec<f32>> {
    let samples = curve.closed_samples(options.samples).ok()?;
    let signature = Signature::of_uniform(kind.descriptor().signature(), &samples);
    let spectrum = Spectrum::of(&signature.values);
    let v = Descriptor::from_spectrum(kind, &spectrum, options.harmonics).index_vector();
    v.iter()
        .map(|x| x.is_finite().then_some(*x as f32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::geom::Point;
    use crate::numeric::fourier::naive_dft;
    use approx::assert_relative_eq;
    use num_complex::Complex64;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};
    use std::f64::consts::PI;

    /// A smooth, asymmetric closed curve (a four-harmonic blob), densely sampled.
    fn blob(n: usize) -> Vec<Point> {
        (0..n)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / n as f64;
                let r = 2.0
                    + 0.5 * (2.0 * t).cos()
                    + 0.3 * (3.0 * t + 0.4).sin()
                    + 0.1 * (5.0 * t).cos();
                Point::new(r * t.cos() + 0.4, r * t.sin() - 1.0)
            })
            .collect()
    }

    fn similar(points: &[Point], scale: f64, angle: f64, dx: f64, dy: f64) -> Vec<Point> {
        let (s, c) = angle.sin_cos();
        points
            .iter()
            .map(|p| {
                Point::new(
                    scale * (c * p.x - s * p.y) + dx,
                    scale * (s * p.x + c * p.y) + dy,
                )
            })
            .collect()
    }

    fn assert_close(a: &[f64], b: &[f64], tol: f64) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= tol, "{a:?}\n vs {b:?}");
        }
    }

    #[test]
    fn fft_descriptors_equal_a_naive_dft_of_the_same_signature() {
        let options = DescriptorOptions::default();
        let curve = Curve::closed(blob(300)).unwrap();
        for kind in DescriptorKind::ALL {
            let sig =
                SignatureSpectrum::of(kind.descriptor().signature(), &curve, &options).unwrap();
            let fd = Descriptor::from_spectrum(kind, &sig.spectrum, options.harmonics);
            let s = &sig.signature;
            for (n, v) in fd.harmonics.iter().zip(&fd.values) {
                let naive = naive_dft(&s.values, &s.t, &s.dt, s.period, *n).norm();
                assert_relative_eq!(*v, naive, epsilon = 1e-9, max_relative = 1e-9);
            }
        }
    }

    #[test]
    fn chapter_8_facts_hold() {
        let options = DescriptorOptions::default();
        let pos = |pts: Vec<Point>, closed: bool| {
            let c = Curve::new(pts, closed).unwrap();
            SignatureSpectrum::of(SignatureKind::Position, &c, &options)
                .unwrap()
                .spectrum
        };
        // Ellipse, eq. 8.6: r_-1 / r_1 = (s - 1) / (s + 1) with s = a / b, in chapter 8's
        // parametric-angle parametrization (eq. 8.2). (By arc length the ratio differs: the
        // arc-length ellipse has higher harmonics.)
        for s in [1.5, 2.0, 4.0] {
            let e: Vec<Complex64> = (0..64)
                .map(|i| {
                    let t = 2.0 * PI * i as f64 / 64.0 + 0.3;
                    Complex64::new(s * t.cos(), t.sin()) * Complex64::from_polar(1.0, 0.8) + 2.0
                })
                .collect();
            let sp = Spectrum::of(&e);
            assert_relative_eq!(
                sp.get(-1).norm() / sp.get(1).norm(),
                (s - 1.0) / (s + 1.0),
                max_relative = 1e-12
            );
            assert_relative_eq!(sp.get(1).norm(), (s + 1.0) / 2.0, max_relative = 1e-12);
            assert!((2..32).all(|n| sp.get(n).norm() < 1e-12 && sp.get(-n).norm() < 1e-12));
        }
        // Circle: one harmonic.
        let c: Vec<Point> = (0..97)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 97.0;
                Point::new(3.0 * t.cos(), 3.0 * t.sin())
            })
            .collect();
        let sp = pos(c, true);
        let total: f64 = sp.coeffs().iter().map(|z| z.norm_sqr()).sum();
        assert!(sp.get(1).norm_sqr() / total > 1.0 - 1e-6);
        // Double-traced segment, eq. 8.13: equal amplitudes r_n = r_-n, aligned phases.
        let seg = vec![
            Point::new(-1.0, 2.0),
            Point::new(0.5, 2.6),
            Point::new(3.0, 3.6),
        ];
        let sp = pos(seg, false);
        let gamma = (3.6f64 - 2.0).atan2(4.0);
        for n in 1..=4 {
            let (p, m) = (sp.get(n), sp.get(-n));
            assert_relative_eq!(p.norm(), m.norm(), max_relative = 1e-9, epsilon = 1e-12);
            if p.norm() > 1e-6 {
                // (phi_n + phi_-n) / 2 is the segment's direction, modulo pi.
                let g = (p * m).arg() / 2.0;
                let d = (g - gamma).rem_euclid(PI / 2.0);
                assert!(d.min(PI / 2.0 - d) < 1e-9, "n={n}: {g} vs {gamma}");
            }
        }
    }

    #[test]
    fn cumulative_angle_fd0_depends_on_the_start_point_and_is_excluded() {
        // Shift the start by whole samples of the evenly spaced curve, so that both curves
        // have the same samples and only the start differs.
        let options = DescriptorOptions::default();
        let pts = Curve::closed(blob(500))
            .unwrap()
            .resample(options.samples)
            .unwrap()
            .points()
            .to_vec();
        let mut shifted = pts.clone();
        shifted.rotate_left(40);
        let spec = |p: Vec<Point>| {
            let sig =
                Signature::of_uniform(SignatureKind::CumulativeAngle, &Curve::closed(p).unwrap());
            Spectrum::of(&sig.values)
        };
        let (a, b) = (spec(pts.clone()), spec(shifted.clone()));
        assert!((a.get(0).norm() - b.get(0).norm()).abs() > 1e-2);
        let fa = Descriptor::from_spectrum(DescriptorKind::CumulativeAngle, &a, 8);
        let fb = Descriptor::from_spectrum(DescriptorKind::CumulativeAngle, &b, 8);
        assert!(!fa.harmonics.contains(&0));
        assert_close(&fa.values, &fb.values, 1e-9);
    }

    #[test]
    fn distance_resizes_and_index_vectors_rank_alike() {
        let options = DescriptorOptions::default();
        let a = Curve::closed(blob(200)).unwrap();
        let b = Curve::closed(similar(&blob(200), 3.0, 0.7, 5.0, -2.0)).unwrap();
        for kind in DescriptorKind::ALL {
            let (fa, fb) = (
                Descriptor::of(kind, &a, &options).unwrap(),
                Descriptor::of(kind, &b, &options).unwrap(),
            );
            assert!(
                fa.distance(&fb) < 1e-9 * fa.values.iter().map(|v| v.abs()).sum::<f64>().max(1.0)
            );
            assert_close(&fa.index_vector(), &fb.index_vector(), 1e-9);
        }
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for kind in DescriptorKind::ALL {
            assert_eq!(kind.name().parse::<DescriptorKind>().unwrap(), kind);
        }
        let err = "fourier".parse::<DescriptorKind>().unwrap_err().to_string();
        assert!(err.contains("position") && err.contains("cumulative-angle"));
    }

    fn config() -> Config {
        Config {
            cases: 48,
            failure_persistence: None,
            rng_seed: RngSeed::Fixed(0x6b696e),
            ..Config::default()
        }
    }

    proptest! {
        #![proptest_config(config())]

        /// Chapter 9.3: every FD is invariant to translation and rotation, to the start point
        /// (re-sampled, so up to resampling error) and, once unit-normalized, to scale.
        #[test]
        fn descriptors_are_invariant(
            scale in 0.01f64..100.0,
            angle in -PI..PI,
            dx in -1e3f64..1e3,
            dy in -1e3f64..1e3,
            start in 0usize..600,
        ) {
            let options = DescriptorOptions::default();
            let base = blob(600);
            let mut moved = similar(&base, scale, angle, dx, dy);
            moved.rotate_left(start);
            let (a, b) = (Curve::closed(base).unwrap(), Curve::closed(moved).unwrap());
            for kind in DescriptorKind::ALL {
                let fa = Descriptor::of(kind, &a, &options).unwrap();
                let fb = Descriptor::of(kind, &b, &options).unwrap();
                let (va, vb) = (fa.index_vector(), fb.index_vector());
                let err = va.iter().zip(&vb).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                prop_assert!(err < 2e-3, "{kind}: {va:?} vs {vb:?}");
            }
        }
    }
}
