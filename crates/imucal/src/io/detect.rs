//! Layout detection: which separator, which fields are numeric columns, which line is the
//! header.
//!
//! The reader looks at a sample from the start of the file (the first few hundred kilobytes).
//! For each candidate separator it splits every sample line into fields and groups the lines
//! that hold at least one number by their number of fields. In each large group, a field
//! that holds a number in fewer than a tenth of the group's lines (of five or more) is a non-data column (a
//! spacer, a tag, a status word: kept out of the table, its rows kept); the others are the
//! numeric columns. Each such shape is scored by the numbers it reads from the sample (rows
//! read times numeric columns); the one that reads most wins (ties: more rows, more columns,
//! then `,` `;` tab whitespace). The
//! header is the nearest line before the first row, past blank, comment and banner lines,
//! whose fields look like names; labelled fields (`X: 1`) name columns instead.

use super::line::{
    field_texts, has_control, is_banner, is_comment, looks_like_name, parse_fields, text_fields,
    FieldKind, Sep,
};
use super::shape::{LineKind, Scratch, Shape};
use super::table::{ReadError, SkippedColumn, MAX_COLUMNS};

/// What detection decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The rows' separator, fields and numeric columns.
    pub shape: Shape,
    /// Names of the numeric columns (`c1`, `c2`, ... by field when the file names none),
    /// without their units.
    pub names: Vec<String>,
    /// The unit the header gives each numeric column (`ns` for `timestamp [ns]`, `ms` for
    /// `timestamp(ms)`), empty when none.
    pub units: Vec<String>,
    /// The non-data columns.
    pub skipped_columns: Vec<SkippedColumn>,
    /// Whether the columns are named by field labels (`X: -23`).
    pub labelled: bool,
    /// Line of the header row.
    pub header_line: Option<usize>,
}

impl Layout {
    /// `delimited` or `labelled`.
    pub fn format(&self) -> &'static str {
        if self.labelled {
            "labelled"
        } else {
            "delimited"
        }
    }
}

/// Lines a group needs before any of its columns is taken as a non-data column.
const MIN_LINES: usize = 5;

/// Lines of one field count that hold at least one number.
struct Group {
    fields: usize,
    lines: usize,
    /// Per field: lines with a number there, lines with nothing there.
    numeric: Vec<usize>,
    empty: Vec<usize>,
    /// Per field: the first text found there.
    sample: Vec<Option<String>>,
}

struct Candidate {
    shape: Shape,
    fit: usize,
    first_fit: Option<usize>,
    group: usize,
}

/// A shape's score on the sample: rows read and the index of the first.
fn fit(sample: &[(usize, Vec<u8>)], shape: &Shape) -> (usize, Option<usize>) {
    let mut raw = Vec::new();
    let mut scratch = Scratch::default();
    let mut fit = 0;
    let mut first = None;
    for (i, (_, line)) in sample.iter().enumerate() {
        if shape.classify(line, &mut raw, &mut scratch) == LineKind::Data {
            fit += 1;
            first.get_or_insert(i);
        }
    }
    (fit, first)
}

