//! Declarative plots rendered to SVG text with `plotters`.
//!
//! A [`Plot`] says what to draw — axes with labels, units and scales, series of points with a
//! style, horizontal and vertical guide lines (the ±4 V limits, a crossover frequency) and text
//! notes — and [`render_svg`] draws it. Nothing here computes domain values: every point comes
//! from a result struct. Points that cannot be drawn (non-finite, ≤ 0 on a log axis, or below a
//! log axis's floor) are left out, and an axis range is taken from the data unless the plot fixes
//! it. Log axes span whole decades and label only the decades; linear tick labels are written
//! with [`crate::format`] (a power of ten common to an axis moves into its label). Text is at
//! least 11 px; the legend goes to the corner with the least data under it, on a translucent
//! background, and where every corner has data the vertical axis widens to make it room (a
//! fixed range and a square panel excepted); a vertical guide's label goes to the left of its
//! line where on the right it would cross another; notes are moved aside until they do not overlap. [`thinned`] leaves out the
//! points that do not show (a line is moved by less than [`TOLERANCE_PX`], or they lie outside
//! the axes), and [`Plot::csv_rows`] gives the data of a panel as a table.
//!
//! ```
//! use servolab_report::plot::{Axis, Plot, Series, render_svg};
//! let plot = Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)"))
//!     .with_series(Series::line("y", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.5]));
//! let svg = render_svg(&plot).unwrap();
//! assert!(svg.starts_with("<svg") && svg.contains("t (s)"));
//! ```

mod clip;
mod legend;
mod render;
pub mod svg;
mod thin;

pub use render::{AxisTransform, axis_transform, render_svg};

/// The panels of one figure [`thinned`] and drawn: each panel's SVG and the figure's data as CSV
/// under [`CSV_HEADER`] (panels numbered from 1), so the SVG and the CSV hold the same points.
///
/// # Errors
/// [`crate::ReportError::Plot`] when a panel has nothing drawable.
pub fn render_panels(panels: &[Plot]) -> crate::Result<(Vec<String>, String)> {
    let panels = panels
        .iter()
        .map(thinned)
        .collect::<crate::Result<Vec<_>>>()?;
    let svgs = svgs_of_thinned(&panels)?;
    let mut csv = CSV_HEADER.to_string();
    for (i, p) in panels.iter().enumerate() {
        csv.push_str(&p.csv_rows(i + 1));
    }
    Ok((svgs, csv))
}

/// Each panel [`thinned`] and drawn, as [`render_panels`] draws it, without the CSV (for a
/// view that shows the panels only, such as the studio's page).
///
/// # Errors
/// [`crate::ReportError::Plot`] when a panel has nothing drawable.
pub fn render_panel_svgs(panels: &[Plot]) -> crate::Result<Vec<String>> {
    let panels = panels
        .iter()
        .map(thinned)
        .collect::<crate::Result<Vec<_>>>()?;
    svgs_of_thinned(&panels)
}

fn svgs_of_thinned(panels: &[Plot]) -> crate::Result<Vec<String>> {
    panels.iter().map(render_svg).collect()
}
pub use thin::{TOLERANCE_PX, thinned};

/// Decades a log axis shows below its largest value unless [`Axis::with_floor`] says otherwise.
pub const DEFAULT_LOG_DECADES: f64 = 6.0;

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
    /// Log axes: the smallest value drawn (`None`: [`DEFAULT_LOG_DECADES`] below the largest).
    pub floor: Option<f64>,
}

impl Axis {
    /// A linear axis with a data-driven range.
    pub fn linear(label: &str) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
            floor: None,
        }
    }

    /// A logarithmic axis with a data-driven range.
    pub fn log(label: &str) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Log,
            range: None,
            floor: None,
        }
    }

    /// The same axis with a fixed range.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    /// The same log axis drawing nothing below `floor` (a spectrum's numerical zeros).
    pub fn with_floor(mut self, floor: f64) -> Self {
        self.floor = Some(floor);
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

/// What a series' points are, which decides how [`thinned`] treats them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// Samples of a signal or results (a response, a table's rows): every one in view is kept.
    Samples,
    /// A curve computed at a resolution of its own (a root-locus branch, a Bode curve, a grid
    /// line): thinned to what the panel's pixels show.
    Curve,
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
    /// Samples (the default) or a curve.
    pub resolution: Resolution,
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
            resolution: Resolution::Samples,
        }
    }

    /// The same series as a [`Resolution::Curve`].
    pub fn as_curve(mut self) -> Self {
        self.resolution = Resolution::Curve;
        self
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
    /// Whether the labelled series get a legend (the caption may explain them instead).
    pub legend: bool,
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
            legend: true,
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

    /// The same plot without a legend.
    pub fn without_legend(mut self) -> Self {
        self.legend = false;
        self
    }

    /// Makes the panel a square with equal x and y units.
    pub fn square(mut self, side: u32) -> Self {
        self.size = (side, side);
        self.equal_aspect = true;
        self
    }
}

/// The header of [`Plot::csv_rows`]: one row per drawn point.
pub const CSV_HEADER: &str = "panel,x axis,y axis,series,x,y\n";

/// Significant digits of the numbers in [`Plot::csv_rows`]: a pixel of a panel is about a
/// thousandth of its axis, so six digits are a hundred times finer than the drawing.
pub const CSV_DIGITS: usize = 6;

/// `v` rounded to [`CSV_DIGITS`] significant digits, in the shortest form that reads back as
/// the rounded value (`0.12000000000000001` → `0.12`, `1.3312e-5` → `0.000013312`).
fn csv_number(v: f64) -> String {
    let rounded: f64 = format!("{v:.prec$e}", prec = CSV_DIGITS - 1)
        .parse()
        .unwrap_or(v);
    format!("{rounded}")
}

impl Plot {
    /// The panel's data as CSV rows under [`CSV_HEADER`]: the panel number, the axis names, the
    /// series and one point (a guide line is one row `guide: <label>` with the other coordinate
    /// empty). Values are written to [`CSV_DIGITS`] significant digits. Called on a
    /// [`thinned`] plot, as the report does, the rows are the points the SVG draws.
    pub fn csv_rows(&self, panel: usize) -> String {
        let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
        let prefix = format!("{panel},{},{}", quote(&self.x.label), quote(&self.y.label));
        let mut out = String::new();
        for (i, s) in self.series.iter().enumerate() {
            let name = if s.label.is_empty() {
                quote(&format!("series {}", i + 1))
            } else {
                quote(&s.label)
            };
            for (x, y) in s.x.iter().zip(&s.y) {
                out.push_str(&format!(
                    "{prefix},{name},{},{}\n",
                    csv_number(*x),
                    csv_number(*y)
                ));
            }
        }
        for g in &self.guides {
            let name = quote(&format!("guide: {}", g.label));
            let v = csv_number(g.value);
            match g.orientation {
                Orientation::Horizontal => out.push_str(&format!("{prefix},{name},,{v}\n")),
                Orientation::Vertical => out.push_str(&format!("{prefix},{name},{v},\n")),
            }
        }
        out
    }
}
