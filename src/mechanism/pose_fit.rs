//! The maximum-likelihood four-bar, slider-crank, elliptical trammel, geared 2R or six-bar
//! of a noisy motion:
//! the mechanism's dimensions fitted to the task poses themselves, not to its pins'
//! trajectories one at a time; and for four-bars and slider-cranks, how closely the poses
//! fix those dimensions (their Cramér–Rao spread, [`spread`]).
//!
//! Each constraint of a pair is its own least-squares optimum over its body point's
//! positions (chapter 7.5), but those positions are not the measurements: the poses are,
//! and a pose's angle noise moves a body point in proportion to its distance from the frame
//! origin, the same angle error moving both pins at once. With Gaussian noise of standard
//! deviation `σ_x` on each origin coordinate and `σ_θ` on each angle, the likelihood of a
//! 1-dof mechanism is that of its nearest reachable pose to each task pose, one input `φ_i`
//! per pose. Maximizing it is the errors-in-variables (orthogonal distance) regression of
//! Boggs, Byrd and Schnabel (1987, "A stable and efficient algorithm for nonlinear
//! orthogonal distance regression", SIAM J. Sci. Stat. Comput. 8), with residuals
//!
//! `(x(φ_i) − x_i) / σ_x,  (y(φ_i) − y_i) / σ_x,  (θ(φ_i) − θ_i) / σ_θ`.
//!
//! The noise we expect of measured poses is a fraction of the motion size `s` on the
//! coordinates and the same fraction in radians on the angles (`σ_x = σ_θ s`, the
//! benchmark's 0.3% and 0.003 rad), so the angle errors are weighted by `s`. Each input
//! `φ_i` is eliminated by a 1-D Gauss–Newton search from the input of the task's own
//! driven pin, and the dimensions are fitted by Levenberg–Marquardt on the projected
//! Jacobian `(I − g gᵀ / gᵀg) J` (`g = ∂r/∂φ_i`): variable projection (Golub and Pereyra
//! 1973, "The differentiation of pseudo-inverses and nonlinear least squares problems
//! whose variables separate", SIAM J. Numer. Anal. 10).
//!
//! The dimensions are the driver (a crank's pivot and length, the trammel's first slider
//! line, the geared 2R's ellipse, or the six-bar's whole four-bar), the two pins in the
//! body and the follower's guide (a rocker's pivot and length, or a slider line's normal
//! angle and offset). Each task pose keeps the assembly branch the starting mechanism puts
//! it on, and a six-bar's four-bar its branch. The ranking compares types by their
//! likelihood at this optimum (`query::criterion`), so every type it ranks on a noisy task
//! should be fitted so; the mechanisms with line constraints keep their constraints' own
//! fits.

use std::cell::RefCell;

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3};

use crate::identify::ellipse::ellipse_constraint;
use crate::identify::least_squares::{levenberg_marquardt_lazy, line_constraint};
use crate::identify::{circle_or_arc, constraint_error, motion_scale, FixedCurve, PointConstraint};
use crate::kinematics::geom::{Point, Pose};
use crate::kinematics::linkage::{FourBar, Grashof, Trammel};
use crate::kinematics::motion::{angle_difference, Motion};
use crate::library::mechanism::Mechanism;
use crate::mechanism::assembly::{assemble, Assembled, Assembly, Constraint, Spread};

/// Steps of the 1-D search for each pose's input.
const INPUT_STEPS: usize = 12;

/// Relative step of the central differences.
const STEP: f64 = 1e-6;

/// Crank angles a six-bar's nearest input is searched from: where its coupler point moves
/// fast, fewer start the search in another pose's valley.
const SIX_BAR_SCAN: usize = 360;

/// The task in units of its motion size about its origins' centroid (`X' = (X − c) / s`),
/// so that the residuals are pose errors over `σ_x` up to one common factor.
struct Normalized {
    center: Vector2<f64>,
    scale: f64,
    poses: Vec<Pose>,
}

impl Normalized {
    fn of(motion: &Motion) -> Option<Normalized> {
        let scale = motion_scale(motion);
        let poses = motion.poses();
        if !(scale > 0.0 && scale.is_finite()) || poses.is_empty() {
            return None;
        }
        let center = poses
            .iter()
            .fold(Vector2::zeros(), |s, p| s + Vector2::new(p.x, p.y))
            / poses.len() as f64;
        let poses = poses
            .iter()
            .map(|p| Pose::new((p.x - center.x) / scale, (p.y - center.y) / scale, p.theta))
            .collect();
        Some(Normalized {
            center,
            scale,
            poses,
        })
    }

    fn fixed(&self, a: [f64; 2]) -> Vector2<f64> {
        (Vector2::new(a[0], a[1]) - self.center) / self.scale
    }

    fn unfixed(&self, a: Vector2<f64>) -> Point {
        Point::from(a * self.scale + self.center)
    }
}

/// The 1-dof mechanisms fitted to poses. Their dimensions `x` hold the driver, the two pins
/// `P, Q` in the body, then the follower's guide: `[a0x, a0y, r, bpx, bpy, bqx, bqy, ..]`
/// for a crank (pivot and length), `[γ, h, bpx, bpy, bqx, bqy, ..]` for a slider driving
/// `P` along the line `(cos γ, sin γ)·X = h`, `[cx, cy, a, b, α, bpx, bpy, bqx, bqy, ..]`
/// for a geared 2R dyad driving `P` round the ellipse of centre `c`, semi-axes `a, b` and
/// axis angle `α` (its crank angle `t` puts `P` at `c + R(α) (a cos t, b sin t)`).
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// A crank, then `.., γ, h]`: the slider line `(cos γ, sin γ)·X = h`.
    SliderCrank,
    /// A crank, then `.., b0x, b0y, r4]`: the rocker's pivot and length.
    FourBar,
    /// A slider, then `.., γ, h]`: the second slider's line (the elliptical trammel). Its
    /// input is the angle of its loop of configurations ([`Trammel`]), not the slider's
    /// stroke: a pose past the end of a stroke, or on the other side there, is no
    /// different from any other.
    Trammel,
    /// A geared 2R, then `.., b0x, b0y, r4]`: a rocker follows.
    Geared2R,
    /// A geared 2R, then `.., γ, h]`: a slider follows.
    Geared2RSlider,
    /// `P` pinned to the coupler point of a four-bar, `[a0x, a0y, b0x, b0y, l2, l3, l4, u,
    /// v, ..]` (pivots, links, the coupler point in the frame at `A` toward `B`), assembled
    /// on branch `inner` (±1, see [`meet`]) and driven by its crank's angle; then
    /// `.., c0x, c0y, r4]`: a rocker follows.
    SixBar { inner: f64 },
    /// The six-bar's four-bar, then `.., γ, h]`: a slider follows.
    SixBarSlider { inner: f64 },
}

impl Kind {
    /// Where the pins' coordinates start in `x`.
    fn pins_at(self) -> usize {
        match self {
            Kind::Trammel => 2,
            Kind::SliderCrank | Kind::FourBar => 3,
            Kind::Geared2R | Kind::Geared2RSlider => 5,
            Kind::SixBar { .. } | Kind::SixBarSlider { .. } => 9,
        }
    }

