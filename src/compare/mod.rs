//! Comparing the four descriptor kinds by measurement (chapter 9; the signatures of eqs.
//! 9.2–9.7): a labelled benchmark of perturbed constraint curves matched against a reference
//! set, and the error maps of Figs. 9.9–9.12 ([`descriptor_maps`]); [`compare_document`] is
//! what `kinatlas compare` answers. Its tables and pictures are [`crate::report::compare`]'s.
//!
//! The benchmark ([`benchmark`]) draws curves of every family with known parameters (from the
//! default preset's parameter ranges), perturbs them as a task would — similarity transform,
//! start point and direction, sparse non-uniform sampling, Gaussian measurement noise at
//! several levels of the RMS radius — and matches each against a seeded reference set of the
//! same families ([`reference_set`]) by the Euclidean distance of unit-normalized index vectors
//! ([`Descriptor::index_vector`]), which ranks like the chapter 9 distance
//! `min_lambda |FD_a - lambda FD_b|` (eqs. 9.10–9.11). Every case is drawn from its own
//! generator seeded by the benchmark seed and the case number, so a seed fixes every number
//! except the timings, which are kept apart ([`KindReport::query_us`],
//! [`CompareReport::elapsed_ms`]).
//!
//! Each case is scored under two protocols ([`Protocol`]): *pooled*, against every reference,
//! and *closure-aware*, only against references of its own open or closed kind, as a query
//! knows its task's closure. The difference matters because of a symmetry of the double
//! tracing (chapter 7.4): an open curve is described by the closed curve that goes forward
//! and back, whose centroid distance `r(s)` (eq. 9.4, perimeter `T`) satisfies
//! `r(s) = r(T - s)`; when the open curve is also symmetric about its midpoint,
//! `r(s) = r(T/2 - s)`, so `r` repeats every half perimeter and has only even harmonics —
//! exactly as the centroid distance of a centrally symmetric closed curve. A circular arc and
//! an ellipse then have nearly the same centroid-distance descriptor (their position
//! descriptors differ), and only knowing the closure tells them apart. Per protocol the report
//! gives top-1 and top-10 accuracy, the balanced accuracy (the mean of the per-family top-1
//! accuracies, so that one family's many look-alikes cannot dominate) and the per-family
//! confusion matrix ([`Confusion`]).

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::library::atlas::Atlas;
use crate::library::family::FamilyKind;
use crate::limits::within;
use crate::shape::curve::Closure;
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions};

mod benchmark;
mod document;
mod library;
mod maps;

pub use benchmark::{benchmark, reference_set, Case, Perturbation, Reference};
pub use document::{compare_document, CompareDocument, MapsOptions, MotionMaps};
pub use library::{measure_library, LibraryKindReport, LibraryReport};
pub use maps::{chapter_9_constraints, descriptor_maps, DescriptorMap};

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
    /// Checks the ranges: 1 to 10,000 cases and 1 to 100,000 references per family, 1 to 64
    /// harmonic counts valid for the sample count and 1 to 64 noise levels in `[0, 1]`.
    pub fn validate(&self) -> Result<()> {
        within("--cases", self.cases, 1..=10_000)?;
        within("--references", self.references, 1..=100_000)?;
        within("harmonic counts", self.harmonics.len(), 1..=64)?;
        within("noise levels", self.noise.len(), 1..=64)?;
        for &h in &self.harmonics {
            DescriptorOptions {
                samples: self.samples,
                harmonics: h,
            }
            .validate()?;
        }
        if self.noise.iter().any(|n| !(0.0..=1.0).contains(n)) {
            return Err(Error::InvalidOption(format!(
                "noise levels are between 0 and 100%, at least one; got {:?}",
                self.noise
            )));
        }
        Ok(())
    }
}

/// Nearest entries counted for the top-10 accuracy.
const TOP: usize = 10;

/// Which reference entries a benchmark case is matched against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Protocol {
    /// Every reference entry, open or closed.
    Pooled,
    /// Only the entries whose curve is closed exactly when the case's is: a query knows
    /// whether its task is open or closed (detected from the gap between its ends, or
    /// stated with `--open`/`--closed`), so an open task is never answered by a closed
    /// curve's look-alike nor the other way round.
    ClosureAware,
}

impl Protocol {
    /// Both protocols, in the order the table and the picture give them.
    pub const ALL: [Protocol; 2] = [Protocol::Pooled, Protocol::ClosureAware];

