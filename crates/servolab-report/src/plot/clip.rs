//! Clipping lines to the axes' box and the zero-order-hold staircase.

use super::{Plot, Scale};

/// The axes' visible box, in drawing units (log10 of the value on a log axis).
#[derive(Debug, Clone, Copy)]
pub(super) struct Window {
    x: (f64, f64),
    y: (f64, f64),
    x_log: bool,
    y_log: bool,
}

impl Window {
    pub(super) fn of(plot: &Plot, x: (f64, f64), y: (f64, f64)) -> Self {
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

    /// Whether any part of the segment a–b (data units) lies inside the window.
    pub(super) fn hits(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        self.clip_segment(self.drawing_units(a), self.drawing_units(b))
            .is_some()
    }

    /// A point (data units) in pixels of a panel of `size` spanned by the window (y downwards).
    pub(super) fn pixels(&self, p: (f64, f64), (width, height): (u32, u32)) -> (f64, f64) {
        let (x, y) = self.drawing_units(p);
        (
            (x - self.x.0) / (self.x.1 - self.x.0) * f64::from(width),
            (self.y.1 - y) / (self.y.1 - self.y.0) * f64::from(height),
        )
    }

    pub(super) fn contains(&self, p: (f64, f64)) -> bool {
        let (x, y) = self.drawing_units(p);
        let eps = 1e-9 * ((self.x.1 - self.x.0).abs() + (self.y.1 - self.y.0).abs());
        x >= self.x.0 - eps && x <= self.x.1 + eps && y >= self.y.0 - eps && y <= self.y.1 + eps
    }

    /// The polyline's pieces inside the window (Liang–Barsky clipping of each segment).
    pub(super) fn clip(&self, points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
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
pub(super) fn staircase(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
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

#[cfg(test)]
mod tests {
    use super::super::Axis;
    use super::*;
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
}
