//! What the reader is asked for ([`ReadOptions`]) and what it returns ([`Table`],
//! [`ReadReport`], [`ReadError`]).

use std::sync::atomic::{AtomicUsize, Ordering};

pub use crate::error::ReadError;
use crate::error::{Error, Result};

/// How many skipped lines a [`ReadReport`] keeps verbatim (the count is always exact).
pub const SKIPPED_KEPT: usize = 10;

/// How many values a read holds in memory by default: 2^28 (2 GiB of `f64`), the selected
/// columns of every kept row and their times. That is 24 hours of three axes at 1 kHz; an
/// endless pipe or a wrong file is refused when it goes past, instead of filling memory.
/// Streaming reads ([`super::for_each_row`], `inspect`) hold nothing and have no cap.
pub const MAX_VALUES: usize = 1 << 28;

/// The most fields a line of a log may have: 4,096. Wider lines never decide the layout
/// (they are read as skipped lines), so the columns and what is kept per column (names,
/// units, `inspect`'s statistics) stay within a few megabytes whatever the input; a file
/// whose lines are all wider is refused, naming the line and its field count.
pub const MAX_COLUMNS: usize = 4096;

/// The cap in force ([`set_max_values`]).
static MAX_VALUES_HELD: AtomicUsize = AtomicUsize::new(MAX_VALUES);

/// Sets how many values a read may hold in memory from now on, for the whole process (the
/// `IMUCAL_MAX_VALUES` environment variable of the `imucal` binary); [`MAX_VALUES`] unless
/// set.
pub fn set_max_values(n: usize) {
    MAX_VALUES_HELD.store(n, Ordering::Relaxed);
}

/// Sets the cap on values held ([`set_max_values`]) from the environment variable
/// `IMUCAL_MAX_VALUES` when it is set.
///
/// Errors: [`Error::Input`] when it is not a positive whole number.
pub fn max_values_from_env() -> Result<()> {
    let Some(text) = std::env::var_os("IMUCAL_MAX_VALUES") else {
        return Ok(());
    };
    match text.to_str().and_then(|t| t.trim().parse::<usize>().ok()) {
        Some(n) if n > 0 => {
            set_max_values(n);
            Ok(())
        }
        _ => Err(Error::Input(format!(
            "IMUCAL_MAX_VALUES={text:?} is not a positive whole number of values (the default \
             is {MAX_VALUES})"
        ))),
    }
}

/// How many rows of `per_row` values a read may hold ([`set_max_values`]).
pub(super) fn max_rows_held(per_row: usize) -> usize {
    MAX_VALUES_HELD.load(Ordering::Relaxed) / per_row.max(1)
}

/// The error for a read that went past the cap on values held ([`max_rows_held`]) at `line`.
pub(super) fn too_many_values(name: &str, line: usize, rows: usize, per_row: usize) -> Error {
    let cap = MAX_VALUES_HELD.load(Ordering::Relaxed);
    ReadError::new(
        name,
        Some(line),
        format!(
            "more than {rows} rows of {per_row} values: a command holds at most {cap} values \
             in memory ({} MiB); read a shorter log, select fewer columns with --columns, or \
             raise the cap with IMUCAL_MAX_VALUES",
            cap / (1 << 17)
        ),
    )
    .into()
}

/// A column chosen by 1-based index or by header name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnSel {
    /// 1-based column index.
    Index(usize),
    /// Column name from the header row, a field label or a MATLAB array (case-insensitive).
    Name(String),
}

impl ColumnSel {
    /// Parses one selector: a positive integer is an index, anything else a name.
    pub fn parse(s: &str) -> std::result::Result<ColumnSel, String> {
        let s = s.trim();
        if s.is_empty() {
            return Err("empty column selector".into());
        }
        match s.parse::<usize>() {
            Ok(0) => Err("column indices start at 1".into()),
            Ok(i) => Ok(ColumnSel::Index(i)),
            Err(_) => Ok(ColumnSel::Name(s.to_string())),
        }
    }

    /// Parses a comma-separated list such as `2,3,4` or `mx,my,mz`.
    pub fn parse_list(s: &str) -> std::result::Result<Vec<ColumnSel>, String> {
        s.split(',').map(ColumnSel::parse).collect()
    }
}

