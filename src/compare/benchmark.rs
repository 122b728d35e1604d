//! The labelled benchmark of [`super::compare`]: perturbed constraint curves of known family and
//! parameters, and the seeded reference set they are matched against.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::Serialize;

use super::CompareOptions;
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::FourBar;
use crate::library::family::{FamilyKind, COUPLER_SAMPLES};
use crate::numeric::rng::SplitMix64;
use crate::shape::curve::Curve;
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions, SignatureSpectrum};

/// Largest link ratio `K` of the four-bar families (eq. 6.32), as in the default preset.
const MAX_LINK_RATIO: f64 = 5.0;
/// The coupler-point region of the default preset, in coupler lengths.
const COUPLER_REGION: [f64; 4] = [-1.0, -1.5, 2.0, 1.5];

/// Parameters of a random member of `family`, drawn from the default preset's ranges
/// (library/presets/default.toml); `None` when a draw is not realizable (retry), and for the
/// six-bar families, which are not among the comparison's classes ([`FamilyKind::ALL`]).
fn draw_params(family: FamilyKind, rng: &mut SplitMix64) -> Option<Vec<f64>> {
    Some(match family {
        FamilyKind::StephensonIii | FamilyKind::WattI => return None,
        FamilyKind::Circle | FamilyKind::Line => vec![],
        FamilyKind::Arc => vec![rng.range(5.0, 345.0).to_radians()],
        FamilyKind::Ellipse => vec![rng.range(0.02, 0.98)],
        FamilyKind::Parabola => vec![rng.range(-3.0, 3.0), rng.range(0.1, 3.0)],
        FamilyKind::Hyperbola => vec![
            rng.range(0.2, 5.0),
            rng.range(-1.5, 1.5),
            rng.range(0.1, 1.5),
        ],
        FamilyKind::FourBar | FamilyKind::FourBarPortion => {
            let len = |t: f64| MAX_LINK_RATIO.powf(2.0 * t - 1.0);
            let (crank, coupler, rocker) =
                (len(rng.uniform()), len(rng.uniform()), len(rng.uniform()));
            let links = [1.0, crank, coupler, rocker];
            let hi = links.iter().fold(0.0f64, |a, &b| a.max(b));
            let lo = links.iter().fold(f64::MAX, |a, &b| a.min(b));
            if hi / lo > MAX_LINK_RATIO {
                return None;
            }
            let [u0, v0, u1, v1] = COUPLER_REGION;
            let u = coupler * rng.range(u0, u1);
            let v = coupler * rng.range(v0, v1);
            let linkage = FourBar::new(
                [Point::new(0.0, 0.0), Point::new(1.0, 0.0)],
                crank,
                coupler,
                rocker,
                [u, v],
            )
            .ok()?;
            let circuits = linkage.circuits(COUPLER_SAMPLES).len();
            if circuits == 0 {
                return None;
            }
            let circuit = ((rng.uniform() * circuits as f64) as usize).min(circuits - 1);
            let mut p = vec![crank, coupler, rocker, u, v, circuit as f64];
            if family == FamilyKind::FourBarPortion {
                p.extend([rng.uniform(), rng.range(0.3, 0.5)]);
            }
            p
        }
    })
}

/// A random realizable member of `family`: its parameters and curve.
fn draw_member(family: FamilyKind, rng: &mut SplitMix64) -> Result<(Vec<f64>, Curve)> {
    for _ in 0..1000 {
        if let Some(params) = draw_params(family, rng) {
            if let Ok(curve) = family.curve(&params) {
                return Ok((params, curve));
            }
        }
    }
    Err(Error::Degenerate(format!(
        "no realizable {family} member in 1000 draws"
    )))
}

