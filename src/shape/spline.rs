//! Interpolating cubic splines through sparse path points: the curve a few precision
//! points stand for, so that descriptors and alignments see the curve rather than the
//! polygon that cuts its corners.
//!
//! The reference interpolates a handful of given positions by a cubic C² B-spline before
//! identifying their constraints (§7.5, Fig. 7.3, and §2.4); here the points themselves are
//! interpolated. Each coordinate is a C² cubic in the chord-length parameter (knot steps
//! `|P_{i+1} - P_i|`), which follows a curve traced at about even speed across gaps of
//! very different sizes: on nine uneven points of an ellipse it strays less than half as
//! far as the centripetal parameter (`sqrt` of the chords) and, open, a twentieth as far.
//! A closed spline is periodic (the closing segment included); an open one is
//! not-a-knot at both ends (its first two and last two pieces are each one cubic), so that
//! the ends keep the curvature the points show.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::shape::curve::Curve;

/// A C² cubic spline through points, closed (periodic) or open (not-a-knot).
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    points: Vec<Point>,
    /// Knot parameters, one per point, and for a closed spline one more (the first point
    /// again at the end of the closing segment).
    knots: Vec<f64>,
    /// Second derivatives at the knots (same count as `knots`).
    second: Vec<[f64; 2]>,
    closed: bool,
}

impl CubicSpline {
    /// The spline through `points` in order (a closed one joins the last point to the
    /// first). Points equal to their predecessor carry no shape and are dropped.
    ///
    /// Errors with [`Error::Degenerate`] when fewer than 3 distinct points remain or the
    /// coordinates are not finite.
    pub fn through(points: &[Point], closed: bool) -> Result<CubicSpline> {
        let extent = points
            .iter()
            .map(|p| p.x.abs().max(p.y.abs()))
            .fold(0.0, f64::max);
        if !extent.is_finite() {
            return Err(Error::Degenerate("a spline point is not finite".into()));
        }
        let tiny = 1e-12 * extent.max(f64::MIN_POSITIVE);
        let mut kept: Vec<Point> = Vec::with_capacity(points.len());
        for p in points {
            if kept.last().is_none_or(|q| (p - q).norm() > tiny) {
                kept.push(*p);
            }
        }
        if closed && kept.len() > 1 && (kept[kept.len() - 1] - kept[0]).norm() <= tiny {
            kept.pop();
        }
        if kept.len() < 3 {
            return Err(Error::Degenerate(format!(
                "a spline needs at least 3 distinct points, got {}",
                kept.len()
            )));
        }
        let n = kept.len();
        let segments = if closed { n } else { n - 1 };
        let mut knots = vec![0.0];
        for i in 0..segments {
            let step = (kept[(i + 1) % n] - kept[i]).norm();
            knots.push(knots[i] + step);
        }
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        let second = if closed {
            periodic_second_derivatives(&kept, &h)
        } else {
            open_second_derivatives(&kept, &h)
        }
        .ok_or_else(|| Error::Degenerate("the spline's equations are singular".into()))?;
        Ok(CubicSpline {
            points: kept,
            knots,
            second,
            closed,
        })
    }

    /// The point at parameter `t` in `[0, T]` (`T` the last knot), clamped.
    pub fn at(&self, t: f64) -> Point {
        let last = self.knots.len() - 1;
        let t = t.clamp(0.0, self.knots[last]);
        let i = self
            .knots
            .partition_point(|&k| k <= t)
            .saturating_sub(1)
            .min(last - 1);
        let (t0, t1) = (self.knots[i], self.knots[i + 1]);
        let h = t1 - t0;
        let (a, b) = (t1 - t, t - t0);
        let n = self.points.len();
        let (p, q) = (self.points[i], self.points[(i + 1) % n]);
        let (m0, m1) = (self.second[i], self.second[i + 1]);
        // The cubic with values p, q and second derivatives m0, m1 at its ends.
        let coordinate = |y0: f64, y1: f64, s0: f64, s1: f64| {
            (s0 * a * a * a + s1 * b * b * b) / (6.0 * h)
                + (y0 / h - s0 * h / 6.0) * a
                + (y1 / h - s1 * h / 6.0) * b
        };
        Point::new(
            coordinate(p.x, q.x, m0[0], m1[0]),
            coordinate(p.y, q.y, m0[1], m1[1]),
        )
    }

