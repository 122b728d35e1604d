//! Distances from points to polylines: what a fit error measures (the DESIGN `fit_error`
//! and every constraint error are RMS values of these).

use crate::kinematics::geom::Point;

/// Distance from `p` to the segment `a b`.
fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Distance from each point to the polyline `curve` (closed: the last point joins the
/// first): the nearest vertex, then the segments on either side of it.
pub fn distances(points: &[Point], curve: &[Point], closed: bool) -> Vec<f64> {
    point_distances(points, curve, closed, false)
}

/// [`distances`], searching near the previous point's vertex first: fast for points in
/// order along the curve, but a point may find a nearby local minimum rather than the
/// nearest (where the curve passes close to itself). For iterating, not for reporting.
pub(crate) fn distances_along(points: &[Point], curve: &[Point], closed: bool) -> Vec<f64> {
    point_distances(points, curve, closed, true)
}

fn point_distances(points: &[Point], curve: &[Point], closed: bool, along: bool) -> Vec<f64> {
    let m = curve.len();
    if m == 0 {
        return vec![f64::INFINITY; points.len()];
    }
    let window = (m / 16).max(4);
    let nearest_in = |p: Point, range: &mut dyn Iterator<Item = usize>| {
        range
            .map(|i| (i, (p - curve[i]).norm_squared()))
            .fold(
                (0, f64::INFINITY),
                |best, x| if x.1 < best.1 { x } else { best },
            )
    };
    let mut previous: Option<usize> = None;
    points
        .iter()
        .map(|&p| {
            let local = previous.filter(|_| along).and_then(|j| {
                let lo = j as isize - window as isize;
                let idx = |k: isize| {
                    if closed {
                        k.rem_euclid(m as isize) as usize
                    } else {
                        k.clamp(0, m as isize - 1) as usize
                    }
                };
                let (i, _) = nearest_in(p, &mut (0..=2 * window as isize).map(|k| idx(lo + k)));
                // Accept only a minimum strictly inside the window.
                let edge = |k: isize| idx(lo + k) == i;
                (!edge(0) && !edge(2 * window as isize) || (!closed && (i == 0 || i == m - 1)))
                    .then_some(i)
            });
            let i = local.unwrap_or_else(|| nearest_in(p, &mut (0..m)).0);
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
            let mut d = (p - curve[i]).norm();
            for j in [prev, next].into_iter().flatten() {
                d = d.min(segment_distance(p, curve[i], curve[j]));
            }
            d
        })
        .collect()
}

/// RMS of [`distances`].
pub fn rms_distance(points: &[Point], curve: &[Point], closed: bool) -> f64 {
    let d = distances(points, curve, closed);
    (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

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
