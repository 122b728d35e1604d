//! Least-squares identification of circle and line points (chapter 7.5).
//!
//! A body point `p` (moving frame) is at `V_i = R_i p + d_i` in pose `i` (eq. 7.6 with
//! `[H_i]` of eq. 7.1). Chapter 7.5 matches `V_i` against an equiform image of a sampled
//! constraint curve at every start shift `n` (eqs. 7.5–7.12). For a circle and a line the
//! shift and the parametrization drop out: the distance from `V_i` to the curve is known in
//! closed form, so the body point and the curve are fitted directly to
//!
//! - circle: `S(p, c, r) = Σ (|R_i p + d_i − c| − r)²`, minimized by Levenberg–Marquardt
//!   from seeds on a grid over the region and at the poles of pose pairs, each seed's circle
//!   started from the algebraic fit of its trajectory;
//! - line with unit normal `n = (cos γ, sin γ)`: `S(p, h; γ) = Σ (n · (R_i p + d_i) − h)²`,
//!   linear in `(p, h)` for fixed `γ` (`n · R_i p = (cos(γ − θ_i), sin(γ − θ_i)) · p`):
//!   solved on a grid of `γ` and refined by a golden-section search.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_complex::Complex64;

use super::{circle_or_arc, constraint_error, motion_scale, FixedCurve, PointConstraint};
use crate::error::{Error, Result};
use crate::kinematics::geom::{from_complex, to_complex, Point, Pose};
use crate::kinematics::motion::Motion;
use crate::limits::{resolves, MAX_COORDINATE};

/// Seeds per side of the region grid of [`best_circle_point`].
const SEEDS_PER_SIDE: usize = 5;
/// Normal angles tried over `[0, π)` by [`best_line_point`] before refining.
const LINE_ANGLES: usize = 720;
/// Normal angles of the line points of [`line_points`] differ by at least this (60°: two
/// lines at that angle meet at a point their noise moves by at most 1.15 times its size).
pub const LINE_SEPARATION: f64 = std::f64::consts::FRAC_PI_3;
/// A later line point of [`line_points`] is kept when its error is at most this many times
/// the best one's: the noise of a task varies along an elliptical trammel's centrode with
/// the distance from the frame origin that the noise on the angles is multiplied by.
const LINE_KEPT: f64 = 4.0;
/// ... or below this (over the motion size): numerically exact.
const LINE_FLOOR: f64 = 1e-6;
/// A best line point of a larger error (1% of the motion size, several times the 0.1–0.5%
/// noise of measured poses) is no slider, and no second one is searched.
const LINE_PLAUSIBLE: f64 = 0.01;

/// The body point whose trajectory best fits a circle, searched from seeds in the body
/// region `[x0, y0, x1, y1]` (the point found may lie outside it).
///
/// [`Error::InvalidOption`] for a region that is not finite with `x0 < x1`, `y0 < y1`;
/// [`Error::Degenerate`] when the moving-frame origin does not move (the DESIGN error is
/// then undefined) or no seed converges to a finite circle.
pub fn best_circle_point(motion: &Motion, region: [f64; 4]) -> Result<PointConstraint> {
    check_region(region)?;
    check_scale(motion)?;
    let poses = motion.poses();
    let mut seeds: Vec<Point> = Vec::new();
    for iy in 0..SEEDS_PER_SIDE {
        for ix in 0..SEEDS_PER_SIDE {
            seeds.push(grid_point(region, SEEDS_PER_SIDE, ix, iy));
        }
    }
    let n = poses.len();
    for j in [1, n / 4, n / 2, 3 * n / 4] {
        if let Some(p) = (j > 0 && j < n)
            .then(|| pole(&poses[0], &poses[j]))
            .flatten()
        {
            seeds.push(p);
        }
    }
    let mut best: Option<(f64, SVector<f64, 5>)> = None;
    for seed in seeds {
        let Some((c, r)) = algebraic_circle(&motion.trajectory(seed)) else {
            continue;
        };
        let x0 = SVector::<f64, 5>::new(seed.x, seed.y, c.x, c.y, r);
        let (x, cost) = levenberg_marquardt(x0, |x| circle_residuals(poses, x));
        if x.iter().all(|v| v.is_finite()) && best.is_none_or(|(b, _)| cost < b) {
            best = Some((cost, x));
        }
    }
    let (_, x) = best.ok_or_else(|| {
        Error::Degenerate("no body point's trajectory could be fitted with a circle".into())
    })?;
    Ok(circle_or_arc(
        motion,
        Point::new(x[0], x[1]),
        Point::new(x[2], x[3]),
        x[4].abs(),
    ))
}

