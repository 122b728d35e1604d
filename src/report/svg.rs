//! An SVG drawing of a path task and the mechanisms that fit it: the task points, each
//! result's traced curve in its own colour with a legend, and each mechanism drawn at one
//! pose, so a designer can see at a glance what fits.
//!
//! The drawing is in pixels: [`Viewport`] maps task coordinates (y up) onto a fixed-width
//! plot (y down) with equal aspect, so line widths, dots and text look the same whatever
//! the task's units. Non-finite points are left out.

use std::fmt::Write;

use nalgebra::Vector2;

use super::dxf::convex_hull;
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;
use crate::library::mechanism::Mechanism;
use crate::mechanism::general::of_mechanism;
use crate::query::PathReport;
use crate::synth::Synthesis;

/// Samples of each mechanism's curve (and of a four-bar's circuits for its pose).
const CURVE_SAMPLES: usize = 1024;

/// Result colours (Okabe–Ito), cycled.
const PALETTE: [&str; 6] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9",
];

/// Width of the plot, pixels.
const PLOT_WIDTH: f64 = 800.0;
/// Largest height of the plot, pixels.
const PLOT_MAX_HEIGHT: f64 = 800.0;
/// Outer padding, pixels.
const PAD: f64 = 16.0;
/// Height of the title band, pixels.
const TITLE_HEIGHT: f64 = 28.0;
/// Height of one legend row, pixels.
const LEGEND_ROW: f64 = 20.0;
/// Margin around the drawn points, as a fraction of their larger extent.
const MARGIN: f64 = 0.06;

/// The transform from task coordinates (y up) to the drawing's pixels (y down): a
/// uniform scale, so the aspect is equal, fitted to a set of points with a margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    /// Pixels per task unit.
    scale: f64,
    /// Task coordinates of the plot's top-left corner (least `x`, greatest `y`).
    corner: [f64; 2],
    /// Pixel position of the plot's top-left corner.
    offset: [f64; 2],
    /// Plot size, pixels.
    size: [f64; 2],
}

