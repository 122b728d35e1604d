//! The planar four-bar: position analysis, feasible input ranges, circuits, cognates
//! (reference chapter 6.1, eqs. 6.1–6.15).

use std::f64::consts::{PI, TAU};

use nalgebra::Vector2;
use num_complex::Complex64;

use super::grashof::Grashof;
use crate::error::{Error, Result};
use crate::kinematics::geom::{from_complex, to_complex, Point};

/// Tolerance on `cos γ` (the coupler's law-of-cosines angle at `A`) within which a
/// position just outside the feasible range — round-off at a toggle — is clamped onto it.
/// The loop-closure error this admits is of the order of this fraction of the link sizes.
const TOGGLE_TOLERANCE: f64 = 1e-9;

/// Tolerance on the `cos φ` bounds of eq. 6.11 when deciding whether the input reaches
/// `φ = 0` or `φ = π` (then two mirror intervals merge into one).
const RANGE_TOLERANCE: f64 = 1e-12;

/// The assembly configuration: the `±` of eq. 6.8.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    /// The `+` root of eq. 6.8: `e^{jλ} = (-B + j sqrt(4|A|² - B²)) / 2A`.
    Plus,
    /// The `-` root of eq. 6.8. It turns `A → B` counterclockwise from `A → B0` (by the
    /// triangle angle at `A`), `Plus` clockwise. `Minus` is the configuration of the
    /// reference's closed-path example (Tables 6.1/6.2).
    Minus,
}

impl Branch {
    /// The other assembly configuration.
    pub fn other(self) -> Branch {
        match self {
            Branch::Plus => Branch::Minus,
            Branch::Minus => Branch::Plus,
        }
    }

    fn sign(self) -> f64 {
        match self {
            Branch::Plus => 1.0,
            Branch::Minus => -1.0,
        }
    }
}

/// A closed interval `[lo, hi]` of feasible input angles `φ` (radians, relative to the
/// ground line `A0 B0`). A fully rotating input is one interval with `hi - lo = 2π`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InputRange {
    /// Lower end (a toggle position unless the range is the full circle).
    pub lo: f64,
    /// Upper end (a toggle position unless the range is the full circle).
    pub hi: f64,
}

impl InputRange {
    /// `hi - lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// True for the full circle (a crank input).
    pub fn is_full(&self) -> bool {
        self.width() >= TAU
    }
}

/// One assembled position of a four-bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FourBarPosition {
    /// The crank-coupler joint `A`.
    pub a: Point,
    /// The coupler-rocker joint `B`.
    pub b: Point,
    /// The coupler point `P` (eq. 6.13).
    pub coupler_point: Point,
    /// Input angle `φ`, relative to the ground line.
    pub input_angle: f64,
    /// Coupler angle `λ` in `(-π, π]`, relative to the ground line; the absolute
    /// angle of `A → B` is `ground_angle() + coupler_angle`.
    pub coupler_angle: f64,
}

/// One circuit: a closed continuous loop of the configuration space, sampled in order.
///
/// Samples are parallel: `points[i]` is the coupler point at input angle
/// `input_angles[i]` on branch `branches[i]`. The loop is closed implicitly (the first
/// point is not repeated at the end).
#[derive(Clone, Debug, PartialEq)]
pub struct Circuit {
    /// Coupler point `P` along the circuit.
    pub points: Vec<Point>,
    /// Input angle `φ` of each sample.
    pub input_angles: Vec<f64>,
    /// Assembly branch of each sample.
    pub branches: Vec<Branch>,
    /// True when the input turns fully on this circuit (it is then one branch over
    /// `φ ∈ [0, 2π)`, except that a change point's trace switches branch where the
    /// two roots cross); false when the input rocks between two toggle positions.
    pub full_rotation: bool,
}

/// A planar four-bar linkage (DESIGN contract).
///
/// `ground = [A0, B0]` (crank pivot, rocker pivot), `crank = |A0 A|`, `coupler = |A B|`,
/// `rocker = |B0 B|`, and `coupler_point = [u, v]` in the coupler frame (origin `A`,
/// x-axis from `A` toward `B`). In the reference's notation `l1 = |A0 B0|`, `l2` = crank,
/// `l3` = coupler, `l4` = rocker, `u + jv = r e^{jα}`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FourBar {
    /// The fixed pivots `[A0, B0]`; serialized as `[[x, y], [x, y]]`.
    #[serde(with = "ground_serde")]
    pub ground: [Point; 2],
    /// Crank length `|A0 A|` (`l2`).
    pub crank: f64,
    /// Coupler length `|A B|` (`l3`).
    pub coupler: f64,
    /// Rocker length `|B0 B|` (`l4`).
    pub rocker: f64,
    /// Coupler point `[u, v]` in the coupler frame.
    pub coupler_point: [f64; 2],
}

/// Where the input goes (eq. 6.11), as computed once for ranges and circuits.
enum Ranges {
    /// Cannot be assembled at any input angle.
    Empty,
    /// The input turns fully.
    Full,
    /// The input rocks in these intervals, each bounded by toggle positions.
    Rocking(Vec<(f64, f64)>),
}

impl FourBar {
    /// This four-bar with its dimension `j` moved by `h`, the nine in field order: the
    /// pivots (four coordinates), crank, coupler, rocker and coupler point (two).
    pub fn moved(&self, j: usize, h: f64) -> FourBar {
        let mut m = *self;
        match j {
            0 => m.ground[0].x += h,
            1 => m.ground[0].y += h,
            2 => m.ground[1].x += h,
            3 => m.ground[1].y += h,
            4 => m.crank += h,
            5 => m.coupler += h,
            6 => m.rocker += h,
            7 => m.coupler_point[0] += h,
            _ => m.coupler_point[1] += h,
        }
        m
    }

    /// A four-bar from its pivots, link lengths and coupler point.
    ///
    /// Errors with [`Error::InvalidMechanism`] unless every number is finite, every
    /// length positive and the two pivots distinct (relative to the mechanism's size).
    /// A linkage that cannot be assembled is accepted; it has no [`input_ranges`](Self::input_ranges).
    pub fn new(
        ground: [Point; 2],
        crank: f64,
        coupler: f64,
        rocker: f64,
        coupler_point: [f64; 2],
    ) -> Result<Self> {
        let four_bar = FourBar {
            ground,
            crank,
            coupler,
            rocker,
            coupler_point,
        };
        four_bar.validate()?;
        Ok(four_bar)
    }

    /// The four-bar from the reference's chapter-6 parameters `(x0, y0, θ1, l1, l2, l3,
    /// l4, r, α)`: `A0 = (x0, y0)`, `B0 = A0 + l1 e^{jθ1}`, `u + jv = r e^{jα}`.
    #[allow(clippy::too_many_arguments)]
    pub fn from_reference(
        x0: f64,
        y0: f64,
        theta1: f64,
        l1: f64,
        l2: f64,
        l3: f64,
        l4: f64,
        r: f64,
        alpha: f64,
    ) -> Result<Self> {
        if !(l1.is_finite() && l1 > 0.0) {
            return Err(Error::InvalidMechanism(format!(
                "ground length l1 = {l1} must be positive and finite"
            )));
        }
        let a0 = Complex64::new(x0, y0);
        let b0 = a0 + Complex64::from_polar(l1, theta1);
        let z = Complex64::from_polar(r, alpha);
        FourBar::new(
            [from_complex(a0), from_complex(b0)],
            l2,
            l3,
            l4,
            [z.re, z.im],
        )
    }