    /// Whether the follower is a rocker (else a slider).
    fn rocker_follows(self) -> bool {
        matches!(self, Kind::FourBar | Kind::Geared2R | Kind::SixBar { .. })
    }

    /// The pins `P, Q` in the body.
    fn pins(self, x: &[f64]) -> (Vector2<f64>, Vector2<f64>) {
        let i = self.pins_at();
        (
            Vector2::new(x[i], x[i + 1]),
            Vector2::new(x[i + 2], x[i + 3]),
        )
    }

    /// `P` at the input `phi`, the crank's angle (not for the trammel). A six-bar's
    /// four-bar is clamped at its toggle where the input puts it out of reach.
    fn driven(self, x: &[f64], phi: f64) -> Vector2<f64> {
        match self {
            Kind::SixBar { inner } | Kind::SixBarSlider { inner } => {
                let a = Vector2::new(x[0], x[1]) + x[4] * Vector2::new(phi.cos(), phi.sin());
                let e = meet(a, x[5], Vector2::new(x[2], x[3]), x[6], inner);
                a + e * x[7] + Vector2::new(-e.y, e.x) * x[8]
            }
            Kind::SliderCrank | Kind::FourBar | Kind::Trammel => {
                Vector2::new(x[0], x[1]) + x[2] * Vector2::new(phi.cos(), phi.sin())
            }
            Kind::Geared2R | Kind::Geared2RSlider => {
                let (s, c) = x[4].sin_cos();
                let (u, v) = (x[2] * phi.cos(), x[3] * phi.sin());
                Vector2::new(x[0] + c * u - s * v, x[1] + s * u + c * v)
            }
        }
    }

