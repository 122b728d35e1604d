//! The SVG picture of an analysis (`analyze --plot`): the traced point's speed and
//! acceleration, every loop's transmission angle and the input torque against the input
//! angle, beside the curve with its tolerance band.

use std::fmt::Write;

use crate::analysis::Analysis;
use crate::kinematics::geom::Point;
use crate::report::svg::Viewport;

/// Colours (Okabe–Ito, as the other drawings), cycled over a panel's curves.
const PALETTE: [&str; 6] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9",
];
/// One chart's size, pixels.
const CHART: [f64; 2] = [520.0, 150.0];
/// Space around a chart for its ticks and title, pixels.
const MARGIN: [f64; 2] = [64.0, 34.0];
/// The curve panel's size, pixels.
const CURVE: f64 = 520.0;

/// One chart: a title and curves of `(input angle, value)` points, a gap at each `None`.
struct Chart {
    title: String,
    curves: Vec<Vec<Option<[f64; 2]>>>,
}

/// The analysis picture.
pub fn analysis_svg(a: &Analysis) -> String {
    let degrees = |x: f64| x.to_degrees();
    let against = |values: Vec<Option<f64>>| -> Vec<Option<[f64; 2]>> {
        a.input_angles
            .iter()
            .zip(values)
            .map(|(&x, v)| v.map(|v| [degrees(x), v]))
            .collect()
    };
    let norm = |v: &Option<[f64; 2]>| v.map(|v| v[0].hypot(v[1]));
    let mut charts = vec![
        Chart {
            title: "speed of the traced point (per s)".into(),
            curves: vec![against(a.velocity.iter().map(norm).collect())],
        },
        Chart {
            title: "acceleration of the traced point (per s²)".into(),
            curves: vec![against(a.acceleration.iter().map(norm).collect())],
        },
    ];
    if !a.transmission.is_empty() {
        charts.push(Chart {
            title: format!(
                "transmission angle, degrees (loops at joints {})",
                a.transmission
                    .iter()
                    .map(|t| t.joint.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            curves: a
                .transmission
                .iter()
                .map(|t| against(t.angles.iter().map(|&m| Some(degrees(m))).collect()))
                .collect(),
        });
    }
    if let Some(s) = &a.statics {
        charts.push(Chart {
            title: format!("input torque holding the load {}, {}", s.load[0], s.load[1]),
            curves: vec![against(s.torque.clone())],
        });
    }
    let chart_height = CHART[1] + MARGIN[1] + 20.0;
    let charts_height = chart_height * charts.len() as f64;
    let width = MARGIN[0] + CHART[0] + 40.0 + CURVE + 20.0;
    let height = charts_height.max(CURVE + 60.0) + 10.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (k, chart) in charts.iter().enumerate() {
        draw_chart(
            &mut s,
            chart,
            [MARGIN[0], MARGIN[1] + chart_height * k as f64],
        );
    }
    draw_curve(&mut s, a, [MARGIN[0] + CHART[0] + 40.0, MARGIN[1]]);
    s.push_str("</svg>\n");
    s
}

/// A short label for a tick value.
fn label(x: f64) -> String {
    let m = x.abs();
    if m != 0.0 && !(1e-3..1e5).contains(&m) {
        format!("{x:.2e}")
    } else {
        format!("{}", (x * 1e3).round() / 1e3)
    }
}

fn draw_chart(s: &mut String, chart: &Chart, [x0, y0]: [f64; 2]) {
    let all = chart.curves.iter().flatten().flatten();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in all.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    if lo[0] > hi[0] {
        (lo, hi) = ([0.0, 0.0], [360.0, 1.0]);
    }
    for axis in 0..2 {
        if hi[axis] - lo[axis] <= 1e-12 * hi[axis].abs().max(1.0) {
            let pad = 0.5 * hi[axis].abs().max(1.0);
            (lo[axis], hi[axis]) = (lo[axis] - pad, hi[axis] + pad);
        }
    }
    let [w, h] = CHART;
    let px = |p: [f64; 2]| {
        [
            x0 + (p[0] - lo[0]) / (hi[0] - lo[0]) * w,
            y0 + h - (p[1] - lo[1]) / (hi[1] - lo[1]) * h,
        ]
    };
    let _ = writeln!(
        s,
        r#"<text x="{x0}" y="{}">{}</text>"#,
        y0 - 8.0,
        escape(&chart.title)
    );
    let _ = writeln!(
        s,
        r#"<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" stroke="black"/>"#
    );
    for t in 0..=4 {
        let f = t as f64 / 4.0;
        let y = y0 + h - f * h;
        let x = x0 + f * w;
        let _ = writeln!(
            s,
            r##"<line x1="{x0}" y1="{y}" x2="{}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">{}</text>"##,
            x0 + w,
            x0 - 4.0,
            y + 4.0,
            label(lo[1] + f * (hi[1] - lo[1]))
        );
        let _ = writeln!(
            s,
            r#"<text x="{x}" y="{}" text-anchor="middle">{}°</text>"#,
            y0 + h + 14.0,
            label(lo[0] + f * (hi[0] - lo[0]))
        );
    }
    for (k, curve) in chart.curves.iter().enumerate() {
        for run in curve.split(Option::is_none) {
            if run.len() < 2 {
                continue;
            }
            let points: Vec<String> = run
                .iter()
                .flatten()
                .map(|&p| {
                    let [x, y] = px(p);
                    format!("{x:.2},{y:.2}")
                })
                .collect();
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.5"/>"#,
                points.join(" "),
                PALETTE[k % PALETTE.len()]
            );
        }
    }
}

/// The traced curve, its tolerance band's worst-case edges on both sides, and the joints
/// at the reference.
fn draw_curve(s: &mut String, a: &Analysis, [x0, y0]: [f64; 2]) {
    let points: Vec<Point> = a.points.iter().map(|p| Point::new(p[0], p[1])).collect();
    let joints: Vec<Point> = a
        .linkage
        .joints
        .iter()
        .map(|p| Point::new(p[0], p[1]))
        .collect();
    let frame = Viewport::fit(
        points.iter().chain(&joints).copied(),
        [x0, y0],
        [CURVE, CURVE],
    );
    let title = match &a.tolerance {
        Some(t) => format!(
            "the traced curve and its tolerance band at ±{} (×{:.0} when thinner than a pixel)",
            t.deviation,
            exaggeration(a, &frame)
        ),
        None => "the traced curve and the linkage at its reference".into(),
    };
    let _ = writeln!(
        s,
        r#"<text x="{x0}" y="{}">{}</text>"#,
        y0 - 8.0,
        escape(&title)
    );
    if let Some(t) = &a.tolerance {
        let k = exaggeration(a, &frame);
        for side in [1.0, -1.0] {
            let edge: Vec<Option<[f64; 2]>> = points
                .iter()
                .zip(&a.velocity)
                .zip(&t.worst)
                .map(|((p, v), w)| {
                    let (v, w) = ((*v)?, (*w)?);
                    let n = nalgebra::Vector2::new(-v[1], v[0]).normalize();
                    Some(frame.map(p + n * (side * k * w)))
                })
                .collect();
            for run in edge.split(Option::is_none) {
                let pts: Vec<String> = run
                    .iter()
                    .flatten()
                    .map(|[x, y]| format!("{x:.2},{y:.2}"))
                    .collect();
                if pts.len() > 1 {
                    let _ = writeln!(
                        s,
                        r##"<polyline points="{}" fill="none" stroke="#e69f00" stroke-width="1"/>"##,
                        pts.join(" ")
                    );
                }
            }
        }
    }
    let curve: Vec<String> = points
        .iter()
        .map(|p| {
            let [x, y] = frame.map(*p);
            format!("{x:.2},{y:.2}")
        })
        .collect();
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#0072b2" stroke-width="1.5"/>"##,
        curve.join(" ")
    );
    for [i, j] in &a.links {
        let ([x1, y1], [x2, y2]) = (frame.map(joints[*i]), frame.map(joints[*j]));
        let _ = writeln!(
            s,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="#555" stroke-width="2"/>"##
        );
    }
    for (i, p) in joints.iter().enumerate() {
        let [x, y] = frame.map(*p);
        let fill = if a.linkage.fixed.contains(&i) {
            "black"
        } else {
            "white"
        };
        let _ = writeln!(
            s,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="3" fill="{fill}" stroke="black"/>"#
        );
    }
}

