//! The streaming reader: rows one at a time, in memory that does not grow with the file.
//!
//! [`RowReader`] reads a sample from the start of the input to detect the layout
//! ([`super::detect`]), replays it, then parses line by line. Each [`Row`] holds the selected
//! columns already multiplied by the scale, and the time in seconds when a time column or a
//! rate is given. MATLAB scripts are the exception: they are read whole (they are small) and
//! their arrays served as rows.

use std::collections::VecDeque;
use std::io::Read;

use super::detect::{detect, Layout};
use super::line::{parse_line, parse_simple, Fault, Sep};
use super::lines::{Endings, LineError, LineReader, MAX_LINE};
use super::matlab::{is_array_start, parse_matlab, MatFile};
use super::table::{ColumnSel, ReadError, ReadOptions, ReadReport, SkippedLine, SKIPPED_KEPT};
use crate::error::{Error, Result};

/// Lines and bytes the layout is detected from (more is read if the sample has no data).
const SAMPLE_LINES: usize = 1000;
const SAMPLE_BYTES: usize = 256 * 1024;
const SAMPLE_MAX_BYTES: usize = 16 * 1024 * 1024;

/// One data row.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    /// 1-based line in the file (for MATLAB arrays, the row's index).
    pub line: usize,
    /// The selected columns, multiplied by the scale.
    pub values: &'a [f64],
    /// Time in seconds, from the time column (× `time_scale`) or `index / rate`.
    pub time_s: Option<f64>,
}

enum Source<R> {
    Text {
        lines: LineReader<R>,
        replay: VecDeque<(usize, Vec<u8>)>,
        layout: Layout,
    },
    Matrix {
        columns: Vec<Vec<f64>>,
        next: usize,
    },
}

/// Reads rows from any [`Read`]. Use [`RowReader::next_row`] in a loop, then
/// [`RowReader::finish`] for the report.
pub struct RowReader<R> {
    name: String,
    src: Source<R>,
    opts: ReadOptions,
    picked: Vec<usize>,
    time_idx: Option<usize>,
    names: Vec<String>,
    report: ReadReport,
    raw: Vec<f64>,
    values: Vec<f64>,
    at_start: bool,
    done: bool,
}

/// What one text line of a delimited log is.
pub(super) enum LineKind {
    /// A row of the file's width; its values are in `raw`.
    Data,
    /// Blank (whitespace and separators only).
    Blank,
    /// Numbers, but not as many as the file's rows have.
    Width(usize),
    /// Not a row of numbers.
    Bad(Fault),
}

/// Classifies `line` for a layout of `width` values separated by `sep`, filling `raw`.
#[inline]
pub(super) fn classify(line: &[u8], sep: Sep, width: usize, raw: &mut Vec<f64>) -> LineKind {
    if let Some(c) = sep.byte() {
        if parse_simple(line, c, width, raw) {
            return LineKind::Data;
        }
    }
    match parse_line(line, sep, raw, None) {
        Ok(0) => LineKind::Blank,
        Ok(n) if n == width => LineKind::Data,
        Ok(n) => LineKind::Width(n),
        Err(f) => LineKind::Bad(f),
    }
}

/// Why a line of `n` values is skipped in a file whose rows have `width`.
pub(super) fn width_reason(n: usize, width: usize) -> String {
    format!(
        "{n} value{} where the file's rows have {width}",
        if n == 1 { "" } else { "s" },
    )
}

/// The error for a skipped line in strict mode.
pub(super) fn strict_error(name: &str, line: usize, reason: &str) -> Error {
    ReadError::new(name, Some(line), format!("{reason} (--strict)")).into()
}

pub(super) fn line_error(name: &str, e: LineError) -> Error {
    match e {
        LineError::Io(e) => Error::io(name, e),
        LineError::TooLong { line } => ReadError::new(
            name,
            Some(line),
            format!(
                "line longer than {} MiB: not a text log (binary data, or no line breaks)",
                MAX_LINE >> 20
            ),
        )
        .into(),
    }
}

pub(super) fn cut(line: &[u8]) -> String {
    String::from_utf8_lossy(&line[..line.len().min(160)])
        .chars()
        .map(|c| if c.is_control() { '\u{fffd}' } else { c })
        .take(80)
        .collect()
}

