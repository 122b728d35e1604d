//! kinatlas (crate docs written below).
#![warn(missing_docs)]

pub mod align;
pub mod curve;
pub mod describe;
pub mod descriptor;
pub mod error;
pub mod fourier;
pub mod geom;
pub mod input;
pub mod linkage;
pub mod motion;
pub mod signature;

pub use error::{Error, Result};
