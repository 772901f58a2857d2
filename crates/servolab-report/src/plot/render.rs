//! Drawing a [`Plot`] with `plotters`: ranges, ticks, series, guides, notes and the legend.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::clip::{Window, staircase};
use super::{Axis, DEFAULT_LOG_DECADES, Marker, Orientation, Plot, Scale, Series, Style};
use crate::error::{ReportError, Result};
use crate::format;

/// Font sizes as plotters takes them: it writes 1/1.24 of the size into the SVG, so 14 gives
/// 11.3 px text (the smallest in any figure), 15 the axis names, 17 the titles.
const TEXT: f64 = 14.0;
const AXIS_NAME: f64 = 15.0;
const TITLE: f64 = 17.0;

/// The Okabe–Ito palette (distinguishable with the common colour-vision deficiencies).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

fn color(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// Renders a plot as one `<svg>` element (compacted: [`super::svg::compact`]).
pub fn render_svg(plot: &Plot) -> Result<String> {
    let (x_range, y_range) = ranges(plot)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, plot.size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        match (plot.x.scale, plot.y.scale) {
            (Scale::Linear, Scale::Linear) => draw(&root, plot, linear(x_range), linear(y_range)),
            (Scale::Log, Scale::Linear) => draw(&root, plot, log(x_range), linear(y_range)),
            (Scale::Linear, Scale::Log) => draw(&root, plot, linear(x_range), log(y_range)),
            (Scale::Log, Scale::Log) => draw(&root, plot, log(x_range), log(y_range)),
        }?;
        root.present().map_err(draw_error)?;
    }
    Ok(super::svg::compact(&svg))
}

/// The vertical range with room for the legend where every place for it has data under it
/// ([`super::legend`]); unchanged for a fixed range, a square panel or no legend.
fn with_legend_room(plot: &Plot, x: (f64, f64), y: (f64, f64)) -> Result<(f64, f64)> {
    if !plot.legend
        || plot.y.range.is_some()
        || plot.equal_aspect
        || plot.series.iter().all(|s| s.label.is_empty())
    {
        return Ok(y);
    }
    // The layout alone, on a scratch canvas: where the legend would go and what is under it.
    let mut scratch = String::new();
    let root = SVGBackend::with_string(&mut scratch, plot.size).into_drawing_area();
    let room = match (plot.x.scale, plot.y.scale) {
        (Scale::Linear, Scale::Linear) => probe(&root, plot, linear(x), linear(y)),
        (Scale::Log, Scale::Linear) => probe(&root, plot, log(x), linear(y)),
        (Scale::Linear, Scale::Log) => probe(&root, plot, linear(x), log(y)),
        (Scale::Log, Scale::Log) => probe(&root, plot, log(x), log(y)),
    }?;
    Ok(room.map_or(y, |room| super::legend::widened(y, plot.y.scale, room)))
}

fn probe<X, Y>(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    plot: &Plot,
    x: X,
    y: Y,
) -> Result<Option<super::legend::Room>>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let chart = chart_builder(root, plot)
        .build_cartesian_2d(x, y)
        .map_err(draw_error)?;
    Ok(super::legend::legend_intrusion(plot, floors(plot), &chart))
}

/// The chart's layout: margins, label areas and the title.
fn chart_builder<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    plot: &Plot,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(10)
        .margin_right(18)
        .x_label_area_size(44)
        .y_label_area_size(62);
    if !plot.title.is_empty() {
        builder.caption(&plot.title, ("sans-serif", TITLE));
    }
    builder
}

fn linear((a, b): (f64, f64)) -> RangedCoordf64 {
    (a..b).into()
}

fn log((a, b): (f64, f64)) -> LogCoord<f64> {
    (a..b).log_scale().into()
}

fn draw_error<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Plot {
        reason: e.to_string(),
    }
}

/// The smallest value a log axis draws: its floor, or [`DEFAULT_LOG_DECADES`] below the largest
/// positive value of `values`.
fn log_floor(axis: &Axis, values: impl Iterator<Item = f64>) -> f64 {
    if let Some(floor) = axis.floor {
        return floor;
    }
    let top = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(0.0f64, f64::max);
    if top > 0.0 {
        top * 10f64.powf(-DEFAULT_LOG_DECADES)
    } else {
        0.0
    }
}

/// The floors of the two axes (0 on linear axes, where nothing is below the floor).
pub(super) fn floors(plot: &Plot) -> (f64, f64) {
    let all = |pick: fn(&Series) -> &Vec<f64>| {
        plot.series
            .iter()
            .flat_map(move |s| pick(s).iter().copied())
    };
    let floor = |axis: &Axis, values| match axis.scale {
        Scale::Linear => f64::NEG_INFINITY,
        Scale::Log => log_floor(axis, values),
    };
    (floor(&plot.x, all(|s| &s.x)), floor(&plot.y, all(|s| &s.y)))
}

