//! k-d trees over descriptor index vectors, one per descriptor kind (kiddo
//! `ImmutableKdTree`), kept as rkyv archives and queried in place, and the linear scan they
//! must agree with.
//!
//! A tree is built once, archived, and from then on only its archive is held: the bytes a
//! library stores are the bytes queries read, so opening a library decodes nothing. The
//! archive's structure is validated (rkyv's `bytecheck`) whenever bytes become a tree.
//!
//! Entries whose vectors are identical ("twins": a family's shapes that differ only in what the
//! descriptors normalize away) are held once, under the smallest id, with the other ids beside
//! the tree: a tie among them never costs a search.
//!
//! Tree dimensions are const generics, so each kind's vector length is fixed here by the
//! library's harmonic count [`INDEX_HARMONICS`].

use std::collections::hash_map::Entry;
use std::collections::{BTreeMap, HashMap};
use std::num::NonZero;

use kiddo::{ImmutableKdTree, SquaredEuclidean, DEFAULT_PARALLEL_CONSTRUCTION_THRESHOLD};
use rkyv::util::AlignedVec;

use crate::error::{Error, Result};
use crate::shape::descriptor::DescriptorKind;

/// Harmonics of every indexed descriptor (position: `n = ±1..±5`, 10 values; centroid
/// distance and curvature: `n = 0..5`, 6; cumulative angle: `n = 1..5`, 5).
pub const INDEX_HARMONICS: usize = 5;

/// The index-vector length of a kind at [`INDEX_HARMONICS`].
pub const fn dims(kind: DescriptorKind) -> usize {
    match kind {
        DescriptorKind::Position => 2 * INDEX_HARMONICS,
        DescriptorKind::CentroidDistance | DescriptorKind::Curvature => INDEX_HARMONICS + 1,
        DescriptorKind::CumulativeAngle => INDEX_HARMONICS,
    }
}

const POSITION: usize = dims(DescriptorKind::Position);
const CENTROID: usize = dims(DescriptorKind::CentroidDistance);
const CURVATURE: usize = dims(DescriptorKind::Curvature);
const ANGLE: usize = dims(DescriptorKind::CumulativeAngle);

/// Alignment of an archive in memory: kiddo's stems and leaf arenas are cache-line aligned.
const ALIGN: usize = 128;

type Tree<const K: usize> = ImmutableKdTree<f32, K>;

/// What an archive holds: the tree over each distinct vector, its item the smallest id of
/// the entries sharing it, and those entries' other ids.
#[derive(rkyv::Archive, rkyv::Serialize)]
struct Indexed<const K: usize> {
    tree: Tree<K>,
    /// Items with twins, ascending.
    heads: Vec<u32>,
    /// The twins of `heads[i]` are `twins[starts[i]..starts[i + 1]]`, ascending.
    starts: Vec<u32>,
    twins: Vec<u32>,
}

type Archived<const K: usize> = ArchivedIndexed<K>;

/// A library entry found near a query, with its Euclidean index-vector distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Entry id.
    pub entry: u32,
    /// Euclidean distance between index vectors.
    pub distance: f32,
}

/// One descriptor kind's k-d tree: a validated rkyv archive, queried in place.
pub struct KdIndex {
    kind: DescriptorKind,
    archive: AlignedVec<ALIGN>,
    len: usize,
}

/// Calls `$body` with `$tree` bound to the archived tree of `$index`'s kind.
macro_rules! with_tree {
    ($index:expr, |$tree:ident| $body:expr) => {
        match $index.kind {
            DescriptorKind::Position => {
                let $tree = $index.archived::<POSITION>();
                $body
            }
            DescriptorKind::CentroidDistance => {
                let $tree = $index.archived::<CENTROID>();
                $body
            }
            DescriptorKind::Curvature => {
                let $tree = $index.archived::<CURVATURE>();
                $body
            }
            DescriptorKind::CumulativeAngle => {
                let $tree = $index.archived::<ANGLE>();
                $body
            }
        }
    };
}

