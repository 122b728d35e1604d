//! The four shape signatures of chapter 9 (eqs. 9.2–9.7), sampled on a closed curve and
//! parametrized by arc length (eq. 9.9).

use std::f64::consts::PI;

use num_complex::Complex64;

use crate::kinematics::geom::{to_complex, Point};
use crate::shape::curve::Curve;

/// A shape signature: a 1-D function of arc length that represents a closed curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SignatureKind {
    /// Complex coordinates about the arc-length-weighted centroid, eqs. 9.2–9.3.
    Position,
    /// Distance from the centroid, eq. 9.4.
    CentroidDistance,
    /// Turning of the tangent per unit length, eq. 9.7.
    Curvature,
    /// Net tangent turning minus its mean rate, eqs. 9.5–9.6.
    CumulativeAngle,
}

/// The signature samples of one closed curve together with their arc-length parameters.
#[derive(Clone, Debug)]
pub struct Signature {
    /// Which signature these are.
    pub kind: SignatureKind,
    /// Values at the curve's points (real signatures have zero imaginary part).
    pub values: Vec<Complex64>,
    /// Arc length `t_i` from the first point to point `i` (eq. 9.9).
    pub t: Vec<f64>,
    /// Length `s_i` of the segment after point `i` (the sample interval `dt_i`).
    pub dt: Vec<f64>,
    /// The perimeter `T`.
    pub period: f64,
}

/// Tangent angles `theta_i` of the segments after each point, unwrapped so that
/// consecutive angles differ by the turn between them (in `(-pi, pi]`; an exact reversal, as
/// at the ends of a double-traced curve, counts as `+pi`), plus the total turning over the
/// loop (`2 pi` times the turning number). Zero-length segments keep the previous direction.
pub(crate) fn tangent_angles(points: &[Point]) -> (Vec<f64>, f64) {
    let n = points.len();
    let dirs: Vec<_> = (0..n).map(|i| points[(i + 1) % n] - points[i]).collect();
    let first = dirs
        .iter()
        .position(|d| d.norm_squared() > 0.0)
        .unwrap_or(0);
    let turn = |a: &nalgebra::Vector2<f64>, b: &nalgebra::Vector2<f64>| {
        let cross = a.x * b.y - a.y * b.x;
        let dot = a.dot(b);
        let t = cross.atan2(dot);
        if t <= -PI + 1e-12 {
            PI
        } else {
            t
        }
    };
    let mut theta = vec![0.0; n];
    let mut last = dirs[first];
    let mut angle = last.y.atan2(last.x);
    // Walk from `first` round the loop; points before it take the angle of the first real one.
    let mut total = 0.0;
    for k in 0..n {
        let i = (first + k) % n;
        let d = dirs[i];
        if d.norm_squared() > 0.0 {
            let t = turn(&last, &d);
            angle += t;
            total += t;
            last = d;
        }
        theta[i] = angle;
    }
    total += turn(&last, &dirs[first]);
    // Re-base so theta is continuous from index 0.
    if first > 0 {
        for th in theta.iter_mut().take(first) {
            *th -= total;
        }
    }
    (theta, total)
}

impl Signature {
    /// The signature of a closed polyline (an open one is double traced), with the chord
    /// lengths of eq. 9.1 as sample intervals.
    pub fn of(kind: SignatureKind, curve: &Curve) -> Signature {
        let closed = curve.double_traced();
        let dt = closed.segment_lengths();
        Self::with_intervals(&[kind], closed.points(), dt).remove(0)
    }

    /// The signature of points evenly spaced by arc length, such as
    /// [`Curve::closed_samples`] gives: every interval is `T / N` (the polygon's own
    /// length over the point count), so the FFT is exactly eq. 3.7 over eq. 9.9's parameter.
    pub fn of_uniform(kind: SignatureKind, curve: &Curve) -> Signature {
        Self::all_uniform(&[kind], curve).remove(0)
    }

    /// Several signatures of one evenly spaced curve (as [`Signature::of_uniform`]), sharing
    /// the centroid and tangent angles.
    pub fn all_uniform(kinds: &[SignatureKind], curve: &Curve) -> Vec<Signature> {
        let closed = curve.double_traced();
        let n = closed.len();
        let dt = vec![closed.length() / n as f64; n];
        Self::with_intervals(kinds, closed.points(), dt)
    }

