//! The implicit conic method (chapter 10.5): which body line stays tangent to some equiform
//! image of a given conic, found without parametrizing the conic.
//!
//! A template conic is given by its point-conic matrix `C` (`VᵀCV = 0`, eq. 10.28); the lines
//! tangent to it are the `L` with `Lᵀ C* L = 0` for the dual conic `C* = C⁻¹` (eq. 10.30).
//! An equiform displacement `E(ξ, λ, c)` (eq. 7.2) carries the dual conic to
//! `C'* = E C* Eᵀ` (eq. 10.32), and the body line `l` is at `L_i = [H̄_i] l` in pose `i`
//! (eq. 10.1), so the body line follows the placed conic when every
//! `L_iᵀ C'* L_i` (eq. 10.33) vanishes.
//!
//! # Normalization
//!
//! `C*` is scaled so that its corner is `−1` (an equiform displacement keeps the corner).
//! Then for a line with unit normal `n`, `Lᵀ C'* L = h(n)² − o²`, where `h` is the placed
//! conic's support function and `o` the line's signed offset from its centre: near tangency
//! this is `≈ 2h (h − |o|)`. The raw sum of eq. 10.34 is not scale-invariant: it shrinks
//! with `λ`, and every body line through a fixed pivot makes it vanish in the limit `λ → 0`
//! (the zero-size conic is a point constraint). The search therefore minimizes the
//! gap relative to the smaller of the conic's size and the motion's,
//!
//! `S = (1/N) Σ (L_iᵀ C'* L_i / (2 λs · min(λs, m)))²`, `s = sqrt(a b)` of the template,
//! `m` the motion size ([`motion_scale`]),
//!
//! each term `≈ (h − |o|) / min(λs, m)`. It is invariant to scaling the whole problem; the
//! zero-size limit costs `≈ 1/2` per pose instead of nothing, and a conic much larger than
//! the motion gains nothing from its size (a purely relative gap would reward it).
//!
//! # Search
//!
//! Eq. 10.35's six unknowns `(β, l, ξ, λ, c)` are searched by simulated annealing on
//! `ln S` (Metropolis moves, geometric cooling, step sizes adapted to an acceptance rate),
//! restarted from seeded random states (see [`AnnealOptions`]). The search uses the placed
//! conic's centre instead of the translation `c` of `E` (the two are related by
//! `centre = λ R(ξ) c₀ + c` for the template centre `c₀`). Each restart's best state is
//! polished by Levenberg–Marquardt on the geometric gap [`TangentCurve::distance`] of the
//! placed ellipse (closed form through its support function), the template's axis ratio
//! fixed; distinct results are reported best first, each with its DESIGN error.
//!
//! Not every run converges: on the chapter 10.6 motion about one run in five reaches an
//! exact solution, most of the others settle near the circle constraint, which the polish
//! then shrinks to its pivot and drops; the default 20 restarts still find both solutions.
//!
//! Only ellipse and circle templates are supported: a hyperbola, parabola, a degenerate or
//! imaginary conic is refused with [`Error::InvalidOption`].

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, SVector, Vector3};
use rayon::prelude::*;

use super::{LineConstraint, TangentCurve};
use crate::error::{Error, Result};
use crate::identify::least_squares::{check_scale, levenberg_marquardt};
use crate::identify::motion_scale;
use crate::kinematics::geom::{Line, Point, Pose};
use crate::kinematics::motion::Motion;
use crate::numeric::rng::SplitMix64;

/// Options of [`implicit_constraints`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnnealOptions {
    /// Independent annealing runs, each from its own random start (default 20).
    pub restarts: usize,
    /// Metropolis steps per run (default 3000).
    pub iterations: usize,
    /// Seed: run `k` draws from `(seed, k)` alone, so the result does not depend on the
    /// number of threads.
    pub seed: u64,
}

impl Default for AnnealOptions {
    fn default() -> Self {
        Self {
            restarts: 20,
            iterations: 3000,
            seed: 0x105,
        }
    }
}