/// The point at arc length `s` of a polyline with cumulative lengths `cum` (closed curves
/// wrap around).
fn point_at(points: &[Point], closed: bool, cum: &[f64], s: f64) -> Point {
    let total = cum[cum.len() - 1];
    let s = if closed {
        s.rem_euclid(total)
    } else {
        s.clamp(0.0, total)
    };
    let seg = cum.partition_point(|&c| c <= s).clamp(1, cum.len() - 1) - 1;
    let a = points[seg];
    let b = points[(seg + 1) % points.len()];
    let len = cum[seg + 1] - cum[seg];
    let t = if len > 0.0 { (s - cum[seg]) / len } else { 0.0 };
    a + (b - a) * t.clamp(0.0, 1.0)
}

/// What was done to one benchmark curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Perturbation {
    /// Noise standard deviation per coordinate, fraction of the RMS radius.
    pub noise: f64,
    /// Points the task was sampled at (non-uniformly by arc length).
    pub points: usize,
    /// Whether it is traced against the family's direction.
    pub reversed: bool,
    /// Start point, fraction of the perimeter (closed curves).
    pub start: f64,
    /// Scale of the similarity transform.
    pub scale: f64,
    /// Rotation of the similarity transform, radians.
    pub rotation: f64,
}

/// One labelled benchmark curve.
#[derive(Clone, Debug)]
pub struct Case {
    /// The true family.
    pub family: FamilyKind,
    /// The true parameters ([`FamilyKind::curve`]).
    pub params: Vec<f64>,
    /// What was done to it.
    pub perturbation: Perturbation,
    /// The curve a task would give.
    pub curve: Curve,
}

/// Applies the perturbations of a task to `curve`: sparse non-uniform sampling from a
/// random start, random direction, a random similarity, Gaussian noise of `noise` times
/// the RMS radius per coordinate.
fn perturb(curve: &Curve, noise: f64, rng: &mut SplitMix64) -> Result<(Perturbation, Curve)> {
    let closed = curve.is_closed();
    let pts = curve.points();
    let mut cum = vec![0.0];
    for l in curve.segment_lengths() {
        cum.push(cum[cum.len() - 1] + l);
    }
    let total = cum[cum.len() - 1];
    let n = 24 + (rng.uniform() * 137.0) as usize;
    // Non-uniform spacing: gaps drawn in [0.3, 1.7] times the mean.
    let gaps: Vec<f64> = (0..n).map(|_| rng.range(0.3, 1.7)).collect();
    let sum: f64 = if closed {
        gaps.iter().sum()
    } else {
        gaps[1..].iter().sum()
    };
    let start = if closed { rng.uniform() } else { 0.0 };
    let mut sampled = Vec::with_capacity(n);
    let mut acc = 0.0;
    for (i, g) in gaps.iter().enumerate() {
        if closed {
            sampled.push(point_at(pts, closed, &cum, (start + acc / sum) * total));
            acc += g;
        } else {
            if i > 0 {
                acc += g;
            }
            sampled.push(point_at(pts, closed, &cum, acc / sum * total));
        }
    }
    let reversed = rng.uniform() < 0.5;
    if reversed {
        sampled.reverse();
    }
    let scale = 10f64.powf(rng.range(-1.0, 1.0));
    let rotation = rng.range(-PI, PI);
    let (dx, dy) = (rng.range(-10.0, 10.0), rng.range(-10.0, 10.0));
    let (sn, cs) = rotation.sin_cos();
    let moved: Vec<Point> = sampled
        .iter()
        .map(|p| {
            Point::new(
                scale * (cs * p.x - sn * p.y) + dx,
                scale * (sn * p.x + cs * p.y) + dy,
            )
        })
        .collect();
    let sigma = noise * crate::shape::curve::rms_radius(&moved);
    let noisy = moved
        .iter()
        .map(|p| Point::new(p.x + sigma * rng.normal(), p.y + sigma * rng.normal()))
        .collect();
    Ok((
        Perturbation {
            noise,
            points: n,
            reversed,
            start,
            scale,
            rotation,
        },
        Curve::new(noisy, closed)?,
    ))
}

