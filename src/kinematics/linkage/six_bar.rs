//! Six-bar path generators built on a four-bar: Stephenson III and Watt I.
//!
//! Both start from a [`FourBar`] `A0 A B B0` whose coupler carries a further joint `C`
//! (the four-bar's coupler point). A dyad `C D E` closes a second loop:
//!
//! * **Stephenson III** (`stephenson-iii`): `E` is a third fixed pivot `C0`;
//! * **Watt I** (`watt-i`): `E` is a point of the rocker (a ternary rocker `B0 B E`),
//!
//! and the traced point `P` lies on the dyad's link `C D` (a ternary link `C D P`).
//! Positions come from the four-bar's closed form ([`FourBar::position`]) and one circle
//! intersection by the law of cosines, independently of the general form's dyad solver
//! ([`Linkage`]), which [`SixBar::to_linkage`] feeds and the oracle test compares against.
//!
//! A six-bar here has its crank turning fully and both loops assembled at every input angle:
//! each (four-bar branch, dyad side) is one circuit, traced over `φ ∈ [0, 2π)`. Members
//! with a loop near a toggle (a small transmission angle somewhere over the turn) are
//! filtered by [`SixBar::min_transmission_angle`].

use std::f64::consts::TAU;

use nalgebra::Vector2;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::four_bar::{Branch, FourBar};
use super::general::Linkage;
use crate::error::{Error, Result};
use crate::kinematics::geom::{from_complex, to_complex, Point};

/// Which six-bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SixBarKind {
    /// The dyad runs from the coupler point `C` to a third fixed pivot `C0`.
    StephensonIii,
    /// The dyad joins the coupler point `C` and a point `E` of the rocker.
    WattI,
}

impl SixBarKind {
    /// Both kinds.
    pub const ALL: [SixBarKind; 2] = [SixBarKind::StephensonIii, SixBarKind::WattI];

    /// The stable name (the answers' `type`).
    pub fn name(self) -> &'static str {
        match self {
            SixBarKind::StephensonIii => "stephenson-iii",
            SixBarKind::WattI => "watt-i",
        }
    }
}

/// The side of the line `C → E` on which the dyad's joint `D` is assembled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// `D` left of `C → E` (counter-clockwise from it, seen from `C`).
    Left,
    /// `D` right of `C → E`.
    Right,
}

impl Side {
    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// A Stephenson III or Watt I six-bar (module documentation).
///
/// `four_bar` is the base linkage, its `coupler_point` the joint `C`; `branch` its assembly
/// configuration. `anchor` is `E`: for Stephenson III the fixed pivot `C0` (plane
/// coordinates), for Watt I the rocker point in the rocker frame (origin `B0`, x-axis from
/// `B0` toward `B`). `link_c = |C D|`, `link_e = |E D|`, `side` where `D` lies, and `point`
/// the traced point `P` in the frame of link `C D` (origin `C`, x-axis from `C` toward `D`),
/// in the same length unit as the rest.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SixBar {
    /// Stephenson III or Watt I.
    pub kind: SixBarKind,
    /// The base four-bar `A0 A B B0` with `C` as its coupler point.
    pub four_bar: FourBar,
    /// The base four-bar's assembly branch.
    pub branch: Branch,
    /// `E`: the pivot `C0` (Stephenson III) or the rocker point in the rocker frame (Watt I).
    pub anchor: [f64; 2],
    /// `|C D|`.
    pub link_c: f64,
    /// `|E D|`.
    pub link_e: f64,
    /// Where `D` lies relative to `C → E`.
    pub side: Side,
    /// The traced point `P` in the frame of link `C D`.
    pub point: [f64; 2],
}

/// Every joint of a six-bar at one input angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SixBarPosition {
    /// The crank-coupler joint.
    pub a: Point,
    /// The coupler-rocker joint.
    pub b: Point,
    /// The coupler's third joint (the dyad's first end).
    pub c: Point,
    /// The dyad's second end: the pivot `C0` or the rocker's third joint.
    pub e: Point,
    /// The dyad's middle joint.
    pub d: Point,
    /// The traced point.
    pub p: Point,
}

