//! The picture of a motion query's best line-constraint mechanism (chapter 10, Fig. 10.1):
//! the task's frame-origin path, the body and its lines at several of the mechanism's own
//! poses, the fixed curves the lines stay tangent to, and the mechanism's parts (cranks,
//! guides, blocks, fixed pivots) at one pose, at equal axis scale.

use std::path::Path;

use nalgebra::Vector2;

use crate::error::Result;
use crate::kinematics::geom::{Line, Point, Pose};
use crate::kinematics::motion::Motion;
use crate::lines::identify::Generator;
use crate::lines::TangentCurve;
use crate::mechanism::assembly::{
    generator_pin, meeting_point, reassembled, Assembled, Assembly, Constraint,
};
use crate::query::MotionResult;
use crate::report::dxf::bounds;
use crate::report::plot::{sized_drawings_png, DrawingPanel, Stroke};

/// Poses the body is drawn at.
const POSES: usize = 8;
/// Size of the picture, pixels.
const SIZE: (u32, u32) = (960, 820);
/// Rods and rails run on beyond the farthest point they slide through by this fraction of
/// their stroke.
const OVERRUN: f64 = 0.08;
/// Size of a block or a pivot's ground symbol, as a fraction of the drawing's extent.
const SYMBOL: f64 = 0.016;
/// Points of a drawn curve (each branch).
const CURVE_POINTS: usize = 480;

/// Colour of the task's frame-origin path.
const TASK: [u8; 3] = [110, 110, 110];
/// Colour of the body at its light poses.
const BODY: [u8; 3] = [160, 188, 228];
/// Colour of the fixed curves.
const CURVE: [u8; 3] = [213, 94, 0];
/// Colour of the body and moving parts at the pose the mechanism is drawn at.
const MECHANISM: [u8; 3] = [0, 82, 155];
/// Colour of fixed pivots and rails.
const GROUND: [u8; 3] = [25, 25, 25];

/// The best-ranked result whose mechanism holds a body line (a line constraint's).
pub fn best_line_mechanism(results: &[MotionResult]) -> Option<&MotionResult> {
    results
        .iter()
        .find(|r| LineMechanism::of(&r.assembly).is_some())
}

/// Writes the picture of `assembly`, ranked `rank`, on the task `motion` to `path` (a PNG).
/// Nothing is written, and `Ok(false)` returned, when the mechanism holds no body line.
pub fn line_mechanism_png(
    path: &Path,
    rank: usize,
    assembly: &Assembly,
    motion: &Motion,
) -> Result<bool> {
    let Some(mechanism) = LineMechanism::of(assembly) else {
        return Ok(false);
    };
    let poses = mechanism_poses(motion, assembly);
    let drawn = drawn_poses(poses.len(), motion.is_closed());
    let origin_path = Stroke {
        points: closed(motion.trajectory(Point::origin()), motion.is_closed()),
        colour: TASK,
        width: 2,
    };
    let body = mechanism.body(&poses);
    let Some(shown) = mechanism.clearest(drawn.iter().filter_map(|&i| poses.get(i))) else {
        return Ok(false);
    };
    let mut front = placed_strokes(&body, shown, MECHANISM, 3);
    let (lo, hi) = bounds(
        std::iter::once(&origin_path)
            .chain(&front)
            .flat_map(|s| s.points.iter().copied()),
    );
    let extent = (hi - lo).amax().max(f64::MIN_POSITIVE);
    front.extend(placed_strokes(
        &frame_axes(0.06 * extent),
        shown,
        MECHANISM,
        3,
    ));
    front.extend(mechanism.parts(shown, &poses, SYMBOL * extent));
    let margin = Vector2::new(0.15 * extent, 0.15 * extent);
    let curves = mechanism.curves(lo - margin, hi + margin);
    let mut strokes = vec![origin_path];
    for q in drawn.iter().filter_map(|&i| poses.get(i)) {
        strokes.extend(mechanism.light(q, &curves, 0.12 * extent));
    }
    strokes.extend(curves.iter().flatten().map(|points| Stroke {
        points: points.clone(),
        colour: CURVE,
        width: 2,
    }));
    strokes.extend(front);
    let panel = DrawingPanel {
        title: format!(
            "#{} {}: error {:.1e}, re-assembled within {:.1e}",
            rank, assembly.type_name, assembly.error, assembly.verification.position_deviation
        ),
        strokes,
        legend: mechanism.legend(drawn.len()),
    };
    sized_drawings_png(path, &[panel], 1, SIZE)?;
    Ok(true)
}

