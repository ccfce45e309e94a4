//! MATLAB / Octave script files that hold data: `name = [v v v; v v v];`.
//!
//! Students paste serial output into `.m` files as arrays, several per file, with `close all;`
//! `clear all;` lines and comments around them. This module reads every numeric array (rows
//! broken by `;` or newlines, elements by spaces or commas, `...` continuations, `%` and `#`
//! comments, a trailing `'` transpose) and every scalar assignment (`R = 1;`). Housekeeping
//! commands (`close`, `clear`, `clc`, `format`, `figure`, `hold`) are ignored; any other
//! statement is skipped and counted, never fatal: expressions (`B = -X.^2;`,
//! `A = [X Y.^2 ones(len, 1)];`, `X = XYZ(:,1);`), calls, plots, and a literal array that
//! cannot be read (rows of different lengths, no closing `]`); asking for such an array by
//! name gives the reason.

use super::line::has_control;
use super::number::parse_number;
use super::table::{ArrayInfo, ReadError, Scalar, SkippedLine};

/// One numeric array, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct MatArray {
    /// Variable name.
    pub name: String,
    /// 1-based line where the assignment starts.
    pub line: usize,
    /// Rows as written.
    pub rows: usize,
    /// Columns as written.
    pub cols: usize,
    /// `rows * cols` values, row by row.
    pub data: Vec<f64>,
}

impl MatArray {
    /// The array as data columns. A single-row array `[1 2 3 ...]` is a series of samples and
    /// becomes one column; otherwise each column of the array is a column of samples.
    pub fn columns(&self) -> Vec<Vec<f64>> {
        if self.rows == 1 {
            return vec![self.data.clone()];
        }
        (0..self.cols)
            .map(|c| {
                (0..self.rows)
                    .map(|r| self.data[r * self.cols + c])
                    .collect()
            })
            .collect()
    }

    /// Number of samples (rows once read as columns).
    pub fn samples(&self) -> usize {
        if self.rows == 1 {
            self.cols
        } else {
            self.rows
        }
    }

    /// Column names: the array's name for a one-column array, else `name.1`, `name.2`, ...
    pub fn column_names(&self) -> Vec<String> {
        let n = if self.rows == 1 { 1 } else { self.cols };
        if n == 1 {
            vec![self.name.clone()]
        } else {
            (1..=n).map(|i| format!("{}.{i}", self.name)).collect()
        }
    }

    /// Summary for reports.
    pub fn info(&self) -> ArrayInfo {
        ArrayInfo {
            name: self.name.clone(),
            rows: self.rows,
            cols: self.cols,
            line: self.line,
        }
    }
}

/// Everything read from a script.
#[derive(Debug, Clone, Default)]
pub struct MatFile {
    /// Numeric arrays in file order.
    pub arrays: Vec<MatArray>,
    /// Scalar assignments in file order.
    pub scalars: Vec<Scalar>,
    /// Statements that are not data (all of them; the reader keeps the first few).
    pub skipped: Vec<SkippedLine>,
    /// Array assignments that could not be read as numbers, with the reason.
    pub broken: Vec<(String, ReadError)>,
    /// Lines in the text.
    pub lines: usize,
}

impl MatFile {
    /// Finds an array by name (exact first, then case-insensitive).
    pub fn array(&self, name: &str) -> Option<&MatArray> {
        self.arrays.iter().find(|a| a.name == name).or_else(|| {
            self.arrays
                .iter()
                .find(|a| a.name.eq_ignore_ascii_case(name))
        })
    }
}

/// Whether a line looks like the start of a MATLAB array assignment: `name = [`.
pub fn is_array_start(line: &[u8]) -> bool {
    let s = line.trim_ascii_start();
    let ident = s
        .iter()
        .take_while(|b| b.is_ascii_alphanumeric() || **b == b'_')
        .count();
    if ident == 0 || !s[0].is_ascii_alphabetic() {
        return false;
    }
    let rest = s[ident..].trim_ascii_start();
    match rest.strip_prefix(b"=") {
        Some(r) => r.trim_ascii_start().starts_with(b"["),
        None => false,
    }
}