/// One circuit of a six-bar, sampled uniformly over a full turn of the crank.
#[derive(Clone, Debug, PartialEq)]
pub struct SixBarCircuit {
    /// The traced point at each sample (closed implicitly).
    pub points: Vec<Point>,
    /// The input angle `φ` (relative to the ground line) of each sample.
    pub input_angles: Vec<f64>,
}

impl SixBar {
    /// Checks that every number is finite and every dyad length positive (the four-bar
    /// checks its own); errors with [`Error::InvalidMechanism`] naming the field.
    pub fn validate(&self) -> Result<()> {
        self.four_bar.validate()?;
        let numbers = [
            ("anchor x", self.anchor[0]),
            ("anchor y", self.anchor[1]),
            ("link_c", self.link_c),
            ("link_e", self.link_e),
            ("point u", self.point[0]),
            ("point v", self.point[1]),
        ];
        if let Some((name, x)) = numbers.iter().find(|(_, x)| !x.is_finite()) {
            return Err(Error::InvalidMechanism(format!(
                "{}: {name} = {x} is not finite",
                self.kind.name()
            )));
        }
        let scale = self.scale();
        for (name, x) in [("link_c", self.link_c), ("link_e", self.link_e)] {
            if x <= 1e-12 * scale {
                return Err(Error::InvalidMechanism(format!(
                    "{}: {name} = {x} must be positive",
                    self.kind.name()
                )));
            }
        }
        Ok(())
    }

