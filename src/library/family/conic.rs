//! Conic segments (chapter 10.4): arcs of parabolas and hyperbolas, double traced.
//!
//! All parabolas are similar, so a parabola arc's shape is its extent on `y = x^2`; a
//! hyperbola arc's shape is its asymptote slope `beta` and its extent in the parameter `t`
//! of `(cosh t, beta sinh t)`. Off-centre arcs are not mirror images of each other under a
//! rotation, so the centres range over both signs.

use serde::{Deserialize, Serialize};

use super::{Family, FamilyKind, Generated, GridSpec, CURVE_POINTS};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::shape::curve::Curve;

fn arc(from: f64, to: f64, point: impl Fn(f64) -> Point) -> Result<Curve> {
    let n = CURVE_POINTS / 2 + 1;
    let points = (0..n)
        .map(|i| point(from + (to - from) * i as f64 / (n - 1) as f64))
        .collect();
    Curve::open(points)
}

fn check_extent(center: f64, half_width: f64) -> Result<()> {
    if half_width > 0.0 && center.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidOption(format!(
            "a conic arc needs a positive half width, got centre {center}, half width {half_width}"
        )))
    }
}

/// The arc of `y = x^2` over `x` in `[center - half_width, center + half_width]`.
pub(super) fn parabola(center: f64, half_width: f64) -> Result<Curve> {
    check_extent(center, half_width)?;
    arc(center - half_width, center + half_width, |x| {
        Point::new(x, x * x)
    })
}

/// The arc of `(cosh t, beta sinh t)` over `t` in `[center - half_width, center + half_width]`.
pub(super) fn hyperbola(beta: f64, center: f64, half_width: f64) -> Result<Curve> {
    check_extent(center, half_width)?;
    if beta.is_nan() || beta <= 0.0 {
        return Err(Error::InvalidOption(format!(
            "a hyperbola's beta is positive, got {beta}"
        )));
    }
    arc(center - half_width, center + half_width, |t| {
        Point::new(t.cosh(), beta * t.sinh())
    })
}

/// Parabola arcs over a grid of centres and half widths (in `x` of `y = x^2`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParabolaFamily {
    /// Arc centres.
    pub center: GridSpec,
    /// Arc half widths.
    pub half_width: GridSpec,
}

impl ParabolaFamily {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        self.center.validate("parabola center", -100.0, 100.0)?;
        self.half_width.validate("parabola half_width", 1e-3, 100.0)
    }
}

impl Family for ParabolaFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::Parabola
    }
    fn candidates(&self) -> usize {
        self.center.count * self.half_width.count
    }
    fn generate(&self, i: usize) -> Vec<Generated> {
        let c = self.center.value(i / self.half_width.count);
        let w = self.half_width.value(i % self.half_width.count);
        parabola(c, w)
            .map(|curve| {
                vec![Generated {
                    params: vec![c, w],
                    class: None,
                    curve,
                }]
            })
            .unwrap_or_default()
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// Hyperbola arcs over grids of asymptote slope, centre and half width (in `t`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HyperbolaFamily {
    /// Asymptote slopes `beta = b / a`.
    pub beta: GridSpec,
    /// Arc centres in `t`.
    pub center: GridSpec,
    /// Arc half widths in `t`.
    pub half_width: GridSpec,
}

impl HyperbolaFamily {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        self.beta.validate("hyperbola beta", 1e-3, 1e3)?;
        self.center.validate("hyperbola center", -5.0, 5.0)?;
        self.half_width.validate("hyperbola half_width", 1e-3, 5.0)
    }
}

impl Family for HyperbolaFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::Hyperbola
    }
    fn candidates(&self) -> usize {
        self.beta.count * self.center.count * self.half_width.count
    }
    fn generate(&self, i: usize) -> Vec<Generated> {
        let (nc, nw) = (self.center.count, self.half_width.count);
        let beta = self.beta.value(i / (nc * nw));
        let c = self.center.value(i / nw % nc);
        let w = self.half_width.value(i % nw);
        hyperbola(beta, c, w)
            .map(|curve| {
                vec![Generated {
                    params: vec![beta, c, w],
                    class: None,
                    curve,
                }]
            })
            .unwrap_or_default()
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conic_arcs_lie_on_their_conics() {
        let p = parabola(0.5, 1.0).unwrap();
        assert!(p.points().iter().all(|q| (q.y - q.x * q.x).abs() < 1e-12));
        let h = hyperbola(2.0, -0.3, 0.8).unwrap();
        assert!(h
            .points()
            .iter()
            .all(|q| (q.x * q.x - q.y * q.y / 4.0 - 1.0).abs() < 1e-9));
        assert!(parabola(0.0, 0.0).is_err() && hyperbola(-1.0, 0.0, 1.0).is_err());
    }

    #[test]
    fn every_grid_combination_is_one_entry() {
        let f = HyperbolaFamily {
            beta: GridSpec {
                from: 0.5,
                to: 2.0,
                count: 3,
            },
            center: GridSpec {
                from: -1.0,
                to: 1.0,
                count: 2,
            },
            half_width: GridSpec {
                from: 0.5,
                to: 1.0,
                count: 4,
            },
        };
        assert_eq!(f.candidates(), 24);
        let params: Vec<Vec<f64>> = (0..24).map(|i| f.generate(i)[0].params.clone()).collect();
        let mut unique = params.clone();
        unique.sort_by(|a, b| a.partial_cmp(b).unwrap());
        unique.dedup();
        assert_eq!(unique.len(), 24);
    }
}
