//! A small builder for self-contained HTML report pages: headings with stable anchors,
//! paragraphs, lists, tables, preformatted blocks, relative links and figures (inline SVG or a
//! relative link).
//!
//! The page it renders loads nothing from the network and needs nothing installed: the style
//! sheet is inline, there are no scripts, and [`Page::figure_link`] accepts only relative
//! paths. Every text argument is escaped; only [`Page::raw`] takes markup as is.
//!
//! ```
//! use sim_runner::html::{Page, Table};
//! let mut page = Page::new("Run <1>");
//! page.section("metrics", "Metrics");
//! let mut t = Table::new(["strategy", "MAE [m]"]);
//! t.row(["tdobc", "4.3e-4"]);
//! page.table(&t);
//! page.figure_svg("fig1", r#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"/>"#, "A figure");
//! let html = page.render();
//! assert!(html.contains("<title>Run &lt;1&gt;</title>") && html.contains(r#"<h2 id="metrics">"#));
//! ```

use std::fmt::Write as _;

/// Escapes `&`, `<`, `>`, `"` and `'` for use in HTML text and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// An anchor id made of `[a-z0-9-_]` only (other characters become `-`), so that links such
/// as `index.html#tdobc_coupler` stay stable and need no escaping.
pub fn anchor(s: &str) -> String {
    let id: String = s
        .chars()
        .map(|c| {
            let c = c.to_ascii_lowercase();
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if id.is_empty() { "section".into() } else { id }
}

/// A table: a header row and body rows of plain text cells (escaped when rendered).
#[derive(Clone, Debug, Default)]
pub struct Table {
    caption: Option<String>,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headings.
    pub fn new<I, S>(header: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        Self {
            caption: None,
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Sets the caption shown above the table.
    pub fn caption(&mut self, caption: impl Into<String>) -> &mut Self {
        self.caption = Some(caption.into());
        self
    }

    /// Appends a body row.
    pub fn row<I, S>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.rows.push(cells.into_iter().map(Into::into).collect());
        self
    }

    /// Number of body rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no body rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    fn render(&self, out: &mut String) {
        // The wrapper scrolls sideways instead of pushing a wide table out of the page.
        out.push_str("<div class=\"table\">\n<table>\n");
        if let Some(c) = &self.caption {
            let _ = writeln!(out, "<caption>{}</caption>", escape(c));
        }
        if !self.header.is_empty() {
            out.push_str("<thead><tr>");
            for h in &self.header {
                let _ = write!(out, "<th>{}</th>", escape(h));
            }
            out.push_str("</tr></thead>\n");
        }
        out.push_str("<tbody>\n");
        for r in &self.rows {
            out.push_str("<tr>");
            for c in r {
                let _ = write!(out, "<td>{}</td>", escape(c));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n</div>\n");
    }
}

/// Why a figure link was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("figure link {src:?}: expected a relative path (no scheme, no leading '/', no '..')")]
pub struct LinkError {
    /// The refused link.
    pub src: String,
}

const STYLE: &str = "\
body{font-family:sans-serif;max-width:1100px;margin:1.5em auto;padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em}h2{font-size:1.3em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}
h3{font-size:1.1em}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.9em}
caption{text-align:left;font-weight:bold;padding:.3em 0}
th,td{border:1px solid #bbb;padding:.25em .6em;text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.table{overflow-x:auto}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}
pre{background:#f7f7f7;border:1px solid #ddd;padding:.6em;overflow-x:auto;font-size:.85em}
figure{margin:1em 0 2em}figure svg,figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444;margin-top:.3em}
nav ul{columns:2;font-size:.9em}
";

/// Accepts only a path relative to the page: no scheme, no drive, no leading `/`, no `..`.
fn relative(src: &str) -> Result<(), LinkError> {
    let bad = src.is_empty()
        || src.starts_with('/')
        || src.starts_with('\\')
        || src.contains(':')
        || src.split(['/', '\\']).any(|p| p == "..");
    if bad {
        Err(LinkError { src: src.into() })
    } else {
        Ok(())
    }
}

/// An HTML page under construction. Sections added with [`Page::section`] get a table of
/// contents at the top.
#[derive(Clone, Debug)]
pub struct Page {
    title: String,
    toc: Vec<(String, String)>,
    body: String,
    figures: usize,
}

impl Page {
    /// An empty page with this title (also its `<h1>`).
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            toc: Vec::new(),
            body: String::new(),
            figures: 0,
        }
    }

    /// A level-2 heading with anchor `id` (made safe by [`anchor`]), listed in the contents.
    pub fn section(&mut self, id: &str, title: &str) -> &mut Self {
        let id = anchor(id);
        let _ = writeln!(self.body, r#"<h2 id="{id}">{}</h2>"#, escape(title));
        self.toc.push((id, title.to_string()));
        self
    }

    /// A level-3 heading with anchor `id`.
    pub fn subsection(&mut self, id: &str, title: &str) -> &mut Self {
        let _ = writeln!(
            self.body,
            r#"<h3 id="{}">{}</h3>"#,
            anchor(id),
            escape(title)
        );
        self
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
        self
    }

    /// A table.
    pub fn table(&mut self, table: &Table) -> &mut Self {
        table.render(&mut self.body);
        self
    }

    /// A preformatted block (code, JSON, matrices).
    pub fn pre(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<pre>{}</pre>", escape(text));
        self
    }

    /// A figure with an inline SVG document (an XML prolog or doctype before `<svg` is
    /// dropped, as HTML does not allow it there) and a caption. The SVG is trusted markup: it
    /// comes from our own plotting code.
    pub fn figure_svg(&mut self, id: &str, svg: &str, caption: &str) -> &mut Self {
        let svg = svg.find("<svg").map_or(svg, |k| &svg[k..]);
        let _ = writeln!(
            self.body,
            "<figure id=\"{}\">\n{}\n<figcaption>{}</figcaption>\n</figure>",
            anchor(id),
            svg.trim_end(),
            escape(caption)
        );
        self.figures += 1;
        self
    }

    /// A figure shown from a file beside the page (`src` relative, e.g. `tdobc_coupler.svg`).
    pub fn figure_link(
        &mut self,
        id: &str,
        src: &str,
        caption: &str,
    ) -> Result<&mut Self, LinkError> {
        relative(src)?;
        let _ = writeln!(
            self.body,
            "<figure id=\"{}\">\n<a href=\"{src}\"><img src=\"{src}\" alt=\"{cap}\"></a>\n<figcaption>{cap}</figcaption>\n</figure>",
            anchor(id),
            src = escape(src),
            cap = escape(caption)
        );
        self.figures += 1;
        Ok(self)
    }

    /// A bulleted list of plain-text items.
    pub fn list<I, S>(&mut self, items: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        self.body.push_str("<ul>\n");
        for it in items {
            let _ = writeln!(self.body, "<li>{}</li>", escape(it.as_ref()));
        }
        self.body.push_str("</ul>\n");
        self
    }

    /// A paragraph with a link to a file beside the page (`href` relative, as for
    /// [`Page::figure_link`]; a `#fragment` is allowed), after an optional plain-text lead.
    pub fn link(&mut self, lead: &str, text: &str, href: &str) -> Result<&mut Self, LinkError> {
        let (path, _) = href.split_once('#').unwrap_or((href, ""));
        if !path.is_empty() {
            relative(path)?;
        }
        let _ = writeln!(
            self.body,
            "<p>{}<a href=\"{}\">{}</a></p>",
            escape(lead),
            escape(href),
            escape(text)
        );
        Ok(self)
    }

    /// Markup inserted as is (the caller escapes what it puts in).
    pub fn raw(&mut self, html: &str) -> &mut Self {
        self.body.push_str(html);
        self
    }

    /// Number of figures added.
    pub fn figure_count(&self) -> usize {
        self.figures
    }

    /// The complete HTML document.
    pub fn render(&self) -> String {
        let title = escape(&self.title);
        let mut s = String::with_capacity(self.body.len() + 4096);
        let _ = write!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
        );
        if !self.toc.is_empty() {
            s.push_str("<nav><ul>\n");
            for (id, t) in &self.toc {
                let _ = writeln!(s, "<li><a href=\"#{id}\">{}</a></li>", escape(t));
            }
            s.push_str("</ul></nav>\n");
        }
        s.push_str(&self.body);
        s.push_str("</body>\n</html>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_text_and_attributes() {
        assert_eq!(escape(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&#39;");
        let mut p = Page::new("t");
        p.paragraph("<script>x</script>");
        let mut t = Table::new(["<h>"]);
        t.row(["a&b"]).caption("c<");
        p.table(&t).pre("</pre>");
        let h = p.render();
        assert!(
            !h.contains("<script>") && !h.contains("</pre></pre>"),
            "{h}"
        );
        assert!(h.contains("<th>&lt;h&gt;</th>") && h.contains("<td>a&amp;b</td>"));
        assert!(h.contains("<caption>c&lt;</caption>"));
    }

    #[test]
    fn anchors_are_stable_and_safe() {
        // x̃ is x and a combining tilde: two characters, two dashes with the space.
        assert_eq!(anchor("Table 3: x̃ [m]"), "table-3--x---m-");
        assert_eq!(anchor("tdobc_coupler"), "tdobc_coupler");
        assert_eq!(anchor(""), "section");
        let mut p = Page::new("t");
        p.section("a\"b", "A");
        assert!(p.render().contains(r##"<li><a href="#a-b">A</a></li>"##));
    }

    #[test]
    fn inline_svg_drops_the_prolog() {
        let mut p = Page::new("t");
        p.figure_svg(
            "f",
            "<?xml version=\"1.0\"?>\n<svg width=\"1\"></svg>\n",
            "cap",
        );
        let h = p.render();
        assert!(!h.contains("<?xml") && h.contains("<figure id=\"f\">\n<svg width=\"1\"></svg>"));
        assert_eq!(p.figure_count(), 1);
    }

    #[test]
    fn links_must_be_relative() {
        let mut p = Page::new("t");
        for bad in [
            "http://x/a.svg",
            "/etc/a.svg",
            "../a.svg",
            "a/../../b.svg",
            "c:a.svg",
            "",
        ] {
            assert!(p.figure_link("f", bad, "c").is_err(), "{bad}");
        }
        assert!(p.figure_link("f", "figs/a b.svg", "c").is_ok());
        assert_eq!(p.figure_count(), 1);
        assert!(p.render().contains("<img src=\"figs/a b.svg\""));
        assert!(p.link("see ", "x", "https://example.org/").is_err());
        assert!(p.link("see ", "the summary", "summary.json").is_ok());
        assert!(p.link("", "top", "#metrics").is_ok());
        p.list(["a<b", "c"]);
        let h = p.render();
        assert!(h.contains("<p>see <a href=\"summary.json\">the summary</a></p>"));
        assert!(h.contains("<ul>\n<li>a&lt;b</li>\n<li>c</li>\n</ul>"));
    }
}
