//! Planar quaternions (chapter 2): homogeneous image-space coordinates of a displacement.

use std::ops::{Add, Mul, Neg, Sub};

use nalgebra::Matrix3;
use num_complex::Complex64;

use super::Pose;
use crate::error::{Error, Result};

/// A planar quaternion `Z = (Z1, Z2, Z3, Z4)` (eq. 2.1), the image point of a planar
/// displacement. Any nonzero multiple `wZ` represents the same displacement (eq. 2.3), so
/// these are homogeneous coordinates; blending them linearly (eq. 2.14) gives rational
/// motions.
///
/// Convention (McCarthy's): for the pose `(d1, d2, phi)`
///
/// ```text
/// Z1 =  (d1/2) cos(phi/2) + (d2/2) sin(phi/2)
/// Z2 = -(d1/2) sin(phi/2) + (d2/2) cos(phi/2)
/// Z3 =  sin(phi/2)
/// Z4 =  cos(phi/2)
/// ```
///
/// Eq. 2.1 as printed in the reference omits the halves; with it, eq. 2.3 would give a
/// translation of `2d`. With the halves eq. 2.3 is exact, and eq. 2.4 (the dimensionless
/// form, which does carry `d/(2R)`) is this quaternion with `R = 1`.
///
/// In complex form, with `r = Z4 + i Z3 = e^{i phi/2}` and `t = Z1 + i Z2`, a unit
/// quaternion has `t = (d/2) conj(r)`; in general `d = 2 t r / |r|^2` and
/// `e^{i phi} = r^2 / |r|^2`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlanarQuaternion {
    /// First translation component.
    pub z1: f64,
    /// Second translation component.
    pub z2: f64,
    /// Rotation component `sin(phi/2)` (times the homogeneous weight).
    pub z3: f64,
    /// Rotation component `cos(phi/2)` (times the homogeneous weight).
    pub z4: f64,
}

impl PlanarQuaternion {
    /// The quaternion with the given components.
    pub fn new(z1: f64, z2: f64, z3: f64, z4: f64) -> Self {
        Self { z1, z2, z3, z4 }
    }

    /// The unit quaternion (`Z3^2 + Z4^2 = 1`, eq. 2.2) of a pose, with
    /// `Z4 = cos(theta/2)`: the sign follows `theta` as given, so `theta` and
    /// `theta + 2 pi` give opposite quaternions of the same displacement.
    pub fn from_pose(pose: &Pose) -> Self {
        let (s, c) = (0.5 * pose.theta).sin_cos();
        let (hx, hy) = (0.5 * pose.x, 0.5 * pose.y);
        Self::new(hx * c + hy * s, -hx * s + hy * c, s, c)
    }

    /// The displacement this quaternion represents (eq. 2.3), with `theta` in `(-pi, pi]`.
    /// Fails with [`Error::Degenerate`] when the rotation part `(Z3, Z4)` is zero or any
    /// component is not finite.
    pub fn to_pose(&self) -> Result<Pose> {
        let w = self.rotation_norm_squared();
        let finite = [self.z1, self.z2, self.z3, self.z4]
            .iter()
            .all(|v| v.is_finite());
        if !finite || w == 0.0 || !w.is_finite() {
            return Err(Error::Degenerate(format!(
                "planar quaternion {self:?} has no finite nonzero rotation part (Z3, Z4) and \
                 represents no displacement"
            )));
        }
        Ok(self.pose_unchecked())
    }

    /// [`Self::to_pose`] for a quaternion known to have a nonzero rotation part.
    pub(crate) fn pose_unchecked(&self) -> Pose {
        let (r, t) = (self.rotation(), self.translation());
        let d = 2.0 * t * r / r.norm_sqr();
        let theta = (2.0 * self.z3 * self.z4).atan2(self.z4 * self.z4 - self.z3 * self.z3);
        Pose::new(d.re, d.im, theta)
    }

    /// The homogeneous transform of eq. 2.3. Dividing by `Z3^2 + Z4^2` makes every nonzero
    /// multiple give the same matrix; a zero rotation part gives non-finite entries.
    pub fn matrix(&self) -> Matrix3<f64> {
        let (z1, z2, z3, z4) = (self.z1, self.z2, self.z3, self.z4);
        let w = z3 * z3 + z4 * z4;
        Matrix3::new(
            z4 * z4 - z3 * z3,
            -2.0 * z3 * z4,
            2.0 * (z1 * z4 - z2 * z3),
            2.0 * z3 * z4,
            z4 * z4 - z3 * z3,
            2.0 * (z1 * z3 + z2 * z4),
            0.0,
            0.0,
            w,
        ) / w
    }

