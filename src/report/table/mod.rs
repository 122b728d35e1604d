//! The text tables of the engine's stages: each stage's result type gets its `to_table`
//! here, so the stages compute and the report tells.

mod convexity;
mod library;
mod manifold;
mod synth;
