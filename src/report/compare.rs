//! The descriptor comparison ([`crate::compare`]) as plain-text tables and as one SVG
//! picture (top-1 accuracy against noise under both protocols, and the per-family confusion
//! matrices), and a motion's descriptor maps as a table and one PNG.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use crate::compare::{
    CompareDocument, CompareReport, Confusion, KindReport, LibraryKindReport, MotionMaps, Protocol,
};
use crate::error::Result;
use crate::library::family::FamilyKind;
use crate::report::plot::{heatmap_grid_png, Heatmap, Marker};
use crate::shape::descriptor::DescriptorKind;

/// The families whose parameter error the comparison reports.
const WITH_PARAMETERS: [&str; 6] = [
    "arc",
    "ellipse",
    "parabola",
    "hyperbola",
    "four-bar",
    "four-bar-portion",
];

/// Off-diagonal cells listed per confusion matrix in the table.
const CONFUSIONS_LISTED: usize = 3;

/// One colour per descriptor kind, in [`DescriptorKind::ALL`] order.
const COLOURS: [&str; 4] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];

/// Short family names for the confusion matrices' axes, in [`FamilyKind::ALL`] order.
const SHORT: [&str; 8] = ["ci", "ar", "li", "el", "pa", "hy", "fb", "fp"];

/// Accuracies as table columns.
fn columns(values: &[f64]) -> String {
    let by: Vec<String> = values.iter().map(|a| format!("{a:>6.3}")).collect();
    by.join(" ")
}

/// A table with one column per name: a header row (`head`, then the names), then each
/// row's label and its value under each name (`-` where it has none).
fn by_name_table<'a>(
    head: &str,
    names: &[&str],
    rows: impl Iterator<Item = (String, &'a BTreeMap<String, f64>)>,
) -> String {
    let mut s = head.to_string();
    for name in names {
        let _ = write!(s, " {name:>9.9}");
    }
    s.push('\n');
    for (label, values) in rows {
        s += &label;
        for name in names {
            let value = values.get(*name).map_or("-".into(), |v| format!("{v:.3}"));
            let _ = write!(s, " {value:>9}");
        }
        s.push('\n');
    }
    s
}

/// The row label of a kind and harmonic count.
fn labelled(r: &KindReport) -> String {
    format!("{:<18} {:>2}", r.descriptor.name(), r.harmonics)
}

/// A confusion matrix's largest off-diagonal cells, `true->found share`.
fn confusions_text(confusion: &Confusion) -> String {
    let cells: Vec<String> = confusion
        .largest_confusions(CONFUSIONS_LISTED)
        .iter()
        .map(|(t, f, share)| format!("{t}->{f} {share:.2}"))
        .collect();
    if cells.is_empty() {
        "-".into()
    } else {
        cells.join(", ")
    }
}

