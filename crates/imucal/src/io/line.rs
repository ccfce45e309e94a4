//! The line parser: one line of text into numbers, or the reason it is not a data row.
//!
//! A line is split at its separator ([`Sep`]); trailing separators and whitespace are ignored
//! (`1,2,3,` and `+01010 -00061 -00069;` are rows of three); each field is trimmed, may be
//! quoted (`"0.049"`) and may carry a label (`X: -23`, `ax=12`), which becomes its column name.

use super::number::{parse_number, NumError};

/// A field separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sep {
    /// `,` (also `, ` with spaces).
    Comma,
    /// `;`.
    Semicolon,
    /// A tab.
    Tab,
    /// Runs of spaces and tabs.
    Whitespace,
}

impl Sep {
    /// The separator byte, `None` for whitespace.
    pub fn byte(self) -> Option<u8> {
        match self {
            Sep::Comma => Some(b','),
            Sep::Semicolon => Some(b';'),
            Sep::Tab => Some(b'\t'),
            Sep::Whitespace => None,
        }
    }

    /// How reports name it: `,` `;` `tab` `whitespace`.
    pub fn describe(self) -> &'static str {
        match self {
            Sep::Comma => ",",
            Sep::Semicolon => ";",
            Sep::Tab => "tab",
            Sep::Whitespace => "whitespace",
        }
    }
}

/// Why a line is not a row of numbers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fault {
    /// Field `field` (1-based) is empty, e.g. `1,,3`.
    Empty {
        /// 1-based field.
        field: usize,
    },
    /// Field `field` is not a finite number.
    Bad {
        /// 1-based field.
        field: usize,
        /// What is wrong with it.
        err: NumError,
        /// The field's text (cut to 24 bytes).
        token: String,
    },
    /// The line holds NUL or other control bytes: binary data, not text.
    Binary,
}

impl Fault {
    /// A human description, e.g. `field 2 "abc" is not a number`.
    pub fn describe(&self) -> String {
        match self {
            Fault::Empty { field } => format!("field {field} is empty"),
            Fault::Bad { field, err, token } => {
                format!("field {field} {token:?}: {}", err.describe())
            }
            Fault::Binary => "binary data (NUL or control bytes), not text".into(),
        }
    }
}

#[inline]
fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t'
}

