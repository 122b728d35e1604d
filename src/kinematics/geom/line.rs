//! Lines of the plane in normalized homogeneous coordinates (chapter 10.1).

use nalgebra::{Matrix3, Vector3};

use super::{Equiform, Point, Pose};
use crate::error::{Error, Result};

/// The line `x cos beta + y sin beta = l`, homogeneous coordinates
/// `(cos beta, sin beta, -l)`: the unit normal at angle `beta` and the signed distance `l`
/// from the origin along it (chapter 10.1). The normal orients the line: `(beta, l)` and
/// `(beta + pi, -l)` are the same point set with opposite sides.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Line {
    /// Angle of the unit normal, radians.
    pub beta: f64,
    /// Signed distance from the origin along the normal.
    pub l: f64,
}

impl Line {
    /// The line with normal angle `beta` and signed distance `l`.
    pub fn new(beta: f64, l: f64) -> Self {
        Self { beta, l }
    }

    /// The line through `p` with direction angle `angle` (normal at `angle + pi/2`).
    pub fn through(p: Point, angle: f64) -> Self {
        let beta = angle + std::f64::consts::FRAC_PI_2;
        Self::new(beta, p.x * beta.cos() + p.y * beta.sin())
    }

    /// The line with homogeneous coordinates `h` (`h0 x + h1 y + h2 = 0`), normalized so that
    /// `(h0, h1)` becomes the unit normal. [`Error::Degenerate`] when `h0 = h1 = 0` (the line
    /// at infinity) or a coordinate is not finite.
    pub fn from_homogeneous(h: [f64; 3]) -> Result<Self> {
        let n = h[0].hypot(h[1]);
        if n == 0.0 || !n.is_finite() || !h[2].is_finite() {
            return Err(Error::Degenerate(format!(
                "homogeneous line {h:?} is the line at infinity or not finite"
            )));
        }
        Ok(Self::new(h[1].atan2(h[0]), -h[2] / n))
    }

    /// The homogeneous coordinates `(cos beta, sin beta, -l)`.
    pub fn homogeneous(&self) -> Vector3<f64> {
        let (s, c) = self.beta.sin_cos();
        Vector3::new(c, s, -self.l)
    }

    /// The line's unit direction `(-sin beta, cos beta)` (normal turned by +90°).
    pub fn direction(&self) -> nalgebra::Vector2<f64> {
        let (s, c) = self.beta.sin_cos();
        nalgebra::Vector2::new(-s, c)
    }

    /// The foot of the perpendicular from the origin, `l (cos beta, sin beta)`.
    pub fn foot(&self) -> Point {
        let (s, c) = self.beta.sin_cos();
        Point::new(self.l * c, self.l * s)
    }

    /// The body line placed by `pose`: `L = [H̄] l` with `[H̄] = [H]^{-T}` (eqs. 10.1, 10.2).
    /// Computed in closed form: normal angle `beta + theta`, distance `l + n·d`.
    pub fn transformed(&self, pose: &Pose) -> Line {
        let beta = self.beta + pose.theta;
        Line::new(beta, self.l + beta.cos() * pose.x + beta.sin() * pose.y)
    }

    /// The matrix `[H̄]` of eq. 10.1 for `pose`, mapping homogeneous body lines to fixed ones.
    pub fn transform_matrix(pose: &Pose) -> Matrix3<f64> {
        let (s, c) = pose.theta.sin_cos();
        let dx = -pose.x * c - pose.y * s;
        let dy = pose.x * s - pose.y * c;
        Matrix3::new(c, -s, 0.0, s, c, 0.0, dx, dy, 1.0)
    }