/// True if the point can be drawn on these scales, at or above the floors.
pub(super) fn drawable(plot: &Plot, floors: (f64, f64), x: f64, y: f64) -> bool {
    let ok = |v: f64, s: Scale, floor: f64| {
        v.is_finite() && (s == Scale::Linear || (v > 0.0 && v >= floor))
    };
    ok(x, plot.x.scale, floors.0) && ok(y, plot.y.scale, floors.1)
}

/// The series' points that can be drawn on the plot's scales, at or above the floors.
pub(super) fn drawable_points(plot: &Plot, floors: (f64, f64), s: &Series) -> Vec<(f64, f64)> {
    s.x.iter()
        .copied()
        .zip(s.y.iter().copied())
        .filter(|&(x, y)| drawable(plot, floors, x, y))
        .collect()
}

/// The axis ranges: fixed, or the data's extent with a 5 % margin on linear axes and whole
/// decades on log axes, the vertical one widened where the legend needs room.
pub(super) fn ranges(plot: &Plot) -> Result<((f64, f64), (f64, f64))> {
    let (x, y) = data_ranges(plot)?;
    Ok((x, with_legend_room(plot, x, y)?))
}

fn data_ranges(plot: &Plot) -> Result<((f64, f64), (f64, f64))> {
    let fl = floors(plot);
    let points = || {
        plot.series
            .iter()
            .flat_map(|s| s.x.iter().copied().zip(s.y.iter().copied()))
            .filter(move |&(x, y)| drawable(plot, fl, x, y))
    };
    let extent = |values: Vec<f64>, axis: &Axis, guides: Vec<f64>| -> Result<(f64, f64)> {
        if let Some((a, b)) = axis.range {
            return Ok((a, b));
        }
        let all: Vec<f64> = values
            .into_iter()
            .chain(guides)
            .filter(|v| v.is_finite() && (axis.scale == Scale::Linear || *v > 0.0))
            .collect();
        let (lo, hi) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        if !lo.is_finite() {
            return Err(ReportError::Plot {
                reason: format!("no drawable data for '{}'", axis.label),
            });
        }
        Ok(pad(lo, hi, axis.scale))
    };
    let guide_values = |o: Orientation| -> Vec<f64> {
        plot.guides
            .iter()
            .filter(|g| g.orientation == o)
            .map(|g| g.value)
            .collect()
    };
    let mut x = extent(
        points().map(|p| p.0).collect(),
        &plot.x,
        guide_values(Orientation::Vertical),
    )?;
    let mut y = extent(
        points().map(|p| p.1).collect(),
        &plot.y,
        guide_values(Orientation::Horizontal),
    )?;
    if plot.equal_aspect {
        let half = ((x.1 - x.0).max(y.1 - y.0)) / 2.0;
        let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
        x = (cx - half, cx + half);
        y = (cy - half, cy + half);
    }
    Ok((x, y))
}

fn pad(lo: f64, hi: f64, scale: Scale) -> (f64, f64) {
    match scale {
        Scale::Linear => {
            let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
            (lo - 0.05 * span, hi + 0.05 * span)
        }
        Scale::Log => {
            // Whole decades, at least one: the decade ticks are the labels.
            let a = lo.log10().floor();
            let b = hi.log10().ceil().max(a + 1.0);
            // A hair wider, so that rounding in plotters' log10 keeps both end decades ticked.
            (10f64.powf(a) * (1.0 - 1e-9), 10f64.powf(b) * (1.0 + 1e-9))
        }
    }
}

/// How an axis writes its tick labels.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ticks {
    scale: Scale,
    /// Labels show value / 10^exponent (a multiple of 3; 0 for none).
    exponent: i32,
    /// Decimal places of the scaled labels.
    places: usize,
    /// How many labels plotters may place.
    count: usize,
}

impl Ticks {
    fn of(axis: &Axis, (lo, hi): (f64, f64), length_px: u32, px_per_label: u32) -> Self {
        let fit = ((length_px / px_per_label) as usize).clamp(3, 10);
        if axis.scale == Scale::Log {
            let decades = (hi / lo).log10().round().max(1.0) as usize;
            return Ticks {
                scale: Scale::Log,
                exponent: 0,
                places: 0,
                count: decades.min(fit),
            };
        }
        let top = lo.abs().max(hi.abs());
        let exponent = if top >= 1e4 || (top < 1e-2 && top > 0.0) {
            3 * (top.log10().floor() as i32).div_euclid(3)
        } else {
            0
        };
        let step = (hi - lo) / fit as f64 / 10f64.powi(exponent);
        let places = if step > 0.0 {
            (1.0 - step.log10().floor()).max(0.0) as usize
        } else {
            0
        };
        Ticks {
            scale: Scale::Linear,
            exponent,
            places,
            count: fit,
        }
    }

