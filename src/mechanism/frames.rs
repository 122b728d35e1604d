//! Mechanisms moving, joint by joint, what a drawing animates without computing anything:
//! a path answer's placed mechanism along its curve ([`frames`]: evenly spaced inputs; a
//! four-bar runs through its circuit, both assembly branches where the input rocks, so the
//! transmission angle's range comes with it), and a motion answer's mechanism through its
//! task ([`motion_frames`]: every joint at each task pose it re-assembles at).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::identify::{FixedCurve, PointConstraint};
use crate::kinematics::geom::{Line, Point, Pose};
use crate::kinematics::linkage::{Branch, FourBar, FourBarPosition};
use crate::kinematics::motion::{angle_difference, Motion};
use crate::library::mechanism::Mechanism;
use crate::lines::identify::Generator;
use crate::lines::LineConstraint;
use crate::mechanism::assembly::{generator_pin, reassembled, Assembly, Constraint};

/// One position: the input and the joints' fixed-frame positions by name (`A0`, `A`, `B`,
/// `B0`, `P` for a four-bar; `O` and `P` for a crank or rocker; the blocks `A` (on the
/// ellipse's `a` axis) and `B` (on its `b` axis) and `P` for a trammel; `P` otherwise).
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
    /// 40°–140°); a six-bar's over both loops (at `B`, and at `D` between the dyad's links).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transmission_angle: Option<[f64; 2]>,
}

fn xy(p: Point) -> [f64; 2] {
    [p.x, p.y]
}

/// The angle between two links leaving one joint along `u` and `w`: a loop's
/// transmission angle at its output joint.
fn angle_between(u: nalgebra::Vector2<f64>, w: nalgebra::Vector2<f64>) -> f64 {
    (u.dot(&w) / (u.norm() * w.norm())).clamp(-1.0, 1.0).acos()
}

