//! Comparing the four descriptor kinds by measurement (chapter 9; the signatures of eqs.
//! 9.2–9.7): a labelled benchmark of perturbed constraint curves matched against a reference set, and the error maps of
//! Figs. 9.9–9.12.
//!
//! The benchmark draws curves of every family with known parameters (from the default
//! preset's parameter ranges), perturbs them as a task would — similarity transform, start
//! point and direction, sparse non-uniform sampling, Gaussian measurement noise at several
//! levels of the RMS radius — and matches each against a seeded reference set of the same
//! families by the Euclidean distance of unit-normalized index vectors
//! ([`Descriptor::index_vector`]), which ranks like the chapter 9 distance
//! `min_lambda |FD_a - lambda FD_b|` (eqs. 9.10–9.11). Every case is drawn from its own
//! generator seeded by the benchmark seed and the case number, so a seed fixes every number
//! except the timings, which are kept apart ([`KindReport::query_us`],
//! [`CompareReport::elapsed_ms`]).
//!
//! [`descriptor_maps`] reproduces the figure of chapter 9.7: for every point of a grid over
//! the moving body, the chapter 9 distance between its trajectory's descriptor and that of
//! each of four constraint curves, one map per curve and descriptor kind.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::FourBar;
use crate::kinematics::motion::Motion;
use crate::library::atlas::Atlas;
use crate::library::family::{FamilyKind, COUPLER_SAMPLES};
use crate::numeric::rng::SplitMix64;
use crate::shape::curve::Curve;
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions, SignatureSpectrum};

/// How the benchmark is drawn and measured.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// Cases per family and noise level. Default 8.
    pub cases: usize,
    /// Seed of the benchmark and of the reference set. Default 1.
    pub seed: u64,
    /// Harmonic counts measured. Default `[3, 5, 8]`.
    pub harmonics: Vec<usize>,
    /// Arc-length samples of each curve's descriptor. Default 256.
    pub samples: usize,
    /// Reference entries per family with parameters (circle and line have one). Default 200.
    pub references: usize,
    /// Noise levels: standard deviation per coordinate as a fraction of the RMS radius.
    /// Default `[0, 0.005, 0.01, 0.02, 0.05]`.
    pub noise: Vec<f64>,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            cases: 8,
            seed: 1,
            harmonics: vec![3, 5, 8],
            samples: 256,
            references: 200,
            noise: vec![0.0, 0.005, 0.01, 0.02, 0.05],
        }
    }
}

impl CompareOptions {
    /// Checks the ranges: at least one case, reference and noise level, harmonic counts
    /// valid for the sample count, noise levels finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        if self.cases == 0 || self.references == 0 {
            return Err(Error::InvalidOption(format!(
                "a comparison needs at least one case and one reference entry per family, got {} and {}",
                self.cases, self.references
            )));
        }
        if self.harmonics.is_empty() {
            return Err(Error::InvalidOption(
                "a comparison needs at least one harmonic count".into(),
            ));
        }
        for &h in &self.harmonics {
            DescriptorOptions {
                samples: self.samples,
                harmonics: h,
            }
            .validate()?;
        }
        if self.noise.is_empty() || self.noise.iter().any(|n| !(n.is_finite() && *n >= 0.0)) {
            return Err(Error::InvalidOption(format!(
                "noise levels are finite and non-negative, at least one; got {:?}",
                self.noise
            )));
        }
        Ok(())
    }
}

/// Largest link ratio `K` of the four-bar families (eq. 6.32), as in the default preset.
const MAX_LINK_RATIO: f64 = 5.0;
/// The coupler-point region of the default preset, in coupler lengths.
const COUPLER_REGION: [f64; 4] = [-1.0, -1.5, 2.0, 1.5];
/// Nearest entries counted for the top-10 accuracy.
const TOP: usize = 10;

/// Parameters of a random member of `family`, drawn from the default preset's ranges
/// (library/presets/default.toml); `None` when a draw is not realizable (retry).
fn draw_params(family: FamilyKind, rng: &mut SplitMix64) -> Option<Vec<f64>> {
    Some(match family {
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
            let mut rng = SplitMix64::stream(options.seed, 2 * i as u64 + 2);
            let (params, curve) = draw_member(family, &mut rng)?;
            Ok(vectors(&curve, options)?.map(|vectors| Reference {
                family,
                params,
                vectors,
            }))
        })
        .collect::<Result<_>>()?;
    Ok(refs.into_iter().flatten().collect())
}

/// Serializes a descriptor kind by its stable name.
fn kind_name<S: serde::Serializer>(
    kind: &DescriptorKind,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(kind.name())
}