    fn label(&self, v: f64) -> String {
        match self.scale {
            Scale::Log => {
                let e = v.log10().round();
                if (v / 10f64.powf(e) - 1.0).abs() < 1e-9 {
                    format::power_of_ten(e as i32)
                } else {
                    String::new()
                }
            }
            Scale::Linear => format::decimals(v / 10f64.powi(self.exponent), self.places),
        }
    }

    /// The axis name with the common power of ten inside its unit: `y (10³ counts)`.
    fn axis_name(&self, label: &str) -> String {
        if self.exponent == 0 {
            return label.into();
        }
        let power = format::power_of_ten(self.exponent);
        match label.rfind('(') {
            Some(i) if label.ends_with(')') => {
                format!("{}({power} {}", &label[..i], &label[i + 1..])
            }
            _ => format!("{label} (×{power})"),
        }
    }
}

fn draw<X, Y>(root: &DrawingArea<SVGBackend<'_>, Shift>, plot: &Plot, x: X, y: Y) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xr, yr) = (x.range(), y.range());
    let x_ticks = Ticks::of(&plot.x, (xr.start, xr.end), plot.size.0, 80);
    let y_ticks = Ticks::of(&plot.y, (yr.start, yr.end), plot.size.1, 45);
    let mut chart = chart_on(root, plot, x, y)?;
    let x_format = |v: &f64| x_ticks.label(*v);
    let y_format = |v: &f64| y_ticks.label(*v);
    let (x_name, y_name) = (
        x_ticks.axis_name(&plot.x.label),
        y_ticks.axis_name(&plot.y.label),
    );
    chart
        .configure_mesh()
        .x_desc(x_name)
        .y_desc(y_name)
        .x_labels(x_ticks.count)
        .y_labels(y_ticks.count)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .max_light_lines(0)
        .label_style(("sans-serif", TEXT))
        .axis_desc_style(("sans-serif", AXIS_NAME))
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(draw_error)?;
    let fl = floors(plot);
    for (i, series) in plot.series.iter().enumerate() {
        draw_series(
            &mut chart,
            plot,
            fl,
            series,
            color(series.color.unwrap_or(i)),
        )?;
    }
    draw_guides(&mut chart, plot)?;
    draw_notes(&mut chart, plot, fl)?;
    if plot.legend && plot.series.iter().any(|s| !s.label.is_empty()) {
        let corner = super::legend::legend_corner(plot, fl, &chart);
        chart
            .configure_series_labels()
            .position(corner)
            .label_font(("sans-serif", TEXT))
            .background_style(WHITE.mix(0.7))
            .border_style(RGBColor(190, 190, 190))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}

/// A chart of the SVG backend.
pub(super) type Chart<'a, 'b, X, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>;

/// The panel's chart: margins, label areas and title, on `x` and `y`.
fn chart_on<'a, 'b, X, Y>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    plot: &Plot,
    x: X,
    y: Y,
) -> Result<Chart<'a, 'b, X, Y>>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart_builder(root, plot)
        .build_cartesian_2d(x, y)
        .map_err(draw_error)
}

/// Where a linear panel's data area lies in its SVG: the pixel spans of the axes and the data
/// ranges they show, so a pointer position maps back to data coordinates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AxisTransform {
    /// The panel's size in pixels.
    pub size_px: (u32, u32),
    /// Left and right pixel of the data area.
    pub x_px: (i32, i32),
    /// Top and bottom pixel of the data area.
    pub y_px: (i32, i32),
    /// The x range, left to right.
    pub x_range: (f64, f64),
    /// The y range, bottom to top.
    pub y_range: (f64, f64),
}

impl AxisTransform {
    /// The data point under pixel `(px, py)` of the panel.
    pub fn data_at(&self, px: f64, py: f64) -> (f64, f64) {
        let fx = (px - f64::from(self.x_px.0)) / f64::from(self.x_px.1 - self.x_px.0).max(1.0);
        let fy = (f64::from(self.y_px.1) - py) / f64::from(self.y_px.1 - self.y_px.0).max(1.0);
        (
            self.x_range.0 + fx * (self.x_range.1 - self.x_range.0),
            self.y_range.0 + fy * (self.y_range.1 - self.y_range.0),
        )
    }
}

