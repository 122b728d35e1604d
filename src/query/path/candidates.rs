//! A path query's candidates: the k-d tree's nearest entries, each curve regenerated and
//! aligned exactly to the task, ordered at a coarse resolution and the chosen ones aligned
//! again at the library's own (steps 2 and 3 of [`super`]).

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::library::atlas::{Atlas, Directions, Entry};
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

/// How many of the best distinct four-bars describe a sparse loop anew.
const REDESCRIBED_FROM: usize = 2;

/// Closest-point steps placing each candidate's curve on a sparse path's points.
const SPARSE_PLACEMENT_STEPS: usize = 10;

pub(super) struct Candidate {
    pub(super) entry: Entry,
    /// The spectrum, at the library's resolution, of the curve it was aligned to.
    pub(super) described: Arc<Spectrum>,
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
    let ids = atlas.candidates(
        options.descriptor,
        &query,
        options.candidates,
        Directions::Each,
        SIMPLE_PER_FAMILY,
        None,
    )?;
    let described = Arc::new(curve_spectrum(curve, samples)?);
    let ordering = Resolution {
        samples: ORDERING.samples.min(samples),
        ..ORDERING
    };
    let coarse = curve_spectrum(curve, ordering.samples)?;
    let entries = atlas.entries(&ids);
    let unreadable = ids.len() - entries.len();
    let wanted = |e: &Entry| options.bounds.allows_type(Mechanism::type_of(e.family));
    let unwanted = entries.iter().filter(|e| !wanted(e)).count();
    let tried: Vec<std::result::Result<Option<Candidate>, ()>> = entries
        .into_par_iter()
        .filter(wanted)
        .map(|entry| {
            let (family, params) = (entry.family, entry.params.clone());
            match aligned(entry, described.clone(), &coarse, task, ordering) {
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

/// An entry's curve regenerated and aligned at `resolution` to the curve of spectrum
/// `spectrum` (at that resolution; `described` at the library's), and placed on the task:
/// ordered by its shape error, or for a sparse path by its fit to the task's points, not
/// to their spline.
fn aligned(
    entry: Entry,
    described: Arc<Spectrum>,
    spectrum: &Spectrum,
    task: &Normalized,
    resolution: Resolution,
) -> Option<Candidate> {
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
    let alignment = align(spectrum, &curve_spectrum(&c, samples).ok()?, &exact_shifts).ok()?;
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
        shape_error: alignment.error,
        order,
        mechanism,
    })
}

/// The chosen candidates aligned again at the library's own resolution (leaving out any
/// that no longer align or place), in their new order.
pub(super) fn realigned(
    task: &Normalized,
    chosen: Vec<&Candidate>,
    samples: usize,
) -> Vec<Candidate> {
    let full = Resolution {
        samples,
        trace: None,
    };
    let mut candidates: Vec<Candidate> = chosen
        .into_par_iter()
        .filter_map(|c| {
            aligned(
                c.entry.clone(),
                c.described.clone(),
                &c.described,
                task,
                full,
            )
        })
        .collect();
    candidates.sort_by(|a, b| a.order.total_cmp(&b.order));
    candidates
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

/// The best `wanted` distinct candidates (cognates count as one: they share their fixed
/// pivots), and the best of every family besides, so each stays in play.
pub(super) fn distinct_candidates<'a>(
    candidates: impl IntoIterator<Item = &'a Candidate>,
    wanted: usize,
) -> Vec<&'a Candidate> {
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