#[inline]
fn trim(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s {
        if is_space(*first) {
            s = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = s {
        if is_space(*last) {
            s = rest;
        } else {
            break;
        }
    }
    s
}

/// The line without leading whitespace and without trailing whitespace, `,` and `;`.
#[inline]
pub fn trim_line(line: &[u8]) -> &[u8] {
    let mut s = trim(line);
    while let [rest @ .., last] = s {
        if is_space(*last) || *last == b',' || *last == b';' {
            s = rest;
        } else {
            break;
        }
    }
    s
}

#[inline]
fn unquote(f: &[u8]) -> &[u8] {
    match f {
        [b'"', inner @ .., b'"'] | [b'\'', inner @ .., b'\''] if !f.is_empty() && f.len() >= 2 => {
            trim(inner)
        }
        _ => f,
    }
}

/// Splits a `label: value` or `label=value` field; `None` when the field has no label.
#[inline]
fn split_label(f: &[u8]) -> Option<(&[u8], &[u8])> {
    if !f.first()?.is_ascii_alphabetic() {
        return None;
    }
    let p = f.iter().position(|&b| b == b':' || b == b'=')?;
    let label = trim(&f[..p]);
    if label.is_empty()
        || !label
            .iter()
            .all(|&b| b.is_ascii_alphanumeric() || b == b'_' || b == b'.' || b == b' ')
    {
        return None;
    }
    Some((label, trim(&f[p + 1..])))
}

/// Calls `f` with each raw field of an already trimmed line.
#[inline]
fn for_fields<'a>(s: &'a [u8], sep: Sep, mut f: impl FnMut(&'a [u8]) -> bool) {
    match sep.byte() {
        Some(c) => {
            let mut rest = s;
            loop {
                match rest.iter().position(|&b| b == c) {
                    Some(p) => {
                        if !f(&rest[..p]) {
                            return;
                        }
                        rest = &rest[p + 1..];
                    }
                    None => {
                        f(rest);
                        return;
                    }
                }
            }
        }
        None => {
            for tok in s.split(|&b| is_space(b)).filter(|t| !t.is_empty()) {
                if !f(tok) {
                    return;
                }
            }
        }
    }
}

/// What a field holds, before it is taken as a number.
enum Value {
    /// A finite number.
    Num(f64),
    /// Nothing (after trimming and unquoting).
    Empty,
    /// Not a usable number.
    Bad(NumError),
}

/// Calls `f` with each field of the already trimmed, non-empty line `s`: its label (if any),
/// the text of its value (trimmed, unquoted, without the label) and what that value is;
/// stops when `f` returns `false`. Returns a label left without a value at the end of a
/// whitespace-separated line (`... Z:`).
#[inline]
fn scan_fields<'a>(
    s: &'a [u8],
    sep: Sep,
    mut f: impl FnMut(Option<&'a [u8]>, &'a [u8], Value) -> bool,
) -> Option<&'a [u8]> {
    // In whitespace mode a label may stand apart from its value: `X: -23 Y: -56`, `time :
    // 30709`; a `|` standing alone only separates (`x= 0.00 | y= -0.01 |`). A label followed by
    // another label labels no value: it is a field of its own (`Gyro: x= 0.00`), as text.
    let mut pending_label: Option<&[u8]> = None;
    // The pending label's whole token (`Gyro:`), for when it labels nothing.
    let mut pending_token: &[u8] = b"";
    let mut word: Option<&[u8]> = None;
    let mut go = true;
    for_fields(s, sep, |raw| {
        let t = unquote(trim(raw));
        if sep == Sep::Whitespace {
            if t == b"|" {
                return true;
            }
            if let Some(w) = word.take() {
                if t == b":" || t == b"=" {
                    pending_label = Some(w);
                    pending_token = w;
                    return true;
                }
                go = emit_text(w, &mut f);
                if !go {
                    return false;
                }
            }
            if let [head @ .., b':' | b'='] = t {
                if head.first().is_some_and(u8::is_ascii_alphabetic) {
                    let before = std::mem::replace(&mut pending_token, t);
                    if pending_label.replace(head).is_some() {
                        go = emit_text(before, &mut f);
                        return go;
                    }
                    return true;
                }
            }
            if pending_label.is_none() && is_label_word(t) {
                word = Some(t);
                return true;
            }
        } else {
            // `x= 0.00 |`: a `|` ending a field only separates.
            let t = trim_bar(t);
            return scan_one(pending_label.take(), t, &mut f);
        }
        scan_one(pending_label.take(), t, &mut f)
    });
    if let Some(w) = word {
        if go {
            emit_text(w, &mut f);
        }
    }
    pending_label
}

/// A word that may be a label standing apart from its `:` (`time : 30709`): letters, digits
/// and `_`, beginning with a letter, and not a number word (`NaN`, `inf`).
fn is_label_word(t: &[u8]) -> bool {
    t.first().is_some_and(u8::is_ascii_alphabetic)
        && t.iter().all(|&b| b.is_ascii_alphanumeric() || b == b'_')
        && parse_number(t) == Err(NumError::NotNumber)
}

/// A field's text without a trailing `|` (and the spaces before it).
fn trim_bar(t: &[u8]) -> &[u8] {
    match t {
        [rest @ .., b'|'] => trim(rest),
        _ => t,
    }
}

/// Hands `f` a field of text that is not a value (a label without one).
fn emit_text<'a>(
    t: &'a [u8],
    f: &mut impl FnMut(Option<&'a [u8]>, &'a [u8], Value) -> bool,
) -> bool {
    f(None, t, Value::Bad(NumError::NotNumber))
}

