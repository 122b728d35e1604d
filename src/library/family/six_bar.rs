//! Dense families of six-bar coupler curves: Stephenson III and Watt I ([`SixBar`]) on a
//! base four-bar with ground pivots `A0 = (0, 0)`, `B0 = (1, 0)`, their crank turning fully
//! and every loop's transmission angle above a bound over the whole turn (so each circuit is
//! toggle-free and no member sits near a toggle).
//!
//! An entry's parameters are `[crank, coupler, rocker, u, v, branch, anchor_x, anchor_y,
//! link_c, link_e, side, point_u, point_v]`: the [`SixBar`]'s fields in order, `branch` 0 for
//! [`Branch::Plus`] and 1 for [`Branch::Minus`], `side` 0 for [`Side::Left`] and 1 for
//! [`Side::Right`]. Each candidate's four (branch, side) circuits are its entries (those
//! that pass the filters).

use serde::{Deserialize, Serialize};

use super::{Family, FamilyKind, Generated};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::{Branch, FourBar, Side, SixBar, SixBarKind};
use crate::shape::curve::Curve;

/// Stored parameters per entry.
pub(super) const PARAMS: usize = 13;
/// Samples per circuit when tracing a six-bar's curve (as a four-bar's).
pub const SIX_BAR_SAMPLES: usize = super::COUPLER_SAMPLES;
/// Input angles at which a candidate's transmission angles are checked.
const TRANSMISSION_SAMPLES: usize = 128;
/// Primes for the Halton sequence over the eleven continuous dimensions.
const PRIMES: [u64; 11] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31];

/// A six-bar family's settings (the preset's `[stephenson_iii]` or `[watt_i]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SixBarFamily {
    /// Which six-bar; set from the preset section, not written in it.
    #[serde(skip, default = "default_kind")]
    pub kind: SixBarKind,
    /// Target number of curves (entries); candidates follow the Halton sequence.
    pub curves: usize,
    /// `K`: every link length within `[1/K, K]` of the ground length, as for four-bars.
    pub max_link_ratio: f64,
    /// `[u0, v0, u1, v1]`: the base four-bar's coupler joint `C`, in coupler lengths.
    pub coupler_region: [f64; 4],
    /// `[x0, y0, x1, y1]`: the dyad's anchor: the pivot `C0` in ground lengths (Stephenson
    /// III) or the rocker point in rocker lengths (Watt I).
    pub anchor_region: [f64; 4],
    /// `[u0, v0, u1, v1]`: the traced point on the dyad's link `C D`, in lengths of `C D`.
    pub point_region: [f64; 4],
    /// Every loop's transmission angle stays at least this far from a toggle (degrees).
    pub min_transmission_deg: f64,
}

fn default_kind() -> SixBarKind {
    SixBarKind::StephensonIii
}