/// The body point whose trajectory best fits a straight line: the global least-squares
/// minimum of `S(p, h; γ)` over `(p, h)` for each normal angle `γ`, searched over `γ`.
///
/// [`Error::Degenerate`] when the moving-frame origin does not move.
pub fn best_line_point(motion: &Motion) -> Result<PointConstraint> {
    line_points(motion, 1)?
        .into_iter()
        .next()
        .ok_or_else(|| Error::Degenerate("no line fits any body point's trajectory".into()))
}

/// Up to `count` line points of separated directions, best first: the least-squares minimum
/// of `S(p, h; γ)` over `(p, h)` (eqs. 7.5–7.11 for a line), minimized over normal angles
/// `γ` at least [`LINE_SEPARATION`] from every one already taken, each refined by a
/// golden-section search about its best sampled angle.
///
/// Two body points on lines of different directions make the motion an elliptical
/// trammel's (chapter 7.6, Figure 7.9: two line constraints, two sliders), and then every
/// point of its moving centrode traces a line through the fixed centre, in every direction.
/// Under noise the best line is one of these, picked by the noise; the next ones, far
/// enough from it for the lines to meet at a well-defined centre, are as good. Later points
/// are searched only when the best one is a line point to within `LINE_PLAUSIBLE` (1%), and
/// kept only when their error is at most `LINE_KEPT` (4) times the best one's (or below
/// `LINE_FLOOR`): elsewhere the best point of another direction is no line point at all.
///
/// [`Error::Degenerate`] when the moving-frame origin does not move.
pub fn line_points(motion: &Motion, count: usize) -> Result<Vec<PointConstraint>> {
    check_scale(motion)?;
    let poses = motion.poses();
    let step = std::f64::consts::PI / LINE_ANGLES as f64;
    let cost = |g: f64| line_fit(poses, g).1;
    let costs: Vec<f64> = (0..LINE_ANGLES).map(|k| cost(k as f64 * step)).collect();
    // Angular distance between normals, modulo π (a normal and its opposite are one line).
    let apart = |a: usize, b: usize| {
        let d = a.abs_diff(b);
        d.min(LINE_ANGLES - d) as f64 * step
    };
    let mut taken: Vec<usize> = Vec::new();
    let mut out: Vec<PointConstraint> = Vec::new();
    while out.len() < count {
        let mut pick: Option<usize> = None;
        for (k, c) in costs.iter().enumerate() {
            let free = taken
                .iter()
                .all(|&t| apart(k, t) >= LINE_SEPARATION - 0.5 * step);
            if free && c.is_finite() && pick.is_none_or(|p| *c < costs[p]) {
                pick = Some(k);
            }
        }
        let Some(k) = pick else {
            break;
        };
        taken.push(k);
        let g0 = k as f64 * step;
        let gamma = golden_section(cost, g0 - step, g0 + step);
        let (x, _) = line_fit(poses, gamma);
        let found = line_constraint(motion, Point::new(x[0], x[1]), gamma, x[2]);
        if let Some(best) = out.first() {
            if best.error.is_nan() || best.error > LINE_PLAUSIBLE {
                break;
            }
            let bound = (LINE_KEPT * best.error).max(LINE_FLOOR);
            if found.error.is_nan() || found.error > bound {
                break;
            }
        }
        out.push(found);
    }
    Ok(out)
}

