//! The pictures of a motion query (Figs. 8.11–8.14): its error maps per family, the best
//! points' trajectories beside their spectra, and the line maps of chapter 10.

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::identify::burmester::BurmesterReport;
use crate::identify::FixedCurve;
use crate::kinematics::geom::{Line, Point};
use crate::kinematics::motion::Motion;
use crate::lines::identify::LineReport;
use crate::query::MotionReport;
use crate::report::line_mechanism::{best_line_mechanism, line_mechanism_png};
use crate::report::plot::{
    drawings_png, heatmap_png, traces_png, DrawingPanel, Heatmap, Marker, Stroke, Trace,
};
use crate::shape::align::curve_spectrum;
use crate::shape::curve::Curve;

/// Writes the report's pictures into `dir` (created if needed): one error map per family
/// (`{family}-{descriptor}.png`, the map's best grid point and the refined constraint
/// points marked, degenerate points grey) and `best-points.png`, the trajectories of each
/// family's refined point beside their spectra (position harmonics `−8..8`); with line
/// constraints their maps and `line-mechanism.png`, the best-ranked mechanism holding a body
/// line ([`line_mechanism_png`]). Returns the files written.
pub fn write_maps(report: &MotionReport, motion: &Motion, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let map = &report.map;
    let mut written = Vec::new();
    for (family, errors) in &map.errors {
        let mut markers: Vec<Marker> = map
            .best
            .get(family)
            .map(|b| Marker {
                at: b.body_point,
                label: "map best".into(),
            })
            .into_iter()
            .collect();
        for id in report.identified.iter().filter(|i| i.family == family) {
            markers.extend(id.refined.iter().map(|c| Marker {
                at: c.body_point,
                label: format!("refined {:.1e}", c.error),
            }));
        }
        let values: Vec<f64> = errors
            .iter()
            .zip(&map.degenerate)
            .map(|(e, still)| if *still { f64::NAN } else { *e })
            .collect();
        let file = dir.join(format!("{family}-{}.png", report.descriptor));
        heatmap_png(
            &file,
            &Heatmap {
                axes: None,
                title: format!("{family} - {} (alignment error)", report.descriptor),
                region: map.region,
                grid: map.grid,
                values: &values,
                markers,
            },
        )?;
        written.push(file);
    }
    let best: Vec<(String, Vec<Point>)> = report
        .identified
        .iter()
        .filter_map(|id| {
            let c = id.refined.as_ref()?;
            let p = Point::new(c.body_point[0], c.body_point[1]);
            Some((
                format!("{} ({:.3}, {:.3})", id.family, p.x, p.y),
                motion.trajectory(p),
            ))
        })
        .collect();
    let spectra: Vec<(String, Vec<f64>)> = best
        .iter()
        .map(|(label, path)| {
            let amplitudes = Curve::new(path.clone(), motion.is_closed())
                .and_then(|c| curve_spectrum(&c, 64))
                .map(|s| (-8..=8).map(|n| s.get(n).norm()).collect())
                .unwrap_or_default();
            (label.clone(), amplitudes)
        })
        .collect();
    let traces: Vec<Trace> = best
        .iter()
        .map(|(label, path)| Trace {
            label: label.clone(),
            points: path,
            closed: motion.is_closed(),
        })
        .collect();
    let file = dir.join("best-points.png");
    traces_png(
        &file,
        "best points: trajectories and position spectra (bar i: harmonic i - 8)",
        &traces,
        &spectra,
    )?;
    written.push(file);
    if let Some(lines) = &report.lines {
        written.extend(write_line_maps(lines, report.descriptor, dir)?);
        if let Some(best) = best_line_mechanism(&report.results) {
            let file = dir.join("line-mechanism.png");
            if line_mechanism_png(&file, best.rank, &best.assembly, motion)? {
                written.push(file);
            }
        }
    }
    if let Some(b) = &report.burmester {
        let file = dir.join("burmester.png");
        write_burmester(b, motion, &file)?;
        written.push(file);
    }
    Ok(written)
}

