//! Traced curves at equal axis scale beside bar charts of their spectra.

use super::*;

/// One curve of a trajectory picture.
#[derive(Clone, Debug)]
pub struct Trace<'a> {
    /// Legend text (may be empty).
    pub label: String,
    /// The curve's points, in order; non-finite points (and beyond ±1e300) are left out.
    pub points: &'a [Point],
    /// Whether the last point joins the first.
    pub closed: bool,
}

/// Writes `traces` (left, equal axis scale, start points dotted) and one bar chart of
/// amplitude per harmonic for each of `spectra` (right, stacked, bars at the positions
/// 0, 1, ... in the given order) to `path` as a PNG. The i-th spectrum takes the i-th
/// trace's colour. With no spectra the curves take the whole picture.
pub fn traces_png(
    path: &Path,
    title: &str,
    traces: &[Trace],
    spectra: &[(String, Vec<f64>)],
) -> Result<()> {
    const HALF: u32 = 700;
    const SPECTRUM_HEIGHT: u32 = 170;
    let width = if spectra.is_empty() { HALF } else { 2 * HALF };
    let height = side(spectra.len(), SPECTRUM_HEIGHT, "spectra")?.max(HALF);
    write_png(path, (width, height), |root| {
        let body = root
            .titled(title, (FONT, 22).into_font().color(&BLACK))
            .map_err(plot_err)?;
        if spectra.is_empty() {
            draw_traces(&body, traces)
        } else {
            let (left, right) = body.split_horizontally(HALF);
            draw_traces(&left, traces)?;
            for (i, (area, (label, amplitudes))) in right
                .split_evenly((spectra.len(), 1))
                .iter()
                .zip(spectra)
                .enumerate()
            {
                draw_spectrum(area, label, amplitudes, PALETTE[i % PALETTE.len()])?;
            }
            Ok(())
        }
    })
}

/// The drawable points of a trace (finite, within [`HUGE`]), closed with its first point
/// when asked.
fn trace_points(trace: &Trace) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = trace
        .points
        .iter()
        .filter(|p| p.x.abs() <= HUGE && p.y.abs() <= HUGE)
        .map(|p| (p.x, p.y))
        .collect();
    if trace.closed && out.len() > 2 {
        out.push(out[0]);
    }
    out
}

/// Draws the curves with equal axis scale, a dot at each start and a legend.
fn draw_traces(area: &Area, traces: &[Trace]) -> Result<()> {
    const MARGIN: i32 = 12;
    let curves: Vec<Vec<(f64, f64)>> = traces.iter().map(trace_points).collect();
    let all: Vec<(f64, f64)> = curves.iter().flatten().copied().collect();
    let (w, h) = area.dim_in_pixel();
    let pw = w as f64 - (2 * MARGIN + Y_LABELS) as f64;
    let ph = h as f64 - (2 * MARGIN + X_LABELS) as f64;
    let (xr, yr) = equal_ranges(&all, pw, ph);
    let mut chart = xy_chart(area, MARGIN, xr, yr, ["x", "y"])?;
    let mut labelled = false;
    for (i, (trace, points)) in traces.iter().zip(&curves).enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let series = chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(plot_err)?;
        if !trace.label.is_empty() {
            labelled = true;
            series.label(trace.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
        chart
            .draw_series(points.first().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(plot_err)?;
    }
    if labelled {
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// Draws one bar chart of `amplitudes` at harmonic positions 0, 1, ...
fn draw_spectrum(area: &Area, label: &str, amplitudes: &[f64], colour: RGBColor) -> Result<()> {
    let finite = amplitudes
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-HUGE, HUGE));
    let (lo, hi) = finite.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = if hi > lo { 0.06 * (hi - lo) } else { 1.0 };
    let (lo, hi) = (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad);
    let n = amplitudes.len();
    let right = n.max(1) as f64 - 0.5;
    let mut chart = ChartBuilder::on(area)
        .caption(label, (FONT, 15))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(-0.5..right, lo..hi)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .y_labels(5)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .x_labels(n.clamp(1, 12))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{}", v.round() as i64)
            } else {
                String::new()
            }
        })
        .x_desc("harmonic")
        .y_desc("amplitude")
        .draw()
        .map_err(plot_err)?;
    chart
        .draw_series(
            amplitudes
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(k, &v)| {
                    let (k, v) = (k as f64, v.clamp(-HUGE, HUGE));
                    Rectangle::new([(k - 0.38, 0.0), (k + 0.38, v)], colour.filled())
                }),
        )
        .map_err(plot_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::testing::{colour, decode, pixel};
    use super::*;

    #[test]
    fn traces_and_spectra_are_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("traces.png");
        let circle: Vec<Point> = (0..60)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 60.0;
                Point::new(3.0 + 2.0 * t.cos(), 2.0 * t.sin())
            })
            .collect();
        let line = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(f64::NAN, 0.0),
        ];
        let traces = [
            Trace {
                label: String::new(),
                points: &circle,
                closed: true,
            },
            Trace {
                label: "line".into(),
                points: &line,
                closed: false,
            },
        ];
        let spectra = [
            ("circle".to_string(), vec![0.0, 2.0, 0.1, f64::NAN, 0.01]),
            ("line".to_string(), vec![]),
        ];
        traces_png(&file, "task and fit", &traces, &spectra).unwrap();
        let img = decode(&file);
        assert_eq!((img.0, img.1), (1400, 700));
        let count = |c: RGBColor, xs: std::ops::Range<i32>| {
            xs.flat_map(|x| (0..img.1 as i32).map(move |y| (x, y)))
                .filter(|&(x, y)| pixel(&img, x, y) == colour(c))
                .count()
        };
        // Curves on the left; bars of the first spectrum (its tallest one is wide) on the right.
        assert!(count(PALETTE[0], 0..700) > 200);
        assert!(count(PALETTE[1], 0..700) > 20);
        assert!(count(PALETTE[0], 700..1400) > 2000);
        // The circle's pixels spread as far across as up and down: equal scale.
        let xs: Vec<(i32, i32)> = (0..700)
            .flat_map(|x| (0..700).map(move |y| (x, y)))
            .filter(|&(x, y)| pixel(&img, x, y) == colour(PALETTE[0]))
            .collect();
        let wide = xs.iter().map(|p| p.0).max().unwrap() - xs.iter().map(|p| p.0).min().unwrap();
        let tall = xs.iter().map(|p| p.1).max().unwrap() - xs.iter().map(|p| p.1).min().unwrap();
        assert!((wide - tall).abs() <= 3, "{wide} x {tall}");

        let bare = dir.path().join("bare.png");
        traces_png(&bare, "", &[], &[]).unwrap();
        assert_eq!(decode(&bare).0, 700);
        let dot = [Point::new(1.0, 1.0)];
        traces_png(
            &bare,
            "dot",
            &[Trace {
                label: "p".into(),
                points: &dot,
                closed: true,
            }],
            &[],
        )
        .unwrap();
    }
}
