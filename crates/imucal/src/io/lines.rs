//! Splitting a byte stream into lines, whatever the line endings.
//!
//! Terminal programs save LF, CRLF or bare CR (classic Mac, some serial monitors) endings, and
//! sometimes mix them. [`LineReader`] treats `\n`, `\r\n` and a lone `\r` each as one line end,
//! strips a UTF-8 byte-order mark at the start, and refuses lines longer than [`MAX_LINE`]
//! (a text log never has them; a binary file or a file without line breaks does). Memory is
//! one buffer of at most `MAX_LINE` plus the read chunk, whatever the file size.

use std::io::Read;

/// The longest line accepted, in bytes (1 MiB).
pub const MAX_LINE: usize = 1 << 20;

const CHUNK: usize = 256 * 1024;

/// Counts of each kind of line ending seen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Endings {
    /// `\n` endings.
    pub lf: usize,
    /// `\r\n` endings.
    pub crlf: usize,
    /// Lone `\r` endings.
    pub cr: usize,
}

impl Endings {
    /// `LF`, `CRLF`, `CR`, `mixed` or `none` (a single unterminated line).
    pub fn describe(&self) -> &'static str {
        match (self.lf > 0, self.crlf > 0, self.cr > 0) {
            (false, false, false) => "none",
            (true, false, false) => "LF",
            (false, true, false) => "CRLF",
            (false, false, true) => "CR",
            _ => "mixed",
        }
    }
}

/// Why the byte stream could not be split into lines.
#[derive(Debug)]
pub enum LineError {
    /// The underlying reader failed.
    Io(std::io::Error),
    /// Line `line` (1-based) is longer than [`MAX_LINE`].
    TooLong {
        /// 1-based line number.
        line: usize,
    },
}

const ONES: u64 = 0x0101_0101_0101_0101;
const HIGHS: u64 = 0x8080_8080_8080_8080;

/// High bit set in each byte of `x` that is zero (exact for the lowest such byte; bytes above
/// it may be flagged falsely, which finding the first match does not mind).
#[inline]
fn zero_bytes(x: u64) -> u64 {
    x.wrapping_sub(ONES) & !x & HIGHS
}

/// Position of the first `\n` or `\r` in `s`, eight bytes at a time.
#[inline]
pub(crate) fn find_eol(s: &[u8]) -> Option<usize> {
    let mut chunks = s.chunks_exact(8);
    let mut at = 0;
    for c in &mut chunks {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        let x = u64::from_le_bytes(w);
        let hit =
            zero_bytes(x ^ (ONES * u64::from(b'\n'))) | zero_bytes(x ^ (ONES * u64::from(b'\r')));
        if hit != 0 {
            return Some(at + (hit.trailing_zeros() / 8) as usize);
        }
        at += 8;
    }
    chunks
        .remainder()
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .map(|p| at + p)
}

/// Reads lines from any [`Read`], one buffer at a time.
pub struct LineReader<R> {
    inner: R,
    buf: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    line: usize,
    bom_checked: bool,
    /// Whether the stream began with a UTF-8 byte-order mark.
    pub bom: bool,
    /// Line endings seen so far.
    pub endings: Endings,
    /// Bytes consumed so far.
    pub bytes: u64,
}

impl<R: Read> LineReader<R> {
    /// Wraps a reader.
    pub fn new(inner: R) -> LineReader<R> {
        LineReader {
            inner,
            buf: vec![0; CHUNK],
            start: 0,
            end: 0,
            eof: false,
            line: 0,
            bom_checked: false,
            bom: false,
            endings: Endings::default(),
            bytes: 0,
        }
    }

    /// Lines returned so far (the number of the last line).
    pub fn line_number(&self) -> usize {
        self.line
    }

    /// Gives up line splitting: the bytes read but not yet returned as lines, the reader
    /// (positioned after them) and whether it has ended. `line_number`, `endings` and `bom`
    /// are read before calling this.
    pub(crate) fn into_rest(self) -> (Vec<u8>, R, bool) {
        (
            self.buf[self.start..self.end].to_vec(),
            self.inner,
            self.eof,
        )
    }

    fn fill(&mut self) -> Result<(), LineError> {
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.end == self.buf.len() {
            let grown = (self.buf.len() * 2).min(MAX_LINE + CHUNK);
            if grown == self.buf.len() {
                return Err(LineError::TooLong {
                    line: self.line + 1,
                });
            }
            self.buf.resize(grown, 0);
        }
        loop {
            match self.inner.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(k) => {
                    self.end += k;
                    self.bytes += k as u64;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(LineError::Io(e)),
            }
        }
    }

