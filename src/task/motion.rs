//! Motion queries (`kinatlas query motion`, `POST /api/query/motion`,
//! `Library.query_motion`), and the motion every motion task is made of.

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::options::Corners;
use super::{to_value, Body, ClosureFlags, DesignRequest, Limits};
use crate::error::{Error, Result};
use crate::kinematics::geom::Pose;
use crate::kinematics::motion::{BSplineMotion, Motion};
use crate::library::atlas::Atlas;
use crate::limits::{within, MAX_TASK_POINTS, MIN_MOTION_POSES};
use crate::mechanism::bounds::MOTION_TYPES;
use crate::query::{query_motion, task_motion, MotionQueryOptions};
use crate::shape::descriptor::DescriptorKind;

/// How poses become the task motion: as given, as the control positions of a B-spline
/// motion, or as the positions a B-spline motion interpolates.
#[derive(Args, Clone, Copy, Debug, Default, Deserialize, Serialize)]
#[serde(default)]
pub struct MotionRequest {
    /// Treat the poses as control positions of a uniform rational cubic B-spline motion
    /// (chapter 2.4; periodic unless --open) sampled at N poses, 3 to 100000.
    #[arg(long, value_name = "N", conflicts_with = "interpolate")]
    pub bspline: Option<usize>,
    /// Treat the poses as positions to interpolate (chapters 5 and 9.7): the uniform
    /// rational cubic B-spline motion through every pose (periodic unless --open; open with
    /// natural ends) sampled at N poses, 3 to 100000.
    #[arg(long, value_name = "N")]
    pub interpolate: Option<usize>,
    /// Whether the task closes, when not detected.
    #[command(flatten)]
    #[serde(flatten)]
    pub closure: ClosureFlags,
}

impl MotionRequest {
    /// The task motion of `poses`, its B-spline samples bounded by `limits`.
    pub fn motion(&self, poses: Vec<Pose>, limits: &Limits) -> Result<Motion> {
        match (self.bspline, self.interpolate) {
            (Some(_), Some(_)) => Err(Error::InvalidOption(
                "`bspline` and `interpolate` exclude each other: the poses are either a \
                 B-spline motion's control positions or the positions it passes through"
                    .into(),
            )),
            (None, Some(n)) => {
                within("interpolate", n, MIN_MOTION_POSES..=MAX_TASK_POINTS)?;
                limits.check_points(n)?;
                let periodic = self.closure.closed()?.unwrap_or(true);
                BSplineMotion::through_positions(&poses, periodic)?.sample(n)
            }
            (bspline, None) => {
                if let Some(n) = bspline {
                    limits.check_points(n)?;
                }
                task_motion(poses, self.closure.closed()?, bspline)
            }
        }
    }
}

/// What a motion query asks besides its poses.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct MotionQueryRequest {
    /// How the poses become the task motion.
    #[command(flatten)]
    #[serde(flatten)]
    pub motion: MotionRequest,
    /// Body region of the error maps, moving frame [default: a square of half-side 3 x
    /// the motion size about the frame origin].
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    pub region: Option<Corners>,
    /// Grid points per side of the error maps, 2 to 1000.
    #[arg(long, default_value_t = MotionQueryRequest::default().grid)]
    pub grid: usize,
    /// Descriptor whose k-d tree gives each body point's candidates: position,
    /// centroid-distance, curvature or cumulative-angle.
    #[arg(long, default_value_t = MotionQueryRequest::default().descriptor)]
    pub descriptor: DescriptorKind,
    /// Number of mechanisms, 1 to 1000.
    #[arg(short = 'k', default_value_t = MotionQueryRequest::default().k)]
    pub k: usize,
    /// Also identify line constraints: body lines tangent to circles or ellipses, or
    /// through fixed points, by error map, explicit and implicit least squares.
    #[arg(long)]
    pub lines: bool,
    /// The design constraints.
    #[command(flatten)]
    #[serde(flatten)]
    pub design: DesignRequest,
}

