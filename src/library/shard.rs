//! Sharded libraries: a preset split into `N` shards holding contiguous ranges of the whole
//! library's entry ids, and the [`Shard`] seam through which an [`Atlas`] reaches each part.
//!
//! Shard `I` of `N` holds the ids `[first, end)` of the unsharded library, with the same
//! parameters, descriptors and ids, and its own trees over just those entries (the whole
//! part's and each simple family's part). Its place in the set is stored in its `meta`
//! ([`ShardPart`]); a [`shard_set`](crate::library::shard_set) manifest lists the files.
//!
//! k-NN answers are made exact and order-independent by ranking neighbours by `(distance,
//! id)`: every shard answers its own first `k` in that order, and the merge of all the
//! shards' lists, cut to `k`, is the whole library's first `k`.
//!
//! [`Atlas`]: crate::library::atlas::Atlas

use crate::error::{Error, Result};
use crate::library::index::Neighbour;
pub use crate::library::info::ShardPart;
use crate::library::info::{Entry, LibraryInfo};
use crate::library::preset::Preset;
use crate::shape::descriptor::DescriptorKind;

/// The most shards a library is split into.
pub const MAX_SHARDS: u32 = 4096;

/// One part of a library: its entries, their trees and their build information.
///
/// Ids are global (the unsharded library's). Implemented by the library file
/// ([`LibraryFile`](crate::library::file::LibraryFile)); an implementation reached over a
/// network answers the same calls. Every k-NN answer is ranked by `(distance, id)` and is
/// exactly the first `k` of the part in that order, so that merging parts is exact.
pub trait Shard: Send + Sync {
    /// What the part holds: build parameters, descriptors, families with the part's share
    /// of each (`first_entry` global, `entries` in this part), and [`LibraryInfo::shard`],
    /// its place in a set (`None` for a whole library).
    fn info(&self) -> &LibraryInfo;

    /// Loads the trees of `kind` now (otherwise each loads on first use); how many.
    fn load(&self, kind: DescriptorKind) -> Result<usize>;

    /// The part's `k` entries nearest to `query` (an index vector of `kind`) over all its
    /// entries, by `(distance, id)`.
    fn nearest(&self, kind: DescriptorKind, query: &[f32], k: usize) -> Result<Vec<Neighbour>>;

    /// The part's `k` entries of family `family` nearest to `query`, by `(distance, id)`,
    /// from the family's own tree; empty when the part holds none of the family or the
    /// family has no tree of its own ([`store::own_tree`](crate::library::store::own_tree)).
    fn family_nearest(
        &self,
        kind: DescriptorKind,
        family: &str,
        query: &[f32],
        k: usize,
    ) -> Result<Vec<Neighbour>>;

    /// [`Shard::nearest`] for each of `queries`, answered in one call (one round trip for
    /// a part reached over a network).
    fn nearest_many(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        queries.iter().map(|q| self.nearest(kind, q, k)).collect()
    }

    /// [`Shard::nearest_many`] with query `i` searched within `radius[i]` of it only: the
    /// part's first `k` by `(distance, id)` of its entries that near (the bound another
    /// part's answer gives, so that a part whose nearest are all farther answers at once).
    fn nearest_many_within(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
        radius: &[f32],
    ) -> Result<Vec<Vec<Neighbour>>> {
        Ok(within_radius(self.nearest_many(kind, queries, k)?, radius))
    }

    /// For each of `queries`, the distance to some entry near it, found cheaply (one
    /// descent of the tree): at least the nearest entry's distance, infinite when not
    /// known. Only a guess of which queries are near entries, never part of an answer.
    fn probe_many(&self, kind: DescriptorKind, queries: &[Vec<f32>]) -> Result<Vec<f32>> {
        let _ = kind;
        Ok(vec![f32::INFINITY; queries.len()])
    }

    /// [`Shard::family_nearest`] for each of `queries`, answered in one call.
    fn family_nearest_many(
        &self,
        kind: DescriptorKind,
        family: &str,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        queries
            .iter()
            .map(|q| self.family_nearest(kind, family, q, k))
            .collect()
    }

    /// The entries `ids`, in the order given; an error for an id the part does not hold.
    fn entries(&self, ids: &[u32]) -> Result<Vec<Entry>>;

    /// Every `kind` index vector of the part, end to end in id order from its first entry
    /// (for verification and tests).
    fn vectors(&self, kind: DescriptorKind) -> Result<Vec<f32>>;

    /// The `kind` index vectors of each family part with its own tree, with the part's
    /// first (global) id, end to end in id order (for verification and tests).
    fn family_vectors(&self, kind: DescriptorKind) -> Result<Vec<(u32, Vec<f32>)>>;
}

