//! k-d trees over descriptor index vectors, one per descriptor kind (kiddo
//! `ImmutableKdTree`, serialized with bincode), and the linear scan they must agree with.
//!
//! Tree dimensions are const generics, so each kind's vector length is fixed here by the
//! library's harmonic count [`INDEX_HARMONICS`].

use std::num::NonZero;

use kiddo::{ImmutableKdTree, SquaredEuclidean};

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

type Tree<const K: usize> = ImmutableKdTree<f32, K>;

/// A library entry found near a query, with its Euclidean index-vector distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Entry id.
    pub entry: u32,
    /// Euclidean distance between index vectors.
    pub distance: f32,
}

/// One descriptor kind's k-d tree.
pub enum KdIndex {
    /// Position descriptors.
    Position(Tree<POSITION>),
    /// Centroid-distance descriptors.
    CentroidDistance(Tree<CENTROID>),
    /// Curvature descriptors.
    Curvature(Tree<CURVATURE>),
    /// Cumulative-angle descriptors.
    CumulativeAngle(Tree<ANGLE>),
}

fn arrays<const K: usize>(flat: &[f32]) -> Vec<[f32; K]> {
    flat.chunks_exact(K)
        .map(|c| {
            let mut a = [0.0; K];
            a.copy_from_slice(c);
            a
        })
        .collect()
}

fn tree<const K: usize>(flat: &[f32]) -> Result<Tree<K>> {
    Tree::<K>::new_from_slice_parallel(&arrays::<K>(flat))
        .map_err(|e| Error::InvalidOption(format!("cannot build a k-d tree: {e:?}")))
}

fn query<const K: usize>(tree: &Tree<K>, q: &[f32], k: NonZero<usize>) -> Vec<Neighbour> {
    let mut point = [0.0; K];
    point.copy_from_slice(q);
    tree.query(&point)
        .nearest_n::<SquaredEuclidean<f32>>(k)
        .execute()
        .into_iter()
        .map(|r| Neighbour {
            entry: r.item,
            distance: r.distance.sqrt(),
        })
        .collect()
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

impl KdIndex {
    /// Builds the tree of `kind` over `vectors`, laid end to end (entry `i` at
    /// `i * dims(kind)`); entry ids are positions.
    pub fn build(kind: DescriptorKind, vectors: &[f32]) -> Result<KdIndex> {
        check_len(kind, vectors.len())?;
        Ok(match kind {
            DescriptorKind::Position => KdIndex::Position(tree(vectors)?),
            DescriptorKind::CentroidDistance => KdIndex::CentroidDistance(tree(vectors)?),
            DescriptorKind::Curvature => KdIndex::Curvature(tree(vectors)?),
            DescriptorKind::CumulativeAngle => KdIndex::CumulativeAngle(tree(vectors)?),
        })
    }

    /// The kind indexed.
    pub fn kind(&self) -> DescriptorKind {
        match self {
            KdIndex::Position(_) => DescriptorKind::Position,
            KdIndex::CentroidDistance(_) => DescriptorKind::CentroidDistance,
            KdIndex::Curvature(_) => DescriptorKind::Curvature,
            KdIndex::CumulativeAngle(_) => DescriptorKind::CumulativeAngle,
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        match self {
            KdIndex::Position(t) => t.size(),
            KdIndex::CentroidDistance(t) => t.size(),
            KdIndex::Curvature(t) => t.size(),
            KdIndex::CumulativeAngle(t) => t.size(),
        }
    }

    /// Whether the tree is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `k` entries nearest to `query` (an index vector of this kind), nearest first.
    pub fn nearest(&self, query: &[f32], k: usize) -> Result<Vec<Neighbour>> {
        check_len(self.kind(), query.len())?;
        let Some(k) = NonZero::new(k.min(self.len())) else {
            return Ok(Vec::new());
        };
        Ok(match self {
            KdIndex::Position(t) => self::query(t, query, k),
            KdIndex::CentroidDistance(t) => self::query(t, query, k),
            KdIndex::Curvature(t) => self::query(t, query, k),
            KdIndex::CumulativeAngle(t) => self::query(t, query, k),
        })
    }

    /// The tree serialized (bincode, standard configuration).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let encoded = match self {
            KdIndex::Position(t) => bincode::serde::encode_to_vec(t, config()),
            KdIndex::CentroidDistance(t) => bincode::serde::encode_to_vec(t, config()),
            KdIndex::Curvature(t) => bincode::serde::encode_to_vec(t, config()),
            KdIndex::CumulativeAngle(t) => bincode::serde::encode_to_vec(t, config()),
        };
        encoded.map_err(|e| Error::InvalidOption(format!("cannot serialize a k-d tree: {e}")))
    }

    /// A tree back from [`KdIndex::to_bytes`].
    pub fn from_bytes(kind: DescriptorKind, bytes: &[u8]) -> Result<KdIndex> {
        fn decode<const K: usize>(bytes: &[u8]) -> Result<Tree<K>> {
            let (tree, used) = bincode::serde::decode_from_slice(bytes, config())
                .map_err(|e| Error::Degenerate(format!("the k-d tree does not decode: {e}")))?;
            if used != bytes.len() {
                return Err(Error::Degenerate(format!(
                    "the k-d tree has {} trailing bytes",
                    bytes.len() - used
                )));
            }
            Ok(tree)
        }
        Ok(match kind {
            DescriptorKind::Position => KdIndex::Position(decode(bytes)?),
            DescriptorKind::CentroidDistance => KdIndex::CentroidDistance(decode(bytes)?),
            DescriptorKind::Curvature => KdIndex::Curvature(decode(bytes)?),
            DescriptorKind::CumulativeAngle => KdIndex::CumulativeAngle(decode(bytes)?),
        })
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
            let back = KdIndex::from_bytes(kind, &index.to_bytes().unwrap()).unwrap();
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
    fn wrong_lengths_and_garbage_bytes_are_errors() {
        assert!(KdIndex::build(DescriptorKind::Position, &[0.0; 7]).is_err());
        let index = KdIndex::build(
            DescriptorKind::CumulativeAngle,
            &vectors(DescriptorKind::CumulativeAngle, 10),
        )
        .unwrap();
        assert!(index.nearest(&[0.0; 4], 3).is_err());
        let bytes = index.to_bytes().unwrap();
        assert!(
            KdIndex::from_bytes(DescriptorKind::CumulativeAngle, &bytes[..bytes.len() / 2])
                .is_err()
        );
    }
}