    /// The input that puts `P` nearest where `target` puts it (for the ellipse, the
    /// eccentric angle of the point it scales onto the unit circle; for the trammel, the
    /// loop angle nearest both pins; for a six-bar, whose coupler curve may pass a point
    /// twice, the best of [`SIX_BAR_SCAN`] crank angles by the whole pose error on branch
    /// `sigma`).
    fn input_at(self, x: &[f64], sigma: f64, target: &Pose) -> f64 {
        let (bp, _) = self.pins(x);
        let pin = target.apply(Point::from(bp));
        match self {
            Kind::SixBar { .. } | Kind::SixBarSlider { .. } => (0..SIX_BAR_SCAN)
                .map(|k| std::f64::consts::TAU * k as f64 / SIX_BAR_SCAN as f64)
                .map(|phi| (phi, pose_error(self, x, phi, sigma, target).norm_squared()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(f64::NAN, |(phi, _)| phi),
            Kind::Trammel => trammel(x).map_or(f64::NAN, |t| t.angle_near(target)),
            Kind::SliderCrank | Kind::FourBar => (pin.y - x[1]).atan2(pin.x - x[0]),
            Kind::Geared2R | Kind::Geared2RSlider => {
                let (s, c) = x[4].sin_cos();
                let (dx, dy) = (pin.x - x[0], pin.y - x[1]);
                ((-s * dx + c * dy) / x[3]).atan2((c * dx + s * dy) / x[2])
            }
        }
    }

    /// The follower's reference direction `g` seen from `P` (the slider line's normal, or
    /// the direction toward the rocker's pivot) and the cosine of the coupler's angle from
    /// it, for a coupler of length `l`.
    fn follower(self, x: &[f64], p: Vector2<f64>, l: f64) -> (f64, f64) {
        let i = self.pins_at() + 4;
        if self.rocker_follows() {
            let d = Vector2::new(x[i], x[i + 1]) - p;
            let dd = d.norm();
            (
                d.y.atan2(d.x),
                (l * l - x[i + 2] * x[i + 2] + dd * dd) / (2.0 * l * dd),
            )
        } else {
            let g = x[i];
            (g, (x[i + 1] - (g.cos() * p.x + g.sin() * p.y)) / l)
        }
    }

    /// Whether the dimensions make a mechanism: positive crank, semi-axes and rocker,
    /// distinct pins.
    fn is_mechanism(self, x: &[f64]) -> bool {
        let (bp, bq) = self.pins(x);
        let driver = match self {
            Kind::SliderCrank | Kind::FourBar => x[2] > 0.0,
            Kind::Geared2R | Kind::Geared2RSlider => x[2] > 0.0 && x[3] > 0.0,
            Kind::Trammel => trammel(x).is_some(),
            Kind::SixBar { .. } | Kind::SixBarSlider { .. } => {
                x[4] > 0.0 && x[5] > 0.0 && x[6] > 0.0
            }
        };
        let links = driver && (!self.rocker_follows() || x[self.pins_at() + 6] > 0.0);
        x.iter().all(|v| v.is_finite()) && links && (bq - bp).norm() > 0.0
    }
}

/// The body pose the mechanism `x` takes at input `phi` on the branch `sigma` (±1): the
/// side of the coupler `P Q` from the slider line's normal, or from the line `P B0`. The
/// follower is clamped at its dead centre where the input puts it out of reach.
fn placed(kind: Kind, x: &[f64], phi: f64, sigma: f64) -> Pose {
    if kind == Kind::Trammel {
        return trammel(x).map_or(Pose::new(f64::NAN, f64::NAN, f64::NAN), |t| t.pose(phi));
    }
    let p = kind.driven(x, phi);
    let (bp, bq) = kind.pins(x);
    let pq = bq - bp;
    let (g, c) = kind.follower(x, p, pq.norm());
    let alpha = g + sigma * c.clamp(-1.0, 1.0).acos();
    let theta = alpha - pq.y.atan2(pq.x);
    let (s, c) = theta.sin_cos();
    Pose::new(
        p.x - (c * bp.x - s * bp.y),
        p.y - (s * bp.x + c * bp.y),
        theta,
    )
}

/// The unit direction from `a` to where the circle of radius `l` about `a` meets the circle
/// of radius `r` about `c`, on the side `sign` (±1) of the line `a c`; at the nearest
/// position where they do not meet.
fn meet(a: Vector2<f64>, l: f64, c: Vector2<f64>, r: f64, sign: f64) -> Vector2<f64> {
    let d = c - a;
    let dd = d.norm();
    let cos = ((l * l - r * r + dd * dd) / (2.0 * l * dd)).clamp(-1.0, 1.0);
    let sin = sign * (1.0 - cos * cos).sqrt();
    (d * cos + Vector2::new(-d.y, d.x) * sin) / dd
}

/// The trammel `[γ, h, bpx, bpy, bqx, bqy, γ2, h2]`: pins on the lines
/// `(cos γ, sin γ)·X = h`; `None` for parallel lines.
fn trammel(x: &[f64]) -> Option<Trammel> {
    let line = |g: f64, h: f64| {
        let (s, c) = g.sin_cos();
        (Point::new(c * h, s * h), Vector2::new(-s, c))
    };
    let ((a, u), (b, v)) = (line(x[0], x[1]), line(x[6], x[7]));
    Trammel::new(
        [a, b],
        [u, v],
        [Point::new(x[2], x[3]), Point::new(x[4], x[5])],
    )
}

/// The weighted pose error of the mechanism `x` at input `phi` against `target`.
fn pose_error(kind: Kind, x: &[f64], phi: f64, sigma: f64, target: &Pose) -> Vector3<f64> {
    let at = placed(kind, x, phi, sigma);
    Vector3::new(
        at.x - target.x,
        at.y - target.y,
        angle_difference(at.theta, target.theta),
    )
}

/// The input nearest `target` on branch `sigma`: Gauss–Newton in `φ` from `start`, or
/// else from the input that puts the driven pin where the target puts it, each step halved
/// until it lowers the error.
fn nearest_input(kind: Kind, x: &[f64], sigma: f64, target: &Pose, start: Option<f64>) -> f64 {
    let mut phi = start.unwrap_or_else(|| kind.input_at(x, sigma, target));
    let error = |phi: f64| pose_error(kind, x, phi, sigma, target);
    let mut r = error(phi);
    for _ in 0..INPUT_STEPS {
        let g = (error(phi + STEP) - error(phi - STEP)) / (2.0 * STEP);
        let gg = g.norm_squared();
        if !gg.is_finite() || gg <= 1e-300 {
            break;
        }
        let mut step = -g.dot(&r) / gg;
        let mut moved = false;
        for _ in 0..20 {
            let r2 = error(phi + step);
            if r2.norm_squared() < r.norm_squared() {
                (phi, r, moved) = (phi + step, r2, true);
                break;
            }
            step *= 0.5;
        }
        if !moved || step.abs() < 1e-12 {
            break;
        }
    }
    phi
}

/// Each pose's residuals `r_i` at its nearest input, with the gradients of the projected
/// Jacobian when `gradients` is asked for. A six-bar's inputs are searched from those of
/// the previous call in `warm` (its fit moves them a little at a time), the others' from
/// their driven pin.
fn residuals<const N: usize>(
    kind: Kind,
    x: &SVector<f64, N>,
    task: &[(Pose, f64)],
    warm: &RefCell<Vec<f64>>,
    gradients: bool,
) -> (Vec<f64>, Vec<SVector<f64, N>>) {
    let mut warm = warm.borrow_mut();
    let six_bar = matches!(kind, Kind::SixBar { .. } | Kind::SixBarSlider { .. });
    if !six_bar || warm.len() != task.len() {
        warm.clear();
    }
    let xs = x.as_slice();
    let mut out = (
        Vec::with_capacity(3 * task.len()),
        Vec::with_capacity(3 * task.len()),
    );
    let mut shifted = xs.to_vec();
    for (i, (target, sigma)) in task.iter().enumerate() {
        let phi = nearest_input(kind, xs, *sigma, target, warm.get(i).copied());
        if six_bar && warm.len() == i {
            warm.push(phi);
        } else if six_bar {
            warm[i] = phi;
        }
        let r = pose_error(kind, xs, phi, *sigma, target);
        if !gradients {
            out.0.extend(r.iter());
            continue;
        }
        let g = (pose_error(kind, xs, phi + STEP, *sigma, target)
            - pose_error(kind, xs, phi - STEP, *sigma, target))
            / (2.0 * STEP);
        let gg = g.norm_squared();
        let mut jacobian = [SVector::<f64, N>::zeros(); 3];
        for k in 0..N {
            let h = STEP * (1.0 + xs[k].abs());
            shifted[k] = xs[k] + h;
            let up = pose_error(kind, &shifted, phi, *sigma, target);
            shifted[k] = xs[k] - h;
            let down = pose_error(kind, &shifted, phi, *sigma, target);
            shifted[k] = xs[k];
            let mut column = (up - down) / (2.0 * h);
            if gg > 1e-300 {
                column -= g * (g.dot(&column) / gg);
            }
            for (row, value) in jacobian.iter_mut().zip(column.iter()) {
                row[k] = *value;
            }
        }
        for (value, row) in r.iter().zip(jacobian) {
            out.0.push(*value);
            out.1.push(row);
        }
    }
    out
}

/// The sum of squared weighted pose errors of the mechanism `x` (each pose at its nearest
/// input).
fn cost(kind: Kind, x: &[f64], task: &[(Pose, f64)]) -> f64 {
    task.iter()
        .map(|(target, sigma)| {
            let phi = nearest_input(kind, x, *sigma, target, None);
            pose_error(kind, x, phi, *sigma, target).norm_squared()
        })
        .sum()
}

/// The branch the mechanism `x` puts the task pose `target` on (see [`placed`]).
fn branch(kind: Kind, x: &[f64], target: &Pose) -> f64 {
    if kind == Kind::Trammel {
        return 1.0;
    }
    let (bp, bq) = kind.pins(x);
    let (p, q) = (target.apply(Point::from(bp)), target.apply(Point::from(bq)));
    let (g, _) = kind.follower(x, p.coords, (q - p).norm());
    if angle_difference((q.y - p.y).atan2(q.x - p.x), g) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// A mechanism's dimensions in the layout of [`Kind`], in the task's normalized units.
enum Dimensions {
    SliderCrank(SVector<f64, 9>),
    FourBar(SVector<f64, 10>),
    Trammel(SVector<f64, 8>),
    Geared2R(SVector<f64, 12>),
    Geared2RSlider(SVector<f64, 11>),
    SixBar(SVector<f64, 16>, f64),
    SixBarSlider(SVector<f64, 15>, f64),
}

/// The dimensions of a four-bar's, slider-crank's, elliptical trammel's, geared 2R's or
/// six-bar's `assembly`; `None` for another type.
fn dimensions(task: &Normalized, assembly: &Assembly) -> Option<Dimensions> {
    let [Constraint::Point(p), Constraint::Point(q)] = &assembly.constraints else {
        return None;
    };
    let (bp, bq) = (
        Vector2::from(p.body_point) / task.scale,
        Vector2::from(q.body_point) / task.scale,
    );
    let pins = [bp.x, bp.y, bq.x, bq.y];
    // A line's `(γ, h)`: its normal's angle and its offset along it.
    let line = |point: &[f64; 2], direction: &[f64; 2]| {
        let gamma = direction[1].atan2(direction[0]) + std::f64::consts::FRAC_PI_2;
        [
            gamma,
            Vector2::new(gamma.cos(), gamma.sin()).dot(&task.fixed(*point)),
        ]
    };
    let x = |driver: &[f64], guide: &[f64]| -> Vec<f64> {
        driver.iter().chain(&pins).chain(guide).copied().collect()
    };
    Some(match (&assembly.mechanism, &p.fixed, &q.fixed) {
        (Assembled::SixBar { .. }, FixedCurve::FourBar { mechanism }, follower) => {
            let (four_bar, inner) = inner_four_bar(task, mechanism)?;
            match follower {
                FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
                    let c0 = task.fixed(*center);
                    Dimensions::SixBar(
                        SVector::from_column_slice(&x(
                            &four_bar,
                            &[c0.x, c0.y, radius / task.scale],
                        )),
                        inner,
                    )
                }
                FixedCurve::Line { point, direction } => Dimensions::SixBarSlider(
                    SVector::from_column_slice(&x(&four_bar, &line(point, direction))),
                    inner,
                ),
                _ => return None,
            }
        }
        (
            Assembled::EllipticalTrammel { .. },
            FixedCurve::Line { point, direction },
            FixedCurve::Line {
                point: q_point,
                direction: q_direction,
            },
        ) => Dimensions::Trammel(SVector::from_column_slice(&x(
            &line(point, direction),
            &line(q_point, q_direction),
        ))),
        (
            Assembled::Geared2R { .. },
            FixedCurve::Ellipse {
                center,
                semi_axes,
                angle,
            },
            follower,
        ) => {
            let c = task.fixed(*center);
            let [a, b] = semi_axes.map(|v| v / task.scale);
            let ellipse = [c.x, c.y, a, b, *angle];
            match follower {
                FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. } => {
                    let b0 = task.fixed(*center);
                    Dimensions::Geared2R(SVector::from_column_slice(&x(
                        &ellipse,
                        &[b0.x, b0.y, radius / task.scale],
                    )))
                }
                FixedCurve::Line { point, direction } => Dimensions::Geared2RSlider(
                    SVector::from_column_slice(&x(&ellipse, &line(point, direction))),
                ),
                _ => return None,
            }
        }
        (
            _,
            FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
            follower,
        ) => {
            let a0 = task.fixed(*center);
            let crank = [a0.x, a0.y, radius / task.scale];
            match (&assembly.mechanism, follower) {
                (Assembled::SliderCrank { .. }, FixedCurve::Line { point, direction }) => {
                    Dimensions::SliderCrank(SVector::from_column_slice(&x(
                        &crank,
                        &line(point, direction),
                    )))
                }
                (
                    Assembled::FourBar { .. },
                    FixedCurve::Circle { center, radius } | FixedCurve::Arc { center, radius, .. },
                ) => {
                    let b0 = task.fixed(*center);
                    Dimensions::FourBar(SVector::from_column_slice(&x(
                        &crank,
                        &[b0.x, b0.y, radius / task.scale],
                    )))
                }
                _ => return None,
            }
        }
        _ => return None,
    })
}

/// A six-bar's four-bar `mechanism` in the layout of [`Kind::SixBar`] (normalized units,
/// the crank's angle absolute) and its branch there; `None` unless the link at one of its
/// pivots turns fully on the circuit traced. That link is the crank of the layout (a
/// rocker-crank's rocker: the four-bar is then read from `B0`, its coupler point in the
/// frame at `B` toward `A`), and the fit keeps it turning.
fn inner_four_bar(task: &Normalized, mechanism: &Mechanism) -> Option<([f64; 9], f64)> {
    let Mechanism::FourBar {
        linkage, circuit, ..
    } = mechanism
    else {
        return None;
    };
    let traced = linkage.circuit(*circuit, 8)?;
    let at = linkage.position(traced.input_angles[0], traced.branches[0])?;
    let (read, pin) = if traced.full_rotation {
        (*linkage, at.a)
    } else if linkage.grashof() == Grashof::RockerCrank {
        let [u, v] = linkage.coupler_point;
        let [a0, b0] = linkage.ground;
        let l3 = linkage.coupler;
        let reversed = FourBar::new([b0, a0], linkage.rocker, l3, linkage.crank, [l3 - u, -v]);
        (reversed.ok()?, at.b)
    } else {
        return None;
    };
    let (a0, b0) = (
        task.fixed(read.ground[0].into()),
        task.fixed(read.ground[1].into()),
    );
    let s = task.scale;
    let x = [
        a0.x,
        a0.y,
        b0.x,
        b0.y,
        read.crank / s,
        read.coupler / s,
        read.rocker / s,
        read.coupler_point[0] / s,
        read.coupler_point[1] / s,
    ];
    [1.0, -1.0]
        .into_iter()
        .find(|&inner| traces(task, &x, inner, &read, pin, at.coupler_point))
        .map(|inner| (x, inner))
}

/// Whether the six-bar dimensions `x` on the inner branch `inner` put the coupler point at
/// `point` when their crank turns to `pin` about `read`'s first pivot (both fixed-frame).
fn traces(
    task: &Normalized,
    x: &[f64],
    inner: f64,
    read: &FourBar,
    pin: Point,
    point: Point,
) -> bool {
    let turn = pin - read.ground[0];
    let driven = Kind::SixBar { inner }.driven(x, turn.y.atan2(turn.x));
    (driven - task.fixed(point.into())).norm() <= 1e-6
}

/// The four-bar of the six-bar dimensions `x` (fitted on branch `inner`) in the task's
/// units, on the circuit that branch traces; `None` when its crank no longer turns fully.
fn outer_four_bar(task: &Normalized, x: &[f64], inner: f64) -> Option<Mechanism> {
    let s = task.scale;
    let ground = [
        task.unfixed(Vector2::new(x[0], x[1])),
        task.unfixed(Vector2::new(x[2], x[3])),
    ];
    let linkage = FourBar::new(ground, x[4] * s, x[5] * s, x[6] * s, [x[7] * s, x[8] * s]).ok()?;
    (0..2).find_map(|circuit| {
        let traced = linkage.circuit(circuit, 8)?;
        let at = linkage.position(traced.input_angles[0], traced.branches[0])?;
        (traced.full_rotation && traces(task, x, inner, &linkage, at.a, at.coupler_point)).then(
            || Mechanism::FourBar {
                grashof: linkage.grashof(),
                linkage,
                circuit,
            },
        )
    })
}

/// The [`Spread`] of a four-bar's or slider-crank's `assembly` on the task `motion`; `None`
/// for another type, or when the poses do not determine its dimensions.
///
/// The pose residuals `r` (3 per pose, each pose at its nearest input) and their Jacobian
/// `J`, the inputs projected out as in the fit, give the information `JᵀJ / σ²`; with
/// `σ² = |r|² / (2n − N)` for `n` poses (one input each) and `N` dimensions, the bound is
/// `Σ = σ² (JᵀJ)⁻¹`, in the task's units times its motion size.
pub(crate) fn spread(motion: &Motion, assembly: &Assembly) -> Option<Spread> {
    let task = Normalized::of(motion)?;
    let s = task.scale;
    let spread = match dimensions(&task, assembly)? {
        Dimensions::FourBar(x) => {
            let cov = covariance(Kind::FourBar, &x, &task)?;
            Spread::FourBar {
                ground: [point_spread(&cov, 0) * s, point_spread(&cov, 7) * s],
            }
        }
        Dimensions::SliderCrank(x) => {
            let cov = covariance(Kind::SliderCrank, &x, &task)?;
            // The offset at the slider pin's centroid `c` on the line `n(γ)·X = h` moves by
            // `δh − δγ · n'(γ)·c`.
            let centroid = task.poses.iter().fold(Vector2::zeros(), |c, p| {
                c + p.apply(Point::new(x[5], x[6])).coords
            }) / task.poses.len() as f64;
            let w = Vector2::new(-Vector2::new(-x[7].sin(), x[7].cos()).dot(&centroid), 1.0);
            let block = Matrix2::new(cov[(7, 7)], cov[(7, 8)], cov[(8, 7)], cov[(8, 8)]);
            Spread::SliderCrank {
                crank_pivot: point_spread(&cov, 0) * s,
                slider_point: w.dot(&(block * w)).max(0.0).sqrt() * s,
                slider_direction: cov[(7, 7)].max(0.0).sqrt(),
            }
        }
        Dimensions::Trammel(_)
        | Dimensions::Geared2R(_)
        | Dimensions::Geared2RSlider(_)
        | Dimensions::SixBar(..)
        | Dimensions::SixBarSlider(..) => return None,
    };
    Some(spread)
}

/// The RMS length of the deviation of the point at dimensions `i, i + 1` (`sqrt(tr Σ)`).
fn point_spread<const N: usize>(cov: &SMatrix<f64, N, N>, i: usize) -> f64 {
    (cov[(i, i)] + cov[(i + 1, i + 1)]).max(0.0).sqrt()
}

/// The Cramér–Rao covariance `σ² (JᵀJ)⁻¹` of the dimensions `x` of a `kind` fitted to the
/// poses of `task` (see [`spread`]); `None` when it is singular, not finite, or the poses
/// are too few.
fn covariance<const N: usize>(
    kind: Kind,
    x: &SVector<f64, N>,
    task: &Normalized,
) -> Option<SMatrix<f64, N, N>> {
    let n = task.poses.len();
    let freedom = (2 * n).checked_sub(N).filter(|f| *f > 0)?;
    let sides: Vec<(Pose, f64)> = task
        .poses
        .iter()
        .map(|pose| (*pose, branch(kind, x.as_slice(), pose)))
        .collect();
    let (r, rows) = residuals(kind, x, &sides, &RefCell::default(), true);
    let sigma2 = r.iter().map(|v| v * v).sum::<f64>() / freedom as f64;
    let info = rows
        .iter()
        .fold(SMatrix::<f64, N, N>::zeros(), |m, g| m + g * g.transpose());
    let cov = info.try_inverse()? * sigma2;
    cov.iter().all(|v| v.is_finite()).then_some(cov)
}

/// The four-bar, slider-crank, elliptical trammel, geared 2R or six-bar `assembly` with its
/// dimensions refined by the maximum-likelihood fit of its motion to the task poses (see the
/// module docs); `None` for another mechanism, when the fit degenerates or does not lower
/// the pose errors, or when the refined mechanism does not assemble on the task as well as
/// the given one (unassembled poses, branch changes, driver jumps).
pub(crate) fn refine(motion: &Motion, assembly: &Assembly) -> Option<Assembly> {
    let task = Normalized::of(motion)?;
    let scale = task.scale;
    let pin = |x: &[f64], i: usize| Point::new(x[i] * scale, x[i + 1] * scale);
    // The line `(cos γ, sin γ)·X' = h` of the normalized task in the task's own units.
    let line = |gamma: f64, h: f64| {
        (
            gamma,
            h * scale + Vector2::new(gamma.cos(), gamma.sin()).dot(&task.center),
        )
    };
    // The geared 2R's ellipse, `x`'s first five dimensions, traced by its pin `P`.
    let ellipse = |x: &[f64]| {
        let c = task.unfixed(Vector2::new(x[0], x[1]));
        ellipse_constraint(
            motion,
            pin(x, 5),
            [c.x, c.y],
            [x[2] * scale, x[3] * scale],
            x[4],
        )
    };
    // A six-bar's pin `P` on the coupler curve of its fitted four-bar.
    let coupler = |x: &[f64], inner: f64| {
        let mut c = PointConstraint {
            family: "four-bar",
            body_point: [x[9] * scale, x[10] * scale],
            fixed: FixedCurve::FourBar {
                mechanism: outer_four_bar(&task, x, inner)?,
            },
            error: 0.0,
            undetermined: false,
        };
        c.error = constraint_error(motion, &c);
        Some(c)
    };
    let (mut driver, mut follower) = match dimensions(&task, assembly)? {
        Dimensions::SliderCrank(x0) => {
            let x = fit(Kind::SliderCrank, x0, &task)?;
            let (gamma, h) = line(x[7], x[8]);
            (
                circle_or_arc(
                    motion,
                    pin(x.as_slice(), 3),
                    task.unfixed(Vector2::new(x[0], x[1])),
                    x[2] * scale,
                ),
                line_constraint(motion, pin(x.as_slice(), 5), gamma, h),
            )
        }
        Dimensions::FourBar(x0) => {
            let x = fit(Kind::FourBar, x0, &task)?;
            (
                circle_or_arc(
                    motion,
                    pin(x.as_slice(), 3),
                    task.unfixed(Vector2::new(x[0], x[1])),
                    x[2] * scale,
                ),
                circle_or_arc(
                    motion,
                    pin(x.as_slice(), 5),
                    task.unfixed(Vector2::new(x[7], x[8])),
                    x[9] * scale,
                ),
            )
        }
        Dimensions::Trammel(x0) => {
            let x = fit(Kind::Trammel, x0, &task)?;
            let ((g0, h0), (g1, h1)) = (line(x[0], x[1]), line(x[6], x[7]));
            (
                line_constraint(motion, pin(x.as_slice(), 2), g0, h0),
                line_constraint(motion, pin(x.as_slice(), 4), g1, h1),
            )
        }
        Dimensions::Geared2R(x0) => {
            let x = fit(Kind::Geared2R, x0, &task)?;
            (
                ellipse(x.as_slice()),
                circle_or_arc(
                    motion,
                    pin(x.as_slice(), 7),
                    task.unfixed(Vector2::new(x[9], x[10])),
                    x[11] * scale,
                ),
            )
        }
        Dimensions::Geared2RSlider(x0) => {
            let x = fit(Kind::Geared2RSlider, x0, &task)?;
            let (gamma, h) = line(x[9], x[10]);
            (
                ellipse(x.as_slice()),
                line_constraint(motion, pin(x.as_slice(), 7), gamma, h),
            )
        }
        Dimensions::SixBar(x0, inner) => {
            let x = fit(Kind::SixBar { inner }, x0, &task)?;
            (
                coupler(x.as_slice(), inner)?,
                circle_or_arc(
                    motion,
                    pin(x.as_slice(), 11),
                    task.unfixed(Vector2::new(x[13], x[14])),
                    x[15] * scale,
                ),
            )
        }
        Dimensions::SixBarSlider(x0, inner) => {
            let x = fit(Kind::SixBarSlider { inner }, x0, &task)?;
            let (gamma, h) = line(x[13], x[14]);
            (
                coupler(x.as_slice(), inner)?,
                line_constraint(motion, pin(x.as_slice(), 11), gamma, h),
            )
        }
    };
    let undetermined = |c: &Constraint| matches!(c, Constraint::Point(p) if p.undetermined);
    driver.undetermined = undetermined(&assembly.constraints[0]);
    follower.undetermined = undetermined(&assembly.constraints[1]);
    if !(driver.error.is_finite() && follower.error.is_finite()) {
        return None;
    }
    let out = assemble(motion, &driver, &follower)?;
    let (old, new) = (&assembly.verification, &out.verification);
    let keeps = out.type_name == assembly.type_name
        && new.unassembled <= old.unassembled
        && new.branch_changes <= old.branch_changes
        && new.driver_jumps <= old.driver_jumps
        && new.change_point == old.change_point;
    keeps.then_some(out)
}

/// The weighted pose residuals `(Δx / s, Δy / s, Δθ)` of a four-bar, slider-crank,
/// elliptical trammel, geared 2R or six-bar `assembly` (`s` the motion size), three a task
/// pose: each task pose
/// against the mechanism's nearest pose on the branch it puts that pose on, the input
/// searched (the residuals the fit minimizes; `None` for another mechanism). Unlike a
/// re-assembly that places the driver pin where the task puts it, the nearest pose is
/// found through the follower's dead centres too.
pub(crate) fn pose_residuals(motion: &Motion, assembly: &Assembly) -> Option<Vec<f64>> {
    let task = Normalized::of(motion)?;
    let of = |kind: Kind, x: &[f64]| {
        task.poses
            .iter()
            .flat_map(|pose| {
                let sigma = branch(kind, x, pose);
                let phi = nearest_input(kind, x, sigma, pose, None);
                let r = pose_error(kind, x, phi, sigma, pose);
                [r.x, r.y, r.z]
            })
            .collect::<Vec<f64>>()
    };
    let residuals = match dimensions(&task, assembly)? {
        Dimensions::SliderCrank(x) => of(Kind::SliderCrank, x.as_slice()),
        Dimensions::FourBar(x) => of(Kind::FourBar, x.as_slice()),
        Dimensions::Trammel(x) => of(Kind::Trammel, x.as_slice()),
        Dimensions::Geared2R(x) => of(Kind::Geared2R, x.as_slice()),
        Dimensions::Geared2RSlider(x) => of(Kind::Geared2RSlider, x.as_slice()),
        Dimensions::SixBar(x, inner) => of(Kind::SixBar { inner }, x.as_slice()),
        Dimensions::SixBarSlider(x, inner) => of(Kind::SixBarSlider { inner }, x.as_slice()),
    };
    residuals.iter().all(|r| r.is_finite()).then_some(residuals)
}

/// The fitted `kind` from `x0`, when every dimension is finite, the links are not
/// degenerate and the fit lowers the pose errors.
fn fit<const N: usize>(
    kind: Kind,
    x0: SVector<f64, N>,
    task: &Normalized,
) -> Option<SVector<f64, N>> {
    let sides_of = |x: &SVector<f64, N>| -> Vec<(Pose, f64)> {
        task.poses
            .iter()
            .map(|pose| (*pose, branch(kind, x.as_slice(), pose)))
            .collect()
    };
    let mut sides = sides_of(&x0);
    let before = cost(kind, x0.as_slice(), &sides);
    let (mut x, mut after) = (x0, before);
    // A start far from the optimum may put poses near a dead centre on the wrong branch:
    // the fit is repeated on the branches its result gives them while that lowers the cost.
    for _ in 0..BRANCH_ROUNDS {
        let warm = RefCell::default();
        let (next, cost) = levenberg_marquardt_lazy(x, |x, gradients| {
            residuals(kind, x, &sides, &warm, gradients)
        });
        if !(cost < after && kind.is_mechanism(next.as_slice())) {
            break;
        }
        (x, after) = (next, cost);
        let again = sides_of(&x);
        if again == sides {
            break;
        }
        sides = again;
        after = self::cost(kind, x.as_slice(), &sides);
    }
    (after < before).then_some(x)
}

/// Rounds of the fit, each on the branches the previous one gives the poses.
const BRANCH_ROUNDS: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::{circle_point_from, line_point_from, PointConstraint};
    use crate::numeric::rng::SplitMix64;
    use std::f64::consts::TAU;