/// Sample rates accepted wherever a rate is given (`--rate`, a lab manifest's `rate`, the
/// simulators), Hz: one sample in 30 years to a GHz, so that every interval, tau and
/// frequency derived from it stays a finite number.
pub const RATE_HZ: (f64, f64) = (1e-9, 1e9);

/// Time-column scales accepted (`--time-scale`, a manifest's `time_scale`), seconds per unit:
/// nanoseconds to years, with margin.
pub const TIME_SCALE: (f64, f64) = (1e-12, 1e9);

/// Checks a sample rate against [`RATE_HZ`]; `name` is how the user gave it (`--rate`,
/// `rate`), for the message.
pub fn check_rate(name: &str, hz: f64) -> Result<f64> {
    if hz.is_finite() && (RATE_HZ.0..=RATE_HZ.1).contains(&hz) {
        return Ok(hz);
    }
    Err(Error::Input(format!(
        "{name} {hz}: a sample rate must be between {:e} and {:e} Hz",
        RATE_HZ.0, RATE_HZ.1
    )))
}

/// Checks a time-column scale against [`TIME_SCALE`]; `name` as for [`check_rate`].
pub fn check_time_scale(name: &str, seconds_per_unit: f64) -> Result<f64> {
    let s = seconds_per_unit;
    if s.is_finite() && (TIME_SCALE.0..=TIME_SCALE.1).contains(&s) {
        return Ok(s);
    }
    Err(Error::Input(format!(
        "{name} {s}: seconds per unit of the time column must be between {:e} and {:e} \
         (0.001 for milliseconds)",
        TIME_SCALE.0, TIME_SCALE.1
    )))
}

/// What to read from a log and how to convert it.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// Columns to keep, in order; `None` keeps every data column (except the time column).
    pub columns: Option<Vec<ColumnSel>>,
    /// MATLAB array names to read from a `.m` script, each a column group.
    pub arrays: Option<Vec<String>>,
    /// Multiplier from raw units to physical units, applied to every kept column.
    pub scale: f64,
    /// Column holding time stamps, if any.
    pub time_column: Option<ColumnSel>,
    /// Seconds per unit of the time column (0.001 for milliseconds).
    pub time_scale: f64,
    /// Sample rate in Hz, when the log has no time column.
    pub rate_hz: Option<f64>,
    /// Keep leading all-zero rows (sensors print them before they are ready).
    pub keep_zeros: bool,
    /// Treat any skipped line as an error.
    pub strict: bool,
    /// The record kind to read from a log that holds several (`--record`): the label that
    /// starts its lines (`Gyro`, `$VNYMR`; case and a leading `$` do not matter).
    pub record: Option<String>,
    /// The sensor the columns are for, when the command knows it (`--sensor`, or the
    /// command's own): without `columns`, the x, y, z columns named for it are read.
    pub sensor: Option<crate::core::SensorKind>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            columns: None,
            arrays: None,
            scale: 1.0,
            time_column: None,
            time_scale: 1.0,
            rate_hz: None,
            keep_zeros: false,
            strict: false,
            record: None,
            sensor: None,
        }
    }
}

/// One line the reader did not use, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkippedLine {
    /// 1-based line number in the file.
    pub line: usize,
    /// Why it was skipped.
    pub reason: String,
    /// The line's text, cut to 80 characters.
    pub text: String,
}

/// A scalar assignment found in a MATLAB script (`R = 1;`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Scalar {
    /// Variable name.
    pub name: String,
    /// Its value.
    pub value: f64,
    /// 1-based line of the assignment.
    pub line: usize,
}

/// A numeric array found in a MATLAB script (`Xmeas = [ ... ];`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ArrayInfo {
    /// Variable name.
    pub name: String,
    /// Rows as written (a single-row array `[1 2 3]` is read as a column of samples).
    pub rows: usize,
    /// Columns as written.
    pub cols: usize,
    /// 1-based line where the assignment starts.
    pub line: usize,
}

