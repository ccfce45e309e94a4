//! The shape of a delimited log's rows, and what each line is under it.
//!
//! A [`Shape`] is what detection decided ([`super::detect`]): the separator, the fields per row
//! and which of them are numeric columns. Most logs are *plain*: every field is a value, and
//! rows take the fast paths ([`parse_simple`], and the block reader's fused parsers). Some
//! have non-data columns, blank or text in (nearly) every row (`132,7516,-14652, ,174,183`,
//! `imu9,12,-40,988`): their rows are parsed field by field and those columns left out.
//!
//! [`Shape::classify`] is the one place a line is judged, for the row-by-row reader and the
//! block reader alike, so both give the same rows, reasons and errors.

use super::line::{
    field_fault, is_banner, is_comment, parse_fields, parse_line, parse_simple, Fault, FieldKind,
    Sep,
};
use super::record::{nmea_checksum, record_label};

/// The rows of a delimited log, as detected.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Field separator.
    pub sep: Sep,
    /// Values per row (the numeric columns).
    pub width: usize,
    /// Fields per row, numeric or not.
    pub fields: usize,
    /// For each field, the value it holds (its index among the numeric columns), `None` for
    /// a non-data column. Empty for a plain shape (every field is a value).
    pub value_of: Vec<Option<usize>>,
    /// For each value, whether a row must hold a number there to be kept (a selected or time
    /// column). Empty: every value is needed.
    pub needed: Vec<bool>,
    /// What is checked before a line is parsed (NMEA checksums, the record kind read);
    /// `None` for most logs.
    pub filter: Option<Box<Filter>>,
}

/// The checks a line passes before it is parsed as a row.
#[derive(Debug, Clone, PartialEq)]
pub struct Filter {
    /// Lines are NMEA sentences: a `*hh` checksum at the end is checked and cut off.
    pub nmea: bool,
    /// The record kinds of the log (their labels as written), when one is read.
    pub kinds: Vec<Vec<u8>>,
    /// The kind read, an index into `kinds`.
    pub record: Option<usize>,
}

/// What one line of a delimited log is.
#[derive(Debug, Clone, PartialEq)]
pub enum LineKind {
    /// A row; its values are in the caller's buffer (NaN in columns not needed).
    Data,
    /// Blank (whitespace and separators only).
    Blank,
    /// A row of another width: `n` values (plain shape) or fields.
    Width(usize),
    /// A `#` or `%` comment.
    Comment,
    /// A terminal program's banner (PuTTY, Tera Term, CoolTerm).
    Banner,
    /// Not a row of numbers.
    Bad(Fault),
    /// A line of another record kind than the one read (an index into [`Filter::kinds`]):
    /// passed over and counted, not skipped.
    Record(usize),
    /// A line whose label is no record kind of the log (not the one read).
    Label(String),
    /// An NMEA sentence whose checksum fails: the `*hh` found and the one computed.
    Checksum {
        /// The checksum written on the line.
        found: u8,
        /// The XOR of the bytes between `$` and `*`.
        computed: u8,
    },
}

/// Buffers [`Shape::classify`] reuses from line to line.
#[derive(Debug, Default)]
pub struct Scratch {
    values: Vec<f64>,
    kinds: Vec<FieldKind>,
    /// Lines of each record kind seen ([`Filter::kinds`]), the kind read included.
    pub records: Vec<usize>,
}

impl Shape {
    /// Every one of `width` fields is a value.
    pub fn plain(sep: Sep, width: usize) -> Shape {
        Shape {
            sep,
            width,
            fields: width,
            value_of: Vec::new(),
            needed: Vec::new(),
            filter: None,
        }
    }

    /// Whether every field is a value (the fast paths apply).
    #[inline]
    pub fn is_plain(&self) -> bool {
        self.value_of.is_empty()
    }

    /// The file's 0-based field of each value.
    pub fn data_fields(&self) -> Vec<usize> {
        if self.is_plain() {
            return (0..self.width).collect();
        }
        (0..self.fields)
            .filter(|&f| self.value_of[f].is_some())
            .collect()
    }

    /// Marks the values a row needs (`picked` and the time column); the others may hold
    /// anything.
    pub fn need(&mut self, values: impl IntoIterator<Item = usize>) {
        let mut needed = vec![false; self.width];
        for v in values {
            needed[v] = true;
        }
        self.needed = if needed.iter().all(|&n| n) {
            Vec::new()
        } else {
            needed
        };
    }

    fn needs(&self, value: usize) -> bool {
        self.needed.get(value).is_none_or(|&n| n)
    }

