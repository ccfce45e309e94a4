//! Runs of one-number lines, read 64 bytes at a time with AVX2 (x86_64 CPUs that have it).
//!
//! A rate or phase log with one value a line (`0.0033156174779407103`, numpy's default
//! `3.315617477940710300e-03`, `-16384`) is most of what `allan` reads. [`run`] parses as
//! many such lines as it can from a position on and stops at the first one it does not
//! take, which the caller then reads its own way (so every line not taken here is read as
//! before, and every line taken here gives the same bits as [`super::number::parse_number`]
//! on its text).
//!
//! Each step classifies 64 bytes at once (line ends, digits, points and minus signs, one bit
//! a byte each; carriage returns, plus signs and exponent letters too when the two lines have
//! a byte of none of those four) and reads the first two lines in them. A line is taken when
//! its text, up to `\n` or `\r\n`, is an optional sign, digits with at most one point, and an
//! optional exponent (`e` or `E`, an optional sign, one to four digits), with at most 19
//! significant digits. Its digits are converted in one vector pass: the 32 bytes that end at
//! the mantissa's end are loaded, and again one byte earlier for the digits before the point
//! (which closes the point's gap), everything before the mantissa cleared, and the digit
//! string summed in pairs, fours and eights (`pmaddubsw`, `pmaddwd`); at most 19 significant
//! digits means the string's value is in its last 24 bytes. The value is then rounded from the 128-bit product with the power
//! of ten ([`super::decimal::to_f64`], correct for every mantissa, so no branch on its size),
//! as [`super::number`] rounds it.

use std::arch::x86_64::{
    __m256i, _mm256_and_si256, _mm256_blendv_epi8, _mm256_castsi256_si128, _mm256_cmpeq_epi8,
    _mm256_extracti128_si256, _mm256_loadu_si256, _mm256_madd_epi16, _mm256_maddubs_epi16,
    _mm256_min_epu8, _mm256_movemask_epi8, _mm256_packus_epi32, _mm256_set1_epi16,
    _mm256_set1_epi32, _mm256_set1_epi8, _mm256_setzero_si256, _mm256_sub_epi8, _mm_cvtsi128_si64,
    _mm_extract_epi32,
};

use super::number::parse_number;

/// Bytes a line may start at, at the least, for the 32-byte loads that end inside it.
const BEFORE: usize = 32;

/// What [`run`] read.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub(super) struct Run {
    /// Where the first line it did not take starts (or the end it stopped short of).
    pub pos: usize,
    /// Lines taken (each gave one value).
    pub lines: usize,
    /// Of those, the ones that ended in `\r\n` (the others ended in `\n`).
    pub crlf: usize,
}

/// Whether this CPU runs [`run`].
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2")
        && is_x86_feature_detected!("bmi1")
        && is_x86_feature_detected!("bmi2")
        && is_x86_feature_detected!("lzcnt")
}

/// The bit mask of the bytes of `a` (low 32 bits) and `b` (high 32) that equal `c`.
#[inline(always)]
unsafe fn eq64(a: __m256i, b: __m256i, c: u8) -> u64 {
    let k = _mm256_set1_epi8(c as i8);
    u64::from(_mm256_movemask_epi8(_mm256_cmpeq_epi8(a, k)) as u32)
        | u64::from(_mm256_movemask_epi8(_mm256_cmpeq_epi8(b, k)) as u32) << 32
}

/// The bit mask of the ASCII digits among the bytes of `a` and `b`.
#[inline(always)]
unsafe fn digits64(a: __m256i, b: __m256i) -> u64 {
    let zero = _mm256_set1_epi8(b'0' as i8);
    let nine = _mm256_set1_epi8(9);
    let one = |v: __m256i| {
        let d = _mm256_sub_epi8(v, zero);
        _mm256_movemask_epi8(_mm256_cmpeq_epi8(_mm256_min_epu8(d, nine), d)) as u32
    };
    u64::from(one(a)) | u64::from(one(b)) << 32
}

