//! A DXF drawing of one placed mechanism, to take it into CAD: each moving link as a plate
//! outline with a hole at each of its joints, one layer per link, and the traced curve.
//!
//! A revolute mechanism is drawn from its general form ([`Linkage`]) alone, at its
//! reference (a path answer's four-bar at its circuit's start, as its SVG drawing shows
//! it, [`super::svg`]); the others at the pose their SVG drawing shows: a crank at angle
//! 0, a rocker at the middle of its arc, a slider at mid-stroke. Lengths are the task's
//! units; the file says nothing about units (`$INSUNITS` 0, unitless). Hole radius and
//! plate half-width are fractions of the mechanism's size (its longest link), so the
//! drawing reads the same at any scale.
//!
//! The file is ASCII DXF, AutoCAD 2000 (`AC1015`). Layers, each drawn only when used:
//!
//! * `ground`: the holes at the fixed pivots; a trammel's axes and centre, a conic
//!   generator's frame (its origin and unit x-axis).
//! * one layer per moving link of a revolute mechanism ([`Linkage::bodies`]), named as
//!   [`super::svg`] names them: `crank` (the link the crank turns), `rocker`, `rocker-2`,
//!   ... (the other links on a fixed pivot), `coupler`, `coupler-2`, ... (the floating
//!   ones) — a four-bar's `crank`, `coupler`, `rocker`. Each holds the link's plate (a
//!   stadium around a link of two joints, a rounded outline around the convex hull of a
//!   ternary or larger link: a coupler triangle `A B P`) and a hole at each of its joints,
//!   so each layer is the part as it is cut.
//! * `crank`, `rocker` of a lone crank or rocker: its plate and the hole at its moving end.
//! * `rail`, `slider`: a slider's stroke as a line; its block and pin hole.
//! * `coupler-curve`: the curve the point traces (a revolute mechanism's re-simulated from
//!   its general form, [`Linkage::circuit`]; the others' [`Mechanism::fit_curve`]), a
//!   polyline, closed when the curve is.
//! * `task`: the task's points, when the drawing is of an answer to one
//!   ([`drawable_dxf`]), each a `POINT` at its exact coordinates.
//!
//! Outlines are closed `LWPOLYLINE`s whose rounded ends are bulges, holes are `CIRCLE`s,
//! rails and frame marks `LINE`s.

use dxf::entities::{Circle, Entity, EntityType, Line, LwPolyline, ModelPoint};
use dxf::enums::AcadVersion;
use dxf::tables::Layer;
use dxf::{Color, Drawing, LwPolylineVertex};
use nalgebra::Vector2;

use super::svg::{body_names, linkage_curve, Drawable, Pose};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;
use crate::library::mechanism::{Conic, Mechanism, FIT_SAMPLES};

/// Hole radius, as a fraction of the mechanism's size.
const HOLE: f64 = 0.02;
/// Plate half-width (the outline's distance from the centres of its holes), as a fraction
/// of the mechanism's size.
const PLATE: f64 = 0.05;

/// The named layers, in the order the file lists them, with their AutoCAD colour index; a
/// linkage's further links (`rocker-2`, `coupler-2`, ...) follow in the order they are
/// drawn, coloured from [`MORE_COLOURS`].
const LAYERS: [(&str, u8); 8] = [
    ("ground", 8),
    ("crank", 1),
    ("coupler", 3),
    ("rocker", 5),
    ("rail", 8),
    ("slider", 4),
    ("coupler-curve", 6),
    ("task", 7),
];

/// AutoCAD colour indices for the layers not in [`LAYERS`], cycled.
const MORE_COLOURS: [u8; 5] = [2, 30, 140, 200, 94];

/// One entity of the drawing, in task coordinates.
enum Item {
    /// A circle: centre and radius.
    Circle(Point, f64),
    /// A point.
    Point(Point),
    /// A line segment.
    Line(Point, Point),
    /// A polyline: each vertex with the bulge of the segment after it (`tan` of a quarter
    /// of its arc's angle, positive counter-clockwise), and whether it is closed.
    Polyline(Vec<(Point, f64)>, bool),
}

impl Item {
    fn points(&self) -> Vec<Point> {
        match self {
            Item::Circle(c, _) | Item::Point(c) => vec![*c],
            Item::Line(a, b) => vec![*a, *b],
            Item::Polyline(v, _) => v.iter().map(|(p, _)| *p).collect(),
        }
    }

    fn is_finite(&self) -> bool {
        let numbers = match self {
            Item::Circle(_, r) => vec![*r],
            Item::Polyline(v, _) => v.iter().map(|(_, b)| *b).collect(),
            Item::Line(..) | Item::Point(_) => Vec::new(),
        };
        numbers.iter().all(|x| x.is_finite())
            && self
                .points()
                .iter()
                .all(|p| p.x.is_finite() && p.y.is_finite())
    }

