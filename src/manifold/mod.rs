//! Constraint manifolds of planar 6R closed chains (chapter 5), a stage beside the
//! chapter 6 synthesis: a task motion becomes an image curve, each 3R open chain a pair of
//! sheared hyperboloids around it, and the synthesis finds chains whose manifolds contain
//! the whole curve as tightly as it allows, verified by inverse kinematics.
//!
//! [`ThreeRChain`] is one open chain and [`ConstraintManifold`] its manifold (eqs. 5.1–5.9,
//! Table 5.1); [`InterpolatingSpline`] is the cubic C2 B-spline motion through given
//! positions at their time parameters (chapter 5.2) and [`ImageCurve`] its samples, the
//! curve of a task motion as [`task_image_curve`] chooses it;
//! [`containment`] reports where a curve leaves a manifold; [`synthesize_6r`] searches.
//!
//! ```
//! use kinatlas::manifold::{synthesize_6r, ImageCurve, InterpolatingSpline, SixROptions};
//! use kinatlas::Pose;
//!
//! # fn main() -> kinatlas::Result<()> {
//! // Table 5.2's positions (the fourth at u = 0.75, see library/examples).
//! let rows: [(f64, f64, f64, f64); 5] = [(2.0448, -0.1940, 0.0, 0.0), (1.9067, 1.5029, 30.0, 0.2),
//!             (-0.8894, 3.4852, -15.0, 0.5), (-0.7851, 3.2652, 15.0, 0.75),
//!             (-2.3005, 3.1448, 31.0, 1.0)];
//! let poses: Vec<Pose> = rows.iter().map(|r| Pose::new(r.0, r.1, r.2.to_radians())).collect();
//! let u: Vec<f64> = rows.iter().map(|r| r.3).collect();
//! let curve = InterpolatingSpline::new(&poses, &u)?.image_curve(200)?;
//! let report = synthesize_6r(&curve, &SixROptions::default(), &[])?;
//! let best = &report.results[0];
//! assert!(best.verified);
//! assert!(best.chains.iter().all(|c| c.containment.contained && c.motion.continuous));
//! # Ok(())
//! # }
//! ```

pub mod annulus;
pub mod chain;
pub mod synthesis;
pub mod task;

pub use annulus::{least_area_annulus, Annulus};
pub use chain::{ConstraintManifold, ReferenceParameters, ThreeRChain};
pub use synthesis::{
    chain_report, containment, follow, synthesize_6r, ChainMotion, ChainReport, Containment,
    Excursion, MotionSummary, SixROptions, SixRReport, SixRSolution,
};
pub use task::{
    task_image_curve, ImageCurve, InterpolatingSpline, INTERPOLATED_SAMPLES,
    MAX_INTERPOLATED_POSITIONS,
};
