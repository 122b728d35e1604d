//! The general dual conic of a body line (chapters 10.4–10.5): which conic — ellipse,
//! hyperbola or parabola — the placed lines of one body line are tangent to, with no
//! template.
//!
//! A line `L = (p, q, r)` is tangent to the conic of dual matrix `C*` when `Lᵀ C* L = 0`
//! (eq. 10.30). For a fixed body line the placed lines `L_i = [H̄_i] l` (eq. 10.1) are known,
//! and eq. 10.34's `Σ (L_iᵀ C* L_i)²` is a quadratic form in the six entries of `C*`: its
//! minimum over `|C*| = 1` is the smallest eigenvector of a 6 × 6 matrix — the implicit least
//! squares with every conic free instead of one template's equiform images. The type follows
//! from `C*` (unit-normal lines, corner `F`): with `F = −1`, `Lᵀ C* L = nᵀ S n − (o − n·c)²`
//! for the centre `c` and a symmetric `S` that is `a² u uᵀ + b² v vᵀ` for an ellipse and
//! `a² u uᵀ − b² v vᵀ` for a hyperbola (so `S` definite or indefinite); `F = 0` is a
//! parabola (the line at infinity is tangent), `f (n·u)² − (n·v)(n·V − o)` in its vertex
//! frame. A conic fitted with `F` free is never exactly a parabola, so the parabola is
//! fitted too, with `F = 0`; both are then refined by Levenberg–Marquardt on the exact
//! tangency gap ([`TangentCurve::distance`]) with the body line free, and reported with
//! their errors — the type is what the refined fit says, not assumed.
//!
//! Every body line through a fixed point makes `C*` of rank one (`(P·L)² = 0`), so the
//! search over body lines keeps only fits whose `C*` is far from singular.

use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen, Vector2};

use super::least_squares::minimize_restarted;
use super::{LineConstraint, TangentCurve};
use crate::identify::motion_scale;
use crate::kinematics::geom::{Line, Point};
use crate::kinematics::motion::Motion;

/// Smallest `|det C*| / |C*|³` (normalized coordinates) of a fit that is a conic, not a
/// point or a pair of points.
const NON_DEGENERATE: f64 = 1e-4;
/// Most restarts of the refinement while it still gains.
const RESTARTS: usize = 30;

/// The placed lines of `line` over the motion as `(p, q, r)` in coordinates centred at
/// `origin` and divided by `scale`.
fn placed(motion: &Motion, line: Line, origin: Point, scale: f64) -> Vec<[f64; 3]> {
    motion
        .line_trajectory(line)
        .iter()
        .map(|l| {
            let (s, c) = l.beta.sin_cos();
            [c, s, -(l.l - c * origin.x - s * origin.y) / scale]
        })
        .collect()
}

/// The monomials of `Lᵀ C* L` in the entries `(A, B, C, D, E, F)` of
/// `C* = [[A, B, D], [B, C, E], [D, E, F]]`.
fn monomials([p, q, r]: [f64; 3]) -> SVector<f64, 6> {
    SVector::<f64, 6>::from([p * p, 2.0 * p * q, q * q, 2.0 * p * r, 2.0 * q * r, r * r])
}

/// The algebraic fit of the dual conic to the lines: the entries of `C*`, unit norm, and
/// the mean squared algebraic residual. With `parabola`, `F = 0`.
fn dual_fit(lines: &[[f64; 3]], parabola: bool) -> Option<(SVector<f64, 6>, f64)> {
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    for l in lines {
        let v = monomials(*l);
        m += v * v.transpose();
    }
    m /= lines.len() as f64;
    if parabola {
        let sub: SMatrix<f64, 5, 5> = m.fixed_view::<5, 5>(0, 0).into_owned();
        let eigen =
            SymmetricEigen::try_new(sub, f64::EPSILON, crate::numeric::DECOMPOSITION_SWEEPS)?;
        let k = eigen.eigenvalues.imin();
        let v = eigen.eigenvectors.column(k);
        let x = SVector::<f64, 6>::from([v[0], v[1], v[2], v[3], v[4], 0.0]);
        Some((x, eigen.eigenvalues[k].max(0.0)))
    } else {
        let eigen = SymmetricEigen::try_new(m, f64::EPSILON, crate::numeric::DECOMPOSITION_SWEEPS)?;
        let k = eigen.eigenvalues.imin();
        Some((
            eigen.eigenvectors.column(k).into_owned(),
            eigen.eigenvalues[k].max(0.0),
        ))
    }
}

