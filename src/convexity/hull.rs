//! The convex hull of a set of displacements in oriented projective three-space
//! (chapters 4.1.2 and 4.2): which displacements are extreme.
//!
//! Two algorithms. [`extreme_naive`] is the chapter's: a displacement is not extreme if
//! the projective test (eq. 4.3) finds it in the simplex of four others; O(n^5).
//! [`extreme_quickhull`] is the practical one the chapter points to (Qhull-class): the
//! oriented points lie in an open hemisphere of the 3-sphere, whose central projection onto
//! the tangent hyperplane at its centre maps positive combinations to affine ones, so the
//! extreme rays are the vertices of an ordinary 3D convex hull there, found by quickhull.
//! Written here rather than taken from a crate so that lower-dimensional sets — pure
//! translations lie in a plane, rotations about one point on a line — are hulled in their
//! own dimension with tolerances scaled to the data.

use std::collections::HashSet;

use nalgebra::{DMatrix, DVector, Vector3};

use super::combination::locate;
use super::combinations;
use super::image::{ImagePoint, ImageSpace};
use crate::error::{Error, Result};
use crate::kinematics::geom::Pose;

/// Sets up to this size are hulled by [`extreme_naive`] in [`extreme`], larger ones by
/// [`extreme_quickhull`].
pub const NAIVE_LIMIT: usize = 16;
/// Most displacements [`hull_of_poses`] hulls by the naive algorithm on request (it is
/// O(n^5): about half a second for 40).
pub const NAIVE_MAX: usize = 40;

/// Which algorithm found the hull.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HullMethod {
    /// The chapter's algorithm over all simplices with the projective test (eq. 4.3).
    Naive,
    /// Quickhull on the central projection.
    Quickhull,
}

/// The extreme points of a set of oriented image points.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Hull {
    /// How it was found.
    pub method: HullMethod,
    /// The dimension of the hull as a projective set: 3 in general, 2 when the
    /// displacements span a plane of the image space (e.g. pure translations), 1 a line,
    /// 0 one displacement.
    pub dimension: usize,
    /// Indices of the extreme points, increasing; of equal points only the first counts.
    pub extreme: Vec<usize>,
}

/// [`extreme_naive`] for at most [`NAIVE_LIMIT`] points, else [`extreme_quickhull`].
pub fn extreme(points: &[ImagePoint]) -> Result<Hull> {
    if points.len() <= NAIVE_LIMIT {
        extreme_naive(points)
    } else {
        extreme_quickhull(points)
    }
}

/// The chapter's naive algorithm: every point found in (or on) the simplex of four other
/// points by the projective test of eq. 4.3 is not extreme; the rest are. Loops over
/// unordered simplices (the chapter's ordered loops test each one 24 times). A set of
/// lower dimension uses the same test within its span, with simplices of `dimension + 1`
/// points. Errors as [`extreme_quickhull`].
pub fn extreme_naive(points: &[ImagePoint]) -> Result<Hull> {
    let set = Prepared::of(points)?;
    let n = set.unique.len();
    let k = set.dimension + 1;
    let extreme = (0..n)
        .filter(|&m| {
            let others: Vec<usize> = (0..n).filter(|&i| i != m).collect();
            !combinations(others.len(), k).any(|c| {
                let simplex: Vec<usize> = c.iter().map(|&i| others[i]).collect();
                set.in_closed_simplex(&simplex, m)
            })
        })
        .map(|m| set.unique[m])
        .collect();
    Ok(Hull {
        method: HullMethod::Naive,
        dimension: set.dimension,
        extreme,
    })
}

