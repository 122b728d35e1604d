//! Numerical tools every stage shares: the discrete Fourier transform with its naive oracle
//! and finite Fourier series (chapter 3), and a seeded random number generator.

pub mod fourier;
pub(crate) mod rng;
