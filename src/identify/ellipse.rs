//! Ellipse points (chapter 7.5 with the ellipse as the constraint curve): the distance from
//! a point to an ellipse, and the body points whose trajectories best fit an ellipse.
//!
//! A body point `p` is at `V_i = R_i p + d_i` in pose `i` (eq. 7.6). Chapter 7.5 matches
//! `V_i` against a sampled constraint curve shifted by `n` points (eqs. 7.5–7.12); for an
//! ellipse the nearest ellipse point replaces the shifted sample `G_{i+n}`, so eq. 7.10
//! becomes `S(p, c, a, b, angle) = Σ d(V_i, ellipse)²`, with `d` the exact distance
//! [`distance`]. It is minimized by Levenberg–Marquardt from seed body points, each seed's
//! ellipse started from a direct least-squares fit of its trajectory (Halír–Flusser).
//!
//! The ellipse is parametrized by its centre and the symmetric shape matrix
//! `A = R(angle) diag(a, b) R(angle)ᵀ` (the ellipse is `{c + A u : |u| = 1}`): smooth
//! through `a = b` (a circle, where the angle is undefined) and through `b = 0` (a segment,
//! the trajectory of a straight-line point), and all its entries are lengths.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Schur, Vector3};
use rayon::prelude::*;

use super::least_squares::{check_region, check_scale, grid_point};
use super::{constraint_error, motion_scale, FixedCurve, PointConstraint};
use crate::error::{Error, Result};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::Motion;

/// Seeds per side of the region grid of [`best_ellipse_point`].
const SEEDS_PER_SIDE: usize = 5;
/// Two minima are the same when their body points are closer than this times the motion
/// scale.
const SAME_POINT: f64 = 1e-5;
/// Levenberg–Marquardt iterations per seed.
const MAX_ITERATIONS: usize = 200;

/// The unknowns: body point `(px, py)`, centre `(cx, cy)`, shape matrix `(a11, a12, a22)`.
type Unknowns = SVector<f64, 7>;

/// Body points whose trajectories best fit an ellipse: Levenberg–Marquardt on
/// `S(p, c, a, b, angle) = Σ d(R_i p + d_i, ellipse)²` (eqs. 7.5, 7.6, 7.10) from each seed
/// body point, the ellipse started from a direct (algebraic) ellipse fit of the seed's
/// trajectory.
///
/// Returns the distinct local minima (body points farther apart than a small tolerance
/// scaled by [`motion_scale`]), best first. Each is a `"ellipse"` constraint with semi-axes
/// `[a, b]`, `a >= b`, and the angle of the `a` axis in `(-π/2, π/2]`; its error is
/// [`constraint_error`]. A straight-line point comes out as an ellipse with `b ≈ 0`, a
/// circle point with `a ≈ b`.
///
/// [`Error::InvalidOption`] for no seeds; [`Error::Degenerate`] when the moving-frame origin
/// does not move (the error is then undefined) or no seed converges to a finite ellipse.
pub fn ellipse_points(motion: &Motion, seeds: &[Point]) -> Result<Vec<PointConstraint>> {
    if seeds.is_empty() {
        return Err(Error::InvalidOption(
            "ellipse point identification needs at least one seed body point".into(),
        ));
    }
    check_scale(motion)?;
    let scale = motion_scale(motion);
    let poses = motion.poses();
    // Seeds in parallel, collected in seed order.
    let mut found: Vec<PointConstraint> = seeds
        .par_iter()
        .filter(|s| s.x.is_finite() && s.y.is_finite())
        .filter_map(|seed| {
            let path = motion.trajectory(*seed);
            let (center, axes, angle) =
                algebraic_ellipse(&path).or_else(|| principal_axes(&path))?;
            let m = shape_matrix(axes, angle);
            let x0 = Unknowns::from([seed.x, seed.y, center.x, center.y, m[0], m[1], m[2]]);
            let x = minimize(x0, |x| signed_distances(poses, x), scale)?;
            let constraint = to_constraint(motion, &x);
            constraint.error.is_finite().then_some(constraint)
        })
        .collect();
    found.sort_by(|a, b| a.error.total_cmp(&b.error));
    let mut distinct: Vec<PointConstraint> = Vec::new();
    for c in found {
        let apart = |k: &PointConstraint| {
            (k.body_point[0] - c.body_point[0]).hypot(k.body_point[1] - c.body_point[1])
                > SAME_POINT * scale
        };
        if distinct.iter().all(apart) {
            distinct.push(c);
        }
    }
    if distinct.is_empty() {
        return Err(Error::Degenerate(
            "no body point's trajectory could be fitted with an ellipse".into(),
        ));
    }
    Ok(distinct)
}

