//! Constraint families: the mechanically realizable curves the library is made of
//! (reference Table 8.1, Fig. 7.9, chapters 7.4, 9.5, 10.4).
//!
//! Each family is a generator behind [`Family`]: candidates are numbered, and candidate `i`
//! always yields the same entries, so a build is the same on any number of threads. Every
//! entry keeps the parameters that regenerate its curve exactly ([`FamilyKind::curve`]);
//! curves are in a canonical placement (unit size, origin-centred where that means
//! anything) and the alignment places them onto a task.

mod conic;
mod four_bar;
mod simple;
mod six_bar;

pub use conic::{HyperbolaFamily, ParabolaFamily};
pub use four_bar::{
    linkage_of as four_bar_linkage, FourBarFamily, FourBarPortionFamily, Sampling, COUPLER_SAMPLES,
    PORTION_POINTS,
};
pub use simple::{ArcFamily, CircleFamily, EllipseFamily, LineFamily};
pub use six_bar::{params_of as six_bar_params, six_bar_of, SixBarFamily, SIX_BAR_SAMPLES};

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kinematics::linkage::SixBarKind;
use crate::shape::curve::Curve;

/// Points of the parametric sampling from which a simple family's curve is resampled.
pub const CURVE_POINTS: usize = 512;

/// A family of constraint curves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FamilyKind {
    /// Unit circle, counter-clockwise from (1, 0): a revolute crank.
    Circle,
    /// Unit-circle arc from (1, 0) counter-clockwise over a central angle, double traced:
    /// a rocker.
    Arc,
    /// Segment from (1, 0) to (-1, 0), double traced: a slider.
    Line,
    /// Ellipse with semi-axes 1 and `rho`: an elliptical trammel (or geared 2R).
    Ellipse,
    /// Arc of the parabola `y = x^2`, double traced.
    Parabola,
    /// Arc of the hyperbola branch `(cosh t, beta sinh t)`, double traced.
    Hyperbola,
    /// One circuit of a four-bar coupler curve.
    FourBar,
    /// An open portion of a four-bar coupler curve, double traced: what open tasks match.
    FourBarPortion,
    /// One circuit of a Stephenson III six-bar's curve.
    StephensonIii,
    /// One circuit of a Watt I six-bar's curve.
    WattI,
}

impl FamilyKind {
    /// The curve and four-bar families, in the order a library stores them: the shape
    /// comparison's classes. The six-bar families ([`FamilyKind::SIX_BARS`]) follow them.
    pub const ALL: [FamilyKind; 8] = [
        FamilyKind::Circle,
        FamilyKind::Arc,
        FamilyKind::Line,
        FamilyKind::Ellipse,
        FamilyKind::Parabola,
        FamilyKind::Hyperbola,
        FamilyKind::FourBar,
        FamilyKind::FourBarPortion,
    ];

    /// The six-bar families, after [`FamilyKind::ALL`]'s in a library.
    pub const SIX_BARS: [FamilyKind; 2] = [FamilyKind::StephensonIii, FamilyKind::WattI];

    /// The six-bar kind of a six-bar family.
    pub fn six_bar(self) -> Option<SixBarKind> {
        match self {
            FamilyKind::StephensonIii => Some(SixBarKind::StephensonIii),
            FamilyKind::WattI => Some(SixBarKind::WattI),
            _ => None,
        }
    }

