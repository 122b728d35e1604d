//! Shared pieces of the benchmarks: random test linkages, paths and motions drawn from the
//! library's seeded generator, and the statistics they print.
#![allow(dead_code)]

use std::f64::consts::TAU;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use kinatlas::identify::motion_scale;
use kinatlas::kinematics::geom::{Point, Pose};
use kinatlas::kinematics::linkage::{Branch, FourBar, Grashof};
use kinatlas::kinematics::motion::Motion;
use kinatlas::library::atlas::Atlas;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::default_region;
use kinatlas::serve::serve;
use kinatlas::shape::curve::Curve;
use kinatlas::task::Limits;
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

    /// The dimensions in the layout of the Cramér–Rao models (`cramer_rao.rs`), the link
    /// lengths measured at the motion's `first` pose: a four-bar's `[A0, B0, crank, rocker,
    /// pins]`, a slider-crank's `[pivot, crank, normal angle, offset, pins]`; `None` for a
    /// trammel.
    pub fn model_dimensions(&self, first: &Pose) -> Option<Vec<f64>> {
        match *self {
            Truth::FourBar {
                pivots: [a0, b0],
                pins: [pa, pb],
            } => {
                let (a, b) = (first.apply(pa), first.apply(pb));
                let (crank, rocker) = ((a - a0).norm(), (b - b0).norm());
                Some(vec![
                    a0.x, a0.y, b0.x, b0.y, crank, rocker, pa.x, pa.y, pb.x, pb.y,
                ])
            }
            Truth::SliderCrank {
                pivot,
                line: (on, dir),
                pins: [pa, pb],
            } => {
                let n = Vector2::new(-dir.y, dir.x);
                let crank = (first.apply(pa) - pivot).norm();
                Some(vec![
                    pivot.x,
                    pivot.y,
                    crank,
                    n.y.atan2(n.x),
                    n.dot(&on.coords),
                    pa.x,
                    pa.y,
                    pb.x,
                    pb.y,
                ])
            }
            Truth::Trammel { .. } => None,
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

/// The motion with Gaussian noise: `level` of the motion size on each origin coordinate,
/// `level` radians on each angle.
pub fn noisy(rng: &mut SplitMix64, motion: &Motion, level: f64) -> Motion {
    let s = motion_scale(motion);
    let poses = motion
        .poses()
        .iter()
        .map(|p| {
            Pose::new(
                p.x + level * s * rng.normal(),
                p.y + level * s * rng.normal(),
                p.theta + level * rng.normal(),
            )
        })
        .collect();
    Motion::new(poses, motion.is_closed()).expect("noisy poses")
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

/// What generated a motion of the type benchmark, in the fixed frame, with the dimensions
/// the Cramér–Rao bound needs ([`crate::cramer_rao::Model`]'s order). Simulated by code of
/// its own: circle–circle intersections in closed form, no linkage code of the library.
#[derive(Clone, Debug)]
pub enum Generated {
    /// A crank-rocker four-bar: `dims` in `Model::FourBar`'s order.
    FourBar { pivots: [Point; 2], dims: Vec<f64> },
    /// A slider-crank: the crank pivot, the guide (point, unit direction); `dims` in
    /// `Model::SliderCrank`'s order.
    SliderCrank {
        pivot: Point,
        line: (Point, Vector2<f64>),
        dims: Vec<f64>,
    },
    /// An elliptical trammel: the guides' meeting point.
    Trammel { center: Point },
    /// A geared 2R dyad driving `P` on an ellipse about `center`, `Q` on a rocker about
    /// `pivot`; `dims` in `Model::Geared2R`'s order.
    Geared2R {
        center: Point,
        pivot: Point,
        dims: Vec<f64>,
    },
    /// `P` pinned to the coupler point of a crank-rocker (`pivots`: its two ground pivots
    /// and its Roberts cognates' third, so a cognate's pivots are two of them), `Q` on a
    /// rocker about `pivot`; `dims` in `Model::SixBar`'s order, `inner` its branch.
    SixBar {
        pivots: [Point; 3],
        pivot: Point,
        dims: Vec<f64>,
        inner: f64,
    },
    /// A crank about `pivot` carrying the body, whose line slides through a block pivoted
    /// at `swivel`.
    InvertedSliderCrank { pivot: Point, swivel: Point },
}

impl Generated {
    pub fn type_name(&self) -> &'static str {
        match self {
            Generated::FourBar { .. } => "four-bar",
            Generated::SliderCrank { .. } => "slider-crank",
            Generated::Trammel { .. } => "elliptical-trammel",
            Generated::Geared2R { .. } => "geared-2r",
            Generated::SixBar { .. } => "six-bar",
            Generated::InvertedSliderCrank { .. } => "inverted-slider-crank",
        }
    }
}

/// The types of the type benchmark, in its order.
pub const GENERATED_TYPES: [&str; 6] = [
    "four-bar",
    "slider-crank",
    "elliptical-trammel",
    "geared-2r",
    "six-bar",
    "inverted-slider-crank",
];

/// Where the circle of radius `l` about `p` meets the circle of radius `r` about `c`, on
/// branch `sign` (the side of `c → p`'s left for `+1`), and the cosine of the angle at the
/// meeting point between its two radii (the transmission angle's); `None` where they do
/// not meet.
pub fn circles_meet(p: Point, l: f64, c: Point, r: f64, sign: f64) -> Option<(Point, f64)> {
    let d = c - p;
    let dd = d.norm();
    if dd == 0.0 {
        return None;
    }
    let along = (l * l - r * r + dd * dd) / (2.0 * dd);
    let h2 = l * l - along * along;
    if h2 < 0.0 {
        return None;
    }
    let q = p + (d * along + Vector2::new(-d.y, d.x) * (sign * h2.sqrt())) / dd;
    let cos_mu = (l * l + r * r - dd * dd) / (2.0 * l * r);
    Some((q, cos_mu))
}

/// The coupler frames (origin at `P`, x-axis toward `Q`) of a body whose pin `P` is at
/// `driver(t)` and whose pin `Q`, `l` from it, is on a rocker of radius `r` about `c` on
/// branch `sign`, at the inputs `inputs`; `None` unless the transmission angle stays within
/// [25°, 155°] over `check` (a whole cycle of the driver: away from the toggles).
fn rocker_follower(
    driver: &dyn Fn(f64) -> Point,
    (l, c, r, sign): (f64, Point, f64, f64),
    inputs: &[f64],
    check: &[f64],
) -> Option<Vec<Pose>> {
    let limit = 25f64.to_radians().cos();
    for &t in check {
        let (_, cos_mu) = circles_meet(driver(t), l, c, r, sign)?;
        if cos_mu.abs() > limit {
            return None;
        }
    }
    inputs
        .iter()
        .map(|&t| {
            let p = driver(t);
            let (q, _) = circles_meet(p, l, c, r, sign)?;
            let pq = q - p;
            Some(Pose::new(p.x, p.y, pq.y.atan2(pq.x)))
        })
        .collect()
}

/// A random rocker for a pin driven along `driver` (a closed curve of size about 1 about
/// the origin): pivot 1.5–3 from the origin, radius and coupler 0.6–2.5, either branch.
fn random_rocker(rng: &mut SplitMix64) -> (f64, Point, f64, f64) {
    let at = rng.range(1.5, 3.0) * unit(rng.range(0.0, TAU));
    let (l, r) = (rng.range(0.6, 2.5), rng.range(0.6, 2.5));
    let sign = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
    (l, Point::from(at), r, sign)
}

/// Places coupler frames: the motion, the pins in the body frame, or `None` (see
/// [`finish`]).
fn placed(
    couplers: &[Pose],
    rng: &mut SplitMix64,
    link: f64,
    closed: bool,
) -> Option<(Motion, [Point; 2], Pose)> {
    let (body, place) = random_frames(rng, link);
    let pins = [Point::origin(), Point::new(link, 0.0)];
    finish(couplers, body, place, pins, closed).map(|(m, p)| (m, p, place))
}

/// A random geared 2R motion at dyad angles `inputs` (`inputs(rng)`): `P = r1 e^{iψ} +
/// r2 e^{i(α2 − ψ)}` about the origin (an ellipse of semi-axes `r1 ± r2`, `r2/r1` in
/// [0.15, 0.7]: neither nearly a circle nor nearly a segment), `Q` on a random rocker.
pub fn geared_2r_motion(
    rng: &mut SplitMix64,
    inputs: &dyn Fn(&mut SplitMix64) -> Vec<f64>,
    closed: bool,
) -> (Motion, Generated) {
    let check = cycle(360, 1.0, 0.0);
    loop {
        let r1 = 1.0;
        let r2 = rng.range(0.15, 0.7);
        let a2 = rng.range(0.0, TAU);
        let driver = move |t: f64| Point::from(unit(t) * r1 + unit(a2 - t) * r2);
        let rocker = random_rocker(rng);
        let angles = inputs(rng);
        let Some(couplers) = rocker_follower(&driver, rocker, &angles, &check) else {
            continue;
        };
        let (l, c, r, _) = rocker;
        let Some((motion, pins, place)) = placed(&couplers, rng, l, closed) else {
            continue;
        };
        // In the fixed frame: the dyad's angles turn with the placement.
        let (center, pivot) = (place.apply(Point::origin()), place.apply(c));
        // The input ψ' = ψ + θ_place makes P = c' + r1 e^{iψ'} + r2 e^{i(α2' − ψ')}.
        let a2_fixed = a2 + 2.0 * place.theta;
        let dims = vec![
            center.x, center.y, r1, r2, a2_fixed, pivot.x, pivot.y, r, pins[0].x, pins[0].y,
            pins[1].x, pins[1].y,
        ];
        return (
            motion,
            Generated::Geared2R {
                center,
                pivot,
                dims,
            },
        );
    }
}

/// A random six-bar motion at crank angles `inputs(rng)`: `P` pinned to a coupler point
/// of a random crank-rocker ([`crank_rocker`]'s dimensions, simulated here), at least 0.3
/// coupler lengths from both of its pins (its curve is no circle), `Q` on a random rocker.
pub fn six_bar_motion(
    rng: &mut SplitMix64,
    inputs: &dyn Fn(&mut SplitMix64) -> Vec<f64>,
    closed: bool,
) -> (Motion, Generated) {
    let check = cycle(360, 1.0, 0.0);
    loop {
        let (linkage, branch) = crank_rocker(rng);
        let (l2, l3, l4) = (linkage.crank, linkage.coupler, linkage.rocker);
        let inner = if branch == Branch::Plus { 1.0 } else { -1.0 };
        let (u, v) = (l3 * rng.range(-1.0, 2.0), l3 * rng.range(-1.5, 1.5));
        if u.hypot(v) < 0.3 * l3 || (u - l3).hypot(v) < 0.3 * l3 {
            continue;
        }
        let (a0, b0) = (Point::origin(), Point::new(1.0, 0.0));
        // The inner four-bar's coupler point at crank angle φ.
        let inner_point = move |phi: f64| -> Option<Point> {
            let a = a0 + unit(phi) * l2;
            let (b, _) = circles_meet(a, l3, b0, l4, inner)?;
            let e = (b - a) / l3;
            Some(a + e * u + Vector2::new(-e.y, e.x) * v)
        };
        if check.iter().any(|&t| inner_point(t).is_none()) {
            continue;
        }
        let driver = move |t: f64| inner_point(t).unwrap_or(Point::new(f64::NAN, f64::NAN));
        // The rocker about a point near the inner linkage, scaled to its curve.
        let (l, c, r, sign) = random_rocker(rng);
        let middle = check
            .iter()
            .fold(Vector2::zeros(), |s, &t| s + driver(t).coords)
            / check.len() as f64;
        let size = l3.max(1.0);
        let rocker = (
            l * size,
            Point::from(middle + c.coords * size),
            r * size,
            sign,
        );
        let angles = inputs(rng);
        let Some(couplers) = rocker_follower(&driver, rocker, &angles, &check) else {
            continue;
        };
        let Some((motion, pins, place)) = placed(&couplers, rng, rocker.0, closed) else {
            continue;
        };
        // Roberts' third pivot: A0 B0 C0 is similar to A B P.
        let c0 = a0 + Vector2::new(u, v) / l3;
        let [p0, p1, p2] = [a0, b0, c0].map(|p| place.apply(p));
        let pivot = place.apply(rocker.1);
        let a0f = place.apply(a0);
        let dims = vec![
            a0f.x, a0f.y, p1.x, p1.y, l2, l3, l4, u, v, pivot.x, pivot.y, rocker.2, pins[0].x,
            pins[0].y, pins[1].x, pins[1].y,
        ];
        return (
            motion,
            Generated::SixBar {
                pivots: [p0, p1, p2],
                pivot,
                dims,
                inner,
            },
        );
    }
}

/// A random inverted slider-crank's motion at crank angles `inputs(rng)`: crank 1 about the
/// origin carrying the body at its pin `P`; the body line, at offset `k` from `P`, slides
/// through a block pivoted at `(d, 0)`, `d` in [1.6, 3], `|k| ≤ 0.5 (d − 1)` (the line
/// never reaches the fold where it is perpendicular to `P B0`).
pub fn inverted_slider_crank_motion(
    rng: &mut SplitMix64,
    inputs: &dyn Fn(&mut SplitMix64) -> Vec<f64>,
    closed: bool,
) -> (Motion, Generated) {
    loop {
        let d = rng.range(1.6, 3.0);
        let k = 0.5 * (d - 1.0) * rng.range(-1.0, 1.0);
        let b0 = Point::new(d, 0.0);
        let angles = inputs(rng);
        // The body frame at the pin, its x-axis along the line: n(θ)·(B0 − P) = k.
        let couplers: Vec<Pose> = angles
            .iter()
            .map(|&phi| {
                let p = Point::from(unit(phi));
                let w = b0 - p;
                let theta = w.y.atan2(w.x) - (k / w.norm()).asin();
                Pose::new(p.x, p.y, theta)
            })
            .collect();
        // The second "pin": the line's point nearest the block at the first pose.
        let reach = (b0 - Point::from(unit(angles[0]))).norm();
        let (body, place) = random_frames(rng, reach);
        let pins = [Point::origin(), Point::new(reach, k)];
        if let Some((motion, _)) = finish(&couplers, body, place, pins, closed) {
            return (
                motion,
                Generated::InvertedSliderCrank {
                    pivot: place.apply(Point::origin()),
                    swivel: place.apply(b0),
                },
            );
        }
    }
}

/// The four-bar, slider-crank and trammel motions of [`four_bar_motion`],
/// [`slider_crank_motion`], [`trammel_motion`] with their [`Generated`] truth.
pub fn generated_motion(
    rng: &mut SplitMix64,
    kind: &str,
    inputs: &dyn Fn(&mut SplitMix64) -> Vec<f64>,
    closed: bool,
) -> (Motion, Generated) {
    match kind {
        "four-bar" => {
            let (motion, truth) = four_bar_motion(rng, inputs, closed);
            let Truth::FourBar { pivots, .. } = truth else {
                unreachable!("a four-bar's truth")
            };
            let dims = truth
                .model_dimensions(&motion.poses()[0])
                .expect("a four-bar's dimensions");
            (motion, Generated::FourBar { pivots, dims })
        }
        "slider-crank" => {
            let angles = inputs(rng);
            let (motion, truth) = slider_crank_motion(rng, &angles, closed);
            let Truth::SliderCrank { pivot, line, .. } = truth else {
                unreachable!("a slider-crank's truth")
            };
            let dims = truth
                .model_dimensions(&motion.poses()[0])
                .expect("a slider-crank's dimensions");
            (motion, Generated::SliderCrank { pivot, line, dims })
        }
        "elliptical-trammel" => {
            let angles = inputs(rng);
            let (motion, truth) = trammel_motion(rng, &angles, closed);
            let Truth::Trammel { center } = truth else {
                unreachable!("a trammel's truth")
            };
            (motion, Generated::Trammel { center })
        }
        "geared-2r" => geared_2r_motion(rng, inputs, closed),
        "six-bar" => six_bar_motion(rng, inputs, closed),
        _ => inverted_slider_crank_motion(rng, inputs, closed),
    }
}

/// `kinatlas serve` on the library `file` in a background thread, on a free local port with
/// the default limits: its base URL once it listens, after printing the library's size.
pub fn serve_in_background(file: &Path) -> anyhow::Result<String> {
    let atlas = Atlas::open(file)?;
    println!(
        "library {} ({} entries)",
        file.display(),
        atlas.info().entries
    );
    let (tx, rx) = std::sync::mpsc::channel::<SocketAddr>();
    let addr: SocketAddr = "127.0.0.1:0".parse()?;
    std::thread::spawn(move || {
        let _ = serve(atlas, addr, Limits::default(), |a| {
            let _ = tx.send(a);
        });
    });
    Ok(format!("http://{}", rx.recv()?))
}
