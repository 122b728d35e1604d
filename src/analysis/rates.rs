//! First and second derivatives of every joint with respect to the input angle, by implicit
//! differentiation of each dyad's two circle constraints (library/guide/analysis.md).
//!
//! A dyad places `n` at distances `r_f`, `r_t` from `f` and `t`:
//! `|n − f|² = r_f²`, `|n − t|² = r_t²`. Differentiated once,
//! `(n − f)·(n′ − f′) = 0` and `(n − t)·(n′ − t′) = 0`: a 2×2 system for `n′` whose rows
//! are the two links. Differentiated again,
//! `(n − f)·n″ = (n − f)·f″ − |n′ − f′|²` (and the same for `t`). The system is singular
//! where the two links are in line: a toggle, where the input cannot drive the dyad, or a
//! joint in line with a rigid body's two others, which then moves with that body.

use nalgebra::Vector2;

use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;

/// Below this `|sin|` of the angle between a dyad's two links the dyad is taken as in line
/// (singular): a toggle sample sits within about 1e-8 of it after the trace's bisection.
pub(crate) const IN_LINE: f64 = 1e-6;

/// `perp(v)`: `v` turned a quarter turn counterclockwise.
pub(crate) fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// `x` with `u1·x = b1` and `u2·x = b2`, or `None` when `u1` and `u2` are in line (their
/// sine below [`IN_LINE`]).
pub(crate) fn solve_rows(
    u1: Vector2<f64>,
    u2: Vector2<f64>,
    b1: f64,
    b2: f64,
) -> Option<Vector2<f64>> {
    let det = u1.perp(&u2);
    if det.abs() <= IN_LINE * u1.norm() * u2.norm() {
        return None;
    }
    Some(Vector2::new(
        (b1 * u2.y - b2 * u1.y) / det,
        (u1.x * b2 - u2.x * b1) / det,
    ))
}

/// `n`'s place relative to the segment `f → t`: `(α, β)` with
/// `n = f + α (t − f) + β perp(t − f)`.
pub(crate) fn attachment(n: Point, f: Point, t: Point) -> (f64, f64) {
    let d = t - f;
    let w = n - f;
    let d2 = d.norm_squared();
    (w.dot(&d) / d2, d.perp(&w) / d2)
}

/// Every joint's first and second derivative with respect to the input angle.
pub(crate) type JointRates = (Vec<Vector2<f64>>, Vec<Vector2<f64>>);

/// Every joint's first and second derivative with respect to the input angle at the
/// configuration `at` (every joint's position), in solving order. `rigid[k]` says dyad `k`'s
/// two known joints keep their distance (it extends a rigid body): an in-line rigid dyad
/// moves with its body; an in-line dyad that is not rigid is at a toggle, and the answer is
/// `None` there.
pub(crate) fn joint_rates(linkage: &Linkage, at: &[Point], rigid: &[bool]) -> Option<JointRates> {
    let n = at.len();
    let mut v = vec![Vector2::zeros(); n];
    let mut a = vec![Vector2::zeros(); n];
    let [pivot, driven] = linkage.crank;
    let arm = at[driven] - at[pivot];
    v[driven] = perp(arm);
    a[driven] = -arm;
    for (k, &[new, from, to]) in linkage.dyads.iter().enumerate() {
        let (uf, ut) = (at[new] - at[from], at[new] - at[to]);
        let first = solve_rows(uf, ut, uf.dot(&v[from]), ut.dot(&v[to]));
        match first {
            Some(vn) => {
                let an = solve_rows(
                    uf,
                    ut,
                    uf.dot(&a[from]) - (vn - v[from]).norm_squared(),
                    ut.dot(&a[to]) - (vn - v[to]).norm_squared(),
                )?;
                v[new] = vn;
                a[new] = an;
            }
            None if rigid[k] => {
                let (alpha, beta) = attachment(at[new], at[from], at[to]);
                let on = |x: &[Vector2<f64>]| {
                    let d = x[to] - x[from];
                    x[from] + alpha * d + beta * perp(d)
                };
                v[new] = on(&v);
                a[new] = on(&a);
            }
            None => return None,
        }
    }
    Some((v, a))
}