/// Quickhull on the central projection of the points (see the module docs).
/// [`Error::InvalidOption`] for no points; [`Error::Degenerate`] for a zero or non-finite
/// point, or points in no open hemisphere (their oriented hull contains a point and its
/// antipode: give the angles within less than a full turn of each other).
pub fn extreme_quickhull(points: &[ImagePoint]) -> Result<Hull> {
    let set = Prepared::of(points)?;
    let local = match set.dimension {
        0 => vec![0],
        1 => {
            let x: Vec<f64> = set.coords.iter().map(|c| c[0]).collect();
            let (lo, hi) = (arg_by(&x, |a, b| a < b), arg_by(&x, |a, b| a > b));
            vec![lo, hi]
        }
        2 => hull_2d(&set.coords),
        _ => quickhull_3d(&set.coords),
    };
    let mut extreme: Vec<usize> = local.into_iter().map(|i| set.unique[i]).collect();
    extreme.sort_unstable();
    extreme.dedup();
    Ok(Hull {
        method: HullMethod::Quickhull,
        dimension: set.dimension,
        extreme,
    })
}

/// One extreme displacement of a set of poses.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ExtremePose {
    /// Its index among the poses (0-based, in file order).
    pub index: usize,
    /// The pose `[x, y, theta]` as given.
    pub pose: [f64; 3],
}

/// The convex hull of a set of poses (`kinatlas hull`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PoseHull {
    /// How many poses.
    pub poses: usize,
    /// The characteristic length `R` of the image space.
    pub length: f64,
    /// How the hull was found.
    pub method: HullMethod,
    /// Its dimension (see [`Hull::dimension`]).
    pub dimension: usize,
    /// The extreme displacements, in file order.
    pub extreme: Vec<ExtremePose>,
    /// Indices of the others: inside the hull, on its boundary but not a vertex, or a
    /// repeat of an earlier pose.
    pub interior: Vec<usize>,
}

/// The extreme displacements of `poses` in `space`, their angles taken as given for the
/// sense (see [`ImageSpace::dimensionless`]), by `method` (`None`: [`extreme`]'s choice).
/// Errors as [`extreme_quickhull`], and [`Error::TooLarge`] for the naive algorithm on
/// more than [`NAIVE_MAX`] displacements.
pub fn hull_of_poses(
    poses: &[Pose],
    space: ImageSpace,
    method: Option<HullMethod>,
) -> Result<PoseHull> {
    if let Some(i) = poses.iter().position(|p| !p.is_finite()) {
        return Err(Error::Degenerate(format!(
            "pose {i} has a non-finite value: {:?}",
            poses[i]
        )));
    }
    if method == Some(HullMethod::Naive) && poses.len() > NAIVE_MAX {
        return Err(Error::TooLarge(format!(
            "the naive hull takes O(n^5) time and at most {NAIVE_MAX} displacements, got {}; \
             use quickhull",
            poses.len()
        )));
    }
    let images: Vec<ImagePoint> = poses.iter().map(|p| space.image(p)).collect();
    let hull = match method {
        None => extreme(&images)?,
        Some(HullMethod::Naive) => extreme_naive(&images)?,
        Some(HullMethod::Quickhull) => extreme_quickhull(&images)?,
    };
    let interior = (0..poses.len())
        .filter(|i| hull.extreme.binary_search(i).is_err())
        .collect();
    Ok(PoseHull {
        poses: poses.len(),
        length: space.length(),
        method: hull.method,
        dimension: hull.dimension,
        extreme: hull
            .extreme
            .iter()
            .map(|&index| {
                let p = poses[index];
                ExtremePose {
                    index,
                    pose: p.to_array(),
                }
            })
            .collect(),
        interior,
    })
}

/// The points made ready for hulling: duplicates removed, the unit points, and their
/// coordinates in the affine span of their central projection.
struct Prepared {
    /// Index into the input of each distinct point (first occurrences, increasing).
    unique: Vec<usize>,
    /// The distinct points, unit length.
    units: Vec<ImagePoint>,
    /// Their projected coordinates, `dimension` of them (padded with zeros to 3).
    coords: Vec<[f64; 3]>,
    dimension: usize,
}

