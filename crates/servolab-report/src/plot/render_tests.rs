//! Tests of the SVG renderer (`render.rs`).

use super::*;
use crate::plot::{Axis, Series};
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
            floor: None,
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

/// A line inside the window stays one piece, although the end of a clipped segment,
/// a + 1·(b − a), need not be the next segment's start b bit for bit.
#[test]
fn equal_aspect_makes_square_ranges() {
    let plot = Plot::new(Axis::linear("Re z"), Axis::linear("Im z"))
        .with_series(Series::line("", vec![-1.0, 1.0], vec![-0.2, 0.2]))
        .square(400);
    let (x, y) = ranges(&plot).unwrap();
    assert!(((x.1 - x.0) - (y.1 - y.0)).abs() < 1e-12);
}

/// The Fourier plot's defect: one numerical zero (1e-14) among values near 1e2 squashed the
/// data. The floor keeps it out, the axis spans whole decades, and every tick label is a
/// decade that reads back as a number.
#[test]
fn log_axes_have_a_floor_and_decade_labels() {
    let x: Vec<f64> = (1..=40).map(f64::from).collect();
    let mut y: Vec<f64> = x.iter().map(|v| 300.0 / (v * v)).collect();
    y[20] = 1e-14;
    let plot = Plot::new(Axis::log("f (Hz)"), Axis::log("|R| (counts·s)"))
        .with_series(Series::line("r", x, y));
    let (_, (lo, hi)) = ranges(&plot).unwrap();
    assert!(
        (lo / 0.1 - 1.0).abs() < 1e-8 && (hi / 1000.0 - 1.0).abs() < 1e-8,
        "0.1875 … 300 in whole decades: {lo} … {hi}"
    );
    let svg = render_svg(&plot).unwrap();
    let labels = crate::plot::svg::text_elements(&svg);
    for decade in ["10⁻¹", "1", "10", "100", "10³"] {
        assert!(
            labels.iter().any(|(t, _)| t == decade),
            "{decade}: {labels:?}"
        );
    }
    for (text, size) in &labels {
        assert!(*size >= 11.0, "{text} at {size} px");
    }
}

/// Large values move their power of ten into the axis name instead of `500000.0`.
#[test]
fn large_linear_ticks_share_a_power_of_ten() {
    let plot = Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)")).with_series(
        Series::line("y", vec![0.0, 10.0, 20.0], vec![0.0, 250_000.0, 510_000.0]),
    );
    let svg = render_svg(&plot).unwrap();
    let labels = crate::plot::svg::text_elements(&svg);
    assert!(
        labels.iter().any(|(t, _)| t == "y (10³ counts)"),
        "{labels:?}"
    );
    assert!(labels.iter().any(|(t, _)| t == "500"), "{labels:?}");
    assert!(!svg.contains("500000"));
}

/// The legend goes where the data are not: a line along the top puts it at the bottom.
#[test]
fn the_legend_avoids_the_data() {
    let x: Vec<f64> = (0..100).map(f64::from).collect();
    let top: Vec<f64> = x.iter().map(|_| 10.0).collect();
    let mut low = vec![f64::NAN; 100];
    low[0] = 0.0;
    let plot = Plot::new(Axis::linear("x (s)"), Axis::linear("y (V)"))
        .with_series(Series::line("a long legend entry", x.clone(), top))
        .with_series(Series::line("", x, low).styled(Style::Points(Marker::Dot)));
    let svg = render_svg(&plot).unwrap();
    let legend_y = crate::plot::svg::text_elements_at(&svg)
        .into_iter()
        .find(|(t, _)| t == "a long legend entry")
        .map(|(_, y)| y)
        .unwrap();
    assert!(
        legend_y > plot.size.1 as f64 / 2.0,
        "legend at y = {legend_y}"
    );
}

/// A path's vertices, pixels.
type Vertices = Vec<(f64, f64)>;
/// A box: left, top, right, bottom, pixels.
type PixelBox = (f64, f64, f64, f64);

/// The vertices of the paths drawn in `colour` (one list a path) and the legend's box (its
/// translucent background), from the SVG text.
fn vertices_and_legend(svg: &str, colour: &str) -> (Vec<Vertices>, PixelBox) {
    let attribute = |element: &str, name: &str| -> f64 {
        let start = element.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        let rest = &element[start..];
        rest[..rest.find('"').unwrap()].parse().unwrap()
    };
    let mut vertices = Vec::new();
    for element in svg.split('<').filter(|e| e.starts_with("path")) {
        if !element.contains(&format!("stroke=\"{colour}\"")) {
            continue;
        }
        let d_start = element.find(" d=\"").unwrap() + 4;
        let d = &element[d_start..d_start + element[d_start..].find('"').unwrap()];
        let points = d.split(['M', 'L', ' ']).filter(|p| !p.is_empty());
        vertices.push(
            points
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect(),
        );
    }
    let legend = svg
        .split('<')
        .find(|e| e.starts_with("rect") && e.contains("opacity=\"0.7\""))
        .expect("a legend");
    let (x, y) = (attribute(legend, "x"), attribute(legend, "y"));
    let (w, h) = (attribute(legend, "width"), attribute(legend, "height"));
    (vertices, (x, y, x + w, y + h))
}

