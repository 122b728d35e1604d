//! What `kinatlas compare` answers: the measured comparison and, for a motion, its
//! descriptor maps.

use serde::Serialize;

use super::{compare, descriptor_maps, CompareOptions, CompareReport, DescriptorMap};
use crate::error::Result;
use crate::kinematics::motion::Motion;
use crate::library::atlas::Atlas;

/// Where and how finely a motion's descriptor maps are drawn (chapter 9.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapsOptions {
    /// Body region `[x0, y0, x1, y1]`, moving frame.
    pub region: [f64; 4],
    /// Grid points per side, 2 to 1000.
    pub grid: usize,
    /// Harmonics of the maps' descriptors (chapter 9.7: the three lowest).
    pub harmonics: usize,
}

/// A motion's descriptor maps with the options that drew them; serialized as the maps
/// alone.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct MotionMaps {
    /// Constraints by rows, descriptor kinds by columns ([`descriptor_maps`]).
    pub maps: Vec<DescriptorMap>,
    /// What drew them.
    #[serde(skip)]
    pub options: MapsOptions,
}

/// The comparison's document: the report's fields, and `maps` when a motion was given.
#[derive(Clone, Debug, Serialize)]
pub struct CompareDocument {
    /// The measurements.
    #[serde(flatten)]
    pub report: CompareReport,
    /// The motion's descriptor maps, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub maps: Option<MotionMaps>,
}

/// Runs the comparison ([`compare`]) and, given a motion, its descriptor maps.
pub fn compare_document(
    options: &CompareOptions,
    atlas: Option<&Atlas>,
    maps: Option<(&Motion, MapsOptions)>,
) -> Result<CompareDocument> {
    let report = compare(options, atlas)?;
    let maps = maps
        .map(|(motion, o)| {
            descriptor_maps(motion, o.region, o.grid, o.harmonics)
                .map(|maps| MotionMaps { maps, options: o })
        })
        .transpose()?;
    Ok(CompareDocument { report, maps })
}
