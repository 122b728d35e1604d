//! The conic generator's input (Fig. 10.1): the pin that holds a body line tangent to a conic
//! by the pedal property.

use crate::identify::FixedCurve;
use crate::kinematics::geom::Line;
use crate::kinematics::geom::Point;
use crate::lines::identify::Generator;

use super::{pt, Projector};

/// The input of a conic generator and the focus its guide slides through (see the module
/// docs): the tangent it holds as its pin moves.
pub(super) struct ConicDrive {
    /// The pin's path: the crank circle, or the slider's line of a parabola's generator.
    input: FixedCurve,
    /// A length of the generator (its crank), for tolerances.
    radius: f64,
    focus: Point,
}

impl ConicDrive {
    /// The drive of `generator`; `None` for a swivel block.
    pub(super) fn of(generator: &Generator) -> Option<Self> {
        match *generator {
            Generator::ConicGenerator {
                crank_pivot,
                crank,
                focus,
            } => Some(Self {
                input: FixedCurve::Circle {
                    center: crank_pivot,
                    radius: crank,
                },
                radius: crank,
                focus: pt(focus),
            }),
            Generator::SlidingConicGenerator {
                slider_point,
                slider_direction,
                focus,
            } => Some(Self {
                input: FixedCurve::Line {
                    point: slider_point,
                    direction: slider_direction,
                },
                radius: (pt(focus) - pt(slider_point)).norm(),
                focus: pt(focus),
            }),
            Generator::SwivelBlock { .. } => None,
        }
    }

    /// The pin position nearest to holding the fixed line `line`: the foot of the
    /// perpendicular from the focus on it (on the auxiliary circle, or a parabola's vertex
    /// tangent, when `line` is a tangent: the pedal property), moved onto the pin's path.
    pub(super) fn input_near(&self, line: &Line) -> Point {
        let n = nalgebra::Vector2::new(line.beta.cos(), line.beta.sin());
        let foot = self.focus - n * line.distance_to(self.focus);
        Projector::Curve(self.input.clone()).nearest(foot)
    }

    /// The tangent held with the pin at `a`: unit normal `(a − F)/|a − F|` and offset
    /// `n·a`. For a circle (focus at the pivot) the guide is the crank itself. `None` when
    /// the pin is at the focus.
    pub(super) fn tangent(&self, a: Point) -> Option<(nalgebra::Vector2<f64>, f64)> {
        let w = a - self.focus;
        let d = w.norm();
        (d > 1e-12 * self.radius.max(1e-300)).then(|| {
            let n = w / d;
            (n, n.dot(&a.coords))
        })
    }
}

/// Where the pin of `generator` is when it holds the fixed line `held` (see
/// `ConicDrive::input_near`): on its crank circle, or its slider's line for a parabola's;
/// `None` for a swivel block.
pub fn generator_pin(generator: &Generator, held: &Line) -> Option<Point> {
    ConicDrive::of(generator).map(|drive| drive.input_near(held))
}
