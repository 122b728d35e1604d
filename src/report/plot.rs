//! PNG pictures of error maps (heat maps over a lattice of body points, like the
//! reference's Figs. 8.11–8.14), of traced curves next to their spectra, and panels of
//! line drawings (a body at many poses, Figs. 4.4–4.5).
//!
//! Plain data in, files out. Heat maps colour the log10 of their values with a
//! viridis-like colormap: **low values (small errors) are dark purple, high values
//! yellow**. The colour range is the finite positive range present, its lower end
//! raised to [`VALUE_FLOOR`] times the largest value and widened to at least one decade;
//! zero and smaller values take the darkest colour. `NaN` and `-inf` (undefined, e.g. a
//! degenerate point) are drawn in [`UNDEFINED_COLOUR`], `+inf` (no value) in
//! [`NO_VALUE_COLOUR`]; both get a legend swatch under the colour bar when present.
//!
//! Text uses the embedded DejaVu Sans font (`assets/DejaVuSans.ttf`, Bitstream Vera
//! licence, see `assets/DejaVuSans-LICENSE.txt`), so no system font library is needed.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;

/// Values below this fraction of a map's largest value take the lowest colour.
pub const VALUE_FLOOR: f64 = 1e-6;
/// Colour of undefined cells (`NaN`, `-inf`): a neutral grey, not in the colormap.
pub const UNDEFINED_COLOUR: [u8; 3] = [150, 150, 150];
/// Colour of cells without a value (`+inf`): a pale red, not in the colormap.
pub const NO_VALUE_COLOUR: [u8; 3] = [244, 176, 176];

/// The embedded text font.
const FONT_BYTES: &[u8] = include_bytes!("assets/DejaVuSans.ttf");
/// The family name the font is registered under (plotters' default family).
const FONT: &str = "sans-serif";

/// Viridis at nine evenly spaced stops, dark (0) to bright (1).
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [72, 40, 120],
    [62, 73, 137],
    [49, 104, 142],
    [38, 130, 142],
    [31, 158, 137],
    [53, 183, 121],
    [110, 206, 88],
    [253, 231, 37],
];

/// Curve and bar colours (Okabe–Ito, as in [`crate::report::svg`]), cycled.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0x00, 0x72, 0xb2),
    RGBColor(0xd5, 0x5e, 0x00),
    RGBColor(0x00, 0x9e, 0x73),
    RGBColor(0xcc, 0x79, 0xa7),
    RGBColor(0xe6, 0x9f, 0x00),
    RGBColor(0x56, 0xb4, 0xe9),
];

/// Size of a single heat map picture, pixels.
const HEATMAP_SIZE: (u32, u32) = (640, 560);
/// Size of one panel of a heat map grid, pixels.
const PANEL_SIZE: (u32, u32) = (460, 400);
/// Largest side of any picture, pixels.
const MAX_SIDE: u32 = 16_384;
/// Outer padding of a panel, pixels.
const PAD: i32 = 10;
/// Height of a panel's title band, pixels.
const TITLE_BAND: i32 = 34;
/// Width of the area left of a plot for y tick labels and the axis name, pixels.
const Y_LABELS: i32 = 62;
/// Height of the area below a plot for x tick labels and the axis name, pixels.
const X_LABELS: i32 = 42;
/// Width of the colour bar band right of a heat map, pixels.
const BAR_BAND: i32 = 96;
/// Gap between a heat map and its colour bar, pixels.
const BAR_GAP: i32 = 14;
/// Width of the colour bar itself, pixels.
const BAR_WIDTH: i32 = 16;
/// Height of one legend row under the colour bar, pixels.
const LEGEND_ROW: i32 = 22;

/// One heat map panel: values on a `grid` x `grid` lattice spanning `region` corner to
/// corner.
#[derive(Clone, Debug)]
pub struct Heatmap<'a> {
    /// Title above the panel, e.g. "circle — position".
    pub title: String,
    /// `[x0, y0, x1, y1]`: the lattice's first and last points, body coordinates.
    pub region: [f64; 4],
    /// Lattice points per side (at least 1).
    pub grid: usize,
    /// `grid * grid` values, index `iy * grid + ix`; `NaN` = undefined, `+inf` = no value.
    pub values: &'a [f64],
    /// Points to mark (best points and the like).
    pub markers: Vec<Marker>,
    /// Axis titles `[x, y]` of a map over other coordinates than the body's, drawn square;
    /// `None` for body coordinates `x`, `y` at equal scale.
    pub axes: Option<[&'a str; 2]>,
}

/// A marked point of a heat map: a white disc with a black rim and centre dot, its label
/// beside it on a white box.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Where, in the map's coordinates.
    pub at: [f64; 2],
    /// Text beside the symbol (may be empty).
    pub label: String,
}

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

/// Writes one heat map panel with its colour bar to `path` as a PNG, 640 pixels wide and
/// as tall as the map's aspect needs (at most 560).
///
/// Refused with [`Error::InvalidOption`] when `values` does not hold `grid * grid` values or
/// the region is not finite; [`Error::Io`] when the file cannot be written.
pub fn heatmap_png(path: &Path, map: &Heatmap) -> Result<()> {
    let cells = Cells::of(map)?;
    let size = (HEATMAP_SIZE.0, panel_height(map, &cells, HEATMAP_SIZE));
    write_png(path, size, |root| {
        draw_panel(root, map, &cells, HEATMAP_SIZE)
    })
}

