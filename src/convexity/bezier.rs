//! Rational Bézier planar motions in the image space (chapter 4.3): de Casteljau's
//! recursive convex combination (eqs. 4.4–4.5), subdivision, and motions made of Bézier
//! pieces (a Bézier motion, or a B-spline motion in Bézier form).

use super::image::{ImagePoint, ImageSpace};
use crate::error::{Error, Result};
use crate::kinematics::geom::{PlanarQuaternion, Pose};
use crate::kinematics::motion::{
    angle_difference, finite_controls, rotations_in_open_half_plane, BSplineMotion,
};
use crate::limits::MAX_BEZIER_CONTROLS;

/// The de Casteljau triangle of eq. 4.4 for the coefficients `(alpha0, alpha1)`:
/// `b_i^r = alpha0 b_i^{r-1} + alpha1 b_{i+1}^{r-1}`. Returns `b_0^n` and the two halves'
/// control points `b_0^0..b_0^n` and `b_0^n..b_n^0`. With `alpha0 + alpha1 = 1` it is the
/// affine form of eq. 4.5.
pub fn de_casteljau(
    controls: &[ImagePoint],
    alpha0: f64,
    alpha1: f64,
) -> (ImagePoint, Vec<ImagePoint>, Vec<ImagePoint>) {
    let n = controls.len();
    let mut row = controls.to_vec();
    let mut left = Vec::with_capacity(n);
    let mut right = Vec::with_capacity(n);
    for r in 0..n {
        left.push(row[0]);
        right.push(row[n - 1 - r]);
        for i in 0..n - 1 - r {
            row[i] = row[i] * alpha0 + row[i + 1] * alpha1;
        }
    }
    right.reverse();
    (left[n - 1], left, right)
}

/// A Bézier curve in the image space over the parameter range `[t0, t1]`: `b(t)` is
/// de Casteljau's `b_0^n` at `s = (t - t0)/(t1 - t0)` (eq. 4.5). Through eq. 2.3 it is a
/// rational planar motion of degree `2n`, which lies in the convex hull of its Bézier
/// displacements.
#[derive(Clone, Debug, PartialEq)]
pub struct BezierCurve {
    controls: Vec<ImagePoint>,
    range: (f64, f64),
}

impl BezierCurve {
    /// The curve of `controls` (at least two, finite and nonzero) over `range`
    /// (`t0 < t1`, finite); [`Error::Degenerate`] otherwise.
    pub fn new(controls: Vec<ImagePoint>, range: (f64, f64)) -> Result<Self> {
        if controls.len() < 2 {
            return Err(Error::Degenerate(format!(
                "a Bézier motion needs at least 2 control displacements, got {}",
                controls.len()
            )));
        }
        if controls
            .iter()
            .any(|c| !(c.iter().all(|v| v.is_finite()) && c.norm() > 0.0))
        {
            return Err(Error::Degenerate(
                "a Bézier control point is zero or not finite".into(),
            ));
        }
        if !(range.0.is_finite() && range.1.is_finite() && range.0 < range.1) {
            return Err(Error::Degenerate(format!(
                "a Bézier parameter range must be finite and increasing, got {range:?}"
            )));
        }
        Ok(Self { controls, range })
    }

    /// The Bézier points `b_0..b_n`.
    pub fn controls(&self) -> &[ImagePoint] {
        &self.controls
    }

    /// The parameter range `(t0, t1)`.
    pub fn range(&self) -> (f64, f64) {
        self.range
    }

    /// The degree `n` of the image curve.
    pub fn degree(&self) -> usize {
        self.controls.len() - 1
    }

    /// The local parameter `s` in `[0, 1]` of `t`.
    pub fn local(&self, t: f64) -> f64 {
        ((t - self.range.0) / (self.range.1 - self.range.0)).clamp(0.0, 1.0)
    }