    /// Check the invariants [`new`](Self::new) enforces (useful after deserializing).
    pub fn validate(&self) -> Result<()> {
        let [a0, b0] = self.ground;
        let numbers = [
            ("ground A0.x", a0.x),
            ("ground A0.y", a0.y),
            ("ground B0.x", b0.x),
            ("ground B0.y", b0.y),
            ("crank", self.crank),
            ("coupler", self.coupler),
            ("rocker", self.rocker),
            ("coupler point u", self.coupler_point[0]),
            ("coupler point v", self.coupler_point[1]),
        ];
        for (name, value) in numbers {
            if !value.is_finite() {
                return Err(Error::InvalidMechanism(format!(
                    "{name} = {value} is not finite"
                )));
            }
        }
        for (name, value) in [
            ("crank", self.crank),
            ("coupler", self.coupler),
            ("rocker", self.rocker),
        ] {
            if value <= 0.0 {
                return Err(Error::InvalidMechanism(format!(
                    "{name} length {value} must be positive"
                )));
            }
        }
        // Pivot coordinates carry round-off relative to their magnitude, so "distinct"
        // is judged against the largest coordinate or length involved.
        let scale = [
            a0.x.abs(),
            a0.y.abs(),
            b0.x.abs(),
            b0.y.abs(),
            self.crank,
            self.coupler,
            self.rocker,
        ]
        .into_iter()
        .fold(0.0, f64::max);
        if self.ground_length() <= 1e-12 * scale {
            return Err(Error::InvalidMechanism(format!(
                "ground pivots A0 = ({}, {}) and B0 = ({}, {}) coincide",
                a0.x, a0.y, b0.x, b0.y
            )));
        }
        Ok(())
    }

    /// Ground length `l1 = |A0 B0|`.
    pub fn ground_length(&self) -> f64 {
        (self.ground[1] - self.ground[0]).norm()
    }

    /// Ground angle `θ1`: direction of `A0 → B0` from the x-axis, radians.
    pub fn ground_angle(&self) -> f64 {
        let g = self.ground[1] - self.ground[0];
        g.y.atan2(g.x)
    }

    /// The Grashof class (see [`Grashof::classify`]).
    pub fn grashof(&self) -> Grashof {
        Grashof::classify(self.ground_length(), self.crank, self.coupler, self.rocker)
    }

    /// Feasible input-angle intervals (eq. 6.11), angles relative to the ground line.
    ///
    /// Empty when the linkage cannot be assembled; one interval of width `2π` (`[0, 2π]`)
    /// when the input turns fully; otherwise one interval (around `0` or `π`) or two
    /// mirror intervals, each bounded by toggle positions.
    pub fn input_ranges(&self) -> Vec<InputRange> {
        match self.ranges() {
            Ranges::Empty => Vec::new(),
            Ranges::Full => vec![InputRange { lo: 0.0, hi: TAU }],
            Ranges::Rocking(intervals) => intervals
                .into_iter()
                .map(|(lo, hi)| InputRange { lo, hi })
                .collect(),
        }
    }

    /// Eq. 6.11 solved for `φ`: `d² = |A - B0|² = l1² + l2² - 2 l1 l2 cos φ` must lie in
    /// `[(l3 - l4)², (l3 + l4)²]`, i.e. `cos φ ∈ [c_min, c_max] ∩ [-1, 1]`.
    fn ranges(&self) -> Ranges {
        let (l1, l2, l3, l4) = self.lengths();
        let denom = 2.0 * l1 * l2;
        let c_min = (l1 * l1 + l2 * l2 - (l3 + l4) * (l3 + l4)) / denom;
        let c_max = (l1 * l1 + l2 * l2 - (l3 - l4) * (l3 - l4)) / denom;
        if !(c_min <= 1.0 + RANGE_TOLERANCE && c_max >= -1.0 - RANGE_TOLERANCE) {
            return Ranges::Empty;
        }
        let reaches_zero = c_max >= 1.0 - RANGE_TOLERANCE;
        let reaches_pi = c_min <= -1.0 + RANGE_TOLERANCE;
        let acos = |c: f64| c.clamp(-1.0, 1.0).acos();
        match (reaches_zero, reaches_pi) {
            (true, true) => Ranges::Full,
            (false, true) => {
                let a = acos(c_max);
                Ranges::Rocking(vec![(a, TAU - a)])
            }
            (true, false) => {
                let b = acos(c_min);
                Ranges::Rocking(vec![(-b, b)])
            }
            (false, false) => {
                let (a, b) = (acos(c_max), acos(c_min));
                Ranges::Rocking(vec![(a, b), (-b, -a)])
            }
        }
    }

    /// Coupler angle `λ` (relative to the ground line, in `(-π, π]`) at input `φ` on
    /// `branch` (eq. 6.8); `None` where the loop does not close (eq. 6.11) or where `A`
    /// lands on `B0` and `λ` is undetermined.
    pub fn coupler_angle(&self, phi: f64, branch: Branch) -> Option<f64> {
        self.coupler_direction(phi, branch).map(|e| e.arg())
    }

    /// `e^{jλ}` from eq. 6.8, evaluated in a cancellation-free geometric form.
    ///
    /// In the ground frame (`A0 = 0`, `B0 = l1`), `A = l2 e^{jφ}` and `w = A - B0`,
    /// `d = |w|`. Eq. 6.4 is `l3 w̄ e^{2jλ} + (l3² + d² - l4²) e^{jλ} + l3 w = 0`, so
    /// `A(φ) = l3 w̄` (eq. 6.5), `B(φ) = l3² + d² - l4²` (eq. 6.6), `C(φ) = l3 w = conj A`
    /// (eq. 6.7). The discriminant factors as `B² - 4|A|² = Δ1 Δ2` with
    /// `Δ1 = d² - (l3 + l4)²` and `Δ2 = d² - (l3 - l4)²` — the reference's eqs.
    /// 6.9/6.10 print these with `+` signs lost, which would make Δ1 Δ2 ≥ 0 always.
    /// Feasible iff `Δ1 Δ2 ≤ 0` (eq. 6.11), and then eq. 6.8 reads
    /// `e^{jλ} = (-B ± j sqrt(-Δ1 Δ2)) / 2A = (-w/d) e^{∓jγ}` with
    /// `cos γ = B / (2 l3 d)`, `sin γ = sqrt(-Δ1 Δ2) / (2 l3 d)`: `γ` is the triangle
    /// angle at `A` between `A → B0` and `A → B`. `Plus` therefore turns `A → B` by `-γ`
    /// from `A → B0`.
    fn coupler_direction(&self, phi: f64, branch: Branch) -> Option<Complex64> {
        let lengths = self.lengths();
        direction_from(lengths, Complex64::from_polar(lengths.1, phi), branch)
    }

    /// The full position at input `φ` on `branch` (eq. 6.13):
    /// `A = A0 + l2 e^{j(θ1+φ)}`, `B = A + l3 e^{j(θ1+λ)}`, `P = A + (u + jv) e^{j(θ1+λ)}`;
    /// `None` where [`coupler_angle`](Self::coupler_angle) is.
    pub fn position(&self, phi: f64, branch: Branch) -> Option<FourBarPosition> {
        self.coupler_direction(phi, branch)
            .map(|lambda| self.position_from(phi, lambda))
    }

