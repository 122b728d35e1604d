//! Shared pieces of the benchmarks: random test linkages, paths and motions drawn from the
//! library's seeded generator, and the statistics they print.
#![allow(dead_code)]

use std::f64::consts::TAU;
use std::path::PathBuf;

use kinatlas::identify::motion_scale;
use kinatlas::kinematics::geom::{Point, Pose};
use kinatlas::kinematics::linkage::{Branch, FourBar, Grashof};
use kinatlas::kinematics::motion::Motion;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::default_region;
use kinatlas::shape::curve::Curve;
use nalgebra::Vector2;

/// The flags of the motion benchmarks: the library queried, the cases and the maps' grid.
#[derive(clap::Args)]
pub struct MotionBenchArgs {
    /// The library queried.
    #[arg(long, value_name = "FILE")]
    pub library: PathBuf,
    /// Cases per kind.
    #[arg(long, default_value_t = 20)]
    pub cases: usize,
    /// Grid points per side of the queries' maps.
    #[arg(long, default_value_t = 100)]
    pub grid: usize,
}

/// A random four-bar with ground length 1 and every link ratio within `k` (eq. 6.32),
/// coupler point in `[-1, 2] x [-1.5, 1.5]` coupler lengths, that assembles.
pub fn random_four_bar(rng: &mut SplitMix64, k: f64) -> FourBar {
    loop {
        let len = |rng: &mut SplitMix64| k.powf(rng.range(-1.0, 1.0));
        let (crank, coupler, rocker) = (len(rng), len(rng), len(rng));
        let links = [1.0, crank, coupler, rocker];
        let hi = links.iter().cloned().fold(0.0, f64::max);
        let lo = links.iter().cloned().fold(f64::MAX, f64::min);
        if hi / lo > k {
            continue;
        }
        let u = coupler * rng.range(-1.0, 2.0);
        let v = coupler * rng.range(-1.5, 1.5);
        let ground = [Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
        if let Ok(m) = FourBar::new(ground, crank, coupler, rocker, [u, v]) {
            if !m.circuits(64).is_empty() {
                return m;
            }
        }
    }
}

/// The median of `values` (sorted in place).
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The `q`-quantile of `values` (sorted in place).
pub fn quantile(values: &mut [f64], q: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    values[((values.len() - 1) as f64 * q).round() as usize]
}

/// A task: 100 points of a random four-bar's circuit (closed) or of 40% of it (open),
/// evenly spaced by arc length from a random start, moved by a random similarity, with
/// Gaussian noise of 0.2% of the path's RMS radius.
pub fn noisy_path(rng: &mut SplitMix64, closed: bool) -> Vec<Point> {
    noisy_portion(rng, if closed { 1.0 } else { 0.4 }, 0.002)
}

/// A task as [`noisy_path`] makes it, of `fraction` of the circuit's length (the whole
/// loop, closed, when `fraction` is 1, else an open portion of 100 points), with Gaussian
/// noise of `noise` times the path's RMS radius.
pub fn noisy_portion(rng: &mut SplitMix64, fraction: f64, noise: f64) -> Vec<Point> {
    let closed = fraction >= 1.0;
    let m = random_four_bar(rng, 5.0);
    let circuits = m.circuits(2048);
    let c = &circuits[(rng.next_u64() % circuits.len() as u64) as usize];
    let loop_curve = Curve::closed(c.points.clone()).expect("a traced circuit");
    let start = rng.uniform();
    let points: Vec<Point> = if closed {
        let shifted = loop_curve
            .portion(start, 0.999_999, 2048)
            .expect("portion")
            .points()
            .to_vec();
        Curve::closed(shifted)
            .expect("loop")
            .resample(100)
            .expect("resample")
            .points()
            .to_vec()
    } else {
        loop_curve
            .portion(start, fraction, 100)
            .expect("portion")
            .points()
            .to_vec()
    };
    let (scale, angle) = (10f64.powf(rng.range(-1.0, 1.0)), rng.range(0.0, TAU));
    let (tx, ty) = (rng.range(-10.0, 10.0), rng.range(-10.0, 10.0));
    let moved: Vec<Point> = points
        .iter()
        .map(|p| {
            Point::new(
                scale * (angle.cos() * p.x - angle.sin() * p.y) + tx,
                scale * (angle.sin() * p.x + angle.cos() * p.y) + ty,
            )
        })
        .collect();
    let sigma = noise * kinatlas::shape::curve::rms_radius(&moved);
    moved
        .iter()
        .map(|p| Point::new(p.x + sigma * rng.normal(), p.y + sigma * rng.normal()))
        .collect()
}

/// The unit vector at `angle`.
pub fn unit(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}

/// The z-component of `a x b`.
pub fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `n` input angles from `start` over `fraction` of a turn: a closed cycle's `n` steps for
/// a whole turn, else `n` points from end to end.
pub fn cycle(n: usize, fraction: f64, start: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            start
                + TAU * fraction * i as f64
                    / if fraction < 1.0 {
                        (n - 1) as f64
                    } else {
                        n as f64
                    }
        })
        .collect()
}

