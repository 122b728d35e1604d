//! Dense families of four-bar coupler curves: link ratios in `[1/K, K]` (eq. 6.32), coupler
//! points over a region of the coupler plane, every circuit its own entry.
//!
//! An entry's parameters are `[crank, coupler, rocker, u, v, circuit]` for the linkage with
//! ground pivots `A0 = (0, 0)`, `B0 = (1, 0)` (ground length 1), coupler point `(u, v)` in the
//! coupler frame, and `circuit` the index into [`FourBar::circuits`] traced with
//! [`COUPLER_SAMPLES`] samples.

use serde::{Deserialize, Serialize};

use super::{Family, FamilyKind, Generated};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::FourBar;
use crate::shape::curve::Curve;

/// Stored parameters per entry.
pub(super) const PARAMS: usize = 6;
/// Points of a stored portion, evenly spaced by arc length.
pub const PORTION_POINTS: usize = 129;
/// Samples per circuit when tracing a coupler curve.
pub const COUPLER_SAMPLES: usize = 256;

/// How candidates cover the five-dimensional design space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// The Halton sequence in bases 2, 3, 5, 7, 11, until the target entry count is reached.
    Halton,
    /// A full grid with this many values per axis (`n^5` candidates).
    Grid(usize),
}

/// The four-bar coupler-curve family.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourBarFamily {
    /// Target number of coupler curves (entries) for Halton sampling.
    pub curves: usize,
    /// `K`: every link ratio within `[1/K, K]`, ground included (eq. 6.32).
    pub max_link_ratio: f64,
    /// `[u0, v0, u1, v1]`: the coupler-point region in units of the coupler length.
    pub coupler_region: [f64; 4],
    /// Candidate sampling.
    pub sampling: Sampling,
}

impl FourBarFamily {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        let [u0, v0, u1, v1] = self.coupler_region;
        let region_ok = self.coupler_region.iter().all(|x| x.is_finite()) && u0 < u1 && v0 < v1;
        let k_ok = self.max_link_ratio > 1.0 && self.max_link_ratio <= 100.0;
        let grid_ok = match self.sampling {
            Sampling::Grid(n) => (2..=200).contains(&n),
            Sampling::Halton => true,
        };
        if region_ok && k_ok && grid_ok {
            Ok(())
        } else {
            Err(Error::InvalidOption(format!(
                "four_bar: need max_link_ratio in (1, 100], coupler_region [u0, v0, u1, v1] with \
                 u0 < u1 and v0 < v1, grid per axis in 2..=200; got {self:?}"
            )))
        }
    }

    /// The candidate's unit-cube coordinates.
    fn unit_point(&self, index: usize) -> [f64; 5] {
        match self.sampling {
            Sampling::Halton => {
                let i = index as u64 + 1;
                [2, 3, 5, 7, 11].map(|b| radical_inverse(i, b))
            }
            Sampling::Grid(n) => {
                let mut rest = index;
                [0; 5].map(|_| {
                    let d = rest % n;
                    rest /= n;
                    (d as f64 + 0.5) / n as f64
                })
            }
        }
    }

    /// The linkage of candidate `index`, if its link ratios satisfy eq. 6.32.
    pub fn linkage(&self, index: usize) -> Option<FourBar> {
        let x = self.unit_point(index);
        let k = self.max_link_ratio;
        let len = |t: f64| k.powf(2.0 * t - 1.0);
        let (crank, coupler, rocker) = (len(x[0]), len(x[1]), len(x[2]));
        let links = [1.0, crank, coupler, rocker];
        let (lo, hi) = links
            .iter()
            .fold((f64::MAX, 0.0f64), |(lo, hi), &l| (lo.min(l), hi.max(l)));
        if hi / lo > k {
            return None;
        }
        let [u0, v0, u1, v1] = self.coupler_region;
        let u = coupler * (u0 + (u1 - u0) * x[3]);
        let v = coupler * (v0 + (v1 - v0) * x[4]);
        FourBar::new(
            [Point::new(0.0, 0.0), Point::new(1.0, 0.0)],
            crank,
            coupler,
            rocker,
            [u, v],
        )
        .ok()
    }
}

/// The van der Corput radical inverse of `i` in base `b`.
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut value, mut scale) = (0.0, 1.0 / b as f64);
    while i > 0 {
        value += (i % b) as f64 * scale;
        i /= b;
        scale /= b as f64;
    }
    value
}

fn entries(linkage: &FourBar) -> Vec<Generated> {
    let class = linkage.grashof().name();
    linkage
        .circuits(COUPLER_SAMPLES)
        .into_iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let curve = Curve::closed(c.points).ok()?;
            let params = vec![
                linkage.crank,
                linkage.coupler,
                linkage.rocker,
                linkage.coupler_point[0],
                linkage.coupler_point[1],
                i as f64,
            ];
            Some(Generated {
                params,
                class: Some(class),
                curve,
            })
        })
        .collect()
}

/// The linkage of stored parameters.
pub fn linkage_of(params: &[f64]) -> Result<FourBar> {
    FourBar::new(
        [Point::new(0.0, 0.0), Point::new(1.0, 0.0)],
        params[0],
        params[1],
        params[2],
        [params[3], params[4]],
    )
}

/// Regenerates a stored coupler curve, traced at `samples` input positions (the library's
/// own curves at [`COUPLER_SAMPLES`]).
pub(super) fn curve(params: &[f64], samples: usize) -> Result<Curve> {
    let linkage = linkage_of(params)?;
    let circuit = params[5] as usize;
    linkage
        .circuit(circuit, samples)
        .ok_or_else(|| Error::InvalidOption(format!("the linkage has no circuit {circuit}")))
        .and_then(|c| Curve::closed(c.points))
}