    /// The spline as a polyline of `per_segment` points per piece between neighbouring
    /// points (each piece from its first point; an open one ends at its last point).
    pub fn curve(&self, per_segment: usize) -> Result<Curve> {
        let per_segment = per_segment.max(1);
        let mut out = Vec::with_capacity(self.knots.len() * per_segment);
        for w in self.knots.windows(2) {
            for k in 0..per_segment {
                out.push(self.at(w[0] + (w[1] - w[0]) * k as f64 / per_segment as f64));
            }
        }
        if !self.closed {
            out.push(self.points[self.points.len() - 1]);
        }
        Curve::new(out, self.closed)
    }
}

/// Second derivatives of a periodic cubic spline with knot steps `h` (one per segment,
/// the closing one last), each coordinate: `h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i +
/// h_i M_{i+1} = 6 (d_i - d_{i-1})`, `d_i` the divided difference of segment `i`, indices
/// cyclic. One more entry repeats the first (the closing knot).
fn periodic_second_derivatives(points: &[Point], h: &[f64]) -> Option<Vec<[f64; 2]>> {
    let n = points.len();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut rhs = DMatrix::<f64>::zeros(n, 2);
    for i in 0..n {
        let prev = (i + n - 1) % n;
        let next = (i + 1) % n;
        a[(i, prev)] += h[prev];
        a[(i, i)] += 2.0 * (h[prev] + h[i]);
        a[(i, next)] += h[i];
        for c in 0..2 {
            let y = |k: usize| if c == 0 { points[k].x } else { points[k].y };
            let d = |seg: usize| (y((seg + 1) % n) - y(seg)) / h[seg];
            rhs[(i, c)] = 6.0 * (d(i) - d(prev));
        }
    }
    let m = a.lu().solve(&rhs)?;
    let mut out: Vec<[f64; 2]> = (0..n).map(|i| [m[(i, 0)], m[(i, 1)]]).collect();
    out.push(out[0]);
    out.iter().flatten().all(|x| x.is_finite()).then_some(out)
}

/// Second derivatives of an open cubic spline with knot steps `h`: the interior equations
/// of [`periodic_second_derivatives`], and not-a-knot ends (the third derivative continuous
/// at the second and the last but one point: `h_1 (M_1 - M_0) = h_0 (M_2 - M_1)`);
/// natural ends (`M = 0`) for three points.
fn open_second_derivatives(points: &[Point], h: &[f64]) -> Option<Vec<[f64; 2]>> {
    let n = points.len();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut rhs = DMatrix::<f64>::zeros(n, 2);
    for i in 1..n - 1 {
        a[(i, i - 1)] = h[i - 1];
        a[(i, i)] = 2.0 * (h[i - 1] + h[i]);
        a[(i, i + 1)] = h[i];
        for c in 0..2 {
            let y = |k: usize| if c == 0 { points[k].x } else { points[k].y };
            let d = |seg: usize| (y(seg + 1) - y(seg)) / h[seg];
            rhs[(i, c)] = 6.0 * (d(i) - d(i - 1));
        }
    }
    if n >= 4 {
        a[(0, 0)] = -h[1];
        a[(0, 1)] = h[0] + h[1];
        a[(0, 2)] = -h[0];
        let k = n - 1;
        a[(k, k - 2)] = -h[k - 1];
        a[(k, k - 1)] = h[k - 2] + h[k - 1];
        a[(k, k)] = -h[k - 2];
    } else {
        a[(0, 0)] = 1.0;
        a[(n - 1, n - 1)] = 1.0;
    }
    let m = a.lu().solve(&rhs)?;
    let out: Vec<[f64; 2]> = (0..n).map(|i| [m[(i, 0)], m[(i, 1)]]).collect();
    out.iter().flatten().all(|x| x.is_finite()).then_some(out)
}

/// Fewer points than this make a path sparse: its polygon is no longer a fair picture of
/// the curve at the descriptors' harmonics, and it is described by [`CubicSpline`]
/// instead.
pub const SPARSE_PATH_POINTS: usize = 32;

/// Points of the interpolating spline drawn per piece of a sparse path.
const SPLINE_POINTS_PER_SEGMENT: usize = 32;

