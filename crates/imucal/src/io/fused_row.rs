//! The fused row parsers of the parallel reader ([`super::parallel`]): each finds a line's
//! end while reading its numbers, for the common rows (plain integers, with an SSE2 version
//! on x86_64, then plain decimals), and gives the same bits as the row-by-row reader
//! ([`super::number`], whose digit and number scanners they use). [`fused_row`] tries them in
//! turn; the block parser in `parallel.rs` falls back to the row-by-row reader when none
//! takes the line.

use super::number::{digit_value, scan};

const LOW_NIBBLES: u64 = 0x0f0f_0f0f_0f0f_0f0f;
const BIT4: u64 = 0x1010_1010_1010_1010;

/// The leading decimal digits of the eight bytes at `t[i..]`: how many (0 to 8) and their
/// value, without a branch per digit; `None` when fewer than eight bytes are left.
///
/// A byte is a digit when its high nibble is 3 and its low nibble at most 9 (`lo + 6` does
/// not reach bit 4); each test stays inside its byte. The value is the classic SWAR
/// conversion of eight digits (most significant first) after shifting the digits to the top,
/// which reads the bytes below them as leading zeros.
#[inline]
pub(super) fn digits8(t: &[u8], i: usize) -> Option<(u64, usize)> {
    let w = u64::from_le_bytes(t.get(i..i + 8)?.try_into().ok()?);
    let lo = w & LOW_NIBBLES;
    let hi = (w & !LOW_NIBBLES) ^ 0x3030_3030_3030_3030;
    let bad = (hi | hi >> 1 | hi >> 2 | hi >> 3 | (lo + 0x0606_0606_0606_0606)) & BIT4;
    let d = (bad.trailing_zeros() / 8) as usize;
    if d == 0 {
        return Some((0, 0));
    }
    Some((digit_value(lo, d), d))
}

/// The vector parser for the commonest row: `width` integers of one to eight digits, each
/// with an optional `-`, separated by `sep` alone, the line (with its `\n` or `\r`) within
/// the 32 bytes at `t[i..]` (40 bytes left in `t`), or else within 64 (72 left: nine 16-bit
/// counts take up to 63). Fills `raw[..width]` and returns where the line's text ends, as
/// [`int_row`] does; `None` for any other line (which [`int_row`] then tries), or when too
/// few bytes are left.
///
/// The bytes are classified 16 at a time (line ends, separators, minus signs, digits: one
/// bit per byte each), the second 32 only when the first hold no line end, so every field's
/// bounds come from bit masks rather than from reading the fields one after the other, and
/// the fields' values (eight bytes each, in bounds within the 40 or 72) are computed
/// independently of each other.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
pub(super) fn int_row_sse2(t: &[u8], i: usize, sep: u8, raw: &mut [f64]) -> Option<usize> {
    use std::arch::x86_64::{
        _mm_cmpeq_epi8, _mm_loadu_si128, _mm_min_epu8, _mm_movemask_epi8, _mm_or_si128,
        _mm_set1_epi8, _mm_sub_epi8,
    };
    let w = t.get(i..i + 40)?;
    // Four masks of 32 bytes (bit k for byte `at + k`): line ends, separators, minus signs,
    // digits.
    let masks = |w: &[u8], at: usize| -> [u64; 4] {
        let mut out = [0u64; 4];
        for half in 0..2 {
            let bytes = &w[at + 16 * half..at + 16 * half + 16];
            // SAFETY: `bytes` holds 16 bytes; the load has no alignment requirement.
            let h = unsafe { _mm_loadu_si128(bytes.as_ptr().cast()) };
            let is = |c: u8| _mm_cmpeq_epi8(h, _mm_set1_epi8(c as i8));
            let d = _mm_sub_epi8(h, _mm_set1_epi8(b'0' as i8));
            let tests = [
                _mm_or_si128(is(b'\n'), is(b'\r')),
                is(sep),
                is(b'-'),
                _mm_cmpeq_epi8(_mm_min_epu8(d, _mm_set1_epi8(9)), d),
            ];
            for (o, m) in out.iter_mut().zip(tests) {
                *o |= u64::from(_mm_movemask_epi8(m) as u16) << (16 * half);
            }
        }
        out
    };
    let [mut ends, mut seps, mut minus, mut digits] = masks(w, 0);
    let w = if ends == 0 {
        let w = t.get(i..i + 72)?;
        let [e, s, m, d] = masks(w, 32);
        ends = e << 32;
        seps |= s << 32;
        minus |= m << 32;
        digits |= d << 32;
        w
    } else {
        w
    };
    if ends == 0 {
        return None;
    }
    let word = |k: usize| u64::from_le_bytes(w[k..k + 8].try_into().unwrap_or([0; 8]));
    let len = ends.trailing_zeros();
    let inside = (1u64 << len) - 1;
    let seps = seps & inside;
    let minus = minus & inside;
    let digits = digits & inside;
    // Field starts: the first byte and the bytes after separators; a sign only there.
    let starts = (seps << 1 | 1) & inside;
    if seps | minus | digits != inside || minus & !starts != 0 {
        return None;
    }
    // Each field ends at the next separator or at the line's end (a line with too few
    // fields runs out of ends: bit 128, which no field reaches).
    let mut field_ends = u128::from(seps) | 1u128 << len;
    let mut s = 0;
    for slot in raw.iter_mut() {
        let e = field_ends.trailing_zeros() as usize;
        field_ends &= field_ends.wrapping_sub(1);
        // `s` is at most 64 (a field that ends at bit 128 fails below).
        let neg = (minus.checked_shr(s as u32).unwrap_or(0)) & 1;
        let at = s + neg as usize;
        let n = e.checked_sub(at)?;
        if !(1..=8).contains(&n) {
            return None;
        }
        let m = digit_value(word(at) & LOW_NIBBLES, n);
        *slot = f64::from_bits((m as f64).to_bits() | neg << 63);
        s = e + 1;
    }
    // Too many fields: the last one ended at a separator.
    (s == len as usize + 1).then_some(i + len as usize)
}

