//! A placed mechanism moving along its curve: the positions of its joints at evenly spaced
//! inputs, what a drawing animates. A four-bar runs through its circuit (both assembly
//! branches where the input rocks), so the transmission angle's range comes with it.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::library::mechanism::Mechanism;

/// One position: the input and the joints' fixed-frame positions by name (`A0`, `A`, `B`,
/// `B0`, `P` for a four-bar; `O` and `P` for a crank or rocker; `P` otherwise).
#[derive(Clone, Debug, Serialize)]
pub struct Frame {
    /// The input: a four-bar's crank angle `φ` relative to the ground line, radians; for
    /// the other mechanisms the curve parameter in `[0, 1]`.
    pub input: f64,
    /// Joint positions.
    pub joints: BTreeMap<&'static str, [f64; 2]>,
}

/// A mechanism's motion along its curve.
#[derive(Clone, Debug, Serialize)]
pub struct Frames {
    /// The mechanism type (DESIGN name).
    #[serde(rename = "type")]
    pub type_name: &'static str,
    /// The positions, in order along the curve.
    pub frames: Vec<Frame>,
    /// The traced curve.
    pub curve: Vec<[f64; 2]>,
    /// Whether the curve closes.
    pub closed: bool,
    /// A four-bar's transmission angle range `[min, max]` over the frames, radians: the
    /// angle between coupler and rocker at `B` (best near π/2; a designer's usual bound is
    /// 40°–140°).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transmission_angle: Option<[f64; 2]>,
}

fn xy(p: Point) -> [f64; 2] {
    [p.x, p.y]
}

/// `mechanism` at `count` inputs along its curve.
pub fn frames(mechanism: &Mechanism, count: usize) -> Result<Frames> {
    let none = || Error::InvalidMechanism(format!("this {} does not move", mechanism.type_name()));
    let (curve, closed) = mechanism.curve(count.max(2)).ok_or_else(none)?;
    let mut transmission: Option<[f64; 2]> = None;
    let frames: Vec<Frame> = match mechanism {
        Mechanism::FourBar {
            linkage, circuit, ..
        } => {
            let c = linkage.circuit(*circuit, count).ok_or_else(none)?;
            let [a0, b0] = linkage.ground;
            c.input_angles
                .iter()
                .zip(&c.branches)
                .filter_map(|(&phi, &branch)| {
                    let at = linkage.position(phi, branch)?;
                    let (ba, bb0) = (at.a - at.b, b0 - at.b);
                    let mu = (ba.dot(&bb0) / (ba.norm() * bb0.norm()))
                        .clamp(-1.0, 1.0)
                        .acos();
                    let range = transmission.get_or_insert([mu, mu]);
                    *range = [range[0].min(mu), range[1].max(mu)];
                    Some(Frame {
                        input: phi,
                        joints: BTreeMap::from([
                            ("A0", xy(a0)),
                            ("A", xy(at.a)),
                            ("B", xy(at.b)),
                            ("B0", xy(b0)),
                            ("P", xy(at.coupler_point)),
                        ]),
                    })
                })
                .collect()
        }
        _ => {
            let centre = match mechanism {
                Mechanism::Crank { center, .. } | Mechanism::Rocker { center, .. } => Some(*center),
                _ => None,
            };
            let n = curve.len();
            curve
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let mut joints = BTreeMap::from([("P", xy(*p))]);
                    if let Some(o) = centre {
                        joints.insert("O", o);
                    }
                    let t = if closed {
                        i as f64 / n as f64
                    } else {
                        i as f64 / (n - 1).max(1) as f64
                    };
                    Frame { input: t, joints }
                })
                .collect()
        }
    };
    if frames.is_empty() {
        return Err(none());
    }
    Ok(Frames {
        type_name: mechanism.type_name(),
        frames,
        curve: curve.into_iter().map(xy).collect(),
        closed,
        transmission_angle: transmission,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::FourBar;

    #[test]
    fn a_four_bars_coupler_point_stays_on_its_curve_and_its_links_keep_their_lengths() {
        let linkage =
            FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap();
        let m = Mechanism::FourBar {
            grashof: linkage.grashof(),
            linkage,
            circuit: 0,
        };
        let f = frames(&m, 90).unwrap();
        assert_eq!(f.frames.len(), 90);
        let p = |j: &[f64; 2]| Point::new(j[0], j[1]);
        for fr in &f.frames {
            let j = |name: &str| p(&fr.joints[name]);
            assert!(((j("A") - j("A0")).norm() - 6.0).abs() < 1e-9);
            assert!(((j("B") - j("A")).norm() - 8.0).abs() < 1e-9);
            assert!(((j("B") - j("B0")).norm() - 10.0).abs() < 1e-9);
            let on_curve = f
                .curve
                .iter()
                .map(|c| (p(c) - j("P")).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(on_curve < 0.5, "{on_curve}");
        }
        let [lo, hi] = f.transmission_angle.unwrap();
        assert!(0.0 < lo && lo <= hi && hi < std::f64::consts::PI);
    }

    #[test]
    fn a_crank_turns_about_its_centre() {
        let m = Mechanism::Crank {
            center: [1.0, 2.0],
            radius: 3.0,
        };
        let f = frames(&m, 16).unwrap();
        assert!(f.transmission_angle.is_none() && f.closed);
        for fr in &f.frames {
            let (o, q) = (fr.joints["O"], fr.joints["P"]);
            assert!(((q[0] - o[0]).hypot(q[1] - o[1]) - 3.0).abs() < 1e-12);
        }
    }
}
