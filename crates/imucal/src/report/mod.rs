//! Self-contained HTML reports.
//!
//! A [`Report`] is built block by block (headings, paragraphs, parameter tables, figures,
//! warnings, code snippets) and rendered to one HTML file with its CSS inline and its figures
//! as inline SVG or PNG data URIs: no scripts, no fonts, no images or styles fetched from
//! anywhere, so the file can be mailed, archived and opened offline. All text is HTML-escaped; figures come from
//! [`crate::plot::Figure::to_svg`] (the only markup not escaped, produced by our renderer).
//!
//! ```
//! use imucal::report::Report;
//! let mut r = Report::new("Accelerometer calibration");
//! r.paragraph("Six positions, 10 s each, at 50 Hz.")
//!     .params("Result", &[("scale x", "1.0021"), ("bias x", "0.031 g")])
//!     .warning("coverage of -Z is thin: rotate about X");
//! let html = r.to_html();
//! assert!(html.contains("coverage of -Z is thin"));
//! ```

mod html;

use std::path::Path;

use crate::plot::Figure;
use crate::Result;

pub use html::escape;

/// One block of a report.
#[derive(Debug, Clone, PartialEq)]
enum Block {
    /// A section heading (`<h2>`); starts a new section.
    Heading(String),
    Paragraph(String),
    /// Caption and (key, value) rows.
    Params(String, Vec<(String, String)>),
    /// Inline SVG markup and its caption.
    Figure(String, String),
    Warning(String),
    /// Language (for the label) and code.
    Code(String, String),
    /// Caption and (key, cell) rows whose cells mix text and named figures.
    Figures(String, Vec<(String, Vec<Inline>)>),
    /// A rating (`good`, `fair`, `check`) and an interpretation sentence.
    Verdict(String, Vec<Inline>),
    /// An image (PNG bytes, embedded as a data URI) and its caption.
    Image(Vec<u8>, String),
}

/// A piece of rich text: plain text, or a figure printed with the name it has elsewhere (a
/// summary's dotted name), rendered as `<span class="v" data-name="NAME">TEXT</span>`.
#[derive(Debug, Clone, PartialEq)]
pub enum Inline {
    /// Plain text.
    Text(String),
    /// A named figure: its name and its printed text.
    Value {
        /// The figure's name.
        name: String,
        /// The figure as printed.
        text: String,
    },
}

impl Inline {
    /// Plain text.
    pub fn text(t: &str) -> Inline {
        Inline::Text(t.to_string())
    }

    /// A named figure.
    pub fn value(name: &str, text: &str) -> Inline {
        Inline::Value {
            name: name.to_string(),
            text: text.to_string(),
        }
    }

    /// The text as printed, without markup.
    pub fn plain(&self) -> &str {
        match self {
            Inline::Text(t) | Inline::Value { text: t, .. } => t,
        }
    }
}

/// A self-contained HTML report under construction. Builder methods return `&mut Self` so
/// calls chain; [`Report::write`] saves it atomically.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    title: String,
    blocks: Vec<Block>,
}

impl Report {
    /// An empty report with this title (the `<title>` and the `<h1>`).
    pub fn new(title: &str) -> Report {
        Report {
            title: title.to_string(),
            blocks: Vec::new(),
        }
    }

    /// Starts a section with this heading.
    pub fn section(&mut self, heading: &str) -> &mut Self {
        self.blocks.push(Block::Heading(heading.to_string()));
        self
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Paragraph(text.to_string()));
        self
    }

    /// A two-column table of parameters (name, value with its unit) under a caption.
    pub fn params<K: AsRef<str>, V: AsRef<str>>(
        &mut self,
        caption: &str,
        rows: &[(K, V)],
    ) -> &mut Self {
        let rows = rows
            .iter()
            .map(|(k, v)| (k.as_ref().to_string(), v.as_ref().to_string()))
            .collect();
        self.blocks.push(Block::Params(caption.to_string(), rows));
        self
    }

    /// A table whose cells mix text and named figures (see [`Inline`]).
    pub fn figures(&mut self, caption: &str, rows: Vec<(String, Vec<Inline>)>) -> &mut Self {
        self.blocks.push(Block::Figures(caption.to_string(), rows));
        self
    }

    /// One interpretation sentence with its rating (`good`, `fair` or `check`).
    pub fn verdict(&mut self, rating: &str, sentence: Vec<Inline>) -> &mut Self {
        self.blocks
            .push(Block::Verdict(rating.to_string(), sentence));
        self
    }

    /// A figure embedded as a PNG image (for dense point clouds, where SVG would be
    /// megabytes), with a caption.
    ///
    /// Errors: the figure's own (size out of range, rendering failure).
    pub fn figure_png(&mut self, figure: &Figure, caption: &str) -> Result<&mut Self> {
        let png = figure.to_png()?;
        self.blocks.push(Block::Image(png, caption.to_string()));
        Ok(self)
    }

    /// A figure, rendered now to inline SVG, with a caption.
    ///
    /// Errors: the figure's own (size out of range, rendering failure).
    pub fn figure(&mut self, figure: &Figure, caption: &str) -> Result<&mut Self> {
        let svg = strip_namespace(&figure.to_svg()?);
        self.blocks.push(Block::Figure(svg, caption.to_string()));
        Ok(self)
    }

    /// A warning in plain words (shown highlighted), e.g.
    /// `"coverage of -Z is thin: rotate about X"`.
    pub fn warning(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Warning(text.to_string()));
        self
    }

    /// A code snippet (an export, a command line), labelled with its language.
    pub fn code(&mut self, language: &str, code: &str) -> &mut Self {
        self.blocks
            .push(Block::Code(language.to_string(), code.to_string()));
        self
    }

    /// The number of warnings added so far.
    pub fn warnings(&self) -> usize {
        self.blocks
            .iter()
            .filter(|b| matches!(b, Block::Warning(_)))
            .count()
    }

    /// The whole document.
    pub fn to_html(&self) -> String {
        html::render(&self.title, &self.blocks)
    }

    /// Writes the document atomically to `path` (replacing an existing file).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.to_html().as_bytes())
    }
}

/// Inline SVG in HTML needs no namespace declaration; dropping it keeps the report free of
/// any URL.
fn strip_namespace(svg: &str) -> String {
    svg.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
        .replacen("<?xml version=\"1.0\" encoding=\"UTF-8\"?>", "", 1)
}