/// How much the band is widened so its widest point is at least 4 pixels (1 when it is).
fn exaggeration(a: &Analysis, frame: &Viewport) -> f64 {
    let widest = a.tolerance.as_ref().map_or(0.0, |t| t.max[0]) * frame.scale();
    if widest > 0.0 && widest < 4.0 {
        (4.0 / widest).ceil()
    } else {
        1.0
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Analysis {
    /// The human summary: ranges, peaks, the worst transmission, the peak torque and the
    /// most sensitive dimension.
    pub fn to_table(&self) -> String {
        let mut s = String::new();
        let deg = |x: f64| x.to_degrees();
        let [lo, hi] = self.summary.point_range;
        let [a, b] = self.summary.input_range;
        let _ = writeln!(
            s,
            "circuit: {} samples, {}; input {:.2}° to {:.2}° from the reference",
            self.input_angles.len(),
            if self.full_rotation {
                "the crank turns fully"
            } else {
                "the crank rocks between toggles"
            },
            deg(a),
            deg(b)
        );
        let _ = writeln!(
            s,
            "traced point (joint {}): x {} to {}, y {} to {}",
            self.linkage.point,
            label(lo[0]),
            label(hi[0]),
            label(lo[1]),
            label(hi[1])
        );
        let _ = writeln!(
            s,
            "input speed: {} rpm ({} rad/s)",
            self.speed_rpm,
            label(self.omega)
        );
        let at = |name: &str, p: Option<crate::analysis::AtInput>, s: &mut String| match p {
            Some(p) => {
                let _ = writeln!(
                    s,
                    "{name}: {} at input {:.2}°",
                    label(p.value),
                    deg(p.input)
                );
            }
            None => {
                let _ = writeln!(s, "{name}: none");
            }
        };
        at("peak speed", self.summary.peak_speed, &mut s);
        at("peak acceleration", self.summary.peak_acceleration, &mut s);
        for t in &self.transmission {
            let _ = writeln!(
                s,
                "transmission at joint {} (dyad {}): {:.2}° to {:.2}°, worst {:.2}° from straight at input {:.2}°",
                t.joint,
                t.dyad,
                deg(t.range[0]),
                deg(t.range[1]),
                deg(t.worst.value),
                deg(t.worst.input)
            );
        }
        if self.transmission.is_empty() {
            let _ = writeln!(s, "transmission: no loop (every dyad extends a rigid body)");
        }
        if let Some(timing) = &self.timing {
            let far = timing.iter().fold(0.0f64, |m, t| m.max(t.distance));
            let _ = writeln!(
                s,
                "timing: {} task points, farthest {} from the circuit",
                timing.len(),
                label(far)
            );
        }
        if let Some(st) = &self.statics {
            at(
                &format!(
                    "peak input torque for the load {},{}",
                    st.load[0], st.load[1]
                ),
                st.peak_torque,
                &mut s,
            );
        }
        if let Some(t) = &self.tolerance {
            let _ = writeln!(
                s,
                "tolerance ±{}: path deviation up to {} worst case, {} RMS (independent uniform errors)",
                t.deviation,
                label(t.max[0]),
                label(t.max[1])
            );
            for d in t.dimensions.iter().take(3) {
                let _ = writeln!(
                    s,
                    "  {}: {} per unit at input {:.2}°",
                    d.dimension.name,
                    label(d.peak.value),
                    deg(d.peak.input)
                );
            }
            let _ = writeln!(s, "most sensitive dimension: {}", t.most_sensitive);
        }
        s
    }
}