/// A conic template from a [`TangentCurve`] shape (circle/ellipse): its point-conic matrix in
/// the fixed frame, `(V − c)ᵀ A (V − c) = 1` written as `VᵀCV = 0` (eq. 10.28).
/// [`Error::InvalidOption`] for a point, or semi-axes that are not positive and finite.
pub fn conic_matrix(shape: &TangentCurve) -> Result<Matrix3<f64>> {
    let (center, [a, b], angle) = match *shape {
        TangentCurve::Circle { center, radius } => (center, [radius, radius], 0.0),
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => (center, semi_axes, angle),
        TangentCurve::Point { .. } => {
            return Err(Error::InvalidOption(
                "a point has no conic template: give a circle or an ellipse".into(),
            ))
        }
        TangentCurve::Hyperbola { .. } | TangentCurve::Parabola { .. } => {
            return Err(Error::InvalidOption(
                "the annealing search takes circle and ellipse templates; hyperbolas and \
                 parabolas are fitted by the general dual conic (`lines::conic`)"
                    .into(),
            ))
        }
    };
    if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite() && angle.is_finite())
        || !(center[0].is_finite() && center[1].is_finite())
    {
        return Err(Error::InvalidOption(format!(
            "conic template {shape:?} needs positive, finite semi-axes and a finite centre and angle"
        )));
    }
    let (s, c) = angle.sin_cos();
    let (p, q) = (1.0 / (a * a), 1.0 / (b * b));
    // A = R diag(p, q) Rᵀ.
    let a11 = p * c * c + q * s * s;
    let a22 = p * s * s + q * c * c;
    let a12 = (p - q) * s * c;
    let (cx, cy) = (center[0], center[1]);
    let b1 = -(a11 * cx + a12 * cy);
    let b2 = -(a12 * cx + a22 * cy);
    let f = a11 * cx * cx + 2.0 * a12 * cx * cy + a22 * cy * cy - 1.0;
    Ok(Matrix3::new(a11, a12, b1, a12, a22, b2, b1, b2, f))
}

/// An ellipse (or circle) read from a point-conic matrix: centre, semi-axes `a >= b`, major
/// axis angle in `[0, π)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ellipse {
    center: Point,
    semi_axes: [f64; 2],
    angle: f64,
}

impl Ellipse {
    /// The ellipse of the point conic `conic`; [`Error::InvalidOption`] for anything else.
    fn from_conic(conic: &Matrix3<f64>) -> Result<Self> {
        if conic.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidOption(format!(
                "conic template {conic} has a non-finite entry"
            )));
        }
        let norm = conic.abs().max();
        if norm == 0.0 || (conic - conic.transpose()).abs().max() > 1e-9 * norm {
            return Err(Error::InvalidOption(format!(
                "conic template {conic} must be a non-zero symmetric matrix"
            )));
        }
        let m = (conic + conic.transpose()) / (2.0 * norm);
        let sign = if m[(0, 0)] + m[(1, 1)] < 0.0 {
            -1.0
        } else {
            1.0
        };
        let m = m * sign;
        let (p, q, r) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        let det = p * r - q * q;
        if det <= 1e-12 * (p * p + r * r + 2.0 * q * q) {
            return Err(Error::InvalidOption(format!(
                "conic template {conic} is a hyperbola, parabola or pair of lines: only \
                 ellipses and circles are supported"
            )));
        }
        let (b1, b2) = (m[(0, 2)], m[(1, 2)]);
        let center = Point::new((-r * b1 + q * b2) / det, (q * b1 - p * b2) / det);
        // Value of the conic at its centre: negative for a real ellipse.
        let k = m[(2, 2)] + b1 * center.x + b2 * center.y;
        let mean = 0.5 * (p + r);
        let spread = (0.5 * (p - r)).hypot(q);
        let (small, large) = (mean - spread, mean + spread);
        if k >= -1e-12 * mean.abs().max(1e-300) || small <= 0.0 {
            return Err(Error::InvalidOption(format!(
                "conic template {conic} has no real points (an imaginary ellipse or a point): \
                 only real ellipses and circles are supported"
            )));
        }
        let semi_axes = [(-k / small).sqrt(), (-k / large).sqrt()];
        // The larger eigenvalue's direction is the minor axis.
        let angle = (0.5 * (2.0 * q).atan2(p - r) + 0.5 * PI).rem_euclid(PI);
        let ellipse = Self {
            center,
            semi_axes,
            angle: if angle >= PI { 0.0 } else { angle },
        };
        if !ellipse.semi_axes.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(Error::InvalidOption(format!(
                "conic template {conic} is numerically degenerate"
            )));
        }
        Ok(ellipse)
    }

    fn is_circle(&self) -> bool {
        self.semi_axes[0] - self.semi_axes[1] <= 1e-9 * self.semi_axes[0]
    }

    /// The fixed curve, as a [`TangentCurve`].
    fn curve(&self) -> TangentCurve {
        let center = [self.center.x, self.center.y];
        if self.is_circle() {
            TangentCurve::Circle {
                center,
                radius: self.semi_axes[0],
            }
        } else {
            TangentCurve::Ellipse {
                center,
                semi_axes: self.semi_axes,
                angle: self.angle,
            }
        }
    }
}

