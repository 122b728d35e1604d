//! Equiform displacements (eq. 7.2): rotation, uniform scaling and translation.

use nalgebra::Matrix3;
use num_complex::Complex64;

use super::{from_complex, to_complex, Point, Pose};
use crate::error::{Error, Result};

/// An equiform displacement `G = [E] g` (eq. 7.2) with `a = lambda cos xi`,
/// `b = lambda sin xi`: in complex form `z -> s z + c` with `s = a + ib`, `c = cx + i cy`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Equiform {
    /// `lambda cos xi`.
    pub a: f64,
    /// `lambda sin xi`.
    pub b: f64,
    /// Translation, x.
    pub cx: f64,
    /// Translation, y.
    pub cy: f64,
}

impl Equiform {
    /// The equiform displacement with parameters `(a, b, cx, cy)` of eq. 7.2.
    pub fn new(a: f64, b: f64, cx: f64, cy: f64) -> Self {
        Self { a, b, cx, cy }
    }

    /// The map `z -> s z + c`: `s` is the scale-rotation, `c` the translation.
    pub fn from_scale_rotation(s: Complex64, c: Complex64) -> Self {
        Self::new(s.re, s.im, c.re, c.im)
    }

    /// The identity.
    pub fn identity() -> Self {
        Self::new(1.0, 0.0, 0.0, 0.0)
    }

    /// The scale-rotation `s = a + ib`.
    pub fn scale_rotation(&self) -> Complex64 {
        Complex64::new(self.a, self.b)
    }

    /// The translation `c = cx + i cy`.
    pub fn translation(&self) -> Complex64 {
        Complex64::new(self.cx, self.cy)
    }

    /// The scaling factor `lambda = |s|`.
    pub fn scale(&self) -> f64 {
        self.scale_rotation().norm()
    }

    /// The rotation angle `xi = arg s`, radians in `(-pi, pi]`.
    pub fn rotation(&self) -> f64 {
        self.b.atan2(self.a)
    }

    /// The image of the point `p`.
    pub fn apply(&self, p: Point) -> Point {
        from_complex(self.scale_rotation() * to_complex(p) + self.translation())
    }

    /// The homogeneous matrix `[E]` of eq. 7.2.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.a, -self.b, self.cx, self.b, self.a, self.cy, 0.0, 0.0, 1.0,
        )
    }

    /// `self ∘ other`: first `other`, then `self` (matrix `self.matrix() * other.matrix()`).
    pub fn compose(&self, other: &Equiform) -> Equiform {
        let s = self.scale_rotation();
        Self::from_scale_rotation(
            s * other.scale_rotation(),
            s * other.translation() + self.translation(),
        )
    }

    /// The inverse map `w -> (w - c) / s`; [`Error::Degenerate`] when the scale is zero
    /// or not finite.
    pub fn inverse(&self) -> Result<Equiform> {
        let s = self.scale_rotation();
        let n = s.norm_sqr();
        if n == 0.0 || !n.is_finite() || !self.cx.is_finite() || !self.cy.is_finite() {
            return Err(Error::Degenerate(format!(
                "equiform displacement {self:?} has zero or non-finite scale and no inverse"
            )));
        }
        let inv = s.conj() / n;
        Ok(Self::from_scale_rotation(inv, -inv * self.translation()))
    }
}

impl From<Pose> for Equiform {
    /// A rigid displacement as the equiform displacement with `lambda = 1`.
    fn from(p: Pose) -> Self {
        let (s, c) = p.theta.sin_cos();
        Self::new(c, s, p.x, p.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matches_matrix_form() {
        let e = Equiform::from_scale_rotation(
            Complex64::from_polar(2.5, 0.8),
            Complex64::new(1.0, -3.0),
        );
        assert_relative_eq!(e.scale(), 2.5, epsilon = 1e-12);
        assert_relative_eq!(e.rotation(), 0.8, epsilon = 1e-12);
        let p = Point::new(0.4, 1.7);
        let q = e.matrix() * p.to_homogeneous();
        assert_relative_eq!(e.apply(p), Point::new(q.x, q.y), epsilon = 1e-12);
    }

    #[test]
    fn compose_and_inverse_match_matrices() {
        let e = Equiform::new(0.3, -1.2, 2.0, 0.5);
        let f = Equiform::new(-2.0, 0.7, -1.0, 4.0);
        assert_relative_eq!(
            e.compose(&f).matrix(),
            e.matrix() * f.matrix(),
            epsilon = 1e-12
        );
        let inv = e.inverse().unwrap();
        assert_relative_eq!(
            inv.matrix(),
            e.matrix().try_inverse().unwrap(),
            epsilon = 1e-12
        );
        assert!(Equiform::new(0.0, 0.0, 1.0, 1.0).inverse().is_err());
    }

    #[test]
    fn pose_is_unit_scale_equiform() {
        let p = Pose::new(1.0, 2.0, -0.6);
        assert_relative_eq!(Equiform::from(p).matrix(), p.matrix(), epsilon = 1e-12);
    }
}
