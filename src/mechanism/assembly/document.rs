//! A motion answer's mechanism read back from its document: the two constraints of a
//! `query motion` result or of an assembled pair (DESIGN constraint fields), each curve
//! checked, and assembled again by the catalogue — the dimensions follow from the
//! constraints alone, so nothing else of the document is trusted.

use serde::Deserialize;
use serde_json::Value;

use super::{
    assemble, assemble_conic_swivel, assemble_crank_conic, assemble_inverted, Assembly, Constraint,
};
use crate::error::{Error, Result};
use crate::identify::{FixedCurve, PointConstraint};
use crate::kinematics::motion::Motion;
use crate::library::mechanism::Mechanism;
use crate::lines::{LineConstraint, TangentCurve};

/// A point constraint's fixed curve, by its family.
#[derive(Deserialize)]
#[serde(tag = "family", rename_all = "kebab-case")]
enum PointCurve {
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    Arc {
        center: [f64; 2],
        radius: f64,
        angles: [f64; 2],
    },
    Line {
        point: [f64; 2],
        direction: [f64; 2],
    },
    Ellipse {
        center: [f64; 2],
        semi_axes: [f64; 2],
        angle: f64,
    },
    FourBar {
        mechanism: Mechanism,
    },
}

/// A line constraint's fixed curve, by its family.
#[derive(Deserialize)]
#[serde(tag = "family", rename_all = "kebab-case")]
enum LineCurve {
    Point {
        point: [f64; 2],
    },
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    Ellipse {
        center: [f64; 2],
        semi_axes: [f64; 2],
        angle: f64,
    },
    Hyperbola {
        center: [f64; 2],
        semi_axes: [f64; 2],
        angle: f64,
    },
    Parabola {
        vertex: [f64; 2],
        angle: f64,
        focal_length: f64,
    },
}

#[derive(Deserialize)]
struct PointDocument {
    body_point: [f64; 2],
    error: f64,
    #[serde(default)]
    undetermined: bool,
    #[serde(flatten)]
    fixed: PointCurve,
}

#[derive(Deserialize)]
struct LineDocument {
    body_line: [f64; 3],
    error: f64,
    #[serde(flatten)]
    fixed: LineCurve,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum ConstraintDocument {
    Point(PointDocument),
    Line(LineDocument),
}

fn invalid(what: &str, why: &str) -> Error {
    Error::InvalidMechanism(format!("{what}: {why}"))
}

/// `Ok` when every length is positive and finite.
fn lengths(what: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite() && *v > 0.0) {
        Ok(())
    } else {
        Err(invalid(what, "its lengths must be positive"))
    }
}

/// A unit vector along `d`.
fn unit(what: &str, d: [f64; 2]) -> Result<[f64; 2]> {
    let n = d[0].hypot(d[1]);
    if n > 0.0 && n.is_finite() {
        Ok([d[0] / n, d[1] / n])
    } else {
        Err(invalid(what, "its direction must be a non-zero vector"))
    }
}

fn point_constraint(what: &str, doc: PointDocument) -> Result<PointConstraint> {
    let (family, fixed) = match doc.fixed {
        PointCurve::Circle { center, radius } => {
            lengths(what, &[radius])?;
            ("circle", FixedCurve::Circle { center, radius })
        }
        PointCurve::Arc {
            center,
            radius,
            angles,
        } => {
            lengths(what, &[radius])?;
            let fixed = FixedCurve::Arc {
                center,
                radius,
                angles,
            };
            ("arc", fixed)
        }
        PointCurve::Line { point, direction } => {
            let direction = unit(what, direction)?;
            ("line", FixedCurve::Line { point, direction })
        }
        PointCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => {
            lengths(what, &semi_axes)?;
            let fixed = FixedCurve::Ellipse {
                center,
                semi_axes,
                angle,
            };
            ("ellipse", fixed)
        }
        PointCurve::FourBar { mechanism } => {
            let mechanism = mechanism.validated()?;
            if !matches!(mechanism, Mechanism::FourBar { .. }) {
                return Err(invalid(
                    what,
                    "a coupler curve's mechanism must be a four-bar",
                ));
            }
            ("four-bar", FixedCurve::FourBar { mechanism })
        }
    };
    Ok(PointConstraint {
        family,
        body_point: doc.body_point,
        fixed,
        error: doc.error,
        undetermined: doc.undetermined,
    })
}