fn dual_matrix(x: &SVector<f64, 6>) -> Matrix3<f64> {
    Matrix3::new(x[0], x[1], x[3], x[1], x[2], x[4], x[3], x[4], x[5])
}

/// The conic of a fitted `C*` (normalized coordinates: `origin`, `scale` undo them):
/// ellipse, hyperbola or (with `parabola`) parabola; `None` for an imaginary or degenerate
/// one.
fn classify(
    x: &SVector<f64, 6>,
    parabola: bool,
    origin: Point,
    scale: f64,
) -> Option<TangentCurve> {
    let dual = dual_matrix(x);
    if (dual.determinant() / dual.norm().powi(3)).abs() < NON_DEGENERATE {
        return None;
    }
    let to_fixed = |p: Vector2<f64>| [origin.x + scale * p.x, origin.y + scale * p.y];
    if parabola {
        // f (n·u)² − (n·v)(n·V) + (n·v) o = λ [nᵀ A n + 2 (D, E)·n r], r = −o, λ > 0:
        // λ v = −2 (D, E), and the sign of C* is free, chosen so that f > 0.
        let d = Vector2::new(x[3], x[4]);
        let lambda = 2.0 * d.norm();
        if lambda == 0.0 {
            return None;
        }
        let a = dual.fixed_view::<2, 2>(0, 0).into_owned();
        let v = -d / d.norm();
        let u = Vector2::new(-v.y, v.x);
        let mut f = u.dot(&(a * u)) / lambda;
        let (mut a, mut v) = (a, v);
        if f < 0.0 {
            // −C*: the same conic, its axis the other way round.
            a = -a;
            v = -v;
            f = -f;
        }
        let u = Vector2::new(-v.y, v.x);
        // A / λ = f u uᵀ − (v Vᵀ + V vᵀ) / 2: read V from its u-v and v-v parts.
        let vertex = u * (-2.0 * u.dot(&(a * v)) / lambda) + v * (-v.dot(&(a * v)) / lambda);
        return Some(TangentCurve::Parabola {
            vertex: to_fixed(vertex),
            angle: v.y.atan2(v.x),
            focal_length: f * scale,
        });
    }
    let corner = x[5];
    if corner == 0.0 {
        return None;
    }
    // Corner −1: C* = [[S − c cᵀ, −c], [−cᵀ, −1]] for `nᵀ S n − (o − n·c)²`, `r = −o`.
    let dual = dual * (-1.0 / corner);
    let c = -Vector2::new(dual[(0, 2)], dual[(1, 2)]);
    let s = dual.fixed_view::<2, 2>(0, 0).into_owned() + c * c.transpose();
    let eigen = SymmetricEigen::new(s);
    let (i, j) = if eigen.eigenvalues[0] >= eigen.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let (big, small) = (eigen.eigenvalues[i], eigen.eigenvalues[j]);
    if big <= 0.0 {
        return None;
    }
    let axis = eigen.eigenvectors.column(i);
    let angle = axis[1].atan2(axis[0]).rem_euclid(std::f64::consts::PI);
    let semi_axes = [big.sqrt() * scale, small.abs().sqrt() * scale];
    let center = to_fixed(c);
    Some(if small > 0.0 {
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        }
    } else {
        TangentCurve::Hyperbola {
            center,
            semi_axes,
            angle,
        }
    })
}

