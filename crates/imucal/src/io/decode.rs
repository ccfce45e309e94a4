//! Text encodings: a log saved as UTF-16 (Windows tools such as PowerShell's `>` and
//! Notepad's "Unicode" do so) is decoded to UTF-8 while it is read, so every reader sees the
//! same text.
//!
//! [`Decoded`] looks at the first bytes: a UTF-16 byte-order mark (`FF FE` little-endian,
//! `FE FF` big-endian), or, without one, text in which seven in ten byte pairs (and fewer than
//! one in ten on the other side) hold a zero byte on the same side (ASCII in UTF-16). Anything else is passed through unchanged (UTF-8,
//! of which ASCII is a part). The mark itself decodes to U+FEFF, which the line reader then
//! takes as a byte-order mark. Memory is one read chunk, whatever the file size.

use std::io::{ErrorKind, Read, Result};

/// Bytes looked at to decide the encoding.
const SNIFF: usize = 512;
/// Bytes of UTF-16 read at a time.
const CHUNK: usize = 64 * 1024;

/// The encoding of a byte stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-8 (or ASCII): read as it is.
    Utf8,
    /// UTF-16, little-endian.
    Utf16Le,
    /// UTF-16, big-endian.
    Utf16Be,
}

impl Encoding {
    /// `UTF-8`, `UTF-16LE` or `UTF-16BE`.
    pub fn describe(self) -> &'static str {
        match self {
            Encoding::Utf8 => "UTF-8",
            Encoding::Utf16Le => "UTF-16LE",
            Encoding::Utf16Be => "UTF-16BE",
        }
    }

    /// The encoding the first bytes of a stream show.
    pub fn sniff(head: &[u8]) -> Encoding {
        match head {
            [0xff, 0xfe, ..] => return Encoding::Utf16Le,
            [0xfe, 0xff, ..] => return Encoding::Utf16Be,
            _ => {}
        }
        let pairs = head.len() / 2;
        if pairs < 2 {
            return Encoding::Utf8;
        }
        let (mut le, mut be) = (0, 0);
        for p in head.chunks_exact(2) {
            match (p[0], p[1]) {
                (a, 0) if a != 0 => le += 1,
                (0, b) if b != 0 => be += 1,
                _ => {}
            }
        }
        if le * 10 >= pairs * 7 && be * 10 < pairs {
            Encoding::Utf16Le
        } else if be * 10 >= pairs * 7 && le * 10 < pairs {
            Encoding::Utf16Be
        } else {
            Encoding::Utf8
        }
    }
}

/// A reader that serves its input as UTF-8.
pub struct Decoded<R> {
    inner: R,
    encoding: Encoding,
    /// Bytes read but not yet used: the sniffed head, then (UTF-16) undecoded bytes.
    raw: Vec<u8>,
    raw_at: usize,
    /// Decoded text not yet served (UTF-16).
    out: Vec<u8>,
    out_at: usize,
    /// Whether the head has been decoded.
    started: bool,
    eof: bool,
    /// An error met while sniffing, returned once the bytes before it are served.
    failed: Option<std::io::Error>,
}