/// The body poses the mechanism takes near the task's (the task's where it takes none).
fn mechanism_poses(motion: &Motion, assembly: &Assembly) -> Vec<Pose> {
    let placed: Vec<Pose> = reassembled(motion, assembly)
        .into_iter()
        .flatten()
        .collect();
    if placed.is_empty() {
        motion.poses().to_vec()
    } else {
        placed
    }
}

/// What holds a body line: a block at a fixed pivot, or a conic generator's pin.
enum Holder<'a> {
    /// A swivel block pivoted at the point.
    Swivel(Point),
    /// The generator whose pin the line slides through.
    Generator(&'a Generator),
}

/// A body line (moving frame), what it slides through and the curve it stays tangent to.
struct Slide<'a> {
    line: Line,
    holder: Holder<'a>,
    /// The fixed curve of a generator's line (`None` for a swivel's).
    curve: Option<&'a TangentCurve>,
}

/// The body pin of a crank or a slider and its fixed guide.
enum Driver {
    /// A crank turning about `pivot`.
    Crank { pivot: Point, pin: Point },
    /// A slider along the line through `point` with unit `direction`.
    Slider {
        point: Point,
        direction: Vector2<f64>,
        pin: Point,
    },
}

impl Driver {
    /// The body pin.
    fn pin(&self) -> Point {
        match self {
            Driver::Crank { pin, .. } | Driver::Slider { pin, .. } => *pin,
        }
    }
}

/// A mechanism holding body lines, as its dimensions give it.
struct LineMechanism<'a> {
    driver: Option<Driver>,
    slides: Vec<Slide<'a>>,
}

/// The body's rods and links in the moving frame, as polylines.
type Body = Vec<Vec<Point>>;