/// The benchmark: `cases` curves of every family at every noise level, case `i` drawn from
/// its own generator (seeded by `seed` and `i`), so the same seed gives the same cases.
pub fn benchmark(options: &CompareOptions) -> Result<Vec<Case>> {
    options.validate()?;
    let per_family = options.cases * options.noise.len();
    let jobs: Vec<(usize, FamilyKind, f64)> = FamilyKind::ALL
        .iter()
        .flat_map(|&f| (0..per_family).map(move |j| (f, options.noise[j / options.cases])))
        .enumerate()
        .map(|(i, (f, noise))| (i, f, noise))
        .collect();
    jobs.par_iter()
        .map(|&(i, family, noise)| {
            crate::cancel::check()?;
            let mut rng = SplitMix64::stream(options.seed, 2 * i as u64 + 1);
            let (params, curve) = draw_member(family, &mut rng)?;
            let (perturbation, curve) = perturb(&curve, noise, &mut rng)?;
            Ok(Case {
                family,
                params,
                perturbation,
                curve,
            })
        })
        .collect()
}

/// One reference entry.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Its family.
    pub family: FamilyKind,
    /// Its parameters.
    pub params: Vec<f64>,
    /// Whether its curve is closed (the closure-aware protocol matches closed tasks only
    /// against closed entries, open against open).
    pub closed: bool,
    /// Index vectors per kind ([`DescriptorKind::ALL`] order) and harmonic count (the
    /// order of [`CompareOptions::harmonics`]).
    pub vectors: Vec<Vec<Vec<f64>>>,
}

/// The four signature spectra of `curve`, in [`DescriptorKind::ALL`] order.
fn spectra(curve: &Curve, samples: usize) -> Result<Vec<SignatureSpectrum>> {
    let options = DescriptorOptions {
        samples,
        harmonics: 1,
    };
    DescriptorKind::ALL
        .iter()
        .map(|k| SignatureSpectrum::of(k.descriptor().signature(), curve, &options))
        .collect()
}

/// Index vectors per kind and harmonic count (`None` if any is not finite).
fn vectors(curve: &Curve, options: &CompareOptions) -> Result<Option<Vec<Vec<Vec<f64>>>>> {
    let spectra = spectra(curve, options.samples)?;
    let out: Vec<Vec<Vec<f64>>> = DescriptorKind::ALL
        .iter()
        .zip(&spectra)
        .map(|(&kind, s)| {
            options
                .harmonics
                .iter()
                .map(|&h| Descriptor::from_spectrum(kind, &s.spectrum, h).index_vector())
                .collect()
        })
        .collect();
    let finite = out.iter().flatten().flatten().all(|x| x.is_finite());
    Ok(finite.then_some(out))
}

/// The reference set: one circle, one line and `references` members of every other
/// family, drawn from the preset ranges with a generator of their own (seeded by `seed`).
pub fn reference_set(options: &CompareOptions) -> Result<Vec<Reference>> {
    options.validate()?;
    let jobs: Vec<(usize, FamilyKind)> = FamilyKind::ALL
        .iter()
        .flat_map(|&f| {
            let n = match f {
                FamilyKind::Circle | FamilyKind::Line => 1,
                _ => options.references,
            };
            (0..n).map(move |_| f)
        })
        .enumerate()
        .collect();
    let refs: Vec<Option<Reference>> = jobs
        .par_iter()
        .map(|&(i, family)| {
            crate::cancel::check()?;
            let mut rng = SplitMix64::stream(options.seed, 2 * i as u64 + 2);
            let (params, curve) = draw_member(family, &mut rng)?;
            Ok(vectors(&curve, options)?.map(|vectors| Reference {
                family,
                params,
                closed: curve.is_closed(),
                vectors,
            }))
        })
        .collect::<Result<_>>()?;
    Ok(refs.into_iter().flatten().collect())
}
