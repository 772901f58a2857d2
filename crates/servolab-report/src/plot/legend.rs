//! Where the legend goes: the corner of the plotting area with the least data under it, and,
//! when every corner has data under it, room made for it by widening the vertical axis, so the
//! legend sits where no series is.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use super::render::{Chart, drawable, drawable_points};
use super::{Orientation, Plot, Scale, Style};

/// A legend box's place: which corner, and its top-left pixel.
type Candidate = (SeriesLabelPosition, (i32, i32));

/// The legend's box size in pixels for the plot's labelled series, an estimate on the large
/// side.
fn legend_size(plot: &Plot) -> (i32, i32) {
    let labels: Vec<&str> = plot
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| s.label.as_str())
        .collect();
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    // As plotters draws it at 11 px text: about 6.4 px a character beside a 50 px sample line
    // and padding, 17.5 px an entry (measured on the report's SVG), rounded up.
    (
        52 + (6.4 * longest as f64) as i32,
        18 * labels.len() as i32 + 14,
    )
}

/// The six places a legend may go, in order of preference.
fn candidates<X, Y>(plot: &Plot, chart: &Chart<'_, '_, X, Y>) -> Vec<Candidate>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (w, h) = legend_size(plot);
    let r = chart.plotting_area().get_pixel_range();
    let ((x0, y0), (x1, y1)) = ((r.0.start, r.1.start), (r.0.end, r.1.end));
    let xm = (x0 + x1 - w) / 2;
    vec![
        (SeriesLabelPosition::UpperRight, (x1 - w, y0)),
        (SeriesLabelPosition::UpperLeft, (x0, y0)),
        (SeriesLabelPosition::LowerRight, (x1 - w, y1 - h)),
        (SeriesLabelPosition::LowerLeft, (x0, y1 - h)),
        (SeriesLabelPosition::UpperMiddle, (xm, y0)),
        (SeriesLabelPosition::LowerMiddle, (xm, y1 - h)),
    ]
}

fn is_upper(p: &SeriesLabelPosition) -> bool {
    matches!(
        p,
        SeriesLabelPosition::UpperRight
            | SeriesLabelPosition::UpperLeft
            | SeriesLabelPosition::UpperMiddle
    )
}

/// The corner whose legend-sized box covers the fewest data points (ties: the first listed).
pub(super) fn legend_corner<X, Y>(
    plot: &Plot,
    fl: (f64, f64),
    chart: &Chart<'_, '_, X, Y>,
) -> SeriesLabelPosition
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (w, h) = legend_size(plot);
    let mut pixels = data_pixels(plot, fl, chart);
    pixels.extend(vertical_guide_pixels(plot, fl, chart));
    let covered = |(cx, cy): (i32, i32)| {
        pixels
            .iter()
            .filter(|&&(px, py)| px >= cx && px <= cx + w && py >= cy && py <= cy + h)
            .count()
    };
    candidates(plot, chart)
        .into_iter()
        .min_by_key(|&(_, at)| covered(at))
        .map_or(SeriesLabelPosition::UpperRight, |(p, _)| p)
}

/// How far the data reach into a legend's box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Room {
    /// Whether the box is at the top of the axes (else at the bottom).
    pub top: bool,
    /// How far the deepest data point is inside the box, pixels.
    pub depth_px: i32,
    /// The box's height, pixels.
    pub box_px: i32,
    /// The plotting area's height, pixels.
    pub height_px: i32,
}

/// The room a legend needs, for the candidate the data intrude on least. `None` when a
/// candidate is clear (vertical guide lines aside: no range moves them out of a box).
pub(super) fn legend_intrusion<X, Y>(
    plot: &Plot,
    fl: (f64, f64),
    chart: &Chart<'_, '_, X, Y>,
) -> Option<Room>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (w, h) = legend_size(plot);
    let pixels = data_pixels(plot, fl, chart);
    let r = chart.plotting_area().get_pixel_range();
    let height = r.1.end - r.1.start;
    let depth = |(p, (cx, cy)): &Candidate| {
        let under = pixels
            .iter()
            .filter(|&&(px, py)| px >= *cx && px <= cx + w && py >= *cy && py <= cy + h);
        if is_upper(p) {
            under.map(|&(_, py)| cy + h - py).max().unwrap_or(0)
        } else {
            under.map(|&(_, py)| py - cy).max().unwrap_or(0)
        }
    };
    let best = candidates(plot, chart).into_iter().min_by_key(depth)?;
    match depth(&best) {
        0 => None,
        d => Some(Room {
            top: is_upper(&best.0),
            depth_px: d,
            box_px: h,
            height_px: height,
        }),
    }
}