impl<'a> LineMechanism<'a> {
    /// The line mechanism of `assembly`; `None` for a mechanism of body points alone.
    fn of(assembly: &'a Assembly) -> Option<Self> {
        let line = |b: &[f64; 3]| Line::from_homogeneous([b[0], b[1], -b[2]]).ok();
        let curve = assembly.constraints.iter().find_map(|c| match c {
            Constraint::Line(l) if !matches!(l.fixed, TangentCurve::Point { .. }) => Some(&l.fixed),
            _ => None,
        });
        let pin = assembly.constraints.iter().find_map(|c| match c {
            Constraint::Point(p) => Some(pt(p.body_point)),
            Constraint::Line(_) => None,
        });
        let swivel = |at: &[f64; 2], body: &[f64; 3]| {
            Some(Slide {
                line: line(body)?,
                holder: Holder::Swivel(pt(*at)),
                curve: None,
            })
        };
        let held = |generator: &'a Generator, body: &[f64; 3]| {
            Some(Slide {
                line: line(body)?,
                holder: Holder::Generator(generator),
                curve,
            })
        };
        let crank = |pivot: &[f64; 2]| {
            Some(Driver::Crank {
                pivot: pt(*pivot),
                pin: pin?,
            })
        };
        let (driver, slides) = match &assembly.mechanism {
            Assembled::ConicGeneratorSwivel {
                generator,
                tangent_line,
                swivel: at,
                swivel_line,
                ..
            } => (
                None,
                vec![held(generator, tangent_line)?, swivel(at, swivel_line)?],
            ),
            Assembled::CrankConicGenerator {
                crank_pivot,
                generator,
                body_line,
                ..
            } => (crank(crank_pivot), vec![held(generator, body_line)?]),
            Assembled::InvertedSliderCrank {
                crank_pivot,
                swivel: at,
                body_line,
                ..
            } => (crank(crank_pivot), vec![swivel(at, body_line)?]),
            Assembled::SliderSwivel {
                slider_point,
                slider_direction,
                swivel: at,
                body_line,
                ..
            } => (
                Some(Driver::Slider {
                    point: pt(*slider_point),
                    direction: Vector2::new(slider_direction[0], slider_direction[1]),
                    pin: pin?,
                }),
                vec![swivel(at, body_line)?],
            ),
            _ => return None,
        };
        Some(Self { driver, slides })
    }

    /// The body in its own frame: each line as a rod over the stretch that slides through
    /// its holder over `poses`, and its [`links`](Self::links).
    fn body(&self, poses: &[Pose]) -> Body {
        let anchor = self.anchor();
        let mut body: Body = self
            .slides
            .iter()
            .map(|slide| {
                let mut along: Vec<Point> = poses
                    .iter()
                    .filter_map(|q| Some(q.inverse().apply(self.holder_at(slide, q)?)))
                    .collect();
                along.extend(anchor);
                span(slide.line.foot(), slide.line.direction(), &along)
            })
            .collect();
        body.extend(self.links());
        body
    }

    /// Where the body's links join its lines: the pin, or where the two lines meet.
    fn anchor(&self) -> Option<Point> {
        match (&self.driver, &self.slides[..]) {
            (Some(d), _) => Some(d.pin()),
            (None, [a, b]) => meeting_point(&a.line, &b.line),
            _ => None,
        }
    }

    /// The body's links in its own frame: from the frame origin to the anchor, and from a
    /// pin to each line.
    fn links(&self) -> Body {
        let Some(anchor) = self.anchor() else {
            return Vec::new();
        };
        let mut out = vec![vec![Point::origin(), anchor]];
        if self.driver.is_some() {
            out.extend(self.slides.iter().map(|slide| {
                let (s, c) = slide.line.beta.sin_cos();
                let foot = anchor - Vector2::new(c, s) * slide.line.distance_to(anchor);
                vec![anchor, foot]
            }));
        }
        out
    }

    /// The body at `pose`, light: its frame's axes, its links, and each line from where
    /// they join it to a stretch (`half` each way) about where it touches its curve
    /// (`curves[i]`, slide by slide: the point of it nearest the line) or passes its pivot.
    fn light(&self, pose: &Pose, curves: &[Vec<Vec<Point>>], half: f64) -> Vec<Stroke> {
        let mut out: Vec<Stroke> = Vec::new();
        for (slide, runs) in self.slides.iter().zip(curves) {
            let placed = slide.line.transformed(pose);
            let touch = runs
                .iter()
                .flatten()
                .min_by(|a, b| {
                    placed
                        .distance_to(**a)
                        .abs()
                        .total_cmp(&placed.distance_to(**b).abs())
                })
                .copied()
                .or_else(|| self.holder_at(slide, pose));
            let Some(touch) = touch else { continue };
            let d = placed.direction() * half;
            let mut reach = vec![touch - d, touch + d];
            reach.extend(self.anchor().map(|a| pose.apply(a)));
            out.push(Stroke {
                points: span(placed.foot(), placed.direction(), &reach),
                colour: BODY,
                width: 1,
            });
        }
        out.extend(placed_strokes(&self.links(), pose, BODY, 1));
        out.extend(placed_strokes(&frame_axes(half / 3.0), pose, BODY, 2));
        out
    }

    /// The pose of `poses` whose joints stand farthest apart (the clearest to draw the
    /// mechanism at); `None` for no poses.
    fn clearest<'p>(&self, poses: impl Iterator<Item = &'p Pose>) -> Option<&'p Pose> {
        let spread = |q: &Pose| {
            let joints = self.joints(q);
            let mut least = f64::INFINITY;
            for (i, a) in joints.iter().enumerate() {
                for b in &joints[i + 1..] {
                    least = least.min((a - b).norm());
                }
            }
            least
        };
        let mut best: Option<(&Pose, f64)> = None;
        for q in poses {
            let s = spread(q);
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((q, s));
            }
        }
        best.map(|(q, _)| q)
    }

    /// The joints of the mechanism with the body at `pose`: fixed pivots, pins, blocks.
    fn joints(&self, pose: &Pose) -> Vec<Point> {
        let mut out = Vec::new();
        match &self.driver {
            Some(Driver::Crank { pivot, pin }) => out.extend([*pivot, pose.apply(*pin)]),
            Some(Driver::Slider { pin, .. }) => out.push(pose.apply(*pin)),
            None => {}
        }
        for slide in &self.slides {
            out.extend(self.holder_at(slide, pose));
            if let Holder::Generator(g) = slide.holder {
                out.extend(generator_pivots(g));
            }
        }
        out
    }

    /// Each line's fixed curve as runs within the box `lo`–`hi` (none for a swivel's).
    fn curves(&self, lo: Point, hi: Point) -> Vec<Vec<Vec<Point>>> {
        self.slides
            .iter()
            .map(|s| s.curve.map_or_else(Vec::new, |c| curve_runs(c, lo, hi)))
            .collect()
    }

    /// Legend entries, the body drawn at `poses` poses.
    fn legend(&self, poses: usize) -> Vec<(String, [u8; 3])> {
        let mut out = vec![
            ("task: frame origin path".to_string(), TASK),
            (format!("body frame and lines at {poses} poses"), BODY),
        ];
        for curve in self.slides.iter().filter_map(|s| s.curve) {
            out.push((format!("fixed {} the line touches", curve.family()), CURVE));
        }
        out.push(("the mechanism at one pose".to_string(), MECHANISM));
        out.push(("fixed pivots and rails".to_string(), GROUND));
        out
    }

    /// Where `slide`'s holder is with the body at `pose` (fixed frame): the swivel's pivot,
    /// or the generator's pin holding the placed line.
    fn holder_at(&self, slide: &Slide, pose: &Pose) -> Option<Point> {
        match slide.holder {
            Holder::Swivel(at) => Some(at),
            Holder::Generator(g) => generator_pin(g, &slide.line.transformed(pose)),
        }
    }

    /// The mechanism's fixed and moving parts other than the body at `pose` (cranks,
    /// guides, rails, blocks and ground symbols of size `h`); rails and guides are as long
    /// as `poses` need.
    fn parts(&self, pose: &Pose, poses: &[Pose], h: f64) -> Vec<Stroke> {
        let mut out = Vec::new();
        match &self.driver {
            Some(Driver::Crank { pivot, pin }) => {
                let at = pose.apply(*pin);
                out.push(link(&[*pivot, at]));
                out.extend(pin_joint(at, h));
                out.extend(ground(*pivot, h));
            }
            Some(Driver::Slider {
                point,
                direction,
                pin,
            }) => {
                let along: Vec<Point> = poses.iter().map(|q| q.apply(*pin)).collect();
                out.push(rail(span(*point, *direction, &along)));
                out.push(block(pose.apply(*pin), *direction, h, MECHANISM));
            }
            None => {}
        }
        for slide in &self.slides {
            let placed = slide.line.transformed(pose);
            let Some(at) = self.holder_at(slide, pose) else {
                continue;
            };
            out.push(block(at, placed.direction(), h, MECHANISM));
            if let Holder::Generator(g) = slide.holder {
                let pins: Vec<Point> = poses
                    .iter()
                    .filter_map(|q| self.holder_at(slide, q))
                    .collect();
                out.extend(generator_parts(g, at, &pins, h));
            } else {
                out.extend(ground(at, h));
            }
        }
        out
    }
}

