//! Precision poses (Burmester theory): the body points whose positions in four or five
//! given poses lie on one circle, the textbook motion-generation task of chapter 7's "what
//! captures a motion task" (Burmester 1888; McCarthy, *Geometric Design of Linkages*,
//! ch. 4; Sandor and Erdman, *Advanced Mechanism Design*, ch. 8).
//!
//! A body point `p` is at `P_i = R_i p + d_i` in pose `i`. It is a *circle point* with
//! *centre point* `c` when every `P_i` is at one distance from `c`, i.e. `c` lies on the
//! perpendicular bisector of every `P_1 P_i`:
//!
//! - for fixed `p` the bisector equations `2 c · (P_i − P_1) = |P_i|² − |P_1|²` are linear
//!   in `c`; with four poses three of them in two unknowns are consistent exactly when the
//!   3 × 3 determinant of their rows vanishes, a cubic in `p`: the **circle-point curve**;
//! - for fixed `c` the same equations, `2 p · (R_iᵀ(d_i − c) − R_1ᵀ(d_1 − c)) =
//!   |d_1 − c|² − |d_i − c|²`, are linear in `p`; their determinant is a cubic in `c`: the
//!   **centre-point curve**;
//! - with five poses the circle points are the common points of two circle-point curves
//!   (poses 1234 and 1235), up to four real **Burmester points**, each with its centre.
//!
//! The curves are sampled by contouring their determinant on a grid (each crossing found on
//! its grid edge by bisection), the Burmester points by Newton's method from the grid cells
//! where both determinants change sign; every point found is kept only when its positions
//! lie on one circle (or one line: a centre at infinity, a slider) to rounding. All of it is
//! computed in coordinates centred on the frame origin's path and divided by the motion
//! size, so tasks at any scale give the same answer.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::identify::{circle_or_arc, constraint_error, FixedCurve, PointConstraint};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::motion::Motion;
use crate::shape::curve::rms_radius;

/// Grid points per side on which each curve is contoured.
pub const CURVE_GRID: usize = 240;
/// Grid points per side of the search for five-pose Burmester points.
pub const POINT_GRID: usize = 300;
/// A point's positions lie on one circle when the RMS distance from their fitted circle is
/// at most this fraction of the motion size.
const ON_CIRCLE: f64 = 1e-8;
/// Centres farther than this many motion sizes are at infinity: the point is a slider's.
const FAR: f64 = 1e4;
/// Burmester points closer than this (normalized) are one.
const SAME: f64 = 1e-6;

/// One branch of a sampled curve: each sample's circle point (moving frame) and its centre
/// point (fixed frame), in order along the branch.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurveBranch {
    /// Circle points, moving frame.
    pub circle_points: Vec<[f64; 2]>,
    /// The centre point of each circle point, fixed frame.
    pub centers: Vec<[f64; 2]>,
}

/// The Burmester analysis of a task of four or five poses (`burmester` in the JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BurmesterReport {
    /// Poses of the task (4 or 5).
    pub poses: usize,
    /// Body region (moving frame) the circle-point curve is sampled over.
    pub body_region: [f64; 4],
    /// Fixed-frame region the centre-point curve is sampled over.
    pub fixed_region: [f64; 4],
    /// Four poses: the circle-point curve sampled over `body_region`, branch by branch, each
    /// sample with its centre. Empty for five poses.
    pub circle_point_curve: Vec<CurveBranch>,
    /// Four poses: the centre-point curve sampled over `fixed_region`, each sample with its
    /// circle point. Empty for five poses.
    pub center_point_curve: Vec<CurveBranch>,
    /// Five poses: every real Burmester point found, as the constraint it makes (a circle
    /// or arc about its centre point, or a line when the centre is at infinity). Empty for
    /// four poses.
    pub points: Vec<PointConstraint>,
}

/// The poses in normalized coordinates: origin at the centroid `m` of the frame origin's
/// path, lengths divided by its RMS radius `s`, so that `P'_i = R_i p' + d'_i` with
/// `p' = p / s`, `d'_i = (d_i − m) / s`.
struct Normalized {
    rotations: Vec<(f64, f64)>,
    translations: Vec<Point>,
    center: Point,
    scale: f64,
}

