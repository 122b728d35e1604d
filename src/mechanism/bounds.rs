//! Design constraints a designer puts on a query's answers — the longest-to-shortest link
//! ratio, a box the fixed pivots must lie in, the Grashof classes and the least transmission
//! angle allowed, the mechanism types wanted — and the figures every answer reports against
//! them ([`DesignFigures`]).
//!
//! A path query enforces them while it refines (each bound adds a penalty residual to the
//! least squares, [`DesignBounds::penalties`]) and then keeps only the answers that satisfy
//! every bound exactly ([`DesignBounds::admits`]).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::identify::FixedCurve;
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::{Circuit, FourBar, Grashof, SixBar, SixBarKind};
use crate::library::mechanism::Mechanism;
use crate::mechanism::assembly::{Assembled, Assembly};

/// The Grashof class names a bound may list.
pub const GRASHOF_CLASSES: [&str; 6] = [
    "crank-rocker",
    "double-crank",
    "double-rocker",
    "rocker-crank",
    "triple-rocker",
    "change-point",
];

/// The mechanism types of a path query's answers.
pub const PATH_TYPES: [&str; 8] = [
    "crank",
    "rocker",
    "slider",
    "trammel",
    "conic-generator",
    "four-bar",
    "stephenson-iii",
    "watt-i",
];

/// The mechanism types of a motion query's answers.
pub const MOTION_TYPES: [&str; 9] = [
    "four-bar",
    "slider-crank",
    "elliptical-trammel",
    "geared-2r",
    "six-bar",
    "inverted-slider-crank",
    "slider-swivel",
    "crank-conic-generator",
    "conic-generator-swivel",
];

/// How near its bound a figure is at its limit (the bound is active): a fraction of the link
/// ratio's bound, of the pivot box's smaller side, of 90° for the transmission angle — twice
/// the margin the refinement keeps inside each bound ([`DesignBounds::penalties`]).
pub const ACTIVE: f64 = 0.02;

/// Task points, at most, located on a circuit to find the part of it a task follows.
const COVER_POINTS: usize = 256;

/// Samples of a circuit over which the transmission angle is measured.
const TRANSMISSION_SAMPLES: usize = 360;

/// Design constraints; each `None` or empty list leaves its figure free.
///
/// The link ratio applies to four-bars (ground, crank, coupler, rocker) and trammels (the
/// distances `a`, `b` from the tracing point to the two sliders); the Grashof class and the
/// transmission angle to four-bars. A mechanism without such a figure is not restricted by
/// its bound: ask for `types` to leave it out.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DesignBounds {
    /// Longest link over shortest, at most (at least 1).
    pub max_link_ratio: Option<f64>,
    /// Every fixed pivot inside `[x0, y0, x1, y1]`.
    pub pivots_in: Option<[f64; 4]>,
    /// Grashof classes allowed (names of [`GRASHOF_CLASSES`]).
    pub grashof: Vec<String>,
    /// Least transmission angle over the task, degrees: `μ` must stay within
    /// `[min, 180° - min]`.
    pub min_transmission_deg: Option<f64>,
    /// Mechanism types allowed.
    pub types: Vec<String>,
}

/// What an answer measures against the bounds (reported whether or not bounds were given).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignFigures {
    /// Longest link over shortest (four-bars and trammels).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_ratio: Option<f64>,
    /// The fixed pivots: a four-bar's `A0`, `B0`; a crank's or rocker's centre; a trammel's
    /// rail crossing (the ellipse's centre); a conic generator's frame origin. A slider has
    /// none (its rail is fixed along a line).
    pub pivots: Vec<[f64; 2]>,
    /// A four-bar's Grashof class.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grashof: Option<&'static str>,
    /// A four-bar's transmission angle, least and greatest over the part of its circuit the
    /// task follows, degrees: the angle at the rocker pin between coupler and rocker (90° is
    /// best; 0° and 180° lock).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transmission_deg: Option<[f64; 2]>,
}

