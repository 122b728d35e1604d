//! The readable table of a path query's answer ([`PathReport`]) and the one-line
//! description of a placed mechanism it and the motion table share.

use crate::library::mechanism::Mechanism;
use crate::query::PathReport;

impl PathReport {
    /// The readable table.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let how = if self.query.closure_detected {
            "detected"
        } else {
            "given"
        };
        let kind = if self.query.closed { "closed" } else { "open" };
        let _ = writeln!(
            out,
            "{} points, {kind} ({how}); {} descriptor, {} entries in {}; {:.1} ms",
            self.query.points,
            self.descriptor,
            self.library.entries,
            self.library.file,
            self.elapsed_ms
        );
        if let Some(note) = &self.note {
            let _ = writeln!(out, "note: {note}");
        }
        if self.skipped > 0 {
            let _ = writeln!(
                out,
                "note: {} candidates could not be used and were left out",
                self.skipped
            );
        }
        let _ = writeln!(
            out,
            "{:>4}  {:<16} {:>9} {:>9}  mechanism",
            "rank", "type", "fit", "shape"
        );
        for r in &self.results {
            let transmission = r
                .design
                .transmission_deg
                .map(|[lo, hi]| format!(", transmission {lo:.0}-{hi:.0} deg"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "{:>4}  {:<16} {:>8.3}% {:>8.3}%  {}{transmission}",
                r.rank,
                r.mechanism.type_name(),
                100.0 * r.fit_error,
                100.0 * r.shape_error,
                describe_mechanism(&r.mechanism)
            );
            for (i, c) in r.cognates.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "{:>4}  {:<16} {:>9} {:>9}  {}",
                    "",
                    format!("  cognate {}", i + 1),
                    "",
                    "",
                    describe_mechanism(c)
                );
            }
        }
        out
    }
}

fn f2(p: [f64; 2]) -> String {
    format!("({:.4}, {:.4})", p[0], p[1])
}

/// One line of dimensions.
pub fn describe_mechanism(m: &Mechanism) -> String {
    match m {
        Mechanism::FourBar {
            linkage: l,
            grashof,
            ..
        } => format!(
            "A0 {} B0 {} crank {:.4} coupler {:.4} rocker {:.4} point {} {}",
            f2([l.ground[0].x, l.ground[0].y]),
            f2([l.ground[1].x, l.ground[1].y]),
            l.crank,
            l.coupler,
            l.rocker,
            f2(l.coupler_point),
            grashof.name()
        ),
        Mechanism::StephensonIii { six_bar: s } | Mechanism::WattI { six_bar: s } => {
            let l = &s.four_bar;
            format!(
                "A0 {} B0 {} crank {:.4} coupler {:.4} rocker {:.4} C {} {} E {} CD {:.4} ED {:.4} {} point {}",
                f2([l.ground[0].x, l.ground[0].y]),
                f2([l.ground[1].x, l.ground[1].y]),
                l.crank,
                l.coupler,
                l.rocker,
                f2(l.coupler_point),
                serde_json::to_value(s.branch).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
                f2(s.anchor),
                s.link_c,
                s.link_e,
                serde_json::to_value(s.side).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
                f2(s.point),
            )
        }
        Mechanism::Crank { center, radius } => {
            format!("centre {} radius {:.4}", f2(*center), radius)
        }
        Mechanism::Rocker {
            center,
            radius,
            angles,
        } => {
            format!(
                "centre {} radius {:.4} angles [{:.4}, {:.4}]",
                f2(*center),
                radius,
                angles[0],
                angles[1]
            )
        }
        Mechanism::Slider {
            point,
            direction,
            extent,
        } => format!(
            "through {} direction {} stroke [{:.4}, {:.4}]",
            f2(*point),
            f2(*direction),
            extent[0],
            extent[1]
        ),
        Mechanism::Trammel {
            center,
            semi_axes,
            angle,
        } => {
            format!(
                "centre {} semi-axes {:.4} x {:.4} angle {:.4}",
                f2(*center),
                semi_axes[0],
                semi_axes[1],
                angle
            )
        }
        Mechanism::ConicGenerator {
            conic,
            origin,
            angle,
            scale,
        } => {
            let arc = match conic {
                crate::library::mechanism::Conic::Parabola { range } => {
                    format!("parabola y = x^2, x in [{:.4}, {:.4}]", range[0], range[1])
                }
                crate::library::mechanism::Conic::Hyperbola { beta, range } => format!(
                    "hyperbola (cosh t, {beta:.4} sinh t), t in [{:.4}, {:.4}]",
                    range[0], range[1]
                ),
            };
            format!(
                "{arc}; frame origin {} angle {:.4} scale {:.4}",
                f2(*origin),
                angle,
                scale
            )
        }
    }
}