/// The dual conic `C* = C⁻¹` (eq. 10.30), scaled so that its corner is `−1`.
fn dual_conic(conic: &Matrix3<f64>) -> Result<Matrix3<f64>> {
    let inverse = conic.try_inverse().ok_or_else(|| {
        Error::InvalidOption(format!("conic template {conic} is singular (degenerate)"))
    })?;
    let corner = inverse[(2, 2)];
    if corner == 0.0 || !corner.is_finite() {
        return Err(Error::InvalidOption(format!(
            "conic template {conic} is a parabola or degenerate"
        )));
    }
    Ok(inverse * (-1.0 / corner))
}

/// The matrix `[E]` of eq. 7.2 for the equiform displacement `x ↦ λ R(ξ) x + c`.
fn equiform_matrix(xi: f64, lambda: f64, c: [f64; 2]) -> Matrix3<f64> {
    let (s, co) = xi.sin_cos();
    Matrix3::new(
        lambda * co,
        -lambda * s,
        c[0],
        lambda * s,
        lambda * co,
        c[1],
        0.0,
        0.0,
        1.0,
    )
}

/// Weight of `ln λ` among the first polish's residuals (gaps divided by the motion size):
/// when the motion cannot tell solutions apart (a continuum of exact ones, as in chapter
/// 10.6), the template's own size `λ = 1` is preferred. The second polish, on the gaps
/// alone, then settles on the nearest exact solution; an isolated solution is moved by a
/// relative `~1e-4` at most, which the second polish undoes.
const SIZE_PREFERENCE: f64 = 0.1;
/// How far beyond the box of the frame origin's trajectory the search looks for the conic's
/// centre, in motion sizes.
const CENTRE_MARGIN: f64 = 3.0;
/// Smallest conic size `λ sqrt(ab)` kept, as a fraction of the motion size: below it the
/// polish has shrunk the conic to a point (a body line through a fixed pivot, chapter 10.1's
/// point constraint, which is not this method's answer).
const SMALLEST_CONIC: f64 = 0.01;

/// A search state: body line `(β, l)`, placed conic centre, `ln λ`, `ξ`.
type State = SVector<f64, 6>;

/// The problem shared by all restarts.
struct Problem<'a> {
    poses: &'a [Pose],
    /// `[H̄_i]` of every pose (eq. 10.1).
    hbar: Vec<Matrix3<f64>>,
    template: Ellipse,
    dual: Matrix3<f64>,
    /// `sqrt(a b)` of the template.
    size: f64,
    circle: bool,
    scale: f64,
    /// Search box: `[low, high]` per coordinate of [`State`] (`β` and `ξ` wrap).
    low: State,
    high: State,
}

