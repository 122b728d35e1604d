//! The general form of a planar revolute linkage (the README's contract): its joints at a
//! reference input angle, which of them are fixed, the crank, the dyads in solving order
//! and the traced joint. Every link length follows from the reference positions, and every
//! dyad's assembly side from the orientation of its triangle there, so one short solver
//! (two circle intersections per dyad) re-simulates any linkage kinatlas answers with.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use super::four_bar::{Branch, FourBar};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;

/// The most joints a linkage in the general form may have.
pub const MAX_JOINTS: usize = 64;

/// A dyad's triangle whose signed area, relative to its longer side squared, is below this
/// at the reference is flat: its side is then taken from the input's direction of motion
/// as the trace continues (the root nearest the previous position).
const FLAT: f64 = 1e-9;

/// A planar revolute linkage in the general form (README, "The general linkage form").
///
/// `joints[i]` is joint `i` at the reference input angle; `fixed` lists the ground pivots;
/// `crank = [pivot, joint]` turns `joint` about the fixed `pivot`; each dyad
/// `[new, from, to]` places joint `new` from the two known joints `from` and `to`, at its
/// reference distances from them and on the side of the line `from → to` where it lies at
/// the reference; `point` is the traced joint. A rigid body with more than two joints (a
/// coupler with its coupler point, a ternary link) is a dyad per further joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Linkage {
    /// Every joint's position at the reference input angle.
    pub joints: Vec<[f64; 2]>,
    /// The fixed joints (ground pivots).
    pub fixed: Vec<usize>,
    /// `[pivot, joint]`: the crank turns `joint` about the fixed `pivot`.
    pub crank: [usize; 2],
    /// `[new, from, to]` in solving order.
    pub dyads: Vec<[usize; 3]>,
    /// The traced joint.
    pub point: usize,
}

/// One dyad's dimensions as the reference positions give them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Dyad {
    new: usize,
    from: usize,
    to: usize,
    /// `|new − from|`.
    r_from: f64,
    /// `|new − to|`.
    r_to: f64,
    /// `+1` when `new` lies left of `from → to` at the reference, `−1` right, `0` flat.
    side: f64,
}

/// A linkage's joints along a continuous trace of its input.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Crank rotation from the reference of each sample (radians).
    pub input_angles: Vec<f64>,
    /// Every joint's position at each sample.
    pub positions: Vec<Vec<Point>>,
    /// True when the crank turned fully round without a toggle.
    pub full_rotation: bool,
}

impl Trace {
    /// The traced joint's path.
    pub fn points(&self, point: usize) -> Vec<Point> {
        self.positions.iter().map(|joints| joints[point]).collect()
    }
}

impl Linkage {
    /// The general form of a four-bar at input angle `phi` on `branch`: joints
    /// `[A0, B0, A, B, P]`, fixed `[0, 1]`, crank `[0, 2]`, dyads `[[3, 2, 1], [4, 2, 3]]`,
    /// point 4. `None` where the four-bar does not assemble at `phi`.
    pub fn of_four_bar(four_bar: &FourBar, phi: f64, branch: Branch) -> Option<Linkage> {
        let at = four_bar.position(phi, branch)?;
        let [a0, b0] = four_bar.ground;
        let xy = |p: Point| [p.x, p.y];
        Some(
            Linkage {
                joints: vec![xy(a0), xy(b0), xy(at.a), xy(at.b), xy(at.coupler_point)],
                fixed: vec![0, 1],
                crank: [0, 2],
                dyads: vec![[3, 2, 1], [4, 2, 3]],
                point: 4,
            }
            .with_coincident_point_merged(),
        )
    }

    /// The linkage with a traced point that lies on a joint it is solved from (a coupler
    /// point at `A` or `B`) traced on that joint instead: its last dyad, which would have
    /// a link of zero length, dropped. Unchanged otherwise.
    pub fn with_coincident_point_merged(mut self) -> Linkage {
        let last = self.joints.len() - 1;
        let Some(&[new, from, to]) = self.dyads.last() else {
            return self;
        };
        if self.point != last || new != last {
            return self;
        }
        let p = |i: usize| Point::new(self.joints[i][0], self.joints[i][1]);
        let scale = (0..self.joints.len())
            .map(|i| (p(i) - p(0)).norm())
            .fold(0.0, f64::max);
        if let Some(on) = [from, to]
            .into_iter()
            .find(|&j| (p(j) - p(new)).norm() <= 1e-12 * scale)
        {
            self.joints.pop();
            self.dyads.pop();
            self.point = on;
        }
        self
    }

