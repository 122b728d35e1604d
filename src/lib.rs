//! kinatlas (crate docs written below).
#![warn(missing_docs)]

pub mod curve;
pub mod descriptor;
pub mod error;
pub mod fourier;
pub mod geom;
pub mod signature;

pub use error::{Error, Result};