const IGNORED: &[&str] = &["close", "clear", "clc", "format", "figure", "hold", "clf"];

struct Scanner<'a> {
    s: &'a [u8],
    i: usize,
    line: usize,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn bump(&mut self) -> Option<u8> {
        let c = self.peek()?;
        self.i += 1;
        if c == b'\n' {
            self.line += 1;
        }
        Some(c)
    }

    fn skip_to_eol(&mut self) {
        while let Some(c) = self.peek() {
            if c == b'\n' {
                break;
            }
            self.i += 1;
        }
    }

    fn skip_spaces(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t')) {
            self.i += 1;
        }
    }

    fn ident(&mut self) -> &[u8] {
        let start = self.i;
        while matches!(self.peek(), Some(c) if c.is_ascii_alphanumeric() || c == b'_') {
            self.i += 1;
        }
        &self.s[start..self.i]
    }

    /// Skips a bracketed expression starting at an opening bracket, to its matching closing
    /// bracket (or the end of the text), past comments inside it.
    fn skip_balanced(&mut self) {
        let mut depth = 0i32;
        while let Some(c) = self.peek() {
            match c {
                b'[' | b'(' | b'{' => depth += 1,
                b']' | b')' | b'}' => depth -= 1,
                b'%' | b'#' => {
                    self.skip_to_eol();
                    continue;
                }
                _ => {}
            }
            self.bump();
            if depth <= 0 {
                return;
            }
        }
    }

    /// The rest of a statement: up to `;`, `,` or a line end outside brackets and quotes.
    fn statement_rest(&mut self) -> &[u8] {
        let start = self.i;
        let mut depth = 0i32;
        while let Some(c) = self.peek() {
            match c {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' => depth -= 1,
                b'\n' => break,
                b'%' | b'#' => break,
                b';' | b',' if depth <= 0 => break,
                _ => {}
            }
            self.i += 1;
        }
        &self.s[start..self.i]
    }
}

fn text_of(s: &[u8]) -> String {
    String::from_utf8_lossy(s).chars().take(80).collect()
}

/// Parses a MATLAB script held in memory; `name` is used in messages.
pub fn parse_matlab(name: &str, text: &[u8]) -> Result<MatFile, ReadError> {
    let mut out = MatFile::default();
    let mut sc = Scanner {
        s: text,
        i: 0,
        line: 1,
    };
    if text.starts_with(&[0xef, 0xbb, 0xbf]) {
        sc.i = 3;
    }
    while let Some(c) = sc.peek() {
        match c {
            b' ' | b'\t' | b'\r' | b'\n' | b';' | b',' => {
                sc.bump();
            }
            b'%' | b'#' => sc.skip_to_eol(),
            c if c.is_ascii_alphabetic() => {
                let line = sc.line;
                let start = sc.i;
                let ident = String::from_utf8_lossy(sc.ident()).into_owned();
                sc.skip_spaces();
                let is_assign = sc.peek() == Some(b'=') && sc.s.get(sc.i + 1) != Some(&b'=');
                if is_assign {
                    sc.bump();
                    sc.skip_spaces();
                    if sc.peek() == Some(b'[') {
                        let (at, at_line) = (sc.i, sc.line);
                        sc.bump();
                        match parse_array(name, &mut sc, &ident, line) {
                            Ok(arr) => out.arrays.push(arr),
                            Err(e) => {
                                // Not a numeric literal: skip the whole statement.
                                sc.i = at;
                                sc.line = at_line;
                                sc.skip_balanced();
                                sc.statement_rest();
                                out.skipped.push(SkippedLine {
                                    line,
                                    reason: e.message.clone(),
                                    text: text_of(&sc.s[start..sc.i.min(start + 200)]),
                                });
                                out.broken.push((ident, e));
                            }
                        }
                        continue;
                    }
                    let rhs = sc.statement_rest().trim_ascii();
                    match parse_number(rhs) {
                        Ok(value) => out.scalars.push(Scalar {
                            name: ident,
                            value,
                            line,
                        }),
                        Err(_) => out.skipped.push(SkippedLine {
                            line,
                            reason: format!("assignment to {ident} is not a number or array"),
                            text: text_of(&sc.s[start..sc.i]),
                        }),
                    }
                } else {
                    sc.statement_rest();
                    if !IGNORED.contains(&ident.as_str()) {
                        out.skipped.push(SkippedLine {
                            line,
                            reason: "MATLAB statement, not data".into(),
                            text: text_of(&sc.s[start..sc.i]),
                        });
                    }
                }
            }
            _ => {
                let line = sc.line;
                let start = sc.i;
                sc.skip_to_eol();
                let seg = &sc.s[start..sc.i];
                out.skipped.push(SkippedLine {
                    line,
                    reason: if has_control(seg) {
                        "binary data (NUL or control bytes), not text".into()
                    } else {
                        "not a MATLAB assignment".into()
                    },
                    text: text_of(seg),
                });
            }
        }
    }
    out.lines = sc.line - usize::from(text.ends_with(b"\n") || text.is_empty());
    Ok(out)
}

