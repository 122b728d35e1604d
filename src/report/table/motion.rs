//! The readable tables of a motion query's answer ([`MotionReport`]): the task, the
//! constraints found and the mechanisms they make.

use crate::identify::{FixedCurve, PointConstraint};
use crate::lines::pencil::Pencil;
use crate::mechanism::assembly::{Constraint, Spread};
use crate::query::MotionReport;

use super::path::describe_mechanism;

impl MotionReport {
    /// The report as plain-text tables.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let q = &self.query;
        let _ = writeln!(
            s,
            "motion: {} poses, {}, size {:.4}; region [{:.3}, {:.3}, {:.3}, {:.3}], {} x {} grid, \
             descriptor {}; {:.0} ms",
            q.poses,
            if q.closed { "closed" } else { "open" },
            q.scale,
            self.region[0],
            self.region[1],
            self.region[2],
            self.region[3],
            self.grid,
            self.grid,
            self.descriptor,
            self.elapsed_ms
        );
        let _ = writeln!(
            s,
            "\nbest points (error: RMS distance to the curve / motion size)"
        );
        let _ = writeln!(
            s,
            "{:<9} {:>22} {:>10}   {:>22} {:>10}   {:>22} {:>10}",
            "family", "map point", "map err", "refined point", "error", "least squares", "error"
        );
        let point = |p: [f64; 2]| format!("({:.4}, {:.4})", p[0], p[1]);
        for id in &self.identified {
            let map = id.map.as_ref().map_or(("-".into(), "-".into()), |m| {
                (point(m.body_point), format!("{:.2e}", m.alignment_error))
            });
            let c = |c: &Option<PointConstraint>| {
                c.as_ref().map_or(("-".into(), "-".into()), |c| {
                    (point(c.body_point), format!("{:.2e}", c.error))
                })
            };
            let (r, l) = (c(&id.refined), c(&id.least_squares));
            let _ = writeln!(
                s,
                "{:<9} {:>22} {:>10}   {:>22} {:>10}   {:>22} {:>10}",
                id.family, map.0, map.1, r.0, r.1, l.0, l.1
            );
        }
        let _ = writeln!(s, "\nmechanisms");
        if self.results.is_empty() {
            let _ = writeln!(
                s,
                "  none: no two separated constraints make a catalogued mechanism"
            );
        }
        for r in &self.results {
            let a = &r.assembly;
            let v = &a.verification;
            let _ = writeln!(
                s,
                "{:>2}. {:<19} error {:.2e}   re-assembled: position {:.2e}, angle {:.2e} rad{}",
                r.rank,
                a.type_name,
                a.error,
                v.position_deviation,
                v.orientation_deviation,
                if v.follows() {
                    String::new()
                } else {
                    format!(
                        ", {} poses unassembled, {} branch changes",
                        v.unassembled, v.branch_changes
                    )
                }
            );
            let _ = writeln!(
                s,
                "      {:<8} {}{} {:.1} (noise {:.1e}, {} dimensions)",
                if r.passed { "passed" } else { "failed" },
                if r.passed {
                    String::new()
                } else {
                    format!("{}; ", r.failures.join(", "))
                },
                r.criterion.name,
                r.criterion.value,
                r.criterion.noise,
                r.criterion.dimensions,
            );
            for c in &a.constraints {
                let (body, fixed) = match c {
                    Constraint::Point(c) => (point(c.body_point), describe_fixed(&c.fixed)),
                    Constraint::Line(c) => (line(c.body_line), describe_tangent(&c.fixed)),
                };
                let _ = writeln!(
                    s,
                    "      {:<8} body {:>22}  {}  error {:.2e}",
                    c.family(),
                    body,
                    fixed,
                    c.error()
                );
            }
            if let Some(spread) = &a.spread {
                let _ = writeln!(s, "      spread   {}", describe_spread(spread));
            }
        }
        if let Some(lines) = &self.lines {
            let _ = writeln!(
                s,
                "\nline constraints (body line [cos b, sin b, l]; error: RMS gap to the curve / motion size)"
            );
            if lines.constraints.is_empty() {
                let _ = writeln!(s, "  none");
            }
            for r in lines.constraints.iter().take(LINES_SHOWN) {
                let c = &r.constraint;
                let _ = writeln!(
                    s,
                    "{:>2}. {:<8} body {:>28}  {}  error {:.2e}  ({})",
                    r.rank,
                    c.family,
                    line(c.body_line),
                    describe_tangent(&c.fixed),
                    c.error,
                    r.methods.join(", ")
                );
            }
            if let Some(p) = &lines.pencil {
                let _ = writeln!(s, "  {}", describe_pencil(p));
            }
        }
        s
    }
}