/// The classes of 64 bytes, one bit a byte (bit `k` for byte `k`), shifted together.
#[derive(Clone, Copy)]
struct Classes {
    nl: u64,
    cr: u64,
    digit: u64,
    point: u64,
    minus: u64,
    sign: u64,
    exp: u64,
}

impl Classes {
    #[inline(always)]
    fn shr(self, s: u32) -> Classes {
        Classes {
            nl: self.nl >> s,
            cr: self.cr >> s,
            digit: self.digit >> s,
            point: self.point >> s,
            minus: self.minus >> s,
            sign: self.sign >> s,
            exp: self.exp >> s,
        }
    }
}

/// Parses one-number lines of `t` from `pos` on, pushing each value times `scale` to `out`,
/// until a line it does not take (see the module's description), a line that does not end
/// within the 64 bytes at its start, or the last 64 bytes of `t`. Lines that start in the
/// first [`BEFORE`] bytes of `t` are left to the caller.
///
/// # Safety
/// The CPU must have AVX2, BMI1, BMI2 and LZCNT ([`available`]).
#[target_feature(enable = "avx2,bmi1,bmi2,lzcnt")]
pub(super) unsafe fn run(t: &[u8], mut pos: usize, scale: f64, out: &mut Vec<f64>) -> Run {
    let n = t.len();
    let mut run = Run {
        pos,
        ..Run::default()
    };
    if pos < BEFORE {
        return run;
    }
    // Every line taken holds a byte and its `\n`: room for all of them, written through a
    // pointer (one length update at the end, not one a value). The room is four times the
    // text's size (1 MiB for a 256 KiB block, the buffer reused block after block); only the
    // part written is touched (room reserved a stretch of text at a time instead cost 2 % more
    // instructions a line).
    out.reserve((n - pos) / 2);
    let filled = out.len();
    // SAFETY: `filled <= capacity`.
    let mut dst = unsafe { out.as_mut_ptr().add(filled) };
    while pos + 64 <= n {
        // SAFETY: `pos + 64 <= n`: both 32-byte loads are inside `t`; they need no alignment.
        let (a, b) = unsafe {
            let p = t.as_ptr().add(pos);
            (
                _mm256_loadu_si256(p.cast()),
                _mm256_loadu_si256(p.add(32).cast()),
            )
        };
        let minus = eq64(a, b, b'-');
        let nl = eq64(a, b, b'\n');
        let digit = digits64(a, b);
        let point = eq64(a, b, b'.');
        // The first two lines of the 64 bytes: one branch a pair rather than one a line.
        let end1 = nl.trailing_zeros();
        let end2 = (nl & nl.wrapping_sub(1)).trailing_zeros();
        if end2 == 64 {
            break;
        }
        // Carriage returns, plus signs and exponent letters are looked for only when the
        // two lines hold a byte that is none of the four classes above. Each branch reads
        // the lines with its own inlined copy of `two_lines`, so that plain decimals are
        // read by code compiled without carriage returns and exponents (their classes are
        // constant zeros there): 15 % less time a line than one copy for both.
        let other = !(nl | digit | point | minus) & ((1u64 << end2) - 1);
        let step = if other == 0 {
            let c = Classes {
                nl,
                cr: 0,
                digit,
                point,
                minus,
                sign: minus,
                exp: 0,
            };
            two_lines(t, pos, end1, end2, c, scale, &mut dst)
        } else {
            let c = Classes {
                nl,
                cr: eq64(a, b, b'\r'),
                digit,
                point,
                minus,
                sign: minus | eq64(a, b, b'+'),
                exp: eq64(a, b, b'e') | eq64(a, b, b'E'),
            };
            two_lines(t, pos, end1, end2, c, scale, &mut dst)
        };
        run.crlf += step.crlf;
        pos = step.pos;
        if step.lines < 2 {
            break;
        }
    }
    run.pos = pos;
    // SAFETY: `dst` moved one value past `out.as_mut_ptr() + filled` for each line taken,
    // each written, within the room reserved.
    unsafe {
        run.lines = usize::try_from(dst.offset_from(out.as_ptr().add(filled))).unwrap_or(0);
        out.set_len(filled + run.lines);
    }
    run
}

