//! The task motion of chapter 5.2: the cubic C2 B-spline motion that interpolates given
//! positions at their time parameters, or plain poses, and its image curve.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::{PlanarQuaternion, Pose};
use crate::limits::{within, MAX_TASK_POINTS, MIN_MOTION_POSES};
use crate::query::task_motion;

const DEGREE: usize = 3;

/// Most positions an interpolating spline takes: its control points solve a dense system.
pub const MAX_INTERPOLATED_POSITIONS: usize = 1_000;

/// Samples of an interpolating spline when no count is given.
pub const INTERPOLATED_SAMPLES: usize = 200;

/// A task motion's image curve. With time parameters `times`, the cubic C2 B-spline
/// through the poses at them ([`InterpolatingSpline`]) sampled at `samples` (default
/// [`INTERPOLATED_SAMPLES`]); without, the poses as given or, with `samples`, the uniform
/// B-spline motion they control ([`task_motion`]).
pub fn task_image_curve(
    poses: Vec<Pose>,
    times: Option<&[f64]>,
    samples: Option<usize>,
) -> Result<ImageCurve> {
    match times {
        Some(u) => InterpolatingSpline::new(&poses, u)?
            .image_curve(samples.unwrap_or(INTERPOLATED_SAMPLES)),
        None => ImageCurve::from_poses(task_motion(poses, None, samples)?.poses()),
    }
}

/// A non-uniform cubic C2 B-spline curve `Z(u)` in planar-quaternion space (eq. 2.14)
/// passing through the unit quaternions of given positions at their parameters `u_i`: the
/// knots are the parameters themselves (clamped: each end four times), the two extra
/// degrees of freedom are fixed by natural end conditions `Z''(u_0) = Z''(u_n) = 0`. Signs
/// are made consistent first (neighbouring rotation parts have a non-negative dot product),
/// so each step turns the shorter way.
#[derive(Clone, Debug, PartialEq)]
pub struct InterpolatingSpline {
    knots: Vec<f64>,
    points: Vec<PlanarQuaternion>,
    parameters: Vec<f64>,
}

