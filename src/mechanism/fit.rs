//! How well a mechanism's own curve fits task points, and local refinement of a mechanism's
//! dimensions on that true point-to-curve fit (Levenberg–Marquardt).

use nalgebra::{DMatrix, DVector};

use crate::kinematics::geom::Point;
use crate::kinematics::linkage::FourBar;
use crate::library::mechanism::Mechanism;
use crate::shape::distance::{feet_along, nearest_feet, rms_distance, Foot};
use crate::shape::spline::SPARSE_PATH_POINTS;

/// DESIGN `fit_error`: the RMS distance from the task points to the mechanism's own curve
/// ([`Mechanism::fit_curve`]), over the RMS radius of the task points about their
/// centroid. Infinite if the mechanism no longer assembles on its circuit.
pub fn fit_error(points: &[Point], mechanism: &Mechanism) -> f64 {
    match mechanism.fit_curve() {
        Some((curve, closed)) => {
            rms_distance(points, &curve, closed) / crate::shape::curve::rms_radius(points)
        }
        None => f64::INFINITY,
    }
}

/// A quick estimate of [`fit_error`] for ranking: the refinement's own residuals, on a
/// polyline of `samples` points searched along the curve.
pub fn quick_fit_error(points: &[Point], mechanism: &Mechanism, samples: usize) -> f64 {
    match residuals(points, mechanism, samples) {
        Some((r, _)) => {
            (r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64).sqrt()
                / crate::shape::curve::rms_radius(points)
        }
        None => f64::INFINITY,
    }
}

/// A mechanism's free dimensions as a vector, and back. Rockers and sliders are refined as
/// the circle or line they move on; their stroke is then fitted to the points.
pub(crate) fn params(m: &Mechanism) -> Vec<f64> {
    match m {
        Mechanism::FourBar { linkage: l, .. } => vec![
            l.ground[0].x,
            l.ground[0].y,
            l.ground[1].x,
            l.ground[1].y,
            l.crank,
            l.coupler,
            l.rocker,
            l.coupler_point[0],
            l.coupler_point[1],
        ],
        Mechanism::StephensonIii { six_bar: s } | Mechanism::WattI { six_bar: s } => {
            let l = &s.four_bar;
            vec![
                l.ground[0].x,
                l.ground[0].y,
                l.ground[1].x,
                l.ground[1].y,
                l.crank,
                l.coupler,
                l.rocker,
                l.coupler_point[0],
                l.coupler_point[1],
                s.anchor[0],
                s.anchor[1],
                s.link_c,
                s.link_e,
                s.point[0],
                s.point[1],
            ]
        }
        Mechanism::Crank { center, radius } | Mechanism::Rocker { center, radius, .. } => {
            vec![center[0], center[1], *radius]
        }
        Mechanism::Slider {
            point, direction, ..
        } => vec![point[0], point[1], direction[1].atan2(direction[0])],
        Mechanism::Trammel {
            center,
            semi_axes,
            angle,
        } => {
            vec![center[0], center[1], semi_axes[0], semi_axes[1], *angle]
        }
        Mechanism::ConicGenerator {
            conic,
            origin,
            angle,
            scale,
        } => {
            let mut p = vec![origin[0], origin[1], *angle, scale.ln()];
            match conic {
                crate::library::mechanism::Conic::Parabola { range } => p.extend(range),
                crate::library::mechanism::Conic::Hyperbola { beta, range } => {
                    p.push(beta.ln());
                    p.extend(range);
                }
            }
            p
        }
    }
}