fn names(list: &str, what: &str, allowed: &[&str]) -> Result<Vec<String>> {
    list.split(',')
        .map(|name| {
            let name = name.trim();
            if allowed.contains(&name) {
                Ok(name.to_string())
            } else {
                Err(Error::option(
                    what,
                    format!(
                        "must list names of {}, got `{}`",
                        allowed.join(", "),
                        crate::error::echo(name)
                    ),
                ))
            }
        })
        .collect()
}

impl DesignBounds {
    /// A comma-separated list of Grashof classes (`--grashof`).
    pub fn parse_grashof(list: &str) -> Result<Vec<String>> {
        names(list, "--grashof", &GRASHOF_CLASSES)
    }

    /// A comma-separated list of mechanism types (`--types`), each one of `allowed`.
    pub fn parse_types(list: &str, allowed: &[&str]) -> Result<Vec<String>> {
        names(list, "--types", allowed)
    }

    /// Checks every bound is meaningful.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, problem: String| Err(Error::option(key, problem));
        if let Some(k) = self.max_link_ratio {
            if !(k.is_finite() && (1.0..=1e6).contains(&k)) {
                return bad(
                    "max_link_ratio",
                    format!(
                        "must be between 1 and 1e6, got {}",
                        crate::error::echo(&k.to_string())
                    ),
                );
            }
        }
        if let Some([x0, y0, x1, y1]) = self.pivots_in {
            if ![x0, y0, x1, y1]
                .iter()
                .all(|v| v.abs() <= crate::limits::MAX_COORDINATE)
                || x0 >= x1
                || y0 >= y1
            {
                return bad(
                    "pivots_in",
                    format!(
                        "must be X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1, each at most {:e} in \
                         magnitude, got {}",
                        crate::limits::MAX_COORDINATE,
                        crate::error::echo(&format!("{x0},{y0},{x1},{y1}"))
                    ),
                );
            }
        }
        if let Some(d) = self.min_transmission_deg {
            if !(d.is_finite() && (0.0..=90.0).contains(&d)) {
                return bad(
                    "min_transmission",
                    format!(
                        "must be between 0 and 90 degrees, got {}",
                        crate::error::echo(&d.to_string())
                    ),
                );
            }
        }
        if let Some(g) = self
            .grashof
            .iter()
            .find(|g| !GRASHOF_CLASSES.contains(&g.as_str()))
        {
            return bad(
                "grashof",
                format!("unknown class `{}`", crate::error::echo(g)),
            );
        }
        Ok(())
    }

    /// No bound given.
    pub fn is_empty(&self) -> bool {
        *self == DesignBounds::default()
    }

    /// Whether `type_name` is wanted.
    pub fn allows_type(&self, type_name: &str) -> bool {
        self.types.is_empty() || self.types.iter().any(|t| t == type_name)
    }

    /// The bounds for a task mapped by `z -> (z - center) / scale` (only the pivot box
    /// moves; the other figures do not change under a similarity).
    pub fn normalized(&self, center: Point, scale: f64) -> DesignBounds {
        let mut out = self.clone();
        out.pivots_in = self.pivots_in.map(|[x0, y0, x1, y1]| {
            [
                (x0 - center.x) / scale,
                (y0 - center.y) / scale,
                (x1 - center.x) / scale,
                (y1 - center.y) / scale,
            ]
        });
        out
    }

    /// Whether a mechanism with these figures satisfies every bound.
    pub fn admits(&self, type_name: &str, f: &DesignFigures) -> bool {
        self.allows_type(type_name) && self.penalty_terms(f, None).iter().all(|p| *p == 0.0)
    }

    /// The penalty residuals of `m` tracing `task` (normalized): zero when a bound holds,
    /// growing with how far it is broken, times `weight` per task point. They join the
    /// point-to-curve residuals of the refinement; raising the weight from round to round
    /// (a continuation) brings a mechanism inside without trapping it on the way.
    pub fn penalties(&self, m: &Mechanism, task: &[Point], closed: bool, weight: f64) -> Vec<f64> {
        if self.is_empty() {
            return Vec::new();
        }
        let weight = weight * (task.len() as f64).sqrt();
        let portion = (!closed).then_some(task);
        let f = figures_on(m, portion, self.min_transmission_deg.is_some());
        let grashof = match m {
            Mechanism::FourBar { linkage, .. } => Some(grashof_margin(linkage, &self.grashof)),
            Mechanism::StephensonIii { six_bar, .. } | Mechanism::WattI { six_bar, .. } => {
                Some(grashof_margin(&six_bar.four_bar, &self.grashof))
            }
            _ => None,
        };
        self.tightened()
            .penalty_terms(&f, grashof)
            .into_iter()
            .map(|p| weight * p)
            .collect()
    }

    /// The bounds a result's figures `design` (its `design` object in an answer document)
    /// are at the limit of, by option name: `max_link_ratio` when the link ratio is within
    /// [`ACTIVE`] of its bound, `pivots_in` when a fixed pivot is within [`ACTIVE`] of the
    /// box's smaller side from an edge, `min_transmission` when the transmission angle comes
    /// within [`ACTIVE`] of 90° of its bound. A bound the refinement pushed a result against
    /// is active; one it never came near is not.
    pub fn active(&self, design: &serde_json::Value) -> Vec<&'static str> {
        let mut active = Vec::new();
        if let (Some(k), Some(r)) = (self.max_link_ratio, design["link_ratio"].as_f64()) {
            if r >= k * (1.0 - ACTIVE) {
                active.push("max_link_ratio");
            }
        }
        if let Some([x0, y0, x1, y1]) = self.pivots_in {
            let near = ACTIVE * (x1 - x0).min(y1 - y0);
            let on_edge = design["pivots"].as_array().is_some_and(|pivots| {
                pivots.iter().any(|p| match (p[0].as_f64(), p[1].as_f64()) {
                    (Some(x), Some(y)) => (x - x0).min(x1 - x).min(y - y0).min(y1 - y) <= near,
                    _ => false,
                })
            });
            if on_edge {
                active.push("pivots_in");
            }
        }
        if let (Some(d), Some(lo), Some(hi)) = (
            self.min_transmission_deg,
            design["transmission_deg"][0].as_f64(),
            design["transmission_deg"][1].as_f64(),
        ) {
            if lo.min(180.0 - hi) <= d + ACTIVE * 90.0 {
                active.push("min_transmission");
            }
        }
        active
    }

    /// Writes [`active`](Self::active) into every result's `design` of an answer document
    /// (`results[i].design.active`, a list of option names, left out when empty).
    pub fn mark_active(&self, document: &mut serde_json::Value) {
        if let Some(results) = document["results"].as_array_mut() {
            for result in results {
                let active = self.active(&result["design"]);
                if let (false, Some(design)) = (active.is_empty(), result["design"].as_object_mut())
                {
                    design.insert("active".into(), serde_json::json!(active));
                }
            }
        }
    }

    /// The bounds drawn in a little, so that the penalized least squares, which settles
    /// where fit and penalty balance, ends inside the bounds themselves: 1% on the link
    /// ratio, half a degree on the transmission angle, 0.5% of the box on each side.
    fn tightened(&self) -> DesignBounds {
        let mut out = self.clone();
        out.max_link_ratio = self.max_link_ratio.map(|k| (0.99 * k).max(1.0));
        out.min_transmission_deg = self.min_transmission_deg.map(|d| (d + 0.5).min(90.0));
        out.pivots_in = self.pivots_in.map(|[x0, y0, x1, y1]| {
            let inset = 0.005 * (x1 - x0).min(y1 - y0);
            [x0 + inset, y0 + inset, x1 - inset, y1 - inset]
        });
        out
    }

    /// One term per bound: how far it is broken (0 when it holds). `grashof` is a continuous
    /// measure of a four-bar's distance from the allowed classes; without it the class is
    /// compared by name.
    fn penalty_terms(&self, f: &DesignFigures, grashof: Option<f64>) -> Vec<f64> {
        let mut terms = Vec::new();
        if let (Some(k), Some(r)) = (self.max_link_ratio, f.link_ratio) {
            terms.push((r / k).ln().max(0.0));
        }
        if let Some([x0, y0, x1, y1]) = self.pivots_in {
            for p in &f.pivots {
                let dx = (x0 - p[0]).max(p[0] - x1).max(0.0);
                let dy = (y0 - p[1]).max(p[1] - y1).max(0.0);
                terms.push(dx.hypot(dy));
            }
        }
        if let (false, Some(class)) = (self.grashof.is_empty(), f.grashof) {
            terms.push(match grashof {
                Some(margin) => margin,
                None => f64::from(u8::from(!self.grashof.iter().any(|g| g == class))),
            });
        }
        if let (Some(d), Some([lo, hi])) = (self.min_transmission_deg, f.transmission_deg) {
            terms.push(((d - lo).max(0.0) + (hi - (180.0 - d)).max(0.0)).to_radians());
        }
        if let (Some(_), None) = (self.min_transmission_deg, f.transmission_deg) {
            if f.grashof.is_some() {
                // A four-bar whose circuit cannot be traced has no transmission angle to keep.
                terms.push(1.0);
            }
        }
        terms
    }
}