/// The line constraint of body point `p` on the line `n · q = h`, `n = (cos γ, sin γ)`:
/// the line given by its point nearest the trajectory's centroid.
pub(crate) fn line_constraint(motion: &Motion, p: Point, gamma: f64, h: f64) -> PointConstraint {
    let normal = Point::new(gamma.cos(), gamma.sin());
    let path = motion.trajectory(p);
    let centroid = path.iter().fold(Point::origin(), |s, q| s + q.coords) / path.len() as f64;
    let off = normal.coords.dot(&centroid.coords) - h;
    let point = centroid - normal.coords * off;
    let mut direction = [-normal.y, normal.x];
    if direction[0] < 0.0 || (direction[0] == 0.0 && direction[1] < 0.0) {
        direction = [-direction[0], -direction[1]];
    }
    let mut constraint = PointConstraint {
        family: "line",
        body_point: [p.x, p.y],
        fixed: FixedCurve::Line {
            point: [point.x, point.y],
            direction,
        },
        error: 0.0,
        undetermined: false,
    };
    constraint.error = constraint_error(motion, &constraint);
    constraint
}

/// The circle point found by Levenberg–Marquardt from the body point `seed` (its
/// trajectory's algebraic circle as the start), a [`circle_or_arc`] constraint.
///
/// [`Error::Degenerate`] when the origin does not move or the fit does not converge.
pub fn circle_point_from(motion: &Motion, seed: Point) -> Result<PointConstraint> {
    check_scale(motion)?;
    let fail = || Error::Degenerate(format!("no circle fits the trajectory of {seed:?}"));
    let (c, r) = algebraic_circle(&motion.trajectory(seed)).ok_or_else(fail)?;
    let x0 = SVector::<f64, 5>::new(seed.x, seed.y, c.x, c.y, r);
    let (x, _) = levenberg_marquardt(x0, |x| circle_residuals(motion.poses(), x));
    if !x.iter().all(|v| v.is_finite()) {
        return Err(fail());
    }
    Ok(circle_or_arc(
        motion,
        Point::new(x[0], x[1]),
        Point::new(x[2], x[3]),
        x[4].abs(),
    ))
}

/// The line point found by Levenberg–Marquardt on `Σ (n(γ) · (R_i p + d_i) − h)²` from the
/// body point `seed`, the line started along its trajectory's principal direction.
///
/// [`Error::Degenerate`] when the origin does not move or the fit does not converge.
pub fn line_point_from(motion: &Motion, seed: Point) -> Result<PointConstraint> {
    check_scale(motion)?;
    let path = motion.trajectory(seed);
    let m = path.len() as f64;
    let mean = path.iter().fold(Point::origin(), |s, q| s + q.coords) / m;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for q in &path {
        let v = q - mean;
        (sxx, sxy, syy) = (sxx + v.x * v.x, sxy + v.x * v.y, syy + v.y * v.y);
    }
    // The normal is the minor principal axis.
    let gamma0 = 0.5 * (2.0 * sxy).atan2(sxx - syy) + std::f64::consts::FRAC_PI_2;
    let h0 = gamma0.cos() * mean.x + gamma0.sin() * mean.y;
    let residuals = |x: &SVector<f64, 4>| -> (Vec<f64>, Vec<SVector<f64, 4>>) {
        let (p, gamma, h) = (Point::new(x[0], x[1]), x[2], x[3]);
        let (n, t) = (
            nalgebra::Vector2::new(gamma.cos(), gamma.sin()),
            nalgebra::Vector2::new(-gamma.sin(), gamma.cos()),
        );
        motion
            .poses()
            .iter()
            .map(|pose| {
                let q = pose.apply(p);
                let a = Complex64::from_polar(1.0, gamma - pose.theta);
                (
                    n.dot(&q.coords) - h,
                    SVector::<f64, 4>::new(a.re, a.im, t.dot(&q.coords), -1.0),
                )
            })
            .unzip()
    };
    let x0 = SVector::<f64, 4>::new(seed.x, seed.y, gamma0, h0);
    let (x, _) = levenberg_marquardt(x0, residuals);
    if !x.iter().all(|v| v.is_finite()) {
        return Err(Error::Degenerate(format!(
            "no line fits the trajectory of {seed:?}"
        )));
    }
    Ok(line_constraint(motion, Point::new(x[0], x[1]), x[2], x[3]))
}

/// Checks a body region `[x0, y0, x1, y1]`.
pub(crate) fn check_region(region: [f64; 4]) -> Result<()> {
    let [x0, y0, x1, y1] = region;
    if region.iter().all(|v| v.abs() <= MAX_COORDINATE) && x0 < x1 && y0 < y1 {
        Ok(())
    } else {
        Err(Error::InvalidOption(format!(
            "a region is [x0, y0, x1, y1] with x0 < x1 and y0 < y1, each at most \
             {MAX_COORDINATE:e} in magnitude, got {region:?}"
        )))
    }
}

