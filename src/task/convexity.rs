//! Kinematic convexity (chapter 4): the hull of a set of poses (`kinatlas hull`) and the
//! separation of a motion from a fixed displacement (`kinatlas separation`).

use clap::Args;
use serde::{Deserialize, Serialize};

use super::options::text_option;
use super::List;
use crate::convexity::separation::MAX_LEVELS;
use crate::convexity::{
    hull_of_poses, separation, HullMethod, ImageMotion, ImageSpace, LengthSource, PoseHull,
    Separation, SeparationOptions, Stop,
};
use crate::error::{echo, Error, Result};
use crate::kinematics::geom::Pose;
use crate::kinematics::motion::BSplineMotion;
use crate::limits::{within, MAX_COORDINATE, MAX_TASK_POINTS, MIN_EXTENT, MIN_MOTION_POSES};

/// A characteristic length given as an option (`--length`): finite, from [`MIN_EXTENT`]
/// to [`MAX_COORDINATE`] (its square stays a normal number beside a task's coordinates).
pub fn characteristic_length(length: f64) -> Result<ImageSpace> {
    if !(MIN_EXTENT..=MAX_COORDINATE).contains(&length) {
        return Err(Error::option(
            "length",
            format!(
                "must be a characteristic length from {MIN_EXTENT:e} to {MAX_COORDINATE:e}, got {}",
                echo(&length.to_string())
            ),
        ));
    }
    ImageSpace::new(length)
}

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
    /// The options' ranges, before any work: `--length` ([`characteristic_length`]).
    pub fn check(&self) -> Result<()> {
        self.length
            .map(characteristic_length)
            .transpose()
            .map(|_| ())
    }

    /// The extreme displacements of `poses`.
    pub fn hull(&self, poses: &[Pose]) -> Result<PoseHull> {
        let space = match self.length {
            Some(r) => characteristic_length(r)?,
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
    #[arg(long, conflicts_with_all = ["bspline", "interpolate"])]
    pub bezier: bool,
    /// The poses are the control positions of a uniform rational cubic B-spline motion
    /// (chapter 2.4; periodic unless --open), checked against N evenly spaced poses.
    #[arg(long, value_name = "N", conflicts_with = "interpolate")]
    pub bspline: Option<usize>,
    /// The poses are positions the uniform rational cubic B-spline motion passes through
    /// (chapters 5 and 9.7; periodic unless --open, open with natural ends), checked
    /// against N evenly spaced poses.
    #[arg(long, value_name = "N")]
    pub interpolate: Option<usize>,
    /// With --bspline or --interpolate: an open (clamped) spline.
    #[arg(long)]
    pub open: bool,
    /// Subdivide exactly this many levels.
    #[arg(long, value_name = "N", conflicts_with = "tolerance")]
    pub levels: Option<usize>,
    /// Subdivide until the estimate is within this fraction of the nearest pose's distance.
    #[arg(long, value_name = "T", default_value_t = SeparationRequest::default().tolerance, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Characteristic length R of the metric [default: from the motion alone, the largest
    /// distance of a pose given (a control position, or a position interpolated) from the
    /// origin, so distances to different obstacles compare].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub length: Option<f64>,
}

impl Default for SeparationRequest {
    fn default() -> Self {
        SeparationRequest {
            obstacle: List(Vec::new()),
            bezier: false,
            bspline: None,
            interpolate: None,
            open: false,
            levels: None,
            tolerance: 1e-4,
            length: None,
        }
    }
}

impl SeparationRequest {
    /// The obstacle's pose, with the other options checked ([`Self::check`]).
    pub fn obstacle(&self) -> Result<Pose> {
        self.check()?;
        match self.obstacle.0[..] {
            [x, y, theta] if [x, y, theta].iter().all(|v| v.abs() <= MAX_COORDINATE) => {
                Ok(Pose::new(x, y, theta))
            }
            [..] if self.obstacle.0.len() == 3 => Err(Error::option(
                "obstacle",
                format!(
                    "takes finite numbers X,Y,THETA of magnitude at most {MAX_COORDINATE:e}, \
                     got {}",
                    echo(&self.obstacle.to_string())
                ),
            )),
            _ => Err(Error::option(
                "obstacle",
                format!(
                    "takes three numbers X,Y,THETA, got {}",
                    self.obstacle.0.len()
                ),
            )),
        }
    }

    /// The options' ranges, before any work: `--length` ([`characteristic_length`]),
    /// `--bspline` and `--interpolate` (3 to [`MAX_TASK_POINTS`] poses checked, one of
    /// them, not with `--bezier`; `--open` only with one), `--levels` (at most
    /// [`MAX_LEVELS`]), `--tolerance` (finite and positive).
    pub fn check(&self) -> Result<()> {
        if let Some(n) = self.levels {
            within("levels", n, 0..=MAX_LEVELS)?;
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(Error::option(
                "tolerance",
                format!("must be finite and positive, got {}", self.tolerance),
            ));
        }
        if let Some(r) = self.length {
            characteristic_length(r)?;
        }
        if let Some(n) = self.bspline {
            within("bspline", n, MIN_MOTION_POSES..=MAX_TASK_POINTS)?;
        }
        if let Some(n) = self.interpolate {
            within("interpolate", n, MIN_MOTION_POSES..=MAX_TASK_POINTS)?;
        }
        let spline = self.bspline.is_some() || self.interpolate.is_some();
        if self.bspline.is_some() && self.interpolate.is_some() {
            return Err(Error::InvalidOption(
                "`bspline` and `interpolate` exclude each other: the poses are either a \
                 B-spline motion's control positions or the positions it passes through"
                    .into(),
            ));
        }
        if self.bezier && spline {
            return Err(Error::InvalidOption(
                "`bezier` excludes `bspline` and `interpolate`: the poses make one kind of motion"
                    .into(),
            ));
        }
        if self.open && !spline {
            return Err(Error::option(
                "open",
                "is for a B-spline motion (of control positions or through positions); a \
                 Bézier motion is open",
            ));
        }
        Ok(())
    }

    /// The motion the poses make, in the image space of its characteristic length: the
    /// one given, or the largest distance of a pose from the origin — of the motion alone,
    /// not of the obstacle, so that separations from different obstacles compare.
    pub fn motion(&self, poses: &[Pose]) -> Result<ImageMotion> {
        self.check()?;
        let space = match self.length {
            Some(r) => characteristic_length(r)?,
            None => ImageSpace::for_poses(poses),
        };
        match (self.bspline, self.interpolate) {
            (Some(_), _) => {
                ImageMotion::bspline(&BSplineMotion::of_controls(poses, !self.open)?, space)
            }
            (None, Some(_)) => {
                ImageMotion::bspline(&BSplineMotion::through_positions(poses, !self.open)?, space)
            }
            (None, None) => ImageMotion::bezier(poses, space),
        }
    }

    /// How the characteristic length of [`motion`](Self::motion) is chosen.
    pub fn length_from(&self) -> LengthSource {
        match (self.length, self.interpolate) {
            (Some(_), _) => LengthSource::Given,
            (None, Some(_)) => LengthSource::Positions,
            (None, None) => LengthSource::ControlPositions,
        }
    }

    /// The pose of `motion` nearest to `obstacle`.
    pub fn separation(&self, motion: &ImageMotion, obstacle: &Pose) -> Result<Separation> {
        self.check()?;
        let options = SeparationOptions {
            stop: match self.levels {
                Some(n) => Stop::Levels(n),
                None => Stop::Tolerance(self.tolerance),
            },
            samples: self
                .bspline
                .or(self.interpolate)
                .unwrap_or(SeparationOptions::default().samples),
            ..SeparationOptions::default()
        };
        let mut found = separation(motion, obstacle, &options)?;
        found.length_from = Some(self.length_from());
        Ok(found)
    }
}
