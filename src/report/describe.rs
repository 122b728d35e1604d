//! What chapter 8's designer inspects for a path: its four Fourier descriptors and the
//! amplitude and phase spectra of each signature.

use serde::Serialize;

use crate::error::Result;
use crate::kinematics::geom::Point;
use crate::shape::curve::{Closure, Curve};
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions, SignatureSpectrum};

/// A path's descriptors and spectra.
#[derive(Clone, Debug, Serialize)]
pub struct Description {
    /// Points read.
    pub points: usize,
    /// Closed or open, and whether that was detected.
    pub closure: Closure,
    /// Length of the path (open) or loop (closed).
    pub length: f64,
    /// RMS radius of the points about their mean.
    pub rms_radius: f64,
    /// Samples of the closed, arc-length-resampled curve (open paths double traced).
    pub samples: usize,
    /// One entry per descriptor kind.
    pub descriptors: Vec<DescriptorReport>,
}

/// One descriptor kind of a [`Description`].
#[derive(Clone, Debug, Serialize)]
pub struct DescriptorReport {
    /// Stable descriptor name.
    pub name: &'static str,
    /// Descriptor version.
    pub version: u32,
    /// Harmonic numbers of the descriptor's amplitudes.
    pub harmonics: Vec<i64>,
    /// The descriptor `FD_n = |alpha_n|`.
    pub values: Vec<f64>,
    /// The vector indexed in the library's k-d tree.
    pub index_vector: Vec<f64>,
    /// The signature's spectrum for `n = -h..=h`.
    pub spectrum: SpectrumReport,
}

/// Amplitude and phase spectrum.
#[derive(Clone, Debug, Serialize)]
pub struct SpectrumReport {
    /// Harmonic numbers.
    pub harmonics: Vec<i64>,
    /// `|alpha_n|`.
    pub amplitude: Vec<f64>,
    /// `arg alpha_n`, radians.
    pub phase: Vec<f64>,
}

/// Describes `points` as a closed or open path.
pub fn describe(
    points: &[Point],
    closure: Closure,
    options: &DescriptorOptions,
) -> Result<Description> {
    let curve = Curve::new(points.to_vec(), closure.closed)?;
    let h = options.harmonics as i64;
    let descriptors = DescriptorKind::ALL
        .into_iter()
        .map(|kind| {
            let d = kind.descriptor();
            let sig = SignatureSpectrum::of(d.signature(), &curve, options)?;
            let fd = Descriptor::from_spectrum(kind, &sig.spectrum, options.harmonics);
            let harmonics: Vec<i64> = (-h..=h).collect();
            let coeffs: Vec<_> = harmonics.iter().map(|&n| sig.spectrum.get(n)).collect();
            Ok(DescriptorReport {
                name: d.name(),
                version: d.version(),
                index_vector: fd.index_vector(),
                harmonics: fd.harmonics,
                values: fd.values,
                spectrum: SpectrumReport {
                    amplitude: coeffs.iter().map(|c| c.norm()).collect(),
                    phase: coeffs.iter().map(|c| c.arg()).collect(),
                    harmonics,
                },
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Description {
        points: points.len(),
        closure,
        length: curve.length(),
        rms_radius: curve.rms_radius(),
        samples: options.samples,
        descriptors,
    })
}

impl Description {
    /// The readable report: a summary, the descriptors, then each spectrum as a table.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let how = if self.closure.detected {
            "detected"
        } else {
            "given"
        };
        let kind = if self.closure.closed {
            "closed"
        } else {
            "open"
        };
        let _ =
            writeln!(
            out,
            "{} points, {kind} ({how}), length {:.6}, RMS radius {:.6}; {} arc-length samples{}",
            self.points,
            self.length,
            self.rms_radius,
            self.samples,
            if self.closure.closed { "" } else { " (double traced)" }
        );
        for d in &self.descriptors {
            let _ = writeln!(out, "\n{} (v{})", d.name, d.version);
            let _ = writeln!(
                out,
                "  FD  n: {}",
                join(d.harmonics.iter().map(|n| format!("{n:>9}")))
            );
            let _ = writeln!(
                out,
                "  |a_n|: {}",
                join(d.values.iter().map(|v| format!("{v:>9.4e}")))
            );
            let _ = writeln!(out, "  {:>5}  {:>12}  {:>9}", "n", "amplitude", "phase");
            for ((n, a), p) in d
                .spectrum
                .harmonics
                .iter()
                .zip(&d.spectrum.amplitude)
                .zip(&d.spectrum.phase)
            {
                let _ = writeln!(out, "  {n:>5}  {a:>12.6e}  {p:>9.4}");
            }
        }
        out
    }
}

fn join(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_circle_is_described_by_one_harmonic() {
        let pts: Vec<Point> = (0..50)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 50.0;
                Point::new(1.0 + 2.0 * t.cos(), 2.0 * t.sin())
            })
            .collect();
        let d = describe(&pts, Closure::of(&pts, None), &DescriptorOptions::default()).unwrap();
        assert!(d.closure.closed && d.closure.detected);
        let pos = &d.descriptors[0];
        assert_eq!(pos.name, "position");
        let i1 = pos.harmonics.iter().position(|&n| n == 1).unwrap();
        assert!((pos.index_vector[i1] - 1.0).abs() < 1e-6);
        assert!(d.to_table().contains("closed (detected)"));
    }
}
