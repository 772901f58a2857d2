//! SVG text after plotters: compaction, and several panels as one standalone file.
//!
//! plotters writes every grid line as its own `<line>` and every dash as its own `<polyline>`,
//! with default attributes spelled out. [`compact`] merges runs of consecutive strokes that share
//! their attributes into one `<path>` (drawing order is kept, so the picture is the same) and
//! drops `opacity="1"`; it shrinks a typical panel to about a third. [`stack`] lays panels out
//! as one SVG document, the way a figure shows them, for `figures/NN-name.svg`.
//!
//! ```
//! use servolab_report::plot::svg::compact;
//! let svg = "<svg>\n<line opacity=\"1\" stroke=\"#000\" x1=\"0\" y1=\"0\" x2=\"5\" y2=\"0\"/>\n\
//!            <line opacity=\"1\" stroke=\"#000\" x1=\"0\" y1=\"2\" x2=\"5\" y2=\"2\"/>\n</svg>\n";
//! assert_eq!(compact(svg), "<svg>\n<path fill=\"none\" stroke=\"#000\" d=\"M0,0L5,0M0,2L5,2\"/>\n</svg>\n");
//! ```

/// Merges consecutive `<line>`/`<polyline>` strokes with equal attributes into one `<path>`.
pub fn compact(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len() / 2);
    let mut run: Option<(String, String)> = None; // (attributes, path data)
    let flush = |run: &mut Option<(String, String)>, out: &mut String| {
        if let Some((attributes, d)) = run.take() {
            out.push_str(&format!("<path fill=\"none\"{attributes} d=\"{d}\"/>\n"));
        }
    };
    for line in svg.lines() {
        let line = line.replace(" opacity=\"1\"", "");
        match stroke(&line) {
            Some((attributes, d)) => match &mut run {
                Some((a, data)) if *a == attributes => data.push_str(&d),
                _ => {
                    flush(&mut run, &mut out);
                    run = Some((attributes, d));
                }
            },
            None => {
                flush(&mut run, &mut out);
                out.push_str(&line);
                out.push('\n');
            }
        }
    }
    flush(&mut run, &mut out);
    out
}

/// A `<line>` or `<polyline>` element as (its other attributes, path data), else `None`.
fn stroke(line: &str) -> Option<(String, String)> {
    let body = line.trim();
    let (tag, rest) = body.split_once(' ')?;
    let rest = rest.strip_suffix("/>")?;
    let mut attributes = String::new();
    let mut values: Vec<(&str, &str)> = Vec::new();
    for part in rest.split_inclusive("\" ") {
        let (name, value) = part.trim().split_once("=\"")?;
        let value = value.trim_end().strip_suffix('"')?;
        match name {
            "x1" | "y1" | "x2" | "y2" | "points" => values.push((name, value)),
            "fill" if value == "none" => {}
            _ => attributes.push_str(&format!(" {name}=\"{value}\"")),
        }
    }
    let get = |key: &str| values.iter().find(|(n, _)| *n == key).map(|(_, v)| *v);
    let d = match tag {
        "<line" => format!(
            "M{},{}L{},{}",
            get("x1")?,
            get("y1")?,
            get("x2")?,
            get("y2")?
        ),
        "<polyline" => {
            let points = get("points")?.trim();
            let (first, others) = points.split_once(' ').unwrap_or((points, ""));
            if others.is_empty() {
                format!("M{first}")
            } else {
                format!("M{first}L{others}")
            }
        }
        _ => return None,
    };
    Some((attributes, d))
}

/// The `(width, height)` of a panel from its opening tag.
pub fn size(panel: &str) -> Option<(u32, u32)> {
    let open = &panel[..panel.find('>')?];
    let attribute = |name: &str| -> Option<u32> {
        let start = open.find(&format!(" {name}=\""))? + name.len() + 3;
        open[start..].split('"').next()?.parse().ok()
    };
    Some((attribute("width")?, attribute("height")?))
}

/// The panel's content: everything between its opening and closing tags.
pub fn content(panel: &str) -> &str {
    let start = panel.find('>').map_or(0, |i| i + 1);
    let end = panel.rfind("</svg>").unwrap_or(panel.len());
    &panel[start..end.max(start)]
}