impl<R: Read> RowReader<R> {
    /// Starts reading `reader`; `name` is used in messages. Detects the layout and resolves
    /// the column selection, so names and errors about columns come before any row.
    pub fn new(name: &str, reader: R, opts: &ReadOptions) -> Result<RowReader<R>> {
        let mut lines = LineReader::new(reader);
        let mut sample: Vec<(usize, Vec<u8>)> = Vec::new();
        let mut bytes = 0usize;
        let mut eof = false;
        let mut limit = SAMPLE_BYTES;
        let layout = loop {
            while !eof && sample.len() < SAMPLE_LINES && bytes < limit {
                match lines.next_line().map_err(|e| line_error(name, e))? {
                    Some((n, l)) => {
                        bytes += l.len() + 1;
                        sample.push((n, l.to_vec()));
                    }
                    None => eof = true,
                }
            }
            if sample.iter().any(|(_, l)| is_array_start(l)) {
                return Self::matlab(name, lines, sample, opts);
            }
            match detect(name, &sample)? {
                Some(layout) => break layout,
                None if !eof && bytes < SAMPLE_MAX_BYTES => {
                    limit = (limit * 4).min(SAMPLE_MAX_BYTES);
                    // Keep reading lines past the line budget too.
                    while !eof && bytes < limit {
                        match lines.next_line().map_err(|e| line_error(name, e))? {
                            Some((n, l)) => {
                                bytes += l.len() + 1;
                                sample.push((n, l.to_vec()));
                            }
                            None => eof = true,
                        }
                    }
                }
                None => return Err(no_numbers(name, &sample, lines.line_number()).into()),
            }
        };
        let report = ReadReport {
            format: layout.format().into(),
            separator: if layout.width == 1 {
                "none (one column)".into()
            } else {
                layout.sep.describe().into()
            },
            file_columns: layout.names.clone(),
            header_line: layout.header_line,
            ..ReadReport::default()
        };
        let width = layout.width;
        let src = Source::Text {
            lines,
            replay: sample.into(),
            layout,
        };
        Self::with_source(name, src, report, width, opts)
    }

    fn matlab(
        name: &str,
        mut lines: LineReader<R>,
        sample: Vec<(usize, Vec<u8>)>,
        opts: &ReadOptions,
    ) -> Result<RowReader<R>> {
        let mut text = Vec::new();
        for (_, l) in &sample {
            text.extend_from_slice(l);
            text.push(b'\n');
        }
        while let Some((_, l)) = lines.next_line().map_err(|e| line_error(name, e))? {
            text.extend_from_slice(l);
            text.push(b'\n');
        }
        let m = parse_matlab(name, &text)?;
        let (names, columns) = select_arrays(name, &m, opts)?;
        let mut report = ReadReport {
            format: "matlab".into(),
            separator: "matlab".into(),
            file_columns: names,
            lines: lines.line_number(),
            line_endings: lines.endings.describe().into(),
            bom: lines.bom,
            arrays: m.arrays.iter().map(|a| a.info()).collect(),
            scalars: m.scalars.clone(),
            skipped: m.skipped.len(),
            ..ReadReport::default()
        };
        report.skipped_lines = m.skipped.iter().take(SKIPPED_KEPT).cloned().collect();
        if opts.strict {
            if let Some(s) = m.skipped.first() {
                return Err(ReadError::new(name, Some(s.line), s.reason.clone()).into());
            }
        }
        let width = columns.len();
        Self::with_source(
            name,
            Source::Matrix { columns, next: 0 },
            report,
            width,
            opts,
        )
    }

