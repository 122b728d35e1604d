//! The four-bar synthesis (chapter 6) as `kinatlas synth fourbar` prints it.

use std::fmt::Write;

use crate::kinematics::linkage::Branch;
use crate::synth::Synthesis;

impl Synthesis {
    /// The readable report: the task, then one line per design and its parameters.
    pub fn to_table(&self) -> String {
        let t = &self.task;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{} points, {} ({}), timing {}, input range {:.4} rad, {} harmonics, K_max {}",
            t.points,
            if t.closure.closed { "closed" } else { "open" },
            if t.closure.detected {
                "detected"
            } else {
                "given"
            },
            t.timing.name(),
            t.input_range,
            t.harmonics,
            t.kmax
        );
        if let Some(note) = &self.note {
            let _ = writeln!(out, "note: {note}");
        }
        let _ = writeln!(
            out,
            "method {}, {} evaluations, {:.1} ms\n",
            self.method, self.evaluations, self.elapsed_ms
        );
        let _ = writeln!(
            out,
            "{:>4}  {:>11}  {:>10}  {:>10}  {:>6}  {:>8}  {:>14}",
            "rank", "I", "fit_error", "timing_err", "branch", "phi0", "grashof"
        );
        for r in &self.results {
            let _ = writeln!(
                out,
                "{:>4}  {:>11.4e}  {:>10.3e}  {:>10.3e}  {:>6}  {:>8.4}  {:>14}",
                r.rank,
                r.structural_error,
                r.fit_error,
                r.timing_error,
                branch_name(r.branch),
                r.parameters.phi0,
                r.mechanism.grashof
            );
        }
        for r in &self.results {
            let p = &r.parameters;
            let _ = writeln!(
                out,
                "\n#{}: x0 {:.4}  y0 {:.4}  theta1 {:.4}  l1 {:.4}  l2 {:.4}  l3 {:.4}  l4 {:.4}  \
                 r {:.4}  alpha {:.4}  phi0 {:.4}",
                r.rank, p.x0, p.y0, p.theta1, p.l1, p.l2, p.l3, p.l4, p.r, p.alpha, p.phi0
            );
        }
        out
    }
}

fn branch_name(b: Branch) -> &'static str {
    match b {
        Branch::Plus => "plus",
        Branch::Minus => "minus",
    }
}
