//! A path query's candidates: the k-d tree's nearest entries, each curve regenerated and
//! aligned exactly to the task, ordered at a coarse resolution and the chosen ones aligned
//! again at the library's own (steps 2 and 3 of [`super`]).

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::library::atlas::{Atlas, Directions, Entry};
use crate::library::family::{FamilyKind, COUPLER_SAMPLES, PORTION_POINTS};
use crate::library::mechanism::Mechanism;
use crate::numeric::fourier::Spectrum;
use crate::shape::align::{align, curve_spectrum, fit_to_points, AlignOptions};
use crate::shape::curve::Curve;
use crate::shape::descriptor::index_vector;
use crate::shape::spline::SPARSE_PATH_POINTS;

use super::refine::same_solution;
use super::{Normalized, PathQueryOptions};

/// Nearest entries of each simple (non-four-bar) family always considered.
const SIMPLE_PER_FAMILY: usize = 3;

/// Of every six-bar family, a closed task's nearest entries are this fraction of
/// [`PathQueryOptions::candidates`] (per traversal direction), from the family's own tree:
/// the whole library's nearest are mostly four-bars, whose curves crowd those of six-bars.
const SIX_BAR_SHARE: usize = 3;

/// How many of the best distinct four-bars describe a sparse loop anew.
const REDESCRIBED_FROM: usize = 2;

/// Closest-point steps placing each candidate's curve on a sparse path's points.
const SPARSE_PLACEMENT_STEPS: usize = 10;

pub(super) struct Candidate {
    pub(super) entry: Entry,
    /// The spectrum, at the library's resolution, of the curve it was aligned to.
    pub(super) described: Arc<Spectrum>,
    /// The same curve's spectrum at the [`ORDERING`] resolution.
    coarse: Arc<Spectrum>,
    pub(super) shape_error: f64,
    /// What candidates are ordered by: the shape error, or for a sparse path the RMS
    /// distance of its points to the candidate's curve placed on them.
    pub(super) order: f64,
    pub(super) mechanism: Mechanism,
}

/// The resolution of a candidate's alignment: arc-length samples of both curves, and the
/// input positions a four-bar's circuit is traced at (`None`: as the library stores it).
#[derive(Clone, Copy)]
struct Resolution {
    samples: usize,
    trace: Option<usize>,
}

/// Every candidate is ordered by an alignment at this resolution, and the ones chosen for
/// refinement aligned again at the library's own: an order needs the curves' shapes, not
/// their finest detail.
const ORDERING: Resolution = Resolution {
    samples: 64,
    trace: Some(64),
};