    /// The line's image under an equiform displacement, `[E]^{-T} g` (eq. 10.12).
    /// Scaled by `lambda` this is eq. 10.12's matrix with `kappa = lambda` in the corner
    /// (the reference prints `kappa = 1/lambda`, which maps the line `x = 1` to `x = 1/2`
    /// under a scaling by 2). [`Error::Degenerate`] for a zero or non-finite scale.
    pub fn transformed_equiform(&self, e: &Equiform) -> Result<Line> {
        let lambda = e.scale();
        if lambda == 0.0 || !lambda.is_finite() {
            return Err(Error::Degenerate(format!(
                "equiform displacement {e:?} has zero or non-finite scale"
            )));
        }
        let beta = self.beta + e.rotation();
        Ok(Line::new(
            beta,
            lambda * self.l + beta.cos() * e.cx + beta.sin() * e.cy,
        ))
    }

    /// Signed distance from `p` to the line, positive on the side the normal points to.
    pub fn distance_to(&self, p: Point) -> f64 {
        let (s, c) = self.beta.sin_cos();
        p.x * c + p.y * s - self.l
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_complex::Complex64;

    #[test]
    fn homogeneous_round_trip_and_rejection() {
        let line = Line::from_homogeneous([3.0, 4.0, -10.0]).unwrap();
        assert_relative_eq!(line.l, 2.0, epsilon = 1e-14);
        assert_relative_eq!(
            line.homogeneous(),
            Vector3::new(0.6, 0.8, -2.0),
            epsilon = 1e-14
        );
        assert_relative_eq!(line.distance_to(Point::new(0.0, 2.5)), 0.0, epsilon = 1e-14);
        assert_relative_eq!(
            line.distance_to(Point::new(0.0, 0.0)),
            -2.0,
            epsilon = 1e-14
        );
        assert!(Line::from_homogeneous([0.0, 0.0, 1.0]).is_err());
        assert!(Line::from_homogeneous([f64::NAN, 1.0, 1.0]).is_err());
    }

    #[test]
    fn line_transform_is_inverse_transpose() {
        let pose = Pose::new(1.5, -0.7, 2.1);
        let hbar = Line::transform_matrix(&pose);
        let expected = pose.matrix().try_inverse().unwrap().transpose();
        assert_relative_eq!(hbar, expected, epsilon = 1e-12);
        let line = Line::new(0.4, 1.3);
        let via_matrix = Line::from_homogeneous((hbar * line.homogeneous()).into()).unwrap();
        let closed = line.transformed(&pose);
        assert_relative_eq!(
            via_matrix.homogeneous(),
            closed.homogeneous(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn transformed_line_contains_transformed_points() {
        let pose = Pose::new(-2.0, 3.0, -0.9);
        let line = Line::through(Point::new(1.0, 2.0), 0.3);
        let moved = line.transformed(&pose);
        for t in [-2.0, 0.0, 5.0] {
            let p = line.foot() + t * line.direction();
            assert_relative_eq!(line.distance_to(p), 0.0, epsilon = 1e-12);
            assert_relative_eq!(moved.distance_to(pose.apply(p)), 0.0, epsilon = 1e-12);
        }
        // Signed distances are preserved by rigid motion.
        let q = Point::new(4.0, -1.0);
        assert_relative_eq!(
            moved.distance_to(pose.apply(q)),
            line.distance_to(q),
            epsilon = 1e-12
        );
    }

    #[test]
    fn equiform_transform_contains_transformed_points() {
        let e = Equiform::from_scale_rotation(
            Complex64::from_polar(2.0, 0.5),
            Complex64::new(1.0, -1.0),
        );
        let line = Line::new(1.1, -0.8);
        let moved = line.transformed_equiform(&e).unwrap();
        for t in [-1.0, 0.5, 3.0] {
            let p = line.foot() + t * line.direction();
            assert_relative_eq!(moved.distance_to(e.apply(p)), 0.0, epsilon = 1e-12);
        }
        let einv_t = e.matrix().try_inverse().unwrap().transpose() * line.homogeneous();
        let h = Line::from_homogeneous(einv_t.into()).unwrap();
        assert_relative_eq!(h.homogeneous(), moved.homogeneous(), epsilon = 1e-12);
        assert!(line
            .transformed_equiform(&Equiform::new(0.0, 0.0, 0.0, 0.0))
            .is_err());
    }
}