/// Groups the sample's lines by field count for `sep`; returns the groups, largest first,
/// and the number of lines that are all numbers.
fn groups(sample: &[(usize, Vec<u8>)], sep: Sep) -> (Vec<Group>, usize) {
    let mut values = Vec::new();
    let mut kinds = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    let mut numeric_lines = 0;
    for (_, line) in sample {
        if is_comment(line) || is_banner(line) {
            continue;
        }
        let n = parse_fields(line, sep, &mut values, &mut kinds, None);
        let nums = kinds.iter().filter(|&&k| k == FieldKind::Num).count();
        if n == 0 || nums == 0 || n > MAX_COLUMNS {
            continue;
        }
        if nums == n {
            numeric_lines += 1;
        }
        let g = match groups.iter().position(|g| g.fields == n) {
            Some(i) => &mut groups[i],
            None => {
                groups.push(Group {
                    fields: n,
                    lines: 0,
                    numeric: vec![0; n],
                    empty: vec![0; n],
                    sample: vec![None; n],
                });
                groups.last_mut().expect("just pushed")
            }
        };
        g.lines += 1;
        let mut texts: Option<Vec<String>> = None;
        for (f, k) in kinds.iter().enumerate() {
            match k {
                FieldKind::Num => g.numeric[f] += 1,
                FieldKind::Empty => g.empty[f] += 1,
                FieldKind::Text(_) if g.sample[f].is_none() => {
                    let t = texts.get_or_insert_with(|| field_texts(line, sep));
                    g.sample[f] = t.get(f).cloned();
                }
                FieldKind::Text(_) => {}
            }
        }
    }
    groups.sort_by_key(|g| std::cmp::Reverse((g.lines, g.fields)));
    (groups, numeric_lines)
}

/// The shapes worth scoring for `sep`: from its three largest groups.
fn candidates(sample: &[(usize, Vec<u8>)], sep: Sep, groups: &[Group]) -> Vec<Candidate> {
    let mut out = Vec::new();
    for (gi, g) in groups.iter().enumerate().take(3) {
        let mut value_of = Vec::with_capacity(g.fields);
        let mut width = 0;
        for f in 0..g.fields {
            // Too few lines say nothing about a column (`NaN,NaN,NaN` then `NaN,1,2`).
            if g.lines >= MIN_LINES && g.numeric[f] * 10 < g.lines {
                value_of.push(None);
            } else {
                value_of.push(Some(width));
                width += 1;
            }
        }
        if width == 0 {
            continue;
        }
        let shape = if width == g.fields {
            Shape::plain(sep, width)
        } else {
            Shape {
                sep,
                width,
                fields: g.fields,
                value_of,
                needed: Vec::new(),
                filter: None,
            }
        };
        let (fit, first_fit) = fit(sample, &shape);
        if fit > 0 {
            out.push(Candidate {
                shape,
                fit,
                first_fit,
                group: gi,
            });
        }
    }
    out
}

/// How well a shape explains the sample: the numbers it reads, then the rows, then the
/// columns. (A wrong separator can read as many rows, with fewer numbers: `1.5, 2.5, 3.5`
/// split at spaces is one number and two text fields.)
fn score(c: &Candidate) -> (usize, usize, usize) {
    (c.fit * c.shape.width, c.fit, c.shape.width)
}