/// The k-d tree's candidates for the task described by `curve` (and every simple family's
/// nearest), each regenerated, aligned exactly to the curve at the [`ORDERING`] resolution
/// and placed on the task; best alignment (for a sparse task: best fit to its points)
/// first, how many could not be used, and how many of those because their entry could
/// not be read or regenerated (a damaged library).
pub(super) fn aligned_candidates(
    atlas: &Atlas,
    task: &Normalized,
    curve: &Curve,
    options: &PathQueryOptions,
) -> Result<(Vec<Candidate>, usize, usize)> {
    let info = atlas.info();
    let samples = info.samples;
    let descriptor_options = crate::shape::descriptor::DescriptorOptions {
        samples,
        harmonics: info.harmonics,
    };
    let query = index_vector(curve, options.descriptor, &descriptor_options)
        .ok_or_else(|| Error::Degenerate("the path's descriptors are not finite".into()))?;
    let mut ids = atlas.candidates(
        options.descriptor,
        &query,
        options.candidates,
        Directions::Each,
        SIMPLE_PER_FAMILY,
        None,
    )?;
    // A six-bar family's entries are whole circuits: they are asked for a closed task only.
    let six_bars: Vec<&str> = FamilyKind::SIX_BARS
        .iter()
        .map(|k| k.name())
        .filter(|name| {
            options.bounds.allows_type(name)
                && info
                    .families
                    .iter()
                    .any(|f| f.name == *name && f.entries > 0)
        })
        .collect();
    if curve.is_closed() && !six_bars.is_empty() {
        let k = (options.candidates / SIX_BAR_SHARE).max(1);
        ids.extend(atlas.candidates(
            options.descriptor,
            &query,
            k,
            Directions::Each,
            k,
            Some(&six_bars),
        )?);
        ids.sort_unstable();
        ids.dedup();
    }
    let described = Arc::new(curve_spectrum(curve, samples)?);
    let ordering = Resolution {
        samples: ORDERING.samples.min(samples),
        ..ORDERING
    };
    let coarse = Arc::new(curve_spectrum(curve, ordering.samples)?);
    let entries = atlas.entries(&ids);
    let unreadable = ids.len() - entries.len();
    let wanted = |e: &Entry| options.bounds.allows_type(Mechanism::type_of(e.family));
    let unwanted = entries.iter().filter(|e| !wanted(e)).count();
    let tried: Vec<std::result::Result<Option<Candidate>, ()>> = entries
        .into_par_iter()
        .filter(wanted)
        .map(|entry| {
            let (family, params) = (entry.family, entry.params.clone());
            let spectra = (described.clone(), coarse.clone());
            match aligned(entry, spectra, Scale::Coarse, task, ordering) {
                Some(c) => Ok(Some(c)),
                // An entry the build described always regenerates: one that does not is
                // damaged.
                None if family.curve(&params).is_err() => Err(()),
                None => Ok(None),
            }
        })
        .collect();
    let damaged = unreadable + tried.iter().filter(|t| t.is_err()).count();
    let mut candidates: Vec<Candidate> = tried.into_iter().flatten().flatten().collect();
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    let unusable = ids.len() - unwanted - candidates.len();
    Ok((candidates, unusable, damaged))
}

/// Which of a curve's two spectra an alignment is at.
#[derive(Clone, Copy, PartialEq)]
enum Scale {
    /// The [`ORDERING`] resolution.
    Coarse,
    /// The library's own.
    Full,
}

/// An entry's curve regenerated and aligned at `resolution` to the curve of spectra
/// `(described, coarse)` (at the library's resolution and at [`ORDERING`]'s; `scale` says
/// which one `resolution` is), and placed on the task: ordered by its shape error, or for
/// a sparse path by its fit to the task's points, not to their spline.
fn aligned(
    entry: Entry,
    (described, coarse): (Arc<Spectrum>, Arc<Spectrum>),
    scale: Scale,
    task: &Normalized,
    resolution: Resolution,
) -> Option<Candidate> {
    let spectrum = match scale {
        Scale::Coarse => coarse.clone(),
        Scale::Full => described.clone(),
    };
    let c = match resolution.trace {
        Some(trace) => entry.family.curve_traced(&entry.params, trace),
        None => entry.curve(),
    }
    .ok()?;
    let exact_shifts = AlignOptions {
        subsample: false,
        ..AlignOptions::default()
    };
    let samples = resolution.samples;
    let alignment = align(&spectrum, &curve_spectrum(&c, samples).ok()?, &exact_shifts).ok()?;
    let (transform, order) = if task.points.len() < SPARSE_PATH_POINTS {
        fit_to_points(
            &task.points,
            &c,
            &alignment.transform,
            SPARSE_PLACEMENT_STEPS,
        )
    } else {
        (alignment.transform, alignment.error)
    };
    let mechanism = Mechanism::place(entry.family, &entry.params, &transform).ok()?;
    Some(Candidate {
        entry,
        described,
        coarse,
        shape_error: alignment.error,
        order,
        mechanism,
    })
}

/// The chosen candidates aligned again at the library's own resolution (leaving out any
/// that no longer align or place), in their new order; for an open task a portion is first
/// moved along its circuit and stretched to the part that matches the task best
/// ([`rewindowed`]).
pub(super) fn realigned(
    task: &Normalized,
    chosen: Vec<&Candidate>,
    samples: usize,
    open: bool,
) -> Vec<Candidate> {
    let full = Resolution {
        samples,
        trace: None,
    };
    let mut candidates: Vec<Candidate> = chosen
        .into_par_iter()
        .filter_map(|c| {
            let entry = if open {
                rewindowed(&c.entry, &c.coarse)
            } else {
                c.entry.clone()
            };
            let spectra = (c.described.clone(), c.coarse.clone());
            aligned(entry, spectra, Scale::Full, task, full)
        })
        .collect();
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    candidates
}