impl Normalized {
    fn new(motion: &Motion) -> Result<Normalized> {
        let origins = motion.trajectory(Point::origin());
        let scale = rms_radius(&origins);
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(Error::Degenerate(
                "precision poses whose frame origin does not move have no motion size".into(),
            ));
        }
        let n = origins.len() as f64;
        let center = origins
            .iter()
            .fold(Point::origin(), |s, q| s + q.coords / n);
        Ok(Normalized {
            rotations: motion.poses().iter().map(|p| p.theta.sin_cos()).collect(),
            translations: origins
                .iter()
                .map(|q| Point::from((q - center) / scale))
                .collect(),
            center,
            scale,
        })
    }

    /// Pose `i`'s position of the normalized body point `p`.
    fn position(&self, i: usize, p: Point) -> Point {
        let (s, c) = self.rotations[i];
        let d = self.translations[i];
        Point::new(c * p.x - s * p.y + d.x, s * p.x + c * p.y + d.y)
    }

    /// The circle-point determinant of poses `idx`: zero when the four positions of `p`
    /// are concyclic (or collinear).
    fn circle_det(&self, p: Point, idx: [usize; 4]) -> f64 {
        let q0 = self.position(idx[0], p);
        let rows = idx[1..].iter().map(|&i| {
            let q = self.position(i, p);
            let d = q - q0;
            [d.x, d.y, d.dot(&(q.coords + q0.coords))]
        });
        det3(rows.collect::<Vec<_>>().as_slice())
    }

    /// The row of the centre point `c`'s linear equation in the circle point for pose `i`
    /// relative to pose `i0`: `p · u = w`.
    fn center_row(&self, c: Point, i0: usize, i: usize) -> [f64; 3] {
        let turned_back = |k: usize| {
            let (s, co) = self.rotations[k];
            let v = self.translations[k] - c;
            (
                nalgebra::Vector2::new(co * v.x + s * v.y, -s * v.x + co * v.y),
                v.norm_squared(),
            )
        };
        let (a0, n0) = turned_back(i0);
        let (a, n) = turned_back(i);
        let u = (a - a0) * 2.0;
        [u.x, u.y, n0 - n]
    }

    /// The centre-point determinant of poses `idx`: zero when some body point's four
    /// positions are at one distance from `c`.
    fn center_det(&self, c: Point, idx: [usize; 4]) -> f64 {
        let rows: Vec<[f64; 3]> = idx[1..]
            .iter()
            .map(|&i| self.center_row(c, idx[0], i))
            .collect();
        det3(&rows)
    }

    /// The circle point of the centre point `c` (least squares over poses `idx`).
    fn circle_point_of(&self, c: Point, idx: &[usize]) -> Option<Point> {
        let rows: Vec<[f64; 3]> = idx[1..]
            .iter()
            .map(|&i| self.center_row(c, idx[0], i))
            .collect();
        solve2(&rows)
    }

    /// The centre of the circle through the positions of `p` in poses `idx` (least squares
    /// on the perpendicular bisectors), `None` when they are collinear.
    fn center_of(&self, p: Point, idx: &[usize]) -> Option<Point> {
        let q0 = self.position(idx[0], p);
        let rows: Vec<[f64; 3]> = idx[1..]
            .iter()
            .map(|&i| {
                let q = self.position(i, p);
                let d = q - q0;
                [2.0 * d.x, 2.0 * d.y, d.dot(&(q.coords + q0.coords))]
            })
            .collect();
        solve2(&rows)
    }

    fn body(&self, p: Point) -> [f64; 2] {
        [p.x * self.scale, p.y * self.scale]
    }

    fn fixed(&self, c: Point) -> [f64; 2] {
        [
            c.x * self.scale + self.center.x,
            c.y * self.scale + self.center.y,
        ]
    }
}

/// The determinant of three rows.
fn det3(r: &[[f64; 3]]) -> f64 {
    r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
}

/// The least-squares solution `x` of the rows `a · x = b` (`[a0, a1, b]`); `None` when
/// the normal equations are singular.
fn solve2(rows: &[[f64; 3]]) -> Option<Point> {
    let (mut aa, mut ab, mut bb, mut ar, mut br) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for r in rows {
        aa += r[0] * r[0];
        ab += r[0] * r[1];
        bb += r[1] * r[1];
        ar += r[0] * r[2];
        br += r[1] * r[2];
    }
    let det = aa * bb - ab * ab;
    if det.is_nan() || det.abs() <= 1e-14 * (aa * bb).max(f64::MIN_POSITIVE) {
        return None;
    }
    let x = Point::new((bb * ar - ab * br) / det, (aa * br - ab * ar) / det);
    (x.x.is_finite() && x.y.is_finite()).then_some(x)
}

