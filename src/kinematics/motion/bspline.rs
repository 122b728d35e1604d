//! Uniform rational cubic B-spline motions in planar-quaternion space (eq. 2.14).

use nalgebra::Vector3;

use super::{angle_difference, envelope, Motion};
use crate::error::{Error, Result};
use crate::kinematics::geom::{Line, PlanarQuaternion, Point, Pose};
use crate::limits::{within, MAX_TASK_POINTS};

const DEGREE: usize = 3;

/// A uniform cubic C2 B-spline curve `Z(u) = Σ N_{i,3}(u) Z_i` in planar-quaternion space
/// (eq. 2.14). Through eq. 2.3 it is a rational motion: every body point traces a rational
/// curve.
///
/// The control quaternions are the unit quaternions of the control positions with signs
/// made consistent: each `Z_i` is flipped if needed so that the rotation parts of
/// neighbours have a non-negative dot product, i.e. each step between control positions is
/// blended along its shorter rotation (at most π). The rotation parts alone decide the sign
/// because they are dimensionless; the translation parts' dot depends on the length unit
/// and on where the origin is.
///
/// * [`periodic`](Self::periodic): parameter `u` in `[0, n)` for `n` controls, with
///   uniform knots at the integers; at a knot `Z(i) = (Z_{i-1} + 4 Z_i + Z_{i+1}) / 6`.
///   If the sign-consistent sequence closes on `-Z_0` (the control positions turn by a
///   net odd multiple of 2π), the controls wrap with that sign, `Z_{i+n} = -Z_i`: the curve
///   is anti-periodic in quaternion space and periodic as a motion.
/// * [`open`](Self::open): clamped uniform knots `(0,0,0,0,1,2,…,n-4,n-3,n-3,n-3,n-3)`,
///   `u` in `[0, n-3]`; the motion starts exactly at the first control position and ends
///   exactly at the last, tangent to the first and last legs of the control polygon.
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineMotion {
    /// The sign-consistent control quaternions, one per control position.
    controls: Vec<PlanarQuaternion>,
    closed: bool,
    /// `Z_{i+n} = wrap_sign Z_i` (periodic only; 1 for open splines).
    wrap_sign: f64,
    /// de Boor points: the controls, extended by wrapped neighbours when periodic.
    points: Vec<PlanarQuaternion>,
    /// Points of the derivative curve (degree 2, knots `knots[1..len-1]`).
    derivative_points: Vec<PlanarQuaternion>,
    knots: Vec<f64>,
}

impl BSplineMotion {
    /// The periodic spline of at least 3 control positions (see the type's docs).
    /// [`Error::Degenerate`] for too few or non-finite control positions, or when four
    /// consecutive control positions turn by 2π or more, where the blended rotation could
    /// vanish (insert intermediate control positions).
    pub fn periodic(controls: &[Pose]) -> Result<Self> {
        let zs = consistent_controls(controls, 3, "periodic")?;
        let n = zs.len();
        let wrap_sign = if zs[n - 1].rotation_dot(&zs[0]) < 0.0 {
            -1.0
        } else {
            1.0
        };
        Self::periodic_from(zs, wrap_sign)
    }

    /// The periodic spline that passes through `poses` at the knots, `evaluate(i) = poses[i]`
    /// (as displacements): the control quaternions solve the cyclic system
    /// `(Z_{i-1} + 4 Z_i + Z_{i+1}) / 6 = Q_i` for the sign-consistent unit quaternions
    /// `Q_i` of the poses, with the same wrap sign. The system is strictly diagonally
    /// dominant, hence always solvable, in time linear in the number of poses. Errors as
    /// [`periodic`](Self::periodic).
    pub fn periodic_interpolating(poses: &[Pose]) -> Result<Self> {
        let qs = consistent_controls(poses, 3, "periodic")?;
        let n = qs.len();
        let wrap_sign = if qs[n - 1].rotation_dot(&qs[0]) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let rows = (0..n)
            .map(|i| Row {
                lower: Some(((i + n - 1) % n, if i == 0 { wrap_sign } else { 1.0 } / 6.0)),
                diagonal: 4.0 / 6.0,
                upper: Some(((i + 1) % n, if i == n - 1 { wrap_sign } else { 1.0 } / 6.0)),
            })
            .collect::<Vec<_>>();
        let zs = solve_dominant(&rows, &qs)?;
        Self::periodic_from(zs, wrap_sign)
    }

