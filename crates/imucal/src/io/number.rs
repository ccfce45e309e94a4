//! Fast decimal number parsing for log fields.
//!
//! Raw IMU logs hold short integers (`-16384`), short decimals (`0.9347`, `2.9840000e-02`)
//! and, from numpy or a `printf("%.17g")`, full-precision decimals of 17 significant digits
//! (`0.0033156174779407103`). [`parse_number`] scans a token once into its significant digits
//! as an integer `m` and a decimal exponent `e` (value `m · 10^e`), then rounds it correctly:
//! with Clinger's fast path when `m ≤ 2^53` and `|e| ≤ 22` (both exact in `f64`, so one IEEE
//! multiplication or division is correctly rounded), else with the Eisel-Lemire method of
//! `decimal` for up to 19 digits and `-128 ≤ e ≤ 80`. Everything else (more digits, larger
//! exponents, the rare rounding too close to decide there) falls back to `str::parse::<f64>`,
//! which is also correctly rounded; all paths agree bit for bit.

/// Why a field is not a usable number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NumError {
    /// Not a decimal number at all.
    NotNumber,
    /// A `NaN` or `inf` token.
    NonFinite,
    /// A number beyond ±[`MAX_MAGNITUDE`] (e.g. `1e999`, `1.7e308`).
    OutOfRange,
}

impl NumError {
    /// A short human description.
    pub fn describe(self) -> &'static str {
        match self {
            NumError::NotNumber => "not a number",
            NumError::NonFinite => "NaN or infinite value",
            NumError::OutOfRange => {
                "number out of range (beyond ±1e100, which no sensor or clock reads; its square \
                 would overflow the sums that statistics and fits take)"
            }
        }
    }
}

/// The largest magnitude a field may have: 1e100. No sensor, counter or clock prints more
/// (nanoseconds since 1970 are 1.7e18), and with it every square, product and sum that
/// imucal takes of up to 10^9 values stays finite (1e200 · 1e9), so no statistic, norm or fit
/// turns a value the reader accepted into `inf` or `NaN`. Clinger's exact path cannot exceed
/// it (`2^53 · 10^22 < 1e38`), nor can Eisel-Lemire's (the `decimal` table takes
/// exponents up to 80 only); the standard parser's results are checked.
pub const MAX_MAGNITUDE: f64 = 1e100;

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A plain decimal (sign, digits, point, exponent: ASCII only): `±m · 10^e10`, where `m`
/// holds the significant digits exactly when there are at most 19 of them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Decimal {
    neg: bool,
    m: u64,
    e10: i64,
    /// More than 19 significant digits: `m` is not exact.
    long: bool,
}

const LOW_NIBBLES: u64 = 0x0f0f_0f0f_0f0f_0f0f;

