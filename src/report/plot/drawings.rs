//! Panels of line drawings: a body at many poses, or projections of curves.

use super::*;

/// One polyline of a drawing panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// The points, in order; non-finite points are left out.
    pub points: Vec<Point>,
    /// Its colour.
    pub colour: [u8; 3],
    /// Line width in pixels.
    pub width: u32,
}

/// One panel of line drawings (the moving body at several poses, say).
#[derive(Clone, Debug, PartialEq)]
pub struct DrawingPanel {
    /// Title above the panel.
    pub title: String,
    /// The polylines, drawn in order (later ones on top).
    pub strokes: Vec<Stroke>,
    /// Legend entries: text and the colour it names.
    pub legend: Vec<(String, [u8; 3])>,
}

/// Size of one panel of line drawings, pixels.
const DRAWING_SIZE: (u32, u32) = (520, 480);

/// Writes `panels` of line drawings, `columns` per row, to `path` as a PNG: 520 x 480
/// pixels each, all at one equal axis scale over the union of their strokes, so the
/// panels compare directly. Refused with [`Error::InvalidOption`] for no panels or no
/// columns; [`Error::Io`] when the file cannot be written.
pub fn drawings_png(path: &Path, panels: &[DrawingPanel], columns: usize) -> Result<()> {
    sized_drawings_png(path, panels, columns, DRAWING_SIZE)
}

/// [`drawings_png`] with panels of `size` pixels each.
pub fn sized_drawings_png(
    path: &Path,
    panels: &[DrawingPanel],
    columns: usize,
    size: (u32, u32),
) -> Result<()> {
    const MARGIN: i32 = 12;
    if panels.is_empty() || columns == 0 {
        return Err(Error::InvalidOption(
            "a drawing needs at least one panel and one column".into(),
        ));
    }
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let picture = (
        side(columns, size.0, "columns")?,
        side(rows, size.1, "rows")?,
    );
    let all: Vec<(f64, f64)> = panels
        .iter()
        .flat_map(|panel| panel.strokes.iter().flat_map(|s| s.points.iter()))
        .filter(drawable)
        .map(|p| (p.x, p.y))
        .collect();
    let pw = size.0 as f64 - (2 * MARGIN + Y_LABELS) as f64;
    let ph = size.1 as f64 - (2 * MARGIN + X_LABELS + TITLE_BAND) as f64;
    let (xr, yr) = equal_ranges(&all, pw, ph);
    write_png(path, picture, |root| {
        for (area, panel) in root.split_evenly((rows, columns)).iter().zip(panels) {
            let body = area
                .titled(&panel.title, (FONT, 17).into_font().color(&BLACK))
                .map_err(plot_err)?;
            let mut chart = xy_chart(&body, MARGIN, xr, yr, ["x", "y"])?;
            draw_panel(&mut chart, panel)?;
        }
        Ok(())
    })
}

/// Writes `panels` of line drawings like [`drawings_png`], but each panel at its own
/// scale on each axis (projections whose coordinates differ in size), its axes named by
/// `axes[i]`.
pub fn projections_png(
    path: &Path,
    panels: &[DrawingPanel],
    axes: &[[&str; 2]],
    columns: usize,
) -> Result<()> {
    const MARGIN: i32 = 12;
    if panels.is_empty() || columns == 0 || axes.len() != panels.len() {
        return Err(Error::InvalidOption(
            "a drawing needs at least one panel, one column and axis names per panel".into(),
        ));
    }
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let size = (
        side(columns, DRAWING_SIZE.0, "columns")?,
        side(rows, DRAWING_SIZE.1, "rows")?,
    );
    write_png(path, size, |root| {
        for ((area, panel), [xname, yname]) in root
            .split_evenly((rows, columns))
            .iter()
            .zip(panels)
            .zip(axes)
        {
            let range = |f: &dyn Fn(&Point) -> f64| -> [f64; 2] {
                let (lo, hi) = panel
                    .strokes
                    .iter()
                    .flat_map(|s| s.points.iter())
                    .filter(drawable)
                    .map(f)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(v), b.max(v))
                    });
                if lo.is_finite() && hi > lo {
                    let pad = 0.05 * (hi - lo);
                    [lo - pad, hi + pad]
                } else if lo.is_finite() {
                    [lo - 1.0, lo + 1.0]
                } else {
                    [-1.0, 1.0]
                }
            };
            let (xr, yr) = (range(&|p| p.x), range(&|p| p.y));
            let body = area
                .titled(&panel.title, (FONT, 17).into_font().color(&BLACK))
                .map_err(plot_err)?;
            let mut chart = xy_chart(&body, MARGIN, xr, yr, [xname, yname])?;
            draw_panel(&mut chart, panel)?;
        }
        Ok(())
    })
}

/// Draws `panel`'s strokes (their non-finite or huge points left out) and its legend.
fn draw_panel<'a, 'b: 'a>(chart: &mut XyChart<'a, 'b>, panel: &DrawingPanel) -> Result<()> {
    for stroke in &panel.strokes {
        let colour = rgb(stroke.colour);
        chart
            .draw_series(LineSeries::new(
                stroke.points.iter().filter(drawable).map(|p| (p.x, p.y)),
                colour.stroke_width(stroke.width),
            ))
            .map_err(plot_err)?;
    }
    for (label, colour) in &panel.legend {
        let colour = rgb(*colour);
        chart
            .draw_series(LineSeries::new(std::iter::empty(), colour.stroke_width(2)))
            .map_err(plot_err)?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    if !panel.legend.is_empty() {
        draw_legend(chart)?;
    }
    Ok(())
}

/// Whether a stroke's point is drawn: not beyond the plotting range.
fn drawable(p: &&Point) -> bool {
    p.x.abs() <= HUGE && p.y.abs() <= HUGE
}
