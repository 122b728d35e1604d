//! Shape, the second stage: a trajectory becomes a [`curve::Curve`] resampled by arc length,
//! its four [`signature`]s and their Fourier [`descriptor`]s (chapter 9), and two curves are
//! [`align`]ed exactly on their complex coefficients. It hands index vectors to
//! [`crate::library`] and alignments to [`crate::query`].

pub mod align;
pub mod curve;
pub mod descriptor;
pub mod distance;
pub mod signature;
pub mod spline;
