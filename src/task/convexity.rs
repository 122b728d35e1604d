//! Kinematic convexity (chapter 4): the hull of a set of poses (`kinatlas hull`) and the
//! separation of a motion from a fixed displacement (`kinatlas separation`).

use clap::Args;
use serde::{Deserialize, Serialize};

use super::options::text_option;
use super::List;
use crate::convexity::{
    hull_of_poses, separation, HullMethod, ImageMotion, ImageSpace, PoseHull, Separation,
    SeparationOptions, Stop,
};
use crate::error::{Error, Result};
use crate::kinematics::geom::Pose;
use crate::kinematics::motion::BSplineMotion;

/// The hull algorithm (`--method`): `auto` takes the chapter's naive one up to 16 poses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HullChoice {
    /// The naive algorithm for small sets, quickhull beyond.
    #[default]
    Auto,
    /// The chapter's algorithm over all simplices.
    Naive,
    /// Quickhull on the central projection.
    Quickhull,
}

text_option!(HullChoice {
    HullChoice::Auto => "auto",
    HullChoice::Naive => "naive",
    HullChoice::Quickhull => "quickhull",
});

/// What a hull asks besides its poses.
#[derive(Args, Clone, Debug, Default, Deserialize, Serialize)]
#[serde(default)]
pub struct HullRequest {
    /// Algorithm: naive (the chapter's), quickhull, or auto (naive up to 16 poses).
    #[arg(long, default_value_t = HullChoice::Auto)]
    pub method: HullChoice,
    /// Characteristic length R of the image space [default: the largest distance of a
    /// pose from the origin].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub length: Option<f64>,
}

impl HullRequest {
    /// The extreme displacements of `poses`.
    pub fn hull(&self, poses: &[Pose]) -> Result<PoseHull> {
        let space = match self.length {
            Some(r) => ImageSpace::new(r)?,
            None => ImageSpace::for_poses(poses),
        };
        let method = match self.method {
            HullChoice::Auto => None,
            HullChoice::Naive => Some(HullMethod::Naive),
            HullChoice::Quickhull => Some(HullMethod::Quickhull),
        };
        hull_of_poses(poses, space, method)
    }
}

/// What a separation asks besides the motion's control positions.
#[derive(Args, Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct SeparationRequest {
    /// The fixed displacement (the obstacle's pose), theta in radians.
    #[arg(
        long,
        value_name = "X,Y,THETA",
        allow_hyphen_values = true,
        required = true
    )]
    pub obstacle: List<f64>,
    /// The poses are the Bézier displacements of one rational Bézier motion (the default).
    #[arg(long, conflicts_with = "bspline")]
    pub bezier: bool,
    /// The poses are the control positions of a uniform rational cubic B-spline motion
    /// (chapter 2.4; periodic unless --open), checked against N evenly spaced poses.
    #[arg(long, value_name = "N")]
    pub bspline: Option<usize>,
    /// With --bspline: an open (clamped) spline.
    #[arg(long, requires = "bspline")]
    pub open: bool,
    /// Subdivide exactly this many levels.
    #[arg(long, value_name = "N", conflicts_with = "tolerance")]
    pub levels: Option<usize>,
    /// Subdivide until the estimate is within this fraction of the nearest pose's distance.
    #[arg(long, value_name = "T", default_value_t = SeparationRequest::default().tolerance, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Characteristic length R of the metric [default: the largest distance of a control
    /// position or the obstacle from the origin].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub length: Option<f64>,
}

impl Default for SeparationRequest {
    fn default() -> Self {
        SeparationRequest {
            obstacle: List(Vec::new()),
            bezier: false,
            bspline: None,
            open: false,
            levels: None,
            tolerance: 1e-4,
            length: None,
        }
    }
}

impl SeparationRequest {
    /// The obstacle's pose.
    pub fn obstacle(&self) -> Result<Pose> {
        match self.obstacle.0[..] {
            [x, y, theta] => Ok(Pose::new(x, y, theta)),
            _ => Err(Error::option(
                "obstacle",
                format!(
                    "takes three numbers X,Y,THETA, got {}",
                    self.obstacle.0.len()
                ),
            )),
        }
    }

    /// The motion the poses control, in the image space of the poses and the obstacle.
    pub fn motion(&self, poses: &[Pose], obstacle: &Pose) -> Result<ImageMotion> {
        let space = match self.length {
            Some(r) => ImageSpace::new(r)?,
            None => ImageSpace::for_poses(&[poses, &[*obstacle]].concat()),
        };
        match self.bspline {
            Some(_) => ImageMotion::bspline(&BSplineMotion::of_controls(poses, !self.open)?, space),
            None => ImageMotion::bezier(poses, space),
        }
    }

    /// The pose of `motion` nearest to `obstacle`.
    pub fn separation(&self, motion: &ImageMotion, obstacle: &Pose) -> Result<Separation> {
        let options = SeparationOptions {
            stop: match self.levels {
                Some(n) => Stop::Levels(n),
                None => Stop::Tolerance(self.tolerance),
            },
            samples: self.bspline.unwrap_or(SeparationOptions::default().samples),
        };
        separation(motion, obstacle, &options)
    }
}
