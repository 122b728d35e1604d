//! The documented bounds of every size a caller chooses: task sizes, coordinates, option
//! values. Each is checked where it enters, before any work, so no request can ask for
//! unbounded time or memory (library/guide/reference.md, "Limits").

use std::fmt::Display;
use std::ops::RangeInclusive;

use crate::error::{echo, Error, Result};

/// Fewest points of a path.
pub const MIN_PATH_POINTS: usize = 5;
/// Fewest poses of a motion.
pub const MIN_MOTION_POSES: usize = 3;
/// Most points of a path or poses of a motion, given or sampled from a B-spline.
pub const MAX_TASK_POINTS: usize = 100_000;
/// Largest coordinate magnitude of a task: the fourth powers of coordinates (conic fits,
/// squared distances of squared lengths) stay inside `f64`.
pub const MAX_COORDINATE: f64 = 1e50;
/// Smallest extent of a task (its largest distance from its first point): above it, the
/// fourth powers of its dimensions stay normal numbers.
pub const MIN_EXTENT: f64 = 1e-50;
/// Smallest extent of a task relative to its largest coordinate magnitude: below it the
/// shape is lost in the coordinates' rounding (an `f64` holds about 16 digits).
pub const MIN_RELATIVE_EXTENT: f64 = 1e-12;
/// Most control positions of one Bézier motion (`separation --bezier`, degree 15): the
/// nearest point of a piece's hull solves every face of at most four of its Bézier points,
/// C(n, 1) + … + C(n, 4) systems (2,516 for 16), so the work grows with the fourth power of
/// their number; longer motions are B-spline motions (`--bspline`), cubic pieces.
pub const MAX_BEZIER_CONTROLS: usize = 16;
/// Most face systems one separation solves over all its subdivision levels (about 1 s):
/// past it subdivision stops, its bounds still valid (as at the piece limit).
pub const MAX_SEPARATION_SOLVES: usize = 1 << 22;
/// Results of one query (`-k`).
pub const RESULTS: RangeInclusive<usize> = 1..=1_000;
/// Error-map grid points per side.
pub const GRID: RangeInclusive<usize> = 2..=1_000;
/// Arc-length samples of a described curve.
pub const SAMPLES: RangeInclusive<usize> = 8..=1 << 20;
/// Crank steps per turn of an analysed circuit (`analyze --samples`): a rocking circuit's
/// trace goes out and back, at most four times this many samples, each solving every
/// dimension's sensitivity through every dyad.
pub const ANALYSIS_SAMPLES: RangeInclusive<usize> = 8..=16_384;
/// Largest input speed of an analysis, revolutions per minute either way.
pub const MAX_ANALYSIS_SPEED: f64 = 1e6;
/// Most task points an analysis times on its circuit (each against every sample).
pub const MAX_TIMING_POINTS: usize = 10_000;
/// Largest tolerance `±D` of an analysis as a fraction of the shortest link: beyond it the
/// band's first-order model says little.
pub const MAX_TOLERANCE_FRACTION: f64 = 0.1;
/// Worker threads of a build.
pub const THREADS: RangeInclusive<usize> = 1..=1_024;

/// Whether an extent is a shape at all for coordinates of up to `magnitude`: above
/// [`MIN_EXTENT`] and [`MIN_RELATIVE_EXTENT`] of the magnitude.
pub fn resolves(extent: f64, magnitude: f64) -> bool {
    extent >= MIN_EXTENT.max(MIN_RELATIVE_EXTENT * magnitude)
}

/// `value` when inside `range`, else an error naming `name` and the range: an
/// [`Error::Option`] when `name` is a user's option (a key such as `grid` or a flag such as
/// `--grid`), an [`Error::InvalidOption`] for an internal size named in words.
pub fn within<T: PartialOrd + Display + Copy>(
    name: &str,
    value: T,
    range: RangeInclusive<T>,
) -> Result<T> {
    if range.contains(&value) {
        return Ok(value);
    }
    let problem = format!(
        "must be between {} and {}, got {}",
        range.start(),
        range.end(),
        echo(&value.to_string())
    );
    Err(if name.contains(' ') {
        Error::InvalidOption(format!("{name} {problem}"))
    } else {
        Error::option(name, problem)
    })
}

/// Refuses a task of fewer than `fewest` or more than [`MAX_TASK_POINTS`] `items`.
pub fn task_size(items: &str, count: usize, fewest: usize) -> Result<()> {
    if count < fewest {
        return Err(Error::Degenerate(format!(
            "at least {fewest} {items} are needed, found {count}"
        )));
    }
    if count > MAX_TASK_POINTS {
        return Err(Error::TooLarge(format!(
            "{count} {items}; at most {MAX_TASK_POINTS} are accepted"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_names_the_option_and_its_range() {
        assert_eq!(within("-k", 5, RESULTS).unwrap(), 5);
        let m = within("-k", 0, RESULTS).unwrap_err().to_string();
        assert!(m.contains("-k must be between 1 and 1000, got 0"), "{m}");
        assert!(task_size("points", MAX_TASK_POINTS, MIN_PATH_POINTS).is_ok());
        let m = task_size("points", MAX_TASK_POINTS + 1, MIN_PATH_POINTS)
            .unwrap_err()
            .to_string();
        assert!(m.contains("at most 100000"), "{m}");
        let m = task_size("poses", 2, MIN_MOTION_POSES)
            .unwrap_err()
            .to_string();
        assert!(m.contains("at least 3 poses are needed, found 2"), "{m}");
    }
}