    /// `A0` and the unit direction `e^{jθ1}` of the ground line, as complex numbers.
    fn ground_frame(&self) -> (Complex64, Complex64) {
        let a0 = to_complex(self.ground[0]);
        let ground = to_complex(self.ground[1]) - a0;
        (a0, ground / ground.norm())
    }

    /// Eq. 6.13 for a known `e^{jλ}`.
    fn position_from(&self, phi: f64, lambda: Complex64) -> FourBarPosition {
        let (a0, e1) = self.ground_frame();
        let a = a0 + e1 * Complex64::from_polar(self.crank, phi);
        let e3 = e1 * lambda;
        let b = a + e3 * self.coupler;
        let p = a + e3 * Complex64::new(self.coupler_point[0], self.coupler_point[1]);
        FourBarPosition {
            a: from_complex(a),
            b: from_complex(b),
            coupler_point: from_complex(p),
            input_angle: phi,
            coupler_angle: lambda.arg(),
        }
    }

    /// The joint `B` and the coupler point at each of `samples` input angles
    /// `φ_k = 2πk / samples` of a full turn on `branch`, equal to the bit to those of
    /// [`FourBar::position`] at the same angles (`None` where it is), with the ground frame,
    /// the lengths and `e^{jφ_k}` ([`SampleTable`]) computed once for the whole turn.
    pub(super) fn full_turn(
        &self,
        samples: usize,
        branch: Branch,
    ) -> impl Iterator<Item = Option<(Point, Point)>> {
        let table = SampleTable::of(samples);
        let (a0, e1) = self.ground_frame();
        let lengths = self.lengths();
        let zeta = Complex64::new(self.coupler_point[0], self.coupler_point[1]);
        let (crank, coupler) = (self.crank, self.coupler);
        (0..samples).map(move |k| {
            let turn = table.turns[k] * crank;
            let lambda = direction_from(lengths, turn, branch)?;
            let a = a0 + e1 * turn;
            let e3 = e1 * lambda;
            Some((from_complex(a + e3 * coupler), from_complex(a + e3 * zeta)))
        })
    }

    /// Every circuit of the coupler curve, each traced continuously with `samples`
    /// points (fewer if a sample lands on an undetermined position, see
    /// [`coupler_angle`](Self::coupler_angle); none if `samples == 0` or the linkage
    /// cannot be assembled).
    ///
    /// * Input turns fully (crank-rocker, double-crank): each branch is its own circuit,
    ///   sampled uniformly over `φ ∈ [0, 2π)`.
    /// * Input rocks (rocker-crank and Grashof double-rocker: two intervals, two
    ///   circuits; triple-rocker: one interval, one circuit): the circuit is the `Plus`
    ///   branch from `lo` to `hi`, then the `Minus` branch from `hi` back to `lo`. Both
    ///   branches coincide at the toggles (discriminant zero), so the loop is continuous
    ///   there. `φ = mid - half·cos(πt)` with `t` uniform, so that samples are spread
    ///   roughly evenly near the toggles, where `P` moves like `sqrt(φ - φ_toggle)`.
    /// * Change points (Grashof class [`Grashof::ChangePoint`]) use the same sampling,
    ///   but their two roots of eq. 6.8 cross at the singular (flattened) positions, so
    ///   the trace follows whichever root continues the motion smoothly, switching
    ///   [`Branch`] there (recorded per sample). The circuit count follows the input
    ///   ranges as above; a circuit may then pass through the singular position twice
    ///   (a figure-eight over both loops of the configuration space). The singular
    ///   kite position `A = B0` itself is skipped.
    pub fn circuits(&self, samples: usize) -> Vec<Circuit> {
        self.trace_circuits(samples, None)
    }

    /// Circuit `index` of [`FourBar::circuits`] alone (the others are not traced).
    pub fn circuit(&self, index: usize, samples: usize) -> Option<Circuit> {
        self.trace_circuits(samples, Some(index)).pop()
    }

    fn trace_circuits(&self, samples: usize, only: Option<usize>) -> Vec<Circuit> {
        if samples == 0 {
            return Vec::new();
        }
        let ranges = self.ranges();
        let count = match &ranges {
            Ranges::Empty => 0,
            Ranges::Full => 2,
            Ranges::Rocking(intervals) => intervals.len(),
        };
        let mut circuits: Vec<Circuit> = (0..count)
            .filter(|i| only.is_none_or(|o| o == *i))
            .map(|i| {
                let table = SampleTable::of(samples);
                let at = (0..samples).filter_map(|k| table.sample(&ranges, i, k));
                self.trace(at, matches!(ranges, Ranges::Full))
            })
            .collect();
        circuits.retain(|c| !c.points.is_empty());
        circuits
    }

    /// Positions at the given `(φ, branch)` samples, skipping undetermined ones. For a
    /// change point the branch given is only used for the first two samples; after
    /// that each sample takes the root of eq. 6.8 nearest to the coupler direction
    /// extrapolated from the previous two, so the trace runs smoothly through the
    /// singular positions where the roots cross (and, as for other linkages, turns
    /// back onto the other root at a toggle).
    fn trace(
        &self,
        samples: impl Iterator<Item = (f64, Complex64, Branch)>,
        full_rotation: bool,
    ) -> Circuit {
        let follow = self.grashof() == Grashof::ChangePoint;
        let capacity = samples.size_hint().1.unwrap_or(0);
        let mut circuit = Circuit {
            points: Vec::with_capacity(capacity),
            input_angles: Vec::with_capacity(capacity),
            branches: Vec::with_capacity(capacity),
            full_rotation,
        };
        let (a0, e1) = self.ground_frame();
        let zeta = Complex64::new(self.coupler_point[0], self.coupler_point[1]);
        let lengths = self.lengths();
        // The last two accepted (sample index, e^{jλ}).
        let mut last: [Option<(usize, Complex64)>; 2] = [None, None];
        for (i, (phi, turn, nominal)) in samples.enumerate() {
            let crank = turn * self.crank;
            let branch = match last {
                [Some((i0, e0)), Some((i1, e1))] if follow => {
                    let k = (i - i1) as f64 / (i1 - i0) as f64;
                    let predicted = e1 * Complex64::from_polar(1.0, k * (e1 / e0).arg());
                    let miss = |b| {
                        direction_from(lengths, crank, b)
                            .map_or(f64::INFINITY, |e| (e - predicted).norm())
                    };
                    if miss(Branch::Minus) < miss(Branch::Plus) {
                        Branch::Minus
                    } else {
                        Branch::Plus
                    }
                }
                _ => nominal,
            };
            if let Some(e) = direction_from(lengths, crank, branch) {
                // Eq. 6.13's coupler point alone: P = A0 + e^{jθ1} (l2 e^{jφ} + (u + jv) e^{jλ}).
                let p = a0 + e1 * (crank + zeta * e);
                circuit.points.push(from_complex(p));
                circuit.input_angles.push(phi);
                circuit.branches.push(branch);
                last = [last[1], Some((i, e))];
            }
        }
        circuit
    }