/// Grid point `(ix, iy)` of `n × n` points spanning `region` corner to corner.
pub(crate) fn grid_point(region: [f64; 4], n: usize, ix: usize, iy: usize) -> Point {
    let t = |i: usize| {
        if n > 1 {
            i as f64 / (n - 1) as f64
        } else {
            0.5
        }
    };
    Point::new(
        region[0] + (region[2] - region[0]) * t(ix),
        region[1] + (region[3] - region[1]) * t(iy),
    )
}

/// Checks that the moving-frame origin moves (the DESIGN error's normalization).
pub(crate) fn check_scale(motion: &Motion) -> Result<()> {
    let scale = motion_scale(motion);
    let magnitude = motion
        .poses()
        .iter()
        .fold(0.0, |m: f64, p| m.max(p.x.abs()).max(p.y.abs()));
    if scale.is_finite() && resolves(scale, magnitude) {
        Ok(())
    } else {
        Err(Error::Degenerate(format!(
            "the moving-frame origin moves only {scale:e} (coordinates up to {magnitude:e}), \
             so constraint errors (divided by its RMS radius) are undefined: if the body only \
             rotates, a revolute joint at the frame origin is the whole mechanism; else place \
             the frame origin at a moving body point"
        )))
    }
}

/// The body point that is at the same place in both poses (their pole), if they turn:
/// `e0 p + d0 = e1 p + d1` in complex numbers.
fn pole(a: &Pose, b: &Pose) -> Option<Point> {
    let de = Complex64::from_polar(1.0, a.theta) - Complex64::from_polar(1.0, b.theta);
    if de.norm() < 1e-6 {
        return None;
    }
    let dd = Complex64::new(b.x - a.x, b.y - a.y);
    Some(from_complex(dd / de)).filter(|p| p.x.is_finite() && p.y.is_finite())
}

/// The algebraic (Kåsa) circle through `points`: `|q|² + D x + E y + F = 0` in the least
/// squares sense, about the points' centroid for conditioning. `None` for collinear points.
fn algebraic_circle(points: &[Point]) -> Option<(Point, f64)> {
    let m = points.len() as f64;
    let mean = points.iter().fold(Point::origin(), |s, q| s + q.coords) / m;
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for q in points {
        let v = q - mean;
        let row = Vector3::new(v.x, v.y, 1.0);
        a += row * row.transpose();
        b -= row * v.norm_squared();
    }
    let x = a.try_inverse()? * b;
    let c = Point::new(-x[0] / 2.0, -x[1] / 2.0);
    let r2 = c.coords.norm_squared() - x[2];
    (r2 > 0.0 && r2.is_finite()).then(|| (mean + c.coords, r2.sqrt()))
}

/// Residuals `|R_i p + d_i − c| − r` and their gradients in `(px, py, cx, cy, r)`.
fn circle_residuals(poses: &[Pose], x: &SVector<f64, 5>) -> (Vec<f64>, Vec<SVector<f64, 5>>) {
    let (p, c) = (Point::new(x[0], x[1]), Point::new(x[2], x[3]));
    poses
        .iter()
        .map(|pose| {
            let v = pose.apply(p) - c;
            let rho = v.norm();
            let u = if rho > 0.0 { v / rho } else { v * 0.0 };
            let (s, co) = pose.theta.sin_cos();
            let gradient =
                SVector::<f64, 5>::new(u.x * co + u.y * s, -u.x * s + u.y * co, -u.x, -u.y, -1.0);
            (rho - x[4], gradient)
        })
        .unzip()
}

/// Minimizes `Σ f_i(x)²` from `x0` (`f` gives residuals and their gradients); returns the
/// minimizer and the sum of squares.
pub(crate) fn levenberg_marquardt<const N: usize>(
    x0: SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>) -> (Vec<f64>, Vec<SVector<f64, N>>),
) -> (SVector<f64, N>, f64) {
    minimize(x0, |x, _| f(x), false)
}

