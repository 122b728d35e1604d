//! Shared pieces of the benchmarks: a seeded generator and random test linkages.
#![allow(dead_code)]

use std::f64::consts::TAU;

use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::linkage::FourBar;
use kinatlas::shape::curve::Curve;

/// splitmix64: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A random four-bar with ground length 1 and every link ratio within `k` (eq. 6.32),
/// coupler point in `[-1, 2] x [-1.5, 1.5]` coupler lengths, that assembles.
pub fn random_four_bar(rng: &mut Rng, k: f64) -> FourBar {
    loop {
        let len = |rng: &mut Rng| k.powf(rng.range(-1.0, 1.0));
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
pub fn noisy_path(rng: &mut Rng, closed: bool) -> Vec<Point> {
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
            .portion(start, 0.4, 100)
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
    let sigma = 0.002 * kinatlas::shape::curve::rms_radius(&moved);
    moved
        .iter()
        .map(|p| Point::new(p.x + sigma * rng.normal(), p.y + sigma * rng.normal()))
        .collect()
}