    /// The open (clamped) spline that passes through all of `poses` (at least 3),
    /// `evaluate(i) = poses[i]` (as displacements), with zero second derivative in
    /// quaternion space at both ends (the natural end conditions): `n + 2` control
    /// quaternions over the clamped uniform knots of [`open`](Self::open), domain
    /// `[0, n-1]`. The end controls are the end poses, the next ones follow from the end
    /// conditions (`Z_1 = (2 Q_0 + Z_2) / 3`), and the others solve a strictly diagonally
    /// dominant tridiagonal system, in time linear in the number of poses. Errors as
    /// [`open`](Self::open).
    pub fn open_interpolating(poses: &[Pose]) -> Result<Self> {
        let qs = consistent_controls(poses, 3, "open interpolating")?;
        let n = qs.len();
        let knots = clamped_knots(n - 1);
        // Unknowns Z_2..Z_{n-1}; the rows are the interpolations at u = 1..n-2, with Z_1
        // and Z_n replaced through the end conditions.
        let m = n - 2;
        let mut rows = Vec::with_capacity(m);
        let mut rhs = Vec::with_capacity(m);
        for r in 0..m {
            let u = (r + 1) as f64;
            // The basis functions not zero at the knot u = r + 1: those of Z_{r+1}..Z_{r+3},
            // the unknowns r-1..r+1.
            let [a, b, c] = [r + 1, r + 2, r + 3].map(|j| basis(&knots, j, DEGREE, u));
            let mut lower = r.checked_sub(1).map(|j| (j, a));
            let mut diagonal = b;
            let mut upper = Some((r + 1, c));
            let mut q = qs[r + 1];
            if r == 0 {
                // a Z_1 = a (2 Q_0 + Z_2) / 3.
                diagonal += a / 3.0;
                q = q - qs[0] * (2.0 * a / 3.0);
                lower = None;
            }
            if r == m - 1 {
                // c Z_n = c (2 Q_{n-1} + Z_{n-1}) / 3.
                diagonal += c / 3.0;
                q = q - qs[n - 1] * (2.0 * c / 3.0);
                upper = None;
            }
            rows.push(Row {
                lower,
                diagonal,
                upper,
            });
            rhs.push(q);
        }
        let inner = solve_dominant(&rows, &rhs)?;
        let mut zs = Vec::with_capacity(n + 2);
        zs.push(qs[0]);
        zs.push((qs[0] * 2.0 + inner[0]) * (1.0 / 3.0));
        zs.extend_from_slice(&inner);
        zs.push((qs[n - 1] * 2.0 + inner[m - 1]) * (1.0 / 3.0));
        zs.push(qs[n - 1]);
        Self::open_from(zs)
    }

    /// The periodic or the open spline through `poses` (see
    /// [`periodic_interpolating`](Self::periodic_interpolating) and
    /// [`open_interpolating`](Self::open_interpolating)), a refusal saying they are not
    /// positions a B-spline motion can interpolate.
    pub fn through_positions(poses: &[Pose], periodic: bool) -> Result<Self> {
        let spline = if periodic {
            Self::periodic_interpolating(poses)
        } else {
            Self::open_interpolating(poses)
        };
        spline.map_err(|e| {
            Error::Degenerate(format!(
                "not positions a B-spline motion can interpolate: {e}"
            ))
        })
    }

    /// The periodic spline of sign-consistent control quaternions `zs` wrapping with
    /// `Z_{i+n} = wrap_sign Z_i`.
    fn periodic_from(zs: Vec<PlanarQuaternion>, wrap_sign: f64) -> Result<Self> {
        let n = zs.len();
        // Z_{-1}, Z_0, …, Z_{n-1}, Z_n, Z_{n+1}; knots t_k = k - 3 so that the span
        // [i, i+1) uses Z_{i-1}..Z_{i+2}.
        let mut points = Vec::with_capacity(n + 3);
        points.push(zs[n - 1] * wrap_sign);
        points.extend_from_slice(&zs);
        points.push(zs[0] * wrap_sign);
        points.push(zs[1 % n] * wrap_sign);
        let knots = (0..n + 3 + DEGREE + 1)
            .map(|k| k as f64 - DEGREE as f64)
            .collect();
        Self::build(zs, true, wrap_sign, points, knots)
    }

    /// The periodic or the open spline of `controls`, a refusal saying they are not the
    /// control positions of a B-spline motion.
    pub fn of_controls(controls: &[Pose], periodic: bool) -> Result<Self> {
        let spline = if periodic {
            Self::periodic(controls)
        } else {
            Self::open(controls)
        };
        spline.map_err(|e| {
            Error::Degenerate(format!(
                "not the control positions of a B-spline motion: {e}"
            ))
        })
    }

    /// The open spline of at least 4 control positions, interpolating the first and last
    /// (see the type's docs). Errors as [`periodic`](Self::periodic).
    pub fn open(controls: &[Pose]) -> Result<Self> {
        Self::open_from(consistent_controls(controls, DEGREE + 1, "open")?)
    }

    /// The open spline of sign-consistent control quaternions `zs` (at least 4).
    fn open_from(zs: Vec<PlanarQuaternion>) -> Result<Self> {
        let knots = clamped_knots(zs.len() - DEGREE);
        let points = zs.clone();
        Self::build(zs, false, 1.0, points, knots)
    }