/// `range` widened to hold `mu`.
fn widen(range: &mut Option<[f64; 2]>, mu: f64) {
    let r = range.get_or_insert([mu, mu]);
    *r = [r[0].min(mu), r[1].max(mu)];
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
                    widen(&mut transmission, angle_between(at.a - at.b, b0 - at.b));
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
        Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
            let six_bar = mechanism.six_bar().ok_or_else(none)?;
            let c = six_bar.circuit(count.max(2)).ok_or_else(none)?;
            let [a0, b0] = six_bar.four_bar.ground;
            let e = match six_bar.kind {
                crate::kinematics::linkage::SixBarKind::StephensonIii => "C0",
                crate::kinematics::linkage::SixBarKind::WattI => "E",
            };
            c.input_angles
                .iter()
                .filter_map(|&phi| {
                    let at = six_bar.position(phi)?;
                    widen(&mut transmission, angle_between(at.a - at.b, b0 - at.b));
                    widen(&mut transmission, angle_between(at.c - at.d, at.e - at.d));
                    Some(Frame {
                        input: phi,
                        joints: BTreeMap::from([
                            ("A0", xy(a0)),
                            ("A", xy(at.a)),
                            ("B", xy(at.b)),
                            ("B0", xy(b0)),
                            ("C", xy(at.c)),
                            ("D", xy(at.d)),
                            (e, xy(at.e)),
                            ("P", xy(at.p)),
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
                    if let Mechanism::Trammel {
                        center,
                        semi_axes: [a, b],
                        angle,
                    } = mechanism
                    {
                        // The trammel's blocks: `A` on the `a` axis, `b` from the point,
                        // and `B` on the `b` axis, `a` from it.
                        let frame = Pose::new(center[0], center[1], *angle);
                        let local = frame.inverse().apply(*p);
                        let t = (local.y / b).atan2(local.x / a);
                        let along = Point::new((a - b) * t.cos(), 0.0);
                        let across = Point::new(0.0, -(a - b) * t.sin());
                        joints.insert("A", xy(frame.apply(along)));
                        joints.insert("B", xy(frame.apply(across)));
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

/// What a joint of a moving mechanism is, for drawing it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum JointKind {
    /// A revolute on the ground: a crank's, rocker's or dyad's fixed pivot.
    Pivot,
    /// A body pin: a point constraint's body point.
    Pin,
    /// A revolute between moving links: the geared 2R's elbow, a four-bar's `A`, `B` and
    /// coupler point `P`, a conic generator's crank pin.
    Hinge,
    /// A block at a moving pin, sliding along `direction` on its fixed line.
    Slider,
    /// A block pivoted on the ground at `at`, a line sliding through it along `direction`.
    Swivel,
    /// A body line along `direction`; `at` is the foot of the perpendicular on it from the
    /// body frame's origin.
    Line,
    /// The body frame's origin.
    Origin,
}

/// One joint at one pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Joint {
    /// Its name, the same at every pose (see [`motion_frames`]).
    pub name: String,
    /// What it is.
    pub kind: JointKind,
    /// Where it is, fixed frame.
    pub at: [f64; 2],
    /// A slider's, swivel's or body line's unit direction, fixed frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 2]>,
    /// The constraint (0: the driver, 1: the follower) it belongs to; none for the origin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraint: Option<usize>,
}

/// A link: the joints it joins, by name (a bar for two, a plate for more).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Link {
    /// Which part of the mechanism it is: `crank` (the driver's link from the ground),
    /// `rocker` (the follower's), `dyad` (the geared 2R's second link), `four-bar-crank`,
    /// `four-bar-rocker` and `four-bar-coupler` (the four-bar of a coupler-curve
    /// constraint), `generator` (a conic generator's crank), `guide` (a conic generator's
    /// guide, from its pin through the focus block) or `body`.
    pub part: &'static str,
    /// Its joints.
    pub joints: Vec<String>,
}

/// A motion answer's mechanism at one task pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionFrame {
    /// The body frame's pose `[x, y, θ]` as the mechanism puts it.
    pub pose: [f64; 3],
    /// Every joint.
    pub joints: Vec<Joint>,
}

/// A motion answer's mechanism moving through its task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionFrames {
    /// The mechanism type (DESIGN name).
    #[serde(rename = "type")]
    pub type_name: &'static str,
    /// Its links, the same at every pose.
    pub links: Vec<Link>,
    /// One per task pose: the mechanism there, `None` where it does not assemble.
    pub frames: Vec<Option<MotionFrame>>,
}

/// Samples of a coupler-curve constraint's four-bar circuit.
const COUPLER_SAMPLES: usize = 720;

/// Golden-section steps refining a coupler-curve constraint's input angle.
const GOLDEN_STEPS: usize = 80;

/// The four-bar of a coupler-curve constraint, put where its coupler point meets a pin.
struct CouplerDrive {
    linkage: FourBar,
    samples: Vec<(f64, Branch, Point)>,
}

impl CouplerDrive {
    fn of(mechanism: &Mechanism) -> Option<Self> {
        let Mechanism::FourBar {
            linkage, circuit, ..
        } = mechanism
        else {
            return None;
        };
        let c = linkage.circuit(*circuit, COUPLER_SAMPLES)?;
        let samples = (c.input_angles.iter().zip(&c.branches).zip(&c.points))
            .map(|((&phi, &branch), &p)| (phi, branch, p))
            .collect();
        Some(Self {
            linkage: *linkage,
            samples,
        })
    }

    /// The position of the circuit whose coupler point is nearest `pin`: the nearest sample,
    /// refined by golden section over the input between its neighbours on its branch.
    fn at(&self, pin: Point) -> Option<FourBarPosition> {
        let n = self.samples.len();
        let (i, _) = self
            .samples
            .iter()
            .enumerate()
            .map(|(i, s)| (i, (s.2 - pin).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let (phi, branch, _) = self.samples[i];
        let step = [(i + n - 1) % n, (i + 1) % n]
            .iter()
            .map(|&j| angle_difference(self.samples[j].0, phi).abs())
            .fold(0.0, f64::max);
        let gap = |x: f64| {
            self.linkage
                .position(x, branch)
                .map_or(f64::INFINITY, |p| (p.coupler_point - pin).norm())
        };
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (phi - step, phi + step);
        for _ in 0..GOLDEN_STEPS {
            let (x1, x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
            if gap(x1) <= gap(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let best = if gap(0.5 * (lo + hi)) <= gap(phi) {
            0.5 * (lo + hi)
        } else {
            phi
        };
        self.linkage.position(best, branch)
    }
}

fn unit(v: nalgebra::Vector2<f64>) -> Option<[f64; 2]> {
    let n = v.norm();
    (n > 0.0 && n.is_finite()).then(|| [v.x / n, v.y / n])
}

/// The joints of the mechanism at one body pose, added constraint by constraint.
struct Joints {
    joints: Vec<Joint>,
}

impl Joints {
    fn add(&mut self, name: String, kind: JointKind, at: Point, k: usize) -> &mut Joint {
        self.joints.push(Joint {
            name,
            kind,
            at: xy(at),
            direction: None,
            constraint: Some(k),
        });
        let last = self.joints.len() - 1;
        &mut self.joints[last]
    }

    fn point(
        &mut self,
        k: usize,
        c: &PointConstraint,
        pose: &Pose,
        coupler: Option<&CouplerDrive>,
    ) -> Option<()> {
        let n = k + 1;
        let pin = pose.apply(Point::new(c.body_point[0], c.body_point[1]));
        self.add(format!("P{n}"), JointKind::Pin, pin, k);
        match &c.fixed {
            FixedCurve::Circle { center, .. } | FixedCurve::Arc { center, .. } => {
                self.add(format!("O{n}"), JointKind::Pivot, pt(*center), k);
            }
            FixedCurve::Line { direction, .. } => {
                let d = unit(nalgebra::Vector2::new(direction[0], direction[1]))?;
                self.add(format!("S{n}"), JointKind::Slider, pin, k)
                    .direction = Some(d);
            }
            FixedCurve::Ellipse {
                center,
                semi_axes: [a, b],
                angle,
            } => {
                // The geared 2R dyad: links (a + b)/2 and (a − b)/2 turning at equal and
                // opposite rates put its tip at (a cos φ, b sin φ) in the ellipse's frame.
                let frame = Pose::new(center[0], center[1], *angle);
                let local = frame.inverse().apply(pin);
                let phi = (local.y / b).atan2(local.x / a);
                let r = 0.5 * (a + b);
                let elbow = frame.apply(Point::new(r * phi.cos(), r * phi.sin()));
                self.add(format!("O{n}"), JointKind::Pivot, pt(*center), k);
                self.add(format!("E{n}"), JointKind::Hinge, elbow, k);
            }
            FixedCurve::FourBar { .. } => {
                let at = coupler?.at(pin)?;
                let [a0, b0] = coupler?.linkage.ground;
                self.add("A0".into(), JointKind::Pivot, a0, k);
                self.add("B0".into(), JointKind::Pivot, b0, k);
                self.add("A".into(), JointKind::Hinge, at.a, k);
                self.add("B".into(), JointKind::Hinge, at.b, k);
                self.add("P".into(), JointKind::Hinge, at.coupler_point, k);
            }
        }
        Some(())
    }

    fn line(&mut self, k: usize, c: &LineConstraint, pose: &Pose) -> Option<()> {
        let n = k + 1;
        let body = c.line();
        let held: Line = body.transformed(pose);
        let foot = pose.apply(body.foot());
        let direction = unit(pose.apply_vector(body.direction()))?;
        self.add(format!("L{n}"), JointKind::Line, foot, k)
            .direction = Some(direction);
        match Generator::of(&c.fixed) {
            Generator::SwivelBlock { pivot } => {
                self.add(format!("W{n}"), JointKind::Swivel, pt(pivot), k)
                    .direction = Some(direction);
            }
            generator => {
                let at = generator_pin(&generator, &held)?;
                let focus = match generator {
                    Generator::ConicGenerator {
                        crank_pivot, focus, ..
                    } => {
                        self.add(format!("C{n}"), JointKind::Pivot, pt(crank_pivot), k);
                        self.add(format!("G{n}"), JointKind::Hinge, at, k);
                        (crank_pivot != focus).then_some(focus)
                    }
                    Generator::SlidingConicGenerator {
                        slider_direction,
                        focus,
                        ..
                    } => {
                        let d = unit(nalgebra::Vector2::new(
                            slider_direction[0],
                            slider_direction[1],
                        ))?;
                        self.add(format!("G{n}"), JointKind::Slider, at, k)
                            .direction = Some(d);
                        Some(focus)
                    }
                    Generator::SwivelBlock { .. } => None,
                };
                if let Some(f) = focus {
                    let d = unit(at - pt(f))?;
                    self.add(format!("F{n}"), JointKind::Swivel, pt(f), k)
                        .direction = Some(d);
                }
            }
        }
        Some(())
    }
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// The links of a constraint, by the joint names [`motion_frames`] gives.
fn constraint_links(k: usize, c: &Constraint, links: &mut Vec<Link>) {
    let n = k + 1;
    let link = |part: &'static str, names: &[String]| Link {
        part,
        joints: names.to_vec(),
    };
    let ground = if k == 0 { "crank" } else { "rocker" };
    match c {
        Constraint::Point(p) => match p.fixed {
            FixedCurve::Circle { .. } | FixedCurve::Arc { .. } => {
                links.push(link(ground, &[format!("O{n}"), format!("P{n}")]));
            }
            FixedCurve::Line { .. } => {}
            FixedCurve::Ellipse { .. } => {
                links.push(link(ground, &[format!("O{n}"), format!("E{n}")]));
                links.push(link("dyad", &[format!("E{n}"), format!("P{n}")]));
            }
            FixedCurve::FourBar { .. } => {
                let names = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
                links.push(link("four-bar-crank", &names(&["A0", "A"])));
                links.push(link("four-bar-rocker", &names(&["B0", "B"])));
                links.push(link("four-bar-coupler", &names(&["A", "B", "P"])));
            }
        },
        Constraint::Line(l) => match Generator::of(&l.fixed) {
            Generator::SwivelBlock { .. } => {}
            Generator::ConicGenerator {
                crank_pivot, focus, ..
            } => {
                links.push(link("generator", &[format!("C{n}"), format!("G{n}")]));
                if crank_pivot != focus {
                    links.push(link("guide", &[format!("G{n}"), format!("F{n}")]));
                }
            }
            Generator::SlidingConicGenerator { .. } => {
                links.push(link("guide", &[format!("G{n}"), format!("F{n}")]));
            }
        },
    }
}

/// `assembly`'s mechanism at every pose of `motion`: the body pose it re-assembles at (as
/// [`reassembled`] finds it) and every joint there, `None` where it does not assemble.
///
/// Joints are named by constraint `k` (1: the driver, 2: the follower): a point
/// constraint's body pin `Pk`; a circle's or arc's fixed pivot `Ok`; a line's slider block
/// `Sk` (at the pin, along the line); an ellipse's geared 2R dyad, fixed pivot `Ok` and
/// elbow `Ek`; a coupler curve's four-bar `A0`, `B0`, `A`, `B` and its coupler point `P`
/// (solved by the four-bar's own position analysis where its coupler point meets the pin).
/// A line constraint's body line `Lk`; a line through a fixed point's swivel block `Wk`;
/// a conic tangent's generator (Fig. 10.1): crank pivot `Ck`, pin `Gk` (a hinge on the
/// crank, or a slider block for a parabola's) and focus block `Fk`. The body frame's origin
/// is `origin`.
pub fn motion_frames(motion: &Motion, assembly: &Assembly) -> MotionFrames {
    placed(
        assembly.type_name,
        &assembly.constraints,
        reassembled(motion, assembly),
    )
}

/// One constraint's joints, named as by [`motion_frames`] (`k` = 1), with the body at each
/// task pose of `motion`: what a constraint alone (no mechanism) shows of the motion.
pub fn constraint_frames(motion: &Motion, constraint: &Constraint) -> MotionFrames {
    let poses = motion.poses().iter().map(|p| Some(*p)).collect();
    placed("constraint", std::slice::from_ref(constraint), poses)
}

/// The joints of `constraints` (driver first) with the body at `poses`.
fn placed(
    type_name: &'static str,
    constraints: &[Constraint],
    poses: Vec<Option<Pose>>,
) -> MotionFrames {
    let couplers: Vec<Option<CouplerDrive>> = constraints
        .iter()
        .map(|c| match c {
            Constraint::Point(PointConstraint {
                fixed: FixedCurve::FourBar { mechanism },
                ..
            }) => CouplerDrive::of(mechanism),
            _ => None,
        })
        .collect();
    let mut links = Vec::new();
    for (k, c) in constraints.iter().enumerate() {
        constraint_links(k, c, &mut links);
    }
    // The body plate: its pins, and its origin unless that is a pin.
    let pins: Vec<(String, Point)> = (constraints.iter().enumerate())
        .filter_map(|(k, c)| match c {
            Constraint::Point(p) => Some((format!("P{}", k + 1), pt(p.body_point))),
            Constraint::Line(_) => None,
        })
        .collect();
    let mut body: Vec<String> = pins.iter().map(|(name, _)| name.clone()).collect();
    let size = pins
        .iter()
        .map(|(_, p)| p.coords.norm())
        .fold(1.0, f64::max);
    if pins.iter().all(|(_, p)| p.coords.norm() > 1e-9 * size) {
        body.push("origin".into());
    }
    if body.len() >= 2 {
        links.push(Link {
            part: "body",
            joints: body,
        });
    }
    let frames = poses
        .into_iter()
        .map(|pose| {
            let pose = pose?;
            let mut joints = Joints { joints: Vec::new() };
            for (k, c) in constraints.iter().enumerate() {
                match c {
                    Constraint::Point(p) => joints.point(k, p, &pose, couplers[k].as_ref())?,
                    Constraint::Line(l) => joints.line(k, l, &pose)?,
                }
            }
            joints.joints.push(Joint {
                name: "origin".into(),
                kind: JointKind::Origin,
                at: [pose.x, pose.y],
                direction: None,
                constraint: None,
            });
            Some(MotionFrame {
                pose: [pose.x, pose.y, pose.theta],
                joints: joints.joints,
            })
        })
        .collect();
    MotionFrames {
        type_name,
        links,
        frames,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::identify::constraint_error;
    use crate::identify::testing::crank_rocker;
    use crate::kinematics::linkage::Grashof;
    use crate::lines::synthetic::crank_and_tangent;
    use crate::lines::TangentCurve;
    use crate::mechanism::assembly::{
        assemble, assemble_crank_conic, assemble_inverted, generator_pin,
    };

    fn constraint(motion: &Motion, body: [f64; 2], fixed: FixedCurve) -> PointConstraint {
        let family = match fixed {
            FixedCurve::Circle { .. } => "circle",
            FixedCurve::Arc { .. } => "arc",
            FixedCurve::Line { .. } => "line",
            FixedCurve::Ellipse { .. } => "ellipse",
            FixedCurve::FourBar { .. } => "four-bar",
        };
        let mut c = PointConstraint {
            family,
            body_point: body,
            fixed,
            error: 0.0,
            undetermined: false,
        };
        c.error = constraint_error(motion, &c);
        c
    }

    /// The trammel's motion: `A` on the x-axis, `B` on the y-axis, `|A B| = 2`, the body
    /// frame at `A` with x toward `B`.
    fn trammel_motion() -> Motion {
        let poses: Vec<Pose> = (0..80)
            .map(|i| {
                let t = std::f64::consts::TAU * (i as f64 + 0.3) / 80.0;
                let (a, b) = (
                    Point::new(2.0 * t.cos(), 0.0),
                    Point::new(0.0, 2.0 * t.sin()),
                );
                Pose::new(a.x, a.y, (b.y - a.y).atan2(b.x - a.x))
            })
            .collect();
        Motion::new(poses, true).unwrap()
    }

    /// Every frame assembled, the joints by name.
    fn every_frame(f: &MotionFrames, count: usize) -> Vec<BTreeMap<String, Joint>> {
        assert_eq!(f.frames.len(), count);
        f.frames
            .iter()
            .map(|fr| {
                let fr = fr.as_ref().expect("every pose assembles");
                let joints: BTreeMap<String, Joint> = fr
                    .joints
                    .iter()
                    .map(|j| (j.name.clone(), j.clone()))
                    .collect();
                let o = joints["origin"].at;
                assert_eq!(o, [fr.pose[0], fr.pose[1]]);
                // Every link's joints are drawn.
                for l in &f.links {
                    assert!(l.joints.iter().all(|n| joints.contains_key(n)), "{l:?}");
                }
                joints
            })
            .collect()
    }

    fn at(j: &BTreeMap<String, Joint>, name: &str) -> Point {
        pt(j[name].at)
    }

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol * (1.0 + b.abs()), "{a} against {b}");
    }

    /// The body pin `Pk` is the body point placed by the frame's pose.
    fn pins_on_the_body(f: &MotionFrames, joints: &[BTreeMap<String, Joint>], a: &Assembly) {
        for (fr, j) in f.frames.iter().flatten().zip(joints) {
            let pose = Pose::new(fr.pose[0], fr.pose[1], fr.pose[2]);
            for (k, c) in a.constraints.iter().enumerate() {
                if let Constraint::Point(p) = c {
                    let want = pose.apply(pt(p.body_point));
                    assert!((at(j, &format!("P{}", k + 1)) - want).norm() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn a_geared_2r_keeps_its_dyad_and_its_pin_on_the_ellipse_and_the_slider_on_its_line() {
        let motion = trammel_motion();
        let ellipse = constraint(
            &motion,
            [0.5, 0.0],
            FixedCurve::Ellipse {
                center: [0.0, 0.0],
                semi_axes: [1.5, 0.5],
                angle: 0.0,
            },
        );
        let slider = constraint(
            &motion,
            [0.0, 0.0],
            FixedCurve::Line {
                point: [0.0, 0.0],
                direction: [1.0, 0.0],
            },
        );
        let a = assemble(&motion, &slider, &ellipse).unwrap();
        assert_eq!(a.type_name, "geared-2r");
        let f = motion_frames(&motion, &a);
        let joints = every_frame(&f, 80);
        pins_on_the_body(&f, &joints, &a);
        for j in &joints {
            let (o, e, p) = (at(j, "O1"), at(j, "E1"), at(j, "P1"));
            close((e - o).norm(), 1.0, 1e-12);
            close((p - e).norm(), 0.5, 1e-12);
            close((p.x / 1.5).powi(2) + (p.y / 0.5).powi(2), 1.0, 1e-12);
            // The slider block rides the x-axis with the follower's pin.
            let s = &j["S2"];
            assert_eq!(s.kind, JointKind::Slider);
            assert!(s.at[1].abs() < 1e-12 && s.at == j["P2"].at);
            assert_eq!(s.direction, Some([1.0, 0.0]));
        }
        let parts: Vec<&str> = f.links.iter().map(|l| l.part).collect();
        assert_eq!(parts, ["crank", "dyad", "body"]);
    }

    #[test]
    fn a_trammels_blocks_stay_on_their_lines_at_the_coupler_length() {
        let motion = trammel_motion();
        let line = |body, direction| {
            constraint(
                &motion,
                body,
                FixedCurve::Line {
                    point: [0.0, 0.0],
                    direction,
                },
            )
        };
        let a = assemble(
            &motion,
            &line([0.0, 0.0], [1.0, 0.0]),
            &line([2.0, 0.0], [0.0, 1.0]),
        )
        .unwrap();
        assert_eq!(a.type_name, "elliptical-trammel");
        let f = motion_frames(&motion, &a);
        let joints = every_frame(&f, 80);
        pins_on_the_body(&f, &joints, &a);
        for j in &joints {
            let (s1, s2) = (at(j, "S1"), at(j, "S2"));
            assert!(s1.y.abs() < 1e-12 && s2.x.abs() < 1e-12, "{s1} {s2}");
            close((s2 - s1).norm(), 2.0, 1e-12);
        }
    }

    #[test]
    fn a_four_bars_pins_keep_their_distances_from_the_pivots() {
        let (_, motion) = crank_rocker();
        let n = motion.poses().len();
        let circle =
            |body, center, radius| constraint(&motion, body, FixedCurve::Circle { center, radius });
        let a = assemble(
            &motion,
            &circle([0.0, 0.0], [0.0, 0.0], 2.4),
            &circle([5.0, 0.0], [3.8, 0.0], 4.6),
        )
        .unwrap();
        assert_eq!(a.type_name, "four-bar");
        let f = motion_frames(&motion, &a);
        let joints = every_frame(&f, n);
        pins_on_the_body(&f, &joints, &a);
        for (j, task) in joints.iter().zip(motion.poses()) {
            close((at(j, "P1") - at(j, "O1")).norm(), 2.4, 1e-9);
            close((at(j, "P2") - at(j, "O2")).norm(), 4.6, 1e-9);
            close((at(j, "P2") - at(j, "P1")).norm(), 5.0, 1e-9);
            // The body frame follows the task.
            assert!((at(j, "origin") - Point::new(task.x, task.y)).norm() < 1e-9);
        }
        let parts: Vec<&str> = f.links.iter().map(|l| l.part).collect();
        // The body frame's origin is the crank pin.
        assert_eq!(parts, ["crank", "rocker", "body"]);
        assert_eq!(f.links[2].joints, ["P1", "P2"]);
    }

    #[test]
    fn a_six_bars_four_bar_closes_its_loop_with_its_coupler_point_at_the_pin() {
        let (linkage, motion) = crank_rocker();
        let n = motion.poses().len();
        // The body point (2, 1) traces the coupler curve of the same four-bar with that
        // coupler point (the minus branch: circuit 1); B stays on the rocker's circle.
        let traced = FourBar {
            coupler_point: [2.0, 1.0],
            ..linkage
        };
        let four_bar = Mechanism::FourBar {
            grashof: traced.grashof(),
            linkage: traced,
            circuit: 1,
        };
        assert_eq!(traced.grashof(), Grashof::CrankRocker);
        let coupler = constraint(
            &motion,
            [2.0, 1.0],
            FixedCurve::FourBar {
                mechanism: four_bar,
            },
        );
        assert!(coupler.error < 1e-6, "{}", coupler.error);
        let rocker = constraint(
            &motion,
            [5.0, 0.0],
            FixedCurve::Circle {
                center: [3.8, 0.0],
                radius: 4.6,
            },
        );
        let a = assemble(&motion, &rocker, &coupler).unwrap();
        assert_eq!(a.type_name, "six-bar");
        let f = motion_frames(&motion, &a);
        let joints = every_frame(&f, n);
        pins_on_the_body(&f, &joints, &a);
        for j in &joints {
            let (a0, b0, ja, jb, p) =
                (at(j, "A0"), at(j, "B0"), at(j, "A"), at(j, "B"), at(j, "P"));
            assert_eq!((a0, b0), (traced.ground[0], traced.ground[1]));
            close((ja - a0).norm(), 2.4, 1e-9);
            close((jb - ja).norm(), 5.0, 1e-9);
            close((jb - b0).norm(), 4.6, 1e-9);
            let e = (jb - ja) / 5.0;
            let want = ja + e * 2.0 + nalgebra::Vector2::new(-e.y, e.x) * 1.0;
            assert!((p - want).norm() < 1e-9);
            // The coupler point carries the body's pin.
            assert!(
                (p - at(j, "P1")).norm() < 1e-3,
                "{}",
                (p - at(j, "P1")).norm()
            );
            close((at(j, "P2") - at(j, "O2")).norm(), 4.6, 1e-9);
        }
        let parts: Vec<&str> = f.links.iter().map(|l| l.part).collect();
        assert_eq!(
            parts,
            [
                "four-bar-crank",
                "four-bar-rocker",
                "four-bar-coupler",
                "rocker",
                "body"
            ]
        );
    }

    #[test]
    fn a_body_line_passes_through_its_swivel_or_its_generators_pin() {
        let on_line = |j: &BTreeMap<String, Joint>, line: &str, q: Point| {
            let l = &j[line];
            let d = l.direction.unwrap();
            let v = q - pt(l.at);
            (v.x * d[1] - v.y * d[0]).abs()
        };
        // An inverted slider-crank: crank 1 about the origin, the line through (2.5, −0.5).
        let (line, pivot) = (
            Line::new(2.0, 0.5),
            TangentCurve::Point { point: [2.5, -0.5] },
        );
        let motion =
            crank_and_tangent(Point::origin(), 1.0, Point::origin(), line, &pivot, 1.0, 72)
                .unwrap();
        let crank = |center| {
            constraint(
                &motion,
                [0.0, 0.0],
                FixedCurve::Circle {
                    center,
                    radius: 1.0,
                },
            )
        };
        let guide = LineConstraint::new(&motion, line, pivot);
        let a = assemble_inverted(&motion, &crank([0.0, 0.0]), &guide).unwrap();
        let f = motion_frames(&motion, &a);
        for j in every_frame(&f, 72) {
            close((at(&j, "P1") - at(&j, "O1")).norm(), 1.0, 1e-9);
            assert!(on_line(&j, "L2", at(&j, "W2")) < 1e-9);
            assert_eq!(j["W2"].at, [2.5, -0.5]);
            // The foot is the origin's: the line's direction is perpendicular to it.
            let (foot, d) = (at(&j, "L2") - at(&j, "origin"), j["L2"].direction.unwrap());
            assert!((foot.x * d[0] + foot.y * d[1]).abs() < 1e-9);
        }
        // A crank-conic generator: the line tangent to an ellipse, held by a crank about
        // its centre whose pin's guide slides through a focus block.
        let (line, ellipse) = (
            Line::new(1.2, 0.3),
            TangentCurve::Ellipse {
                center: [3.0, 0.5],
                semi_axes: [1.2, 0.5],
                angle: 0.4,
            },
        );
        let motion = crank_and_tangent(
            Point::new(0.5, -0.5),
            1.0,
            Point::origin(),
            line,
            &ellipse,
            1.0,
            80,
        )
        .unwrap();
        let tangent = LineConstraint::new(&motion, line, ellipse);
        let p = constraint(
            &motion,
            [0.0, 0.0],
            FixedCurve::Circle {
                center: [0.5, -0.5],
                radius: 1.0,
            },
        );
        let a = assemble_crank_conic(&motion, &p, &tangent).unwrap();
        let f = motion_frames(&motion, &a);
        let generator = Generator::of(&ellipse);
        for (j, fr) in every_frame(&f, 80).iter().zip(f.frames.iter().flatten()) {
            let (c, g, focus) = (at(j, "C2"), at(j, "G2"), at(j, "F2"));
            close((g - c).norm(), 1.2, 1e-9);
            assert!(on_line(j, "L2", g) < 1e-6, "{}", on_line(j, "L2", g));
            // The guide through the focus block is perpendicular to the body line.
            let (d, u) = (j["L2"].direction.unwrap(), j["F2"].direction.unwrap());
            assert!((d[0] * u[0] + d[1] * u[1]).abs() < 1e-6);
            assert!((g - focus).norm() > 0.0);
            let pose = Pose::new(fr.pose[0], fr.pose[1], fr.pose[2]);
            let held = line.transformed(&pose);
            assert_eq!(generator_pin(&generator, &held), Some(g));
        }
    }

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
    fn a_trammels_blocks_ride_the_axes_at_the_semi_axes_from_its_point() {
        let m = Mechanism::Trammel {
            center: [1.0, -2.0],
            semi_axes: [3.0, 1.0],
            angle: 0.7,
        };
        let f = frames(&m, 40).unwrap();
        let frame = Pose::new(1.0, -2.0, 0.7).inverse();
        for fr in &f.frames {
            let j = |name: &str| pt(fr.joints[name]);
            let (a, b) = (frame.apply(j("A")), frame.apply(j("B")));
            assert!(a.y.abs() < 1e-12 && b.x.abs() < 1e-12, "{a} {b}");
            assert!(((j("P") - j("A")).norm() - 1.0).abs() < 1e-12);
            assert!(((j("P") - j("B")).norm() - 3.0).abs() < 1e-12);
        }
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