/// A conic generator's fixed pivots: its crank's and its focus block's (a parabola's, on
/// a slider, only the focus).
fn generator_pivots(g: &Generator) -> Vec<Point> {
    match g {
        Generator::ConicGenerator {
            crank_pivot, focus, ..
        } => vec![pt(*crank_pivot), pt(*focus)],
        Generator::SlidingConicGenerator { focus, .. } => vec![pt(*focus)],
        Generator::SwivelBlock { pivot } => vec![pt(*pivot)],
    }
}

/// A conic generator's parts with its pin at `at` (`pins`: the pin over the motion): the
/// crank (or the slider's rail), the guide from the pin through the focus block, long
/// enough for every pose, and the fixed pivots.
fn generator_parts(g: &Generator, at: Point, pins: &[Point], h: f64) -> Vec<Stroke> {
    let (mut out, focus) = match g {
        Generator::ConicGenerator {
            crank_pivot, focus, ..
        } => {
            let pivot = pt(*crank_pivot);
            let mut out = vec![link(&[pivot, at])];
            out.extend(ground(pivot, h));
            (out, pt(*focus))
        }
        Generator::SlidingConicGenerator {
            slider_point,
            slider_direction,
            focus,
        } => {
            let d = Vector2::new(slider_direction[0], slider_direction[1]);
            (vec![rail(span(pt(*slider_point), d, pins))], pt(*focus))
        }
        Generator::SwivelBlock { .. } => return Vec::new(),
    };
    out.extend(pin_joint(at, h));
    let w = focus - at;
    let reach = pins.iter().map(|p| (focus - p).norm()).fold(0.0, f64::max);
    // A circle's generator has its focus at the crank pivot: the crank is the guide.
    if w.norm() > h {
        let g = w / w.norm();
        out.push(link(&[at, at + g * reach * (1.0 + OVERRUN)]));
        out.push(block(focus, g, h, MECHANISM));
        out.extend(ground(focus, h));
    }
    out
}