/// [`levenberg_marquardt`] for residuals whose gradients cost many times the residuals:
/// `f(x, false)` gives the residuals alone, `f(x, true)` with their gradients, asked for only
/// where a step is taken (a trial step that fails costs the residuals alone).
pub(crate) fn levenberg_marquardt_lazy<const N: usize>(
    x0: SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>, bool) -> (Vec<f64>, Vec<SVector<f64, N>>),
) -> (SVector<f64, N>, f64) {
    minimize(x0, f, true)
}

/// Levenberg–Marquardt from `x0`; with `lazy`, a trial step's gradients are asked of `f`
/// only once it is taken.
fn minimize<const N: usize>(
    x0: SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>, bool) -> (Vec<f64>, Vec<SVector<f64, N>>),
    lazy: bool,
) -> (SVector<f64, N>, f64) {
    let sum_sq = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let (mut x, (mut res, mut jac)) = (x0, f(&x0, true));
    let mut cost = sum_sq(&res);
    let mut lambda = 1e-3;
    for _ in 0..300 {
        if cost <= 1e-30 || lambda > 1e12 {
            break;
        }
        let Some(step) = damped_step(&res, &jac, lambda) else {
            lambda *= 10.0;
            continue;
        };
        let trial = x + step;
        let (r2, j2) = f(&trial, !lazy);
        let c2 = sum_sq(&r2);
        if c2.is_finite() && c2 < cost {
            // Relative to the solution, so that a task at any length scale converges alike.
            let small = step.norm() <= 1e-13 * x.norm();
            (x, (res, jac)) = (trial, if lazy { f(&trial, true) } else { (r2, j2) });
            cost = sum_sq(&res);
            lambda = (lambda / 3.0).max(1e-12);
            if small {
                break;
            }
        } else {
            lambda *= 4.0;
        }
    }
    (x, cost)
}

/// The Levenberg–Marquardt step `−(JᵀJ + λ diag(JᵀJ))⁻¹ Jᵀr`; `None` when the damped
/// normal matrix is not positive definite.
fn damped_step<const N: usize>(
    res: &[f64],
    jac: &[SVector<f64, N>],
    lambda: f64,
) -> Option<SVector<f64, N>> {
    let mut h = SMatrix::<f64, N, N>::zeros();
    let mut g = SVector::<f64, N>::zeros();
    for (r, j) in res.iter().zip(jac) {
        h += j * j.transpose();
        g += j * *r;
    }
    let mut damped = h;
    for k in 0..N {
        damped[(k, k)] += lambda * h[(k, k)].max(1e-12);
    }
    damped.cholesky().map(|c| c.solve(&-g))
}

/// The least-squares `(px, py, h)` for the line normal angle `gamma`, and its sum of squares.
fn line_fit(poses: &[Pose], gamma: f64) -> (Vector3<f64>, f64) {
    let n = to_complex(Point::new(gamma.cos(), gamma.sin()));
    let rows: Vec<(Vector3<f64>, f64)> = poses
        .iter()
        .map(|pose| {
            let a = Complex64::from_polar(1.0, gamma - pose.theta);
            let b = -(n.re * pose.x + n.im * pose.y);
            (Vector3::new(a.re, a.im, -1.0), b)
        })
        .collect();
    linear_least_squares(&rows)
}

/// The least-squares solution of the rows `a·x = b`, and its sum of squares. Minimum-norm
/// where the rows do not determine `x` (a point a pure translation does not see).
pub(crate) fn linear_least_squares(rows: &[(Vector3<f64>, f64)]) -> (Vector3<f64>, f64) {
    let (mut m, mut v) = (Matrix3::zeros(), Vector3::zeros());
    for (a, b) in rows {
        m += a * a.transpose();
        v += a * *b;
    }
    let x = nalgebra::SVD::try_new(
        m,
        true,
        true,
        crate::numeric::SVD_EPSILON,
        crate::numeric::DECOMPOSITION_SWEEPS,
    )
    .and_then(|svd| {
        let tol = 1e-12 * svd.singular_values.max();
        svd.solve(&v, tol).ok()
    })
    .unwrap_or_else(Vector3::zeros);
    let cost = rows.iter().map(|(a, b)| (a.dot(&x) - b).powi(2)).sum();
    (x, cost)
}