fn archive<const K: usize>(flat: &[f32]) -> Result<AlignedVec<ALIGN>> {
    // Group identical vectors (bit for bit) under their first id.
    let mut first: HashMap<[u32; K], u32> = HashMap::with_capacity(flat.len() / K);
    let mut entries: Vec<(u32, [f32; K])> = Vec::with_capacity(flat.len() / K);
    let mut twins: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for (id, c) in flat.chunks_exact(K).enumerate() {
        let id = u32::try_from(id)
            .map_err(|_| Error::InvalidOption("a k-d tree holds at most 2^32 entries".into()))?;
        let point: [f32; K] = std::array::from_fn(|i| c[i]);
        match first.entry(point.map(f32::to_bits)) {
            Entry::Occupied(head) => twins.entry(*head.get()).or_default().push(id),
            Entry::Vacant(slot) => {
                slot.insert(id);
                entries.push((id, point));
            }
        }
    }
    let tree = Tree::<K>::builder()
        .with_parallel_construction_threshold(DEFAULT_PARALLEL_CONSTRUCTION_THRESHOLD)
        .build_from_entries(&entries)
        .map_err(|e| Error::InvalidOption(format!("cannot build a k-d tree: {e:?}")))?;
    let mut indexed = Indexed {
        tree,
        heads: Vec::with_capacity(twins.len()),
        starts: vec![0],
        twins: Vec::new(),
    };
    for (head, ids) in twins {
        indexed.heads.push(head);
        indexed.twins.extend(ids);
        indexed.starts.push(indexed.twins.len() as u32);
    }
    rkyv::api::high::to_bytes_in::<_, rkyv::rancor::Error>(&indexed, AlignedVec::<ALIGN>::new())
        .map_err(|e| Error::InvalidOption(format!("cannot archive a k-d tree: {e}")))
}

/// The number of entries of a valid archive of a `K`-dimensional tree: its structure checked
/// by rkyv, its twin table by hand (heads ascending, each twin after its head).
fn validate<const K: usize>(bytes: &[u8]) -> Result<usize> {
    let bad = |detail: String| {
        Error::Degenerate(format!("the k-d tree is not a valid archive: {detail}"))
    };
    let indexed =
        rkyv::access::<Archived<K>, rkyv::rancor::Error>(bytes).map_err(|e| bad(e.to_string()))?;
    let (heads, starts, twins) = (&indexed.heads, &indexed.starts, &indexed.twins);
    let starts_ok = starts.len() == heads.len() + 1
        && starts.first().map(|s| s.to_native()) == Some(0)
        && starts.last().map(|s| s.to_native() as usize) == Some(twins.len())
        && starts.windows(2).all(|w| w[0] < w[1]);
    let heads_ok = heads.windows(2).all(|w| w[0] < w[1]);
    let twins_ok = heads.iter().enumerate().all(|(i, head)| {
        let group = &twins[starts[i].to_native() as usize..starts[i + 1].to_native() as usize];
        group.first().is_some_and(|t| *t > *head) && group.windows(2).all(|w| w[0] < w[1])
    });
    if !(starts_ok && heads_ok && twins_ok) {
        return Err(bad("its twin table is inconsistent".into()));
    }
    Ok(indexed.tree.size() + twins.len())
}

/// The `k` nearest distinct vectors within squared distance `r2` (inclusive) of `q`.
fn nearest_in<const K: usize>(
    tree: &Archived<K>,
    q: &[f32],
    k: NonZero<usize>,
    r2: f32,
) -> Vec<Neighbour> {
    let point: [f32; K] = std::array::from_fn(|i| q[i]);
    tree.tree
        .query(&point)
        .nearest_n::<SquaredEuclidean<f32>>(k)
        .within(r2)
        .execute()
        .into_iter()
        .map(|r| Neighbour {
            entry: r.item,
            distance: r.distance.sqrt(),
        })
        .collect()
}

/// The distance from `q` to the nearest vector of the leaf it falls in (one descent, no
/// backtracking): an entry's distance, so at least the nearest one's.
fn probe_in<const K: usize>(tree: &Archived<K>, q: &[f32]) -> f32 {
    let point: [f32; K] = std::array::from_fn(|i| q[i]);
    tree.tree
        .query(&point)
        .nearest_one::<SquaredEuclidean<f32>>()
        .approx()
        .execute()
        .distance
        .sqrt()
}

/// The twins of `head` (ascending), none if it has none.
fn twins_of<const K: usize>(tree: &Archived<K>, head: u32) -> impl Iterator<Item = u32> + '_ {
    let range = match tree.heads.binary_search_by(|h| h.to_native().cmp(&head)) {
        Ok(i) => tree.starts[i].to_native() as usize..tree.starts[i + 1].to_native() as usize,
        Err(_) => 0..0,
    };
    tree.twins[range].iter().map(|t| t.to_native())
}

/// The number of distinct vectors.
fn distinct<const K: usize>(tree: &Archived<K>) -> usize {
    tree.tree.size()
}