/// Each list of `lists` cut to its neighbours within `radius[i]` (inclusive).
pub fn within_radius(mut lists: Vec<Vec<Neighbour>>, radius: &[f32]) -> Vec<Vec<Neighbour>> {
    for (list, r) in lists.iter_mut().zip(radius) {
        list.retain(|n| n.distance <= *r);
    }
    lists
}

/// Which shard of how many: `I/N`, `1 <= I <= N <= MAX_SHARDS`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardSpec {
    /// 1-based shard number.
    pub index: u32,
    /// Shards in the set.
    pub count: u32,
}

impl ShardSpec {
    /// A checked spec.
    pub fn new(index: u32, count: u32) -> Result<ShardSpec> {
        if count == 0 || count > MAX_SHARDS {
            return Err(Error::InvalidOption(format!(
                "a shard set has 1 to {MAX_SHARDS} shards; got {count}"
            )));
        }
        if index == 0 || index > count {
            return Err(Error::InvalidOption(format!(
                "shard {index} of {count}: the shard number is 1 to {count}"
            )));
        }
        Ok(ShardSpec { index, count })
    }

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<ShardSpec> {
        let bad = || {
            Error::option(
                "shard",
                format!(
                    "must be I/N, shard I of N (e.g. 2/4), got `{}`",
                    crate::error::echo(text)
                ),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let number = |s: &str| s.trim().parse::<u32>().map_err(|_| bad());
        ShardSpec::new(number(i)?, number(n)?)
    }

    /// The ids this shard takes of a library expected to hold `estimate` entries: an even
    /// split of `0..estimate`, the last shard taking every id from its start on (so that
    /// the shards cover the library whatever its final count).
    pub fn range(&self, estimate: u64) -> (u32, Option<u32>) {
        let n = u64::from(self.count);
        let at = |i: u64| (estimate.saturating_mul(i) / n).min(u64::from(u32::MAX)) as u32;
        let first = at(u64::from(self.index) - 1);
        let end = (self.index < self.count).then(|| at(u64::from(self.index)));
        (first, end)
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A short hash of a preset's every setting (CRC-32 of its JSON form, hex): shards of one
/// set share it.
pub fn preset_hash(preset: &Preset) -> String {
    let json = serde_json::to_string(preset).unwrap_or_default();
    format!("{:08x}", crc32fast::hash(json.as_bytes()))
}

/// The order of neighbours: by distance, then by id.
pub fn by_distance_then_id(a: &Neighbour, b: &Neighbour) -> std::cmp::Ordering {
    a.distance
        .total_cmp(&b.distance)
        .then(a.entry.cmp(&b.entry))
}

/// The first `k` by `(distance, id)` of several parts' answers.
pub fn merge_nearest(lists: Vec<Vec<Neighbour>>, k: usize) -> Vec<Neighbour> {
    let mut all: Vec<Neighbour> = lists.into_iter().flatten().collect();
    all.sort_unstable_by(by_distance_then_id);
    all.truncate(k);
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_refuse_bad_values() {
        assert_eq!(
            ShardSpec::parse("2/4").unwrap(),
            ShardSpec { index: 2, count: 4 }
        );
        for bad in [
            "0/4", "5/4", "1/0", "4", "a/b", "-1/4", "1/4097", "", "1/2/3",
        ] {
            let err = ShardSpec::parse(bad).err().map(|e| e.to_string());
            assert!(
                err.as_deref().is_some_and(|e| e.contains("shard")),
                "{bad}: {err:?}"
            );
        }
    }

    #[test]
    fn ranges_are_disjoint_and_cover_every_id() {
        for (estimate, n) in [(26_071u64, 4u32), (10, 3), (7, 7), (1_000_000, 13)] {
            let mut next = 0;
            for i in 1..=n {
                let (first, end) = ShardSpec::new(i, n).unwrap().range(estimate);
                assert_eq!(first, next, "{estimate} {i}/{n}");
                match end {
                    Some(end) => {
                        assert!(end >= first);
                        next = end;
                    }
                    None => assert_eq!(i, n),
                }
            }
        }
    }

    #[test]
    fn merging_ranks_by_distance_then_id() {
        let n = |entry, distance| Neighbour { entry, distance };
        let merged = merge_nearest(
            vec![
                vec![n(7, 0.5), n(9, 1.0)],
                vec![n(3, 0.5), n(4, 2.0)],
                vec![],
            ],
            3,
        );
        assert_eq!(merged, vec![n(3, 0.5), n(7, 0.5), n(9, 1.0)]);
    }
}