/// How far a four-bar's links are from the nearest allowed Grashof class, relative to its
/// longest link: 0 inside one. With `s`, `l` the shortest and longest and `p`, `q` the others,
/// a Grashof class needs `s + l < p + q` and its own link shortest; a triple rocker
/// `s + l > p + q`; a change point equality.
fn grashof_margin(l: &FourBar, allowed: &[String]) -> f64 {
    let links = [l.ground_length(), l.crank, l.coupler, l.rocker];
    let longest = links.iter().cloned().fold(0.0, f64::max);
    let shortest = links.iter().cloned().fold(f64::INFINITY, f64::min);
    let excess = shortest + longest - (links.iter().sum::<f64>() - shortest - longest);
    let class = Grashof::classify(links[0], links[1], links[2], links[3]).name();
    let margin = |name: &str| -> f64 {
        if name == class {
            return 0.0;
        }
        let own = |i: usize| {
            let others = (0..4)
                .filter(|&j| j != i)
                .map(|j| links[j])
                .fold(f64::INFINITY, f64::min);
            (links[i] - others).max(0.0) + excess.max(0.0)
        };
        match name {
            "double-crank" => own(0),
            "crank-rocker" => own(1),
            "double-rocker" => own(2),
            "rocker-crank" => own(3),
            "triple-rocker" => (-excess).max(0.0),
            _ => excess.abs(),
        }
    };
    let best = allowed
        .iter()
        .map(|g| margin(g))
        .fold(f64::INFINITY, f64::min);
    // Strictly inside: a margin of zero on the boundary would leave the class unchanged.
    if best > 0.0 {
        best / longest.max(f64::MIN_POSITIVE) + 1e-3
    } else {
        0.0
    }
}

