//! Kinematics, the first stage: planar geometry and displacements, motions and the
//! trajectories of their body points and lines, and four-bar linkages (chapters 2, 6.1,
//! 10.1). It hands points, poses and trajectories to [`crate::shape`].

pub mod geom;
pub mod linkage;
pub mod motion;