/// Hands `f` one field: `label` (from a separate token) or the field's own, and its value.
#[inline]
fn scan_one<'a>(
    pending: Option<&'a [u8]>,
    t: &'a [u8],
    f: &mut impl FnMut(Option<&'a [u8]>, &'a [u8], Value) -> bool,
) -> bool {
    if t.is_empty() {
        return f(pending, t, Value::Empty);
    }
    let (label, value) = match pending {
        Some(l) => (Some(l), t),
        None => match split_label(t) {
            Some((l, v)) => (Some(l), unquote(v)),
            None => (None, t),
        },
    };
    let v = match parse_number(value) {
        Ok(v) => Value::Num(v),
        Err(e) => Value::Bad(e),
    };
    f(label, value, v)
}

fn token(t: &[u8]) -> String {
    String::from_utf8_lossy(&t[..t.len().min(24)]).into_owned()
}

/// Parses one line into `out` (cleared first). Returns the number of values: 0 for a blank
/// line. With `labels`, each field's label (or an empty string) is pushed there.
pub fn parse_line(
    line: &[u8],
    sep: Sep,
    out: &mut Vec<f64>,
    mut labels: Option<&mut Vec<String>>,
) -> Result<usize, Fault> {
    out.clear();
    if let Some(l) = labels.as_deref_mut() {
        l.clear();
    }
    let s = trim_line(line);
    if s.is_empty() {
        // Whitespace only is a blank line; `,,` is a row of empty fields.
        return if trim(line).is_empty() {
            Ok(0)
        } else {
            Err(Fault::Empty { field: 1 })
        };
    }
    let mut fault = None;
    let mut field = 0usize;
    let dangling = scan_fields(s, sep, |label, text, v| {
        field += 1;
        match v {
            Value::Num(v) => {
                out.push(v);
                if let Some(ls) = labels.as_deref_mut() {
                    ls.push(
                        label.map_or_else(String::new, |l| String::from_utf8_lossy(l).into_owned()),
                    );
                }
                true
            }
            Value::Empty => {
                fault = Some(Fault::Empty { field });
                false
            }
            Value::Bad(err) => {
                fault = Some(Fault::Bad {
                    field,
                    err,
                    token: token(text),
                });
                false
            }
        }
    });
    if let Some(l) = dangling {
        fault = fault.or(Some(Fault::Bad {
            field: field + 1,
            err: NumError::NotNumber,
            token: token(l),
        }));
    }
    match fault {
        None => Ok(out.len()),
        Some(f) => {
            if has_control(line) {
                Err(Fault::Binary)
            } else {
                Err(f)
            }
        }
    }
}

/// What one field of a line holds (see [`parse_fields`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldKind {
    /// A finite number.
    Num,
    /// Nothing: `1,,3`, `1, ,3`.
    Empty,
    /// Text or an unusable number (`imu9`, `NaN`, `1e999`).
    Text(NumError),
}

/// Parses every field of a line, going on past fields that are not numbers: `out` gets one
/// value per field (NaN where the field is not a number), `kinds` what each field holds and,
/// with `labels`, each field's label (or an empty string). Returns the number of fields: 0
/// for a blank line; `,,` is one empty field, as [`parse_line`] reports it.
pub fn parse_fields(
    line: &[u8],
    sep: Sep,
    out: &mut Vec<f64>,
    kinds: &mut Vec<FieldKind>,
    mut labels: Option<&mut Vec<String>>,
) -> usize {
    out.clear();
    kinds.clear();
    if let Some(l) = labels.as_deref_mut() {
        l.clear();
    }
    let s = trim_line(line);
    if s.is_empty() {
        if trim(line).is_empty() {
            return 0;
        }
        out.push(f64::NAN);
        kinds.push(FieldKind::Empty);
        return 1;
    }
    let dangling = scan_fields(s, sep, |label, _, v| {
        let (x, k) = match v {
            Value::Num(x) => (x, FieldKind::Num),
            Value::Empty => (f64::NAN, FieldKind::Empty),
            Value::Bad(e) => (f64::NAN, FieldKind::Text(e)),
        };
        out.push(x);
        kinds.push(k);
        if let Some(ls) = labels.as_deref_mut() {
            ls.push(label.map_or_else(String::new, |l| String::from_utf8_lossy(l).into_owned()));
        }
        true
    });
    if dangling.is_some() {
        out.push(f64::NAN);
        kinds.push(FieldKind::Text(NumError::NotNumber));
        if let Some(ls) = labels {
            ls.push(String::new());
        }
    }
    kinds.len()
}