/// A column of a delimited log that is not data: blank or text in (nearly) every row, such as
/// a spacer field (`1, 2, 3, , 4, 5, 6`), a sensor tag (`imu9`) or a status word. Its rows are
/// kept; the column is left out of the numeric table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkippedColumn {
    /// 1-based field of the file (how `--columns` counts).
    pub field: usize,
    /// Its name in the header, if the file has one.
    pub name: Option<String>,
    /// `blank` (empty in every row) or `text`.
    pub kind: String,
    /// Rows of the layout sample in which it holds a number.
    pub numeric: usize,
    /// Rows of the layout sample looked at.
    pub rows: usize,
    /// A value it holds, as written (empty for a blank column).
    pub sample: String,
}

/// A kind of record in a log that prints one line per sensor (`Gyro: x= ...`, `Mag: x= ...`)
/// or per message (`$VNYMR,...`, `$VNINS,...`): the label starting its lines.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RecordKind {
    /// The label as written (`Gyro`, `$VNYMR`).
    pub label: String,
    /// Lines that carry it: in the whole file when a kind was read (`--record`), else in the
    /// layout sample (the first 1000 lines or 256 KiB).
    pub lines: usize,
    /// Names of its numeric columns.
    pub columns: Vec<String>,
}

/// What the reader understood of a file.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ReadReport {
    /// Detected layout: `delimited`, `labelled` (`X: 1, Y: 2`) or `matlab`.
    pub format: String,
    /// Detected separator: `,`, `;`, `tab`, `whitespace` (or `matlab`).
    pub separator: String,
    /// Names of the file's numeric columns (from the header, labels or arrays, else `c1`,
    /// ... numbered by field).
    pub file_columns: Vec<String>,
    /// The 1-based field of the file that holds each of `file_columns` (for MATLAB arrays,
    /// the column's position); it differs from the position in `file_columns` after a
    /// skipped column.
    pub column_fields: Vec<usize>,
    /// The unit the header gives each of `file_columns` (`ns` for `timestamp [ns]`), empty
    /// when it gives none.
    pub column_units: Vec<String>,
    /// Fields per row in the file, numeric or not (0 for MATLAB scripts).
    pub fields: usize,
    /// Columns that are not data (blank or text in every row), left out of the table.
    pub skipped_columns: Vec<SkippedColumn>,
    /// The text encoding: `UTF-8` (ASCII included), `UTF-16LE` or `UTF-16BE` (decoded).
    pub encoding: String,
    /// Line of the header row, if there was one.
    pub header_line: Option<usize>,
    /// Lines in the file (any line ending).
    pub lines: usize,
    /// Line endings: `LF`, `CRLF`, `CR`, `mixed` or `none`.
    pub line_endings: String,
    /// Whether the file began with a byte-order mark (UTF-8, or UTF-16 before decoding).
    pub bom: bool,
    /// Rows of data kept.
    pub data_rows: usize,
    /// Lines skipped (banners, junk, rows that do not fit), total; comment lines are counted
    /// in [`ReadReport::comment_lines`] instead.
    pub skipped: usize,
    /// The first [`SKIPPED_KEPT`] skipped lines.
    pub skipped_lines: Vec<SkippedLine>,
    /// Comment lines (first non-blank character `#` or `%`): passed over and counted, not
    /// listed, nothing lost (under `strict` a comment is an error as any line that is not
    /// data).
    pub comment_lines: usize,
    /// Leading rows whose selected values were all zero.
    pub leading_zero_rows: usize,
    /// Whether those rows were dropped.
    pub zeros_dropped: bool,
    /// MATLAB arrays in the file (all of them, selected or not).
    pub arrays: Vec<ArrayInfo>,
    /// MATLAB scalar assignments in the file (`R = 1;`).
    pub scalars: Vec<Scalar>,
    /// The record kinds of a log with several (see [`RecordKind`]); empty otherwise.
    pub records: Vec<RecordKind>,
    /// The record kind read (`--record`), as written in the file.
    pub record: Option<String>,
    /// Whether the lines are NMEA sentences whose `*hh` checksums were checked.
    pub checksums: bool,
    /// How the columns were chosen when no `--columns` was given and the file has more than
    /// the three a sensor needs: which, and why.
    pub picked: Option<String>,
    /// Labelled lines past the layout sample whose label is no record kind of it, gathered
    /// while the log is read without `--record` (not part of the JSON).
    #[serde(skip)]
    pub late: LateKinds,
}