    /// The next line without its ending, and its 1-based number; `None` at the end.
    /// An empty final segment after the last line ending is not a line.
    pub fn next_line(&mut self) -> Result<Option<(usize, &[u8])>, LineError> {
        if !self.bom_checked {
            while self.end - self.start < 3 && !self.eof {
                self.fill()?;
            }
            self.bom_checked = true;
            if self.buf[self.start..self.end].starts_with(&[0xef, 0xbb, 0xbf]) {
                self.bom = true;
                self.start += 3;
            }
        }
        let mut scanned = 0;
        loop {
            let window = &self.buf[self.start + scanned..self.end];
            if let Some(p) = find_eol(window) {
                let at = self.start + scanned + p;
                if self.buf[at] == b'\r' && at + 1 == self.end && !self.eof {
                    // A CR at the buffer's end: read on to see whether an LF follows.
                    scanned = at - self.start;
                    self.fill()?;
                    continue;
                }
                let begin = self.start;
                let next = if self.buf[at] == b'\n' {
                    self.endings.lf += 1;
                    at + 1
                } else if at + 1 < self.end && self.buf[at + 1] == b'\n' {
                    self.endings.crlf += 1;
                    at + 2
                } else {
                    self.endings.cr += 1;
                    at + 1
                };
                if at - begin > MAX_LINE {
                    return Err(LineError::TooLong {
                        line: self.line + 1,
                    });
                }
                self.start = next;
                self.line += 1;
                return Ok(Some((self.line, &self.buf[begin..at])));
            }
            scanned = self.end - self.start;
            if self.eof {
                if scanned == 0 {
                    return Ok(None);
                }
                if scanned > MAX_LINE {
                    return Err(LineError::TooLong {
                        line: self.line + 1,
                    });
                }
                let begin = self.start;
                self.start = self.end;
                self.line += 1;
                return Ok(Some((self.line, &self.buf[begin..self.end])));
            }
            if scanned > MAX_LINE {
                return Err(LineError::TooLong {
                    line: self.line + 1,
                });
            }
            self.fill()?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::trickle::Trickle;

    fn all(bytes: &[u8], k: usize) -> (Vec<String>, Endings, bool) {
        let mut r = LineReader::new(Trickle::new(bytes, k));
        let mut out = Vec::new();
        while let Some((n, l)) = r.next_line().unwrap() {
            assert_eq!(n, out.len() + 1);
            out.push(String::from_utf8(l.to_vec()).unwrap());
        }
        (out, r.endings, r.bom)
    }

    #[test]
    fn every_ending_is_one_line_end() {
        let text = b"\xef\xbb\xbfa\nb\r\nc\rd\r\re";
        for k in [1, 2, 3, 7, 1000] {
            let (lines, e, bom) = all(text, k);
            assert_eq!(lines, ["a", "b", "c", "d", "", "e"], "chunk {k}");
            assert_eq!((e.lf, e.crlf, e.cr), (1, 1, 3));
            assert!(bom);
        }
        assert_eq!(all(b"x\r\n", 1).0, ["x"]);
        assert_eq!(all(b"", 1).0, Vec::<String>::new());
        assert_eq!(all(b"\n", 1).0, [""]);
    }

    #[test]
    fn eol_search_matches_a_byte_loop() {
        // Every position and neighbourhood of LF / CR, including bytes that differ from them
        // by one bit or by a borrow (0x0b, 0x0c, 0x0e, 0x8a, 0x8d), against the plain loop.
        let fill = [b'1', 0x0b, 0x0c, 0x0e, 0x8a, 0x8d, 0x00, 0xff, b','];
        for len in 0..40 {
            for at in 0..=len {
                for k in 0..fill.len() {
                    for eol in [b'\n', b'\r'] {
                        let mut v: Vec<u8> = (0..len).map(|i| fill[(i + k) % fill.len()]).collect();
                        if at < len {
                            v[at] = eol;
                        }
                        let want = v.iter().position(|&b| b == b'\n' || b == b'\r');
                        assert_eq!(find_eol(&v), want, "{v:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn refuses_a_huge_line() {
        let big = vec![b'7'; MAX_LINE + 10];
        let mut r = LineReader::new(&big[..]);
        assert!(matches!(r.next_line(), Err(LineError::TooLong { line: 1 })));
        let mut two = b"1,2\n".to_vec();
        two.extend_from_slice(&big);
        two.extend_from_slice(b"\n3,4\n");
        let mut r = LineReader::new(&two[..]);
        assert_eq!(r.next_line().unwrap().unwrap().1, b"1,2");
        assert!(matches!(r.next_line(), Err(LineError::TooLong { line: 2 })));
    }
}