fn with_params(m: &Mechanism, p: &[f64]) -> Option<Mechanism> {
    if p.iter().any(|x| !x.is_finite()) {
        return None;
    }
    Some(match m {
        Mechanism::FourBar { circuit, .. } => {
            let l = FourBar::new(
                [Point::new(p[0], p[1]), Point::new(p[2], p[3])],
                p[4],
                p[5],
                p[6],
                [p[7], p[8]],
            )
            .ok()?;
            Mechanism::FourBar {
                grashof: l.grashof(),
                linkage: l,
                circuit: *circuit,
            }
        }
        Mechanism::StephensonIii { six_bar: s } | Mechanism::WattI { six_bar: s } => {
            let four_bar = FourBar::new(
                [Point::new(p[0], p[1]), Point::new(p[2], p[3])],
                p[4],
                p[5],
                p[6],
                [p[7], p[8]],
            )
            .ok()?;
            let six_bar = crate::kinematics::linkage::SixBar {
                kind: m.six_bar_kind()?,
                four_bar,
                branch: s.branch,
                anchor: [p[9], p[10]],
                link_c: p[11],
                link_e: p[12],
                side: s.side,
                point: [p[13], p[14]],
            };
            six_bar.validate().ok()?;
            Mechanism::of_six_bar(&six_bar)
        }
        Mechanism::Crank { .. } => Mechanism::Crank {
            center: [p[0], p[1]],
            radius: p[2].abs(),
        },
        Mechanism::Rocker { angles, .. } => Mechanism::Rocker {
            center: [p[0], p[1]],
            radius: p[2].abs(),
            angles: *angles,
        },
        Mechanism::Slider { extent, .. } => Mechanism::Slider {
            point: [p[0], p[1]],
            direction: [p[2].cos(), p[2].sin()],
            extent: *extent,
        },
        Mechanism::Trammel { .. } => {
            let (a, b) = (p[2].abs(), p[3].abs());
            let (a, b, angle) = if a >= b {
                (a, b, p[4])
            } else {
                (b, a, p[4] + std::f64::consts::FRAC_PI_2)
            };
            Mechanism::Trammel {
                center: [p[0], p[1]],
                semi_axes: [a, b],
                angle,
            }
        }
        Mechanism::ConicGenerator { conic, .. } => {
            let conic = match conic {
                crate::library::mechanism::Conic::Parabola { .. } => {
                    crate::library::mechanism::Conic::Parabola {
                        range: [p[4], p[5]],
                    }
                }
                crate::library::mechanism::Conic::Hyperbola { .. } => {
                    crate::library::mechanism::Conic::Hyperbola {
                        beta: p[4].exp(),
                        range: [p[5], p[6]],
                    }
                }
            };
            Mechanism::ConicGenerator {
                conic,
                origin: [p[0], p[1]],
                angle: p[2],
                scale: p[3].exp(),
            }
        }
    })
}

/// A polyline traced for the residuals, and each point's foot on it.
struct Traced {
    curve: Vec<Point>,
    feet: Vec<Foot>,
}

/// Residuals of the fit: each point's distance to the mechanism's curve. Circles and lines
/// are measured exactly; other curves on a polyline of `samples` points, returned with
/// the feet.
fn residuals(
    points: &[Point],
    m: &Mechanism,
    samples: usize,
) -> Option<(Vec<f64>, Option<Traced>)> {
    match m {
        Mechanism::Crank { center, radius } | Mechanism::Rocker { center, radius, .. } => {
            let c = Point::new(center[0], center[1]);
            Some((
                points.iter().map(|p| (p - c).norm() - radius).collect(),
                None,
            ))
        }
        Mechanism::Slider {
            point, direction, ..
        } => Some((
            points
                .iter()
                .map(|p| (p.x - point[0]) * -direction[1] + (p.y - point[1]) * direction[0])
                .collect(),
            None,
        )),
        _ => {
            let (curve, closed) = m.curve(samples)?;
            // The search along the curve holds while consecutive points are near each
            // other on it; a sparse path's are not, and a point could settle on another
            // strand's local minimum there.
            let feet = if points.len() < SPARSE_PATH_POINTS {
                nearest_feet(points, &curve, closed)
            } else {
                feet_along(points, &curve, closed)
            };
            let r = feet.iter().map(|f| f.distance).collect();
            Some((r, Some(Traced { curve, feet })))
        }
    }
}

