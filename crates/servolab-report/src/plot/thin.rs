//! Thinning a plot to the points that show, so that the SVG and the CSV of a figure hold the
//! same points and neither holds points nobody can see.
//!
//! A line leaves out the points that lie, with the chords around them, wholly outside the axes
//! (nothing of them is drawn). A [`Resolution::Curve`] (a root-locus branch, a Bode curve, a
//! grid line) also leaves out a point when that moves the line by less than [`TOLERANCE_PX`]:
//! every point left out since the last one kept lies that close to the chord from the last
//! kept point to the next point. [`Resolution::Samples`] (a response, a measured signal) keep
//! every sample in view. Markers outside the axes, or on the pixel of the marker before, are
//! left out; a staircase keeps every sample; points that cannot be drawn (non-finite, or below
//! a log axis's floor) are left out everywhere. The thinned plot has the original's axis ranges and
//! log floors fixed, so it is drawn on exactly the same axes.
//!
//! ```
//! use servolab_report::plot::{Axis, Plot, Series, thinned};
//! // 1001 points on a straight line across 720 px: a few draw the same line (at most 128 are
//! // left out in a row, which bounds the work).
//! let x: Vec<f64> = (0..=1000).map(f64::from).collect();
//! let plot = Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)"))
//!     .with_series(Series::line("y", x.clone(), x).as_curve());
//! let thin = thinned(&plot).unwrap();
//! assert_eq!(thin.series[0].x, [0.0, 129.0, 258.0, 387.0, 516.0, 645.0, 774.0, 903.0, 1000.0]);
//! assert_eq!(thin.x.range, Some((-50.0, 1050.0)));
//! ```

use super::clip::Window;
use super::render::{drawable_points, floors, ranges};
use super::{Plot, Resolution, Scale, Style};
use crate::error::Result;

/// How far a thinned line may be from the original, in pixels of the whole panel (the axes
/// are smaller than the panel, so on screen the distance is smaller still).
pub const TOLERANCE_PX: f64 = 0.4;

/// At most this many points in a row are left out (bounds the work per point).
const MAX_SKIPPED: usize = 128;

/// The plot with its series thinned (module doc) and its ranges and log floors fixed.
///
/// # Errors
/// [`crate::ReportError::Plot`] when an axis has no drawable data (as [`super::render_svg`]).
pub fn thinned(plot: &Plot) -> Result<Plot> {
    let (x, y) = ranges(plot)?;
    let fl = floors(plot);
    let window = Window::of(plot, x, y);
    let mut out = plot.clone();
    out.x.range = Some(x);
    out.y.range = Some(y);
    if plot.x.scale == Scale::Log {
        out.x.floor = Some(fl.0);
    }
    if plot.y.scale == Scale::Log {
        out.y.floor = Some(fl.1);
    }
    for s in &mut out.series {
        let points = drawable_points(plot, fl, s);
        let kept = match s.style {
            Style::Points(_) => thin_markers(&window, plot.size, points),
            Style::Steps => points,
            Style::Line | Style::Dashed | Style::Faint => thin_line(
                &window,
                plot.size,
                &points,
                s.resolution == Resolution::Curve,
            ),
        };
        (s.x, s.y) = kept.into_iter().unzip();
    }
    Ok(out)
}

/// The markers inside the window, each at least [`TOLERANCE_PX`] from the one kept before.
fn thin_markers(window: &Window, size: (u32, u32), points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut last: Option<(f64, f64)> = None;
    points
        .into_iter()
        .filter(|&p| {
            let at = window.pixels(p, size);
            let shows = window.contains(p)
                && last.is_none_or(|l| (l.0 - at.0).hypot(l.1 - at.1) > TOLERANCE_PX);
            if shows {
                last = Some(at);
            }
            shows
        })
        .collect()
}

/// The points of a polyline that show (module doc), the first and last always; those close to
/// a chord are left out only when `dense` (a curve).
fn thin_line(
    window: &Window,
    size: (u32, u32),
    points: &[(f64, f64)],
    dense: bool,
) -> Vec<(f64, f64)> {
    let Some(&last) = points.last() else {
        return Vec::new();
    };
    let px: Vec<(f64, f64)> = points.iter().map(|&p| window.pixels(p, size)).collect();
    let mut kept = vec![points[0]];
    let mut anchor = 0;
    // Whether every point left out since the anchor went because it is out of sight: then the
    // original polyline from the anchor on is wholly outside, and so is each chord tried.
    let mut unseen_run = true;
    for i in 1..points.len().saturating_sub(1) {
        let (a, p, b) = (points[anchor], points[i], points[i + 1]);
        if unseen_run && !window.hits(a, p) && !window.hits(p, b) && !window.hits(a, b) {
            continue;
        }
        // Squared distances: the test runs up to MAX_SKIPPED times per point, and a square
        // root per test was most of a root locus's drawing time.
        let close = dense
            && i - anchor <= MAX_SKIPPED
            && (anchor + 1..=i).all(|j| {
                squared_distance_to_segment(px[j], px[anchor], px[i + 1])
                    <= TOLERANCE_PX * TOLERANCE_PX
            });
        if close {
            unseen_run = false;
            continue;
        }
        kept.push(p);
        anchor = i;
        unseen_run = true;
    }
    if points.len() > 1 {
        kept.push(last);
    }
    kept
}

