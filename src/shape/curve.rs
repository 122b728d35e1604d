//! Plane curves as polylines: closed loops and open segments, arc-length resampling and the
//! double-traced closed form of an open curve (reference chapters 7.4 and 9.2).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;

/// Default gap factor for detecting a closed path: the gap from the last point back to the
/// first is at most this many median steps.
pub const CLOSURE_GAP_FACTOR: f64 = 3.0;

/// Whether a path is closed, as given or detected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Closure {
    /// Treated as closed.
    pub closed: bool,
    /// Decided from the points (not given by the user).
    pub detected: bool,
}

impl Closure {
    /// `given` when the user said so, else detected from the gap between the ends.
    pub fn of(points: &[Point], given: Option<bool>) -> Closure {
        match given {
            Some(closed) => Closure {
                closed,
                detected: false,
            },
            None => Closure {
                closed: Curve::looks_closed(points, CLOSURE_GAP_FACTOR),
                detected: true,
            },
        }
    }
}

/// An ordered polyline, closed (the last point joins the first) or open.
///
/// A closed curve does not repeat its first point at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    points: Vec<Point>,
    closed: bool,
}

impl Curve {
    /// A closed loop through `points` (the last point joins the first).
    pub fn closed(points: Vec<Point>) -> Result<Self> {
        Self::new(points, true)
    }

    /// An open segment through `points`.
    pub fn open(points: Vec<Point>) -> Result<Self> {
        Self::new(points, false)
    }