impl Viewport {
    /// The frame fitting the finite `points` (with a margin) into a plot at most
    /// `max_size` pixels, its top-left corner at pixel `offset`; centred horizontally
    /// when the points are taller than wide. No finite points: the square `[-1, 1]²`.
    pub fn fit(
        points: impl IntoIterator<Item = Point>,
        offset: [f64; 2],
        max_size: [f64; 2],
    ) -> Viewport {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points.into_iter().filter(finite) {
            lo = [lo[0].min(p.x), lo[1].min(p.y)];
            hi = [hi[0].max(p.x), hi[1].max(p.y)];
        }
        if lo[0] > hi[0] {
            (lo, hi) = ([-1.0; 2], [1.0; 2]);
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let span = if span > 0.0 { span } else { 1.0 };
        let m = MARGIN * span;
        let (w, h) = (hi[0] - lo[0] + 2.0 * m, hi[1] - lo[1] + 2.0 * m);
        let scale = (max_size[0] / w).min(max_size[1] / h);
        let size = [w * scale, h * scale];
        Viewport {
            scale,
            corner: [lo[0] - m, hi[1] + m],
            offset: [offset[0] + 0.5 * (max_size[0] - size[0]), offset[1]],
            size,
        }
    }

    /// The pixel position of the task point `p`.
    pub fn map(&self, p: Point) -> [f64; 2] {
        [
            self.offset[0] + (p.x - self.corner[0]) * self.scale,
            self.offset[1] + (self.corner[1] - p.y) * self.scale,
        ]
    }

    /// Pixels per task unit.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The plot's size, pixels.
    pub fn size(&self) -> [f64; 2] {
        self.size
    }

    /// The task point at pixel `q` (the inverse of [`map`](Self::map)).
    fn unmap(&self, q: [f64; 2]) -> Point {
        Point::new(
            self.corner[0] + (q[0] - self.offset[0]) / self.scale,
            self.corner[1] - (q[1] - self.offset[1]) / self.scale,
        )
    }
}

fn finite(p: &Point) -> bool {
    p.x.is_finite() && p.y.is_finite()
}

fn pt(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// One part of a mechanism's drawing, in task coordinates.
enum Shape {
    /// A binary link between two joints.
    Link(Point, Point),
    /// A link of three or more joints (a four-bar's coupler triangle `A B P`, a ternary
    /// link): the convex hull of its joints.
    Plate(Vec<Point>),
    /// A fixed pivot.
    Ground(Point),
    /// A moving revolute joint.
    Joint(Point),
    /// The point that traces the curve.
    Tracer(Point),
    /// A construction line (dashed).
    Axis(Point, Point),
    /// A slider's rail.
    Rail(Point, Point),
    /// A slider block at a point, along a unit direction (task coordinates).
    Block(Point, [f64; 2]),
    /// A frame origin.
    Origin(Point),
}

impl Shape {
    fn points(&self) -> Vec<Point> {
        match self {
            Shape::Link(a, b) | Shape::Axis(a, b) | Shape::Rail(a, b) => vec![*a, *b],
            Shape::Plate(p) => p.clone(),
            Shape::Ground(p)
            | Shape::Joint(p)
            | Shape::Tracer(p)
            | Shape::Block(p, _)
            | Shape::Origin(p) => vec![*p],
        }
    }

    fn is_finite(&self) -> bool {
        let dir = match self {
            Shape::Block(_, d) => d[0].is_finite() && d[1].is_finite(),
            _ => true,
        };
        dir && self.points().iter().all(finite)
    }
}

/// A mechanism at the one pose it is drawn in, here and in the DXF export
/// ([`super::dxf`]).
pub(crate) enum Pose {
    /// A revolute linkage in the general form at its reference (a path answer's four-bar
    /// at its circuit's start, [`of_mechanism`]).
    Linkage(Linkage),
    /// A crank (at angle 0) or a rocker (at the middle of its arc).
    Arm {
        /// The fixed pivot.
        center: Point,
        /// The link's end, the point that traces the curve.
        end: Point,
    },
    /// A slider at mid-stroke.
    Slider {
        /// The ends of the stroke.
        rail: [Point; 2],
        /// The block's centre, the point that traces the curve.
        block: Point,
        /// The rail's direction, as the mechanism gives it.
        direction: [f64; 2],
    },
    /// A trammel: its centre and its two axes, end to end.
    Trammel {
        /// The ellipse's centre.
        center: Point,
        /// The major and the minor axis.
        axes: [[Point; 2]; 2],
    },
    /// A conic generator: its frame.
    Conic {
        /// The frame's origin.
        origin: Point,
        /// The end of the frame's unit x-axis.
        x_axis: Point,
    },
}

impl Pose {
    /// `mechanism` at its drawn pose: a revolute one in its general form
    /// ([`of_mechanism`]); `None` for a four-bar that does not assemble on its circuit.
    pub(crate) fn of(mechanism: &Mechanism) -> Option<Pose> {
        if let Some(linkage) = of_mechanism(mechanism) {
            return Some(Pose::Linkage(linkage));
        }
        let on_circle = |c: Point, r: f64, a: f64| c + Vector2::new(a.cos(), a.sin()) * r;
        Some(match mechanism {
            Mechanism::Crank { center, radius } => Pose::Arm {
                center: pt(*center),
                end: on_circle(pt(*center), *radius, 0.0),
            },
            Mechanism::Rocker {
                center,
                radius,
                angles,
            } => Pose::Arm {
                center: pt(*center),
                end: on_circle(pt(*center), *radius, 0.5 * (angles[0] + angles[1])),
            },
            Mechanism::Slider {
                point,
                direction,
                extent,
            } => {
                let (p, d) = (pt(*point), Vector2::new(direction[0], direction[1]));
                Pose::Slider {
                    rail: [p + d * extent[0], p + d * extent[1]],
                    block: p + d * (0.5 * (extent[0] + extent[1])),
                    direction: *direction,
                }
            }
            Mechanism::Trammel {
                center,
                semi_axes,
                angle,
            } => {
                let c = pt(*center);
                let u = Vector2::new(angle.cos(), angle.sin());
                let v = Vector2::new(-u.y, u.x);
                Pose::Trammel {
                    center: c,
                    axes: [
                        [c - u * semi_axes[0], c + u * semi_axes[0]],
                        [c - v * semi_axes[1], c + v * semi_axes[1]],
                    ],
                }
            }
            Mechanism::ConicGenerator {
                origin,
                angle,
                scale,
                ..
            } => Pose::Conic {
                origin: pt(*origin),
                x_axis: on_circle(pt(*origin), *scale, *angle),
            },
            // The revolute ones have their general form above, unless they do not assemble.
            _ => return None,
        })
    }
}

/// The name of each moving link of `linkage` ([`Linkage::bodies`], in that order), as the
/// DXF's layers and the SVG's classes call them: `crank` (the link the crank turns),
/// `rocker`, `rocker-2`, ... (the other links on a fixed pivot) and `coupler`,
/// `coupler-2`, ... (the floating ones), each numbered in solving order.
pub(crate) fn body_names(linkage: &Linkage, bodies: &[Vec<usize>]) -> Vec<String> {
    let (mut rockers, mut couplers) = (0, 0);
    let numbered = |base: &str, k: usize| match k {
        1 => base.to_string(),
        k => format!("{base}-{k}"),
    };
    bodies
        .iter()
        .map(|joints| {
            if linkage.crank.iter().all(|j| joints.contains(j)) {
                "crank".to_string()
            } else if joints.iter().any(|j| linkage.fixed.contains(j)) {
                rockers += 1;
                numbered("rocker", rockers)
            } else {
                couplers += 1;
                numbered("coupler", couplers)
            }
        })
        .collect()
}

/// The curve `linkage`'s point traces along its circuit ([`Linkage::circuit`], `samples`
/// steps of the crank per turn) and whether it closes: the crank turned fully round, or
/// the trace came back to its reference (its end within two of its steps of its start).
/// `None` when the linkage does not assemble at its reference.
pub(crate) fn linkage_curve(linkage: &Linkage, samples: usize) -> Option<(Vec<Point>, bool)> {
    let trace = linkage.circuit(samples)?;
    let points = trace.points(linkage.point);
    let step = points
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .fold(0.0, f64::max);
    let closed = trace.full_rotation
        || match (points.first(), points.last()) {
            (Some(a), Some(b)) => points.len() > 2 && (b - a).norm() <= 2.0 * step,
            _ => false,
        };
    Some((points, closed))
}

/// `linkage` at its reference, back to front: its links (bars, and plates of three or more
/// joints), then its fixed pivots, moving joints and traced point.
fn linkage_shapes(linkage: &Linkage) -> Vec<Shape> {
    let at = |i: usize| pt(linkage.joints[i]);
    let mut shapes: Vec<Shape> = linkage
        .bodies()
        .iter()
        .map(|joints| match joints[..] {
            [a, b] => Shape::Link(at(a), at(b)),
            _ => Shape::Plate(convex_hull(
                &joints.iter().map(|&j| at(j)).collect::<Vec<_>>(),
            )),
        })
        .collect();
    shapes.extend(linkage.fixed.iter().map(|&j| Shape::Ground(at(j))));
    shapes.extend(
        (0..linkage.joints.len())
            .filter(|j| !linkage.fixed.contains(j) && *j != linkage.point)
            .map(|j| Shape::Joint(at(j))),
    );
    shapes.push(Shape::Tracer(at(linkage.point)));
    shapes
}

/// The mechanism at one pose, drawn back to front: links, then pivots, then joints.
fn pose(mechanism: &Mechanism) -> Vec<Shape> {
    let Some(pose) = Pose::of(mechanism) else {
        return Vec::new();
    };
    let shapes = match pose {
        Pose::Linkage(linkage) => linkage_shapes(&linkage),
        Pose::Arm { center, end } => {
            vec![
                Shape::Link(center, end),
                Shape::Ground(center),
                Shape::Tracer(end),
            ]
        }
        Pose::Slider {
            rail: [from, to],
            block,
            direction,
        } => vec![
            Shape::Rail(from, to),
            Shape::Block(block, direction),
            Shape::Tracer(block),
        ],
        Pose::Trammel {
            center,
            axes: [[a0, a1], [b0, b1]],
        } => vec![
            Shape::Axis(a0, a1),
            Shape::Axis(b0, b1),
            Shape::Origin(center),
        ],
        Pose::Conic { origin, .. } => vec![Shape::Origin(origin)],
    };
    shapes.into_iter().filter(Shape::is_finite).collect()
}

/// What a drawing shows of one result: a library mechanism (a revolute one drawn from its
/// general form), or any revolute linkage in the general form (a motion answer's
/// mechanism, a six-bar).
#[derive(Clone, Debug)]
pub enum Drawable {
    /// A path answer's mechanism.
    Mechanism(Mechanism),
    /// A linkage in the general form, drawn at its reference.
    Linkage(Linkage),
}

/// A traced curve and whether it closes.
type Traced = (Vec<Point>, bool);

impl Drawable {
    /// The curve the drawing traces (about `samples` steps) and whether it closes: a
    /// linkage's along its circuit ([`Linkage::circuit`]), a mechanism's as
    /// [`Mechanism::curve`] gives it (a revolute one's from its general form).
    pub fn curve(&self, samples: usize) -> Option<(Vec<Point>, bool)> {
        self.drawn(samples).map(|(curve, _)| curve)
    }

    /// The traced curve (`samples` steps) and whether it closes, and the shapes at the
    /// drawn pose; `None` without a curve.
    fn drawn(&self, samples: usize) -> Option<(Traced, Vec<Shape>)> {
        match self {
            Drawable::Mechanism(mechanism) => match of_mechanism(mechanism) {
                Some(linkage) => Drawable::Linkage(linkage).drawn(samples),
                None => Some((mechanism.curve(samples)?, pose(mechanism))),
            },
            Drawable::Linkage(linkage) => {
                let curve = linkage_curve(linkage, samples)?;
                let shapes = linkage_shapes(linkage)
                    .into_iter()
                    .filter(Shape::is_finite)
                    .collect();
                Some((curve, shapes))
            }
        }
    }
}

/// One result as drawn.
struct Drawn<'a> {
    /// Position in the result list (picks the colour).
    index: usize,
    label: &'a str,
    /// The finite points of its curve.
    curve: Vec<Point>,
    closed: bool,
    shapes: Vec<Shape>,
}

/// The results that have a curve, and the frame fitted to them and the task.
fn layout<'a>(task: &[Point], results: &'a [(String, Drawable)]) -> (Vec<Drawn<'a>>, Viewport) {
    let drawn: Vec<Drawn> = results
        .iter()
        .enumerate()
        .filter_map(|(index, (label, drawable))| {
            let ((curve, closed), shapes) = drawable.drawn(CURVE_SAMPLES)?;
            let curve: Vec<Point> = curve.into_iter().filter(finite).collect();
            (!curve.is_empty()).then(|| Drawn {
                index,
                label,
                curve,
                closed,
                shapes,
            })
        })
        .collect();
    let points = task.iter().copied().chain(drawn.iter().flat_map(|d| {
        d.curve
            .iter()
            .copied()
            .chain(d.shapes.iter().flat_map(Shape::points))
    }));
    let frame = Viewport::fit(
        points,
        [PAD, PAD + TITLE_HEIGHT],
        [PLOT_WIDTH, PLOT_MAX_HEIGHT],
    );
    (drawn, frame)
}