impl Problem<'_> {
    /// Placed equiform `(ξ, λ, c)` for the state: `c` puts the template centre at the
    /// state's centre.
    fn equiform(&self, x: &State) -> (f64, f64, [f64; 2]) {
        let (xi, lambda) = (x[5], x[4].exp());
        let (s, c) = xi.sin_cos();
        let c0 = self.template.center;
        let moved = [
            lambda * (c * c0.x - s * c0.y),
            lambda * (s * c0.x + c * c0.y),
        ];
        (xi, lambda, [x[2] - moved[0], x[3] - moved[1]])
    }

    /// The normalized structural error `S` of eq. 10.35 (see the module docs).
    fn energy(&self, x: &State) -> f64 {
        let (xi, lambda, c) = self.equiform(x);
        let e = equiform_matrix(xi, lambda, c);
        let placed = e * self.dual * e.transpose();
        let (s, co) = x[0].sin_cos();
        let l = Vector3::new(co, s, -x[1]);
        let size = lambda * self.size;
        let denominator = 2.0 * size * size.min(self.scale);
        let sum: f64 = self
            .hbar
            .iter()
            .map(|h| {
                let li = h * l;
                (li.dot(&(placed * li)) / denominator).powi(2)
            })
            .sum();
        sum / self.hbar.len() as f64
    }

    /// A uniform random state in the search box.
    fn random_state(&self, rng: &mut SplitMix64) -> State {
        State::from_fn(|k, _| rng.range(self.low[k], self.high[k]))
    }

    /// Keeps `x` in the box: angles wrap, the others reflect.
    fn confine(&self, x: &mut State) {
        for k in 0..6 {
            if k == 0 || k == 5 {
                x[k] = x[k].rem_euclid(TAU);
                continue;
            }
            let (lo, hi) = (self.low[k], self.high[k]);
            let width = hi - lo;
            let mut t = (x[k] - lo).rem_euclid(2.0 * width);
            if t > width {
                t = 2.0 * width - t;
            }
            x[k] = lo + t;
        }
    }

    /// One annealing run from a random start; its lowest state.
    fn anneal(&self, iterations: usize, rng: &mut SplitMix64) -> State {
        const T_START: f64 = 2.0;
        const T_END: f64 = 1e-4;
        let width = self.high - self.low;
        let mut x = self.random_state(rng);
        let mut e = self.energy(&x).max(1e-300).ln();
        let (mut best, mut best_e) = (x, e);
        let mut step = 0.2;
        let cooling = (T_END / T_START).powf(1.0 / iterations.max(1) as f64);
        let mut t = T_START;
        for _ in 0..iterations {
            let mut y = x;
            for k in 0..6 {
                if self.circle && k == 5 {
                    continue;
                }
                y[k] += step * width[k] * rng.normal();
            }
            self.confine(&mut y);
            let ey = self.energy(&y).max(1e-300).ln();
            let accept = ey.is_finite() && (ey <= e || rng.uniform() < ((e - ey) / t).exp());
            if accept {
                (x, e) = (y, ey);
                step = (step * 1.3).min(0.5);
                if e < best_e {
                    (best, best_e) = (x, e);
                }
            } else {
                step = (step * 0.9).max(1e-7);
            }
            t *= cooling;
        }
        best
    }

    /// Levenberg–Marquardt on the geometric gaps `|o_i| − h_i` of the placed ellipse over
    /// `(β, l, centre, ln λ, ξ)`, with the tie-breaking residual `preference · ln λ`.
    fn polish(&self, x: &State, preference: f64) -> State {
        let [a0, b0] = self.template.semi_axes;
        let phi0 = self.template.angle;
        let circle = self.circle;
        let poses = self.poses;
        let inv_scale = 1.0 / self.scale;
        let (y, _) = levenberg_marquardt(*x, |p: &State| {
            let mut res = Vec::with_capacity(poses.len() + 1);
            let mut jac = Vec::with_capacity(poses.len() + 1);
            let lambda = p[4].exp();
            for pose in poses {
                let g = p[0] + pose.theta;
                let (sg, cg) = g.sin_cos();
                let o = p[1] + cg * pose.x + sg * pose.y - cg * p[2] - sg * p[3];
                let do_dbeta = -sg * pose.x + cg * pose.y + sg * p[2] - cg * p[3];
                let u = g - phi0 - p[5];
                let (su, cu) = u.sin_cos();
                let s = (a0 * cu).hypot(b0 * su).max(1e-300);
                let ds = (b0 * b0 - a0 * a0) * su * cu / s;
                let sign = if o < 0.0 { -1.0 } else { 1.0 };
                res.push((sign * o - lambda * s) * inv_scale);
                let dxi = if circle { 0.0 } else { lambda * ds };
                jac.push(
                    State::new(
                        sign * do_dbeta - lambda * ds,
                        sign,
                        -sign * cg,
                        -sign * sg,
                        -lambda * s,
                        dxi,
                    ) * inv_scale,
                );
            }
            if preference > 0.0 {
                res.push(preference * p[4]);
                jac.push(State::new(0.0, 0.0, 0.0, 0.0, preference, 0.0));
            }
            (res, jac)
        });
        y
    }

    /// The two polishes of an annealed state (see [`SIZE_PREFERENCE`]), or `None` when the
    /// result is not finite or has shrunk below [`SMALLEST_CONIC`].
    fn polished(&self, x: &State) -> Option<State> {
        let y = self.polish(&self.polish(x, SIZE_PREFERENCE), 0.0);
        (y.iter().all(|v| v.is_finite()) && y[4].exp() * self.size > SMALLEST_CONIC * self.scale)
            .then(|| {
                State::new(
                    y[0].rem_euclid(TAU),
                    y[1],
                    y[2],
                    y[3],
                    y[4],
                    y[5].rem_euclid(TAU),
                )
            })
    }

    /// The line constraint of a state, the curve read from the placed conic
    /// `C' = E⁻ᵀ C E⁻¹` (eq. 10.31).
    fn constraint(
        &self,
        motion: &Motion,
        conic: &Matrix3<f64>,
        x: &State,
    ) -> Option<LineConstraint> {
        let (xi, lambda, c) = self.equiform(x);
        let inverse = equiform_matrix(xi, lambda, c).try_inverse()?;
        let placed = inverse.transpose() * conic * inverse;
        let ellipse = Ellipse::from_conic(&placed).ok()?;
        let fixed = if self.circle {
            TangentCurve::Circle {
                center: [ellipse.center.x, ellipse.center.y],
                radius: ellipse.semi_axes[0],
            }
        } else {
            ellipse.curve()
        };
        let constraint = LineConstraint::new(motion, Line::new(x[0], x[1]), fixed);
        constraint.error.is_finite().then_some(constraint)
    }
}