/// The algebraic dual-conic fit of `line` (see the module docs): its normalized residual and
/// the conic, `None` when it is degenerate. With `parabola`, the fit with `F = 0`.
pub fn algebraic_conic(motion: &Motion, line: Line, parabola: bool) -> Option<(f64, TangentCurve)> {
    let scale = motion_scale(motion);
    let path = motion.trajectory(Point::origin());
    let n = path.len() as f64;
    let origin = path.iter().fold(Point::origin(), |s, p| s + p.coords / n);
    let lines = placed(motion, line, origin, scale);
    let (x, residual) = dual_fit(&lines, parabola)?;
    Some((residual, classify(&x, parabola, origin, scale)?))
}

/// The line constraint of `line` on the conic its placed lines are tangent to: the
/// algebraic fits (with `F` free, and the parabola) refined on the exact gap with the body
/// line free ([`refine`]), each kept when its conic is non-degenerate; best first.
pub fn conic_lines(motion: &Motion, line: Line) -> Vec<LineConstraint> {
    let mut out: Vec<LineConstraint> = [false, true]
        .iter()
        .filter_map(|&parabola| algebraic_conic(motion, line, parabola))
        .filter_map(|(_, conic)| refine(motion, line, &conic))
        .filter(|c| c.error.is_finite())
        .collect();
    out.sort_by(|a, b| a.error.total_cmp(&b.error));
    out
}

/// Levenberg–Marquardt on the tangency gaps of body line `line` and `conic` (a hyperbola or
/// a parabola; an ellipse is refined as an ellipse by
/// [`super::least_squares::tangent_line_from`]), over the body line and the conic's
/// parameters. The gap is signed by the side the curve starts on: `side (o − n·c) − h(n)`
/// for a hyperbola (`sqrt(o'² − H)` where it has no tangent of that normal, as in
/// [`TangentCurve::distance`]), `o − T(n)` for a parabola.
pub fn refine(motion: &Motion, line: Line, conic: &TangentCurve) -> Option<LineConstraint> {
    let poses = motion.poses();
    match *conic {
        TangentCurve::Ellipse { .. } | TangentCurve::Circle { .. } => {
            super::least_squares::tangent_line_from(motion, line, conic).ok()
        }
        TangentCurve::Point { .. } => None,
        TangentCurve::Hyperbola {
            center,
            semi_axes,
            angle,
        } => {
            let first = line.transformed(poses.first()?);
            let side = if first.distance_to(conic.center()) >= 0.0 {
                -1.0
            } else {
                1.0
            };
            let curve = |x: &SVector<f64, 7>| TangentCurve::Hyperbola {
                center: [x[2], x[3]],
                semi_axes: [x[4].abs(), x[5].abs()],
                angle: x[6],
            };
            let gaps = |x: &SVector<f64, 7>| -> Vec<f64> {
                let axes = [x[4].abs(), x[5].abs()];
                poses
                    .iter()
                    .map(|p| {
                        let placed = Line::new(x[0], x[1]).transformed(p);
                        let o = -placed.distance_to(Point::new(x[2], x[3]));
                        let h2 = super::hyperbola_support(axes, placed.beta - x[6]);
                        if h2 >= 0.0 {
                            side * o - h2.sqrt()
                        } else {
                            (o * o - h2).sqrt()
                        }
                    })
                    .collect()
            };
            let x0 = SVector::<f64, 7>::from([
                line.beta,
                line.l,
                center[0],
                center[1],
                semi_axes[0],
                semi_axes[1],
                angle,
            ]);
            let x = minimize(x0, &gaps);
            let fixed = match curve(&x) {
                TangentCurve::Hyperbola {
                    center,
                    semi_axes,
                    angle,
                } => TangentCurve::Hyperbola {
                    center,
                    semi_axes,
                    angle: angle.rem_euclid(std::f64::consts::PI),
                },
                other => other,
            };
            Some(LineConstraint::new(motion, Line::new(x[0], x[1]), fixed))
        }
        TangentCurve::Parabola {
            vertex,
            angle,
            focal_length,
        } => {
            let curve = |x: &SVector<f64, 6>| TangentCurve::Parabola {
                vertex: [x[2], x[3]],
                angle: x[4],
                focal_length: x[5].abs(),
            };
            let gaps = |x: &SVector<f64, 6>| -> Vec<f64> {
                let c = curve(x);
                poses
                    .iter()
                    .map(|p| {
                        let placed = Line::new(x[0], x[1]).transformed(p);
                        [1.0, -1.0]
                            .iter()
                            .find_map(|&s| c.tangent_offset(placed.beta, s))
                            .map_or(f64::MAX.sqrt(), |t| placed.l - t)
                    })
                    .collect()
            };
            let x0 = SVector::<f64, 6>::from([
                line.beta,
                line.l,
                vertex[0],
                vertex[1],
                angle,
                focal_length,
            ]);
            let x = minimize(x0, &gaps);
            let fixed = match curve(&x) {
                TangentCurve::Parabola {
                    vertex,
                    angle,
                    focal_length,
                } => TangentCurve::Parabola {
                    vertex,
                    angle: angle.rem_euclid(std::f64::consts::TAU),
                    focal_length,
                },
                other => other,
            };
            Some(LineConstraint::new(motion, Line::new(x[0], x[1]), fixed))
        }
    }
}