    /// The product `self * other` whose displacement is `self ∘ other` (first `other`, then
    /// `self`, as [`Pose::compose`]): the planar case of the dual-quaternion product. In
    /// complex form `r = r_a r_b`, `t = t_a conj(r_b) + r_a t_b`. Bilinear, so it commutes
    /// with homogeneous scaling.
    pub fn compose(&self, other: &PlanarQuaternion) -> PlanarQuaternion {
        let (ra, ta) = (self.rotation(), self.translation());
        let (rb, tb) = (other.rotation(), other.translation());
        Self::from_parts(ra * rb, ta * rb.conj() + ra * tb)
    }

    /// The conjugate quaternion, whose displacement is the inverse one.
    pub fn conjugate(&self) -> PlanarQuaternion {
        Self::new(-self.z1, -self.z2, -self.z3, self.z4)
    }

    /// The dimensionless planar quaternion `F` of eq. 2.4 for the characteristic length
    /// `r`: the translation components divided by `r` (for a unit `Z`, exactly eq. 2.4).
    /// Fails with [`Error::InvalidOption`] unless `r` is finite and positive.
    pub fn dimensionless(&self, r: f64) -> Result<PlanarQuaternion> {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::InvalidOption(format!(
                "characteristic length must be finite and positive, got {r}"
            )));
        }
        Ok(Self::new(self.z1 / r, self.z2 / r, self.z3, self.z4))
    }

    /// This quaternion scaled to a unit rotation part (`Z3^2 + Z4^2 = 1`, eq. 2.2); a zero
    /// rotation part gives non-finite components.
    pub fn normalized(&self) -> PlanarQuaternion {
        *self * (1.0 / self.rotation_norm_squared().sqrt())
    }

    /// The Euclidean dot product of the four components.
    pub fn dot(&self, other: &PlanarQuaternion) -> f64 {
        self.z1 * other.z1 + self.z2 * other.z2 + self.z3 * other.z3 + self.z4 * other.z4
    }

    /// The dot product of the rotation parts `(Z3, Z4)` only: for unit quaternions
    /// `cos((phi_a - phi_b)/2)`, independent of the length unit.
    pub fn rotation_dot(&self, other: &PlanarQuaternion) -> f64 {
        self.z3 * other.z3 + self.z4 * other.z4
    }

    /// `Z3^2 + Z4^2`, the homogeneous weight squared (eq. 2.2).
    pub fn rotation_norm_squared(&self) -> f64 {
        self.z3 * self.z3 + self.z4 * self.z4
    }

    /// The rotation part as the complex number `Z4 + i Z3` (`= e^{i phi/2}` when unit).
    fn rotation(&self) -> Complex64 {
        Complex64::new(self.z4, self.z3)
    }

    /// The translation part as the complex number `Z1 + i Z2`.
    fn translation(&self) -> Complex64 {
        Complex64::new(self.z1, self.z2)
    }

    fn from_parts(r: Complex64, t: Complex64) -> Self {
        Self::new(t.re, t.im, r.im, r.re)
    }
}

impl Add for PlanarQuaternion {
    type Output = PlanarQuaternion;
    fn add(self, o: PlanarQuaternion) -> PlanarQuaternion {
        Self::new(
            self.z1 + o.z1,
            self.z2 + o.z2,
            self.z3 + o.z3,
            self.z4 + o.z4,
        )
    }
}

impl Sub for PlanarQuaternion {
    type Output = PlanarQuaternion;
    fn sub(self, o: PlanarQuaternion) -> PlanarQuaternion {
        Self::new(
            self.z1 - o.z1,
            self.z2 - o.z2,
            self.z3 - o.z3,
            self.z4 - o.z4,
        )
    }
}

impl Mul<f64> for PlanarQuaternion {
    type Output = PlanarQuaternion;
    fn mul(self, k: f64) -> PlanarQuaternion {
        Self::new(self.z1 * k, self.z2 * k, self.z3 * k, self.z4 * k)
    }
}