    /// The coupler point at each fractional sample `s` of `places` (`0 <= s < samples`) on
    /// circuit `index` as [`FourBar::circuit`] traces it with `samples` points (the same
    /// input angle and branch, continued between the samples), with its derivatives with
    /// respect to the nine dimensions in field order (`A0.x, A0.y, B0.x, B0.y`, crank,
    /// coupler, rocker, `u, v`), the place held. In the ground frame the point is
    /// `P = A0 + e^{jθ1} Q` with `Q = l2 e^{jφ} + (u + jv) e^{jλ}` a function of the four
    /// lengths and the place alone (eq. 6.13): the derivatives in `u, v`, `θ1` and the
    /// pivots' translation are exact, those in the lengths forward differences of step
    /// `h`. `None` for a change point (its trace picks the branch as it goes), a circuit
    /// the linkage does not have, or a place or step whose position is undetermined.
    pub fn circuit_point_gradients(
        &self,
        index: usize,
        samples: usize,
        places: &[f64],
        h: f64,
    ) -> Option<Vec<(Point, [Vector2<f64>; 9])>> {
        if self.grashof() == Grashof::ChangePoint {
            return None;
        }
        let (a0, e1) = self.ground_frame();
        let l1 = self.ground_length();
        let zeta = Complex64::new(self.coupler_point[0], self.coupler_point[1]);
        // The linkage and its four lengths each stepped by `h`, and their input ranges.
        let mut stepped = [*self; 5];
        stepped[1].ground[1] += from_complex(e1 * h).coords;
        stepped[2].crank += h;
        stepped[3].coupler += h;
        stepped[4].rocker += h;
        let ranges = stepped.map(|l| (l.lengths(), l.ranges()));
        let local = |k: usize, s: f64| -> Option<(Complex64, Complex64)> {
            let (lengths, ranges) = &ranges[k];
            let (phi, branch) = circuit_sample(ranges, index, samples, s)?;
            let crank = Complex64::from_polar(lengths.1, phi);
            let e = direction_from(*lengths, crank, branch)?;
            Some((crank + zeta * e, e))
        };
        let v = |c: Complex64| Vector2::new(c.re, c.im);
        places
            .iter()
            .map(|&s| {
                let (q, e) = local(0, s)?;
                let mut by_length = [Complex64::new(0.0, 0.0); 4];
                for (k, d) in by_length.iter_mut().enumerate() {
                    *d = e1 * (local(k + 1, s)?.0 - q) / h;
                }
                let [d_l1, d_crank, d_coupler, d_rocker] = by_length;
                // Turning the ground line about A0.
                let d_turn = Complex64::i() * e1 * q;
                // B0 moved by δ lengthens the ground by Re(δ ē1) and turns it by Im(δ ē1)/l1;
                // A0 moved by δ also translates everything by δ.
                let by_b0 = |delta: Complex64| {
                    let along = delta * e1.conj();
                    d_l1 * along.re + d_turn * (along.im / l1)
                };
                let (x, y) = (Complex64::new(1.0, 0.0), Complex64::i());
                Some((
                    from_complex(a0 + e1 * q),
                    [
                        v(x - by_b0(x)),
                        v(y - by_b0(y)),
                        v(by_b0(x)),
                        v(by_b0(y)),
                        v(d_crank),
                        v(d_coupler),
                        v(d_rocker),
                        v(e1 * e),
                        v(e1 * y * e),
                    ],
                ))
            })
            .collect()
    }

    /// The two Roberts–Chebyshev cognates: other four-bars whose coupler point traces
    /// the same coupler curve.
    ///
    /// With `ζ = (u + jv) / l3` (so `P = A + ζ (B - A)`) the third fixed pivot is
    /// `C0 = A0 + ζ (B0 - A0)`. Writing `a = A - A0`, `b = B - A`, `q = B - B0`:
    /// the first cognate pivots at `A0` and `C0` with crank `ζ b`, coupler `ζ a` and
    /// rocker `ζ q`, its coupler point at `A0 + ζ b + a = P`; the second pivots at `B0`
    /// and `C0` with crank `(ζ - 1) b`, coupler `(1 - ζ) q` and rocker `(1 - ζ) a`, its
    /// coupler point at `B0 + (ζ - 1) b + q = P`.
    ///
    /// Errors with [`Error::Degenerate`] when the coupler point lies on `A` or `B`
    /// (a cognate would have links of zero length).
    pub fn cognates(&self) -> Result<[FourBar; 2]> {
        let (_, l2, l3, l4) = self.lengths();
        let zeta = Complex64::new(self.coupler_point[0], self.coupler_point[1]) / l3;
        let one_minus = Complex64::new(1.0, 0.0) - zeta;
        let tol = 1e-12;
        if zeta.norm() <= tol || one_minus.norm() <= tol {
            return Err(Error::Degenerate(
                "coupler point on a coupler joint: its cognates have zero-length links".into(),
            ));
        }
        let a0 = to_complex(self.ground[0]);
        let b0 = to_complex(self.ground[1]);
        let c0 = from_complex(a0 + zeta * (b0 - a0));
        // Coupler-frame coordinates of P: (P - A') · |A'B'| / (B' - A').
        let frame = |z: Complex64| [z.re, z.im];
        let s1 = zeta.norm();
        // P - A1 = a and A1 → C1 = ζ a.
        let first = FourBar::new(
            [self.ground[0], c0],
            s1 * l3,
            s1 * l2,
            s1 * l4,
            frame(s1 * l2 / zeta),
        )?;
        let s2 = one_minus.norm();
        // P - B2 = q and B2 → C2 = (1 - ζ) q.
        let second = FourBar::new(
            [self.ground[1], c0],
            s2 * l3,
            s2 * l4,
            s2 * l2,
            frame(s2 * l4 / one_minus),
        )?;
        Ok([first, second])
    }

    /// The mechanism moved by the similarity `z ↦ s z + c` (`s` a complex
    /// scale-rotation): pivots map, lengths and the coupler point coordinates scale by
    /// `|s|` (the coupler frame turns with the mechanism). Its coupler curve is the
    /// image of this one's.
    ///
    /// Errors with [`Error::InvalidMechanism`] when `s` is zero or anything is not finite.
    pub fn transformed(&self, s: Complex64, c: Complex64) -> Result<FourBar> {
        let map = |p: Point| from_complex(s * to_complex(p) + c);
        let k = s.norm();
        FourBar::new(
            [map(self.ground[0]), map(self.ground[1])],
            k * self.crank,
            k * self.coupler,
            k * self.rocker,
            [k * self.coupler_point[0], k * self.coupler_point[1]],
        )
    }

    fn lengths(&self) -> (f64, f64, f64, f64) {
        (self.ground_length(), self.crank, self.coupler, self.rocker)
    }
}