/// Decides the layout from sample lines `(line number, bytes)`; `name` is used in messages.
/// `Ok(None)` means the sample holds no row of numbers (read more, or give up at the end).
pub fn detect(name: &str, sample: &[(usize, Vec<u8>)]) -> Result<Option<Layout>, ReadError> {
    let seps = [Sep::Comma, Sep::Semicolon, Sep::Tab, Sep::Whitespace];
    let per_sep: Vec<(Vec<Group>, usize)> = seps.iter().map(|&s| groups(sample, s)).collect();
    let mut best: Option<(Candidate, usize)> = None;
    for (si, &sep) in seps.iter().enumerate() {
        for c in candidates(sample, sep, &per_sep[si].0) {
            if best.as_ref().is_none_or(|(b, _)| score(&c) > score(b)) {
                best = Some((c, si));
            }
        }
    }
    // Binary data: more lines with NUL or control bytes than rows of numbers. A stray run of
    // NULs inside a text log (a serial glitch) is only a skipped line.
    let binary: Vec<usize> = sample
        .iter()
        .filter(|(_, l)| has_control(l))
        .map(|(n, _)| *n)
        .collect();
    if !binary.is_empty() && best.as_ref().is_none_or(|(b, _)| b.fit <= binary.len()) {
        return Err(ReadError::new(
            name,
            Some(binary[0]),
            format!(
                "this looks like a binary file, not a text log: {} of the first {} lines hold NUL or control bytes",
                binary.len(),
                sample.len()
            ),
        ));
    }
    let Some((best, si)) = best else {
        return Ok(None);
    };
    let (groups, numeric) = (&per_sep[si].0, per_sep[si].1);
    let shape = &best.shape;
    if numeric >= 10 && best.fit * 2 < numeric {
        return Err(ReadError::new(
            name,
            None,
            format!(
                "inconsistent column counts: only {} of the first {} rows of numbers have {} values (separator {}); is this one log?",
                best.fit,
                numeric,
                shape.width,
                shape.sep.describe()
            ),
        ));
    }
    let data_fields = shape.data_fields();
    let first = best.first_fit.unwrap_or(0);
    let mut values = Vec::new();
    let mut kinds = Vec::new();
    let mut labels = Vec::new();
    parse_fields(
        &sample[first].1,
        shape.sep,
        &mut values,
        &mut kinds,
        Some(&mut labels),
    );
    let labelled = data_fields
        .iter()
        .all(|&f| labels.get(f).is_some_and(|l| !l.is_empty()));
    let mut header_line = None;
    let mut header: Vec<String> = Vec::new();
    let mut units = vec![String::new(); data_fields.len()];
    let names = if labelled {
        data_fields.iter().map(|&f| labels[f].clone()).collect()
    } else {
        let last = data_fields.last().copied().unwrap_or(0);
        let mut before = sample[..first]
            .iter()
            .rev()
            .filter(|(_, l)| !(l.trim_ascii().is_empty() || is_banner(l)));
        // The last comment line before the data names the columns when it holds one clear
        // name per field (`#timestamp [ns],w_RS_S_x [rad s^-1],...`, `# time tx ty tz`).
        let nearest = before.next();
        let commented = nearest
            .filter(|(_, l)| is_comment(l))
            .and_then(|(n, l)| comment_header(l, shape).map(|f| (*n, f)));
        let found = commented.or_else(|| {
            nearest
                .into_iter()
                .chain(before)
                .find(|(_, l)| !is_comment(l))
                .and_then(|(n, l)| {
                    let f = text_fields(l, shape.sep);
                    let fits = f.len() > last
                        && f.len() <= shape.fields
                        && data_fields.iter().all(|&d| looks_like_name(&f[d]));
                    fits.then_some((*n, f))
                })
        });
        match found {
            Some((n, f)) => {
                header_line = Some(n);
                let (names, u): (Vec<String>, Vec<String>) =
                    data_fields.iter().map(|&d| split_unit(&f[d])).unzip();
                units = u;
                header = f.iter().map(|h| split_unit(h).0).collect();
                names
            }
            None => data_fields.iter().map(|d| format!("c{}", d + 1)).collect(),
        }
    };
    let group = &groups[best.group];
    let skipped_columns = (0..shape.fields)
        .filter(|&f| !shape.is_plain() && shape.value_of[f].is_none())
        .map(|f| SkippedColumn {
            field: f + 1,
            name: header.get(f).filter(|n| !n.is_empty()).cloned(),
            kind: if group.empty[f] == group.lines {
                "blank"
            } else {
                "text"
            }
            .into(),
            numeric: group.numeric[f],
            rows: group.lines,
            sample: group.sample[f].clone().unwrap_or_default(),
        })
        .collect();
    Ok(Some(Layout {
        shape: best.shape,
        names,
        units,
        skipped_columns,
        labelled,
        header_line,
    }))
}