/// The row loop of the fused parsers: each of `raw.len()` fields is spaces, the field
/// (`field(t, i)` reads the one starting at `t[i]`: its value and where it ends, `None` for
/// anything else), spaces, then `sep` before the next field; the row must end the line.
/// Fills `raw` and returns where the line's text ends (at `\n`, `\r` or the end of `t`),
/// `None` for any other line.
#[inline(always)]
fn fused_fields(
    t: &[u8],
    mut i: usize,
    sep: u8,
    raw: &mut [f64],
    field: impl Fn(&[u8], usize) -> Option<(f64, usize)>,
) -> Option<usize> {
    let n = t.len();
    let width = raw.len();
    for (k, slot) in raw.iter_mut().enumerate() {
        while i < n && t[i] == b' ' {
            i += 1;
        }
        let (v, end) = field(t, i)?;
        *slot = v;
        i = end;
        while i < n && t[i] == b' ' {
            i += 1;
        }
        if k + 1 < width {
            if i >= n || t[i] != sep {
                return None;
            }
            i += 1;
        }
    }
    (i == n || t[i] == b'\n' || t[i] == b'\r').then_some(i)
}

/// A plain integer of at most 15 digits at `t[i]`, read without looking for its end first:
/// its value and where it ends.
#[inline(always)]
fn int_field(t: &[u8], mut i: usize) -> Option<(f64, usize)> {
    let n = t.len();
    // The sign without a branch (half the numbers of a log are negative, at random).
    let c = t.get(i).copied().unwrap_or(0);
    let neg = c == b'-';
    i += usize::from(neg | (c == b'+'));
    let digits = i;
    let mut m: u64 = 0;
    // Eight bytes at once, then byte by byte for longer runs (and near the block's end).
    if let Some((v, d)) = digits8(t, i) {
        m = v;
        i += d;
    }
    while i < n {
        let d = t[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    if i == digits || i - digits > 15 {
        return None;
    }
    // `m < 10^15` is exact (and converts in one instruction as an `i64`); the sign bit
    // alone gives `-x` (and `-0.0` for `-0`).
    let v = f64::from_bits(((m as i64) as f64).to_bits() | (u64::from(neg) << 63));
    Some((v, i))
}

/// The fused parser for a row of `width` plain integers of at most 15 digits separated by
/// `sep` (spaces around fields allowed), starting at `t[i]`. Fills `raw[..width]` and returns
/// where the line's text ends (at `\n`, `\r` or the end of `t`), `None` for any other line.
/// Every line it accepts is one [`super::line::parse_simple`] accepts, with the same values.
#[inline]
pub(super) fn int_row(t: &[u8], i: usize, sep: u8, raw: &mut [f64]) -> Option<usize> {
    fused_fields(t, i, sep, raw, int_field)
}

/// The fused parser for a row of `width` plain decimals (`0.9347,-2.2060,1.5444`,
/// `2.984e-02`) separated by `sep` (spaces around fields allowed), starting at `t[i]`: each
/// field is scanned once by [`scan`], which stops at the first byte that cannot continue the
/// number. Fills `raw[..width]` and returns where the line's text ends, `None` for any other
/// line (or a number out of range). Every line it accepts, the row-by-row reader reads as
/// the same values ([`super::line::parse_simple`], or [`super::line::parse_line`] when that
/// declines: both read such a field with [`super::number::parse_number`]).
#[inline]
pub(super) fn float_row(t: &[u8], i: usize, sep: u8, raw: &mut [f64]) -> Option<usize> {
    fused_fields(t, i, sep, raw, |t, i| {
        let (d, len) = scan(&t[i..])?;
        Some((d.finite(&t[i..i + len])?, i + len))
    })
}

/// The fused parsers in turn: the vector one where the CPU has it, [`int_row`], then
/// [`float_row`].
#[inline]
pub(super) fn fused_row(t: &[u8], i: usize, sep: u8, raw: &mut [f64]) -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of every x86_64 CPU (the target's baseline).
    if let Some(end) = unsafe { int_row_sse2(t, i, sep, raw) } {
        return Some(end);
    }
    int_row(t, i, sep, raw).or_else(|| float_row(t, i, sep, raw))
}