    /// The largest length of the linkage (for relative tolerances).
    fn scale(&self) -> f64 {
        let f = &self.four_bar;
        [
            f.ground_length(),
            f.crank,
            f.coupler,
            f.rocker,
            self.link_c.abs(),
            self.link_e.abs(),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }

    /// Every joint at input angle `phi` (relative to the ground line); `None` where either
    /// loop does not close.
    pub fn position(&self, phi: f64) -> Option<SixBarPosition> {
        let at = self.four_bar.position(phi, self.branch)?;
        let (e, d, p) = self.dyad(at.b, at.coupler_point)?;
        Some(SixBarPosition {
            a: at.a,
            b: at.b,
            c: at.coupler_point,
            e,
            d,
            p,
        })
    }

    /// The dyad's joints `E`, `D` and the traced point `P` where the base four-bar's joint
    /// `B` and coupler point `C` are `b` and `c`; `None` where the dyad does not close.
    fn dyad(&self, b: Point, c: Point) -> Option<(Point, Point, Point)> {
        let [_, b0] = self.four_bar.ground;
        let e = match self.kind {
            SixBarKind::StephensonIii => Point::new(self.anchor[0], self.anchor[1]),
            SixBarKind::WattI => {
                let rocker = to_complex(b) - to_complex(b0);
                let frame = rocker / rocker.norm();
                from_complex(
                    to_complex(b0) + frame * Complex64::new(self.anchor[0], self.anchor[1]),
                )
            }
        };
        let d = law_of_cosines(c, e, self.link_c, self.link_e, self.side)?;
        let along = to_complex(d) - to_complex(c);
        let frame = along / along.norm();
        let p = from_complex(to_complex(c) + frame * Complex64::new(self.point[0], self.point[1]));
        Some((e, d, p))
    }

    /// The joints at `phi` in the general form's order ([`SixBar::to_linkage`]).
    pub fn joints(&self, phi: f64) -> Option<Vec<Point>> {
        let at = self.position(phi)?;
        let [a0, b0] = self.four_bar.ground;
        Some(match self.kind {
            SixBarKind::StephensonIii => vec![a0, b0, at.e, at.a, at.b, at.c, at.d, at.p],
            SixBarKind::WattI => vec![a0, b0, at.a, at.b, at.c, at.e, at.d, at.p],
        })
    }

    /// The general form at input angle 0 (README, "The general linkage form"); `None`
    /// where the linkage does not assemble there.
    ///
    /// Stephenson III: joints `[A0, B0, C0, A, B, C, D, P]`, fixed `[0, 1, 2]`, crank
    /// `[0, 3]`, dyads `[[4, 3, 1], [5, 3, 4], [6, 5, 2], [7, 5, 6]]`, point 7. Watt I: joints
    /// `[A0, B0, A, B, C, E, D, P]`, fixed `[0, 1]`, crank `[0, 2]`, dyads `[[3, 2, 1],
    /// [4, 2, 3], [5, 3, 1], [6, 4, 5], [7, 4, 6]]`, point 7.
    pub fn to_linkage(&self) -> Option<Linkage> {
        self.linkage_at(0.0)
    }

    /// The general form with its reference at input angle `phi`.
    pub fn linkage_at(&self, phi: f64) -> Option<Linkage> {
        let joints = self.joints(phi)?.iter().map(|p| [p.x, p.y]).collect();
        let (fixed, crank, dyads) = match self.kind {
            SixBarKind::StephensonIii => (
                vec![0, 1, 2],
                [0, 3],
                vec![[4, 3, 1], [5, 3, 4], [6, 5, 2], [7, 5, 6]],
            ),
            SixBarKind::WattI => (
                vec![0, 1],
                [0, 2],
                vec![[3, 2, 1], [4, 2, 3], [5, 3, 1], [6, 4, 5], [7, 4, 6]],
            ),
        };
        Some(Linkage {
            joints,
            fixed,
            crank,
            dyads,
            point: 7,
        })
    }

    /// The circuit on this branch and side, `samples` input angles `φ_k = 2πk / samples`;
    /// `None` unless the crank turns fully with both loops closed at every sample.
    pub fn circuit(&self, samples: usize) -> Option<SixBarCircuit> {
        if samples == 0 || !self.four_bar.input_ranges().first()?.is_full() {
            return None;
        }
        let mut circuit = SixBarCircuit {
            points: Vec::with_capacity(samples),
            input_angles: Vec::with_capacity(samples),
        };
        // The four-bar's turn traced at once; each sample as `position` gives it, to the bit.
        for (k, at) in self.four_bar.full_turn(samples, self.branch).enumerate() {
            let (b, c) = at?;
            circuit.points.push(self.dyad(b, c)?.2);
            circuit.input_angles.push(TAU * k as f64 / samples as f64);
        }
        Some(circuit)
    }

    /// This six-bar with its dimension `j` moved by `h`, the fifteen in the order of
    /// [`SixBar::circuit_point_gradients`]: the four-bar's pivots (four coordinates), crank,
    /// coupler, rocker and coupler point (two), then the anchor (two), `link_c`, `link_e`
    /// and the point (two).
    pub fn moved(&self, j: usize, h: f64) -> SixBar {
        let mut s = *self;
        match j {
            0..=8 => s.four_bar = s.four_bar.moved(j, h),
            9 => s.anchor[0] += h,
            10 => s.anchor[1] += h,
            11 => s.link_c += h,
            12 => s.link_e += h,
            13 => s.point[0] += h,
            _ => s.point[1] += h,
        }
        s
    }

    /// The traced point at each fractional sample `s` of `places` (`0 <= s < samples`) of
    /// [`SixBar::circuit`] traced with `samples` points (input angle `φ = 2π s / samples`),
    /// with its derivatives with respect to the fifteen dimensions in the order
    /// `A0.x, A0.y, B0.x, B0.y`, crank, coupler, rocker, `u, v` (the joint `C`), the anchor's
    /// two coordinates, `link_c`, `link_e`, the point's two coordinates, the place held: the
    /// last six by forward differences of the dyad alone on the four-bar's position, the
    /// first nine by forward differences of the whole position, each of step `h`. `None`
    /// where a place or step does not assemble.
    pub fn circuit_point_gradients(
        &self,
        samples: usize,
        places: &[f64],
        h: f64,
    ) -> Option<Vec<(Point, [Vector2<f64>; 15])>> {
        if samples == 0 {
            return None;
        }
        let stepped: Vec<SixBar> = (0..9).map(|j| self.moved(j, h)).collect();
        let dyads: [SixBar; 6] = std::array::from_fn(|j| self.moved(9 + j, h));
        places
            .iter()
            .map(|&s| {
                let phi = TAU * s / samples as f64;
                let at = self.four_bar.position(phi, self.branch)?;
                let p = self.dyad(at.b, at.coupler_point)?.2;
                let mut gradient = [Vector2::zeros(); 15];
                for (d, l) in gradient.iter_mut().zip(&stepped) {
                    *d = (l.position(phi)?.p - p) / h;
                }
                for (d, l) in gradient[9..].iter_mut().zip(&dyads) {
                    *d = (l.dyad(at.b, at.coupler_point)?.2 - p) / h;
                }
                Some((p, gradient))
            })
            .collect()
    }

    /// The smallest transmission angle of either loop over `samples` input angles of a full
    /// turn, in `[0, π/2]` radians: the angle at `B` between the coupler and the rocker, and
    /// at `D` between the dyad's two links, each measured from the nearer toggle (0 or π).
    /// `None` where the linkage does not assemble at some sample.
    pub fn min_transmission_angle(&self, samples: usize) -> Option<f64> {
        let [_, b0] = self.four_bar.ground;
        let mut least = std::f64::consts::FRAC_PI_2;
        for k in 0..samples.max(1) {
            let at = self.position(TAU * k as f64 / samples.max(1) as f64)?;
            least = least
                .min(transmission(at.a - at.b, b0 - at.b))
                .min(transmission(at.c - at.d, at.e - at.d));
        }
        Some(least)
    }

    /// The image under `z ↦ s z + c` (a rotation and scale `s`, a translation `c`): every
    /// length scaled by `|s|`, frames turning with the mechanism.
    pub fn transformed(&self, s: Complex64, c: Complex64) -> Result<SixBar> {
        let k = s.norm();
        let four_bar = self.four_bar.transformed(s, c)?;
        let anchor = match self.kind {
            SixBarKind::StephensonIii => {
                let e = s * Complex64::new(self.anchor[0], self.anchor[1]) + c;
                [e.re, e.im]
            }
            SixBarKind::WattI => [k * self.anchor[0], k * self.anchor[1]],
        };
        let six_bar = SixBar {
            four_bar,
            anchor,
            link_c: k * self.link_c,
            link_e: k * self.link_e,
            point: [k * self.point[0], k * self.point[1]],
            ..*self
        };
        six_bar.validate()?;
        Ok(six_bar)
    }
}

/// The angle between `u` and `w`, measured from the nearer of 0 and π.
fn transmission(u: Vector2<f64>, w: Vector2<f64>) -> f64 {
    let angle = u.perp(&w).abs().atan2(u.dot(&w));
    angle.min(std::f64::consts::PI - angle)
}

/// The point at distance `rc` from `c` and `re` from `e` on `side` of `c → e`, by the law of
/// cosines at `c`; `None` where the circles do not meet.
fn law_of_cosines(c: Point, e: Point, rc: f64, re: f64, side: Side) -> Option<Point> {
    let ce = to_complex(e) - to_complex(c);
    let d = ce.norm();
    if d <= 1e-12 * (rc + re) {
        return None;
    }
    let cos_angle = (rc * rc + d * d - re * re) / (2.0 * rc * d);
    if !(-1.0..=1.0).contains(&cos_angle) {
        return None;
    }
    let angle = side.sign() * cos_angle.acos();
    Some(from_complex(
        to_complex(c) + ce / d * Complex64::from_polar(rc, angle),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded generator (SplitMix64) for reproducible random linkages.
    struct Seeded(u64);

    impl Seeded {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    /// A random six-bar of `kind` in a random frame whose crank turns fully with both loops'
    /// transmission angles at least 15° (drawn until one is found).
    fn random(kind: SixBarKind, rng: &mut Seeded) -> SixBar {
        loop {
            let ground = [
                Point::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)),
                Point::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)),
            ];
            let l1 = (ground[1] - ground[0]).norm();
            let Ok(four_bar) = FourBar::new(
                ground,
                l1 * rng.range(0.15, 0.6),
                l1 * rng.range(0.5, 2.5),
                l1 * rng.range(0.5, 2.5),
                [l1 * rng.range(-1.5, 1.5), l1 * rng.range(-1.5, 1.5)],
            ) else {
                continue;
            };
            let anchor = match kind {
                SixBarKind::StephensonIii => [rng.range(-4.0, 4.0), rng.range(-4.0, 4.0)],
                SixBarKind::WattI => [l1 * rng.range(-1.5, 1.5), l1 * rng.range(-1.5, 1.5)],
            };
            let six_bar = SixBar {
                kind,
                four_bar,
                branch: if rng.next() < 0.5 {
                    Branch::Plus
                } else {
                    Branch::Minus
                },
                anchor,
                link_c: l1 * rng.range(0.5, 3.0),
                link_e: l1 * rng.range(0.5, 3.0),
                side: if rng.next() < 0.5 {
                    Side::Left
                } else {
                    Side::Right
                },
                point: [l1 * rng.range(-1.5, 1.5), l1 * rng.range(-1.5, 1.5)],
            };
            if six_bar.validate().is_ok()
                && six_bar
                    .min_transmission_angle(360)
                    .is_some_and(|m| m >= 15f64.to_radians())
            {
                return six_bar;
            }
        }
    }

