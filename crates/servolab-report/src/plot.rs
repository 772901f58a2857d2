//! Declarative plots rendered to SVG text with `plotters`.
//!
//! A [`Plot`] says what to draw — axes with labels, units and scales, series of points with a
//! style, horizontal and vertical guide lines (the ±4 V limits, a crossover frequency) and text
//! notes — and [`render_svg`] draws it. Nothing here computes domain values: every point comes
//! from a result struct. Points that cannot be drawn (non-finite, or ≤ 0 on a log axis) are
//! left out, and an axis range is taken from the data unless the plot fixes it.
//!
//! ```
//! use servolab_report::plot::{Axis, Plot, Series, render_svg};
//! let plot = Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)"))
//!     .with_series(Series::line("y", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.5]));
//! let svg = render_svg(&plot).unwrap();
//! assert!(svg.starts_with("<svg") && svg.contains("t (s)"));
//! ```

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::{ReportError, Result};

/// Linear or logarithmic axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (positive values only).
    Log,
}

/// One axis: its label (with units), scale and optional fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Label, with units, e.g. "t (s)".
    pub label: String,
    /// Scale.
    pub scale: Scale,
    /// Fixed range; taken from the data when `None`.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with a data-driven range.
    pub fn linear(label: &str) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// A logarithmic axis with a data-driven range.
    pub fn log(label: &str) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Log,
            range: None,
        }
    }

    /// The same axis with a fixed range.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }
}

/// Marker shapes for point series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A small filled circle.
    Dot,
    /// An open circle (zeros in a pole-zero map).
    Circle,
    /// A cross (poles).
    Cross,
    /// A filled square (chosen closed-loop poles).
    Square,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line through the points.
    Line,
    /// A dashed line.
    Dashed,
    /// A thin light line (grids such as the z-plane ζ/ωn curves).
    Faint,
    /// Markers only.
    Points(Marker),
    /// A zero-order-hold staircase (sampled commands).
    Steps,
}

/// A named series of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry; an empty label keeps the series out of the legend.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// How to draw it.
    pub style: Style,
    /// Palette index (the series' position when `None`).
    pub color: Option<usize>,
}

impl Series {
    /// A solid line.
    pub fn line(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: Style::Line,
            color: None,
        }
    }

    /// The same series drawn with another style.
    pub fn styled(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The same series in palette colour `index`.
    pub fn colored(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }
}

/// A horizontal or vertical reference line with a label.
#[derive(Debug, Clone, PartialEq)]
pub struct Guide {
    /// Horizontal (constant y) or vertical (constant x).
    pub orientation: Orientation,
    /// Where it is.
    pub value: f64,
    /// Text beside it.
    pub label: String,
}

/// Direction of a [`Guide`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// y = value.
    Horizontal,
    /// x = value.
    Vertical,
}

/// A text note at a data point.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// Position, data coordinates.
    pub at: (f64, f64),
    /// Text.
    pub text: String,
}

/// Everything one panel shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Optional title drawn above the panel.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The data.
    pub series: Vec<Series>,
    /// Reference lines.
    pub guides: Vec<Guide>,
    /// Text notes.
    pub notes: Vec<Note>,
    /// Size in pixels (SVG user units).
    pub size: (u32, u32),
    /// Keep one unit of x equal to one unit of y (the z-plane).
    pub equal_aspect: bool,
}