impl SixBarFamily {
    /// Checks the settings; errors name the preset section.
    pub fn validate(&self) -> Result<()> {
        let region = |r: &[f64; 4]| r.iter().all(|x| x.is_finite()) && r[0] < r[2] && r[1] < r[3];
        let ok = region(&self.coupler_region)
            && region(&self.anchor_region)
            && region(&self.point_region)
            && self.max_link_ratio > 1.0
            && self.max_link_ratio <= 100.0
            && self.min_transmission_deg > 0.0
            && self.min_transmission_deg < 90.0;
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidOption(format!(
                "{}: need max_link_ratio in (1, 100], regions [x0, y0, x1, y1] with x0 < x1 \
                 and y0 < y1, min_transmission_deg in (0, 90); got {self:?}",
                section(self.kind)
            )))
        }
    }

    /// The candidate's unit-cube coordinates.
    fn unit_point(index: usize) -> [f64; 11] {
        let i = index as u64 + 1;
        PRIMES.map(|b| radical_inverse(i, b))
    }

    /// Candidate `index` on `branch` and `side`, before the filters; `None` outside the
    /// link-ratio bound.
    pub fn six_bar(&self, index: usize, branch: Branch, side: Side) -> Option<SixBar> {
        let x = Self::unit_point(index);
        let k = self.max_link_ratio;
        let len = |t: f64| k.powf(2.0 * t - 1.0);
        let (crank, coupler, rocker) = (len(x[0]), len(x[1]), len(x[2]));
        let (link_c, link_e) = (len(x[3]), len(x[4]));
        let links = [1.0, crank, coupler, rocker, link_c, link_e];
        let (lo, hi) = links
            .iter()
            .fold((f64::MAX, 0.0f64), |(lo, hi), &l| (lo.min(l), hi.max(l)));
        if hi / lo > k {
            return None;
        }
        let at =
            |r: &[f64; 4], s: f64, t: f64| [r[0] + (r[2] - r[0]) * s, r[1] + (r[3] - r[1]) * t];
        let c = at(&self.coupler_region, x[5], x[6]);
        let anchor = at(&self.anchor_region, x[7], x[8]);
        let anchor = match self.kind {
            SixBarKind::StephensonIii => anchor,
            SixBarKind::WattI => [rocker * anchor[0], rocker * anchor[1]],
        };
        let point = at(&self.point_region, x[9], x[10]);
        let four_bar = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(1.0, 0.0)],
            crank,
            coupler,
            rocker,
            [coupler * c[0], coupler * c[1]],
        )
        .ok()?;
        let six_bar = SixBar {
            kind: self.kind,
            four_bar,
            branch,
            anchor,
            link_c,
            link_e,
            side,
            point: [link_c * point[0], link_c * point[1]],
        };
        six_bar.validate().ok()?;
        Some(six_bar)
    }

    /// True when the candidate's crank turns fully with every loop's transmission angle
    /// above the bound.
    fn sound(&self, six_bar: &SixBar) -> bool {
        six_bar
            .min_transmission_angle(TRANSMISSION_SAMPLES)
            .is_some_and(|m| m >= self.min_transmission_deg.to_radians())
    }
}

/// The preset section of a kind.
pub(super) fn section(kind: SixBarKind) -> &'static str {
    match kind {
        SixBarKind::StephensonIii => "stephenson_iii",
        SixBarKind::WattI => "watt_i",
    }
}

