//! The block diagram of the brief's loop (its Figure 5) as SVG, drawn directly.
//!
//! r(k) → Σ → e(k) → D(z) → v(k) → ±limit → u(k) → G(z) (ZOH, amplifier, motor, encoder) → y(k),
//! with y fed back to the summing junction. Labels are given by the caller (the controller's and
//! plant's formulas as text); plotters has no block-diagram primitives, so this is plain SVG.

use crate::html::escape;

/// Text shown in the diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopDiagram {
    /// The controller, e.g. `D(z) = K (z + b)/(z + a)`.
    pub controller: String,
    /// The plant, e.g. `G(z)`, with units.
    pub plant: String,
    /// The command limit, volts.
    pub limit_v: f64,
    /// The sample period, seconds.
    pub sample_time_s: f64,
}

/// Renders the diagram as one `<svg>` element.
///
/// ```
/// use servolab_report::diagram::{LoopDiagram, render_loop_diagram};
/// let svg = render_loop_diagram(&LoopDiagram {
///     controller: "D(z)".into(), plant: "G(z)".into(), limit_v: 4.0, sample_time_s: 0.04 });
/// assert!(svg.contains("±4 V") && svg.contains("D(z)"));
/// ```
pub fn render_loop_diagram(d: &LoopDiagram) -> String {
    let mut s = String::new();
    s.push_str(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"760\" height=\"200\" viewBox=\"0 0 760 200\" \
         font-family=\"sans-serif\" font-size=\"13\">\n<defs><marker id=\"arrow\" markerWidth=\"10\" \
         markerHeight=\"8\" refX=\"9\" refY=\"4\" orient=\"auto\"><path d=\"M0,0 L10,4 L0,8 z\" \
         fill=\"#222\"/></marker></defs>\n<rect width=\"760\" height=\"200\" fill=\"white\"/>\n",
    );
    let arrow = |s: &mut String, x1: i32, y1: i32, x2: i32, y2: i32| {
        s.push_str(&format!(
            "<line x1=\"{x1}\" y1=\"{y1}\" x2=\"{x2}\" y2=\"{y2}\" stroke=\"#222\" stroke-width=\"1.5\" \
             marker-end=\"url(#arrow)\"/>\n"
        ));
    };
    let block = |s: &mut String, x: i32, w: i32, label: &str, sub: &str| {
        s.push_str(&format!(
            "<rect x=\"{x}\" y=\"55\" width=\"{w}\" height=\"50\" rx=\"4\" fill=\"#eef4fb\" stroke=\"#0072b2\"/>\n\
             <text x=\"{}\" y=\"78\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n\
             <text x=\"{}\" y=\"96\" text-anchor=\"middle\" font-size=\"11\" fill=\"#555\">{}</text>\n",
            x + w / 2,
            escape(label),
            x + w / 2,
            escape(sub)
        ));
    };
    let text = |s: &mut String, x: i32, y: i32, t: &str| {
        s.push_str(&format!(
            "<text x=\"{x}\" y=\"{y}\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n",
            escape(t)
        ));
    };
    // Reference in, summing junction.
    text(&mut s, 30, 75, "r(k)");
    arrow(&mut s, 10, 80, 68, 80);
    s.push_str("<circle cx=\"80\" cy=\"80\" r=\"12\" fill=\"white\" stroke=\"#222\"/>\n");
    text(&mut s, 80, 85, "Σ");
    text(&mut s, 62, 70, "+");
    text(&mut s, 92, 108, "−");
    arrow(&mut s, 92, 80, 140, 80);
    text(&mut s, 116, 72, "e(k)");
    block(
        &mut s,
        140,
        170,
        &d.controller,
        "controller, in the computer",
    );
    arrow(&mut s, 310, 80, 350, 80);
    text(&mut s, 330, 72, "v(k)");
    block(&mut s, 350, 80, &format!("±{} V", d.limit_v), "limit");
    arrow(&mut s, 430, 80, 470, 80);
    text(&mut s, 450, 72, "u(k)");
    block(
        &mut s,
        470,
        190,
        &d.plant,
        "ZOH · amplifier · motor · encoder",
    );
    arrow(&mut s, 660, 80, 745, 80);
    text(&mut s, 705, 72, "y(k)");
    // Feedback path.
    s.push_str(
        "<polyline points=\"700,80 700,160 80,160 80,94\" fill=\"none\" stroke=\"#222\" stroke-width=\"1.5\" \
         marker-end=\"url(#arrow)\"/>\n",
    );
    text(
        &mut s,
        390,
        180,
        &format!(
            "encoder counts fed back each sample (T = {} s)",
            d.sample_time_s
        ),
    );
    s.push_str("</svg>");
    s
}
