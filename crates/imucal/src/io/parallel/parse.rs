//! The per-block parse of the parallel reader: one block of whole lines into a [`Parsed`].
//!
//! Each line is classified exactly as the sequential reader does it (the same
//! [`crate::io::stream::classify`]); the common rows are first tried by fused parsers that find
//! the line's end while reading its numbers ([`crate::io::fused_row`],
//! [`crate::io::number::number_line`], runs of one-number lines by
//! [`crate::io::number_lines`]). Line numbers and skipped lines are block-relative here; the
//! in-order merge (`merge.rs`, through the row placement of `sink.rs`) makes them absolute,
//! and the scheduling (`schedule.rs`) decides which thread parses which block.

use crate::io::fused_row::fused_row;
use crate::io::lines::{find_eol, Endings, MAX_LINE};
use crate::io::number::number_line;
#[cfg(target_arch = "x86_64")]
use crate::io::number_lines;
use crate::io::shape::{LineKind, Scratch, Shape};
use crate::io::stream::cut;
use crate::io::table::{LateKinds, SkippedLine, SKIPPED_KEPT};

/// How one block is parsed.
pub(super) struct Ctx<'a> {
    pub(super) shape: &'a Shape,
    pub(super) picked: &'a [usize],
    pub(super) time_idx: Option<usize>,
    pub(super) scale: f64,
    pub(super) time_scale: f64,
    pub(super) strict: bool,
    /// Runs of one-number lines go to [`crate::io::number_lines::run`] (the CPU has AVX2).
    #[cfg(target_arch = "x86_64")]
    pub(super) number_lines: bool,
}

/// A line that ends the read.
pub(super) enum Stop {
    /// Longer than [`MAX_LINE`].
    TooLong,
    /// Skipped under `strict`, with the reason.
    Strict(String),
}

/// One parsed block (buffers are reused from block to block).
#[derive(Default)]
pub(super) struct Parsed {
    /// The selected values of the data rows, row after row.
    pub(super) values: Vec<f64>,
    /// Data rows.
    pub(super) rows: usize,
    pub(super) time: Vec<f64>,
    pub(super) lines: usize,
    pub(super) endings: Endings,
    pub(super) skipped: usize,
    pub(super) kept: Vec<SkippedLine>,
    pub(super) comments: usize,
    /// Lines of each record kind (see [`crate::io::shape::Filter`]).
    pub(super) records: Vec<usize>,
    /// Labelled lines of no record kind of the layout sample (lines counted in the block).
    pub(super) late: LateKinds,
    pub(super) stop: Option<(usize, Stop)>,
}

/// Parses the block `t` (whole lines; the last may be unterminated) into `out`.
pub(super) fn parse_block(t: &[u8], cx: &Ctx, out: &mut Parsed) {
    out.values.clear();
    out.rows = 0;
    out.time.clear();
    out.kept.clear();
    out.endings = Endings::default();
    out.skipped = 0;
    out.comments = 0;
    out.late.labels.clear();
    out.stop = None;
    let n = t.len();
    let shape = cx.shape;
    // The fused parsers read plain rows only (every field a value); a row of one value
    // whose whole line is a number (`0.049796954240771185`) is that number, whatever the
    // separator, and one scan finds both the number and the line's end.
    let sep = shape.sep.byte().filter(|_| shape.is_plain());
    let single = shape.is_plain() && shape.width == 1;
    let mut fast = vec![0.0; shape.width];
    let mut raw = Vec::with_capacity(shape.width);
    let mut scratch = Scratch::default();
    let mut pos = 0;
    let mut line = 0;
    // A run of one-number lines (a rate log) is read 64 bytes at a time; after a line it
    // does not take, the next few lines are read one by one before it is tried again.
    #[cfg(target_arch = "x86_64")]
    let runs = single && cx.number_lines && cx.picked == [0] && cx.time_idx.is_none();
    #[cfg(target_arch = "x86_64")]
    let mut pause = 0u32;
    while pos < n {
        #[cfg(target_arch = "x86_64")]
        if runs && pause == 0 {
            // SAFETY: `cx.number_lines` says the CPU has what `run` needs.
            let r = unsafe { number_lines::run(t, pos, cx.scale, &mut out.values) };
            line += r.lines;
            out.rows += r.lines;
            out.endings.crlf += r.crlf;
            out.endings.lf += r.lines - r.crlf;
            if r.lines == 0 && pos >= 64 {
                pause = 64;
            }
            pos = r.pos;
            if pos == n {
                break;
            }
        } else {
            pause = pause.saturating_sub(1);
        }
        line += 1;
        let fused = if single {
            number_line(t, pos).map(|(v, end)| {
                fast[0] = v;
                end
            })
        } else {
            sep.and_then(|c| fused_row(t, pos, c, &mut fast))
        };
        let end = fused.unwrap_or_else(|| pos + find_eol(&t[pos..]).unwrap_or(n - pos));
        let next = if end == n {
            n
        } else if t[end] == b'\n' {
            out.endings.lf += 1;
            end + 1
        } else if end + 1 < n && t[end + 1] == b'\n' {
            out.endings.crlf += 1;
            end + 2
        } else {
            out.endings.cr += 1;
            end + 1
        };
        if end - pos > MAX_LINE {
            out.stop = Some((line, Stop::TooLong));
            break;
        }
        let text = &t[pos..end];
        pos = next;
        let values: &[f64] = if fused.is_some() {
            &fast
        } else {
            let reason = match shape.classify(text, &mut raw, &mut scratch) {
                LineKind::Data => None,
                LineKind::Blank | LineKind::Record(_) => continue,
                LineKind::Comment if !cx.strict => {
                    out.comments += 1;
                    continue;
                }
                k => {
                    if let Some(label) = Shape::late_label(&k, text) {
                        out.late.note(label, line);
                    }
                    shape.reason(&k)
                }
            };
            if let Some(reason) = reason {
                if cx.strict {
                    out.stop = Some((line, Stop::Strict(reason)));
                    break;
                }
                out.skipped += 1;
                if out.kept.len() < SKIPPED_KEPT {
                    out.kept.push(SkippedLine {
                        line,
                        reason,
                        text: cut(text),
                    });
                }
                continue;
            }
            &raw
        };
        out.values
            .extend(cx.picked.iter().map(|&c| values[c] * cx.scale));
        out.rows += 1;
        if let Some(c) = cx.time_idx {
            out.time.push(values[c] * cx.time_scale);
        }
    }
    out.lines = line;
    out.records.clear();
    out.records.append(&mut scratch.records);
}

impl Parsed {
    /// Values per row.
    pub(super) fn width(&self) -> usize {
        self.values.len().checked_div(self.rows).unwrap_or(0)
    }

    /// The selected values of row `r`.
    pub(super) fn row(&self, r: usize) -> &[f64] {
        let w = self.width();
        &self.values[r * w..(r + 1) * w]
    }

    /// The values of rows `from..`.
    pub(super) fn values_from(&self, from: usize) -> &[f64] {
        &self.values[from * self.width()..]
    }
}