    fn build(
        controls: Vec<PlanarQuaternion>,
        closed: bool,
        wrap_sign: f64,
        points: Vec<PlanarQuaternion>,
        knots: Vec<f64>,
    ) -> Result<Self> {
        // The rotation part of Z(u) is a convex combination of four consecutive controls'
        // rotation parts; it cannot vanish if those lie in an open half-plane.
        for (i, w) in points.windows(DEGREE + 1).enumerate() {
            if !rotations_in_open_half_plane(w) {
                return Err(Error::Degenerate(format!(
                    "control positions of span {i} turn by 2π or more in total; the blended \
                     rotation can vanish — insert intermediate control positions"
                )));
            }
        }
        let derivative_points = points
            .windows(2)
            .enumerate()
            .map(|(j, w)| (w[1] - w[0]) * (DEGREE as f64 / (knots[j + DEGREE + 1] - knots[j + 1])))
            .collect();
        Ok(Self {
            controls,
            closed,
            wrap_sign,
            points,
            derivative_points,
            knots,
        })
    }

    /// The sign-consistent control quaternions, one per control position (unit, except for
    /// [`periodic_interpolating`](Self::periodic_interpolating)).
    pub fn controls(&self) -> &[PlanarQuaternion] {
        &self.controls
    }

    /// Whether the spline is periodic.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// `-1` when the periodic spline wraps with `Z_{i+n} = -Z_i` (a net turn of an odd
    /// multiple of 2π), `1` otherwise.
    pub fn wrap_sign(&self) -> f64 {
        self.wrap_sign
    }

    /// The parameter range: `[0, n)` periodic, `[0, n-3]` open.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[DEGREE], self.knots[self.points.len()])
    }

    /// The quaternion `Z(u)` of eq. 2.14 (not normalized). A periodic spline accepts any
    /// `u` (mapped into one period, applying the wrap sign); an open one clamps `u` to its
    /// domain.
    pub fn quaternion(&self, u: f64) -> PlanarQuaternion {
        let (u, sign) = self.reduce(u);
        de_boor(&self.points, &self.knots, DEGREE, u) * sign
    }

    /// `dZ/du` at `u`.
    pub fn quaternion_derivative(&self, u: f64) -> PlanarQuaternion {
        let (u, sign) = self.reduce(u);
        let knots = &self.knots[1..self.knots.len() - 1];
        de_boor(&self.derivative_points, knots, DEGREE - 1, u) * sign
    }

    /// The spline in Bézier form, one cubic piece per knot span over the domain: each item
    /// is the span's parameter range `[a, b]` and its four Bézier points, the blossoms
    /// `Z(a,a,a), Z(a,a,b), Z(a,b,b), Z(b,b,b)`, so that de Casteljau's algorithm at
    /// `(u - a)/(b - a)` gives [`quaternion`](Self::quaternion)`(u)` (chapter 4.3 works on
    /// these pieces).
    pub fn bezier_spans(&self) -> Vec<((f64, f64), [PlanarQuaternion; 4])> {
        (DEGREE..self.points.len())
            .filter(|&k| self.knots[k + 1] > self.knots[k])
            .map(|k| {
                let (a, b) = (self.knots[k], self.knots[k + 1]);
                let f = |us: [f64; DEGREE]| blossom(&self.points, &self.knots, k, us);
                (
                    (a, b),
                    [f([a, a, a]), f([a, a, b]), f([a, b, b]), f([b, b, b])],
                )
            })
            .collect()
    }

    /// The pose at `u` (eq. 2.3), with `theta` in `(-pi, pi]`.
    pub fn evaluate(&self, u: f64) -> Pose {
        // Nonzero rotation part: checked at construction.
        self.quaternion(u).pose_unchecked()
    }

    /// The pose's rate of change `(dx/du, dy/du, dtheta/du)` at `u`, analytic.
    pub fn velocity(&self, u: f64) -> Vector3<f64> {
        let z = self.quaternion(u);
        let dz = self.quaternion_derivative(u);
        let w = z.rotation_norm_squared();
        let r = num_complex::Complex64::new(z.z4, z.z3);
        let dr = num_complex::Complex64::new(dz.z4, dz.z3);
        let t = num_complex::Complex64::new(z.z1, z.z2);
        let dt = num_complex::Complex64::new(dz.z1, dz.z2);
        // d = 2 t r / |r|^2, theta = 2 arg r.
        let dw = 2.0 * (dr * r.conj()).re;
        let dd = 2.0 * (dt * r + t * dr) / w - 2.0 * t * r * dw / (w * w);
        let omega = 2.0 * (z.z4 * dz.z3 - z.z3 * dz.z4) / w;
        Vector3::new(dd.re, dd.im, omega)
    }

    /// The parameters of `n` samples evenly spaced in `u`: one period without repeating
    /// the first for a periodic spline, both ends included for an open one.
    fn sample_parameters(&self, n: usize) -> Result<Vec<f64>> {
        within("B-spline samples", n, 2..=MAX_TASK_POINTS)?;
        let (lo, hi) = self.domain();
        let step = if self.closed {
            (hi - lo) / n as f64
        } else {
            (hi - lo) / (n - 1) as f64
        };
        Ok((0..n).map(|j| lo + step * j as f64).collect())
    }

    /// `n` poses evenly spaced in the parameter (periodic: one period without repeating the
    /// first pose, a closed [`Motion`]; open: both ends included). Angles are unwrapped
    /// along the samples so `theta` changes continuously. [`Error::InvalidOption`] for
    /// `n < 2`; [`Error::Degenerate`] if the motion does not move.
    pub fn sample(&self, n: usize) -> Result<Motion> {
        let mut poses: Vec<Pose> = Vec::with_capacity(n);
        for (j, u) in self.sample_parameters(n)?.into_iter().enumerate() {
            if j % 1024 == 0 {
                crate::cancel::check()?;
            }
            let mut p = self.evaluate(u);
            if let Some(prev) = poses.last() {
                p.theta = prev.theta + angle_difference(p.theta, prev.theta);
            }
            poses.push(p);
        }
        Motion::new(poses, self.closed)
    }

    /// The envelope of the body line `line` at the `n` parameters of
    /// [`sample`](Self::sample), from the analytic derivative of the line coordinates
    /// (eqs. 10.7–10.9); `None` where the line does not turn (contact point at infinity).
    /// [`Error::InvalidOption`] for `n < 2`.
    pub fn envelope(&self, line: Line, n: usize) -> Result<Vec<Option<Point>>> {
        Ok(self
            .sample_parameters(n)?
            .into_iter()
            .map(|u| {
                let pose = self.evaluate(u);
                let l = line.transformed(&pose).homogeneous();
                let dl = envelope::line_rate(&line, &pose, self.velocity(u));
                envelope::contact_point(l, dl)
            })
            .collect())
    }

    /// `u` mapped into the domain, and the quaternion sign that mapping implies.
    fn reduce(&self, u: f64) -> (f64, f64) {
        let (lo, hi) = self.domain();
        if self.closed {
            let period = hi - lo;
            let turns = ((u - lo) / period).floor();
            let sign = if turns.is_finite() && (turns as i64) % 2 != 0 {
                self.wrap_sign
            } else {
                1.0
            };
            (lo + (u - lo) - turns * period, sign)
        } else {
            (u.clamp(lo, hi), 1.0)
        }
    }
}

