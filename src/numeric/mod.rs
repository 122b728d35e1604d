//! Numerical tools every stage shares: the discrete Fourier transform with its naive oracle
//! and finite Fourier series (chapter 3), and a seeded random number generator.

/// The most sweeps of any iterative matrix decomposition (SVD, Schur): an ill-posed fit
/// fails instead of iterating without end.
pub const DECOMPOSITION_SWEEPS: usize = 1_000;
/// The SVD's convergence tolerance (nalgebra's default for `f64`).
pub const SVD_EPSILON: f64 = 5.0 * f64::EPSILON;

pub mod fourier;
pub mod rng;
