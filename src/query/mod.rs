//! Queries, the last engine stage: a task path answered by placed
//! [`Mechanism`](crate::library::mechanism::Mechanism)s, refined on the true point-to-curve
//! [fit](crate::mechanism::fit) ([`query_path`]), and a task motion analysed body point by
//! body point ([`crate::identify`]) and body line by body line ([`crate::lines`]), its
//! constraints paired into 1-dof mechanisms by [`crate::mechanism::assembly`]
//! ([`query_motion`]). It hands ranked reports to [`crate::report`] and mechanisms to
//! [`crate::synth`].

mod motion;
mod path;

pub use motion::*;
pub use path::*;