/// Whether the rotation parts `(Z3, Z4)` of `points`, followed in order, turn through less
/// than a half-plane (a half-angle spread below π), so that no positive combination of
/// them vanishes.
pub(crate) fn rotations_in_open_half_plane(points: &[PlanarQuaternion]) -> bool {
    let mut half_angle = 0.0f64;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for pair in points.windows(2) {
        let cross = pair[0].z4 * pair[1].z3 - pair[0].z3 * pair[1].z4;
        half_angle += cross.atan2(pair[0].rotation_dot(&pair[1]));
        lo = lo.min(half_angle);
        hi = hi.max(half_angle);
    }
    hi - lo < std::f64::consts::PI - 1e-9
}

/// [`Error::Degenerate`] naming the first control position with a non-finite value.
pub(crate) fn finite_controls(controls: &[Pose]) -> Result<()> {
    match controls.iter().position(|p| !p.is_finite()) {
        Some(i) => Err(Error::Degenerate(format!(
            "control position {i} has a non-finite value: {:?}",
            controls[i]
        ))),
        None => Ok(()),
    }
}

/// The unit quaternions of `controls` with neighbour signs made consistent.
fn consistent_controls(controls: &[Pose], min: usize, kind: &str) -> Result<Vec<PlanarQuaternion>> {
    if controls.len() < min {
        return Err(Error::Degenerate(format!(
            "a {kind} cubic B-spline motion needs at least {min} control positions, got {}",
            controls.len()
        )));
    }
    finite_controls(controls)?;
    let mut zs: Vec<PlanarQuaternion> = Vec::with_capacity(controls.len());
    for p in controls {
        let z = PlanarQuaternion::from_pose(p);
        let z = match zs.last() {
            Some(prev) if z.rotation_dot(prev) < 0.0 => -z,
            _ => z,
        };
        zs.push(z);
    }
    Ok(zs)
}

/// The clamped uniform knots of an open cubic spline of `spans` knot spans:
/// `(0,0,0,0,1,2,…,spans-1,spans,spans,spans,spans)`.
fn clamped_knots(spans: usize) -> Vec<f64> {
    std::iter::repeat_n(0.0, DEGREE)
        .chain((0..=spans).map(|k| k as f64))
        .chain(std::iter::repeat_n(spans as f64, DEGREE))
        .collect()
}

/// The B-spline basis function `N_{j,degree}` of `knots` at `u` (Cox–de Boor, `0/0 = 0`,
/// half-open spans).
fn basis(knots: &[f64], j: usize, degree: usize, u: f64) -> f64 {
    if degree == 0 {
        return if knots[j] <= u && u < knots[j + 1] {
            1.0
        } else {
            0.0
        };
    }
    let mut value = 0.0;
    let left = knots[j + degree] - knots[j];
    if left > 0.0 {
        value += (u - knots[j]) / left * basis(knots, j, degree - 1, u);
    }
    let right = knots[j + degree + 1] - knots[j + 1];
    if right > 0.0 {
        value += (knots[j + degree + 1] - u) / right * basis(knots, j + 1, degree - 1, u);
    }
    value
}

