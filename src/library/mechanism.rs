//! Placed mechanisms: what a path query answers with, in the task's coordinates and real
//! units (DESIGN JSON contract), each able to trace its own curve.

use std::f64::consts::TAU;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kinematics::geom::{from_complex, to_complex, Equiform, Point};
use crate::kinematics::linkage::{Branch, FourBar, Grashof, Side, SixBar, SixBarKind};
use crate::library::family::FamilyKind;

/// A conic arc realized by a conic generator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "conic", rename_all = "kebab-case")]
pub enum Conic {
    /// `y = x^2` in the conic frame, `x` over `range`.
    Parabola {
        /// Parameter range of the arc.
        range: [f64; 2],
    },
    /// `(cosh t, beta sinh t)` in the conic frame, `t` over `range`.
    Hyperbola {
        /// Asymptote slope `b / a`.
        beta: f64,
        /// Parameter range of the arc.
        range: [f64; 2],
    },
}

/// A placed mechanism (DESIGN mechanism names).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Mechanism {
    /// A four-bar whose coupler point traces the path on one circuit.
    FourBar {
        /// The linkage.
        #[serde(flatten)]
        linkage: FourBar,
        /// Its Grashof class (read back as given, then recomputed by
        /// [`Mechanism::validated`]).
        #[serde(deserialize_with = "any_grashof")]
        grashof: Grashof,
        /// Which circuit: index into [`FourBar::circuits`] (full rotation: the `plus`, then
        /// the `minus` assembly branch; rocking input: the interval of positive input
        /// angles first).
        circuit: usize,
    },
    /// A Stephenson III six-bar: a dyad from the four-bar's coupler point to a third fixed
    /// pivot, the point traced on the dyad's link, its crank turning fully.
    StephensonIii {
        /// Its dimensions.
        #[serde(flatten)]
        six_bar: SixBarDimensions,
    },
    /// A Watt I six-bar: a dyad joining the four-bar's coupler point and a point of its
    /// rocker, the point traced on the dyad's link, its crank turning fully.
    WattI {
        /// Its dimensions.
        #[serde(flatten)]
        six_bar: SixBarDimensions,
    },
    /// A revolute crank: the point turns on a circle.
    Crank {
        /// Fixed pivot.
        center: [f64; 2],
        /// Crank length.
        radius: f64,
    },
    /// A rocker: the point swings on an arc.
    Rocker {
        /// Fixed pivot.
        center: [f64; 2],
        /// Rocker length.
        radius: f64,
        /// The arc's angular range, radians.
        angles: [f64; 2],
    },
    /// A slider: the point moves on a line segment.
    Slider {
        /// A point of the line (the middle of the stroke).
        point: [f64; 2],
        /// Unit direction of the line.
        direction: [f64; 2],
        /// The stroke as signed distances from `point` along `direction`.
        extent: [f64; 2],
    },
    /// An elliptical trammel (or geared 2R): the point traces an ellipse.
    Trammel {
        /// Centre of the ellipse.
        center: [f64; 2],
        /// Semi-axes `[a, b]`, `a >= b`.
        semi_axes: [f64; 2],
        /// Direction of the `a` axis, radians.
        angle: f64,
    },
    /// A conic generator: the point traces a parabola or hyperbola arc.
    ConicGenerator {
        /// The conic and its arc.
        #[serde(flatten)]
        conic: Conic,
        /// Origin of the conic frame (the parabola's vertex; the hyperbola's centre).
        origin: [f64; 2],
        /// Direction of the conic frame's x-axis, radians.
        angle: f64,
        /// Scale of the conic frame.
        scale: f64,
    },
}