    /// The image point `b(t)` (eq. 4.5), not normalized.
    pub fn point(&self, t: f64) -> ImagePoint {
        let s = self.local(t);
        de_casteljau(&self.controls, 1.0 - s, s).0
    }

    /// The two halves at the middle of the range, each over its half of the parameters.
    pub fn halves(&self) -> (BezierCurve, BezierCurve) {
        let (_, left, right) = de_casteljau(&self.controls, 0.5, 0.5);
        let mid = 0.5 * (self.range.0 + self.range.1);
        (
            BezierCurve {
                controls: left,
                range: (self.range.0, mid),
            },
            BezierCurve {
                controls: right,
                range: (mid, self.range.1),
            },
        )
    }
}

/// A motion in the image space made of Bézier pieces over consecutive parameter ranges.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageMotion {
    space: ImageSpace,
    pieces: Vec<BezierCurve>,
    closed: bool,
}

impl ImageMotion {
    /// The rational Bézier motion whose Bézier displacements are `controls`, `t` in
    /// `[0, 1]`: the control points are their unit image points `G` (as chapter 4.4
    /// assumes), each sign flipped if needed so that neighbours' rotation parts have a
    /// non-negative dot product — every step blends along the shorter rotation, as the
    /// B-spline motions do; the full dot `G_i · G_{i-1}` would depend on `R` and on where
    /// the origin is, and could flip a small turn into a long one. [`Error::Degenerate`] for fewer
    /// than two or non-finite controls, or when their rotations turn through a full turn
    /// or more, where the blended rotation could vanish; [`Error::TooLarge`] for more than
    /// [`MAX_BEZIER_CONTROLS`] controls (a B-spline motion takes any number).
    pub fn bezier(controls: &[Pose], space: ImageSpace) -> Result<Self> {
        if controls.len() > MAX_BEZIER_CONTROLS {
            return Err(Error::TooLarge(format!(
                "{} control positions; a Bézier motion takes at most {MAX_BEZIER_CONTROLS} \
                 (degree {}) — a longer motion is a B-spline motion of cubic pieces (--bspline N)",
                controls.len(),
                MAX_BEZIER_CONTROLS - 1
            )));
        }
        finite_controls(controls)?;
        let mut points: Vec<ImagePoint> = Vec::with_capacity(controls.len());
        for p in controls {
            let g = space.image(p);
            points.push(match points.last() {
                Some(prev) if g[2] * prev[2] + g[3] * prev[3] < 0.0 => -g,
                _ => g,
            });
        }
        let as_planar: Vec<PlanarQuaternion> = points
            .iter()
            .map(|g| PlanarQuaternion::new(g[0], g[1], g[2], g[3]))
            .collect();
        if !rotations_in_open_half_plane(&as_planar) {
            return Err(Error::Degenerate(
                "the control positions turn through a full turn or more; the blended rotation \
                 can vanish — split the motion into pieces"
                    .into(),
            ));
        }
        Ok(Self {
            space,
            pieces: vec![BezierCurve::new(points, (0.0, 1.0))?],
            closed: false,
        })
    }

    /// The B-spline motion `spline` in Bézier form, one cubic piece per knot span, `t`
    /// its parameter `u` (chapter 2.4; the controls are its planar quaternions, whose
    /// translation parts become dimensionless in `space`).
    pub fn bspline(spline: &BSplineMotion, space: ImageSpace) -> Result<Self> {
        let pieces = spline
            .bezier_spans()
            .into_iter()
            .map(|(range, zs)| {
                BezierCurve::new(zs.iter().map(|z| space.from_planar(z)).collect(), range)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            space,
            pieces,
            closed: spline.is_closed(),
        })
    }

    /// The image space the pieces live in.
    pub fn space(&self) -> ImageSpace {
        self.space
    }

    /// The Bézier pieces, in parameter order.
    pub fn pieces(&self) -> &[BezierCurve] {
        &self.pieces
    }