/// The figures of `m` tracing `task`: over the whole circuit for a closed task, over the
/// part the task's points lie along for an open one.
pub fn figures(m: &Mechanism, task: &[Point], closed: bool) -> DesignFigures {
    figures_on(m, (!closed).then_some(task), true)
}

fn figures_on(m: &Mechanism, portion: Option<&[Point]>, transmission: bool) -> DesignFigures {
    let none = DesignFigures {
        link_ratio: None,
        pivots: Vec::new(),
        grashof: None,
        transmission_deg: None,
    };
    match m {
        Mechanism::FourBar {
            linkage, circuit, ..
        } => {
            let links = [
                linkage.ground_length(),
                linkage.crank,
                linkage.coupler,
                linkage.rocker,
            ];
            let longest = links.iter().cloned().fold(0.0, f64::max);
            let shortest = links.iter().cloned().fold(f64::INFINITY, f64::min);
            DesignFigures {
                link_ratio: Some(longest / shortest),
                pivots: linkage.ground.iter().map(|p| [p.x, p.y]).collect(),
                grashof: Some(linkage.grashof().name()),
                transmission_deg: if transmission {
                    linkage
                        .circuit(*circuit, TRANSMISSION_SAMPLES)
                        .and_then(|c| transmission_range(linkage, &c, portion))
                } else {
                    None
                },
            }
        }
        Mechanism::StephensonIii { .. } | Mechanism::WattI { .. } => match m.six_bar() {
            Some(s) => six_bar_figures(&s, portion, transmission),
            None => none,
        },
        Mechanism::Crank { center, .. } | Mechanism::Rocker { center, .. } => DesignFigures {
            pivots: vec![*center],
            ..none
        },
        Mechanism::Trammel {
            center, semi_axes, ..
        } => DesignFigures {
            link_ratio: Some(semi_axes[0] / semi_axes[1]),
            pivots: vec![*center],
            ..none
        },
        Mechanism::ConicGenerator { origin, .. } => DesignFigures {
            pivots: vec![*origin],
            ..none
        },
        Mechanism::Slider { .. } => none,
    }
}

