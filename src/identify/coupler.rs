//! Coupler-curve points (chapter 7.5 with a given coupler curve as the constraint): the body
//! point whose trajectory is a similar copy of a given four-bar's curve, found without a
//! grid of body points.
//!
//! Each seed's trajectory is aligned with the curve ([`align`]: the similarity of eq. 7.2 at
//! the best start shift, the continuous form of the shift search of eqs. 7.10–7.12); the
//! best seeds are refined by Levenberg–Marquardt on `S(p, s, c) = Σ d(R_i p + d_i, s C + c)²`
//! — the body point `p` and the curve's similarity `z -> s z + c` together, `d` the distance
//! to the traced curve.

use nalgebra::SVector;
use num_complex::Complex64;
use rayon::prelude::*;

use super::least_squares::{check_region, check_scale, grid_point, levenberg_marquardt};
use super::{constraint_error, motion_scale, FixedCurve, PointConstraint};
use crate::error::{Error, Result};
use crate::kinematics::geom::{from_complex, to_complex, Point};
use crate::kinematics::motion::Motion;
use crate::library::mechanism::Mechanism;
use crate::shape::align::{align, curve_spectrum, AlignOptions};
use crate::shape::curve::Curve;
use crate::shape::distance::distances;

/// Seeds per side of the region grid.
const SEEDS_PER_SIDE: usize = 7;
/// Seeds refined after the alignment.
const REFINED: usize = 3;
/// Samples of the aligned spectra.
const SAMPLES: usize = 128;

/// The body point whose trajectory best follows a similar copy of `curve`'s coupler curve
/// (a four-bar [`Mechanism`]), searched from seeds over the body `region`; the constraint's
/// mechanism is the four-bar moved by the similarity found.
///
/// [`Error::InvalidOption`] for a bad region or a mechanism that is not a four-bar;
/// [`Error::Degenerate`] when the origin does not move or nothing converges.
pub fn best_coupler_point(
    motion: &Motion,
    curve: &Mechanism,
    region: [f64; 4],
) -> Result<PointConstraint> {
    check_region(region)?;
    check_scale(motion)?;
    if !matches!(curve, Mechanism::FourBar { .. }) {
        return Err(Error::InvalidOption(format!(
            "a coupler-curve constraint needs a four-bar, got a {}",
            curve.type_name()
        )));
    }
    let fail = || Error::Degenerate("the four-bar's curve cannot be traced".into());
    let (points, closed) = curve.fit_curve().ok_or_else(fail)?;
    let given = curve_spectrum(&Curve::new(points.clone(), closed)?, SAMPLES)?;
    let seeds: Vec<Point> = (0..SEEDS_PER_SIDE * SEEDS_PER_SIDE)
        .map(|i| {
            grid_point(
                region,
                SEEDS_PER_SIDE,
                i % SEEDS_PER_SIDE,
                i / SEEDS_PER_SIDE,
            )
        })
        .collect();
    let mut aligned: Vec<(f64, Point, Complex64, Complex64)> = seeds
        .par_iter()
        .filter_map(|&p| {
            let path = Curve::new(motion.trajectory(p), motion.is_closed()).ok()?;
            let found = align(
                &curve_spectrum(&path, SAMPLES).ok()?,
                &given,
                &AlignOptions::default(),
            )
            .ok()?;
            let t = found.transform;
            Some((found.error, p, t.scale_rotation(), t.translation()))
        })
        .collect();
    aligned.sort_by(|a, b| a.0.total_cmp(&b.0));
    let scale = motion_scale(motion);
    let poses = motion.poses();
    // Residuals of x = (px, py, Re s, Im s, Re c, Im c) and forward-difference gradients.
    let residuals = |x: &SVector<f64, 6>| -> Vec<f64> {
        let (s, c) = (Complex64::new(x[2], x[3]), Complex64::new(x[4], x[5]));
        let placed: Vec<Point> = points
            .iter()
            .map(|q| from_complex(s * to_complex(*q) + c))
            .collect();
        let path: Vec<Point> = poses
            .iter()
            .map(|pose| pose.apply(Point::new(x[0], x[1])))
            .collect();
        distances(&path, &placed, closed)
    };
    let with_gradients = |x: &SVector<f64, 6>| -> (Vec<f64>, Vec<SVector<f64, 6>>) {
        let r = residuals(x);
        let mut g = vec![SVector::<f64, 6>::zeros(); r.len()];
        for k in 0..6 {
            let h = 1e-7 * (scale + x[k].abs());
            let mut y = *x;
            y[k] += h;
            for (gi, (rk, r0)) in g.iter_mut().zip(residuals(&y).iter().zip(&r)) {
                gi[k] = (rk - r0) / h;
            }
        }
        (r, g)
    };
    let best = aligned
        .par_iter()
        .take(REFINED)
        .map(|&(_, p, s, c)| {
            let x0 = SVector::<f64, 6>::new(p.x, p.y, s.re, s.im, c.re, c.im);
            levenberg_marquardt(x0, with_gradients)
        })
        .filter(|(x, cost)| cost.is_finite() && x.iter().all(|v| v.is_finite()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| Error::Degenerate("no body point follows the given coupler curve".into()))?;
    let x = best.0;
    let mechanism = curve.transformed(Complex64::new(x[2], x[3]), Complex64::new(x[4], x[5]))?;
    let mut constraint = PointConstraint {
        family: "four-bar",
        body_point: [x[0], x[1]],
        fixed: FixedCurve::FourBar { mechanism },
        error: 0.0,
        undetermined: false,
    };
    constraint.error = constraint_error(motion, &constraint);
    Ok(constraint)
}

#[cfg(test)]
mod tests {
    use super::super::testing::crank_rocker;
    use super::*;
    use crate::kinematics::linkage::FourBar;

    #[test]
    fn finds_the_body_point_on_a_moved_copy_of_a_coupler_curve() {
        // The chapter 7.6 crank-rocker's coupler point (1.5, 1.2) traces a coupler curve;
        // given that four-bar at half size, turned and moved, the search finds the point
        // and undoes the similarity.
        let (linkage, motion) = crank_rocker();
        let traced = FourBar::new(linkage.ground, 2.4, 5.0, 4.6, [1.5, 1.2]).unwrap();
        let truth = Mechanism::FourBar {
            grashof: traced.grashof(),
            linkage: traced,
            // The motion's assembly branch, `minus`.
            circuit: 1,
        };
        let s = Complex64::from_polar(0.5, 0.7);
        let given = truth.transformed(s, Complex64::new(3.0, -1.0)).unwrap();
        let found = best_coupler_point(&motion, &given, [-1.0, -1.0, 4.0, 3.0]).unwrap();
        assert!(found.error < 1e-6, "{found:?}");
        let p = found.body_point;
        assert!((p[0] - 1.5).hypot(p[1] - 1.2) < 1e-4, "{found:?}");
        assert_eq!(found.error, constraint_error(&motion, &found));
        assert!(matches!(
            best_coupler_point(
                &motion,
                &Mechanism::Crank {
                    center: [0.0, 0.0],
                    radius: 1.0
                },
                [-1.0, -1.0, 1.0, 1.0]
            ),
            Err(Error::InvalidOption(_))
        ));
    }
}