/// Accumulates the decimal digits from `b[i]` on into `m` (wrapping: the caller counts them),
/// eight at a time while eight bytes are left; returns where they end.
///
/// A byte is a digit when its high nibble is 3 and its low nibble at most 9 (`lo + 6` does
/// not reach bit 4); the value of the `d` leading digits is the SWAR conversion of
/// [`digit_value`].
#[inline]
fn digits(b: &[u8], mut i: usize, m: &mut u64) -> usize {
    const POW: [u64; 9] = [
        1,
        10,
        100,
        1_000,
        10_000,
        100_000,
        1_000_000,
        10_000_000,
        100_000_000,
    ];
    while let Some(w) = b.get(i..i + 8) {
        let w = u64::from_le_bytes(w.try_into().unwrap_or([0; 8]));
        let lo = w & LOW_NIBBLES;
        let hi = (w & !LOW_NIBBLES) ^ 0x3030_3030_3030_3030;
        let bad = (hi | hi >> 1 | hi >> 2 | hi >> 3 | (lo + 0x0606_0606_0606_0606))
            & 0x1010_1010_1010_1010;
        let d = (bad.trailing_zeros() / 8) as usize;
        if d == 0 {
            return i;
        }
        *m = m.wrapping_mul(POW[d]).wrapping_add(digit_value(lo, d));
        i += d;
        if d < 8 {
            return i;
        }
    }
    while let Some(d) = b.get(i).map(|c| c.wrapping_sub(b'0')).filter(|d| *d <= 9) {
        *m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// The value of the `d` (1 to 8) decimal digits whose values are the low nibbles of the
/// first `d` bytes of `lo` (little-endian, most significant digit first; the nibbles of the
/// other bytes are shifted out).
#[inline]
pub(super) fn digit_value(lo: u64, d: usize) -> u64 {
    let v = lo << (8 * (8 - d));
    let v = (v.wrapping_mul(10 * 256 + 1) >> 8) & 0x00ff_00ff_00ff_00ff;
    let v = (v.wrapping_mul(100 * 65536 + 1) >> 16) & 0x0000_ffff_0000_ffff;
    v.wrapping_mul(10000 * (1 << 32) + 1) >> 32
}

/// The plain decimal at the start of `b` and where it ends (the first byte that cannot
/// continue it); `None` when none starts there: no digit before the exponent, or an `e` with
/// no digit after it. An exponent is read to at most six digits (a seventh stops the scan,
/// so that token is not whole).
#[inline]
pub(super) fn scan(b: &[u8]) -> Option<(Decimal, usize)> {
    let n = b.len();
    let mut i = 0;
    let neg = match *b.first()? {
        b'-' => {
            i = 1;
            true
        }
        b'+' => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut m: u64 = 0;
    // Significant digits: those from the first non-zero one on (leading zeros are skipped).
    let mut sig: usize = 0;
    let int_start = i;
    while i < n && b[i] == b'0' {
        i += 1;
    }
    let end = digits(b, i, &mut m);
    sig += end - i;
    i = end;
    let int_digits = i - int_start;
    let mut frac_digits = 0usize;
    if i < n && b[i] == b'.' {
        i += 1;
        let frac_start = i;
        if m == 0 {
            while i < n && b[i] == b'0' {
                i += 1;
            }
        }
        let end = digits(b, i, &mut m);
        sig += end - i;
        i = end;
        frac_digits = i - frac_start;
    }
    if int_digits + frac_digits == 0 {
        return None;
    }
    let mut e: i64 = 0;
    if i < n && (b[i] | 0x20) == b'e' {
        i += 1;
        let eneg = match b.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let exp_start = i;
        while i < n && b[i].is_ascii_digit() && i - exp_start < 6 {
            e = e * 10 + i64::from(b[i] - b'0');
            i += 1;
        }
        if i == exp_start {
            return None;
        }
        if eneg {
            e = -e;
        }
    }
    let d = Decimal {
        neg,
        m,
        e10: e - frac_digits as i64,
        long: sig > 19,
    };
    Some((d, i))
}

impl Decimal {
    /// The correctly rounded value, when the fast paths decide it: zero; Clinger's exact
    /// path (`m ≤ 2^53` and `10^|e10|` exact: one IEEE multiplication or division); else the
    /// Eisel-Lemire method of [`super::decimal`] for up to 19 digits. `None` leaves the token
    /// to the standard library's parser (more digits, an exponent outside the table, or a
    /// rounding too close to call there).
    #[inline(always)]
    pub(super) fn value(self) -> Option<f64> {
        if self.long {
            return None;
        }
        if self.m == 0 {
            return Some(if self.neg { -0.0 } else { 0.0 });
        }
        clinger(self.neg, self.m, self.e10)
            .or_else(|| super::decimal::to_f64(self.neg, self.m, self.e10))
    }
}

/// `±m · 10^e10` by Clinger's exact path: when `m ≤ 2^53` and `|e10| ≤ 22` both are exact in
/// `f64`, so one IEEE multiplication or division rounds correctly; `None` otherwise.
#[inline(always)]
fn clinger(neg: bool, m: u64, e10: i64) -> Option<f64> {
    if m > 1 << 53 {
        return None;
    }
    let sign = if neg { -1.0 } else { 1.0 };
    let mf = m as f64;
    match e10 {
        0 => Some(sign * mf),
        1..=22 => Some(sign * (mf * POW10[e10 as usize])),
        -22..=-1 => Some(sign * (mf / POW10[(-e10) as usize])),
        _ => None,
    }
}

impl Decimal {
    /// The finite value of the token `text` this was scanned from: [`Decimal::value`], or
    /// else the standard library's; `None` when it is out of range.
    #[inline]
    pub(super) fn finite(self, text: &[u8]) -> Option<f64> {
        self.value().or_else(|| plain(text).ok())
    }
}

/// The number a line of `t` from `i` on consists of, as [`parse_number`] reads that line's
/// text, and where the line's text ends (at `\n`, `\r` or the end of `t`); `None` when
/// anything but a plain decimal precedes the line end, or the number is not finite. One scan
/// finds both, so a one-value line is read once; the commonest such line (see
/// [`line_sse2`]) is read without a branch per digit.
#[inline]
pub(super) fn number_line(t: &[u8], i: usize) -> Option<(f64, usize)> {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of every x86_64 CPU (the target's baseline).
    if let Some(found) = unsafe { line_sse2(t, i) } {
        return Some(found);
    }
    let (d, len) = scan(&t[i..])?;
    let end = i + len;
    if end < t.len() && t[end] != b'\n' && t[end] != b'\r' {
        return None;
    }
    Some((d.finite(&t[i..end])?, end))
}

/// `10^k` for `k` up to 19, the largest power below `2^64`.
#[cfg(target_arch = "x86_64")]
const POW10_U64: [u64; 20] = {
    let mut p = [1u64; 20];
    let mut k = 1;
    while k < 20 {
        p[k] = p[k - 1] * 10;
        k += 1;
    }
    p
};

/// The value of the decimal digits among the eight bytes of `t` that end at `end`, counting
/// only those from `from` on (`from` and `end` relative to `t`'s index `base`; earlier bytes,
/// the line before among them, count as zero). The bytes from `from` to `end` must be digits.
#[cfg(target_arch = "x86_64")]
#[inline]
fn digits_before(t: &[u8], base: usize, from: isize, end: isize) -> u64 {
    let start = base as isize + end - 8;
    let w = t
        .get(start as usize..start as usize + 8)
        .map_or(0, |b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])));
    // Bytes below `from` (the lowest ones, little-endian) are masked out.
    let skip = (from - (end - 8)).clamp(0, 8) as u32;
    let keep = u64::MAX.checked_shl(8 * skip).unwrap_or(0);
    digit_value(w & LOW_NIBBLES & keep, 8)
}

/// The vector reader of a one-value line: an optional `-`, at most eight digits, an optional
/// `.` and digits, at most 19 significant digits in all, the line end within the 32 bytes at
/// `t[i..]` and at least 24 bytes before `i` (the line before). The bytes are classified 16
/// at a time (digits, zeros, points, signs, line ends: one bit per byte each), which gives the
/// shape; the integer part and the last 24 bytes of the fraction are then read eight bytes at
/// a time, right-aligned, with the bytes outside the part masked out, so no loop depends on
/// the digit count. `None` for any other line (which [`scan`] then reads).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
pub(super) fn line_sse2(t: &[u8], i: usize) -> Option<(f64, usize)> {
    use std::arch::x86_64::{
        _mm_cmpeq_epi8, _mm_loadu_si128, _mm_min_epu8, _mm_movemask_epi8, _mm_or_si128,
        _mm_set1_epi8, _mm_sub_epi8,
    };
    if i < 24 {
        return None;
    }
    let w = t.get(i..i + 32)?;
    let mut masks = [0u32; 5];
    for half in 0..2 {
        let bytes = &w[16 * half..16 * half + 16];
        // SAFETY: `bytes` holds 16 bytes; the load has no alignment requirement.
        let h = unsafe { _mm_loadu_si128(bytes.as_ptr().cast()) };
        let is = |c: u8| _mm_cmpeq_epi8(h, _mm_set1_epi8(c as i8));
        let d = _mm_sub_epi8(h, _mm_set1_epi8(b'0' as i8));
        let tests = [
            _mm_cmpeq_epi8(_mm_min_epu8(d, _mm_set1_epi8(9)), d),
            is(b'0'),
            is(b'.'),
            is(b'-'),
            _mm_or_si128(is(b'\n'), is(b'\r')),
        ];
        for (m, v) in masks.iter_mut().zip(tests) {
            *m |= u32::from(_mm_movemask_epi8(v) as u16) << (16 * half);
        }
    }
    let [digits, zeros, points, minus, ends] = masks;
    if ends == 0 {
        return None;
    }
    let len = ends.trailing_zeros();
    let inside = (1u32 << len) - 1;
    let neg = minus & 1;
    let body = inside & !neg;
    let points = points & body;
    let digits = digits & body;
    if digits | points != body || points & points.wrapping_sub(1) != 0 || digits == 0 {
        return None;
    }
    let point = if points == 0 {
        len
    } else {
        points.trailing_zeros()
    };
    if point - neg > 8 {
        return None;
    }
    let significant = digits & !zeros;
    if significant == 0 {
        return Some((if neg == 1 { -0.0 } else { 0.0 }, i + len as usize));
    }
    let first = significant.trailing_zeros();
    let sig = len - first - u32::from(points >> first != 0);
    if sig > 19 {
        return None;
    }
    let frac = len - (point + 1).min(len);
    let (len, point) = (len as isize, point as isize);
    let int = digits_before(t, i, neg as isize, point);
    let f = point + 1;
    let fraction = digits_before(t, i, f, len)
        + digits_before(t, i, f, len - 8) * 100_000_000
        + digits_before(t, i, f, len - 16) * 10_000_000_000_000_000;
    let m = int
        .wrapping_mul(POW10_U64[frac.min(19) as usize])
        .wrapping_add(fraction);
    let d = Decimal {
        neg: neg == 1,
        m,
        e10: -i64::from(frac),
        long: false,
    };
    let end = i + len as usize;
    Some((d.finite(&t[i..end])?, end))
}

/// Parses one field (already trimmed) as a finite `f64`.
///
/// Accepts an optional sign, digits with an optional decimal point and an optional exponent
/// (`+01010`, `-0.5`, `.25`, `2.984e-02`). Rejects `NaN`/`inf` ([`NumError::NonFinite`]) and
/// numbers beyond ±[`MAX_MAGNITUDE`] ([`NumError::OutOfRange`]).
#[inline]
pub fn parse_number(b: &[u8]) -> Result<f64, NumError> {
    match scan(b) {
        Some((d, end)) if end == b.len() => d.value().map_or_else(|| plain(b), Ok),
        _ => slow(b),
    }
}

/// Whether a parsed value is one the reader accepts: within ±[`MAX_MAGNITUDE`] (so finite).
#[inline(always)]
fn in_range(v: f64) -> bool {
    v.abs() <= MAX_MAGNITUDE
}

/// A plain decimal through the standard library's correctly rounded parser, without the
/// checks [`slow`] needs for other tokens.
fn plain(b: &[u8]) -> Result<f64, NumError> {
    // SAFETY: [`scan`] read every byte as part of a plain decimal: ASCII digits, signs,
    // `.`, `e` or `E`, so the bytes are valid UTF-8.
    let s = unsafe { std::str::from_utf8_unchecked(b) };
    match s.parse::<f64>() {
        Ok(v) if in_range(v) => Ok(v),
        Ok(_) => Err(NumError::OutOfRange),
        Err(_) => Err(NumError::NotNumber),
    }
}

#[cold]
fn slow(b: &[u8]) -> Result<f64, NumError> {
    let s = std::str::from_utf8(b).map_err(|_| NumError::NotNumber)?;
    // `str::parse` also accepts `inf`, `infinity` and `nan` in any case; sort those out.
    if !s.bytes().any(|c| c.is_ascii_digit()) {
        return match s.parse::<f64>() {
            Ok(_) => Err(NumError::NonFinite),
            Err(_) => Err(NumError::NotNumber),
        };
    }
    match s.parse::<f64>() {
        Ok(v) if in_range(v) => Ok(v),
        Ok(_) => Err(NumError::OutOfRange),
        Err(_) => Err(NumError::NotNumber),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Lcg;

    fn std_parse(s: &str) -> f64 {
        s.parse().unwrap()
    }

    #[test]
    fn agrees_with_std_bit_for_bit() {
        // The fast path must give exactly what the standard library's correctly rounded
        // parser gives, on the shapes found in real logs and on awkward ones.
        let cases = [
            "0",
            "-0",
            "+01010",
            "-00061",
            "16384",
            "-32768",
            "0.9347",
            "-2.2060",
            "1.5444",
            "2.9840000e-02",
            "3.3108000e+04",
            "5.1171800e+02",
            "0.1",
            "0.3",
            "123456789.123456789",
            "9007199254740993",
            "1e22",
            "1e23",
            "1.7976931348623157e308",
            "4.9e-324",
            ".5",
            "5.",
            "-0.000001",
            "41915.578125",
            "99999999999999999999",
            "1E5",
            "7e-3",
            // numpy's `%.17g`: 17 significant digits, beyond Clinger's path.
            "0.0033156174779407103",
            "-0.008212197640776837",
            "0.0090768261654700557",
            "-0.0073052407530021469",
            "3.3156174779407103e-05",
            "-1.2345678901234567e+20",
            "1.2345678901234567e-100",
            "9223372036854775807",
            "9999999999999999999",
            "18446744073709551615e-5",
            "9007199254740993",
            "9007199254740995e3",
            "1e-128",
            "9999999999999999999e-128",
            "1e128",
            "9999999999999999999e128",
            "1e-129",
            "1e129",
            "2.2250738585072011e-308",
            "2.2250738585072014e-308",
            "2.4703282292062327e-324",
            "2.4703282292062328e-324",
            "1.7976931348623158e308",
            "1e-400",
        ];
        for c in cases {
            let want = std_parse(c);
            match parse_number(c.as_bytes()) {
                Ok(got) => assert_eq!(got.to_bits(), want.to_bits(), "{c}"),
                Err(e) => {
                    assert!(want.abs() > MAX_MAGNITUDE, "{c}: {e:?}");
                    assert_eq!(e, NumError::OutOfRange, "{c}");
                }
            }
        }
    }

    #[test]
    fn random_decimals_agree_with_std() {
        // A deterministic LCG walks through many digit strings; each must round-trip exactly
        // like `str::parse`.
        let mut g = Lcg(0x2545_f491_4f6c_dd1d);
        for _ in 0..20_000 {
            let x = g.next_u64();
            let int = (x >> 33) % 1_000_000;
            let frac = (x >> 13) % 100_000;
            let exp = ((x >> 5) % 40) as i32 - 20;
            for s in [
                format!("{int}"),
                format!("-{int}.{frac:05}"),
                format!("{int}.{frac}e{exp}"),
            ] {
                let got = parse_number(s.as_bytes()).unwrap();
                assert_eq!(got.to_bits(), std_parse(&s).to_bits(), "{s}");
            }
        }
    }

    /// What these tests draw from the shared generator: 64 bits, its high half first.
    trait Draws {
        fn next(&mut self) -> u64;
        fn below(&mut self, n: u64) -> u64;
        fn digits(&mut self, k: u32) -> u64;
        fn any_digits(&mut self) -> u64;
    }

    impl Draws for Lcg {
        fn next(&mut self) -> u64 {
            self.next_u64().rotate_left(32)
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
        /// A uniform integer of `k` decimal digits (1 to 19).
        fn digits(&mut self, k: u32) -> u64 {
            let lo = 10u64.pow(k - 1);
            lo + self.below(9 * lo)
        }
        /// A uniform integer of 1 to 19 digits, the count uniform.
        fn any_digits(&mut self) -> u64 {
            let k = 1 + self.below(19) as u32;
            self.digits(k)
        }
    }

    /// `parse_number(s)` is `str::parse`'s value bit for bit, or `OutOfRange` where that is
    /// beyond [`MAX_MAGNITUDE`]. Returns whether the Eisel-Lemire path decided it (neither Clinger's path
    /// nor the standard parser).
    fn check(s: &str) -> bool {
        let want = std_parse(s);
        match parse_number(s.as_bytes()) {
            Ok(v) => assert_eq!(v.to_bits(), want.to_bits(), "{s}"),
            Err(e) => {
                assert!(want.abs() > MAX_MAGNITUDE, "{s}: {e:?}");
                assert_eq!(e, NumError::OutOfRange, "{s}");
            }
        }
        let (d, _) = scan(s.as_bytes()).unwrap();
        let clinger = d.m <= 1 << 53 && d.e10.abs() <= 22;
        !d.long
            && d.m != 0
            && !clinger
            && super::super::decimal::to_f64(d.neg, d.m, d.e10).is_some()
    }

    /// `m` with its decimal point at a random place (or none) and the exponent that keeps the
    /// value `m · 10^q`, a random sign, sometimes leading zeros and an upper-case `E`.
    fn spell(g: &mut Lcg, m: u64, q: i64) -> String {
        let digits = m.to_string();
        let sign = ["", "-", "+"][g.below(3) as usize];
        let zeros = if g.below(8) == 0 { "00" } else { "" };
        let e = if g.below(4) == 0 { "E" } else { "e" };
        let point = g.below(digits.len() as u64 + 2) as usize;
        if point > digits.len() {
            return format!("{sign}{zeros}{digits}{e}{q}");
        }
        let (a, b) = digits.split_at(point);
        let q = q + b.len() as i64;
        let a = if a.is_empty() { "0" } else { a };
        if q == 0 && g.below(2) == 0 {
            format!("{sign}{zeros}{a}.{b}")
        } else {
            format!("{sign}{zeros}{a}.{b}{e}{q:+}")
        }
    }

    #[test]
    fn millions_of_random_decimals_agree_with_std_bit_for_bit() {
        let mut g = Lcg(0x9e37_79b9_7f4a_7c15);
        let (mut cases, mut lemire) = (0u64, 0u64);
        let mut count = |s: &str| {
            cases += 1;
            lemire += u64::from(check(s));
        };
        // 1 to 19 random digits times every exponent of the table and beyond its ends.
        for _ in 0..600_000 {
            let m = g.any_digits();
            let q = g.below(2 * 140 + 1) as i64 - 140;
            count(&spell(&mut g, m, q));
        }
        // Random doubles over the whole range (subnormals too), printed as numpy prints
        // them (17 significant digits) and as the shortest round trip.
        for _ in 0..400_000 {
            let v = f64::from_bits(g.next() & !(0x7ff << 52) | (g.below(0x7ff) << 52));
            count(&format!("{v:.16e}"));
            count(&format!("{v:e}"));
            count(&format!("{v}"));
        }
        // The hard cases: integers in [2^53, 2^64) halfway between two doubles, and their
        // neighbours, spelled as integers and with points and exponents.
        for _ in 0..200_000 {
            let bits = 54 + g.below(11) as u32;
            let odd = (1u64 << 53) | g.next() >> 11 | 1;
            let tie = odd << (bits - 54);
            for m in [tie - 1, tie, tie + 1] {
                count(&m.to_string());
                count(&spell(&mut g, m, 0));
            }
        }
        // Ties with a decimal exponent: c · 5^q · 2^j (c odd, c · 5^q of 54 bits) is
        // halfway between two doubles for q = 0..23; m = c · 2^j at 10^q. For q < 0, c · 5^n
        // · 2^j at 10^-n (n <= 3, as m < 10^19).
        for _ in 0..200_000 {
            let q = g.below(28) as u32;
            let p5 = 5u128.pow(q);
            let lo = ((1u128 << 53) / p5).max(1);
            let hi = (1u128 << 54) / p5;
            if hi <= lo {
                continue;
            }
            let c = (lo + u128::from(g.next()) % (hi - lo)) | 1;
            if c * p5 >= 1 << 54 || c * p5 < 1 << 53 {
                continue;
            }
            let room = 63 - (128 - c.leading_zeros());
            let m = (c << g.below(u64::from(room) + 1)) as u64;
            for m in [m - 1, m, m + 1] {
                count(&format!("{m}e{q}"));
                count(&spell(&mut g, m, i64::from(q)));
            }
            let n = 1 + g.below(3) as u32;
            let odd = (1u64 << 53) | g.next() >> 11 | 1;
            let base = u128::from(odd) * 5u128.pow(n);
            let room = 63 - (128 - base.leading_zeros());
            let m = (base << g.below(u64::from(room) + 1)) as u64;
            for m in [m - 1, m, m + 1] {
                count(&format!("{m}e-{n}"));
            }
        }
        // Subnormal, smallest-normal and overflow edges, and the table's ends.
        for s in [
            "4.9406564584124654e-324",
            "2.4703282292062327e-324",
            "2.4703282292062328e-324",
            "2.2250738585072009e-308",
            "2.2250738585072014e-308",
            "1.7976931348623157e308",
            "1.7976931348623158e308",
            "1.7976931348623159e308",
            "1e309",
            "-1e-400",
        ] {
            count(s);
        }
        for _ in 0..20_000 {
            let m = g.any_digits();
            for q in [-130, -129, -128, -127, 127, 128, 129, 130] {
                count(&format!("{m}e{q}"));
            }
            let m = g.any_digits();
            for q in [-345, -330, -324, -310, -308, -300, 290, 300, 305, 308, 309] {
                count(&format!("{m}e{q}"));
            }
        }
        assert!(cases > 3_000_000, "{cases}");
        // The new path must really have been taken (most random 17-19 digit cases).
        assert!(lemire > 1_000_000, "{lemire} of {cases}");
    }

    #[test]
    fn a_line_of_one_number_is_read_with_its_end() {
        let t = b"0.0033156174779407103\n-0.008212197640776837\r\n1e5\r7,\n 3\n2.5e";
        assert_eq!(number_line(t, 0), Some((0.0033156174779407103, 21)));
        assert_eq!(number_line(t, 22), Some((-0.008212197640776837, 43)));
        assert_eq!(number_line(t, 45), Some((1e5, 48)));
        // Not alone on its line, a leading space, an exponent without digits: not here.
        assert_eq!(number_line(t, 49), None);
        assert_eq!(number_line(t, 52), None);
        assert_eq!(number_line(t, 55), None);
        assert_eq!(number_line(b"1e999\n", 0), None);
        assert_eq!(number_line(b"-7", 0), Some((-7.0, 2)));
    }

    #[test]
    fn rejects_what_is_not_a_finite_number() {
        assert_eq!(parse_number(b"NaN"), Err(NumError::NonFinite));
        assert_eq!(parse_number(b"-inf"), Err(NumError::NonFinite));
        assert_eq!(parse_number(b"Infinity"), Err(NumError::NonFinite));
        assert_eq!(parse_number(b"1e999"), Err(NumError::OutOfRange));
        assert_eq!(parse_number(b"-1e400"), Err(NumError::OutOfRange));
        // Beyond 1e100: tokens Eisel-Lemire leaves to the standard parser (an exponent above
        // 80, more than 19 digits), whose result is checked; 1e100 itself is accepted.
        assert_eq!(parse_number(b"1.7e308"), Err(NumError::OutOfRange));
        assert_eq!(parse_number(b"-2.5e101"), Err(NumError::OutOfRange));
        assert_eq!(
            parse_number(b"12345678901234567890123e100"),
            Err(NumError::OutOfRange)
        );
        assert_eq!(parse_number(b"1e100"), Ok(1e100));
        assert_eq!(parse_number(b"-1e100"), Ok(-1e100));
        assert_eq!(parse_number(b"1.7e18"), Ok(1.7e18));
        for bad in [
            "", "-", "+", ".", "e5", "1e", "1.2.3", "12a", "0x10", "1,5", "--1", "X:",
        ] {
            assert_eq!(
                parse_number(bad.as_bytes()),
                Err(NumError::NotNumber),
                "{bad:?}"
            );
        }
    }
}