/// One row of a tridiagonal (or cyclic tridiagonal) system: its neighbours' columns and
/// coefficients, and its diagonal coefficient.
struct Row {
    lower: Option<(usize, f64)>,
    diagonal: f64,
    upper: Option<(usize, f64)>,
}

/// The solution of a strictly diagonally dominant (cyclic) tridiagonal system by
/// Gauss–Seidel sweeps: each sweep shrinks the error by at least the rows' largest ratio of
/// off-diagonal to diagonal weight (1/2 for the interpolation systems here), so a few
/// dozen sweeps reach rounding, in time linear in the number of rows.
fn solve_dominant(rows: &[Row], rhs: &[PlanarQuaternion]) -> Result<Vec<PlanarQuaternion>> {
    const SWEEPS: usize = 200;
    let scale = rhs.iter().map(|q| q.dot(q).sqrt()).fold(0.0, f64::max);
    let mut x: Vec<PlanarQuaternion> = rhs
        .iter()
        .zip(rows)
        .map(|(b, r)| *b * (1.0 / r.diagonal))
        .collect();
    for sweep in 0..SWEEPS {
        if sweep % 16 == 0 {
            crate::cancel::check()?;
        }
        let mut change: f64 = 0.0;
        for (i, row) in rows.iter().enumerate() {
            let mut b = rhs[i];
            for (j, a) in [row.lower, row.upper].into_iter().flatten() {
                b = b - x[j] * a;
            }
            let next = b * (1.0 / row.diagonal);
            let d = next - x[i];
            change = change.max(d.dot(&d).sqrt());
            x[i] = next;
        }
        if change <= 1e-15 * scale {
            return Ok(x);
        }
    }
    Err(Error::Degenerate(
        "the interpolation system for the poses did not converge".into(),
    ))
}

/// de Boor's algorithm: the B-spline of `degree` with `points` and `knots`
/// (`knots.len() == points.len() + degree + 1`) at `u` in `[knots[degree], knots[points.len()]]`.
fn de_boor(points: &[PlanarQuaternion], knots: &[f64], degree: usize, u: f64) -> PlanarQuaternion {
    let m = points.len();
    // The span k with knots[k] <= u < knots[k+1], the last span for u at the end.
    let k = degree + knots[degree + 1..m].partition_point(|&t| t <= u);
    let mut d: Vec<PlanarQuaternion> = points[k - degree..=k].to_vec();
    for r in 1..=degree {
        for j in (r..=degree).rev() {
            let i = j + k - degree;
            let alpha = (u - knots[i]) / (knots[i + degree + 1 - r] - knots[i]);
            d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
        }
    }
    d[degree]
}

