//! The image space of planar displacements with the approximately bi-invariant metric
//! (chapters 2.2–2.3 and 4.1).

use nalgebra::Vector4;

use crate::error::{Error, Result};
use crate::kinematics::geom::{PlanarQuaternion, Pose};

/// An oriented image point: signed homogeneous coordinates `(G1, G2, G3, G4)` of a planar
/// displacement in oriented projective three-space (chapter 4.1.1). `wG` is the same
/// oriented point for `w > 0` and the oppositely sensed one for `w < 0`.
pub type ImagePoint = Vector4<f64>;

/// The double-quaternion form of a displacement (eq. 2.12): the unit quaternions
/// `G = w(F1, F2, F3, F4)` and `H = w(-F1, -F2, F3, F4)` of the rotation of SO(4) that
/// approximates it, with `w` of eq. 2.13.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleQuaternion {
    /// `G`, the image point used throughout chapter 4.
    pub g: ImagePoint,
    /// `H`, its companion (the same displacement seen from the other side).
    pub h: ImagePoint,
}

impl DoubleQuaternion {
    /// The Plücker form `(B, B0) = ((G + H)/2, (G - H)/2)` of eq. 2.9, here
    /// `B = w(0, 0, F3, F4)` and `B0 = w(F1, F2, 0, 0)` (eq. 2.10).
    pub fn plucker(&self) -> (ImagePoint, ImagePoint) {
        ((self.g + self.h) * 0.5, (self.g - self.h) * 0.5)
    }
}

/// The image space for a characteristic length `R` (eq. 2.4): displacements become unit
/// quaternions `G` (eqs. 2.12–2.13) on the 3-sphere, where the angle between two of them,
/// `arccos |G_a · G_b|`, is a metric on displacements that is exactly invariant under
/// rotations about the origin on either side and approximately (better for larger `R`)
/// under translations.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ImageSpace {
    length: f64,
}

impl ImageSpace {
    /// The image space for the characteristic length `length`; [`Error::InvalidOption`]
    /// unless it is finite and positive.
    pub fn new(length: f64) -> Result<Self> {
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::InvalidOption(format!(
                "the characteristic length must be finite and positive, got {length}"
            )));
        }
        Ok(Self { length })
    }

    /// The default characteristic length for displacements `poses`: the largest distance
    /// of a moving-frame origin from the fixed origin, so every dimensionless translation
    /// `d/R` is at most one (1 when all origins are at the fixed origin, or none is finite).
    pub fn for_poses(poses: &[Pose]) -> Self {
        let reach = poses
            .iter()
            .map(|p| p.x.hypot(p.y))
            .filter(|r| r.is_finite())
            .fold(0.0, f64::max);
        Self {
            length: if reach > 0.0 { reach } else { 1.0 },
        }
    }

    /// The characteristic length `R`.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The dimensionless planar quaternion `F` of eq. 2.4, with `F4 = cos(theta/2)` as the
    /// angle is given (so `theta + 2 pi` is the oppositely sensed point).
    pub fn dimensionless(&self, pose: &Pose) -> PlanarQuaternion {
        let z = PlanarQuaternion::from_pose(pose);
        PlanarQuaternion::new(z.z1 / self.length, z.z2 / self.length, z.z3, z.z4)
    }

    /// `F` of a planar quaternion `Z` in the length unit of the poses (translation parts
    /// divided by `R`); homogeneous, so any multiple of `Z` gives the same multiple of `F`.
    pub fn from_planar(&self, z: &PlanarQuaternion) -> ImagePoint {
        ImagePoint::new(z.z1 / self.length, z.z2 / self.length, z.z3, z.z4)
    }

    /// `G` and `H` of eq. 2.12, normalized by `w` of eq. 2.13,
    /// `w = 2R / sqrt(d1^2 + d2^2 + 4R^2)`.
    pub fn double(&self, pose: &Pose) -> DoubleQuaternion {
        let f = self.dimensionless(pose);
        let w = 2.0 * self.length
            / (pose.x * pose.x + pose.y * pose.y + 4.0 * self.length.powi(2)).sqrt();
        DoubleQuaternion {
            g: ImagePoint::new(f.z1, f.z2, f.z3, f.z4) * w,
            h: ImagePoint::new(-f.z1, -f.z2, f.z3, f.z4) * w,
        }
    }

    /// The unit image point `G` of a displacement (eqs. 2.12–2.13).
    pub fn image(&self, pose: &Pose) -> ImagePoint {
        self.double(pose).g
    }

    /// The displacement an image point (any nonzero multiple of `G`) represents, `theta`
    /// in `(-pi, pi]`. [`Error::Degenerate`] when its rotation part `(G3, G4)` is zero or it
    /// is not finite.
    pub fn pose(&self, g: &ImagePoint) -> Result<Pose> {
        PlanarQuaternion::new(g[0] * self.length, g[1] * self.length, g[2], g[3]).to_pose()
    }

    /// The distance between the displacements of two nonzero image points: the angle
    /// `arccos |G_a · G_b|` between the unit quaternions, in `[0, pi/2]`, blind to the
    /// sense (a point and its antipode are the same displacement). The reference writes
    /// the squared angle (chapter 4.4); the angle itself is the metric, minimal at the
    /// same place.
    pub fn distance(a: &ImagePoint, b: &ImagePoint) -> f64 {
        angle_of_cosine(a.dot(b).abs() / (a.norm() * b.norm()))
    }

    /// The projection used to draw image points: onto the hyperplane `G4 = 1`,
    /// `(G1/G4, G2/G4, G3/G4)` (chapter 4.1).
    pub fn dehomogenized(g: &ImagePoint) -> [f64; 3] {
        [g[0] / g[3], g[1] / g[3], g[2] / g[3]]
    }
}