/// The zero set of `f` over the square `[x0, y0, x1, y1]`, contoured on a `grid` × `grid`
/// lattice (marching squares; each crossing found on its edge by bisection, saddle cells
/// resolved by the cell centre's sign): polylines, in order along each branch.
fn contour(f: &dyn Fn(Point) -> f64, region: [f64; 4], grid: usize) -> Vec<Vec<Point>> {
    let n = grid.max(2);
    let at = |ix: usize, iy: usize| {
        Point::new(
            region[0] + (region[2] - region[0]) * ix as f64 / (n - 1) as f64,
            region[1] + (region[3] - region[1]) * iy as f64 / (n - 1) as f64,
        )
    };
    let values: Vec<f64> = (0..n * n).map(|k| f(at(k % n, k / n))).collect();
    let sign = |v: f64| v >= 0.0;
    // Crossing on an edge: horizontal edges (ix, iy)-(ix+1, iy) are 0.., vertical ones
    // (ix, iy)-(ix, iy+1) follow.
    let horizontal = (n - 1) * n;
    let edge_ends = |e: usize| {
        if e < horizontal {
            let (ix, iy) = (e % (n - 1), e / (n - 1));
            ((ix, iy), (ix + 1, iy))
        } else {
            let e = e - horizontal;
            let (ix, iy) = (e % n, e / n);
            ((ix, iy), (ix, iy + 1))
        }
    };
    let mut roots: std::collections::HashMap<usize, Point> = std::collections::HashMap::new();
    let mut root = |e: usize| -> Option<Point> {
        if let Some(p) = roots.get(&e) {
            return Some(*p);
        }
        let ((ax, ay), (bx, by)) = edge_ends(e);
        let (va, vb) = (values[ay * n + ax], values[by * n + bx]);
        if !(va.is_finite() && vb.is_finite()) || sign(va) == sign(vb) {
            return None;
        }
        let (mut a, mut b) = (at(ax, ay), at(bx, by));
        let sa = sign(va);
        for _ in 0..40 {
            let m = Point::from((a.coords + b.coords) * 0.5);
            let vm = f(m);
            if !vm.is_finite() {
                break;
            }
            if sign(vm) == sa {
                a = m;
            } else {
                b = m;
            }
        }
        let p = Point::from((a.coords + b.coords) * 0.5);
        roots.insert(e, p);
        Some(p)
    };
    let h = |ix: usize, iy: usize| iy * (n - 1) + ix;
    let v = |ix: usize, iy: usize| horizontal + iy * n + ix;
    let mut links: std::collections::HashMap<usize, Vec<usize>> = std::collections::HashMap::new();
    for iy in 0..n - 1 {
        for ix in 0..n - 1 {
            // Edges counter-clockwise: bottom, right, top, left.
            let edges = [h(ix, iy), v(ix + 1, iy), h(ix, iy + 1), v(ix, iy)];
            let crossed: Vec<usize> = edges.into_iter().filter(|&e| root(e).is_some()).collect();
            let pairs: Vec<(usize, usize)> = match crossed.len() {
                2 => vec![(crossed[0], crossed[1])],
                4 => {
                    let c = Point::from((at(ix, iy).coords + at(ix + 1, iy + 1).coords) * 0.5);
                    // The centre has the bottom-left corner's sign: that corner is cut off
                    // alone by the other pairing.
                    if sign(f(c)) == sign(values[iy * n + ix]) {
                        vec![(crossed[0], crossed[1]), (crossed[2], crossed[3])]
                    } else {
                        vec![(crossed[3], crossed[0]), (crossed[1], crossed[2])]
                    }
                }
                _ => Vec::new(),
            };
            for (a, b) in pairs {
                links.entry(a).or_default().push(b);
                links.entry(b).or_default().push(a);
            }
        }
    }
    // Walk the chains: open ones from an end first, then the closed loops.
    let mut keys: Vec<usize> = links.keys().copied().collect();
    keys.sort_unstable();
    let mut used: std::collections::HashSet<usize> = std::collections::HashSet::new();
    let mut out = Vec::new();
    let starts: Vec<usize> = keys
        .iter()
        .copied()
        .filter(|k| links[k].len() == 1)
        .chain(keys.iter().copied())
        .collect();
    for start in starts {
        if used.contains(&start) {
            continue;
        }
        let mut chain = vec![start];
        used.insert(start);
        let mut at_edge = start;
        while let Some(&next) = links[&at_edge].iter().find(|e| !used.contains(*e)) {
            used.insert(next);
            chain.push(next);
            at_edge = next;
        }
        // A closed loop returns to its start.
        if chain.len() > 2 && links[&at_edge].contains(&start) {
            chain.push(start);
        }
        if chain.len() >= 2 {
            out.push(chain.iter().filter_map(|e| roots.get(e).copied()).collect());
        }
    }
    out
}

