//! What a library holds ([`LibraryInfo`]) and its entries ([`Entry`]): the types every part
//! of the library shares.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::library::family::FamilyKind;
use crate::shape::curve::Curve;

/// A family as stored.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FamilyInfo {
    /// Stable name.
    pub name: String,
    /// Generator version.
    pub version: u32,
    /// Mechanism type realizing it.
    pub mechanism: String,
    /// Entries.
    pub entries: usize,
    /// Id of its first entry (entries are consecutive).
    pub first_entry: u32,
    /// Generator settings.
    pub settings: serde_json::Value,
}

/// A descriptor kind as indexed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DescriptorInfo {
    /// Stable name.
    pub name: String,
    /// Version.
    pub version: u32,
    /// Index-vector length.
    pub dims: usize,
}

/// What a library holds and how it was built.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LibraryInfo {
    /// The file.
    pub file: PathBuf,
    /// File size, bytes.
    pub bytes: u64,
    /// Format version.
    pub format_version: i64,
    /// kinatlas version that built it.
    pub kinatlas_version: String,
    /// All entries.
    pub entries: usize,
    /// Arc-length samples per curve.
    pub samples: usize,
    /// Harmonics per descriptor.
    pub harmonics: usize,
    /// Indexed descriptor kinds.
    pub descriptors: Vec<DescriptorInfo>,
    /// Families in entry order.
    pub families: Vec<FamilyInfo>,
    /// Build wall time, seconds.
    pub build_seconds: f64,
    /// The preset it was built from.
    pub preset: serde_json::Value,
    /// Whether `kinatlas verify` passed it and its content has not changed since (for a
    /// shard set, every shard); found by [`Atlas::check_verified`], which reads every byte,
    /// and `false` until it is called.
    ///
    /// [`Atlas::check_verified`]: crate::library::atlas::Atlas::check_verified
    pub verified: bool,
    /// A shard's place in its set; `None` for a whole library or a shard set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardPart>,
    /// A shard set's shard files, in shard order; empty for one file.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shards: Vec<PathBuf>,
}

/// A library entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Entry id (the k-d trees' item).
    pub id: u32,
    /// Its family.
    pub family: FamilyKind,
    /// Parameters regenerating its curve.
    pub params: Vec<f64>,
    /// Class within the family (a four-bar's Grashof class).
    pub class: Option<String>,
}

impl Entry {
    /// The entry's curve, regenerated.
    pub fn curve(&self) -> Result<Curve> {
        self.family.curve(&self.params)
    }
}

/// A shard's place in its set, as its `meta` records it (key `shard`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardPart {
    /// 1-based shard number.
    pub index: u32,
    /// Shards in the set.
    pub count: u32,
    /// First id held.
    pub first: u32,
    /// One past the last id held.
    pub end: u32,
    /// The preset's name.
    pub preset: String,
    /// [`preset_hash`](crate::library::shard::preset_hash) of the preset.
    pub preset_hash: String,
    /// The [`entry_checksum`](crate::library::store::entry_checksum) of the entry just
    /// before the range (id `first - 1`) as the build generated it: it must be the previous
    /// shard's `last`, which proves the shard's entries numbered as the whole library's
    /// (a shard built from a wrong yield table holds shifted entries). `None` from id 0.
    pub previous: Option<String>,
    /// The [`entry_checksum`](crate::library::store::entry_checksum) of its last entry
    /// (id `end - 1`), checked against that row on every open.
    pub last: String,
}
