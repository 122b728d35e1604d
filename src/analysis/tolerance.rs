//! How manufacturing errors move the path: the traced point's first-order sensitivity to
//! every dimension (each fixed pivot's `x` and `y`, the crank's length, each dyad's two
//! link lengths), propagated joint by joint through the dyads' circle constraints like the
//! rates, and a linkage with its dimensions moved, for a Monte-Carlo check
//! (library/guide/analysis.md, "The tolerance band").
//!
//! A dyad's constraints `|n − f|² = r_f²`, `|n − t|² = r_t²` give, for changes `δ`,
//! `(n − f)·(δn − δf) = r_f δr_f` and `(n − t)·(δn − δt) = r_t δr_t`.

use nalgebra::Vector2;
use serde::Serialize;

use super::rates::{attachment, perp, solve_rows};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;

/// What a dimension is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DimensionKind {
    /// A fixed pivot's `x`.
    PivotX,
    /// A fixed pivot's `y`.
    PivotY,
    /// The distance between a link's two joints.
    Length,
}

/// One dimension a manufacturing error can move.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dimension {
    /// Its name: `joint 1 x`, `joint 1 y` or `link 2-3`.
    pub name: String,
    /// What it is.
    pub kind: DimensionKind,
    /// The joint (a pivot), or the link's two joints.
    pub joints: Vec<usize>,
}

/// The dimensions of `linkage`, in order: each fixed joint's `x` then `y`, the crank's
/// length, then each dyad's `|new − from|` and `|new − to|` (the order of
/// [`Linkage::links`]).
pub fn dimensions(linkage: &Linkage) -> Vec<Dimension> {
    let mut out = Vec::new();
    for &g in &linkage.fixed {
        for (kind, axis) in [(DimensionKind::PivotX, "x"), (DimensionKind::PivotY, "y")] {
            out.push(Dimension {
                name: format!("joint {g} {axis}"),
                kind,
                joints: vec![g],
            });
        }
    }
    for [i, j] in linkage.links() {
        out.push(Dimension {
            name: format!("link {i}-{j}"),
            kind: DimensionKind::Length,
            joints: vec![i, j],
        });
    }
    out
}

/// The traced point's derivative with respect to each dimension of [`dimensions`] at the
/// configuration `at`, or `None` at a toggle. An in-line rigid dyad is taken as one
/// straight piece: its joint keeps its place on the line, moved by `|new − from|` alone.
pub(crate) fn point_jacobian(
    linkage: &Linkage,
    at: &[Point],
    rigid: &[bool],
) -> Option<Vec<Vector2<f64>>> {
    let m = 2 * linkage.fixed.len() + 1 + 2 * linkage.dyads.len();
    let mut jac: Vec<Vec<Vector2<f64>>> = vec![Vec::new(); at.len()];
    let zero = || vec![Vector2::zeros(); m];
    for (g, &joint) in linkage.fixed.iter().enumerate() {
        let mut row = zero();
        row[2 * g] = Vector2::new(1.0, 0.0);
        row[2 * g + 1] = Vector2::new(0.0, 1.0);
        jac[joint] = row;
    }
    let crank_length = 2 * linkage.fixed.len();
    let [pivot, driven] = linkage.crank;
    let arm = at[driven] - at[pivot];
    let mut row = jac[pivot].clone();
    row[crank_length] += arm / arm.norm();
    jac[driven] = row;
    for (k, &[new, from, to]) in linkage.dyads.iter().enumerate() {
        let (uf, ut) = (at[new] - at[from], at[new] - at[to]);
        let (lf, lt) = (crank_length + 1 + 2 * k, crank_length + 2 + 2 * k);
        let mut row = zero();
        let mut in_line = false;
        for d in 0..m {
            let bf = uf.dot(&jac[from][d]) + if d == lf { uf.norm() } else { 0.0 };
            let bt = ut.dot(&jac[to][d]) + if d == lt { ut.norm() } else { 0.0 };
            match solve_rows(uf, ut, bf, bt) {
                Some(x) => row[d] = x,
                None => {
                    in_line = true;
                    break;
                }
            }
        }
        if in_line {
            if !rigid[k] {
                return None;
            }
            let (alpha, beta) = attachment(at[new], at[from], at[to]);
            let seg = at[to] - at[from];
            let unit = seg / seg.norm();
            for (d, x) in row.iter_mut().enumerate() {
                let dd = jac[to][d] - jac[from][d];
                *x = jac[from][d] + alpha * dd + beta * perp(dd);
            }
            // `|new − from|` moves the joint along the line; `|new − to|` follows from it.
            row[lf] += unit * (alpha * seg.norm()).signum();
        }
        jac[new] = row;
    }
    Some(std::mem::take(&mut jac[linkage.point]))
}

/// `linkage` with its dimensions ([`dimensions`] order) moved by `deltas`: the fixed joints
/// moved, the crank's joint along its arm, and each dyad's joint re-placed from its two
/// known joints at its new distances, on the side nearest its old place. `None` where some
/// dyad no longer closes at the reference.
pub fn perturbed(linkage: &Linkage, deltas: &[f64]) -> Option<Linkage> {
    let p = |j: &[[f64; 2]], i: usize| Point::new(j[i][0], j[i][1]);
    let old = &linkage.joints;
    let mut joints = old.clone();
    for (g, &joint) in linkage.fixed.iter().enumerate() {
        joints[joint] = [
            old[joint][0] + deltas[2 * g],
            old[joint][1] + deltas[2 * g + 1],
        ];
    }
    let crank_length = 2 * linkage.fixed.len();
    let [pivot, driven] = linkage.crank;
    let arm = p(old, driven) - p(old, pivot);
    let moved = p(&joints, pivot) + arm * (1.0 + deltas[crank_length] / arm.norm());
    joints[driven] = [moved.x, moved.y];
    for (k, &[new, from, to]) in linkage.dyads.iter().enumerate() {
        let rf = (p(old, new) - p(old, from)).norm() + deltas[crank_length + 1 + 2 * k];
        let rt = (p(old, new) - p(old, to)).norm() + deltas[crank_length + 2 + 2 * k];
        let (a, b) = (p(&joints, from), p(&joints, to));
        let ab = b - a;
        let d2 = ab.norm_squared();
        let along = (d2 + rf * rf - rt * rt) / (2.0 * d2);
        let h2 = rf * rf / d2 - along * along;
        if h2.is_nan() || h2 < 0.0 {
            return None;
        }
        let foot = a + ab * along;
        let up = perp(ab) * h2.sqrt();
        let was = p(old, new);
        let place = if (foot + up - was).norm() <= (foot - up - was).norm() {
            foot + up
        } else {
            foot - up
        };
        joints[new] = [place.x, place.y];
    }
    Some(Linkage {
        joints,
        ..linkage.clone()
    })
}