impl CompareReport {
    /// The measurements as plain-text tables.
    pub fn to_table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} cases ({} per family and noise level), {} reference entries, seed {}",
            self.cases, self.cases_per_level, self.references, self.seed
        );
        let _ = writeln!(
            s,
            "closure-aware: each case against the entries of its own closure only \
             (gap detection would misjudge {} of the cases' closure)",
            self.closure_misdetected
        );
        let noise: Vec<String> = self
            .noise
            .iter()
            .map(|n| format!("{:>6}", format!("{}%", 100.0 * n)))
            .collect();
        let noise = noise.join(" ");
        let _ = writeln!(
            s,
            "\n{:<21} | {:<32} | {:<32} |\n{:<18} {:>2} | {:>6} {:>8} {:>6} {:>8} | {:>6} {:>8} {:>6} {:>8} | {:>8}",
            "",
            "pooled",
            "closure-aware",
            "descriptor",
            "h",
            "top-1",
            "balanced",
            "top-10",
            "contrast",
            "top-1",
            "balanced",
            "top-10",
            "contrast",
            "query_us",
        );
        for r in &self.results {
            let _ = write!(s, "{} |", labelled(r));
            for p in Protocol::ALL {
                let m = r.protocol(p);
                let _ = write!(
                    s,
                    " {:>6.3} {:>8.3} {:>6.3} {:>8} |",
                    m.top1,
                    m.balanced_accuracy,
                    m.top10,
                    m.contrast.map_or("-".into(), |c| format!("{c:.3}")),
                );
            }
            let _ = writeln!(s, " {:>8.1}", r.query_us);
        }
        for p in Protocol::ALL {
            let _ = writeln!(
                s,
                "\ntop-1 by noise, {}\n{:<18} {:>2} {noise}",
                p.name(),
                "descriptor",
                "h"
            );
            for r in &self.results {
                let _ = writeln!(
                    s,
                    "{} {}",
                    labelled(r),
                    columns(&r.protocol(p).top1_by_noise)
                );
            }
        }
        let families: Vec<&str> = FamilyKind::ALL.iter().map(|f| f.name()).collect();
        for p in Protocol::ALL {
            let _ = writeln!(s, "\ntop-1 by true family, {}", p.name());
            s += &by_name_table(
                &format!("{:<18} {:>2}", "descriptor", "h"),
                &families,
                self.results
                    .iter()
                    .map(|r| (labelled(r), &r.protocol(p).top1_by_family)),
            );
        }
        let _ = writeln!(
            s,
            "\nlargest confusions: true family -> family of the nearest entry, share of the true \
             family's cases"
        );
        for r in &self.results {
            for p in Protocol::ALL {
                let _ = writeln!(
                    s,
                    "{} {:<13} {}",
                    labelled(r),
                    p.name(),
                    confusions_text(&r.protocol(p).confusion)
                );
            }
        }
        let _ = writeln!(
            s,
            "\nmedian parameter error of the nearest entry of the true family\n\
             (arc: central angle, degrees; ellipse: axis ratio; conics: largest error / preset range;\n\
             four-bars: mean |ln| of link-length ratios)"
        );
        s += &by_name_table(
            &format!("{:<18} {:>2}", "descriptor", "h"),
            &WITH_PARAMETERS,
            self.results
                .iter()
                .map(|r| (labelled(r), &r.parameter_error)),
        );
        if let Some(l) = &self.library {
            let _ = writeln!(
                s,
                "\nlibrary {} ({} entries, {} harmonics), k-d tree retrieval, pooled",
                l.file, l.entries, l.harmonics
            );
            let _ = writeln!(
                s,
                "{:<18} {:>6} {:>8} {:>6} {:>8} | top-1 by noise {noise}",
                "descriptor", "top-1", "balanced", "top-10", "query_us",
            );
            for r in &l.kinds {
                let _ = writeln!(
                    s,
                    "{:<18} {:>6.3} {:>8.3} {:>6.3} {:>8.1} |                {}",
                    r.descriptor.name(),
                    r.top1,
                    r.balanced_accuracy,
                    r.top10,
                    r.query_us,
                    columns(&r.top1_by_noise)
                );
            }
            let named = |r: &LibraryKindReport| format!("{:<18}", r.descriptor.name());
            s += &by_name_table(
                &format!("{:<18}", "top-1 by family"),
                &families,
                l.kinds.iter().map(|r| (named(r), &r.top1_by_family)),
            );
            s += &by_name_table(
                &format!("{:<18}", "parameter error"),
                &WITH_PARAMETERS,
                l.kinds.iter().map(|r| (named(r), &r.parameter_error)),
            );
        }
        s
    }

    /// The measurements of `kind` at `harmonics`.
    fn result(&self, kind: DescriptorKind, harmonics: usize) -> Option<&KindReport> {
        self.results
            .iter()
            .find(|r| r.harmonics == harmonics && r.descriptor == kind)
    }

    /// The harmonic counts measured, in order.
    fn harmonic_counts(&self) -> Vec<usize> {
        let mut h: Vec<usize> = self.results.iter().map(|r| r.harmonics).collect();
        h.dedup();
        h
    }

    /// One SVG picture of the comparison: on top, top-1 accuracy against noise level, one
    /// panel per harmonic count, one colour per descriptor kind, solid lines pooled and
    /// dashed closure-aware; below, the confusion matrices, one row per harmonic count and
    /// protocol and one column per kind, each cell shaded by its share of the true family's
    /// cases.
    pub fn plot_svg(&self) -> String {
        let harmonics = self.harmonic_counts();
        let (accuracy, accuracy_width, accuracy_height) = self.accuracy_panels(&harmonics);
        let (confusion, confusion_width, confusion_height) =
            self.confusion_panels(&harmonics, accuracy_height);
        let width = accuracy_width.max(confusion_width);
        let height = accuracy_height + confusion_height;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        s += &accuracy;
        s += &confusion;
        s.push_str("</svg>\n");
        s
    }

    /// The accuracy panels with their legend, and their width and height.
    fn accuracy_panels(&self, harmonics: &[usize]) -> (String, f64, f64) {
        let (pw, ph, m) = (320.0, 240.0, 45.0);
        let width = pw * harmonics.len().max(1) as f64;
        let height = ph + 70.0;
        let mut s = String::new();
        let n = self.noise.len();
        for (pi, &h) in harmonics.iter().enumerate() {
            let x0 = pi as f64 * pw + m;
            let (x1, y0, y1) = (x0 + pw - m - 10.0, ph - 25.0, 30.0);
            let xs = |i: usize| {
                if n > 1 {
                    x0 + (x1 - x0) * i as f64 / (n - 1) as f64
                } else {
                    0.5 * (x0 + x1)
                }
            };
            let ys = |a: f64| y0 + (y1 - y0) * a;
            let _ = writeln!(
                s,
                r#"<text x="{}" y="18" text-anchor="middle">top-1 accuracy, {h} harmonics</text>"#,
                0.5 * (x0 + x1)
            );
            let _ = writeln!(
                s,
                r#"<rect x="{x0}" y="{y1}" width="{}" height="{}" fill="none" stroke="black"/>"#,
                x1 - x0,
                y0 - y1
            );
            for t in 0..=4 {
                let a = t as f64 / 4.0;
                let _ = writeln!(
                    s,
                    r##"<line x1="{x0}" y1="{y}" x2="{x1}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">{a:.2}</text>"##,
                    x0 - 4.0,
                    ys(a) + 4.0,
                    y = ys(a)
                );
            }
            for (i, level) in self.noise.iter().enumerate() {
                let _ = writeln!(
                    s,
                    r#"<text x="{}" y="{}" text-anchor="middle">{}%</text>"#,
                    xs(i),
                    y0 + 14.0,
                    100.0 * level
                );
            }
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle">noise, % of RMS radius</text>"#,
                0.5 * (x0 + x1),
                y0 + 28.0
            );
            for (ki, kind) in DescriptorKind::ALL.iter().enumerate() {
                let Some(r) = self.result(*kind, h) else {
                    continue;
                };
                for p in Protocol::ALL {
                    let pts: Vec<String> = r
                        .protocol(p)
                        .top1_by_noise
                        .iter()
                        .enumerate()
                        .map(|(i, a)| format!("{:.1},{:.1}", xs(i), ys(*a)))
                        .collect();
                    let _ = writeln!(
                        s,
                        r#"<polyline class="accuracy" data-protocol="{}" points="{}" fill="none" stroke="{}" stroke-width="2"{}/>"#,
                        p.name(),
                        pts.join(" "),
                        COLOURS[ki],
                        dash(p)
                    );
                }
            }
        }
        let y = ph + 40.0;
        for (ki, kind) in DescriptorKind::ALL.iter().enumerate() {
            let x = m + 150.0 * ki as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="3"/><text x="{}" y="{}">{}</text>"#,
                x + 20.0,
                COLOURS[ki],
                x + 25.0,
                y + 4.0,
                kind.name()
            );
        }
        for (i, p) in Protocol::ALL.iter().enumerate() {
            let x = m + 150.0 * i as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{x}" y1="{}" x2="{}" y2="{}" stroke="black" stroke-width="2"{}/><text x="{}" y="{}">{}</text>"#,
                y + 18.0,
                x + 20.0,
                y + 18.0,
                dash(*p),
                x + 25.0,
                y + 22.0,
                p.name()
            );
        }
        (s, width, height + 10.0)
    }

    /// The confusion matrices below `top`, and their width and height.
    fn confusion_panels(&self, harmonics: &[usize], top: f64) -> (String, f64, f64) {
        let families = FamilyKind::ALL.len() as f64;
        let (cell, left, head) = (20.0, 45.0, 44.0);
        let (pw, ph) = (left + cell * families + 20.0, head + cell * families + 16.0);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<text x="10" y="{}">confusion: rows the true family, columns the family of the nearest entry; shade = share of the row's cases</text>"#,
            top + 14.0
        );
        let key: Vec<String> = FamilyKind::ALL
            .iter()
            .zip(SHORT)
            .map(|(f, short)| format!("{short} {}", f.name()))
            .collect();
        let _ = writeln!(
            s,
            r#"<text x="10" y="{}" font-size="10">{}</text>"#,
            top + 30.0,
            key.join(", ")
        );
        let top = top + 36.0;
        let mut row = 0;
        for &h in harmonics {
            for p in Protocol::ALL {
                for (col, kind) in DescriptorKind::ALL.iter().enumerate() {
                    let Some(r) = self.result(*kind, h) else {
                        continue;
                    };
                    let (x0, y0) = (col as f64 * pw + left, top + row as f64 * ph + head);
                    let _ = write!(
                        s,
                        r#"<g class="confusion" data-descriptor="{}" data-harmonics="{h}" data-protocol="{}"><text x="{x0}" y="{}" font-size="10">{}</text><text x="{x0}" y="{}" font-size="10">{h} harmonics, {}</text>"#,
                        kind.name(),
                        p.name(),
                        y0 - 30.0,
                        kind.name(),
                        y0 - 18.0,
                        p.name()
                    );
                    s += &confusion_cells(&r.protocol(p).confusion, x0, y0, cell);
                    s.push_str("</g>\n");
                }
                row += 1;
            }
        }
        let width = pw * DescriptorKind::ALL.len() as f64;
        (s, width, 36.0 + ph * row as f64)
    }
}

