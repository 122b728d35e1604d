//! The pencil of exact line constraints (chapter 10.6): when the exact body lines found all
//! pass through one body point (or are all parallel), they are members of one pencil, and
//! it is reported once — its base point, the directions its members span, which method
//! found which member, and whether the task's own body line (the moving x-axis) is one.
//!
//! If a body line stays tangent to an ellipse and another passes through a fixed point,
//! every body line through their meeting point stays tangent to a similar ellipse
//! ([`super::identify::pencil_member`]); the several exact ellipse lines the explicit and
//! implicit methods find for the chapter 10.6 motion (Figs. 10.3–10.6) are such members.

use std::f64::consts::PI;

use serde::Serialize;

use super::LineConstraint;

/// A ranked line constraint as [`pencil`] reads it: its rank, the constraint, and the
/// methods that found it.
pub type Ranked<'a> = (usize, &'a LineConstraint, &'a [&'static str]);

/// Line constraints of at most this error are exact (the numerical floor of the refined
/// fits, well below any approximate constraint's).
pub const EXACT: f64 = 1e-8;
/// A line is through the base point when it passes within this fraction of the motion size.
const THROUGH: f64 = 1e-6;
/// Lines are parallel when their normal angles differ by less than this (radians).
const PARALLEL: f64 = 1e-6;
/// Fewest exact lines that make a pencil worth naming: two lines always meet.
const FEWEST: usize = 3;

/// One member of a [`Pencil`]: a ranked line constraint of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PencilMember {
    /// Its rank among the report's constraints.
    pub rank: usize,
    /// Its family (`point`, `circle`, `ellipse`, ...).
    pub family: &'static str,
    /// The body line `[cos β, sin β, l]`.
    pub body_line: [f64; 3],
    /// The methods that found it.
    pub methods: Vec<&'static str>,
}

/// The body line of the task's own frame that a pencil may hold: the moving x-axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskLine {
    /// `[0, 1, 0]`: the moving frame's x-axis.
    pub body_line: [f64; 3],
    /// Whether it passes through the base point (is parallel to the members, for a pencil
    /// of parallels).
    pub member: bool,
    /// Its rank when the report's constraints hold it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rank: Option<usize>,
}

/// The pencil the exact line constraints form (module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pencil {
    /// The base point every member passes through, moving frame; `None` for parallels.
    pub base_point: Option<[f64; 2]>,
    /// For a pencil of parallels, the common unit normal `[cos β, sin β]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 2]>,
    /// The members' normal angles β span `[from, to]` (radians, `from` in `[0, π)`,
    /// `to - from < π`): the smallest such arc of directions holding them all.
    pub normal_angles: [f64; 2],
    /// The largest distance of a member from the base point, over the motion size.
    pub residual: f64,
    /// The exact constraints through the base point, by rank.
    pub members: Vec<PencilMember>,
    /// Ranks of the members the explicit least squares found.
    pub explicit: Vec<usize>,
    /// Ranks of the members the implicit dual-conic search found.
    pub implicit: Vec<usize>,
    /// The moving x-axis and whether it is a member.
    pub task_line: TaskLine,
}

