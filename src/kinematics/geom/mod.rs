//! Planar geometry: points, poses (displacements), planar quaternions, equiform transforms
//! and lines (reference chapters 2, 7.1–7.3, 10.1–10.2).

mod equiform;
mod line;
mod pose;
mod quaternion;

pub use equiform::Equiform;
pub use line::Line;
pub use pose::Pose;
pub use quaternion::PlanarQuaternion;

use num_complex::Complex64;

/// A point of the plane.
pub type Point = nalgebra::Point2<f64>;

/// The point `x + iy` as a complex number (the reference's `z = x + iy`, eq. 3.1).
pub fn to_complex(p: Point) -> Complex64 {
    Complex64::new(p.x, p.y)
}

/// The complex number `x + iy` as a point.
pub fn from_complex(z: Complex64) -> Point {
    Point::new(z.re, z.im)
}