    /// A slider-crank's motion (crank 1 about the origin, coupler 3, the slider on the line
    /// `y = 0.5`) with its body frame far from both pins: the pose angles' noise then moves
    /// the pins most, and the separate fits are off by up to 4.6% of the motion size.
    fn far_frame_slider_crank() -> (Vec<Pose>, [Point; 2]) {
        let (e, l) = (0.5, 3.0);
        let body = Pose::new(1.0, -3.5, 0.3);
        let poses = (0..100)
            .map(|i| {
                let phi = std::f64::consts::TAU * i as f64 / 100.0;
                let a = Point::new(phi.cos(), phi.sin());
                let bx = a.x + (l * l - (e - a.y).powi(2)).sqrt();
                Pose::new(a.x, a.y, (e - a.y).atan2(bx - a.x)).compose(&body)
            })
            .collect();
        let inv = body.inverse();
        (
            poses,
            [inv.apply(Point::origin()), inv.apply(Point::new(l, 0.0))],
        )
    }

    /// The poses with the benchmark's noise: 0.3% of the motion size `s` on each origin
    /// coordinate, 0.003 rad on each angle.
    fn noisy(clean: &[Pose], s: f64, rng: &mut SplitMix64) -> Motion {
        let poses = clean
            .iter()
            .map(|p| {
                Pose::new(
                    p.x + 0.003 * s * rng.normal(),
                    p.y + 0.003 * s * rng.normal(),
                    p.theta + 0.003 * rng.normal(),
                )
            })
            .collect();
        Motion::new(poses, true).unwrap()
    }