/// Projects `x` onto the zero set of `f` by Newton steps along the gradient
/// (central differences of step `h`); `None` when it does not converge.
fn project(f: &dyn Fn(Point) -> f64, x: Point, h: f64) -> Option<Point> {
    let mut p = x;
    for _ in 0..20 {
        let v = f(p);
        let gx = (f(p + nalgebra::Vector2::new(h, 0.0)) - f(p - nalgebra::Vector2::new(h, 0.0)))
            / (2.0 * h);
        let gy = (f(p + nalgebra::Vector2::new(0.0, h)) - f(p - nalgebra::Vector2::new(0.0, h)))
            / (2.0 * h);
        let g2 = gx * gx + gy * gy;
        if !(g2 > 0.0 && g2.is_finite() && v.is_finite()) {
            return None;
        }
        let step = nalgebra::Vector2::new(gx, gy) * (v / g2);
        p -= step;
        if step.norm() <= 1e-13 * (1.0 + p.coords.norm()) {
            return Some(p);
        }
    }
    (f(p).abs() <= 1e-9).then_some(p)
}

/// Refines a contoured polyline until every segment's midpoint, projected onto the
/// curve, is within `tol` of the chord (at most [`REFINE_DEPTH`] halvings), so the
/// polyline follows the curve to `tol` where marching squares cut corners.
fn refine(f: &dyn Fn(Point) -> f64, line: &[Point], tol: f64, h: f64) -> Vec<Point> {
    fn split(
        f: &dyn Fn(Point) -> f64,
        a: Point,
        b: Point,
        tol: f64,
        h: f64,
        depth: usize,
        out: &mut Vec<Point>,
    ) {
        let m = Point::from((a.coords + b.coords) * 0.5);
        if depth < REFINE_DEPTH {
            if let Some(q) = project(f, m, h) {
                if (q - m).norm() > tol && (q - m).norm() < (b - a).norm() {
                    split(f, a, q, tol, h, depth + 1, out);
                    split(f, q, b, tol, h, depth + 1, out);
                    return;
                }
            }
        }
        out.push(b);
    }
    let mut out: Vec<Point> = line.iter().take(1).copied().collect();
    for w in line.windows(2) {
        split(f, w[0], w[1], tol, h, 0, &mut out);
    }
    out
}

/// Halvings of a contour segment by [`refine`].
const REFINE_DEPTH: usize = 6;
/// Largest gap between a refined polyline and its curve (normalized: of the motion size).
const CURVE_TOLERANCE: f64 = 5e-4;

/// The square of half-side `factor` × the region's half-diagonal about its centre.
fn widened(region: [f64; 4], factor: f64) -> [f64; 4] {
    let (cx, cy) = (0.5 * (region[0] + region[2]), 0.5 * (region[1] + region[3]));
    let h = factor * 0.5 * (region[2] - region[0]).hypot(region[3] - region[1]);
    [cx - h, cy - h, cx + h, cy + h]
}