/// Writes several heat map panels, `columns` per row in the given order, to `path` as a
/// PNG. Each panel has its own colour bar and its own log range, so panels whose values
/// differ by decades stay readable; compare colours only within a panel. Panels are 460
/// pixels wide and all as tall as the tallest needs. Refused as [`heatmap_png`] is, and
/// for no panels or no columns.
pub fn heatmap_grid_png(path: &Path, panels: &[Heatmap], columns: usize) -> Result<()> {
    if panels.is_empty() {
        return Err(Error::InvalidOption(
            "a heat map grid needs at least one panel".into(),
        ));
    }
    if columns == 0 {
        return Err(Error::InvalidOption(
            "a heat map grid needs at least one column".into(),
        ));
    }
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let cells = panels.iter().map(Cells::of).collect::<Result<Vec<_>>>()?;
    let height = panels
        .iter()
        .zip(&cells)
        .map(|(map, cells)| panel_height(map, cells, PANEL_SIZE))
        .max()
        .unwrap_or(PANEL_SIZE.1);
    let size = (
        side(columns, PANEL_SIZE.0, "columns")?,
        side(rows, height, "rows")?,
    );
    write_png(path, size, |root| {
        let areas = root.split_evenly((rows, columns));
        for ((area, map), cells) in areas.iter().zip(panels).zip(&cells) {
            draw_panel(area, map, cells, PANEL_SIZE)?;
        }
        Ok(())
    })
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
    let finite = |p: &&Point| p.x.abs() <= HUGE && p.y.abs() <= HUGE;
    let all: Vec<(f64, f64)> = panels
        .iter()
        .flat_map(|panel| panel.strokes.iter().flat_map(|s| s.points.iter()))
        .filter(finite)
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
            let mut chart = xy_chart(&body, MARGIN, xr, yr)?;
            for stroke in &panel.strokes {
                let colour = rgb(stroke.colour);
                chart
                    .draw_series(LineSeries::new(
                        stroke.points.iter().filter(finite).map(|p| (p.x, p.y)),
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
                draw_legend(&mut chart)?;
            }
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
    let finite = |p: &&Point| p.x.abs() <= HUGE && p.y.abs() <= HUGE;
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
                    .filter(finite)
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
            let mut chart = ChartBuilder::on(&body)
                .margin(MARGIN)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS)
                .build_cartesian_2d(xr[0]..xr[1], yr[0]..yr[1])
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(225, 225, 225))
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .x_desc(*xname)
                .y_desc(*yname)
                .draw()
                .map_err(plot_err)?;
            for stroke in &panel.strokes {
                let colour = rgb(stroke.colour);
                chart
                    .draw_series(LineSeries::new(
                        stroke.points.iter().filter(finite).map(|p| (p.x, p.y)),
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
                draw_legend(&mut chart)?;
            }
        }
        Ok(())
    })
}

/// The drawing area type all pictures are drawn on.
type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// A plotting or encoding failure as the crate's error.
fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::Plot(e.to_string())
}

/// `count` tiles of `tile` pixels, refused past [`MAX_SIDE`].
fn side(count: usize, tile: u32, what: &str) -> Result<u32> {
    u32::try_from(count.max(1))
        .ok()
        .and_then(|c| c.checked_mul(tile))
        .filter(|&s| s <= MAX_SIDE)
        .ok_or_else(|| Error::InvalidOption(format!("too many {what} ({count}) for one picture")))
}

/// Registers the embedded font once.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err(Error::Plot("the embedded font could not be loaded".into()))
    }
}

/// Draws a white `size` picture with `draw` and writes it to `path` as an RGB PNG.
fn write_png(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl for<'b> FnOnce(&Area<'b>) -> Result<()>,
) -> Result<()> {
    ensure_font()?;
    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        draw(&root)?;
        root.present().map_err(plot_err)?;
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(plot_err)?;
    writer.write_image_data(&pixels).map_err(plot_err)?;
    writer.finish().map_err(plot_err)
}

/// The colormap at `t` in `[0, 1]` (clamped; non-finite counts as 0).
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |k: usize| (a[k] as f64 + f * (b[k] as f64 - a[k] as f64)).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// An `[r, g, b]` constant as a plotters colour.
fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The log10 colour range of one map.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LogScale {
    /// log10 of the value at the darkest colour.
    lo: f64,
    /// log10 of the value at the brightest colour.
    hi: f64,
    /// Whether any finite positive value was present.
    any: bool,
}

impl LogScale {
    /// The range of the finite positive `values`, floored and at least a decade wide.
    fn of(values: &[f64]) -> Self {
        let (mut min, mut max) = (f64::INFINITY, 0.0f64);
        for &v in values.iter().filter(|v| v.is_finite() && **v > 0.0) {
            min = min.min(v);
            max = max.max(v);
        }
        if max <= 0.0 {
            return Self {
                lo: -1.0,
                hi: 0.0,
                any: false,
            };
        }
        let (mut lo, mut hi) = (min.max(max * VALUE_FLOOR).log10(), max.log10());
        if hi - lo < 1.0 {
            let mid = 0.5 * (lo + hi);
            (lo, hi) = (mid - 0.5, mid + 0.5);
        }
        Self { lo, hi, any: true }
    }