    #[test]
    fn the_general_solver_agrees_with_the_six_bar_closed_form() {
        let mut rng = Seeded(34);
        for kind in SixBarKind::ALL {
            for trial in 0..25 {
                let six_bar = random(kind, &mut rng);
                let reference = rng.range(0.0, TAU);
                let linkage = six_bar.linkage_at(reference).unwrap();
                linkage.validate().unwrap();
                assert_eq!(linkage.point, 7);
                for k in 0..16 {
                    let turn = rng.range(0.0, TAU);
                    let ours = six_bar.joints(reference + turn).unwrap();
                    let general = linkage.positions(turn).unwrap();
                    for (j, (p, q)) in ours.iter().zip(&general).enumerate() {
                        assert!(
                            (p - q).norm() < 1e-9,
                            "{kind:?} trial {trial} angle {k} joint {j}: {p} vs {q}"
                        );
                    }
                }
                // The general trace turns fully and visits the same circuit sample by sample.
                let samples = 360;
                let trace = linkage.circuit(samples).unwrap();
                assert!(trace.full_rotation, "{kind:?} trial {trial}");
                let theirs = trace.points(linkage.point);
                assert_eq!(theirs.len(), samples);
                for (k, q) in theirs.iter().enumerate() {
                    let angle = reference + TAU * k as f64 / samples as f64;
                    let p = six_bar.position(angle).unwrap().p;
                    assert!((p - q).norm() < 1e-9, "{kind:?} trial {trial} sample {k}");
                }
                // And the form at input 0 traces the six-bar's own circuit.
                let ours = six_bar.circuit(samples).unwrap();
                let from_zero = six_bar.to_linkage().unwrap().circuit(samples).unwrap();
                for (k, (p, q)) in ours.points.iter().zip(&from_zero.points(7)).enumerate() {
                    assert!((p - q).norm() < 1e-9, "{kind:?} trial {trial} sample {k}");
                }
            }
        }
    }