/// `burmester.png`: the circle-point curve (moving frame) beside the centre-point curve
/// (fixed frame) of four poses, or the five poses' Burmester points and centres; the task's
/// frame origins in the fixed panel.
fn write_burmester(b: &BurmesterReport, motion: &Motion, file: &Path) -> Result<()> {
    const CURVE: [u8; 3] = [31, 119, 180];
    const POINT: [u8; 3] = [214, 39, 40];
    const TASK: [u8; 3] = [90, 90, 90];
    let p = |a: &[f64; 2]| Point::new(a[0], a[1]);
    let size = (b.body_region[2] - b.body_region[0]).max(b.body_region[3] - b.body_region[1]);
    let cross = |at: Point, colour: [u8; 3]| {
        let h = 0.015 * size;
        [
            Stroke {
                points: vec![
                    Point::new(at.x - h, at.y - h),
                    Point::new(at.x + h, at.y + h),
                ],
                colour,
                width: 2,
            },
            Stroke {
                points: vec![
                    Point::new(at.x - h, at.y + h),
                    Point::new(at.x + h, at.y - h),
                ],
                colour,
                width: 2,
            },
        ]
    };
    let curve = |points: &[[f64; 2]]| Stroke {
        points: points.iter().map(p).collect(),
        colour: CURVE,
        width: 2,
    };
    let mut body: Vec<Stroke> = b
        .circle_point_curve
        .iter()
        .map(|c| curve(&c.circle_points))
        .collect();
    let mut fixed: Vec<Stroke> = b
        .center_point_curve
        .iter()
        .map(|c| curve(&c.centers))
        .collect();
    fixed.extend(
        motion
            .trajectory(Point::origin())
            .into_iter()
            .flat_map(|q| cross(q, TASK)),
    );
    for c in &b.points {
        body.extend(cross(p(&c.body_point), POINT));
        if let FixedCurve::Circle { center, .. } | FixedCurve::Arc { center, .. } = &c.fixed {
            fixed.extend(cross(p(center), POINT));
        }
    }
    let legend = |what: &str| {
        vec![
            (what.to_string(), if b.poses == 4 { CURVE } else { POINT }),
            ("task frame origins".to_string(), TASK),
        ]
    };
    drawings_png(
        file,
        &[
            DrawingPanel {
                title: format!("{} poses: circle points (moving frame)", b.poses),
                strokes: body,
                legend: legend(if b.poses == 4 {
                    "circle-point curve"
                } else {
                    "Burmester points"
                })[..1]
                    .to_vec(),
            },
            DrawingPanel {
                title: format!("{} poses: centre points (fixed frame)", b.poses),
                strokes: fixed,
                legend: legend(if b.poses == 4 {
                    "centre-point curve"
                } else {
                    "their centres"
                }),
            },
        ],
        2,
    )
}

/// One picture per line family (`line-{family}-{descriptor}.png`) over body-line angles
/// and offsets, the map's best line and the ranked constraints of the family marked.
fn write_line_maps(lines: &LineReport, descriptor: &str, dir: &Path) -> Result<Vec<PathBuf>> {
    let map = &lines.map;
    // (β in degrees within [0°, 180°), l) of a body line.
    let at = |l: Line| {
        let beta = l.beta.rem_euclid(std::f64::consts::TAU);
        if beta >= std::f64::consts::PI {
            [(beta - std::f64::consts::PI).to_degrees(), -l.l]
        } else {
            [beta.to_degrees(), l.l]
        }
    };
    let mut written = Vec::new();
    for (&family, errors) in &map.errors {
        let mut markers: Vec<Marker> = map
            .best
            .get(family)
            .map(|b| Marker {
                at: at(b.line),
                label: "map best".into(),
            })
            .into_iter()
            .collect();
        markers.extend(
            lines
                .constraints
                .iter()
                .filter(|r| r.constraint.family == family)
                .take(3)
                .map(|r| Marker {
                    at: at(r.constraint.line()),
                    label: format!("#{} {:.1e}", r.rank, r.constraint.error),
                }),
        );
        let values: Vec<f64> = errors
            .iter()
            .zip(&map.degenerate)
            .map(|(e, point)| {
                if *point && family != "point" {
                    f64::NAN
                } else {
                    *e
                }
            })
            .collect();
        let what = if family == "point" {
            "RMS distance to the best fixed point / motion size".to_string()
        } else {
            format!("envelope alignment error, {descriptor}")
        };
        let file = dir.join(format!("line-{family}-{descriptor}.png"));
        heatmap_png(
            &file,
            &Heatmap {
                title: format!("line {family} ({what})"),
                region: map.region_degrees(),
                grid: map.grid,
                values: &values,
                markers,
                axes: Some(["body line normal angle (degrees)", "offset l"]),
            },
        )?;
        written.push(file);
    }
    Ok(written)
}