impl InterpolatingSpline {
    /// The spline through `positions` at `parameters` (strictly increasing, finite; at
    /// least 3 and at most [`MAX_INTERPOLATED_POSITIONS`]). [`Error::InvalidOption`] names
    /// the first parameter out of order: two positions at one parameter cannot both be
    /// interpolated.
    pub fn new(positions: &[Pose], parameters: &[f64]) -> Result<Self> {
        if positions.len() != parameters.len() {
            return Err(Error::InvalidOption(format!(
                "{} positions but {} time parameters",
                positions.len(),
                parameters.len()
            )));
        }
        within(
            "the number of interpolated positions",
            positions.len(),
            MIN_MOTION_POSES..=MAX_INTERPOLATED_POSITIONS,
        )?;
        for (i, w) in parameters.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                return Err(Error::InvalidOption(format!(
                    "time parameter u = {} of position {} is not greater than u = {} of \
                     position {}: an interpolating motion passes each position at its own \
                     parameter, so they must increase",
                    w[1],
                    i + 2,
                    w[0],
                    i + 1
                )));
            }
        }
        let mut qs: Vec<PlanarQuaternion> = Vec::with_capacity(positions.len());
        for p in positions {
            if !p.is_finite() {
                return Err(Error::Degenerate(format!("position {p:?} is not finite")));
            }
            let z = PlanarQuaternion::from_pose(p);
            qs.push(match qs.last() {
                Some(prev) if z.rotation_dot(prev) < 0.0 => -z,
                _ => z,
            });
        }
        let n = parameters.len() - 1;
        let (u0, un) = (parameters[0], parameters[n]);
        let mut knots = vec![u0; DEGREE + 1];
        knots.extend_from_slice(&parameters[1..n]);
        knots.extend(std::iter::repeat_n(un, DEGREE + 1));
        let m = n + 3; // control points
        let mut a = DMatrix::<f64>::zeros(m, m);
        let mut rhs = DMatrix::<f64>::zeros(m, 4);
        for (k, (&u, q)) in parameters.iter().zip(&qs).enumerate() {
            let span = find_span(&knots, m, u);
            let ders = basis_derivatives(&knots, span, u, 0);
            for j in 0..=DEGREE {
                a[(k, span - DEGREE + j)] = ders[0][j];
            }
            for (c, v) in [q.z1, q.z2, q.z3, q.z4].into_iter().enumerate() {
                rhs[(k, c)] = v;
            }
        }
        for (row, u) in [(n + 1, u0), (n + 2, un)] {
            let span = find_span(&knots, m, u);
            let ders = basis_derivatives(&knots, span, u, 2);
            for j in 0..=DEGREE {
                a[(row, span - DEGREE + j)] = ders[2][j];
            }
        }
        let solved = a
            .lu()
            .solve(&rhs)
            .filter(|s| s.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                Error::Degenerate(
                    "no spline passes the positions at their time parameters u: some are too \
                     close together for their spread (their interpolation system is \
                     singular); space the values of u more evenly"
                        .into(),
                )
            })?;
        let points = (0..m)
            .map(|i| {
                PlanarQuaternion::new(
                    solved[(i, 0)],
                    solved[(i, 1)],
                    solved[(i, 2)],
                    solved[(i, 3)],
                )
            })
            .collect();
        Ok(Self {
            knots,
            points,
            parameters: parameters.to_vec(),
        })
    }

    /// The parameter range `[u_0, u_n]`.
    pub fn domain(&self) -> (f64, f64) {
        (
            self.parameters[0],
            self.parameters[self.parameters.len() - 1],
        )
    }

    /// The interpolated positions' parameters.
    pub fn parameters(&self) -> &[f64] {
        &self.parameters
    }

    /// `Z(u)` (clamped to the domain).
    pub fn quaternion(&self, u: f64) -> PlanarQuaternion {
        let (lo, hi) = self.domain();
        let u = u.clamp(lo, hi);
        let m = self.points.len();
        let span = find_span(&self.knots, m, u);
        let ders = basis_derivatives(&self.knots, span, u, 0);
        (0..=DEGREE).fold(PlanarQuaternion::new(0.0, 0.0, 0.0, 0.0), |s, j| {
            s + self.points[span - DEGREE + j] * ders[0][j]
        })
    }

    /// The image curve at `n` evenly spaced parameters and at every interpolated
    /// position's own parameter, in order. [`Error::InvalidOption`] for `n` outside
    /// 3..=100,000; [`Error::Degenerate`] where the rotation part vanishes.
    pub fn image_curve(&self, n: usize) -> Result<ImageCurve> {
        within("--bspline", n, MIN_MOTION_POSES..=MAX_TASK_POINTS)?;
        let (lo, hi) = self.domain();
        let mut us: Vec<f64> = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .chain(self.parameters.iter().copied())
            .collect();
        us.sort_by(f64::total_cmp);
        us.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * (hi - lo));
        ImageCurve::new(
            us.iter()
                .copied()
                .zip(us.iter().map(|&u| self.quaternion(u))),
            "interpolating B-spline",
        )
    }
}

/// The knot span `s` with `knots[s] <= u < knots[s + 1]` (the last one at the end).
fn find_span(knots: &[f64], m: usize, u: f64) -> usize {
    if u >= knots[m] {
        return m - 1;
    }
    DEGREE + knots[DEGREE + 1..m].partition_point(|&t| t <= u)
}