/// The Burmester analysis of a task of 4 or 5 poses over the body region `region`
/// (moving frame, real coordinates); `None` for other pose counts.
///
/// [`Error::Degenerate`] when the frame origin does not move.
pub fn burmester(motion: &Motion, region: [f64; 4]) -> Result<Option<BurmesterReport>> {
    let count = motion.poses().len();
    if !(4..=5).contains(&count) {
        return Ok(None);
    }
    let norm = Normalized::new(motion)?;
    let s = norm.scale;
    let body = [region[0] / s, region[1] / s, region[2] / s, region[3] / s];
    // Fixed region: twice the reach of the body region's corners over the poses.
    let corners = [
        Point::new(body[0], body[1]),
        Point::new(body[2], body[1]),
        Point::new(body[0], body[3]),
        Point::new(body[2], body[3]),
    ];
    let reach = (0..count)
        .flat_map(|i| corners.iter().map(move |&c| (i, c)))
        .map(|(i, c)| norm.position(i, c).coords.norm())
        .fold(0.0, f64::max);
    let fixed = [-2.0 * reach, -2.0 * reach, 2.0 * reach, 2.0 * reach];
    let real = |r: [f64; 4]| {
        let a = norm.fixed(Point::new(r[0], r[1]));
        let b = norm.fixed(Point::new(r[2], r[3]));
        [a[0], a[1], b[0], b[1]]
    };
    let mut report = BurmesterReport {
        poses: count,
        body_region: region,
        fixed_region: real(fixed),
        circle_point_curve: Vec::new(),
        center_point_curve: Vec::new(),
        points: Vec::new(),
    };
    let all = [0, 1, 2, 3];
    if count == 4 {
        let circle = |p: Point| norm.circle_det(p, all);
        let h = 1e-7 * (body[2] - body[0]);
        report.circle_point_curve = contour(&circle, body, CURVE_GRID)
            .into_iter()
            .map(|line| refine(&circle, &line, CURVE_TOLERANCE, h))
            .flat_map(|line| branches(&line, |p| norm.center_of(p, &all).map(|c| (p, c))))
            .map(|pairs| CurveBranch {
                circle_points: pairs.iter().map(|(p, _)| norm.body(*p)).collect(),
                centers: pairs.iter().map(|(_, c)| norm.fixed(*c)).collect(),
            })
            .collect();
        let center = |c: Point| norm.center_det(c, all);
        let h = 1e-7 * (fixed[2] - fixed[0]);
        report.center_point_curve = contour(&center, fixed, CURVE_GRID)
            .into_iter()
            .map(|line| refine(&center, &line, CURVE_TOLERANCE, h))
            .flat_map(|line| branches(&line, |c| norm.circle_point_of(c, &all).map(|p| (p, c))))
            .map(|pairs| CurveBranch {
                circle_points: pairs.iter().map(|(p, _)| norm.body(*p)).collect(),
                centers: pairs.iter().map(|(_, c)| norm.fixed(*c)).collect(),
            })
            .collect();
    } else {
        let points = burmester_points(&norm, widened(body, 2.0));
        report.points = points
            .into_iter()
            .filter_map(|p| constraint_of(motion, &norm, p))
            .collect();
    }
    Ok(Some(report))
}

/// Splits a sampled polyline where its pairing fails or its centres run off to infinity
/// (the curve's asymptotes), keeping pieces of at least two samples.
fn branches(
    line: &[Point],
    pair: impl Fn(Point) -> Option<(Point, Point)>,
) -> Vec<Vec<(Point, Point)>> {
    let mut out: Vec<Vec<(Point, Point)>> = vec![Vec::new()];
    for &q in line {
        match pair(q).filter(|(p, c)| p.coords.norm() < FAR && c.coords.norm() < FAR) {
            Some(pc) => {
                if let Some(last) = out.last_mut() {
                    last.push(pc);
                }
            }
            None => out.push(Vec::new()),
        }
    }
    out.retain(|b| b.len() >= 2);
    out
}