impl Neg for PlanarQuaternion {
    type Output = PlanarQuaternion;
    fn neg(self) -> PlanarQuaternion {
        self * -1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    fn pose() -> impl Strategy<Value = Pose> {
        (-10.0..10.0f64, -10.0..10.0f64, -7.0..7.0f64).prop_map(|(x, y, t)| Pose::new(x, y, t))
    }

    #[test]
    fn matrix_equals_pose_matrix() {
        let p = Pose::new(2.0, -1.0, 2.5);
        let z = PlanarQuaternion::from_pose(&p);
        assert_relative_eq!(z.matrix(), p.matrix(), epsilon = 1e-12);
        // Homogeneous: any nonzero multiple, including a negative one, is the same displacement.
        assert_relative_eq!((z * -3.7).matrix(), p.matrix(), epsilon = 1e-12);
    }

    #[test]
    fn to_pose_inverts_from_pose() {
        let p = Pose::new(-4.0, 0.5, -2.0);
        let back = (PlanarQuaternion::from_pose(&p) * 0.3).to_pose().unwrap();
        assert_relative_eq!(back.x, p.x, epsilon = 1e-12);
        assert_relative_eq!(back.y, p.y, epsilon = 1e-12);
        assert_relative_eq!(back.theta, p.theta, epsilon = 1e-12);
    }

    #[test]
    fn to_pose_angle_is_principal() {
        let z = PlanarQuaternion::from_pose(&Pose::new(1.0, 0.0, 3.0)) * -1.0;
        assert_relative_eq!(z.to_pose().unwrap().theta, 3.0, epsilon = 1e-12);
        let z = PlanarQuaternion::from_pose(&Pose::new(1.0, 0.0, 4.0));
        assert_relative_eq!(
            z.to_pose().unwrap().theta,
            4.0 - std::f64::consts::TAU,
            epsilon = 1e-12
        );
    }

    #[test]
    fn zero_rotation_part_is_an_error() {
        assert!(PlanarQuaternion::new(1.0, 2.0, 0.0, 0.0).to_pose().is_err());
        assert!(PlanarQuaternion::new(f64::NAN, 0.0, 0.0, 1.0)
            .to_pose()
            .is_err());
    }

    #[test]
    fn dimensionless_form_is_eq_2_4() {
        let (d1, d2, phi, r) = (3.0, -1.5, 1.1, 4.0);
        let f = PlanarQuaternion::from_pose(&Pose::new(d1, d2, phi))
            .dimensionless(r)
            .unwrap();
        let (s, c) = (phi / 2.0f64).sin_cos();
        assert_relative_eq!(
            f.z1,
            d1 / (2.0 * r) * c + d2 / (2.0 * r) * s,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            f.z2,
            -d1 / (2.0 * r) * s + d2 / (2.0 * r) * c,
            epsilon = 1e-14
        );
        assert_relative_eq!(f.z3, s);
        assert_relative_eq!(f.z4, c);
        // It is the quaternion of the translation scaled by 1/R.
        let scaled = PlanarQuaternion::from_pose(&Pose::new(d1 / r, d2 / r, phi));
        assert_relative_eq!(f.dot(&scaled), scaled.dot(&scaled), epsilon = 1e-14);
        assert!(f.dimensionless(0.0).is_err());
        assert!(f.dimensionless(f64::NAN).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 64,
            failure_persistence: None,
            rng_seed: RngSeed::Fixed(7),
            ..ProptestConfig::default()
        })]

        #[test]
        fn composition_equals_matrix_composition(a in pose(), b in pose(), wa in 0.2..3.0f64, wb in -3.0..-0.2f64) {
            let za = PlanarQuaternion::from_pose(&a) * wa;
            let zb = PlanarQuaternion::from_pose(&b) * wb;
            let product = za.compose(&zb).matrix();
            let expected = a.matrix() * b.matrix();
            prop_assert!((product - expected).abs().max() < 1e-9);
            prop_assert!((product - a.compose(&b).matrix()).abs().max() < 1e-9);
        }

        #[test]
        fn from_pose_matches_matrix_and_round_trips(p in pose()) {
            let z = PlanarQuaternion::from_pose(&p);
            prop_assert!((z.matrix() - p.matrix()).abs().max() < 1e-12);
            let back = z.to_pose().unwrap();
            prop_assert!((back.matrix() - p.matrix()).abs().max() < 1e-12);
            let inv = z.conjugate().matrix();
            prop_assert!((inv - p.inverse().matrix()).abs().max() < 1e-12);
        }
    }
}