/// The fault of field `field` (1-based) of `line`, which [`parse_fields`] found to be `kind`
/// (not [`FieldKind::Num`]); the field's text is looked up again for the message.
pub fn field_fault(line: &[u8], sep: Sep, field: usize, kind: FieldKind) -> Fault {
    if has_control(line) {
        return Fault::Binary;
    }
    match kind {
        FieldKind::Num | FieldKind::Empty => Fault::Empty { field },
        FieldKind::Text(err) => {
            let mut at = 0;
            let mut text: &[u8] = b"";
            let dangling = scan_fields(trim_line(line), sep, |_, t, _| {
                at += 1;
                text = t;
                at < field
            });
            if at < field {
                text = dangling.unwrap_or(b"");
            }
            Fault::Bad {
                field,
                err,
                token: token(text),
            }
        }
    }
}

/// Whether a line is a comment: its first non-blank character is `#` or `%`.
pub fn is_comment(line: &[u8]) -> bool {
    matches!(trim(line).first(), Some(b'#' | b'%'))
}

/// Whether a line is the banner a terminal program writes at the top of its log: PuTTY's
/// `=~=~=~= PuTTY log 2021.05.17 13:47:03 =~=~=~=` (possibly followed by separators), a
/// Tera Term or CoolTerm header.
pub fn is_banner(line: &[u8]) -> bool {
    let t = trim(line);
    if t.windows(4).any(|w| w == b"=~=~") {
        return true;
    }
    let head = &t[..t.len().min(64)];
    [&b"putty log"[..], b"tera term", b"teraterm", b"coolterm"]
        .iter()
        .any(|k| head.windows(k.len()).any(|w| w.eq_ignore_ascii_case(k)))
}

/// Whether a header field looks like a column name: some letter, no more than 64 bytes, not
/// a number, and none of the characters of banners and prose markup (`=~<>{}|`).
pub fn looks_like_name(f: &str) -> bool {
    !f.is_empty()
        && f.len() <= 64
        && f.chars().any(char::is_alphabetic)
        && !f.contains(['=', '~', '<', '>', '{', '}', '|'])
        && parse_number(f.as_bytes()).is_err()
}