/// Panels laid out `columns` to a row (rows as tall as their tallest panel) in one standalone
/// SVG document.
pub fn stack(panels: &[String], columns: usize) -> String {
    let columns = columns.max(1);
    let sizes: Vec<(u32, u32)> = panels.iter().map(|p| size(p).unwrap_or((0, 0))).collect();
    let mut body = String::new();
    let (mut width, mut y) = (0u32, 0u32);
    for (row, chunk) in panels.chunks(columns).enumerate() {
        let row_sizes = &sizes[row * columns..row * columns + chunk.len()];
        let mut x = 0;
        for (panel, &(w, h)) in chunk.iter().zip(row_sizes) {
            body.push_str(&format!(
                "<svg x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">{}</svg>\n",
                content(panel)
            ));
            x += w;
        }
        width = width.max(x);
        y += row_sizes.iter().map(|s| s.1).max().unwrap_or(0);
    }
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg width=\"{width}\" height=\"{y}\" \
         viewBox=\"0 0 {width} {y}\" xmlns=\"http://www.w3.org/2000/svg\">\n{body}</svg>\n"
    )
}

/// Every `<text>` element of an SVG as (its text, its font size in px), in document order.
pub fn text_elements(svg: &str) -> Vec<(String, f64)> {
    texts(svg)
        .into_iter()
        .map(|(open, text)| (text, attribute(open, "font-size").unwrap_or(0.0)))
        .collect()
}

/// Every `<text>` element as (its text, its `y` in px).
pub fn text_elements_at(svg: &str) -> Vec<(String, f64)> {
    texts(svg)
        .into_iter()
        .map(|(open, text)| (text, attribute(open, "y").unwrap_or(f64::NAN)))
        .collect()
}

fn texts(svg: &str) -> Vec<(&str, String)> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        let after = &rest[start..];
        let Some(open_end) = after.find('>') else {
            break;
        };
        let Some(close) = after.find("</text>") else {
            break;
        };
        let text = after[open_end + 1..close]
            .trim()
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&#39;", "'")
            .replace("&amp;", "&");
        out.push((&after[..open_end], text));
        rest = &after[close..];
    }
    out
}

fn attribute(open: &str, name: &str) -> Option<f64> {
    let start = open.find(&format!(" {name}=\""))? + name.len() + 3;
    open[start..].split('"').next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_only_equal_neighbours_and_keeps_order() {
        let svg = "<svg>\n\
            <line opacity=\"1\" stroke=\"#EEE\" stroke-width=\"1\" x1=\"1\" y1=\"2\" x2=\"1\" y2=\"9\"/>\n\
            <polyline fill=\"none\" opacity=\"1\" stroke=\"#EEE\" stroke-width=\"1\" points=\"0,0 3,4 5,6 \"/>\n\
            <text x=\"1\">a</text>\n\
            <polyline fill=\"none\" opacity=\"1\" stroke=\"#F00\" stroke-width=\"2\" points=\"7,7 8,8\"/>\n\
            </svg>\n";
        assert_eq!(
            compact(svg),
            "<svg>\n\
             <path fill=\"none\" stroke=\"#EEE\" stroke-width=\"1\" d=\"M1,2L1,9M0,0L3,4 5,6\"/>\n\
             <text x=\"1\">a</text>\n\
             <path fill=\"none\" stroke=\"#F00\" stroke-width=\"2\" d=\"M7,7L8,8\"/>\n\
             </svg>\n"
        );
    }

    #[test]
    fn stacked_panels_keep_their_content() {
        let a =
            "<svg width=\"10\" height=\"5\" viewBox=\"0 0 10 5\" xmlns=\"x\">A</svg>".to_string();
        let b =
            "<svg width=\"20\" height=\"7\" viewBox=\"0 0 20 7\" xmlns=\"x\">B</svg>".to_string();
        assert_eq!(size(&b), Some((20, 7)));
        let two = stack(&[a.clone(), b.clone()], 2);
        assert!(two.contains("width=\"30\" height=\"7\""), "{two}");
        assert!(two.contains(
            "<svg x=\"10\" y=\"0\" width=\"20\" height=\"7\" viewBox=\"0 0 20 7\">B</svg>"
        ));
        let one = stack(&[a, b], 1);
        assert!(one.contains("width=\"20\" height=\"12\""), "{one}");
        assert!(one.contains("<svg x=\"0\" y=\"5\""));
    }
}
