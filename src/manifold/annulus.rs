//! The annulus of least area containing a set of points: for a body point's trajectory,
//! the fixed pivot of the tightest 3R chain.
//!
//! With `g_i(A) = |p_i|² - 2 p_i · A`, the squared distances are `|p_i - A|² = g_i + |A|²`,
//! so the annulus about `A` has `r_max² - r_min² = max g_i - min g_i`: minimizing it over
//! `A` is the linear program
//!
//! ```text
//! minimize v - u  subject to  u <= |p_i|² - 2 p_i · A <= v,
//! ```
//!
//! solved here through its dual (maximize `Σ |p_i|² (λ_i - μ_i)` over two probability
//! vectors `λ`, `μ` of equal mean `Σ λ_i p_i = Σ μ_i p_i`) by the simplex method, four
//! equality rows, two phases. The pivot follows from the optimal basis by complementary
//! slackness. Since `F = |C - A|² / 4` (eq. 5.2), this is the chain whose spread of `F`
//! over the motion is least for that body point.

use nalgebra::{DMatrix, Matrix4, Vector4};

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;

/// An annulus: centre and the two radii.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Annulus {
    /// The common centre.
    pub center: Point,
    /// Inner radius (the nearest point's distance).
    pub r_min: f64,
    /// Outer radius (the farthest point's distance).
    pub r_max: f64,
}

impl Annulus {
    /// The annulus about `center` just containing `points`.
    pub fn about(center: Point, points: &[Point]) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for p in points {
            let d = (p - center).norm();
            lo = lo.min(d);
            hi = hi.max(d);
        }
        Self {
            center,
            r_min: lo.min(hi),
            r_max: hi,
        }
    }

    /// `r_max² - r_min²`, the area over π.
    pub fn spread(&self) -> f64 {
        self.r_max * self.r_max - self.r_min * self.r_min
    }
}

/// Simplex pivots allowed before giving up (each costs one pass over the tableau).
const MAX_PIVOTS: usize = 20_000;

/// The least-area annulus containing `points` (at least one, all finite).
/// [`Error::Degenerate`] when the points are not finite or the simplex method fails to
/// terminate.
pub fn least_area_annulus(points: &[Point]) -> Result<Annulus> {
    if points.is_empty() || points.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
        return Err(Error::Degenerate(
            "the annulus of a set needs finite points".into(),
        ));
    }
    // Centred and scaled to unit RMS radius, for the tolerances.
    let n = points.len();
    let mean = points
        .iter()
        .fold(nalgebra::Vector2::zeros(), |s, p| s + p.coords)
        / n as f64;
    let rms = (points
        .iter()
        .map(|p| (p.coords - mean).norm_squared())
        .sum::<f64>()
        / n as f64)
        .sqrt();
    if !(rms > 0.0 && rms.is_finite()) {
        return Ok(Annulus::about(points[0], points));
    }
    let q: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let v = (p.coords - mean) / rms;
            [v.x, v.y]
        })
        .collect();
    let w = dual_simplex_pivot(&q)?;
    let center = Point::new(mean.x + rms * w[0], mean.y + rms * w[1]);
    Ok(Annulus::about(center, points))
}

/// The optimal pivot of the scaled problem.
fn dual_simplex_pivot(q: &[[f64; 2]]) -> Result<[f64; 2]> {
    const ROWS: usize = 4;
    let n = q.len();
    let columns = 2 * n + ROWS; // λ_i, μ_i, then the artificials
    let width = columns + 1; // right-hand side last
                             // Rows: Σ x_i (μ_i - λ_i) = 0, Σ y_i (μ_i - λ_i) = 0, Σ λ_i = 1, Σ μ_i = 1.
    let mut t = DMatrix::<f64>::zeros(ROWS, width);
    let column = |j: usize| -> [f64; ROWS] {
        if j < n {
            [-q[j][0], -q[j][1], 1.0, 0.0]
        } else if j < 2 * n {
            [q[j - n][0], q[j - n][1], 0.0, 1.0]
        } else {
            let mut e = [0.0; ROWS];
            e[j - 2 * n] = 1.0;
            e
        }
    };
    for j in 0..columns {
        for (r, v) in column(j).into_iter().enumerate() {
            t[(r, j)] = v;
        }
    }
    t[(2, columns)] = 1.0;
    t[(3, columns)] = 1.0;
    let mut basis: Vec<usize> = (2 * n..columns).collect();
    let squared = |j: usize| -> f64 {
        let p = q[j % n];
        p[0] * p[0] + p[1] * p[1]
    };
    // Phase 1: minimize the artificials (maximize their negative sum).
    let phase1 = |j: usize| if j >= 2 * n { -1.0 } else { 0.0 };
    run_simplex(&mut t, &mut basis, &phase1, 2 * n)?;
    // Artificials left in the basis (at zero) are pivoted out where their row allows; a
    // row that does not is redundant (collinear points) and stays inert.
    for r in 0..ROWS {
        if basis[r] >= 2 * n {
            if let Some(j) = (0..2 * n).find(|&j| t[(r, j)].abs() > 1e-9 && !basis.contains(&j)) {
                pivot(&mut t, r, j);
                basis[r] = j;
            }
        }
    }
    // Phase 2: maximize Σ s_i (λ_i - μ_i); artificials may not enter.
    let phase2 = |j: usize| {
        if j < n {
            squared(j)
        } else if j < 2 * n {
            -squared(j)
        } else {
            0.0
        }
    };
    run_simplex(&mut t, &mut basis, &phase2, 2 * n)?;
    // Complementary slackness: the dual multipliers π solve Bᵀ π = c_B; A = -π[0..2] / 2.
    let mut b = Matrix4::<f64>::zeros();
    let mut c = Vector4::<f64>::zeros();
    for (r, &j) in basis.iter().enumerate() {
        for (k, v) in column(j).into_iter().enumerate() {
            b[(r, k)] = v;
        }
        c[r] = phase2(j);
    }
    let pi = b
        .svd(true, true)
        .solve(&c, 1e-12)
        .map_err(|e| Error::Degenerate(format!("annulus basis: {e}")))?;
    Ok([-pi[0] / 2.0, -pi[1] / 2.0])
}

