//! Whether a geared 2R's or a six-bar's driver pin follows its curve from pose to pose, or
//! jumps along it to fit the noise across it.

use super::{nearest_segment, pt, reassembled, Assembly, Constraint};
use crate::identify::{motion_scale, FixedCurve};
use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;

/// How much farther than the task's own step a driver pin may move along its curve between
/// two poses ([`driver_jumps`]).
pub const JUMP: f64 = 3.0;

/// A constraint error below this (of the motion size) is numerical: the slack of
/// [`driver_jumps`] does not shrink below it.
const EXACT: f64 = 1e-7;

/// Samples of an ellipse for [`driver_jumps`].
const ELLIPSE_SAMPLES: usize = 720;

/// How many times the driver pin of a pair mechanism whose driver curve is an ellipse or
/// a four-bar's coupler curve (a geared 2R, a six-bar) jumps along that curve between
/// consecutive task poses as [`reassembled`] places them (`jumps_along`: it is not within
/// six of the constraint's RMS errors of any point of the curve it can reach by moving
/// `JUMP` times the task's own step of that pin, plus that slack, from where it was).
/// Placing each pose's pin at the nearest point of its curve lets it change side of a thin
/// ellipse or a coupler curve's narrow loop from one pose to the next, fitting the noise
/// across the curve; a real input moves the pin along the curve, so such a mechanism does
/// not follow the task. A pin that passes a crossing of its coupler curve follows it,
/// whichever pass is nearer. An ellipse has no crossing: there the pin's nearest point
/// must stay within that reach of the last one, however thin the ellipse. Zero for other
/// mechanisms (their drivers cannot jump: a crank's circle, a slider's line).
pub fn driver_jumps(motion: &Motion, assembly: &Assembly) -> usize {
    let [Constraint::Point(p), Constraint::Point(_)] = &assembly.constraints else {
        return 0;
    };
    let (curve, crosses) = match &p.fixed {
        FixedCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => {
            let (sin, cos) = angle.sin_cos();
            let ring = (0..ELLIPSE_SAMPLES)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / ELLIPSE_SAMPLES as f64;
                    let (u, v) = (semi_axes[0] * t.cos(), semi_axes[1] * t.sin());
                    Point::new(center[0] + cos * u - sin * v, center[1] + sin * u + cos * v)
                })
                .collect();
            ((ring, true), false)
        }
        FixedCurve::FourBar { mechanism } => match mechanism.fit_curve() {
            Some(curve) => (curve, true),
            None => return 0,
        },
        _ => return 0,
    };
    let poses = motion.poses();
    let pin = pt(p.body_point);
    let placed: Vec<Option<Point>> = reassembled(motion, assembly)
        .iter()
        .map(|pose| pose.map(|pose| pose.apply(pin)))
        .collect();
    let steps: Vec<f64> = (0..poses.len())
        .map(|i| {
            let j = (i + 1) % poses.len();
            (poses[j].apply(pin) - poses[i].apply(pin)).norm()
        })
        .collect();
    let slack = 6.0 * p.error.max(EXACT) * motion_scale(motion);
    jumps_along(&curve, crosses, &placed, &steps, slack, motion.is_closed())
}

/// How many of the steps between consecutive task `points` of a path (the last back to the
/// first when `closed`) jump along the mechanism's `curve` (a polyline, closed or not) as
/// [`driver_jumps`] counts a pin's: each point is tracked along the curve, with the slack of
/// six times `rms`, the RMS distance of the points to the curve, and a step's reach taken
/// from the longest of its chord and its neighbours'. A curve that cannot cross
/// itself (`crosses` false: an ellipse) must keep each point's nearest point within reach
/// of the last one: points alternating between the two sides of a thin ellipse fit the
/// noise across a straight path, which no mechanism tracing that ellipse does in the task's
/// order.
pub fn path_jumps(
    points: &[Point],
    closed: bool,
    curve: &(Vec<Point>, bool),
    crosses: bool,
    rms: f64,
) -> usize {
    let n = points.len();
    let chords: Vec<f64> = (0..n)
        .map(|i| (points[(i + 1) % n] - points[i]).norm())
        .collect();
    // A step's chord is short of the curve's arc where the curve turns sharply between two
    // points (a cusp of a coupler curve): each step is granted its neighbours' chords too.
    let steps: Vec<f64> = (0..n)
        .map(|i| {
            let before = if closed || i > 0 {
                chords[(i + n - 1) % n]
            } else {
                0.0
            };
            let after = if closed || i + 2 < n {
                chords[(i + 1) % n]
            } else {
                0.0
            };
            chords[i].max(before).max(after)
        })
        .collect();
    let pins: Vec<Option<Point>> = points.iter().copied().map(Some).collect();
    let floor = EXACT * crate::shape::curve::rms_radius(points);
    jumps_along(curve, crosses, &pins, &steps, 6.0 * rms.max(floor), closed)
}