fn parse_array(
    name: &str,
    sc: &mut Scanner<'_>,
    ident: &str,
    start_line: usize,
) -> Result<MatArray, ReadError> {
    let mut data = Vec::new();
    let mut cols: Option<usize> = None;
    let mut rows = 0usize;
    let mut in_row = 0usize;
    let mut end_row = |sc: &Scanner<'_>, in_row: &mut usize| {
        if *in_row == 0 {
            return Ok(());
        }
        match cols {
            None => cols = Some(*in_row),
            Some(c) if c != *in_row => {
                return Err(ReadError::new(
                    name,
                    Some(sc.line),
                    format!(
                        "array {ident} (line {start_line}): a row has {} values where earlier rows have {c}",
                        *in_row
                    ),
                ))
            }
            Some(_) => {}
        }
        rows += 1;
        *in_row = 0;
        Ok(())
    };
    loop {
        let Some(c) = sc.peek() else {
            return Err(ReadError::new(
                name,
                Some(start_line),
                format!("array {ident} is not closed with ]"),
            ));
        };
        match c {
            b' ' | b'\t' | b',' | b'\r' => {
                sc.bump();
            }
            b';' | b'\n' => {
                end_row(sc, &mut in_row)?;
                sc.bump();
            }
            b'%' | b'#' => sc.skip_to_eol(),
            b'.' if sc.s[sc.i..].starts_with(b"...") => {
                sc.skip_to_eol();
                sc.bump();
            }
            b']' => {
                end_row(sc, &mut in_row)?;
                sc.bump();
                break;
            }
            _ => {
                let start = sc.i;
                while let Some(c) = sc.peek() {
                    if matches!(c, b' ' | b'\t' | b',' | b';' | b'\n' | b'\r' | b']' | b'%') {
                        break;
                    }
                    sc.i += 1;
                }
                let tok = &sc.s[start..sc.i];
                let v = parse_number(tok).map_err(|e| {
                    let what = if e == super::number::NumError::NotNumber {
                        "an expression, not a numeric array".to_string()
                    } else {
                        e.describe().to_string()
                    };
                    ReadError::new(
                        name,
                        Some(sc.line),
                        format!(
                            "array {ident}: element {:?}: {what}",
                            text_of(&tok[..tok.len().min(24)]),
                        ),
                    )
                })?;
                data.push(v);
                in_row += 1;
            }
        }
    }
    let cols = cols.unwrap_or(0);
    let (rows, cols, data) = if sc.peek() == Some(b'\'') {
        sc.bump();
        let t = (0..cols)
            .flat_map(|c| (0..rows).map(move |r| (r, c)))
            .map(|(r, c)| data[r * cols + c])
            .collect();
        (cols, rows, t)
    } else {
        (rows, cols, data)
    };
    sc.statement_rest();
    Ok(MatArray {
        name: ident.to_string(),
        line: start_line,
        rows,
        cols,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_scalars_and_housekeeping() {
        let text = b"close all;\nclear all;\n% comment\nR = 1;\nXmeas = [0.9347\n    0.9570\n   -0.6242];\nM = [1 2 3; 4,5,6\n 7 8 9 % third\n];\nrow = [1 2 ...\n 3 4]';\nplot(Xmeas)\nE = [];\n";
        let m = parse_matlab("t.m", text).unwrap();
        assert_eq!(m.scalars.len(), 1);
        assert_eq!((m.scalars[0].name.as_str(), m.scalars[0].value), ("R", 1.0));
        let x = m.array("Xmeas").unwrap();
        assert_eq!((x.rows, x.cols, x.line), (3, 1, 5));
        assert_eq!(x.data, [0.9347, 0.957, -0.6242]);
        let mm = m.array("m").unwrap();
        assert_eq!((mm.rows, mm.cols), (3, 3));
        assert_eq!(mm.columns()[1], [2.0, 5.0, 8.0]);
        assert_eq!(mm.column_names(), ["M.1", "M.2", "M.3"]);
        let r = m.array("row").unwrap();
        assert_eq!((r.rows, r.cols), (4, 1));
        assert_eq!(r.data, [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m.array("E").unwrap().samples(), 0);
        assert_eq!(m.skipped.len(), 1);
        assert_eq!(m.skipped[0].line, 13);
        assert_eq!(m.lines, 14);
    }

    #[test]
    fn bad_arrays_are_skipped_with_their_reason() {
        let m = parse_matlab("t.m", b"A = [1 2\n3];\nB = [4 5];").unwrap();
        assert_eq!(m.arrays.len(), 1);
        assert_eq!(m.broken[0].0, "A");
        assert_eq!(m.broken[0].1.line, Some(2));
        assert!(m.broken[0].1.message.contains("array A"), "{:?}", m.broken);
        assert_eq!((m.skipped.len(), m.skipped[0].line), (1, 1));
        let m = parse_matlab("t.m", b"\nA = [1 2\n3 4\n").unwrap();
        assert!(
            m.broken[0].1.message.contains("not closed"),
            "{:?}",
            m.broken
        );
        let m = parse_matlab("t.m", b"A = [1 NaN];").unwrap();
        assert!(m.broken[0].1.message.contains("NaN"), "{:?}", m.broken);
    }

    #[test]
    fn expressions_before_and_after_the_data_are_skipped() {
        let text = b"% fit\nXYZ = [1 2 3\n4 5 6\n7 8 10];\nX = XYZ(:,1);\nY = XYZ(:,2); Z = XYZ(:,3);\nlen = length(X);\nA = [X Y.^2 Y Z.^2 Z ones(len, 1)];\nB = -X.^2;\nv = A \\ B; % least squares\nplot3(X, Y, Z, 'r.')\nW = [X(1) 2\n 3 4];\nK = [5 6];\n";
        let m = parse_matlab("t.m", text).unwrap();
        let names: Vec<&str> = m.arrays.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["XYZ", "K"]);
        let lines: Vec<usize> = m.skipped.iter().map(|s| s.line).collect();
        assert_eq!(lines, [5, 6, 6, 7, 8, 9, 10, 11, 12], "{:?}", m.skipped);
        assert!(
            m.skipped[4].reason.contains("expression"),
            "{:?}",
            m.skipped[4]
        );
        assert_eq!(m.array("K").unwrap().line, 14);
    }

    #[test]
    fn detects_array_starts() {
        assert!(is_array_start(b"Xmeas = [0.9347"));
        assert!(is_array_start(b"  a_1=[ 1 2"));
        assert!(!is_array_start(b"R = 1;"));
        assert!(!is_array_start(b"X: -23, Y: 1"));
        assert!(!is_array_start(b"1 = [2"));
    }
}