/// Maximizes `cost · y` over the tableau's feasible set from the feasible `basis`, by the
/// largest reduced cost (Bland's rule after a while, against cycling). Columns from
/// `entering_limit` on never enter.
fn run_simplex(
    t: &mut DMatrix<f64>,
    basis: &mut [usize],
    cost: &dyn Fn(usize) -> f64,
    entering_limit: usize,
) -> Result<()> {
    const EPS: f64 = 1e-10;
    let rows = t.nrows();
    let rhs = t.ncols() - 1;
    for pivots in 0..MAX_PIVOTS {
        let bland = pivots > 200;
        // Reduced costs d_j = c_j - c_B B⁻¹ a_j, the tableau holding B⁻¹ A.
        let mut entering = None;
        let mut best = EPS;
        for j in 0..entering_limit {
            if basis.contains(&j) {
                continue;
            }
            let mut d = cost(j);
            for (r, &bj) in basis.iter().enumerate() {
                d -= cost(bj) * t[(r, j)];
            }
            if d > best {
                entering = Some(j);
                if bland {
                    break;
                }
                best = d;
            }
        }
        let Some(j) = entering else {
            return Ok(());
        };
        // Ratio test (ties: the smallest basis index, Bland).
        let mut leaving: Option<(usize, f64)> = None;
        for r in 0..rows {
            let a = t[(r, j)];
            if a > EPS {
                let ratio = t[(r, rhs)] / a;
                let better = match leaving {
                    None => true,
                    Some((lr, lratio)) => {
                        ratio < lratio - EPS || (ratio <= lratio + EPS && basis[r] < basis[lr])
                    }
                };
                if better {
                    leaving = Some((r, ratio));
                }
            }
        }
        let Some((r, _)) = leaving else {
            return Err(Error::Degenerate(
                "the annulus program is unbounded, which its dual cannot be".into(),
            ));
        };
        pivot(t, r, j);
        basis[r] = j;
    }
    Err(Error::Degenerate(format!(
        "the annulus program did not terminate within {MAX_PIVOTS} pivots"
    )))
}

/// Gauss–Jordan pivot of the tableau on row `r`, column `j`.
fn pivot(t: &mut DMatrix<f64>, r: usize, j: usize) {
    let p = t[(r, j)];
    for k in 0..t.ncols() {
        t[(r, k)] /= p;
    }
    for other in 0..t.nrows() {
        if other != r {
            let f = t[(other, j)];
            if f != 0.0 {
                for k in 0..t.ncols() {
                    let v = t[(r, k)];
                    t[(other, k)] -= f * v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::rng::SplitMix64;
    use crate::synth::nelder_mead;
    use approx::assert_relative_eq;

    /// `max g - min g` about `c`, the slow oracle's objective.
    fn spread_about(c: &[f64], points: &[Point]) -> f64 {
        Annulus::about(Point::new(c[0], c[1]), points).spread()
    }

    /// The simplex answer against Nelder–Mead from many starts on the spread itself: never
    /// worse, and as good as the best start.
    #[test]
    fn simplex_matches_a_multistart_search() {
        let mut rng = SplitMix64::new(21);
        for case in 0..30 {
            let n = 5 + case % 40;
            let (cx, cy, r) = (
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(0.5, 4.0),
            );
            let points: Vec<Point> = (0..n)
                .map(|_| {
                    let t = rng.range(0.0, 6.0);
                    let rr = r + rng.range(-0.5, 0.5) * (case % 3) as f64;
                    Point::new(cx + rr * t.cos(), cy + rr * t.sin())
                })
                .collect();
            let found = least_area_annulus(&points).unwrap();
            let mut oracle = f64::INFINITY;
            for _ in 0..20 {
                let x0 = [cx + rng.range(-3.0, 3.0), cy + rng.range(-3.0, 3.0)];
                let (_, v) = nelder_mead(|c| spread_about(c, &points), &x0, &[0.5, 0.5], 3000);
                oracle = oracle.min(v);
            }
            assert!(
                found.spread() <= oracle + 1e-9 * (1.0 + oracle),
                "case {case}: {} > {oracle}",
                found.spread()
            );
            assert!(found.spread() >= oracle - 1e-6 * (1.0 + oracle));
        }
    }

    #[test]
    fn points_on_a_circle_give_its_centre() {
        let points: Vec<Point> = (0..17)
            .map(|i| {
                let t = 0.3 * i as f64;
                Point::new(1e3 + 2.0 * t.cos(), -4.0 + 2.0 * t.sin())
            })
            .collect();
        let a = least_area_annulus(&points).unwrap();
        assert_relative_eq!(a.center.x, 1e3, epsilon = 1e-8);
        assert_relative_eq!(a.center.y, -4.0, epsilon = 1e-8);
        assert!(a.spread() < 1e-8);
        // Collinear points: the spread is finite, the program bounded.
        let line: Vec<Point> = (0..9).map(|i| Point::new(i as f64, 0.0)).collect();
        let a = least_area_annulus(&line).unwrap();
        assert!(a.spread().is_finite());
        assert!(least_area_annulus(&[]).is_err());
        assert!(least_area_annulus(&[Point::new(f64::NAN, 0.0)]).is_err());
    }
}
