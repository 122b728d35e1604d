//! Pictures of a 6R synthesis (like the reference's Figs. 5.5–5.9): for each chain, the
//! image curve and the chain's hyperboloid pair in the hyperplane `Z4 = 1`, projected on
//! the `(z1, z2)`, `(z1, z3)` and `(z2, z3)` planes, the curve red where it leaves the
//! manifold; and the mechanism drawn along the motion.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::kinematics::geom::{Point, Pose};
use crate::manifold::{ChainReport, ImageCurve, SixRReport, ThreeRChain};
use crate::report::plot::{drawings_png, projections_png, DrawingPanel, Stroke};

const CURVE: [u8; 3] = [20, 20, 20];
const OUTSIDE: [u8; 3] = [210, 30, 30];
const OUTER: [u8; 3] = [150, 160, 175];
const INNER: [u8; 3] = [70, 130, 200];
const LEFT: [u8; 3] = [0, 114, 178];
const RIGHT: [u8; 3] = [213, 94, 0];
const BODY: [u8; 3] = [0, 158, 115];
const PATH: [u8; 3] = [190, 190, 190];

/// Sections drawn per hyperboloid, and points per section.
const SECTIONS: usize = 7;
const SECTION_POINTS: usize = 72;
/// Rulings (lines along the axis) drawn per hyperboloid, and their points.
const RULINGS: usize = 12;
const RULING_POINTS: usize = 48;
/// Poses at which the mechanism is drawn.
const MECHANISM_POSES: usize = 7;

/// Writes the pictures of `report` on `curve` into `dir` (created if missing):
/// `6r-1-left.png` and `6r-1-right.png` (the best solution's chains), `6r-1-mechanism.png`,
/// and `checked-N.png` for each checked chain. Returns the files written.
pub fn write_6r_plots(dir: &Path, report: &SixRReport, curve: &ImageCurve) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    if let Some(best) = report.results.first() {
        for (chain, side) in best.chains.iter().zip(["left", "right"]) {
            let file = dir.join(format!("6r-1-{side}.png"));
            manifold_png(&file, chain, curve, &format!("{side} chain"))?;
            files.push(file);
        }
        let file = dir.join("6r-1-mechanism.png");
        mechanism_png(&file, &best.chains, curve)?;
        files.push(file);
    }
    for (i, chain) in report.checked.iter().enumerate() {
        let file = dir.join(format!("checked-{}.png", i + 1));
        manifold_png(&file, chain, curve, &format!("checked chain {}", i + 1))?;
        files.push(file);
    }
    Ok(files)
}

