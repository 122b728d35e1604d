//! The low-harmonic families of chapter 7.4 and 8.2–8.3: circle, circular arc, line
//! segment and ellipse, in their canonical placements.

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use super::{Family, FamilyKind, Generated, GridSpec, CURVE_POINTS};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::shape::curve::Curve;

fn polyline(points: Vec<Point>, closed: bool) -> Result<Curve> {
    Curve::new(points, closed)
}

/// The unit circle, counter-clockwise from (1, 0) (Fig. 7.5).
pub(super) fn circle() -> Result<Curve> {
    ellipse(1.0)
}

/// The unit-circle arc from (1, 0) counter-clockwise over `angle` radians (Fig. 7.6), open.
pub(super) fn arc(angle: f64) -> Result<Curve> {
    if !(angle > 0.0 && angle < TAU) {
        return Err(Error::InvalidOption(format!(
            "an arc's central angle is in (0, 2 pi), got {angle}"
        )));
    }
    let n = CURVE_POINTS / 2 + 1;
    let points = (0..n)
        .map(|i| {
            let t = angle * i as f64 / (n - 1) as f64;
            Point::new(t.cos(), t.sin())
        })
        .collect();
    polyline(points, false)
}

/// The segment from (1, 0) to (-1, 0) (Fig. 7.7), open.
pub(super) fn line() -> Result<Curve> {
    polyline(
        vec![
            Point::new(1.0, 0.0),
            Point::new(0.0, 0.0),
            Point::new(-1.0, 0.0),
        ],
        false,
    )
}

/// The ellipse with semi-axes 1 (along x) and `rho`, counter-clockwise from (1, 0) (Fig. 7.8).
pub(super) fn ellipse(rho: f64) -> Result<Curve> {
    if !(rho > 0.0 && rho <= 1.0) {
        return Err(Error::InvalidOption(format!(
            "an ellipse's axis ratio is in (0, 1], got {rho}"
        )));
    }
    let points = (0..CURVE_POINTS)
        .map(|i| {
            let t = TAU * i as f64 / CURVE_POINTS as f64;
            Point::new(t.cos(), rho * t.sin())
        })
        .collect();
    polyline(points, true)
}

fn one(params: Vec<f64>, curve: Result<Curve>) -> Vec<Generated> {
    curve
        .map(|curve| {
            vec![Generated {
                params,
                class: None,
                curve,
            }]
        })
        .unwrap_or_default()
}

/// The circle family: one entry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleFamily {}

impl Family for CircleFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::Circle
    }
    fn candidates(&self) -> usize {
        1
    }
    fn generate(&self, _: usize) -> Vec<Generated> {
        one(vec![], circle())
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({})
    }
}

/// The line-segment family: one entry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineFamily {}

impl Family for LineFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::Line
    }
    fn candidates(&self) -> usize {
        1
    }
    fn generate(&self, _: usize) -> Vec<Generated> {
        one(vec![], line())
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({})
    }
}

/// Circular arcs over a grid of central angles (degrees in the preset, radians stored).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArcFamily {
    /// Central angles, degrees, within (0, 360).
    pub central_angle_deg: GridSpec,
}

impl ArcFamily {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        self.central_angle_deg
            .validate("arc central_angle_deg", 1e-3, 360.0 - 1e-3)
    }
}

impl Family for ArcFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::Arc
    }
    fn candidates(&self) -> usize {
        self.central_angle_deg.count
    }
    fn generate(&self, i: usize) -> Vec<Generated> {
        let angle = self.central_angle_deg.value(i) * PI / 180.0;
        one(vec![angle], arc(angle))
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// Ellipses over a grid of axis ratios `rho = b / a` in (0, 1].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EllipseFamily {
    /// Axis ratios.
    pub axis_ratio: GridSpec,
}

impl EllipseFamily {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        self.axis_ratio.validate("ellipse axis_ratio", 1e-3, 1.0)
    }
}

impl Family for EllipseFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::Ellipse
    }
    fn candidates(&self) -> usize {
        self.axis_ratio.count
    }
    fn generate(&self, i: usize) -> Vec<Generated> {
        let rho = self.axis_ratio.value(i);
        one(vec![rho], ellipse(rho))
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn canonical_curves_are_where_chapter_7_puts_them() {
        let c = circle().unwrap();
        assert_eq!(c.points()[0], Point::new(1.0, 0.0));
        assert_relative_eq!(c.length(), TAU, max_relative = 1e-4);
        let a = arc(2.0).unwrap();
        assert!(!a.is_closed());
        let end = a.points()[a.len() - 1];
        assert_relative_eq!(end.x, 2f64.cos(), epsilon = 1e-12);
        assert_relative_eq!(line().unwrap().length(), 2.0);
        let e = ellipse(0.5).unwrap();
        assert!(e
            .points()
            .iter()
            .all(|p| (p.x * p.x + 4.0 * p.y * p.y - 1.0).abs() < 1e-12));
        assert!(arc(0.0).is_err() && arc(7.0).is_err() && ellipse(1.5).is_err());
    }

    #[test]
    fn grids_generate_one_entry_per_value() {
        let f = ArcFamily {
            central_angle_deg: GridSpec {
                from: 10.0,
                to: 350.0,
                count: 5,
            },
        };
        assert_eq!(f.candidates(), 5);
        assert_relative_eq!(f.generate(4)[0].params[0], 350f64.to_radians());
        assert!(f.validate().is_ok());
        let bad = EllipseFamily {
            axis_ratio: GridSpec {
                from: 0.5,
                to: 2.0,
                count: 3,
            },
        };
        assert!(bad.validate().is_err());
    }
}