/// The family of a six-bar kind.
pub(super) fn family_kind(kind: SixBarKind) -> FamilyKind {
    match kind {
        SixBarKind::StephensonIii => FamilyKind::StephensonIii,
        SixBarKind::WattI => FamilyKind::WattI,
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

/// A six-bar's stored parameters.
pub fn params_of(six_bar: &SixBar) -> Vec<f64> {
    let f = &six_bar.four_bar;
    vec![
        f.crank,
        f.coupler,
        f.rocker,
        f.coupler_point[0],
        f.coupler_point[1],
        match six_bar.branch {
            Branch::Plus => 0.0,
            Branch::Minus => 1.0,
        },
        six_bar.anchor[0],
        six_bar.anchor[1],
        six_bar.link_c,
        six_bar.link_e,
        match six_bar.side {
            Side::Left => 0.0,
            Side::Right => 1.0,
        },
        six_bar.point[0],
        six_bar.point[1],
    ]
}

/// The six-bar of stored parameters (`PARAMS` finite numbers, checked by the caller).
pub fn six_bar_of(kind: SixBarKind, params: &[f64]) -> Result<SixBar> {
    let flag = |x: f64, what: &str| -> Result<bool> {
        match x {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(Error::InvalidMechanism(format!(
                "a {} entry's {what} is {x}, expected 0 or 1",
                kind.name()
            ))),
        }
    };
    let four_bar = FourBar::new(
        [Point::new(0.0, 0.0), Point::new(1.0, 0.0)],
        params[0],
        params[1],
        params[2],
        [params[3], params[4]],
    )?;
    let six_bar = SixBar {
        kind,
        four_bar,
        branch: if flag(params[5], "branch")? {
            Branch::Minus
        } else {
            Branch::Plus
        },
        anchor: [params[6], params[7]],
        link_c: params[8],
        link_e: params[9],
        side: if flag(params[10], "side")? {
            Side::Right
        } else {
            Side::Left
        },
        point: [params[11], params[12]],
    };
    six_bar.validate()?;
    Ok(six_bar)
}

/// Regenerates a stored six-bar curve, traced at `samples` input positions.
pub(super) fn curve(kind: SixBarKind, params: &[f64], samples: usize) -> Result<Curve> {
    let six_bar = six_bar_of(kind, params)?;
    let circuit = six_bar.circuit(samples).ok_or_else(|| {
        Error::InvalidMechanism(format!(
            "the {} of {params:?} does not turn fully",
            kind.name()
        ))
    })?;
    Curve::closed(circuit.points)
}

impl Family for SixBarFamily {
    fn kind(&self) -> FamilyKind {
        family_kind(self.kind)
    }
    fn candidates(&self) -> usize {
        usize::MAX
    }
    fn target_entries(&self) -> Option<usize> {
        Some(self.curves)
    }
    fn generate(&self, index: usize) -> Vec<Generated> {
        let mut out = Vec::new();
        for branch in [Branch::Plus, Branch::Minus] {
            for side in [Side::Left, Side::Right] {
                let Some(six_bar) = self.six_bar(index, branch, side) else {
                    return out;
                };
                if !self.sound(&six_bar) {
                    continue;
                }
                let Some(circuit) = six_bar.circuit(SIX_BAR_SAMPLES) else {
                    continue;
                };
                if let Ok(curve) = Curve::closed(circuit.points) {
                    out.push(Generated {
                        params: params_of(&six_bar),
                        class: Some(six_bar.four_bar.grashof().name()),
                        curve,
                    });
                }
            }
        }
        out
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family(kind: SixBarKind) -> SixBarFamily {
        SixBarFamily {
            kind,
            curves: 100,
            max_link_ratio: 5.0,
            coupler_region: [-1.0, -1.5, 2.0, 1.5],
            anchor_region: [-1.5, -2.0, 2.5, 2.0],
            point_region: [-1.0, -1.5, 2.0, 1.5],
            min_transmission_deg: 20.0,
        }
    }

    #[test]
    fn entries_pass_the_filters_and_regenerate_from_their_parameters() {
        for kind in SixBarKind::ALL {
            let f = family(kind);
            let generated: Vec<Generated> = (0..3000).flat_map(|i| f.generate(i)).collect();
            assert!(generated.len() >= 10, "{kind:?}: {}", generated.len());
            for g in &generated {
                let six_bar = six_bar_of(kind, &g.params).unwrap();
                assert_eq!(params_of(&six_bar), g.params);
                assert!(six_bar.four_bar.input_ranges()[0].is_full());
                let least = six_bar.min_transmission_angle(1024).unwrap();
                assert!(least >= 19f64.to_radians(), "{kind:?}: {least}");
                let again = curve(kind, &g.params, SIX_BAR_SAMPLES).unwrap();
                assert_eq!(again.points(), g.curve.points());
                let links = [
                    1.0,
                    six_bar.four_bar.crank,
                    six_bar.four_bar.coupler,
                    six_bar.four_bar.rocker,
                    six_bar.link_c,
                    six_bar.link_e,
                ];
                let hi = links.iter().cloned().fold(0.0, f64::max);
                let lo = links.iter().cloned().fold(f64::MAX, f64::min);
                assert!(hi / lo <= 5.0 + 1e-12);
            }
        }
    }

    #[test]
    fn bad_parameters_and_settings_are_refused() {
        let f = family(SixBarKind::WattI);
        let g = (0..3000).flat_map(|i| f.generate(i)).next().unwrap();
        let mut params = g.params.clone();
        params[10] = 0.5;
        let message = six_bar_of(SixBarKind::WattI, &params)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("side") && message.contains("watt-i"),
            "{message}"
        );
        let bad = SixBarFamily {
            min_transmission_deg: 95.0,
            ..family(SixBarKind::WattI)
        };
        let message = bad.validate().unwrap_err().to_string();
        assert!(message.contains("watt_i"), "{message}");
    }
}
