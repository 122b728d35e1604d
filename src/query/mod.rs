//! Queries, the last engine stage: a task path answered by placed
//! [`Mechanism`](crate::library::mechanism::Mechanism)s, refined on the true point-to-curve
//! [fit](crate::mechanism::fit) ([`query_path`]), and a task motion analysed body point by
//! body point ([`crate::identify`]) and body line by body line ([`crate::lines`]), its
//! constraints paired into 1-dof mechanisms by [`crate::mechanism::assembly`]
//! ([`query_motion`]). It hands ranked reports to [`crate::report`] and mechanisms to
//! [`crate::synth`].

mod criterion;
mod motion;
mod path;

pub use criterion::{Criterion, RESIDUAL_FLOOR};
pub use motion::*;
pub use path::*;

/// The note of a query that left out `n` candidate entries it could not read or regenerate
/// from their stored parameters: an intact library has none.
pub(crate) fn damaged_note(n: usize) -> String {
    format!(
        "{n} library entries among the candidates could not be read or regenerated from their \
         stored parameters and were left out: the library looks damaged; run `kinatlas verify`"
    )
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}