/// The fast path for the common row: exactly `width` plain numeric fields separated by the
/// byte `sep` (`-24,-38,979`, spaces around fields allowed). Fills `out` and returns `true`
/// only when the line is such a row; on `false` the caller parses it with [`parse_line`],
/// which handles everything else (quotes, labels, trailing separators, faults).
///
/// Integers of up to 15 digits (all exact in `f64`) are read in one byte loop without
/// looking for the field's end first; other numbers go through [`parse_number`]. The values
/// are bit for bit those [`parse_line`] gives for the same line.
#[inline]
pub fn parse_simple(line: &[u8], sep: u8, width: usize, out: &mut Vec<f64>) -> bool {
    out.clear();
    let n = line.len();
    let mut i = 0;
    loop {
        while i < n && line[i] == b' ' {
            i += 1;
        }
        let start = i;
        let neg = i < n && line[i] == b'-';
        i += usize::from(neg || (i < n && line[i] == b'+'));
        let digits_at = i;
        let mut m: u64 = 0;
        while i < n {
            let d = line[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            m = m * 10 + u64::from(d);
            i += 1;
            if i - digits_at > 15 {
                return false;
            }
        }
        let v = if i > digits_at && (i == n || line[i] == sep || line[i] == b' ') {
            // `m` is non-negative: the sign bit alone gives `-x` (and `-0.0` for `-0`).
            f64::from_bits((m as f64).to_bits() | (u64::from(neg) << 63))
        } else {
            // Not a plain integer: the whole field through the general number parser.
            let end = line[start..]
                .iter()
                .position(|&b| b == sep)
                .map_or(n, |p| start + p);
            match parse_number(trim(&line[start..end])) {
                Ok(v) => {
                    i = end;
                    v
                }
                Err(_) => return false,
            }
        };
        while i < n && line[i] == b' ' {
            i += 1;
        }
        out.push(v);
        if i == n {
            return out.len() == width;
        }
        if line[i] != sep || out.len() == width {
            return false;
        }
        i += 1;
    }
}

/// Whether a line holds bytes that never appear in text (NUL and other C0 controls but tab,
/// and DEL).
pub fn has_control(line: &[u8]) -> bool {
    line.iter().any(|&b| (b < 0x20 && b != b'\t') || b == 0x7f)
}

/// The text of each field of a line as [`parse_fields`] counts them (a label standing apart
/// from its value is not a field of its own), without its label.
pub fn field_texts(line: &[u8], sep: Sep) -> Vec<String> {
    let mut out = Vec::new();
    let s = trim_line(line);
    if s.is_empty() {
        return out;
    }
    let dangling = scan_fields(s, sep, |label, text, _| {
        out.push(match label {
            Some(l) if text.is_empty() => format!("{}:", String::from_utf8_lossy(l)),
            _ => String::from_utf8_lossy(text).into_owned(),
        });
        true
    });
    if let Some(l) = dangling {
        out.push(String::from_utf8_lossy(l).into_owned());
    }
    out
}

/// The fields of a text line (a header), trimmed and unquoted; trailing empty fields dropped.
pub fn text_fields(line: &[u8], sep: Sep) -> Vec<String> {
    let mut names = Vec::new();
    for_fields(trim_line(line), sep, |raw| {
        names.push(String::from_utf8_lossy(unquote(trim(raw))).into_owned());
        true
    });
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nums(line: &str, sep: Sep) -> Result<Vec<f64>, Fault> {
        let mut out = Vec::new();
        parse_line(line.as_bytes(), sep, &mut out, None).map(|_| out)
    }

    #[test]
    fn separators_quotes_and_trailing_junk() {
        assert_eq!(nums("1,2,3", Sep::Comma).unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(
            nums(" -24, -38, 979 ", Sep::Comma).unwrap(),
            [-24.0, -38.0, 979.0]
        );
        assert_eq!(nums("1,2,3,", Sep::Comma).unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(
            nums("\"0.049\",\"41915.578125\",", Sep::Comma).unwrap(),
            [0.049, 41915.578125]
        );
        assert_eq!(nums("1;2;3", Sep::Semicolon).unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(nums("1\t2\t3", Sep::Tab).unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(
            nums("+01010 -00061 -00069;", Sep::Whitespace).unwrap(),
            [1010.0, -61.0, -69.0]
        );
        assert_eq!(
            nums("   2.9840000e-02   3.3108000e+04", Sep::Whitespace).unwrap(),
            [0.02984, 33108.0]
        );
        assert_eq!(nums("  \t ", Sep::Comma).unwrap(), Vec::<f64>::new());
        assert_eq!(nums(",,", Sep::Comma), Err(Fault::Empty { field: 1 }));
    }

    #[test]
    fn labelled_fields_give_names() {
        let mut out = Vec::new();
        let mut labels = Vec::new();
        let n = parse_line(
            b"X: -23, Y: -56, Z: 984",
            Sep::Comma,
            &mut out,
            Some(&mut labels),
        );
        assert_eq!(n, Ok(3));
        assert_eq!(out, [-23.0, -56.0, 984.0]);
        assert_eq!(labels, ["X", "Y", "Z"]);
        parse_line(
            b"X: 1 Y: 2 Z:3",
            Sep::Whitespace,
            &mut out,
            Some(&mut labels),
        )
        .unwrap();
        assert_eq!(out, [1.0, 2.0, 3.0]);
        assert_eq!(labels, ["X", "Y", "Z"]);
        parse_line(b"ax=1;ay=2", Sep::Semicolon, &mut out, Some(&mut labels)).unwrap();
        assert_eq!(labels, ["ax", "ay"]);
    }

    #[test]
    fn faults_name_the_field() {
        assert_eq!(
            nums("132,7516,-14652, ,174", Sep::Comma),
            Err(Fault::Empty { field: 4 })
        );
        assert_eq!(
            nums("24205,NaN,NaN", Sep::Comma),
            Err(Fault::Bad {
                field: 2,
                err: NumError::NonFinite,
                token: "NaN".into()
            })
        );
        assert!(matches!(
            nums("1,1e999", Sep::Comma),
            Err(Fault::Bad {
                field: 2,
                err: NumError::OutOfRange,
                ..
            })
        ));
        assert_eq!(nums("1,\0\0,3", Sep::Comma), Err(Fault::Binary));
        assert!(matches!(
            nums("ax,ay,az", Sep::Comma),
            Err(Fault::Bad { field: 1, .. })
        ));
    }

    #[test]
    fn simple_path_agrees_with_the_general_parser() {
        // Every line the fast path accepts must give bit for bit what parse_line gives; the
        // lines it refuses must be ones parse_line treats differently (or that need it).
        let lines = [
            "1,2,3",
            "-24,-38,979",
            " -24, -38, 979 ",
            "+01010,-00061,-0",
            "0.9347,-2.2060,1.5444",
            "2.9840000e-02,3.3108000e+04,7",
            "123456789012345,1,2",
            "1234567890123456,1,2",
            "99999999999999999999,1,2",
            "1,2,3,",
            "1,2",
            "1,2,3,4",
            "1,,3",
            "1, ,3",
            "\"1\",2,3",
            "X: 1,2,3",
            "1,NaN,3",
            "1,1e999,3",
            "1,2,3a",
            "1 2,3,4",
            "-,2,3",
            "",
            ",,",
        ];
        let mut fast = Vec::new();
        let mut slow = Vec::new();
        let mut accepted = 0;
        for l in lines {
            let general = parse_line(l.as_bytes(), Sep::Comma, &mut slow, None);
            if parse_simple(l.as_bytes(), b',', 3, &mut fast) {
                accepted += 1;
                assert_eq!(general, Ok(3), "{l:?}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&slow), "{l:?}");
            }
        }
        assert_eq!(accepted, 7);
        assert!(!parse_simple(b"1,2,3", b',', 2, &mut fast));
        assert!(parse_simple(b"1;2", b';', 2, &mut fast));
        assert_eq!(fast, [1.0, 2.0]);
        assert!(parse_simple(b"-0", b',', 1, &mut fast));
        assert!(fast[0] == 0.0 && fast[0].is_sign_negative());
    }

    #[test]
    fn simple_path_on_random_rows() {
        // Random integer and decimal rows (LCG): the fast path accepts each and agrees with
        // parse_line bit for bit.
        let mut g = crate::testing::Lcg(7);
        let mut fast = Vec::new();
        let mut slow = Vec::new();
        for _ in 0..5000 {
            let mut line = String::new();
            for c in 0..6 {
                let x = g.next_u64();
                let v = ((x >> 33) % 65536) as i64 - 32768;
                if c > 0 {
                    line.push(',');
                }
                match (x >> 20) % 3 {
                    0 => line.push_str(&v.to_string()),
                    1 => line.push_str(&format!("{}.{:03}", v, (x >> 8) % 1000)),
                    _ => line.push_str(&format!("{v}e-{}", (x >> 4) % 9)),
                }
            }
            assert!(parse_simple(line.as_bytes(), b',', 6, &mut fast), "{line}");
            parse_line(line.as_bytes(), Sep::Comma, &mut slow, None).unwrap();
            assert_eq!(
                fast.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                slow.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{line}"
            );
        }
    }

    #[test]
    fn header_fields() {
        assert_eq!(
            text_fields(b"timestamp(ms),Mag_z,\"Accel_x\",", Sep::Comma),
            ["timestamp(ms)", "Mag_z", "Accel_x"]
        );
    }
}
