//! The built `kinatlas` binary, run in temporary directories: one test binary, one module
//! per use, sharing the tiny library of [`common`].

mod analyze;
mod bad_input;
mod browser;
mod browser_bounds;
mod browser_edit;
mod browser_keep;
mod common;
mod compare;
mod convexity;
mod describe;
mod examples;
mod front_ends;
mod fuzz;
mod library;
mod lines;
mod linkage;
mod motion;
mod path;
mod poses;
mod readme;
mod serve;
mod sixr;
mod synth;
mod yields;