/// The five-pose Burmester points (normalized body points) in `region`: Newton's method on
/// the circle-point determinants of poses 1234 and 1235 from every cell where both change
/// sign, kept when all five positions lie on one circle or line.
fn burmester_points(norm: &Normalized, region: [f64; 4]) -> Vec<Point> {
    let n = POINT_GRID;
    let at = |ix: usize, iy: usize| {
        Point::new(
            region[0] + (region[2] - region[0]) * ix as f64 / (n - 1) as f64,
            region[1] + (region[3] - region[1]) * iy as f64 / (n - 1) as f64,
        )
    };
    let fa = |p: Point| norm.circle_det(p, [0, 1, 2, 3]);
    let fb = |p: Point| norm.circle_det(p, [0, 1, 2, 4]);
    let va: Vec<f64> = (0..n * n).map(|k| fa(at(k % n, k / n))).collect();
    let vb: Vec<f64> = (0..n * n).map(|k| fb(at(k % n, k / n))).collect();
    let changes = |v: &[f64], ix: usize, iy: usize| {
        let c = [
            v[iy * n + ix],
            v[iy * n + ix + 1],
            v[(iy + 1) * n + ix],
            v[(iy + 1) * n + ix + 1],
        ];
        c.iter().any(|x| *x >= 0.0) && c.iter().any(|x| *x < 0.0)
    };
    let mut found: Vec<Point> = Vec::new();
    for iy in 0..n - 1 {
        for ix in 0..n - 1 {
            // Where one curve crosses this cell and the other this cell or a neighbour
            // (two curves meeting at a shallow angle may cross different cells).
            let near = |v: &[f64]| {
                (iy.saturating_sub(1)..(iy + 2).min(n - 1)).any(|jy| {
                    (ix.saturating_sub(1)..(ix + 2).min(n - 1)).any(|jx| changes(v, jx, jy))
                })
            };
            if !(changes(&va, ix, iy) && near(&vb)) {
                continue;
            }
            let start = Point::from((at(ix, iy).coords + at(ix + 1, iy + 1).coords) * 0.5);
            let Some(p) = newton(&fa, &fb, start) else {
                continue;
            };
            if found
                .iter()
                .any(|q| (q - p).norm() <= SAME * (1.0 + p.coords.norm()))
            {
                continue;
            }
            if on_one_circle(norm, p) {
                found.push(p);
            }
        }
    }
    found
}

/// Newton's method on `(fa, fb) = 0` from `start` (central-difference Jacobian).
fn newton(fa: &dyn Fn(Point) -> f64, fb: &dyn Fn(Point) -> f64, start: Point) -> Option<Point> {
    let mut p = start;
    for _ in 0..60 {
        let (a, b) = (fa(p), fb(p));
        let h = 1e-6 * (1.0 + p.coords.norm());
        let dx = nalgebra::Vector2::new(h, 0.0);
        let dy = nalgebra::Vector2::new(0.0, h);
        let j = [
            (fa(p + dx) - fa(p - dx)) / (2.0 * h),
            (fa(p + dy) - fa(p - dy)) / (2.0 * h),
            (fb(p + dx) - fb(p - dx)) / (2.0 * h),
            (fb(p + dy) - fb(p - dy)) / (2.0 * h),
        ];
        let det = j[0] * j[3] - j[1] * j[2];
        if !(det.is_finite() && det != 0.0) {
            return None;
        }
        let step = nalgebra::Vector2::new((j[3] * a - j[1] * b) / det, (j[0] * b - j[2] * a) / det);
        p -= step;
        if !(p.x.is_finite() && p.y.is_finite()) || p.coords.norm() > FAR {
            return None;
        }
        if step.norm() <= 1e-14 * (1.0 + p.coords.norm()) {
            break;
        }
    }
    Some(p)
}

/// Whether the five positions of the normalized body point `p` lie on one circle or one
/// line, to [`ON_CIRCLE`] (the motion size is 1 here); no two of them may coincide (a
/// point at a pole is not a circle point of all five poses).
fn on_one_circle(norm: &Normalized, p: Point) -> bool {
    let count = norm.rotations.len();
    let qs: Vec<Point> = (0..count).map(|i| norm.position(i, p)).collect();
    for i in 0..count {
        for j in i + 1..count {
            if (qs[i] - qs[j]).norm() <= 1e-6 {
                return false;
            }
        }
    }
    let idx: Vec<usize> = (0..count).collect();
    let rms = |d: Vec<f64>| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    if let Some(c) = norm.center_of(p, &idx).filter(|c| c.coords.norm() < FAR) {
        let r = qs.iter().map(|q| (q - c).norm()).sum::<f64>() / count as f64;
        if rms(qs.iter().map(|q| (q - c).norm() - r).collect()) <= ON_CIRCLE {
            return true;
        }
    }
    line_through(&qs)
        .is_some_and(|(a, d)| rms(qs.iter().map(|q| cross(q - a, d)).collect()) <= ON_CIRCLE)
}

