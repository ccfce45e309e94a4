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

mod block;
pub(crate) mod html;

use std::path::Path;

use crate::plot::Figure;
use crate::Result;

use block::Block;
pub use block::Inline;
pub use html::escape;

/// `x` as printed for a reader: rounded to `digits` significant digits, trailing zeros
/// dropped (`sig(47.644179550497036, 6)` is `47.6442`, `sig(1.0, 6)` is `1`); an exponent
/// only outside 1e-4 ≤ |x| < 1e7. Text output uses it for figures a user reads; JSON keeps
/// every digit.
pub fn sig(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if x == 0.0 || !x.is_finite() {
        return format!("{}", if x == 0.0 { 0.0 } else { x });
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..7).contains(&mag) {
        let s = format!("{:.*e}", digits - 1, x);
        let (m, e) = s.split_once('e').expect("an exponent");
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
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

    /// A figure rendered when the document is (as PNG when `png`, else as inline SVG), with a
    /// caption; `key` names it for [`Report::to_html_with`], which takes the figure already
    /// rendered (the same bytes as the figure's own file) instead of rendering it again.
    ///
    /// Errors: the figure's size out of range (checked now).
    pub fn figure_deferred(
        &mut self,
        key: &str,
        figure: &Figure,
        png: bool,
        caption: &str,
    ) -> Result<&mut Self> {
        figure.check_size()?;
        self.blocks.push(Block::Deferred(
            key.to_string(),
            Box::new(figure.clone()),
            png,
            caption.to_string(),
        ));
        Ok(self)
    }

    /// Appends every block of `other` (a report built apart, e.g. on another thread).
    pub fn append(&mut self, other: Report) {
        self.blocks.extend(other.blocks);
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

    /// The whole document; deferred figures are rendered now (one that fails to render is
    /// replaced by a warning saying why; [`Report::write`] and [`Report::to_html_with`] fail
    /// instead).
    pub fn to_html(&self) -> String {
        let blocks: Vec<Block> = self
            .blocks
            .iter()
            .map(|b| match b {
                Block::Deferred(key, ..) => resolve(b, None).unwrap_or_else(|e| {
                    Block::Warning(format!("figure {key} could not be rendered: {e}"))
                }),
                other => other.clone(),
            })
            .collect();
        html::render(&self.title, &blocks)
    }

    /// The whole document, taking each deferred figure from `rendered(key, png)` (PNG bytes,
    /// or SVG text as bytes) when it returns some, else rendering it now.
    ///
    /// Errors: a deferred figure's rendering failure; rendered SVG that is not UTF-8.
    pub fn to_html_with<'a>(
        &self,
        rendered: &dyn Fn(&str, bool) -> Option<&'a [u8]>,
    ) -> Result<String> {
        let blocks = self
            .blocks
            .iter()
            .map(|b| match b {
                Block::Deferred(key, _, png, _) => resolve(b, rendered(key, *png)),
                other => Ok(other.clone()),
            })
            .collect::<Result<Vec<Block>>>()?;
        Ok(html::render(&self.title, &blocks))
    }

    /// Writes the document atomically to `path` (replacing an existing file).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.to_html_with(&|_, _| None)?.as_bytes())
    }
}

/// A deferred figure block as the block it renders to: from `rendered` (PNG bytes or SVG
/// text) when given, else rendered now. Other blocks are returned as they are.
fn resolve(block: &Block, rendered: Option<&[u8]>) -> Result<Block> {
    let Block::Deferred(key, figure, png, caption) = block else {
        return Ok(block.clone());
    };
    let caption = caption.clone();
    Ok(match (rendered, png) {
        (Some(bytes), true) => Block::Image(bytes.to_vec(), caption),
        (None, true) => Block::Image(figure.to_png()?, caption),
        (Some(bytes), false) => {
            let svg = std::str::from_utf8(bytes).map_err(|e| {
                crate::Error::Input(format!("figure {key}: SVG that is not UTF-8: {e}"))
            })?;
            Block::Figure(strip_namespace(svg), caption)
        }
        (None, false) => Block::Figure(strip_namespace(&figure.to_svg()?), caption),
    })
}

/// Inline SVG in HTML needs no namespace declaration; dropping it keeps the report free of
/// any URL.
fn strip_namespace(svg: &str) -> String {
    svg.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
        .replacen("<?xml version=\"1.0\" encoding=\"UTF-8\"?>", "", 1)
}

#[cfg(test)]
mod tests {
    use super::sig;

    #[test]
    fn figures_are_rounded_to_significant_digits() {
        assert_eq!(sig(47.644179550497036, 6), "47.6442");
        assert_eq!(sig(1.0, 6), "1");
        assert_eq!(sig(369.4, 6), "369.4");
        assert_eq!(sig(31.827500505668137, 6), "31.8275");
        assert_eq!(sig(9.9999996, 6), "10");
        assert_eq!(sig(-0.0, 6), "0");
        assert_eq!(sig(0.00061037, 3), "0.00061");
        assert_eq!(sig(6.103515625e-5, 6), "6.10352e-5");
        assert_eq!(sig(1.5e9, 6), "1.5e9");
        assert_eq!(sig(-2.870945132, 4), "-2.871");
        assert_eq!(sig(f64::NAN, 6), "NaN");
    }
}