/// The [`AxisTransform`] of a panel with linear axes as [`render_svg`] draws it.
///
/// # Errors
/// [`ReportError::Plot`] for a log axis or a panel with nothing drawable.
pub fn axis_transform(plot: &Plot) -> Result<AxisTransform> {
    if plot.x.scale != Scale::Linear || plot.y.scale != Scale::Linear {
        return Err(ReportError::Plot {
            reason: "an axis transform is only defined for linear axes".into(),
        });
    }
    let (x_range, y_range) = ranges(plot)?;
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, plot.size).into_drawing_area();
    let chart = chart_on(&root, plot, linear(x_range), linear(y_range))?;
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    Ok(AxisTransform {
        size_px: plot.size,
        x_px: (xs.start, xs.end),
        y_px: (ys.start, ys.end),
        x_range,
        y_range,
    })
}

fn draw_series<X, Y>(
    chart: &mut Chart<'_, '_, X, Y>,
    plot: &Plot,
    fl: (f64, f64),
    s: &Series,
    c: RGBColor,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let points = drawable_points(plot, fl, s);
    let points = if s.style == Style::Steps {
        staircase(&points)
    } else {
        points
    };
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let window = Window::of(plot, (xr.start, xr.end), (yr.start, yr.end));
    match s.style {
        Style::Points(marker) => draw_markers(chart, s, &window, points, marker, c),
        _ => draw_lines(chart, s, &window, &points, c),
    }
}

fn draw_lines<X, Y>(
    chart: &mut Chart<'_, '_, X, Y>,
    s: &Series,
    window: &Window,
    points: &[(f64, f64)],
    c: RGBColor,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let style = match s.style {
        Style::Faint => c.mix(0.35).stroke_width(1),
        _ => c.stroke_width(2),
    };
    let legend =
        move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2));
    // Lines are cut where they leave the axes (plotters would pin them to the border).
    for (i, piece) in window.clip(points).into_iter().enumerate() {
        let drawn = if s.style == Style::Dashed {
            chart.draw_series(DashedLineSeries::new(piece, 6, 4, style))
        } else {
            chart.draw_series(LineSeries::new(piece, style))
        }
        .map_err(draw_error)?;
        if i == 0 && !s.label.is_empty() {
            drawn.label(s.label.clone()).legend(legend);
        }
    }
    Ok(())
}

fn draw_markers<X, Y>(
    chart: &mut Chart<'_, '_, X, Y>,
    s: &Series,
    window: &Window,
    points: Vec<(f64, f64)>,
    marker: Marker,
    c: RGBColor,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let inside: Vec<_> = points.into_iter().filter(|&p| window.contains(p)).collect();
    let label = s.label.clone();
    let labelled = !s.label.is_empty();
    // Each legend entry shows the marker itself, at the legend's anchor point.
    let at = |(x, y): (i32, i32)| (x + 9, y);
    // Draws `Shape::new(point, size, style)` at every point, and the same in the legend.
    macro_rules! shapes {
        ($shape:ident, $size:expr, $style:expr) => {{
            let drawn = chart
                .draw_series(inside.into_iter().map(|p| $shape::new(p, $size, $style)))
                .map_err(draw_error)?;
            if labelled {
                drawn
                    .label(label)
                    .legend(move |p| $shape::new(at(p), $size, $style));
            }
        }};
    }
    match marker {
        Marker::Dot => shapes!(Circle, 2, c.filled()),
        Marker::Circle => shapes!(Circle, 5, c.stroke_width(2)),
        Marker::Cross => shapes!(Cross, 5, c.stroke_width(2)),
        // A 9-pixel square centred on the point (a zero-size data rectangle would vanish).
        Marker::Square => {
            let drawn =
                chart
                    .draw_series(inside.into_iter().map(|p| {
                        EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], c.filled())
                    }))
                    .map_err(draw_error)?;
            if labelled {
                drawn.label(label).legend(move |p| {
                    let (x, y) = at(p);
                    Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], c.filled())
                });
            }
        }
    }
    Ok(())
}