/// `[Point; 2]` as `[[x, y], [x, y]]` (the DESIGN contract's `ground`).
mod ground_serde {
    use super::Point;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(g: &[Point; 2], s: S) -> Result<S::Ok, S::Error> {
        [[g[0].x, g[0].y], [g[1].x, g[1].y]].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[Point; 2], D::Error> {
        let [[x0, y0], [x1, y1]] = <[[f64; 2]; 2]>::deserialize(d)?;
        Ok([Point::new(x0, y0), Point::new(x1, y1)])
    }
}

/// `e^{jλ}` of [`FourBar::coupler_direction`] for the lengths `(l1, l2, l3, l4)` and the
/// crank vector `l2 e^{jφ}` (ground frame), so that a trace computes each once.
fn direction_from(
    (l1, l2, l3, l4): (f64, f64, f64, f64),
    crank: Complex64,
    branch: Branch,
) -> Option<Complex64> {
    let w = crank - l1;
    let d = w.norm_sqr().sqrt();
    let scale = l1.max(l2).max(l3).max(l4);
    if d.is_nan() || d <= 1e-12 * scale {
        // A = 0 in eq. 6.8: A sits on B0 (possible only when l3 = l4) and any λ closes.
        return None;
    }
    let cos_g = (l3 * l3 + d * d - l4 * l4) / (2.0 * l3 * d);
    if cos_g.is_nan() || cos_g.abs() > 1.0 + TOGGLE_TOLERANCE {
        return None;
    }
    // -Δ1 Δ2 in factored form, accurate near the toggles; round-off below zero clamps.
    let neg_disc = ((l3 + l4 - d) * (d - l3 + l4) * (d + l3 - l4) * (d + l3 + l4)).max(0.0);
    let sin_g = neg_disc.sqrt() / (2.0 * l3 * d);
    let turn = Complex64::new(cos_g.clamp(-1.0, 1.0), -branch.sign() * sin_g);
    Some(-w * (turn / (d * turn.norm_sqr().sqrt())))
}

/// The input angle and branch of the fractional sample `s` of circuit `index` traced with
/// `samples` points ([`FourBar::circuits`]): a full rotation is one branch at
/// `φ = 2π s / samples`; a rocking circuit is the `Plus` branch from `lo` to `hi`, then
/// the `Minus` branch back, at `φ = mid - half·cos(πt)`.
fn circuit_sample(ranges: &Ranges, index: usize, samples: usize, s: f64) -> Option<(f64, Branch)> {
    match ranges {
        Ranges::Empty => None,
        Ranges::Full => {
            let branch = [Branch::Plus, Branch::Minus].get(index)?;
            Some((TAU * s / samples as f64, *branch))
        }
        Ranges::Rocking(intervals) => {
            let &(lo, hi) = intervals.get(index)?;
            let n_plus = samples.div_ceil(2) as f64;
            let n_minus = samples as f64 - n_plus;
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let phi = mid - half * (PI * rocking_t(s, n_plus, n_minus)).cos();
            Some((
                phi,
                if s < n_plus {
                    Branch::Plus
                } else {
                    Branch::Minus
                },
            ))
        }
    }
}

/// The trigonometry of a circuit's integer samples ([`circuit_sample`]) for one sample
/// count, computed once per thread: `e^{jφ}` of a full rotation's, and `cos(πt)` of a
/// rocking circuit's. The samples drawn from it equal [`circuit_sample`]'s to the bit.
struct SampleTable {
    samples: usize,
    turns: Vec<Complex64>,
    rocking: Vec<f64>,
}

/// Sample counts whose tables a thread keeps, and the largest count kept (a larger table is
/// made for its trace alone): at most 8 × 16,384 × 24 bytes, 3 MiB, a thread.
const SAMPLE_TABLES: usize = 8;
const KEPT_SAMPLES: usize = 1 << 14;

thread_local! {
    static SAMPLE_TABLES_KEPT: std::cell::RefCell<Vec<std::rc::Rc<SampleTable>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

impl SampleTable {
    /// The table for `samples`, from the thread's cache (the oldest dropped when full).
    fn of(samples: usize) -> std::rc::Rc<SampleTable> {
        SAMPLE_TABLES_KEPT.with_borrow_mut(|kept| {
            if let Some(t) = kept.iter().find(|t| t.samples == samples) {
                return t.clone();
            }
            let n_plus = samples.div_ceil(2) as f64;
            let n_minus = samples as f64 - n_plus;
            let table = std::rc::Rc::new(SampleTable {
                samples,
                turns: (0..samples)
                    .map(|k| Complex64::from_polar(1.0, TAU * k as f64 / samples as f64))
                    .collect(),
                rocking: (0..samples)
                    .map(|k| (PI * rocking_t(k as f64, n_plus, n_minus)).cos())
                    .collect(),
            });
            if samples <= KEPT_SAMPLES {
                if kept.len() == SAMPLE_TABLES {
                    kept.remove(0);
                }
                kept.push(table.clone());
            }
            table
        })
    }

    /// Sample `k` of circuit `index`: its input angle `φ`, `e^{jφ}` and branch.
    fn sample(&self, ranges: &Ranges, index: usize, k: usize) -> Option<(f64, Complex64, Branch)> {
        match ranges {
            Ranges::Empty => None,
            Ranges::Full => {
                let branch = [Branch::Plus, Branch::Minus].get(index)?;
                Some((TAU * k as f64 / self.samples as f64, self.turns[k], *branch))
            }
            Ranges::Rocking(intervals) => {
                let &(lo, hi) = intervals.get(index)?;
                let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                let phi = mid - half * self.rocking[k];
                let branch = if k < self.samples.div_ceil(2) {
                    Branch::Plus
                } else {
                    Branch::Minus
                };
                Some((phi, Complex64::from_polar(1.0, phi), branch))
            }
        }
    }
}

/// The parameter `t` in `[0, 1]` of a rocking circuit's sample `s`: rising over the `Plus`
/// branch's `n_plus` samples, falling over the `Minus` branch's `n_minus`.
fn rocking_t(s: f64, n_plus: f64, n_minus: f64) -> f64 {
    if s < n_plus {
        s / n_plus
    } else {
        1.0 - (s - n_plus) / n_minus
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::Link;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    #[test]
    fn tabled_samples_are_the_circuit_samples_to_the_bit() {
        let rocking = Ranges::Rocking(vec![(0.3, 2.1), (-2.1, -0.3)]);
        for samples in [3, 7, 64, 255, 256, KEPT_SAMPLES + 1] {
            let table = SampleTable::of(samples);
            for ranges in [&Ranges::Full, &rocking] {
                for index in 0..2 {
                    for k in 0..samples {
                        let (phi, turn, branch) = table.sample(ranges, index, k).unwrap();
                        let (want, want_branch) =
                            circuit_sample(ranges, index, samples, k as f64).unwrap();
                        assert_eq!(phi.to_bits(), want.to_bits(), "{samples} {index} {k}");
                        assert_eq!(branch, want_branch);
                        let polar = Complex64::from_polar(1.0, want);
                        assert_eq!(turn.re.to_bits(), polar.re.to_bits());
                        assert_eq!(turn.im.to_bits(), polar.im.to_bits());
                    }
                }
            }
        }
    }

    fn fb(l1: f64, l2: f64, l3: f64, l4: f64, u: f64, v: f64) -> FourBar {
        let linkage = FourBar::new(
            [
                Point::new(0.5, -1.0),
                Point::new(0.5 + 0.6 * l1, -1.0 + 0.8 * l1),
            ],
            l2,
            l3,
            l4,
            [u, v],
        );
        linkage.expect("valid test linkage")
    }

    fn size(m: &FourBar) -> f64 {
        let (l1, l2, l3, l4) = m.lengths();
        l1.max(l2).max(l3).max(l4)
    }

    /// Loop closure of every sample of `circuits`, to `tol` times the linkage size.
    fn assert_loop_closure(m: &FourBar, circuits: &[Circuit], tol: f64) {
        let tol = tol * size(m);
        let uv = Complex64::new(m.coupler_point[0], m.coupler_point[1]);
        for c in circuits {
            assert_eq!(c.points.len(), c.input_angles.len());
            assert_eq!(c.points.len(), c.branches.len());
            for i in 0..c.points.len() {
                let pos = m
                    .position(c.input_angles[i], c.branches[i])
                    .expect("feasible");
                assert!((pos.coupler_point - c.points[i]).norm() <= tol);
                assert!(((pos.a - m.ground[0]).norm() - m.crank).abs() <= tol);
                assert!(((pos.b - pos.a).norm() - m.coupler).abs() <= tol);
                assert!(((pos.b - m.ground[1]).norm() - m.rocker).abs() <= tol);
                let ab = to_complex(pos.b) - to_complex(pos.a);
                let p = to_complex(pos.a) + uv * ab / ab.norm();
                assert!((from_complex(p) - pos.coupler_point).norm() <= tol);
            }
        }
    }

    /// Largest step between consecutive points, including last → first.
    fn max_step(points: &[Point]) -> f64 {
        let n = points.len();
        (0..n)
            .map(|i| (points[(i + 1) % n] - points[i]).norm())
            .fold(0.0, f64::max)
    }

    /// Largest step (including last → first) over the median step.
    fn step_ratio(points: &[Point]) -> f64 {
        let n = points.len();
        let mut steps: Vec<f64> = (0..n)
            .map(|i| (points[(i + 1) % n] - points[i]).norm())
            .collect();
        let max = steps.iter().cloned().fold(0.0, f64::max);
        steps.sort_by(f64::total_cmp);
        max / steps[n / 2]
    }

    const SAMPLES: usize = 720;

    fn check_class(m: &FourBar, class: Grashof, n_circuits: usize, full: bool) {
        assert_eq!(m.grashof(), class);
        let circuits = m.circuits(SAMPLES);
        assert_eq!(circuits.len(), n_circuits, "{class:?}");
        for c in &circuits {
            assert_eq!(c.full_rotation, full);
            assert_eq!(c.points.len(), SAMPLES);
            // Uniform in the input parameter, so the step follows the coupler point's
            // speed; a branch jump would be a step of the order of the curve size.
            let ratio = step_ratio(&c.points);
            assert!(ratio <= 6.0, "{class:?}: max/median step {ratio}");
        }
        // Continuity proper: refining the sampling 4× shrinks the largest step about 4×,
        // which a jump between branches would not.
        let fine = m.circuits(4 * SAMPLES);
        for (c, f) in circuits.iter().zip(&fine) {
            let shrink = max_step(&f.points) / max_step(&c.points);
            assert!(
                shrink < 0.35,
                "{class:?}: largest step shrinks only to {shrink}"
            );
        }
        assert_loop_closure(m, &circuits, 1e-9);
    }

    fn table_6_2() -> FourBar {
        FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981)
            .expect("valid")
    }

    #[test]
    fn crank_rocker_circuits() {
        check_class(&table_6_2(), Grashof::CrankRocker, 2, true);
    }

    #[test]
    fn double_crank_circuits() {
        check_class(
            &fb(2.0, 4.0, 5.0, 4.5, 1.0, 1.5),
            Grashof::DoubleCrank,
            2,
            true,
        );
    }

    #[test]
    fn double_rocker_circuits() {
        let m = fb(5.0, 4.5, 2.0, 4.0, 1.0, 1.5);
        assert_eq!(m.input_ranges().len(), 2);
        check_class(&m, Grashof::DoubleRocker, 2, false);
    }

    #[test]
    fn rocker_crank_circuits() {
        let m = fb(5.0, 4.5, 4.0, 2.0, 1.0, 1.5);
        assert_eq!(m.input_ranges().len(), 2);
        check_class(&m, Grashof::RockerCrank, 2, false);
    }

    #[test]
    fn triple_rocker_circuits() {
        // Input rocks around φ = 0 ...
        let m = fb(4.0, 2.8, 3.0, 3.4, 1.0, 1.5);
        let class = Grashof::TripleRocker {
            longest: Link::Ground,
        };
        check_class(&m, class, 1, false);
        // ... and around φ = π.
        let m = fb(2.0, 2.5, 1.2, 4.2, 0.3, -0.9);
        let ranges = m.input_ranges();
        assert_eq!(ranges.len(), 1);
        assert!(ranges[0].lo < PI && ranges[0].hi > PI);
        let class = Grashof::TripleRocker {
            longest: Link::Rocker,
        };
        check_class(&m, class, 1, false);
    }

    #[test]
    fn circuit_points_are_the_traced_samples_and_their_gradients_the_differences() {
        let linkages = [
            table_6_2(),
            fb(2.0, 4.0, 5.0, 4.5, 1.0, 1.5),
            fb(5.0, 4.5, 2.0, 4.0, 1.0, 1.5),
            fb(5.0, 4.5, 4.0, 2.0, 1.0, 1.5),
            fb(4.0, 2.8, 3.0, 3.4, 1.0, 1.5),
            fb(2.0, 2.5, 1.2, 4.2, 0.3, -0.9),
        ];
        let samples = 101;
        let point = |m: &FourBar, index: usize, s: f64| {
            m.circuit_point_gradients(index, samples, &[s], 1e-7)
                .map(|g| g[0].0)
        };
        for m in &linkages {
            for (index, c) in m.circuits(samples).iter().enumerate() {
                let n = c.points.len();
                assert_eq!(n, samples);
                for k in 0..n {
                    assert_eq!(
                        point(m, index, k as f64),
                        Some(c.points[k]),
                        "{m:?} {index} {k}"
                    );
                    // Half way to the next sample: near the chord's middle.
                    let (a, b) = (c.points[k], c.points[(k + 1) % n]);
                    let half = point(m, index, k as f64 + 0.5).unwrap();
                    assert!((half - (a + (b - a) * 0.5)).norm() <= 0.6 * (b - a).norm() + 1e-12);
                }
                // Off the toggles (samples 0 and 51), where the position is only as exact as
                // the square root of its round-off.
                for s in [0.5, 3.3, 49.5, 50.0, 77.25, 100.9] {
                    let (_, gradient) = m
                        .circuit_point_gradients(index, samples, &[s], 1e-7)
                        .unwrap()[0];
                    for (j, d) in gradient.iter().enumerate() {
                        let h = 1e-5;
                        let ahead = point(&m.moved(j, h), index, s).unwrap();
                        let behind = point(&m.moved(j, -h), index, s).unwrap();
                        let central = (ahead - behind) / (2.0 * h);
                        assert!(
                            (d - central).norm() < 1e-4 * (1.0 + central.norm()),
                            "{m:?} {index} {s} {j}: {d:?} {central:?}"
                        );
                    }
                }
            }
            assert_eq!(point(m, 2, 0.0), None);
        }
        let change_point = fb(2.0, 1.0, 2.0, 1.0, 0.5, 0.5);
        assert_eq!(change_point.grashof(), Grashof::ChangePoint);
        assert_eq!(point(&change_point, 0, 0.0), None);
    }

    #[test]
    fn table_6_4_linkage_is_a_triple_rocker() {
        let m =
            FourBar::from_reference(-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3).expect("valid");
        let class = Grashof::TripleRocker {
            longest: Link::Ground,
        };
        check_class(&m, class, 1, false);
        let ranges = m.input_ranges();
        assert_relative_eq!(ranges[0].lo, -ranges[0].hi);
        assert!(ranges[0].hi < PI);
    }

    #[test]
    fn change_points_trace_continuously() {
        for m in [
            fb(2.0, 2.0, 1.0, 3.0, 0.4, 0.7), // one interval, branches touch at φ = π
            fb(3.0, 1.0, 3.0, 1.0, 1.0, 1.0), // parallelogram
            fb(2.0, 2.0, 1.5, 1.5, 0.5, 0.2), // kite: A reaches B0 at φ = 0
        ] {
            assert_eq!(m.grashof(), Grashof::ChangePoint);
            let circuits = m.circuits(SAMPLES);
            assert!(!circuits.is_empty());
            for c in &circuits {
                assert!(c.points.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
                let ratio = step_ratio(&c.points);
                assert!(ratio <= 6.0, "{m:?}: max/median step {ratio}");
            }
            assert_loop_closure(&m, &circuits, 1e-9);
            let fine = m.circuits(4 * SAMPLES);
            for (c, f) in circuits.iter().zip(&fine) {
                let shrink = max_step(&f.points) / max_step(&c.points);
                assert!(
                    shrink < 0.35,
                    "{m:?}: largest step shrinks only to {shrink}"
                );
            }
        }
        // The kite's undetermined position is reported, not a NaN.
        let kite = fb(2.0, 2.0, 1.5, 1.5, 0.5, 0.2);
        assert!(kite.position(0.0, Branch::Plus).is_none());
    }

    #[test]
    fn unassemblable_linkage_has_no_circuits() {
        let m = fb(10.0, 1.0, 2.0, 3.0, 0.5, 0.5);
        assert!(m.input_ranges().is_empty());
        assert!(m.circuits(100).is_empty());
        assert!(m.position(0.3, Branch::Plus).is_none());
    }

    #[test]
    fn step_check_catches_a_branch_jump() {
        // Guards the continuity test itself: switching branch mid-circuit must fail it.
        let m = table_6_2();
        let mut points = m.circuits(SAMPLES)[0].points.clone();
        for (i, p) in points.iter_mut().enumerate().skip(SAMPLES / 2) {
            let phi = TAU * i as f64 / SAMPLES as f64;
            *p = m.position(phi, Branch::Minus).expect("crank").coupler_point;
        }
        assert!(step_ratio(&points) > 6.0);
        let mut fine = m.circuits(4 * SAMPLES)[0].points.clone();
        for (i, p) in fine.iter_mut().enumerate().skip(2 * SAMPLES) {
            let phi = TAU * i as f64 / (4 * SAMPLES) as f64;
            *p = m.position(phi, Branch::Minus).expect("crank").coupler_point;
        }
        assert!(max_step(&fine) / max_step(&points) > 0.9);
    }

    #[test]
    fn plus_branch_is_the_plus_root_of_eq_6_8() {
        let m = table_6_2();
        let (l1, l2, l3, l4) = m.lengths();
        for phi in [0.1, 1.0, 2.5, 4.0, 5.9] {
            let a = l3 * (Complex64::from_polar(l2, -phi) - l1);
            let b = l1 * l1 + l2 * l2 + l3 * l3 - l4 * l4 - 2.0 * l1 * l2 * phi.cos();
            let root = (4.0 * a.norm_sqr() - b * b).sqrt();
            for (branch, sign) in [(Branch::Plus, 1.0), (Branch::Minus, -1.0)] {
                let expected = (-b + Complex64::new(0.0, sign * root)) / (2.0 * a);
                let lambda = m.coupler_angle(phi, branch).expect("crank");
                assert_relative_eq!(lambda, expected.arg(), epsilon = 1e-12);
            }
        }
    }

    /// Naive DFT over uniform φ: `c_k = (1/N) Σ P(φ_i) e^{-jkφ_i}`.
    fn fourier(m: &FourBar, branch: Branch, n: usize, k: i32) -> Complex64 {
        let sum: Complex64 = (0..n)
            .map(|i| {
                let phi = TAU * i as f64 / n as f64;
                let p = m.position(phi, branch).expect("crank").coupler_point;
                to_complex(p) * Complex64::from_polar(1.0, -(k as f64) * phi)
            })
            .sum();
        sum / n as f64
    }

    #[test]
    fn table_6_1_fourier_coefficients() {
        let m = table_6_2();
        let task = [
            (-2, Complex64::new(-0.7574, 0.0774)),
            (-1, Complex64::new(-2.3581, 0.9571)),
            (0, Complex64::new(8.5305, 19.6441)),
            (1, Complex64::new(4.6530, -1.3332)),
            (2, Complex64::new(0.5513, -0.4648)),
        ];
        let errors = |branch| {
            task.map(|(k, expected)| {
                let c = fourier(&m, branch, 1024, k);
                if k == 0 {
                    (c - expected).norm() / expected.norm()
                } else {
                    (c.norm() - expected.norm()).abs() / expected.norm()
                }
            })
        };
        let plus = errors(Branch::Plus);
        let minus = errors(Branch::Minus);
        eprintln!("Table 6.1 relative errors, plus: {plus:?}, minus: {minus:?}");
        assert!(minus.iter().all(|&e| e < 3e-3), "{minus:?}");
    }

    #[test]
    fn translated_by_a_million_keeps_loop_closure() {
        let near = table_6_2();
        let far = FourBar::from_reference(
            1e6 + 10.0,
            1e6 + 14.0,
            0.1745,
            11.0,
            6.0,
            8.0,
            10.0,
            7.0,
            0.6981,
        )
        .expect("valid");
        assert_eq!(far.grashof(), near.grashof());
        let circuits = far.circuits(SAMPLES);
        // Round-off of coordinates near 1e6 is ~1e-10, well inside 1e-9 · 1e6.
        assert_loop_closure(&far, &circuits, 1e-9 * 1e6 / size(&far));
        // In fact the shape survives to the link sizes' precision.
        let offset = nalgebra::Vector2::new(1e6, 1e6);
        for (c_far, c_near) in circuits.iter().zip(near.circuits(SAMPLES)) {
            for (p, q) in c_far.points.iter().zip(&c_near.points) {
                assert!((p - offset - q).norm() < 1e-8);
            }
        }
        // A rocking linkage far away too (toggles are where precision is lost first).
        let rocking = fb(5.0, 4.5, 2.0, 4.0, 1.0, 1.5)
            .transformed(Complex64::new(1.0, 0.0), Complex64::new(-1e6, 3e6))
            .expect("valid");
        assert_loop_closure(&rocking, &rocking.circuits(SAMPLES), 1e-9 * 1e6 / 5.0);
    }

    #[test]
    fn transformed_maps_the_coupler_curve() {
        let s = Complex64::from_polar(1.7, 0.6);
        let c = Complex64::new(3.0, -2.0);
        for m in [table_6_2(), fb(5.0, 4.5, 4.0, 2.0, 1.0, 1.5)] {
            let t = m.transformed(s, c).expect("valid");
            assert_relative_eq!(t.ground_length(), 1.7 * m.ground_length(), epsilon = 1e-12);
            assert_eq!(t.grashof(), m.grashof());
            let (ours, theirs) = (m.circuits(SAMPLES), t.circuits(SAMPLES));
            assert_eq!(ours.len(), theirs.len());
            for (a, b) in ours.iter().zip(&theirs) {
                for (p, q) in a.points.iter().zip(&b.points) {
                    let mapped = from_complex(s * to_complex(*p) + c);
                    // At a toggle P moves like sqrt(φ - φ_toggle), so the round-off in
                    // the toggle angle shows up as ~sqrt(ε) there.
                    assert!((mapped - q).norm() < 1e-7 * size(&t));
                }
            }
        }
        let m = table_6_2();
        assert!(matches!(
            m.transformed(Complex64::new(0.0, 0.0), c),
            Err(Error::InvalidMechanism(_))
        ));
    }

    /// Largest distance from a point of `a` to the nearest point of `b`.
    fn one_sided_distance(a: &[Circuit], b: &[Circuit]) -> f64 {
        let b: Vec<Point> = b.iter().flat_map(|c| c.points.iter().copied()).collect();
        a.iter()
            .flat_map(|c| c.points.iter())
            .map(|p| {
                b.iter()
                    .map(|q| (p - q).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn cognates_trace_the_same_coupler_curve() {
        for m in [
            table_6_2(),
            fb(2.0, 4.0, 5.0, 4.5, 1.0, 1.5),
            fb(5.0, 4.5, 2.0, 4.0, -0.5, 1.5),
            fb(4.0, 2.8, 3.0, 3.4, 1.0, -0.7),
        ] {
            let original = m.circuits(400);
            let cognates = m.cognates().expect("coupler point off the joints");
            let zeta = Complex64::new(m.coupler_point[0], m.coupler_point[1]) / m.coupler;
            let c0 = cognates[0].ground[1];
            assert!((cognates[1].ground[1] - c0).norm() < 1e-12);
            // Exact: every position of the original is a closed position of each cognate
            // with the same coupler point.
            for circuit in &original {
                for (&phi, &branch) in circuit.input_angles.iter().zip(&circuit.branches) {
                    let pos = m.position(phi, branch).expect("feasible");
                    let (a0, b0) = (to_complex(m.ground[0]), to_complex(m.ground[1]));
                    let (a, b, p) = (
                        to_complex(pos.a),
                        to_complex(pos.b),
                        to_complex(pos.coupler_point),
                    );
                    let (va, vb, vq) = (a - a0, b - a, b - b0);
                    let joints = [
                        (a0 + zeta * vb, a0 + zeta * vb + zeta * va),
                        (
                            b0 + (zeta - 1.0) * vb,
                            b0 + (zeta - 1.0) * vb + (1.0 - zeta) * vq,
                        ),
                    ];
                    for (cog, (j1, j2)) in cognates.iter().zip(joints) {
                        let tol = 1e-9 * size(cog);
                        let piv = [to_complex(cog.ground[0]), to_complex(cog.ground[1])];
                        assert!(((j1 - piv[0]).norm() - cog.crank).abs() < tol);
                        assert!(((j2 - j1).norm() - cog.coupler).abs() < tol);
                        assert!(((j2 - piv[1]).norm() - cog.rocker).abs() < tol);
                        let uv = Complex64::new(cog.coupler_point[0], cog.coupler_point[1]);
                        let q = j1 + uv * (j2 - j1) / (j2 - j1).norm();
                        assert!((q - p).norm() < tol);
                    }
                }
            }
            // Point sets: the cognates' own traced circuits cover the same curve.
            for cog in &cognates {
                let dense = cog.circuits(4000);
                let gap = dense
                    .iter()
                    .map(|c| max_step(&c.points))
                    .fold(0.0, f64::max);
                assert!(one_sided_distance(&original, &dense) <= gap);
                let theirs = cog.circuits(400);
                let ours_dense = m.circuits(4000);
                let gap = ours_dense
                    .iter()
                    .map(|c| max_step(&c.points))
                    .fold(0.0, f64::max);
                assert!(one_sided_distance(&theirs, &ours_dense) <= gap);
            }
        }
        let on_joint = fb(2.0, 4.0, 5.0, 4.5, 0.0, 0.0);
        assert!(matches!(on_joint.cognates(), Err(Error::Degenerate(_))));
    }

    #[test]
    fn invalid_dimensions_are_errors() {
        let g = [Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
        let bad = [
            FourBar::new(g, -1.0, 1.0, 1.0, [0.0, 0.0]),
            FourBar::new(g, 1.0, 0.0, 1.0, [0.0, 0.0]),
            FourBar::new(g, 1.0, 1.0, f64::NAN, [0.0, 0.0]),
            FourBar::new(g, 1.0, 1.0, 1.0, [f64::INFINITY, 0.0]),
            FourBar::new([g[0], g[0]], 1.0, 1.0, 1.0, [0.0, 0.0]),
            FourBar::new(
                [Point::new(1e6, 0.0), Point::new(1e6 + 1e-9, 0.0)],
                1.0,
                1.0,
                1.0,
                [0.0, 0.0],
            ),
            FourBar::from_reference(0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0),
            FourBar::from_reference(0.0, 0.0, f64::NAN, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0),
        ];
        for (i, result) in bad.into_iter().enumerate() {
            assert!(
                matches!(result, Err(Error::InvalidMechanism(_))),
                "case {i}"
            );
        }
    }

    #[test]
    fn serializes_as_the_design_contract() {
        let m = FourBar::new(
            [Point::new(0.0, 1.0), Point::new(2.0, 3.0)],
            1.0,
            2.5,
            1.5,
            [0.5, -0.25],
        )
        .expect("valid");
        let json = serde_json::to_string(&m).expect("serializable");
        assert_eq!(
            json,
            r#"{"ground":[[0.0,1.0],[2.0,3.0]],"crank":1.0,"coupler":2.5,"rocker":1.5,"coupler_point":[0.5,-0.25]}"#
        );
        let back: FourBar = serde_json::from_str(&json).expect("parsable");
        assert_eq!(back, m);
    }

    #[test]
    fn reference_parameters_map_to_the_contract() {
        let m = table_6_2();
        assert_relative_eq!(m.ground_length(), 11.0, epsilon = 1e-12);
        assert_relative_eq!(m.ground_angle(), 0.1745, epsilon = 1e-12);
        assert_relative_eq!(m.coupler_point[0], 7.0 * 0.6981f64.cos(), epsilon = 1e-12);
        assert_relative_eq!(m.coupler_point[1], 7.0 * 0.6981f64.sin(), epsilon = 1e-12);
        assert_eq!(m.ground[0], Point::new(10.0, 14.0));
    }

    proptest! {
        #![proptest_config(Config {
            cases: 256,
            rng_seed: RngSeed::Fixed(0x4b1a),
            failure_persistence: None,
            ..Config::default()
        })]
        #[test]
        fn random_linkages_close_and_count_circuits(
            l1 in 0.2f64..5.0, l2 in 0.2f64..5.0, l3 in 0.2f64..5.0, l4 in 0.2f64..5.0,
            u in -3.0f64..3.0, v in -3.0f64..3.0,
            x0 in -10.0f64..10.0, y0 in -10.0f64..10.0, theta in -3.0f64..3.0,
        ) {
            let m = FourBar::from_reference(x0, y0, theta, l1, l2, l3, l4, u.hypot(v), v.atan2(u))
                .expect("valid");
            let circuits = m.circuits(200);
            let ranges = m.input_ranges();
            let assemblable = !ranges.is_empty();
            match m.grashof() {
                g if g.is_grashof() => prop_assert_eq!(circuits.len(), 2),
                Grashof::TripleRocker { .. } if assemblable => prop_assert_eq!(circuits.len(), 1),
                _ => {}
            }
            let full = ranges.len() == 1 && ranges[0].is_full();
            if assemblable {
                prop_assert_eq!(circuits.iter().all(|c| c.full_rotation), full);
            }
            if m.grashof() != Grashof::ChangePoint {
                prop_assert_eq!(full, m.grashof().input_is_crank());
            }
            assert_loop_closure(&m, &circuits, 1e-9);
            let fine = m.circuits(800);
            for (c, f) in circuits.iter().zip(&fine) {
                prop_assert!(max_step(&f.points) < 0.5 * max_step(&c.points));
            }
        }
    }
}