/// The two lines at `t[pos..]` whose `\n` are at `end1` and `end2` (`c` their classes),
/// their values times `scale` written at `dst` (which moves past them): how many were taken
/// (0, 1 or 2), of those how many ended in `\r\n`, and where the line after the last one
/// taken starts.
#[inline(always)]
unsafe fn two_lines(
    t: &[u8],
    pos: usize,
    end1: u32,
    end2: u32,
    c: Classes,
    scale: f64,
    dst: &mut *mut f64,
) -> Run {
    // Unrolled: a loop over the two lines is 30 % slower.
    let mut r = Run {
        pos,
        ..Run::default()
    };
    let Some((v, crlf)) = (unsafe { line(t, pos, end1, c) }) else {
        return r;
    };
    // SAFETY: room for every line taken was reserved by `run`.
    unsafe {
        dst.write(v * scale);
        *dst = dst.add(1);
    }
    let s = end1 + 1;
    r = Run {
        pos: pos + s as usize,
        lines: 1,
        crlf: usize::from(crlf),
    };
    let Some((v, crlf)) = (unsafe { line(t, r.pos, end2 - s, c.shr(s)) }) else {
        return r;
    };
    // SAFETY: as for the first line.
    unsafe {
        dst.write(v * scale);
        *dst = dst.add(1);
    }
    Run {
        pos: pos + end2 as usize + 1,
        lines: 2,
        crlf: r.crlf + usize::from(crlf),
    }
}

/// The value of the line at `t[start..]` whose `\n` is at `start + len`, `c` its classes
/// from `start` on, and whether it ended in `\r\n`; `None` when the line is not taken.
#[inline(always)]
unsafe fn line(t: &[u8], start: usize, len: u32, c: Classes) -> Option<(f64, bool)> {
    if len == 0 {
        return None;
    }
    let crlf = (c.cr >> (len - 1)) & 1 == 1;
    let body = len - u32::from(crlf);
    let all = (1u64 << body) - 1;
    let signed = (c.sign & 1) as u32;
    let neg = c.minus & 1 == 1;
    let exp_at = c.exp & all;
    if exp_at & exp_at.wrapping_sub(1) != 0 {
        return None;
    }
    // The mantissa is bytes `signed..pe`: digits and at most one point.
    let pe = if exp_at == 0 {
        body
    } else {
        exp_at.trailing_zeros()
    };
    let mant = ((1u64 << pe) - 1) & !u64::from(signed);
    let point = c.point & mant;
    let digits = c.digit & mant;
    if point & point.wrapping_sub(1) != 0 || digits | point != mant || digits == 0 {
        return None;
    }
    if pe - signed > 32 {
        return None;
    }
    let mut e10: i64 = 0;
    if exp_at != 0 {
        let exp_signed = (c.sign >> (pe + 1)) & 1;
        let from = pe + 1 + exp_signed as u32;
        if from >= body || body - from > 4 {
            return None;
        }
        let exp_digits = all & !((1u64 << from) - 1);
        if c.digit & exp_digits != exp_digits {
            return None;
        }
        e10 = exp_value(t, start + from as usize, start + body as usize);
        if (c.minus >> (pe + 1)) & exp_signed == 1 {
            e10 = -e10;
        }
    }
    let p = if point == 0 {
        pe
    } else {
        point.trailing_zeros()
    };
    let frac = if point == 0 { 0 } else { pe - p - 1 };
    e10 -= i64::from(frac);
    // Window index (in the 32 bytes ending at the mantissa's end) of the point (-1 when
    // none) and of the first byte to keep after the gap is closed.
    let point_at = if point == 0 { -1 } else { 32 - (pe - p) as i32 };
    let keep_from = 32 - pe as i32 + signed as i32 + i32::from(point != 0);
    let m = mantissa(t, start + pe as usize, point_at, keep_from)?;
    let v = if m == 0 {
        if neg {
            -0.0
        } else {
            0.0
        }
    } else if let Some(v) = super::decimal::to_f64(neg, m, e10) {
        v
    } else {
        parse_number(&t[start..start + body as usize]).ok()?
    };
    Some((v, crlf))
}