impl Plot {
    /// An empty 720×300 panel with the given axes.
    pub fn new(x: Axis, y: Axis) -> Self {
        Plot {
            title: String::new(),
            x,
            y,
            series: Vec::new(),
            guides: Vec::new(),
            notes: Vec::new(),
            size: (720, 300),
            equal_aspect: false,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a guide line.
    pub fn with_guide(mut self, orientation: Orientation, value: f64, label: &str) -> Self {
        self.guides.push(Guide {
            orientation,
            value,
            label: label.into(),
        });
        self
    }

    /// Adds a note.
    pub fn with_note(mut self, at: (f64, f64), text: &str) -> Self {
        self.notes.push(Note {
            at,
            text: text.into(),
        });
        self
    }

    /// Sets the title.
    pub fn titled(mut self, title: &str) -> Self {
        self.title = title.into();
        self
    }

    /// Sets the size in pixels.
    pub fn sized(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// Makes the panel a square with equal x and y units.
    pub fn square(mut self, side: u32) -> Self {
        self.size = (side, side);
        self.equal_aspect = true;
        self
    }
}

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

/// Renders a plot as one `<svg>` element.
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
    Ok(svg)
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

/// True if the point can be drawn on these scales.
fn drawable(plot: &Plot, x: f64, y: f64) -> bool {
    let ok = |v: f64, s: Scale| v.is_finite() && (s == Scale::Linear || v > 0.0);
    ok(x, plot.x.scale) && ok(y, plot.y.scale)
}

/// The axis ranges: fixed, or the data's extent with a 5 % margin (in log units on log axes).
fn ranges(plot: &Plot) -> Result<((f64, f64), (f64, f64))> {
    let points = || {
        plot.series
            .iter()
            .flat_map(|s| s.x.iter().copied().zip(s.y.iter().copied()))
            .filter(|&(x, y)| drawable(plot, x, y))
    };
    let extent = |values: Vec<f64>, axis: &Axis, guides: Vec<f64>| -> Result<(f64, f64)> {
        if let Some((a, b)) = axis.range {
            return Ok((a, b));
        }
        let all: Vec<f64> = values
            .into_iter()
            .chain(guides)
            .filter(|v| v.is_finite())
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
            let (a, b) = (lo.log10(), hi.log10());
            let span = if b > a { b - a } else { 1.0 };
            (10f64.powf(a - 0.05 * span), 10f64.powf(b + 0.05 * span))
        }
    }
}

fn draw<X, Y>(root: &DrawingArea<SVGBackend<'_>, Shift>, plot: &Plot, x: X, y: Y) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64);
    if !plot.title.is_empty() {
        builder.caption(&plot.title, ("sans-serif", 16));
    }
    let mut chart = builder.build_cartesian_2d(x, y).map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc(plot.x.label.as_str())
        .y_desc(plot.y.label.as_str())
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(draw_error)?;
    for (i, series) in plot.series.iter().enumerate() {
        draw_series(&mut chart, plot, series, color(series.color.unwrap_or(i)))?;
    }
    draw_guides(&mut chart, plot)?;
    for note in &plot.notes {
        if drawable(plot, note.at.0, note.at.1) {
            chart
                .draw_series(std::iter::once(Text::new(
                    note.text.clone(),
                    note.at,
                    ("sans-serif", 12),
                )))
                .map_err(draw_error)?;
        }
    }
    if plot.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 12))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}

type Chart<'a, 'b, X, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>;

fn draw_series<X, Y>(
    chart: &mut Chart<'_, '_, X, Y>,
    plot: &Plot,
    s: &Series,
    c: RGBColor,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let points: Vec<(f64, f64)> =
        s.x.iter()
            .copied()
            .zip(s.y.iter().copied())
            .filter(|&(x, y)| drawable(plot, x, y))
            .collect();
    let points = if s.style == Style::Steps {
        staircase(&points)
    } else {
        points
    };
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let window = Window::of(plot, (xr.start, xr.end), (yr.start, yr.end));
    let style = match s.style {
        Style::Faint => c.mix(0.35).stroke_width(1),
        _ => c.stroke_width(2),
    };
    let legend =
        move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2));
    let labelled = !s.label.is_empty();
    match s.style {
        Style::Points(marker) => {
            let inside: Vec<_> = points.into_iter().filter(|&p| window.contains(p)).collect();
            let label = s.label.clone();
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
                    let drawn = chart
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
        }
        _ => {
            // Lines are cut where they leave the axes (plotters would pin them to the border).
            for (i, piece) in window.clip(&points).into_iter().enumerate() {
                let drawn = if s.style == Style::Dashed {
                    chart.draw_series(DashedLineSeries::new(piece, 6, 4, style))
                } else {
                    chart.draw_series(LineSeries::new(piece, style))
                }
                .map_err(draw_error)?;
                if i == 0 && labelled {
                    drawn.label(s.label.clone()).legend(legend);
                }
            }
        }
    }
    Ok(())
}

/// The axes' visible box, in drawing units (log10 of the value on a log axis).
#[derive(Debug, Clone, Copy)]
struct Window {
    x: (f64, f64),
    y: (f64, f64),
    x_log: bool,
    y_log: bool,
}

