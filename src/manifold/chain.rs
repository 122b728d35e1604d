//! The 3R open chain and its constraint manifold in the image space (eqs. 5.1–5.9,
//! Table 5.1).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::{PlanarQuaternion, Point, Pose};
use crate::kinematics::motion::angle_difference;

/// A planar 3R open chain (Fig. 5.1): a fixed pivot `A`, a link of length `a` to the
/// middle joint `B`, a link of length `b` to the end pivot `C`, which is pinned to the
/// moving body at `body_point` (moving-frame coordinates).
///
/// The reference describes the body point by `h = |C O|`, the distance from `C` to the
/// moving-frame origin `O`, and `α`, the angle the moving frame's x-axis makes with the
/// line from `C` to `O`: in moving-frame coordinates `C = (-h cos α, h sin α)`. This is the
/// reading under which eq. 5.3 is what eliminating the joint angles gives (a test derives
/// `F` from the Cartesian distance).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ThreeRChain {
    /// The fixed pivot `A = (x, y)`.
    pub pivot: [f64; 2],
    /// The end pivot `C` in moving-frame coordinates.
    pub body_point: [f64; 2],
    /// `|A B|`, the link at the fixed pivot.
    pub a: f64,
    /// `|B C|`, the link at the body.
    pub b: f64,
}

/// The reference's six parameters of one chain (Table 5.3): `(x, y, h, α, a, b)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReferenceParameters {
    /// Fixed pivot x.
    pub x: f64,
    /// Fixed pivot y.
    pub y: f64,
    /// Distance from the end pivot to the moving-frame origin.
    pub h: f64,
    /// Angle of the moving frame from the line end pivot → origin, radians.
    pub alpha: f64,
    /// The same in degrees.
    pub alpha_deg: f64,
    /// Link at the fixed pivot.
    pub a: f64,
    /// Link at the body.
    pub b: f64,
}

impl ThreeRChain {
    /// The chain of the reference's parameters (`alpha` in radians).
    /// [`Error::InvalidMechanism`] unless every value is finite and the links are
    /// non-negative with `a + b > 0`.
    pub fn from_reference(x: f64, y: f64, h: f64, alpha: f64, a: f64, b: f64) -> Result<Self> {
        Self::new([x, y], [-h * alpha.cos(), h * alpha.sin()], a, b)
    }

    /// The chain with the given pivot, body point and links (checked as
    /// [`from_reference`](Self::from_reference)).
    pub fn new(pivot: [f64; 2], body_point: [f64; 2], a: f64, b: f64) -> Result<Self> {
        let finite = pivot.iter().chain(&body_point).all(|v| v.is_finite());
        if !(finite && a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0 && a + b > 0.0) {
            return Err(Error::InvalidMechanism(format!(
                "a 3R chain needs finite coordinates and links a, b >= 0 with a + b > 0, got \
                 pivot {pivot:?}, body point {body_point:?}, a = {a}, b = {b}"
            )));
        }
        Ok(Self {
            pivot,
            body_point,
            a,
            b,
        })
    }

    /// `(x, y, h, α, a, b)` as the reference reports them.
    pub fn reference(&self) -> ReferenceParameters {
        let [cx, cy] = self.body_point;
        let alpha = cy.atan2(-cx);
        ReferenceParameters {
            x: self.pivot[0],
            y: self.pivot[1],
            h: cx.hypot(cy),
            alpha,
            alpha_deg: alpha.to_degrees(),
            a: self.a,
            b: self.b,
        }
    }

    /// The constraint manifold of this chain (eqs. 5.1–5.3).
    pub fn manifold(&self) -> ConstraintManifold {
        let [x, y] = self.pivot;
        let [cx, cy] = self.body_point;
        // Eq. 5.3 with h cos α = -cx, h sin α = cy.
        ConstraintManifold {
            sigma: [(y + cy) / 2.0, (-x - cx) / 2.0],
            tau: [(x - cx) / 2.0, (y - cy) / 2.0],
            r_min: (self.a - self.b).abs() / 2.0,
            r_max: (self.a + self.b) / 2.0,
        }
    }