/// Every `(entry, vector)` of a tree, twins included.
fn points_of<const K: usize>(tree: &Archived<K>) -> Vec<(u32, Vec<f32>)> {
    let mut out = Vec::new();
    for (item, p) in tree.tree.iter() {
        out.extend(
            std::iter::once(item)
                .chain(twins_of(tree, item))
                .map(|id| (id, p.to_vec())),
        );
    }
    out
}

impl KdIndex {
    /// Builds the tree of `kind` over `vectors`, laid end to end (entry `i` at
    /// `i * dims(kind)`); entry ids are positions.
    pub fn build(kind: DescriptorKind, vectors: &[f32]) -> Result<KdIndex> {
        check_len(kind, vectors.len())?;
        let archive = match kind {
            DescriptorKind::Position => archive::<POSITION>(vectors)?,
            DescriptorKind::CentroidDistance => archive::<CENTROID>(vectors)?,
            DescriptorKind::Curvature => archive::<CURVATURE>(vectors)?,
            DescriptorKind::CumulativeAngle => archive::<ANGLE>(vectors)?,
        };
        Ok(KdIndex {
            kind,
            archive,
            len: vectors.len() / dims(kind),
        })
    }

    /// A tree from its archive ([`KdIndex::as_bytes`]), validated; `fill` writes the
    /// archive's `len` bytes into the aligned buffer it is given (a copy from a file or a
    /// slice).
    pub fn from_archive(
        kind: DescriptorKind,
        len: usize,
        fill: impl FnOnce(&mut [u8]) -> Result<()>,
    ) -> Result<KdIndex> {
        let mut archive = AlignedVec::<ALIGN>::with_capacity(len);
        archive.resize(len, 0);
        fill(&mut archive)?;
        let len = match kind {
            DescriptorKind::Position => validate::<POSITION>(&archive)?,
            DescriptorKind::CentroidDistance => validate::<CENTROID>(&archive)?,
            DescriptorKind::Curvature => validate::<CURVATURE>(&archive)?,
            DescriptorKind::CumulativeAngle => validate::<ANGLE>(&archive)?,
        };
        Ok(KdIndex { kind, archive, len })
    }

    /// A tree back from the bytes of [`KdIndex::as_bytes`].
    pub fn from_bytes(kind: DescriptorKind, bytes: &[u8]) -> Result<KdIndex> {
        Self::from_archive(kind, bytes.len(), |buffer| {
            buffer.copy_from_slice(bytes);
            Ok(())
        })
    }

    /// The archive, as a library stores it.
    pub fn as_bytes(&self) -> &[u8] {
        &self.archive
    }

    fn archived<const K: usize>(&self) -> &Archived<K> {
        // SAFETY: `archive` was validated as an `Archived<K>` of this kind's `K` when the
        // index was made (`from_archive`) or written by rkyv itself (`build`), and is
        // never modified afterwards.
        unsafe { rkyv::access_unchecked::<Archived<K>>(&self.archive) }
    }