/// How many of the steps of `pins` (`steps[i]` the task's own step from pin `i` to the
/// next; the last back to the first when `cyclic`) leave `curve` (a polyline, closed or
/// not): the pin is tracked along the curve, and a step jumps when every point of the
/// curve within `JUMP · step + slack` of the tracked place along it is farther from the
/// new pin than its nearest point of the whole curve, plus `slack` — or, on a curve that
/// does not cross itself (`crosses` false), when that nearest point is not within that
/// reach of the last. A missing pin (an unassembled pose) restarts the tracking.
fn jumps_along(
    curve: &(Vec<Point>, bool),
    crosses: bool,
    pins: &[Option<Point>],
    steps: &[f64],
    slack: f64,
    cyclic: bool,
) -> usize {
    let (points, closed) = (&curve.0, curve.1);
    let along = arc_coordinates(points, closed);
    let Some(&length) = along.last() else {
        return 0;
    };
    let n = pins.len();
    let count = if cyclic { n } else { n.saturating_sub(1) };
    let mut tracked = pins
        .first()
        .copied()
        .flatten()
        .and_then(|x| nearest_within(points, &along, closed, x, None));
    let mut jumps = 0;
    for (i, step) in steps.iter().enumerate().take(count) {
        let j = (i + 1) % n;
        let Some(x) = pins[j] else {
            tracked = None;
            continue;
        };
        let anywhere = nearest_within(points, &along, closed, x, None);
        let Some((at, _)) = tracked else {
            tracked = anywhere;
            continue;
        };
        let reach = (JUMP * step + slack).min(length);
        if !crosses {
            let moved = anywhere.map_or(0.0, |(to, _)| {
                let d = (to - at).abs();
                if closed {
                    d.min(length - d)
                } else {
                    d
                }
            });
            jumps += usize::from(moved > reach);
            tracked = anywhere;
            continue;
        }
        let near = nearest_within(points, &along, closed, x, Some((at, reach)));
        tracked = match (near, anywhere) {
            (Some(near), Some(best)) if near.1 <= best.1 + slack => Some(near),
            (_, best) => {
                jumps += 1;
                best
            }
        };
    }
    jumps
}

/// The arc length from the first point to each point of a polyline, and (closed) to the
/// first again at the end.
fn arc_coordinates(points: &[Point], closed: bool) -> Vec<f64> {
    let mut along = Vec::with_capacity(points.len() + 1);
    let mut total = 0.0;
    along.push(0.0);
    let ends = if closed {
        points.len()
    } else {
        points.len().saturating_sub(1)
    };
    for i in 0..ends {
        total += (points[(i + 1) % points.len()] - points[i]).norm();
        along.push(total);
    }
    along
}