/// The value of the exponent digits `t[from..end]` (one to four).
#[inline(always)]
fn exp_value(t: &[u8], from: usize, end: usize) -> i64 {
    t[from..end]
        .iter()
        .fold(0, |e, &d| e * 10 + i64::from(d - b'0'))
}

/// 32 zero bytes, then 32 bytes of ones: the 32 bytes from `32 - k` on are the mask of the
/// window indices `k` and up.
static RAMP: [u8; 64] = {
    let mut r = [0u8; 64];
    let mut i = 32;
    while i < 64 {
        r[i] = 0xff;
        i += 1;
    }
    r
};

/// The mask of the window indices `k..32`.
///
/// # Safety
/// `k <= 32`.
#[inline(always)]
unsafe fn window_mask(k: usize) -> __m256i {
    // SAFETY: `32 - k` is in 0..=32, so the 32 bytes lie in RAMP.
    unsafe { _mm256_loadu_si256(RAMP.as_ptr().add(32 - k).cast()) }
}

/// The mantissa digits ending before `t[end]` as an integer, the point (at window index
/// `point_at`, -1 for none) left out and the bytes before window index `keep_from` cleared;
/// `None` when a significant digit is more than 19 places from the end (the integer would
/// not be exact).
#[inline(always)]
unsafe fn mantissa(t: &[u8], end: usize, point_at: i32, keep_from: i32) -> Option<u64> {
    // `up` is the window one byte earlier: the digits before the point, moved up one byte to
    // close its gap. Its byte 0 (the byte before the window) is never kept: with a point,
    // at most 31 digits fit the 32 bytes, so `keep_from >= 1`.
    // SAFETY: the line starts at or after `BEFORE = 32` and its mantissa has a digit, so
    // `end >= 33`: both loads are inside `t`.
    let (v, up) = unsafe {
        (
            _mm256_loadu_si256(t.as_ptr().add(end - 32).cast()),
            _mm256_loadu_si256(t.as_ptr().add(end - 33).cast()),
        )
    };
    // The bytes after the point (`point_at` is in -1..32) and the bytes to keep
    // (`keep_from` in 0..32), from a table: no broadcast and compare.
    // SAFETY: both indices are in 0..=32.
    let (after_point, keep) = unsafe {
        (
            window_mask((point_at + 1) as usize),
            window_mask(keep_from as usize),
        )
    };
    let d = _mm256_blendv_epi8(up, v, after_point);
    let d = _mm256_and_si256(_mm256_sub_epi8(d, _mm256_set1_epi8(b'0' as i8)), keep);
    let zeros = _mm256_movemask_epi8(_mm256_cmpeq_epi8(d, _mm256_setzero_si256())) as u32;
    if zeros & 0x1fff != 0x1fff {
        return None;
    }
    // Pairs (10·a + b), fours, eights; in each 16-byte lane the eights are 32-bit words 0, 1.
    let pairs = _mm256_maddubs_epi16(d, _mm256_set1_epi16(0x010a));
    let fours = _mm256_madd_epi16(pairs, _mm256_set1_epi32(0x0001_0064));
    let fours = _mm256_packus_epi32(fours, fours);
    let eights = _mm256_madd_epi16(fours, _mm256_set1_epi32(0x0001_2710));
    let g1 = u64::from(_mm_extract_epi32(_mm256_castsi256_si128(eights), 1) as u32);
    let high = _mm_cvtsi128_si64(_mm256_extracti128_si256(eights, 1)) as u64;
    Some(g1 * 10_000_000_000_000_000 + (high & 0xffff_ffff) * 100_000_000 + (high >> 32))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Text of `lines` with `\n` ends, padded so that the first line starts past [`BEFORE`]
    /// and the last is followed by 64 blank lines.
    fn padded(lines: &[&str]) -> (Vec<u8>, usize) {
        let mut t = vec![b'\n'; BEFORE];
        for l in lines {
            t.extend_from_slice(l.as_bytes());
            t.push(b'\n');
        }
        t.extend_from_slice(&[b'\n'; 64]);
        (t, BEFORE)
    }

    #[test]
    fn taken_lines_give_the_bits_of_parse_number() {
        if !available() {
            eprintln!("note: no AVX2 on this CPU; the one-number line reader is not used");
            return;
        }
        let lines = [
            "0.0033156174779407103",
            "-0.008212197640776837",
            "3.315617477940710300e-03",
            "-9.999999999999999999E+10",
            "+01010",
            "-16384",
            "0",
            "-0",
            "-0.0",
            ".5",
            "5.",
            "-.25",
            "1e22",
            "1e23",
            "7e-3",
            "1E5",
            "2.2250738585072011e-308",
            "1e100",
            "-9.999999999999999e99",
            "4.9e-324",
            "1e-400",
            "9007199254740993",
            "1844674407370955161e-5",
            "9999999999999999999",
            "0.000000000000000000000000012345",
            "123456789012345678.9",
        ];
        let (t, at) = padded(&lines);
        let mut out = Vec::new();
        // SAFETY: `available()` above.
        let r = unsafe { run(&t, at, 1.0, &mut out) };
        assert_eq!(r.lines, lines.len(), "every line is taken: {r:?}");
        for (l, v) in lines.iter().zip(&out) {
            let want = parse_number(l.as_bytes()).unwrap();
            assert_eq!(v.to_bits(), want.to_bits(), "{l}");
        }
    }

    #[test]
    fn other_lines_are_left_to_the_caller() {
        if !available() {
            eprintln!("note: no AVX2 on this CPU; the one-number line reader is not used");
            return;
        }
        for odd in [
            "",
            " 1.5",
            "1.5 ",
            "1.5,",
            "1..5",
            "1.5.",
            "--1",
            "1-",
            "-",
            ".",
            "e5",
            "1e",
            "1e+",
            "1e5e5",
            "1e12345",
            "1e400",
            "12345678901234567890",
            "0.12345678901234567890",
            "nan",
            "inf",
            "1\r5",
            "1.5\r\r",
            "0x10",
            "1_000",
        ] {
            let (t, at) = padded(&["1.25", odd, "2.5"]);
            let mut out = Vec::new();
            // SAFETY: `available()` above.
            let r = unsafe { run(&t, at, 1.0, &mut out) };
            assert_eq!(r.lines, 1, "{odd:?}: {r:?}");
            assert_eq!(r.pos, at + 5, "{odd:?}");
            assert_eq!(out, [1.25]);
        }
    }

    #[test]
    fn crlf_lines_are_counted_and_scale_applies() {
        if !available() {
            eprintln!("note: no AVX2 on this CPU; the one-number line reader is not used");
            return;
        }
        let (t, at) = padded(&["1.5\r", "-2", "3e1\r", "4"]);
        let mut out = Vec::new();
        // SAFETY: `available()` above.
        let r = unsafe { run(&t, at, 2.0, &mut out) };
        assert_eq!((r.lines, r.crlf), (4, 2));
        assert_eq!(out, [3.0, -4.0, 60.0, 8.0]);
    }
}