/// Fits a rocker's arc or a slider's stroke to the points' projections, and states a
/// trammel's axis direction in (-pi/2, pi/2].
fn fit_stroke(points: &[Point], m: Mechanism) -> Mechanism {
    match m {
        Mechanism::Rocker { center, radius, .. } => {
            let angles: Vec<f64> = points
                .iter()
                .map(|p| (p.y - center[1]).atan2(p.x - center[0]))
                .collect();
            // Unwrap about the mean direction so that the arc is the short way round.
            let mean = angles
                .iter()
                .map(|a| nalgebra::Vector2::new(a.cos(), a.sin()))
                .sum::<nalgebra::Vector2<f64>>();
            let m0 = mean.y.atan2(mean.x);
            let rel = angles.iter().map(|a| {
                (a - m0 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI
            });
            let (lo, hi) = rel.fold((f64::MAX, f64::MIN), |(lo, hi), a| (lo.min(a), hi.max(a)));
            Mechanism::Rocker {
                center,
                radius,
                angles: [m0 + lo, m0 + hi],
            }
        }
        Mechanism::Slider {
            point, direction, ..
        } => {
            let d: Vec<f64> = points
                .iter()
                .map(|p| (p.x - point[0]) * direction[0] + (p.y - point[1]) * direction[1])
                .collect();
            let (lo, hi) = d
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            let mid = 0.5 * (lo + hi);
            Mechanism::Slider {
                point: [point[0] + mid * direction[0], point[1] + mid * direction[1]],
                direction,
                extent: [lo - mid, hi - mid],
            }
        }
        Mechanism::Trammel {
            center,
            semi_axes,
            angle,
        } => {
            // The major axis's direction, in (-pi/2, pi/2].
            let half = std::f64::consts::FRAC_PI_2;
            let angle = half - (half - angle).rem_euclid(std::f64::consts::PI);
            Mechanism::Trammel {
                center,
                semi_axes,
                angle,
            }
        }
        other => other,
    }
}

/// Options for [`refine`].
#[derive(Clone, Copy, Debug)]
pub struct RefineOptions {
    /// Iteration limit. Default 30.
    pub iterations: usize,
    /// Polyline samples of the mechanism's curve while iterating. Default 256.
    pub samples: usize,
    /// The iterations stop at a step lowering the squared residuals by less than this
    /// fraction of them. Default 1e-7.
    pub stop_gain: f64,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self {
            iterations: 40,
            samples: 256,
            stop_gain: 1e-7,
        }
    }
}

/// Refines every free dimension of `mechanism` (a four-bar's nine, keeping its circuit) to
/// minimize the squared point-to-curve distances of `points`, by Levenberg–Marquardt: a
/// four-bar's and a six-bar's Jacobian by the envelope theorem (`envelope_jacobian`),
/// other curves' by forward differences. Points should be of unit size (the steps assume it).
pub fn refine(points: &[Point], mechanism: &Mechanism, options: &RefineOptions) -> Mechanism {
    refine_penalized(points, mechanism, options, &|_| Vec::new())
}

/// [`refine`] with `penalties(m)` appended to the residuals: the design bounds of
/// [`crate::mechanism::bounds`], zero where they hold.
pub fn refine_penalized(
    points: &[Point],
    mechanism: &Mechanism,
    options: &RefineOptions,
    penalties: &(dyn Fn(&Mechanism) -> Vec<f64> + Sync),
) -> Mechanism {
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let eval = |p: &[f64]| -> Option<(Mechanism, Vec<f64>, Option<Traced>)> {
        let m = with_params(mechanism, p)?;
        let (mut r, traced) = residuals(points, &m, options.samples)?;
        r.extend(penalties(&m));
        Some((m, r, traced))
    };
    let mut p = params(mechanism);
    let Some((mut best, mut r, mut traced)) = eval(&p) else {
        return mechanism.clone();
    };
    let mut c = cost(&r);
    let mut mu = 1e-3;
    let h = 1e-6;
    for _ in 0..options.iterations {
        let jac = traced
            .as_ref()
            .and_then(|t| {
                envelope_jacobian(points, &best, t, (&p, &r), options.samples, h, penalties)
            })
            .unwrap_or_else(|| difference_jacobian(&|q| eval(q).map(|e| e.1), &p, &r, h));
        let jt = jac.transpose();
        let jtj = &jt * &jac;
        let g = &jt * DVector::from_column_slice(&r);
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for j in 0..p.len() {
                a[(j, j)] += mu * (jtj[(j, j)] + 1e-9);
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                mu *= 10.0;
                continue;
            };
            let q: Vec<f64> = p.iter().zip(step.iter()).map(|(x, d)| x + d).collect();
            match eval(&q) {
                Some((m, rq, tq)) if rq.len() == r.len() && cost(&rq) < c => {
                    let gain = (c - cost(&rq)) / c.max(1e-300);
                    p = q;
                    best = m;
                    r = rq;
                    traced = tq;
                    c = cost(&r);
                    mu = (mu / 3.0).max(1e-12);
                    improved = gain > options.stop_gain;
                    break;
                }
                _ => mu *= 4.0,
            }
        }
        if !improved {
            break;
        }
    }
    fit_stroke(points, best)
}