fn draw_guides<X, Y>(chart: &mut Chart<'_, '_, X, Y>, plot: &Plot) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let style = RGBColor(150, 40, 40).stroke_width(1);
    let font = ("sans-serif", TEXT)
        .into_font()
        .color(&RGBColor(150, 40, 40));
    for (g, offset, _) in guide_labels(plot, chart) {
        let (a, b) = match g.orientation {
            Orientation::Horizontal => ((xr.start, g.value), (xr.end, g.value)),
            Orientation::Vertical => ((g.value, yr.start), (g.value, yr.end)),
        };
        // A guide spans the axes, below any floor: only its own value must be drawable.
        let no_floor = (0.0, 0.0);
        if !(drawable(plot, no_floor, a.0, a.1) && drawable(plot, no_floor, b.0, b.1)) {
            continue;
        }
        chart
            .draw_series(DashedLineSeries::new(vec![a, b], 4, 4, style))
            .map_err(draw_error)?;
        let at = match g.orientation {
            Orientation::Horizontal => a,
            Orientation::Vertical => b,
        };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(at) + Text::new(g.label.clone(), offset, font.clone()),
            ))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Each guide with its label's offset in pixels from the guide's top (vertical) or left
/// (horizontal) end, and the label's estimated length. The label sits just inside the axes:
/// above a horizontal line at the left; beside a vertical line at the top, each vertical line's
/// label one line below the previous one, to the right of its line unless it would cross
/// another vertical line or the axes' edge there and not on the left.
pub(super) fn guide_labels<'p, X, Y>(
    plot: &'p Plot,
    chart: &Chart<'_, '_, X, Y>,
) -> Vec<(&'p super::Guide, (i32, i32), i32)>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (yr, area) = (chart.y_range(), chart.plotting_area().get_pixel_range());
    let column = |g: &super::Guide| chart.backend_coord(&(g.value, yr.end)).0;
    let lines: Vec<i32> = plot
        .guides
        .iter()
        .filter(|g| g.orientation == Orientation::Vertical)
        .map(column)
        .collect();
    let clear = |from: i32, to: i32, own: i32| {
        from >= area.0.start
            && to <= area.0.end
            && lines.iter().all(|&l| l == own || l < from || l > to)
    };
    let mut verticals = 0;
    plot.guides
        .iter()
        .map(|g| {
            let length = (6.5 * g.label.chars().count() as f64) as i32;
            let offset = match g.orientation {
                Orientation::Horizontal => (4, -16),
                Orientation::Vertical => {
                    let x = column(g);
                    verticals += 1;
                    let right = clear(x + 4, x + 4 + length, x);
                    let left = clear(x - 4 - length, x - 4, x);
                    let dx = if !right && left { -4 - length } else { 4 };
                    (dx, 4 + 16 * (verticals - 1))
                }
            };
            (g, offset, length)
        })
        .collect()
}

/// Notes, each moved to the first of a few offsets where its box overlaps no earlier note and
/// no note's point (the marker it labels).
fn draw_notes<X, Y>(chart: &mut Chart<'_, '_, X, Y>, plot: &Plot, fl: (f64, f64)) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    const OFFSETS: [(i32, i32); 12] = [
        (7, -7),
        (7, -22),
        (7, 8),
        (-7, -7),
        (-7, -22),
        (-7, 8),
        (7, -37),
        (7, 23),
        (-7, -37),
        (-7, 23),
        (7, -52),
        (7, 38),
    ];
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let inside = |(x, y): (f64, f64)| {
        let within =
            |v: f64, r: &std::ops::Range<f64>| v >= r.start.min(r.end) && v <= r.start.max(r.end);
        within(x, &xr) && within(y, &yr)
    };
    let notes: Vec<_> = plot
        .notes
        .iter()
        .filter(|n| drawable(plot, fl, n.at.0, n.at.1) && inside(n.at))
        .map(|n| (n, chart.backend_coord(&n.at)))
        .collect();
    // The labelled points are obstacles from the start.
    let mut placed: Vec<(i32, i32, i32, i32)> = notes
        .iter()
        .map(|(_, (x, y))| (x - 5, y - 5, x + 5, y + 5))
        .collect();
    for (note, (px, py)) in notes {
        let width = (6.5 * note.text.chars().count() as f64) as i32;
        let boxed = |(dx, dy): (i32, i32)| {
            let x = if dx < 0 { px + dx - width } else { px + dx };
            (x, py + dy, x + width, py + dy + 14)
        };
        let overlaps = |b: (i32, i32, i32, i32)| {
            placed
                .iter()
                .any(|p| b.0 < p.2 && p.0 < b.2 && b.1 < p.3 && p.1 < b.3)
        };
        let offset = OFFSETS
            .iter()
            .copied()
            .find(|&o| !overlaps(boxed(o)))
            .unwrap_or(OFFSETS[0]);
        let b = boxed(offset);
        placed.push(b);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(note.at)
                    + Text::new(
                        note.text.clone(),
                        (b.0 - px, offset.1),
                        ("sans-serif", TEXT),
                    ),
            ))
            .map_err(draw_error)?;
    }
    Ok(())
}

#[cfg(test)]
#[path = "render_tests.rs"]
mod tests;