/// What generated a motion, in the fixed frame.
#[derive(Clone, Copy)]
pub enum Truth {
    FourBar {
        pivots: [Point; 2],
        /// The pins in the body frame, crank's first.
        pins: [Point; 2],
    },
    SliderCrank {
        pivot: Point,
        /// The guide: a point and the unit direction.
        line: (Point, Vector2<f64>),
        /// The pins in the body frame, crank's first.
        pins: [Point; 2],
    },
    Trammel {
        center: Point,
    },
}

impl Truth {
    pub fn type_name(&self) -> &'static str {
        match self {
            Truth::FourBar { .. } => "four-bar",
            Truth::SliderCrank { .. } => "slider-crank",
            Truth::Trammel { .. } => "elliptical-trammel",
        }
    }
}

/// A random body frame carried by the coupler link of length `link` (coupler frame: origin
/// at the first pin, x-axis toward the second), and a random placement in the plane.
pub fn random_frames(rng: &mut SplitMix64, link: f64) -> (Pose, Pose) {
    let body = Pose::new(
        link * rng.range(-0.5, 1.5),
        link * rng.range(-1.0, 1.0),
        rng.range(0.0, TAU),
    );
    let place = Pose::new(
        rng.range(-5.0, 5.0),
        rng.range(-5.0, 5.0),
        rng.range(0.0, TAU),
    );
    (body, place)
}

/// The motion of body frame `body` whose coupler frames are `couplers`, placed by `place`,
/// and the pins (coupler-frame points `pins`) in the body frame; `None` when a pin is
/// outside the default region of the motion or the pins are too close.
fn finish(
    couplers: &[Pose],
    body: Pose,
    place: Pose,
    pins: [Point; 2],
    closed: bool,
) -> Option<(Motion, [Point; 2])> {
    let poses = couplers
        .iter()
        .map(|c| place.compose(&c.compose(&body)))
        .collect();
    let motion = Motion::new(poses, closed).ok()?;
    let scale = motion_scale(&motion);
    let region = default_region(scale);
    let inv = body.inverse();
    let [a, b] = pins.map(|q| inv.apply(q));
    let inside =
        |q: Point| (region[0]..=region[2]).contains(&q.x) && (region[1]..=region[3]).contains(&q.y);
    (scale > 0.0 && inside(a) && inside(b) && (a - b).norm() >= 0.1 * scale)
        .then_some((motion, [a, b]))
}

