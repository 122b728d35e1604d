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
//!
//! The pictures: heat maps ([`heatmap_png`], [`heatmap_grid_png`]), traced curves beside
//! their spectra ([`traces_png`]) and panels of line drawings ([`drawings_png`],
//! [`projections_png`]).

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::library::output::{write_output, OutputKind};

/// Values below this fraction of a map's largest value take the lowest colour.
pub const VALUE_FLOOR: f64 = 1e-6;
/// Colour of undefined cells (`NaN`, `-inf`): a neutral grey, not in the colormap.
pub const UNDEFINED_COLOUR: [u8; 3] = [150, 150, 150];
/// Colour of cells without a value (`+inf`): a pale red, not in the colormap.
pub const NO_VALUE_COLOUR: [u8; 3] = [244, 176, 176];

/// The embedded text font.
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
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

mod drawings;
mod heatmap;
mod traces;

pub use drawings::{drawings_png, projections_png, sized_drawings_png, DrawingPanel, Stroke};
pub use heatmap::{heatmap_grid_png, heatmap_png, Heatmap, Marker};
pub use traces::{traces_png, Trace};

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

/// Draws a white `size` picture with `draw` and writes it to `path` as an RGB PNG (as
/// every output: `path` new or a regular file, see [`write_output`]).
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
    let mut encoded = Vec::new();
    let mut encoder = png::Encoder::new(&mut encoded, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(plot_err)?;
    writer.write_image_data(&pixels).map_err(plot_err)?;
    writer.finish().map_err(plot_err)?;
    write_output(path, OutputKind::Drawing, &encoded)
}

/// An `[r, g, b]` constant as a plotters colour.
fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Largest coordinate or amplitude drawn; beyond it a value is left out or clamped.
const HUGE: f64 = 1e300;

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

/// An x-y chart over `xr` x `yr` on `area` with its light mesh and the axis titles `names`.
fn xy_chart<'a, 'b>(
    area: &'a Area<'b>,
    margin: i32,
    xr: [f64; 2],
    yr: [f64; 2],
    [xname, yname]: [&str; 2],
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
        .x_desc(xname)
        .y_desc(yname)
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

#[cfg(test)]
mod testing {
    //! Reading the pictures back.

    use super::*;

    /// Decodes an RGB PNG: width, height and pixels.
    pub(super) fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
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
    pub(super) fn pixel(img: &(u32, u32, Vec<u8>), x: i32, y: i32) -> [u8; 3] {
        let i = (y as usize * img.0 as usize + x as usize) * 3;
        [img.2[i], img.2[i + 1], img.2[i + 2]]
    }

    pub(super) fn colour(c: RGBColor) -> [u8; 3] {
        [c.0, c.1, c.2]
    }
}
