//! The text tables of the engine's stages, what the command line prints without `--json`:
//! each stage's result type gets its `to_table` here, so the stages compute and the report
//! tells.

mod convexity;
mod library;
mod manifold;
pub mod motion;
pub mod path;
mod synth;
