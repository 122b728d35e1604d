//! Distances from points to polylines: what a fit error measures (the DESIGN `fit_error`
//! and every constraint error are RMS values of these).

use crate::kinematics::geom::Point;

/// The point of the segment `a b` nearest to `p`, at `t` of the way from `a`.
fn segment_foot(p: Point, a: Point, b: Point) -> (f64, Point) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, a + ab * t)
}

/// Where a point's distance to a polyline is measured: at `t` of the way from vertex
/// `from` to its neighbour `to` (`t = 0` and `to == from` at a vertex).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Foot {
    /// The nearest vertex.
    pub from: usize,
    /// The other end of the nearest segment.
    pub to: usize,
    /// The fraction of the way from `from` to `to`.
    pub t: f64,
    /// The nearest point.
    pub point: Point,
    /// The distance to it.
    pub distance: f64,
}

/// Distance from each point to the polyline `curve` (closed: the last point joins the
/// first): the nearest vertex, then the segments on either side of it.
pub fn distances(points: &[Point], curve: &[Point], closed: bool) -> Vec<f64> {
    let feet = feet(points, curve, closed, false);
    feet.iter().map(|f| f.distance).collect()
}

/// The feet of [`distances`], searching near the previous point's vertex first: fast for
/// points in order along the curve, but a point may find a nearby local minimum rather than
/// the nearest (where the curve passes close to itself). For iterating, not for reporting.
pub(crate) fn feet_along(points: &[Point], curve: &[Point], closed: bool) -> Vec<Foot> {
    feet(points, curve, closed, true)
}

/// The feet of [`distances`]: each point's nearest vertex found among all of them.
pub(crate) fn nearest_feet(points: &[Point], curve: &[Point], closed: bool) -> Vec<Foot> {
    feet(points, curve, closed, false)
}

fn feet(points: &[Point], curve: &[Point], closed: bool, along: bool) -> Vec<Foot> {
    let m = curve.len();
    if m == 0 {
        let none = Foot {
            from: 0,
            to: 0,
            t: 0.0,
            point: Point::new(f64::NAN, f64::NAN),
            distance: f64::INFINITY,
        };
        return vec![none; points.len()];
    }
    let window = (m / 16).max(4);
    let runs = Runs::new(curve);
    let mut previous: Option<usize> = None;
    points
        .iter()
        .map(|&p| {
            let local = previous
                .filter(|_| along)
                .and_then(|j| local_nearest(p, curve, closed, j, window));
            let i = local.unwrap_or_else(|| runs.nearest(p, previous.unwrap_or(0)));
            previous = Some(i);
            let prev = if i > 0 {
                Some(i - 1)
            } else if closed {
                Some(m - 1)
            } else {
                None
            };
            let next = if i + 1 < m {
                Some(i + 1)
            } else if closed {
                Some(0)
            } else {
                None
            };
            let mut foot = Foot {
                from: i,
                to: i,
                t: 0.0,
                point: curve[i],
                distance: (p - curve[i]).norm(),
            };
            for j in [prev, next].into_iter().flatten() {
                let (t, point) = segment_foot(p, curve[i], curve[j]);
                let distance = (p - point).norm();
                if distance < foot.distance {
                    foot = Foot {
                        from: i,
                        to: j,
                        t,
                        point,
                        distance,
                    };
                }
            }
            foot
        })
        .collect()
}

/// The vertex nearest to `p` among the `window` vertices on either side of vertex `j`
/// (clamped at an open polyline's ends, wrapping round a closed one), the first of equally
/// near ones in the window's order; `None` unless the minimum is strictly inside the
/// window (or at an open polyline's end), where it may be only a local one.
fn local_nearest(
    p: Point,
    curve: &[Point],
    closed: bool,
    j: usize,
    window: usize,
) -> Option<usize> {
    let m = curve.len();
    let (lo, hi) = (j as isize - window as isize, j as isize + window as isize);
    // The window's vertices as at most two contiguous runs, in its order.
    let (first, last, runs) = if closed {
        let start = lo.rem_euclid(m as isize) as usize;
        let count = (2 * window + 1).min(m);
        let end = start + count;
        let runs = [start..end.min(m), 0..end.saturating_sub(m)];
        (start, hi.rem_euclid(m as isize) as usize, runs)
    } else {
        let (start, end) = (lo.max(0) as usize, hi.min(m as isize - 1) as usize);
        (start, end, [start..end + 1, 0..0])
    };
    let mut best = (0, f64::INFINITY);
    for run in runs {
        let offset = run.start;
        for (k, v) in curve[run].iter().enumerate() {
            let d = (p - v).norm_squared();
            if d < best.1 {
                best = (offset + k, d);
            }
        }
    }
    let i = best.0;
    (i != first && i != last || (!closed && (i == 0 || i == m - 1))).then_some(i)
}

/// Vertices of a polyline in runs of [`RUN`] with their bounding boxes, for finding the
/// nearest vertex without visiting the runs that cannot hold it.
struct Runs<'a> {
    curve: &'a [Point],
    boxes: Vec<[f64; 4]>,
}

/// Vertices per run.
const RUN: usize = 16;

impl<'a> Runs<'a> {
    fn new(curve: &'a [Point]) -> Self {
        let boxes = curve
            .chunks(RUN)
            .map(|run| {
                run.iter().fold(
                    [
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    ],
                    |[x0, y0, x1, y1], v| [x0.min(v.x), y0.min(v.y), x1.max(v.x), y1.max(v.y)],
                )
            })
            .collect();
        Runs { curve, boxes }
    }