    /// The label of a line classified as `k` that may start a record kind the layout sample
    /// did not hold (a line of another label, or one that is not a row); `None` for rows.
    pub fn late_label<'a>(k: &LineKind, line: &'a [u8]) -> Option<&'a [u8]> {
        match k {
            LineKind::Label(_) | LineKind::Bad(_) | LineKind::Width(_) => record_label(line),
            _ => None,
        }
    }

    /// Classifies `line`, filling `raw` with its values when it is a row.
    #[inline]
    pub fn classify(&self, line: &[u8], raw: &mut Vec<f64>, s: &mut Scratch) -> LineKind {
        match &self.filter {
            None => self.classify_line(line, raw, s),
            Some(f) => self.classify_filtered(f, line, raw, s),
        }
    }

    /// [`Shape::classify`] after the filter's checks: the checksum, then the record kind.
    fn classify_filtered(
        &self,
        f: &Filter,
        mut line: &[u8],
        raw: &mut Vec<f64>,
        s: &mut Scratch,
    ) -> LineKind {
        if f.nmea {
            match nmea_checksum(line) {
                Some(Ok(star)) => line = &line[..star],
                Some(Err((found, computed))) => return LineKind::Checksum { found, computed },
                None => {}
            }
        }
        if f.record.is_none() && !f.kinds.is_empty() {
            // One kind (or an NMEA log) read whole: a line of another label is no row of it.
            if let Some(label) = record_label(line).filter(|l| !f.kinds.iter().any(|k| k == l)) {
                return LineKind::Label(String::from_utf8_lossy(label).into_owned());
            }
        }
        if let (Some(read), Some(label)) = (f.record, record_label(line)) {
            let Some(k) = f.kinds.iter().position(|l| l == label) else {
                return LineKind::Label(String::from_utf8_lossy(label).into_owned());
            };
            if s.records.len() < f.kinds.len() {
                s.records.resize(f.kinds.len(), 0);
            }
            s.records[k] += 1;
            if k != read {
                return LineKind::Record(k);
            }
        }
        self.classify_line(line, raw, s)
    }

    /// [`Shape::classify`] without the filter.
    #[inline]
    fn classify_line(&self, line: &[u8], raw: &mut Vec<f64>, s: &mut Scratch) -> LineKind {
        if !self.is_plain() {
            return self.classify_fields(line, raw, s);
        }
        if let Some(c) = self.sep.byte() {
            if parse_simple(line, c, self.width, raw) {
                return LineKind::Data;
            }
        }
        match parse_line(line, self.sep, raw, None) {
            Ok(0) => LineKind::Blank,
            Ok(n) if n == self.width => LineKind::Data,
            Ok(n) => LineKind::Width(n),
            Err(f) => {
                if let Some(k) = special(line) {
                    return k;
                }
                if self.needed.is_empty() || f == Fault::Binary {
                    return LineKind::Bad(f);
                }
                // A bad field in a column not asked for does not reject the row.
                // Trailing empty fields are trimmed away: they may be missing when not needed.
                let n = parse_fields(line, self.sep, &mut s.values, &mut s.kinds, None);
                if n > self.width || (n..self.width).any(|v| self.needs(v)) {
                    return LineKind::Bad(f);
                }
                raw.clear();
                for (v, (&x, &k)) in s.values.iter().zip(&s.kinds).enumerate() {
                    if k != FieldKind::Num && self.needs(v) {
                        return LineKind::Bad(field_fault(line, self.sep, v + 1, k));
                    }
                    raw.push(x);
                }
                raw.resize(self.width, f64::NAN);
                LineKind::Data
            }
        }
    }

    /// The field-by-field path, for shapes with non-data columns.
    fn classify_fields(&self, line: &[u8], raw: &mut Vec<f64>, s: &mut Scratch) -> LineKind {
        if let Some(k) = special(line) {
            return k;
        }
        let n = parse_fields(line, self.sep, &mut s.values, &mut s.kinds, None);
        if n == 0 {
            return LineKind::Blank;
        }
        let first_bad = s.kinds.iter().position(|&k| k != FieldKind::Num);
        if !s.kinds.contains(&FieldKind::Num) {
            let f = first_bad.unwrap_or(0);
            return LineKind::Bad(field_fault(line, self.sep, f + 1, s.kinds[f]));
        }
        // A trailing non-data (or unneeded) column may be missing (`1,2,3,` then `1,2,3,ok`).
        if n > self.fields || self.value_of[n..].iter().flatten().any(|&v| self.needs(v)) {
            return LineKind::Width(n);
        }
        raw.clear();
        raw.resize(self.width, f64::NAN);
        for (f, (&x, &k)) in s.values.iter().zip(&s.kinds).enumerate() {
            let Some(v) = self.value_of[f] else { continue };
            if k == FieldKind::Num {
                raw[v] = x;
            } else if self.needs(v) {
                return LineKind::Bad(field_fault(line, self.sep, f + 1, k));
            }
        }
        LineKind::Data
    }

    /// Why a line of kind `k` is skipped; `None` for rows and blank lines.
    pub fn reason(&self, k: &LineKind) -> Option<String> {
        match k {
            LineKind::Data | LineKind::Blank | LineKind::Record(_) => None,
            LineKind::Label(l) => Some(format!(
                "a line labelled {l:?}, no record kind of this log (--record reads one kind)"
            )),
            LineKind::Checksum { found, computed } => Some(format!(
                "NMEA checksum *{found:02X} does not match the sentence (its bytes give \
                 *{computed:02X}): a corrupted line"
            )),
            LineKind::Width(n) => Some(if self.is_plain() {
                format!(
                    "{n} value{} where the file's rows have {}",
                    if *n == 1 { "" } else { "s" },
                    self.width
                )
            } else {
                format!(
                    "{n} field{} where the file's rows have {}",
                    if *n == 1 { "" } else { "s" },
                    self.fields
                )
            }),
            LineKind::Comment => Some("comment".into()),
            LineKind::Banner => {
                Some("terminal banner (PuTTY / Tera Term / CoolTerm log header)".into())
            }
            LineKind::Bad(f) => Some(format!("not data: {}", f.describe())),
        }
    }
}

/// A comment or a banner line.
#[inline]
fn special(line: &[u8]) -> Option<LineKind> {
    if is_comment(line) {
        Some(LineKind::Comment)
    } else if is_banner(line) {
        Some(LineKind::Banner)
    } else {
        None
    }
}
