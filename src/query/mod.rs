//! Queries, the fourth stage: a task path answered by placed [`mechanism::Mechanism`]s,
//! refined on the true point-to-curve [`fit`] ([`query_path`]), and a task motion analysed
//! body point by body point ([`identify`]) and body line by body line ([`lines`]), its
//! constraints paired into 1-dof mechanisms by [`assembly`] ([`query_motion`]). It hands
//! ranked reports to [`crate::report`] and mechanisms to [`crate::synth`].

pub mod assembly;
pub mod bounds;
pub mod burmester;
pub mod defects;
pub mod fit;
pub mod frames;
pub mod identify;
pub mod lines;
pub mod mechanism;
mod motion;
mod path;
mod pose_fit;

pub use motion::*;
pub use path::*;