    /// A curve through `points`; rejects non-finite coordinates, fewer than 3 points, and
    /// curves of zero length.
    pub fn new(points: Vec<Point>, closed: bool) -> Result<Self> {
        if let Some(i) = points
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(Error::Degenerate(format!("point {} is not finite", i + 1)));
        }
        if points.len() < 3 {
            return Err(Error::Degenerate(format!(
                "a curve needs at least 3 points, got {}",
                points.len()
            )));
        }
        let curve = Self { points, closed };
        let length = curve.length();
        if length <= f64::EPSILON * curve.extent() || length == 0.0 {
            return Err(Error::Degenerate(
                "all points are equal: the curve has zero length".into(),
            ));
        }
        Ok(curve)
    }

    /// The points in order.
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// Whether the last point joins the first.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: a curve has at least 3 points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The segment lengths `s_i = |P_{i+1} - P_i|` (eq. 9.1), including the closing segment
    /// of a closed curve.
    pub fn segment_lengths(&self) -> Vec<f64> {
        let n = self.points.len();
        let segments = if self.closed { n } else { n - 1 };
        (0..segments)
            .map(|i| (self.points[(i + 1) % n] - self.points[i]).norm())
            .collect()
    }

    /// Total length (the perimeter `T` of eq. 9.9 for a closed curve).
    pub fn length(&self) -> f64 {
        self.segment_lengths().iter().sum()
    }

    /// The largest coordinate magnitude, used to scale tolerances.
    pub fn extent(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.x.abs().max(p.y.abs()))
            .fold(0.0, f64::max)
    }

    /// The arc-length-weighted centroid (eq. 9.3): each point weighted by its following
    /// segment, the closing segment included for a closed curve.
    pub fn centroid(&self) -> Point {
        let s = self.segment_lengths();
        let total: f64 = s.iter().sum();
        let (mut x, mut y) = (0.0, 0.0);
        for (p, w) in self.points.iter().zip(&s) {
            x += p.x * w;
            y += p.y * w;
        }
        Point::new(x / total, y / total)
    }

    /// The RMS distance of the points from their plain mean (the size used to normalize
    /// fit errors, DESIGN `fit_error`).
    pub fn rms_radius(&self) -> f64 {
        rms_radius(&self.points)
    }

    /// `n` points evenly spaced by arc length: for a closed curve at `s = k T / n`
    /// (k = 0..n, the start point first, not repeated at the end), for an open curve at
    /// `s = k L / (n - 1)`, both ends included.
    pub fn resample(&self, n: usize) -> Result<Curve> {
        if n < 3 {
            return Err(Error::InvalidOption(format!(
                "resampling needs at least 3 points, got {n}"
            )));
        }
        let s = self.segment_lengths();
        let total: f64 = s.iter().sum();
        let step = if self.closed {
            total / n as f64
        } else {
            total / (n - 1) as f64
        };
        let m = self.points.len();
        let mut out = Vec::with_capacity(n);
        let (mut seg, mut seg_start) = (0usize, 0.0f64);
        for k in 0..n {
            let target = k as f64 * step;
            while seg + 1 < s.len() && seg_start + s[seg] < target {
                seg_start += s[seg];
                seg += 1;
            }
            let a = self.points[seg];
            let b = self.points[(seg + 1) % m];
            let t = if s[seg] > 0.0 {
                ((target - seg_start) / s[seg]).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.push(a + (b - a) * t);
        }
        if !self.closed {
            out[n - 1] = self.points[m - 1];
        }
        Ok(Curve {
            points: out,
            closed: self.closed,
        })
    }

    /// The closed curve an open one stands for: traced forward, then back (chapter 7.4).
    /// A closed curve is returned unchanged.
    pub fn double_traced(&self) -> Curve {
        if self.closed {
            return self.clone();
        }
        let m = self.points.len();
        let mut points = self.points.clone();
        points.extend(self.points[1..m - 1].iter().rev());
        Curve {
            points,
            closed: true,
        }
    }

    /// The closed curve of `n` points evenly spaced by arc length that the descriptors are
    /// computed on: a closed curve resampled, an open one resampled to `n / 2 + 1` points
    /// and double traced (`n` must then be even).
    pub fn closed_samples(&self, n: usize) -> Result<Curve> {
        if self.closed {
            self.resample(n)
        } else if !n.is_multiple_of(2) || n < 4 {
            Err(Error::InvalidOption(format!(
                "an open curve is double traced: the sample count must be even and at least 4, got {n}"
            )))
        } else {
            Ok(self.resample(n / 2 + 1)?.double_traced())
        }
    }

    /// The open portion of a closed curve from arc-length fraction `start` (of the
    /// perimeter, from the first point) over `fraction` of the perimeter, as `n` points
    /// evenly spaced by arc length.
    pub fn portion(&self, start: f64, fraction: f64, n: usize) -> Result<Curve> {
        if !(self.closed && fraction > 0.0 && fraction < 1.0 && start.is_finite() && n >= 3) {
            return Err(Error::InvalidOption(format!(
                "a portion takes a closed curve, a fraction in (0, 1) and at least 3 points; \
                 got closed = {}, fraction {fraction}, {n} points",
                self.closed
            )));
        }
        let s = self.segment_lengths();
        let total: f64 = s.iter().sum();
        let mut cumulative = Vec::with_capacity(s.len() + 1);
        cumulative.push(0.0);
        for si in &s {
            cumulative.push(cumulative[cumulative.len() - 1] + si);
        }
        let m = self.points.len();
        let at = |arc: f64| {
            let arc = arc.rem_euclid(total);
            let seg = cumulative
                .partition_point(|&c| c <= arc)
                .saturating_sub(1)
                .min(m - 1);
            let t = if s[seg] > 0.0 {
                (arc - cumulative[seg]) / s[seg]
            } else {
                0.0
            };
            let (a, b) = (self.points[seg], self.points[(seg + 1) % m]);
            a + (b - a) * t.clamp(0.0, 1.0)
        };
        let (s0, len) = (start.rem_euclid(1.0) * total, fraction * total);
        let points = (0..n)
            .map(|k| at(s0 + len * k as f64 / (n - 1) as f64))
            .collect();
        Curve::open(points)
    }

    /// The same points traced the other way round.
    pub fn reversed(&self) -> Curve {
        let mut points = self.points.clone();
        points.reverse();
        Curve {
            points,
            closed: self.closed,
        }
    }

    /// Whether points look like a closed loop: the gap from the last point back to the
    /// first is at most `factor` times the median step between neighbours.
    pub fn looks_closed(points: &[Point], factor: f64) -> bool {
        if points.len() < 3 {
            return false;
        }
        // Repeated points carry no spacing: the median is taken over the steps that move.
        let longest = points
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .fold(0.0, f64::max);
        let mut steps: Vec<f64> = points
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .filter(|&s| s > 1e-12 * longest)
            .collect();
        if steps.is_empty() {
            return false;
        }
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        let gap = (points[points.len() - 1] - points[0]).norm();
        gap <= factor * median
    }
}