/// A six-bar's figures: its six link lengths (the base four-bar's four, the dyad's two),
/// its fixed pivots (`A0`, `B0`, and a Stephenson III's `C0`), the base four-bar's Grashof
/// class, and the transmission angle of both loops (at `B` between coupler and rocker, at
/// `D` between the dyad's links) over the part of the circuit the task follows.
fn six_bar_figures(s: &SixBar, portion: Option<&[Point]>, transmission: bool) -> DesignFigures {
    let l = &s.four_bar;
    let links = [
        l.ground_length(),
        l.crank,
        l.coupler,
        l.rocker,
        s.link_c,
        s.link_e,
    ];
    let longest = links.iter().cloned().fold(0.0, f64::max);
    let shortest = links.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut pivots: Vec<[f64; 2]> = l.ground.iter().map(|p| [p.x, p.y]).collect();
    if s.kind == SixBarKind::StephensonIii {
        pivots.push(s.anchor);
    }
    let transmission_deg = transmission
        .then(|| {
            let c = s.circuit(TRANSMISSION_SAMPLES)?;
            let indices: Vec<usize> = match portion {
                None => (0..c.points.len()).collect(),
                Some(points) => covered_samples(&c.points, points),
            };
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in indices {
                let at = s.position(c.input_angles[i])?;
                for mu in [
                    transmission_angle(at.a, at.b, l.ground[1]),
                    transmission_angle(at.c, at.d, at.e),
                ] {
                    lo = lo.min(mu);
                    hi = hi.max(mu);
                }
            }
            lo.is_finite().then_some([lo, hi])
        })
        .flatten();
    DesignFigures {
        link_ratio: Some(longest / shortest),
        pivots,
        grashof: Some(l.grashof().name()),
        transmission_deg,
    }
}

