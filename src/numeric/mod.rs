//! Numerical tools every stage shares: the discrete Fourier transform with its naive oracle
//! and finite Fourier series (chapter 3), and a seeded random number generator.

/// The most sweeps of any iterative matrix decomposition (SVD, Schur): an ill-posed fit
/// fails instead of iterating without end.
pub const DECOMPOSITION_SWEEPS: usize = 1_000;

pub mod fourier;
pub(crate) mod rng;
