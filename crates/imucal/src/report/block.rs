//! What a report is made of: its blocks ([`Block`], kept by [`super::Report`] as it is built)
//! and its rich text ([`Inline`]). Both the builder (`report/mod.rs`) and the renderer
//! (`report/html.rs`) use them; they use nothing of either.

use crate::plot::Figure;

/// One block of a report.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Block {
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
    /// A figure rendered when the report is: its key, the figure, PNG (else SVG), caption.
    Deferred(String, Box<Figure>, bool, String),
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