/// The vertical range widened so that the data in a legend's box move out of it, the range
/// growing by at most as much again. A log axis keeps whole decades.
pub(super) fn widened((lo, hi): (f64, f64), scale: Scale, room: Room) -> (f64, f64) {
    let Room {
        top,
        depth_px,
        box_px,
        height_px,
    } = room;
    // The deepest point, box − depth from the legend's edge of the axes, moves to
    // (box − depth)(1 − f) + f·height when the span grows to span/(1 − f): clear of the box
    // with an 8 px gap when f = (depth + 8)/(height − box + depth).
    let fraction =
        (f64::from(depth_px + 8) / f64::from((height_px - box_px + depth_px).max(1))).min(0.5);
    let grow = fraction / (1.0 - fraction);
    match (scale, top) {
        (Scale::Linear, true) => (lo, hi + (hi - lo) * grow),
        (Scale::Linear, false) => (lo - (hi - lo) * grow, hi),
        // Whole decades (the ends carry the same hair of slack as `pad`'s).
        (Scale::Log, true) => {
            let b = hi.log10() + (hi / lo).log10() * grow;
            (lo, 10f64.powf((b - 1e-6).ceil()) * (1.0 + 1e-9))
        }
        (Scale::Log, false) => {
            let a = lo.log10() - (hi / lo).log10() * grow;
            (10f64.powf((a + 1e-6).floor()) * (1.0 - 1e-9), hi)
        }
    }
}

/// The pixels of a legend's obstacles that a wider vertical range moves: the data (lines every
/// 6 px along them), the horizontal guide lines and every guide's label.
fn data_pixels<X, Y>(plot: &Plot, fl: (f64, f64), chart: &Chart<'_, '_, X, Y>) -> Vec<(i32, i32)>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let mut pixels = guide_line_pixels(plot, fl, chart, Orientation::Horizontal);
    for s in &plot.series {
        let drawn: Vec<(i32, i32)> = drawable_points(plot, fl, s)
            .into_iter()
            .map(|p| chart.backend_coord(&p))
            .collect();
        pixels.extend(drawn.first());
        for pair in drawn.windows(2) {
            // A line counts along its length (a thinned line keeps only its corners).
            let [(x0, y0), (x1, y1)] =
                [pair[0], pair[1]].map(|(x, y)| (f64::from(x), f64::from(y)));
            let steps = match s.style {
                Style::Points(_) => 1,
                _ => ((x1 - x0).abs().max((y1 - y0).abs()) / 6.0).clamp(1.0, 200.0) as i32,
            };
            pixels.extend((1..=steps).map(|k| {
                let f = f64::from(k) / f64::from(steps);
                ((x0 + f * (x1 - x0)) as i32, (y0 + f * (y1 - y0)) as i32)
            }));
        }
    }
    // The guides' labels (placed as `draw_guides` places them), a point every 6 px along each.
    for (g, (dx, dy), length) in super::render::guide_labels(plot, chart) {
        let at = match g.orientation {
            Orientation::Horizontal => (xr.start, g.value),
            Orientation::Vertical => (g.value, yr.end),
        };
        let (px, py) = chart.backend_coord(&at);
        pixels.extend((0..=length / 6).map(|i| (px + dx + 6 * i, py + dy + 6)));
    }
    pixels
}

/// The vertical guide lines, ten points along each.
fn vertical_guide_pixels<X, Y>(
    plot: &Plot,
    fl: (f64, f64),
    chart: &Chart<'_, '_, X, Y>,
) -> Vec<(i32, i32)>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    guide_line_pixels(plot, fl, chart, Orientation::Vertical)
}

/// Ten points along each guide line of one orientation.
fn guide_line_pixels<X, Y>(
    plot: &Plot,
    fl: (f64, f64),
    chart: &Chart<'_, '_, X, Y>,
    orientation: Orientation,
) -> Vec<(i32, i32)>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let (xr, yr) = (&xr, &yr);
    let along = |r: &std::ops::Range<f64>, scale: Scale, f: f64| match scale {
        Scale::Log => r.start * (r.end / r.start).powf(f),
        Scale::Linear => r.start + f * (r.end - r.start),
    };
    plot.guides
        .iter()
        .filter(|g| g.orientation == orientation)
        .flat_map(|g| {
            (0..=10).map(move |i| {
                let f = f64::from(i) / 10.0;
                match g.orientation {
                    Orientation::Horizontal => (along(xr, plot.x.scale, f), g.value),
                    Orientation::Vertical => (g.value, along(yr, plot.y.scale, f)),
                }
            })
        })
        .filter(|&(x, y)| drawable(plot, fl, x, y))
        .map(|p| chart.backend_coord(&p))
        .collect()
}
