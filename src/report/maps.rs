//! The pictures of a motion query (Figs. 8.11–8.14): its error maps per family, the best
//! points' trajectories beside their spectra, and the line maps of chapter 10.

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::kinematics::geom::{Line, Point};
use crate::kinematics::motion::Motion;
use crate::query::lines::identify::LineReport;
use crate::query::MotionReport;
use crate::report::plot::{heatmap_png, traces_png, Heatmap, Marker, Trace};
use crate::shape::align::curve_spectrum;
use crate::shape::curve::Curve;

/// Writes the report's pictures into `dir` (created if needed): one error map per family
/// (`{family}-{descriptor}.png`, the map's best grid point and the refined constraint
/// points marked, degenerate points grey) and `best-points.png`, the trajectories of each
/// family's refined point beside their spectra (position harmonics `−8..8`). Returns the
/// files written.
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
    }
    Ok(written)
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
