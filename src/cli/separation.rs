//! `kinatlas separation`: the location on a Bézier or B-spline motion nearest to a fixed
//! displacement (chapter 4.4).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::convexity::{separation, ImageMotion, ImageSpace, SeparationOptions, Stop};
use kinatlas::input::read_poses;
use kinatlas::kinematics::motion::BSplineMotion;
use kinatlas::report::separation::separation_png;
use kinatlas::Pose;

use super::output::print;

#[derive(Args)]
pub struct SeparationArgs {
    /// Motion file: the control positions, CSV `x,y,theta` (`theta_deg` in the header for
    /// degrees) or JSON {"poses": [[x, y, theta], ...]}; `-` reads stdin.
    file: PathBuf,
    /// The fixed displacement (the obstacle's pose), theta in radians.
    #[arg(
        long,
        value_name = "X,Y,THETA",
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    obstacle: Vec<f64>,
    /// The poses are the Bézier displacements of one rational Bézier motion (the default).
    #[arg(long, conflicts_with = "bspline")]
    bezier: bool,
    /// The poses are the control positions of a uniform rational cubic B-spline motion
    /// (chapter 2.4; periodic unless --open), checked against N evenly spaced poses.
    #[arg(long, value_name = "N")]
    bspline: Option<usize>,
    /// With --bspline: an open (clamped) spline.
    #[arg(long, requires = "bspline")]
    open: bool,
    /// Subdivide exactly this many levels.
    #[arg(long, value_name = "N", conflicts_with = "tolerance")]
    levels: Option<usize>,
    /// Subdivide until the estimate is within this fraction of the nearest pose's distance.
    #[arg(
        long,
        value_name = "T",
        default_value_t = 1e-4,
        allow_hyphen_values = true
    )]
    tolerance: f64,
    /// Characteristic length R of the metric [default: the largest distance of a control
    /// position or the obstacle from the origin].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    length: Option<f64>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Draw the motion, the hulls of each level and the nearest location (Figs. 4.4–4.5).
    #[arg(long, value_name = "OUT.png")]
    plot: Option<PathBuf>,
}

pub fn run(args: &SeparationArgs, out: &mut impl Write) -> Result<()> {
    let obstacle = match args.obstacle[..] {
        [x, y, theta] => Pose::new(x, y, theta),
        _ => anyhow::bail!(
            "--obstacle takes three numbers X,Y,THETA, got {}",
            args.obstacle.len()
        ),
    };
    let poses = read_poses(&args.file)?;
    let name = args.file.display();
    let space = match args.length {
        Some(r) => ImageSpace::new(r)?,
        None => ImageSpace::for_poses(&[poses.as_slice(), &[obstacle]].concat()),
    };
    let motion = match args.bspline {
        Some(_) => {
            let spline = if args.open {
                BSplineMotion::open(&poses)
            } else {
                BSplineMotion::periodic(&poses)
            }
            .with_context(|| format!("{name}: not the control positions of a B-spline motion"))?;
            ImageMotion::bspline(&spline, space)
        }
        None => ImageMotion::bezier(&poses, space),
    }
    .with_context(|| format!("{name}: not the control positions of a motion"))?;
    let options = SeparationOptions {
        stop: match args.levels {
            Some(n) => Stop::Levels(n),
            None => Stop::Tolerance(args.tolerance),
        },
        samples: args.bspline.unwrap_or(SeparationOptions::default().samples),
    };
    let found = separation(&motion, &obstacle, &options)
        .with_context(|| format!("cannot separate {name} from the obstacle"))?;
    if let Some(file) = &args.plot {
        separation_png(file, &motion, &found)
            .with_context(|| format!("cannot write {}", file.display()))?;
    }
    print(out, args.json, &found, || found.to_table())
}