    /// The kind indexed.
    pub fn kind(&self) -> DescriptorKind {
        self.kind
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the tree is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k` entries nearest to `query` (an index vector of this kind): exactly the first
    /// `k` by `(distance, id)`, in that order, so that ties are broken the same way whatever
    /// tree holds the entries. (The tree alone may return any of several entries tied at the
    /// `k`-th distance: it is asked for more until the one after the `k`-th is farther.)
    pub fn nearest(&self, query: &[f32], k: usize) -> Result<Vec<Neighbour>> {
        self.nearest_within(query, k, f32::INFINITY)
    }

    /// The distance from `query` to some entry near it, found by one descent of the tree:
    /// at least the nearest entry's distance, infinite for an empty tree. A cheap guess
    /// of how far the nearest entries are.
    pub fn probe(&self, query: &[f32]) -> Result<f32> {
        self.check_query(query)?;
        if self.is_empty() {
            return Ok(f32::INFINITY);
        }
        Ok(with_tree!(self, |tree| probe_in(tree, query)))
    }

    fn check_query(&self, query: &[f32]) -> Result<()> {
        if query.len() == dims(self.kind) {
            return Ok(());
        }
        Err(Error::InvalidOption(format!(
            "a {} query has {} values; got {}",
            self.kind,
            dims(self.kind),
            query.len()
        )))
    }

    /// [`KdIndex::nearest`] among the entries within `radius` of `query` only: the first
    /// `k` of them by `(distance, id)`, fewer if fewer are that near. The bound is widened
    /// by a few units in the last place, so an entry at exactly `radius` is never lost to
    /// rounding.
    pub fn nearest_within(&self, query: &[f32], k: usize, radius: f32) -> Result<Vec<Neighbour>> {
        self.check_query(query)?;
        let k = k.min(self.len);
        // No entry is within a negative or undefined radius.
        if k == 0 || radius.is_nan() || radius < 0.0 {
            return Ok(Vec::new());
        }
        let r2 = if radius.is_finite() {
            (radius * radius * (1.0 + 1e-5)).max(f32::MIN_POSITIVE)
        } else {
            f32::INFINITY
        };
        // Distinct vectors asked of the tree; each brings its twins at the same distance.
        let groups = with_tree!(self, |tree| distinct(tree));
        let mut ask = k;
        loop {
            ask = (ask + 1).min(groups);
            let Some(n) = NonZero::new(ask) else {
                return Ok(Vec::new());
            };
            let heads = with_tree!(self, |tree| nearest_in(tree, query, n, r2));
            let farthest = heads
                .iter()
                .map(|h| h.distance)
                .fold(f32::NEG_INFINITY, f32::max);
            let mut found: Vec<Neighbour> = heads
                .iter()
                .flat_map(|h| {
                    let twins =
                        with_tree!(self, |tree| twins_of(tree, h.entry).collect::<Vec<_>>());
                    std::iter::once(h.entry)
                        .chain(twins)
                        .map(|entry| Neighbour {
                            entry,
                            distance: h.distance,
                        })
                })
                .collect();
            found.sort_unstable_by(|a, b| {
                a.distance
                    .total_cmp(&b.distance)
                    .then(a.entry.cmp(&b.entry))
            });
            // Every vector not returned is at least `farthest` away (or beyond the radius,
            // when fewer came back than asked): the first k are settled once the k-th is
            // nearer than that.
            let settled = ask == groups
                || heads.len() < ask
                || found.len() < k
                || found[k - 1].distance.total_cmp(&farthest).is_lt();
            if settled {
                found.truncate(k);
                return Ok(found);
            }
            ask = ask.saturating_mul(2);
        }
    }

    /// Every vector the tree holds, end to end in entry order (entries `0..len`).
    /// [`Error::Degenerate`] if the tree's items are not exactly those entries.
    pub fn vectors(&self) -> Result<Vec<f32>> {
        let d = dims(self.kind);
        let mut out = vec![f32::NAN; self.len * d];
        let mut seen = vec![false; self.len];
        for (item, v) in with_tree!(self, |tree| points_of(tree)) {
            let i = item as usize;
            if seen.get(i) != Some(&false) {
                return Err(Error::Degenerate(format!(
                    "the {} tree holds entry {item} twice or beyond its {} entries",
                    self.kind, self.len
                )));
            }
            seen[i] = true;
            out[i * d..(i + 1) * d].copy_from_slice(&v);
        }
        Ok(out)
    }
}

fn check_len(kind: DescriptorKind, len: usize) -> Result<()> {
    let d = dims(kind);
    if len.is_multiple_of(d) {
        Ok(())
    } else {
        Err(Error::InvalidOption(format!(
            "{kind} vectors have {d} values; got {len} values"
        )))
    }
}

/// The slow oracle: the `k` nearest vectors by a full scan, nearest first (ties by id).
pub fn linear_scan(
    kind: DescriptorKind,
    vectors: &[f32],
    query: &[f32],
    k: usize,
) -> Vec<Neighbour> {
    let d = dims(kind);
    let before = |a: &Neighbour, b: &Neighbour| {
        a.distance
            .total_cmp(&b.distance)
            .then(a.entry.cmp(&b.entry))
            .is_lt()
    };
    // The k best so far, nearest first.
    let mut best: Vec<Neighbour> = Vec::with_capacity(k + 1);
    for (i, v) in vectors.chunks_exact(d).enumerate() {
        let n = Neighbour {
            entry: i as u32,
            distance: v
                .iter()
                .zip(query)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f32>()
                .sqrt(),
        };
        if k == 0 || (best.len() == k && !before(&n, &best[k - 1])) {
            continue;
        }
        let at = best.partition_point(|b| before(b, &n));
        best.insert(at, n);
        best.truncate(k);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vectors(kind: DescriptorKind, n: usize) -> Vec<f32> {
        // A deterministic scatter (splitmix-style hash) in the unit cube.
        (0..n * dims(kind))
            .map(|i| {
                let mut z = (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
                z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
            })
            .collect()
    }

    #[test]
    fn tree_equals_linear_scan_and_survives_serialization() {
        for kind in DescriptorKind::ALL {
            let v = vectors(kind, 3000);
            let index = KdIndex::build(kind, &v).unwrap();
            let back = KdIndex::from_bytes(kind, index.as_bytes()).unwrap();
            assert_eq!(back.vectors().unwrap(), v);
            assert_eq!(back.len(), 3000);
            for q in 0..20 {
                let query = &vectors(kind, 3020)[(3000 + q) * dims(kind)..(3001 + q) * dims(kind)];
                for k in [1, 7, 40] {
                    let fast = back.nearest(query, k).unwrap();
                    let slow = linear_scan(kind, &v, query, k);
                    assert_eq!(fast.len(), k);
                    for (f, s) in fast.iter().zip(&slow) {
                        assert!((f.distance - s.distance).abs() <= 1e-6 * s.distance.max(1.0));
                    }
                    let (mut a, mut b): (Vec<u32>, Vec<u32>) = (
                        fast.iter().map(|n| n.entry).collect(),
                        slow.iter().map(|n| n.entry).collect(),
                    );
                    a.sort_unstable();
                    b.sort_unstable();
                    assert_eq!(a, b, "{kind} k={k}");
                }
            }
        }
    }

    #[test]
    fn twins_are_held_once_and_ranked_by_id_as_the_scan_ranks_them() {
        // 1200 entries over 21 distinct vectors: half of them share the first.
        let kind = DescriptorKind::CentroidDistance;
        let d = dims(kind);
        let shapes = vectors(kind, 40);
        let mut v = Vec::new();
        for i in 0..1200usize {
            let pick = (i * 7919 + i * i) % 40;
            let pick = if pick < 20 { 0 } else { pick };
            v.extend_from_slice(&shapes[pick * d..(pick + 1) * d]);
        }
        let index =
            KdIndex::from_bytes(kind, KdIndex::build(kind, &v).unwrap().as_bytes()).unwrap();
        assert_eq!(index.len(), 1200);
        assert!(with_tree!(index, |tree| distinct(tree)) <= 21);
        assert_eq!(index.vectors().unwrap(), v);
        let queries = vectors(kind, 50);
        for q in queries.chunks_exact(d).chain(shapes.chunks_exact(d)) {
            for k in [1, 5, 59, 61, 300, 1200, 5000] {
                let fast = index.nearest(q, k).unwrap();
                let slow = linear_scan(kind, &v, q, k);
                let ids = |n: &[Neighbour]| n.iter().map(|n| n.entry).collect::<Vec<_>>();
                assert_eq!(ids(&fast), ids(&slow), "k={k}");
            }
        }
    }

    #[test]
    fn a_radius_keeps_the_first_k_of_the_entries_that_near() {
        let kind = DescriptorKind::CumulativeAngle;
        let d = dims(kind);
        let v = vectors(kind, 2000);
        let index = KdIndex::build(kind, &v).unwrap();
        let queries = vectors(kind, 2030);
        for q in queries[2000 * d..].chunks_exact(d) {
            let all = linear_scan(kind, &v, q, 2000);
            for (within, k) in [(0, 10), (4, 10), (30, 10), (1999, 3)] {
                let r = all[within].distance;
                let near = index.nearest_within(q, k, r).unwrap();
                let expected: Vec<u32> = all
                    .iter()
                    .filter(|n| n.distance <= r * (1.0 + 1e-5))
                    .take(k)
                    .map(|n| n.entry)
                    .collect();
                let got: Vec<u32> = near.iter().map(|n| n.entry).collect();
                assert_eq!(got, expected, "within {within}, k {k}");
            }
        }
        assert!(index
            .nearest_within(&queries[..d], 5, -1.0)
            .unwrap()
            .is_empty());
    }

    #[test]
    fn wrong_lengths_and_garbage_bytes_are_errors() {
        assert!(KdIndex::build(DescriptorKind::Position, &[0.0; 7]).is_err());
        let index = KdIndex::build(
            DescriptorKind::CumulativeAngle,
            &vectors(DescriptorKind::CumulativeAngle, 10),
        )
        .unwrap();
        assert!(index.nearest(&[0.0; 4], 3).is_err());
        let bytes = index.as_bytes();
        for damaged in [&bytes[..bytes.len() / 2], &bytes[..0]] {
            assert!(KdIndex::from_bytes(DescriptorKind::CumulativeAngle, damaged).is_err());
        }
        let mut garbage = bytes.to_vec();
        garbage.iter_mut().rev().take(64).for_each(|b| *b = 0xff);
        assert!(KdIndex::from_bytes(DescriptorKind::CumulativeAngle, &garbage).is_err());
    }
}
