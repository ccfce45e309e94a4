//! A test reader that serves its bytes a few at a time and can fail part way, to exercise the
//! readers' buffer and block boundaries and their handling of I/O errors.

use std::io::Read;

/// Serves at most `k` bytes per `read` call; with `fail_at`, fails once that many bytes have
/// been served.
pub(crate) struct Trickle<'a> {
    rest: &'a [u8],
    k: usize,
    fail_at: Option<usize>,
    served: usize,
}

impl<'a> Trickle<'a> {
    /// `bytes`, at most `k` per call.
    pub(crate) fn new(bytes: &'a [u8], k: usize) -> Trickle<'a> {
        Trickle {
            rest: bytes,
            k,
            fail_at: None,
            served: 0,
        }
    }

    /// As [`Trickle::new`], failing after `at` bytes.
    pub(crate) fn failing(bytes: &'a [u8], k: usize, at: usize) -> Trickle<'a> {
        Trickle {
            fail_at: Some(at),
            ..Trickle::new(bytes, k)
        }
    }
}

impl Read for Trickle<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let mut n = self.rest.len().min(self.k).min(out.len());
        if let Some(f) = self.fail_at {
            if self.served >= f {
                return Err(std::io::Error::other("disk on fire"));
            }
            n = n.min(f - self.served);
        }
        out[..n].copy_from_slice(&self.rest[..n]);
        self.rest = &self.rest[n..];
        self.served += n;
        Ok(n)
    }
}
