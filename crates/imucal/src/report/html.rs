//! HTML rendering of a report: escaping, the inline style sheet, the blocks.

use std::fmt::Write as _;

use super::block::{Block, Inline};

fn inline(out: &mut String, parts: &[Inline]) {
    for p in parts {
        match p {
            Inline::Text(t) => out.push_str(&escape(t)),
            Inline::Value { name, text } => {
                let _ = write!(
                    out,
                    "<span class=\"v\" data-name=\"{}\">{}</span>",
                    escape(name),
                    escape(text)
                );
            }
        }
    }
}

/// Standard base64 (RFC 4648, with padding), for data URIs.
pub(crate) fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(char::from(ABC[((n >> (18 - 6 * i)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Escapes text for HTML element content and attribute values: `&`, `<`, `>`, `"` and `'`.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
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

const STYLE: &str = "\
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,'DejaVu Sans',sans-serif;\
max-width:1200px;margin:2em auto;padding:0 1.5em;color:#222;line-height:1.5;background:#fff}\
h1{font-size:1.8em;border-bottom:2px solid #1f77b4;padding-bottom:.2em}\
h2{font-size:1.35em;margin-top:2em;border-bottom:1px solid #ddd;padding-bottom:.15em}\
table{border-collapse:collapse;margin:.8em 0}\
caption{text-align:left;font-weight:600;padding:.3em 0}\
th,td{border:1px solid #ddd;padding:.3em .8em;text-align:left;vertical-align:top}\
td{font-variant-numeric:tabular-nums}th{background:#f4f6f8;font-weight:500}\
figure{margin:1.2em 0}figure svg{max-width:100%;height:auto;display:block;border:1px solid #eee}\
figcaption{color:#555;font-size:.92em;margin-top:.3em}\
.warning{background:#fff4e5;border-left:5px solid #f0a020;padding:.6em 1em;margin:.8em 0}\
.warning::before{content:'Warning: ';font-weight:700}\
pre{background:#f6f8fa;border:1px solid #e1e4e8;padding:.8em 1em;overflow-x:auto}\
figure img{max-width:100%;height:auto;display:block;border:1px solid #eee}\
.verdict{padding:.4em 1em;margin:.6em 0;border-left:5px solid #888}\
.verdict.good{background:#eef8ee;border-color:#2ca02c}.verdict.fair{background:#f6f6e8;border-color:#b8a800}\
.verdict.check{background:#fdecea;border-color:#d62728}\
.lang{font-size:.8em;color:#666;margin-bottom:-.6em}\
footer{margin-top:3em;color:#888;font-size:.85em}";

pub(super) fn render(title: &str, blocks: &[Block]) -> String {
    let mut out = String::with_capacity(64 * 1024);
    let t = escape(title);
    // Writing to a String cannot fail.
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n<h1>{t}</h1>\n"
    );
    let mut open = false;
    for b in blocks {
        match b {
            Block::Heading(h) => {
                if open {
                    out.push_str("</section>\n");
                }
                let _ = writeln!(out, "<section>\n<h2>{}</h2>", escape(h));
                open = true;
            }
            Block::Paragraph(p) => {
                let _ = writeln!(out, "<p>{}</p>", escape(p));
            }
            Block::Params(caption, rows) => {
                out.push_str("<table>\n");
                if !caption.is_empty() {
                    let _ = writeln!(out, "<caption>{}</caption>", escape(caption));
                }
                for (k, v) in rows {
                    let _ = writeln!(out, "<tr><th>{}</th><td>{}</td></tr>", escape(k), escape(v));
                }
                out.push_str("</table>\n");
            }
            Block::Figure(svg, caption) => {
                let _ = writeln!(
                    out,
                    "<figure>\n{svg}\n<figcaption>{}</figcaption>\n</figure>",
                    escape(caption)
                );
            }
            Block::Figures(caption, rows) => {
                out.push_str("<table>\n");
                if !caption.is_empty() {
                    let _ = writeln!(out, "<caption>{}</caption>", escape(caption));
                }
                for (k, cell) in rows {
                    let _ = write!(out, "<tr><th>{}</th><td>", escape(k));
                    inline(&mut out, cell);
                    out.push_str("</td></tr>\n");
                }
                out.push_str("</table>\n");
            }
            Block::Verdict(rating, parts) => {
                let _ = write!(out, "<p class=\"verdict {}\">", escape(rating));
                inline(&mut out, parts);
                out.push_str("</p>\n");
            }
            Block::Image(png, caption) => {
                let _ = writeln!(
                    out,
                    "<figure>\n<img alt=\"{}\" src=\"data:image/png;base64,{}\">\n<figcaption>{}</figcaption>\n</figure>",
                    escape(caption),
                    base64(png),
                    escape(caption)
                );
            }
            // The callers (`Report::to_html*`) render deferred figures into `Figure` or
            // `Image` blocks first.
            Block::Deferred(..) => {}
            Block::Warning(w) => {
                let _ = writeln!(out, "<p class=\"warning\">{}</p>", escape(w));
            }
            Block::Code(lang, code) => {
                if !lang.is_empty() {
                    let _ = writeln!(out, "<p class=\"lang\">{}</p>", escape(lang));
                }
                let _ = writeln!(out, "<pre><code>{}</code></pre>", escape(code));
            }
        }
    }
    if open {
        out.push_str("</section>\n");
    }
    let _ = write!(
        out,
        "</main>\n<footer>Written by imucal {}.</footer>\n</body>\n</html>\n",
        env!("CARGO_PKG_VERSION")
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_markup_characters() {
        assert_eq!(
            escape(r#"<a href="x">Tom & 'Jerry'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; &#39;Jerry&#39;&lt;/a&gt;"
        );
        assert_eq!(escape("µT ±1 g"), "µT ±1 g");
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
