//! The streaming reader: rows one at a time, in memory that does not grow with the file.
//!
//! [`RowReader`] reads a sample from the start of the input to detect the layout
//! ([`super::detect`]), replays it, then parses line by line. Each [`Row`] holds the selected
//! columns already multiplied by the scale, and the time in seconds when a time column or a
//! rate is given. MATLAB scripts are the exception: they are read whole (they are small) and
//! their arrays served as rows.

use std::collections::{HashMap, VecDeque};
use std::io::Read;

use super::decode::Decoded;
use super::detect::{detect, split_unit, Layout};
use super::line::{is_banner, is_comment, parse_fields, FieldKind, Sep};
use super::lines::{Endings, LineError, LineReader, MAX_LINE};
use super::matlab::{is_array_start, parse_matlab, MatFile};
use super::pick::pick;
use super::record::{is_nmea, kinds, label_matches, nmea_checksum, record_label, Kind};
use super::shape::{Filter, LineKind, Scratch, Shape};
use super::table::{
    counted, max_rows_held, ColumnSel, LateKinds, ReadError, ReadOptions, ReadReport, RecordKind,
    SkippedLine, MAX_COLUMNS, SKIPPED_KEPT,
};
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
        lines: Box<LineReader<Decoded<R>>>,
        replay: VecDeque<(usize, Vec<u8>)>,
        layout: Layout,
    },
    Matrix {
        columns: Vec<Vec<f64>>,
        next: usize,
    },
}

/// What a reader is opened for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    /// Rows of the selected columns (all, or the triple named for `sensor`).
    Rows,
    /// Three columns, x, y, z: without `columns`, the one triple the names allow.
    Three,
    /// A look at the file (`inspect`): a log of several record kinds without `record` is
    /// read as its first kind, to count them all, instead of being refused.
    List,
}

/// What the layout sample says before its layout is detected: NMEA sentences, record
/// kinds, the kind read, and the lines to detect the layout from.
struct Prepared {
    nmea: bool,
    kinds: Vec<Kind>,
    read: Option<usize>,
    /// The sample with checksums cut off and other kinds' lines left out (`None`: as read).
    sample: Option<Vec<(usize, Vec<u8>)>>,
}

/// The sample lines of kind `read` (all kinds for `None`), checksums checked and cut off
/// when `nmea` (a sentence that fails is left out).
fn sample_of(
    sample: &[(usize, Vec<u8>)],
    nmea: bool,
    kinds: &[Kind],
    read: Option<usize>,
) -> Vec<(usize, Vec<u8>)> {
    sample
        .iter()
        .filter_map(|(n, l)| {
            let l = match nmea.then(|| nmea_checksum(l)).flatten() {
                Some(Ok(star)) => &l[..star],
                Some(Err(_)) => return None,
                None => &l[..],
            };
            let other = read.is_some_and(|k| {
                record_label(l).is_some_and(|lab| lab != kinds[k].label.as_bytes())
            });
            (!other).then(|| (*n, l.to_vec()))
        })
        .collect()
}

/// Each kind with the names of its columns (detected from its lines of the sample).
fn kinds_listed(name: &str, sample: &[(usize, Vec<u8>)], p: &Prepared) -> Vec<RecordKind> {
    (0..p.kinds.len())
        .map(|k| {
            let lines = sample_of(sample, p.nmea, &p.kinds, Some(k));
            let columns = match detect(name, &lines) {
                Ok(Some(l)) => l.names,
                _ => Vec::new(),
            };
            RecordKind {
                label: p.kinds[k].label.clone(),
                lines: p.kinds[k].lines,
                columns,
            }
        })
        .collect()
}

