use nalgebra::{Matrix3, Vector2};

use super::Point;

/// A planar displacement `(x, y, theta)`: the moving frame's origin and rotation in the
/// fixed frame. A body point `p` is at `R(theta) p + (x, y)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Origin of the moving frame, fixed-frame x.
    pub x: f64,
    /// Origin of the moving frame, fixed-frame y.
    pub y: f64,
    /// Rotation of the moving frame, radians.
    pub theta: f64,
}

impl Pose {
    /// The pose with origin `(x, y)` and rotation `theta` (radians).
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The identity displacement.
    pub fn identity() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }

    /// Where the body point `p` (moving-frame coordinates) is in the fixed frame.
    pub fn apply(&self, p: Point) -> Point {
        let (s, c) = self.theta.sin_cos();
        Point::new(c * p.x - s * p.y + self.x, s * p.x + c * p.y + self.y)
    }

    /// The body vector `v` in fixed-frame coordinates (rotation only, no translation).
    pub fn apply_vector(&self, v: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.theta.sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }

    /// The homogeneous transform `[H(x, y, theta)]` of eq. 7.1, mapping homogeneous body
    /// points to fixed-frame points.
    pub fn matrix(&self) -> Matrix3<f64> {
        let (s, c) = self.theta.sin_cos();
        Matrix3::new(c, -s, self.x, s, c, self.y, 0.0, 0.0, 1.0)
    }

    /// The pose of a rigid homogeneous transform (eq. 7.1). Only the first column and the
    /// translation column are read: the matrix is assumed to be rigid with last row `(0, 0, 1)`.
    pub fn from_matrix(m: &Matrix3<f64>) -> Self {
        Self::new(m[(0, 2)], m[(1, 2)], m[(1, 0)].atan2(m[(0, 0)]))
    }

    /// The composition `self ∘ other`: first `other`, then `self`, i.e. the pose whose
    /// matrix is `self.matrix() * other.matrix()`. If `other` places a body in an
    /// intermediate frame and `self` places that frame in the fixed frame, the result places
    /// the body in the fixed frame. Angles add without wrapping.
    pub fn compose(&self, other: &Pose) -> Pose {
        let d = self.apply(Point::new(other.x, other.y));
        Pose::new(d.x, d.y, self.theta + other.theta)
    }

    /// The inverse displacement: `p.compose(&p.inverse())` is the identity.
    pub fn inverse(&self) -> Pose {
        let back = Pose::new(0.0, 0.0, -self.theta);
        let d = back.apply_vector(Vector2::new(-self.x, -self.y));
        Pose::new(d.x, d.y, -self.theta)
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// `[x, y, theta]`, as task files and answers write a pose.
    pub fn to_array(&self) -> [f64; 3] {
        [self.x, self.y, self.theta]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matrix_applies_like_apply() {
        let pose = Pose::new(1.5, -2.0, 0.7);
        let p = Point::new(0.3, 4.0);
        let h = pose.matrix() * p.to_homogeneous();
        let q = pose.apply(p);
        assert_relative_eq!(h.x, q.x, epsilon = 1e-12);
        assert_relative_eq!(h.y, q.y, epsilon = 1e-12);
        assert_relative_eq!(h.z, 1.0);
    }

    #[test]
    fn from_matrix_round_trips() {
        let pose = Pose::new(-3.0, 0.25, 2.9);
        let back = Pose::from_matrix(&pose.matrix());
        assert_relative_eq!(back.x, pose.x, epsilon = 1e-12);
        assert_relative_eq!(back.y, pose.y, epsilon = 1e-12);
        assert_relative_eq!(back.theta, pose.theta, epsilon = 1e-12);
    }

    #[test]
    fn compose_is_matrix_product_in_documented_order() {
        let a = Pose::new(1.0, 2.0, 0.4);
        let b = Pose::new(-0.5, 3.0, -1.3);
        let ab = a.compose(&b).matrix();
        assert_relative_eq!(ab, a.matrix() * b.matrix(), epsilon = 1e-12);
        let p = Point::new(0.7, -0.2);
        let q = a.compose(&b).apply(p);
        let r = a.apply(b.apply(p));
        assert_relative_eq!(q, r, epsilon = 1e-12);
    }

    #[test]
    fn inverse_undoes() {
        let a = Pose::new(1.0, -2.0, 2.2);
        assert_relative_eq!(
            a.compose(&a.inverse()).matrix(),
            Matrix3::identity(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            a.inverse().matrix(),
            a.matrix().try_inverse().unwrap(),
            epsilon = 1e-12
        );
    }
}