/// The first step of the window search, as a fraction of the circuit's length, and the
/// step below which it stops: the library's portions start a sixth of a circuit apart.
const WINDOW_STEP: (f64, f64) = (0.05, 0.002);

/// Shortest and longest window, as fractions of the circuit's length.
const WINDOW_LENGTHS: (f64, f64) = (0.05, 0.95);

/// A portion entry with its window on its circuit (start and length, the last two
/// parameters) moved to where the portion's shape matches the task's of coarse spectrum
/// `coarse` best, by a pattern search on the alignment error at the [`ORDERING`]
/// resolution: each end alone and both together are moved by a step, halved when no move
/// gains. The library's portions come in a few lengths from a few starts; a task's arc
/// seldom begins and ends where one does, and the alignment maps end onto end. Other
/// entries, and one whose circuit cannot be traced, as they are.
fn rewindowed(entry: &Entry, coarse: &Spectrum) -> Entry {
    if entry.family != FamilyKind::FourBarPortion || entry.params.len() < 2 {
        return entry.clone();
    }
    let n = entry.params.len() - 2;
    // Traced as the library traces it: a short window of a coarser trace loses its shape.
    let Ok(circuit) = FamilyKind::FourBar.curve_traced(&entry.params[..n], COUPLER_SAMPLES) else {
        return entry.clone();
    };
    let exact_shifts = AlignOptions {
        subsample: false,
        ..AlignOptions::default()
    };
    let error = |start: f64, end: f64| -> Option<f64> {
        let length = end - start;
        if !(WINDOW_LENGTHS.0..=WINDOW_LENGTHS.1).contains(&length) {
            return None;
        }
        let portion = circuit.portion(start, length, PORTION_POINTS).ok()?;
        let spectrum = curve_spectrum(&portion, coarse.len()).ok()?;
        Some(align(coarse, &spectrum, &exact_shifts).ok()?.error)
    };
    let (mut start, mut end) = (entry.params[n], entry.params[n] + entry.params[n + 1]);
    let Some(mut best) = error(start, end) else {
        return entry.clone();
    };
    let mut step = WINDOW_STEP.0;
    while step >= WINDOW_STEP.1 {
        let moves = [
            (-step, 0.0),
            (step, 0.0),
            (0.0, -step),
            (0.0, step),
            (-step, -step),
            (step, step),
        ];
        let found = moves
            .iter()
            .filter_map(|&(a, b)| Some((error(start + a, end + b)?, a, b)))
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .filter(|m| m.0 < best);
        match found {
            Some((e, a, b)) => {
                best = e;
                start += a;
                end += b;
            }
            None => step *= 0.5,
        }
    }
    let mut moved = entry.clone();
    moved.params[n] = start.rem_euclid(1.0);
    moved.params[n + 1] = end - start;
    moved
}

/// The candidates for the task described anew by the curves of the two best distinct
/// four-bars refined so far, how many could not be used (and of those, how many were
/// damaged entries), and the best one's fit; none when it does not improve on `previous`
/// by 1%.
pub(super) fn redescribed(
    atlas: &Atlas,
    task: &Normalized,
    refined: &[(Candidate, Mechanism, f64)],
    previous: f64,
    options: &PathQueryOptions,
) -> (Vec<Candidate>, usize, usize, f64) {
    let mut four_bars: Vec<&(Candidate, Mechanism, f64)> = refined
        .iter()
        .filter(|(_, m, e)| e.is_finite() && matches!(m, Mechanism::FourBar { .. }))
        .collect();
    four_bars.sort_by(|a, b| a.2.total_cmp(&b.2));
    let Some(fit) = four_bars
        .first()
        .map(|b| b.2)
        .filter(|&f| f < 0.99 * previous)
    else {
        return (Vec::new(), 0, 0, previous);
    };
    let mut seeds: Vec<&Mechanism> = Vec::new();
    for (_, m, _) in four_bars {
        if seeds.len() == REDESCRIBED_FROM {
            break;
        }
        if !seeds.iter().any(|k| same_solution(k, m, 0.03)) {
            seeds.push(m);
        }
    }
    let (mut candidates, mut skipped, mut damaged) = (Vec::new(), 0, 0);
    for m in seeds {
        let found = m
            .curve(atlas.info().samples)
            .and_then(|(points, closed)| Curve::new(points, closed).ok())
            .and_then(|curve| aligned_candidates(atlas, task, &curve, options).ok());
        if let Some((c, k, d)) = found {
            candidates.extend(c);
            skipped += k;
            damaged += d;
        }
    }
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    (candidates, skipped, damaged, fit)
}