impl Prepared {
    fn of(points: &[ImagePoint]) -> Result<Self> {
        if points.is_empty() {
            return Err(Error::InvalidOption(
                "a convex hull needs at least one displacement".into(),
            ));
        }
        if let Some(i) = points
            .iter()
            .position(|p| !(p.iter().all(|v| v.is_finite()) && p.norm() > 0.0))
        {
            return Err(Error::Degenerate(format!(
                "image point {i} is zero or not finite: {:?}",
                points[i].as_slice()
            )));
        }
        let all: Vec<ImagePoint> = points.iter().map(|p| p.normalize()).collect();
        let unique = distinct(&all);
        let units: Vec<ImagePoint> = unique.iter().map(|&i| all[i]).collect();
        let centre = hemisphere_centre(&units).ok_or_else(|| {
            Error::Degenerate(
                "the oriented displacements lie in no open hemisphere of the image space, so \
                 their hull holds a displacement and its opposite sense; give the angles within \
                 less than a full turn of each other"
                    .into(),
            )
        })?;
        // An orthonormal basis of the hyperplane orthogonal to the centre.
        let basis = complement(&centre);
        let projected: Vec<Vector3<f64>> = units
            .iter()
            .map(|u| {
                let y = u / u.dot(&centre) - centre;
                Vector3::new(y.dot(&basis[0]), y.dot(&basis[1]), y.dot(&basis[2]))
            })
            .collect();
        // The affine span by the SVD of the centred points (singular values are accurate
        // to rounding of the largest, unlike square roots of scatter eigenvalues).
        let mean = projected.iter().sum::<Vector3<f64>>() / projected.len() as f64;
        let centred = DMatrix::from_fn(projected.len(), 3, |r, c| projected[r][c] - mean[c]);
        let svd = centred.clone().svd(false, true);
        let directions = svd.v_t.unwrap_or_else(|| DMatrix::identity(3, 3));
        let sigma = &svd.singular_values;
        let largest = sigma.iter().copied().fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..sigma.len()).collect();
        order.sort_by(|&a, &b| sigma[b].total_cmp(&sigma[a]));
        let dimension = order
            .iter()
            .filter(|&&k| sigma[k] > 1e-9 * largest && largest > 0.0)
            .count();
        let coords = (0..projected.len())
            .map(|r| {
                let mut c = [0.0; 3];
                for (slot, &k) in c.iter_mut().zip(&order).take(dimension) {
                    *slot = (0..3).map(|j| centred[(r, j)] * directions[(k, j)]).sum();
                }
                c
            })
            .collect();
        Ok(Self {
            unique,
            units,
            coords,
            dimension,
        })
    }

    /// Whether distinct point `m` is in the closed simplex of distinct points `simplex`
    /// (`dimension + 1` of them): eq. 4.3 itself in three dimensions; below, the same test
    /// on the homogeneous coordinates `(coords, 1)` of the span.
    fn in_closed_simplex(&self, simplex: &[usize], m: usize) -> bool {
        if self.dimension == 3 {
            let s = [
                self.units[simplex[0]],
                self.units[simplex[1]],
                self.units[simplex[2]],
                self.units[simplex[3]],
            ];
            return locate(&s, &self.units[m]).is_some_and(|l| l.is_in_closed());
        }
        let d = self.dimension;
        let h = |i: usize| {
            let mut v: Vec<f64> = self.coords[i][..d].to_vec();
            v.push(1.0);
            DVector::from_vec(v)
        };
        let columns: Vec<DVector<f64>> = simplex.iter().map(|&i| h(i)).collect();
        let a = DMatrix::from_columns(&columns);
        let scale = columns.iter().map(|c| c.norm()).product::<f64>();
        let det = a.determinant().abs();
        if det.is_nan() || det <= 1e-12 * scale {
            return false;
        }
        a.lu().solve(&h(m)).is_some_and(|alpha| {
            let zero = 1e-12 * alpha.abs().sum();
            alpha.iter().all(|&x| x >= -zero)
        })
    }
}