/// Regenerates a stored portion: `[.., circuit, start, fraction]`, the part of the circuit
/// from arc-length fraction `start` over `fraction` of its length, its circuit traced at
/// `samples` input positions.
pub(super) fn portion(params: &[f64], samples: usize) -> Result<Curve> {
    curve(&params[..PARAMS], samples)?.portion(params[PARAMS], params[PARAMS + 1], PORTION_POINTS)
}

/// Open portions of four-bar coupler curves: every circuit of the Halton linkages cut at
/// `starts` evenly spaced start points, once per fraction of its length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourBarPortionFamily {
    /// Target number of portions (entries).
    pub curves: usize,
    /// Portion lengths as fractions of the circuit's length, each in (0, 1).
    pub fractions: Vec<f64>,
    /// Start points per circuit and fraction.
    pub starts: usize,
    /// `K` of eq. 6.32, as for [`FourBarFamily`].
    pub max_link_ratio: f64,
    /// The coupler-point region, as for [`FourBarFamily`].
    pub coupler_region: [f64; 4],
}

impl FourBarPortionFamily {
    fn linkages(&self) -> FourBarFamily {
        FourBarFamily {
            curves: self.curves,
            max_link_ratio: self.max_link_ratio,
            coupler_region: self.coupler_region,
            sampling: Sampling::Halton,
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        self.linkages().validate()?;
        if self.fractions.is_empty()
            || self.fractions.iter().any(|f| !(*f > 0.0 && *f < 1.0))
            || self.starts == 0
        {
            return Err(Error::InvalidOption(format!(
                "four_bar_portions: fractions in (0, 1) and at least one start, got {:?} and {}",
                self.fractions, self.starts
            )));
        }
        Ok(())
    }
}

impl Family for FourBarPortionFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::FourBarPortion
    }
    fn candidates(&self) -> usize {
        usize::MAX
    }
    fn target_entries(&self) -> Option<usize> {
        Some(self.curves)
    }
    fn generate(&self, index: usize) -> Vec<Generated> {
        let Some(linkage) = self.linkages().linkage(index) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for loop_entry in entries(&linkage) {
            for &fraction in &self.fractions {
                for k in 0..self.starts {
                    let start = k as f64 / self.starts as f64;
                    if let Ok(curve) = loop_entry.curve.portion(start, fraction, PORTION_POINTS) {
                        let mut params = loop_entry.params.clone();
                        params.extend([start, fraction]);
                        out.push(Generated {
                            params,
                            class: loop_entry.class,
                            curve,
                        });
                    }
                }
            }
        }
        out
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

impl Family for FourBarFamily {
    fn kind(&self) -> FamilyKind {
        FamilyKind::FourBar
    }
    fn candidates(&self) -> usize {
        match self.sampling {
            Sampling::Halton => usize::MAX,
            Sampling::Grid(n) => n.pow(5),
        }
    }
    fn target_entries(&self) -> Option<usize> {
        match self.sampling {
            Sampling::Halton => Some(self.curves),
            Sampling::Grid(_) => None,
        }
    }
    fn generate(&self, index: usize) -> Vec<Generated> {
        self.linkage(index).map(|l| entries(&l)).unwrap_or_default()
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family(sampling: Sampling) -> FourBarFamily {
        FourBarFamily {
            curves: 100,
            max_link_ratio: 5.0,
            coupler_region: [-1.0, -1.5, 2.0, 1.5],
            sampling,
        }
    }

    #[test]
    fn candidates_respect_the_link_ratio_bound() {
        let f = family(Sampling::Halton);
        let mut accepted = 0;
        for i in 0..500 {
            if let Some(l) = f.linkage(i) {
                accepted += 1;
                let links = [l.ground_length(), l.crank, l.coupler, l.rocker];
                let hi = links.iter().cloned().fold(0.0, f64::max);
                let lo = links.iter().cloned().fold(f64::MAX, f64::min);
                assert!(hi / lo <= 5.0 + 1e-12);
            }
        }
        assert!(accepted > 100, "{accepted}");
    }

    #[test]
    fn stored_parameters_regenerate_the_same_curve() {
        let f = family(Sampling::Halton);
        let generated: Vec<Generated> = (0..60).flat_map(|i| f.generate(i)).collect();
        assert!(generated.len() > 20);
        for g in &generated {
            let again = curve(&g.params, COUPLER_SAMPLES).unwrap();
            assert_eq!(again.points(), g.curve.points());
        }
    }

    #[test]
    fn portions_regenerate_from_their_parameters() {
        let f = FourBarPortionFamily {
            curves: 100,
            fractions: vec![0.3, 0.5],
            starts: 3,
            max_link_ratio: 5.0,
            coupler_region: [-1.0, -1.5, 2.0, 1.5],
        };
        let generated: Vec<Generated> = (0..10).flat_map(|i| f.generate(i)).collect();
        assert!(generated.len() >= 6 && generated.len().is_multiple_of(6));
        for g in &generated {
            assert!(!g.curve.is_closed());
            assert_eq!(
                portion(&g.params, COUPLER_SAMPLES).unwrap().points(),
                g.curve.points()
            );
        }
    }

    #[test]
    fn grid_sampling_visits_cell_centres() {
        let f = family(Sampling::Grid(3));
        assert_eq!(f.candidates(), 243);
        assert_eq!(f.unit_point(0), [0.5 / 3.0; 5]);
        assert_eq!(f.unit_point(242), [2.5 / 3.0; 5]);
        assert!((radical_inverse(3, 2) - 0.75).abs() < 1e-15);
    }
}