    /// The name used in tables and pictures.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Pooled => "pooled",
            Protocol::ClosureAware => "closure-aware",
        }
    }

    /// Whether a case of closure `case_closed` is matched against a reference of closure
    /// `reference_closed`.
    pub fn admits(self, case_closed: bool, reference_closed: bool) -> bool {
        self == Protocol::Pooled || case_closed == reference_closed
    }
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
/// rocker (ground 1; cognates count as errors), six-bar links the same over those three and
/// the dyad's two. `None` for circle and line.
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
        FamilyKind::StephensonIii | FamilyKind::WattI => Some(
            [0, 1, 2, 8, 9]
                .into_iter()
                .map(|i| (found[i] / truth[i]).ln().abs())
                .sum::<f64>()
                / 5.0,
        ),
    }
}

/// How one query went under one protocol.
#[derive(Clone, Debug, PartialEq)]
struct Outcome {
    /// The family of the nearest admitted reference entry.
    nearest: Option<FamilyKind>,
    /// Whether an entry of the true family is among the [`TOP`] nearest admitted ones.
    top10: bool,
    /// `(d_wrong - d_true) / (d_wrong + d_true)` of the nearest admitted entries.
    contrast: Option<f64>,
}

/// How one query went for one kind and harmonic count.
#[derive(Clone, Debug, PartialEq)]
struct CaseMatch {
    /// Per protocol, in [`Protocol::ALL`] order.
    outcomes: [Outcome; 2],
    /// Parameter error of the nearest entry of the true family ([`parameter_error`]); the
    /// same under both protocols, since the true family shares the case's closure.
    param_error: Option<f64>,
    /// Time of the descriptor and the scan, microseconds.
    micros: f64,
}

impl CaseMatch {
    /// The outcome under `protocol` (its discriminant is its place in [`Protocol::ALL`]).
    fn outcome(&self, protocol: Protocol) -> &Outcome {
        &self.outcomes[protocol as usize]
    }
}

/// The outcome of one protocol from the distances to every reference, nearest first.
fn outcome(
    case: &Case,
    protocol: Protocol,
    ranked: &[(f64, usize)],
    refs: &[Reference],
) -> Outcome {
    let closed = case.curve.is_closed();
    let admitted: Vec<(f64, FamilyKind)> = ranked
        .iter()
        .filter(|&&(_, i)| protocol.admits(closed, refs[i].closed))
        .map(|&(d, i)| (d, refs[i].family))
        .collect();
    let true_best = admitted.iter().find(|(_, f)| *f == case.family);
    let wrong_best = admitted.iter().find(|(_, f)| *f != case.family);
    Outcome {
        nearest: admitted.first().map(|&(_, f)| f),
        top10: admitted.iter().take(TOP).any(|(_, f)| *f == case.family),
        contrast: match (true_best, wrong_best) {
            (Some(&(t, _)), Some(&(w, _))) if t + w > 0.0 => Some((w - t) / (w + t)),
            _ => None,
        },
    }
}