/// Euclidean distance of two index vectors.
fn euclid(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The position index vector of the curve traced the other way (`n` and `-n` swap).
fn reversed_position(v: &[f64]) -> Vec<f64> {
    v.iter().rev().copied().collect()
}

/// The distance between a query vector and a reference vector of `kind`: for the
/// position kind the smaller of both directions, as the library's queries do.
fn distance(
    kind: DescriptorKind,
    query: &[f64],
    reversed: Option<&[f64]>,
    reference: &[f64],
) -> f64 {
    let d = euclid(query, reference);
    match (kind, reversed) {
        (DescriptorKind::Position, Some(r)) => d.min(euclid(r, reference)),
        _ => d,
    }
}

/// A family's parameter error between a recovered and a true entry: arc central angle in
/// degrees, ellipse axis ratio, conic parameters as the largest error relative to their
/// preset range, four-bar links as the mean `|ln(l_found / l_true)|` of crank, coupler and
/// rocker (ground 1; cognates count as errors). `None` for circle and line.
pub fn parameter_error(family: FamilyKind, found: &[f64], truth: &[f64]) -> Option<f64> {
    let rel = |i: usize, range: f64| (found[i] - truth[i]).abs() / range;
    match family {
        FamilyKind::Circle | FamilyKind::Line => None,
        FamilyKind::Arc => Some((found[0] - truth[0]).abs().to_degrees()),
        FamilyKind::Ellipse => Some((found[0] - truth[0]).abs()),
        FamilyKind::Parabola => Some(rel(0, 6.0).max(rel(1, 2.9))),
        FamilyKind::Hyperbola => Some(rel(0, 4.8).max(rel(1, 3.0)).max(rel(2, 1.4))),
        FamilyKind::FourBar | FamilyKind::FourBarPortion => Some(
            (0..3)
                .map(|i| (found[i] / truth[i]).ln().abs())
                .sum::<f64>()
                / 3.0,
        ),
    }
}

/// How one query went for one kind and harmonic count.
#[derive(Clone, Debug, PartialEq)]
struct Outcome {
    top1: bool,
    top10: bool,
    contrast: Option<f64>,
    param_error: Option<f64>,
    micros: f64,
}

/// Ranks the reference set for one query by `kind` at harmonic slot `hi`.
fn match_case(
    case: &Case,
    kind: DescriptorKind,
    hi: usize,
    harmonics: usize,
    samples: usize,
    refs: &[Reference],
) -> Result<Option<Outcome>> {
    let started = Instant::now();
    let options = DescriptorOptions { samples, harmonics };
    let q = Descriptor::of(kind, &case.curve, &options)?.index_vector();
    if q.iter().any(|x| !x.is_finite()) {
        return Ok(None);
    }
    let r = reversed_position(&q);
    let ki = DescriptorKind::ALL
        .iter()
        .position(|k| *k == kind)
        .unwrap_or(0);
    let mut ranked: Vec<(f64, usize)> = refs
        .iter()
        .enumerate()
        .map(|(i, e)| (distance(kind, &q, Some(&r), &e.vectors[ki][hi]), i))
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let micros = started.elapsed().as_secs_f64() * 1e6;
    let top1 = ranked
        .first()
        .is_some_and(|&(_, i)| refs[i].family == case.family);
    let top10 = ranked
        .iter()
        .take(TOP)
        .any(|&(_, i)| refs[i].family == case.family);
    let true_best = ranked.iter().find(|&&(_, i)| refs[i].family == case.family);
    let wrong_best = ranked.iter().find(|&&(_, i)| refs[i].family != case.family);
    let contrast = match (true_best, wrong_best) {
        (Some(&(t, _)), Some(&(w, _))) if t + w > 0.0 => Some((w - t) / (w + t)),
        _ => None,
    };
    let param_error =
        true_best.and_then(|&(_, i)| parameter_error(case.family, &refs[i].params, &case.params));
    Ok(Some(Outcome {
        top1,
        top10,
        contrast,
        param_error,
        micros,
    }))
}

/// The median of `values` (`None` when empty).
fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

fn fraction(hits: impl Iterator<Item = bool>) -> f64 {
    let (mut yes, mut all) = (0usize, 0usize);
    for h in hits {
        all += 1;
        yes += h as usize;
    }
    if all == 0 {
        0.0
    } else {
        yes as f64 / all as f64
    }
}

/// The measurements of one descriptor kind at one harmonic count.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KindReport {
    /// Descriptor kind.
    #[serde(serialize_with = "kind_name")]
    pub descriptor: DescriptorKind,
    /// Harmonics per descriptor.
    pub harmonics: usize,
    /// Cases measured (cases whose descriptor was not finite are counted as misses).
    pub cases: usize,
    /// Fraction whose nearest entry is of the true family.
    pub top1: f64,
    /// Fraction with an entry of the true family among the 10 nearest.
    pub top10: f64,
    /// Median over cases of `(d_wrong - d_true) / (d_wrong + d_true)`: the best distance of
    /// any wrong family against that of the true family (1 = far apart, 0 = no contrast,
    /// negative = the wrong family is nearer). Index-vector distances.
    pub contrast: Option<f64>,
    /// Top-1 accuracy per noise level, in the order of [`CompareReport::noise`].
    pub top1_by_noise: Vec<f64>,
    /// Top-1 accuracy per true family name.
    pub top1_by_family: BTreeMap<String, f64>,
    /// Median parameter error of the nearest entry of the true family, per family name
    /// ([`parameter_error`]).
    pub parameter_error: BTreeMap<String, f64>,
    /// Mean time per query (descriptor and scan), microseconds: not reproducible.
    pub query_us: f64,
}