/// The frame [`path_svg`] draws `task` and `results` in.
pub fn path_frame(task: &[Point], results: &[(String, Mechanism)]) -> Viewport {
    layout(task, &drawables(results)).1
}

/// The frame [`drawing_svg`] draws `task` and `results` in.
pub fn drawing_frame(task: &[Point], results: &[(String, Drawable)]) -> Viewport {
    layout(task, results).1
}

fn drawables(results: &[(String, Mechanism)]) -> Vec<(String, Drawable)> {
    results
        .iter()
        .map(|(label, m)| (label.clone(), Drawable::Mechanism(m.clone())))
        .collect()
}

/// A standalone SVG document showing how `results` fit the path `task` (`closed` if the
/// task is a closed path).
///
/// * The task points as black dots, joined by a thin polyline (closed if `closed`).
/// * Each result's curve ([`Mechanism::curve`]) as one `<path>` in its own colour, with a
///   legend entry showing its label; results without a curve are left out.
/// * Each mechanism at one pose, in its colour: a revolute one from its general form at its
///   reference ([`Drawable`]; a four-bar at its circuit's start): each link of two joints
///   as a bar, each of three or more (a coupler triangle `A B P`, a ternary link) as a
///   plate, each fixed pivot with a ground mark, each moving joint as a small circle, the
///   traced point filled; a crank's pivot and link; a rocker's pivot and link to the
///   middle of its arc; a slider's rail and block at mid-stroke; a trammel's centre and
///   dashed axes; a conic generator's frame origin.
/// * A light grid, a scale bar labelled in task units, and a title line.
pub fn path_svg(task: &[Point], closed: bool, results: &[(String, Mechanism)]) -> String {
    drawing_svg(task, closed, &drawables(results))
}

