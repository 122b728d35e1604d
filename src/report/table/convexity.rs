//! Kinematic convexity (chapter 4) as `kinatlas hull` and `separation` print it.

use crate::convexity::hull::PoseHull;
use crate::convexity::separation::{LengthSource, Separation};

impl PoseHull {
    /// A readable summary.
    pub fn to_table(&self) -> String {
        let mut out = format!(
            "{} of {} displacements are extreme (hull of dimension {}, {:?}, characteristic length {:.4})\n\
             index  x           y           theta\n",
            self.extreme.len(),
            self.poses,
            self.dimension,
            self.method,
            self.length
        );
        for e in &self.extreme {
            let [x, y, t] = e.pose;
            out.push_str(&format!(
                "{:>5}  {x:<10.4}  {y:<10.4}  {t:<10.4}\n",
                e.index
            ));
        }
        out
    }
}

impl Separation {
    /// A readable summary.
    pub fn to_table(&self) -> String {
        let [x, y, theta] = self.nearest.pose;
        let from = match self.length_from {
            Some(LengthSource::Given) => ", given",
            Some(LengthSource::ControlPositions) => ", of the control positions",
            Some(LengthSource::Positions) => ", of the positions",
            None => "",
        };
        let mut out = format!(
            "distance {:.6} (characteristic length {:.4}{from}) at t = {:.6}: pose x {:.4}, y {:.4}, theta {:.4}\n\
             level  estimate    hulls\n",
            self.distance, self.length, self.nearest.t, x, y, theta
        );
        for (level, (d, n)) in self.levels.iter().zip(&self.pieces).enumerate() {
            out.push_str(&format!("{level:>5}  {d:<10.6}  {n:>5}\n"));
        }
        if let Some(s) = &self.sampled {
            out.push_str(&format!(
                "check: best of {} evenly spaced poses {:.6} at t = {:.6}\n",
                s.samples, s.distance, s.t
            ));
        }
        out
    }
}