    #[test]
    fn circuit_points_are_the_traced_samples_and_their_gradients_the_differences() {
        let mut rng = Seeded(12);
        let samples = 97;
        for kind in SixBarKind::ALL {
            for trial in 0..10 {
                let six_bar = random(kind, &mut rng);
                let c = six_bar.circuit(samples).unwrap();
                let places: Vec<f64> = (0..samples).map(|k| k as f64).collect();
                let at = six_bar
                    .circuit_point_gradients(samples, &places, 1e-7)
                    .unwrap();
                for (k, (p, _)) in at.iter().enumerate() {
                    assert_eq!(*p, c.points[k], "{kind:?} {trial} {k}");
                    let phi = TAU * k as f64 / samples as f64;
                    assert_eq!(c.points[k], six_bar.position(phi).unwrap().p);
                    assert_eq!(c.input_angles[k], phi);
                }
                let stepped = |j: usize, h: f64| six_bar.moved(j, h);
                for place in [0.5, 3.3, 40.0, 77.25, 96.9] {
                    let (p, gradient) = six_bar
                        .circuit_point_gradients(samples, &[place], 1e-7)
                        .unwrap()[0];
                    let phi = TAU * place / samples as f64;
                    assert_eq!(p, six_bar.position(phi).unwrap().p);
                    for (j, d) in gradient.iter().enumerate() {
                        let h = 1e-5;
                        let ahead = stepped(j, h).position(phi).unwrap().p;
                        let behind = stepped(j, -h).position(phi).unwrap().p;
                        let central = (ahead - behind) / (2.0 * h);
                        assert!(
                            (d - central).norm() < 1e-4 * (1.0 + central.norm()),
                            "{kind:?} {trial} {place} {j}: {d:?} {central:?}"
                        );
                    }
                }
            }
        }
        // A dyad that never closes has no gradients.
        let short = SixBar {
            link_c: 1e-3,
            link_e: 1e-3,
            ..random(SixBarKind::WattI, &mut rng)
        };
        assert!(short.circuit_point_gradients(64, &[1.0], 1e-7).is_none());
    }