    /// The stable name (DESIGN constraint `family`).
    pub fn name(self) -> &'static str {
        match self {
            FamilyKind::Circle => "circle",
            FamilyKind::Arc => "arc",
            FamilyKind::Line => "line",
            FamilyKind::Ellipse => "ellipse",
            FamilyKind::Parabola => "parabola",
            FamilyKind::Hyperbola => "hyperbola",
            FamilyKind::FourBar => "four-bar",
            FamilyKind::FourBarPortion => "four-bar-portion",
            FamilyKind::StephensonIii => "stephenson-iii",
            FamilyKind::WattI => "watt-i",
        }
    }

    /// The family with this stable name.
    pub fn from_name(name: &str) -> Option<FamilyKind> {
        Self::ALL
            .into_iter()
            .chain(Self::SIX_BARS)
            .find(|k| k.name() == name)
    }

    /// The mechanism type that realizes the family's curves (DESIGN mechanism names).
    pub fn mechanism(self) -> &'static str {
        match self {
            FamilyKind::Circle => "crank",
            FamilyKind::Arc => "rocker",
            FamilyKind::Line => "slider",
            FamilyKind::Ellipse => "trammel",
            FamilyKind::Parabola | FamilyKind::Hyperbola => "conic-generator",
            FamilyKind::FourBar | FamilyKind::FourBarPortion => "four-bar",
            FamilyKind::StephensonIii => "stephenson-iii",
            FamilyKind::WattI => "watt-i",
        }
    }

    /// Version of the family's generator; bumped whenever a stored curve would change.
    pub fn version(self) -> u32 {
        1
    }

    /// Regenerates an entry's curve from its stored parameters.
    pub fn curve(self, params: &[f64]) -> Result<Curve> {
        self.curve_traced(params, four_bar::COUPLER_SAMPLES)
    }

    /// [`FamilyKind::curve`] with a four-bar's or six-bar's circuit traced at `samples`
    /// input positions (other families are regenerated as stored).
    pub fn curve_traced(self, params: &[f64], samples: usize) -> Result<Curve> {
        let want = match self {
            FamilyKind::Circle | FamilyKind::Line => 0,
            FamilyKind::Arc | FamilyKind::Ellipse => 1,
            FamilyKind::Parabola => 2,
            FamilyKind::Hyperbola => 3,
            FamilyKind::FourBar => four_bar::PARAMS,
            FamilyKind::FourBarPortion => four_bar::PARAMS + 2,
            FamilyKind::StephensonIii | FamilyKind::WattI => six_bar::PARAMS,
        };
        if params.len() != want || params.iter().any(|p| !p.is_finite()) {
            return Err(Error::InvalidOption(format!(
                "a {} entry has {want} finite parameters, got {params:?}",
                self.name()
            )));
        }
        match self {
            FamilyKind::Circle => simple::circle(),
            FamilyKind::Arc => simple::arc(params[0]),
            FamilyKind::Line => simple::line(),
            FamilyKind::Ellipse => simple::ellipse(params[0]),
            FamilyKind::Parabola => conic::parabola(params[0], params[1]),
            FamilyKind::Hyperbola => conic::hyperbola(params[0], params[1], params[2]),
            FamilyKind::FourBar => four_bar::curve(params, samples),
            FamilyKind::FourBarPortion => four_bar::portion(params, samples),
            FamilyKind::StephensonIii => six_bar::curve(SixBarKind::StephensonIii, params, samples),
            FamilyKind::WattI => six_bar::curve(SixBarKind::WattI, params, samples),
        }
    }
}

impl fmt::Display for FamilyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One generated library entry.
#[derive(Clone, Debug)]
pub struct Generated {
    /// Parameters that regenerate the curve with [`FamilyKind::curve`].
    pub params: Vec<f64>,
    /// A class label within the family (the Grashof class of a four-bar), if any.
    pub class: Option<&'static str>,
    /// The curve.
    pub curve: Curve,
}

/// A generator of one family's entries.
pub trait Family: Send + Sync {
    /// Which family.
    fn kind(&self) -> FamilyKind;
    /// How many candidates there are; entries come from candidates in order.
    fn candidates(&self) -> usize;
    /// When set, generation stops once this many entries exist (candidates yielding none
    /// or several, as four-bars do, make the entry count unknown in advance).
    fn target_entries(&self) -> Option<usize> {
        None
    }
    /// The entries of candidate `index` (none, when the candidate is not realizable).
    fn generate(&self, index: usize) -> Vec<Generated>;
    /// The generator's settings, as recorded in the library file.
    fn settings(&self) -> serde_json::Value;
}

/// `count` values evenly spaced over `[from, to]` (the midpoint when `count` is 1).
pub(crate) fn grid(from: f64, to: f64, count: usize, i: usize) -> f64 {
    if count <= 1 {
        0.5 * (from + to)
    } else {
        from + (to - from) * i as f64 / (count - 1) as f64
    }
}

/// An inclusive range of a parameter and how many grid values it takes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values.
    pub count: usize,
}

impl GridSpec {
    /// The `i`-th value.
    pub fn value(&self, i: usize) -> f64 {
        grid(self.from, self.to, self.count, i)
    }

    /// Checks that the range is finite, ordered and within `[lo, hi]`.
    pub fn validate(&self, what: &str, lo: f64, hi: f64) -> Result<()> {
        let ok = self.from.is_finite()
            && self.to.is_finite()
            && self.from <= self.to
            && self.from >= lo
            && self.to <= hi
            && self.count > 0;
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidOption(format!(
                "{what}: expected {lo} <= from <= to <= {hi} and count > 0, got {self:?}"
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_parameters_are_checked() {
        for kind in FamilyKind::ALL.into_iter().chain(FamilyKind::SIX_BARS) {
            assert_eq!(FamilyKind::from_name(kind.name()), Some(kind));
        }
        assert!(FamilyKind::Ellipse.curve(&[]).is_err());
        assert!(FamilyKind::Arc.curve(&[f64::NAN]).is_err());
        assert!(FamilyKind::Circle.curve(&[]).unwrap().is_closed());
    }
}
