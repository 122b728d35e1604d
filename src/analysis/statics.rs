//! The forces that hold a static load at the traced point: the input torque by virtual
//! work, and every link's force and every ground reaction by a joint-force balance, the two
//! checked against each other in the tests (library/guide/analysis.md).
//!
//! The linkage is taken as a pin-jointed frame: each dyad's two links are two-force members
//! (a ternary body is triangulated by its dyads, so a side of a coupler triangle carries
//! that frame's member force), the crank is one body turned by the input torque. Joints are
//! balanced in reverse solving order, each dyad's new joint by its two links' axial forces.

use nalgebra::Vector2;

use super::rates::{attachment, perp, solve_rows};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;

/// The forces in one configuration.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Balance {
    /// The input torque holding the load, counterclockwise positive, from the balance.
    pub torque: f64,
    /// The force the crank exerts on its moving joint.
    pub crank_force: Vector2<f64>,
    /// Each link of [`Linkage::links`] after the crank: its axial force, tension positive;
    /// `None` for the two links of an in-line rigid dyad, which move with their body.
    pub link_forces: Vec<Option<f64>>,
    /// The force the ground exerts on the linkage at each fixed joint, in `fixed` order.
    pub ground: Vec<Vector2<f64>>,
}

/// The input torque by virtual work: `T δφ + F·δP = 0`, so `T = −F·dP/dφ`.
pub(crate) fn virtual_work_torque(load: Vector2<f64>, dp: Vector2<f64>) -> f64 {
    -load.dot(&dp)
}

/// The joint-force balance at the configuration `at` with `load` at the traced point;
/// `None` at a toggle (a dyad that is not rigid with its two links in line). `rigid` as
/// for [`super::rates::joint_rates`].
pub(crate) fn balance(
    linkage: &Linkage,
    at: &[Point],
    rigid: &[bool],
    load: Vector2<f64>,
) -> Option<Balance> {
    // The force on each joint from what is solved after it, and the load.
    let mut on = vec![Vector2::zeros(); at.len()];
    on[linkage.point] += load;
    let mut link_forces = vec![None; 2 * linkage.dyads.len()];
    for (k, &[new, from, to]) in linkage.dyads.iter().enumerate().rev() {
        let f = on[new];
        let (ef, et) = (at[from] - at[new], at[to] - at[new]);
        let (ef, et) = (ef / ef.norm(), et / et.norm());
        // Tensions s_f, s_t with s_f e_f + s_t e_t + f = 0: rows of [e_f e_t] are x and y.
        let rows = (Vector2::new(ef.x, et.x), Vector2::new(ef.y, et.y));
        match solve_rows(rows.0, rows.1, -f.x, -f.y) {
            Some(s) => {
                link_forces[2 * k] = Some(s.x);
                link_forces[2 * k + 1] = Some(s.y);
                // A link in tension pulls its other end towards `new`.
                on[from] -= s.x * ef;
                on[to] -= s.y * et;
            }
            None if rigid[k] => {
                // In line with its body's two joints: the force moves to them by the lever
                // rule, with the same resultant and the same moment about `from`.
                let (alpha, beta) = attachment(at[new], at[from], at[to]);
                let d = at[to] - at[from];
                let to_part = alpha * f - beta * d.dot(&f) / d.norm_squared() * perp(d);
                on[to] += to_part;
                on[from] += f - to_part;
            }
            None => return None,
        }
    }
    let [pivot, driven] = linkage.crank;
    let crank_force = -on[driven];
    let torque = (at[driven] - at[pivot]).perp(&crank_force);
    on[pivot] -= crank_force;
    let ground = linkage.fixed.iter().map(|&g| -on[g]).collect();
    Some(Balance {
        torque,
        crank_force,
        link_forces,
        ground,
    })
}