    /// The chapter 7.6 crank-rocker (pivots `(0, 0)`, `(3.8, 0)`; pins `(0, 0)`, `(5, 0)`
    /// in the body) assembled from its two pins' circles fitted to `motion`, scaled by `k`.
    fn fitted_crank_rocker(motion: &Motion, k: f64) -> Assembly {
        let crank = circle_point_from(motion, Point::new(0.0, 0.0)).unwrap();
        let rocker = circle_point_from(motion, Point::new(5.0 * k, 0.0)).unwrap();
        assemble(motion, &crank, &rocker).unwrap()
    }

    fn ground(a: &Assembly) -> [Point; 2] {
        let Assembled::FourBar { linkage, .. } = &a.mechanism else {
            panic!("not a four-bar: {}", a.type_name);
        };
        linkage.ground
    }

    /// Over repeated noise, the RMS deviation of the fitted pivots from the generating ones
    /// is the spread each fit reports (12 draws measure an RMS to about 15%).
    #[test]
    fn the_spread_is_the_pivots_deviation_over_repeated_noise() {
        let clean = crate::identify::testing::crank_rocker().1;
        let s = motion_scale(&clean);
        let truth = [Point::new(0.0, 0.0), Point::new(3.8, 0.0)];
        let mut rng = SplitMix64::new(7);
        let (mut squares, mut spreads) = ([0.0; 2], Vec::new());
        for _ in 0..12 {
            let motion = noisy(clean.poses(), s, &mut rng);
            let assembly = fitted_crank_rocker(&motion, 1.0);
            let Some(Spread::FourBar { ground: spread }) = spread(&motion, &assembly) else {
                panic!("no four-bar spread");
            };
            for (k, (g, t)) in ground(&assembly).iter().zip(truth).enumerate() {
                squares[k] += (g - t).norm_squared() / 12.0;
            }
            spreads.push(spread);
        }
        for k in 0..2 {
            let mut reported: Vec<f64> = spreads.iter().map(|g| g[k]).collect();
            reported.sort_by(f64::total_cmp);
            let ratio = squares[k].sqrt() / reported[6];
            assert!(
                (0.6..1.6).contains(&ratio),
                "pivot {k}: {ratio} {reported:?}"
            );
        }

        let (clean, [bp, bq]) = far_frame_slider_crank();
        let s = motion_scale(&Motion::new(clean.clone(), true).unwrap());
        let (mut square, mut reported) = (0.0, Vec::new());
        for _ in 0..12 {
            let motion = noisy(&clean, s, &mut rng);
            let crank = circle_point_from(&motion, bp).unwrap();
            let slider = line_point_from(&motion, bq).unwrap();
            let refined = refine(&motion, &assemble(&motion, &crank, &slider).unwrap()).unwrap();
            let (
                Assembled::SliderCrank { crank_pivot, .. },
                Some(Spread::SliderCrank {
                    crank_pivot: spread,
                    ..
                }),
            ) = (&refined.mechanism, spread(&motion, &refined))
            else {
                panic!("no slider-crank spread");
            };
            square += (crank_pivot[0].powi(2) + crank_pivot[1].powi(2)) / 12.0;
            reported.push(spread);
        }
        reported.sort_by(f64::total_cmp);
        let ratio = square.sqrt() / reported[6];
        assert!(
            (0.6..1.6).contains(&ratio),
            "crank pivot: {ratio} {reported:?}"
        );
    }