/// A minimizer of `f` on `[a, b]` by golden-section search.
pub(crate) fn golden_section(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let k = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - k * (b - a), a + k * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - k * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + k * (b - a);
            fd = f(d);
        }
    }
    (a + b) / 2.0
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
        (a[0] - b[0]).hypot(a[1] - b[1]) < tol
    }

    #[test]
    fn crank_rocker_circle_point_is_a_joint() {
        let (_, motion) = crank_rocker();
        let found = best_circle_point(&motion, [-1.0, -2.0, 6.0, 2.0]).unwrap();
        let FixedCurve::Circle { center, radius } = found.fixed else {
            panic!("not a circle: {found:?}")
        };
        let at_a = close(found.body_point, [0.0, 0.0], 1e-6)
            && close(center, [0.0, 0.0], 1e-6)
            && (radius - 2.4).abs() < 1e-6;
        let at_b = close(found.body_point, [5.0, 0.0], 1e-6)
            && close(center, [3.8, 0.0], 1e-6)
            && (radius - 4.6).abs() < 1e-6;
        assert!(at_a || at_b, "{found:?}");
        assert!(found.error < 1e-6, "{found:?}");
        assert_eq!(found.error, constraint_error(&motion, &found));
    }

    #[test]
    fn slider_crank_line_point_is_the_slider() {
        let motion = slider_crank(100);
        let found = best_line_point(&motion).unwrap();
        let FixedCurve::Line { point, direction } = found.fixed else {
            panic!("not a line: {found:?}")
        };
        assert!(close(found.body_point, [3.0, 0.0], 1e-6), "{found:?}");
        assert!(point[1].abs() < 1e-6 && close(direction, [1.0, 0.0], 1e-6));
        assert!(found.error < 1e-6, "{found:?}");
        // Its crank pin is a circle point.
        let circle = best_circle_point(&motion, [-1.0, -1.0, 1.0, 1.0]).unwrap();
        assert!(close(circle.body_point, [0.0, 0.0], 1e-6) && circle.error < 1e-6);
    }

    #[test]
    fn a_trammel_has_two_separated_line_points_and_a_slider_crank_one() {
        // Sliders on the x- and y-axes, |A B| = 2, the frame at the midpoint of A B (x-axis
        // toward B): every point of the unit circle about the frame origin traces a line
        // through the fixed origin.
        let poses = (0..80)
            .map(|i| {
                let psi = std::f64::consts::TAU * i as f64 / 80.0;
                Pose::new(psi.cos(), psi.sin(), std::f64::consts::PI - psi)
            })
            .collect();
        let motion = Motion::new(poses, true).unwrap();
        let found = line_points(&motion, 2).unwrap();
        assert_eq!(found.len(), 2, "{found:?}");
        let normal = |c: &PointConstraint| match c.fixed {
            FixedCurve::Line { point, direction } => {
                // Through the centre, from a body point on the moving centrode.
                assert!(
                    (point[0] * direction[1] - point[1] * direction[0]).abs() < 1e-6,
                    "{c:?}"
                );
                direction
            }
            _ => panic!("not a line: {c:?}"),
        };
        for c in &found {
            assert!(
                (c.body_point[0].hypot(c.body_point[1]) - 1.0).abs() < 1e-6,
                "{c:?}"
            );
            assert!(c.error < 1e-9, "{c:?}");
        }
        let (u, v) = (normal(&found[0]), normal(&found[1]));
        let sin = (u[0] * v[1] - u[1] * v[0]).abs();
        // At least the separation, less a sampling step either way.
        assert!(sin >= (LINE_SEPARATION - 0.01).sin(), "{u:?} {v:?}");
        // A slider-crank has one slider: the best point of any other direction is no line.
        let one = line_points(&slider_crank(100), 2).unwrap();
        assert_eq!(one.len(), 1, "{one:?}");
        assert_eq!(one[0], best_line_point(&slider_crank(100)).unwrap());
    }

    /// A tiny deterministic generator (xorshift64*) in `[0, 1)`.
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn recovers_circle_points_of_constructed_motions() {
        let mut state = 0x9E37_79B9_7F4A_7C15;
        for case in 0..8 {
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * uniform(&mut state);
            let p = Point::new(u(-2.0, 2.0), u(-2.0, 2.0));
            let c = Point::new(u(-3.0, 3.0), u(-3.0, 3.0));
            let r = u(0.5, 3.0);
            let (sweep, start) = (u(1.5, 6.0), u(0.0, 6.0));
            let (turn, wobble, phase) = (u(-1.5, 1.5), u(0.2, 0.8), u(0.0, 6.0));
            let poses = (0..60)
                .map(|i| {
                    let psi = start + sweep * i as f64 / 59.0;
                    let theta = turn * psi + wobble * (2.0 * psi + phase).sin();
                    let q = c + nalgebra::Vector2::new(psi.cos(), psi.sin()) * r;
                    let rp = Pose::new(0.0, 0.0, theta).apply(p);
                    Pose::new(q.x - rp.x, q.y - rp.y, theta)
                })
                .collect();
            let motion = Motion::new(poses, false).unwrap();
            let region = [p.x - 1.5, p.y - 1.5, p.x + 1.5, p.y + 1.5];
            let found = best_circle_point(&motion, region).unwrap();
            // The point sweeps less than a turn: an arc from `start` over `sweep`.
            let FixedCurve::Arc {
                center,
                radius,
                angles,
            } = found.fixed
            else {
                panic!("case {case}: not an arc: {found:?}")
            };
            let wrapped = (angles[0] - start).rem_euclid(std::f64::consts::TAU);
            assert!(
                (angles[1] - angles[0] - sweep).abs() < 1e-6
                    && wrapped.min(std::f64::consts::TAU - wrapped) < 1e-6,
                "case {case}: {angles:?}, expected from {start} over {sweep}"
            );
            assert!(
                close(found.body_point, [p.x, p.y], 1e-6)
                    && close(center, [c.x, c.y], 1e-6)
                    && (radius - r).abs() < 1e-6
                    && found.error < 1e-8,
                "case {case}: {found:?}, expected p {p:?} c {c:?} r {r}"
            );
        }
    }

    #[test]
    fn error_grows_with_perturbation() {
        let (_, motion) = crank_rocker();
        let exact = PointConstraint {
            family: "circle",
            body_point: [5.0, 0.0],
            fixed: FixedCurve::Circle {
                center: [3.8, 0.0],
                radius: 4.6,
            },
            error: 0.0,
            undetermined: false,
        };
        let mut last = constraint_error(&motion, &exact);
        assert!(last < 1e-12);
        for eps in [1e-3, 1e-2, 1e-1, 0.5] {
            let moved = PointConstraint {
                body_point: [5.0 + eps, -eps],
                ..exact.clone()
            };
            let grown = PointConstraint {
                fixed: FixedCurve::Circle {
                    center: [3.8, 0.0],
                    radius: 4.6 + eps,
                },
                ..exact
            };
            // A wrong radius is off by eps at every pose: error eps / scale exactly.
            let e = constraint_error(&motion, &grown);
            assert!((e - eps / 2.4).abs() < 1e-9, "{e}");
            let e = constraint_error(&motion, &moved);
            assert!(e > last, "eps {eps}: {e} <= {last}");
            last = e;
        }
        let line = best_line_point(&slider_crank(50)).unwrap();
        let tilted = PointConstraint {
            fixed: FixedCurve::Line {
                point: [0.0, 0.0],
                direction: [1.0, 0.05],
            },
            ..line
        };
        assert!(constraint_error(&slider_crank(50), &tilted) > 1e-3);
    }

    #[test]
    fn rejects_bad_input() {
        let (_, motion) = crank_rocker();
        assert!(matches!(
            best_circle_point(&motion, [1.0, 0.0, 0.0, 1.0]),
            Err(Error::InvalidOption(_))
        ));
        assert!(best_circle_point(&motion, [0.0, 0.0, f64::NAN, 1.0]).is_err());
        let still_origin = rotation_about(Point::origin(), (0..10).map(|i| 0.2 * i as f64));
        let motion = Motion::new(still_origin, false).unwrap();
        assert!(matches!(
            best_line_point(&motion),
            Err(Error::Degenerate(_))
        ));
    }
}
