//! Four-bar linkages: position analysis, Grashof class, feasible input ranges, circuits
//! and cognates (reference chapter 6.1).
//!
//! A [`FourBar`] is stored by its pivots, link lengths and coupler-frame coupler point
//! (the DESIGN contract). [`FourBar::position`] solves the loop closure (eq. 6.8) on
//! either assembly [`Branch`]; [`FourBar::circuits`] traces every closed loop of the
//! configuration space continuously, joining the two branches at the toggle positions
//! when the input rocks. Any revolute linkage (a six-bar too) has the general form
//! [`Linkage`]: joints, the crank and dyads in solving order; [`SixBar`] is the
//! Stephenson III and Watt I six-bars by their own closed form; [`Trammel`] the elliptical
//! trammel's loop of configurations.

mod four_bar;
mod general;
mod grashof;
mod six_bar;
mod trammel;

pub use four_bar::{Branch, Circuit, FourBar, FourBarPosition, InputRange};
pub use general::{Linkage, Trace, MAX_JOINTS};
pub use grashof::{Grashof, Link};
pub use six_bar::{Side, SixBar, SixBarCircuit, SixBarKind, SixBarPosition};
pub use trammel::Trammel;

/// Linkages the tests share: a crank-rocker and two six-bars built on it.
#[cfg(test)]
pub mod fixtures {
    use crate::kinematics::geom::Point;
    use crate::kinematics::linkage::{Branch, FourBar, Side, SixBar, SixBarKind};

    /// The crank-rocker `(0, 0) (4, 0)`, crank 1, coupler 3.5, rocker 3, tracing `coupler_point`.
    pub fn crank_rocker(coupler_point: [f64; 2]) -> FourBar {
        FourBar::new(
            [Point::new(0.0, 0.0), Point::new(4.0, 0.0)],
            1.0,
            3.5,
            3.0,
            coupler_point,
        )
        .expect("valid")
    }

    /// A Stephenson III and a Watt I on [`crank_rocker`] (coupler point `(1.5, 1.2)`), each
    /// turning fully.
    pub fn six_bars() -> [SixBar; 2] {
        let four_bar = crank_rocker([1.5, 1.2]);
        let six_bar = |kind, anchor, link_c, link_e| SixBar {
            kind,
            four_bar,
            branch: Branch::Plus,
            anchor,
            link_c,
            link_e,
            side: Side::Left,
            point: [1.5, 0.8],
        };
        let both = [
            six_bar(SixBarKind::StephensonIii, [4.5, 4.0], 3.0, 3.0),
            six_bar(SixBarKind::WattI, [1.5, 1.0], 2.5, 2.5),
        ];
        for s in &both {
            assert!(s.circuit(360).is_some(), "{:?} turns fully", s.kind);
        }
        both
    }
}