    /// Check the form: a bounded number of finite joints, every joint placed exactly once
    /// (fixed, the crank's joint or one dyad's new joint) and only from joints placed
    /// before it, no link of zero length. Errors name the offending entry.
    pub fn validate(&self) -> Result<()> {
        self.dyads().map(|_| ())
    }

    /// The dyads' dimensions, after [`validate`](Self::validate)'s checks.
    fn dyads(&self) -> Result<Vec<Dyad>> {
        let n = self.joints.len();
        fn bad<T>(what: String) -> Result<T> {
            Err(Error::InvalidMechanism(format!("linkage: {what}")))
        }
        if n < 3 {
            return bad(format!("{n} joints; a linkage needs at least 3"));
        }
        if n > MAX_JOINTS {
            return bad(format!("{n} joints; at most {MAX_JOINTS} are accepted"));
        }
        if let Some(i) = self
            .joints
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return bad(format!("joint {i} is not finite"));
        }
        let p = |i: usize| Point::new(self.joints[i][0], self.joints[i][1]);
        let scale = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| (p(i) - p(j)).norm())
            .fold(0.0, f64::max);
        if scale == 0.0 {
            return bad("every joint is at the same place".into());
        }
        let mut known = vec![false; n];
        let place = |known: &mut [bool], i: usize, role: &str| -> Result<()> {
            if i >= n {
                return bad(format!("{role} names joint {i}, but there are {n}"));
            }
            if known[i] {
                return bad(format!("joint {i} is placed twice (again as {role})"));
            }
            known[i] = true;
            Ok(())
        };
        for &f in &self.fixed {
            place(&mut known, f, "fixed")?;
        }
        let [pivot, driven] = self.crank;
        if !self.fixed.contains(&pivot) {
            return bad(format!("the crank's pivot {pivot} is not fixed"));
        }
        place(&mut known, driven, "the crank's joint")?;
        if (p(driven) - p(pivot)).norm() <= 1e-12 * scale {
            return bad("the crank has zero length".into());
        }
        let mut dyads = Vec::with_capacity(self.dyads.len());
        for (k, &[new, from, to]) in self.dyads.iter().enumerate() {
            for j in [from, to] {
                if j >= n || !known[j] {
                    return bad(format!(
                        "dyad {k} is solved from joint {j}, which is not placed before it"
                    ));
                }
            }
            if from == to {
                return bad(format!("dyad {k} is solved from joint {from} twice"));
            }
            place(&mut known, new, &format!("dyad {k}'s new joint"))?;
            let (a, b, c) = (p(from), p(to), p(new));
            let (r_from, r_to) = ((c - a).norm(), (c - b).norm());
            if r_from.min(r_to).min((b - a).norm()) <= 1e-12 * scale {
                return bad(format!("dyad {k} has a link of zero length"));
            }
            let area = (b - a).perp(&(c - a)) / r_from.max(r_to).max((b - a).norm()).powi(2);
            let side = if area.abs() < FLAT {
                0.0
            } else {
                area.signum()
            };
            dyads.push(Dyad {
                new,
                from,
                to,
                r_from,
                r_to,
                side,
            });
        }
        if let Some(i) = known.iter().position(|k| !k) {
            return bad(format!("joint {i} is never placed"));
        }
        if self.point >= n {
            return bad(format!("the traced point {} is not a joint", self.point));
        }
        Ok(dyads)
    }

    /// Every link as `[joint, joint]` (the crank, then each dyad's two), for drawing.
    pub fn links(&self) -> Vec<[usize; 2]> {
        let mut links = vec![self.crank];
        for &[new, from, to] in &self.dyads {
            links.push([from, new]);
            links.push([to, new]);
        }
        links
    }

    /// The moving links as the joints each carries, for drawing: bars (the crank and each
    /// dyad's two) that close a triangle are one rigid body (a coupler with its coupler
    /// point, a ternary link), and triangles sharing a bar are one body too. In order of
    /// each body's first bar in [`links`](Self::links) (the crank's body first), each
    /// body's joints ascending; a body with two or more fixed joints is part of the ground
    /// and left out.
    pub fn bodies(&self) -> Vec<Vec<usize>> {
        let bars = self.links();
        let mut owner: Vec<usize> = (0..bars.len()).collect();
        fn root(owner: &mut [usize], mut i: usize) -> usize {
            while owner[i] != i {
                owner[i] = owner[owner[i]];
                i = owner[i];
            }
            i
        }
        let same = |a: [usize; 2], b: [usize; 2]| a == b || a == [b[1], b[0]];
        for i in 0..bars.len() {
            for j in i + 1..bars.len() {
                // Two bars sharing a joint, and a third joining their other ends.
                let [a, b] = bars[i];
                let [c, d] = bars[j];
                let ends = if a == c {
                    [b, d]
                } else if a == d {
                    [b, c]
                } else if b == c {
                    [a, d]
                } else if b == d {
                    [a, c]
                } else {
                    continue;
                };
                if let Some(k) = bars.iter().position(|&bar| same(bar, ends)) {
                    for other in [j, k] {
                        let (ri, ro) = (root(&mut owner, i), root(&mut owner, other));
                        owner[ri.max(ro)] = ri.min(ro);
                    }
                }
            }
        }
        let mut bodies: Vec<(usize, Vec<usize>)> = Vec::new();
        for (i, bar) in bars.iter().enumerate() {
            let r = root(&mut owner, i);
            match bodies.iter_mut().find(|(first, _)| *first == r) {
                Some((_, joints)) => joints.extend(bar),
                None => bodies.push((r, bar.to_vec())),
            }
        }
        bodies
            .into_iter()
            .map(|(_, mut joints)| {
                joints.sort_unstable();
                joints.dedup();
                joints
            })
            .filter(|joints| joints.iter().filter(|j| self.fixed.contains(j)).count() < 2)
            .collect()
    }

    /// Every joint at crank rotation `angle` from the reference, each dyad on its
    /// reference side. `None` where some dyad does not close (or the form is invalid).
    pub fn positions(&self, angle: f64) -> Option<Vec<Point>> {
        let dyads = self.dyads().ok()?;
        let sides: Vec<f64> = dyads.iter().map(|d| d.side).collect();
        self.solve(&dyads, angle, &sides, None)
    }

    /// The joints at `angle` with the given dyad sides; a flat side (0) takes the root
    /// nearest `near`'s position (or the left one without it).
    fn solve(
        &self,
        dyads: &[Dyad],
        angle: f64,
        sides: &[f64],
        near: Option<&[Point]>,
    ) -> Option<Vec<Point>> {
        let mut at: Vec<Point> = self.joints.iter().map(|p| Point::new(p[0], p[1])).collect();
        let [pivot, driven] = self.crank;
        let (s, c) = angle.sin_cos();
        let arm = at[driven] - at[pivot];
        at[driven] =
            at[pivot] + nalgebra::Vector2::new(c * arm.x - s * arm.y, s * arm.x + c * arm.y);
        for (d, &side) in dyads.iter().zip(sides) {
            let [left, right] = intersections(at[d.from], at[d.to], d.r_from, d.r_to)?;
            at[d.new] = if side > 0.0 {
                left
            } else if side < 0.0 {
                right
            } else if (left - right).norm() <= FLAT.sqrt() * (d.r_from + d.r_to) {
                // In line with the two at the reference and still (a rigid body's third
                // joint on the line of its two): on the line, not the round-off's
                // square root off it.
                Point::from(0.5 * (left.coords + right.coords))
            } else {
                let previous = near.map_or(left, |q| q[d.new]);
                if (left - previous).norm() <= (right - previous).norm() {
                    left
                } else {
                    right
                }
            };
        }
        Some(at)
    }

    /// The circuit through the reference configuration, traced continuously with
    /// `samples` steps of the crank per turn: the crank turns forward until it has turned
    /// fully round or a dyad reaches a toggle (its two circles touch); there the dyad
    /// changes side and the crank turns back, until the trace returns to the reference
    /// configuration. `None` for an invalid form or a reference that does not close.
    pub fn circuit(&self, samples: usize) -> Option<Trace> {
        let dyads = self.dyads().ok()?;
        let samples = samples.max(8);
        let step = TAU / samples as f64;
        let mut sides: Vec<f64> = dyads.iter().map(|d| d.side).collect();
        let reference = self.solve(&dyads, 0.0, &sides, None)?;
        let mut trace = Trace {
            input_angles: vec![0.0],
            positions: vec![reference],
            full_rotation: false,
        };
        let (mut angle, mut direction) = (0.0f64, 1.0f64);
        // Two turns' worth of steps bound a rocking circuit's way out and back.
        for _ in 0..4 * samples {
            let previous = trace.positions.last()?.clone();
            match self.solve(&dyads, angle + direction * step, &sides, Some(&previous)) {
                Some(next) => {
                    angle += direction * step;
                    if direction > 0.0 && angle >= TAU - 0.5 * step && !flipped(&sides, &dyads) {
                        trace.full_rotation = true;
                        return Some(trace);
                    }
                    trace.input_angles.push(angle);
                    trace.positions.push(next);
                }
                None => {
                    // A toggle between `angle` and the next step: bisect onto it, then
                    // change the side of every dyad that no longer closes.
                    let (mut lo, mut hi) = (0.0, step);
                    for _ in 0..50 {
                        let mid = 0.5 * (lo + hi);
                        if self
                            .solve(&dyads, angle + direction * mid, &sides, Some(&previous))
                            .is_some()
                        {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    let toggle = angle + direction * lo;
                    let at = self.solve(&dyads, toggle, &sides, Some(&previous))?;
                    for (k, d) in dyads.iter().enumerate() {
                        let reach = (at[d.to] - at[d.from]).norm();
                        let slack =
                            (d.r_from + d.r_to - reach).min(reach - (d.r_from - d.r_to).abs());
                        if slack <= 1e-6 * (d.r_from + d.r_to) && sides[k] != 0.0 {
                            sides[k] = -sides[k];
                        }
                    }
                    trace.input_angles.push(toggle);
                    trace.positions.push(at);
                    angle = toggle;
                    direction = -direction;
                }
            }
            if direction > 0.0 && angle.abs() < 0.5 * step && !flipped(&sides, &dyads) {
                trace.input_angles.pop();
                trace.positions.pop();
                return Some(trace);
            }
        }
        Some(trace)
    }
}

/// True when some dyad is on the other side than at the reference.
fn flipped(sides: &[f64], dyads: &[Dyad]) -> bool {
    sides.iter().zip(dyads).any(|(s, d)| *s != d.side)
}

/// The two intersections of the circles about `a` (radius `ra`) and `b` (radius `rb`):
/// `[left, right]` of the line `a → b`. A touching pair (round-off past tangency within
/// 1e-12 of the sizes) gives the tangent point twice.
fn intersections(a: Point, b: Point, ra: f64, rb: f64) -> Option<[Point; 2]> {
    let ab = b - a;
    let d2 = ab.norm_squared();
    if d2 == 0.0 {
        return None;
    }
    let along = (d2 + ra * ra - rb * rb) / (2.0 * d2);
    let mut h2 = ra * ra / d2 - along * along;
    if h2 < 0.0 {
        if h2 < -1e-12 * (ra + rb).powi(2) / d2 {
            return None;
        }
        h2 = 0.0;
    }
    let foot = a + ab * along;
    let up = nalgebra::Vector2::new(-ab.y, ab.x) * h2.sqrt();
    Some([foot + up, foot - up])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::Grashof;

    fn four_bar() -> FourBar {
        crate::kinematics::linkage::fixtures::crank_rocker([1.5, 1.2])
    }

    #[test]
    fn a_four_bar_in_the_general_form_traces_its_coupler_curve() {
        let f = four_bar();
        for branch in [Branch::Plus, Branch::Minus] {
            let linkage = Linkage::of_four_bar(&f, 0.3, branch).unwrap();
            for k in 0..40 {
                let turn = k as f64 * TAU / 40.0;
                let at = linkage.positions(turn).unwrap();
                let truth = f.position(0.3 + turn, branch).unwrap();
                assert!(
                    (at[4] - truth.coupler_point).norm() < 1e-9,
                    "{branch:?} {k}"
                );
            }
        }
    }

    /// Random four-bars (seeded) in the general form, at a random reference on each
    /// branch, agree with [`FourBar::position`] to 1e-9 wherever the four-bar assembles,
    /// and fail to close exactly where it does not (away from the toggles' round-off).
    #[test]
    fn random_four_bars_in_the_general_form_agree_with_their_position_analysis() {
        let mut rng = crate::numeric::rng::SplitMix64::new(34);
        let (mut compared, mut linkages) = (0, 0);
        while linkages < 200 {
            let ground = [
                Point::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)),
                Point::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)),
            ];
            let Ok(f) = FourBar::new(
                ground,
                rng.range(0.2, 5.0),
                rng.range(0.2, 5.0),
                rng.range(0.2, 5.0),
                [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)],
            ) else {
                continue;
            };
            let phi = rng.range(0.0, TAU);
            for branch in [Branch::Plus, Branch::Minus] {
                let Some(linkage) = Linkage::of_four_bar(&f, phi, branch) else {
                    continue;
                };
                linkages += 1;
                let size = linkage
                    .joints
                    .iter()
                    .map(|p| p[0].abs().max(p[1].abs()))
                    .fold(1.0, f64::max);
                for k in 0..64 {
                    let turn = k as f64 * TAU / 64.0;
                    let truth = f.position(phi + turn, branch);
                    let at = linkage.positions(turn);
                    match (truth, at) {
                        (Some(truth), Some(at)) => {
                            compared += 1;
                            for (got, want) in [
                                (at[2], truth.a),
                                (at[3], truth.b),
                                (at[4], truth.coupler_point),
                            ] {
                                assert!(
                                    (got - want).norm() <= 1e-9 * size,
                                    "{f:?} {branch:?} at {turn}: {got:?} vs {want:?}"
                                );
                            }
                        }
                        (None, None) => {}
                        // Only at a toggle's round-off may one close and the other not.
                        (truth, at) => {
                            let near = [-1e-7, 1e-7].iter().any(|d| {
                                f.position(phi + turn + d, branch).is_some() != truth.is_some()
                            });
                            assert!(near, "{f:?} {branch:?} at {turn}: {:?}", at.is_some());
                        }
                    }
                }
            }
        }
        assert!(compared > 5000, "{compared} positions compared");
    }

    #[test]
    fn a_rocking_four_bar_circuit_turns_back_at_its_toggles() {
        let f = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(2.0, 0.0)],
            3.0,
            1.5,
            2.2,
            [0.5, 0.8],
        )
        .unwrap();
        assert_ne!(f.grashof(), Grashof::CrankRocker);
        let range = f.input_ranges()[0];
        let mid = 0.5 * (range.lo + range.hi);
        let linkage = Linkage::of_four_bar(&f, mid, Branch::Plus).unwrap();
        let trace = linkage.circuit(720).unwrap();
        assert!(!trace.full_rotation);
        let angles = &trace.input_angles;
        let (lo, hi) = angles
            .iter()
            .fold((0.0f64, 0.0f64), |(l, h), a| (l.min(*a), h.max(*a)));
        assert!((mid + lo - range.lo).abs() < 1e-6 && (mid + hi - range.hi).abs() < 1e-6);
        let path = trace.points(linkage.point);
        let jump = |path: &[Point]| {
            path.windows(2)
                .map(|w| (w[1] - w[0]).norm())
                .fold(0.0, f64::max)
        };
        // No larger a step than the four-bar's own circuit takes at the same sampling
        // (the coupler point speeds up towards a toggle of the input).
        let own = f.circuit(0, 720).unwrap().points;
        assert!(
            jump(&path) <= 1.5 * jump(&own),
            "{} vs {}",
            jump(&path),
            jump(&own)
        );
        // Every sample is the four-bar's own position on one branch, and both occur.
        let mut seen = [false; 2];
        for (angle, p) in angles.iter().zip(&path) {
            let on = [Branch::Plus, Branch::Minus].map(|branch| {
                f.position(mid + angle, branch)
                    .is_some_and(|q| (q.coupler_point - p).norm() < 1e-7)
            });
            assert!(on[0] || on[1], "sample at {angle} is on neither branch");
            seen = [seen[0] || on[0], seen[1] || on[1]];
        }
        assert_eq!(seen, [true, true]);
    }

    #[test]
    fn bad_forms_are_refused_with_the_entry_named() {
        let good = Linkage::of_four_bar(&four_bar(), 0.0, Branch::Plus).unwrap();
        good.validate().unwrap();
        type Spoil = fn(&mut Linkage);
        let cases: [(Spoil, &str); 5] = [
            (|l| l.dyads[0][1] = 9, "not placed before"),
            (|l| l.dyads.swap(0, 1), "not placed before"),
            (|l| l.fixed.push(2), "placed twice"),
            (|l| l.crank[0] = 3, "not fixed"),
            (|l| l.joints[3][0] = f64::NAN, "not finite"),
        ];
        for (spoil, expected) in cases {
            let mut bad = good.clone();
            spoil(&mut bad);
            let message = bad.validate().unwrap_err().to_string();
            assert!(message.contains(expected), "{message}");
            assert!(bad.positions(0.1).is_none());
        }
    }
}