/// First occurrences of the distinct unit points (equal to 1e-12).
fn distinct(units: &[ImagePoint]) -> Vec<usize> {
    const SAME: f64 = 1e-12;
    let mut order: Vec<usize> = (0..units.len()).collect();
    order.sort_by(|&a, &b| units[a][0].total_cmp(&units[b][0]));
    let mut duplicate = vec![false; units.len()];
    for (k, &i) in order.iter().enumerate() {
        for &j in order[k + 1..]
            .iter()
            .take_while(|&&j| units[j][0] - units[i][0] <= SAME)
        {
            if (units[i] - units[j]).norm() <= SAME {
                duplicate[i.max(j)] = true;
            }
        }
    }
    (0..units.len()).filter(|&i| !duplicate[i]).collect()
}

/// A unit vector `c` with `u · c > 0` for every unit point `u`, if there is one: the mean
/// direction when it serves, else the perceptron's iteration (which finds one when the
/// points are strictly inside some hemisphere).
fn hemisphere_centre(units: &[ImagePoint]) -> Option<ImagePoint> {
    const MARGIN: f64 = 1e-9;
    let mut c: ImagePoint = units.iter().sum();
    if c.norm() < MARGIN {
        c = units[0];
    }
    for _ in 0..(1000 * units.len()).max(10_000) {
        c.normalize_mut();
        let (worst, low) =
            units
                .iter()
                .map(|u| u.dot(&c))
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (i, v)| if v < acc.1 { (i, v) } else { acc },
                );
        if low > MARGIN {
            return Some(c);
        }
        c += units[worst];
    }
    None
}

/// Three unit vectors completing the unit `c` to an orthonormal basis of R^4: the axes
/// other than `c`'s largest component, orthogonalized (well conditioned, as that component
/// is at least 1/2).
fn complement(c: &ImagePoint) -> [ImagePoint; 3] {
    let largest = arg_by(&c.iter().map(|v| v.abs()).collect::<Vec<_>>(), |a, b| a > b);
    let mut basis = [ImagePoint::zeros(); 3];
    for (slot, k) in (0..4).filter(|&k| k != largest).enumerate() {
        let mut v = ImagePoint::zeros();
        v[k] = 1.0;
        v -= c * c.dot(&v);
        for b in &basis[..slot] {
            v -= b * b.dot(&v);
        }
        basis[slot] = v.normalize();
    }
    basis
}

/// The index whose value wins `better` against all others (first on ties).
fn arg_by(values: &[f64], better: impl Fn(f64, f64) -> bool) -> usize {
    (1..values.len()).fold(0, |best, i| {
        if better(values[i], values[best]) {
            i
        } else {
            best
        }
    })
}

/// The vertices of the 2D hull of the first two coordinates (monotone chain; points on an
/// edge are not vertices).
fn hull_2d(coords: &[[f64; 3]]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..coords.len()).collect();
    order.sort_by(|&a, &b| {
        coords[a][0]
            .total_cmp(&coords[b][0])
            .then(coords[a][1].total_cmp(&coords[b][1]))
    });
    let reach = coords
        .iter()
        .map(|c| c[0].abs().max(c[1].abs()))
        .fold(0.0, f64::max);
    let eps = 1e-10 * reach * reach;
    let cross = |o: usize, a: usize, b: usize| {
        (coords[a][0] - coords[o][0]) * (coords[b][1] - coords[o][1])
            - (coords[a][1] - coords[o][1]) * (coords[b][0] - coords[o][0])
    };
    let chain = |iter: &mut dyn Iterator<Item = usize>| {
        let mut h: Vec<usize> = Vec::new();
        for i in iter {
            while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], i) <= eps {
                h.pop();
            }
            h.push(i);
        }
        h
    };
    let mut lower = chain(&mut order.iter().copied());
    let upper = chain(&mut order.iter().rev().copied());
    lower.extend(upper);
    lower
}

/// A facet of the 3D hull, outward normal `normal` and offset `offset`.
struct Facet {
    v: [usize; 3],
    normal: Vector3<f64>,
    offset: f64,
    outside: Vec<usize>,
    alive: bool,
}

