//! The elliptical trammel's one loop of configurations (the Cardan motion, chapter 8's
//! Table 8.1 line–line pair), parametrized by one angle that turns fully.
//!
//! Pins `P` and `Q` of the moving body, `|P Q| = d`, slide on lines through `O` with unit
//! directions `u` and `v` at the angle `α` (`cos α = u·v`). With `P = O + s u` and
//! `Q = O + t v`, the configurations are the ellipse `s² + t² − 2 s t cos α = d²` of
//! `(s, t)`: by the law of sines in the triangle `O P Q`,
//!
//! `s = (d / sin α) sin ψ`,  `t = (d / sin α) sin(ψ + α)`,
//!
//! one closed loop without dead centres (the two pins' circle of radius `d / (2 sin α)`
//! rolls inside one twice its size). Driving a slider instead stops at each end of its
//! stroke, where the other pin changes side: poses there are out of a slider's reach by
//! any noise at all, and the branch a pose is on is a guess. The angle `ψ` has neither.

use crate::kinematics::geom::{Point, Pose};
use nalgebra::Vector2;

/// An elliptical trammel by its lines' meeting point, their directions and its pins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trammel {
    o: Point,
    u: Vector2<f64>,
    v: Vector2<f64>,
    /// `P` and `Q` in the moving body.
    pins: [Point; 2],
    /// `d / sin α`: the diameter of the pins' circle.
    diameter: f64,
    cos: f64,
    sin: f64,
    /// The angle of `Q − P` in the body.
    body_angle: f64,
}

impl Trammel {
    /// The trammel whose pin `pins[0]` slides on the line through `point` along
    /// `directions[0]`, and `pins[1]` on the one along `directions[1]` through the
    /// lines' meeting point; `None` for parallel lines, coincident pins or values that
    /// are not finite.
    pub fn new(
        points: [Point; 2],
        directions: [Vector2<f64>; 2],
        pins: [Point; 2],
    ) -> Option<Trammel> {
        let (u, v) = (
            directions[0].try_normalize(0.0)?,
            directions[1].try_normalize(0.0)?,
        );
        let sin = u.perp(&v);
        let d = (pins[1] - pins[0]).norm();
        // Lines within 1e-9 rad of parallel do not meet anywhere a mechanism could.
        if !(sin.abs() > 1e-9 && d > 0.0 && d.is_finite()) {
            return None;
        }
        // The meeting point O = a + λ u on the second line: (a + λ u − b) × v = 0.
        let lambda = (points[1] - points[0]).perp(&v) / sin;
        let o = points[0] + u * lambda;
        // With α in (0, π) the second line's direction is taken so that u × v > 0.
        let v = if sin > 0.0 { v } else { -v };
        let (cos, sin) = (u.dot(&v), sin.abs());
        let q = pins[1] - pins[0];
        let out = Trammel {
            o,
            u,
            v,
            pins,
            diameter: d / sin,
            cos,
            sin,
            body_angle: q.y.atan2(q.x),
        };
        [o.x, o.y, out.diameter, out.cos]
            .iter()
            .all(|x| x.is_finite())
            .then_some(out)
    }

    /// The lines' meeting point `O`.
    pub fn center(&self) -> Point {
        self.o
    }

    /// The body pose at the loop angle `psi`.
    pub fn pose(&self, psi: f64) -> Pose {
        let s = self.diameter * psi.sin();
        let t = self.diameter * (psi.sin() * self.cos + psi.cos() * self.sin);
        let (p, q) = (self.o + self.u * s, self.o + self.v * t);
        let theta = (q.y - p.y).atan2(q.x - p.x) - self.body_angle;
        let turned = Pose::new(0.0, 0.0, theta).apply(self.pins[0]);
        Pose::new(p.x - turned.x, p.y - turned.y, theta)
    }

    /// The loop angle of the configuration nearest `target`'s pins: from their offsets
    /// `s, t` along the lines, `ψ = atan2(s sin α, t − s cos α)` (exact on the loop).
    pub fn angle_near(&self, target: &Pose) -> f64 {
        let s = self.u.dot(&(target.apply(self.pins[0]) - self.o));
        let t = self.v.dot(&(target.apply(self.pins[1]) - self.o));
        (s * self.sin).atan2(t - s * self.cos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;
    use std::f64::consts::TAU;

    /// Random trammels at scales 1e-12 to 1e12: every pose puts each pin on its line at
    /// the pins' distance, the loop closes after one turn without a jump, and the angle
    /// found from a pose is the pose's own.
    #[test]
    fn the_loop_keeps_both_pins_on_their_lines_and_its_angle_is_recovered() {
        let mut rng = SplitMix64::new(8);
        for scale in [1e-12, 1.0, 1e12] {
            for _ in 0..20 {
                let mut point = || Point::new(rng.normal() * scale, rng.normal() * scale);
                let points = [point(), point()];
                let pins = [point(), point()];
                let a: f64 = 0.3 + 2.5 * rng.uniform();
                let g = TAU * rng.uniform();
                let directions = [
                    Vector2::new(g.cos(), g.sin()),
                    Vector2::new((g + a).cos(), (g + a).sin()),
                ];
                let tr = Trammel::new(points, directions, pins).unwrap();
                let d = (pins[1] - pins[0]).norm();
                let steps = 400;
                let mut last: Option<Pose> = None;
                for k in 0..=steps {
                    let psi = -3.0 + TAU * k as f64 / steps as f64;
                    let pose = tr.pose(psi);
                    for (pin, dir) in pins.iter().zip(&directions) {
                        let off = (pose.apply(*pin) - tr.center()).perp(dir).abs();
                        assert!(off < 1e-9 * scale, "{off:e} at {scale:e}");
                    }
                    let (p, q) = (pose.apply(pins[0]), pose.apply(pins[1]));
                    assert!(((q - p).norm() - d).abs() < 1e-9 * d);
                    let back = tr.angle_near(&pose);
                    let miss = crate::kinematics::motion::angle_difference(back, psi);
                    assert!(miss.abs() < 1e-7, "{miss:e}");
                    if let Some(l) = last {
                        let jump = (pose.x - l.x).hypot(pose.y - l.y);
                        assert!(jump < 0.1 * tr.diameter, "{jump:e}");
                    }
                    last = Some(pose);
                }
                let (first, end) = (tr.pose(-3.0), tr.pose(-3.0 + TAU));
                assert!((first.x - end.x).hypot(first.y - end.y) < 1e-9 * scale);
            }
        }
        let parallel = [Vector2::new(1.0, 0.0), Vector2::new(-2.0, 0.0)];
        let (o, pins) = (
            [Point::origin(); 2],
            [Point::origin(), Point::new(1.0, 0.0)],
        );
        assert!(Trammel::new(o, parallel, pins).is_none());
    }
}