/// `time (250 lines: time), Gyro (250 lines: x, y, z)`.
fn describe_kinds(kinds: &[RecordKind]) -> String {
    kinds
        .iter()
        .map(|k| {
            format!(
                "{} ({}: {})",
                k.label,
                counted(k.lines, "line"),
                if k.columns.is_empty() {
                    "no numeric columns".to_string()
                } else {
                    k.columns.join(", ")
                }
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl Prepared {
    /// Looks at the sample: NMEA sentences, record kinds and the one `opts.record` names
    /// (`mode` [`Mode::List`] takes the first of several when none is named).
    ///
    /// Errors: `opts.record` names no kind of the log, or the log holds several kinds and
    /// none is named (outside [`Mode::List`]).
    fn new(
        name: &str,
        sample: &[(usize, Vec<u8>)],
        opts: &ReadOptions,
        mode: Mode,
        whole: bool,
    ) -> Result<Prepared> {
        let nmea = is_nmea(sample);
        let found = if nmea {
            kinds(&sample_of(sample, nmea, &[], None))
        } else {
            kinds(sample)
        };
        let mut p = Prepared {
            nmea,
            kinds: found,
            read: None,
            sample: None,
        };
        let within = if whole {
            String::new()
        } else {
            format!(" in the first {}", counted(sample.len(), "line"))
        };
        match &opts.record {
            Some(want) => {
                let exact = p.kinds.iter().position(|k| k.label == *want);
                p.read =
                    exact.or_else(|| p.kinds.iter().position(|k| label_matches(&k.label, want)));
                if p.read.is_none() {
                    let listed = kinds_listed(name, sample, &p);
                    return Err(ReadError::new(
                        name,
                        None,
                        if listed.is_empty() {
                            format!(
                                "--record {want}: no label starts the lines of this \
                                 log{within} (record kinds are labels such as `Gyro:` or \
                                 `$VNYMR` that start many lines); read it without --record"
                            )
                        } else {
                            format!(
                                "--record {want}: no record kind {want:?}{within}; the \
                                 kinds are {}",
                                describe_kinds(&listed)
                            )
                        },
                    )
                    .into());
                }
            }
            None if p.kinds.len() >= 2 && mode == Mode::List => p.read = Some(0),
            None if p.kinds.len() >= 2 => {
                let listed = kinds_listed(name, sample, &p);
                return Err(ReadError::new(
                    name,
                    None,
                    format!(
                        "lines of {} kinds of record, each starting with its \
                         label{within}: {}; read one kind at a time with --record LABEL \
                         (e.g. --record {})",
                        listed.len(),
                        describe_kinds(&listed),
                        listed
                            .iter()
                            .find(|k| k.columns.len() >= 3)
                            .unwrap_or(&listed[0])
                            .label
                    ),
                )
                .into());
            }
            None => {}
        }
        if nmea || p.read.is_some() {
            p.sample = Some(sample_of(sample, nmea, &p.kinds, p.read));
        }
        Ok(p)
    }

    /// The filter rows of this log pass, if any (a log of one record kind has one too: a
    /// line of another label is no row of it).
    fn filter(&self) -> Option<Box<Filter>> {
        (self.nmea || self.read.is_some() || self.kinds.len() == 1).then(|| {
            Box::new(Filter {
                nmea: self.nmea,
                kinds: self
                    .kinds
                    .iter()
                    .map(|k| k.label.as_bytes().to_vec())
                    .collect(),
                record: self.read,
            })
        })
    }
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
    scratch: Scratch,
    values: Vec<f64>,
    at_start: bool,
    done: bool,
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

/// A line as quoted in reports: its first 80 characters, a tab as a space (it separates
/// fields and must stay visible as a gap), other control characters as U+FFFD.
pub(super) fn cut(line: &[u8]) -> String {
    String::from_utf8_lossy(&line[..line.len().min(160)])
        .chars()
        .map(|c| match c {
            '\t' => ' ',
            c if c.is_control() => '\u{fffd}',
            c => c,
        })
        .take(80)
        .collect()
}

impl<R: Read> RowReader<R> {
    /// Starts reading `reader`; `name` is used in messages. Detects the layout and resolves
    /// the column selection, so names and errors about columns come before any row.
    pub fn new(name: &str, reader: R, opts: &ReadOptions) -> Result<RowReader<R>> {
        Self::open(name, reader, opts, Mode::Rows)
    }

    /// [`RowReader::new`] for what `mode` says.
    pub(super) fn open(
        name: &str,
        reader: R,
        opts: &ReadOptions,
        mode: Mode,
    ) -> Result<RowReader<R>> {
        let decoded = Decoded::new(reader);
        let encoding = decoded.encoding().describe();
        let mut lines = LineReader::new(decoded);
        let mut sample: Vec<(usize, Vec<u8>)> = Vec::new();
        let mut bytes = 0usize;
        let mut eof = false;
        let mut limit = SAMPLE_BYTES;
        let (mut layout, prepared, listed) = loop {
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
                return Self::matlab(name, lines, sample, opts, encoding);
            }
            let prepared = Prepared::new(name, &sample, opts, mode, eof)?;
            let lines_for = prepared.sample.as_deref().unwrap_or(&sample);
            match detect(name, lines_for)? {
                Some(layout) => {
                    let listed = if prepared.read.is_some() {
                        kinds_listed(name, &sample, &prepared)
                    } else {
                        Vec::new()
                    };
                    break (layout, prepared, listed);
                }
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
                None => {
                    let lines_for = prepared.sample.as_deref().unwrap_or(&sample);
                    return Err(no_numbers(name, lines_for, lines.line_number()).into());
                }
            }
        };
        layout.shape.filter = prepared.filter();
        // Counted again, over the whole file, as the lines are classified.
        let records: Vec<RecordKind> = listed
            .into_iter()
            .map(|k| RecordKind { lines: 0, ..k })
            .collect();
        let record = opts
            .record
            .as_ref()
            .and(prepared.read)
            .map(|k| prepared.kinds[k].label.clone());
        let shape = &layout.shape;
        let report = ReadReport {
            format: layout.format().into(),
            separator: if shape.fields == 1 {
                "none (one column)".into()
            } else {
                shape.sep.describe().into()
            },
            file_columns: layout.names.clone(),
            column_units: layout.units.clone(),
            column_fields: shape.data_fields().iter().map(|f| f + 1).collect(),
            fields: shape.fields,
            records,
            record,
            checksums: prepared.nmea,
            late: LateKinds {
                watch: prepared.read.is_none() && mode != Mode::List,
                known: (prepared.kinds.len() == 1).then(|| prepared.kinds[0].label.clone()),
                labels: Vec::new(),
            },
            skipped_columns: layout.skipped_columns.clone(),
            encoding: encoding.into(),
            header_line: layout.header_line,
            ..ReadReport::default()
        };
        let width = shape.width;
        let src = Source::Text {
            lines: Box::new(lines),
            replay: sample.into(),
            layout,
        };
        Self::with_source(name, src, report, width, opts, mode)
    }

    fn matlab(
        name: &str,
        mut lines: LineReader<Decoded<R>>,
        sample: Vec<(usize, Vec<u8>)>,
        opts: &ReadOptions,
        encoding: &str,
    ) -> Result<RowReader<R>> {
        let mut text = Vec::new();
        for (_, l) in &sample {
            text.extend_from_slice(l);
            text.push(b'\n');
        }
        // The script is held whole: at most the bytes of the values a read may hold.
        let max_bytes = max_rows_held(1).saturating_mul(8);
        while let Some((at, l)) = lines.next_line().map_err(|e| line_error(name, e))? {
            text.extend_from_slice(l);
            text.push(b'\n');
            if text.len() > max_bytes {
                return Err(ReadError::new(
                    name,
                    Some(at),
                    format!(
                        "a MATLAB script over {max_bytes} bytes: more than a command holds in \
                         memory; raise the cap with IMUCAL_MAX_VALUES (values of 8 bytes)"
                    ),
                )
                .into());
            }
        }
        let m = parse_matlab(name, &text)?;
        let (names, columns) = select_arrays(name, &m, opts)?;
        let mut report = ReadReport {
            format: "matlab".into(),
            separator: "matlab".into(),
            encoding: encoding.into(),
            column_fields: (1..=names.len()).collect(),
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
            Mode::Rows,
        )
    }

    fn with_source(
        name: &str,
        mut src: Source<R>,
        mut report: ReadReport,
        width: usize,
        opts: &ReadOptions,
        mode: Mode,
    ) -> Result<RowReader<R>> {
        let resolve = |sel: &ColumnSel| -> Result<usize> {
            match sel {
                ColumnSel::Index(i) => report
                    .column_fields
                    .iter()
                    .position(|f| f == i)
                    .ok_or_else(|| column_error(name, &report, *i).into()),
                ColumnSel::Name(n) => column_by_name(name, &report, n)?.ok_or_else(|| {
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
            None => {
                let data: Vec<usize> = (0..width).filter(|i| Some(*i) != time_idx).collect();
                let three = mode == Mode::Three;
                match pick(
                    &report.file_columns,
                    &report.column_fields,
                    &data,
                    opts.sensor,
                    three,
                ) {
                    Ok(Some((at, why))) => {
                        report.picked = Some(why);
                        at.to_vec()
                    }
                    Ok(None) => data,
                    Err(why) => return Err(ReadError::new(name, None, why).into()),
                }
            }
        };
        if picked.is_empty() {
            return Err(ReadError::new(name, None, "no data columns left to read").into());
        }
        // The first selector of each column, to find one named twice in one pass.
        let mut first_of = std::collections::HashMap::with_capacity(picked.len());
        let twice = picked
            .iter()
            .enumerate()
            .find_map(|(k, &c)| first_of.insert(c, k).map(|j| (j, k, c)));
        if let Some((j, k, c)) = twice {
            let list = opts.columns.as_ref().map_or(0, Vec::len);
            return Err(ReadError::new(
                name,
                None,
                format!(
                    "the selected columns name column {} ({:?}) twice (selectors {} and {} of \
                     {list}): each axis needs a column of its own; check --columns",
                    c + 1,
                    report.file_columns[c],
                    j + 1,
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
        if let Source::Text { layout, .. } = &mut src {
            layout.shape.need(picked.iter().copied().chain(time_idx));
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
            scratch: Scratch::default(),
            values: Vec::with_capacity(width),
            at_start: true,
            done: false,
        })
    }

    /// Names of the selected columns, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The file's 1-based field of each selected column (as `--columns` counts them).
    pub fn fields(&self) -> Vec<usize> {
        self.picked
            .iter()
            .map(|&c| self.report.column_fields[c])
            .collect()
    }

    /// The unit the header gives each selected column (`ns` for `timestamp [ns]`), empty
    /// when it gives none.
    pub fn units(&self) -> Vec<String> {
        self.picked
            .iter()
            .map(|&c| self.report.column_units.get(c).cloned().unwrap_or_default())
            .collect()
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
                    // A line of the layout sample: its labels were judged with the sample's.
                    let sampled = !replay.is_empty();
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
                                add_records(&mut self.report, &mut self.scratch);
                                let lines = self.report.lines;
                                if let Some(e) = self.report.late.refusal(&self.name, lines) {
                                    return Err(e.into());
                                }
                                return Ok(None);
                            }
                        },
                    };
                    let kind = layout
                        .shape
                        .classify(line, &mut self.raw, &mut self.scratch);
                    match kind {
                        LineKind::Data => return Ok(Some(lineno)),
                        _ if Some(lineno) == layout.header_line => continue,
                        LineKind::Comment if !self.opts.strict => {
                            self.report.comment_lines += 1;
                            continue;
                        }
                        k => {
                            if self.report.late.watch && !sampled {
                                if let Some(label) = Shape::late_label(&k, line) {
                                    self.report.late.note(label, lineno);
                                }
                            }
                            (lineno, layout.shape.reason(&k).map(|r| (r, line.to_vec())))
                        }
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

    /// The input's name, as used in messages.
    pub(super) fn source_name(&self) -> &str {
        &self.name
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
        let mut report = self.report;
        let mut scratch = self.scratch;
        add_records(&mut report, &mut scratch);
        let (pending, inner, eof) = (*lines).into_rest();
        Ok(Handoff {
            name: self.name,
            read,
            pending,
            inner,
            eof,
            line,
            endings,
            bom,
            shape: layout.shape,
            picked: self.picked,
            time_idx: self.time_idx,
            opts: self.opts,
            report,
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
    pub inner: Decoded<R>,
    /// Whether `inner` has ended.
    pub eof: bool,
    /// Lines served so far.
    pub line: usize,
    /// Their endings.
    pub endings: Endings,
    /// Whether the input began with a byte-order mark.
    pub bom: bool,
    /// The rows' shape.
    pub shape: Shape,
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

/// Adds the lines of each record kind counted in `scratch` to the report's, and clears them.
pub(super) fn add_records(report: &mut ReadReport, scratch: &mut Scratch) {
    for (k, n) in report.records.iter_mut().zip(&scratch.records) {
        k.lines += n;
    }
    scratch.records.clear();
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

/// The 0-based position of the column called `n` among the file's columns: the exact name,
/// else the one name equal to it ignoring ASCII case. A name that two columns carry (by
/// either rule) is refused as ambiguous, naming both fields, so that `--columns ax` never
/// silently takes the first of two `ax` columns.
fn column_by_name(source: &str, report: &ReadReport, n: &str) -> Result<Option<usize>> {
    let columns = &report.file_columns;
    // `timestamp [ns]` or `timestamp(ms)` as the header wrote it names `timestamp`.
    let (bare, _) = split_unit(n);
    let n = if columns.iter().any(|c| c == n) {
        n
    } else {
        bare.as_str()
    };
    let field = |i: usize| report.column_fields.get(i).copied().unwrap_or(i + 1);
    let exact: Vec<usize> = (0..columns.len()).filter(|&i| columns[i] == *n).collect();
    let found = if exact.is_empty() {
        (0..columns.len())
            .filter(|&i| columns[i].eq_ignore_ascii_case(n))
            .collect()
    } else {
        exact
    };
    match found[..] {
        [] => Ok(None),
        [one] => Ok(Some(one)),
        [a, b, ..] => Err(ReadError::new(
            source,
            None,
            format!(
                "the column name {n:?} is ambiguous: the header gives it to {} columns (fields \
                 {} and {}); select the one you mean by its number (e.g. {} in --columns), or \
                 rename the header",
                found.len(),
                field(a),
                field(b),
                field(a)
            ),
        )
        .into()),
    }
}

/// The error for a selected column index that is not a numeric column of the file.
fn column_error(name: &str, report: &ReadReport, i: usize) -> ReadError {
    let numeric = || {
        report
            .column_fields
            .iter()
            .map(|f| f.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    if let Some(c) = report.skipped_columns.iter().find(|c| c.field == i) {
        return ReadError::new(
            name,
            None,
            format!(
                "column {i} is not a numeric column: it is {} in {} of the first {} rows (e.g. {:?}); the numeric columns are fields {} (--columns counts the file's fields)",
                if c.kind == "blank" { "blank" } else { "text" },
                c.rows - c.numeric,
                c.rows,
                c.sample,
                numeric()
            ),
        );
    }
    if report.skipped_columns.is_empty() {
        let width = report.file_columns.len();
        return ReadError::new(
            name,
            None,
            format!("column {i} requested but rows have {width} values"),
        );
    }
    ReadError::new(
        name,
        None,
        format!(
            "column {i} requested but rows have {} fields; the numeric columns are fields {}",
            report.fields,
            numeric()
        ),
    )
}

/// `51884` as `51,884`.
fn grouped(n: usize) -> String {
    let d = n.to_string();
    let mut out = String::new();
    for (i, c) in d.chars().enumerate() {
        if i > 0 && (d.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The error for an input in which no layout reads a row: the field and reason that fail
/// in most of the lines that hold numbers, not merely the first line.
fn no_numbers(name: &str, sample: &[(usize, Vec<u8>)], lines: usize) -> ReadError {
    let text: Vec<&(usize, Vec<u8>)> = sample
        .iter()
        .filter(|(_, l)| !(l.trim_ascii().is_empty() || is_comment(l) || is_banner(l)))
        .collect();
    let Some(&&(first_line, ref first)) = text.first() else {
        return ReadError::new(
            name,
            None,
            if sample.iter().all(|(_, l)| l.trim_ascii().is_empty()) {
                "the file is empty (no lines with data)".to_string()
            } else {
                format!("no rows of numbers in {lines} lines: only comments and banners")
            },
        );
    };
    // The separator under which the lines hold the most numbers (else the most fields).
    let mut values = Vec::new();
    let mut kinds = Vec::new();
    let mut best: Option<((usize, usize), Sep)> = None;
    for sep in [Sep::Comma, Sep::Semicolon, Sep::Tab, Sep::Whitespace] {
        let mut score = (0, 0);
        for (_, l) in &text {
            score.1 += parse_fields(l, sep, &mut values, &mut kinds, None);
            score.0 += kinds.iter().filter(|&&k| k == FieldKind::Num).count();
        }
        if best.is_none_or(|(b, _)| score > b) {
            best = Some((score, sep));
        }
    }
    let whole = if sample.len() >= lines {
        format!("{} lines", grouped(lines))
    } else {
        format!("the first {} lines", grouped(sample.len()))
    };
    let Some((_, sep)) = best else {
        return ReadError::new(
            name,
            Some(first_line),
            format!("no rows of numbers in {whole}"),
        );
    };
    // Lines wider than a log may be never decide the layout.
    let wide = text.iter().find_map(|(n, l)| {
        let fields = parse_fields(l, sep, &mut values, &mut kinds, None);
        (fields > MAX_COLUMNS).then_some((*n, fields))
    });
    if let Some((at, fields)) = wide {
        return ReadError::new(
            name,
            Some(at),
            format!(
                "no rows of numbers in {whole}: line {at} has {} fields (separator {}), more \
                 than the {} columns a log may have; is this a log of samples, one per line?",
                grouped(fields),
                sep.describe(),
                grouped(MAX_COLUMNS)
            ),
        );
    }
    // Among the lines with numbers, if any (else all), the commonest fault.
    let any_numbers = text.iter().any(|(_, l)| {
        parse_fields(l, sep, &mut values, &mut kinds, None);
        kinds.contains(&FieldKind::Num)
    });
    // (field, kind) -> (lines, first line)
    let mut tally: HashMap<(usize, FieldKind), (usize, usize)> = HashMap::new();
    let mut with_numbers = 0;
    for (n, l) in &text {
        parse_fields(l, sep, &mut values, &mut kinds, None);
        // Counted over the lines that hold numbers; the example is the first line with it.
        let counted = usize::from(!any_numbers || kinds.contains(&FieldKind::Num));
        with_numbers += counted;
        for (f, &k) in kinds.iter().enumerate() {
            if k == FieldKind::Num {
                continue;
            }
            tally.entry((f + 1, k)).or_insert((0, *n)).0 += counted;
        }
    }
    // The most lines; among equals the first field, then the kind met last.
    let Some((&(field, kind), &(count, at))) = tally
        .iter()
        .max_by_key(|(&(f, _), &(c, first))| (c, std::cmp::Reverse(f), first))
    else {
        return ReadError::new(
            name,
            Some(first_line),
            format!("no rows of numbers in {whole}"),
        );
    };
    let what = match kind {
        FieldKind::Empty | FieldKind::Num => "is empty".to_string(),
        FieldKind::Text(e) => format!("is {}", e.describe()),
    };
    let example = &sample
        .iter()
        .find(|(n, _)| *n == at)
        .map_or(first, |(_, l)| l);
    ReadError::new(
        name,
        Some(at),
        format!(
            "no rows of numbers in {whole}: field {field} {what} in {} of {} {} (separator {}), e.g. {:?}",
            grouped(count),
            grouped(with_numbers),
            if any_numbers {
                "lines that hold numbers"
            } else {
                "lines"
            },
            sep.describe(),
            cut(example)
        ),
    )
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
        return Err(match m.broken.first() {
            Some((_, e)) => e.clone(),
            None => ReadError::new(
                name,
                None,
                "no numeric arrays (name = [ ... ];) in this MATLAB file",
            ),
        }
        .into());
    }
    let wanted: Vec<&super::matlab::MatArray> = if let Some(list) = &opts.arrays {
        list.iter()
            .map(|n| {
                m.array(n).ok_or_else(|| {
                    match m.broken.iter().find(|(b, _)| b.eq_ignore_ascii_case(n)) {
                        Some((_, e)) => Error::from(e.clone()),
                        None => Error::from(ReadError::new(
                            name,
                            None,
                            format!("no array named {n:?}; arrays are {}", listing()),
                        )),
                    }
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

#[cfg(test)]
mod tests {
    use super::cut;

    #[test]
    fn quoted_lines_show_tabs_as_gaps() {
        assert_eq!(cut(b"1\t2\t3\0x"), "1 2 3\u{fffd}x");
    }
}
