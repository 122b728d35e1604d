//! Plain-text tables of the query answers, what the command line prints without `--json`.

pub mod motion;
pub mod path;