/// The blossom of the cubic spline on span `k` (`knots[k] <= u < knots[k+1]`): de Boor's
/// recursion with the `r`-th level evaluated at `us[r-1]`; with all `us` equal to `u` it
/// is [`de_boor`] at `u`.
fn blossom(
    points: &[PlanarQuaternion],
    knots: &[f64],
    k: usize,
    us: [f64; DEGREE],
) -> PlanarQuaternion {
    let mut d: Vec<PlanarQuaternion> = points[k - DEGREE..=k].to_vec();
    for (r, &u) in (1..=DEGREE).zip(&us) {
        for j in (r..=DEGREE).rev() {
            let i = j + k - DEGREE;
            let alpha = (u - knots[i]) / (knots[i + DEGREE + 1 - r] - knots[i]);
            d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
        }
    }
    d[DEGREE]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::{PI, TAU};

    /// Table 8.2 of the reference: 16 control positions (x, y, theta in rad).
    const TABLE_8_2: [[f64; 3]; 16] = [
        [3.4788, 0.7772, 0.0],
        [1.7164, 2.5350, 1.2258],
        [-0.2225, 2.1049, 2.4045],
        [-0.6083, 0.8492, -2.7924],
        [-0.0166, 0.4004, -1.8403],
        [0.3063, 0.7591, -1.0589],
        [0.0508, 1.1131, -0.4783],
        [-0.3638, 0.9936, -0.1207],
        [-0.5035, 0.4008, 0.0],
        [-0.2198, -0.5303, -0.1207],
        [0.3170, -1.7028, -0.4783],
        [0.6541, -2.9200, -1.0589],
        [0.3599, -3.5819, -1.8403],
        [-0.2605, -2.8299, -2.7924],
        [0.0437, -0.7110, 2.4045],
        [1.8604, 1.0111, 1.2258],
    ];

    fn table_8_2() -> Vec<Pose> {
        TABLE_8_2
            .iter()
            .map(|r| Pose::new(r[0], r[1], r[2]))
            .collect()
    }

    fn assert_same_displacement(a: &Pose, b: &Pose, eps: f64) {
        assert_relative_eq!(a.matrix(), b.matrix(), epsilon = eps);
    }

    /// Largest translation and rotation step between consecutive poses (last→first too
    /// when closed).
    fn largest_steps(m: &Motion) -> (f64, f64) {
        let p = m.poses();
        let n = p.len();
        let pairs = if m.is_closed() { n } else { n - 1 };
        (0..pairs)
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % n]);
                (
                    (b.x - a.x).hypot(b.y - a.y),
                    angle_difference(b.theta, a.theta).abs(),
                )
            })
            .fold((0.0, 0.0), |(t, r), (dt, dr)| {
                (f64::max(t, dt), f64::max(r, dr))
            })
    }

    #[test]
    fn periodic_knot_value_is_one_four_one_average() {
        let s = BSplineMotion::periodic(&table_8_2()).unwrap();
        let z = s.controls();
        let n = z.len();
        for i in 0..n {
            let prev = if i == 0 {
                z[n - 1] * s.wrap_sign()
            } else {
                z[i - 1]
            };
            let next = if i == n - 1 {
                z[0] * s.wrap_sign()
            } else {
                z[i + 1]
            };
            let expected = (prev + z[i] * 4.0 + next) * (1.0 / 6.0);
            let got = s.quaternion(i as f64);
            assert_relative_eq!(
                (got - expected).dot(&(got - expected)),
                0.0,
                epsilon = 1e-28
            );
            assert_same_displacement(&s.evaluate(i as f64), &expected.to_pose().unwrap(), 1e-12);
        }
    }

    #[test]
    fn open_spline_interpolates_end_positions() {
        let c = &table_8_2()[..7];
        let s = BSplineMotion::open(c).unwrap();
        assert_eq!(s.domain(), (0.0, 4.0));
        assert_same_displacement(&s.evaluate(0.0), &c[0], 1e-12);
        assert_same_displacement(&s.evaluate(4.0), &c[6], 1e-12);
        let m = s.sample(50).unwrap();
        assert!(!m.is_closed());
        assert_same_displacement(&m.poses()[0], &c[0], 1e-12);
        assert_same_displacement(&m.poses()[49], &c[6], 1e-12);
        assert!(BSplineMotion::open(&c[..3]).is_err());
    }

    /// Regression: without consistent quaternion signs the table 8.2 motion blends across
    /// opposite quaternions and jumps.
    #[test]
    fn table_8_2_periodic_motion_is_continuous() {
        let s = BSplineMotion::periodic(&table_8_2()).unwrap();
        let m = s.sample(400).unwrap();
        assert!(m.is_closed());
        assert_eq!(m.poses().len(), 400);
        let (dt, dr) = largest_steps(&m);
        // Measured: 0.103 and 0.048; with inconsistent signs 0.81 and 0.38.
        assert!(
            dt < 0.15 && dr < 0.07,
            "largest steps: translation {dt}, rotation {dr}"
        );
        // Periodic as a motion: one period on, the same displacement.
        for u in [0.0, 3.3, 15.9] {
            assert_same_displacement(&s.evaluate(u), &s.evaluate(u + 16.0), 1e-12);
        }
    }

    #[test]
    fn full_turn_wraps_with_opposite_sign() {
        // Net rotation 2π over the period: the sign-consistent controls end near -Z_0.
        let c: Vec<Pose> = (0..12)
            .map(|i| {
                let t = TAU * i as f64 / 12.0;
                Pose::new(2.0 * t.cos(), t.sin(), t)
            })
            .collect();
        let s = BSplineMotion::periodic(&c).unwrap();
        assert_eq!(s.wrap_sign(), -1.0);
        let m = s.sample(240).unwrap();
        let (dt, dr) = largest_steps(&m);
        assert!(
            dt < 0.1 && dr < 0.1,
            "largest steps: translation {dt}, rotation {dr}"
        );
        let q0 = s.quaternion(0.0);
        let q12 = s.quaternion(12.0);
        assert_relative_eq!((q0 + q12).dot(&(q0 + q12)), 0.0, epsilon = 1e-28);
        // The unwrapped angle of the samples advances by almost a full turn.
        let last = m.poses()[239].theta - m.poses()[0].theta;
        assert!((last - TAU * 239.0 / 240.0).abs() < 0.05, "{last}");
    }

    #[test]
    fn identical_controls_give_that_pose() {
        let p = Pose::new(1.0, -2.0, 0.4);
        for s in [
            BSplineMotion::periodic(&[p; 5]).unwrap(),
            BSplineMotion::open(&[p; 5]).unwrap(),
        ] {
            for u in [0.0, 0.3, 1.7, 2.0] {
                assert_same_displacement(&s.evaluate(u), &p, 1e-12);
            }
            assert!(matches!(s.sample(10), Err(Error::Degenerate(_))));
        }
    }

    /// Rotations about a fixed point c form a linear subspace of quaternions
    /// (`Z1 + i Z2 = -i c Z3`), so a B-spline of them is again a rotation about c.
    #[test]
    fn rotations_about_a_point_stay_rotations_about_it() {
        let c = Point::new(1.5, -0.5);
        let controls: Vec<Pose> = [0.0, 0.4, 1.5, 1.7, 3.0, 4.2, 4.4, 5.5]
            .iter()
            .map(|&t| {
                let rc = Pose::new(0.0, 0.0, t).apply(c);
                Pose::new(c.x - rc.x, c.y - rc.y, t)
            })
            .collect();
        let s = BSplineMotion::periodic(&controls).unwrap();
        let m = s.sample(200).unwrap();
        let body = Point::new(-2.0, 1.0);
        for p in m.trajectory(body) {
            assert_relative_eq!((p - c).norm(), (body - c).norm(), epsilon = 1e-12);
        }
        // A body line at distance rho from c envelopes the circle (c, rho): analytic
        // derivative, so exact to rounding.
        let line = Line::new(0.3, 0.2);
        let rho = line.distance_to(c).abs();
        for p in s.envelope(line, 200).unwrap() {
            assert_relative_eq!((p.unwrap() - c).norm(), rho, epsilon = 1e-9);
        }
    }

    #[test]
    fn velocity_matches_finite_differences() {
        let s = BSplineMotion::periodic(&table_8_2()).unwrap();
        let h = 1e-6;
        for u in [0.0, 0.5, 7.25, 15.9] {
            let (a, b) = (s.evaluate(u - h), s.evaluate(u + h));
            let v = s.velocity(u);
            assert_relative_eq!(v.x, (b.x - a.x) / (2.0 * h), epsilon = 1e-5);
            assert_relative_eq!(v.y, (b.y - a.y) / (2.0 * h), epsilon = 1e-5);
            assert_relative_eq!(
                v.z,
                angle_difference(b.theta, a.theta) / (2.0 * h),
                epsilon = 1e-5
            );
        }
        let o = BSplineMotion::open(&table_8_2()).unwrap();
        for u in [0.5, 6.0, 12.5] {
            let (a, b) = (o.evaluate(u - h), o.evaluate(u + h));
            assert_relative_eq!(o.velocity(u).x, (b.x - a.x) / (2.0 * h), epsilon = 1e-5);
        }
    }

    #[test]
    fn analytic_and_differenced_envelopes_agree() {
        // An irregular full turn, so the line keeps turning and the envelope stays finite.
        let c: Vec<Pose> = (0..10)
            .map(|i| {
                let t = TAU * i as f64 / 10.0;
                Pose::new(
                    1.5 * t.cos() + 0.3 * (3.0 * t).sin(),
                    t.sin(),
                    t + 0.2 * (2.0 * t).sin(),
                )
            })
            .collect();
        let s = BSplineMotion::periodic(&c).unwrap();
        let line = Line::new(0.4, 0.8);
        let n = 1000;
        let analytic = s.envelope(line, n).unwrap();
        let differenced = s.sample(n).unwrap().envelope(line);
        let scale = analytic
            .iter()
            .map(|p| p.unwrap().coords.norm())
            .fold(0.0, f64::max);
        let worst = analytic
            .iter()
            .zip(&differenced)
            .map(|(a, b)| (a.unwrap() - b.unwrap()).norm() / scale)
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "worst relative difference {worst}");
    }

    #[test]
    // Table 9.1 lists 1.4142 as printed in the reference, not as an approximation of √2.
    #[allow(clippy::approx_constant)]
    fn periodic_interpolating_passes_through_the_poses() {
        let table_9_1 = [
            [3.4788, 0.7772, 0.0],
            [2.9193, 2.0464, 0.3902],
            [1.9396, 2.9964, 0.7654],
            [0.7202, 3.5061, 1.1111],
            [-0.5380, 3.5524, 1.4142],
            [-1.6592, 3.1947, 1.6629],
            [-2.5144, 2.5447, 1.8478],
            [-3.0228, 1.7392, 1.9616],
            [-3.1458, 0.9194, 2.0],
            [-2.8788, 0.2153, 1.9616],
            [-2.2482, -0.2711, 1.8478],
            [-1.3115, -0.4844, 1.6629],
            [-0.1616, -0.4298, 1.4142],
            [1.0680, -0.1730, 1.1111],
            [2.2057, 0.1805, 0.7654],
            [3.0634, 0.5225, 0.3902],
        ];
        let full_turn: Vec<[f64; 3]> = (0..9)
            .map(|i| {
                let t = TAU * i as f64 / 9.0;
                [t.cos(), 0.5 * t.sin(), t]
            })
            .collect();
        for rows in [&table_9_1[..], &TABLE_8_2[..], &full_turn[..]] {
            let poses: Vec<Pose> = rows.iter().map(|r| Pose::new(r[0], r[1], r[2])).collect();
            let s = BSplineMotion::periodic_interpolating(&poses).unwrap();
            for (i, p) in poses.iter().enumerate() {
                assert_same_displacement(&s.evaluate(i as f64), p, 1e-12);
            }
            let (dt, dr) = largest_steps(&s.sample(50 * poses.len()).unwrap());
            assert!(
                dt < 0.15 && dr < 0.1,
                "largest steps: translation {dt}, rotation {dr}"
            );
        }
    }

    #[test]
    fn open_interpolating_passes_through_the_poses_with_natural_ends() {
        let arc: Vec<[f64; 3]> = (0..7)
            .map(|i| {
                let t = 0.4 * i as f64;
                [2.0 * t.cos(), t.sin() + 0.3 * t, 0.8 * t]
            })
            .collect();
        for rows in [&TABLE_8_2[..9], &arc[..], &arc[..3], &TABLE_8_2[..4]] {
            let poses: Vec<Pose> = rows.iter().map(|r| Pose::new(r[0], r[1], r[2])).collect();
            let s = BSplineMotion::open_interpolating(&poses).unwrap();
            assert!(!s.is_closed());
            assert_eq!(s.domain(), (0.0, (poses.len() - 1) as f64));
            for (i, p) in poses.iter().enumerate() {
                assert_same_displacement(&s.evaluate(i as f64), p, 1e-12);
            }
            // Natural ends: Z(0) - 2 Z(h) + Z(2h) = O(h^3) when Z''(0) = 0.
            let h = 1e-3;
            let (lo, hi) = s.domain();
            for (a, step) in [(lo, h), (hi, -h)] {
                let d =
                    s.quaternion(a) - s.quaternion(a + step) * 2.0 + s.quaternion(a + 2.0 * step);
                let second = d.dot(&d).sqrt() / (h * h);
                assert!(second < 1e-2, "second derivative {second} at u = {a}");
            }
        }
        let two = [Pose::new(0.0, 0.0, 0.0), Pose::new(1.0, 0.0, 0.5)];
        assert!(BSplineMotion::open_interpolating(&two).is_err());
    }

    /// The slow oracle: chapter 5.2's spline through positions at their time parameters
    /// (a dense solve) at the parameters 0, 1, 2, ... is the same curve.
    #[test]
    fn open_interpolating_is_the_chapter_5_spline_at_uniform_parameters() {
        let poses: Vec<Pose> = TABLE_8_2[..11]
            .iter()
            .map(|r| Pose::new(r[0], r[1], r[2]))
            .collect();
        let ours = BSplineMotion::open_interpolating(&poses).unwrap();
        let parameters: Vec<f64> = (0..poses.len()).map(|i| i as f64).collect();
        let oracle = crate::manifold::task::InterpolatingSpline::new(&poses, &parameters).unwrap();
        for k in 0..=200 {
            let u = 10.0 * k as f64 / 200.0;
            let (a, b) = (ours.quaternion(u), oracle.quaternion(u));
            let d = a - b;
            assert!(d.dot(&d).sqrt() < 1e-10, "u = {u}: {a:?} vs {b:?}");
        }
    }

    /// Regression: the interpolation systems are solved in linear time, not by a dense
    /// factorization (a server accepts 20,000 poses).
    #[test]
    fn interpolating_many_poses_is_linear() {
        let poses: Vec<Pose> = (0..20_000)
            .map(|i| {
                let t = TAU * i as f64 / 20_000.0;
                Pose::new(3.0 * t.cos(), t.sin(), 0.5 * (2.0 * t).sin())
            })
            .collect();
        let started = std::time::Instant::now();
        for s in [
            BSplineMotion::periodic_interpolating(&poses).unwrap(),
            BSplineMotion::open_interpolating(&poses).unwrap(),
        ] {
            for i in [0, 1, 7_777, 19_998, 19_999] {
                assert_same_displacement(&s.evaluate(i as f64), &poses[i], 1e-9);
            }
        }
        assert!(started.elapsed().as_secs() < 20, "{:?}", started.elapsed());
    }

    #[test]
    fn bezier_spans_reproduce_the_spline() {
        let cubic = |b: &[PlanarQuaternion; 4], s: f64| {
            let w = [
                (1.0 - s).powi(3),
                3.0 * s * (1.0 - s).powi(2),
                3.0 * s * s * (1.0 - s),
                s.powi(3),
            ];
            b.iter()
                .zip(w)
                .fold(PlanarQuaternion::new(0.0, 0.0, 0.0, 0.0), |acc, (z, w)| {
                    acc + *z * w
                })
        };
        for s in [
            BSplineMotion::periodic(&table_8_2()).unwrap(),
            BSplineMotion::open(&table_8_2()[..9]).unwrap(),
        ] {
            let spans = s.bezier_spans();
            let (lo, hi) = s.domain();
            assert_eq!(spans.len(), (hi - lo) as usize);
            for ((a, b), points) in &spans {
                for f in [0.0, 0.3, 0.77, 1.0] {
                    let u = a + (b - a) * f;
                    let d = cubic(points, f) - s.quaternion(u);
                    assert!(d.dot(&d) < 1e-26, "u = {u}");
                }
            }
        }
    }

    #[test]
    fn rejects_bad_controls() {
        let p = Pose::new(0.0, 0.0, 0.0);
        assert!(BSplineMotion::periodic(&[p, p]).is_err());
        assert!(BSplineMotion::periodic(&[p, Pose::new(f64::INFINITY, 0.0, 0.0), p]).is_err());
        // Four consecutive controls turning by 3π in total.
        let turning: Vec<Pose> = (0..8)
            .map(|i| Pose::new(0.0, 0.0, i as f64 * PI * 0.99))
            .collect();
        assert!(matches!(
            BSplineMotion::open(&turning),
            Err(Error::Degenerate(_))
        ));
        assert!(BSplineMotion::periodic(&table_8_2())
            .unwrap()
            .sample(1)
            .is_err());
    }
}
