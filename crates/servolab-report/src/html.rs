//! A small HTML document model rendered to one self-contained page.
//!
//! A [`Document`] is a title, a lead paragraph, an optional summary shown before the table of
//! contents, and [`Section`]s of [`Block`]s (paragraphs, lists, tables, numbered figures of inline
//! SVG panels with a one-line caption, preformatted text, collapsible [`Block::Details`]).
//! Rendering escapes all text, inlines the style sheet and references nothing outside the page, so
//! the file can be mailed, archived or printed as it is (A4, each section on a new page, no figure
//! cut across pages). Sections get stable ids for the table of contents.
//!
//! ```
//! use servolab_report::html::{Block, Document, Section};
//! let mut doc = Document::new("Report <draft>");
//! doc.sections.push(Section::new("intro", "Introduction", vec![Block::Paragraph("a & b".into())]));
//! let page = doc.render();
//! assert!(page.contains("Report &lt;draft&gt;") && page.contains("a &amp; b"));
//! ```

/// A table: header, rows of cells, and a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column headings.
    pub header: Vec<String>,
    /// Rows; each as long as the header.
    pub rows: Vec<Vec<String>>,
    /// One line under the table.
    pub caption: String,
}

/// A figure: one or more SVG panels in rows, with a number, a one-line caption and the name of
/// the file that holds it too.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Complete `<svg>` elements (trusted markup produced by [`crate::plot`]).
    pub panels: Vec<String>,
    /// Panels to a row; a row fills the page width, each panel in proportion to its own width.
    pub columns: usize,
    /// The figure's number (its caption starts "Figure n.").
    pub number: usize,
    /// The caption.
    pub caption: String,
    /// Relative path of the figure's own files without the extension (`figures/07-lead-bode`);
    /// empty for none.
    pub file_stem: String,
    /// Whether a `.csv` with the figure's data sits beside the `.svg`.
    pub has_data: bool,
}

/// A piece of a section.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of plain text.
    Paragraph(String),
    /// A table.
    Table(Table),
    /// A figure.
    Figure(Figure),
    /// Monospaced text (formulas, controller files).
    Preformatted(String),
    /// A sub-heading.
    Heading(String),
    /// A bulleted list of plain-text items.
    List(Vec<String>),
    /// A collapsible part: a one-line summary, and blocks shown when it is opened.
    Details {
        /// Anchor id.
        id: String,
        /// The line shown while closed.
        summary: String,
        /// The content.
        blocks: Vec<Block>,
    },
}

/// A titled section with an id.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Anchor id (letters, digits, dashes).
    pub id: String,
    /// Heading.
    pub title: String,
    /// Content.
    pub blocks: Vec<Block>,
}

impl Section {
    /// A section.
    pub fn new(id: &str, title: &str, blocks: Vec<Block>) -> Self {
        Section {
            id: id.into(),
            title: title.into(),
            blocks,
        }
    }
}

/// The whole page.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// Page title and top heading.
    pub title: String,
    /// Text under the title.
    pub lead: String,
    /// The section shown before the table of contents (unnumbered).
    pub summary: Option<Section>,
    /// Sections in order.
    pub sections: Vec<Section>,
}

impl Document {
    /// An empty document.
    pub fn new(title: &str) -> Self {
        Document {
            title: title.into(),
            lead: String::new(),
            summary: None,
            sections: Vec::new(),
        }
    }

    /// The page as HTML text.
    pub fn render(&self) -> String {
        let mut out = String::with_capacity(1 << 20);
        out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        out.push_str(&format!(
            "<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
            escape(&self.title)
        ));
        out.push_str(&format!("<header><h1>{}</h1>", escape(&self.title)));
        if !self.lead.is_empty() {
            out.push_str(&format!("<p class=\"lead\">{}</p>", escape(&self.lead)));
        }
        out.push_str("</header>\n");
        if let Some(summary) = &self.summary {
            render_section(&mut out, None, summary);
        }
        out.push_str(&self.contents());
        for (i, section) in self.sections.iter().enumerate() {
            render_section(&mut out, Some(i + 1), section);
        }
        out.push_str("</body>\n</html>\n");
        out
    }

    fn contents(&self) -> String {
        let items: String = self
            .sections
            .iter()
            .map(|s| {
                format!(
                    "<li><a href=\"#{}\">{}</a></li>",
                    escape(&s.id),
                    escape(&s.title)
                )
            })
            .collect();
        format!("<nav><h2>Contents</h2><ol>{items}</ol></nav>\n")
    }
}

fn render_section(out: &mut String, number: Option<usize>, section: &Section) {
    let number = number.map_or(String::new(), |n| format!("{n}. "));
    out.push_str(&format!(
        "<section id=\"{}\">\n<h2>{number}{}</h2>\n",
        escape(&section.id),
        escape(&section.title)
    ));
    render_blocks(out, &section.blocks);
    out.push_str("</section>\n");
}

fn render_blocks(out: &mut String, blocks: &[Block]) {
    for block in blocks {
        match block {
            Block::Paragraph(text) => out.push_str(&format!("<p>{}</p>\n", escape(text))),
            Block::Heading(text) => out.push_str(&format!("<h3>{}</h3>\n", escape(text))),
            Block::Preformatted(text) => out.push_str(&format!("<pre>{}</pre>\n", escape(text))),
            Block::Table(table) => render_table(out, table),
            Block::Figure(figure) => render_figure(out, figure),
            Block::List(items) => {
                out.push_str("<ul>");
                for item in items {
                    out.push_str(&format!("<li>{}</li>", escape(item)));
                }
                out.push_str("</ul>\n");
            }
            Block::Details {
                id,
                summary,
                blocks,
            } => {
                out.push_str(&format!(
                    "<details id=\"{}\"><summary>{}</summary>\n",
                    escape(id),
                    escape(summary)
                ));
                render_blocks(out, blocks);
                out.push_str("</details>\n");
            }
        }
    }
}