/// The image curve and the hyperboloid pair of one chain in three projections.
fn manifold_png(path: &Path, chain: &ChainReport, curve: &ImageCurve, title: &str) -> Result<()> {
    let projected = curve.projected();
    let m = &chain.manifold;
    let (lo, hi) = projected
        .iter()
        .map(|p| p[2])
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(Error::Degenerate(
            "the image curve has no finite point in Z4 = 1 to draw".into(),
        ));
    }
    let pad = (0.25 * (hi - lo)).max(0.1);
    let (z_lo, z_hi) = (lo - pad, hi + pad);
    // Each hyperboloid as 3D polylines: sections at fixed z3, rulings at fixed angle.
    let mut lines: Vec<(Vec<[f64; 3]>, [u8; 3])> = Vec::new();
    for (r, colour) in [(m.r_max, OUTER), (m.r_min, INNER)] {
        for k in 0..SECTIONS {
            let z3 = z_lo + (z_hi - z_lo) * k as f64 / (SECTIONS - 1) as f64;
            let ([cx, cy], radius) = m.section(r, z3);
            lines.push((
                (0..=SECTION_POINTS)
                    .map(|i| {
                        let t = std::f64::consts::TAU * i as f64 / SECTION_POINTS as f64;
                        [cx + radius * t.cos(), cy + radius * t.sin(), z3]
                    })
                    .collect(),
                colour,
            ));
        }
        for k in 0..RULINGS {
            let t = std::f64::consts::TAU * k as f64 / RULINGS as f64;
            lines.push((
                (0..=RULING_POINTS)
                    .map(|i| {
                        let z3 = z_lo + (z_hi - z_lo) * i as f64 / RULING_POINTS as f64;
                        let ([cx, cy], radius) = m.section(r, z3);
                        [cx + radius * t.cos(), cy + radius * t.sin(), z3]
                    })
                    .collect(),
                colour,
            ));
        }
    }
    // The curve, split into runs inside (black) and outside (red).
    let [f_lo, f_hi] = m.bounds();
    let mut runs: Vec<(Vec<[f64; 3]>, [u8; 3])> = Vec::new();
    for (p, z) in projected.iter().zip(&curve.quaternions) {
        let f = crate::manifold::ConstraintManifold::value(m, z);
        let colour = if f < f_lo || f > f_hi { OUTSIDE } else { CURVE };
        match runs.last_mut() {
            Some((points, c)) if *c == colour => points.push(*p),
            Some((points, _)) => {
                let last = points[points.len() - 1];
                runs.push((vec![last, *p], colour));
            }
            None => runs.push((vec![*p], colour)),
        }
    }
    let planes = [(0, 1, "z1", "z2"), (0, 2, "z1", "z3"), (1, 2, "z2", "z3")];
    let panels: Vec<DrawingPanel> = planes
        .iter()
        .map(|&(i, j, a, b)| {
            let mut strokes: Vec<Stroke> = lines
                .iter()
                .map(|(points, colour)| Stroke {
                    points: points.iter().map(|p| Point::new(p[i], p[j])).collect(),
                    colour: *colour,
                    width: 1,
                })
                .collect();
            strokes.extend(runs.iter().map(|(points, colour)| Stroke {
                points: points.iter().map(|p| Point::new(p[i], p[j])).collect(),
                colour: *colour,
                width: 3,
            }));
            let mut legend = vec![
                ("image curve".to_string(), CURVE),
                ("outer hyperboloid".to_string(), OUTER),
                ("inner hyperboloid".to_string(), INNER),
            ];
            if !chain.containment.contained {
                legend.push(("outside".to_string(), OUTSIDE));
            }
            DrawingPanel {
                title: format!("{title}: {a}-{b}"),
                strokes,
                legend: if i == 0 && j == 1 { legend } else { Vec::new() },
            }
        })
        .collect();
    let axes: Vec<[&str; 2]> = planes.iter().map(|&(_, _, a, b)| [a, b]).collect();
    projections_png(path, &panels, &axes, 3)
}

/// The 6R drawn at a few poses of the motion: both chains, the body triangle, the path of
/// the frame origin.
fn mechanism_png(path: &Path, chains: &[ChainReport; 2], curve: &ImageCurve) -> Result<()> {
    let origin = Stroke {
        points: curve.poses.iter().map(|p| Point::new(p.x, p.y)).collect(),
        colour: PATH,
        width: 2,
    };
    let chain_of =
        |c: &ChainReport| ThreeRChain::new(c.fixed_pivot, c.body_point, c.links[0], c.links[1]);
    let left = chain_of(&chains[0])?;
    let right = chain_of(&chains[1])?;
    let n = curve.poses.len();
    let mut strokes = vec![origin];
    for k in 0..MECHANISM_POSES {
        let pose: &Pose = &curve.poses[(k * (n - 1)) / (MECHANISM_POSES - 1).max(1)];
        for (chain, colour) in [(&left, LEFT), (&right, RIGHT)] {
            let ([t1, _, _], _) =
                chain.inverse_kinematics(pose, f64::from(chains_branch(chain, chains)));
            let a = Point::new(chain.pivot[0], chain.pivot[1]);
            let b = Point::new(a.x + chain.a * t1.cos(), a.y + chain.a * t1.sin());
            let c = chain.end_pivot(pose);
            strokes.push(Stroke {
                points: vec![a, b, c],
                colour,
                width: 2,
            });
        }
        let o = Point::new(pose.x, pose.y);
        strokes.push(Stroke {
            points: vec![
                left.end_pivot(pose),
                right.end_pivot(pose),
                o,
                left.end_pivot(pose),
            ],
            colour: BODY,
            width: 2,
        });
    }
    let panel = DrawingPanel {
        title: "6R closed chain along the motion".into(),
        strokes,
        legend: vec![
            ("left chain".into(), LEFT),
            ("right chain".into(), RIGHT),
            ("body (end pivots, frame origin)".into(), BODY),
            ("frame origin path".into(), PATH),
        ],
    };
    drawings_png(path, &[panel], 1)
}

/// The branch the report found for `chain` (one of `chains`).
fn chains_branch(chain: &ThreeRChain, chains: &[ChainReport; 2]) -> i32 {
    chains
        .iter()
        .find(|c| c.fixed_pivot == chain.pivot && c.body_point == chain.body_point)
        .map(|c| c.motion.branch)
        .unwrap_or(1)
}