/// The body point whose trajectory best fits an ellipse: the best of [`ellipse_points`]
/// seeded from a grid over the body region `[x0, y0, x1, y1]` plus `extra_seeds` (the point
/// found may lie outside the region).
///
/// [`Error::InvalidOption`] for a region that is not finite with `x0 < x1`, `y0 < y1`;
/// otherwise the errors of [`ellipse_points`].
pub fn best_ellipse_point(
    motion: &Motion,
    region: [f64; 4],
    extra_seeds: &[Point],
) -> Result<PointConstraint> {
    check_region(region)?;
    let mut seeds: Vec<Point> = Vec::new();
    for iy in 0..SEEDS_PER_SIDE {
        for ix in 0..SEEDS_PER_SIDE {
            seeds.push(grid_point(region, SEEDS_PER_SIDE, ix, iy));
        }
    }
    seeds.extend_from_slice(extra_seeds);
    ellipse_points(motion, &seeds)?
        .into_iter()
        .next()
        .ok_or_else(|| Error::Degenerate("no ellipse point found".into()))
}

/// The constraint of the unknowns `x`, normalized (`a >= b`, angle in `(-π/2, π/2]`), with
/// its error.
fn to_constraint(motion: &Motion, x: &Unknowns) -> PointConstraint {
    let (axes, angle) = axes_of([x[4], x[5], x[6]]);
    ellipse_constraint(motion, Point::new(x[0], x[1]), [x[2], x[3]], axes, angle)
}

/// The ellipse constraint of body point `p` on the ellipse of centre `center`, semi-axes
/// `axes` (either order) and first axis at `angle`, normalized, with its error.
pub(crate) fn ellipse_constraint(
    motion: &Motion,
    p: Point,
    center: [f64; 2],
    axes: [f64; 2],
    angle: f64,
) -> PointConstraint {
    let (semi_axes, angle) = normalized(axes, angle);
    let mut constraint = PointConstraint {
        family: "ellipse",
        body_point: [p.x, p.y],
        fixed: FixedCurve::Ellipse {
            center,
            semi_axes,
            angle,
        },
        error: 0.0,
        undetermined: false,
    };
    constraint.error = constraint_error(motion, &constraint);
    constraint
}

/// Semi-axes `[a, b]` sorted `a >= b`, the angle of the `a` axis wrapped to `(-π/2, π/2]`.
fn normalized(axes: [f64; 2], angle: f64) -> ([f64; 2], f64) {
    let (a, b) = (axes[0].abs(), axes[1].abs());
    let (axes, angle) = if a >= b {
        ([a, b], angle)
    } else {
        ([b, a], angle + FRAC_PI_2)
    };
    let mut wrapped = angle.rem_euclid(PI);
    if wrapped > FRAC_PI_2 {
        wrapped -= PI;
    }
    (axes, wrapped)
}

/// The shape matrix `R diag(a, b) Rᵀ` as `[a11, a12, a22]`.
fn shape_matrix(axes: [f64; 2], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    let [a, b] = axes;
    [
        a * c * c + b * s * s,
        (a - b) * c * s,
        a * s * s + b * c * c,
    ]
}

/// The semi-axes (absolute eigenvalues, first of the larger eigenvalue) and the angle of the
/// first one's eigenvector, of the shape matrix `[a11, a12, a22]`.
fn axes_of(m: [f64; 3]) -> ([f64; 2], f64) {
    let mean = 0.5 * (m[0] + m[2]);
    let half = (0.5 * (m[0] - m[2])).hypot(m[1]);
    let angle = 0.5 * (2.0 * m[1]).atan2(m[0] - m[2]);
    ([(mean + half).abs(), (mean - half).abs()], angle)
}