    #[test]
    fn circuits_are_continuous() {
        let mut rng = Seeded(6);
        for kind in SixBarKind::ALL {
            for trial in 0..25 {
                let six_bar = random(kind, &mut rng);
                let samples = 720;
                let points = six_bar.circuit(samples).unwrap().points;
                let perimeter: f64 = (0..samples)
                    .map(|k| (points[(k + 1) % samples] - points[k]).norm())
                    .sum();
                let jump = (0..samples)
                    .map(|k| (points[(k + 1) % samples] - points[k]).norm())
                    .fold(0.0, f64::max);
                assert!(
                    jump <= 6.0 * perimeter / samples as f64,
                    "{kind:?} {trial}: jump {jump} against spacing {}",
                    perimeter / samples as f64
                );
            }
        }
    }

    #[test]
    fn the_other_side_is_another_circuit_and_a_toggle_is_refused() {
        let mut rng = Seeded(7);
        let six_bar = random(SixBarKind::StephensonIii, &mut rng);
        let other = SixBar {
            side: six_bar.side.other(),
            ..six_bar
        };
        let (p, q) = (six_bar.position(0.4).unwrap(), other.position(0.4).unwrap());
        assert!((p.c - q.c).norm() < 1e-12 && (p.d - q.d).norm() > 1e-6);
        // A dyad too short to reach the pivot never closes.
        let short = SixBar {
            link_c: 1e-3,
            link_e: 1e-3,
            ..six_bar
        };
        assert!(short.circuit(64).is_none());
        assert!(short.min_transmission_angle(64).is_none());
        let bad = SixBar {
            link_e: -1.0,
            ..six_bar
        };
        assert!(bad.validate().unwrap_err().to_string().contains("link_e"));
    }

    #[test]
    fn a_similarity_moves_the_traced_curve_with_it() {
        let mut rng = Seeded(8);
        for kind in SixBarKind::ALL {
            let six_bar = random(kind, &mut rng);
            let (s, c) = (Complex64::new(0.6, -1.3), Complex64::new(2.0, 0.5));
            let moved = six_bar.transformed(s, c).unwrap();
            for k in 0..12 {
                let phi = k as f64 * 0.5;
                let p = six_bar.position(phi).unwrap().p;
                let q = moved.position(phi).unwrap().p;
                let image = from_complex(s * to_complex(p) + c);
                assert!((image - q).norm() < 1e-9, "{kind:?} {k}");
            }
        }
    }

    #[test]
    fn serde_names_the_kind() {
        let mut rng = Seeded(9);
        let six_bar = random(SixBarKind::WattI, &mut rng);
        let json = serde_json::to_value(six_bar).unwrap();
        assert_eq!(json["kind"], "watt-i");
        let back: SixBar = serde_json::from_value(json).unwrap();
        assert_eq!(back, six_bar);
    }
}
