//! What the label starting a line says: its record kind, and NMEA sentences' checksums.
//!
//! Serial sketches often print one line per sensor per sample (`time : 30709`, then
//! `Gyro:<TAB>x= 0.00 |<TAB>y= -0.01 |<TAB>z= 0.00 |`, `Linear:<TAB>x= ...`, `Mag:<TAB>x= ...`), and
//! NMEA-style devices a sentence per message (`$VNYMR,...*68`, `$VNINS,...*1C`). The label
//! starting such a line ([`record_label`]) is its *record kind*: a label that recurs on many
//! lines of the layout sample, with a steady count of numbers ([`kinds`]). A log with two or
//! more kinds is read one kind at a time (`--record LABEL`); a log whose lines all carry the
//! same label (`X: 0, Y: 0, Z: 0`, `Gyro: 1 2 3`) is one kind and read as before.
//!
//! An NMEA sentence ends in `*hh`, two hex digits: the XOR of the bytes between `$` and `*`
//! ([`nmea_checksum`]). The reader checks it and reads the field before it as data; a sentence
//! whose checksum fails is a skipped line with that reason.

use super::line::{is_banner, is_comment};
use super::number::{parse_number, NumError};

/// Lines a label needs in the layout sample to be a record kind, at least.
const MIN_KIND_LINES: usize = 3;

/// The label starting `line`, if any: `$VNYMR` (an NMEA sentence, `$` or `!` kept), `Gyro`
/// (`Gyro: x= 0.00`), `time` (`time : 30709`), `imu9` (`imu9,12,-40`), `X` (`X: 0, Y: 0`):
/// a word of letters, digits and `_` that begins with a letter, is not a number word (`NaN`,
/// `inf`), is followed by a separator or a `:`/`=`, and has a digit somewhere after it. A line
/// starting with a number, a sign, a quote or other punctuation has none.
pub fn record_label(line: &[u8]) -> Option<&[u8]> {
    let start = line.iter().position(|&b| b != b' ' && b != b'\t')?;
    let t = &line[start..];
    let mark = usize::from(matches!(t.first(), Some(b'$' | b'!')));
    let body = &t[mark..];
    if !body.first()?.is_ascii_alphabetic() {
        return None;
    }
    let end = body
        .iter()
        .position(|&b| !(b.is_ascii_alphanumeric() || b == b'_'))
        .unwrap_or(body.len());
    let rest = &body[end..];
    if !matches!(
        rest.first(),
        Some(b':' | b'=' | b',' | b';' | b'*' | b' ' | b'\t')
    ) || !rest.iter().any(u8::is_ascii_digit)
    {
        return None;
    }
    let word = &t[..mark + end];
    (mark == 1 || parse_number(word) == Err(NumError::NotNumber)).then_some(word)
}

/// Whether the label `have` (as in the file) is the one the user asked for: equal, or equal
/// ignoring ASCII case and a leading `$` or `!` on either (`--record vnymr` for `$VNYMR`).
pub fn label_matches(have: &str, want: &str) -> bool {
    let bare = |s: &str| s.trim().trim_start_matches(['$', '!']).to_string();
    have == want || bare(have).eq_ignore_ascii_case(&bare(want))
}

/// What the end of an NMEA sentence says: `line` begins (past blanks) with `$` or `!` and
/// ends (past blanks) with `*hh`. `None` when it does not; else `Ok(at)`, the position of the
/// `*` (the sentence's fields end there), when the checksum holds, and `Err((found,
/// computed))` when it fails.
pub fn nmea_checksum(line: &[u8]) -> Option<Result<usize, (u8, u8)>> {
    let start = line.iter().position(|&b| b != b' ' && b != b'\t')?;
    if !matches!(line[start], b'$' | b'!') {
        return None;
    }
    let end = line.len()
        - line
            .iter()
            .rev()
            .take_while(|&&b| b == b' ' || b == b'\t')
            .count();
    if end < start + 4 || line[end - 3] != b'*' {
        return None;
    }
    let hex = |b: u8| (b as char).to_digit(16);
    let found = (hex(line[end - 2])? * 16 + hex(line[end - 1])?) as u8;
    let star = end - 3;
    let computed = line[start + 1..star].iter().fold(0u8, |a, &b| a ^ b);
    Some(if found == computed {
        Ok(star)
    } else {
        Err((found, computed))
    })
}

/// Whether the sample is NMEA sentences: most of its lines that are not comments or banners
/// end in a checksum (right or wrong).
pub fn is_nmea(sample: &[(usize, Vec<u8>)]) -> bool {
    let mut lines = 0;
    let mut sentences = 0;
    for (_, l) in sample {
        if l.trim_ascii().is_empty() || is_comment(l) || is_banner(l) {
            continue;
        }
        lines += 1;
        sentences += usize::from(nmea_checksum(l).is_some());
    }
    sentences > 0 && sentences * 2 > lines
}