/// A six-bar's dimensions in an answer: the [`SixBar`]'s fields but its kind, which the
/// answer's `type` names.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SixBarDimensions {
    /// The base four-bar `A0 A B B0`, its coupler point the dyad's joint `C`.
    pub four_bar: FourBar,
    /// The base four-bar's assembly branch.
    pub branch: Branch,
    /// `E`: the third fixed pivot `C0` (Stephenson III) or the rocker point in the rocker's
    /// frame (Watt I: origin `B0`, x-axis toward `B`).
    pub anchor: [f64; 2],
    /// `|C D|`.
    pub link_c: f64,
    /// `|E D|`.
    pub link_e: f64,
    /// Where `D` lies relative to `C → E`.
    pub side: Side,
    /// The traced point in the frame of link `C D` (origin `C`, x-axis toward `D`).
    pub point: [f64; 2],
}

impl SixBarDimensions {
    /// The six-bar of `kind` with these dimensions.
    pub fn six_bar(&self, kind: SixBarKind) -> SixBar {
        SixBar {
            kind,
            four_bar: self.four_bar,
            branch: self.branch,
            anchor: self.anchor,
            link_c: self.link_c,
            link_e: self.link_e,
            side: self.side,
            point: self.point,
        }
    }

    /// A six-bar's dimensions.
    pub fn of(six_bar: &SixBar) -> SixBarDimensions {
        SixBarDimensions {
            four_bar: six_bar.four_bar,
            branch: six_bar.branch,
            anchor: six_bar.anchor,
            link_c: six_bar.link_c,
            link_e: six_bar.link_e,
            side: six_bar.side,
            point: six_bar.point,
        }
    }
}

/// A Grashof class as read: the name is not trusted; [`Mechanism::validated`] recomputes it.
fn any_grashof<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Grashof, D::Error> {
    String::deserialize(d).map(|_| Grashof::ChangePoint)
}