/// Levenberg–Marquardt from `x0`, restarted while it gains.
fn minimize<const N: usize>(
    x0: SVector<f64, N>,
    gaps: &impl Fn(&SVector<f64, N>) -> Vec<f64>,
) -> SVector<f64, N> {
    minimize_restarted(x0, gaps, RESTARTS)
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::{crank_and_tangent, tangent_pair};
    use super::*;

    /// A motion whose x-axis rolls to and fro on `conic` while the body line through the
    /// origin at normal angle 2 rad passes through (4, −3).
    fn motion_on(conic: &TangentCurve) -> Motion {
        tangent_pair(conic, 2.0, &TangentCurve::Point { point: [4.0, -3.0] }, 90).unwrap()
    }

    fn hyperbola() -> TangentCurve {
        TangentCurve::Hyperbola {
            center: [0.5, 0.3],
            semi_axes: [3.0, 1.5],
            angle: 0.2,
        }
    }

    fn parabola() -> TangentCurve {
        TangentCurve::Parabola {
            vertex: [4.0, 1.0],
            angle: 0.3,
            focal_length: 0.6,
        }
    }

    fn close(a: &TangentCurve, b: &TangentCurve, tol: f64) -> bool {
        match (*a, *b) {
            (
                TangentCurve::Hyperbola {
                    center: c0,
                    semi_axes: s0,
                    angle: a0,
                },
                TangentCurve::Hyperbola {
                    center: c1,
                    semi_axes: s1,
                    angle: a1,
                },
            ) => {
                let turn = (a0 - a1).rem_euclid(std::f64::consts::PI);
                (c0[0] - c1[0]).hypot(c0[1] - c1[1]) < tol
                    && (s0[0] - s1[0]).abs() < tol
                    && (s0[1] - s1[1]).abs() < tol
                    && turn.min(std::f64::consts::PI - turn) < tol
            }
            (
                TangentCurve::Parabola {
                    vertex: v0,
                    angle: a0,
                    focal_length: f0,
                },
                TangentCurve::Parabola {
                    vertex: v1,
                    angle: a1,
                    focal_length: f1,
                },
            ) => {
                let turn = (a0 - a1).rem_euclid(std::f64::consts::TAU);
                (v0[0] - v1[0]).hypot(v0[1] - v1[1]) < tol
                    && (f0 - f1).abs() < tol
                    && turn.min(std::f64::consts::TAU - turn) < tol
            }
            _ => false,
        }
    }

    #[test]
    fn the_dual_conic_of_a_tangent_line_is_classified_with_its_parameters() {
        let line = Line::new(std::f64::consts::FRAC_PI_2, 0.0);
        for conic in [hyperbola(), parabola()] {
            let motion = motion_on(&conic);
            let exact = LineConstraint::new(&motion, line, conic);
            assert!(exact.error < 1e-12, "{exact:?}");
            let parabola = matches!(conic, TangentCurve::Parabola { .. });
            let (residual, found) = algebraic_conic(&motion, line, parabola).unwrap();
            // Exact lines: the smallest eigenvalue is at the eigensolver's rounding floor
            // (the matrix's entries are of order 1).
            assert!(residual < 1e-12, "{residual}");
            assert!(close(&found, &conic, 1e-7), "{found:?} vs {conic:?}");
            // From a line nearby the refinement ends on an exact solution of the same kind.
            // The motion has a line through a fixed point too, so every body line through the
            // two lines' meeting point is tangent to a similar conic (the pencil of
            // `identify::pencil_member`): the one found is such a member.
            let all = conic_lines(&motion, Line::new(line.beta + 0.01, line.l - 0.02));
            let best = &all[0];
            assert_eq!(best.family, exact.family, "{all:?}");
            assert!(best.error < 1e-9, "{all:?}");
            if let (
                TangentCurve::Hyperbola { semi_axes: s0, .. },
                TangentCurve::Hyperbola { semi_axes: s1, .. },
            ) = (best.fixed, conic)
            {
                assert!((s0[1] / s0[0] - s1[1] / s1[0]).abs() < 1e-6, "{best:?}");
            }
        }
        // A body line through a fixed point is a degenerate dual conic.
        let point = TangentCurve::Point { point: [4.0, 1.0] };
        let line = Line::new(0.4, 0.1);
        let motion = crank_and_tangent(
            Point::new(0.3, -0.2),
            1.0,
            Point::origin(),
            line,
            &point,
            1.0,
            90,
        )
        .unwrap();
        assert!(algebraic_conic(&motion, line, false).is_none());
    }

    #[test]
    fn hyperbola_and_parabola_gaps_are_the_distances_to_their_tangents() {
        // x² − y² / 4 = 1: the tangent at (cosh t, 2 sinh t) runs along (sinh t, 2 cosh t).
        let h = TangentCurve::Hyperbola {
            center: [0.0, 0.0],
            semi_axes: [1.0, 2.0],
            angle: 0.0,
        };
        for t in [-1.0f64, -0.3, 0.0, 0.7, 1.5] {
            let p = Point::new(t.cosh(), 2.0 * t.sinh());
            let tangent = Line::through(p, (2.0 * t.cosh()).atan2(t.sinh()));
            assert!(h.distance(&tangent) < 1e-12, "{t}");
            let moved = Line::new(tangent.beta, tangent.l + 0.25);
            assert!((h.distance(&moved) - 0.25).abs() < 1e-12, "{t}");
        }
        // The line y = 0 crosses both branches: its gap is the asymptote's, `sqrt(0 + b²)`.
        assert!((h.distance(&Line::new(std::f64::consts::FRAC_PI_2, 0.0)) - 2.0).abs() < 1e-12);
        // y = x² / 4 (f = 1): the tangent at (2t, t²) is y = t x − t².
        let p = TangentCurve::Parabola {
            vertex: [0.0, 0.0],
            angle: std::f64::consts::FRAC_PI_2,
            focal_length: 1.0,
        };
        for t in [-2.0f64, -0.5, 0.0, 1.0, 3.0] {
            let tangent = Line::through(Point::new(2.0 * t, t * t), t.atan());
            assert!(p.distance(&tangent) < 1e-12, "{t}");
        }
        // A line along the axis never touches it: its gap grows without bound as the line
        // turns toward the axis.
        assert!(p.distance(&Line::new(1e-9, 0.0)) > 1e8);
    }
}