    fn with_source(
        name: &str,
        src: Source<R>,
        report: ReadReport,
        width: usize,
        opts: &ReadOptions,
    ) -> Result<RowReader<R>> {
        let resolve = |sel: &ColumnSel| -> Result<usize> {
            match sel {
                ColumnSel::Index(i) if *i >= 1 && *i <= width => Ok(i - 1),
                ColumnSel::Index(i) => Err(ReadError::new(
                    name,
                    None,
                    format!("column {i} requested but rows have {width} values"),
                )
                .into()),
                ColumnSel::Name(n) => report
                    .file_columns
                    .iter()
                    .position(|c| c == n)
                    .or_else(|| {
                        report
                            .file_columns
                            .iter()
                            .position(|c| c.eq_ignore_ascii_case(n))
                    })
                    .ok_or_else(|| {
                        ReadError::new(
                            name,
                            None,
                            format!(
                                "no column named {n:?}; columns are {}",
                                report.file_columns.join(", ")
                            ),
                        )
                        .into()
                    }),
            }
        };
        let time_idx = opts.time_column.as_ref().map(resolve).transpose()?;
        let picked: Vec<usize> = match &opts.columns {
            Some(sel) => sel.iter().map(resolve).collect::<Result<_>>()?,
            None => (0..width).filter(|i| Some(*i) != time_idx).collect(),
        };
        if picked.is_empty() {
            return Err(ReadError::new(name, None, "no data columns left to read").into());
        }
        if let Some((k, &c)) = picked
            .iter()
            .enumerate()
            .find(|(k, c)| picked[..*k].contains(c))
        {
            let list = opts.columns.as_ref().map_or(0, Vec::len);
            return Err(ReadError::new(
                name,
                None,
                format!(
                    "the selected columns name column {} ({:?}) twice (selectors {} and {} of \
                     {list}): each axis needs a column of its own; check --columns",
                    c + 1,
                    report.file_columns[c],
                    picked.iter().position(|p| *p == c).map_or(0, |p| p + 1),
                    k + 1
                ),
            )
            .into());
        }
        if let Some(hz) = opts.rate_hz {
            if !(hz.is_finite() && hz > 0.0) {
                return Err(Error::Input(format!("rate {hz} Hz must be positive")));
            }
        }
        let names = picked
            .iter()
            .map(|&c| report.file_columns[c].clone())
            .collect();
        Ok(RowReader {
            name: name.to_string(),
            src,
            opts: opts.clone(),
            picked,
            time_idx,
            names,
            report,
            raw: Vec::with_capacity(width),
            values: Vec::with_capacity(width),
            at_start: true,
            done: false,
        })
    }

    /// Names of the selected columns, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The report so far (complete after [`RowReader::next_row`] returned `None`).
    pub fn report(&self) -> &ReadReport {
        &self.report
    }

    /// The input's name, as used in messages.
    pub fn source(&self) -> &str {
        &self.name
    }

    fn skip(&mut self, line: usize, reason: String, text: &[u8]) -> Result<()> {
        if self.opts.strict {
            return Err(strict_error(&self.name, line, &reason));
        }
        self.report.skipped += 1;
        if self.report.skipped_lines.len() < SKIPPED_KEPT {
            self.report.skipped_lines.push(SkippedLine {
                line,
                reason,
                text: cut(text),
            });
        }
        Ok(())
    }

    /// Fills `self.raw` with the next row of the file; returns its line, `None` at the end.
    fn next_raw(&mut self) -> Result<Option<usize>> {
        loop {
            let (lineno, fault) = match &mut self.src {
                Source::Matrix { columns, next } => {
                    let n = columns.first().map_or(0, Vec::len);
                    if *next >= n {
                        return Ok(None);
                    }
                    self.raw.clear();
                    self.raw.extend(columns.iter().map(|c| c[*next]));
                    *next += 1;
                    return Ok(Some(*next));
                }
                Source::Text {
                    lines,
                    replay,
                    layout,
                } => {
                    let (lineno, owned);
                    let line: &[u8] = match replay.pop_front() {
                        Some((n, l)) => {
                            lineno = n;
                            owned = l;
                            &owned
                        }
                        None => match lines.next_line().map_err(|e| line_error(&self.name, e))? {
                            Some((n, l)) => {
                                lineno = n;
                                l
                            }
                            None => {
                                self.report.lines = lines.line_number();
                                self.report.line_endings = lines.endings.describe().into();
                                self.report.bom = lines.bom;
                                return Ok(None);
                            }
                        },
                    };
                    match classify(line, layout.sep, layout.width, &mut self.raw) {
                        LineKind::Data => return Ok(Some(lineno)),
                        LineKind::Blank => continue,
                        LineKind::Width(n) => {
                            (lineno, Some((width_reason(n, layout.width), line.to_vec())))
                        }
                        LineKind::Bad(_) if Some(lineno) == layout.header_line => continue,
                        LineKind::Bad(f) => (
                            lineno,
                            Some((format!("not data: {}", f.describe()), line.to_vec())),
                        ),
                    }
                }
            };
            if let Some((reason, text)) = fault {
                self.skip(lineno, reason, &text)?;
            }
        }
    }