/// The squared distance from `p` to the segment a–b.
fn squared_distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let length2 = dx * dx + dy * dy;
    let t = if length2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (p.0 - a.0 - t * dx, p.1 - a.1 - t * dy);
    ex * ex + ey * ey
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Axis, Series};

    /// The distance from `p` to the nearest segment of a polyline.
    fn distance_to_polyline(p: (f64, f64), line: &[(f64, f64)]) -> f64 {
        line.windows(2)
            .map(|w| squared_distance_to_segment(p, w[0], w[1]).sqrt())
            .fold(f64::INFINITY, f64::min)
    }

    /// Every point left out lies within the tolerance of the thinned line (in the panel's
    /// pixels), unless it and its neighbours are outside the axes; a wiggly curve that runs out
    /// of the view and back keeps few points.
    #[test]
    fn left_out_points_are_on_the_kept_line_or_out_of_sight() {
        let t: Vec<f64> = (0..4000).map(|i| f64::from(i) * 0.005).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| 3.0 * (t * 1.3).sin() + 0.2 * (t * 7.0).cos())
            .collect();
        let plot = Plot::new(
            Axis::linear("t (s)").with_range(0.0, 20.0),
            Axis::linear("y (V)").with_range(-2.0, 2.0),
        )
        .with_series(Series::line("y", t.clone(), y.clone()).as_curve());
        let thin = thinned(&plot).unwrap();
        let (x_range, y_range) = (thin.x.range.unwrap(), thin.y.range.unwrap());
        let window = Window::of(&plot, x_range, y_range);
        let kept: Vec<(f64, f64)> = thin.series[0]
            .x
            .iter()
            .copied()
            .zip(thin.series[0].y.iter().copied())
            .collect();
        assert!(kept.len() < 1000, "{} of 4000 points kept", kept.len());
        assert_eq!(kept[0], (t[0], y[0]));
        assert_eq!(*kept.last().unwrap(), (t[3999], y[3999]));
        let kept_px: Vec<(f64, f64)> = kept.iter().map(|&p| window.pixels(p, plot.size)).collect();
        let points: Vec<(f64, f64)> = t.iter().copied().zip(y.iter().copied()).collect();
        let mut out_of_sight = 0;
        for (i, &p) in points.iter().enumerate() {
            let d = distance_to_polyline(window.pixels(p, plot.size), &kept_px);
            if d > TOLERANCE_PX + 1e-9 {
                // Then nothing around it is drawn.
                let before = points[i.saturating_sub(1)];
                let after = points[(i + 1).min(points.len() - 1)];
                assert!(
                    !window.hits(before, p) && !window.hits(p, after),
                    "point {i} {p:?} is {d} px off the thinned line and in sight"
                );
                out_of_sight += 1;
            }
        }
        assert!(
            out_of_sight > 100,
            "the curve leaves the view: {out_of_sight}"
        );
    }

    /// Samples keep every one in view, although these lie on one straight line.
    #[test]
    fn a_sampled_signal_keeps_its_samples_in_view() {
        let x: Vec<f64> = (0..=3000).map(|i| f64::from(i) / 10.0).collect();
        let plot = Plot::new(
            Axis::linear("t (s)").with_range(0.0, 200.0),
            Axis::linear("y (counts)"),
        )
        .with_series(Series::line("y", x.clone(), x.clone()));
        let thin = thinned(&plot).unwrap();
        // 0 … 200, the first point beyond the edge (where the line leaves the axes) and the
        // last point: 2003 of 3001.
        let expected: Vec<f64> = x[..=2001].iter().copied().chain([300.0]).collect();
        assert_eq!(thin.series[0].x, expected);
    }

    /// Markers outside the axes, on the pixel of the one before, and undrawable points go; a
    /// staircase keeps every sample.
    #[test]
    fn markers_and_staircases() {
        let plot = Plot::new(
            Axis::linear("x (s)").with_range(0.0, 1.0),
            Axis::linear("y (V)").with_range(0.0, 1.0),
        )
        .with_series(
            Series::line(
                "m",
                vec![0.5, 2.0, f64::NAN, 0.25],
                vec![0.5, 0.5, 0.5, 0.75],
            )
            .styled(Style::Points(crate::plot::Marker::Cross)),
        )
        .with_series(
            Series::line("u", vec![0.0, 0.1, 0.2, 0.3], vec![0.5, 0.5, 0.5, 0.5])
                .styled(Style::Steps),
        );
        let thin = thinned(&plot).unwrap();
        assert_eq!(thin.series[0].x, vec![0.5, 0.25]);
        assert_eq!(thin.series[1].x, vec![0.0, 0.1, 0.2, 0.3]);
    }

    /// A log axis keeps its floor: a numerical zero is not drawn and does not move the floor.
    #[test]
    fn log_floors_are_fixed() {
        let x: Vec<f64> = (1..=50).map(f64::from).collect();
        let mut y: Vec<f64> = x.iter().map(|v| 100.0 / v).collect();
        y[10] = 1e-14;
        let plot = Plot::new(Axis::log("ω (rad/s)"), Axis::log("|R| (counts)"))
            .with_series(Series::line("r", x, y));
        let thin = thinned(&plot).unwrap();
        let floor = thin.y.floor.unwrap();
        assert!(
            (floor / 1e-4 - 1.0).abs() < 1e-12,
            "six decades below 100: {floor}"
        );
        assert!(!thin.series[0].y.contains(&1e-14));
        assert_eq!(ranges(&thin).unwrap(), ranges(&plot).unwrap());
    }
}