/// Retrieval through a library's k-d trees for one descriptor kind.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LibraryKindReport {
    /// Descriptor kind.
    #[serde(serialize_with = "kind_name")]
    pub descriptor: DescriptorKind,
    /// Fraction whose nearest library entry is of the true family.
    pub top1: f64,
    /// Fraction with an entry of the true family among the 10 nearest.
    pub top10: f64,
    /// Top-1 accuracy per noise level.
    pub top1_by_noise: Vec<f64>,
    /// Top-1 accuracy per true family name.
    pub top1_by_family: BTreeMap<String, f64>,
    /// Median parameter error ([`parameter_error`]) of the nearest entry of the true family
    /// among the 10 returned, per family name (cases without one are left out).
    pub parameter_error: BTreeMap<String, f64>,
    /// Mean time per query (descriptor and tree search), microseconds: not reproducible.
    pub query_us: f64,
}

/// Retrieval through a library.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LibraryReport {
    /// The library file.
    pub file: String,
    /// Its entries.
    pub entries: usize,
    /// Its harmonic count.
    pub harmonics: usize,
    /// Per descriptor kind.
    pub kinds: Vec<LibraryKindReport>,
}

/// Everything measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareReport {
    /// Benchmark seed.
    pub seed: u64,
    /// Cases per family and noise level.
    pub cases_per_level: usize,
    /// All cases.
    pub cases: usize,
    /// Reference entries.
    pub references: usize,
    /// Noise levels, fractions of the RMS radius.
    pub noise: Vec<f64>,
    /// Per kind and harmonic count.
    pub results: Vec<KindReport>,
    /// Retrieval through a library, when one was given.
    pub library: Option<LibraryReport>,
    /// Wall time of the whole comparison, milliseconds: not reproducible.
    pub elapsed_ms: f64,
}

impl CompareReport {
    /// The report without its timings (what a seed reproduces exactly).
    pub fn without_timings(&self) -> CompareReport {
        let mut r = self.clone();
        r.elapsed_ms = 0.0;
        for k in &mut r.results {
            k.query_us = 0.0;
        }
        if let Some(l) = &mut r.library {
            for k in &mut l.kinds {
                k.query_us = 0.0;
            }
        }
        r
    }

