//! Envelopes of moving lines (eqs. 10.7–10.9).

use nalgebra::Vector3;

use crate::kinematics::geom::{Line, Point, Pose};

/// The contact point of the line `l` with its envelope, given its homogeneous coordinates
/// and their derivative along the motion: the intersection of `L` and `L'`, i.e. the cross
/// product `L × L'` (eq. 10.9). Its third coordinate is the line's angular rate; `None`
/// when the line does not turn and the contact point is at infinity.
pub(crate) fn contact_point(l: Vector3<f64>, dl: Vector3<f64>) -> Option<Point> {
    let p = l.cross(&dl);
    let planar = p.x.hypot(p.y);
    // A contact point more than 1e12 times farther than the line's rate of change is, for
    // any practical purpose, at infinity (the line translates without turning).
    if !p.iter().all(|v| v.is_finite()) || p.z.abs() <= 1e-12 * planar {
        return None;
    }
    Some(Point::new(p.x / p.z, p.y / p.z))
}

/// The derivative of the placed line's homogeneous coordinates
/// `(cos g, sin g, -(l + x cos g + y sin g))`, `g = beta + theta`, for a pose moving with
/// rate `(vx, vy, omega)`.
pub(crate) fn line_rate(line: &Line, pose: &Pose, rate: Vector3<f64>) -> Vector3<f64> {
    let (s, c) = (line.beta + pose.theta).sin_cos();
    let (vx, vy, omega) = (rate.x, rate.y, rate.z);
    Vector3::new(
        -s * omega,
        c * omega,
        -((-s * pose.x + c * pose.y) * omega + c * vx + s * vy),
    )
}
