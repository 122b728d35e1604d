//! The explicit least-squares method of chapter 10.3 (eqs. 10.15–10.26): match the lines a
//! body line passes through over a motion against an ordered set of template lines of a
//! constraint curve, up to an equiform displacement of the template, with a direct search
//! over the shift that pairs poses with template lines.
//!
//! # Notation and the corrected equations
//!
//! Pose `i` (`i = 0..N−1`) rotates by `θ_i` and translates by `d_i`. The body line `(β, l)`
//! is placed (eq. 10.1) at normal angle `β + θ_i` with offset `o_i = l + n(β + θ_i)·d_i`,
//! `n(a) = (cos a, sin a)`. The template is `N` ordered lines `g_j = (η_j, g_j)` of a curve in
//! its own frame; the equiform displacement `(ξ, λ, c)` (rotation, scale, translation of
//! the template's points, eq. 10.12 with `κ = λ`, see [`Line::transformed_equiform`]) maps
//! one to normal angle `η + ξ` and offset `λ g + c·n(η + ξ)`.
//!
//! For shift `n`, pose `i` is paired with template line `j = (i + n) mod N` (eq. 10.14),
//! and eq. 10.17 becomes, with the pose rotation the printed translation terms lack,
//!
//! `δ²_{i,n} = (o_i − λ g_j − c·n(η_j + ξ))² + 2 − 2 cos(β + θ_i − ξ − η_j)`,
//!
//! whose mean over the poses is `S` (eq. 10.20). The angle term depends on `φ = β − ξ`
//! only, and its stationarity condition (eq. 10.23) gives in closed form
//! `φ = −atan2(Σ sin(θ_i − η_j), Σ cos(θ_i − η_j))`. With `φ` fixed, write `u = n(β)`,
//! `c' = R(−β) c` and `D_i = R(−θ_i) d_i`: then `n(β + θ_i)·d_i = u·D_i`,
//! `c·n(η_j + ξ) = c'·n(η_j − φ)`, and the offset residual is linear,
//! `r_i = A_iᵀ X + D_iᵀ u` with `X = (l, λ, c'_x, c'_y)` (eq. 10.19) and
//! `A_i = (1, −g_j, −cos(η_j − φ), −sin(η_j − φ))` (eq. 10.18). Eliminating `X`
//! (eq. 10.22), `X = −(Σ A Aᵀ)⁺ (Σ A D_iᵀ) u`, leaves `Σ r_i² = uᵀ Q u` with the symmetric
//! 2×2 `Q = Σ D Dᵀ − (Σ D Aᵀ)(Σ A Aᵀ)⁺(Σ A Dᵀ)` (eq. 10.26, which the reference prints with a
//! transpose for the inverse); eq. 10.25 is then solved by the eigenvector of `Q`'s
//! smallest eigenvalue. Its sign is chosen to make `λ > 0`: flipping `u` gives the same
//! placed lines with opposite orientation, `(β + π, −l, ξ + π, −λ, c)`.
//!
//! `(Σ A Aᵀ)⁺` is a pseudo-inverse: for a circle or point template `g_j` is (up to the
//! `cos`/`sin` columns) constant, `l` and `λ` are not separable, and the minimum-norm
//! solution is taken (the parallel-line degeneracy of the [module](super) documentation).
//!
//! The closed form is exact for the angle term and for the offsets at that `φ`, but not
//! the joint minimum of `S`; the best candidates of the shift search are polished by
//! Levenberg–Marquardt on all six parameters `(β, l, ξ, λ, c)` with the same `δ` residuals
//! (offset and angle parts).

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix2, Matrix4, Matrix4x2, SVector, Vector2, Vector4};

use super::{LineConstraint, TangentCurve};
use crate::error::{Error, Result};
use crate::identify::least_squares::levenberg_marquardt;
use crate::identify::motion_scale;
use crate::kinematics::geom::{Line, Pose};
use crate::kinematics::motion::Motion;

/// Fewest poses a fit accepts: the closed form has four linear unknowns besides `β`.
const MIN_POSES: usize = 3;
/// How many of the best closed-form candidates are polished.
const POLISHED: usize = 4;
/// Smallest placed ellipse (semi-minor axis, times the motion size) [`explicit_constraint`]
/// accepts.
const MIN_SIZE: f64 = 1e-6;
/// Most restarts of the polish.
const RESTARTS: usize = 200;

/// The six parameters `(β, l, ξ, λ, c_x, c_y)`.
type Params = SVector<f64, 6>;

/// One explicit fit.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ExplicitFit {
    /// The body line `(β, l)`, moving frame.
    pub line: Line,
    /// The template's rotation `ξ`, radians.
    pub rotation: f64,
    /// The template's scale `λ` (positive unless the fit degenerates).
    pub scale: f64,
    /// The template's translation `c`, fixed frame.
    pub translation: [f64; 2],
    /// The shift `n`: pose `i` is paired with template line `(i + n) mod N` (of the
    /// reversed template when `reversed`).
    pub shift: usize,
    /// Whether the template was traversed backwards: template line `N − 1 − k` taken as
    /// the `k`-th.
    pub reversed: bool,
    /// `S` of eq. 10.20: the mean over the poses of `δ²`.
    pub cost: f64,
}