impl<R: Read> Decoded<R> {
    /// Reads the first bytes of `inner` and decides its encoding.
    pub fn new(mut inner: R) -> Decoded<R> {
        let mut raw = vec![0; SNIFF];
        let mut len = 0;
        let mut eof = false;
        let mut failed = None;
        while len < SNIFF {
            match inner.read(&mut raw[len..]) {
                Ok(0) => {
                    eof = true;
                    break;
                }
                Ok(k) => len += k,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        raw.truncate(len);
        Decoded {
            inner,
            encoding: Encoding::sniff(&raw),
            raw,
            raw_at: 0,
            out: Vec::new(),
            out_at: 0,
            started: false,
            eof,
            failed,
        }
    }

    /// The encoding found.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// Reads more raw bytes after the unused ones; `false` at the end of the input.
    fn refill(&mut self) -> Result<bool> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        if self.eof {
            return Ok(false);
        }
        self.raw.drain(..self.raw_at);
        self.raw_at = 0;
        let at = self.raw.len();
        self.raw.resize(at + CHUNK, 0);
        loop {
            match self.inner.read(&mut self.raw[at..]) {
                Ok(0) => {
                    self.raw.truncate(at);
                    self.eof = true;
                    return Ok(false);
                }
                Ok(k) => {
                    self.raw.truncate(at + k);
                    return Ok(true);
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => {
                    self.raw.truncate(at);
                    return Err(e);
                }
            }
        }
    }

    /// Decodes the whole code units of `raw` into `out` (a high surrogate at the end waits
    /// for its pair unless the input has ended; so does an odd last byte).
    fn decode(&mut self) {
        let bytes = &self.raw[self.raw_at..];
        let mut units: Vec<u16> = bytes
            .chunks_exact(2)
            .map(|p| match self.encoding {
                Encoding::Utf16Be => u16::from_be_bytes([p[0], p[1]]),
                _ => u16::from_le_bytes([p[0], p[1]]),
            })
            .collect();
        let mut used = units.len() * 2;
        if !self.eof && units.last().is_some_and(|u| (0xd800..0xdc00).contains(u)) {
            units.pop();
            used -= 2;
        }
        self.out.clear();
        self.out_at = 0;
        let mut buf = [0u8; 4];
        for c in char::decode_utf16(units) {
            let c = c.unwrap_or(char::REPLACEMENT_CHARACTER);
            self.out
                .extend_from_slice(c.encode_utf8(&mut buf).as_bytes());
        }
        if self.eof && used < bytes.len() {
            // An odd byte at the very end.
            self.out.extend_from_slice("\u{fffd}".as_bytes());
            used = bytes.len();
        }
        self.raw_at += used;
    }
}

impl<R: Read> Read for Decoded<R> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize> {
        if self.encoding == Encoding::Utf8 {
            if self.raw_at < self.raw.len() {
                let k = buf.len().min(self.raw.len() - self.raw_at);
                buf[..k].copy_from_slice(&self.raw[self.raw_at..self.raw_at + k]);
                self.raw_at += k;
                return Ok(k);
            }
            if let Some(e) = self.failed.take() {
                return Err(e);
            }
            return if self.eof {
                Ok(0)
            } else {
                self.inner.read(buf)
            };
        }
        loop {
            if self.out_at < self.out.len() {
                let k = buf.len().min(self.out.len() - self.out_at);
                buf[..k].copy_from_slice(&self.out[self.out_at..self.out_at + k]);
                self.out_at += k;
                return Ok(k);
            }
            // The sniffed head is decoded first, then each chunk read.
            let more = !self.started || self.refill()?;
            self.started = true;
            self.decode();
            if !more && self.out.is_empty() {
                return Ok(0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::trickle::Trickle;

    fn utf16(text: &str, be: bool, bom: bool) -> Vec<u8> {
        let mut units: Vec<u16> = Vec::new();
        if bom {
            units.push(0xfeff);
        }
        units.extend(text.encode_utf16());
        units
            .iter()
            .flat_map(|u| if be { u.to_be_bytes() } else { u.to_le_bytes() })
            .collect()
    }

    fn decode(bytes: &[u8], k: usize) -> (Encoding, Vec<u8>) {
        let mut d = Decoded::new(Trickle::new(bytes, k));
        let mut out = Vec::new();
        d.read_to_end(&mut out).unwrap();
        (d.encoding(), out)
    }

    #[test]
    fn utf16_of_either_order_with_or_without_bom() {
        // Long enough to cross chunks; a character outside the BMP (a surrogate pair) too.
        let text: String = (0..20000)
            .map(|i| format!("{i},-{},µT 𝛀\r\n", i % 7))
            .collect();
        for be in [false, true] {
            for bom in [false, true] {
                for k in [1, 3, 4096, 1 << 20] {
                    let (enc, out) = decode(&utf16(&text, be, bom), k);
                    let want = if be {
                        Encoding::Utf16Be
                    } else {
                        Encoding::Utf16Le
                    };
                    assert_eq!(enc, want);
                    let want = if bom {
                        format!("\u{feff}{text}")
                    } else {
                        text.clone()
                    };
                    assert!(out == want.as_bytes(), "be {be} bom {bom} read {k}");
                }
            }
        }
    }

    #[test]
    fn other_text_passes_through() {
        for text in [
            &b"1,2,3\n4,5,6\n"[..],
            b"",
            b"7",
            "µT,°\n".as_bytes(),
            b"\xef\xbb\xbfa,b\n",
        ] {
            for k in [1, 2, 1000] {
                assert_eq!(decode(text, k), (Encoding::Utf8, text.to_vec()));
            }
        }
        // A cut last byte and a lone surrogate become U+FFFD.
        let mut b = utf16("1,2\n", false, true);
        b.extend_from_slice(&[0x00, 0xd8, b'3', 0, b'\n']);
        let (_, out) = decode(&b, 5);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\u{feff}1,2\n\u{fffd}3\u{fffd}"
        );
    }
}