    fn with_intervals(kinds: &[SignatureKind], points: &[Point], dt: Vec<f64>) -> Vec<Signature> {
        let period: f64 = dt.iter().sum();
        let t: Vec<f64> = dt
            .iter()
            .scan(0.0, |acc, s| {
                let ti = *acc;
                *acc += s;
                Some(ti)
            })
            .collect();
        // Eq. 9.3: each point weighted by its interval.
        let centroid = || {
            points
                .iter()
                .zip(&dt)
                .map(|(p, s)| to_complex(*p) * s)
                .sum::<Complex64>()
                / period
        };
        let mut tangents: Option<(Vec<f64>, f64)> = None;
        let real = |v: Vec<f64>| v.into_iter().map(|x| Complex64::new(x, 0.0)).collect();
        kinds
            .iter()
            .map(|&kind| {
                let values = match kind {
                    SignatureKind::Position => {
                        let c = centroid();
                        points.iter().map(|p| to_complex(*p) - c).collect()
                    }
                    SignatureKind::CentroidDistance => {
                        let c = centroid();
                        points
                            .iter()
                            .map(|p| Complex64::new((to_complex(*p) - c).norm(), 0.0))
                            .collect()
                    }
                    SignatureKind::Curvature => {
                        let (theta, total) = tangents.get_or_insert_with(|| tangent_angles(points));
                        let n = theta.len();
                        real(
                            (0..n)
                                .map(|i| {
                                    let next = if i + 1 < n {
                                        theta[i + 1]
                                    } else {
                                        theta[0] + *total
                                    };
                                    if dt[i] > 0.0 {
                                        (next - theta[i]) / dt[i]
                                    } else {
                                        0.0
                                    }
                                })
                                .collect(),
                        )
                    }
                    SignatureKind::CumulativeAngle => {
                        // Eq. 9.6 subtracts 2 pi t / T for a counter-clockwise loop; subtracting
                        // the loop's own total turning makes psi periodic for either direction.
                        let (theta, total) = tangents.get_or_insert_with(|| tangent_angles(points));
                        real(
                            theta
                                .iter()
                                .zip(&t)
                                .map(|(th, ti)| th - theta[0] - *total * ti / period)
                                .collect(),
                        )
                    }
                };
                Signature {
                    kind,
                    values,
                    t: t.clone(),
                    dt: dt.clone(),
                    period,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn ellipse(n: usize, a: f64, b: f64) -> Curve {
        let pts = (0..n)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / n as f64;
                Point::new(a * t.cos(), b * t.sin())
            })
            .collect();
        Curve::closed(pts).unwrap()
    }

    #[test]
    fn circle_signatures_are_constant() {
        let c = ellipse(200, 2.0, 2.0);
        let r = Signature::of(SignatureKind::CentroidDistance, &c);
        assert!(r.values.iter().all(|v| (v.re - 2.0).abs() < 1e-9));
        let k = Signature::of(SignatureKind::Curvature, &c);
        // The polygon's turn per side over its side length: 2 sin(pi/n) / (pi/n) ... ~ 1/r.
        assert!(k.values.iter().all(|v| (v.re - 0.5).abs() < 1e-3));
        let psi = Signature::of(SignatureKind::CumulativeAngle, &c);
        assert!(psi.values.iter().all(|v| v.re.abs() < 1e-9));
    }

    #[test]
    fn turning_is_two_pi_either_way_and_zero_for_a_figure_eight() {
        let c = ellipse(100, 3.0, 1.0);
        let (_, ccw) = tangent_angles(c.points());
        let (_, cw) = tangent_angles(c.reversed().points());
        assert_relative_eq!(ccw, 2.0 * PI, epsilon = 1e-9);
        assert_relative_eq!(cw, -2.0 * PI, epsilon = 1e-9);
        let eight: Vec<Point> = (0..200)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 200.0;
                Point::new(t.sin(), (2.0 * t).sin() / 2.0)
            })
            .collect();
        let (_, total) = tangent_angles(&eight);
        assert_relative_eq!(total, 0.0, epsilon = 1e-9);
    }

    #[test]
    fn cumulative_angle_is_periodic_for_a_clockwise_loop() {
        let c = ellipse(128, 3.0, 1.0).reversed();
        let psi = Signature::of(SignatureKind::CumulativeAngle, &c);
        let v: Vec<f64> = psi.values.iter().map(|z| z.re).collect();
        // Continuous across the wrap: the jump from the last sample back to the first is no
        // larger than the largest jump inside.
        let inner = v
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        assert!((v[0] - v[v.len() - 1]).abs() <= 1.5 * inner);
    }
}