/// The poses drawn: `POSES` of `n`, evenly spread (a closed motion's last pose is
/// next to its first).
fn drawn_poses(n: usize, closed: bool) -> Vec<usize> {
    let k = POSES.min(n).max(1);
    let mut out: Vec<usize> = (0..k)
        .map(|i| match (closed, k) {
            (_, 1) => 0,
            (true, _) => i * n / k,
            (false, _) => i * (n - 1) / (k - 1),
        })
        .collect();
    out.dedup();
    out
}

/// The moving frame's axes, `size` long, in its own frame: x with an arrowhead, y shorter.
fn frame_axes(size: f64) -> Body {
    let p = |x: f64, y: f64| Point::new(x * size, y * size);
    vec![
        vec![p(0.0, 0.6), p(0.0, 0.0), p(1.0, 0.0)],
        vec![p(0.72, 0.16), p(1.0, 0.0), p(0.72, -0.16)],
    ]
}

/// The body's polylines placed by `pose`.
fn placed_strokes(body: &Body, pose: &Pose, colour: [u8; 3], width: u32) -> Vec<Stroke> {
    body.iter()
        .map(|points| Stroke {
            points: points.iter().map(|p| pose.apply(*p)).collect(),
            colour,
            width,
        })
        .collect()
}

/// The segment of the line through `origin` along unit `d` that covers the feet of
/// `points` on it, run on by [`OVERRUN`] at each end.
fn span(origin: Point, d: Vector2<f64>, points: &[Point]) -> Vec<Point> {
    let (lo, hi) = points
        .iter()
        .map(|p| (p - origin).dot(&d))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s), b.max(s))
        });
    if lo > hi {
        return Vec::new();
    }
    let over = OVERRUN * (hi - lo);
    vec![origin + d * (lo - over), origin + d * (hi + over)]
}

/// A moving link of the mechanism.
fn link(points: &[Point]) -> Stroke {
    Stroke {
        points: points.to_vec(),
        colour: MECHANISM,
        width: 3,
    }
}

/// A fixed rail.
fn rail(points: Vec<Point>) -> Stroke {
    Stroke {
        points,
        colour: GROUND,
        width: 2,
    }
}

/// A sliding block at `at` along unit `d`, `h` across.
fn block(at: Point, d: Vector2<f64>, h: f64, colour: [u8; 3]) -> Stroke {
    let (a, b) = (d * 1.6 * h, Vector2::new(-d.y, d.x) * h);
    Stroke {
        points: vec![at + a + b, at - a + b, at - a - b, at + a - b, at + a + b],
        colour,
        width: 2,
    }
}