/// The figures of a mechanism assembled for a motion: its links (the ground link is the
/// distance between two fixed pivots), its fixed pivots, a four-bar's Grashof class and,
/// for four-bars and slider-cranks, the transmission angle over the task (from its
/// [`crate::mechanism::defects`]).
pub fn assembly_figures(a: &Assembly) -> DesignFigures {
    let ratio = |links: &[f64]| {
        let longest = links.iter().cloned().fold(0.0, f64::max);
        let shortest = links.iter().cloned().fold(f64::INFINITY, f64::min);
        Some(longest / shortest)
    };
    let guide_pivot = |g: &FixedCurve| match g {
        FixedCurve::Circle { center, .. } | FixedCurve::Arc { center, .. } => Some(*center),
        _ => None,
    };
    let distance = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
    let transmission_deg = a.defects.as_ref().map(|d| d.transmission_deg);
    let mut f = match &a.mechanism {
        Assembled::FourBar { linkage, .. } => figures_on(
            &Mechanism::FourBar {
                grashof: linkage.grashof(),
                linkage: *linkage,
                circuit: 0,
            },
            None,
            false,
        ),
        Assembled::SliderCrank {
            crank_pivot,
            crank,
            coupler,
            ..
        } => DesignFigures {
            link_ratio: ratio(&[*crank, *coupler]),
            pivots: vec![*crank_pivot],
            grashof: None,
            transmission_deg: None,
        },
        Assembled::EllipticalTrammel { .. } => DesignFigures {
            link_ratio: None,
            pivots: Vec::new(),
            grashof: None,
            transmission_deg: None,
        },
        Assembled::Geared2R {
            center,
            links,
            guide,
            coupler,
            ..
        } => DesignFigures {
            link_ratio: ratio(&[links[0], links[1], *coupler]),
            pivots: std::iter::once(*center).chain(guide_pivot(guide)).collect(),
            grashof: None,
            transmission_deg: None,
        },
        Assembled::InvertedSliderCrank {
            crank_pivot,
            crank,
            swivel,
            ..
        } => DesignFigures {
            link_ratio: ratio(&[*crank, distance(*crank_pivot, *swivel)]),
            pivots: vec![*crank_pivot, *swivel],
            grashof: None,
            transmission_deg: None,
        },
        Assembled::SliderSwivel { swivel, .. } | Assembled::ConicGeneratorSwivel { swivel, .. } => {
            DesignFigures {
                link_ratio: None,
                pivots: vec![*swivel],
                grashof: None,
                transmission_deg: None,
            }
        }
        Assembled::CrankConicGenerator { crank_pivot, .. } => DesignFigures {
            link_ratio: None,
            pivots: vec![*crank_pivot],
            grashof: None,
            transmission_deg: None,
        },
        Assembled::SixBar {
            four_bar, guide, ..
        } => {
            let mut f = figures_on(four_bar, None, false);
            f.pivots.extend(guide_pivot(guide));
            f.transmission_deg = None;
            f
        }
    };
    f.transmission_deg = f.transmission_deg.or(transmission_deg);
    f
}

/// The transmission angle at `B` between `B → A` and `B → B0`, degrees in `[0, 180]`.
pub fn transmission_angle(a: Point, b: Point, b0: Point) -> f64 {
    let (u, v) = (a - b, b0 - b);
    (u.x * v.y - u.y * v.x).abs().atan2(u.dot(&v)).to_degrees()
}