    /// The spread is in the task's units: a similarity of the task moves its length scale
    /// and nothing else.
    #[test]
    fn the_spread_follows_a_similarity_of_the_task() {
        let clean = crate::identify::testing::crank_rocker().1;
        let s = motion_scale(&clean);
        let mut rng = SplitMix64::new(3);
        let motion = noisy(clean.poses(), s, &mut rng);
        let spread_of =
            |motion: &Motion, k: f64| match spread(motion, &fitted_crank_rocker(motion, k)) {
                Some(Spread::FourBar { ground }) => ground,
                other => panic!("{other:?}"),
            };
        let base = spread_of(&motion, 1.0);
        // The JSON field names are the mechanism's own.
        assert_eq!(
            serde_json::to_value(Spread::FourBar { ground: base }).unwrap(),
            serde_json::json!({ "ground": base })
        );
        assert!(
            base.iter().all(|g| *g > 1e-4 * s && *g < 0.1 * s),
            "{base:?}"
        );
        for k in [1e-12, 1e-3, 7.0, 1e12] {
            let place = Pose::new(
                rng.range(-5.0, 5.0) * k,
                rng.range(-5.0, 5.0) * k,
                rng.range(0.0, 6.0),
            );
            let moved = motion
                .poses()
                .iter()
                .map(|p| place.compose(&Pose::new(p.x * k, p.y * k, p.theta)))
                .collect();
            let got = spread_of(&Motion::new(moved, true).unwrap(), k);
            for (g, b) in got.iter().zip(base) {
                assert!(
                    (g / (b * k) - 1.0).abs() < 1e-6,
                    "scale {k}: {got:?} against {base:?}"
                );
            }
        }
    }