/// A pin joint at `at`: a small circle.
fn pin_joint(at: Point, h: f64) -> Vec<Stroke> {
    vec![Stroke {
        points: circle(at, 0.55 * h),
        colour: MECHANISM,
        width: 2,
    }]
}

/// A fixed pivot at `at`: a circle on a triangle standing on a hatched ground line.
fn ground(at: Point, h: f64) -> Vec<Stroke> {
    let p = |x: f64, y: f64| at + Vector2::new(x * h, y * h);
    let base = -2.0;
    let mut out = vec![
        Stroke {
            points: circle(at, 0.55 * h),
            colour: GROUND,
            width: 2,
        },
        Stroke {
            points: vec![p(-0.45, -0.3), p(-1.2, base), p(1.2, base), p(0.45, -0.3)],
            colour: GROUND,
            width: 2,
        },
        Stroke {
            points: vec![p(-1.8, base), p(1.8, base)],
            colour: GROUND,
            width: 2,
        },
    ];
    out.extend((0..4).map(|i| {
        let x = -1.5 + i as f64;
        Stroke {
            points: vec![p(x, base), p(x - 0.6, base - 0.6)],
            colour: GROUND,
            width: 1,
        }
    }));
    out
}

/// A circle of radius `r` about `c` as a closed polyline.
fn circle(c: Point, r: f64) -> Vec<Point> {
    (0..=48)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 48.0;
            c + Vector2::new(r * t.cos(), r * t.sin())
        })
        .collect()
}

/// The fixed curve's runs within the box `lo`–`hi` (a point has none).
fn curve_runs(curve: &TangentCurve, lo: Point, hi: Point) -> Vec<Vec<Point>> {
    let reach = (hi - lo).amax() + (curve.center() - lo).amax() + (curve.center() - hi).amax();
    curve_branches(curve, reach)
        .iter()
        .flat_map(|branch| clipped(branch, lo, hi))
        .collect()
}

/// The branches of a fixed curve as polylines, a hyperbola's and a parabola's out to
/// `reach` from their centre or vertex at least.
fn curve_branches(curve: &TangentCurve, reach: f64) -> Vec<Vec<Point>> {
    let c = curve.center();
    let frame = |angle: f64| {
        let u = Vector2::new(angle.cos(), angle.sin());
        (u, Vector2::new(-u.y, u.x))
    };
    let sample = |from: f64, to: f64, f: &dyn Fn(f64) -> Point| -> Vec<Point> {
        (0..=CURVE_POINTS)
            .map(|i| f(from + (to - from) * i as f64 / CURVE_POINTS as f64))
            .collect()
    };
    match *curve {
        TangentCurve::Point { .. } => Vec::new(),
        TangentCurve::Circle { radius, .. } => vec![circle(c, radius)],
        TangentCurve::Ellipse {
            semi_axes: [a, b],
            angle,
            ..
        } => {
            let (u, v) = frame(angle);
            let tau = std::f64::consts::TAU;
            vec![sample(0.0, tau, &|t| c + u * a * t.cos() + v * b * t.sin())]
        }
        TangentCurve::Hyperbola {
            semi_axes: [a, b],
            angle,
            ..
        } => {
            let (u, v) = frame(angle);
            let t = (reach / a.min(b).max(f64::MIN_POSITIVE)).asinh() + 0.5;
            [1.0, -1.0]
                .iter()
                .map(|&s| sample(-t, t, &|t| c + u * s * a * t.cosh() + v * b * t.sinh()))
                .collect()
        }
        TangentCurve::Parabola {
            angle,
            focal_length: f,
            ..
        } => {
            let (u, v) = frame(angle);
            let x = reach.max(2.0 * (f.abs() * reach).sqrt());
            vec![sample(-x, x, &|x| c + v * x + u * (x * x / (4.0 * f)))]
        }
    }
}