/// The curve a path's points describe: the points themselves (a polyline) when there are
/// [`SPARSE_PATH_POINTS`] or more, else their interpolating [`CubicSpline`] (the polyline
/// again if the spline cannot be made).
pub fn described_curve(points: &[Point], closed: bool) -> Result<Curve> {
    if points.len() < SPARSE_PATH_POINTS {
        if let Ok(curve) =
            CubicSpline::through(points, closed).and_then(|s| s.curve(SPLINE_POINTS_PER_SEGMENT))
        {
            return Ok(curve);
        }
    }
    Curve::new(points.to_vec(), closed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::TAU;

    fn ellipse(t: f64) -> Point {
        Point::new(2.0 + 3.0 * t.cos(), -1.0 + 1.5 * t.sin())
    }

    /// Largest distance from the ellipse's dense samples to the polyline.
    fn worst_gap(curve: &Curve, range: std::ops::Range<f64>) -> f64 {
        let samples: Vec<Point> = (0..2000)
            .map(|i| ellipse(range.start + (range.end - range.start) * i as f64 / 1999.0))
            .collect();
        crate::shape::distance::distances(&samples, curve.points(), curve.is_closed())
            .into_iter()
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_spline_passes_through_its_points_and_closes_smoothly() {
        let ts = [0.0, 0.3, 0.5, 1.4, 2.0, 2.2, 3.5, 4.1, 5.6];
        let points: Vec<Point> = ts.iter().map(|&t| ellipse(t)).collect();
        let s = CubicSpline::through(&points, true).unwrap();
        for (p, &k) in points.iter().zip(&s.knots) {
            let q = s.at(k);
            assert_relative_eq!(p.x, q.x, epsilon = 1e-12);
            assert_relative_eq!(p.y, q.y, epsilon = 1e-12);
        }
        // Periodic: the closing knot is the first point, with the same tangent either side.
        let end = *s.knots.last().unwrap();
        let e = 1e-6;
        let (a, b) = (s.at(end - e), s.at(e));
        assert_relative_eq!((s.at(end) - points[0]).norm(), 0.0, epsilon = 1e-12);
        let (ta, tb) = ((points[0] - a) / e, (b - points[0]) / e);
        assert_relative_eq!((ta - tb).norm(), 0.0, epsilon = 1e-4 * ta.norm());
    }

    #[test]
    fn nine_uneven_points_describe_an_ellipse_better_than_their_polygon() {
        let ts = [0.0, 0.3, 0.5, 1.4, 2.0, 2.2, 3.5, 4.1, 5.6];
        let points: Vec<Point> = ts.iter().map(|&t| ellipse(t)).collect();
        let polygon = Curve::closed(points.clone())
            .unwrap()
            .resample(512)
            .unwrap();
        let spline = described_curve(&points, true).unwrap();
        let (by_polygon, by_spline) = (worst_gap(&polygon, 0.0..TAU), worst_gap(&spline, 0.0..TAU));
        assert!(
            by_spline < 0.5 * by_polygon,
            "spline {by_spline}, polygon {by_polygon}"
        );
        // An open arc's not-a-knot ends keep its curvature.
        let arc: Vec<Point> = [0.2, 0.5, 0.6, 1.1, 1.3, 1.9]
            .iter()
            .map(|&t| ellipse(t))
            .collect();
        let open = described_curve(&arc, false).unwrap();
        assert!(!open.is_closed());
        let by_polygon = worst_gap(&Curve::open(arc).unwrap().resample(512).unwrap(), 0.2..1.9);
        assert!(worst_gap(&open, 0.2..1.9) < 0.25 * by_polygon);
    }

    #[test]
    fn dense_and_degenerate_paths_keep_their_polyline() {
        let dense: Vec<Point> = (0..SPARSE_PATH_POINTS)
            .map(|i| ellipse(TAU * i as f64 / SPARSE_PATH_POINTS as f64))
            .collect();
        assert_eq!(described_curve(&dense, true).unwrap().points(), &dense[..]);
        let repeated = vec![
            Point::new(0.0, 0.0),
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
        ];
        assert!(CubicSpline::through(&repeated, false).is_err());
        let nan = [
            Point::new(0.0, 0.0),
            Point::new(f64::NAN, 1.0),
            Point::new(1.0, 0.0),
        ];
        assert!(CubicSpline::through(&nan, true).is_err());
        // Two distinct points of three: the polyline, which is what the caller validates.
        assert_eq!(described_curve(&repeated, false).unwrap().len(), 3);
    }
}