/// Distinct six-bar candidates refined beside the others, at most.
const SIX_BARS_REFINED: usize = 6;

/// The best `wanted` distinct candidates (cognates count as one: they share their fixed
/// pivots), and the best of every family besides, so each stays in play; six-bars are
/// chosen apart, up to [`SIX_BARS_REFINED`] of them, so that they never displace the
/// simpler mechanisms a task may be answered by.
pub(super) fn distinct_candidates<'a>(
    candidates: impl IntoIterator<Item = &'a Candidate>,
    wanted: usize,
) -> Vec<&'a Candidate> {
    let (six_bars, others): (Vec<&Candidate>, Vec<&Candidate>) = candidates
        .into_iter()
        .partition(|c| c.entry.family.six_bar().is_some());
    let mut chosen = distinct_of(others, wanted);
    chosen.extend(distinct_of(six_bars, SIX_BARS_REFINED.min(wanted)));
    chosen
}

/// [`distinct_candidates`] of one group.
fn distinct_of(candidates: Vec<&Candidate>, wanted: usize) -> Vec<&Candidate> {
    let mut chosen: Vec<&Candidate> = Vec::new();
    for c in candidates {
        let new_type = !chosen.iter().any(|k| k.entry.family == c.entry.family);
        let distinct = !chosen
            .iter()
            .any(|k| same_solution(&k.mechanism, &c.mechanism, 0.03));
        if new_type || (chosen.len() < wanted && distinct) {
            chosen.push(c);
        }
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A portion entry of the crank-rocker `[0.6, 1.2, 1.1, 0.5, 0.4]`, circuit 0, window
    /// `(start, fraction)`.
    fn portion_entry(start: f64, fraction: f64) -> Entry {
        Entry {
            id: 0,
            family: FamilyKind::FourBarPortion,
            params: vec![0.6, 1.2, 1.1, 0.5, 0.4, 0.0, start, fraction],
            class: None,
        }
    }

    #[test]
    fn a_portion_window_moves_to_the_arc_the_task_is() {
        let truth = portion_entry(0.4, 0.2);
        let task = truth.curve().unwrap();
        let coarse = curve_spectrum(&task, ORDERING.samples).unwrap();
        let error = |e: &Entry| {
            let c = curve_spectrum(&e.curve().unwrap(), ORDERING.samples).unwrap();
            align(&coarse, &c, &AlignOptions::default()).unwrap().error
        };
        // A stored window a sixth of a circuit off and half as long again.
        let stored = portion_entry(1.0 / 3.0, 0.3);
        let moved = rewindowed(&stored, &coarse);
        let (start, fraction) = (moved.params[6], moved.params[7]);
        assert!((start - 0.4).abs() < 0.01, "start {start}");
        assert!((fraction - 0.2).abs() < 0.01, "fraction {fraction}");
        assert!(error(&moved) < 0.1 * error(&stored));
        assert_eq!(moved.params[..6], stored.params[..6]);
        // Other families are left as they are.
        let circle = Entry {
            id: 1,
            family: FamilyKind::Circle,
            params: Vec::new(),
            class: None,
        };
        assert_eq!(rewindowed(&circle, &coarse), circle);
    }
}