    /// Where the end pivot `C` is at `pose`.
    pub fn end_pivot(&self, pose: &Pose) -> Point {
        pose.apply(Point::new(self.body_point[0], self.body_point[1]))
    }

    /// The joint angles that place the body at `pose` on the `branch` (+1 or -1, the sign
    /// of the elbow angle): `[θ1, θ2, θ3]` — the first link's direction at `A`, the elbow
    /// angle at `B` and the body's angle relative to the second link at `C` — and the
    /// distance from `pose` of the pose those angles give back by forward kinematics (zero,
    /// to rounding, when the chain reaches the pose; the shortfall when it cannot).
    pub fn inverse_kinematics(&self, pose: &Pose, branch: f64) -> ([f64; 3], f64) {
        let c = self.end_pivot(pose);
        let (dx, dy) = (c.x - self.pivot[0], c.y - self.pivot[1]);
        let d2 = dx * dx + dy * dy;
        let (a, b) = (self.a, self.b);
        let cos2 = if a * b > 0.0 {
            ((d2 - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let elbow = branch.signum() * cos2.acos();
        let t1 = dy.atan2(dx) - (b * elbow.sin()).atan2(a + b * elbow.cos());
        let t3 = angle_difference(pose.theta, t1 + elbow);
        // Forward kinematics from the joint angles alone.
        let bx = self.pivot[0] + a * t1.cos();
        let by = self.pivot[1] + a * t1.sin();
        let (cx, cy) = (bx + b * (t1 + elbow).cos(), by + b * (t1 + elbow).sin());
        let body = Pose::new(0.0, 0.0, t1 + elbow + t3);
        let offset = body.apply(Point::new(self.body_point[0], self.body_point[1]));
        let (ox, oy) = (cx - offset.x, cy - offset.y);
        let error = (ox - pose.x).hypot(oy - pose.y)
            + self.body_point[0].hypot(self.body_point[1])
                * angle_difference(body.theta, pose.theta).abs();
        ([t1, elbow, t3], error)
    }
}

/// The constraint manifold of a 3R chain (eqs. 5.1–5.2): the displacements `Z` with
/// `r_min² <= F(Z) <= r_max²`,
///
/// ```text
/// F(Z) = ((Z1 - σ1 Z3 - τ1 Z4)² + (Z2 - σ2 Z3 - τ2 Z4)²) / (Z3² + Z4²),
/// ```
///
/// which is `|C - A|² / 4`, a quarter of the squared distance from the fixed pivot to the
/// end pivot (planar quaternions with the halves, see [`PlanarQuaternion`]). In the
/// hyperplane `Z4 = 1` each level `F = c` is the sheared circular hyperboloid of eq. 5.8
/// with the centre, orientation and size of Table 5.1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ConstraintManifold {
    /// `(σ1, σ2)` (the reference's `(ζ1, ζ2)` for the right chain).
    pub sigma: [f64; 2],
    /// `(τ1, τ2)` (the reference's `(η1, η2)` for the right chain).
    pub tau: [f64; 2],
    /// `|a - b| / 2`, the radius of the inner hyperboloid at `z3 = 0`.
    pub r_min: f64,
    /// `(a + b) / 2`, the radius of the outer one.
    pub r_max: f64,
}

impl ConstraintManifold {
    /// `F(Z)` of eq. 5.2; homogeneous of degree 0, so any multiple of `Z` gives the same.
    pub fn value(&self, z: &PlanarQuaternion) -> f64 {
        let [s1, s2] = self.sigma;
        let [t1, t2] = self.tau;
        let e1 = z.z1 - s1 * z.z3 - t1 * z.z4;
        let e2 = z.z2 - s2 * z.z3 - t2 * z.z4;
        (e1 * e1 + e2 * e2) / z.rotation_norm_squared()
    }

    /// The bounds of eq. 5.1, `[((a - b)/2)², ((a + b)/2)²]`.
    pub fn bounds(&self) -> [f64; 2] {
        [self.r_min * self.r_min, self.r_max * self.r_max]
    }

    /// Table 5.1: the hyperboloids' common centre `(τ1, τ2, 0)` in `Z4 = 1`.
    pub fn center(&self) -> [f64; 3] {
        [self.tau[0], self.tau[1], 0.0]
    }

    /// Table 5.1: the direction of their common axis, `(σ1, σ2, 1)`.
    pub fn orientation(&self) -> [f64; 3] {
        [self.sigma[0], self.sigma[1], 1.0]
    }

    /// The cross-section at height `z3` of the hyperboloid `F = r²` (eq. 5.8) in the
    /// hyperplane `Z4 = 1`: the circle of centre `τ + σ z3` and radius `r sqrt(1 + z3²)`
    /// in `(z1, z2)`.
    pub fn section(&self, r: f64, z3: f64) -> ([f64; 2], f64) {
        (
            [
                self.tau[0] + self.sigma[0] * z3,
                self.tau[1] + self.sigma[1] * z3,
            ],
            r * (1.0 + z3 * z3).sqrt(),
        )
    }

    /// The chain of this manifold (eq. 5.9 in its consistent form), the longer link at the
    /// fixed pivot.
    ///
    /// Eq. 5.9 as printed gives `h = sqrt(σ1² + σ2² + τ1² + τ2²)` and divides `sin α`,
    /// `cos α` by it; by eq. 5.3 that root is `sqrt((x² + y² + h²)/2)`, not `h`. Inverting
    /// eq. 5.3 gives `h cos α = σ2 + τ1` and `h sin α = σ1 - τ2`, so
    /// `h = sqrt((σ1 - τ2)² + (σ2 + τ1)²)`, which is what Table 5.3 lists for the left chain
    /// of Table 5.4 (2.9682, where the printed form gives 2.4352). The pivot
    /// `x = τ1 - σ2`, `y = σ1 + τ2` and `{a, b} = {r_max + r_min, r_max - r_min}` are as
    /// printed.
    pub fn chain(&self) -> Result<ThreeRChain> {
        let [s1, s2] = self.sigma;
        let [t1, t2] = self.tau;
        let (h_cos, h_sin) = (s2 + t1, s1 - t2);
        ThreeRChain::new(
            [t1 - s2, s1 + t2],
            [-h_cos, h_sin],
            self.r_max + self.r_min,
            self.r_max - self.r_min,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;
    use approx::assert_relative_eq;

    fn random_chain(rng: &mut SplitMix64) -> ThreeRChain {
        ThreeRChain::new(
            [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)],
            [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)],
            rng.range(0.5, 4.0),
            rng.range(0.1, 2.0),
        )
        .unwrap()
    }

    /// Eq. 5.2 with eq. 5.3's coefficients is a quarter of the squared distance from the
    /// fixed pivot to the end pivot, for every pose and any homogeneous multiple.
    #[test]
    fn f_is_the_squared_half_distance_from_pivot_to_end_pivot() {
        let mut rng = SplitMix64::new(3);
        for _ in 0..200 {
            let chain = random_chain(&mut rng);
            let m = chain.manifold();
            let pose = Pose::new(
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(-6.0, 6.0),
            );
            let c = chain.end_pivot(&pose);
            let d2 = (c.x - chain.pivot[0]).powi(2) + (c.y - chain.pivot[1]).powi(2);
            let z = PlanarQuaternion::from_pose(&pose) * rng.range(-3.0, 3.0);
            assert_relative_eq!(m.value(&z), d2 / 4.0, epsilon = 1e-9, max_relative = 1e-9);
        }
    }

    /// Eq. 5.3 from the reference parameters, and its inverse (eq. 5.9, consistent form).
    #[test]
    fn eq_5_3_and_its_inverse() {
        let (x, y, h, alpha) = (0.7, -1.2, 1.9, 2.1f64);
        let chain = ThreeRChain::from_reference(x, y, h, alpha, 3.0, 1.0).unwrap();
        let m = chain.manifold();
        assert_relative_eq!(m.sigma[0], (y + h * alpha.sin()) / 2.0, epsilon = 1e-15);
        assert_relative_eq!(m.tau[0], (x + h * alpha.cos()) / 2.0, epsilon = 1e-15);
        assert_relative_eq!(m.sigma[1], (-x + h * alpha.cos()) / 2.0, epsilon = 1e-15);
        assert_relative_eq!(m.tau[1], (y - h * alpha.sin()) / 2.0, epsilon = 1e-15);
        assert_relative_eq!(m.r_min, 1.0);
        assert_relative_eq!(m.r_max, 2.0);
        let back = m.chain().unwrap().reference();
        for (u, v) in [(back.x, x), (back.y, y), (back.h, h), (back.alpha, alpha)] {
            assert_relative_eq!(u, v, epsilon = 1e-12);
        }
        assert_relative_eq!(back.a, 3.0);
        assert_relative_eq!(back.b, 1.0);
        // The reference's default chain (chapter 5.2): centre (0.5, 0, 0), axis (0, 0.5, 1).
        let default = ThreeRChain::from_reference(0.0, 0.0, 1.0, 0.0, 1.0, 1.0).unwrap();
        let m = default.manifold();
        assert_relative_eq!(m.center()[0], 0.5);
        assert_relative_eq!(m.center()[1], 0.0);
        assert_relative_eq!(m.orientation()[0], 0.0);
        assert_relative_eq!(m.orientation()[1], 0.5);
        assert_relative_eq!(m.r_min, 0.0);
        assert_relative_eq!(m.r_max, 1.0);
    }

    /// Every point of a hyperboloid section has `F = r²` (eq. 5.8).
    #[test]
    fn sections_lie_on_their_level() {
        let mut rng = SplitMix64::new(8);
        let m = random_chain(&mut rng).manifold();
        for z3 in [-1.5, 0.0, 0.4, 2.0] {
            let ([cx, cy], radius) = m.section(1.3, z3);
            for k in 0..8 {
                let t = k as f64;
                let z =
                    PlanarQuaternion::new(cx + radius * t.cos(), cy + radius * t.sin(), z3, 1.0);
                assert_relative_eq!(m.value(&z), 1.69, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn inverse_kinematics_reaches_inside_and_not_outside() {
        let mut rng = SplitMix64::new(12);
        for _ in 0..100 {
            let chain = random_chain(&mut rng);
            let pose = Pose::new(
                rng.range(-4.0, 4.0),
                rng.range(-4.0, 4.0),
                rng.range(-3.0, 3.0),
            );
            let c = chain.end_pivot(&pose);
            let d = (c.x - chain.pivot[0]).hypot(c.y - chain.pivot[1]);
            let inside = d > (chain.a - chain.b).abs() + 1e-6 && d < chain.a + chain.b - 1e-6;
            for branch in [1.0, -1.0] {
                let (angles, error) = chain.inverse_kinematics(&pose, branch);
                if inside {
                    assert!(error < 1e-9, "{error}");
                    assert!(angles[1] * branch > 0.0);
                } else {
                    assert!(error > 1e-7, "{error}");
                }
            }
        }
        assert!(ThreeRChain::new([0.0, 0.0], [1.0, 0.0], -1.0, 1.0).is_err());
        assert!(ThreeRChain::new([f64::NAN, 0.0], [1.0, 0.0], 1.0, 1.0).is_err());
    }
}