/// A record kind found in the layout sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Kind {
    /// The label as written (`$VNYMR`, `Gyro`).
    pub label: String,
    /// Lines of the sample that carry it.
    pub lines: usize,
}

/// A label seen in the sample: its lines, and how many of them hold each count of numbers.
struct Seen<'a> {
    label: &'a [u8],
    lines: usize,
    counts: Vec<(usize, usize)>,
}

/// How many numbers a line holds after its label (fields split at separators, `:` and `=`).
fn numbers(line: &[u8]) -> usize {
    line.split(|&b| matches!(b, b',' | b';' | b'\t' | b' ' | b'|' | b':' | b'=' | b'*'))
        .filter(|t| !t.is_empty() && parse_number(t).is_ok())
        .count()
}

/// The record kinds of the sample, in the order they first appear: the labels ([`record_label`])
/// that start at least `MIN_KIND_LINES` (3) lines and a fiftieth of the labelled lines, most of
/// them with the same count of numbers. One kind (every line `X: ...`) is a plain labelled log.
pub fn kinds(sample: &[(usize, Vec<u8>)]) -> Vec<Kind> {
    let mut seen: Vec<Seen> = Vec::new();
    let mut labelled = 0;
    for (_, l) in sample {
        if is_comment(l) || is_banner(l) {
            continue;
        }
        let Some(label) = record_label(l) else {
            continue;
        };
        labelled += 1;
        let n = numbers(l);
        let at = match seen.iter().position(|s| s.label == label) {
            Some(i) => i,
            None => {
                seen.push(Seen {
                    label,
                    lines: 0,
                    counts: Vec::new(),
                });
                seen.len() - 1
            }
        };
        let s = &mut seen[at];
        s.lines += 1;
        match s.counts.iter_mut().find(|c| c.0 == n) {
            Some(c) => c.1 += 1,
            None => s.counts.push((n, 1)),
        }
    }
    seen.into_iter()
        .filter(|s| {
            let steady = s.counts.iter().map(|c| c.1).max().unwrap_or(0);
            s.lines >= MIN_KIND_LINES && s.lines * 50 >= labelled && steady * 2 > s.lines
        })
        .map(|s| Kind {
            label: String::from_utf8_lossy(s.label).into_owned(),
            lines: s.lines,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_that_start_lines() {
        let l =
            |s: &str| record_label(s.as_bytes()).map(|b| String::from_utf8_lossy(b).into_owned());
        assert_eq!(l("$VNYMR,-166.703,+001.162*68").as_deref(), Some("$VNYMR"));
        assert_eq!(l("Gyro:\tx= 0.00 |\ty= -0.01 |").as_deref(), Some("Gyro"));
        assert_eq!(l("time : 30709").as_deref(), Some("time"));
        assert_eq!(l("  imu9,12,-40").as_deref(), Some("imu9"));
        assert_eq!(l("X: 0, Y: 0, Z: 0").as_deref(), Some("X"));
        for none in [
            "12,3,4",
            "-1 2 3",
            "NaN,1,2",
            "ax,ay,az",
            "# t 1",
            "\"a\",1",
            "starting...",
        ] {
            assert_eq!(l(none), None, "{none}");
        }
    }

    #[test]
    fn nmea_checksums() {
        // The NMEA 0183 examples printed in every reference (gpsinformation.org): *47 and *6A.
        let gga = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
        assert_eq!(nmea_checksum(gga), Some(Ok(gga.len() - 3)));
        let rmc = b"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A \r";
        assert_eq!(
            nmea_checksum(&rmc[..rmc.len() - 1]),
            Some(Ok(rmc.len() - 5))
        );
        let bad = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*46";
        assert_eq!(nmea_checksum(bad), Some(Err((0x46, 0x47))));
        assert_eq!(nmea_checksum(b"1,2,3*12"), None);
        assert_eq!(nmea_checksum(b"$VNYMR,1,2"), None);
        assert_eq!(nmea_checksum(b"$A*zz"), None);
    }

    #[test]
    fn kinds_recur_with_a_steady_count() {
        let mut text = Vec::new();
        for i in 0..40 {
            text.push(format!("time : {i}"));
            text.push("Gyro:\tx= 0.00 |\ty= -0.01 |\tz= 0.00 |".to_string());
            text.push("Mag:\tx= 21.3 |\ty= -4.5 |\tz= -40.1 |".to_string());
        }
        text.push("Mag: reset 1".into());
        text.push("Hello 2".into());
        let sample: Vec<(usize, Vec<u8>)> = text
            .iter()
            .enumerate()
            .map(|(i, l)| (i + 1, l.clone().into_bytes()))
            .collect();
        let k = kinds(&sample);
        assert_eq!(
            k.iter()
                .map(|k| (k.label.as_str(), k.lines))
                .collect::<Vec<_>>(),
            [("time", 40), ("Gyro", 40), ("Mag", 41)]
        );
        assert!(label_matches("$VNYMR", "vnymr") && label_matches("Gyro", "gyro"));
        assert!(!label_matches("Gyro", "Mag"));
    }
}
