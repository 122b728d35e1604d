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

    /// Where the body point `p` (moving-frame coordinates) is in the fixed frame.
    pub fn apply(&self, p: Point) -> Point {
        let (s, c) = self.theta.sin_cos();
        Point::new(c * p.x - s * p.y + self.x, s * p.x + c * p.y + self.y)
    }
}