    /// The next data row, `None` at the end of the input.
    ///
    /// Errors: the input cannot be read, a line is over 1 MiB, `strict` and a line is not
    /// data, or the input ends without a single data row.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>> {
        if self.done {
            return Ok(None);
        }
        loop {
            let Some(line) = self.next_raw()? else {
                self.done = true;
                if self.report.data_rows == 0 {
                    return Err(self.empty_error().into());
                }
                return Ok(None);
            };
            self.values.clear();
            let scale = self.opts.scale;
            self.values
                .extend(self.picked.iter().map(|&c| self.raw[c] * scale));
            if self.at_start {
                if self.values.iter().all(|v| *v == 0.0) {
                    self.report.leading_zero_rows += 1;
                    if !self.opts.keep_zeros {
                        self.report.zeros_dropped = true;
                        continue;
                    }
                } else {
                    self.at_start = false;
                }
            }
            let index = self.report.data_rows;
            self.report.data_rows += 1;
            let time_s = match (self.time_idx, self.opts.rate_hz) {
                (Some(t), _) => Some(self.raw[t] * self.opts.time_scale),
                (None, Some(hz)) => Some(index as f64 / hz),
                (None, None) => None,
            };
            return Ok(Some(Row {
                line,
                values: &self.values,
                time_s,
            }));
        }
    }

    fn empty_error(&self) -> ReadError {
        empty_error(&self.name, &self.report)
    }

    /// Whether lines of the layout sample are still to be served.
    pub(super) fn sample_pending(&self) -> bool {
        matches!(&self.src, Source::Text { replay, .. } if !replay.is_empty())
    }

    /// Hands the rest of a text input over to the block reader ([`super::parallel`]), once
    /// the sample has been served; gives the reader back for a MATLAB file, at the end of the
    /// input or while the sample is pending.
    pub(super) fn into_handoff(self) -> std::result::Result<Handoff<R>, Box<Self>> {
        if self.done || self.sample_pending() {
            return Err(Box::new(self));
        }
        let Source::Text { lines, layout, .. } = self.src else {
            return Err(Box::new(self));
        };
        let (line, endings, bom) = (lines.line_number(), lines.endings, lines.bom);
        let read = lines.bytes;
        let (pending, inner, eof) = lines.into_rest();
        Ok(Handoff {
            name: self.name,
            read,
            pending,
            inner,
            eof,
            line,
            endings,
            bom,
            sep: layout.sep,
            width: layout.width,
            picked: self.picked,
            time_idx: self.time_idx,
            opts: self.opts,
            report: self.report,
            at_start: self.at_start,
        })
    }

    /// Reads to the end (if not there yet) and returns the report.
    pub fn finish(mut self) -> Result<ReadReport> {
        while self.next_row()?.is_some() {}
        Ok(self.report)
    }
}

/// A text input's state after the rows served so far, for [`super::parallel`] to go on.
pub(super) struct Handoff<R> {
    /// The input's name.
    pub name: String,
    /// Bytes read from the input so far.
    pub read: u64,
    /// Bytes read past the last line served.
    pub pending: Vec<u8>,
    /// The reader, after `pending`.
    pub inner: R,
    /// Whether `inner` has ended.
    pub eof: bool,
    /// Lines served so far.
    pub line: usize,
    /// Their endings.
    pub endings: Endings,
    /// Whether the input began with a byte-order mark.
    pub bom: bool,
    /// The layout's separator.
    pub sep: Sep,
    /// The layout's values per row.
    pub width: usize,
    /// Selected columns (0-based).
    pub picked: Vec<usize>,
    /// The time column (0-based).
    pub time_idx: Option<usize>,
    /// The options read with.
    pub opts: ReadOptions,
    /// The report so far.
    pub report: ReadReport,
    /// Whether every row so far had all selected values zero.
    pub at_start: bool,
}

