//! Fast decimal number parsing for log fields.
//!
//! Raw IMU logs are mostly short integers (`-16384`) and short decimals (`0.9347`,
//! `2.9840000e-02`). [`parse_number`] handles those with an exact fast path: the significant
//! digits are accumulated into an integer `m < 2^53` and the value is `m · 10^e` with
//! `|e| ≤ 22`, where both `m` and `10^e` are exact in `f64`, so one IEEE multiplication or
//! division gives the correctly rounded result (Clinger's fast path). Everything else falls
//! back to `str::parse::<f64>`, which is also correctly rounded; the two agree bit for bit.

/// Why a field is not a usable number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumError {
    /// Not a decimal number at all.
    NotNumber,
    /// A `NaN` or `inf` token.
    NonFinite,
    /// A number too large for `f64` (e.g. `1e999`).
    OutOfRange,
}

impl NumError {
    /// A short human description.
    pub fn describe(self) -> &'static str {
        match self {
            NumError::NotNumber => "not a number",
            NumError::NonFinite => "NaN or infinite value",
            NumError::OutOfRange => "number out of range for 64-bit floating point",
        }
    }
}

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// What the fast path made of a token.
enum Fast {
    /// The value, exact.
    Value(f64),
    /// A plain decimal (sign, digits, point, exponent: ASCII only) that is not exact in
    /// the fast path (too many digits, or a large exponent).
    Plain,
    /// Anything else.
    Other,
}

/// The exact fast path.
#[inline]
fn fast(b: &[u8]) -> Fast {
    match scan(b) {
        Some(Some(v)) => Fast::Value(v),
        Some(None) => Fast::Plain,
        None => Fast::Other,
    }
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

/// The exact fast path: `Some(Some(value))`, `Some(None)` for a plain decimal that is not
/// exact here, `None` when the token is not a plain decimal.
#[inline]
fn scan(b: &[u8]) -> Option<Option<f64>> {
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
    if i != n {
        return None;
    }
    if sig > 19 {
        return Some(None);
    }
    let sign = if neg { -1.0 } else { 1.0 };
    if m == 0 {
        return Some(Some(sign * 0.0));
    }
    if m > (1u64 << 53) {
        return Some(None);
    }
    let e10 = e - frac_digits as i64;
    let mf = m as f64;
    let v = match e10 {
        0 => mf,
        1..=22 => mf * POW10[e10 as usize],
        -22..=-1 => mf / POW10[(-e10) as usize],
        _ => return Some(None),
    };
    Some(Some(sign * v))
}

/// Parses one field (already trimmed) as a finite `f64`.
///
/// Accepts an optional sign, digits with an optional decimal point and an optional exponent
/// (`+01010`, `-0.5`, `.25`, `2.984e-02`). Rejects `NaN`/`inf` ([`NumError::NonFinite`]) and
/// numbers beyond ±1.8·10^308 ([`NumError::OutOfRange`]).
#[inline]
pub fn parse_number(b: &[u8]) -> Result<f64, NumError> {
    match fast(b) {
        Fast::Value(v) => Ok(v),
        Fast::Plain => plain(b),
        Fast::Other => slow(b),
    }
}

/// A plain decimal through the standard library's correctly rounded parser, without the
/// checks [`slow`] needs for other tokens.
fn plain(b: &[u8]) -> Result<f64, NumError> {
    // SAFETY: [`scan`] accepted every byte of a plain decimal: ASCII digits, signs, `.`,
    // `e` or `E`, so the bytes are valid UTF-8.
    let s = unsafe { std::str::from_utf8_unchecked(b) };
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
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
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(NumError::OutOfRange),
        Err(_) => Err(NumError::NotNumber),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        ];
        for c in cases {
            let got = parse_number(c.as_bytes()).unwrap();
            assert_eq!(got.to_bits(), std_parse(c).to_bits(), "{c}");
        }
    }

    #[test]
    fn random_decimals_agree_with_std() {
        // A deterministic LCG walks through many digit strings; each must round-trip exactly
        // like `str::parse`.
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..20_000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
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

    #[test]
    fn rejects_what_is_not_a_finite_number() {
        assert_eq!(parse_number(b"NaN"), Err(NumError::NonFinite));
        assert_eq!(parse_number(b"-inf"), Err(NumError::NonFinite));
        assert_eq!(parse_number(b"Infinity"), Err(NumError::NonFinite));
        assert_eq!(parse_number(b"1e999"), Err(NumError::OutOfRange));
        assert_eq!(parse_number(b"-1e400"), Err(NumError::OutOfRange));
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