    fn entity(&self, layer: &str) -> Entity {
        let at = |p: Point| dxf::Point::new(p.x, p.y, 0.0);
        let mut entity = Entity::new(match self {
            Item::Circle(c, r) => EntityType::Circle(Circle::new(at(*c), *r)),
            Item::Line(a, b) => EntityType::Line(Line::new(at(*a), at(*b))),
            Item::Point(p) => EntityType::ModelPoint(ModelPoint::new(at(*p))),
            Item::Polyline(vertices, closed) => {
                let mut poly = LwPolyline::default();
                poly.set_is_closed(*closed);
                poly.vertices = vertices
                    .iter()
                    .map(|(p, bulge)| LwPolylineVertex {
                        x: p.x,
                        y: p.y,
                        bulge: *bulge,
                        ..Default::default()
                    })
                    .collect();
                EntityType::LwPolyline(poly)
            }
        });
        entity.common.layer = layer.to_string();
        // Line weight by layer (DXF code 370, -1).
        entity.common.lineweight_enum_value = -1;
        entity
    }
}

/// The DXF text of `mechanism` at its drawn pose (see the [module](self) documentation).
///
/// Errors with [`Error::InvalidMechanism`] when a length is zero, negative or not finite,
/// a coordinate or angle is not finite, a four-bar does not assemble on its circuit, or
/// the drawing would have a coordinate that is not finite.
pub fn mechanism_dxf(mechanism: &Mechanism) -> Result<String> {
    encode(&mechanism_items(mechanism)?)
}

/// The DXF text of a revolute linkage in the general form at its reference (see the
/// [module](self) documentation): what [`mechanism_dxf`] draws of any revolute answer.
///
/// Errors with [`Error::InvalidMechanism`] when the form is invalid
/// ([`Linkage::validate`]), does not assemble at its reference, or would have a coordinate
/// that is not finite.
pub fn linkage_dxf(linkage: &Linkage) -> Result<String> {
    encode(&checked_linkage_items(linkage)?)
}

/// The DXF text of `drawable` ([`linkage_dxf`] of a linkage, [`mechanism_dxf`] of a
/// mechanism, which draws a revolute one from its general form too) with the task's
/// `points` on the `task` layer. Errors as those do, and when a point is not finite.
pub fn drawable_dxf(drawable: &Drawable, points: &[Point]) -> Result<String> {
    let mut items = match drawable {
        Drawable::Mechanism(mechanism) => mechanism_items(mechanism)?,
        Drawable::Linkage(linkage) => checked_linkage_items(linkage)?,
    };
    if let Some(i) = points
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(Error::InvalidMechanism(format!(
            "cannot draw the task: its point {} is not finite",
            i + 1
        )));
    }
    items.extend(points.iter().map(|&p| ("task".to_string(), Item::Point(p))));
    encode(&items)
}

/// [`items`] of `mechanism`, every coordinate checked finite.
fn mechanism_items(mechanism: &Mechanism) -> Result<Vec<(String, Item)>> {
    let items = items(mechanism)?;
    if !items.iter().all(|(_, item)| item.is_finite()) {
        return Err(invalid(
            mechanism,
            "its drawing has coordinates that are not finite",
        ));
    }
    Ok(items)
}

/// [`linkage_items`] of a validated `linkage`, every coordinate checked finite.
fn checked_linkage_items(linkage: &Linkage) -> Result<Vec<(String, Item)>> {
    let bad =
        |problem: String| Error::InvalidMechanism(format!("cannot draw the linkage: {problem}"));
    linkage.validate().map_err(|e| bad(e.to_string()))?;
    let items = linkage_items(linkage).map_err(bad)?;
    if !items.iter().all(|(_, item)| item.is_finite()) {
        return Err(bad("its drawing has coordinates that are not finite".into()));
    }
    Ok(items)
}

/// The drawing of `items` as DXF text.
fn encode(items: &[(String, Item)]) -> Result<String> {
    let mut drawing = Drawing::new();
    drawing.header.version = AcadVersion::R2000;
    let (lo, hi) = extents(items);
    drawing.header.minimum_drawing_extents = dxf::Point::new(lo.x, lo.y, 0.0);
    drawing.header.maximum_drawing_extents = dxf::Point::new(hi.x, hi.y, 0.0);
    let mut layers: Vec<(String, u8)> = LAYERS
        .iter()
        .filter(|(name, _)| items.iter().any(|(layer, _)| layer == name))
        .map(|&(name, colour)| (name.to_string(), colour))
        .collect();
    for (layer, _) in items {
        if !layers.iter().any(|(name, _)| name == layer) {
            let colour =
                MORE_COLOURS[(layers.len() - LAYERS.len().min(layers.len())) % MORE_COLOURS.len()];
            layers.push((layer.clone(), colour));
        }
    }
    for (name, colour) in layers {
        drawing.add_layer(Layer {
            name,
            color: Color::from_index(colour),
            ..Default::default()
        });
    }
    for (layer, item) in items {
        drawing.add_entity(item.entity(layer));
    }
    let mut out = Vec::new();
    drawing
        .save(&mut out)
        .map_err(|e| Error::Plot(format!("cannot encode the DXF drawing: {e}")))?;
    String::from_utf8(out)
        .map_err(|e| Error::Plot(format!("the DXF drawing is not UTF-8 text: {e}")))
}