/// The runs of `points` inside the box `lo`–`hi`.
fn clipped(points: &[Point], lo: Point, hi: Point) -> Vec<Vec<Point>> {
    let inside = |p: &Point| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
    let mut runs: Vec<Vec<Point>> = vec![Vec::new()];
    for p in points {
        match (inside(p), runs.last_mut()) {
            (true, Some(run)) => run.push(*p),
            (false, Some(run)) if !run.is_empty() => runs.push(Vec::new()),
            _ => {}
        }
    }
    runs.retain(|r| r.len() > 1);
    runs
}

/// `points`, closed with the first when `closed`.
fn closed(mut points: Vec<Point>, closed: bool) -> Vec<Point> {
    if closed {
        points.extend(points.first().copied());
    }
    points
}

/// `[x, y]` as a point.
fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::{FixedCurve, PointConstraint};
    use crate::lines::synthetic::{
        ch10_6, ch10_6_constraints, crank_and_tangent, slider_and_swivel,
    };
    use crate::lines::LineConstraint;
    use crate::mechanism::assembly::{
        assemble_conic_swivel, assemble_crank_conic, assemble_inverted,
    };

    /// Width, height and RGB pixels of a PNG.
    fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
        let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
        let mut reader = png::Decoder::new(file).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    /// How many pixels of a decoded picture have `colour`.
    fn count(img: &(u32, u32, Vec<u8>), colour: [u8; 3]) -> usize {
        img.2.chunks(3).filter(|p| *p == colour).count()
    }

    /// Draws `assembly` and checks the picture has every kind of part in it.
    fn drawn(assembly: &Assembly, motion: &Motion, curve: bool) {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("line-mechanism.png");
        assert!(line_mechanism_png(&file, 1, assembly, motion).unwrap());
        let img = decode(&file);
        assert_eq!((img.0, img.1), SIZE);
        // The task's path may lie under a slider's rail.
        for colour in [BODY, MECHANISM, GROUND] {
            assert!(count(&img, colour) > 200, "{colour:?} in {assembly:?}");
        }
        assert_eq!(count(&img, CURVE) > 200, curve, "{assembly:?}");
    }

    fn crank(body: [f64; 2], center: [f64; 2], radius: f64) -> PointConstraint {
        PointConstraint {
            family: "circle",
            body_point: body,
            fixed: FixedCurve::Circle { center, radius },
            error: 0.0,
            undetermined: false,
        }
    }

    #[test]
    fn ch10_6_conic_generator_swivel_is_drawn() {
        let motion = ch10_6().unwrap();
        let [(x_axis, ellipse), (line, circle)] = ch10_6_constraints();
        let tangent = LineConstraint::new(&motion, x_axis, ellipse);
        let TangentCurve::Circle { radius, .. } = circle else {
            unreachable!()
        };
        let swivel = LineConstraint::new(&motion, line, circle)
            .parallel(&motion, radius)
            .unwrap();
        let found = assemble_conic_swivel(&motion, &tangent, &swivel).unwrap();
        drawn(&found, &motion, true);
        // The rods reach every point they slide through: the generator's pin and the
        // swivel's pivot stay on the drawn body lines over the whole motion.
        let mechanism = LineMechanism::of(&found).unwrap();
        let poses = reassembled(&motion, &found);
        let body = mechanism.body(motion.poses());
        for (pose, slide) in poses.iter().flatten().zip(mechanism.slides.iter().cycle()) {
            let at = pose
                .inverse()
                .apply(mechanism.holder_at(slide, pose).unwrap());
            let covered = body.iter().any(|rod| {
                rod.len() == 2 && {
                    let (a, b) = (rod[0], rod[1]);
                    let t = (at - a).dot(&(b - a)) / (b - a).norm_squared();
                    (0.0..=1.0).contains(&t) && (a + (b - a) * t - at).norm() < 1e-9
                }
            });
            assert!(covered, "{at:?}");
        }
    }

    #[test]
    fn crank_and_slider_line_mechanisms_are_drawn() {
        // An inverted slider-crank: crank 1 about the origin, the line through (2.5, −0.5).
        let (line, pivot) = (
            Line::new(2.0, 0.5),
            TangentCurve::Point { point: [2.5, -0.5] },
        );
        let motion =
            crank_and_tangent(Point::origin(), 1.0, Point::origin(), line, &pivot, 1.0, 72)
                .unwrap();
        let guide = LineConstraint::new(&motion, line, pivot);
        let found = assemble_inverted(&motion, &crank([0.0; 2], [0.0; 2], 1.0), &guide).unwrap();
        assert_eq!(found.type_name, "inverted-slider-crank");
        drawn(&found, &motion, false);
        // A crank-conic generator: the line tangent to an ellipse.
        let (line, ellipse) = (
            Line::new(1.2, 0.3),
            TangentCurve::Ellipse {
                center: [3.0, 0.5],
                semi_axes: [1.2, 0.5],
                angle: 0.4,
            },
        );
        let centre = Point::new(0.5, -0.5);
        let motion =
            crank_and_tangent(centre, 1.0, Point::origin(), line, &ellipse, 1.0, 80).unwrap();
        let tangent = LineConstraint::new(&motion, line, ellipse);
        let p = crank([0.0; 2], [0.5, -0.5], 1.0);
        let found = assemble_crank_conic(&motion, &p, &tangent).unwrap();
        drawn(&found, &motion, true);
        // A slider-swivel.
        let (point, direction) = (Point::new(-1.0, 0.5), Vector2::new(0.8, 0.6));
        let (line, pivot) = (Line::new(0.7, 0.3), Point::new(1.0, 3.0));
        let motion =
            slider_and_swivel(point, direction, 2.0, Point::origin(), line, pivot, 60).unwrap();
        let slider = PointConstraint {
            family: "line",
            fixed: FixedCurve::Line {
                point: [-1.0, 0.5],
                direction: [0.8, 0.6],
            },
            ..crank([0.0; 2], [0.0; 2], 1.0)
        };
        let guide = LineConstraint::new(&motion, line, TangentCurve::Point { point: [1.0, 3.0] });
        let found = assemble_inverted(&motion, &slider, &guide).unwrap();
        assert_eq!(found.type_name, "slider-swivel");
        drawn(&found, &motion, false);
    }

    #[test]
    fn open_curves_are_clipped_to_the_box() {
        let (lo, hi) = (Point::new(-4.0, -3.0), Point::new(5.0, 4.0));
        let inside = |p: &Point| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
        let hyperbola = TangentCurve::Hyperbola {
            center: [0.5, 0.5],
            semi_axes: [1.0, 0.7],
            angle: 0.3,
        };
        let runs = curve_runs(&hyperbola, lo, hi);
        assert_eq!(runs.len(), 2, "one run a branch");
        let (s, c) = 0.3f64.sin_cos();
        for p in runs.iter().flatten() {
            assert!(inside(p));
            let (x, y) = (p.x - 0.5, p.y - 0.5);
            let (u, v) = (c * x + s * y, -s * x + c * y);
            assert!(((u / 1.0).powi(2) - (v / 0.7).powi(2) - 1.0).abs() < 1e-9);
        }
        let parabola = TangentCurve::Parabola {
            vertex: [1.0, -1.0],
            angle: 1.2,
            focal_length: 0.4,
        };
        let runs = curve_runs(&parabola, lo, hi);
        assert_eq!(runs.len(), 1);
        assert!(runs[0].len() > 20 && runs[0].iter().all(inside));
        // Both ends leave the box: the run reaches its edges.
        let edge = |p: &Point| {
            let d = [p.x - lo.x, hi.x - p.x, p.y - lo.y, hi.y - p.y];
            d.iter().copied().fold(f64::INFINITY, f64::min) < 0.2
        };
        assert!(edge(&runs[0][0]) && edge(&runs[0][runs[0].len() - 1]));
        assert!(curve_runs(&TangentCurve::Point { point: [0.0; 2] }, lo, hi).is_empty());
    }
}