/// Eq. 10.35's search: the body lines tangent to equiform images of the conic `conic`
/// (a point-conic matrix, eq. 10.28, e.g. from [`conic_matrix`]), distinct solutions best
/// first, each polished, with its DESIGN error.
///
/// Each restart starts from a uniform random state: the body line's normal angle over the
/// full turn and its offset within ±3 motion sizes ([`motion_scale`]) of the body origin,
/// the conic's centre in the box of the origin's trajectory widened by 3 motion
/// sizes on each side, its size `λ sqrt(ab)` over `[0.05, 5]` motion sizes (log-uniform), its
/// rotation over the full turn. Solutions are distinct when their body lines (either
/// orientation) or conics differ by more than 1% of the motion size in offset, centre or
/// size, or 0.01 rad in angle; a circle template's solutions are compared by the body
/// line's direction and the centre only, since every parallel body line follows a
/// concentric circle (see the [module docs](super)). A run that shrinks the conic to a
/// point (a body line through a fixed pivot) is dropped.
///
/// Errors: [`Error::Degenerate`] for fewer than 3 poses, a motion whose frame origin does
/// not move, or when no run gives a finite constraint; [`Error::InvalidOption`] for a
/// template that is not a real ellipse or circle, or zero restarts or iterations.
pub fn implicit_constraints(
    motion: &Motion,
    conic: &Matrix3<f64>,
    options: &AnnealOptions,
) -> Result<Vec<LineConstraint>> {
    let problem = problem(motion, conic, options)?;
    let mut found: Vec<(State, LineConstraint)> = runs(&problem, motion, conic, options)
        .into_iter()
        .flatten()
        .collect();
    found.sort_by(|a, b| a.1.error.total_cmp(&b.1.error));
    let mut distinct: Vec<(State, LineConstraint)> = Vec::new();
    for (x, c) in found {
        if !distinct.iter().any(|(y, _)| same_solution(&problem, &x, y)) {
            distinct.push((x, c));
        }
    }
    if distinct.is_empty() {
        return Err(Error::Degenerate(
            "no annealing run gave a finite, non-degenerate conic constraint".into(),
        ));
    }
    Ok(distinct.into_iter().map(|(_, c)| c).collect())
}

/// The checked problem of [`implicit_constraints`].
fn problem<'a>(
    motion: &'a Motion,
    conic: &Matrix3<f64>,
    options: &AnnealOptions,
) -> Result<Problem<'a>> {
    let poses = motion.poses();
    if poses.len() < 3 {
        return Err(Error::Degenerate(format!(
            "the implicit conic method needs at least 3 poses, got {}",
            poses.len()
        )));
    }
    if options.restarts == 0 || options.iterations == 0 {
        return Err(Error::InvalidOption(format!(
            "annealing needs at least one restart and one iteration, got {options:?}"
        )));
    }
    check_scale(motion)?;
    let template = Ellipse::from_conic(conic)?;
    let dual = dual_conic(conic)?;
    let scale = motion_scale(motion);
    let size = (template.semi_axes[0] * template.semi_axes[1]).sqrt();
    let path = motion.trajectory(Point::origin());
    let (mut lo, mut hi) = (path[0], path[0]);
    for p in &path {
        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    Ok(Problem {
        poses,
        hbar: poses.iter().map(Line::transform_matrix).collect(),
        template,
        dual,
        size,
        circle: template.is_circle(),
        scale,
        low: State::new(
            0.0,
            -3.0 * scale,
            lo.x - CENTRE_MARGIN * scale,
            lo.y - CENTRE_MARGIN * scale,
            (0.05 * scale / size).ln(),
            0.0,
        ),
        high: State::new(
            TAU,
            3.0 * scale,
            hi.x + CENTRE_MARGIN * scale,
            hi.y + CENTRE_MARGIN * scale,
            (5.0 * scale / size).ln(),
            TAU,
        ),
    })
}