fn invalid(mechanism: &Mechanism, problem: &str) -> Error {
    Error::InvalidMechanism(format!(
        "cannot draw the {}: {problem}",
        mechanism.type_name()
    ))
}

/// Every entity of a linkage in the general form with its layer, back to front: plates,
/// then holes, then the curve; an error saying what is wrong.
fn linkage_items(linkage: &Linkage) -> std::result::Result<Vec<(String, Item)>, String> {
    let (curve, closed) = linkage_curve(linkage, FIT_SAMPLES)
        .ok_or_else(|| "it does not assemble at its reference".to_string())?;
    let at = |i: usize| Point::new(linkage.joints[i][0], linkage.joints[i][1]);
    let bodies = linkage.bodies();
    let spread = |joints: &[usize]| {
        joints
            .iter()
            .flat_map(|&i| joints.iter().map(move |&j| (at(i) - at(j)).norm()))
            .fold(0.0, f64::max)
    };
    let size = bodies
        .iter()
        .map(|b| spread(b))
        .fold(spread(&linkage.fixed), f64::max);
    if !(size.is_finite() && size > 0.0) {
        return Err(format!(
            "its size (longest link) {size} must be positive and finite"
        ));
    }
    let (hole, plate) = (HOLE * size, PLATE * size);
    let names = body_names(linkage, &bodies);
    let mut items: Vec<(String, Item)> = bodies
        .iter()
        .zip(&names)
        .map(|(joints, name)| {
            let corners: Vec<Point> = joints.iter().map(|&j| at(j)).collect();
            (
                name.clone(),
                Item::Polyline(rounded_hull(&corners, plate), true),
            )
        })
        .collect();
    items.extend(
        linkage
            .fixed
            .iter()
            .map(|&j| ("ground".to_string(), Item::Circle(at(j), hole))),
    );
    for (joints, name) in bodies.iter().zip(&names) {
        items.extend(
            joints
                .iter()
                .map(|&j| (name.clone(), Item::Circle(at(j), hole))),
        );
    }
    let curve = curve.into_iter().map(|p| (p, 0.0)).collect();
    items.push(("coupler-curve".to_string(), Item::Polyline(curve, closed)));
    Ok(items)
}

/// Every entity with its layer, back to front: plates, then holes, then the curve.
fn items(mechanism: &Mechanism) -> Result<Vec<(String, Item)>> {
    check(mechanism)?;
    let pose = Pose::of(mechanism)
        .ok_or_else(|| invalid(mechanism, "it does not assemble on its circuit"))?;
    if let Pose::Linkage(linkage) = &pose {
        return linkage_items(linkage).map_err(|problem| invalid(mechanism, &problem));
    }
    let (curve, closed) = mechanism
        .fit_curve()
        .ok_or_else(|| invalid(mechanism, "it traces no curve"))?;
    let size = match &pose {
        Pose::Linkage(_) => 0.0,
        Pose::Arm { center, end } => (end - center).norm(),
        Pose::Slider {
            rail: [from, to], ..
        } => (to - from).norm(),
        Pose::Trammel {
            axes: [major, _], ..
        } => (major[1] - major[0]).norm(),
        Pose::Conic { .. } => {
            let (lo, hi) = bounds(curve.iter().copied());
            (hi - lo).norm()
        }
    };
    if !(size.is_finite() && size > 0.0) {
        return Err(invalid(
            mechanism,
            &format!("its size (longest link) {size} must be positive and finite"),
        ));
    }
    let (hole, plate) = (HOLE * size, PLATE * size);
    let outline = |points: &[Point]| Item::Polyline(rounded_hull(points, plate), true);
    let items = match pose {
        Pose::Linkage(_) => Vec::new(),
        Pose::Arm { center, end } => {
            let layer = match mechanism {
                Mechanism::Rocker { .. } => "rocker",
                _ => "crank",
            };
            vec![
                (layer, outline(&[center, end])),
                ("ground", Item::Circle(center, hole)),
                (layer, Item::Circle(end, hole)),
            ]
        }
        Pose::Slider {
            rail: [from, to],
            block,
            ..
        } => {
            let u = (to - from) / (to - from).norm();
            let v = Vector2::new(-u.y, u.x);
            let corner = |s: f64, t: f64| (block + u * (2.0 * plate * s) + v * (plate * t), 0.0);
            let outline = vec![
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            ];
            vec![
                ("rail", Item::Line(from, to)),
                ("slider", Item::Polyline(outline, true)),
                ("slider", Item::Circle(block, hole)),
            ]
        }
        Pose::Trammel {
            center,
            axes: [[a0, a1], [b0, b1]],
        } => vec![
            ("ground", Item::Line(a0, a1)),
            ("ground", Item::Line(b0, b1)),
            ("ground", Item::Circle(center, hole)),
        ],
        Pose::Conic { origin, x_axis } => vec![
            ("ground", Item::Line(origin, x_axis)),
            ("ground", Item::Circle(origin, hole)),
        ],
    };
    let curve = curve.into_iter().map(|p| (p, 0.0)).collect();
    let mut items: Vec<(String, Item)> = items
        .into_iter()
        .map(|(layer, item)| (layer.to_string(), item))
        .collect();
    items.push(("coupler-curve".to_string(), Item::Polyline(curve, closed)));
    Ok(items)
}