    /// Where a finite value falls on the colour range, 0 to 1.
    fn fraction(&self, v: f64) -> f64 {
        if v > 0.0 {
            ((v.log10() - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// The colour of a cell value.
    fn colour(&self, v: f64) -> RGBColor {
        if v.is_finite() {
            viridis(self.fraction(v))
        } else if v == f64::INFINITY {
            rgb(NO_VALUE_COLOUR)
        } else {
            rgb(UNDEFINED_COLOUR)
        }
    }

    /// Labelled ticks (log10 values): whole decades when two or more fit, else 1-2-5 steps.
    fn ticks(&self) -> Vec<f64> {
        let decades: Vec<f64> = (self.lo.ceil() as i64..=self.hi.floor() as i64)
            .map(|d| d as f64)
            .collect();
        if decades.len() >= 2 {
            return decades;
        }
        self.steps(&[1.0, 2.0, 5.0])
    }

    /// Unlabelled minor ticks at 2 and 5 times each decade, when decades are labelled.
    fn minor_ticks(&self) -> Vec<f64> {
        if self.ticks().iter().all(|t| t.fract() == 0.0) {
            self.steps(&[2.0, 5.0])
        } else {
            Vec::new()
        }
    }

    /// `log10(m * 10^d)` for each mantissa `m` and decade `d` inside the range.
    fn steps(&self, mantissas: &[f64]) -> Vec<f64> {
        let mut out = Vec::new();
        for d in (self.lo.floor() as i64)..=(self.hi.ceil() as i64) {
            for m in mantissas {
                let t = d as f64 + m.log10();
                if t >= self.lo - 1e-9 && t <= self.hi + 1e-9 {
                    out.push(t);
                }
            }
        }
        out
    }
}

/// A tick label for the value `10^t` where `t` is a log10 tick (`m * 10^d`, `m` in 1, 2, 5):
/// `2e-5` style, plain `m` for the decade of 1.
fn tick_label(t: f64) -> String {
    let d = t.floor();
    let (m, d) = match (10f64.powf(t - d)).round() as i64 {
        10 => (1, d as i64 + 1),
        m => (m, d as i64),
    };
    if d == 0 {
        format!("{m}")
    } else {
        format!("{m}e{d}")
    }
}

/// A map's lattice, checked: cell centres, cell size and the drawn extent.
#[derive(Clone, Debug, PartialEq)]
struct Cells {
    /// Lattice step along x and y (signed, as the region runs).
    step: [f64; 2],
    /// Drawn cell width and height (positive).
    size: [f64; 2],
    /// The drawn extent: `[xmin, ymin, xmax, ymax]`.
    extent: [f64; 4],
    /// The colour range.
    scale: LogScale,
}

impl Cells {
    /// Checks `map` and lays out its cells.
    fn of(map: &Heatmap) -> Result<Self> {
        let bad = |why: String| Error::InvalidOption(format!("heat map \"{}\": {why}", map.title));
        if map.grid == 0 {
            return Err(bad("the grid needs at least one point per side".into()));
        }
        if map.grid.checked_mul(map.grid) != Some(map.values.len()) {
            return Err(bad(format!(
                "{} values for a {} x {} grid",
                map.values.len(),
                map.grid,
                map.grid
            )));
        }
        let [x0, y0, x1, y1] = map.region;
        let (mut wx, mut wy) = ((x1 - x0).abs(), (y1 - y0).abs());
        if !map.region.iter().all(|v| v.is_finite()) || !(wx + wy).is_finite() {
            return Err(bad(format!("region {:?} is not finite", map.region)));
        }
        if wx == 0.0 && wy == 0.0 {
            (wx, wy) = (1.0, 1.0);
        } else if wx == 0.0 {
            wx = wy;
        } else if wy == 0.0 {
            wy = wx;
        }
        let intervals = (map.grid - 1).max(1) as f64;
        let size = [wx / intervals, wy / intervals];
        let steps = (map.grid - 1).max(1) as f64;
        let step = [(x1 - x0) / steps, (y1 - y0) / steps];
        let extent = [
            x0.min(x1) - size[0] / 2.0,
            y0.min(y1) - size[1] / 2.0,
            x0.max(x1) + size[0] / 2.0,
            y0.max(y1) + size[1] / 2.0,
        ];
        let (ex, ey) = (extent[2] - extent[0], extent[3] - extent[1]);
        if !(ex.is_finite() && ey.is_finite() && ex > 0.0 && ey > 0.0) {
            return Err(bad(format!("region {:?} cannot be drawn", map.region)));
        }
        Ok(Self {
            step,
            size,
            extent,
            scale: LogScale::of(map.values),
        })
    }

    /// The centre of cell `(ix, iy)`.
    fn centre(&self, region: &[f64; 4], ix: usize, iy: usize) -> (f64, f64) {
        (
            region[0] + ix as f64 * self.step[0],
            region[1] + iy as f64 * self.step[1],
        )
    }
}

/// A pixel rectangle, `x1` and `y1` exclusive.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PixelRect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

/// Where a heat map panel puts its plot and colour bar, in panel pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PanelLayout {
    /// The heat map's plotting area (equal scale on both axes).
    plot: PixelRect,
    /// The colour bar.
    bar: PixelRect,
}

/// Lays out a `width` x `height` panel for a map of `extent`, with `legend_rows` swatches
/// under the colour bar: the plot keeps equal scale, centred across and at the top.
fn panel_layout(width: u32, height: u32, extent: &[f64; 4], legend_rows: usize) -> PanelLayout {
    let (w, h) = (width as i32, height as i32);
    let (ax0, ay0) = (PAD + Y_LABELS, TITLE_BAND);
    let aw = (w - PAD - BAR_BAND - ax0).max(1);
    let ah = (h - PAD - X_LABELS - ay0).max(1);
    let (ex, ey) = (extent[2] - extent[0], extent[3] - extent[1]);
    let s = (aw as f64 / ex).min(ah as f64 / ey);
    let fw = ((ex * s).round() as i32).clamp(1, aw);
    let fh = ((ey * s).round() as i32).clamp(1, ah);
    let plot = PixelRect {
        x0: ax0 + (aw - fw) / 2,
        y0: ay0,
        x1: ax0 + (aw - fw) / 2 + fw,
        y1: ay0 + fh,
    };
    let legend = LEGEND_ROW * legend_rows as i32;
    let bar = PixelRect {
        x0: plot.x1 + BAR_GAP,
        y0: plot.y0,
        x1: plot.x1 + BAR_GAP + BAR_WIDTH,
        y1: (plot.y1 - legend).max(plot.y0 + 1),
    };
    PanelLayout { plot, bar }
}

/// The legend entries a map needs: undefined and/or no-value cells.
fn legend_entries(values: &[f64]) -> Vec<(RGBColor, &'static str)> {
    let mut out = Vec::new();
    if values.iter().any(|v| v.is_nan() || *v == f64::NEG_INFINITY) {
        out.push((rgb(UNDEFINED_COLOUR), "undefined"));
    }
    if values.contains(&f64::INFINITY) {
        out.push((rgb(NO_VALUE_COLOUR), "no value"));
    }
    out
}

/// The height a panel laid out in `basis` needs (at most `basis`'s): the rows below a
/// wide map's plot are left out.
fn panel_height(map: &Heatmap, cells: &Cells, basis: (u32, u32)) -> u32 {
    let rows = legend_entries(map.values).len() as i32;
    let l = panel_layout(basis.0, basis.1, &layout_extent(map, cells), rows as usize);
    let need = (l.plot.y1 + X_LABELS + PAD).max(l.bar.y1 + 8 + LEGEND_ROW * rows + PAD);
    (need.max(1) as u32).min(basis.1)
}

/// The extent a panel is laid out for: the map's own at equal scale, a square for
/// labelled axes.
fn layout_extent(map: &Heatmap, cells: &Cells) -> [f64; 4] {
    if map.axes.is_some() {
        [0.0, 0.0, 1.0, 1.0]
    } else {
        cells.extent
    }
}

/// Draws one heat map panel (title, cells, axes, markers, colour bar) on `area`, laid out
/// as in a panel of size `basis`.
fn draw_panel(area: &Area, map: &Heatmap, cells: &Cells, basis: (u32, u32)) -> Result<()> {
    let w = area.dim_in_pixel().0;
    let legend = legend_entries(map.values);
    let layout = panel_layout(basis.0, basis.1, &layout_extent(map, cells), legend.len());
    let plot = layout.plot;
    let title = (FONT, 17)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    area.draw_text(&map.title, &title, (w as i32 / 2, 9))
        .map_err(plot_err)?;

    let chart_area = area.clone().shrink(
        (plot.x0 - Y_LABELS, plot.y0),
        (plot.x1 - plot.x0 + Y_LABELS, plot.y1 - plot.y0 + X_LABELS),
    );
    let [ex0, ey0, ex1, ey1] = cells.extent;
    let mut chart = ChartBuilder::on(&chart_area)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(ex0..ex1, ey0..ey1)
        .map_err(plot_err)?;
    let g = map.grid;
    let [sx, sy] = cells.size;
    chart
        .draw_series((0..g * g).map(|i| {
            let (cx, cy) = cells.centre(&map.region, i % g, i / g);
            Rectangle::new(
                [
                    (cx - sx / 2.0, cy - sy / 2.0),
                    (cx + sx / 2.0, cy + sy / 2.0),
                ],
                cells.scale.colour(map.values[i]).filled(),
            )
        }))
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(6)
        .y_labels(6)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .x_desc(map.axes.map_or("x", |a| a[0]))
        .y_desc(map.axes.map_or("y", |a| a[1]))
        .draw()
        .map_err(plot_err)?;

    let inside = |m: &&Marker| {
        let [x, y] = m.at;
        x >= ex0 && x <= ex1 && y >= ey0 && y <= ey1
    };
    chart
        .draw_series(map.markers.iter().filter(inside).map(|m| {
            EmptyElement::at((m.at[0], m.at[1]))
                + Circle::new((0, 0), 7, WHITE.filled())
                + Circle::new((0, 0), 7, BLACK.stroke_width(1))
                + Circle::new((0, 0), 2, BLACK.filled())
        }))
        .map_err(plot_err)?;
    let label_style = (FONT, 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for m in map
        .markers
        .iter()
        .filter(inside)
        .filter(|m| !m.label.is_empty())
    {
        let (tw, th) = area
            .estimate_text_size(&m.label, &label_style)
            .map_err(plot_err)?;
        let (tw, th) = (tw as i32, th as i32);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((m.at[0], m.at[1]))
                    + Rectangle::new(
                        [(9, -th / 2 - 3), (15 + tw, th / 2 + 3)],
                        WHITE.mix(0.85).filled(),
                    )
                    + Text::new(m.label.clone(), (12, 0), label_style.clone()),
            ))
            .map_err(plot_err)?;
    }
    draw_colour_bar(area, &layout.bar, &cells.scale, &legend)
}

/// Draws a colour bar with tick labels in `bar` and the legend swatches under it.
fn draw_colour_bar(
    area: &Area,
    bar: &PixelRect,
    scale: &LogScale,
    legend: &[(RGBColor, &str)],
) -> Result<()> {
    let span = (bar.y1 - bar.y0).max(1);
    for y in bar.y0..bar.y1 {
        let t = (bar.y1 - 1 - y) as f64 / (span - 1).max(1) as f64;
        area.draw(&Rectangle::new(
            [(bar.x0, y), (bar.x1, y + 1)],
            viridis(t).filled(),
        ))
        .map_err(plot_err)?;
    }
    area.draw(&Rectangle::new(
        [(bar.x0 - 1, bar.y0 - 1), (bar.x1, bar.y1)],
        BLACK,
    ))
    .map_err(plot_err)?;
    let at = |t: f64| {
        bar.y1 - 1 - ((t - scale.lo) / (scale.hi - scale.lo) * (span - 1) as f64).round() as i32
    };
    let text = (FONT, 12)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    if scale.any {
        for t in scale.minor_ticks() {
            let y = at(t);
            area.draw(&PathElement::new(vec![(bar.x1, y), (bar.x1 + 3, y)], BLACK))
                .map_err(plot_err)?;
        }
        for t in scale.ticks() {
            let y = at(t);
            area.draw(&PathElement::new(vec![(bar.x1, y), (bar.x1 + 6, y)], BLACK))
                .map_err(plot_err)?;
            area.draw_text(&tick_label(t), &text, (bar.x1 + 9, y))
                .map_err(plot_err)?;
        }
    } else {
        area.draw_text("no values", &text, (bar.x1 + 6, (bar.y0 + bar.y1) / 2))
            .map_err(plot_err)?;
    }
    for (i, (colour, name)) in legend.iter().enumerate() {
        let y = bar.y1 + 8 + LEGEND_ROW * i as i32;
        area.draw(&Rectangle::new(
            [(bar.x0, y), (bar.x1 - 1, y + 13)],
            colour.filled(),
        ))
        .map_err(plot_err)?;
        area.draw(&Rectangle::new(
            [(bar.x0 - 1, y - 1), (bar.x1, y + 14)],
            BLACK,
        ))
        .map_err(plot_err)?;
        area.draw_text(name, &text, (bar.x1 + 6, y + 6))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// Largest coordinate or amplitude drawn; beyond it a value is left out or clamped.
const HUGE: f64 = 1e300;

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

/// Axis ranges around `points` with equal scale on a `pw` x `ph` pixel plot and a margin.
fn equal_ranges(points: &[(f64, f64)], pw: f64, ph: f64) -> ([f64; 2], [f64; 2]) {
    let (mut x0, mut y0) = (f64::INFINITY, f64::INFINITY);
    let (mut x1, mut y1) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &(x, y) in points {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if !(x1 - x0 + y1 - y0).is_finite() {
        return ([-1.0, 1.0], [-1.0, 1.0]);
    }
    let reach = (x1 - x0).max(y1 - y0);
    let reach = if reach > 0.0 {
        reach * 1.08
    } else {
        x0.abs().max(y0.abs()).max(1.0) * 0.2
    };
    let per_pixel = (reach / pw.max(1.0)).max(reach / ph.max(1.0));
    let (hx, hy) = (0.5 * per_pixel * pw.max(1.0), 0.5 * per_pixel * ph.max(1.0));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ([cx - hx, cx + hx], [cy - hy, cy + hy])
}

/// An x-y chart over `xr` x `yr` on `area` with its light mesh and axis titles.
fn xy_chart<'a, 'b>(
    area: &'a Area<'b>,
    margin: i32,
    xr: [f64; 2],
    yr: [f64; 2],
) -> Result<XyChart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .margin(margin)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(xr[0]..xr[1], yr[0]..yr[1])
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .x_desc("x")
        .y_desc("y")
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// The x-y chart type of [`xy_chart`].
type XyChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the labelled series' legend in the upper right corner.
fn draw_legend<'a, 'b: 'a>(chart: &mut XyChart<'a, 'b>) -> Result<()> {
    chart
        .configure_series_labels()
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(plot_err)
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
    let mut chart = xy_chart(area, MARGIN, xr, yr)?;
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
    use super::*;

    /// Decodes an RGB PNG: width, height and pixels.
    fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
        let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
        let mut reader = png::Decoder::new(file).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    /// The pixel at `(x, y)` of a decoded picture `width` wide.
    fn pixel(img: &(u32, u32, Vec<u8>), x: i32, y: i32) -> [u8; 3] {
        let i = (y as usize * img.0 as usize + x as usize) * 3;
        [img.2[i], img.2[i + 1], img.2[i + 2]]
    }

    fn colour(c: RGBColor) -> [u8; 3] {
        [c.0, c.1, c.2]
    }

    /// The pixel centre of cell `(ix, iy)` of `map` drawn in a `size` panel at `origin`.
    fn cell_pixel(
        map: &Heatmap,
        size: (u32, u32),
        origin: (i32, i32),
        ix: usize,
        iy: usize,
    ) -> (i32, i32) {
        let cells = Cells::of(map).unwrap();
        let layout = panel_layout(
            size.0,
            size.1,
            &layout_extent(map, &cells),
            legend_entries(map.values).len(),
        );
        let (cx, cy) = cells.centre(&map.region, ix, iy);
        let [ex0, ey0, ex1, ey1] = cells.extent;
        let p = layout.plot;
        let px = p.x0 as f64 + (cx - ex0) / (ex1 - ex0) * (p.x1 - p.x0) as f64;
        let py = p.y1 as f64 - (cy - ey0) / (ey1 - ey0) * (p.y1 - p.y0) as f64;
        (origin.0 + px.round() as i32, origin.1 + py.round() as i32)
    }

    /// A 4 x 4 map: low at (0, 0), high at (3, 3), NaN at (1, 2), +inf at (2, 1).
    fn sample_values() -> Vec<f64> {
        let mut v = vec![1e-3; 16];
        v[0] = 1e-5;
        v[15] = 1e-1;
        v[2 * 4 + 1] = f64::NAN;
        v[4 + 2] = f64::INFINITY;
        v
    }

    fn sample_map(values: &[f64]) -> Heatmap<'_> {
        Heatmap {
            axes: None,
            title: "circle — position".into(),
            region: [-1.0, 0.0, 2.0, 3.0],
            grid: 4,
            values,
            markers: vec![Marker {
                at: [-1.0, 3.0],
                label: "best".into(),
            }],
        }
    }

    #[test]
    fn heatmap_cells_take_their_colours() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("map.png");
        let values = sample_values();
        let map = sample_map(&values);
        heatmap_png(&file, &map).unwrap();
        let img = decode(&file);
        let height = panel_height(&map, &Cells::of(&map).unwrap(), HEATMAP_SIZE);
        assert!(
            height > HEATMAP_SIZE.1 - 20,
            "a square map nearly fills the picture"
        );
        assert_eq!((img.0, img.1), (HEATMAP_SIZE.0, height));
        let at = |ix, iy| {
            let (x, y) = cell_pixel(&map, HEATMAP_SIZE, (0, 0), ix, iy);
            pixel(&img, x, y)
        };
        let (low, high) = (at(0, 0), at(3, 3));
        assert_ne!(low, high);
        assert_eq!(
            low,
            colour(viridis(0.0)),
            "lowest value is the darkest colour"
        );
        assert_eq!(
            high,
            colour(viridis(1.0)),
            "highest value is the brightest colour"
        );
        assert_eq!(at(1, 2), UNDEFINED_COLOUR);
        assert_eq!(at(2, 1), NO_VALUE_COLOUR);
        let mid = at(1, 1);
        assert_ne!(mid, low);
        assert_ne!(mid, high);
        // The marker at cell (0, 3) hides the cell colour under its centre dot and disc.
        assert_eq!(at(0, 3), [0, 0, 0]);
        let (x, y) = cell_pixel(&map, HEATMAP_SIZE, (0, 0), 0, 3);
        assert_eq!(pixel(&img, x + 4, y), [255, 255, 255]);
    }

    #[test]
    fn colour_bar_runs_dark_to_bright() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("bar.png");
        let values = sample_values();
        let map = sample_map(&values);
        heatmap_png(&file, &map).unwrap();
        let img = decode(&file);
        let cells = Cells::of(&map).unwrap();
        let bar = panel_layout(HEATMAP_SIZE.0, HEATMAP_SIZE.1, &cells.extent, 2).bar;
        let x = (bar.x0 + bar.x1) / 2;
        assert_eq!(pixel(&img, x, bar.y1 - 1), colour(viridis(0.0)));
        assert_eq!(pixel(&img, x, bar.y0), colour(viridis(1.0)));
        // Both legend swatches are drawn below the bar.
        assert_eq!(pixel(&img, x, bar.y1 + 14), UNDEFINED_COLOUR);
        assert_eq!(pixel(&img, x, bar.y1 + 14 + LEGEND_ROW), NO_VALUE_COLOUR);
    }

    #[test]
    fn all_nan_map_is_grey() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("nan.png");
        let values = [f64::NAN; 4];
        let map = Heatmap {
            axes: None,
            title: String::new(),
            region: [0.0, 0.0, 1.0, 1.0],
            grid: 2,
            values: &values,
            markers: Vec::new(),
        };
        heatmap_png(&file, &map).unwrap();
        let img = decode(&file);
        for (ix, iy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (x, y) = cell_pixel(&map, HEATMAP_SIZE, (0, 0), ix, iy);
            assert_eq!(pixel(&img, x, y), UNDEFINED_COLOUR);
        }
    }

