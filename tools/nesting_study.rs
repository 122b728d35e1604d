//! How often the motion criterion takes a noisy slider-crank for a richer type that nests
//! it, with the residuals counted three a pose and two a pose (`RESIDUALS_PER_POSE`).
//!
//! Each case: a seeded slider-crank motion (`common.rs`), Gaussian pose noise, and three
//! maximum-likelihood fits to it by code of their own (`cramer_rao.rs`, Levenberg–Marquardt
//! on the dimensions and every pose's input): the slider-crank from its generating
//! dimensions; the geared 2R with a slider (`P` on an ellipse, two dimensions more) from the
//! slider-crank as an ellipse of semi-axes `r1 ± 10⁻³ r1` at six orientations; the four-bar
//! (one more) from a rocker 1000 motion sizes long on either side of the line. With the
//! noise known, the likelihood ratio `S₀ − S₁` of the nested fits (sums of squares in noise
//! units) follows χ² of `Δk` degrees of freedom. The criterion's decision is the BIC's:
//! `n ln(S₀ / S₁) > Δk ln n` with `n` its degrees of freedom. Counted three a pose (`n = 3m`
//! over `m` poses) the noise it estimates, `S / 3m`, is two thirds of the true one, and the
//! statistic half as large again as the χ² (the Neyman–Scott problem); two a pose it is the
//! χ². The study prints the mean `S / m` of the generating dimensions (2 when two a pose is
//! right, 3 when three), the mean ratio of the nested fits (`Δk`) and how often each count
//! would have ranked the richer type first.
//!
//! ```sh
//! cargo run --release --example nesting_study -- [LEVEL 0.003] [CASES 100] [SEED 7]
//! ```

#[path = "common.rs"]
mod common;
#[path = "cramer_rao.rs"]
mod cramer_rao;

use common::{cycle, generated_motion, noisy, Generated};
use cramer_rao::Model;
use kinatlas::identify::motion_scale;
use kinatlas::kinematics::geom::Pose;
use kinatlas::numeric::rng::SplitMix64;
use nalgebra::Vector2;
use std::f64::consts::FRAC_PI_3;

/// The best of the fits of `model` from `starts` (the smallest sum of squares).
fn best_fit(model: Model, starts: &[Vec<f64>], poses: &[Pose], sx: f64, st: f64) -> f64 {
    starts
        .iter()
        .filter_map(|x| model.fit(x, poses, sx, st).map(|(_, s)| s))
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let arg = |i: usize, default: f64| {
        std::env::args()
            .nth(i)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let (level, cases, seed) = (arg(1, 0.003), arg(2, 100.0) as usize, arg(3, 7.0) as u64);
    let poses = 100;
    let mut rng = SplitMix64::new(seed);
    let (mut per_pose, mut ratios) = (Vec::new(), [Vec::new(), Vec::new()]);
    for _ in 0..cases {
        let (clean, truth) =
            generated_motion(&mut rng, "slider-crank", &|_| cycle(poses, 1.0, 0.0), true);
        let Generated::SliderCrank { dims, .. } = truth else {
            unreachable!("a slider-crank's truth")
        };
        let motion = noisy(&mut rng, &clean, level);
        let s = motion_scale(&clean);
        let (sx, st) = (level * s, level);
        let task = motion.poses();
        per_pose.push(Model::SliderCrank.residual(&dims, task, sx, st) / poses as f64);
        let simple = best_fit(
            Model::SliderCrank,
            std::slice::from_ref(&dims),
            task,
            sx,
            st,
        );
        let ellipses: Vec<Vec<f64>> = (0..6)
            .map(|k| {
                let mut x = vec![
                    dims[0],
                    dims[1],
                    dims[2],
                    1e-3 * dims[2],
                    k as f64 * FRAC_PI_3,
                ];
                x.extend_from_slice(&dims[3..]);
                x
            })
            .collect();
        // The slider pin where the first clean pose puts it, and the line's normal.
        let pin = clean.poses()[0].apply(kinatlas::kinematics::geom::Point::new(dims[7], dims[8]));
        let normal = Vector2::new(dims[3].cos(), dims[3].sin());
        let rockers: Vec<Vec<f64>> = [1.0, -1.0]
            .iter()
            .map(|side| {
                let length = 1e3 * s;
                let b0 = pin.coords + normal * (side * length);
                vec![
                    dims[0], dims[1], b0.x, b0.y, dims[2], length, dims[5], dims[6], dims[7],
                    dims[8],
                ]
            })
            .collect();
        let geared = best_fit(Model::GearedSlider, &ellipses, task, sx, st);
        let four_bar = best_fit(Model::FourBar, &rockers, task, sx, st);
        ratios[0].push((simple - geared, 2.0));
        ratios[1].push((simple - four_bar, 1.0));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    println!(
        "{cases} slider-crank motions of {poses} poses at {:.1}% noise: S / m of the \
         generating dimensions {:.3} (two a pose: 2, three: 3)",
        100.0 * level,
        mean(&per_pose)
    );
    for (name, fits) in ["geared 2R with a slider", "four-bar"].iter().zip(&ratios) {
        let dk = fits[0].1;
        let statistic: Vec<f64> = fits.iter().map(|f| f.0).collect();
        // The BIC's choice with `n` degrees of freedom: `n ln(S₀ / S₁) ≈ (n / 2m) (S₀ − S₁)`
        // against `Δk ln n`, the sums of squares about `2m` each.
        let richer = |n: f64| {
            let share = statistic
                .iter()
                .filter(|&&lr| n / (2.0 * poses as f64) * lr > dk * n.ln())
                .count();
            100.0 * share as f64 / cases as f64
        };
        println!(
            "  {name} (Δk = {dk}): mean ratio {:.2}; ranked first {:.1}% counting three a \
             pose, {:.1}% counting two",
            mean(&statistic),
            richer(3.0 * poses as f64),
            richer(2.0 * poses as f64)
        );
    }
}