/// Every restart's polished result, in restart order (`None` for a run that failed).
fn runs(
    problem: &Problem,
    motion: &Motion,
    conic: &Matrix3<f64>,
    options: &AnnealOptions,
) -> Vec<Option<(State, LineConstraint)>> {
    (0..options.restarts)
        .into_par_iter()
        .map(|k| {
            let mut rng = SplitMix64::stream(options.seed, k as u64);
            let x = problem.anneal(options.iterations, &mut rng);
            let y = problem.polished(&x)?;
            let c = problem.constraint(motion, conic, &y)?;
            Some((y, c))
        })
        .collect()
}

/// Whether two polished states are the same constraint (see [`implicit_constraints`]).
fn same_solution(problem: &Problem, x: &State, y: &State) -> bool {
    let tol = 0.01 * problem.scale;
    let angle_tol = 0.01;
    let close_angle = |a: f64, b: f64, period: f64| {
        let d = (a - b).rem_euclid(period);
        d.min(period - d) <= angle_tol
    };
    let centre = (x[2] - y[2]).hypot(x[3] - y[3]) <= tol;
    if problem.circle {
        return centre && close_angle(x[0], y[0], PI);
    }
    let same_line = (close_angle(x[0], y[0], TAU) && (x[1] - y[1]).abs() <= tol)
        || (close_angle(x[0], y[0] + PI, TAU) && (x[1] + y[1]).abs() <= tol);
    let size = ((x[4].exp() - y[4].exp()) * problem.size).abs() <= tol;
    same_line && centre && size && close_angle(x[5], y[5], PI)
}

#[cfg(test)]
mod tests {
    use super::super::synthetic;
    use super::*;
    use approx::assert_relative_eq;