fn xy(p: Point) -> [f64; 2] {
    [p.x, p.y]
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// A circuit traced at `samples` input angles, with the steps that come out longer than the
/// mean subdivided at intermediate input angles: the coupler point can move many times
/// faster on one part of a circuit than on another, and a polyline is only as good as its
/// longest chord.
fn dense_circuit(linkage: &FourBar, circuit: usize, samples: usize) -> Option<Vec<Point>> {
    let c = linkage.circuit(circuit, samples)?;
    let n = c.points.len();
    let step = |i: usize| (c.points[(i + 1) % n] - c.points[i]).norm();
    let mean = (0..n).map(step).sum::<f64>() / n as f64;
    let mut out = Vec::with_capacity(n + n / 4);
    for i in 0..n {
        out.push(c.points[i]);
        let j = (i + 1) % n;
        let pieces = ((step(i) / mean).ceil() as usize).min(64);
        if pieces < 2 || c.branches[i] != c.branches[j] {
            continue;
        }
        let (a, mut b) = (c.input_angles[i], c.input_angles[j]);
        if j == 0 && c.full_rotation {
            b += TAU;
        }
        for k in 1..pieces {
            let phi = a + (b - a) * k as f64 / pieces as f64;
            if let Some(p) = linkage.position(phi, c.branches[i]) {
                out.push(p.coupler_point);
            }
        }
    }
    Some(out)
}

/// A six-bar's circuit traced at `samples` input angles, the steps longer than the mean
/// subdivided at intermediate input angles (as [`dense_circuit`] a four-bar's).
fn dense_six_bar_circuit(six_bar: &SixBar, samples: usize) -> Option<Vec<Point>> {
    let c = six_bar.circuit(samples)?;
    let n = c.points.len();
    let step = |i: usize| (c.points[(i + 1) % n] - c.points[i]).norm();
    let mean = (0..n).map(step).sum::<f64>() / n as f64;
    let mut out = Vec::with_capacity(n + n / 4);
    for i in 0..n {
        out.push(c.points[i]);
        let pieces = ((step(i) / mean).ceil() as usize).min(64);
        let a = c.input_angles[i];
        let b = a + TAU / n as f64;
        for k in 1..pieces.max(1) {
            let phi = a + (b - a) * k as f64 / pieces as f64;
            out.push(six_bar.position(phi)?.p);
        }
    }
    Some(out)
}

/// How finely a mechanism's curve is traced when measuring a fit.
pub const FIT_SAMPLES: usize = 2048;

impl Mechanism {
    /// The mechanism checked as a document read from outside must be: every number finite,
    /// every length positive, a slider's direction a unit vector, and a four-bar's Grashof
    /// class recomputed from its links. The one check of a mechanism from outside: the
    /// server's routes and the DXF drawing go through it. The error names the number at
    /// fault.
    pub fn validated(self) -> Result<Mechanism> {
        self.check()?;
        let kind = self.six_bar_kind();
        Ok(match self {
            Mechanism::FourBar {
                linkage, circuit, ..
            } => {
                let l = FourBar::new(
                    linkage.ground,
                    linkage.crank,
                    linkage.coupler,
                    linkage.rocker,
                    linkage.coupler_point,
                )?;
                Mechanism::FourBar {
                    grashof: l.grashof(),
                    linkage: l,
                    circuit,
                }
            }
            Mechanism::StephensonIii { six_bar } | Mechanism::WattI { six_bar } => {
                let kind = kind.unwrap_or(SixBarKind::StephensonIii);
                let f = six_bar.four_bar;
                let four_bar =
                    FourBar::new(f.ground, f.crank, f.coupler, f.rocker, f.coupler_point)?;
                let six_bar = SixBar {
                    four_bar,
                    ..six_bar.six_bar(kind)
                };
                if six_bar.circuit(FIT_SAMPLES).is_none() {
                    return Err(Error::InvalidMechanism(format!(
                        "the {} does not assemble at every crank angle on its branch {:?} \
                         and side {:?}: its crank must turn fully with both loops closed",
                        kind.name(),
                        six_bar.branch,
                        six_bar.side
                    )));
                }
                Mechanism::of_six_bar(&six_bar)
            }
            Mechanism::Slider {
                point,
                direction,
                extent,
            } => {
                let d = pt(direction).coords.normalize();
                Mechanism::Slider {
                    point,
                    direction: [d.x, d.y],
                    extent,
                }
            }
            other => other,
        })
    }

    /// Errors unless every number is finite and every length positive (a slider's direction
    /// counting as a length), naming the number at fault.
    fn check(&self) -> Result<()> {
        let finite = |name: &str, values: &[f64]| {
            if values.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(Error::InvalidMechanism(format!(
                    "{name} {values:?} must be finite"
                )))
            }
        };
        let positive = |name: &str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidMechanism(format!(
                    "{name} {value} must be positive and finite"
                )))
            }
        };
        match self {
            Mechanism::FourBar { linkage, .. } => linkage.validate(),
            Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
                self.six_bar().map_or(Ok(()), |s| s.validate())
            }
            Mechanism::Crank { center, radius } => {
                finite("centre", center)?;
                positive("radius", *radius)
            }
            Mechanism::Rocker {
                center,
                radius,
                angles,
            } => {
                finite("centre", center)?;
                finite("angles", angles)?;
                positive("radius", *radius)
            }
            Mechanism::Slider {
                point,
                direction,
                extent,
            } => {
                finite("point", point)?;
                finite("extent", extent)?;
                positive("direction length", direction[0].hypot(direction[1]))
            }
            Mechanism::Trammel {
                center,
                semi_axes,
                angle,
            } => {
                finite("centre", center)?;
                finite("angle", &[*angle])?;
                positive("semi-axis a", semi_axes[0])?;
                positive("semi-axis b", semi_axes[1])
            }
            Mechanism::ConicGenerator {
                conic,
                origin,
                angle,
                scale,
            } => {
                finite("origin", origin)?;
                finite("angle", &[*angle])?;
                positive("scale", *scale)?;
                match *conic {
                    Conic::Parabola { range } => finite("range", &range),
                    Conic::Hyperbola { beta, range } => {
                        finite("range", &range)?;
                        positive("asymptote slope beta", beta)
                    }
                }
            }
        }
    }

    /// The DESIGN `type` name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Mechanism::FourBar { .. } => "four-bar",
            Mechanism::StephensonIii { .. } => "stephenson-iii",
            Mechanism::WattI { .. } => "watt-i",
            Mechanism::Crank { .. } => "crank",
            Mechanism::Rocker { .. } => "rocker",
            Mechanism::Slider { .. } => "slider",
            Mechanism::Trammel { .. } => "trammel",
            Mechanism::ConicGenerator { .. } => "conic-generator",
        }
    }

    /// The type name of the mechanisms [`Mechanism::place`] makes of `family`'s entries.
    pub fn type_of(family: FamilyKind) -> &'static str {
        match family {
            FamilyKind::Circle => "crank",
            FamilyKind::Arc => "rocker",
            FamilyKind::Line => "slider",
            FamilyKind::Ellipse => "trammel",
            FamilyKind::Parabola | FamilyKind::Hyperbola => "conic-generator",
            FamilyKind::FourBar | FamilyKind::FourBarPortion => "four-bar",
            FamilyKind::StephensonIii => "stephenson-iii",
            FamilyKind::WattI => "watt-i",
        }
    }

    /// How many parts it takes: simpler mechanisms win ties.
    pub fn complexity(&self) -> usize {
        match self {
            Mechanism::Crank { .. } | Mechanism::Rocker { .. } | Mechanism::Slider { .. } => 0,
            Mechanism::Trammel { .. } => 1,
            Mechanism::ConicGenerator { .. } => 2,
            Mechanism::FourBar { .. } => 3,
            Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => 5,
        }
    }

    /// A six-bar as the mechanism of its kind.
    pub fn of_six_bar(six_bar: &SixBar) -> Mechanism {
        let dimensions = SixBarDimensions::of(six_bar);
        match six_bar.kind {
            SixBarKind::StephensonIii => Mechanism::StephensonIii {
                six_bar: dimensions,
            },
            SixBarKind::WattI => Mechanism::WattI {
                six_bar: dimensions,
            },
        }
    }

    /// Which six-bar it is; `None` for the other types.
    pub fn six_bar_kind(&self) -> Option<SixBarKind> {
        match self {
            Mechanism::StephensonIii { .. } => Some(SixBarKind::StephensonIii),
            Mechanism::WattI { .. } => Some(SixBarKind::WattI),
            _ => None,
        }
    }

    /// The six-bar of a six-bar mechanism; `None` for the other types.
    pub fn six_bar(&self) -> Option<SixBar> {
        match self {
            Mechanism::StephensonIii { six_bar } | Mechanism::WattI { six_bar } => {
                Some(six_bar.six_bar(self.six_bar_kind()?))
            }
            _ => None,
        }
    }

    /// A library entry's mechanism placed by `transform` (canonical curve to task).
    pub fn place(family: FamilyKind, params: &[f64], transform: &Equiform) -> Result<Mechanism> {
        let s = transform.scale_rotation();
        let c = transform.translation();
        let (k, angle) = (s.norm(), s.arg());
        let center = [c.re, c.im];
        Ok(match family {
            FamilyKind::Circle => Mechanism::Crank { center, radius: k },
            FamilyKind::Arc => Mechanism::Rocker {
                center,
                radius: k,
                angles: [angle, angle + params[0]],
            },
            FamilyKind::Line => Mechanism::Slider {
                point: center,
                direction: [angle.cos(), angle.sin()],
                extent: [-k, k],
            },
            FamilyKind::Ellipse => Mechanism::Trammel {
                center,
                semi_axes: [k, k * params[0]],
                angle,
            },
            FamilyKind::Parabola => Mechanism::ConicGenerator {
                conic: Conic::Parabola {
                    range: [params[0] - params[1], params[0] + params[1]],
                },
                origin: center,
                angle,
                scale: k,
            },
            FamilyKind::Hyperbola => Mechanism::ConicGenerator {
                conic: Conic::Hyperbola {
                    beta: params[0],
                    range: [params[1] - params[2], params[1] + params[2]],
                },
                origin: center,
                angle,
                scale: k,
            },
            FamilyKind::FourBar | FamilyKind::FourBarPortion => {
                let linkage =
                    crate::library::family::four_bar_linkage(params)?.transformed(s, c)?;
                Mechanism::FourBar {
                    grashof: linkage.grashof(),
                    linkage,
                    circuit: params[5] as usize,
                }
            }
            FamilyKind::StephensonIii | FamilyKind::WattI => {
                let kind = family.six_bar().ok_or_else(|| {
                    Error::InvalidOption(format!("{} is not a six-bar family", family.name()))
                })?;
                let six_bar =
                    crate::library::family::six_bar_of(kind, params)?.transformed(s, c)?;
                Mechanism::of_six_bar(&six_bar)
            }
        })
    }

    /// The curve the mechanism's point traces, with about `samples` points, and whether it
    /// is closed. A four-bar traces its circuit; `None` if it no longer assembles there.
    pub fn curve(&self, samples: usize) -> Option<(Vec<Point>, bool)> {
        let ring = |n: usize, f: &dyn Fn(f64) -> Point| {
            (0..n).map(|i| f(i as f64 / n as f64)).collect::<Vec<_>>()
        };
        let span = |n: usize, f: &dyn Fn(f64) -> Point| {
            (0..n)
                .map(|i| f(i as f64 / (n - 1) as f64))
                .collect::<Vec<_>>()
        };
        Some(match self {
            Mechanism::FourBar {
                linkage, circuit, ..
            } => (linkage.circuit(*circuit, samples)?.points, true),
            Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
                (self.six_bar()?.circuit(samples)?.points, true)
            }
            Mechanism::Crank { center, radius } => (
                ring(samples, &|t| {
                    pt(*center) + nalgebra::Vector2::new((TAU * t).cos(), (TAU * t).sin()) * *radius
                }),
                true,
            ),
            Mechanism::Rocker {
                center,
                radius,
                angles,
            } => (
                span(samples, &|t| {
                    let a = angles[0] + (angles[1] - angles[0]) * t;
                    pt(*center) + nalgebra::Vector2::new(a.cos(), a.sin()) * *radius
                }),
                false,
            ),
            Mechanism::Slider {
                point,
                direction,
                extent,
            } => (
                span(samples.min(3), &|t| {
                    let d = extent[0] + (extent[1] - extent[0]) * t;
                    Point::new(point[0] + d * direction[0], point[1] + d * direction[1])
                }),
                false,
            ),
            Mechanism::Trammel {
                center,
                semi_axes,
                angle,
            } => {
                let e = Complex64::from_polar(1.0, *angle);
                (
                    ring(samples, &|t| {
                        let z = Complex64::new(
                            semi_axes[0] * (TAU * t).cos(),
                            semi_axes[1] * (TAU * t).sin(),
                        );
                        from_complex(to_complex(pt(*center)) + e * z)
                    }),
                    true,
                )
            }
            Mechanism::ConicGenerator {
                conic,
                origin,
                angle,
                scale,
            } => {
                let s = Complex64::from_polar(*scale, *angle);
                let o = to_complex(pt(*origin));
                let (range, f): ([f64; 2], Box<dyn Fn(f64) -> Complex64>) = match *conic {
                    Conic::Parabola { range } => (range, Box::new(|x| Complex64::new(x, x * x))),
                    Conic::Hyperbola { beta, range } => (
                        range,
                        Box::new(move |t: f64| Complex64::new(t.cosh(), beta * t.sinh())),
                    ),
                };
                (
                    span(samples, &|t| {
                        from_complex(o + s * f(range[0] + (range[1] - range[0]) * t))
                    }),
                    false,
                )
            }
        })
    }

    /// The curve traced finely enough to measure a fit on: [`Mechanism::curve`] with
    /// [`FIT_SAMPLES`] points, a four-bar's long steps subdivided.
    pub fn fit_curve(&self) -> Option<(Vec<Point>, bool)> {
        match self {
            Mechanism::FourBar {
                linkage, circuit, ..
            } => Some((dense_circuit(linkage, *circuit, FIT_SAMPLES)?, true)),
            Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
                Some((dense_six_bar_circuit(&self.six_bar()?, FIT_SAMPLES)?, true))
            }
            _ => self.curve(FIT_SAMPLES),
        }
    }

    /// The mechanism moved by the similarity `z -> s z + c`.
    pub fn transformed(&self, s: Complex64, c: Complex64) -> Result<Mechanism> {
        let map = |p: [f64; 2]| xy(from_complex(s * to_complex(pt(p)) + c));
        let (k, turn) = (s.norm(), s.arg());
        if !(k > 0.0 && k.is_finite()) {
            return Err(Error::InvalidMechanism(format!(
                "cannot scale a mechanism by {k}"
            )));
        }
        Ok(match self {
            Mechanism::FourBar {
                linkage, circuit, ..
            } => {
                let linkage = linkage.transformed(s, c)?;
                Mechanism::FourBar {
                    grashof: linkage.grashof(),
                    linkage,
                    circuit: *circuit,
                }
            }
            Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => {
                let six_bar = self
                    .six_bar()
                    .ok_or_else(|| Error::InvalidMechanism("a six-bar without its kind".into()))?;
                Mechanism::of_six_bar(&six_bar.transformed(s, c)?)
            }
            Mechanism::Crank { center, radius } => Mechanism::Crank {
                center: map(*center),
                radius: k * radius,
            },
            Mechanism::Rocker {
                center,
                radius,
                angles,
            } => Mechanism::Rocker {
                center: map(*center),
                radius: k * radius,
                angles: [angles[0] + turn, angles[1] + turn],
            },
            Mechanism::Slider {
                point,
                direction,
                extent,
            } => {
                let d = s * Complex64::new(direction[0], direction[1]) / k;
                Mechanism::Slider {
                    point: map(*point),
                    direction: [d.re, d.im],
                    extent: [k * extent[0], k * extent[1]],
                }
            }
            Mechanism::Trammel {
                center,
                semi_axes,
                angle,
            } => Mechanism::Trammel {
                center: map(*center),
                semi_axes: [k * semi_axes[0], k * semi_axes[1]],
                angle: angle + turn,
            },
            Mechanism::ConicGenerator {
                conic,
                origin,
                angle,
                scale,
            } => Mechanism::ConicGenerator {
                conic: *conic,
                origin: map(*origin),
                angle: angle + turn,
                scale: k * scale,
            },
        })
    }

    /// The two Roberts–Chebyshev cognates of a four-bar, on the same curve.
    pub fn cognates(&self) -> Option<[Mechanism; 2]> {
        let Mechanism::FourBar { linkage, .. } = self else {
            return None;
        };
        let task = self.curve(256)?.0;
        let cognates = linkage.cognates().ok()?;
        // The cognate's circuit is the one its coupler point traces over the original's.
        let place = |l: FourBar| -> Option<Mechanism> {
            let circuits = l.circuits(256);
            let best = (0..circuits.len()).min_by(|&a, &b| {
                let d = |i: usize| {
                    crate::shape::distance::rms_distance(&task, &circuits[i].points, true)
                };
                d(a).total_cmp(&d(b))
            })?;
            Some(Mechanism::FourBar {
                grashof: l.grashof(),
                linkage: l,
                circuit: best,
            })
        };
        Some([place(cognates[0])?, place(cognates[1])?])
    }
}