    /// The measurements as plain-text tables.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} cases ({} per family and noise level), {} reference entries, seed {}",
            self.cases, self.cases_per_level, self.references, self.seed
        );
        let noise: Vec<String> = self
            .noise
            .iter()
            .map(|n| format!("{:>6}", format!("{}%", 100.0 * n)))
            .collect();
        let _ = writeln!(
            s,
            "\n{:<18} {:>2} {:>6} {:>6} {:>8} {:>8} | top-1 by noise {}",
            "descriptor",
            "h",
            "top-1",
            "top-10",
            "contrast",
            "query_us",
            noise.join(" ")
        );
        for r in &self.results {
            let _ = writeln!(
                s,
                "{:<18} {:>2} {:>6.3} {:>6.3} {:>8} {:>8.1} |                {}",
                r.descriptor.name(),
                r.harmonics,
                r.top1,
                r.top10,
                r.contrast.map_or("-".into(), |c| format!("{c:.3}")),
                r.query_us,
                by_noise(&r.top1_by_noise)
            );
        }
        let families: Vec<&str> = FamilyKind::ALL.iter().map(|f| f.name()).collect();
        let labelled = |r: &KindReport| format!("{:<18} {:>2}", r.descriptor.name(), r.harmonics);
        let _ = writeln!(s, "\ntop-1 by true family");
        s += &by_name_table(
            &format!("{:<18} {:>2}", "descriptor", "h"),
            &families,
            self.results
                .iter()
                .map(|r| (labelled(r), &r.top1_by_family)),
        );
        let _ = writeln!(
            s,
            "\nmedian parameter error of the nearest entry of the true family\n\
             (arc: central angle, degrees; ellipse: axis ratio; conics: largest error / preset range;\n\
             four-bars: mean |ln| of link-length ratios)"
        );
        s += &by_name_table(
            &format!("{:<18} {:>2}", "descriptor", "h"),
            &WITH_PARAMETERS,
            self.results
                .iter()
                .map(|r| (labelled(r), &r.parameter_error)),
        );
        if let Some(l) = &self.library {
            let _ = writeln!(
                s,
                "\nlibrary {} ({} entries, {} harmonics), k-d tree retrieval",
                l.file, l.entries, l.harmonics
            );
            let _ = writeln!(
                s,
                "{:<18} {:>6} {:>6} {:>8} | top-1 by noise {}",
                "descriptor",
                "top-1",
                "top-10",
                "query_us",
                noise.join(" ")
            );
            for r in &l.kinds {
                let _ = writeln!(
                    s,
                    "{:<18} {:>6.3} {:>6.3} {:>8.1} |                {}",
                    r.descriptor.name(),
                    r.top1,
                    r.top10,
                    r.query_us,
                    by_noise(&r.top1_by_noise)
                );
            }
            let named = |r: &LibraryKindReport| format!("{:<18}", r.descriptor.name());
            s += &by_name_table(
                &format!("{:<18}", "top-1 by family"),
                &families,
                l.kinds.iter().map(|r| (named(r), &r.top1_by_family)),
            );
            s += &by_name_table(
                &format!("{:<18}", "parameter error"),
                &WITH_PARAMETERS,
                l.kinds.iter().map(|r| (named(r), &r.parameter_error)),
            );
        }
        s
    }

    /// An SVG line chart of top-1 accuracy against noise level: one panel per harmonic
    /// count, one line per descriptor kind.
    pub fn accuracy_svg(&self) -> String {
        use std::fmt::Write;
        let harmonics: Vec<usize> = {
            let mut h: Vec<usize> = self.results.iter().map(|r| r.harmonics).collect();
            h.dedup();
            h
        };
        let (pw, ph, m) = (320.0, 240.0, 45.0);
        let width = pw * harmonics.len().max(1) as f64;
        let height = ph + 70.0;
        let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let n = self.noise.len();
        for (pi, &h) in harmonics.iter().enumerate() {
            let x0 = pi as f64 * pw + m;
            let (x1, y0, y1) = (x0 + pw - m - 10.0, ph - 25.0, 30.0);
            let xs = |i: usize| {
                if n > 1 {
                    x0 + (x1 - x0) * i as f64 / (n - 1) as f64
                } else {
                    0.5 * (x0 + x1)
                }
            };
            let ys = |a: f64| y0 + (y1 - y0) * a;
            let _ = writeln!(
                s,
                r#"<text x="{}" y="18" text-anchor="middle">top-1 accuracy, {h} harmonics</text>"#,
                0.5 * (x0 + x1)
            );
            let _ = writeln!(
                s,
                r#"<rect x="{x0}" y="{y1}" width="{}" height="{}" fill="none" stroke="black"/>"#,
                x1 - x0,
                y0 - y1
            );
            for t in 0..=4 {
                let a = t as f64 / 4.0;
                let _ = writeln!(
                    s,
                    r##"<line x1="{x0}" y1="{y}" x2="{x1}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">{a:.2}</text>"##,
                    x0 - 4.0,
                    ys(a) + 4.0,
                    y = ys(a)
                );
            }
            for (i, level) in self.noise.iter().enumerate() {
                let _ = writeln!(
                    s,
                    r#"<text x="{}" y="{}" text-anchor="middle">{}%</text>"#,
                    xs(i),
                    y0 + 14.0,
                    100.0 * level
                );
            }
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle">noise, % of RMS radius</text>"#,
                0.5 * (x0 + x1),
                y0 + 28.0
            );
            for (ki, kind) in DescriptorKind::ALL.iter().enumerate() {
                let Some(r) = self
                    .results
                    .iter()
                    .find(|r| r.harmonics == h && r.descriptor == *kind)
                else {
                    continue;
                };
                let pts: Vec<String> = r
                    .top1_by_noise
                    .iter()
                    .enumerate()
                    .map(|(i, a)| format!("{:.1},{:.1}", xs(i), ys(*a)))
                    .collect();
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"/>"#,
                    pts.join(" "),
                    colours[ki]
                );
            }
        }
        for (ki, kind) in DescriptorKind::ALL.iter().enumerate() {
            let x = m + 150.0 * ki as f64;
            let y = ph + 40.0;
            let _ = writeln!(
                s,
                r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="3"/><text x="{}" y="{}">{}</text>"#,
                x + 20.0,
                colours[ki],
                x + 25.0,
                y + 4.0,
                kind.name()
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Summarizes outcomes of one kind and harmonic count.
fn summarize(
    kind: DescriptorKind,
    harmonics: usize,
    cases: &[Case],
    outcomes: &[Option<Outcome>],
    noise: &[f64],
) -> KindReport {
    let hit = |o: &Option<Outcome>| o.as_ref().is_some_and(|o| o.top1);
    let top1_by_noise = noise
        .iter()
        .map(|&level| {
            fraction(
                cases
                    .iter()
                    .zip(outcomes)
                    .filter(|(c, _)| c.perturbation.noise == level)
                    .map(|(_, o)| hit(o)),
            )
        })
        .collect();
    let mut top1_by_family = BTreeMap::new();
    let mut parameter_error = BTreeMap::new();
    for family in FamilyKind::ALL {
        let of: Vec<&Option<Outcome>> = cases
            .iter()
            .zip(outcomes)
            .filter(|(c, _)| c.family == family)
            .map(|(_, o)| o)
            .collect();
        if of.is_empty() {
            continue;
        }
        top1_by_family.insert(
            family.name().to_string(),
            fraction(of.iter().map(|o| hit(o))),
        );
        let errors: Vec<f64> = of
            .iter()
            .filter_map(|o| o.as_ref().and_then(|o| o.param_error))
            .collect();
        if let Some(m) = median(errors) {
            parameter_error.insert(family.name().to_string(), m);
        }
    }
    let measured: Vec<&Outcome> = outcomes.iter().flatten().collect();
    KindReport {
        descriptor: kind,
        harmonics,
        cases: cases.len(),
        top1: fraction(outcomes.iter().map(hit)),
        top10: fraction(outcomes.iter().map(|o| o.as_ref().is_some_and(|o| o.top10))),
        contrast: median(measured.iter().filter_map(|o| o.contrast).collect()),
        top1_by_noise,
        top1_by_family,
        parameter_error,
        query_us: if measured.is_empty() {
            0.0
        } else {
            measured.iter().map(|o| o.micros).sum::<f64>() / measured.len() as f64
        },
    }
}

/// Matches `cases` against `refs` with every kind and harmonic count.
pub fn measure(
    cases: &[Case],
    refs: &[Reference],
    options: &CompareOptions,
) -> Result<Vec<KindReport>> {
    options.validate()?;
    let mut out = Vec::new();
    for (hi, &h) in options.harmonics.iter().enumerate() {
        for kind in DescriptorKind::ALL {
            let outcomes: Vec<Option<Outcome>> = cases
                .par_iter()
                .map(|c| match_case(c, kind, hi, h, options.samples, refs))
                .collect::<Result<_>>()?;
            out.push(summarize(kind, h, cases, &outcomes, &options.noise));
        }
    }
    Ok(out)
}

/// How one library query went.
struct LibraryOutcome {
    top1: bool,
    top10: bool,
    param_error: Option<f64>,
    micros: f64,
}

/// Retrieval of `cases` through the library's k-d trees at its own harmonic count: the 10
/// nearest entries (for the position kind, of both directions, merged by distance).
pub fn measure_library(atlas: &Atlas, cases: &[Case], noise: &[f64]) -> Result<LibraryReport> {
    let info = atlas.info();
    let options = DescriptorOptions {
        samples: info.samples,
        harmonics: info.harmonics,
    };
    let mut kinds = Vec::new();
    for kind in DescriptorKind::ALL {
        atlas.index(kind)?;
        let outcomes: Vec<Option<LibraryOutcome>> = cases
            .par_iter()
            .map(|case| -> Result<Option<LibraryOutcome>> {
                let started = Instant::now();
                let Some(q) = crate::shape::descriptor::index_vector(&case.curve, kind, &options)
                else {
                    return Ok(None);
                };
                let mut near = atlas.nearest(kind, &q, TOP)?;
                if kind == DescriptorKind::Position {
                    near.extend(atlas.nearest(
                        kind,
                        &crate::library::atlas::reversed_position(&q),
                        TOP,
                    )?);
                    near.sort_by(|a, b| {
                        a.distance
                            .total_cmp(&b.distance)
                            .then(a.entry.cmp(&b.entry))
                    });
                    near.dedup_by_key(|n| n.entry);
                    near.truncate(TOP);
                }
                let micros = started.elapsed().as_secs_f64() * 1e6;
                let entries = near
                    .iter()
                    .map(|n| atlas.entry(n.entry))
                    .collect::<Result<Vec<_>>>()?;
                let top1 = entries.first().is_some_and(|e| e.family == case.family);
                let true_best = entries.iter().find(|e| e.family == case.family);
                Ok(Some(LibraryOutcome {
                    top1,
                    top10: true_best.is_some(),
                    param_error: true_best
                        .and_then(|e| parameter_error(case.family, &e.params, &case.params)),
                    micros,
                }))
            })
            .collect::<Result<_>>()?;
        let hit = |o: &Option<LibraryOutcome>| o.as_ref().is_some_and(|o| o.top1);
        let top1_by_noise = noise
            .iter()
            .map(|&level| {
                fraction(
                    cases
                        .iter()
                        .zip(&outcomes)
                        .filter(|(c, _)| c.perturbation.noise == level)
                        .map(|(_, o)| hit(o)),
                )
            })
            .collect();
        let top1_by_family = FamilyKind::ALL
            .iter()
            .filter_map(|&f| {
                let of: Vec<bool> = cases
                    .iter()
                    .zip(&outcomes)
                    .filter(|(c, _)| c.family == f)
                    .map(|(_, o)| hit(o))
                    .collect();
                (!of.is_empty()).then(|| (f.name().to_string(), fraction(of.into_iter())))
            })
            .collect();
        let timed: Vec<f64> = outcomes.iter().flatten().map(|o| o.micros).collect();
        let parameter_error = FamilyKind::ALL
            .iter()
            .filter_map(|&f| {
                let errors = cases
                    .iter()
                    .zip(&outcomes)
                    .filter(|(c, _)| c.family == f)
                    .filter_map(|(_, o)| o.as_ref().and_then(|o| o.param_error))
                    .collect();
                median(errors).map(|m| (f.name().to_string(), m))
            })
            .collect();
        kinds.push(LibraryKindReport {
            descriptor: kind,
            top1: fraction(outcomes.iter().map(hit)),
            top10: fraction(outcomes.iter().map(|o| o.as_ref().is_some_and(|o| o.top10))),
            top1_by_noise,
            top1_by_family,
            parameter_error,
            query_us: if timed.is_empty() {
                0.0
            } else {
                timed.iter().sum::<f64>() / timed.len() as f64
            },
        });
    }
    Ok(LibraryReport {
        file: atlas.path().display().to_string(),
        entries: info.entries,
        harmonics: info.harmonics,
        kinds,
    })
}

/// The whole comparison: benchmark, reference set, measurements, and (with `atlas`)
/// retrieval through a library.
pub fn compare(options: &CompareOptions, atlas: Option<&Atlas>) -> Result<CompareReport> {
    let started = Instant::now();
    options.validate()?;
    let cases = benchmark(options)?;
    let refs = reference_set(options)?;
    let results = measure(&cases, &refs, options)?;
    let library = atlas
        .map(|a| measure_library(a, &cases, &options.noise))
        .transpose()?;
    Ok(CompareReport {
        seed: options.seed,
        cases_per_level: options.cases,
        cases: cases.len(),
        references: refs.len(),
        noise: options.noise.clone(),
        results,
        library,
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    })
}

/// The four constraint curves of chapter 9.7, in the rows' order: the unit circle, a
/// circular arc of central angle 2 rad, the ellipse of semi-axes 1 and 0.6, a segment.
pub fn chapter_9_constraints() -> Result<Vec<(FamilyKind, Curve)>> {
    Ok(vec![
        (FamilyKind::Circle, FamilyKind::Circle.curve(&[])?),
        (FamilyKind::Arc, FamilyKind::Arc.curve(&[2.0])?),
        (FamilyKind::Ellipse, FamilyKind::Ellipse.curve(&[0.6])?),
        (FamilyKind::Line, FamilyKind::Line.curve(&[])?),
    ])
}

/// One error map of [`descriptor_maps`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DescriptorMap {
    /// The constraint curve's family.
    pub constraint: FamilyKind,
    /// The descriptor kind.
    #[serde(serialize_with = "kind_name")]
    pub descriptor: DescriptorKind,
    /// Distances, index `iy * grid + ix`; NaN where the trajectory has no descriptor.
    #[serde(skip)]
    pub values: Vec<f64>,
    /// The grid point of the smallest distance and that distance.
    pub best: Option<([f64; 2], f64)>,
    /// The median distance over the grid.
    pub median: Option<f64>,
    /// The map's contrast `(median - best) / (median + best)`: near 1 when the best point
    /// stands out from the rest of the body, near 0 when the map is flat.
    pub contrast: Option<f64>,
}

/// Descriptor distance maps (Figs. 9.9–9.12): for every point of a `grid` x `grid` lattice
/// spanning the body `region` corner to corner, the chapter 9 distance
/// `min_lambda |FD_a - lambda FD_b|` (eq. 9.10, [`Descriptor::distance`]) between the
/// constraint curve's descriptor `a` and the point's trajectory's descriptor `b`, with
/// `harmonics` harmonics; for the position kind the smaller of both trajectory directions.
/// Constraints by rows ([`chapter_9_constraints`]), kinds in [`DescriptorKind::ALL`] order.
/// Grid points run in parallel, collected by index.
pub fn descriptor_maps(
    motion: &Motion,
    region: [f64; 4],
    grid: usize,
    harmonics: usize,
) -> Result<Vec<DescriptorMap>> {
    let [x0, y0, x1, y1] = region;
    let fine = region.iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1;
    if !(fine && (2..=1000).contains(&grid)) {
        return Err(Error::InvalidOption(format!(
            "maps need a region x0 < x1, y0 < y1 and 2 to 1000 grid points per side, got {region:?}, {grid}"
        )));
    }
    let options = DescriptorOptions {
        samples: 256,
        harmonics,
    };
    options.validate()?;
    let constraints = chapter_9_constraints()?;
    let standard: Vec<Vec<Descriptor>> = constraints
        .iter()
        .map(|(_, c)| {
            DescriptorKind::ALL
                .iter()
                .map(|&k| Descriptor::of(k, c, &options))
                .collect::<Result<_>>()
        })
        .collect::<Result<_>>()?;
    let at = |i: usize| {
        let (ix, iy) = (i % grid, i / grid);
        let t = |k: usize| k as f64 / (grid - 1) as f64;
        Point::new(x0 + (x1 - x0) * t(ix), y0 + (y1 - y0) * t(iy))
    };
    // Per grid point: distances [row][kind].
    let cells: Vec<[[f64; 4]; 4]> = (0..grid * grid)
        .into_par_iter()
        .map(|i| {
            let mut out = [[f64::NAN; 4]; 4];
            let Ok(curve) = Curve::new(motion.trajectory(at(i)), motion.is_closed()) else {
                return out;
            };
            for (ki, &kind) in DescriptorKind::ALL.iter().enumerate() {
                let Ok(fd) = Descriptor::of(kind, &curve, &options) else {
                    continue;
                };
                if fd.values.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                for (row, std) in standard.iter().enumerate() {
                    let mut d = std[ki].distance(&fd);
                    if kind == DescriptorKind::Position {
                        let rev = Descriptor {
                            values: fd.values.iter().rev().copied().collect(),
                            ..fd.clone()
                        };
                        d = d.min(std[ki].distance(&rev));
                    }
                    out[row][ki] = d;
                }
            }
            out
        })
        .collect();
    let mut maps = Vec::new();
    for (row, (family, _)) in constraints.iter().enumerate() {
        for (ki, &kind) in DescriptorKind::ALL.iter().enumerate() {
            let values: Vec<f64> = cells.iter().map(|c| c[row][ki]).collect();
            let best = values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
                .map(|(i, v)| {
                    let p = at(i);
                    ([p.x, p.y], *v)
                });
            let median = median(values.iter().copied().filter(|v| v.is_finite()).collect());
            let contrast = match (best, median) {
                (Some((_, b)), Some(m)) if m + b > 0.0 => Some((m - b) / (m + b)),
                _ => None,
            };
            maps.push(DescriptorMap {
                constraint: *family,
                descriptor: kind,
                values,
                best,
                median,
                contrast,
            });
        }
    }
    Ok(maps)
}

/// The families whose parameter error the comparison reports.
const WITH_PARAMETERS: [&str; 6] = [
    "arc",
    "ellipse",
    "parabola",
    "hyperbola",
    "four-bar",
    "four-bar-portion",
];

/// Top-1 accuracies by noise level, as table columns.
fn by_noise(top1: &[f64]) -> String {
    let by: Vec<String> = top1.iter().map(|a| format!("{a:>6.3}")).collect();
    by.join(" ")
}

/// A table with one column per name: a header row (`head`, then the names), then each
/// row's label and its value under each name (`-` where it has none).
fn by_name_table<'a>(
    head: &str,
    names: &[&str],
    rows: impl Iterator<Item = (String, &'a BTreeMap<String, f64>)>,
) -> String {
    use std::fmt::Write;
    let mut s = head.to_string();
    for name in names {
        let _ = write!(s, " {name:>9.9}");
    }
    s.push('\n');
    for (label, values) in rows {
        s += &label;
        for name in names {
            let value = values.get(*name).map_or("-".into(), |v| format!("{v:.3}"));
            let _ = write!(s, " {value:>9}");
        }
        s.push('\n');
    }
    s
}

/// The maps as `kinatlas compare --maps` prints them: per constraint and descriptor the best
/// point, its distance, the median distance and the contrast.
pub fn maps_table(maps: &[DescriptorMap], motion: &str, harmonics: usize) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\ndescriptor maps of {motion} ({harmonics} harmonics): best point, its distance, the median distance\nand the contrast (median - best) / (median + best)",
    );
    for m in maps {
        let _ = match m.best {
            Some((p, d)) => writeln!(
                out,
                "  {:<8} {:<18} ({:>6.2}, {:>6.2})  {:.4}  {:.4}  {:.3}",
                m.constraint.name(),
                m.descriptor.name(),
                p[0],
                p[1],
                d,
                m.median.unwrap_or(f64::NAN),
                m.contrast.unwrap_or(f64::NAN)
            ),
            None => writeln!(
                out,
                "  {:<8} {:<18} -",
                m.constraint.name(),
                m.descriptor.name()
            ),
        };
    }
    out
}