/// One line naming a pencil of exact line constraints.
fn describe_pencil(p: &Pencil) -> String {
    let ranks = |r: &[usize]| {
        if r.is_empty() {
            "none".to_string()
        } else {
            r.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let all: Vec<usize> = p.members.iter().map(|m| m.rank).collect();
    let base = match (p.base_point, p.normal) {
        (Some([x, y]), _) => format!("through body point ({x:.4}, {y:.4})"),
        (None, Some([c, s])) => format!("parallel, normal [{c:.4}, {s:.4}]"),
        (None, None) => "parallel".to_string(),
    };
    format!(
        "pencil: {} exact lines {base} (ranks {}), normal angles {:.4}..{:.4} rad; \
         explicit found {}, implicit {}; the moving x-axis is {}a member",
        p.members.len(),
        ranks(&all),
        p.normal_angles[0],
        p.normal_angles[1],
        ranks(&p.explicit),
        ranks(&p.implicit),
        if p.task_line.member { "" } else { "not " }
    )
}

/// Line constraints listed in the table.
const LINES_SHOWN: usize = 10;

fn line(l: [f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", l[0], l[1], l[2])
}

/// A line constraint's fixed curve in words.
fn describe_tangent(fixed: &crate::lines::TangentCurve) -> String {
    use crate::lines::TangentCurve;
    let p = |a: &[f64; 2]| format!("({:.4}, {:.4})", a[0], a[1]);
    match fixed {
        TangentCurve::Point { point } => format!("through {}", p(point)),
        TangentCurve::Circle { center, radius } => {
            format!(
                "tangent to circle centre {} radius {:.4}",
                p(center),
                radius
            )
        }
        TangentCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => format!(
            "tangent to ellipse centre {} semi-axes {:.4}, {:.4} at {:.4} rad",
            p(center),
            semi_axes[0],
            semi_axes[1],
            angle
        ),
        TangentCurve::Hyperbola {
            center,
            semi_axes,
            angle,
        } => format!(
            "tangent to hyperbola centre {} semi-axes {:.4}, {:.4} at {:.4} rad",
            p(center),
            semi_axes[0],
            semi_axes[1],
            angle
        ),
        TangentCurve::Parabola {
            vertex,
            angle,
            focal_length,
        } => format!(
            "tangent to parabola vertex {} focal length {:.4}, axis at {:.4} rad",
            p(vertex),
            focal_length,
            angle
        ),
    }
}

/// The fixed curve in words.
fn describe_fixed(fixed: &FixedCurve) -> String {
    let p = |a: &[f64; 2]| format!("({:.4}, {:.4})", a[0], a[1]);
    match fixed {
        FixedCurve::Circle { center, radius } => {
            format!("circle centre {} radius {:.4}", p(center), radius)
        }
        FixedCurve::Arc {
            center,
            radius,
            angles,
        } => format!(
            "arc centre {} radius {:.4} over [{:.3}, {:.3}]",
            p(center),
            radius,
            angles[0],
            angles[1]
        ),
        FixedCurve::Line { point, direction } => {
            format!("line through {} along {}", p(point), p(direction))
        }
        FixedCurve::Ellipse {
            center,
            semi_axes,
            angle,
        } => format!(
            "ellipse centre {} semi-axes {:.4}, {:.4} at {:.4} rad",
            p(center),
            semi_axes[0],
            semi_axes[1],
            angle
        ),
        FixedCurve::FourBar { mechanism } => {
            format!("coupler curve of {}", describe_mechanism(mechanism))
        }
    }
}

/// How closely the poses fix a mechanism's pivots, for the table.
fn describe_spread(spread: &Spread) -> String {
    match spread {
        Spread::FourBar { ground: [a, b] } => {
            format!("pivots ±{a:.3e}, ±{b:.3e} (one standard deviation)")
        }
        Spread::SliderCrank {
            crank_pivot,
            slider_point,
            slider_direction,
        } => format!(
            "crank pivot ±{crank_pivot:.3e}, slider line ±{slider_point:.3e} across, \
             ±{:.3}° in direction (one standard deviation)",
            slider_direction.to_degrees()
        ),
    }
}