/// The nonzero cubic basis functions at `u` in `span` and their derivatives up to
/// `order`: `ders[k][j]` is the `k`-th derivative of `N_{span - 3 + j}` (Piegl and Tiller's
/// algorithm A2.3).
fn basis_derivatives(knots: &[f64], span: usize, u: f64, order: usize) -> Vec<[f64; 4]> {
    let p = DEGREE;
    let mut ndu = [[0.0f64; 4]; 4];
    let (mut left, mut right) = ([0.0f64; 4], [0.0f64; 4]);
    ndu[0][0] = 1.0;
    for j in 1..=p {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = if ndu[j][r] != 0.0 {
                ndu[r][j - 1] / ndu[j][r]
            } else {
                0.0
            };
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let mut ders = vec![[0.0f64; 4]; order + 1];
    for j in 0..=p {
        ders[0][j] = ndu[j][p];
    }
    for r in 0..=p {
        let (mut s1, mut s2) = (0usize, 1usize);
        let mut a = [[0.0f64; 4]; 2];
        a[0][0] = 1.0;
        for k in 1..=order.min(p) {
            let mut d = 0.0;
            let rk = r as isize - k as isize;
            let pk = p - k;
            if r >= k {
                let rku = rk as usize;
                a[s2][0] = if ndu[pk + 1][rku] != 0.0 {
                    a[s1][0] / ndu[pk + 1][rku]
                } else {
                    0.0
                };
                d = a[s2][0] * ndu[rku][pk];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if r as isize - 1 <= pk as isize {
                k - 1
            } else {
                p - r
            };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                a[s2][j] = if ndu[pk + 1][idx] != 0.0 {
                    (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx]
                } else {
                    0.0
                };
                d += a[s2][j] * ndu[idx][pk];
            }
            if r <= pk {
                a[s2][k] = if ndu[pk + 1][r] != 0.0 {
                    -a[s1][k - 1] / ndu[pk + 1][r]
                } else {
                    0.0
                };
                d += a[s2][k] * ndu[r][pk];
            }
            ders[k][r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut factor = p as f64;
    for (k, row) in ders.iter_mut().enumerate().skip(1).take(p) {
        for d in row.iter_mut() {
            *d *= factor;
        }
        factor *= p.saturating_sub(k) as f64;
    }
    ders
}

/// A motion's image curve, sampled: parameters, planar quaternions (homogeneous, as the
/// motion gives them) and the poses they represent.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImageCurve {
    /// What the curve came from (`interpolating B-spline`, `poses`).
    pub source: String,
    /// The parameter of each sample (a pose's index for plain poses).
    pub parameters: Vec<f64>,
    /// The image points `Z`.
    #[serde(skip)]
    pub quaternions: Vec<PlanarQuaternion>,
    /// The displacements.
    #[serde(skip)]
    pub poses: Vec<Pose>,
}

impl ImageCurve {
    /// The curve of `(u, Z)` samples. [`Error::Degenerate`] where `Z` represents no
    /// displacement.
    pub fn new(
        samples: impl IntoIterator<Item = (f64, PlanarQuaternion)>,
        source: &str,
    ) -> Result<Self> {
        let mut curve = Self {
            source: source.into(),
            parameters: Vec::new(),
            quaternions: Vec::new(),
            poses: Vec::new(),
        };
        for (u, z) in samples {
            curve.poses.push(z.to_pose()?);
            curve.parameters.push(u);
            curve.quaternions.push(z);
        }
        Ok(curve)
    }

    /// Plain poses, in order, parameters their indices (signs made consistent).
    pub fn from_poses(poses: &[Pose]) -> Result<Self> {
        let mut prev: Option<PlanarQuaternion> = None;
        let samples: Vec<(f64, PlanarQuaternion)> = poses
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let z = PlanarQuaternion::from_pose(p);
                let z = match prev {
                    Some(q) if z.rotation_dot(&q) < 0.0 => -z,
                    _ => z,
                };
                prev = Some(z);
                (i as f64, z)
            })
            .collect();
        Self::new(samples, "poses")
    }

    /// The size of the motion: the RMS distance of the frame origins from their centroid
    /// (at least the largest body turn's worth of a unit length, so a pure rotation has
    /// a size).
    pub fn scale(&self) -> f64 {
        let n = self.poses.len().max(1) as f64;
        let (mx, my) = self
            .poses
            .iter()
            .fold((0.0, 0.0), |(x, y), p| (x + p.x / n, y + p.y / n));
        let rms = (self
            .poses
            .iter()
            .map(|p| (p.x - mx).powi(2) + (p.y - my).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        if rms > 0.0 {
            rms
        } else {
            1.0
        }
    }

    /// The projection onto the hyperplane `Z4 = 1` (Rodrigues parameters, chapter 5.3).
    pub fn projected(&self) -> Vec<[f64; 3]> {
        self.quaternions
            .iter()
            .map(|z| [z.z1 / z.z4, z.z2 / z.z4, z.z3 / z.z4])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn table_5_2() -> (Vec<Pose>, Vec<f64>) {
        let rows = [
            (2.0448, -0.1940, 0.0, 0.0),
            (1.9067, 1.5029, 30.0, 0.2),
            (-0.8894, 3.4852, -15.0, 0.5),
            (-0.7851, 3.2652, 15.0, 0.75),
            (-2.3005, 3.1448, 31.0, 1.0),
        ];
        (
            rows.iter()
                .map(|&(x, y, t, _)| Pose::new(x, y, f64::to_radians(t)))
                .collect(),
            rows.iter().map(|r| r.3).collect(),
        )
    }

    #[test]
    fn interpolates_its_positions_at_their_parameters() {
        let (poses, us) = table_5_2();
        let s = InterpolatingSpline::new(&poses, &us).unwrap();
        for (p, &u) in poses.iter().zip(&us) {
            let q = s.quaternion(u).to_pose().unwrap();
            assert_relative_eq!(q.matrix(), p.matrix(), epsilon = 1e-12);
        }
        // Natural ends: the second difference vanishes at both ends.
        let h = 1e-4;
        for u in [0.0, 1.0] {
            let inner = if u == 0.0 { h } else { 1.0 - h };
            let inner2 = if u == 0.0 { 2.0 * h } else { 1.0 - 2.0 * h };
            let d2 = s.quaternion(u) - s.quaternion(inner) * 2.0 + s.quaternion(inner2);
            assert!(d2.dot(&d2).sqrt() < 1e-6, "{d2:?}");
        }
        let curve = s.image_curve(50).unwrap();
        assert_eq!(curve.parameters.len(), 50 + 3); // 0.2, 0.5, 0.75 are not on the grid
        assert!(curve.parameters.windows(2).all(|w| w[1] > w[0]));
    }

    /// Basis functions sum to one and their derivatives to zero; the second derivative is
    /// the finite difference of the first.
    #[test]
    fn basis_derivatives_are_consistent() {
        let knots = [0.0, 0.0, 0.0, 0.0, 0.3, 0.5, 0.9, 1.0, 1.0, 1.0, 1.0];
        let m = knots.len() - DEGREE - 1;
        for i in 0..=40 {
            let u = i as f64 / 40.0;
            let span = find_span(&knots, m, u);
            let d = basis_derivatives(&knots, span, u, 2);
            assert_relative_eq!(d[0].iter().sum::<f64>(), 1.0, epsilon = 1e-12);
            assert!(d[1].iter().sum::<f64>().abs() < 1e-9);
            assert!(d[2].iter().sum::<f64>().abs() < 1e-8);
            let h = 1e-5;
            let same = |v: f64| find_span(&knots, m, v) == span;
            if u > h && u < 1.0 - h && same(u + h) && same(u - h) {
                let (up, down) = (
                    basis_derivatives(&knots, span, u + h, 1),
                    basis_derivatives(&knots, span, u - h, 1),
                );
                for j in 0..4 {
                    let d1 = (up[0][j] - down[0][j]) / (2.0 * h);
                    let d2 = (up[1][j] - down[1][j]) / (2.0 * h);
                    assert_relative_eq!(d1, d[1][j], epsilon = 1e-5, max_relative = 1e-5);
                    assert_relative_eq!(d2, d[2][j], epsilon = 1e-4, max_relative = 1e-5);
                }
            }
        }
    }

    #[test]
    fn repeated_parameters_are_refused_by_name() {
        let (poses, mut us) = table_5_2();
        us[3] = 0.5;
        let m = InterpolatingSpline::new(&poses, &us)
            .unwrap_err()
            .to_string();
        assert!(m.contains("u = 0.5 of position 4"), "{m}");
        assert!(InterpolatingSpline::new(&poses[..2], &us[..2]).is_err());
        assert!(InterpolatingSpline::new(&poses, &us[..4]).is_err());
    }
}