    /// The benchmark's distance of a slider-crank from the generating one over the motion
    /// size `s`: crank pivot, slider direction (times `s`) and the slider point's offset
    /// from the line `y = 0.5`, the largest.
    fn distance(a: &Assembly, s: f64) -> f64 {
        let Assembled::SliderCrank {
            crank_pivot,
            slider_point,
            slider_direction,
            ..
        } = a.mechanism
        else {
            return f64::INFINITY;
        };
        let pivot = crank_pivot[0].hypot(crank_pivot[1]) / s;
        let direction =
            (slider_direction[1] / slider_direction[0].hypot(slider_direction[1])).abs();
        let offset = (slider_point[1] - 0.5).abs() / s;
        pivot.max(direction).max(offset)
    }

    #[test]
    fn the_pose_fit_brings_a_noisy_slider_crank_closer_to_the_generating_one() {
        let (clean, [bp, bq]) = far_frame_slider_crank();
        let s = motion_scale(&Motion::new(clean.clone(), true).unwrap());
        let mut rng = SplitMix64::new(15);
        let (mut separate, mut fitted) = (Vec::new(), Vec::new());
        for _ in 0..12 {
            let motion = noisy(&clean, s, &mut rng);
            let crank = circle_point_from(&motion, bp).unwrap();
            let slider = line_point_from(&motion, bq).unwrap();
            let assembly = assemble(&motion, &crank, &slider).unwrap();
            let refined = refine(&motion, &assembly).unwrap();
            assert_eq!(refined.type_name, "slider-crank");
            separate.push(distance(&assembly, s));
            fitted.push(distance(&refined, s));
        }
        // Over these 12 draws: RMS 2.2% separately, 1.7% fitted; 10 and 11 within 3%.
        let rms = |d: &[f64]| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        let within = |d: &[f64]| d.iter().filter(|x| **x <= 0.03).count();
        assert!(
            rms(&fitted) < 0.8 * rms(&separate),
            "{separate:.4?} {fitted:.4?}"
        );
        assert!(
            within(&fitted) > within(&separate),
            "{separate:.4?} {fitted:.4?}"
        );
    }

    /// A geared 2R's motion: the pin `P` driven round the ellipse of centre `(0.2, −0.1)`,
    /// semi-axes 2 and 0.8 at 0.4 rad, the pin `Q` (3 from `P`) on the rocker of pivot
    /// `(0.5, 4)` and length 3.5, the body frame far from both (as in
    /// [`far_frame_slider_crank`]); its pins in the body and the generating ellipse.
    fn geared_2r() -> (Vec<Pose>, [Point; 2], [f64; 5]) {
        let ellipse = [0.2, -0.1, 2.0, 0.8, 0.4];
        let (b0, r4) = (Point::new(0.5, 4.0), 3.5);
        let x = [ellipse.as_slice(), &[0.0, 0.0, 3.0, 0.5, b0.x, b0.y, r4]].concat();
        let body = Pose::new(1.0, -3.5, 0.3);
        let poses = (0..100)
            .map(|i| placed(Kind::Geared2R, &x, TAU * i as f64 / 100.0, 1.0).compose(&body))
            .collect();
        let inv = body.inverse();
        (
            poses,
            [inv.apply(Point::origin()), inv.apply(Point::new(3.0, 0.5))],
            ellipse,
        )
    }

