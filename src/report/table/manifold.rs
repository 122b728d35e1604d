//! The 6R synthesis (chapter 5) as `kinatlas synth 6r` prints it.

use std::fmt::Write;

use crate::manifold::synthesis::ChainReport;
use crate::manifold::synthesis::SixRReport;

impl SixRReport {
    /// The report as text tables.
    pub fn to_table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "motion: {}, {} samples over u in [{:.4}, {:.4}], size {:.4}; body region \
             [{:.3}, {:.3}] x [{:.3}, {:.3}], grid {}; clearance {:.4}",
            self.motion.source,
            self.motion.samples,
            self.motion.domain[0],
            self.motion.domain[1],
            self.motion.scale,
            self.region[0],
            self.region[2],
            self.region[1],
            self.region[3],
            self.grid,
            self.clearance
        );
        let row = |s: &mut String, label: &str, c: &ChainReport| {
            let r = &c.reference;
            let _ = writeln!(
                s,
                "  {label:<6} {:>9.4} {:>9.4} {:>8.4} {:>8.2} {:>8.4} {:>8.4}   pivot ({:.4}, {:.4}), body point ({:.4}, {:.4}), spread {:.3e}, {}, {}/{} poses reached{}",
                r.x,
                r.y,
                r.h,
                r.alpha_deg,
                r.a,
                r.b,
                c.fixed_pivot[0],
                c.fixed_pivot[1],
                c.body_point[0],
                c.body_point[1],
                c.relative_spread,
                if c.containment.contained {
                    "contained".to_string()
                } else {
                    format!("leaves {} time(s)", c.containment.excursions.len())
                },
                c.motion.reached,
                c.motion.poses,
                if c.motion.continuous { ", one branch" } else { "" }
            );
        };
        let header = "  chain          x         y        h    alpha        a        b";
        for r in &self.results {
            let _ = writeln!(
                s,
                "\n6R #{}: relative spread {:.3e}{}",
                r.rank,
                r.relative_spread,
                if r.verified {
                    ", verified"
                } else {
                    ", NOT verified"
                }
            );
            let _ = writeln!(s, "{header}");
            row(&mut s, "left", &r.chains[0]);
            row(&mut s, "right", &r.chains[1]);
        }
        if !self.checked.is_empty() {
            let _ = writeln!(s, "\nchecked chains:\n{header}");
            for (i, c) in self.checked.iter().enumerate() {
                row(&mut s, &format!("#{}", i + 1), c);
                for e in &c.containment.excursions {
                    let _ = writeln!(
                        s,
                        "         leaves the {} bound over u in [{:.4}, {:.4}], at most {:.4} outside",
                        e.bound, e.from, e.to, e.distance
                    );
                }
            }
        }
        s
    }
}
