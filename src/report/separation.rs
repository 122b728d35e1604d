//! The picture of a kinematic separation (like the reference's Figs. 4.4–4.5): the moving
//! body along the motion and at the obstacle, then, level by level, the body at the
//! displacements of the kept hulls' edges closing in on the nearest location.

use std::path::Path;

use crate::convexity::{ImageMotion, Separation};
use crate::error::Result;
use crate::kinematics::geom::{Point, Pose};
use crate::report::dxf::bounds;
use crate::report::plot::{drawings_png, DrawingPanel, Stroke};

/// Levels drawn after the overview panel (Fig. 4.5 shows four).
const LEVEL_PANELS: usize = 5;
/// Poses of the motion drawn in the overview.
const MOTION_POSES: usize = 16;
/// Displacements drawn along each edge of a hull.
const EDGE_STEPS: usize = 4;

const MOTION: [u8; 3] = [60, 90, 180];
const PATH: [u8; 3] = [170, 185, 215];
const HULL: [u8; 3] = [150, 200, 235];
const OBSTACLE: [u8; 3] = [200, 40, 40];
const NEAREST: [u8; 3] = [20, 140, 60];

/// Writes the separation picture of `found` on `motion` to `path`: an overview panel and
/// one per subdivision level (the first five, as Fig. 4.5 shows four).
pub fn separation_png(path: &Path, motion: &ImageMotion, found: &Separation) -> Result<()> {
    let space = motion.space();
    let samples = motion.poses(&motion.parameters(400));
    let path_points: Vec<Point> = samples.iter().map(|p| Point::new(p.x, p.y)).collect();
    let size = gripper_size(&path_points, space.length());
    let [ox, oy, ot] = found.obstacle;
    let [nx, ny, nt] = found.nearest.pose;
    let obstacle = Pose::new(ox, oy, ot);
    let nearest = Pose::new(nx, ny, nt);
    let body = |pose: &Pose, colour: [u8; 3], width: u32| gripper(pose, size, colour, width);
    let origin_path = Stroke {
        points: path_points.clone(),
        colour: PATH,
        width: 2,
    };

    let mut overview: Vec<Stroke> = vec![origin_path.clone()];
    let step = (samples.len() - 1) as f64 / (MOTION_POSES - 1) as f64;
    for k in 0..MOTION_POSES {
        overview.extend(body(
            &samples[(k as f64 * step).round() as usize],
            MOTION,
            1,
        ));
    }
    overview.extend(body(&obstacle, OBSTACLE, 3));
    let mut panels = vec![DrawingPanel {
        title: "motion and obstacle".into(),
        strokes: overview,
        legend: vec![("motion".into(), MOTION), ("obstacle".into(), OBSTACLE)],
    }];

    for (level, hulls) in found.hulls.iter().enumerate().take(LEVEL_PANELS) {
        let mut strokes = vec![origin_path.clone()];
        for controls in hulls {
            for (i, a) in controls.iter().enumerate() {
                for b in &controls[i..] {
                    let steps = if a == b { 1 } else { EDGE_STEPS + 1 };
                    for s in 0..steps {
                        let f = s as f64 / EDGE_STEPS as f64;
                        if let Ok(pose) = space.pose(&(a * (1.0 - f) + b * f)) {
                            strokes.extend(body(&pose, HULL, 1));
                        }
                    }
                }
            }
        }
        strokes.extend(body(&obstacle, OBSTACLE, 3));
        strokes.extend(body(&nearest, NEAREST, 3));
        panels.push(DrawingPanel {
            title: format!(
                "level {level}: {} hull{}, estimate {:.4}",
                hulls.len(),
                if hulls.len() == 1 { "" } else { "s" },
                found.levels[level]
            ),
            strokes,
            legend: vec![
                ("hull displacements".into(), HULL),
                ("nearest".into(), NEAREST),
                ("obstacle".into(), OBSTACLE),
            ],
        });
    }
    drawings_png(path, &panels, 3)
}

/// The gripper's size: a tenth of the motion's extent (or of the characteristic length
/// for a motion that barely translates).
fn gripper_size(points: &[Point], length: f64) -> f64 {
    let (lo, hi) = bounds(points.iter().copied());
    let extent = (hi - lo).norm();
    0.1 * if extent.is_finite() && extent > 0.0 {
        extent
    } else {
        length
    }
}

/// A two-fingered gripper of size `s` at `pose`: a stem along -x to the moving frame's
/// origin, a palm across it and two fingers along +x.
fn gripper(pose: &Pose, s: f64, colour: [u8; 3], width: u32) -> Vec<Stroke> {
    let shape: [&[(f64, f64)]; 2] = [
        &[(-1.0, 0.0), (0.0, 0.0)],
        &[(1.0, 0.5), (0.0, 0.5), (0.0, -0.5), (1.0, -0.5)],
    ];
    shape
        .iter()
        .map(|line| Stroke {
            points: line
                .iter()
                .map(|&(x, y)| pose.apply(Point::new(s * x, s * y)))
                .collect(),
            colour,
            width,
        })
        .collect()
}