    /// From its pins' separate fits, the pose fit brings a noisy geared 2R's pose residuals
    /// to the noise and its ellipse nearer the generating one; the ranking's residuals are
    /// the fit's.
    #[test]
    fn the_pose_fit_brings_a_noisy_geared_2r_to_its_maximum_likelihood() {
        use crate::identify::ellipse::ellipse_points;
        let (clean, [bp, bq], truth) = geared_2r();
        let clean_motion = Motion::new(clean.clone(), true).unwrap();
        // The generator is a mechanism: its pins trace the ellipse and the circle.
        let traced = clean_motion.trajectory(bq);
        assert!(traced
            .iter()
            .all(|q| ((q - Point::new(0.5, 4.0)).norm() - 3.5).abs() < 1e-9));
        let s = motion_scale(&clean_motion);
        let mut rng = SplitMix64::new(21);
        let rms = |r: &[f64]| (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
        let centre_off = |a: &Assembly| match a.constraints[0] {
            Constraint::Point(PointConstraint {
                fixed: FixedCurve::Ellipse { center, .. },
                ..
            }) => (center[0] - truth[0]).hypot(center[1] - truth[1]) / s,
            _ => f64::INFINITY,
        };
        let (mut separate, mut fitted) = (Vec::new(), Vec::new());
        for _ in 0..6 {
            let motion = noisy(&clean, s, &mut rng);
            let driver = ellipse_points(&motion, &[bp]).unwrap().remove(0);
            let follower = circle_point_from(&motion, bq).unwrap();
            let assembly = assemble(&motion, &driver, &follower).unwrap();
            assert_eq!(assembly.type_name, "geared-2r");
            let refined = refine(&motion, &assembly).expect("the fit lowers the pose errors");
            assert_eq!(refined.type_name, "geared-2r");
            let (before, after) = (
                rms(&pose_residuals(&motion, &assembly).unwrap()),
                rms(&pose_residuals(&motion, &refined).unwrap()),
            );
            assert!(after < before, "{before} -> {after}");
            // 300 residuals of standard deviation 0.003, less 100 inputs and 12 dimensions
            // fitted: the optimum leaves about 0.003 · √(188 / 300) = 0.0024.
            assert!(after < 0.003 && after > 0.002, "{after}");
            separate.push(centre_off(&assembly));
            fitted.push(centre_off(&refined));
        }
        // Over these 6 draws the centre is off by 2.1% of the motion size on average
        // separately, 1.1% fitted.
        let mean = |d: &[f64]| d.iter().sum::<f64>() / d.len() as f64;
        assert!(
            mean(&fitted) < 0.7 * mean(&separate),
            "{separate:.4?} {fitted:.4?}"
        );
    }

    /// A Stephenson six-bar's motion: the pin `P` (the body origin) on the coupler point
    /// `(1.5, 1.2)` of the chapter 7.6 crank-rocker, the pin `Q = (4, 0.5)` on a rocker
    /// about `(3, 7)` of the length that keeps it near the middle of its reach; its
    /// dimensions in the layout of [`Kind::SixBar`], on the inner branch `+1`.
    fn six_bar() -> (Vec<Pose>, [f64; 16]) {
        let mut x = [
            0.0, 0.0, 3.8, 0.0, 2.4, 5.0, 4.6, 1.5, 1.2, 0.0, 0.0, 4.0, 0.5, 3.0, 7.0, 0.0,
        ];
        let kind = Kind::SixBar { inner: 1.0 };
        let c0 = Vector2::new(x[13], x[14]);
        let reach: Vec<f64> = (0..360)
            .map(|k| (kind.driven(&x, TAU * k as f64 / 360.0) - c0).norm())
            .collect();
        let (lo, hi) = reach
            .iter()
            .fold((f64::MAX, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
        // Within the dyad's reach `r ± l` with a margin at every crank angle.
        let l = 4.0f64.hypot(0.5);
        x[15] = 0.5 * (lo + hi);
        assert!(hi - lo < 1.6 * l, "{lo} {hi}");
        let poses = (0..100)
            .map(|i| placed(kind, &x, TAU * i as f64 / 100.0, 1.0))
            .collect();
        (poses, x)
    }

    /// From its exact constraints, the pose fit brings a noisy six-bar's pose residuals to
    /// the noise (as a four-bar's), keeping its type and its inner four-bar's circuit,
    /// whichever of its pivots the four-bar is read from; the ranking's residuals are the
    /// fit's.
    #[test]
    fn the_pose_fit_brings_a_noisy_six_bar_to_its_maximum_likelihood() {
        let (clean, x) = six_bar();
        let unit = Normalized {
            center: Vector2::zeros(),
            scale: 1.0,
            poses: clean.clone(),
        };
        let crank_rocker = outer_four_bar(&unit, &x, 1.0).expect("the crank turns fully");
        // The same four-bar read from its other pivot is a rocker-crank, its input rocking:
        // the circuit through the first pose's pin.
        let reversed = FourBar::new(
            [Point::new(3.8, 0.0), Point::origin()],
            4.6,
            5.0,
            2.4,
            [3.5, -1.2],
        )
        .unwrap();
        assert_eq!(reversed.grashof(), Grashof::RockerCrank);
        let near = |c: &usize| {
            let traced = reversed.circuit(*c, 720).unwrap();
            let pin = clean[0].apply(Point::origin());
            traced
                .points
                .iter()
                .map(|q| (q - pin).norm())
                .fold(f64::MAX, f64::min)
        };
        let circuit = (0..2).min_by(|a, b| near(a).total_cmp(&near(b))).unwrap();
        assert!(near(&circuit) < 0.05, "{}", near(&circuit));
        let rocker_crank = Mechanism::FourBar {
            linkage: reversed,
            grashof: reversed.grashof(),
            circuit,
        };
        let clean_motion = Motion::new(clean.clone(), true).unwrap();
        let s = motion_scale(&clean_motion);
        let rms = |r: &[f64]| (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
        let mut rng = SplitMix64::new(5);
        for draw in 0..4 {
            let motion = noisy(&clean, s, &mut rng);
            let mechanism = if draw % 2 == 0 {
                &crank_rocker
            } else {
                &rocker_crank
            };
            let mut driver = PointConstraint {
                family: "four-bar",
                body_point: [0.0, 0.0],
                fixed: FixedCurve::FourBar {
                    mechanism: mechanism.clone(),
                },
                error: 0.0,
                undetermined: false,
            };
            driver.error = constraint_error(&motion, &driver);
            let follower = circle_or_arc(
                &motion,
                Point::new(x[11], x[12]),
                Point::new(x[13], x[14]),
                x[15],
            );
            let assembly = assemble(&motion, &driver, &follower).unwrap();
            assert_eq!(assembly.type_name, "six-bar");
            let refined = refine(&motion, &assembly).expect("the fit lowers the pose errors");
            assert_eq!(refined.type_name, "six-bar");
            let (before, after) = (
                rms(&pose_residuals(&motion, &assembly).unwrap()),
                rms(&pose_residuals(&motion, &refined).unwrap()),
            );
            // 300 residuals of standard deviation 0.003, less 100 inputs and 16 dimensions
            // fitted: the optimum leaves about 0.003 · √(184 / 300) = 0.0023.
            assert!(
                after < before && after < 0.0026 && after > 0.002,
                "{before} -> {after}"
            );
            assert!(
                refined.verification.unassembled == 0,
                "{:?}",
                refined.verification
            );
        }
    }
}
