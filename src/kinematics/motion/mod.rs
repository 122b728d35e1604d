//! Rigid-body motions: ordered pose sequences and B-spline motions in planar-quaternion
//! space (chapters 2.4, 7.1, 10.1), with point trajectories and line envelopes.

mod bspline;
mod envelope;

pub use bspline::BSplineMotion;
pub(crate) use bspline::{finite_controls, rotations_in_open_half_plane};

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::kinematics::geom::{Line, Point, Pose};
use crate::numeric::fourier::periodic_derivative;

/// A discretely given motion: an ordered sequence of poses, open or closed (periodic, the
/// last pose followed by the first). Always at least two finite poses that do not all
/// coincide.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Motion {
    poses: Vec<Pose>,
    closed: bool,
}

impl Motion {
    /// The motion through `poses`. [`Error::Degenerate`] for fewer than two poses, a
    /// non-finite value, or poses that all coincide (the motion neither rotates nor
    /// translates; angles are compared modulo 2π, translations to 1e-12 of their magnitude).
    pub fn new(poses: Vec<Pose>, closed: bool) -> Result<Self> {
        if poses.len() < 2 {
            return Err(Error::Degenerate(format!(
                "a motion needs at least 2 poses, got {}",
                poses.len()
            )));
        }
        if let Some(i) = poses.iter().position(|p| !p.is_finite()) {
            return Err(Error::Degenerate(format!(
                "pose {i} has a non-finite value: {:?}",
                poses[i]
            )));
        }
        let scale = poses
            .iter()
            .map(|p| p.x.abs().max(p.y.abs()))
            .fold(0.0, f64::max);
        let first = poses[0];
        let still = poses.iter().all(|p| {
            (p.x - first.x).abs() <= 1e-12 * scale
                && (p.y - first.y).abs() <= 1e-12 * scale
                && angle_difference(p.theta, first.theta).abs() <= 1e-12
        });
        if still {
            return Err(Error::Degenerate(format!(
                "all {} poses are the same displacement: the motion neither rotates nor translates",
                poses.len()
            )));
        }
        Ok(Self { poses, closed })
    }

    /// The poses, in order.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// Whether the motion is periodic (last pose followed by the first).
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The fixed-frame path of the body point `body_point` (moving-frame coordinates):
    /// one point per pose.
    pub fn trajectory(&self, body_point: Point) -> Vec<Point> {
        self.poses.iter().map(|p| p.apply(body_point)).collect()
    }

    /// The fixed-frame positions of the body line `line`, one per pose (eq. 10.1).
    pub fn line_trajectory(&self, line: Line) -> Vec<Line> {
        self.poses.iter().map(|p| line.transformed(p)).collect()
    }

    /// The envelope of the body line `line`: at each pose the point where the moving line
    /// touches its envelope, `L × L'` (eqs. 10.7–10.9).
    ///
    /// `L'` is the derivative of the sampled homogeneous line coordinates with respect to
    /// the pose index. A closed motion is differentiated spectrally
    /// ([`periodic_derivative`]: exact for trigonometric motions and spectrally accurate for
    /// smooth ones, which envelopes need, as they divide by the turning rate); an open one
    /// by central differences with second-order one-sided differences at its ends. The
    /// envelope point is independent of the parametrization. For a [`BSplineMotion`] prefer
    /// [`BSplineMotion::envelope`], which is analytic.
    ///
    /// `None` at poses where the line does not turn: there the contact point is at infinity
    /// (the angular rate changes sign there, as at an extreme of `theta`).
    pub fn envelope(&self, line: Line) -> Vec<Option<Point>> {
        let coords: Vec<Vector3<f64>> = self
            .line_trajectory(line)
            .iter()
            .map(Line::homogeneous)
            .collect();
        let n = coords.len();
        let rates: Vec<Vector3<f64>> = if self.closed && n >= 4 {
            let d: Vec<Vec<f64>> = (0..3)
                .map(|k| periodic_derivative(&coords.iter().map(|c| c[k]).collect::<Vec<_>>()))
                .collect();
            (0..n)
                .map(|i| Vector3::new(d[0][i], d[1][i], d[2][i]))
                .collect()
        } else {
            (0..n)
                .map(|i| {
                    if self.closed {
                        (coords[(i + 1) % n] - coords[(i + n - 1) % n]) * 0.5
                    } else if n == 2 {
                        coords[1] - coords[0]
                    } else if i == 0 {
                        (coords[0] * -3.0 + coords[1] * 4.0 - coords[2]) * 0.5
                    } else if i == n - 1 {
                        (coords[n - 1] * 3.0 - coords[n - 2] * 4.0 + coords[n - 3]) * 0.5
                    } else {
                        (coords[i + 1] - coords[i - 1]) * 0.5
                    }
                })
                .collect()
        };
        coords
            .iter()
            .zip(&rates)
            .map(|(l, d)| envelope::contact_point(*l, *d))
            .collect()
    }
}

