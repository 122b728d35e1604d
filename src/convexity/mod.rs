//! Kinematic convexity of planar displacements (chapter 4), a stage beside the motions of
//! [`crate::kinematics`]: the image space of displacements as unit quaternions with an
//! approximately bi-invariant metric ([`ImageSpace`], eqs. 2.12–2.13), convex combinations
//! and the projective test ([`combination`], eqs. 4.1–4.3), the convex hull of a set of
//! displacements ([`hull`]), rational Bézier motions by de Casteljau's algorithm
//! ([`bezier`], eqs. 4.4–4.5) and the kinematic separation of a motion from a fixed
//! displacement by subdivision ([`mod@separation`], eqs. 4.6–4.12).
//!
//! ```
//! use kinatlas::convexity::{separation, ImageMotion, ImageSpace, SeparationOptions};
//! use kinatlas::Pose;
//!
//! # fn main() -> kinatlas::Result<()> {
//! let controls = [Pose::new(0.0, 0.0, 0.0), Pose::new(2.0, 1.0, 0.5), Pose::new(4.0, 0.0, 1.0), Pose::new(6.0, 1.0, 1.2)];
//! let obstacle = Pose::new(3.0, 2.0, 0.4);
//! let space = ImageSpace::for_poses(&controls);
//! let motion = ImageMotion::bezier(&controls, space)?;
//! let found = separation(&motion, &obstacle, &SeparationOptions::default())?;
//! // The estimate after each level is a lower bound, the nearest pose's distance an upper one.
//! assert!(found.levels.iter().all(|&d| d <= found.distance + 1e-12));
//! assert!(found.distance - found.levels[found.levels.len() - 1] <= 1e-4 * found.distance);
//! # Ok(())
//! # }
//! ```

pub mod bezier;
pub mod combination;
pub mod hull;
pub mod image;
pub mod separation;

pub use bezier::{BezierCurve, ImageMotion};
pub use hull::{hull_of_poses, Hull, HullMethod, PoseHull};
pub use image::{DoubleQuaternion, ImagePoint, ImageSpace};
pub use separation::{separation, LengthSource, Sampled, Separation, SeparationOptions, Stop};

/// All `k`-subsets of `0..n`, increasing.
pub(crate) fn combinations(n: usize, k: usize) -> impl Iterator<Item = Vec<usize>> {
    let mut next = (k <= n).then(|| (0..k).collect::<Vec<usize>>());
    std::iter::from_fn(move || {
        let current = next.take()?;
        let mut c = current.clone();
        let mut i = k;
        while i > 0 {
            i -= 1;
            if c[i] < n - k + i {
                c[i] += 1;
                for j in i + 1..k {
                    c[j] = c[j - 1] + 1;
                }
                next = Some(c);
                break;
            }
        }
        Some(current)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_enumerates_subsets() {
        assert_eq!(combinations(5, 3).count(), 10);
        assert_eq!(combinations(3, 3).collect::<Vec<_>>(), vec![vec![0, 1, 2]]);
        assert_eq!(combinations(2, 3).count(), 0);
    }
}