/// A random crank-rocker (ground 1, links within a factor 4, transmission angle within
/// [20°, 160°]) and a branch.
pub fn crank_rocker(rng: &mut SplitMix64) -> (FourBar, Branch) {
    loop {
        let len = |rng: &mut SplitMix64| 4f64.powf(rng.range(-1.0, 1.0));
        let (l2, l3, l4) = (len(rng), len(rng), len(rng));
        let links = [1.0, l2, l3, l4];
        let hi = links.iter().cloned().fold(0.0, f64::max);
        let lo = links.iter().cloned().fold(f64::MAX, f64::min);
        // The transmission angle at B over the turn: |A B0| runs over [1 - l2, 1 + l2].
        let mu = |d: f64| ((l3 * l3 + l4 * l4 - d * d) / (2.0 * l3 * l4)).acos();
        let good = 20f64.to_radians()..=160f64.to_radians();
        if hi / lo > 4.0 || !good.contains(&mu(1.0 - l2)) || !good.contains(&mu(1.0 + l2)) {
            continue;
        }
        let ground = [Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
        let Ok(linkage) = FourBar::new(ground, l2, l3, l4, [0.0, 0.0]) else {
            continue;
        };
        if linkage.grashof() == Grashof::CrankRocker {
            let branch = if rng.uniform() < 0.5 {
                Branch::Plus
            } else {
                Branch::Minus
            };
            return (linkage, branch);
        }
    }
}

/// A random crank-rocker's coupler motion at crank angles `angles`, in a random body frame
/// placed randomly ([`random_frames`]).
pub fn four_bar_motion(
    rng: &mut SplitMix64,
    angles: &dyn Fn(&mut SplitMix64) -> Vec<f64>,
    closed: bool,
) -> (Motion, Truth) {
    loop {
        let (linkage, branch) = crank_rocker(rng);
        let phis = angles(rng);
        let couplers: Option<Vec<Pose>> = phis
            .iter()
            .map(|&phi| {
                let at = linkage.position(phi, branch)?;
                let ab = at.b - at.a;
                Some(Pose::new(at.a.x, at.a.y, ab.y.atan2(ab.x)))
            })
            .collect();
        let l3 = linkage.coupler;
        let (body, place) = random_frames(rng, l3);
        let pins = [Point::origin(), Point::new(l3, 0.0)];
        if let Some((motion, pins)) = couplers.and_then(|c| finish(&c, body, place, pins, closed)) {
            let pivots = linkage.ground.map(|g| place.apply(g));
            return (motion, Truth::FourBar { pivots, pins });
        }
    }
}

/// A random slider-crank's coupler motion at crank angles `angles`: crank 1 about the
/// origin, the slider on the line `y = e`, coupler longer than `1 + |e|`, either assembly
/// branch.
pub fn slider_crank_motion(rng: &mut SplitMix64, angles: &[f64], closed: bool) -> (Motion, Truth) {
    loop {
        let e = rng.range(-0.8, 0.8);
        let l = (1.0 + e.abs()) * rng.range(1.2, 3.0);
        let side = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
        let couplers: Vec<Pose> = angles
            .iter()
            .map(|&phi| {
                let a = unit(phi);
                let bx = a.x + side * (l * l - (e - a.y).powi(2)).sqrt();
                Pose::new(a.x, a.y, (e - a.y).atan2(bx - a.x))
            })
            .collect();
        let (body, place) = random_frames(rng, l);
        let pins = [Point::origin(), Point::new(l, 0.0)];
        if let Some((motion, pins)) = finish(&couplers, body, place, pins, closed) {
            let line = (
                place.apply(Point::new(0.0, e)),
                place.apply_vector(unit(0.0)),
            );
            let pivot = place.apply(Point::origin());
            return (motion, Truth::SliderCrank { pivot, line, pins });
        }
    }
}

/// A random elliptical trammel's coupler motion at angles `angles`: guides through the
/// origin along `u1 = (1, 0)` and `u2` at 30°–90° to it, pins `P = s u1`, `Q = t u2` a
/// distance 1 apart with `s = sin ψ / sin γ`, `t = sin(ψ + γ) / sin γ` (the sine rule).
pub fn trammel_motion(rng: &mut SplitMix64, angles: &[f64], closed: bool) -> (Motion, Truth) {
    loop {
        let gamma = rng.range(30f64.to_radians(), 90f64.to_radians());
        let u2 = unit(gamma);
        let couplers: Vec<Pose> = angles
            .iter()
            .map(|&psi| {
                let (s, t) = (psi.sin() / gamma.sin(), (psi + gamma).sin() / gamma.sin());
                let pq = u2 * t - Vector2::new(s, 0.0);
                Pose::new(s, 0.0, pq.y.atan2(pq.x))
            })
            .collect();
        let (body, place) = random_frames(rng, 1.0);
        let pins = [Point::origin(), Point::new(1.0, 0.0)];
        if let Some((motion, _)) = finish(&couplers, body, place, pins, closed) {
            let center = place.apply(Point::origin());
            return (motion, Truth::Trammel { center });
        }
    }
}