/// The point of the polyline nearest `x` as its arc coordinate (see [`arc_coordinates`])
/// and distance; with `window = (c, r)`, among the points whose arc coordinate is within
/// `r` of `c` (the shorter way round a closed polyline). `None` when there is none.
fn nearest_within(
    points: &[Point],
    along: &[f64],
    closed: bool,
    x: Point,
    window: Option<(f64, f64)>,
) -> Option<(f64, f64)> {
    let Some((c, r)) = window else {
        let (i, t, y) = nearest_segment(points, closed, x)?;
        return Some((along[i] + t * (along[i + 1] - along[i]), (x - y).norm()));
    };
    let length = *along.last()?;
    let shifts: &[f64] = if closed {
        &[-length, 0.0, length]
    } else {
        &[0.0]
    };
    let mut best: Option<(f64, f64)> = None;
    for i in 0..along.len() - 1 {
        let (a, b) = (points[i], points[(i + 1) % points.len()]);
        let (s0, s1) = (along[i], along[i + 1]);
        for &shift in shifts {
            // The part of the segment inside the window, as fractions of it.
            let (lo, hi) = ((c - r).max(s0 + shift), (c + r).min(s1 + shift));
            if lo > hi {
                continue;
            }
            let span = s1 - s0;
            let (t0, t1) = if span > 0.0 {
                ((lo - s0 - shift) / span, (hi - s0 - shift) / span)
            } else {
                (0.0, 0.0)
            };
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((x - a).dot(&ab) / ab.norm_squared()).clamp(t0, t1)
            } else {
                t0
            };
            let d = (x - (a + ab * t)).norm();
            if best.is_none_or(|(_, e)| d < e) {
                best = Some((s0 + t * span, d));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;
    use std::f64::consts::TAU;

    /// Bernoulli's lemniscate at `t`: it crosses itself at the origin, at `t = π/2, 3π/2`.
    fn lemniscate(t: f64) -> Point {
        let d = 1.0 + t.sin().powi(2);
        Point::new(t.cos() / d, t.sin() * t.cos() / d)
    }

    /// Noisy points along a segment follow a line and an ellipse around the segment, but
    /// not a thin ellipse whose two sides they take by turns, at any scale.
    #[test]
    fn a_path_taking_both_sides_of_a_thin_ellipse_jumps() {
        for scale in [1e-12, 1.0, 1e12] {
            let mut rng = SplitMix64::new(5);
            let sigma = 3e-3;
            let points: Vec<Point> = (0..100)
                .map(|i| {
                    let x = i as f64 / 99.0 - 0.5;
                    Point::new(x + sigma * rng.normal(), sigma * rng.normal()) * scale
                })
                .collect();
            let ellipse = |b: f64| {
                let ring = (0..720)
                    .map(|k| {
                        let t = TAU * k as f64 / 720.0;
                        Point::new(0.6 * t.cos(), b * t.sin()) * scale
                    })
                    .collect::<Vec<_>>();
                (ring, true)
            };
            let line = (
                vec![Point::new(-0.6, 0.0) * scale, Point::new(0.6, 0.0) * scale],
                false,
            );
            let rms = sigma * scale;
            assert_eq!(path_jumps(&points, false, &line, false, rms), 0);
            // Each point nearest the side of the thin ellipse on its own side of the segment.
            let thin = path_jumps(&points, false, &ellipse(1e-3), false, 0.5 * rms);
            assert!(thin > 20, "{scale}: {thin}");
            // The points along one side of a round ellipse, in order.
            let round: Vec<Point> = (0..100)
                .map(|i| {
                    let t = 0.5 * TAU * i as f64 / 99.0;
                    Point::new(0.6 * t.cos() + sigma * rng.normal(), 0.3 * t.sin()) * scale
                })
                .collect();
            assert_eq!(
                path_jumps(&round, false, &ellipse(0.3), false, rms),
                0,
                "{scale}"
            );
        }
    }

    fn steps_of(pins: &[Point]) -> Vec<f64> {
        (0..pins.len())
            .map(|i| (pins[(i + 1) % pins.len()] - pins[i]).norm())
            .collect()
    }

    /// A noisy pin going round a figure eight passes its crossing (poses 25 and 75 are on
    /// it, where noise makes the other pass the nearer as often as not) without a jump, at
    /// any scale; the same pin sent across the crossing to the other pass and back jumps twice.
    #[test]
    fn a_pin_through_a_crossing_follows_and_one_sent_to_the_other_pass_jumps() {
        let mut rng = SplitMix64::new(7);
        for scale in [1e-12, 1.0, 1e12] {
            let curve = (
                (0..512)
                    .map(|k| lemniscate(TAU * k as f64 / 512.0) * scale)
                    .collect(),
                true,
            );
            let sigma = 2e-3 * scale;
            let true_pins: Vec<Point> = (0..100)
                .map(|k| lemniscate(TAU * k as f64 / 100.0) * scale)
                .collect();
            let noisy: Vec<Option<Point>> = true_pins
                .iter()
                .map(|p| Some(p + nalgebra::Vector2::new(rng.normal(), rng.normal()) * sigma))
                .collect();
            let steps = steps_of(&true_pins);
            let slack = 6.0 * sigma;
            assert_eq!(
                jumps_along(&curve, true, &noisy, &steps, slack, true),
                0,
                "at {scale}"
            );
            // Poses 30..=34 placed on the other lobe's mirror point.
            let mut sent = noisy.clone();
            for k in 30..35 {
                sent[k] = Some(Point::new(-true_pins[k].x, true_pins[k].y));
            }
            assert_eq!(
                jumps_along(&curve, true, &sent, &steps, slack, true),
                2,
                "at {scale}"
            );
            // A missing pose restarts the tracking and is not a jump.
            let mut gap = noisy.clone();
            gap[50] = None;
            assert_eq!(
                jumps_along(&curve, true, &gap, &steps, slack, true),
                0,
                "at {scale}"
            );
        }
    }

    /// Across a thin ellipse: a pin that alternates sides every pose jumps at every step,
    /// by either rule; the open count leaves out the closing step.
    #[test]
    fn a_pin_alternating_across_a_thin_ellipse_jumps_at_every_step() {
        let ring: Vec<Point> = (0..720)
            .map(|k| {
                let t = TAU * k as f64 / 720.0;
                Point::new(t.cos(), 0.02 * t.sin())
            })
            .collect();
        let curve = (ring, true);
        let pins: Vec<Option<Point>> = (0..20)
            .map(|k| {
                let x = -0.5 + 0.05 * k as f64;
                let y = if k % 2 == 0 { 0.02 } else { -0.02 } * (1.0 - x * x).sqrt();
                Some(Point::new(x, y))
            })
            .collect();
        let steps = vec![0.05; 20];
        assert_eq!(jumps_along(&curve, false, &pins, &steps, 1e-4, false), 19);
        assert_eq!(jumps_along(&curve, true, &pins, &steps, 1e-4, false), 19);
        // Thinner than the slack, a side change is still a jump on an ellipse, which has
        // no crossing to pass.
        assert_eq!(jumps_along(&curve, false, &pins, &steps, 0.1, false), 19);
        assert_eq!(jumps_along(&curve, false, &[], &[], 1e-4, true), 0);
    }
}