/// Labels (`Mag`, `$VNINS`) that start lines of a log although its layout sample held no
/// such record kind: a kind that starts late (after the first 1000 lines). Each with its
/// first line and its lines; at most [`LateKinds::MAX`] labels are followed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LateKinds {
    /// Whether lines are gathered: a log read without `--record`.
    pub watch: bool,
    /// The record kind of the layout sample (its label), when it held one.
    pub known: Option<String>,
    /// `(label, first line, lines)`, in the order the labels first appear.
    pub labels: Vec<(String, usize, usize)>,
}

impl LateKinds {
    /// Labels followed, at most.
    pub const MAX: usize = 16;
    /// Lines a late label needs to be a record kind, at least (as in the layout sample).
    pub const MIN_LINES: usize = 3;

    /// Counts one line labelled `label` at `line` (1-based).
    pub fn note(&mut self, label: &[u8], line: usize) {
        self.add(&String::from_utf8_lossy(label), line, 1);
    }

    /// Counts `lines` lines of `label`, the first at `first`.
    fn add(&mut self, label: &str, first: usize, lines: usize) {
        let full = self.labels.len() >= Self::MAX;
        match self.labels.iter_mut().find(|l| l.0 == label) {
            Some(l) => {
                l.1 = l.1.min(first);
                l.2 += lines;
            }
            None if !full => self.labels.push((label.to_string(), first, lines)),
            None => {}
        }
    }

    /// Adds the labels `other` gathered from a block that starts after line `offset`.
    pub fn merge(&mut self, other: &LateKinds, offset: usize) {
        for (label, first, lines) in &other.labels {
            self.add(label, offset + first, *lines);
        }
    }

    /// The refusal of a log of `lines` lines that holds two record kinds or more once its
    /// late labels are counted, as a log whose layout sample holds them is refused: a late
    /// label is a kind when it starts [`LateKinds::MIN_LINES`] lines or more, and a fiftieth
    /// of the lines from its first on. `None` when the log holds one kind or none.
    pub fn refusal(&self, name: &str, lines: usize) -> Option<ReadError> {
        if !self.watch {
            return None;
        }
        let late: Vec<&(String, usize, usize)> = self
            .labels
            .iter()
            .filter(|(_, first, n)| *n >= Self::MIN_LINES && *n * 50 > lines.saturating_sub(*first))
            .collect();
        let &&(ref label, first, n) = late.first()?;
        let mut kinds: Vec<String> = self.known.iter().cloned().collect();
        kinds.extend(late.iter().map(|l| l.0.clone()));
        if kinds.len() < 2 {
            return None;
        }
        Some(ReadError::new(
            name,
            Some(first),
            format!(
                "a new kind of record starts here: lines labelled {label} ({} from line \
                 {first} on), after the first lines held {}; the log holds {} kinds of record \
                 ({}): read one kind at a time with --record LABEL (e.g. --record {label})",
                counted(n, "line"),
                match &self.known {
                    Some(k) => format!("only {k} records"),
                    None => "none".to_string(),
                },
                kinds.len(),
                kinds.join(", ")
            ),
        ))
    }
}