    #[test]
    fn odd_maps_still_draw() {
        let dir = tempfile::tempdir().unwrap();
        let cases: [(&[f64], usize, [f64; 4]); 5] = [
            (&[0.5], 1, [0.0, 0.0, 0.0, 0.0]),
            (&[2.0; 9], 3, [0.0, 0.0, 4.0, 0.0]),
            (&[0.0, -1.0, 0.0, 0.0], 2, [1.0, 1.0, 0.0, 0.0]),
            (&[f64::INFINITY; 4], 2, [0.0, 0.0, 1e-9, 1e3]),
            (
                &[1e-300, 1e300, f64::NEG_INFINITY, 1.0],
                2,
                [-5.0, -5.0, 5.0, 5.0],
            ),
        ];
        for (i, (values, grid, region)) in cases.into_iter().enumerate() {
            let map = Heatmap {
                axes: None,
                title: format!("case {i}"),
                region,
                grid,
                values,
                markers: vec![Marker {
                    at: [1e9, 0.0],
                    label: "far".into(),
                }],
            };
            let file = dir.path().join(format!("odd{i}.png"));
            heatmap_png(&file, &map).unwrap();
            assert_eq!(decode(&file).0, HEATMAP_SIZE.0);
        }
        let single = Heatmap {
            axes: None,
            title: "one".into(),
            region: [0.0, 0.0, 0.0, 0.0],
            grid: 1,
            values: &[0.5],
            markers: Vec::new(),
        };
        let file = dir.path().join("one.png");
        heatmap_png(&file, &single).unwrap();
        let (x, y) = cell_pixel(&single, HEATMAP_SIZE, (0, 0), 0, 0);
        assert_eq!(pixel(&decode(&file), x, y), colour(viridis(0.5)));
    }