    fn eq_10_36() -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(
            1.0 / 2.5f64.powi(2),
            1.0 / 1.5f64.powi(2),
            -1.0,
        ))
    }

    #[test]
    fn template_reads_back_and_dual_gives_support() {
        let shape = synthetic::CH10_6_ELLIPSE;
        let conic = conic_matrix(&shape).unwrap();
        let e = Ellipse::from_conic(&conic).unwrap();
        assert_relative_eq!(e.center, Point::new(-1.5, 1.0), epsilon = 1e-12);
        assert_relative_eq!(e.semi_axes[0], 2.5, epsilon = 1e-12);
        assert_relative_eq!(e.semi_axes[1], 1.5, epsilon = 1e-12);
        assert_relative_eq!(e.angle, PI / 6.0, epsilon = 1e-12);
        // Lᵀ C* L = h² − o² for unit-normal lines.
        let dual = dual_conic(&(conic * -3.0)).unwrap();
        for (beta, l) in [(0.3, 2.0), (2.0, -1.0), (4.0, 0.5)] {
            let line = Line::new(beta, l);
            let h = line.homogeneous();
            let o = -line.distance_to(Point::new(-1.5, 1.0));
            assert_relative_eq!(
                h.dot(&(dual * h)),
                shape.support(beta).powi(2) - o * o,
                epsilon = 1e-12
            );
        }
    }

    fn report(solutions: &[LineConstraint]) -> String {
        solutions
            .iter()
            .map(|c| format!("{:?} {:?} err {:.3e}\n", c.body_line, c.fixed, c.error))
            .collect()
    }

    #[test]
    fn ch10_6_ellipse_is_found() {
        let motion = synthetic::ch10_6().unwrap();
        let scale = motion_scale(&motion);
        let t = std::time::Instant::now();
        let solutions =
            implicit_constraints(&motion, &eq_10_36(), &AnnealOptions::default()).unwrap();
        eprintln!("{:?}\n{}", t.elapsed(), report(&solutions));
        let TangentCurve::Ellipse {
            center: c0,
            semi_axes: s0,
            angle: a0,
        } = synthetic::CH10_6_ELLIPSE
        else {
            unreachable!()
        };
        let found = solutions.iter().position(|c| {
            let [cb, sb, l] = c.body_line;
            let line_ok = (cb.abs() < 0.005 && (sb - 1.0).abs() < 0.005 && l.abs() < 0.005)
                || (cb.abs() < 0.005 && (sb + 1.0).abs() < 0.005 && l.abs() < 0.005);
            let TangentCurve::Ellipse {
                center,
                semi_axes,
                angle,
            } = c.fixed
            else {
                return false;
            };
            let d = (angle - a0).rem_euclid(PI);
            line_ok
                && (center[0] - c0[0]).hypot(center[1] - c0[1]) < 0.005 * scale
                && (semi_axes[0] / s0[0] - 1.0).abs() < 0.005
                && (semi_axes[1] / s0[1] - 1.0).abs() < 0.005
                && d.min(PI - d) < 0.005
        });
        let Some(i) = found else {
            panic!("ellipse not found:\n{}", report(&solutions))
        };
        assert!(
            i == 0 || solutions[i].error < 1e-6,
            "{}",
            report(&solutions)
        );
    }

    #[test]
    fn ch10_6_circle_is_found_with_a_circle_template() {
        let motion = synthetic::ch10_6().unwrap();
        let scale = motion_scale(&motion);
        let unit = conic_matrix(&TangentCurve::Circle {
            center: [0.0, 0.0],
            radius: 1.0,
        })
        .unwrap();
        let solutions = implicit_constraints(&motion, &unit, &AnnealOptions::default()).unwrap();
        eprintln!("{}", report(&solutions));
        let [_, (line, circle)] = synthetic::ch10_6_constraints();
        let direction = line.direction();
        let found = solutions
            .iter()
            .find(|c| {
                let TangentCurve::Circle { center, .. } = c.fixed else {
                    return false;
                };
                let cross = c.line().direction().perp(&direction);
                (center[0] - 2.0).hypot(center[1] + 3.0) < 0.005 * scale && cross.abs() < 0.005
            })
            .unwrap_or_else(|| panic!("circle not found:\n{}", report(&solutions)));
        assert!(found.error < 1e-6, "{found:?}");
        // Its parallel through the body origin follows the chapter 10.6 circle.
        let through_origin = found.parallel(&motion, -found.body_line[2]).unwrap();
        assert_relative_eq!(through_origin.body_line[2], 0.0, epsilon = 1e-12);
        let TangentCurve::Circle { radius, .. } = through_origin.fixed else {
            panic!("{through_origin:?}")
        };
        let TangentCurve::Circle { radius: r0, .. } = circle else {
            unreachable!()
        };
        assert!((radius - r0).abs() < 0.005 * r0, "{through_origin:?}");
        assert!(through_origin.error < 1e-6, "{through_origin:?}");
    }

    #[test]
    fn same_seed_same_solutions_on_any_thread_count() {
        let motion = synthetic::ch10_6().unwrap();
        let options = AnnealOptions {
            restarts: 6,
            iterations: 1500,
            seed: 7,
        };
        let first = implicit_constraints(&motion, &eq_10_36(), &options).unwrap();
        let again = implicit_constraints(&motion, &eq_10_36(), &options).unwrap();
        assert_eq!(first, again);
        let single = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| implicit_constraints(&motion, &eq_10_36(), &options).unwrap());
        assert_eq!(first, single);
        let other =
            implicit_constraints(&motion, &eq_10_36(), &AnnealOptions { seed: 8, ..options })
                .unwrap();
        // A different seed starts elsewhere, so the polished numbers differ in their last bits
        // at least.
        assert_ne!(first, other);
    }

    #[test]
    fn bad_input_is_refused() {
        let motion = synthetic::ch10_6().unwrap();
        let options = AnnealOptions::default();
        let two = Motion::new(motion.poses()[..2].to_vec(), false).unwrap();
        assert!(matches!(
            implicit_constraints(&two, &eq_10_36(), &options),
            Err(Error::Degenerate(_))
        ));
        let refused = [
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)), // hyperbola
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -0.5, 0.0, -0.5, 0.0), // parabola y = x²
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0)),   // imaginary
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)),   // a point
            Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, -1.0)),  // two lines
            Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0), // not symmetric
            Matrix3::from_diagonal(&Vector3::new(f64::NAN, 1.0, -1.0)),
            Matrix3::zeros(),
        ];
        for conic in refused {
            assert!(
                matches!(
                    implicit_constraints(&motion, &conic, &options),
                    Err(Error::InvalidOption(_))
                ),
                "{conic}"
            );
        }
        for bad in [
            AnnealOptions {
                restarts: 0,
                ..options
            },
            AnnealOptions {
                iterations: 0,
                ..options
            },
        ] {
            assert!(matches!(
                implicit_constraints(&motion, &eq_10_36(), &bad),
                Err(Error::InvalidOption(_))
            ));
        }
        assert!(conic_matrix(&TangentCurve::Point { point: [0.0, 0.0] }).is_err());
        assert!(conic_matrix(&TangentCurve::Circle {
            center: [0.0, 0.0],
            radius: 0.0
        })
        .is_err());
        // A negated template is the same conic.
        let flipped = implicit_constraints(&motion, &(-eq_10_36()), &options).unwrap();
        assert_eq!(
            flipped,
            implicit_constraints(&motion, &eq_10_36(), &options).unwrap()
        );
    }

    #[test]
    fn crank_driven_ellipse_of_another_size_and_place_is_found() {
        let ellipse = TangentCurve::Ellipse {
            center: [3.0, 0.5],
            semi_axes: [1.2, 0.5],
            angle: 0.4,
        };
        let line = Line::new(1.2, 0.3);
        let motion = synthetic::crank_and_tangent(
            Point::new(0.5, -0.5),
            1.0,
            Point::new(0.0, 0.0),
            line,
            &ellipse,
            1.0,
            80,
        )
        .unwrap();
        let scale = motion_scale(&motion);
        // The template: twice the size, turned, elsewhere.
        let template = conic_matrix(&TangentCurve::Ellipse {
            center: [-1.0, 2.0],
            semi_axes: [2.4, 1.0],
            angle: 2.0,
        })
        .unwrap();
        let solutions =
            implicit_constraints(&motion, &template, &AnnealOptions::default()).unwrap();
        eprintln!("{}", report(&solutions));
        let best = &solutions[0];
        assert!(best.error < 1e-9, "{}", report(&solutions));
        let found = best.line();
        let (dn, dl) = if (found.beta - line.beta).cos() > 0.0 {
            (
                (found.beta - line.beta).sin().abs(),
                (found.l - line.l).abs(),
            )
        } else {
            (
                (found.beta - line.beta).sin().abs(),
                (found.l + line.l).abs(),
            )
        };
        assert!(dn < 1e-6 && dl < 1e-6 * scale, "{best:?}");
        let TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } = best.fixed
        else {
            panic!("{best:?}")
        };
        assert!(
            (center[0] - 3.0).hypot(center[1] - 0.5) < 1e-6 * scale,
            "{best:?}"
        );
        assert_relative_eq!(semi_axes[0], 1.2, max_relative = 1e-6);
        assert_relative_eq!(semi_axes[1], 0.5, max_relative = 1e-6);
        assert!(
            (angle - 0.4)
                .rem_euclid(PI)
                .min((0.4 - angle).rem_euclid(PI))
                < 1e-6
        );
    }

    /// Every body line of the chapter 10.6 motion follows an ellipse of the template's shape:
    /// its normal is `α n_e + γ m` for the ellipse line's and the circle line's normals, so
    /// its offset is `α` times the ellipse's support plus terms linear in the normal and a
    /// constant. The template's own size (`|α| = 1`) picks the x-axis and the line at
    /// `β = 2 β_c − 3π/2`; the restarts that converge end on one of the two.
    #[test]
    fn ch10_6_restarts_end_on_the_two_lines_of_the_template_size() {
        let motion = synthetic::ch10_6().unwrap();
        let options = AnnealOptions::default();
        let problem = problem(&motion, &eq_10_36(), &options).unwrap();
        let all = runs(&problem, &motion, &eq_10_36(), &options);
        let beta_c = synthetic::ch10_6_constraints()[1].0.beta;
        let expected = [PI / 2.0, 2.0 * beta_c - 1.5 * PI];
        let mut counts = [0usize; 2];
        for (_, c) in all.iter().flatten().filter(|(_, c)| c.error < 1e-9) {
            let beta = c.line().beta;
            let hit = expected.iter().position(|b| {
                let d = (beta - b).rem_euclid(PI);
                d.min(PI - d) < 1e-6
            });
            let Some(i) = hit else {
                panic!("unexpected exact solution {c:?}")
            };
            counts[i] += 1;
        }
        let errors: Vec<Option<f64>> = all
            .iter()
            .map(|r| r.as_ref().map(|(_, c)| c.error))
            .collect();
        eprintln!(
            "exact runs per line: {counts:?} of {}; errors {errors:?}",
            options.restarts
        );
        assert!(counts.iter().all(|n| *n > 0), "{counts:?}");
    }
}