/// The least and greatest transmission angle over the circuit, or over its samples from the
/// first to the last the `portion`'s points are nearest to (the shorter way round that
/// covers them all).
fn transmission_range(l: &FourBar, c: &Circuit, portion: Option<&[Point]>) -> Option<[f64; 2]> {
    let n = c.points.len();
    if n == 0 {
        return None;
    }
    let indices: Vec<usize> = match portion {
        None => (0..n).collect(),
        Some(points) => covered_samples(&c.points, points),
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in indices {
        let p = l.position(c.input_angles[i], c.branches[i])?;
        let mu = transmission_angle(p.a, p.b, l.ground[1]);
        lo = lo.min(mu);
        hi = hi.max(mu);
    }
    lo.is_finite().then_some([lo, hi])
}

/// The samples of a closed loop from the first to the last that `points` are nearest to:
/// the complement of the largest gap between the nearest samples.
fn covered_samples(loop_points: &[Point], points: &[Point]) -> Vec<usize> {
    let n = loop_points.len();
    let mut hit = vec![false; n];
    // The task's points run along the loop: every few of them, and the last, find its span.
    let stride = points.len().div_ceil(COVER_POINTS).max(1);
    for p in points.iter().step_by(stride).chain(points.last()) {
        let nearest = (0..n)
            .min_by(|&i, &j| {
                (loop_points[i] - p)
                    .norm_squared()
                    .total_cmp(&(loop_points[j] - p).norm_squared())
            })
            .unwrap_or(0);
        hit[nearest] = true;
    }
    let hits: Vec<usize> = (0..n).filter(|&i| hit[i]).collect();
    let Some(&first) = hits.first() else {
        return Vec::new();
    };
    // The largest gap between consecutive hits (cyclically) is what the task leaves out.
    let mut start = first;
    let mut widest = 0;
    for (k, &i) in hits.iter().enumerate() {
        let next = hits[(k + 1) % hits.len()];
        let gap = (next + n - i) % n;
        let gap = if gap == 0 { n } else { gap };
        if gap > widest {
            widest = gap;
            start = next;
        }
    }
    let span = n - widest + 1;
    (0..span.min(n)).map(|k| (start + k) % n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bound_is_active_where_its_figure_is_at_its_limit() {
        let bounds = DesignBounds {
            max_link_ratio: Some(2.0),
            pivots_in: Some([0.0, 0.0, 10.0, 5.0]),
            min_transmission_deg: Some(30.0),
            ..Default::default()
        };
        let design = |ratio: f64, pivot: [f64; 2], lo: f64| {
            serde_json::json!({"link_ratio": ratio, "pivots": [[5.0, 2.5], pivot],
                               "transmission_deg": [lo, 120.0]})
        };
        assert!(bounds.active(&design(1.5, [5.0, 2.0], 60.0)).is_empty());
        assert_eq!(
            bounds.active(&design(1.99, [5.0, 2.0], 60.0)),
            ["max_link_ratio"]
        );
        assert_eq!(
            bounds.active(&design(1.5, [9.95, 2.0], 60.0)),
            ["pivots_in"]
        );
        assert_eq!(
            bounds.active(&design(1.5, [5.0, 2.0], 31.0)),
            ["min_transmission"]
        );
        assert_eq!(
            bounds.active(&design(2.0, [0.0, 0.05], 30.0)),
            ["max_link_ratio", "pivots_in", "min_transmission"]
        );
        // Without the bound, its figure is never active.
        assert!(DesignBounds::default()
            .active(&design(2.0, [0.0, 0.0], 30.0))
            .is_empty());
        let mut doc = serde_json::json!({"results": [{"design": design(1.99, [5.0, 2.0], 60.0)},
                                                     {"design": design(1.0, [5.0, 2.0], 60.0)}]});
        bounds.mark_active(&mut doc);
        assert_eq!(
            doc["results"][0]["design"]["active"],
            serde_json::json!(["max_link_ratio"])
        );
        assert!(doc["results"][1]["design"].get("active").is_none());
    }

    fn crank_rocker() -> FourBar {
        FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap()
    }

    fn four_bar(l: FourBar) -> Mechanism {
        Mechanism::FourBar {
            grashof: l.grashof(),
            linkage: l,
            circuit: 0,
        }
    }

    #[test]
    fn figures_of_a_crank_rocker_match_its_links_and_a_hand_transmission_angle() {
        let l = crank_rocker();
        let f = figures(&four_bar(l), &[], true);
        let links = [l.ground_length(), l.crank, l.coupler, l.rocker];
        assert!(
            (f.link_ratio.unwrap() - 11.0 / 6.0).abs() < 1e-9,
            "{links:?}"
        );
        assert_eq!(f.grashof, Some("crank-rocker"));
        // Extremes of μ are at crank angles 0 and π (cos μ = (c² + r² − (g ∓ a)²) / 2cr).
        let (g, a, c, r) = (l.ground_length(), l.crank, l.coupler, l.rocker);
        let mu = |d: f64| {
            ((c * c + r * r - d * d) / (2.0 * c * r))
                .acos()
                .to_degrees()
        };
        let [lo, hi] = f.transmission_deg.unwrap();
        assert!((lo - mu(g - a)).abs() < 0.05, "{lo} vs {}", mu(g - a));
        assert!((hi - mu(g + a)).abs() < 0.05, "{hi} vs {}", mu(g + a));
    }

    #[test]
    fn a_portion_has_a_narrower_transmission_range() {
        let l = crank_rocker();
        let c = l.circuit(0, 360).unwrap();
        let part: Vec<Point> = c.points[10..60].to_vec();
        let whole = figures(&four_bar(l), &[], true).transmission_deg.unwrap();
        let some = figures(&four_bar(l), &part, false)
            .transmission_deg
            .unwrap();
        assert!(some[0] >= whole[0] - 1e-9 && some[1] <= whole[1] + 1e-9);
        assert!(some[1] - some[0] < whole[1] - whole[0]);
        // Computed independently over exactly those samples.
        let (lo, hi) = (10..60)
            .map(|i| {
                let p = l.position(c.input_angles[i], c.branches[i]).unwrap();
                transmission_angle(p.a, p.b, l.ground[1])
            })
            .fold((f64::MAX, f64::MIN), |(lo, hi), m| (lo.min(m), hi.max(m)));
        assert!((some[0] - lo).abs() < 1e-9 && (some[1] - hi).abs() < 1e-9);
    }

    #[test]
    fn covered_samples_wrap_around_the_loop() {
        let ring: Vec<Point> = (0..8)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 8.0;
                Point::new(t.cos(), t.sin())
            })
            .collect();
        let picks = [ring[6], ring[7], ring[0], ring[1]];
        assert_eq!(covered_samples(&ring, &picks), vec![6, 7, 0, 1]);
        assert_eq!(covered_samples(&ring, &[ring[3]]), vec![3]);
    }

    #[test]
    fn bounds_admit_and_penalize_consistently() {
        let m = four_bar(crank_rocker());
        let f = figures(&m, &[], true);
        let mut b = DesignBounds {
            max_link_ratio: Some(3.0),
            grashof: vec!["crank-rocker".into()],
            ..DesignBounds::default()
        };
        assert!(b.admits("four-bar", &f));
        assert!(b
            .penalties(&m, &[Point::new(0.0, 0.0)], true, 1.0)
            .iter()
            .all(|p| *p == 0.0));
        b.max_link_ratio = Some(1.5);
        assert!(!b.admits("four-bar", &f));
        assert!(b
            .penalties(&m, &[Point::new(0.0, 0.0)], true, 1.0)
            .iter()
            .any(|p| *p > 0.0));
        b.max_link_ratio = None;
        b.grashof = vec!["double-rocker".into()];
        assert!(!b.admits("four-bar", &f));
        assert!(b
            .penalties(&m, &[Point::new(0.0, 0.0)], true, 1.0)
            .iter()
            .any(|p| *p > 0.0));
        b.grashof.clear();
        b.pivots_in = Some([-100.0, -100.0, 100.0, 100.0]);
        assert!(b.admits("four-bar", &f));
        b.pivots_in = Some([100.0, 100.0, 200.0, 200.0]);
        assert!(!b.admits("four-bar", &f));
        b.pivots_in = None;
        b.types = vec!["crank".into()];
        assert!(!b.admits("four-bar", &f));
        assert!(b.admits(
            "crank",
            &figures(
                &Mechanism::Crank {
                    center: [0.0, 0.0],
                    radius: 1.0
                },
                &[],
                true
            )
        ));
    }

    #[test]
    fn bad_bounds_are_refused_with_their_option() {
        let cases = [
            DesignBounds {
                max_link_ratio: Some(0.5),
                ..Default::default()
            },
            DesignBounds {
                max_link_ratio: Some(f64::NAN),
                ..Default::default()
            },
            DesignBounds {
                pivots_in: Some([1.0, 0.0, 0.0, 1.0]),
                ..Default::default()
            },
            DesignBounds {
                min_transmission_deg: Some(120.0),
                ..Default::default()
            },
        ];
        for b in cases {
            let e = b.validate().unwrap_err().to_string();
            assert!(e.contains("--"), "{e}");
        }
        assert!(DesignBounds::parse_grashof("crank-rocker,nope").is_err());
        assert_eq!(
            DesignBounds::parse_types("four-bar, crank", &PATH_TYPES).unwrap(),
            vec!["four-bar".to_string(), "crank".to_string()]
        );
    }
}