    /// The vertex nearest to `p`, the first of equally near ones: exactly what a scan of
    /// every vertex finds. The run of `hint` is visited first; a run is skipped when its
    /// box is farther than the best so far (rounding is monotone, so the box distance never
    /// exceeds the distance of a vertex inside it).
    fn nearest(&self, p: Point, hint: usize) -> usize {
        // As the scan starts: vertex 0 until one is strictly nearer (so also for NaN).
        let mut best = (f64::INFINITY, 0);
        let visit = |run: usize, best: &mut (f64, usize)| {
            let start = run * RUN;
            for (i, v) in self.curve[start..].iter().take(RUN).enumerate() {
                let d = (p - v).norm_squared();
                if d < best.0 || (d == best.0 && start + i < best.1) {
                    *best = (d, start + i);
                }
            }
        };
        let first = (hint / RUN).min(self.boxes.len().saturating_sub(1));
        visit(first, &mut best);
        for (run, [x0, y0, x1, y1]) in self.boxes.iter().enumerate() {
            let dx = (x0 - p.x).max(p.x - x1).max(0.0);
            let dy = (y0 - p.y).max(p.y - y1).max(0.0);
            let bound = dx * dx + dy * dy;
            if run != first && (bound <= best.0 || bound.is_nan()) {
                visit(run, &mut best);
            }
        }
        best.1
    }
}

/// RMS of [`distances`].
pub fn rms_distance(points: &[Point], curve: &[Point], closed: bool) -> f64 {
    let d = distances(points, curve, closed);
    (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;

    /// A point in the square of side 4 about the origin; with `coarse`, at integer
    /// coordinates, which make ties and repeated vertices common.
    fn random_point(rng: &mut SplitMix64, coarse: bool) -> Point {
        let mut c = || {
            let u = rng.range(-2.0, 2.0);
            if coarse {
                u.round()
            } else {
                u
            }
        };
        Point::new(c(), c())
    }

    /// The first vertex of least squared distance, by a scan of every vertex.
    fn scanned(p: Point, curve: &[Point]) -> usize {
        curve
            .iter()
            .enumerate()
            .map(|(i, v)| (i, (p - v).norm_squared()))
            .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b })
            .0
    }

    #[test]
    fn runs_find_the_vertex_a_full_scan_finds() {
        let mut rng = SplitMix64::new(7);
        for case in 0..400 {
            let m = 1 + (rng.next_u64() % 300) as usize;
            // Coarse coordinates make ties and repeated vertices common.
            let coarse = case % 2 == 0;
            let point = |rng: &mut SplitMix64| random_point(rng, coarse);
            let curve: Vec<Point> = (0..m).map(|_| point(&mut rng)).collect();
            let runs = Runs::new(&curve);
            for _ in 0..20 {
                let p = point(&mut rng);
                let hint = (rng.next_u64() % (m as u64 + 5)) as usize;
                assert_eq!(runs.nearest(p, hint), scanned(p, &curve), "case {case}");
            }
        }
        let nan = Point::new(f64::NAN, 0.0);
        let curve = [Point::new(1.0, 1.0), Point::new(0.0, 0.0)];
        assert_eq!(Runs::new(&curve).nearest(nan, 1), scanned(nan, &curve));
    }

    /// The window search vertex by vertex, each index reduced on its own: what
    /// [`local_nearest`]'s two contiguous runs must equal.
    fn windowed(p: Point, curve: &[Point], closed: bool, j: usize, window: usize) -> Option<usize> {
        let m = curve.len() as isize;
        let idx = |k: isize| {
            if closed {
                k.rem_euclid(m) as usize
            } else {
                k.clamp(0, m - 1) as usize
            }
        };
        let lo = j as isize - window as isize;
        let (i, _) = (0..=2 * window as isize)
            .map(|k| idx(lo + k))
            .map(|i| (i, (p - curve[i]).norm_squared()))
            .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
        let edge = |k: isize| idx(lo + k) == i;
        let end = curve.len() - 1;
        (!edge(0) && !edge(2 * window as isize) || (!closed && (i == 0 || i == end))).then_some(i)
    }

    #[test]
    fn the_local_search_is_the_vertex_by_vertex_window() {
        let mut rng = SplitMix64::new(11);
        for case in 0..600 {
            let m = 1 + (rng.next_u64() % 80) as usize;
            let coarse = case % 3 == 0;
            let curve: Vec<Point> = (0..m).map(|_| random_point(&mut rng, coarse)).collect();
            for _ in 0..20 {
                let p = random_point(&mut rng, coarse);
                let j = (rng.next_u64() % m as u64) as usize;
                let window = 1 + (rng.next_u64() % 12) as usize;
                for closed in [false, true] {
                    assert_eq!(
                        local_nearest(p, &curve, closed, j, window),
                        windowed(p, &curve, closed, j, window),
                        "case {case}, m {m}, j {j}, window {window}, closed {closed}"
                    );
                }
            }
        }
    }

    #[test]
    fn polyline_distances_are_exact_for_points_off_segments() {
        let square = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(0.0, 1.0),
        ];
        let d = distances(
            &[
                Point::new(0.5, -0.25),
                Point::new(0.5, 0.5),
                Point::new(2.0, 2.0),
            ],
            &square,
            true,
        );
        assert!((d[0] - 0.25).abs() < 1e-15 && (d[1] - 0.5).abs() < 1e-15);
        assert!((d[2] - 2f64.sqrt()).abs() < 1e-15);
        let open = distances(&[Point::new(-0.5, 0.5)], &square, false);
        // Without the closing side, the nearest points are the two ends.
        assert!((open[0] - 0.5f64.sqrt()).abs() < 1e-15, "{open:?}");
    }
}