/// The signed distances (negative inside) from each `R_i p + d_i` to the ellipse of `x`;
/// `None` if one is not finite.
fn signed_distances(poses: &[Pose], x: &Unknowns) -> Option<Vec<f64>> {
    let p = Point::new(x[0], x[1]);
    let center = [x[2], x[3]];
    let ([a, b], angle) = axes_of([x[4], x[5], x[6]]);
    let (s, c) = angle.sin_cos();
    poses
        .iter()
        .map(|pose| {
            let q = pose.apply(p);
            let d = distance(q, center, [a, b], angle);
            let (dx, dy) = (q.x - center[0], q.y - center[1]);
            let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
            let inside = (u * b).powi(2) + (v * a).powi(2) < (a * b).powi(2);
            let r = if inside { -d } else { d };
            r.is_finite().then_some(r)
        })
        .collect()
}

/// Minimizes `Σ r_i(x)²` by Levenberg–Marquardt from `x0`, the Jacobian by forward
/// differences with steps scaled by `scale` (every unknown is a length). Evaluates the
/// Jacobian only at accepted steps. `None` if a residual or the result is not finite.
fn minimize(
    x0: Unknowns,
    residuals: impl Fn(&Unknowns) -> Option<Vec<f64>>,
    scale: f64,
) -> Option<Unknowns> {
    let sum_sq = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut x = x0;
    let mut res = residuals(&x)?;
    let mut cost = sum_sq(&res);
    // RMS residual 1e-14 of the motion size: as exact as the distances are.
    let negligible = (1e-14 * scale).powi(2) * res.len() as f64;
    let mut lambda = 1e-3;
    let mut fresh = true;
    let (mut h, mut g) = (SMatrix::<f64, 7, 7>::zeros(), Unknowns::zeros());
    for _ in 0..MAX_ITERATIONS {
        if cost <= negligible || lambda > 1e10 {
            break;
        }
        if fresh {
            (h, g) = (SMatrix::zeros(), Unknowns::zeros());
            for (r, j) in res.iter().zip(gradients(&x, &res, &residuals, scale)?) {
                h += j * j.transpose();
                g += j * *r;
            }
            fresh = false;
        }
        let mut damped = h;
        for k in 0..7 {
            damped[(k, k)] += lambda * h[(k, k)].max(1e-12 * scale * scale);
        }
        let Some(step) = damped.cholesky().map(|c| c.solve(&-g)) else {
            lambda *= 10.0;
            continue;
        };
        let trial = x + step;
        match residuals(&trial) {
            Some(r2) if sum_sq(&r2) < cost => {
                let small = step.norm() <= 1e-14 * (scale + x.norm());
                cost = sum_sq(&r2);
                (x, res, fresh) = (trial, r2, true);
                lambda = (lambda / 3.0).max(1e-9);
                if small {
                    break;
                }
            }
            _ => lambda *= 4.0,
        }
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The forward-difference gradients of `residuals` at `x` (residuals `r0` there), one per
/// residual.
fn gradients(
    x: &Unknowns,
    r0: &[f64],
    residuals: &impl Fn(&Unknowns) -> Option<Vec<f64>>,
    scale: f64,
) -> Option<Vec<Unknowns>> {
    let mut jac = vec![Unknowns::zeros(); r0.len()];
    for k in 0..7 {
        let step = f64::EPSILON.sqrt() * (scale + x[k].abs());
        let mut moved = *x;
        moved[k] += step;
        let step = moved[k] - x[k];
        let r = residuals(&moved)?;
        for (row, (a, b)) in jac.iter_mut().zip(r.iter().zip(r0)) {
            row[k] = (a - b) / step;
        }
    }
    Some(jac)
}

/// The direct least-squares ellipse through `points` (Fitzgibbon–Pilu–Fisher in Halír and
/// Flusser's numerically stable form), in coordinates centred at the centroid and scaled to
/// unit RMS radius: centre, semi-axes and the angle of the first axis. `None` when the best
/// conic is not a real ellipse (e.g. collinear points).
pub(crate) fn algebraic_ellipse(points: &[Point]) -> Option<(Point, [f64; 2], f64)> {
    let m = points.len() as f64;
    let mean = points.iter().fold(Point::origin(), |s, q| s + q.coords) / m;
    let size = (points
        .iter()
        .map(|q| (q - mean).norm_squared())
        .sum::<f64>()
        / m)
        .sqrt();
    if !(size > 0.0 && size.is_finite()) {
        return None;
    }
    let (mut s1, mut s2, mut s3) = (Matrix3::zeros(), Matrix3::zeros(), Matrix3::zeros());
    for q in points {
        let v = (q - mean) / size;
        let quadratic = Vector3::new(v.x * v.x, v.x * v.y, v.y * v.y);
        let linear = Vector3::new(v.x, v.y, 1.0);
        s1 += quadratic * quadratic.transpose() / m;
        s2 += quadratic * linear.transpose() / m;
        s3 += linear * linear.transpose() / m;
    }
    let t = -s3.try_inverse()? * s2.transpose();
    let reduced = s1 + s2 * t;
    // C1⁻¹ · reduced, C1 the constraint matrix of 4 a c − b² (Halír–Flusser eq. 29).
    let mut mm = Matrix3::zeros();
    mm.set_row(0, &(reduced.row(2) / 2.0));
    mm.set_row(1, &(-reduced.row(1)));
    mm.set_row(2, &(reduced.row(0) / 2.0));
    let norm = mm.norm();
    // A bounded Schur iteration: an ill-posed fit (too few or coincident points) has no
    // eigenvalues worth waiting for.
    let schur = Schur::try_new(mm, f64::EPSILON, crate::numeric::DECOMPOSITION_SWEEPS)?;
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for lambda in schur.complex_eigenvalues().iter() {
        if lambda.im.abs() > 1e-9 * (1.0 + norm) {
            continue;
        }
        let Some(v) = null_vector(&(mm - Matrix3::identity() * lambda.re)) else {
            continue;
        };
        let constraint = 4.0 * v[0] * v[2] - v[1] * v[1];
        // The ellipse eigenvector: the only one with a positive constraint.
        if constraint > 0.0 && best.is_none_or(|(c, _)| constraint > c) {
            best = Some((constraint, v));
        }
    }
    let (_, quad) = best?;
    let lin = t * quad;
    let (a, b, c, d, e, f) = (quad[0], quad[1], quad[2], lin[0], lin[1], lin[2]);
    let center =
        Matrix2::new(2.0 * a, b, b, 2.0 * c).try_inverse()? * nalgebra::Vector2::new(-d, -e);
    let f0 = f + 0.5 * (d * center.x + e * center.y);
    let (mu, angle) = axes_of([a, b / 2.0, c]);
    // Signed eigenvalues of the quadratic form: both share the sign of a + c.
    let sign = (a + c).signum();
    let axes = [(-f0 / (sign * mu[0])).sqrt(), (-f0 / (sign * mu[1])).sqrt()];
    let center = mean + center * size;
    let axes = [axes[0] * size, axes[1] * size];
    (axes
        .iter()
        .chain(&[center.x, center.y, angle])
        .all(|v| v.is_finite()))
    .then_some((center, axes, angle))
}

/// The centroid and the principal axes of `points` (semi-axes `√2` times the standard
/// deviations: exact for points evenly spaced in the parameter of an ellipse).
fn principal_axes(points: &[Point]) -> Option<(Point, [f64; 2], f64)> {
    let m = points.len() as f64;
    let mean = points.iter().fold(Point::origin(), |s, q| s + q.coords) / m;
    let mut cov = [0.0; 3];
    for q in points {
        let v = q - mean;
        cov[0] += v.x * v.x / m;
        cov[1] += v.x * v.y / m;
        cov[2] += v.y * v.y / m;
    }
    let (variances, angle) = axes_of(cov);
    let axes = [(2.0 * variances[0]).sqrt(), (2.0 * variances[1]).sqrt()];
    (axes
        .iter()
        .chain(&[mean.x, mean.y, angle])
        .all(|v| v.is_finite()))
    .then_some((mean, axes, angle))
}

/// A unit vector spanning the null space of the (rank-2) matrix `m`: the largest cross
/// product of two of its rows. `None` when every row pair is parallel.
fn null_vector(m: &Matrix3<f64>) -> Option<Vector3<f64>> {
    let rows = [
        m.row(0).transpose(),
        m.row(1).transpose(),
        m.row(2).transpose(),
    ];
    let v = [
        rows[0].cross(&rows[1]),
        rows[0].cross(&rows[2]),
        rows[1].cross(&rows[2]),
    ]
    .into_iter()
    .max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
    let n = v.norm();
    (n > 0.0 && n.is_finite()).then(|| v / n)
}

/// The distance from `q` to the ellipse with `center`, semi-axes `[a, b]` and its `a` axis
/// at `angle`: `|q − nearest(q)|`, see [`nearest`].
pub fn distance(q: Point, center: [f64; 2], semi_axes: [f64; 2], angle: f64) -> f64 {
    (q - nearest(q, center, semi_axes, angle)).norm()
}

/// The point of the ellipse nearest `q`: the root of Eberly's function
/// `F(t) = (a y0 / (t + a²))² + (b y1 / (t + b²))² − 1` in the ellipse frame, found by
/// bisection (robust for every point, inside or out).
pub fn nearest(q: Point, center: [f64; 2], semi_axes: [f64; 2], angle: f64) -> Point {
    let (c, s) = (angle.cos(), angle.sin());
    let (dx, dy) = (q.x - center[0], q.y - center[1]);
    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
    // The first quadrant of the ellipse frame, the larger axis first.
    let (mut x, mut y) = (u.abs(), v.abs());
    let (mut a, mut b) = (semi_axes[0].abs(), semi_axes[1].abs());
    let swapped = a < b;
    if swapped {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut x, &mut y);
    }
    let (x0, y0) = if b == 0.0 {
        // A segment from -a to a on the x-axis.
        (x.min(a), 0.0)
    } else if y > 0.0 {
        if x > 0.0 {
            let (z0, z1) = (x / a, y / b);
            let g = z0 * z0 + z1 * z1 - 1.0;
            if g == 0.0 {
                (x, y)
            } else {
                let r0 = (a / b).powi(2);
                let s = bisect_root(r0, z0, z1, g);
                let x0 = r0 * x / (s + r0);
                // Near the major axis inside, s + 1 underflows: take y0 on the ellipse.
                let y0 = if s + 1.0 > 1e-6 {
                    y / (s + 1.0)
                } else {
                    b * (1.0 - (x0 / a).powi(2)).max(0.0).sqrt()
                };
                (x0, y0)
            }
        } else {
            (0.0, b)
        }
    } else {
        let numer = a * x;
        let denom = a * a - b * b;
        if numer < denom {
            let xde = numer / denom;
            (a * xde, b * (1.0 - xde * xde).max(0.0).sqrt())
        } else {
            (a, 0.0)
        }
    };
    let (x0, y0) = if swapped { (y0, x0) } else { (x0, y0) };
    let (x0, y0) = (x0.copysign(u), y0.copysign(v));
    Point::new(center[0] + c * x0 - s * y0, center[1] + s * x0 + c * y0)
}

/// The root of `(r0 z0 / (s + r0))² + (z1 / (s + 1))² − 1` (Eberly, "Distance from a point
/// to an ellipse"), `g` its value at `s = 0`.
fn bisect_root(r0: f64, z0: f64, z1: f64, g: f64) -> f64 {
    let n0 = r0 * z0;
    let mut s0 = z1 - 1.0;
    let mut s1 = if g < 0.0 {
        0.0
    } else {
        (n0 * n0 + z1 * z1).sqrt() - 1.0
    };
    // Newton's method safeguarded by the bracket (F is convex and decreasing there);
    // bisection whenever a Newton step would leave it.
    let mut s = 0.5 * (s0 + s1);
    for _ in 0..200 {
        let (ratio0, ratio1) = (n0 / (s + r0), z1 / (s + 1.0));
        let g = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
        if g > 0.0 {
            s0 = s;
        } else if g < 0.0 {
            s1 = s;
        } else {
            break;
        }
        let slope = -2.0 * (ratio0 * ratio0 / (s + r0) + ratio1 * ratio1 / (s + 1.0));
        let newton = s - g / slope;
        let next = if newton > s0 && newton < s1 {
            newton
        } else {
            0.5 * (s0 + s1)
        };
        if next == s || (next - s).abs() <= 4.0 * f64::EPSILON * s.abs().max(1.0) {
            s = next;
            break;
        }
        s = next;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use std::f64::consts::TAU;

    /// The ellipse of a constraint: centre, semi-axes, angle.
    fn ellipse_of(c: &PointConstraint) -> ([f64; 2], [f64; 2], f64) {
        let FixedCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } = c.fixed
        else {
            panic!("not an ellipse: {c:?}")
        };
        (center, semi_axes, angle)
    }

    /// `a - b` for axis angles (defined modulo π), wrapped to `[-π/2, π/2)`.
    fn axis_angle_difference(a: f64, b: f64) -> f64 {
        (a - b + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2
    }

    /// The elliptic trammel: body points `A = (0, 0)` on the fixed x-axis and `B = (l, 0)` on
    /// the fixed y-axis, the body angle `φ` over a turn in 100 poses. The body point `(u, v)`
    /// is at `M (cos φ, sin φ)` with `M = [[u − l, −v], [v, u]]`.
    fn trammel(l: f64) -> Motion {
        let poses = (0..100)
            .map(|i| {
                let phi = TAU * i as f64 / 100.0;
                Pose::new(-l * phi.cos(), 0.0, phi)
            })
            .collect();
        Motion::new(poses, true).unwrap()
    }

    /// The trammel ellipse of the body point `(u, v)`: centre the origin, semi-axes the
    /// singular values of `M`, the major axis along its first left singular vector.
    fn trammel_ellipse(l: f64, p: [f64; 2]) -> ([f64; 2], f64) {
        let m = Matrix2::new(p[0] - l, -p[1], p[1], p[0]);
        let svd = m.svd(true, false);
        let u = svd.u.unwrap();
        let (s0, s1) = (svd.singular_values[0], svd.singular_values[1]);
        let (major, first) = if s0 >= s1 { (s0, 0) } else { (s1, 1) };
        ([major, s0.min(s1)], u[(1, first)].atan2(u[(0, first)]))
    }

    #[test]
    fn trammel_points_trace_their_ellipses() {
        let l = 2.0;
        let motion = trammel(l);
        // Seeded exactly at p: the start is already exact and the analytic ellipse is found.
        let p = [0.3 * l, 0.2 * l];
        let found = ellipse_points(&motion, &[Point::new(p[0], p[1])]).unwrap();
        let (center, axes, angle) = ellipse_of(&found[0]);
        let (want_axes, want_angle) = trammel_ellipse(l, p);
        assert!(found[0].error < 1e-12, "{found:?}");
        assert!((found[0].body_point[0] - p[0]).hypot(found[0].body_point[1] - p[1]) < 1e-9);
        assert!(center[0].hypot(center[1]) < 1e-9, "{center:?}");
        assert!((axes[0] - want_axes[0]).abs() < 1e-9 && (axes[1] - want_axes[1]).abs() < 1e-9);
        assert!(
            axis_angle_difference(angle, want_angle).abs() < 1e-9,
            "{angle} {want_angle}"
        );
        // From nudged seeds: every body point is exact, so each minimum has a tiny error and
        // is the analytic ellipse of the body point it reached.
        let seeds = [
            Point::new(p[0] + 1e-3, p[1] - 2e-3),
            Point::new(-0.5, 1.0),
            Point::new(3.0, -1.5),
        ];
        let found = ellipse_points(&motion, &seeds).unwrap();
        assert_eq!(found.len(), 3, "{found:?}");
        for c in &found {
            let (center, axes, angle) = ellipse_of(c);
            let (want_axes, want_angle) = trammel_ellipse(l, c.body_point);
            assert!(c.error < 1e-8, "{c:?}");
            assert!(center[0].hypot(center[1]) < 1e-7, "{c:?}");
            assert!((axes[0] - want_axes[0]).abs() < 1e-7, "{c:?} {want_axes:?}");
            assert!((axes[1] - want_axes[1]).abs() < 1e-7, "{c:?} {want_axes:?}");
            assert!(
                axis_angle_difference(angle, want_angle).abs() < 1e-6,
                "{c:?}"
            );
        }
        let near = found
            .iter()
            .map(|c| (c.body_point[0] - p[0]).hypot(c.body_point[1] - p[1]))
            .fold(f64::INFINITY, f64::min);
        assert!(near < 0.05, "{found:?}");
    }

    #[test]
    fn trammel_slider_point_is_a_flat_ellipse() {
        // A = (0, 0) runs on the x-axis: a segment, the ellipse with b = 0.
        let l = 2.0;
        let motion = trammel(l);
        let found = ellipse_points(&motion, &[Point::origin(), Point::new(1e-3, 1e-3)]).unwrap();
        for c in &found {
            let (_, axes, _) = ellipse_of(c);
            assert!(
                c.error < 1e-8 && axes.iter().all(|v| v.is_finite()),
                "{c:?}"
            );
        }
        let (center, axes, angle) = ellipse_of(&found[0]);
        assert!(
            center[0].hypot(center[1]) < 1e-9 && angle.abs() < 1e-9,
            "{found:?}"
        );
        assert!((axes[0] - l).abs() < 1e-9 && axes[1] < 1e-9, "{found:?}");
    }

    /// A geared 2R dyad: the body point `p` at `c + r1 e^{i(ψ + α1)} + r2 e^{i(α2 − ψ)}`, an
    /// ellipse with semi-axes `r1 + r2`, `|r1 − r2|`, its major axis at `(α1 + α2) / 2`; the
    /// body turns by a non-harmonic `θ(ψ)`, so other body points trace no ellipse.
    fn geared_2r(p: Point, c: Point, r: [f64; 2], alpha: [f64; 2], wobble: [f64; 3]) -> Motion {
        let poses = (0..100)
            .map(|i| {
                let psi = TAU * i as f64 / 100.0;
                let (a1, a2) = (psi + alpha[0], alpha[1] - psi);
                let q = Point::new(
                    c.x + r[0] * a1.cos() + r[1] * a2.cos(),
                    c.y + r[0] * a1.sin() + r[1] * a2.sin(),
                );
                let theta = wobble[0] * psi.sin() + wobble[1] * (2.0 * psi + wobble[2]).sin();
                let rp = Pose::new(0.0, 0.0, theta).apply(p);
                Pose::new(q.x - rp.x, q.y - rp.y, theta)
            })
            .collect();
        Motion::new(poses, true).unwrap()
    }

    /// A tiny deterministic generator (xorshift64*) in `[0, 1)`.
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn recovers_the_ellipse_point_of_geared_2r_motions() {
        let mut state = 0x2545_F491_4F6C_DD1D;
        for case in 0..3 {
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * uniform(&mut state);
            let p = Point::new(u(-1.5, 1.5), u(-1.5, 1.5));
            let c = Point::new(u(-3.0, 3.0), u(-3.0, 3.0));
            let r = [u(1.0, 2.5), u(0.2, 0.8)];
            let alpha = [u(0.0, TAU), u(0.0, TAU)];
            let wobble = [u(0.4, 0.9), u(0.2, 0.5), u(0.0, TAU)];
            let motion = geared_2r(p, c, r, alpha, wobble);
            let region = [p.x - 1.0, p.y - 1.0, p.x + 1.0, p.y + 1.0];
            let found = best_ellipse_point(&motion, region, &[]).unwrap();
            let (center, axes, angle) = ellipse_of(&found);
            let size = r[0] + r[1];
            let want_angle = 0.5 * (alpha[0] + alpha[1]);
            let ok = (found.body_point[0] - p.x).hypot(found.body_point[1] - p.y) < 1e-6 * size
                && (center[0] - c.x).hypot(center[1] - c.y) < 1e-6 * size
                && (axes[0] - size).abs() < 1e-6 * size
                && (axes[1] - (r[0] - r[1]).abs()).abs() < 1e-6 * size
                && axis_angle_difference(angle, want_angle).abs() < 1e-6
                && found.error < 1e-8;
            assert!(
                ok,
                "case {case}: {found:?}, expected p {p:?} c {c:?} axes {size}, {} angle {}",
                (r[0] - r[1]).abs(),
                want_angle
            );
            assert_eq!(found.error, constraint_error(&motion, &found));
        }
    }

    #[test]
    fn reported_error_is_the_constraint_error() {
        let (_, motion) = crank_rocker();
        let seeds = [
            Point::new(1.0, 1.0),
            Point::new(2.5, -0.5),
            Point::new(5.0, 0.3),
        ];
        let found = ellipse_points(&motion, &seeds).unwrap();
        assert!(!found.is_empty());
        for pair in found.windows(2) {
            assert!(pair[0].error <= pair[1].error);
        }
        for c in &found {
            assert_eq!(c.family, "ellipse");
            assert_eq!(c.error, constraint_error(&motion, c));
            let (_, axes, angle) = ellipse_of(c);
            assert!(
                axes[0] >= axes[1] && angle > -FRAC_PI_2 && angle <= FRAC_PI_2,
                "{c:?}"
            );
        }
    }

    #[test]
    fn crank_pin_is_a_round_ellipse() {
        let (_, motion) = crank_rocker();
        let found = ellipse_points(&motion, &[Point::origin()]).unwrap();
        let (center, axes, _) = ellipse_of(&found[0]);
        assert!(found[0].error < 1e-12, "{found:?}");
        assert!(found[0].body_point[0].hypot(found[0].body_point[1]) < 1e-9);
        assert!(center[0].hypot(center[1]) < 1e-9, "{found:?}");
        assert!(
            (axes[0] - 2.4).abs() < 1e-9 && (axes[1] - 2.4).abs() < 1e-9,
            "{found:?}"
        );
    }

    #[test]
    fn rejects_bad_input() {
        let still_origin = rotation_about(Point::origin(), (0..10).map(|i| 0.2 * i as f64));
        let motion = Motion::new(still_origin, false).unwrap();
        assert!(matches!(
            ellipse_points(&motion, &[Point::new(1.0, 0.0)]),
            Err(Error::Degenerate(_))
        ));
        assert!(matches!(
            best_ellipse_point(&motion, [-1.0, -1.0, 1.0, 1.0], &[]),
            Err(Error::Degenerate(_))
        ));
        let (_, motion) = crank_rocker();
        assert!(matches!(
            ellipse_points(&motion, &[]),
            Err(Error::InvalidOption(_))
        ));
        assert!(matches!(
            best_ellipse_point(&motion, [1.0, 0.0, 0.0, 1.0], &[]),
            Err(Error::InvalidOption(_))
        ));
        assert!(matches!(
            ellipse_points(&motion, &[Point::new(f64::NAN, 0.0)]),
            Err(Error::Degenerate(_))
        ));
    }

    #[test]
    fn direct_fit_recovers_a_sampled_ellipse() {
        let (center, axes, angle) = (Point::new(3.0, -1.0), [2.0, 0.5], 0.7_f64);
        let points: Vec<Point> = (0..30)
            .map(|i| {
                let t = 0.2 * i as f64;
                let (x, y) = (axes[0] * t.cos(), axes[1] * t.sin());
                Point::new(
                    center.x + angle.cos() * x - angle.sin() * y,
                    center.y + angle.sin() * x + angle.cos() * y,
                )
            })
            .collect();
        let (c, a, t) = algebraic_ellipse(&points).unwrap();
        let (a, t) = normalized(a, t);
        assert!((c - center).norm() < 1e-9, "{c:?}");
        assert!(
            (a[0] - 2.0).abs() < 1e-9 && (a[1] - 0.5).abs() < 1e-9,
            "{a:?}"
        );
        assert!(axis_angle_difference(t, angle).abs() < 1e-9, "{t}");
        // Collinear points are no ellipse.
        let line: Vec<Point> = (0..10)
            .map(|i| Point::new(i as f64, 2.0 * i as f64))
            .collect();
        assert!(algebraic_ellipse(&line).is_none());
    }

    /// The slow oracle: the nearest of many points along the ellipse.
    fn sampled(q: Point, center: [f64; 2], axes: [f64; 2], angle: f64) -> f64 {
        (0..200_000)
            .map(|i| {
                let t = TAU * i as f64 / 200_000.0;
                let (x, y) = (axes[0] * t.cos(), axes[1] * t.sin());
                let p = Point::new(
                    center[0] + angle.cos() * x - angle.sin() * y,
                    center[1] + angle.sin() * x + angle.cos() * y,
                );
                (p - q).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn matches_a_dense_sampling_inside_outside_and_on_axes() {
        let (center, axes, angle) = ([1.0, -2.0], [2.5, 1.5], 0.5_f64);
        let mut queries = vec![
            Point::new(1.0, -2.0),
            Point::new(1.0 + 0.3 * angle.cos(), -2.0 + 0.3 * angle.sin()),
            Point::new(5.0, 3.0),
            Point::new(-2.0, -1.0),
        ];
        for i in 0..40 {
            let t = 0.37 * i as f64;
            let r = 0.2 + 0.1 * i as f64;
            queries.push(Point::new(1.0 + r * t.cos(), -2.0 + r * t.sin()));
        }
        for q in queries {
            let (got, want) = (
                distance(q, center, axes, angle),
                sampled(q, center, axes, angle),
            );
            assert!((got - want).abs() < 1e-6, "{q:?}: {got} vs {want}");
        }
        // Axes given minor first describe the same ellipse turned by a right angle.
        let q = Point::new(0.3, 2.0);
        let swapped = distance(q, [0.0, 0.0], [1.0, 2.0], 0.0);
        let turned = distance(q, [0.0, 0.0], [2.0, 1.0], TAU / 4.0);
        assert!((swapped - turned).abs() < 1e-12);
    }
}