    #[test]
    fn bad_maps_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("bad.png");
        let values = [1.0; 4];
        let mut map = sample_map(&values);
        assert!(matches!(
            heatmap_png(&file, &map),
            Err(Error::InvalidOption(_))
        ));
        map.grid = 2;
        map.region[2] = f64::NAN;
        assert!(matches!(
            heatmap_png(&file, &map),
            Err(Error::InvalidOption(_))
        ));
        map.region[2] = 1.0;
        map.grid = 0;
        assert!(matches!(
            heatmap_png(&file, &map),
            Err(Error::InvalidOption(_))
        ));
        assert!(matches!(
            heatmap_grid_png(&file, &[], 2),
            Err(Error::InvalidOption(_))
        ));
        map.grid = 2;
        assert!(matches!(
            heatmap_grid_png(&file, std::slice::from_ref(&map), 0),
            Err(Error::InvalidOption(_))
        ));
        assert!(!file.exists());
        let missing = dir.path().join("no such dir").join("x.png");
        assert!(matches!(heatmap_png(&missing, &map), Err(Error::Io(_))));
    }

    #[test]
    fn grid_panels_each_have_their_own_scale() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("grid.png");
        let values = sample_values();
        let scaled: Vec<f64> = values.iter().map(|v| v * 1e4).collect();
        let nan = [f64::NAN; 16];
        let panels = [sample_map(&values), sample_map(&scaled), sample_map(&nan)];
        heatmap_grid_png(&file, &panels, 2).unwrap();
        let img = decode(&file);
        let h = panel_height(&panels[0], &Cells::of(&panels[0]).unwrap(), PANEL_SIZE);
        assert_eq!((img.0, img.1), (2 * PANEL_SIZE.0, 2 * h));
        let (w, h) = (PANEL_SIZE.0 as i32, h as i32);
        let origins = [(0, 0), (w, 0), (0, h)];
        for (map, origin) in panels[..2].iter().zip(origins) {
            let at = |ix, iy| {
                let (x, y) = cell_pixel(map, PANEL_SIZE, origin, ix, iy);
                pixel(&img, x, y)
            };
            assert_eq!(at(0, 0), colour(viridis(0.0)));
            assert_eq!(at(3, 3), colour(viridis(1.0)));
            assert_eq!(at(1, 2), UNDEFINED_COLOUR);
        }
        let (x, y) = cell_pixel(&panels[2], PANEL_SIZE, origins[2], 2, 2);
        assert_eq!(pixel(&img, x, y), UNDEFINED_COLOUR);
        // The empty fourth slot stays white.
        let (x, y) = cell_pixel(&panels[0], PANEL_SIZE, (origins[1].0, origins[2].1), 2, 2);
        assert_eq!(pixel(&img, x, y), [255, 255, 255]);
    }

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

    #[test]
    fn wide_maps_get_shorter_pictures() {
        let dir = tempfile::tempdir().unwrap();
        let values: Vec<f64> = (0..25).map(|i| 1e-4 * (1.0 + i as f64)).collect();
        let map = Heatmap {
            axes: None,
            title: "wide".into(),
            region: [0.0, 0.0, 4.0, 1.0],
            grid: 5,
            values: &values,
            markers: Vec::new(),
        };
        let file = dir.path().join("wide.png");
        heatmap_png(&file, &map).unwrap();
        let img = decode(&file);
        assert_eq!(img.0, HEATMAP_SIZE.0);
        assert!(img.1 < HEATMAP_SIZE.1 / 2, "height {}", img.1);
        let (x, y) = cell_pixel(&map, HEATMAP_SIZE, (0, 0), 4, 4);
        assert_eq!(pixel(&img, x, y), colour(viridis(1.0)));
        let grid = dir.path().join("wide-grid.png");
        heatmap_grid_png(&grid, &[map.clone(), map.clone(), map.clone()], 2).unwrap();
        let img = decode(&grid);
        let h = panel_height(&map, &Cells::of(&map).unwrap(), PANEL_SIZE);
        assert!(h < PANEL_SIZE.1);
        assert_eq!((img.0, img.1), (2 * PANEL_SIZE.0, 2 * h));
        let (x, y) = cell_pixel(&map, PANEL_SIZE, (0, h as i32), 0, 0);
        assert_eq!(pixel(&img, x, y), colour(viridis(0.0)));
    }

    #[test]
    fn extreme_values_still_draw() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("extreme.png");
        let far = [
            Point::new(1.7e308, -1.7e308),
            Point::new(-1e307, 1e307),
            Point::new(0.0, 0.0),
            Point::new(f64::INFINITY, 0.0),
        ];
        let same = [Point::new(1e-300, 1e-300); 3];
        let traces = [
            Trace {
                label: "far".into(),
                points: &far,
                closed: true,
            },
            Trace {
                label: "same".into(),
                points: &same,
                closed: true,
            },
        ];
        let spectra = [("wild".to_string(), vec![f64::MAX, -f64::MAX, f64::NAN, 1.0])];
        traces_png(&file, "extreme", &traces, &spectra).unwrap();
        assert_eq!(decode(&file).1, 700);
        let values = [1.0; 4];
        let tiny = Heatmap {
            axes: None,
            title: "tiny".into(),
            region: [0.0, 0.0, 5e-324, 5e-324],
            grid: 2,
            values: &values,
            markers: Vec::new(),
        };
        // Drawn or refused, but never a panic.
        let drawn = heatmap_png(&file, &tiny);
        assert!(drawn.is_ok() || matches!(drawn, Err(Error::InvalidOption(_))));
        let huge = Heatmap {
            axes: None,
            region: [-f64::MAX, 0.0, f64::MAX, 1.0],
            ..tiny
        };
        assert!(matches!(
            heatmap_png(&file, &huge),
            Err(Error::InvalidOption(_))
        ));
    }

    #[test]
    fn log_scale_floors_and_ticks() {
        let s = LogScale::of(&[1e-12, 1e-3, 1.0, f64::NAN, f64::INFINITY, -2.0]);
        assert!(s.any);
        assert!((s.lo + 6.0).abs() < 1e-12 && s.hi.abs() < 1e-12);
        assert_eq!(s.fraction(1e-12), 0.0);
        assert!((s.fraction(1e-3) - 0.5).abs() < 1e-12);
        assert_eq!(s.fraction(-1.0), 0.0);
        let labels: Vec<String> = s.ticks().into_iter().map(tick_label).collect();
        assert_eq!(
            labels,
            ["1e-6", "1e-5", "1e-4", "1e-3", "1e-2", "1e-1", "1"]
        );
        assert_eq!(s.minor_ticks().len(), 12);
        let narrow = LogScale::of(&[0.02, 0.03]);
        assert!((narrow.hi - narrow.lo - 1.0).abs() < 1e-12);
        let labels: Vec<String> = narrow.ticks().into_iter().map(tick_label).collect();
        assert_eq!(labels, ["1e-2", "2e-2", "5e-2"]);
        assert!(!LogScale::of(&[f64::NAN, 0.0]).any);
        assert_eq!(tick_label(5.0), "1e5");
        assert_eq!(tick_label(2.0 + 2f64.log10()), "2e2");
        assert_eq!(tick_label(5f64.log10()), "5");
        assert_eq!(tick_label(-1e-12), "1");
        assert_eq!(tick_label(-4.0 + 5f64.log10()), "5e-4");
    }

    #[test]
    fn colormap_is_ordered_dark_to_bright() {
        let lum = |c: RGBColor| 0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64;
        let l: Vec<f64> = (0..=20).map(|i| lum(viridis(i as f64 / 20.0))).collect();
        assert!(l.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(colour(viridis(f64::NAN)), colour(viridis(0.0)));
        assert_ne!(colour(viridis(0.5)), UNDEFINED_COLOUR);
    }
}