/// `arccos` of a cosine clamped to `[-1, 1]` against rounding.
pub(crate) fn angle_of_cosine(c: f64) -> f64 {
    c.clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;
    use approx::assert_relative_eq;

    fn random_pose(rng: &mut SplitMix64) -> Pose {
        Pose::new(
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-3.0, 3.0),
        )
    }

    #[test]
    fn double_quaternion_is_eqs_2_12_and_2_13() {
        let space = ImageSpace::new(3.0).unwrap();
        let pose = Pose::new(2.0, -4.0, 1.2);
        let dq = space.double(&pose);
        assert_relative_eq!(dq.g.norm(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(dq.h.norm(), 1.0, epsilon = 1e-15);
        let f = space.dimensionless(&pose);
        let w = 1.0 / (f.dot(&f)).sqrt();
        assert_relative_eq!(w, 6.0 / (4.0f64 + 16.0 + 36.0).sqrt(), epsilon = 1e-15);
        assert_relative_eq!(
            dq.g,
            ImagePoint::new(f.z1, f.z2, f.z3, f.z4) * w,
            epsilon = 1e-15
        );
        assert_relative_eq!(
            dq.h,
            ImagePoint::new(-f.z1, -f.z2, f.z3, f.z4) * w,
            epsilon = 1e-15
        );
        // Eqs. 2.9–2.10: B carries the rotation, B0 the translation; Plücker condition.
        let (b, b0) = dq.plucker();
        assert_relative_eq!(b[0], 0.0);
        assert_relative_eq!(b0[3], 0.0);
        assert_relative_eq!(b.dot(&b0), 0.0, epsilon = 1e-15);
        // Back to the displacement, from G or any nonzero multiple of it.
        let back = space.pose(&(dq.g * 2.5)).unwrap();
        assert_relative_eq!(back.matrix(), pose.matrix(), epsilon = 1e-12);
        assert!(space.pose(&ImagePoint::new(1.0, 0.0, 0.0, 0.0)).is_err());
        assert!(ImageSpace::new(0.0).is_err() && ImageSpace::new(f64::NAN).is_err());
    }

    #[test]
    fn distance_is_a_metric_blind_to_the_sense() {
        let space = ImageSpace::new(2.0).unwrap();
        let mut rng = SplitMix64::new(41);
        for _ in 0..200 {
            let (a, b, c) = (
                space.image(&random_pose(&mut rng)),
                space.image(&random_pose(&mut rng)),
                space.image(&random_pose(&mut rng)),
            );
            let d = ImageSpace::distance;
            assert!(d(&a, &c) <= d(&a, &b) + d(&b, &c) + 1e-12);
            assert_relative_eq!(d(&a, &b), d(&b, &a));
            assert_relative_eq!(d(&a, &b), d(&-a, &b), epsilon = 1e-15);
            assert!(d(&a, &a) < 1e-7);
        }
        // theta and theta + 2 pi: opposite oriented points, the same displacement.
        let p = Pose::new(1.0, 2.0, 0.5);
        let q = Pose::new(1.0, 2.0, 0.5 + std::f64::consts::TAU);
        assert_relative_eq!(space.image(&p), -space.image(&q), epsilon = 1e-15);
    }

    /// Rotations about the origin act on `G` orthogonally on either side; translations
    /// only approximately, the better the larger `R` (the approximate bi-invariance).
    #[test]
    fn metric_is_approximately_bi_invariant() {
        let mut rng = SplitMix64::new(5);
        let worst = |length: f64, rng: &mut SplitMix64, turn_only: bool| {
            let space = ImageSpace::new(length).unwrap();
            let mut worst = 0.0f64;
            for _ in 0..100 {
                let (a, b) = (random_pose(rng), random_pose(rng));
                let mut m = random_pose(rng);
                if turn_only {
                    (m.x, m.y) = (0.0, 0.0);
                }
                let d0 = ImageSpace::distance(&space.image(&a), &space.image(&b));
                for (x, y) in [
                    (m.compose(&a), m.compose(&b)),
                    (a.compose(&m), b.compose(&m)),
                ] {
                    let d1 = ImageSpace::distance(&space.image(&x), &space.image(&y));
                    worst = worst.max((d1 - d0).abs() / d0);
                }
            }
            worst
        };
        assert!(worst(3.0, &mut rng, true) < 1e-9);
        // Measured: 0.40 at R = 5, 0.0031 at R = 500 (translations up to about 10).
        let (coarse, fine) = (worst(5.0, &mut rng, false), worst(500.0, &mut rng, false));
        assert!(fine < 0.01 && fine < coarse / 50.0, "{coarse} {fine}");
    }
}