/// The dash pattern of a protocol's lines.
fn dash(p: Protocol) -> &'static str {
    match p {
        Protocol::Pooled => "",
        Protocol::ClosureAware => r#" stroke-dasharray="6,3""#,
    }
}

/// The axis labels and cells of one confusion matrix with its top-left corner at `(x0, y0)`;
/// each cell's tooltip names its families and count.
fn confusion_cells(confusion: &Confusion, x0: f64, y0: f64, cell: f64) -> String {
    let mut s = String::new();
    for (i, short) in SHORT.iter().enumerate() {
        let at = i as f64 * cell + 0.5 * cell;
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="9" text-anchor="end">{short}</text><text x="{}" y="{}" font-size="9" text-anchor="middle">{short}</text>"#,
            x0 - 3.0,
            y0 + at + 3.0,
            x0 + at,
            y0 - 3.0
        );
    }
    for (i, row) in confusion.counts.iter().enumerate() {
        let total = confusion.row_total(i).max(1) as f64;
        for (j, &count) in row.iter().enumerate() {
            let share = count as f64 / total;
            // White to dark blue (#08306b) with the share.
            let shade = |dark: f64| (255.0 - share * (255.0 - dark)).round();
            let (x, y) = (x0 + j as f64 * cell, y0 + i as f64 * cell);
            let _ = write!(
                s,
                r##"<rect x="{x}" y="{y}" width="{cell}" height="{cell}" fill="rgb({},{},{})" stroke="{}"><title>{} -> {}: {count} of {}</title></rect>"##,
                shade(8.0),
                shade(48.0),
                shade(107.0),
                if i == j { "#000" } else { "#ccc" },
                confusion.families[i],
                confusion.families[j],
                confusion.row_total(i)
            );
            if count > 0 {
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}" font-size="9" text-anchor="middle" fill="{}">{count}</text>"#,
                    x + 0.5 * cell,
                    y + 0.5 * cell + 3.0,
                    if share > 0.5 { "white" } else { "black" }
                );
            }
        }
    }
    s
}