/// Errors unless `mechanism` is valid ([`Mechanism::validated`]) and has something to
/// draw: a slider's stroke and a conic's arc of positive length.
fn check(mechanism: &Mechanism) -> Result<()> {
    mechanism.clone().validated().map_err(|e| match e {
        Error::InvalidMechanism(problem) => invalid(mechanism, &problem),
        e => e,
    })?;
    let width = match mechanism {
        Mechanism::Slider { extent, .. } => ("stroke", extent),
        Mechanism::ConicGenerator {
            conic: Conic::Parabola { range } | Conic::Hyperbola { range, .. },
            ..
        } => ("range width", range),
        _ => return Ok(()),
    };
    match (width.1[1] - width.1[0]).abs() {
        w if w > 0.0 && w.is_finite() => Ok(()),
        w => Err(invalid(
            mechanism,
            &format!("{} {w} must be positive and finite", width.0),
        )),
    }
}

/// The least and greatest coordinates of `points` (infinite when there are none).
pub(crate) fn bounds(points: impl IntoIterator<Item = Point>) -> (Point, Point) {
    let (mut lo, mut hi) = (
        Point::new(f64::INFINITY, f64::INFINITY),
        Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for p in points {
        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    (lo, hi)
}

/// The drawing's extents: the items' points, widened by the largest circle radius and
/// the largest sagitta of a polyline's arcs.
fn extents(items: &[(String, Item)]) -> (Point, Point) {
    let (lo, hi) = bounds(items.iter().flat_map(|(_, item)| item.points()));
    let reach = items
        .iter()
        .map(|(_, item)| match item {
            Item::Circle(_, r) => *r,
            Item::Polyline(v, _) => (0..v.len())
                .map(|i| 0.5 * v[i].1.abs() * (v[(i + 1) % v.len()].0 - v[i].0).norm())
                .fold(0.0, f64::max),
            Item::Line(..) | Item::Point(_) => 0.0,
        })
        .fold(0.0, f64::max);
    let margin = Vector2::new(reach, reach);
    (lo - margin, hi + margin)
}

/// The outline at distance `r` around the convex hull of `points`, counter-clockwise:
/// straight sides parallel to the hull's, joined by arcs of radius `r` about its corners
/// (a stadium around two points, a rounded triangle around three, a circle around one).
fn rounded_hull(points: &[Point], r: f64) -> Vec<(Point, f64)> {
    let hull = convex_hull(points);
    let n = hull.len();
    match n {
        0 => Vec::new(),
        1 => vec![
            (hull[0] + Vector2::new(r, 0.0), 1.0),
            (hull[0] - Vector2::new(r, 0.0), 1.0),
        ],
        _ => {
            // Outward normal of the side from corner `i` to the next.
            let normal = |i: usize| {
                let d = hull[(i + 1) % n] - hull[i];
                Vector2::new(d.y, -d.x) / d.norm()
            };
            let mut out = Vec::with_capacity(2 * n);
            for (i, &corner) in hull.iter().enumerate() {
                let (before, after) = (normal((i + n - 1) % n), normal(i));
                // The hull is convex: every corner turns left, by at most a half turn.
                let turn = before.perp(&after).atan2(before.dot(&after)).abs();
                out.push((corner + before * r, (0.25 * turn).tan()));
                out.push((corner + after * r, 0.0));
            }
            out
        }
    }
}

/// The corners of the convex hull of `points`, counter-clockwise, without repeated or
/// collinear points (Andrew's monotone chain).
pub(crate) fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    if sorted.len() < 3 {
        return sorted;
    }
    let cross = |o: Point, a: Point, b: Point| (a - o).perp(&(b - o));
    let mut hull: Vec<Point> = Vec::with_capacity(2 * sorted.len());
    for pass in [
        &sorted[..],
        &sorted.iter().rev().copied().collect::<Vec<_>>()[..],
    ] {
        let start = hull.len();
        for &p in pass {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;
    use std::io::Cursor;

    use dxf::entities::LwPolyline;
    use num_complex::Complex64;

    use super::*;
    use crate::kinematics::geom::{from_complex, to_complex};
    use crate::kinematics::linkage::fixtures::six_bars;
    use crate::kinematics::linkage::{FourBar, SixBarKind};

    fn load(text: &str) -> Drawing {
        Drawing::load(&mut Cursor::new(text.as_bytes())).expect("the text reads back as DXF")
    }

    fn drawing(mechanism: &Mechanism) -> Drawing {
        let text = mechanism_dxf(mechanism).expect("drawable");
        assert!(text.contains("AC1015"), "AutoCAD 2000");
        let d = load(&text);
        all_finite(&d);
        d
    }

    fn layers(d: &Drawing) -> BTreeSet<String> {
        d.entities().map(|e| e.common.layer.clone()).collect()
    }

    fn xy(p: &dxf::Point) -> Point {
        Point::new(p.x, p.y)
    }

    /// `(layer, centre, radius)` of every circle.
    fn circles(d: &Drawing) -> Vec<(String, Point, f64)> {
        d.entities()
            .filter_map(|e| match &e.specific {
                EntityType::Circle(c) => Some((e.common.layer.clone(), xy(&c.center), c.radius)),
                _ => None,
            })
            .collect()
    }

    fn polylines<'a>(d: &'a Drawing, layer: &str) -> Vec<&'a LwPolyline> {
        d.entities()
            .filter(|e| e.common.layer == layer)
            .filter_map(|e| match &e.specific {
                EntityType::LwPolyline(p) => Some(p),
                _ => None,
            })
            .collect()
    }

    fn vertices(p: &LwPolyline) -> Vec<Point> {
        p.vertices.iter().map(|v| Point::new(v.x, v.y)).collect()
    }

    fn all_finite(d: &Drawing) {
        let mut numbers = Vec::new();
        for e in d.entities() {
            match &e.specific {
                EntityType::Circle(c) => numbers.extend([c.center.x, c.center.y, c.radius]),
                EntityType::Line(l) => numbers.extend([l.p1.x, l.p1.y, l.p2.x, l.p2.y]),
                EntityType::LwPolyline(p) => {
                    numbers.extend(p.vertices.iter().flat_map(|v| [v.x, v.y, v.bulge]))
                }
                other => panic!("unexpected entity {other:?}"),
            }
        }
        let (lo, hi) = (
            &d.header.minimum_drawing_extents,
            &d.header.maximum_drawing_extents,
        );
        numbers.extend([lo.x, lo.y, hi.x, hi.y]);
        assert!(numbers.iter().all(|x| x.is_finite()), "{numbers:?}");
    }

    fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
        let d = b - a;
        let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        (p - (a + d * t)).norm()
    }

    /// Every vertex of `plate` is `r` away from the polygon `corners` (its outline).
    fn surrounds(plate: &LwPolyline, corners: &[Point], r: f64) {
        assert!(plate.is_closed());
        for v in vertices(plate) {
            let n = corners.len();
            let d = (0..n)
                .map(|i| segment_distance(v, corners[i], corners[(i + 1) % n]))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (d - r).abs() < 1e-9,
                "{v} is {d} from the plate's corners, not {r}"
            );
        }
        assert!(plate
            .vertices
            .iter()
            .all(|v| (0.0..=1.0).contains(&v.bulge)));
    }

    fn near(p: Point, q: Point) -> bool {
        (p - q).norm() < 1e-9
    }

    fn table_6_2() -> FourBar {
        FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981)
            .expect("valid")
    }

    /// Whether `p` is a coupler point of `l` in some position: `A` is where the crank's
    /// circle meets the circle of radius `|A P|` about `p`, and the `B` that `A` and `p`
    /// fix must be a rocker's length from `B0`.
    fn on_coupler_curve(l: &FourBar, p: Point) -> bool {
        let [a0, b0] = l.ground;
        let uv = Complex64::new(l.coupler_point[0], l.coupler_point[1]);
        let d = (p - a0).norm();
        let x = (d * d + l.crank * l.crank - uv.norm_sqr()) / (2.0 * d);
        let h2 = l.crank * l.crank - x * x;
        if h2 < -1e-9 {
            return false;
        }
        let e = (p - a0) / d;
        let n = Vector2::new(-e.y, e.x);
        [-1.0, 1.0].into_iter().any(|s| {
            let a = a0 + e * x + n * (s * h2.max(0.0).sqrt());
            let e3 = (to_complex(p) - to_complex(a)) / uv;
            let b = from_complex(to_complex(a) + e3 * l.coupler);
            ((b - b0).norm() - l.rocker).abs() < 1e-6
        })
    }

    #[test]
    fn four_bar_draws_a_layer_per_link_a_hole_per_joint_and_its_curve() {
        let linkage = table_6_2();
        let mechanism = Mechanism::FourBar {
            grashof: linkage.grashof(),
            linkage,
            circuit: 1,
        };
        let d = drawing(&mechanism);
        assert_eq!(d.header.version, AcadVersion::R2000);
        let expected: BTreeSet<String> = ["ground", "crank", "coupler", "rocker", "coupler-curve"]
            .map(String::from)
            .into();
        assert_eq!(layers(&d), expected);
        assert!(expected.iter().all(|l| d.layers().any(|t| &t.name == l)));

        // The pose: the first sample of circuit 1.
        let c = linkage.circuit(1, 16).expect("assembles");
        let p = linkage
            .position(c.input_angles[0], c.branches[0])
            .expect("assembles");
        let [a0, b0] = linkage.ground;
        let joints = [
            ("ground", a0),
            ("ground", b0),
            ("crank", p.a),
            ("rocker", p.b),
            ("coupler", p.coupler_point),
        ];
        // Each layer a part: the ground's pivots, each link's hole at every joint it carries.
        let parts = [
            ("ground", vec![a0, b0]),
            ("crank", vec![a0, p.a]),
            ("coupler", vec![p.a, p.b, p.coupler_point]),
            ("rocker", vec![b0, p.b]),
        ];
        let holes = circles(&d);
        assert_eq!(holes.len(), 9, "{holes:?}");
        for (layer, at) in parts {
            let on: Vec<_> = holes.iter().filter(|(l, _, _)| l == layer).collect();
            assert_eq!(on.len(), at.len(), "{layer}: {on:?}");
            for q in at {
                assert_eq!(
                    on.iter().filter(|(_, c, _)| near(*c, q)).count(),
                    1,
                    "one hole at {q} on {layer}: {holes:?}"
                );
            }
        }
        // Its four joints and the coupler point, each with a hole.
        for (_, q) in joints {
            assert!(holes.iter().any(|(_, c, _)| near(*c, q)), "no hole at {q}");
        }
        // The longest link is the ground, 11: holes of 2%, plates 5% wide either side.
        assert!(holes.iter().all(|(_, _, r)| (r - 0.22).abs() < 1e-9));
        surrounds(polylines(&d, "crank")[0], &[a0, p.a], 0.55);
        surrounds(polylines(&d, "rocker")[0], &[b0, p.b], 0.55);
        let mut triangle = [p.a, p.b, p.coupler_point];
        if (p.b - p.a).perp(&(p.coupler_point - p.a)) < 0.0 {
            triangle.swap(1, 2);
        }
        surrounds(polylines(&d, "coupler")[0], &triangle, 0.55);

        let curve = polylines(&d, "coupler-curve");
        assert_eq!(curve.len(), 1);
        assert!(curve[0].is_closed());
        let points = vertices(curve[0]);
        assert!(points.len() >= crate::library::mechanism::FIT_SAMPLES);
        assert!(
            near(points[0], p.coupler_point),
            "the curve starts at the pose"
        );
        for q in &points {
            assert!(
                on_coupler_curve(&linkage, *q),
                "{q} is not on the coupler curve"
            );
        }
        assert!(!on_coupler_curve(
            &linkage,
            p.coupler_point + Vector2::new(0.3, 0.0)
        ));
    }

    #[test]
    fn crank_and_rocker_draw_their_link_and_curve() {
        let crank = Mechanism::Crank {
            center: [1.0, 2.0],
            radius: 3.0,
        };
        let d = drawing(&crank);
        let expected: BTreeSet<String> = ["ground", "crank", "coupler-curve"]
            .map(String::from)
            .into();
        assert_eq!(layers(&d), expected);
        let holes = circles(&d);
        assert_eq!(holes.len(), 2);
        let (c, end) = (Point::new(1.0, 2.0), Point::new(4.0, 2.0));
        assert!(holes
            .iter()
            .any(|(l, p, r)| l == "ground" && near(*p, c) && (r - 0.06).abs() < 1e-12));
        assert!(holes.iter().any(|(l, p, _)| l == "crank" && near(*p, end)));
        surrounds(polylines(&d, "crank")[0], &[c, end], 0.15);
        let curve = polylines(&d, "coupler-curve")[0];
        assert!(curve.is_closed());
        assert!(vertices(curve)
            .iter()
            .all(|p| ((p - c).norm() - 3.0).abs() < 1e-9));

        let rocker = Mechanism::Rocker {
            center: [0.0, 0.0],
            radius: 5.0,
            angles: [0.2, 1.4],
        };
        let d = drawing(&rocker);
        let expected: BTreeSet<String> = ["ground", "rocker", "coupler-curve"]
            .map(String::from)
            .into();
        assert_eq!(layers(&d), expected);
        let end = Point::new(5.0 * 0.8f64.cos(), 5.0 * 0.8f64.sin());
        assert!(circles(&d)
            .iter()
            .any(|(l, p, _)| l == "rocker" && near(*p, end)));
        let curve = polylines(&d, "coupler-curve")[0];
        assert!(!curve.is_closed());
        assert!(vertices(curve)
            .iter()
            .all(|p| (p.coords.norm() - 5.0).abs() < 1e-9));
    }

    #[test]
    fn slider_draws_its_rail_and_block() {
        let slider = Mechanism::Slider {
            point: [2.0, -1.0],
            direction: [0.6, 0.8],
            extent: [-4.0, 4.0],
        };
        let d = drawing(&slider);
        let expected: BTreeSet<String> =
            ["rail", "slider", "coupler-curve"].map(String::from).into();
        assert_eq!(layers(&d), expected);
        let rails: Vec<_> = d
            .entities()
            .filter_map(|e| match &e.specific {
                EntityType::Line(l) if e.common.layer == "rail" => Some((xy(&l.p1), xy(&l.p2))),
                _ => None,
            })
            .collect();
        assert_eq!(rails.len(), 1);
        assert!(near(rails[0].0, Point::new(-0.4, -4.2)) && near(rails[0].1, Point::new(4.4, 2.2)));
        let mid = Point::new(2.0, -1.0);
        let holes = circles(&d);
        assert_eq!(holes.len(), 1);
        assert!(
            holes[0].0 == "slider" && near(holes[0].1, mid) && (holes[0].2 - 0.16).abs() < 1e-12
        );
        let block = vertices(polylines(&d, "slider")[0]);
        assert_eq!(block.len(), 4);
        let centre = block.iter().fold(Vector2::zeros(), |s, p| s + p.coords) / 4.0;
        assert!(near(Point::from(centre), mid));
        let curve = polylines(&d, "coupler-curve")[0];
        assert!(!curve.is_closed());
        for p in vertices(curve) {
            assert!(
                (p - mid).perp(&Vector2::new(0.6, 0.8)).abs() < 1e-9,
                "{p} is off the rail"
            );
        }
    }

    #[test]
    fn trammel_and_conic_generator_draw_their_frames() {
        let trammel = Mechanism::Trammel {
            center: [3.0, 3.0],
            semi_axes: [4.0, 2.0],
            angle: 0.3,
        };
        let conic = Mechanism::ConicGenerator {
            conic: Conic::Hyperbola {
                beta: 0.7,
                range: [-1.0, 1.5],
            },
            origin: [-2.0, 1.0],
            angle: 0.5,
            scale: 2.0,
        };
        for (mechanism, closed) in [(trammel, true), (conic, false)] {
            let d = drawing(&mechanism);
            let expected: BTreeSet<String> = ["ground", "coupler-curve"].map(String::from).into();
            assert_eq!(layers(&d), expected);
            assert_eq!(circles(&d).len(), 1);
            assert_eq!(polylines(&d, "coupler-curve")[0].is_closed(), closed);
        }
    }

    #[test]
    fn the_task_points_are_points_on_their_own_layer_and_must_be_finite() {
        let linkage = six_bars()[0].to_linkage().expect("assembles at 0");
        let drawn = Drawable::Linkage(linkage);
        let task = [
            Point::new(1.0, 2.0),
            Point::new(-3.5, 0.25),
            Point::new(1e12, -1e-12),
        ];
        let d = load(&drawable_dxf(&drawn, &task).expect("drawable"));
        let points: Vec<Point> = d
            .entities()
            .filter_map(|e| match &e.specific {
                EntityType::ModelPoint(p) => {
                    assert_eq!(e.common.layer, "task");
                    Some(Point::new(p.location.x, p.location.y))
                }
                _ => None,
            })
            .collect();
        assert_eq!(points, task);
        // The extents hold them.
        assert!(d.header.maximum_drawing_extents.x >= 1e12);
        let without = load(&drawable_dxf(&drawn, &[]).expect("drawable"));
        assert!(!layers(&without).contains("task"));
        let bad = [Point::new(0.0, 0.0), Point::new(f64::NAN, 1.0)];
        let message = drawable_dxf(&drawn, &bad).unwrap_err().to_string();
        assert!(message.contains("point 2 is not finite"), "{message}");
    }

    #[test]
    fn six_bars_draw_a_layer_per_link_and_their_plates_holes_at_the_joints() {
        for six_bar in six_bars() {
            let linkage = six_bar.to_linkage().expect("assembles at 0");
            let text = linkage_dxf(&linkage).expect("drawable");
            let d = load(&text);
            all_finite(&d);
            let at = six_bar.position(0.0).expect("assembles at 0");
            let [a0, b0] = six_bar.four_bar.ground;
            // Each layer: its plate (one outline) and a hole at each of its joints.
            let parts: Vec<(&str, Vec<Point>)> = match six_bar.kind {
                SixBarKind::StephensonIii => vec![
                    ("ground", vec![a0, b0, at.e]),
                    ("crank", vec![a0, at.a]),
                    ("coupler", vec![at.a, at.b, at.c]),
                    ("rocker", vec![b0, at.b]),
                    ("coupler-2", vec![at.c, at.d, at.p]),
                    ("rocker-2", vec![at.e, at.d]),
                ],
                SixBarKind::WattI => vec![
                    ("ground", vec![a0, b0]),
                    ("crank", vec![a0, at.a]),
                    ("coupler", vec![at.a, at.b, at.c]),
                    ("rocker", vec![b0, at.b, at.e]),
                    ("coupler-2", vec![at.c, at.d, at.p]),
                    ("coupler-3", vec![at.e, at.d]),
                ],
            };
            let mut expected: BTreeSet<String> = parts.iter().map(|(l, _)| l.to_string()).collect();
            expected.insert("coupler-curve".into());
            assert_eq!(layers(&d), expected, "{:?}", six_bar.kind);
            assert!(expected.iter().all(|l| d.layers().any(|t| &t.name == l)));
            let holes = circles(&d);
            for (layer, joints) in &parts {
                let count = |f: fn(&EntityType) -> bool| {
                    d.entities()
                        .filter(|e| e.common.layer == *layer && f(&e.specific))
                        .count()
                };
                assert_eq!(count(|e| matches!(e, EntityType::Circle(_))), joints.len());
                let outlines = count(|e| matches!(e, EntityType::LwPolyline(_)));
                assert_eq!(outlines, usize::from(*layer != "ground"), "{layer}");
                assert_eq!(
                    d.entities().filter(|e| e.common.layer == *layer).count(),
                    joints.len() + outlines
                );
                for q in joints {
                    assert!(
                        holes.iter().any(|(l, c, _)| l == layer && near(*c, *q)),
                        "{:?}: no hole at {q} on {layer}",
                        six_bar.kind
                    );
                }
                if *layer != "ground" {
                    let outline = polylines(&d, layer)[0];
                    let hull = convex_hull(joints);
                    surrounds(outline, &hull, PLATE * size(&parts));
                }
            }
            // The curve: the traced point at every crank step from the reference.
            let curve = polylines(&d, "coupler-curve");
            assert_eq!(curve.len(), 1);
            assert!(curve[0].is_closed());
            let points = vertices(curve[0]);
            assert_eq!(points.len(), FIT_SAMPLES);
            for (k, q) in points.iter().enumerate() {
                let phi = k as f64 * std::f64::consts::TAU / FIT_SAMPLES as f64;
                let truth = six_bar.position(phi).expect("turns fully").p;
                assert!((q - truth).norm() < 1e-9, "{:?} sample {k}", six_bar.kind);
            }
        }
    }

    /// The longest distance between two joints of one part.
    fn size(parts: &[(&str, Vec<Point>)]) -> f64 {
        parts
            .iter()
            .flat_map(|(_, j)| {
                j.iter()
                    .flat_map(move |a| j.iter().map(move |b| (a - b).norm()))
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn bad_linkages_are_errors_naming_the_problem() {
        let mut linkage = six_bars()[0].to_linkage().expect("assembles");
        linkage.dyads[0][1] = 9;
        let message = linkage_dxf(&linkage).unwrap_err().to_string();
        assert!(
            message.contains("cannot draw the linkage") && message.contains("not placed before"),
            "{message}"
        );
        let mut open = six_bars()[1].to_linkage().expect("assembles");
        open.joints[1] = [f64::INFINITY, 0.0];
        assert!(linkage_dxf(&open)
            .unwrap_err()
            .to_string()
            .contains("not finite"));
    }

    #[test]
    fn degenerate_mechanisms_are_errors() {
        let stuck = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(10.0, 0.0)],
            1.0,
            1.0,
            1.0,
            [0.5, 0.5],
        )
        .expect("valid");
        let mut no_coupler = table_6_2();
        no_coupler.coupler = 0.0;
        let four_bar = |linkage: FourBar, circuit| Mechanism::FourBar {
            grashof: linkage.grashof(),
            linkage,
            circuit,
        };
        let crank = |center, radius| Mechanism::Crank { center, radius };
        let cases = [
            four_bar(stuck, 0),
            four_bar(no_coupler, 0),
            four_bar(table_6_2(), 7),
            crank([0.0, 0.0], 0.0),
            crank([0.0, 0.0], -1.0),
            crank([0.0, 0.0], f64::NAN),
            crank([f64::INFINITY, 0.0], 1.0),
            crank([1e308, 0.0], 1e308),
            Mechanism::Rocker {
                center: [0.0, 0.0],
                radius: 1.0,
                angles: [0.0, f64::NAN],
            },
            Mechanism::Slider {
                point: [0.0, 0.0],
                direction: [0.0, 0.0],
                extent: [-1.0, 1.0],
            },
            Mechanism::Slider {
                point: [0.0, 0.0],
                direction: [1.0, 0.0],
                extent: [1.0, 1.0],
            },
            Mechanism::Trammel {
                center: [0.0, 0.0],
                semi_axes: [1.0, 0.0],
                angle: 0.0,
            },
            Mechanism::ConicGenerator {
                conic: Conic::Parabola {
                    range: [0.0, f64::NAN],
                },
                origin: [0.0, 0.0],
                angle: 0.0,
                scale: 1.0,
            },
            Mechanism::ConicGenerator {
                conic: Conic::Parabola { range: [0.0, 1.0] },
                origin: [0.0, 0.0],
                angle: 0.0,
                scale: 0.0,
            },
        ];
        for mechanism in &cases {
            match mechanism_dxf(mechanism) {
                Err(Error::InvalidMechanism(message)) => assert!(!message.is_empty()),
                other => panic!("{mechanism:?}: {other:?}"),
            }
        }
    }
}