/// The vertices of the 3D hull of `coords` (quickhull; points within a tolerance of a
/// facet's plane are not vertices). The points must span three dimensions.
fn quickhull_3d(coords: &[[f64; 3]]) -> Vec<usize> {
    let p: Vec<Vector3<f64>> = coords
        .iter()
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect();
    let reach = p.iter().map(|v| v.abs().max()).fold(0.0, f64::max);
    let eps = 1e-10 * reach;
    let facet = |v: [usize; 3]| {
        let normal = (p[v[1]] - p[v[0]]).cross(&(p[v[2]] - p[v[0]])).normalize();
        Facet {
            v,
            normal,
            offset: normal.dot(&p[v[0]]),
            outside: Vec::new(),
            alive: true,
        }
    };
    let dist = |f: &Facet, i: usize| f.normal.dot(&p[i]) - f.offset;

    // The initial tetrahedron from extreme points.
    let x: Vec<f64> = p.iter().map(|v| v.x).collect();
    let i0 = arg_by(&x, |a, b| a < b);
    let d1: Vec<f64> = p.iter().map(|v| (v - p[i0]).norm()).collect();
    let i1 = arg_by(&d1, |a, b| a > b);
    let axis = (p[i1] - p[i0]).normalize();
    let d2: Vec<f64> = p
        .iter()
        .map(|v| (v - p[i0] - axis * axis.dot(&(v - p[i0]))).norm())
        .collect();
    let i2 = arg_by(&d2, |a, b| a > b);
    let plane = facet([i0, i1, i2]);
    let d3: Vec<f64> = (0..p.len()).map(|i| dist(&plane, i).abs()).collect();
    let i3 = arg_by(&d3, |a, b| a > b);
    let mut facets: Vec<Facet> = [[i0, i1, i2], [i0, i1, i3], [i0, i2, i3], [i1, i2, i3]]
        .into_iter()
        .zip([i3, i2, i1, i0])
        .map(|(v, opposite)| {
            let f = facet(v);
            if dist(&f, opposite) > 0.0 {
                facet([v[0], v[2], v[1]])
            } else {
                f
            }
        })
        .collect();
    let assign = |facets: &mut [Facet], first: usize, points: &[usize]| {
        for &i in points {
            let best = (first..facets.len())
                .map(|k| (k, dist(&facets[k], i)))
                .filter(|&(_, d)| d > eps)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((k, _)) = best {
                facets[k].outside.push(i);
            }
        }
    };
    let start = [i0, i1, i2, i3];
    let rest: Vec<usize> = (0..p.len()).filter(|i| !start.contains(i)).collect();
    assign(&mut facets, 0, &rest);

    while let Some(k) = facets.iter().position(|f| f.alive && !f.outside.is_empty()) {
        let f = &facets[k];
        let eye = f.outside[arg_by(
            &f.outside.iter().map(|&i| dist(f, i)).collect::<Vec<_>>(),
            |a, b| a > b,
        )];
        let visible: Vec<usize> = (0..facets.len())
            .filter(|&j| facets[j].alive && dist(&facets[j], eye) > eps)
            .collect();
        let edges: HashSet<(usize, usize)> = visible
            .iter()
            .flat_map(|&j| {
                let v = facets[j].v;
                [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])]
            })
            .collect();
        let mut orphans: Vec<usize> = Vec::new();
        for &j in &visible {
            facets[j].alive = false;
            orphans.extend(facets[j].outside.drain(..).filter(|&i| i != eye));
        }
        let first = facets.len();
        for &(a, b) in &edges {
            if !edges.contains(&(b, a)) {
                facets.push(facet([a, b, eye]));
            }
        }
        assign(&mut facets, first, &orphans);
    }
    let mut vertices: Vec<usize> = facets
        .iter()
        .filter(|f| f.alive)
        .flat_map(|f| f.v)
        .collect();
    vertices.sort_unstable();
    vertices.dedup();
    vertices
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;

    fn random_images(rng: &mut SplitMix64, n: usize) -> Vec<ImagePoint> {
        let space = ImageSpace::new(2.0).unwrap();
        (0..n)
            .map(|_| {
                space.image(&Pose::new(
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                    rng.range(-1.5, 1.5),
                ))
            })
            .collect()
    }

    #[test]
    fn naive_and_quickhull_agree_on_random_sets() {
        let mut rng = SplitMix64::new(2024);
        let mut extreme_total = 0;
        for case in 0..60 {
            let n = 5 + case % 14;
            let points = random_images(&mut rng, n);
            let naive = extreme_naive(&points).unwrap();
            let quick = extreme_quickhull(&points).unwrap();
            assert_eq!(naive.dimension, 3);
            assert_eq!(naive.extreme, quick.extreme, "case {case}, {n} points");
            assert!(naive.extreme.len() >= 4);
            extreme_total += naive.extreme.len();
        }
        assert!(extreme_total > 300, "{extreme_total}");
    }

    #[test]
    fn interior_combinations_are_not_extreme() {
        let mut rng = SplitMix64::new(9);
        let mut points = random_images(&mut rng, 6);
        let n = points.len();
        for _ in 0..200 {
            let w: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
            let g: ImagePoint = points[..n].iter().zip(&w).map(|(p, a)| p * *a).sum();
            points.push(g * rng.range(0.1, 5.0));
        }
        let quick = extreme_quickhull(&points).unwrap();
        assert!(quick.extreme.iter().all(|&i| i < n), "{:?}", quick.extreme);
        assert_eq!(
            quick.extreme,
            extreme_naive(&points[..n + 10]).unwrap().extreme
        );
    }

    #[test]
    fn lower_dimensional_sets_and_duplicates() {
        let space = ImageSpace::new(1.0).unwrap();
        // Pure translations at one angle: a plane of the image space; a square and its
        // centre and an edge midpoint.
        let translations: Vec<ImagePoint> = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
            (0.5, 0.0),
            (1.0, 1.0),
        ]
        .iter()
        .map(|&(x, y)| space.image(&Pose::new(x, y, 0.3)))
        .collect();
        for hull in [
            extreme_naive(&translations).unwrap(),
            extreme_quickhull(&translations).unwrap(),
        ] {
            assert_eq!(hull.dimension, 2);
            assert_eq!(hull.extreme, vec![0, 1, 2, 3], "{:?}", hull.method);
        }
        // Rotations about one point: a line; the extremes are the smallest and largest angle.
        let c = crate::kinematics::geom::Point::new(1.0, -2.0);
        let turns: Vec<ImagePoint> = [0.3, -0.5, 1.0, 0.1]
            .iter()
            .map(|&t| {
                let rc = Pose::new(0.0, 0.0, t).apply(c);
                space.image(&Pose::new(c.x - rc.x, c.y - rc.y, t))
            })
            .collect();
        for hull in [
            extreme_naive(&turns).unwrap(),
            extreme_quickhull(&turns).unwrap(),
        ] {
            assert_eq!(hull.dimension, 1);
            assert_eq!(hull.extreme, vec![1, 2]);
        }
        let one = [turns[0], turns[0] * 3.0];
        assert_eq!(extreme_quickhull(&one).unwrap().extreme, vec![0]);
        assert_eq!(extreme_naive(&one).unwrap().dimension, 0);
    }

    #[test]
    fn refuses_sets_without_a_hemisphere() {
        let g = ImagePoint::new(0.1, 0.2, 0.3, 0.9);
        let h = ImagePoint::new(0.3, -0.2, 0.1, 0.9);
        assert!(matches!(
            extreme_quickhull(&[g, h, -g]),
            Err(Error::Degenerate(_))
        ));
        assert!(matches!(extreme_naive(&[]), Err(Error::InvalidOption(_))));
        let nan = ImagePoint::new(f64::NAN, 0.0, 0.0, 1.0);
        assert!(extreme_naive(&[g, nan]).is_err());
        assert!(extreme_naive(&[g, ImagePoint::zeros()]).is_err());
    }
}
