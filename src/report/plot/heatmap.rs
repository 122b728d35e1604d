//! Heat maps: values on a lattice of body points coloured by their log10, with a colour bar.

use super::*;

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

#[cfg(test)]
mod tests {
    use super::super::testing::{colour, decode, pixel};
    use super::*;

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