/// The fields of a comment line (`#` or `%` cut off) when they are the header of rows of
/// `shape`: as many as the rows' fields, split at the rows' separator or else at whitespace,
/// and each one clear name (no spaces but before a unit: `w_RS_S_x [rad s^-1]`).
fn comment_header(line: &[u8], shape: &Shape) -> Option<Vec<String>> {
    let t = line.trim_ascii();
    let body = t.get(1..)?.trim_ascii_start();
    let clear = |f: &str| {
        let (name, _) = split_unit(f);
        looks_like_name(&name) && !name.contains(char::is_whitespace)
    };
    [shape.sep, Sep::Whitespace].into_iter().find_map(|sep| {
        let f = text_fields(body, sep);
        (f.len() == shape.fields && f.iter().all(|n| clear(n))).then_some(f)
    })
}

/// A header name and its unit: `timestamp [ns]` is `timestamp` in `ns`, `gyro_x (deg/s)` and
/// `timestamp(ms)` are `gyro_x` in `deg/s` and `timestamp` in `ms`. A bracket that names an
/// axis or an index (`Accel(x)`, `a[2]`) is part of the name; no bracket, no unit.
pub fn split_unit(field: &str) -> (String, String) {
    let f = field.trim();
    let split = |open: char, close: char| -> Option<(String, String)> {
        let inner = f.strip_suffix(close)?;
        let at = inner.rfind(open)?;
        let (name, unit) = (inner[..at].trim(), inner[at + open.len_utf8()..].trim());
        let axis = matches!(unit.to_ascii_lowercase().as_str(), "x" | "y" | "z" | "w");
        let index = unit.chars().all(|c| c.is_ascii_digit());
        (!name.is_empty() && !unit.is_empty() && !axis && !index)
            .then(|| (name.to_string(), unit.to_string()))
    };
    split('[', ']')
        .or_else(|| split('(', ')'))
        .unwrap_or_else(|| (f.to_string(), String::new()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(text: &str) -> Vec<(usize, Vec<u8>)> {
        text.lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.as_bytes().to_vec()))
            .collect()
    }

    #[test]
    fn finds_separator_width_and_header() {
        let l = detect(
            "t",
            &sample("=~= PuTTY log =~=\nax, ay, az\n1, 2, 3\n4, 5, 6\n"),
        )
        .unwrap()
        .unwrap();
        assert_eq!(
            (l.shape.sep, l.shape.width, l.header_line),
            (Sep::Comma, 3, Some(2))
        );
        assert_eq!(l.names, ["ax", "ay", "az"]);
        let l = detect(
            "t",
            &sample("+01010 -00061 -00069;\n+01011 -00060 -00070;\n"),
        )
        .unwrap()
        .unwrap();
        assert_eq!((l.shape.sep, l.shape.width), (Sep::Whitespace, 3));
        assert_eq!(l.names, ["c1", "c2", "c3"]);
        let l = detect("t", &sample("X: 0, Y: 0, Z: 0\nX: -23, Y: -56, Z: 984\n"))
            .unwrap()
            .unwrap();
        assert!(l.labelled);
        assert_eq!(l.names, ["X", "Y", "Z"]);
        let l = detect("t", &sample("1;2\n3;4\n")).unwrap().unwrap();
        assert_eq!(l.shape.sep, Sep::Semicolon);
        let l = detect("t", &sample("1\t2\t3\n3\t4\t5\n")).unwrap().unwrap();
        assert_eq!(l.shape.sep, Sep::Tab);
    }

    #[test]
    fn refuses_binary_and_mixed_layouts() {
        let bin = vec![(1, vec![0u8, 1, 2, 200, 7, 0, 0, 3])];
        assert!(detect("t", &bin).unwrap_err().message.contains("binary"));
        let mixed: String = (0..20)
            .map(|i| {
                if i % 3 == 0 {
                    "1,2,3\n"
                } else if i % 3 == 1 {
                    "1,2\n"
                } else {
                    "1,2,3,4\n"
                }
            })
            .collect();
        let e = detect("t", &sample(&mixed)).unwrap_err();
        assert!(e.message.contains("inconsistent column counts"), "{e}");
        assert_eq!(detect("t", &sample("hello\nworld\n")).unwrap(), None);
    }
}