/// The error for an input without data rows.
pub(super) fn empty_error(name: &str, report: &ReadReport) -> ReadError {
    if report.leading_zero_rows > 0 {
        return ReadError::new(
            name,
            None,
            format!(
                "all {} data rows are zero (a sensor that never became ready?); --keep-zeros reads them anyway",
                report.leading_zero_rows
            ),
        );
    }
    ReadError::new(name, None, "no data rows")
}

fn no_numbers(name: &str, sample: &[(usize, Vec<u8>)], lines: usize) -> ReadError {
    let first = sample.iter().find(|(_, l)| !l.trim_ascii().is_empty());
    match first {
        None => ReadError::new(name, None, "the file is empty (no lines with data)"),
        Some((n, l)) => {
            let sep = if l.contains(&b',') {
                Sep::Comma
            } else {
                Sep::Whitespace
            };
            let why = match parse_line(l, sep, &mut Vec::new(), None) {
                Err(f) => f.describe(),
                Ok(_) => "no values".into(),
            };
            ReadError::new(
                name,
                Some(*n),
                format!(
                    "no rows of numbers in {lines} lines; the first reads {:?} ({why}); expected numbers separated by , ; tab or spaces",
                    cut(l)
                ),
            )
        }
    }
}

fn select_arrays(
    name: &str,
    m: &MatFile,
    opts: &ReadOptions,
) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let listing = || {
        m.arrays
            .iter()
            .map(|a| format!("{} ({}x{})", a.name, a.rows, a.cols))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if m.arrays.is_empty() {
        return Err(ReadError::new(
            name,
            None,
            "no numeric arrays (name = [ ... ];) in this MATLAB file",
        )
        .into());
    }
    let wanted: Vec<&super::matlab::MatArray> = if let Some(list) = &opts.arrays {
        list.iter()
            .map(|n| {
                m.array(n).ok_or_else(|| {
                    Error::from(ReadError::new(
                        name,
                        None,
                        format!("no array named {n:?}; arrays are {}", listing()),
                    ))
                })
            })
            .collect::<Result<_>>()?
    } else {
        let named: Vec<_> = opts
            .columns
            .iter()
            .flatten()
            .chain(opts.time_column.iter())
            .filter_map(|c| match c {
                ColumnSel::Name(n) => m.array(n),
                ColumnSel::Index(_) => None,
            })
            .collect();
        let mut uniq: Vec<&super::matlab::MatArray> = Vec::new();
        for a in named {
            if !uniq.iter().any(|u| u.name == a.name) {
                uniq.push(a);
            }
        }
        if !uniq.is_empty() {
            uniq
        } else if m
            .arrays
            .iter()
            .all(|a| a.samples() == m.arrays[0].samples())
        {
            m.arrays.iter().collect()
        } else {
            return Err(Error::Input(format!(
                "{name}: holds {} arrays of different lengths: {}; choose with --array NAME",
                m.arrays.len(),
                listing()
            )));
        }
    };
    let n = wanted[0].samples();
    if let Some(b) = wanted.iter().find(|a| a.samples() != n) {
        return Err(Error::Input(format!(
            "{name}: arrays {} ({} samples) and {} ({} samples) differ in length and cannot be read side by side",
            wanted[0].name,
            n,
            b.name,
            b.samples()
        )));
    }
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for a in wanted {
        names.extend(a.column_names());
        columns.extend(a.columns());
    }
    Ok((names, columns))
}

/// Calls `f` with each row of `reader` and returns the report. Memory stays flat.
pub fn for_each_row<R: Read>(
    name: &str,
    reader: R,
    opts: &ReadOptions,
    mut f: impl FnMut(Row<'_>) -> Result<()>,
) -> Result<ReadReport> {
    let mut rr = RowReader::new(name, reader, opts)?;
    while let Some(row) = rr.next_row()? {
        f(row)?;
    }
    rr.finish()
}