/// `n` and the English noun, singular for one and with an `s` otherwise (`1 line`, `3 lines`).
pub fn counted(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

/// `n` lines "that are not data", the verb agreeing with the count.
pub fn lines_not_data(n: usize) -> String {
    format!(
        "{} that {} not data",
        counted(n, "line"),
        if n == 1 { "is" } else { "are" }
    )
}

impl ReadReport {
    /// A one-line account of skipped and dropped lines for stderr, `None` when nothing was
    /// skipped or dropped. `source` names the file.
    pub fn warning(&self, source: &str) -> Option<String> {
        let mut parts = Vec::new();
        if self.skipped > 0 {
            let first = &self.skipped_lines[0];
            parts.push(format!(
                "skipped {} (first: line {}: {})",
                lines_not_data(self.skipped),
                first.line,
                first.reason
            ));
        }
        if self.leading_zero_rows > 0 && self.zeros_dropped {
            parts.push(format!(
                "dropped {} (sensor not ready; --keep-zeros keeps them)",
                counted(self.leading_zero_rows, "leading all-zero row")
            ));
        }
        (!parts.is_empty()).then(|| format!("{source}: {}", parts.join("; ")))
    }

    /// A one-line account of the comment lines passed over, for a note on stderr (nothing
    /// was lost); `None` when the file has none. `source` names the file.
    pub fn note(&self, source: &str) -> Option<String> {
        let n = self.comment_lines;
        let mut parts = Vec::new();
        if n > 0 {
            parts.push(format!("{} skipped", counted(n, "comment line")));
        }
        if let (Some(r), true) = (&self.record, self.records.len() > 1) {
            let others: usize = self
                .records
                .iter()
                .filter(|k| k.label != *r)
                .map(|k| k.lines)
                .sum();
            parts.push(format!(
                "read the {r} records; passed over {} of other kinds",
                counted(others, "line")
            ));
        }
        parts.extend(self.picked.clone());
        (!parts.is_empty()).then(|| format!("{source}: {}", parts.join("; ")))
    }

    /// The value of a MATLAB scalar, by name (case-sensitive, as in MATLAB).
    pub fn scalar(&self, name: &str) -> Option<f64> {
        self.scalars
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.value)
    }
}

/// The selected columns of a log, in physical units.
#[derive(Debug, Clone)]
pub struct Table {
    /// The input's name for messages (`<stdin>` for `-`).
    pub source: String,
    /// Names of the kept columns.
    pub names: Vec<String>,
    /// Kept columns, each `rows()` long, multiplied by the scale.
    pub columns: Vec<Vec<f64>>,
    /// Time of each row in seconds, from the time column or the rate.
    pub time_s: Option<Vec<f64>>,
    /// What was understood and skipped.
    pub report: ReadReport,
}

impl Table {
    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The rows as 3-vectors; an error unless exactly three columns were kept.
    /// ([`super::read_path_vec3s`] reads them so without the copy.)
    pub fn vec3s(&self) -> Result<Vec<[f64; 3]>> {
        check_three(&self.source, &self.names)?;
        let [x, y, z] = [&self.columns[0], &self.columns[1], &self.columns[2]];
        let mut out = vec![[0.0; 3]; self.rows()];
        // Two halves at once on a large table: the copy (and the kernel's first touch of each
        // fresh page) is then split over two cores.
        let fill = |out: &mut [[f64; 3]], at: usize| {
            for (k, v) in out.iter_mut().enumerate() {
                *v = [x[at + k], y[at + k], z[at + k]];
            }
        };
        let half = out.len() / 2;
        if half < 100_000 || std::thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
            fill(&mut out, 0);
        } else {
            let (a, b) = out.split_at_mut(half);
            std::thread::scope(|s| {
                crate::threads::spawn_or_run(s, || fill(b, half));
                fill(a, 0);
            });
        }
        Ok(out)
    }
}

/// The error unless `names` (the selected columns of `source`) are three.
pub(super) fn check_three(source: &str, names: &[String]) -> Result<()> {
    if names.len() == 3 {
        return Ok(());
    }
    Err(Error::Input(format!(
        "{source}: expected 3 columns (x, y, z) but {} are selected ({}); choose them with --columns",
        names.len(),
        names.join(", ")
    )))
}

/// Three selected columns of a log as one 3-vector per row, in physical units: what
/// [`Table::vec3s`] gives, read without the columns in between.
#[derive(Debug, Clone)]
pub struct Vec3Log {
    /// The input's name for messages (`<stdin>` for `-`).
    pub source: String,
    /// Names of the three kept columns.
    pub names: Vec<String>,
    /// One `[x, y, z]` per data row, multiplied by the scale.
    pub samples: Vec<[f64; 3]>,
    /// Time of each row in seconds, from the time column or the rate.
    pub time_s: Option<Vec<f64>>,
    /// What was understood and skipped.
    pub report: ReadReport,
}
