//! kinatlas (crate docs written below).
#![warn(missing_docs)]

pub mod error;
pub mod geom;
pub mod linkage;

pub use error::{Error, Result};