fn cross(a: nalgebra::Vector2<f64>, b: nalgebra::Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The least-squares line through `qs`: its centroid and unit direction.
fn line_through(qs: &[Point]) -> Option<(Point, nalgebra::Vector2<f64>)> {
    let n = qs.len() as f64;
    let m = qs.iter().fold(Point::origin(), |s, q| s + q.coords / n);
    let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
    for q in qs {
        let d = q - m;
        xx += d.x * d.x;
        xy += d.x * d.y;
        yy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * xy).atan2(xx - yy);
    let d = nalgebra::Vector2::new(angle.cos(), angle.sin());
    (xx + yy > 0.0).then_some((m, d))
}

/// The constraint the Burmester point `p` (normalized) makes, in real coordinates: a circle
/// or arc about its centre, or a line when the centre is at infinity.
fn constraint_of(motion: &Motion, norm: &Normalized, p: Point) -> Option<PointConstraint> {
    let idx: Vec<usize> = (0..norm.rotations.len()).collect();
    let body = norm.body(p);
    let body_point = Point::new(body[0], body[1]);
    let center = norm.center_of(p, &idx).filter(|c| c.coords.norm() < FAR);
    let constraint = match center {
        Some(c) => {
            let centre = norm.fixed(c);
            let centre = Point::new(centre[0], centre[1]);
            let path = motion.trajectory(body_point);
            let radius = path.iter().map(|q| (q - centre).norm()).sum::<f64>() / path.len() as f64;
            circle_or_arc(motion, body_point, centre, radius)
        }
        None => {
            let (a, d) = line_through(&motion.trajectory(body_point))?;
            let mut direction = [d.x, d.y];
            if direction[0] < 0.0 || (direction[0] == 0.0 && direction[1] < 0.0) {
                direction = [-direction[0], -direction[1]];
            }
            let mut c = PointConstraint {
                family: "line",
                body_point: body,
                fixed: FixedCurve::Line {
                    point: [a.x, a.y],
                    direction,
                },
                error: 0.0,
                undetermined: false,
            };
            c.error = constraint_error(motion, &c);
            c
        }
    };
    constraint.error.is_finite().then_some(constraint)
}

/// The centre-point determinant of the first four poses of `motion` at the fixed-frame
/// point `c`, over its magnitude near `c` — zero on the centre-point curve. For tests and
/// benchmarks that check a reported curve.
pub fn center_point_residual(motion: &Motion, c: [f64; 2]) -> Result<f64> {
    let norm = Normalized::new(motion)?;
    let q = Point::new(
        (c[0] - norm.center.x) / norm.scale,
        (c[1] - norm.center.y) / norm.scale,
    );
    Ok(norm.center_det(q, [0, 1, 2, 3]))
}

/// Poses as given: a helper for callers that hold plain poses.
pub fn precision_motion(poses: &[Pose]) -> Result<Motion> {
    Motion::new(poses.to_vec(), false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::{Branch, FourBar};

    /// A crank-rocker's coupler frame (origin at `A`, x toward `B`) at the crank angles
    /// `angles`.
    fn coupler_poses(linkage: &FourBar, angles: &[f64]) -> Vec<Pose> {
        angles
            .iter()
            .map(|&a| {
                let at = linkage.position(a, Branch::Minus).unwrap();
                let ab = at.b - at.a;
                Pose::new(at.a.x, at.a.y, ab.y.atan2(ab.x))
            })
            .collect()
    }

    fn linkage() -> FourBar {
        FourBar::new(
            [Point::new(0.0, 0.0), Point::new(3.8, 0.0)],
            2.4,
            5.0,
            4.6,
            [0.0, 0.0],
        )
        .unwrap()
    }

    /// The circle through three points, by the slow route: intersecting two bisectors.
    fn circumcentre(a: Point, b: Point, c: Point) -> Point {
        let (d1, d2) = (b - a, c - a);
        let (m1, m2) = (a + d1 * 0.5, a + d2 * 0.5);
        // m1 + t n1 = m2 + u n2, n = perpendicular.
        let (n1, n2) = (
            nalgebra::Vector2::new(-d1.y, d1.x),
            nalgebra::Vector2::new(-d2.y, d2.x),
        );
        let det = n1.x * (-n2.y) - n1.y * (-n2.x);
        let r = m2 - m1;
        let t = (r.x * (-n2.y) - r.y * (-n2.x)) / det;
        m1 + n1 * t
    }

    #[test]
    fn every_sample_of_the_four_pose_curves_is_a_circle_point_and_the_pivots_are_on_them() {
        let l = linkage();
        let poses = coupler_poses(&l, &[0.3, 1.1, 2.0, 3.2]);
        let motion = precision_motion(&poses).unwrap();
        let scale = rms_radius(&motion.trajectory(Point::origin()));
        let region = [-3.0 * scale, -3.0 * scale, 3.0 * scale, 3.0 * scale];
        let report = burmester(&motion, region).unwrap().unwrap();
        assert!(!report.circle_point_curve.is_empty() && !report.center_point_curve.is_empty());
        // Oracle: the circle through three of a sample's positions passes through the
        // fourth, and its centre is the sample's centre.
        for branch in report
            .circle_point_curve
            .iter()
            .chain(&report.center_point_curve)
        {
            for (p, c) in branch.circle_points.iter().zip(&branch.centers) {
                let qs = motion.trajectory(Point::new(p[0], p[1]));
                let m = circumcentre(qs[0], qs[1], qs[2]);
                let r = (qs[0] - m).norm();
                assert!(
                    ((qs[3] - m).norm() - r).abs() < 1e-6 * r.max(scale),
                    "{p:?} {c:?}"
                );
                assert!((m - Point::new(c[0], c[1])).norm() < 1e-6 * r.max(scale));
            }
        }
        // The generating pivots (3.8, 0) and (0, 0) lie on the centre-point curve, and the
        // pins (0, 0), (5, 0) on the circle-point curve.
        let near = |curve: &[CurveBranch], q: [f64; 2], fixed: bool| {
            curve
                .iter()
                .flat_map(|b| if fixed { &b.centers } else { &b.circle_points })
                .map(|x| (x[0] - q[0]).hypot(x[1] - q[1]))
                .fold(f64::INFINITY, f64::min)
        };
        for pivot in [[0.0, 0.0], [3.8, 0.0]] {
            let d = near(&report.center_point_curve, pivot, true);
            assert!(d < 0.02 * scale, "pivot {pivot:?} {d}");
            assert!(center_point_residual(&motion, pivot).unwrap().abs() < 1e-9);
        }
        for pin in [[0.0, 0.0], [5.0, 0.0]] {
            let d = near(&report.circle_point_curve, pin, false);
            assert!(d < 0.02 * scale, "pin {pin:?} {d}");
        }
    }

    #[test]
    fn five_poses_of_a_four_bar_give_its_pins_among_the_burmester_points() {
        let l = linkage();
        let poses = coupler_poses(&l, &[0.2, 0.9, 1.7, 2.6, 3.5]);
        let motion = precision_motion(&poses).unwrap();
        let scale = rms_radius(&motion.trajectory(Point::origin()));
        let region = [-3.0 * scale, -3.0 * scale, 3.0 * scale, 3.0 * scale];
        let report = burmester(&motion, region).unwrap().unwrap();
        assert!(
            report.points.len() >= 2 && report.points.len() <= 4,
            "{report:?}"
        );
        for (pin, pivot) in [([0.0, 0.0], [0.0, 0.0]), ([5.0, 0.0], [3.8, 0.0])] {
            let found = report
                .points
                .iter()
                .find(|c| (c.body_point[0] - pin[0]).hypot(c.body_point[1] - pin[1]) < 1e-6);
            let c = found.unwrap_or_else(|| panic!("pin {pin:?} not in {:?}", report.points));
            let (FixedCurve::Circle { center, .. } | FixedCurve::Arc { center, .. }) = c.fixed
            else {
                panic!("{c:?}")
            };
            assert!((center[0] - pivot[0]).hypot(center[1] - pivot[1]) < 1e-6);
        }
        // Every point found is exact through the five poses (an independent fit).
        for c in &report.points {
            assert!(c.error < 1e-8, "{c:?}");
        }
    }

    #[test]
    fn the_answer_does_not_depend_on_the_task_scale() {
        let l = linkage();
        let base = coupler_poses(&l, &[0.2, 0.9, 1.7, 2.6, 3.5]);
        for k in [1e-12, 1e12] {
            let poses: Vec<Pose> = base
                .iter()
                .map(|p| Pose::new(k * p.x + 3.0 * k, k * p.y, p.theta))
                .collect();
            let motion = precision_motion(&poses).unwrap();
            let scale = rms_radius(&motion.trajectory(Point::origin()));
            let region = [-3.0 * scale, -3.0 * scale, 3.0 * scale, 3.0 * scale];
            let report = burmester(&motion, region).unwrap().unwrap();
            assert!(
                report.points.iter().any(|c| {
                    (c.body_point[0] - 5.0 * k).abs() < 1e-6 * k && c.body_point[1].abs() < 1e-6 * k
                }),
                "{k}: {:?}",
                report.points
            );
        }
    }
}
