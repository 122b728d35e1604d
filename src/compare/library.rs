//! Retrieval of the benchmark through a library's k-d trees ([`super::compare`] with a library).

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::{fraction, kind_name, median, parameter_error, Case, TOP};
use crate::error::Result;
use crate::library::atlas::Atlas;
use crate::library::family::FamilyKind;
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

/// Retrieval through a library's k-d trees for one descriptor kind.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LibraryKindReport {
    /// Descriptor kind.
    #[serde(serialize_with = "kind_name")]
    pub descriptor: DescriptorKind,
    /// Fraction whose nearest library entry is of the true family.
    pub top1: f64,
    /// Mean over true families of their top-1 accuracy ([`super::balanced_accuracy`]).
    pub balanced_accuracy: f64,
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
        atlas.load(kind)?;
        let outcomes: Vec<Option<LibraryOutcome>> = cases
            .par_iter()
            .map(|case| -> Result<Option<LibraryOutcome>> {
                crate::cancel::check()?;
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
        let balanced_accuracy = super::balanced_accuracy(&top1_by_family);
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
            balanced_accuracy,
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