fn line_constraint(what: &str, doc: LineDocument) -> Result<LineConstraint> {
    let [c, s, _] = doc.body_line;
    if c.hypot(s).is_nan() || c.hypot(s) == 0.0 {
        return Err(invalid(
            what,
            "its body line's normal must be a non-zero vector",
        ));
    }
    let fixed = match doc.fixed {
        LineCurve::Point { point } => TangentCurve::Point { point },
        LineCurve::Circle { center, radius } => {
            lengths(what, &[radius])?;
            TangentCurve::Circle { center, radius }
        }
        LineCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => {
            lengths(what, &semi_axes)?;
            TangentCurve::Ellipse {
                center,
                semi_axes,
                angle,
            }
        }
        LineCurve::Hyperbola {
            center,
            semi_axes,
            angle,
        } => {
            lengths(what, &semi_axes)?;
            TangentCurve::Hyperbola {
                center,
                semi_axes,
                angle,
            }
        }
        LineCurve::Parabola {
            vertex,
            angle,
            focal_length,
        } => {
            lengths(what, &[focal_length])?;
            TangentCurve::Parabola {
                vertex,
                angle,
                focal_length,
            }
        }
    };
    Ok(LineConstraint {
        family: fixed.family(),
        body_line: doc.body_line,
        fixed,
        error: doc.error,
    })
}

/// The constraints of a motion answer's document (`{"constraints": [...], ...}`): the
/// driver and follower of a result of `query motion` or of the answer of assembling two
/// pins, or a constraint alone (a line constraint the query found).
pub fn constraints_of(document: &Value) -> Result<Vec<Constraint>> {
    let listed = document
        .get("constraints")
        .and_then(Value::as_array)
        .filter(|c| matches!(c.len(), 1 | 2))
        .ok_or_else(|| {
            Error::InvalidMechanism(
                "a motion answer has `constraints`, a list of one or two constraints".into(),
            )
        })?;
    let read = |i: usize| -> Result<Constraint> {
        let what = format!("constraints[{i}]");
        let doc: ConstraintDocument = serde_json::from_value(listed[i].clone()).map_err(|_| {
            invalid(
                &what,
                "not a point constraint (family, body_point, its curve) or a line \
                 constraint (family, body_line, its curve)",
            )
        })?;
        Ok(match doc {
            ConstraintDocument::Point(p) => Constraint::Point(point_constraint(&what, p)?),
            ConstraintDocument::Line(l) => Constraint::Line(line_constraint(&what, l)?),
        })
    };
    (0..listed.len()).map(read).collect()
}

/// The mechanism of the catalogue that `constraints` (driver first) make, verified on
/// `motion`, as the motion query assembles it; [`Error::InvalidMechanism`] when they make
/// none.
pub fn assembled_from(motion: &Motion, constraints: &[Constraint; 2]) -> Result<Assembly> {
    let found = match constraints {
        [Constraint::Point(a), Constraint::Point(b)] => assemble(motion, a, b),
        [Constraint::Point(p), Constraint::Line(l)]
        | [Constraint::Line(l), Constraint::Point(p)] => {
            assemble_inverted(motion, p, l).or_else(|| assemble_crank_conic(motion, p, l))
        }
        [Constraint::Line(a), Constraint::Line(b)] => assemble_conic_swivel(motion, a, b),
    };
    found.ok_or_else(|| {
        Error::InvalidMechanism(format!(
            "a {} and a {} constraint make no mechanism of the catalogue (or their pins coincide)",
            constraints[0].family(),
            constraints[1].family()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::circle_or_arc;
    use crate::identify::testing::crank_rocker;
    use crate::kinematics::geom::Point;

    #[test]
    fn an_answers_document_reads_back_as_its_mechanism() {
        let (_, motion) = crank_rocker();
        let a = circle_or_arc(&motion, Point::new(0.0, 0.0), Point::new(0.0, 0.0), 2.4);
        let b = circle_or_arc(&motion, Point::new(5.0, 0.0), Point::new(3.8, 0.0), 4.6);
        let found = assemble(&motion, &a, &b).unwrap();
        let document = serde_json::to_value(&found).unwrap();
        let [p, q]: [Constraint; 2] = constraints_of(&document).unwrap().try_into().unwrap();
        let read = assembled_from(&motion, &[p, q]).unwrap();
        assert_eq!(read, found);
    }

    #[test]
    fn a_document_without_two_valid_constraints_is_refused() {
        let (_, motion) = crank_rocker();
        let circle = serde_json::json!({
            "family": "circle", "body_point": [0.0, 0.0], "center": [0.0, 0.0],
            "radius": 2.4, "error": 0.0,
        });
        assert!(constraints_of(&serde_json::json!({ "constraints": [] })).is_err());
        assert_eq!(
            constraints_of(&serde_json::json!({ "constraints": [circle] }))
                .unwrap()
                .len(),
            1
        );
        let mut flat = circle.clone();
        flat["radius"] = serde_json::json!(0.0);
        let e = constraints_of(&serde_json::json!({ "constraints": [circle, flat] }));
        assert!(e.unwrap_err().to_string().contains("constraints[1]"));
        // Two pins at one body point make no mechanism.
        let same = constraints_of(&serde_json::json!({ "constraints": [circle, circle] }));
        let [p, q]: [Constraint; 2] = same.unwrap().try_into().unwrap();
        assert!(assembled_from(&motion, &[p, q]).is_err());
    }
}