impl CompareDocument {
    /// The document as `kinatlas compare` prints it: the measurements, then the maps of
    /// the motion named `motion` when there are any.
    pub fn to_table(&self, motion: &str) -> String {
        let mut out = self.report.to_table();
        if let Some(maps) = &self.maps {
            out.push_str(&maps.to_table(motion));
        }
        out
    }
}

impl MotionMaps {
    /// The maps as `kinatlas compare --maps` prints them: per constraint and descriptor the
    /// best point, its distance, the median distance and the contrast.
    pub fn to_table(&self, motion: &str) -> String {
        let harmonics = self.options.harmonics;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "\ndescriptor maps of {motion} ({harmonics} harmonics): best point, its distance, the median distance\nand the contrast (median - best) / (median + best)",
        );
        for m in &self.maps {
            let _ = match m.best {
                Some((p, d)) => writeln!(
                    out,
                    "  {:<8} {:<18} ({:>6.2}, {:>6.2})  {:.4}  {:.4}  {:.3}",
                    m.constraint.name(),
                    m.descriptor.name(),
                    p[0],
                    p[1],
                    d,
                    m.median.unwrap_or(f64::NAN),
                    m.contrast.unwrap_or(f64::NAN)
                ),
                None => writeln!(
                    out,
                    "  {:<8} {:<18} -",
                    m.constraint.name(),
                    m.descriptor.name()
                ),
            };
        }
        out
    }

    /// Writes the maps as one picture, constraints by rows and kinds by columns, each
    /// panel's best point marked.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let (region, grid) = (self.options.region, self.options.grid);
        let panels: Vec<Heatmap> = self
            .maps
            .iter()
            .map(|m| Heatmap {
                axes: None,
                title: format!("{} — {}", m.constraint.name(), m.descriptor.name()),
                region,
                grid,
                values: &m.values,
                markers: m
                    .best
                    .iter()
                    .map(|(p, _)| Marker {
                        at: *p,
                        label: format!("({:.2}, {:.2})", p[0], p[1]),
                    })
                    .collect(),
            })
            .collect();
        heatmap_grid_png(path, &panels, 4)
    }
}
