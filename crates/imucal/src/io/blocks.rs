//! Cutting a byte stream into large blocks of whole lines, for parsing blocks in parallel.
//!
//! A block ends just after a line end: after an `\n`, or after a `\r` whose next byte is known
//! (so a `\r\n` split by a read is never cut between its two bytes, and a lone `\r` is only
//! taken as a line end once the byte after it has been seen). The last block ends where the
//! input ends. A line longer than [`MAX_LINE`] may be cut (the block then ends inside it);
//! the block parser reports it, so no line over [`MAX_LINE`] is ever accepted. Memory is the
//! caller's block buffers plus one partial line.

use std::io::{ErrorKind, Read};

use super::lines::MAX_LINE;

/// A reusable block buffer: `bytes[..len]` is the block.
pub(crate) struct Block {
    bytes: Vec<u8>,
    len: usize,
}

impl Block {
    /// An empty block buffer.
    pub(crate) fn new() -> Block {
        Block {
            bytes: Vec::new(),
            len: 0,
        }
    }

    /// The block's bytes.
    pub(crate) fn text(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// Serves the rest of an input as blocks of about `size` bytes of whole lines.
pub(crate) struct BlockReader<R> {
    inner: R,
    carry: Vec<u8>,
    eof: bool,
    size: usize,
    failed: Option<std::io::Error>,
}

/// Where a block of the bytes `b` (more may follow) can end: just after the last line end
/// whose kind `b` decides: any `\n`, or an `\r` with a byte after it (an `\r` in the last
/// byte may be the first half of a `\r\n`). `None` when there is none.
fn cut_point(b: &[u8]) -> Option<usize> {
    let p = b.iter().rposition(|&c| c == b'\n' || c == b'\r')?;
    if b[p] == b'\n' || p + 1 < b.len() {
        return Some(p + 1);
    }
    let q = b[..p].iter().rposition(|&c| c == b'\n' || c == b'\r')?;
    // `b[q + 1]` exists; if it were `\n`, `q` would not be the last line end before `p`.
    Some(q + 1)
}

impl<R: Read> BlockReader<R> {
    /// Continues after `pending` (bytes already read from `inner`, starting at a line start);
    /// `eof` says `inner` has ended. Blocks are about `size` bytes (longer when a line is).
    pub(crate) fn new(pending: Vec<u8>, inner: R, eof: bool, size: usize) -> BlockReader<R> {
        BlockReader {
            inner,
            carry: pending,
            eof,
            size: size.max(1),
            failed: None,
        }
    }

    /// Fills `block` with the next block; `false` when the input is used up. When the reader
    /// fails, the lines read before the failure come first as a block, then the error (as a
    /// line-by-line reader would serve them).
    pub(crate) fn next_block(&mut self, block: &mut Block) -> std::io::Result<bool> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        let mut target = self.size.max(self.carry.len() + 1);
        if block.bytes.len() < target {
            block.bytes.resize(target, 0);
        }
        block.bytes[..self.carry.len()].copy_from_slice(&self.carry);
        let mut len = self.carry.len();
        self.carry.clear();
        loop {
            while len < target && !self.eof {
                match self.inner.read(&mut block.bytes[len..target]) {
                    Ok(0) => self.eof = true,
                    Ok(k) => len += k,
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(e) => match cut_point(&block.bytes[..len]) {
                        Some(c) => {
                            self.failed = Some(e);
                            block.len = c;
                            return Ok(true);
                        }
                        None => return Err(e),
                    },
                }
            }
            let cut = if self.eof {
                Some(len)
            } else if let Some(c) = cut_point(&block.bytes[..len]) {
                Some(c)
            } else if len > MAX_LINE + 2 {
                // One line longer than any text line: hand it on for the parser to refuse.
                Some(len)
            } else {
                None
            };
            if let Some(c) = cut {
                self.carry.extend_from_slice(&block.bytes[c..len]);
                block.len = c;
                return Ok(c > 0);
            }
            target *= 2;
            block.bytes.resize(target, 0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::trickle::Trickle;

    #[test]
    fn blocks_end_at_certain_line_ends_and_cover_the_input() {
        let text = b"12\r\n3\r4\n\n5\r\r\n678\r9";
        for size in [1, 2, 3, 5, 64, 1000] {
            for k in [1, 2, 3, 7, 100] {
                for pending in 0..4 {
                    let rest = Trickle::new(&text[pending..], k);
                    let mut r = BlockReader::new(text[..pending].to_vec(), rest, false, size);
                    let mut b = Block::new();
                    let mut all = Vec::new();
                    while r.next_block(&mut b).unwrap() {
                        let t = b.text();
                        all.extend_from_slice(t);
                        if all.len() < text.len() {
                            let last = *t.last().unwrap();
                            assert!(last == b'\n' || last == b'\r', "{t:?}");
                            // Never between the CR and LF of a CRLF.
                            assert!(!(last == b'\r' && text[all.len()] == b'\n'), "{t:?}");
                        }
                    }
                    assert_eq!(all, text, "size {size} read {k}");
                }
            }
        }
    }

    #[test]
    fn a_huge_line_is_handed_on() {
        let mut text = b"1\n".to_vec();
        text.extend(std::iter::repeat_n(b'7', MAX_LINE + 100));
        text.extend_from_slice(b"\n2\n");
        let mut r = BlockReader::new(Vec::new(), &text[..], false, 4096);
        let mut b = Block::new();
        let mut lens = Vec::new();
        while r.next_block(&mut b).unwrap() {
            lens.push(b.len);
        }
        assert_eq!(lens.iter().sum::<usize>(), text.len());
        assert!(lens.iter().any(|&l| l > MAX_LINE), "{lens:?}");
    }
}