impl Window {
    fn of(plot: &Plot, x: (f64, f64), y: (f64, f64)) -> Self {
        let (x_log, y_log) = (plot.x.scale == Scale::Log, plot.y.scale == Scale::Log);
        let t = |(a, b): (f64, f64), log: bool| if log { (a.log10(), b.log10()) } else { (a, b) };
        Window {
            x: t(x, x_log),
            y: t(y, y_log),
            x_log,
            y_log,
        }
    }

    fn drawing_units(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            if self.x_log { x.log10() } else { x },
            if self.y_log { y.log10() } else { y },
        )
    }

    fn data_units(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            if self.x_log { 10f64.powf(x) } else { x },
            if self.y_log { 10f64.powf(y) } else { y },
        )
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        let (x, y) = self.drawing_units(p);
        let eps = 1e-9 * ((self.x.1 - self.x.0).abs() + (self.y.1 - self.y.0).abs());
        x >= self.x.0 - eps && x <= self.x.1 + eps && y >= self.y.0 - eps && y <= self.y.1 + eps
    }

    /// The polyline's pieces inside the window (Liang–Barsky clipping of each segment).
    fn clip(&self, points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
        let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut current: Vec<(f64, f64)> = Vec::new();
        if points.len() == 1 && self.contains(points[0]) {
            return vec![points.to_vec()];
        }
        // A clipped segment continues the current piece when it starts where the last one ended
        // (in drawing units, to rounding: a + 1·(b − a) need not be b exactly).
        let eps = 1e-9 * ((self.x.1 - self.x.0).abs() + (self.y.1 - self.y.0).abs());
        let mut last_end: Option<(f64, f64)> = None;
        for pair in points.windows(2) {
            let (a, b) = (self.drawing_units(pair[0]), self.drawing_units(pair[1]));
            match self.clip_segment(a, b) {
                Some((p, q)) => {
                    let continues = last_end
                        .is_some_and(|e| (e.0 - p.0).abs() <= eps && (e.1 - p.1).abs() <= eps);
                    if !continues {
                        if !current.is_empty() {
                            pieces.push(std::mem::take(&mut current));
                        }
                        current.push(self.data_units(p));
                    }
                    current.push(self.data_units(q));
                    last_end = Some(q);
                }
                None => {
                    if !current.is_empty() {
                        pieces.push(std::mem::take(&mut current));
                    }
                    last_end = None;
                }
            }
        }
        if !current.is_empty() {
            pieces.push(current);
        }
        pieces
    }

    fn clip_segment(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - self.x.0),
            (dx, self.x.1 - a.0),
            (-dy, a.1 - self.y.0),
            (dy, self.y.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        (t0 <= t1).then_some((
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        ))
    }
}

/// A zero-order-hold staircase through sampled points.
fn staircase(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len() * 2);
    for pair in points.windows(2) {
        out.push(pair[0]);
        out.push((pair[1].0, pair[0].1));
    }
    if let Some(&last) = points.last() {
        out.push(last);
    }
    out
}

