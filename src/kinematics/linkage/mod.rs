//! Four-bar linkages: position analysis, Grashof class, feasible input ranges, circuits
//! and cognates (reference chapter 6.1).
//!
//! A [`FourBar`] is stored by its pivots, link lengths and coupler-frame coupler point
//! (the DESIGN contract). [`FourBar::position`] solves the loop closure (eq. 6.8) on
//! either assembly [`Branch`]; [`FourBar::circuits`] traces every closed loop of the
//! configuration space continuously, joining the two branches at the toggle positions
//! when the input rocks. Any revolute linkage (a six-bar too) has the general form
//! [`Linkage`]: joints, the crank and dyads in solving order; [`SixBar`] is the
//! Stephenson III and Watt I six-bars by their own closed form.

#[cfg(test)]
pub mod fixtures;
mod four_bar;
mod general;
mod grashof;
mod six_bar;

pub use four_bar::{Branch, Circuit, FourBar, FourBarPosition, InputRange};
pub use general::{Linkage, Trace, MAX_JOINTS};
pub use grashof::{Grashof, Link};
pub use six_bar::{Side, SixBar, SixBarCircuit, SixBarKind, SixBarPosition};