impl Default for MotionQueryRequest {
    fn default() -> Self {
        MotionQueryRequest {
            motion: MotionRequest::default(),
            region: None,
            grid: 100,
            descriptor: DescriptorKind::Position,
            k: 10,
            lines: false,
            design: DesignRequest::default(),
        }
    }
}

impl MotionQueryRequest {
    /// The engine's options, checked against `limits`.
    pub fn options(&self, limits: &Limits) -> Result<MotionQueryOptions> {
        let options = MotionQueryOptions {
            region: self.region.map(|c| c.0),
            grid: within("grid", self.grid, 2..=limits.max_grid)?,
            descriptor: self.descriptor,
            results: within("k", self.k, 1..=limits.max_results)?,
            lines: self.lines,
            bounds: self.design.bounds(&MOTION_TYPES)?,
            ..Default::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// A motion query's body options: the request and `maps`, which adds the error maps as
/// numeric grids.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(default)]
struct MotionQueryBody {
    #[serde(flatten)]
    request: MotionQueryRequest,
    maps: bool,
}

/// The `query motion --json` document for a request body `{"poses", "options"}`; with
/// `"maps": true` also `maps`, the error maps as numeric grids.
pub fn answer(atlas: &Atlas, body: &Value, limits: &Limits) -> Result<Value> {
    let body = Body::new(body, &["poses", "options"])?;
    let given: MotionQueryBody = body.options()?;
    let options = given.request.options(limits)?;
    let motion = given.request.motion.motion(body.poses(limits)?, limits)?;
    let report = query_motion(atlas, &motion, &options)?;
    let mut doc = to_value(&report)?;
    options.bounds.mark_active(&mut doc);
    if given.maps {
        let map = &report.map;
        doc["maps"] = json!({
            "region": map.region,
            "grid": map.grid,
            "descriptor": report.descriptor,
            "errors": map.errors,
            "degenerate": map.degenerate,
        });
    }
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table_9_1() -> Vec<Pose> {
        let text = include_str!("../../library/examples/table9.1-control-positions.csv");
        crate::input::parse_poses(text, std::path::Path::new("table9.1.csv")).unwrap()
    }

    #[test]
    fn interpolate_passes_through_the_positions() {
        let given = table_9_1();
        let request = MotionRequest {
            interpolate: Some(10 * given.len()),
            ..Default::default()
        };
        let motion = request.motion(given.clone(), &Limits::cli()).unwrap();
        assert!(motion.is_closed());
        for (i, p) in given.iter().enumerate() {
            let q = motion.poses()[10 * i];
            assert!(
                (q.matrix() - p.matrix()).abs().max() < 1e-9,
                "{i}: {q:?} vs {p:?}"
            );
        }
        // As control positions they are not on the motion.
        let controlled = MotionRequest {
            bspline: Some(10 * given.len()),
            ..Default::default()
        };
        let q = controlled
            .motion(given.clone(), &Limits::cli())
            .unwrap()
            .poses()[10];
        assert!((q.matrix() - given[1].matrix()).abs().max() > 1e-3);
    }

    #[test]
    fn interpolate_is_checked_like_bspline() {
        let given = table_9_1();
        let both = MotionRequest {
            bspline: Some(50),
            interpolate: Some(50),
            ..Default::default()
        };
        let e = both
            .motion(given.clone(), &Limits::cli())
            .unwrap_err()
            .to_string();
        assert!(e.contains("exclude each other"), "{e}");
        let few = MotionRequest {
            interpolate: Some(2),
            ..Default::default()
        };
        let e = few
            .motion(given.clone(), &Limits::cli())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("interpolate must be between 3 and 100000"),
            "{e}"
        );
        let many = MotionRequest {
            interpolate: Some(30_000),
            ..Default::default()
        };
        let e = many.motion(given, &Limits::server()).unwrap_err();
        assert!(matches!(e, Error::TooLarge(_)), "{e}");
    }
}