fn render_table(out: &mut String, table: &Table) {
    out.push_str("<figure class=\"table\"><table>\n<thead><tr>");
    for h in &table.header {
        out.push_str(&format!("<th>{}</th>", escape(h)));
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for row in &table.rows {
        out.push_str("<tr>");
        for cell in row {
            out.push_str(&format!("<td>{}</td>", escape(cell)));
        }
        out.push_str("</tr>\n");
    }
    out.push_str(&format!(
        "</tbody></table><figcaption>{}</figcaption></figure>\n",
        escape(&table.caption)
    ));
}

fn render_figure(out: &mut String, figure: &Figure) {
    out.push_str(&format!(
        "<figure class=\"plot\" id=\"figure-{}\">\n<div class=\"panels\">",
        figure.number
    ));
    let columns = figure.columns.max(1);
    for row in figure.panels.chunks(columns) {
        let widths: Vec<u32> = row
            .iter()
            .map(|p| crate::plot::svg::size(p).map_or(1, |s| s.0))
            .collect();
        // A row one panel short of the columns keeps the width its panels would have in a full row.
        let total = widths.iter().sum::<u32>() as f64 * columns as f64 / row.len() as f64;
        for (panel, width) in row.iter().zip(widths) {
            out.push_str(&format!(
                "<div class=\"panel\" style=\"width:{:.2}%\">{panel}</div>",
                100.0 * width as f64 / total
            ));
        }
    }
    let files = if figure.file_stem.is_empty() {
        String::new()
    } else if figure.has_data {
        format!(" [{0}.svg, data {0}.csv]", escape(&figure.file_stem))
    } else {
        format!(" [{}.svg]", escape(&figure.file_stem))
    };
    out.push_str(&format!(
        "</div><figcaption><b>Figure {}.</b> {}{files}</figcaption></figure>\n",
        figure.number,
        escape(&figure.caption)
    ));
}

/// Escapes text for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// The page's style sheet: readable on a laptop, one column, printable (figures do not split
/// across pages, navigation is not printed).
const STYLE: &str = "
body { font-family: system-ui, -apple-system, 'Segoe UI', sans-serif; max-width: 60rem;
       margin: 1rem auto; padding: 0 1rem; color: #1b1b1b; line-height: 1.4; }
h1 { font-size: 1.5rem; margin: 0.4rem 0 0.2rem; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2rem; margin-top: 2rem; font-size: 1.3rem; }
h3 { margin-top: 1.4rem; }
p.lead { color: #444; margin: 0.2rem 0; }
section#summary h2 { margin-top: 0.6rem; }
section#summary p, section#summary ul { margin: 0.3rem 0; }
nav ol { columns: 3; margin: 0.3rem 0; }
nav h2 { margin-top: 1rem; }
figure { margin: 1rem 0; }
figure.plot .panels { display: flex; flex-wrap: wrap; justify-content: center; }
figure.plot .panel svg { display: block; width: 100%; height: auto; }
figcaption { font-size: 0.9rem; color: #444; text-align: center; margin-top: 0.3rem; }
table { border-collapse: collapse; margin: 0 auto; font-size: 0.88rem; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.5rem; text-align: right; }
th { background: #f2f2f2; }
td:first-child, th:first-child { text-align: left; }
section#summary td:nth-child(2), section#summary td:nth-child(3), section#summary td:last-child,
section#summary th { text-align: left; }
pre { background: #f6f6f6; padding: 0.6rem; overflow-x: auto; font-size: 0.85rem; }
details { border: 1px solid #ddd; border-radius: 4px; padding: 0.3rem 0.8rem; margin: 0.5rem 0; }
details > summary { cursor: pointer; font-weight: 600; }
@page { size: A4; margin: 12mm; }
@media print {
  nav { display: none; }
  body { margin: 0; max-width: none; font-size: 10pt; }
  section { break-before: page; }
  section#summary { break-before: auto; }
  figure, table, tr { break-inside: avoid; }
  figure { margin: 0.5rem 0; }
  figure.plot .panels { width: 88%; margin: 0 auto; }
  h2, h3, summary { break-after: avoid; }
  details { border: none; padding: 0; }
}
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn document_is_self_contained_and_escaped() {
        let mut doc = Document::new("T");
        doc.sections.push(Section::new(
            "a",
            "A <1>",
            vec![
                Block::Table(Table {
                    header: vec!["x".into()],
                    rows: vec![vec!["<b>".into()]],
                    caption: "c".into(),
                }),
                Block::Figure(Figure {
                    panels: vec!["<svg width=\"10\" height=\"5\"></svg>".into()],
                    columns: 1,
                    number: 3,
                    caption: "cap & more".into(),
                    file_stem: "figures/03-x".into(),
                    has_data: true,
                }),
            ],
        ));
        let page = doc.render();
        assert!(
            page.contains("A &lt;1&gt;")
                && page.contains("&lt;b&gt;")
                && page.contains("cap &amp; more")
        );
        assert!(page.contains("<svg width=\"10\" height=\"5\"></svg>"));
        assert!(
            page.contains("Figure 3.</b> cap &amp; more [figures/03-x.svg, data figures/03-x.csv]")
        );
        for external in ["http://", "https://", "src=", "<link"] {
            assert!(!page.contains(external), "{external}");
        }
    }
}
