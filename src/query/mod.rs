//! Queries: a task path answered by placed mechanisms ([`query_path`]), and a task motion
//! answered by mechanisms made of the point constraints its body points follow
//! ([`query_motion`]).

mod motion;
mod path;

pub use motion::*;
pub use path::*;