/// RMS distance of `points` from their mean.
pub fn rms_radius(points: &[Point]) -> f64 {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.x, y + p.y));
    let c = Point::new(sx / n, sy / n);
    (points.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn circle(n: usize, r: f64) -> Vec<Point> {
        (0..n)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / n as f64;
                Point::new(r * t.cos(), r * t.sin())
            })
            .collect()
    }

    #[test]
    fn repeated_points_do_not_open_a_closed_path() {
        let twice: Vec<Point> = circle(12, 1.0).into_iter().flat_map(|p| [p, p]).collect();
        assert!(Curve::looks_closed(&twice, CLOSURE_GAP_FACTOR));
        assert!(!Curve::looks_closed(
            &[Point::new(1.0, 1.0); 6],
            CLOSURE_GAP_FACTOR
        ));
    }

    #[test]
    fn resampling_spaces_points_evenly_by_arc_length() {
        // An L-shaped open path with unequal legs, sampled unevenly.
        let pts = vec![
            Point::new(0.0, 0.0),
            Point::new(0.1, 0.0),
            Point::new(3.0, 0.0),
            Point::new(3.0, 1.0),
        ];
        let r = Curve::open(pts).unwrap().resample(9).unwrap();
        let s = r.segment_lengths();
        for si in &s {
            assert_relative_eq!(*si, 0.5, epsilon = 1e-12);
        }
        assert_eq!(r.points()[8], Point::new(3.0, 1.0));
        let closed = Curve::closed(circle(7, 2.0)).unwrap().resample(50).unwrap();
        let s = closed.segment_lengths();
        // Resampled polygon of a polygon: each step is a chord of at most one step's length.
        let step = Curve::closed(circle(7, 2.0)).unwrap().length() / 50.0;
        assert!(s.iter().all(|&si| si <= step + 1e-12 && si > 0.8 * step));
    }

    #[test]
    fn double_traced_open_curve_goes_forward_and_back() {
        let c = Curve::open(vec![
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(2.0, 0.0),
            Point::new(3.0, 0.0),
        ])
        .unwrap();
        let d = c.double_traced();
        assert!(d.is_closed());
        let xs: Vec<f64> = d.points().iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![0.0, 1.0, 2.0, 3.0, 2.0, 1.0]);
        assert_relative_eq!(d.length(), 2.0 * c.length());
        let samples = c.closed_samples(10).unwrap();
        assert_eq!(samples.len(), 10);
        assert!(samples
            .segment_lengths()
            .iter()
            .all(|s| (s - 0.6).abs() < 1e-12));
    }

    #[test]
    fn portions_follow_the_loop_by_arc_length() {
        let c = Curve::closed(circle(360, 1.0)).unwrap();
        let p = c.portion(0.75, 0.5, 181).unwrap();
        assert!(!p.is_closed());
        // From angle 270 degrees half way round, through 0, to 90.
        assert_relative_eq!(p.points()[0].y, -1.0, epsilon = 1e-9);
        assert_relative_eq!(p.points()[90].x, 1.0, epsilon = 1e-4);
        assert_relative_eq!(p.points()[180].y, 1.0, epsilon = 1e-4);
        assert_relative_eq!(p.length(), PI, max_relative = 1e-3);
        assert!(c.portion(0.0, 1.0, 11).is_err());
    }

    #[test]
    fn degenerate_curves_are_refused() {
        let same = vec![Point::new(1.0, 1.0); 5];
        assert!(matches!(Curve::open(same), Err(Error::Degenerate(_))));
        assert!(Curve::open(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)]).is_err());
        let nan = vec![
            Point::new(0.0, 0.0),
            Point::new(f64::NAN, 0.0),
            Point::new(1.0, 1.0),
        ];
        assert!(Curve::open(nan).is_err());
    }

    #[test]
    fn closure_is_detected_from_the_gap() {
        let loop_pts = circle(40, 1.0);
        assert!(Curve::looks_closed(&loop_pts, 3.0));
        assert!(!Curve::looks_closed(&loop_pts[..30], 3.0));
    }

    #[test]
    fn centroid_weights_by_arc_length() {
        // Points bunched on one side of a square must not pull the centroid.
        let mut pts = vec![Point::new(0.0, 0.0)];
        pts.extend((1..20).map(|i| Point::new(i as f64 * 0.05, 0.0)));
        pts.extend([
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(0.0, 1.0),
        ]);
        // Eq. 9.3 weights each point by its following segment: the bottom side's 20 points
        // carry its length once, not 20 times (the plain mean would give y = 2/23).
        let c = Curve::closed(pts).unwrap().centroid();
        assert_relative_eq!(c.y, 0.5, epsilon = 1e-12);
        assert_relative_eq!(c.x, (0.05 * 0.05 * 190.0 + 2.0) / 4.0, epsilon = 1e-12);
    }
}
