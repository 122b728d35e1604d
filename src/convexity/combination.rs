//! Convex combinations of oriented image points (eqs. 4.1–4.2) and the projective test of
//! a point against a simplex (eq. 4.3).

use nalgebra::Matrix4;

use super::image::ImagePoint;
use crate::error::{Error, Result};

/// The convex combination `G = Σ alpha_i G_i` of eqs. 4.1 (two points) and 4.2 (any
/// number): the coefficients must be finite and non-negative, not all zero, and the sum
/// nonzero (two antipodal points combined in the ratio of their weights give no point).
/// [`Error::InvalidOption`] otherwise, or when the counts differ.
pub fn convex_combination(points: &[ImagePoint], alphas: &[f64]) -> Result<ImagePoint> {
    if points.len() != alphas.len() || points.is_empty() {
        return Err(Error::InvalidOption(format!(
            "a convex combination needs one coefficient per point, got {} points and {} coefficients",
            points.len(),
            alphas.len()
        )));
    }
    if let Some(a) = alphas.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
        return Err(Error::InvalidOption(format!(
            "convex combination coefficients must be finite and non-negative, got {a}"
        )));
    }
    let sum: ImagePoint = points.iter().zip(alphas).map(|(p, a)| p * *a).sum();
    let scale: f64 = points.iter().zip(alphas).map(|(p, a)| p.norm() * a).sum();
    let size = sum.norm();
    if size.is_nan() || size <= 1e-14 * scale {
        return Err(Error::InvalidOption(
            "the combination is zero: all coefficients are zero, or antipodal points are \
             combined in the ratio of their weights"
                .into(),
        ));
    }
    Ok(sum)
}

/// The sign of one coefficient of the projective test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Sign {
    /// `alpha_i > 0`.
    Positive,
    /// `alpha_i = 0` to rounding: the point is on the flat of the other three.
    Zero,
    /// `alpha_i < 0`.
    Negative,
}

/// Where a point is relative to a simplex of four oriented image points (eq. 4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// The coefficients `alpha_i` with `Σ alpha_i G_i = G*`.
    pub alphas: [f64; 4],
    /// Their signs, the point's signature `rho_0 rho_1 rho_2 rho_3`.
    pub signature: [Sign; 4],
}

impl Location {
    /// Signature `++++`: strictly inside the simplex.
    pub fn is_inside(&self) -> bool {
        self.signature.iter().all(|s| *s == Sign::Positive)
    }

    /// No negative sign: inside or on the boundary of the simplex.
    pub fn is_in_closed(&self) -> bool {
        self.signature.iter().all(|s| *s != Sign::Negative)
    }

    /// Signature `----`: strictly inside the antipodal simplex `~S4`.
    pub fn is_antipodal(&self) -> bool {
        self.signature.iter().all(|s| *s == Sign::Negative)
    }
}

/// The projective test of eq. 4.3: the coefficients of `point` in the basis of the four
/// `simplex` vertices and their signs (a coefficient within `1e-12` of the coefficients'
/// magnitude counts as zero). `None` when the vertices are linearly dependent (the
/// simplex is flat and locates nothing).
pub fn locate(simplex: &[ImagePoint; 4], point: &ImagePoint) -> Option<Location> {
    // (alpha_0 .. alpha_3) [G_i rows] = G*, i.e. [G_i columns] alpha = G*.
    let m = Matrix4::from_columns(simplex);
    let scale = simplex.iter().map(|g| g.norm()).product::<f64>();
    let det = m.determinant().abs();
    if det.is_nan() || det <= 1e-12 * scale {
        return None;
    }
    let alpha = m.lu().solve(point)?;
    let zero = 1e-12 * alpha.abs().sum();
    let sign = |a: f64| {
        if a > zero {
            Sign::Positive
        } else if a < -zero {
            Sign::Negative
        } else {
            Sign::Zero
        }
    };
    Some(Location {
        alphas: [alpha[0], alpha[1], alpha[2], alpha[3]],
        signature: [
            sign(alpha[0]),
            sign(alpha[1]),
            sign(alpha[2]),
            sign(alpha[3]),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn simplex() -> [ImagePoint; 4] {
        [
            ImagePoint::new(0.1, 0.0, 0.0, 1.0),
            ImagePoint::new(0.0, 0.1, 0.1, 1.0),
            ImagePoint::new(-0.1, 0.0, 0.2, 1.0),
            ImagePoint::new(0.0, -0.1, -0.1, 1.0),
        ]
    }

    #[test]
    fn projective_test_signs() {
        let s = simplex();
        let inside = convex_combination(&s, &[1.0, 2.0, 0.5, 3.0]).unwrap() * 0.7;
        let loc = locate(&s, &inside).unwrap();
        assert!(loc.is_inside());
        assert_relative_eq!(loc.alphas[1] / loc.alphas[0], 2.0, epsilon = 1e-12);
        assert!(locate(&s, &-inside).unwrap().is_antipodal());
        let on_face = convex_combination(&s, &[1.0, 1.0, 1.0, 0.0]).unwrap();
        let loc = locate(&s, &on_face).unwrap();
        assert!(!loc.is_inside() && loc.is_in_closed());
        assert_eq!(loc.signature[3], Sign::Zero);
        let outside = s[0] * 2.0 - s[1];
        assert!(!locate(&s, &outside).unwrap().is_in_closed());
        let flat = [s[0], s[1], s[2], s[0] + s[1]];
        assert!(locate(&flat, &inside).is_none());
    }

    #[test]
    fn combination_refuses_what_is_not_convex() {
        let s = simplex();
        assert!(convex_combination(&s, &[1.0, -1.0, 0.0, 0.0]).is_err());
        assert!(convex_combination(&s, &[0.0; 4]).is_err());
        assert!(convex_combination(&s[..2], &[1.0]).is_err());
        assert!(convex_combination(&s[..1], &[f64::NAN]).is_err());
        // Antipodal points G and -2G combined 2 : 1 give zero: no point (eq. 4.1).
        let g = s[0];
        assert!(convex_combination(&[g, g * -2.0], &[2.0, 1.0]).is_err());
        assert!(convex_combination(&[g, g * -2.0], &[1.0, 1.0]).is_ok());
    }
}