/// Writes `maps` ([`descriptor_maps`]) as one picture, constraints by rows and kinds by
/// columns, each panel's best point marked.
pub fn write_maps_png(
    path: &std::path::Path,
    maps: &[DescriptorMap],
    region: [f64; 4],
    grid: usize,
) -> Result<()> {
    let panels: Vec<crate::report::plot::Heatmap> = maps
        .iter()
        .map(|m| crate::report::plot::Heatmap {
            axes: None,
            title: format!("{} — {}", m.constraint.name(), m.descriptor.name()),
            region,
            grid,
            values: &m.values,
            markers: m
                .best
                .iter()
                .map(|(p, _)| crate::report::plot::Marker {
                    at: *p,
                    label: format!("({:.2}, {:.2})", p[0], p[1]),
                })
                .collect(),
        })
        .collect();
    crate::report::plot::heatmap_grid_png(path, &panels, 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> CompareOptions {
        CompareOptions {
            cases: 2,
            seed: 5,
            harmonics: vec![3, 5],
            samples: 128,
            references: 12,
            noise: vec![0.0, 0.02],
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_numbers() {
        let a = compare(&small(), None).unwrap().without_timings();
        let b = compare(&small(), None).unwrap().without_timings();
        assert_eq!(a, b);
        assert_eq!(a.cases, 2 * 2 * FamilyKind::ALL.len());
        let c = compare(&CompareOptions { seed: 6, ..small() }, None)
            .unwrap()
            .without_timings();
        assert_ne!(a.results, c.results);
    }

    #[test]
    fn reference_entries_and_their_similar_copies_are_found_first_by_every_kind() {
        let options = small();
        let refs = reference_set(&options).unwrap();
        // Every family, a few entries of each, exactly and under a similarity.
        let mut cases = Vec::new();
        for family in FamilyKind::ALL {
            let mut rng = SplitMix64::stream(99, family as u64);
            for r in refs.iter().filter(|r| r.family == family).take(3) {
                let curve = family.curve(&r.params).unwrap();
                let (s, a) = (10f64.powf(rng.range(-1.0, 1.0)), rng.range(-PI, PI));
                let (sn, cs) = a.sin_cos();
                let moved: Vec<Point> = curve
                    .points()
                    .iter()
                    .map(|p| {
                        Point::new(
                            s * (cs * p.x - sn * p.y) + 3.0,
                            s * (sn * p.x + cs * p.y) - 7.0,
                        )
                    })
                    .collect();
                for c in [curve.clone(), Curve::new(moved, curve.is_closed()).unwrap()] {
                    cases.push(Case {
                        family,
                        params: r.params.clone(),
                        perturbation: Perturbation {
                            noise: 0.0,
                            points: c.len(),
                            reversed: false,
                            start: 0.0,
                            scale: s,
                            rotation: a,
                        },
                        curve: c,
                    });
                }
            }
        }
        for (hi, &h) in options.harmonics.iter().enumerate() {
            for kind in DescriptorKind::ALL {
                for case in &cases {
                    let o = match_case(case, kind, hi, h, options.samples, &refs)
                        .unwrap()
                        .unwrap();
                    assert!(
                        o.top1 && o.top10,
                        "{kind} h={h}: {} {:?}",
                        case.family,
                        case.params
                    );
                    assert!(o.param_error.unwrap_or(0.0) < 1e-9);
                    assert!(o.contrast.unwrap() > 0.0);
                }
            }
        }
    }

    #[test]
    fn perturbed_cases_keep_their_family_and_parameters() {
        let options = small();
        let cases = benchmark(&options).unwrap();
        for case in &cases {
            assert_eq!(
                case.family.curve(&case.params).unwrap().is_closed(),
                case.curve.is_closed()
            );
            assert!((24..=160).contains(&case.curve.len()));
        }
        assert!(cases.iter().any(|c| c.perturbation.reversed));
        assert!(cases.iter().any(|c| !c.perturbation.reversed));
    }

    #[test]
    fn parameter_errors_are_in_the_documented_units() {
        let e = |f: FamilyKind, a: &[f64], b: &[f64]| parameter_error(f, a, b).unwrap();
        assert!((e(FamilyKind::Arc, &[1.0], &[1.0 + 1f64.to_radians()]) - 1.0).abs() < 1e-9);
        assert!((e(FamilyKind::Ellipse, &[0.5], &[0.6]) - 0.1).abs() < 1e-12);
        assert!((e(FamilyKind::Parabola, &[0.0, 1.0], &[0.6, 1.0]) - 0.1).abs() < 1e-12);
        let fb = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0];
        let doubled = [2.0, 4.0, 6.0, 0.0, 0.0, 0.0];
        assert!((e(FamilyKind::FourBar, &doubled, &fb) - 2f64.ln()).abs() < 1e-12);
        assert_eq!(parameter_error(FamilyKind::Circle, &[], &[]), None);
    }

    #[test]
    fn bad_options_are_refused() {
        for bad in [
            CompareOptions {
                harmonics: vec![0],
                ..small()
            },
            CompareOptions {
                harmonics: vec![],
                ..small()
            },
            CompareOptions {
                cases: 0,
                ..small()
            },
            CompareOptions {
                noise: vec![-0.1],
                ..small()
            },
            CompareOptions {
                harmonics: vec![64],
                ..small()
            },
        ] {
            assert!(compare(&bad, None).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn a_circle_point_maps_to_zero_circle_distance() {
        // A pure rotation about the origin: every body point traces a circle.
        let poses: Vec<_> = (0..60)
            .map(|i| {
                crate::kinematics::geom::Pose::new(
                    0.0,
                    0.0,
                    std::f64::consts::TAU * i as f64 / 60.0,
                )
            })
            .collect();
        let motion = Motion::new(poses, true).unwrap();
        let maps = descriptor_maps(&motion, [0.5, 0.5, 2.0, 2.0], 4, 3).unwrap();
        assert_eq!(maps.len(), 16);
        let circle = &maps[0];
        assert_eq!(circle.constraint, FamilyKind::Circle);
        assert!(
            circle.values.iter().all(|v| *v < 1e-5),
            "{:?}",
            circle.values
        );
        // The ellipse row is farther from a circle than the circle row.
        assert!(maps[8]
            .values
            .iter()
            .zip(&circle.values)
            .all(|(e, c)| e > c));
    }
}