/// A curve through every corner (two periods of a sine over the whole axis) leaves the legend
/// no clear corner: the vertical axis widens and no vertex of the curve is under the legend.
/// Before the widening the legend covered the curve (the check fails without it).
#[test]
fn the_legend_gets_room_where_every_corner_has_data() {
    let x: Vec<f64> = (0..=200).map(|i| f64::from(i) * 0.025).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|t| 250.0 * (std::f64::consts::TAU * t / 2.5 + 0.6).sin())
        .collect();
    let plot = Plot::new(Axis::linear("t (s)"), Axis::linear("e (counts)"))
        .with_series(Series::line("predicted", x.clone(), y.clone()).colored(0))
        .with_series(Series::line("lab", x, y.iter().map(|v| -0.8 * v).collect()).colored(1))
        .sized(310, 240);
    let svg = render_svg(&plot).unwrap();
    let (mut paths, (x0, y0, x1, y1)) = vertices_and_legend(&svg, "#0072B2");
    paths.extend(vertices_and_legend(&svg, "#D55E00").0);
    let inside = |&(x, y): &(f64, f64)| x > x0 && x < x1 && y > y0 && y < y1;
    // The legend's own sample lines are drawn in the series' colours, inside its box.
    paths.retain(|p| !p.iter().all(inside));
    let vertices: Vec<(f64, f64)> = paths.concat();
    assert!(vertices.len() > 100, "{} vertices", vertices.len());
    let under: Vec<_> = vertices.iter().filter(|v| inside(v)).collect();
    assert!(
        under.is_empty(),
        "under the legend {:?}: {under:?}",
        (x0, y0, x1, y1)
    );
    // The data keep at least half the height: the range at most doubles.
    let (_, (lo, hi)) = ranges(&plot).unwrap();
    assert!(hi - lo <= 2.0 * 1.1 * 2.0 * 250.0, "{lo}..{hi}");
    assert!(hi - lo > 1.1 * 2.0 * 250.0, "{lo}..{hi}: not widened");
}

/// Two vertical guides close together: the first one's label goes to the left of its line
/// rather than across the second line (the spectrum's "suggested" and "high" lines).
#[test]
fn a_guide_label_does_not_cross_another_guide() {
    let x: Vec<f64> = (1..=100).map(|i| f64::from(i) * 0.1).collect();
    let label = "suggested = target ωn 10.4 rad/s";
    let plot = Plot::new(Axis::log("f (Hz)"), Axis::log("|R(f)| (counts·s)"))
        .with_series(Series::line(
            "",
            x.clone(),
            x.iter().map(|f| 1.0 / f).collect(),
        ))
        .with_guide(Orientation::Vertical, 1.66, label)
        .with_guide(Orientation::Vertical, 4.36, "high 27.4 rad/s")
        .sized(940, 320);
    let svg = render_svg(&plot).unwrap();
    let text_x = |wanted: &str| -> f64 {
        let element = svg
            .split('<')
            .find(|e| {
                e.starts_with("text") && e.split_once('>').is_some_and(|(_, t)| t.trim() == wanted)
            })
            .unwrap();
        let start = element.find(" x=\"").unwrap() + 4;
        element[start..start + element[start..].find('"').unwrap()]
            .parse()
            .unwrap()
    };
    // The lines' pixel columns, from the dashed paths' first vertex.
    let columns: Vec<f64> = svg
        .split('<')
        .filter(|e| e.starts_with("path") && e.contains("stroke=\"#962828\""))
        .flat_map(|e| {
            let start = e.find(" d=\"M").unwrap() + 5;
            let d = &e[start..];
            d.split(['M', 'L', ' '])
                .filter_map(|p| p.split_once(',').map(|(x, _)| x.parse::<f64>().unwrap()))
                .collect::<Vec<_>>()
        })
        .collect();
    let (first, second) = (
        columns.iter().copied().fold(f64::INFINITY, f64::min),
        columns.iter().copied().fold(0.0, f64::max),
    );
    let start = text_x(label);
    let end = start + 6.5 * label.chars().count() as f64;
    assert!(
        end < second || start > second,
        "'{label}' spans {start}..{end}, across the line at {second}"
    );
    assert!(
        end <= first,
        "on the left of its own line at {first}: {start}..{end}"
    );
}