    /// Whether the motion is periodic.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The parameter range.
    pub fn domain(&self) -> (f64, f64) {
        let first = self.pieces[0].range().0;
        let last = self.pieces[self.pieces.len() - 1].range().1;
        (first, last)
    }

    /// The image point at `t` (clamped to the domain), not normalized.
    pub fn image(&self, t: f64) -> ImagePoint {
        let k = self
            .pieces
            .partition_point(|p| p.range().1 < t)
            .min(self.pieces.len() - 1);
        self.pieces[k].point(t)
    }

    /// The displacement at `t` (eq. 2.3; rotation parts cannot vanish, checked at
    /// construction).
    pub fn pose(&self, t: f64) -> Pose {
        let g = self.image(t);
        let scale = self.space.length();
        PlanarQuaternion::new(g[0] * scale, g[1] * scale, g[2], g[3]).pose_unchecked()
    }

    /// `n` parameters evenly spaced over the domain, both ends included (`n >= 2`).
    pub fn parameters(&self, n: usize) -> Vec<f64> {
        let (lo, hi) = self.domain();
        let n = n.max(2);
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    }

    /// The poses at `parameters`, angles unwrapped along them.
    pub fn poses(&self, parameters: &[f64]) -> Vec<Pose> {
        let mut poses: Vec<Pose> = Vec::with_capacity(parameters.len());
        for &t in parameters {
            let mut p = self.pose(t);
            if let Some(prev) = poses.last() {
                p.theta = prev.theta + angle_difference(p.theta, prev.theta);
            }
            poses.push(p);
        }
        poses
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convexity::combination::locate;
    use crate::convexity::hull::extreme_quickhull;
    use crate::numeric::rng::SplitMix64;
    use approx::assert_relative_eq;

    fn random_controls(rng: &mut SplitMix64, n: usize) -> Vec<Pose> {
        (0..n)
            .map(|i| {
                Pose::new(
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                    0.4 * i as f64 + rng.range(-0.3, 0.3),
                )
            })
            .collect()
    }

    fn bernstein(n: usize, i: usize, s: f64) -> f64 {
        let binomial = (0..i).fold(1.0, |acc, k| acc * (n - k) as f64 / (k + 1) as f64);
        binomial * s.powi(i as i32) * (1.0 - s).powi((n - i) as i32)
    }

    #[test]
    fn de_casteljau_is_the_bernstein_form_and_splits_exactly() {
        let mut rng = SplitMix64::new(3);
        let space = ImageSpace::new(2.0).unwrap();
        let m = ImageMotion::bezier(&random_controls(&mut rng, 5), space).unwrap();
        let curve = &m.pieces()[0];
        for s in [0.0, 0.2, 0.5, 0.9, 1.0] {
            let expected: ImagePoint = curve
                .controls()
                .iter()
                .enumerate()
                .map(|(i, b)| b * bernstein(4, i, s))
                .sum();
            assert_relative_eq!(curve.point(s), expected, epsilon = 1e-14);
            // Eq. 4.4 is homogeneous: (2(1-s), 2s) gives 2^n times the same point.
            let (g, _, _) = de_casteljau(curve.controls(), 2.0 * (1.0 - s), 2.0 * s);
            assert_relative_eq!(g, expected * 16.0, epsilon = 1e-12);
        }
        let (left, right) = curve.halves();
        for s in [0.0, 0.13, 0.5, 0.61, 1.0] {
            let t = 0.5 * s;
            assert_relative_eq!(left.point(t), curve.point(t), epsilon = 1e-14);
            assert_relative_eq!(right.point(0.5 + t), curve.point(0.5 + t), epsilon = 1e-14);
        }
        // The motion starts and ends at its first and last Bézier displacements.
        let c = random_controls(&mut SplitMix64::new(3), 5);
        assert_relative_eq!(m.pose(0.0).matrix(), c[0].matrix(), epsilon = 1e-12);
        assert_relative_eq!(m.pose(1.0).matrix(), c[4].matrix(), epsilon = 1e-12);
    }

    /// The convex-hull property (chapter 4.3): every pose of a cubic Bézier motion passes
    /// the projective test (eq. 4.3) against its four Bézier points with signature `++++`,
    /// its coefficients in the ratios of the Bernstein weights; for higher degrees no pose
    /// is an extreme point of the hull of the controls and the pose.
    #[test]
    fn bezier_motions_lie_in_the_hull_of_their_controls() {
        let mut rng = SplitMix64::new(77);
        for case in 0..20 {
            let space = ImageSpace::new(rng.range(0.5, 5.0)).unwrap();
            let n = 4 + case % 4;
            let m = ImageMotion::bezier(&random_controls(&mut rng, n), space).unwrap();
            let controls = m.pieces()[0].controls().to_vec();
            for t in m.parameters(41).into_iter().skip(1).take(39) {
                // The pose's own unit image point, as the displacement would be tested.
                let g = space.image(&m.pose(t));
                if n == 4 {
                    let s = [controls[0], controls[1], controls[2], controls[3]];
                    let loc = locate(&s, &g).expect("a cubic's controls span the space");
                    let loc = if loc.is_antipodal() {
                        locate(&s, &-g).unwrap()
                    } else {
                        loc
                    };
                    assert!(loc.is_inside(), "t = {t}: {:?}", loc.signature);
                    let ratio = loc.alphas[1] / loc.alphas[0];
                    assert_relative_eq!(
                        ratio,
                        bernstein(3, 1, t) / bernstein(3, 0, t),
                        epsilon = 1e-8
                    );
                } else {
                    let mut set = controls.clone();
                    let sign = if g.dot(&m.image(t)) < 0.0 { -1.0 } else { 1.0 };
                    set.push(g * sign);
                    let hull = extreme_quickhull(&set).unwrap();
                    assert!(!hull.extreme.contains(&n), "case {case}, t = {t}");
                }
            }
        }
    }

    #[test]
    fn bspline_in_bezier_form_is_the_same_motion() {
        let mut rng = SplitMix64::new(12);
        let controls = random_controls(&mut rng, 7);
        let spline = BSplineMotion::open(&controls).unwrap();
        let m = ImageMotion::bspline(&spline, ImageSpace::new(3.0).unwrap()).unwrap();
        assert_eq!(m.pieces().len(), 4);
        assert_eq!(m.domain(), spline.domain());
        for t in m.parameters(57) {
            assert_relative_eq!(
                m.pose(t).matrix(),
                spline.evaluate(t).matrix(),
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn refuses_bad_bezier_controls() {
        let space = ImageSpace::new(1.0).unwrap();
        let p = Pose::new(0.0, 0.0, 0.0);
        assert!(ImageMotion::bezier(&[p], space).is_err());
        assert!(ImageMotion::bezier(&[p, Pose::new(f64::NAN, 0.0, 0.0)], space).is_err());
        let turning: Vec<Pose> = (0..5)
            .map(|i| Pose::new(0.0, 0.0, 1.7 * i as f64))
            .collect();
        assert!(matches!(
            ImageMotion::bezier(&turning, space),
            Err(Error::Degenerate(_))
        ));
        let long: Vec<Pose> = (0..=MAX_BEZIER_CONTROLS)
            .map(|i| Pose::new(i as f64, 0.0, 0.01 * i as f64))
            .collect();
        assert!(ImageMotion::bezier(&long[..MAX_BEZIER_CONTROLS], space).is_ok());
        assert!(matches!(
            ImageMotion::bezier(&long, space),
            Err(Error::TooLarge(_))
        ));
        assert!(BezierCurve::new(vec![ImagePoint::zeros(); 3], (0.0, 1.0)).is_err());
        assert!(BezierCurve::new(vec![ImagePoint::x(); 3], (1.0, 1.0)).is_err());
    }
}
