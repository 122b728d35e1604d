//! The mechanism model, between identification and the queries: the [`assembly`] of a
//! motion's constraints into 1-dof mechanisms, verified pose by pose; how well a
//! placed mechanism's own curve [`fit`]s task points, the joint positions along its input
//! ([`frames`]), the design [`bounds`] answers are held to, the [`defects`] of a mechanism
//! over its task, every revolute answer in the [`general`] linkage form, and the maximum-likelihood dimensions of a noisy motion (`pose_fit`).
//! The placed [`Mechanism`](crate::library::mechanism::Mechanism) itself is the library's:
//! a point constraint of the identification stage can be a four-bar's coupler curve.

pub mod assembly;
pub mod bounds;
pub mod defects;
pub mod fit;
pub mod frames;
pub mod general;
pub(crate) mod pose_fit;