impl ExplicitFit {
    /// The template line `g` (template frame) placed by the fitted similarity.
    pub fn place_line(&self, g: Line) -> Line {
        let beta = g.beta + self.rotation;
        let (s, c) = beta.sin_cos();
        Line::new(
            beta,
            self.scale * g.l + c * self.translation[0] + s * self.translation[1],
        )
    }

    /// The curve `shape` (template frame) placed by the fitted similarity, as a point set:
    /// centre `λ R(ξ) c₀ + c`, sizes times `|λ|`, axis turned by `ξ`.
    pub fn place(&self, shape: &TangentCurve) -> TangentCurve {
        place(shape, self.rotation, self.scale, self.translation)
    }
}

/// The reference algorithm: shift search + closed form + polish.
///
/// Closed motions try every shift `n = 0..N` in both traversal directions of the template
/// (`2N` closed forms). An open motion's ends are not joined, so only the pairings that keep
/// the indices in range are tried: shift 0, forwards and backwards (the template must
/// then cover the same stretch of the curve as the motion). The 4 (`POLISHED`) best
/// candidates by `S` are polished and the lowest polished `S` is returned.
///
/// The raw minimum is returned: when the motion has a body line through a fixed point,
/// that line fits every template at `λ ≈ 0` with `S ≈ 0` and may be the answer
/// ([`explicit_constraint`] rejects such collapsed fits). When the motion has a line
/// through a fixed point and a line on the template's curve, every body direction has an
/// exact fit (a pencil of similar curves) and which one is returned is not determined.
///
/// [`Error::InvalidOption`] when the template's length differs from the number of poses
/// or a template line is not finite; [`Error::Degenerate`] for fewer than 3 poses, a
/// motion whose origin does not move, or when no pairing gives a finite fit.
pub fn fit_template(motion: &Motion, template: &[Line]) -> Result<ExplicitFit> {
    let poses = motion.poses();
    check_motion(motion)?;
    let n = poses.len();
    if template.len() != n {
        return Err(Error::InvalidOption(format!(
            "the template has {} lines but the motion {n} poses; they are paired one to one",
            template.len()
        )));
    }
    if let Some(k) = template
        .iter()
        .position(|g| !g.beta.is_finite() || !g.l.is_finite())
    {
        return Err(Error::InvalidOption(format!(
            "template line {k} is not finite: {:?}",
            template[k]
        )));
    }
    let shifts = if motion.is_closed() { n } else { 1 };
    let mut candidates: Vec<(f64, Params, usize, bool)> = Vec::new();
    let mut paired = Vec::with_capacity(n);
    for reversed in [false, true] {
        for shift in 0..shifts {
            paired.clear();
            paired.extend((0..n).map(|i| template[pair_index(i, shift, reversed, n)]));
            for x in closed_form(poses, &paired).into_iter().flatten() {
                let cost = sum_sq(&delta_residuals(poses, &paired, &x).0);
                if cost.is_finite() {
                    candidates.push((cost, x, shift, reversed));
                }
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<ExplicitFit> = None;
    for &(_, x0, shift, reversed) in candidates.iter().take(POLISHED) {
        let paired: Vec<Line> = (0..n)
            .map(|i| template[pair_index(i, shift, reversed, n)])
            .collect();
        let (x, cost) = levenberg_marquardt(x0, |x| delta_residuals(poses, &paired, x));
        if !cost.is_finite() || !x.iter().all(|v| v.is_finite()) {
            continue;
        }
        let fit = fit_from(&x, shift, reversed, cost / n as f64);
        if best.is_none_or(|b| fit.cost < b.cost) {
            best = Some(fit);
        }
    }
    best.ok_or_else(|| Error::Degenerate("no pairing of poses and template lines fits".into()))
}

/// The template of a curve shape for this motion: `shape`'s tangent lines (in its own
/// frame) at the normal angles the motion's lines turn through, `θ_i − θ_0 + start`, so
/// that with a uniform grid of `start`s the integer shift search is a search over where
/// on the shape pose 0 touches.
///
/// Each line is the tangent on the side its normal points to (`n·c₀ + h(n)`, the support
/// function [`TangentCurve::support`]); for a point, the line through it.
pub fn tangent_template(shape: &TangentCurve, motion: &Motion, start: f64) -> Vec<Line> {
    let poses = motion.poses();
    let theta0 = poses.first().map_or(0.0, |p| p.theta);
    poses
        .iter()
        .map(|p| {
            let eta = p.theta - theta0 + start;
            Line::new(eta, shape_offset(shape, eta).0)
        })
        .collect()
}

/// The explicit method end to end for a shape (circle or ellipse, any size and place: its
/// own frame is the template frame).
///
/// `starts` start angles `2πk/starts` are tried, each with [`tangent_template`] and shift
/// 0 only: that template follows the motion's own rotation, so its angle term (eq. 10.23)
/// vanishes exactly, and the start grid (rather than an index shift, which would pair
/// poses with lines at other angles whenever the motion does not turn uniformly) is the
/// search over where on the shape pose 0 touches. Both eigenvector solutions of each
/// start are candidates; from the best by `S`, the first 4 (`POLISHED`) that do not shrink
/// the shape to a point are polished by Levenberg–Marquardt on the exact tangency residual of the placed shape
/// (`o_i − λ G(β + θ_i − ξ) − c·n(β + θ_i)`, `G` the shape's tangent offset at that normal
/// angle, so no angle term remains) and the one with the smallest DESIGN error is
/// returned, the fixed curve being the shape placed by `(ξ, λ, c)`.
///
/// A circle's size cannot be told from a parallel of the body line (module
/// documentation), so a circle shape is fitted as its centre (radius ignored) and the
/// constraint is reported for the parallel through the body-frame origin, `l = 0`, whose
/// concentric circle is measured from the motion ([`LineConstraint::parallel`]; a point
/// if that parallel passes through the centre). [`LineConstraint::parallel`] converts it
/// to any other parallel.
///
/// [`Error::InvalidOption`] for a point shape (no tangents to match; use a circle),
/// a shape with non-finite or non-positive sizes, or `starts == 0`;
/// [`Error::Degenerate`] for fewer than 3 poses, a motion whose origin does not move, or
/// when no start gives a finite fit.
pub fn explicit_constraint(
    motion: &Motion,
    shape: &TangentCurve,
    starts: usize,
) -> Result<LineConstraint> {
    check_motion(motion)?;
    if starts == 0 {
        return Err(Error::InvalidOption(
            "the explicit method needs at least one start angle".into(),
        ));
    }
    let template_shape = match *shape {
        TangentCurve::Hyperbola { .. } | TangentCurve::Parabola { .. } => {
            return Err(Error::InvalidOption(
                "the explicit method takes circle and ellipse shapes; hyperbolas and parabolas \
                 are fitted by the general dual conic (`lines::conic`)"
                    .into(),
            ))
        }
        TangentCurve::Point { .. } => {
            return Err(Error::InvalidOption(
                "a point shape has no tangent lines to match; use a circle of any radius for \
                 lines through a fixed point"
                    .into(),
            ))
        }
        TangentCurve::Circle { center, radius } => {
            if !(center.iter().all(|v| v.is_finite()) && radius.is_finite()) {
                return Err(Error::InvalidOption(format!(
                    "the circle shape {shape:?} is not finite"
                )));
            }
            TangentCurve::Point { point: center }
        }
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => {
            let finite =
                center.iter().chain(&semi_axes).all(|v| v.is_finite()) && angle.is_finite();
            if !finite || semi_axes.iter().any(|&a| a <= 0.0) {
                return Err(Error::InvalidOption(format!(
                    "the ellipse shape {shape:?} needs finite, positive semi-axes and a finite \
                     centre and angle"
                )));
            }
            *shape
        }
    };
    let poses = motion.poses();
    let size = motion_scale(motion);
    let mut candidates: Vec<(f64, Params)> = Vec::new();
    for k in 0..starts {
        let template = tangent_template(&template_shape, motion, TAU * k as f64 / starts as f64);
        for x in closed_form(poses, &template).into_iter().flatten() {
            let cost = sum_sq(&delta_residuals(poses, &template, &x).0);
            if cost.is_finite() {
                candidates.push((cost, x));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<LineConstraint> = None;
    let mut accepted = 0;
    for &(_, x0) in &candidates {
        if accepted == POLISHED {
            break;
        }
        let (x, cost) = polish(x0, |x| shape_residuals(poses, &template_shape, x));
        if !cost.is_finite() || !x.iter().all(|v| v.is_finite()) {
            continue;
        }
        let line = Line::new(wrap(x[0]), x[1]);
        let fixed = place(&template_shape, x[2], x[3], [x[4], x[5]]);
        if let TangentCurve::Ellipse { semi_axes, .. } = fixed {
            // Shrunk to a point: the point constraint of a line through a fixed point,
            // not an ellipse (every template fits it at λ = 0).
            if semi_axes[1].is_nan() || semi_axes[1] <= MIN_SIZE * size {
                continue;
            }
        }
        let mut constraint = LineConstraint::new(motion, line, fixed);
        if matches!(shape, TangentCurve::Circle { .. }) {
            match constraint.parallel(motion, -line.l) {
                Some(c) => constraint = c,
                None => continue,
            }
        }
        if !constraint.error.is_finite() {
            continue;
        }
        accepted += 1;
        if best.as_ref().is_none_or(|b| constraint.error < b.error) {
            best = Some(constraint);
        }
    }
    best.ok_or_else(|| Error::Degenerate(format!("no placement of {shape:?} fits the motion")))
}

/// Levenberg–Marquardt restarted from its own result while that still lowers the cost
/// (the fits along short arcs of a shape are ill-conditioned and one run stalls early).
fn polish(x0: Params, f: impl Fn(&Params) -> (Vec<f64>, Vec<Params>)) -> (Params, f64) {
    let (mut x, mut cost) = levenberg_marquardt(x0, &f);
    for _ in 0..RESTARTS {
        let (y, c) = levenberg_marquardt(x, &f);
        if c.is_nan() || c >= 0.99 * cost {
            if c < cost {
                (x, cost) = (y, c);
            }
            break;
        }
        (x, cost) = (y, c);
    }
    (x, cost)
}

/// Fewer than [`MIN_POSES`] poses, or an origin that does not move (the DESIGN error is
/// then undefined): [`Error::Degenerate`].
fn check_motion(motion: &Motion) -> Result<()> {
    let n = motion.poses().len();
    if n < MIN_POSES {
        return Err(Error::Degenerate(format!(
            "the explicit method needs at least {MIN_POSES} poses, got {n}"
        )));
    }
    let scale = motion_scale(motion);
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(Error::Degenerate(
            "the moving-frame origin does not move: the line constraint error is undefined".into(),
        ));
    }
    Ok(())
}

/// The template index pose `i` is paired with.
fn pair_index(i: usize, shift: usize, reversed: bool, n: usize) -> usize {
    let k = (i + shift) % n;
    if reversed {
        n - 1 - k
    } else {
        k
    }
}

/// `R(−θ) d` for a pose: `n(β + θ)·d = n(β)·R(−θ)d`.
fn local_translation(p: &Pose) -> Vector2<f64> {
    let (s, c) = p.theta.sin_cos();
    Vector2::new(c * p.x + s * p.y, -s * p.x + c * p.y)
}

/// The closed form of eqs. 10.22–10.26 (see the module documentation) for the template
/// lines `paired[i]` paired with pose `i`: the solution of the smallest eigenvalue of `Q`
/// (eq. 10.25), then that of the other one; `None` when not finite. The second is a
/// fallback for motions with a body line through a fixed point: that line fits every
/// template at `λ = 0`, so it is the smallest eigenvector at every shift.
fn closed_form(poses: &[Pose], paired: &[Line]) -> [Option<Params>; 2] {
    // Eq. 10.23: φ = β − ξ from the angle term alone.
    let (s, c) = poses.iter().zip(paired).fold((0.0, 0.0), |(s, c), (p, g)| {
        let (si, ci) = (p.theta - g.beta).sin_cos();
        (s + si, c + ci)
    });
    let phi = -s.atan2(c);
    let mut aa = Matrix4::<f64>::zeros();
    let mut ad = Matrix4x2::<f64>::zeros();
    let mut dd = Matrix2::<f64>::zeros();
    for (p, g) in poses.iter().zip(paired) {
        let (sp, cp) = (g.beta - phi).sin_cos();
        let a = Vector4::new(1.0, -g.l, -cp, -sp);
        let d = local_translation(p);
        aa += a * a.transpose();
        ad += a * d.transpose();
        dd += d * d.transpose();
    }
    let Some(pinv) = pseudo_inverse(&aa) else {
        return [None, None];
    };
    // Eq. 10.26 (corrected): Q = Σ D Dᵀ − (Σ D Aᵀ)(Σ A Aᵀ)⁺(Σ A Dᵀ).
    let q = dd - ad.transpose() * pinv * ad;
    let off = 0.5 * (q[(0, 1)] + q[(1, 0)]);
    // Eq. 10.25: u is the eigenvector of the smallest eigenvalue of Q.
    let psi = 0.5 * (2.0 * off).atan2(q[(0, 0)] - q[(1, 1)]) + 0.5 * PI;
    let solve = |psi: f64| {
        let mut u = Vector2::new(psi.cos(), psi.sin());
        // Eq. 10.22: X = −(Σ A Aᵀ)⁺ (Σ A Dᵀ) u.
        let mut x = -(pinv * ad) * u;
        if x[1] < 0.0 {
            u = -u;
            x = -x;
        }
        let beta = u.y.atan2(u.x);
        let c = Vector2::new(u.x * x[2] - u.y * x[3], u.y * x[2] + u.x * x[3]);
        let params = Params::new(beta, x[0], beta - phi, x[1], c.x, c.y);
        params.iter().all(|v| v.is_finite()).then_some(params)
    };
    [solve(psi), solve(psi + 0.5 * PI)]
}

/// The Moore–Penrose pseudo-inverse of the symmetric `m`, dropping singular values below
/// `1e-10` of the largest; `None` for a zero or non-finite matrix.
fn pseudo_inverse(m: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = nalgebra::SVD::try_new(
        *m,
        true,
        true,
        crate::numeric::SVD_EPSILON,
        crate::numeric::DECOMPOSITION_SWEEPS,
    )?;
    let largest = svd.singular_values.max();
    if largest <= 0.0 {
        return None;
    }
    svd.pseudo_inverse(1e-10 * largest).ok()
}

/// The `δ` residuals of eq. 10.17 (corrected) for the pairing `paired` and their Jacobian
/// rows in `(β, l, ξ, λ, c_x, c_y)`: the offset difference per pose, then
/// `2 sin(w/2)` per pose, `w = β + θ_i − ξ − η_j` (whose square is `2 − 2 cos w`).
fn delta_residuals(poses: &[Pose], paired: &[Line], x: &Params) -> (Vec<f64>, Vec<Params>) {
    let (beta, l, xi, lambda) = (x[0], x[1], x[2], x[3]);
    let c = Vector2::new(x[4], x[5]);
    let n = poses.len();
    let (mut res, mut jac) = (Vec::with_capacity(2 * n), Vec::with_capacity(2 * n));
    for (p, g) in poses.iter().zip(paired) {
        let d = Vector2::new(p.x, p.y);
        let (sb, cb) = (beta + p.theta).sin_cos();
        let (se, ce) = (g.beta + xi).sin_cos();
        let (m, dm) = (Vector2::new(cb, sb), Vector2::new(-sb, cb));
        let (e, de) = (Vector2::new(ce, se), Vector2::new(-se, ce));
        res.push(l + m.dot(&d) - lambda * g.l - c.dot(&e));
        jac.push(Params::new(dm.dot(&d), 1.0, -c.dot(&de), -g.l, -e.x, -e.y));
    }
    for (p, g) in poses.iter().zip(paired) {
        let half = 0.5 * (beta + p.theta - xi - g.beta);
        res.push(2.0 * half.sin());
        let dh = half.cos();
        jac.push(Params::new(dh, 0.0, -dh, 0.0, 0.0, 0.0));
    }
    (res, jac)
}

/// The tangency residuals of the placed `shape` (its own frame the template frame):
/// `o_i − λ G(η_i) − c·n(β + θ_i)` with `η_i = β + θ_i − ξ`, `G` from [`shape_offset`],
/// and their Jacobian rows in `(β, l, ξ, λ, c_x, c_y)`.
fn shape_residuals(poses: &[Pose], shape: &TangentCurve, x: &Params) -> (Vec<f64>, Vec<Params>) {
    let (beta, l, xi, lambda) = (x[0], x[1], x[2], x[3]);
    let c = Vector2::new(x[4], x[5]);
    poses
        .iter()
        .map(|p| {
            let d = Vector2::new(p.x, p.y);
            let b = beta + p.theta;
            let (sb, cb) = b.sin_cos();
            let (m, dm) = (Vector2::new(cb, sb), Vector2::new(-sb, cb));
            let (g, dg) = shape_offset(shape, b - xi);
            let r = l + m.dot(&d) - lambda * g - c.dot(&m);
            let j = Params::new(
                dm.dot(&d) - lambda * dg - c.dot(&dm),
                1.0,
                lambda * dg,
                -g,
                -m.x,
                -m.y,
            );
            (r, j)
        })
        .unzip()
}

/// The offset `G(η) = n(η)·c₀ + h(η)` of `shape`'s tangent with normal angle `η` (on the
/// side the normal points to), and its derivative in `η`.
fn shape_offset(shape: &TangentCurve, eta: f64) -> (f64, f64) {
    let c0 = shape.center();
    let (s, c) = eta.sin_cos();
    let (g, dg) = (c * c0.x + s * c0.y, -s * c0.x + c * c0.y);
    match *shape {
        TangentCurve::Point { .. } => (g, dg),
        TangentCurve::Circle { radius, .. } => (g + radius.abs(), dg),
        TangentCurve::Ellipse {
            semi_axes: [a, b],
            angle,
            ..
        } => {
            let (sa, ca) = (eta - angle).sin_cos();
            let h = (a * ca).hypot(b * sa);
            let dh = if h > 0.0 {
                (b * b - a * a) * sa * ca / h
            } else {
                0.0
            };
            (g + h, dg + dh)
        }
        // Refused by `explicit_constraint`: only their support (no derivative) is defined.
        TangentCurve::Hyperbola { .. } | TangentCurve::Parabola { .. } => {
            (g + shape.support(eta), dg)
        }
    }
}

/// `shape` placed by the similarity `x ↦ λ R(ξ) x + c`.
fn place(shape: &TangentCurve, xi: f64, lambda: f64, c: [f64; 2]) -> TangentCurve {
    let c0 = shape.center();
    let (s, co) = xi.sin_cos();
    let center = [
        lambda * (co * c0.x - s * c0.y) + c[0],
        lambda * (s * c0.x + co * c0.y) + c[1],
    ];
    match *shape {
        TangentCurve::Point { .. } => TangentCurve::Point { point: center },
        TangentCurve::Circle { radius, .. } => TangentCurve::Circle {
            center,
            radius: (lambda * radius).abs(),
        },
        TangentCurve::Ellipse {
            semi_axes: [a, b],
            angle,
            ..
        } => {
            let (a, b, angle) = if a >= b {
                (a, b, angle + xi)
            } else {
                (b, a, angle + xi + 0.5 * PI)
            };
            TangentCurve::Ellipse {
                center,
                semi_axes: [(lambda * a).abs(), (lambda * b).abs()],
                angle: angle.rem_euclid(PI),
            }
        }
        TangentCurve::Hyperbola {
            semi_axes: [a, b],
            angle,
            ..
        } => TangentCurve::Hyperbola {
            center,
            semi_axes: [(lambda * a).abs(), (lambda * b).abs()],
            angle: (angle + xi).rem_euclid(PI),
        },
        TangentCurve::Parabola {
            angle,
            focal_length,
            ..
        } => TangentCurve::Parabola {
            vertex: center,
            angle: (angle + xi + if lambda < 0.0 { PI } else { 0.0 }).rem_euclid(2.0 * PI),
            focal_length: (lambda * focal_length).abs(),
        },
    }
}

/// The fit of the parameters `x`, angles wrapped to `(−π, π]`.
fn fit_from(x: &Params, shift: usize, reversed: bool, cost: f64) -> ExplicitFit {
    ExplicitFit {
        line: Line::new(wrap(x[0]), x[1]),
        rotation: wrap(x[2]),
        scale: x[3],
        translation: [x[4], x[5]],
        shift,
        reversed,
        cost,
    }
}

/// `a` wrapped to `(−π, π]`.
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI {
        w - TAU
    } else {
        w
    }
}

fn sum_sq(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::{
        ch10_6, ch10_6_constraints, crank_and_tangent, rebased, rebased_line, tangent_pair,
        CH10_6_CIRCLE, CH10_6_ELLIPSE,
    };
    use super::*;
    use crate::kinematics::geom::Point;

    /// A tiny deterministic generator (xorshift64*) in `[0, 1)`.
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Whether `found` is `expected` or its flipped representation `(β + π, −l)`, the
    /// coordinates within `tol`.
    fn same_line(found: [f64; 3], expected: [f64; 3], tol: f64) -> bool {
        let close = |sign: f64| (0..3).all(|k| (found[k] - sign * expected[k]).abs() < tol);
        close(1.0) || close(-1.0)
    }

    /// Angles equal modulo π within `tol`.
    fn same_axis(a: f64, b: f64, tol: f64) -> bool {
        let d = (a - b).rem_euclid(PI);
        d.min(PI - d) < tol
    }

    /// Whether two ellipses agree: centres within `tol_center`, semi-axes to `rel` and axis
    /// angles within `tol_angle` (mod π).
    fn same_ellipse(
        found: &TangentCurve,
        expected: &TangentCurve,
        tol_center: f64,
        rel: f64,
        tol_angle: f64,
    ) -> bool {
        let (
            TangentCurve::Ellipse {
                center: c1,
                semi_axes: s1,
                angle: a1,
            },
            TangentCurve::Ellipse {
                center: c2,
                semi_axes: s2,
                angle: a2,
            },
        ) = (found, expected)
        else {
            return false;
        };
        (c1[0] - c2[0]).hypot(c1[1] - c2[1]) < tol_center
            && (0..2).all(|k| (s1[k] - s2[k]).abs() < rel * s2[k])
            && same_axis(*a1, *a2, tol_angle)
    }

    /// The outward tangent of the ellipse `(a, b)` (centred, axis-aligned) at parameter `t`.
    fn ellipse_tangent(a: f64, b: f64, t: f64) -> Line {
        let p = Point::new(a * t.cos(), b * t.sin());
        let beta = (a * t.sin()).atan2(b * t.cos());
        Line::new(beta, beta.cos() * p.x + beta.sin() * p.y)
    }

    /// The second ellipse of [`two_ellipses`].
    const SECOND: TangentCurve = TangentCurve::Ellipse {
        center: [2.0, -3.0],
        semi_axes: [1.5, 0.5],
        angle: 1.0,
    };

    /// The chapter 10.6 motion with the circle replaced by the ellipse [`SECOND`]: no body
    /// line then passes through a fixed point, and the ellipse constraints are unique
    /// (compare [`ch10_6_has_a_pencil_of_exact_ellipse_constraints`]).
    fn two_ellipses() -> Motion {
        let [_, (second, _)] = ch10_6_constraints();
        tangent_pair(&CH10_6_ELLIPSE, second.beta, &SECOND, 63).unwrap()
    }

    #[test]
    fn template_fit_recovers_the_x_axis_and_the_ellipse() {
        let motion = two_ellipses();
        let n = motion.poses().len();
        let size = motion_scale(&motion);
        // The unit-ish ellipse's tangents at the motion's parameter points, starting at 17.
        let template: Vec<Line> = (0..n)
            .map(|k| ellipse_tangent(1.0, 0.6, TAU * ((k + 17) % n) as f64 / n as f64))
            .collect();
        let fit = fit_template(&motion, &template).unwrap();
        assert!(
            same_line(super::super::body_line(fit.line), [0.0, 1.0, 0.0], 0.005),
            "{fit:?}"
        );
        assert_eq!((fit.shift, fit.reversed), (n - 17, false), "{fit:?}");
        assert!(fit.cost < 1e-12, "{fit:?}");
        let placed = fit.place(&TangentCurve::Ellipse {
            center: [0.0, 0.0],
            semi_axes: [1.0, 0.6],
            angle: 0.0,
        });
        assert!(
            same_ellipse(&placed, &CH10_6_ELLIPSE, 0.005 * size, 0.005, 0.005),
            "{placed:?}"
        );
        assert!((fit.scale - 2.5).abs() < 0.005 * 2.5, "{fit:?}");
        assert!(same_axis(fit.rotation, PI / 6.0, 0.005), "{fit:?}");
        let c = fit.translation;
        assert!((c[0] + 1.5).hypot(c[1] - 1.0) < 0.005 * size, "{fit:?}");
        // The template's placed lines are the motion's placed x-axis.
        for (i, p) in motion.poses().iter().enumerate() {
            let placed = fit.place_line(template[(i + fit.shift) % n]);
            let moved = fit.line.transformed(p);
            assert!((placed.l - moved.l).abs() < 1e-6 * size);
            assert!(angle_gap(placed.beta, moved.beta) < 1e-6);
        }
        // Traversed backwards, the template is found reversed.
        let backwards: Vec<Line> = template.iter().rev().copied().collect();
        let fit = fit_template(&motion, &backwards).unwrap();
        assert!(fit.reversed && fit.cost < 1e-12, "{fit:?}");
        assert!(same_line(
            super::super::body_line(fit.line),
            [0.0, 1.0, 0.0],
            0.005
        ));
    }

    fn angle_gap(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(TAU);
        d.min(TAU - d)
    }

    #[test]
    fn shapes_find_their_own_constraints() {
        let motion = two_ellipses();
        let size = motion_scale(&motion);
        // Same ratio, another size and place: the chapter ellipse and the x-axis.
        let shape = TangentCurve::Ellipse {
            center: [3.0, -1.0],
            semi_axes: [1.0, 0.6],
            angle: 0.7,
        };
        let found = explicit_constraint(&motion, &shape, 36).unwrap();
        assert_eq!(found.family, "ellipse");
        assert!(found.error < 1e-9, "{found:?}");
        assert!(
            same_ellipse(&found.fixed, &CH10_6_ELLIPSE, 0.005 * size, 0.005, 0.005),
            "{found:?}"
        );
        assert!(
            same_line(found.body_line, [0.0, 1.0, 0.0], 0.005),
            "{found:?}"
        );
        // The second ellipse's ratio: the second line.
        let shape = TangentCurve::Ellipse {
            center: [-1.0, 0.0],
            semi_axes: [0.3, 0.1],
            angle: -0.4,
        };
        let found = explicit_constraint(&motion, &shape, 36).unwrap();
        assert!(found.error < 1e-9, "{found:?}");
        assert!(
            same_ellipse(&found.fixed, &SECOND, 0.005 * size, 0.005, 0.005),
            "{found:?}"
        );
        let [_, (second, _)] = ch10_6_constraints();
        assert!(
            same_line(found.body_line, super::super::body_line(second), 0.005),
            "{found:?}"
        );
    }

    /// In the chapter 10.6 motion the second line `L₂` stays at a constant distance from
    /// the circle's centre `P`, and so does every body line with respect to the centre
    /// of a similar copy of the chapter ellipse: writing `n(β) = p n(β₁) + q n(β₂)`, the
    /// body line `(β₁ + δ, 1.5 q)` stays tangent to the ellipse of centre
    /// `p R(δ) C + q R(δ − β₂ + β₁) P`, semi-axes `|p| (2.5, 1.5)` and axis `30° + δ`. The
    /// ellipse constraint of this motion is therefore not unique, and the explicit
    /// method returns some member of that pencil, exactly.
    #[test]
    fn ch10_6_has_a_pencil_of_exact_ellipse_constraints() {
        let motion = ch10_6().unwrap();
        let [(l1, _), (l2, _)] = ch10_6_constraints();
        let (b1, b2) = (l1.beta, l2.beta);
        let (c, pivot) = (CH10_6_ELLIPSE.center(), CH10_6_CIRCLE.center());
        let rot = |a: f64, v: Point| {
            let (s, co) = a.sin_cos();
            Vector2::new(co * v.x - s * v.y, s * v.x + co * v.y)
        };
        for delta in [-0.5f64, -0.2, 0.0, 0.1, 0.3] {
            let beta = b1 + delta;
            let m = Matrix2::new(b1.cos(), b2.cos(), b1.sin(), b2.sin());
            let pq = m.try_inverse().unwrap() * Vector2::new(beta.cos(), beta.sin());
            let (p, q) = (pq[0], pq[1]);
            let centre = rot(delta, c) * p + rot(delta - (b2 - b1), pivot) * q;
            let ellipse = TangentCurve::Ellipse {
                center: [centre.x, centre.y],
                semi_axes: [2.5 * p.abs(), 1.5 * p.abs()],
                angle: PI / 6.0 + delta,
            };
            let member = LineConstraint::new(&motion, Line::new(beta, 1.5 * q), ellipse);
            assert!(member.error < 1e-12, "{delta}: {member:?}");
        }
        // The explicit method finds an exact member of the right shape.
        let shape = TangentCurve::Ellipse {
            center: [3.0, -1.0],
            semi_axes: [1.0, 0.6],
            angle: 0.7,
        };
        let found = explicit_constraint(&motion, &shape, 36).unwrap();
        let TangentCurve::Ellipse { semi_axes, .. } = found.fixed else {
            panic!("{found:?}")
        };
        assert!(found.error < 1e-9, "{found:?}");
        assert!(
            (semi_axes[1] / semi_axes[0] - 0.6).abs() < 1e-6,
            "{found:?}"
        );
        assert!(semi_axes[0] > 1e-3, "{found:?}");
    }

    #[test]
    fn ch10_6_circle_shape_finds_the_circle_line() {
        let motion = ch10_6().unwrap();
        let size = motion_scale(&motion);
        // Any circle: the second line, through the chapter circle's centre in its
        // point-through form.
        let shape = TangentCurve::Circle {
            center: [0.5, 0.5],
            radius: 0.3,
        };
        let found = explicit_constraint(&motion, &shape, 8).unwrap();
        assert!(found.error < 1e-6, "{found:?}");
        // Reported as the parallel through the body origin: the chapter's own circle.
        assert_eq!(found.family, "circle", "{found:?}");
        assert!(found.body_line[2].abs() < 1e-9, "{found:?}");
        let centre = CH10_6_CIRCLE.center();
        let TangentCurve::Circle { radius, .. } = found.fixed else {
            unreachable!()
        };
        assert!((radius - 1.5).abs() < 0.005 * 1.5, "{found:?}");
        // The parallel through the centre.
        let t = found
            .line()
            .transformed(&motion.poses()[0])
            .distance_to(found.fixed.center());
        let through = found.parallel(&motion, t).unwrap();
        assert_eq!(through.family, "point", "{through:?}");
        assert!(
            (through.fixed.center() - centre).norm() < 0.005 * size,
            "{through:?}"
        );
        assert!(through.error < 1e-6, "{through:?}");
    }

    #[test]
    fn recovers_generated_crank_and_ellipse_motions() {
        let mut state = 0x2545_F491_4F6C_DD1D;
        let (mut cases, mut recovered, mut worst) = (0, 0, 0.0f64);
        for _ in 0..200 {
            if cases == 12 {
                break;
            }
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * uniform(&mut state);
            let a = u(0.6, 1.5);
            let ratio = u(0.3, 0.8);
            let ellipse = TangentCurve::Ellipse {
                center: [u(3.0, 5.0), u(-1.0, 1.0)],
                semi_axes: [a, ratio * a],
                angle: u(0.0, PI),
            };
            let line = Line::new(u(0.0, TAU), u(-0.5, 0.5));
            let side = if u(0.0, 1.0) < 0.5 { 1.0 } else { -1.0 };
            let (center, pin) = (Point::new(u(-0.5, 0.5), u(-0.5, 0.5)), Point::new(0.0, 0.0));
            let Ok(motion) = crank_and_tangent(center, u(0.5, 1.0), pin, line, &ellipse, side, 48)
            else {
                continue;
            };
            let frame = Pose::new(u(-2.0, 2.0), u(-2.0, 2.0), u(-PI, PI));
            let Ok(motion) = rebased(&motion, &frame) else {
                continue;
            };
            cases += 1;
            let expected = super::super::body_line(rebased_line(line, &frame));
            let shape = TangentCurve::Ellipse {
                center: [u(-1.0, 1.0), u(-1.0, 1.0)],
                semi_axes: [1.0, ratio],
                angle: u(0.0, PI),
            };
            let found = explicit_constraint(&motion, &shape, 36).unwrap();
            let size = motion_scale(&motion);
            worst = worst.max(found.error);
            // The line's direction, up to orientation, and the error criterion, always.
            let direction = |b: [f64; 3]| {
                let (c, s) = (b[0] / b[0].hypot(b[1]), b[1] / b[0].hypot(b[1]));
                [c, s, 0.0]
            };
            assert!(found.error < 1e-6, "{found:?}");
            assert!(
                same_line(direction(found.body_line), direction(expected), 1e-6),
                "{found:?}\n  expected {expected:?}"
            );
            if same_line(found.body_line, expected, 1e-3 * size)
                && same_ellipse(&found.fixed, &ellipse, 1e-3 * size, 1e-3, 1e-3)
            {
                recovered += 1;
            }
        }
        eprintln!("parameters recovered in {recovered} of {cases}, worst error {worst:e}");
        assert!(cases >= 10, "only {cases} generated motions assembled");
        // One case (a small ellipse, nearly the point constraint) settles on another
        // placement with an error of 3e-8.
        assert!(recovered + 1 >= cases, "{recovered} of {cases}");
    }

    #[test]
    fn bad_input_gives_errors() {
        let motion = ch10_6().unwrap();
        let ellipse = TangentCurve::Ellipse {
            center: [0.0, 0.0],
            semi_axes: [1.0, 0.6],
            angle: 0.0,
        };
        let template = tangent_template(&ellipse, &motion, 0.0);
        assert!(matches!(
            fit_template(&motion, &template[1..]),
            Err(Error::InvalidOption(_))
        ));
        let mut bad = template.clone();
        bad[3].l = f64::NAN;
        assert!(matches!(
            fit_template(&motion, &bad),
            Err(Error::InvalidOption(_))
        ));
        let point = TangentCurve::Point { point: [1.0, 1.0] };
        assert!(matches!(
            explicit_constraint(&motion, &point, 8),
            Err(Error::InvalidOption(_))
        ));
        assert!(matches!(
            explicit_constraint(&motion, &ellipse, 0),
            Err(Error::InvalidOption(_))
        ));
        let flat = TangentCurve::Ellipse {
            center: [0.0, 0.0],
            semi_axes: [1.0, 0.0],
            angle: 0.0,
        };
        assert!(matches!(
            explicit_constraint(&motion, &flat, 8),
            Err(Error::InvalidOption(_))
        ));
        let two = Motion::new(motion.poses()[..2].to_vec(), false).unwrap();
        assert!(matches!(
            fit_template(&two, &template[..2]),
            Err(Error::Degenerate(_))
        ));
        assert!(matches!(
            explicit_constraint(&two, &ellipse, 8),
            Err(Error::Degenerate(_))
        ));
        // A pure rotation about the origin: the error's normalization is undefined.
        let spin: Vec<Pose> = (0..8)
            .map(|i| Pose::new(0.0, 0.0, 0.3 * i as f64))
            .collect();
        let spin = Motion::new(spin, false).unwrap();
        assert!(matches!(
            explicit_constraint(&spin, &ellipse, 8),
            Err(Error::Degenerate(_))
        ));
        // An open motion fits only shift 0.
        let open = Motion::new(motion.poses().to_vec(), false).unwrap();
        let fit = fit_template(&open, &template).unwrap();
        assert_eq!(fit.shift, 0);
    }
}