fn draw_guides<X, Y>(chart: &mut Chart<'_, '_, X, Y>, plot: &Plot) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let style = RGBColor(150, 40, 40).stroke_width(1);
    for g in &plot.guides {
        let (a, b, text_at) = match g.orientation {
            Orientation::Horizontal => {
                ((xr.start, g.value), (xr.end, g.value), (xr.start, g.value))
            }
            Orientation::Vertical => ((g.value, yr.start), (g.value, yr.end), (g.value, yr.end)),
        };
        if !(drawable(plot, a.0, a.1) && drawable(plot, b.0, b.1)) {
            continue;
        }
        chart
            .draw_series(DashedLineSeries::new(vec![a, b], 4, 4, style))
            .map_err(draw_error)?;
        chart
            .draw_series(std::iter::once(Text::new(
                g.label.clone(),
                text_at,
                ("sans-serif", 11).into_font().color(&RGBColor(150, 40, 40)),
            )))
            .map_err(draw_error)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_style_and_scale_renders() {
        for (xs, ys) in [
            (Scale::Linear, Scale::Linear),
            (Scale::Log, Scale::Log),
            (Scale::Log, Scale::Linear),
        ] {
            let axis = |s: Scale, l: &str| Axis {
                label: l.into(),
                scale: s,
                range: None,
            };
            let x: Vec<f64> = (1..50).map(f64::from).collect();
            let y: Vec<f64> = x.iter().map(|v| v * v).collect();
            let mut plot = Plot::new(axis(xs, "f (Hz)"), axis(ys, "|X| (counts)"))
                .titled("all styles")
                .with_guide(Orientation::Horizontal, 100.0, "limit")
                .with_guide(Orientation::Vertical, 10.0, "wc")
                .with_note((5.0, 25.0), "note");
            for (i, style) in [
                Style::Line,
                Style::Dashed,
                Style::Faint,
                Style::Steps,
                Style::Points(Marker::Cross),
                Style::Points(Marker::Circle),
                Style::Points(Marker::Square),
                Style::Points(Marker::Dot),
            ]
            .into_iter()
            .enumerate()
            {
                plot = plot.with_series(
                    Series::line(
                        &format!("s{i}"),
                        x.clone(),
                        y.iter().map(|v| v + i as f64).collect(),
                    )
                    .styled(style),
                );
            }
            let svg = render_svg(&plot).unwrap();
            assert!(svg.contains("f (Hz)") && svg.contains("|X| (counts)") && svg.contains("s7"));
        }
    }

    #[test]
    fn undrawable_points_are_dropped_and_empty_plots_refused() {
        let plot = Plot::new(Axis::log("x"), Axis::linear("y")).with_series(Series::line(
            "a",
            vec![-1.0, 0.0, 1.0, f64::NAN, 2.0],
            vec![1.0, 2.0, 3.0, 4.0, f64::INFINITY],
        ));
        assert!(render_svg(&plot).is_ok());
        let empty = Plot::new(Axis::log("x"), Axis::linear("y")).with_series(Series::line(
            "a",
            vec![-1.0],
            vec![1.0],
        ));
        assert!(render_svg(&empty).is_err());
    }

    #[test]
    fn lines_are_cut_at_the_axes_and_outside_markers_dropped() {
        let plot = Plot::new(
            Axis::linear("x").with_range(0.0, 1.0),
            Axis::linear("y").with_range(0.0, 1.0),
        );
        let w = Window::of(&plot, (0.0, 1.0), (0.0, 1.0));
        // (0.5, 0.5) → (2.5, 1.5) leaves through the right edge at x = 1, y = 0.75.
        let pieces = w.clip(&[(0.5, 0.5), (2.5, 1.5), (3.0, 0.5), (0.5, 0.25)]);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(0.5, 0.5), (1.0, 0.75)]);
        assert_eq!(*pieces[1].last().unwrap(), (0.5, 0.25));
        assert!((pieces[1][0].0 - 1.0).abs() < 1e-12);
        assert!(!w.contains((4.0, 0.0)) && w.contains((1.0, 1.0)));
    }

    /// A line inside the window stays one piece, although the end of a clipped segment,
    /// a + 1·(b − a), need not be the next segment's start b bit for bit.
    #[test]
    fn a_line_inside_the_window_is_one_piece() {
        let plot = Plot::new(
            Axis::linear("x").with_range(-4.0, 4.0),
            Axis::linear("y").with_range(-4.0, 4.0),
        );
        let w = Window::of(&plot, (-4.0, 4.0), (-4.0, 4.0));
        // A deterministic scatter of points in (−3, 3)², most of whose steps round.
        let points: Vec<(f64, f64)> = (0..200)
            .map(|i| {
                let i = f64::from(i);
                (
                    3.0 * (i * 0.618_033_988_7).sin(),
                    3.0 * (i * 1.324_717_957).cos(),
                )
            })
            .collect();
        let inexact = points
            .windows(2)
            .filter(|p| p[0].1 + (p[1].1 - p[0].1) != p[1].1)
            .count();
        assert!(inexact > 5, "the test needs steps that round ({inexact})");
        let pieces = w.clip(&points);
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].len(), points.len());
    }

    #[test]
    fn staircase_holds_each_value() {
        let s = staircase(&[(0.0, 1.0), (1.0, 2.0), (2.0, 0.0)]);
        assert_eq!(
            s,
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 2.0), (2.0, 2.0), (2.0, 0.0)]
        );
    }

    #[test]
    fn equal_aspect_makes_square_ranges() {
        let plot = Plot::new(Axis::linear("Re z"), Axis::linear("Im z"))
            .with_series(Series::line("", vec![-1.0, 1.0], vec![-0.2, 0.2]))
            .square(400);
        let (x, y) = ranges(&plot).unwrap();
        assert!(((x.1 - x.0) - (y.1 - y.0)).abs() < 1e-12);
    }
}