/// `a - b` wrapped to `(-pi, pi]`.
pub fn angle_difference(a: f64, b: f64) -> f64 {
    let d = a - b;
    d.sin().atan2(d.cos())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::TAU;

    /// Poses rotating by `theta_i` about the fixed point `c`.
    fn rotation_about(c: Point, thetas: impl Iterator<Item = f64>) -> Vec<Pose> {
        thetas
            .map(|t| {
                let rc = Pose::new(0.0, 0.0, t).apply(c);
                Pose::new(c.x - rc.x, c.y - rc.y, t)
            })
            .collect()
    }

    #[test]
    fn rejects_bad_motions() {
        let p = Pose::new(1.0, 2.0, 0.5);
        assert!(matches!(
            Motion::new(vec![p], false),
            Err(Error::Degenerate(_))
        ));
        assert!(matches!(
            Motion::new(vec![p, Pose::new(f64::NAN, 0.0, 0.0)], false),
            Err(Error::Degenerate(_))
        ));
        let same_turned = Pose::new(1.0, 2.0, 0.5 + TAU);
        let err = Motion::new(vec![p, p, same_turned], true).unwrap_err();
        assert!(
            err.to_string().contains("neither rotates nor translates"),
            "{err}"
        );
        assert!(Motion::new(vec![p, Pose::new(1.0, 2.0, 0.6)], false).is_ok());
    }

    #[test]
    fn pure_rotation_trajectory_is_a_circle() {
        let c = Point::new(2.0, -1.0);
        let poses = rotation_about(c, (0..50).map(|i| 0.1 * i as f64 - 1.0));
        let motion = Motion::new(poses, false).unwrap();
        let body = Point::new(-0.5, 3.0);
        let radius = (body - c).norm();
        for p in motion.trajectory(body) {
            assert_relative_eq!((p - c).norm(), radius, epsilon = 1e-12);
        }
    }

    /// Poses whose body line `(beta0, l0)` is tangent to the circle `(c, rho)`, with an
    /// unevenly advancing angle and a sliding contact so the differences are not exact.
    fn tangent_line_motion(n: usize, c: Point, rho: f64, beta0: f64, l0: f64) -> Vec<Pose> {
        (0..n)
            .map(|i| {
                let s = TAU * i as f64 / n as f64;
                let theta = s + 0.3 * s.sin();
                let g = beta0 + theta;
                let (normal, tangent) = ((g.cos(), g.sin()), (-g.sin(), g.cos()));
                let along = normal.0 * c.x + normal.1 * c.y + rho - l0;
                let slide = 1.5 * (2.0 * s).sin();
                Pose::new(
                    along * normal.0 + slide * tangent.0,
                    along * normal.1 + slide * tangent.1,
                    theta,
                )
            })
            .collect()
    }

    #[test]
    fn envelope_of_tangent_line_is_the_circle() {
        let (c, rho) = (Point::new(1.0, 2.0), 1.5);
        let line = Line::new(0.7, -0.4);
        let n = 400;
        let motion = Motion::new(tangent_line_motion(n, c, rho, line.beta, line.l), true).unwrap();
        for (placed, pose) in motion.line_trajectory(line).iter().zip(motion.poses()) {
            assert_relative_eq!(placed.distance_to(c), -rho, epsilon = 1e-12);
            let _ = pose;
        }
        let envelope: Vec<Point> = motion
            .envelope(line)
            .into_iter()
            .map(Option::unwrap)
            .collect();
        let worst = envelope
            .iter()
            .map(|p| ((p - c).norm() - rho).abs())
            .fold(0.0, f64::max);
        // Spectral differentiation of a smooth periodic motion.
        assert!(worst < 1e-9 * rho, "worst radial error {worst}");
        // Each envelope point lies on its line.
        for (p, l) in envelope.iter().zip(motion.line_trajectory(line)) {
            assert_relative_eq!(l.distance_to(*p), 0.0, epsilon = 1e-9);
        }

        // The same arc as an open motion exercises the one-sided end differences.
        let open = Motion::new(
            tangent_line_motion(n, c, rho, line.beta, line.l)[..150].to_vec(),
            false,
        )
        .unwrap();
        let worst = open
            .envelope(line)
            .iter()
            .map(|p| ((p.unwrap() - c).norm() - rho).abs())
            .fold(0.0, f64::max);
        assert!(worst < 5e-3 * rho, "worst radial error {worst} (open)");
    }

    #[test]
    fn envelope_of_translating_line_is_at_infinity() {
        let poses = (0..10)
            .map(|i| Pose::new(0.1 * i as f64, 0.0, 0.3))
            .collect();
        let motion = Motion::new(poses, false).unwrap();
        assert!(motion
            .envelope(Line::new(0.2, 1.0))
            .iter()
            .all(Option::is_none));
    }
}
