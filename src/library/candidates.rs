//! A family's candidates described: the entries each generates with the index vectors of
//! all four descriptor kinds end to end, what a build stores and a yield count counts.

use rayon::prelude::*;

use crate::library::family::{Family, Generated};
use crate::library::index::dims;
use crate::numeric::fourier::Spectrum;
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions};
use crate::shape::signature::Signature;

/// Index vectors of all four kinds, end to end in [`DescriptorKind::ALL`] order.
pub const VECTOR_LEN: usize = dims(DescriptorKind::Position)
    + dims(DescriptorKind::CentroidDistance)
    + dims(DescriptorKind::Curvature)
    + dims(DescriptorKind::CumulativeAngle);

/// The index vectors of all four kinds for a curve, end to end (`None` if any is not finite).
pub fn index_vectors(
    generated: &Generated,
    options: &DescriptorOptions,
) -> Option<[f32; VECTOR_LEN]> {
    let samples = generated.curve.closed_samples(options.samples).ok()?;
    let mut out = [0f32; VECTOR_LEN];
    let mut at = 0;
    let signatures = Signature::all_uniform(
        &DescriptorKind::ALL.map(|k| k.descriptor().signature()),
        &samples,
    );
    for (kind, signature) in DescriptorKind::ALL.into_iter().zip(&signatures) {
        let spectrum = Spectrum::of(&signature.values);
        let v = Descriptor::from_spectrum(kind, &spectrum, options.harmonics).index_vector();
        for x in v {
            if !x.is_finite() {
                return None;
            }
            out[at] = x as f32;
            at += 1;
        }
    }
    Some(out)
}

/// Offsets of each kind's vector within [`index_vectors`]' output.
pub fn vector_range(kind: DescriptorKind) -> std::ops::Range<usize> {
    let start: usize = DescriptorKind::ALL
        .iter()
        .take_while(|k| **k != kind)
        .map(|k| dims(*k))
        .sum();
    start..start + dims(kind)
}

/// One generated entry with its index vectors.
pub(crate) struct Described {
    /// The family's parameters.
    pub(crate) params: Vec<f64>,
    /// The entry's class, if the family has classes.
    pub(crate) class: Option<&'static str>,
    /// The index vectors of all four kinds ([`index_vectors`]).
    pub(crate) vectors: [f32; VECTOR_LEN],
}

/// The entries a range of a family's candidates generate, described, in candidate order
/// (curves whose descriptors are not finite left out).
pub(crate) fn describe_candidates(
    family: &dyn Family,
    range: std::ops::Range<usize>,
    options: &DescriptorOptions,
) -> Vec<Described> {
    let chunk: Vec<Vec<Described>> = range
        .into_par_iter()
        .map(|i| {
            family
                .generate(i)
                .into_iter()
                .filter_map(|g| {
                    let vectors = index_vectors(&g, options)?;
                    Some(Described {
                        params: g.params,
                        class: g.class,
                        vectors,
                    })
                })
                .collect()
        })
        .collect();
    chunk.into_iter().flatten().collect()
}