/// The pencil of the exact constraints among `ranked` (errors at most [`EXACT`]), if at
/// least three of them pass through one body point or are parallel: the point (or
/// direction) shared by the most of them, ties to the smaller residual. `scale` is the
/// motion size.
pub fn pencil(ranked: &[Ranked<'_>], scale: f64) -> Option<Pencil> {
    let exact: Vec<Ranked<'_>> = ranked
        .iter()
        .filter(|r| r.1.error <= EXACT)
        .copied()
        .collect();
    if exact.len() < FEWEST || !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let tolerance = THROUGH * scale;
    let mut best: Option<(Vec<usize>, Option<[f64; 2]>, f64)> = None;
    let mut consider = |members: Vec<usize>, base: Option<[f64; 2]>, residual: f64| {
        let better = match &best {
            None => true,
            Some((m, _, r)) => {
                members.len() > m.len() || (members.len() == m.len() && residual < *r)
            }
        };
        if members.len() >= FEWEST && better {
            best = Some((members, base, residual));
        }
    };
    for i in 0..exact.len() {
        for j in i + 1..exact.len() {
            let (a, b) = (exact[i].1.body_line, exact[j].1.body_line);
            match meeting_point(a, b) {
                Some(p) => {
                    let through: Vec<usize> = (0..exact.len())
                        .filter(|&k| off(exact[k].1.body_line, p) <= tolerance)
                        .collect();
                    let residual = through
                        .iter()
                        .map(|&k| off(exact[k].1.body_line, p))
                        .fold(0.0, f64::max);
                    consider(through, Some(p), residual);
                }
                None => {
                    let parallel: Vec<usize> = (0..exact.len())
                        .filter(|&k| turn(exact[k].1.body_line, a) <= PARALLEL)
                        .collect();
                    consider(parallel, None, 0.0);
                }
            }
        }
    }
    let (indices, base, residual) = best?;
    let members: Vec<PencilMember> = indices
        .iter()
        .map(|&k| {
            let (rank, c, methods) = exact[k];
            PencilMember {
                rank,
                family: c.family,
                body_line: c.body_line,
                methods: methods.to_vec(),
            }
        })
        .collect();
    let found_by = |method: &str| -> Vec<usize> {
        members
            .iter()
            .filter(|m| m.methods.contains(&method))
            .map(|m| m.rank)
            .collect()
    };
    let x_axis = [0.0, 1.0, 0.0];
    let first = members[0].body_line;
    let member = match base {
        Some(p) => off(x_axis, p) <= tolerance,
        None => turn(x_axis, first) <= PARALLEL,
    };
    let rank = ranked
        .iter()
        .find(|r| same_line(r.1.body_line, x_axis, tolerance))
        .map(|r| r.0);
    Some(Pencil {
        base_point: base,
        normal: base.is_none().then(|| {
            let n = first[0].hypot(first[1]);
            [first[0] / n, first[1] / n]
        }),
        normal_angles: span(members.iter().map(|m| m.body_line[1].atan2(m.body_line[0]))),
        residual: residual / scale,
        explicit: found_by("explicit"),
        implicit: found_by("implicit"),
        members,
        task_line: TaskLine {
            body_line: x_axis,
            member,
            rank,
        },
    })
}

/// Where the body lines `a` and `b` (`[cos β, sin β, l]`) meet; `None` when parallel.
fn meeting_point(a: [f64; 3], b: [f64; 3]) -> Option<[f64; 2]> {
    let det = a[0] * b[1] - a[1] * b[0];
    if det.abs() <= PARALLEL {
        return None;
    }
    Some([
        (a[2] * b[1] - a[1] * b[2]) / det,
        (a[0] * b[2] - a[2] * b[0]) / det,
    ])
}

/// The distance of the point `p` from the body line `line`.
fn off(line: [f64; 3], p: [f64; 2]) -> f64 {
    (line[0] * p[0] + line[1] * p[1] - line[2]).abs() / line[0].hypot(line[1])
}

/// The angle between the directions of two body lines, in `[0, π/2]`.
fn turn(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = (a[1].atan2(a[0]) - b[1].atan2(b[0])).rem_euclid(PI);
    d.min(PI - d)
}

/// Whether two body lines are one (either orientation of the normal).
fn same_line(a: [f64; 3], b: [f64; 3], tolerance: f64) -> bool {
    let na = a[0].hypot(a[1]);
    let nb = b[0].hypot(b[1]);
    let (a, b) = (
        [a[0] / na, a[1] / na, a[2] / na],
        [b[0] / nb, b[1] / nb, b[2] / nb],
    );
    [1.0, -1.0].iter().any(|s| {
        (a[0] - s * b[0]).abs() <= PARALLEL
            && (a[1] - s * b[1]).abs() <= PARALLEL
            && (a[2] - s * b[2]).abs() <= tolerance
    })
}

/// The smallest arc `[from, to]` of line directions (normal angles modulo π) holding all
/// of `angles`: the complement of the widest gap between neighbours.
fn span(angles: impl Iterator<Item = f64>) -> [f64; 2] {
    let mut folded: Vec<f64> = angles.map(|a| a.rem_euclid(PI)).collect();
    folded.sort_by(f64::total_cmp);
    let n = folded.len();
    if n == 0 {
        return [0.0, 0.0];
    }
    // The gap after each angle (the last one wraps to the first plus π).
    let (widest, _) = (0..n)
        .map(|i| {
            let next = if i + 1 < n {
                folded[i + 1]
            } else {
                folded[0] + PI
            };
            (i, next - folded[i])
        })
        .fold((n - 1, f64::NEG_INFINITY), |best, (i, g)| {
            if g > best.1 {
                (i, g)
            } else {
                best
            }
        });
    let from = folded[(widest + 1) % n];
    let to = folded[widest];
    [from, if to < from { to + PI } else { to }]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::TangentCurve;

    /// A ranked constraint of the tests: rank, the constraint, its methods.
    type Line = (usize, LineConstraint, Vec<&'static str>);

    fn ranked(rank: usize, beta: f64, l: f64, error: f64, methods: &[&'static str]) -> Line {
        let (s, c) = beta.sin_cos();
        let constraint = LineConstraint {
            family: "point",
            body_line: [c, s, l],
            fixed: TangentCurve::Point { point: [0.0, 0.0] },
            error,
        };
        (rank, constraint, methods.to_vec())
    }

    /// Lines through (1, 2) at normal angle β: `cos β + 2 sin β = l`.
    fn through(rank: usize, beta: f64, methods: &[&'static str]) -> Line {
        ranked(rank, beta, beta.cos() + 2.0 * beta.sin(), 1e-14, methods)
    }

    fn pencil_of(lines: &[Line], scale: f64) -> Option<Pencil> {
        let ranked: Vec<Ranked<'_>> = lines
            .iter()
            .map(|(r, c, m)| (*r, c, m.as_slice()))
            .collect();
        pencil(&ranked, scale)
    }

    #[test]
    fn three_exact_lines_through_one_point_are_a_pencil() {
        let lines = vec![
            through(1, 0.3, &["explicit"]),
            through(2, 2.9, &["implicit", "explicit"]),
            ranked(3, 1.0, 5.0, 1e-14, &["map"]),
            through(4, 1.2, &["least-squares"]),
            // Through the point but not exact.
            through(5, 2.0, &["map"]),
        ];
        let mut lines = lines;
        lines[4].1.error = 1e-3;
        let p = pencil_of(&lines, 2.0).unwrap();
        let [x, y] = p.base_point.unwrap();
        assert!((x - 1.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12, "{p:?}");
        let ranks: Vec<usize> = p.members.iter().map(|m| m.rank).collect();
        assert_eq!(ranks, [1, 2, 4]);
        assert_eq!(p.explicit, [1, 2]);
        assert_eq!(p.implicit, [2]);
        // The directions 0.3, 1.2 and 2.9 (= -0.24): the arc from 2.9 over π to 1.2.
        let [from, to] = p.normal_angles;
        assert!(
            (from - 2.9).abs() < 1e-12 && (to - (1.2 + PI)).abs() < 1e-12,
            "{from} {to}"
        );
        // The x-axis y = 0 misses (1, 2).
        assert!(!p.task_line.member && p.task_line.rank.is_none());
    }

    #[test]
    fn the_x_axis_is_named_when_it_is_a_member() {
        // Lines through (3, 0), the x-axis among them (β = π/2, l = 0).
        let at = |rank, beta: f64| ranked(rank, beta, 3.0 * beta.cos(), 1e-14, &["pencil"]);
        let lines = vec![at(1, 0.1), at(2, -std::f64::consts::FRAC_PI_2), at(3, 0.9)];
        let p = pencil_of(&lines, 1.0).unwrap();
        assert!(p.task_line.member);
        assert_eq!(p.task_line.rank, Some(2));
    }

    #[test]
    fn parallels_are_a_pencil_and_two_lines_are_not() {
        let lines = vec![
            ranked(1, 0.5, 0.0, 0.0, &["map"]),
            ranked(2, 0.5, 1.0, 0.0, &["map"]),
            ranked(3, 0.5 + PI, 2.0, 0.0, &["map"]),
        ];
        let p = pencil_of(&lines, 1.0).unwrap();
        assert!(p.base_point.is_none());
        let [c, s] = p.normal.unwrap();
        assert!((s.atan2(c) - 0.5).abs() < 1e-12);
        assert!(pencil_of(&lines[..2], 1.0).is_none());
    }
}