/// [`path_svg`] of any results: library mechanisms and linkages in the general form.
pub fn drawing_svg(task: &[Point], closed: bool, results: &[(String, Drawable)]) -> String {
    let (drawn, frame) = layout(task, results);
    let plot_h = frame.size()[1];
    let width = PLOT_WIDTH + 2.0 * PAD;
    let legend_top = PAD + TITLE_HEIGHT + plot_h + 0.5 * PAD;
    let height = legend_top + LEGEND_ROW * drawn.len() as f64 + PAD;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(
        out,
        r#"<rect width="{width:.0}" height="{height:.0}" fill="white"/>"#
    );
    let task_points: Vec<Point> = task.iter().copied().filter(finite).collect();
    let title = format!(
        "Path task: {} points ({}); {} of {} mechanisms drawn",
        task_points.len(),
        if closed { "closed" } else { "open" },
        drawn.len(),
        results.len()
    );
    let _ = writeln!(
        out,
        r#"<text x="{PAD:.0}" y="{:.0}" font-size="16">{}</text>"#,
        PAD + 16.0,
        escape(&title)
    );
    grid(&mut out, &frame);

    // The task: a thin polyline under everything, its dots on top.
    let coords = polyline(&frame, &task_points);
    if task_points.len() > 1 {
        let element = if closed { "polygon" } else { "polyline" };
        let _ = writeln!(
            out,
            r#"<{element} class="task" points="{coords}" fill="none" stroke="black" stroke-width="0.75"/>"#
        );
    }

    for d in &drawn {
        let colour = PALETTE[d.index % PALETTE.len()];
        let _ = writeln!(
            out,
            r#"<g class="result" stroke="{colour}" fill="none" stroke-linecap="round" stroke-linejoin="round">"#
        );
        let _ = writeln!(
            out,
            r#"<path d="{}" stroke-width="2"/>"#,
            path_data(&frame, &d.curve, d.closed)
        );
        for shape in &d.shapes {
            draw(&mut out, &frame, shape, colour);
        }
        out.push_str("</g>\n");
    }

    out.push_str("<g class=\"task-points\" fill=\"black\">\n");
    for p in &task_points {
        let [x, y] = frame.map(*p);
        let _ = writeln!(out, r#"<circle cx="{x:.2}" cy="{y:.2}" r="2.5"/>"#);
    }
    out.push_str("</g>\n");

    out.push_str("<g class=\"legend\" font-size=\"13\">\n");
    for (row, d) in drawn.iter().enumerate() {
        let colour = PALETTE[d.index % PALETTE.len()];
        let y = legend_top + LEGEND_ROW * (row as f64 + 0.5);
        let _ = writeln!(
            out,
            r#"<line x1="{:.0}" y1="{y:.1}" x2="{:.0}" y2="{y:.1}" stroke="{colour}" stroke-width="3"/>"#,
            PAD,
            PAD + 24.0
        );
        let _ = writeln!(
            out,
            r#"<text x="{:.0}" y="{:.1}" fill="black">{}</text>"#,
            PAD + 32.0,
            y + 4.5,
            escape(d.label)
        );
    }
    out.push_str("</g>\n");
    out.push_str("</svg>\n");
    out
}

/// [`path_svg`] of a path query's three best results, labelled with rank, type and fit.
pub fn path_query_svg(task: &[Point], report: &PathReport) -> String {
    let drawn: Vec<(String, Mechanism)> = report
        .results
        .iter()
        .take(3)
        .map(|r| {
            (
                format!(
                    "{} {} fit {:.3}%",
                    r.rank,
                    r.mechanism.type_name(),
                    100.0 * r.fit_error
                ),
                r.mechanism.clone(),
            )
        })
        .collect();
    path_svg(task, report.query.closed, &drawn)
}

/// [`path_svg`] of a synthesis: the task points, the best design's traced circuit (the one
/// through its mid-range position), and the linkage at that circuit's first sample.
pub fn synthesis_svg(synthesis: &Synthesis) -> String {
    path_svg(
        &synthesis.task_points,
        synthesis.task.closure.closed,
        &synthesis.drawn(),
    )
}

/// A light grid at a round step in task units, and a scale bar of one step.
fn grid(out: &mut String, frame: &Viewport) {
    let [w, h] = frame.size();
    let step = nice_step(w.max(h) / frame.scale() / 8.0);
    let top_left = frame.unmap([frame.offset[0], frame.offset[1]]);
    let bottom_right = frame.unmap([frame.offset[0] + w, frame.offset[1] + h]);
    let _ = writeln!(
        out,
        r##"<g class="grid" stroke="#e4e4e4" stroke-width="0.5">"##
    );
    let _ = writeln!(
        out,
        r##"<rect x="{:.2}" y="{:.2}" width="{w:.2}" height="{h:.2}" fill="none" stroke="#c8c8c8"/>"##,
        frame.offset[0], frame.offset[1]
    );
    let mut x = (top_left.x / step).ceil() * step;
    while x <= bottom_right.x {
        let [px, _] = frame.map(Point::new(x, 0.0));
        let _ = writeln!(
            out,
            r#"<line x1="{px:.2}" y1="{:.2}" x2="{px:.2}" y2="{:.2}"/>"#,
            frame.offset[1],
            frame.offset[1] + h
        );
        x += step;
    }
    let mut y = (bottom_right.y / step).ceil() * step;
    while y <= top_left.y {
        let [_, py] = frame.map(Point::new(0.0, y));
        let _ = writeln!(
            out,
            r#"<line x1="{:.2}" y1="{py:.2}" x2="{:.2}" y2="{py:.2}"/>"#,
            frame.offset[0],
            frame.offset[0] + w
        );
        y += step;
    }
    out.push_str("</g>\n");
    // Scale bar, bottom left inside the plot.
    let (x0, y0) = (frame.offset[0] + 10.0, frame.offset[1] + h - 10.0);
    let x1 = x0 + step * frame.scale();
    let _ = writeln!(
        out,
        r##"<g class="scale" stroke="#555" stroke-width="1.5"><line x1="{x0:.2}" y1="{y0:.2}" x2="{x1:.2}" y2="{y0:.2}"/><line x1="{x0:.2}" y1="{:.2}" x2="{x0:.2}" y2="{:.2}"/><line x1="{x1:.2}" y1="{:.2}" x2="{x1:.2}" y2="{:.2}"/><text x="{:.2}" y="{:.2}" font-size="11" fill="#555" stroke="none" text-anchor="middle">{}</text></g>"##,
        y0 - 4.0,
        y0 + 4.0,
        y0 - 4.0,
        y0 + 4.0,
        0.5 * (x0 + x1),
        y0 - 6.0,
        format_step(step)
    );
}

/// The round number (1, 2 or 5 times a power of ten) nearest above `raw`.
fn nice_step(raw: f64) -> f64 {
    let k = raw.log10().floor();
    let base = 10f64.powf(k);
    let m = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .find(|m| m * base >= raw)
        .unwrap_or(10.0);
    m * base
}

/// `step` with just the decimals it needs.
fn format_step(step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{step:.decimals$}")
}

/// Pixel coordinates `x,y x,y ...` for a `points` attribute.
fn polyline(frame: &Viewport, points: &[Point]) -> String {
    let mut s = String::new();
    for (i, p) in points.iter().enumerate() {
        let [x, y] = frame.map(*p);
        let _ = write!(s, "{}{x:.2},{y:.2}", if i == 0 { "" } else { " " });
    }
    s
}

/// Path data through `points`, closed with `Z` if `closed`.
fn path_data(frame: &Viewport, points: &[Point], closed: bool) -> String {
    let mut s = String::new();
    for (i, p) in points.iter().enumerate() {
        let [x, y] = frame.map(*p);
        let _ = write!(s, "{}{x:.2},{y:.2}", if i == 0 { "M" } else { " L" });
    }
    if closed {
        s.push_str(" Z");
    }
    s
}

/// One shape, in `colour` (the enclosing group's stroke).
fn draw(out: &mut String, frame: &Viewport, shape: &Shape, colour: &str) {
    let line = |out: &mut String, a: [f64; 2], b: [f64; 2], attrs: &str| {
        let _ = writeln!(
            out,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" {attrs}/>"#,
            a[0], a[1], b[0], b[1]
        );
    };
    match shape {
        Shape::Link(a, b) => line(
            out,
            frame.map(*a),
            frame.map(*b),
            r#"class="link" stroke-width="3""#,
        ),
        Shape::Plate(p) => {
            let _ = writeln!(
                out,
                r#"<polygon class="plate" points="{}" fill="{colour}" fill-opacity="0.15" stroke-width="2.5"/>"#,
                polyline(frame, p)
            );
        }
        Shape::Ground(p) => {
            // A triangle standing on a hatched base, the pivot at its apex.
            let [x, y] = frame.map(*p);
            let base = y + 13.0;
            let _ = writeln!(
                out,
                r#"<g class="pivot" stroke-width="1.5"><polygon points="{x:.2},{y:.2} {:.2},{base:.2} {:.2},{base:.2}" fill="white"/>"#,
                x - 8.0,
                x + 8.0
            );
            line(out, [x - 11.0, base], [x + 11.0, base], "");
            for i in 0..5 {
                let hx = x - 10.0 + 5.0 * i as f64;
                line(
                    out,
                    [hx, base],
                    [hx - 4.0, base + 5.0],
                    r#"stroke-width="1""#,
                );
            }
            out.push_str("</g>\n");
            joint(out, [x, y], "fixed");
        }
        Shape::Joint(p) => joint(out, frame.map(*p), "joint"),
        Shape::Tracer(p) => {
            let [x, y] = frame.map(*p);
            let _ = writeln!(
                out,
                r#"<circle class="tracer" cx="{x:.2}" cy="{y:.2}" r="4" fill="{colour}" stroke="white" stroke-width="1"/>"#
            );
        }
        Shape::Axis(a, b) => line(
            out,
            frame.map(*a),
            frame.map(*b),
            r#"stroke-width="1" stroke-dasharray="6 4""#,
        ),
        Shape::Rail(a, b) => line(out, frame.map(*a), frame.map(*b), r#"stroke-width="1.5""#),
        Shape::Block(p, d) => {
            // A 22 × 12 px block along the rail (pixel y is down).
            let [x, y] = frame.map(*p);
            let n = d[0].hypot(d[1]);
            let (ux, uy) = if n > 0.0 {
                (d[0] / n, -d[1] / n)
            } else {
                (1.0, 0.0)
            };
            let (vx, vy) = (-uy, ux);
            let corner = |s: f64, t: f64| {
                format!(
                    "{:.2},{:.2}",
                    x + 11.0 * s * ux + 6.0 * t * vx,
                    y + 11.0 * s * uy + 6.0 * t * vy
                )
            };
            let _ = writeln!(
                out,
                r#"<polygon points="{} {} {} {}" fill="white" stroke-width="2"/>"#,
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0)
            );
        }
        Shape::Origin(p) => {
            let [x, y] = frame.map(*p);
            line(out, [x - 7.0, y], [x + 7.0, y], r#"stroke-width="1.5""#);
            line(out, [x, y - 7.0], [x, y + 7.0], r#"stroke-width="1.5""#);
            let _ = writeln!(
                out,
                r#"<circle cx="{x:.2}" cy="{y:.2}" r="4" stroke-width="1.5"/>"#
            );
        }
    }
}

/// A revolute joint: a small open circle (`class` `fixed` on a ground pivot, `joint` on a
/// moving link).
fn joint(out: &mut String, [x, y]: [f64; 2], class: &str) {
    let _ = writeln!(
        out,
        r#"<circle class="{class}" cx="{x:.2}" cy="{y:.2}" r="3.5" fill="white" stroke-width="1.5"/>"#
    );
}

/// `text` with the XML special characters escaped.
fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::linkage::{FourBar, SixBarKind};
    use crate::library::mechanism::Conic;

    fn four_bar() -> Mechanism {
        let linkage =
            FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981)
                .expect("valid");
        Mechanism::FourBar {
            grashof: linkage.grashof(),
            linkage,
            circuit: 1,
        }
    }

    fn all_kinds() -> Vec<(String, Mechanism)> {
        let mechanisms = [
            four_bar(),
            Mechanism::Crank {
                center: [1.0, 2.0],
                radius: 3.0,
            },
            Mechanism::Rocker {
                center: [0.0, 0.0],
                radius: 5.0,
                angles: [0.2, 1.4],
            },
            Mechanism::Slider {
                point: [2.0, -1.0],
                direction: [0.6, 0.8],
                extent: [-4.0, 4.0],
            },
            Mechanism::Trammel {
                center: [3.0, 3.0],
                semi_axes: [4.0, 2.0],
                angle: 0.3,
            },
            Mechanism::ConicGenerator {
                conic: Conic::Parabola { range: [-1.0, 1.5] },
                origin: [-2.0, 1.0],
                angle: 0.5,
                scale: 2.0,
            },
        ];
        mechanisms
            .into_iter()
            .enumerate()
            .map(|(i, m)| (format!("{} {} fit 0.{i}1%", i + 1, m.type_name()), m))
            .collect()
    }

    fn task() -> Vec<Point> {
        (0..12)
            .map(|i| {
                let t = i as f64 * 0.5;
                Point::new(3.0 * t.cos(), 2.0 * t.sin())
            })
            .collect()
    }

    fn well_formed(svg: &str) {
        assert!(svg.starts_with("<svg"), "{svg}");
        assert!(svg.trim_end().ends_with("</svg>"));
        let opened = svg.matches("<g>").count() + svg.matches("<g ").count();
        assert_eq!(opened, svg.matches("</g>").count());
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn svg_draws_every_kind_with_its_legend() {
        let results = all_kinds();
        let svg = path_svg(&task(), true, &results);
        well_formed(&svg);
        assert_eq!(svg.matches("<path").count(), results.len());
        for (label, _) in &results {
            assert!(svg.contains(&escape(label)), "{label}");
        }
        assert!(svg.contains("<polygon class=\"task\""));
        assert_eq!(svg.matches("class=\"pivot\"").count(), 2 + 1 + 1);
    }

    #[test]
    fn svg_escapes_labels() {
        let results = vec![("1 <four-bar> & co \"best\"".to_string(), four_bar())];
        let svg = path_svg(&task(), false, &results);
        well_formed(&svg);
        assert!(svg.contains("1 &lt;four-bar&gt; &amp; co &quot;best&quot;"));
        assert!(!svg.contains("<four-bar>"));
        assert!(svg.contains("<polyline class=\"task\""));
    }

    #[test]
    fn svg_handles_empty_and_degenerate_input() {
        let svg = path_svg(&task(), true, &[]);
        well_formed(&svg);
        assert_eq!(svg.matches("<path").count(), 0);
        assert_eq!(svg.matches("r=\"2.5\"").count(), task().len());

        well_formed(&path_svg(&[], false, &[]));
        well_formed(&path_svg(&[Point::new(1.0, 1.0)], false, &[]));

        // A four-bar that cannot be assembled has no curve; non-finite points are left out.
        let stuck = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(10.0, 0.0)],
            1.0,
            1.0,
            1.0,
            [0.5, 0.5],
        )
        .expect("valid");
        let results = vec![
            (
                "stuck".to_string(),
                Mechanism::FourBar {
                    grashof: stuck.grashof(),
                    linkage: stuck,
                    circuit: 0,
                },
            ),
            (
                "nan".to_string(),
                Mechanism::Crank {
                    center: [f64::NAN, 0.0],
                    radius: 1.0,
                },
            ),
            ("crank".to_string(), all_kinds()[1].1.clone()),
        ];
        let mut points = task();
        points.push(Point::new(f64::NAN, f64::INFINITY));
        let svg = path_svg(&points, true, &results);
        well_formed(&svg);
        assert_eq!(svg.matches("<path").count(), 1);
        assert!(!svg.contains("stuck") && !svg.contains(">nan<"));
    }

    #[test]
    fn svg_four_bar_pivots_are_at_the_ground_points() {
        let results = vec![("four-bar".to_string(), four_bar())];
        let task = task();
        let frame = path_frame(&task, &results);
        let svg = path_svg(&task, true, &results);
        let Mechanism::FourBar { linkage, .. } = &results[0].1 else {
            unreachable!()
        };
        for g in linkage.ground {
            let [x, y] = frame.map(g);
            let at = format!(r#"<circle class="fixed" cx="{x:.2}" cy="{y:.2}""#);
            assert!(svg.contains(&at), "{at}");
        }
    }

    /// The `(cx, cy)` of every `<circle>` of `class`.
    fn centres(svg: &str, class: &str) -> Vec<[f64; 2]> {
        let number = |s: &str, key: &str| -> f64 {
            let from = s.find(key).expect("the attribute") + key.len();
            let rest = &s[from..];
            rest[..rest.find('"').expect("closed")]
                .parse()
                .expect("a number")
        };
        svg.lines()
            .filter(|l| l.starts_with(&format!(r#"<circle class="{class}""#)))
            .map(|l| [number(l, r#"cx=""#), number(l, r#"cy=""#)])
            .collect()
    }

    #[test]
    fn six_bars_draw_bars_plates_pivots_and_joints_from_their_general_form() {
        for six_bar in crate::kinematics::linkage::fixtures::six_bars() {
            let linkage = six_bar.to_linkage().expect("assembles");
            let results = vec![(
                six_bar.kind.name().to_string(),
                Drawable::Linkage(linkage.clone()),
            )];
            let svg = drawing_svg(&task(), true, &results);
            well_formed(&svg);
            let frame = drawing_frame(&task(), &results);
            let (plates, bars) = match six_bar.kind {
                SixBarKind::StephensonIii => (2, 3),
                SixBarKind::WattI => (3, 2),
            };
            assert_eq!(svg.matches(r#"class="plate""#).count(), plates);
            assert_eq!(svg.matches(r#"class="link""#).count(), bars);
            assert_eq!(svg.matches("<path").count(), 1);
            let placed = |class: &str, joints: Vec<usize>| {
                let mut want: Vec<[f64; 2]> = joints
                    .iter()
                    .map(|&j| frame.map(pt(linkage.joints[j])))
                    .collect();
                let mut got = centres(&svg, class);
                let key =
                    |a: &[f64; 2], b: &[f64; 2]| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]));
                want.sort_by(key);
                got.sort_by(key);
                assert_eq!(got.len(), want.len(), "{class}");
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g[0] - w[0]).abs() <= 0.005 && (g[1] - w[1]).abs() <= 0.005,
                        "{class}: {g:?} {w:?}"
                    );
                }
            };
            placed("fixed", linkage.fixed.clone());
            placed(
                "joint",
                (0..8)
                    .filter(|j| !linkage.fixed.contains(j) && *j != 7)
                    .collect(),
            );
            placed("tracer", vec![7]);
        }
    }

    #[test]
    fn a_four_bar_is_drawn_from_its_general_form() {
        let results = vec![("four-bar".to_string(), four_bar())];
        let svg = path_svg(&task(), true, &results);
        let linkage = of_mechanism(&results[0].1).expect("assembles");
        let general = drawing_svg(
            &task(),
            true,
            &[("four-bar".to_string(), Drawable::Linkage(linkage))],
        );
        assert_eq!(svg, general);
        assert_eq!(svg.matches(r#"class="plate""#).count(), 1);
        assert_eq!(svg.matches(r#"class="link""#).count(), 2);
        assert_eq!(centres(&svg, "fixed").len(), 2);
        assert_eq!(centres(&svg, "joint").len(), 2);
        assert_eq!(centres(&svg, "tracer").len(), 1);
    }

    #[test]
    fn svg_frame_flips_y_and_keeps_the_aspect() {
        let points = [Point::new(0.0, 0.0), Point::new(4.0, 2.0)];
        let frame = Viewport::fit(points, [10.0, 20.0], [400.0, 400.0]);
        let ([x0, y0], [x1, y1]) = (frame.map(points[0]), frame.map(points[1]));
        assert!(x1 > x0 && y1 < y0, "y is up");
        assert!(((x1 - x0) / (y0 - y1) - 2.0).abs() < 1e-12, "equal aspect");
        let [w, h] = frame.size();
        assert!((w - 400.0).abs() < 1e-9 && h < 400.0);
        assert!(x0 > 10.0 && y1 > 20.0 && y0 < 20.0 + h, "margin");
        let back = frame.unmap(frame.map(Point::new(1.5, -0.5)));
        assert!((back - Point::new(1.5, -0.5)).norm() < 1e-12);
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(format_step(0.05), "0.05");
        assert_eq!(format_step(20.0), "20");
    }
}