/// Ranks the reference set for one query by `kind` at harmonic slot `hi`, under both
/// protocols; `None` when the query's descriptor is not finite.
fn match_case(
    case: &Case,
    kind: DescriptorKind,
    hi: usize,
    harmonics: usize,
    samples: usize,
    refs: &[Reference],
) -> Result<Option<CaseMatch>> {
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
    let param_error = ranked
        .iter()
        .find(|&&(_, i)| refs[i].family == case.family)
        .and_then(|&(_, i)| parameter_error(case.family, &refs[i].params, &case.params));
    Ok(Some(CaseMatch {
        outcomes: Protocol::ALL.map(|p| outcome(case, p, &ranked, refs)),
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

/// The fraction of `hits` that are true (0 when there are none).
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

/// The balanced accuracy: the mean of the per-family top-1 accuracies, each family weighing
/// the same however many look-alikes it has (0 when there are none).
pub fn balanced_accuracy(top1_by_family: &BTreeMap<String, f64>) -> f64 {
    if top1_by_family.is_empty() {
        0.0
    } else {
        top1_by_family.values().sum::<f64>() / top1_by_family.len() as f64
    }
}

/// The position of `family` in [`FamilyKind::ALL`].
fn family_index(family: FamilyKind) -> usize {
    FamilyKind::ALL
        .iter()
        .position(|f| *f == family)
        .unwrap_or(0)
}

/// Which family each case's nearest reference entry is of, per true family.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Confusion {
    /// Family names: the order of the rows (true family) and of the columns (family of the
    /// nearest reference entry).
    pub families: Vec<String>,
    /// `counts[i][j]`: cases of family `i` whose nearest entry is of family `j`; the
    /// diagonal holds the top-1 hits.
    pub counts: Vec<Vec<usize>>,
    /// Cases of each family whose descriptor is not finite: misses, in no column.
    pub unmatched: Vec<usize>,
}

impl Confusion {
    /// The matrix of `nearest` (per case, the family of its nearest entry) against the
    /// cases' true families, rows and columns in [`FamilyKind::ALL`] order.
    fn of<'a>(cases: &[Case], nearest: impl Iterator<Item = Option<&'a FamilyKind>>) -> Self {
        let n = FamilyKind::ALL.len();
        let mut counts = vec![vec![0; n]; n];
        let mut unmatched = vec![0; n];
        for (case, found) in cases.iter().zip(nearest) {
            let row = family_index(case.family);
            match found {
                Some(f) => counts[row][family_index(*f)] += 1,
                None => unmatched[row] += 1,
            }
        }
        Confusion {
            families: FamilyKind::ALL.iter().map(|f| f.name().into()).collect(),
            counts,
            unmatched,
        }
    }

    /// Cases of the row's family, matched or not.
    pub fn row_total(&self, row: usize) -> usize {
        self.counts[row].iter().sum::<usize>() + self.unmatched[row]
    }

    /// The off-diagonal cells, as `(true family, found family, share of the true family's
    /// cases)`, largest share first (ties in row-then-column order), `most` at the most.
    pub fn largest_confusions(&self, most: usize) -> Vec<(&str, &str, f64)> {
        let mut cells: Vec<(&str, &str, f64)> = Vec::new();
        for (i, row) in self.counts.iter().enumerate() {
            let total = self.row_total(i);
            for (j, &c) in row.iter().enumerate() {
                if i != j && c > 0 {
                    cells.push((
                        &self.families[i],
                        &self.families[j],
                        c as f64 / total as f64,
                    ));
                }
            }
        }
        cells.sort_by(|a, b| b.2.total_cmp(&a.2));
        cells.truncate(most);
        cells
    }
}

/// The measurements of one descriptor kind at one harmonic count under one [`Protocol`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProtocolReport {
    /// Fraction whose nearest entry is of the true family.
    pub top1: f64,
    /// The mean over true families of their top-1 accuracy ([`balanced_accuracy`]).
    pub balanced_accuracy: f64,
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
    /// True family against the family of the nearest entry.
    pub confusion: Confusion,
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
    /// Every case matched against every reference entry.
    pub pooled: ProtocolReport,
    /// Every case matched against the entries of its own closure only.
    pub closure_aware: ProtocolReport,
    /// Median parameter error of the nearest entry of the true family, per family name
    /// ([`parameter_error`]); that entry is the same under both protocols.
    pub parameter_error: BTreeMap<String, f64>,
    /// Mean time per query (descriptor and scan), microseconds: not reproducible.
    pub query_us: f64,
}

impl KindReport {
    /// The measurements under `protocol`.
    pub fn protocol(&self, protocol: Protocol) -> &ProtocolReport {
        match protocol {
            Protocol::Pooled => &self.pooled,
            Protocol::ClosureAware => &self.closure_aware,
        }
    }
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
    /// Cases whose closure, detected from the gap between their ends ([`Closure::of`]),
    /// differs from their true one: the closure-aware protocol takes the true closure, as
    /// `--open`/`--closed` states it for such a task.
    pub closure_misdetected: usize,
    /// Per kind and harmonic count, harmonic counts outermost.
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
}

/// Summarizes one protocol's outcomes of one kind and harmonic count.
fn summarize_protocol(
    protocol: Protocol,
    cases: &[Case],
    matches: &[Option<CaseMatch>],
    noise: &[f64],
) -> ProtocolReport {
    fn under(m: &Option<CaseMatch>, protocol: Protocol) -> Option<&Outcome> {
        m.as_ref().map(|m| m.outcome(protocol))
    }
    let hit = |c: &Case, m: &Option<CaseMatch>| {
        under(m, protocol).is_some_and(|o| o.nearest == Some(c.family))
    };
    let hits_where = |keep: &dyn Fn(&Case) -> bool| {
        fraction(
            cases
                .iter()
                .zip(matches)
                .filter(|(c, _)| keep(c))
                .map(|(c, m)| hit(c, m)),
        )
    };
    let top1_by_noise = noise
        .iter()
        .map(|&level| hits_where(&|c| c.perturbation.noise == level))
        .collect();
    let top1_by_family: BTreeMap<String, f64> = FamilyKind::ALL
        .iter()
        .filter(|&&f| cases.iter().any(|c| c.family == f))
        .map(|&f| (f.name().to_string(), hits_where(&|c| c.family == f)))
        .collect();
    ProtocolReport {
        top1: hits_where(&|_| true),
        balanced_accuracy: balanced_accuracy(&top1_by_family),
        top10: fraction(
            matches
                .iter()
                .map(|m| under(m, protocol).is_some_and(|o| o.top10)),
        ),
        contrast: median(
            matches
                .iter()
                .filter_map(|m| under(m, protocol)?.contrast)
                .collect(),
        ),
        top1_by_noise,
        top1_by_family,
        confusion: Confusion::of(
            cases,
            matches
                .iter()
                .map(|m| under(m, protocol).and_then(|o| o.nearest.as_ref())),
        ),
    }
}

/// Summarizes the matches of one kind and harmonic count.
fn summarize(
    kind: DescriptorKind,
    harmonics: usize,
    cases: &[Case],
    matches: &[Option<CaseMatch>],
    noise: &[f64],
) -> KindReport {
    let parameter_error = FamilyKind::ALL
        .iter()
        .filter_map(|&f| {
            let errors = cases
                .iter()
                .zip(matches)
                .filter(|(c, _)| c.family == f)
                .filter_map(|(_, m)| m.as_ref()?.param_error)
                .collect();
            median(errors).map(|m| (f.name().to_string(), m))
        })
        .collect();
    let timed: Vec<f64> = matches.iter().flatten().map(|m| m.micros).collect();
    KindReport {
        descriptor: kind,
        harmonics,
        cases: cases.len(),
        pooled: summarize_protocol(Protocol::Pooled, cases, matches, noise),
        closure_aware: summarize_protocol(Protocol::ClosureAware, cases, matches, noise),
        parameter_error,
        query_us: if timed.is_empty() {
            0.0
        } else {
            timed.iter().sum::<f64>() / timed.len() as f64
        },
    }
}

/// Matches `cases` against `refs` with every kind and harmonic count, under both protocols.
pub fn measure(
    cases: &[Case],
    refs: &[Reference],
    options: &CompareOptions,
) -> Result<Vec<KindReport>> {
    options.validate()?;
    let mut out = Vec::new();
    for (hi, &h) in options.harmonics.iter().enumerate() {
        for kind in DescriptorKind::ALL {
            let matches: Vec<Option<CaseMatch>> = cases
                .par_iter()
                .map(|c| {
                    crate::cancel::check()?;
                    match_case(c, kind, hi, h, options.samples, refs)
                })
                .collect::<Result<_>>()?;
            out.push(summarize(kind, h, cases, &matches, &options.noise));
        }
    }
    Ok(out)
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
    let closure_misdetected = cases
        .iter()
        .filter(|c| Closure::of(c.curve.points(), None).closed != c.curve.is_closed())
        .count();
    Ok(CompareReport {
        seed: options.seed,
        cases_per_level: options.cases,
        cases: cases.len(),
        references: refs.len(),
        noise: options.noise.clone(),
        closure_misdetected,
        results,
        library,
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    })
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::kinematics::geom::Point;
    use crate::kinematics::motion::Motion;
    use crate::numeric::rng::SplitMix64;
    use crate::shape::curve::Curve;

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
                    let m = match_case(case, kind, hi, h, options.samples, &refs)
                        .unwrap()
                        .unwrap();
                    assert!(m.param_error.unwrap_or(0.0) < 1e-9);
                    for p in Protocol::ALL {
                        let o = m.outcome(p);
                        assert!(
                            o.nearest == Some(case.family) && o.top10,
                            "{kind} h={h} {}: {} {:?}",
                            p.name(),
                            case.family,
                            case.params
                        );
                        assert!(o.contrast.unwrap() > 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn an_arc_and_an_ellipse_share_their_centroid_distance_descriptor_not_their_position_one() {
        use crate::shape::descriptor::SignatureSpectrum;
        use crate::shape::signature::SignatureKind;
        let options = DescriptorOptions {
            samples: 256,
            harmonics: 5,
        };
        let spectrum = |c: &Curve| {
            SignatureSpectrum::of(SignatureKind::CentroidDistance, c, &options)
                .unwrap()
                .spectrum
        };
        // The double-traced arc is symmetric about its midpoint too: its centroid distance
        // repeats every half perimeter, so its odd harmonics vanish, as a centrally
        // symmetric closed curve's do; an arc of a parabola off its vertex has no such half.
        let arc = FamilyKind::Arc.curve(&[2.0]).unwrap();
        let parabola = FamilyKind::Parabola.curve(&[1.0, 1.0]).unwrap();
        for (curve, symmetric) in [(&arc, true), (&parabola, false)] {
            let s = spectrum(curve);
            let a0 = s.get(0).norm();
            assert!(s.get(2).norm() > 1e-3 * a0);
            for n in [1, 3, 5] {
                assert_eq!(s.get(n).norm() < 1e-9 * a0, symmetric, "harmonic {n}");
            }
        }
        let index = |kind, c: &Curve| Descriptor::of(kind, c, &options).unwrap().index_vector();
        let gap = |kind, c: &Curve| {
            let (a, e) = (index(kind, &arc), index(kind, c));
            distance(kind, &a, Some(&reversed_position(&a)), &e)
        };
        // Over ellipses of axis ratio 0.02 to 0.98: the nearest by centroid distance is
        // nearly the arc's twin, while by position none comes near.
        let nearest = |kind| {
            (0..=384)
                .map(|k| {
                    let e = FamilyKind::Ellipse
                        .curve(&[0.02 + 0.0025 * k as f64])
                        .unwrap();
                    gap(kind, &e)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let cd = nearest(DescriptorKind::CentroidDistance);
        let position = nearest(DescriptorKind::Position);
        assert!(cd < 3e-3, "centroid distance {cd}");
        assert!(
            position > 0.1 && position > 30.0 * cd,
            "position {position}, centroid distance {cd}"
        );
    }

    #[test]
    fn closure_aware_matching_stays_within_the_cases_closure() {
        let options = small();
        let report = compare(&options, None).unwrap();
        let refs = reference_set(&options).unwrap();
        let closed: Vec<bool> = FamilyKind::ALL
            .iter()
            .map(|f| refs.iter().find(|r| r.family == *f).unwrap().closed)
            .collect();
        assert_eq!(closed.iter().filter(|c| **c).count(), 3);
        let per_family = options.cases * options.noise.len();
        let mut crossed = 0;
        for r in &report.results {
            for p in Protocol::ALL {
                let m = r.protocol(p);
                let c = &m.confusion;
                for (i, row) in c.counts.iter().enumerate() {
                    assert_eq!(c.row_total(i), per_family);
                    let name = FamilyKind::ALL[i].name();
                    let share = row[i] as f64 / per_family as f64;
                    assert!((m.top1_by_family[name] - share).abs() < 1e-12);
                    let across: usize = (0..row.len())
                        .filter(|&j| closed[j] != closed[i])
                        .map(|j| row[j])
                        .sum();
                    match p {
                        Protocol::ClosureAware => assert_eq!(across, 0, "{name}"),
                        Protocol::Pooled => crossed += across,
                    }
                }
                let mean = m.top1_by_family.values().sum::<f64>() / 8.0;
                assert!((m.balanced_accuracy - mean).abs() < 1e-12);
                let hits: usize = (0..8).map(|i| c.counts[i][i]).sum();
                assert!((m.top1 - hits as f64 / report.cases as f64).abs() < 1e-12);
            }
            // Leaving out entries of the other closure keeps every entry of the true family,
            // so a pooled hit is a closure-aware hit too.
            for (name, pooled) in &r.pooled.top1_by_family {
                assert!(r.closure_aware.top1_by_family[name] >= *pooled);
            }
            assert!(r.closure_aware.top10 >= r.pooled.top10);
        }
        assert!(crossed > 0, "pooling never crossed the closure");
    }

    #[test]
    fn confusions_are_listed_by_share() {
        let confusion = Confusion {
            families: vec!["a".into(), "b".into(), "c".into()],
            counts: vec![vec![2, 1, 1], vec![3, 1, 0], vec![0, 0, 1]],
            unmatched: vec![0, 0, 3],
        };
        assert_eq!(confusion.row_total(2), 4);
        assert_eq!(
            confusion.largest_confusions(2),
            vec![("b", "a", 0.75), ("a", "b", 0.25)]
        );
        let by_family = BTreeMap::from([("a".to_string(), 0.5), ("b".to_string(), 0.25)]);
        assert_eq!(balanced_accuracy(&by_family), 0.375);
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