/// The forward-difference Jacobian of the residuals `r` at `p`: one evaluation per
/// parameter (a column left zero where a step does not evaluate).
fn difference_jacobian(
    residuals_at: &dyn Fn(&[f64]) -> Option<Vec<f64>>,
    p: &[f64],
    r: &[f64],
    h: f64,
) -> DMatrix<f64> {
    let mut jac = DMatrix::<f64>::zeros(r.len(), p.len());
    for j in 0..p.len() {
        let mut q = p.to_vec();
        q[j] += h;
        let Some(rq) = residuals_at(&q).filter(|rq| rq.len() == r.len()) else {
            continue;
        };
        for i in 0..r.len() {
            jac[(i, j)] = (rq[i] - r[i]) / h;
        }
    }
    jac
}

/// A four-bar's or six-bar's Jacobian by the envelope theorem: a point's distance to the
/// traced curve changes, to first order, only as the curve's point nearest to it moves
/// along the line between them, `∂r_i/∂p_j = -n_i · ∂P(s_i)/∂p_j` with the nearest point's
/// place `s_i` on the circuit held ([`FourBar::circuit_point_gradients`],
/// [`crate::kinematics::linkage::SixBar::circuit_point_gradients`]). So each column
/// differences the traced point at the task points' `s_i` alone, not the whole traced
/// curve and its distances. The penalty rows are differenced as they are. `None` (use
/// [`difference_jacobian`]) for other mechanisms and where the circuit cannot be followed
/// so: a change point, a skipped sample, a step that does not assemble.
fn envelope_jacobian(
    points: &[Point],
    m: &Mechanism,
    traced: &Traced,
    (p, r): (&[f64], &[f64]),
    samples: usize,
    h: f64,
    penalties: &(dyn Fn(&Mechanism) -> Vec<f64> + Sync),
) -> Option<DMatrix<f64>> {
    let six_bar = match m {
        Mechanism::FourBar { .. } => None,
        Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => Some(m.six_bar()?),
        _ => return None,
    };
    let count = traced.curve.len();
    if count != samples {
        return None;
    }
    // Each foot's place on the circuit, in samples, and the unit normal it is measured on.
    let (places, normals): (Vec<f64>, Vec<nalgebra::Vector2<f64>>) = points
        .iter()
        .zip(&traced.feet)
        .map(|(point, foot)| {
            let step = match foot.to {
                to if to == (foot.from + 1) % count => 1.0,
                to if (to + 1) % count == foot.from => -1.0,
                _ => 0.0,
            };
            let s = (foot.from as f64 + step * foot.t).rem_euclid(count as f64);
            if foot.distance > 1e-12 {
                return (s, (point - foot.point) / foot.distance);
            }
            // On the curve: the normal of the chord through the neighbouring samples.
            let tangent = traced.curve[(foot.from + 1) % count]
                - traced.curve[(foot.from + count - 1) % count];
            let normal = nalgebra::Vector2::new(-tangent.y, tangent.x);
            (s, normal / tangent.norm().max(1e-300))
        })
        .unzip();
    let mut jac = DMatrix::<f64>::zeros(r.len(), p.len());
    let mut fill = |i: usize, gradient: &[nalgebra::Vector2<f64>]| {
        for (j, d) in gradient.iter().enumerate() {
            jac[(i, j)] = -normals[i].dot(d);
        }
    };
    match (m, six_bar) {
        (_, Some(six_bar)) => {
            let gradients = six_bar.circuit_point_gradients(samples, &places, h)?;
            for (i, (_, gradient)) in gradients.iter().enumerate() {
                fill(i, gradient);
            }
        }
        (
            Mechanism::FourBar {
                linkage, circuit, ..
            },
            None,
        ) => {
            let gradients = linkage.circuit_point_gradients(*circuit, samples, &places, h)?;
            for (i, (_, gradient)) in gradients.iter().enumerate() {
                fill(i, gradient);
            }
        }
        _ => return None,
    }
    if r.len() > points.len() {
        for j in 0..p.len() {
            let mut q = p.to_vec();
            q[j] += h;
            let pen = penalties(&with_params(m, &q)?);
            if pen.len() != r.len() - points.len() {
                return None;
            }
            for (k, x) in pen.iter().enumerate() {
                let i = points.len() + k;
                jac[(i, j)] = (x - r[i]) / h;
            }
        }
    }
    Some(jac)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A sparse path's residuals are its points' exact distances to the traced curve: the
    /// search along the curve, which assumes consecutive points near each other on it,
    /// would find another strand's local minimum for some of them.
    #[test]
    fn sparse_residuals_are_the_exact_distances() {
        let mut rng = crate::numeric::rng::SplitMix64::new(3);
        let samples = RefineOptions::default().samples;
        let mut cases = 0;
        while cases < 200 {
            let mut x = || rng.range(0.3, 2.5);
            let (l1, l2, l3, l4) = (x(), x(), x(), x());
            let coupler_point = [x() - 1.4, x() - 1.4];
            let ground = [Point::new(0.0, 0.0), Point::new(l1, 0.0)];
            let Ok(linkage) = FourBar::new(ground, l2, l3, l4, coupler_point) else {
                continue;
            };
            let Some(c) = linkage.circuit(0, 400) else {
                continue;
            };
            let m = Mechanism::FourBar {
                grashof: linkage.grashof(),
                linkage,
                circuit: 0,
            };
            let Some((curve, closed)) = m.curve(samples) else {
                continue;
            };
            // Points in order at uneven places along the circuit, a little off it.
            let mut places: Vec<usize> = (0..15)
                .map(|_| (rng.next_u64() % c.points.len() as u64) as usize)
                .collect();
            places.sort_unstable();
            let points: Vec<Point> = places
                .iter()
                .map(|&i| c.points[i] + nalgebra::Vector2::new(rng.range(-0.05, 0.05), 0.0))
                .collect();
            let (r, _) = residuals(&points, &m, samples).expect("a traced curve");
            let exact = crate::shape::distance::distances(&points, &curve, closed);
            assert_eq!(r, exact, "case {cases}");
            cases += 1;
        }
    }

    /// The envelope Jacobian against the difference Jacobian of the traced distances it
    /// replaces, on noisy points of random four-bars of every rocking and turning kind.
    #[test]
    fn the_envelope_jacobian_is_the_difference_jacobian() {
        let mut rng = crate::numeric::rng::SplitMix64::new(5);
        let samples = RefineOptions::default().samples;
        let none = |_: &Mechanism| Vec::new();
        let mut misses = Vec::new();
        while misses.len() < 40 {
            let mut x = || rng.range(0.4, 2.0);
            let (l1, l2, l3, l4) = (x(), x(), x(), x());
            let (u, v) = (x() - 1.2, x() - 1.2);
            let Ok(l) = FourBar::new(
                [Point::new(0.0, 0.0), Point::new(l1, 0.0)],
                l2,
                l3,
                l4,
                [u, v],
            ) else {
                continue;
            };
            let Some(c) = l.circuit(0, 400) else { continue };
            if l.grashof() == crate::kinematics::linkage::Grashof::ChangePoint {
                continue;
            }
            // Off the curve along its normal, so that no distance is near its kink at zero.
            let n = c.points.len();
            let points: Vec<Point> = (0..n)
                .step_by(8)
                .map(|k| {
                    let t = c.points[(k + 1) % n] - c.points[(k + n - 1) % n];
                    let side = if rng.next_u64().is_multiple_of(2) {
                        0.02
                    } else {
                        -0.02
                    };
                    c.points[k] + nalgebra::Vector2::new(-t.y, t.x) * (side / t.norm())
                })
                .collect();
            let m = Mechanism::FourBar {
                grashof: l.grashof(),
                linkage: l,
                circuit: 0,
            };
            let p = params(&m);
            let eval = |q: &[f64]| residuals(&points, &with_params(&m, q)?, samples);
            let (r, traced) = eval(&p).unwrap();
            let traced = traced.unwrap();
            let envelope =
                envelope_jacobian(&points, &m, &traced, (&p, &r), samples, 1e-6, &none).unwrap();
            // Central differences of the traced distances, with a step above the chords' kinks.
            let h = 1e-4;
            let differences = central_differences(|q| eval(q).unwrap().0, &p, h);
            let miss = (&envelope - &differences).norm() / differences.norm();
            misses.push(miss);
        }
        // Near a toggle the traced polyline's distances bend a little from the curve's.
        misses.sort_by(f64::total_cmp);
        assert!(misses[20] < 0.01 && misses[39] < 0.1, "{misses:?}");
    }

    /// The Jacobian of `residuals` at `p` by central differences of step `h`.
    fn central_differences(
        residuals: impl Fn(&[f64]) -> Vec<f64>,
        p: &[f64],
        h: f64,
    ) -> DMatrix<f64> {
        let columns: Vec<Vec<f64>> = (0..p.len())
            .map(|j| {
                let (mut a, mut b) = (p.to_vec(), p.to_vec());
                a[j] += h;
                b[j] -= h;
                let (ra, rb) = (residuals(&a), residuals(&b));
                ra.iter()
                    .zip(&rb)
                    .map(|(x, y)| (x - y) / (2.0 * h))
                    .collect()
            })
            .collect();
        DMatrix::from_fn(columns[0].len(), p.len(), |i, j| columns[j][i])
    }

    /// The same for six-bars of both kinds: the envelope Jacobian of their fifteen
    /// dimensions against central differences of the traced distances.
    #[test]
    fn a_six_bar_envelope_jacobian_is_the_difference_jacobian() {
        use crate::kinematics::linkage::{Branch, Side, SixBar, SixBarKind};
        let mut rng = crate::numeric::rng::SplitMix64::new(9);
        let samples = RefineOptions::default().samples;
        let none = |_: &Mechanism| Vec::new();
        let mut misses = Vec::new();
        while misses.len() < 40 {
            let kind = SixBarKind::ALL[misses.len() % 2];
            let l1 = 1.0;
            let Ok(four_bar) = FourBar::new(
                [Point::new(0.0, 0.0), Point::new(l1, 0.0)],
                rng.range(0.15, 0.6),
                rng.range(0.5, 2.5),
                rng.range(0.5, 2.5),
                [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)],
            ) else {
                continue;
            };
            let six_bar = SixBar {
                kind,
                four_bar,
                branch: Branch::Plus,
                anchor: match kind {
                    SixBarKind::StephensonIii => [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)],
                    SixBarKind::WattI => [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)],
                },
                link_c: rng.range(0.5, 3.0),
                link_e: rng.range(0.5, 3.0),
                side: Side::Left,
                point: [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)],
            };
            // Away from the toggles of either loop, as the library's six-bars are.
            if six_bar.validate().is_err()
                || six_bar
                    .min_transmission_angle(360)
                    .is_none_or(|a| a < 20f64.to_radians())
            {
                continue;
            }
            let c = six_bar.circuit(400).unwrap();
            let n = c.points.len();
            let points: Vec<Point> = (0..n)
                .step_by(8)
                .map(|k| {
                    let t = c.points[(k + 1) % n] - c.points[(k + n - 1) % n];
                    let side = if rng.next_u64().is_multiple_of(2) {
                        0.02
                    } else {
                        -0.02
                    };
                    c.points[k] + nalgebra::Vector2::new(-t.y, t.x) * (side / t.norm())
                })
                .collect();
            let m = Mechanism::of_six_bar(&six_bar);
            let p = params(&m);
            let eval = |q: &[f64]| residuals(&points, &with_params(&m, q)?, samples);
            let (r, traced) = eval(&p).unwrap();
            let traced = traced.unwrap();
            let envelope =
                envelope_jacobian(&points, &m, &traced, (&p, &r), samples, 1e-6, &none).unwrap();
            assert_eq!(envelope.ncols(), 15);
            let h = 1e-4;
            let differences = central_differences(|q| eval(q).unwrap().0, &p, h);
            misses.push((&envelope - &differences).norm() / differences.norm());
        }
        // As close as the four-bars' but for the few cases, two of forty at most, where some
        // point's differenced distance is not smooth within the step (one measured here).
        misses.sort_by(f64::total_cmp);
        assert!(misses[20] < 0.005 && misses[37] < 0.01, "{misses:?}");
    }

    #[test]
    fn refinement_recovers_a_circle_and_a_four_bar() {
        let circle: Vec<Point> = (0..40)
            .map(|i| {
                let t = TAU * i as f64 / 40.0;
                Point::new(0.3 + 1.2 * t.cos(), -0.1 + 1.2 * t.sin())
            })
            .collect();
        let start = Mechanism::Crank {
            center: [0.0, 0.0],
            radius: 1.0,
        };
        let got = refine(&circle, &start, &RefineOptions::default());
        assert!(fit_error(&circle, &got) < 1e-6, "{got:?}");

        let truth = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(1.0, 0.2)],
            0.4,
            1.1,
            0.9,
            [0.5, 0.6],
        )
        .unwrap();
        let task: Vec<Point> = truth.circuits(60)[0].points.clone();
        let nudged = FourBar::new(
            [Point::new(0.03, -0.02), Point::new(1.02, 0.18)],
            0.42,
            1.07,
            0.92,
            [0.47, 0.62],
        )
        .unwrap();
        let start = Mechanism::FourBar {
            grashof: nudged.grashof(),
            linkage: nudged,
            circuit: 0,
        };
        let before = fit_error(&task, &start);
        let got = refine(&task, &start, &RefineOptions::default());
        let after = fit_error(&task, &got);
        assert!(after < 1e-4 && after < before / 50.0, "{before} -> {after}");
    }
}
