//! # kinatlas
//!
//! A constraint-library database and retrieval engine for task-centred mechanism design
//! (after the dissertation *Variational Kinematic Geometry*; equation numbers in these docs
//! are the reference's). A task — a path a point must trace, or a motion a body must follow —
//! is turned into curves, the curves into Fourier descriptors of four shape signatures, and
//! those are matched against an atlas of mechanically realizable constraint curves; the
//! exact alignment of a match places its mechanism, with real dimensions, in the task's
//! coordinates.
//!
//! ```
//! use kinatlas::kinematics::geom::{from_complex, to_complex};
//! use kinatlas::kinematics::linkage::FourBar;
//! use kinatlas::shape::align::{align, curve_spectrum, AlignOptions};
//! use kinatlas::shape::curve::Curve;
//! use kinatlas::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions};
//! use num_complex::Complex64;
//!
//! # fn main() -> kinatlas::Result<()> {
//! // A known crank-rocker (the reference's Table 6.2) and one of its coupler circuits.
//! let linkage = FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981)?;
//! let circuit = Curve::closed(linkage.circuits(360)[1].points.clone())?;
//!
//! // A task: the same curve at half the size, turned, moved and traced the other way.
//! let (s, c) = (Complex64::from_polar(0.5, 1.0), Complex64::new(3.0, -2.0));
//! let mut task: Vec<_> = circuit.points().iter().map(|p| from_complex(s * to_complex(*p) + c)).collect();
//! task.reverse();
//! let task = Curve::closed(task)?;
//!
//! // Same shape, same unit-normalized descriptors (chapter 9.3); the position descriptor
//! // also sees the direction (reversal swaps the harmonics n and -n).
//! let options = DescriptorOptions::default();
//! let fd = |curve: &Curve| Descriptor::of(DescriptorKind::Position, curve, &options);
//! let (a, b) = (fd(&task)?.index_vector(), fd(&circuit.reversed())?.index_vector());
//! assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-3));
//!
//! // ... and the alignment recovers the similarity, so the linkage can be placed.
//! let found = align(&curve_spectrum(&task, 256)?, &curve_spectrum(&circuit, 256)?, &AlignOptions::default())?;
//! assert!(found.reversed && found.error < 1e-3);
//! let placed = linkage.transformed(found.transform.scale_rotation(), found.transform.translation())?;
//! assert!((placed.crank - 3.0).abs() < 1e-2 && (placed.coupler - 4.0).abs() < 1e-2);
//! # Ok(())
//! # }
//! ```
//!
//! The main job end to end: build a (tiny) library, then ask it which mechanism makes a
//! point trace a circle.
//!
//! ```
//! use kinatlas::{query_path, Atlas, Mechanism, PathQueryOptions, Point, Preset};
//!
//! # fn main() -> kinatlas::Result<()> {
//! let dir = tempfile::tempdir()?;
//! let file = dir.path().join("tiny.sqlite");
//! kinatlas::library::build::build(&Preset::named("tiny")?, &file, &|_| {})?;
//! let atlas = Atlas::open(&file)?;
//!
//! let circle: Vec<Point> = (0..40)
//!     .map(|i| {
//!         let t = std::f64::consts::TAU * i as f64 / 40.0;
//!         Point::new(5.0 + 2.0 * t.cos(), 1.0 + 2.0 * t.sin())
//!     })
//!     .collect();
//! let report = query_path(&atlas, &circle, &PathQueryOptions::default())?;
//! let best = &report.results[0];
//! assert!(best.fit_error < 1e-6);
//! let Mechanism::Crank { center, radius } = best.mechanism else { panic!("not a crank") };
//! assert!((center[0] - 5.0).abs() < 1e-6 && (radius - 2.0).abs() < 1e-6);
//! # Ok(())
//! # }
//! ```
//!
//! ## Concepts and flow
//!
//! ```text
//! task file ─▶ motion / path ─▶ curve (arc-length resampled) ─▶ signature ─▶ descriptor
//!                                                                                │
//! preset ─▶ families ─▶ curves ─▶ descriptors ─▶ SQLite store + k-d trees ─▶ k-NN ┘
//!                                                                                │
//!               placed mechanisms ◀─ refinement ◀─ placement ◀─ exact alignment ◀┘
//! ```
//!
//! The modules follow the flow, each stage using only the ones before it:
//!
//! 1. [`input`] reads task files into points and poses.
//! 2. [`kinematics`]: [`kinematics::geom`] (points, poses, planar quaternions, equiform
//!    transforms, lines), [`kinematics::motion`] ([`Motion`] and [`BSplineMotion`], whose
//!    body points trace paths: [`Motion::trajectory`]) and [`kinematics::linkage`]
//!    ([`FourBar`] solves the loop closure, eq. 6.8, classifies Grashof types and traces each
//!    circuit continuously). [`numeric`] holds the DFT and the finite Fourier series
//!    (eqs. 3.10–3.20) every stage shares.
//!    [`convexity`] is chapter 4's kinematic convexity beside them: displacements as unit
//!    quaternions with an approximately bi-invariant metric, the convex hull of a set of
//!    displacements, Bézier motions and their separation from a fixed displacement.
//! 3. [`shape`]: [`Curve`] is a closed or open polyline; [`Curve::closed_samples`] gives the
//!    evenly spaced closed curve every descriptor is computed on (open curves double traced,
//!    chapter 7.4); [`shape::signature`] holds the four signatures (eqs. 9.2–9.7) and
//!    [`Descriptor`] their Fourier descriptors, with the chapter 9 distance and the vector
//!    indexed for nearest-neighbour search ([`DescriptorKind`] is the registry of kinds by
//!    stable name); [`shape::align::align`] finds the similarity, start shift and direction
//!    between two curves from their complex coefficients.
//! 4. [`library`]: [`library::family`] generates the constraint curves, [`Preset`] says
//!    which and how densely, [`library::build::build`] describes and stores them in one
//!    SQLite file ([`library::store`]) with a k-d tree per descriptor kind
//!    ([`library::index`]); [`Atlas`] opens it. A library entry placed in a task's
//!    coordinates is a [`Mechanism`], tracing its own curve.
//! 5. [`identify`] finds the body points of a motion that follow circles, lines and ellipses
//!    (chapter 7.5), maps each body point's match against the library's families
//!    (chapter 8.5) and answers precision poses with Burmester theory
//!    ([`identify::burmester`]); [`lines`] does the same for body lines (chapter 10).
//! 6. [`mechanism`] is the model of what the constraints make: the
//!    [`mechanism::assembly`] catalogue pairs them into 1-dof mechanisms verified by
//!    re-assembly through the motion, [`mechanism::fit`] measures and refines a mechanism on
//!    the true fit to task points, with [`mechanism::bounds`], [`mechanism::defects`] and
//!    [`mechanism::frames`] beside them.
//! 7. [`query`]: [`query_path`] answers a path with ranked [`Mechanism`]s placed in the
//!    path's coordinates and refined; [`query_motion`] gathers a motion's point and line
//!    constraints and ranks the mechanisms they assemble into.
//! 8. [`synth`] is the chapter 6 Fourier synthesis of four-bars; [`manifold`] the
//!    chapter 5 synthesis of planar 6R closed chains by constraint manifolds.
//! 9. [`compare`] measures the four descriptor kinds against each other on a labelled,
//!    seeded benchmark and computes the descriptor error maps of chapter 9.7.
//! 10. [`report`] draws and tells: [`report::describe`] (a path's descriptors and spectra),
//!     [`report::svg`] and [`report::plot`] (drawings, error maps), [`report::compare`] (the
//!     comparison's tables and pictures) and [`report::table`] (every other stage's answer as
//!     text).
//! 11. [`task`] is the one task layer under every front end: a request type per task kind,
//!     filled alike by the command line, an HTTP body and Python's keywords, with its
//!     defaults and its validation in one place; [`serve`] answers those tasks over HTTP.
#![warn(missing_docs)]

pub mod analysis;
pub mod cancel;
pub mod compare;
pub mod convexity;
pub mod error;
pub mod identify;
pub mod input;
pub mod kinematics;
pub mod library;
pub mod limits;
pub mod lines;
pub mod manifold;
pub mod mechanism;
pub mod numeric;
pub mod query;
pub mod report;
pub mod serve;
pub mod shape;
pub mod synth;
pub mod task;

pub use error::{Error, Result, StoreError};
pub use kinematics::geom::{Point, Pose};
pub use kinematics::linkage::FourBar;
pub use kinematics::motion::{BSplineMotion, Motion};
pub use library::atlas::Atlas;
pub use library::mechanism::Mechanism;
pub use library::preset::Preset;
pub use query::{query_motion, query_path, MotionQueryOptions, PathQueryOptions};
pub use shape::curve::Curve;
pub use shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions};
