//! The correctly rounded `f64` nearest `m · 10^q`, for a 64-bit `m` and `-128 ≤ q ≤ 80`, in a few
//! integer multiplications (the Eisel-Lemire method).
//!
//! `10^q = 5^q · 2^q`, and `5^q` is held as a 128-bit integer `P` with its top bit set and a
//! binary exponent: `5^q ≈ P · 2^e5` ([`POW5`], computed at compile time from exact integer
//! arithmetic). For `0 ≤ q ≤ 55`, `5^q < 2^128` and `P` is exact; for larger `q` it is
//! truncated (`P ≤ P_true < P + 1`); for `q < 0` it is rounded up (`P - 1 < P_true < P`).
//!
//! With `m` shifted left until its top bit is set (`w = m · 2^lz`, `2^63 ≤ w < 2^64`), the
//! 192-bit product `X = w · P` is computed exactly, and the true `X_true = w · P_true` differs
//! from it by less than `w < 2^64`. `X` has its top bit at 190 or 191; the top 53 bits are the
//! significand and the `s ≥ 138` bits below them the remainder `r`, to be rounded half to
//! even. An error under `2^64` cannot change the rounding unless `r` lies within `2^64` of
//! `0`, `2^(s-1)` (halfway) or `2^s`; such a case (about one in `2^72` random inputs, and the
//! exact halfway cases that an inexact `P` cannot tell) is left to the standard library's
//! parser, as is every `q` outside the table. When `P` is exact the rounding is decided
//! exactly, ties to even. The table's range keeps every result a normal number (between about
//! `10^-128` and `1.9·10^99`), so neither subnormals nor overflow arise here, and every result
//! is within the reader's range ([`super::number::MAX_MAGNITUDE`], 1e100): larger tokens go to
//! the standard parser, whose result the reader checks.
//!
//! Reference: D. Lemire, "Number parsing at a gigabyte per second", Software: Practice and
//! Experience 51(8), 2021; N. Mushtak and D. Lemire, "Fast number parsing without fallback",
//! 2023. The error bound and the decision rule above are this module's own (coarser than the
//! paper's, with a fallback instead of a proof of no ambiguity).

/// The smallest decimal exponent the table holds.
pub(super) const Q_MIN: i64 = -128;
/// The largest decimal exponent the table holds: `m · 10^80 < 1.9e99` for every 64-bit `m`.
pub(super) const Q_MAX: i64 = 80;
const ENTRIES: usize = (Q_MAX - Q_MIN + 1) as usize;
/// Limbs of the exact integers the table is computed from (`2^511 / 5^128 > 2^128`).
const LIMBS: usize = 8;

/// `5^q ≈ (hi · 2^64 + lo) · 2^e5` for `q = Q_MIN + index`, the 128-bit significand with its
/// top bit set: exact for `0 ≤ q ≤ 55`, truncated for larger `q`, rounded up for `q < 0`.
pub(super) static POW5: [(u64, u64, i32); ENTRIES] = pow5_table();

/// The number of significant bits of the little-endian limbs `x`.
const fn bit_len(x: &[u64; LIMBS]) -> u32 {
    let mut i = LIMBS;
    while i > 0 {
        i -= 1;
        if x[i] != 0 {
            return 64 * i as u32 + (64 - x[i].leading_zeros());
        }
    }
    0
}

/// Limb `i` of `x`, zero above the top.
const fn limb(x: &[u64; LIMBS], i: usize) -> u64 {
    if i < LIMBS {
        x[i]
    } else {
        0
    }
}

/// The 64 bits of `lo` from bit `b` up, continued by those of `hi`.
const fn funnel(lo: u64, hi: u64, b: u32) -> u64 {
    if b == 0 {
        lo
    } else {
        lo >> b | hi << (64 - b)
    }
}

/// The 128 bits of `x` from bit `from` up (`x >> from`, truncated to 128 bits).
const fn bits_from(x: &[u64; LIMBS], from: u32) -> u128 {
    let i = (from / 64) as usize;
    let b = from % 64;
    let low = funnel(limb(x, i), limb(x, i + 1), b);
    let high = funnel(limb(x, i + 1), limb(x, i + 2), b);
    (high as u128) << 64 | low as u128
}

/// The top 128 bits of a non-zero `x` (shifted left when `x` has fewer) and the exponent of
/// their lowest bit: `x ≈ top · 2^exp`, `top` truncated.
const fn top128(x: &[u64; LIMBS]) -> (u128, i32) {
    let len = bit_len(x);
    if len <= 128 {
        (bits_from(x, 0) << (128 - len), len as i32 - 128)
    } else {
        (bits_from(x, len - 128), len as i32 - 128)
    }
}

/// Computes [`POW5`]: `5^q` exactly for `q ≥ 0` (multiplying by 5), and `⌊2^511 / 5^n⌋` for
/// `q = -n` (dividing by 5 n times: successive floor divisions compose exactly), whose top
/// 128 bits plus one give `P` for `5^-n = 2^-511 · (2^511 / 5^n)`, rounded up (`2^511 / 5^n`
/// is never an integer).
const fn pow5_table() -> [(u64, u64, i32); ENTRIES] {
    let mut t = [(0u64, 0u64, 0i32); ENTRIES];
    let zero = (-Q_MIN) as usize;
    let mut x = [0u64; LIMBS];
    x[0] = 1;
    let mut q = 0;
    while q <= Q_MAX as usize {
        let (p, e) = top128(&x);
        t[zero + q] = ((p >> 64) as u64, p as u64, e);
        let mut carry = 0u128;
        let mut i = 0;
        while i < LIMBS {
            let v = x[i] as u128 * 5 + carry;
            x[i] = v as u64;
            carry = v >> 64;
            i += 1;
        }
        assert!(carry == 0, "5^q overflows the limbs");
        q += 1;
    }
    let mut x = [0u64; LIMBS];
    x[LIMBS - 1] = 1 << 63;
    let mut n = 1;
    while n <= (-Q_MIN) as usize {
        let mut rem = 0u128;
        let mut i = LIMBS;
        while i > 0 {
            i -= 1;
            let v = rem << 64 | x[i] as u128;
            x[i] = (v / 5) as u64;
            rem = v % 5;
        }
        let (p, e) = top128(&x);
        assert!(
            bit_len(&x) >= 128 && p != u128::MAX,
            "2^511 / 5^n too short"
        );
        let p = p + 1;
        t[zero - n] = ((p >> 64) as u64, p as u64, e - (64 * LIMBS as i32 - 1));
        n += 1;
    }
    t
}

/// The `f64` nearest `m · 10^q` (ties to even), negated when `neg`; `None` when `m` is zero,
/// `q` is outside the table, or the rounding cannot be decided here
/// (the caller then asks the standard library's parser).
///
/// Most inputs are decided by the high product `w · P_hi` alone. The low product `w · P_lo`
/// and the error of `P` (under `w` either way) move the 192-bit `X` by less than `2^128`, so
/// its bits from 128 up by at most one, up or down: unless their remainder bits `r` are at a
/// rounding boundary (`r` zero or all ones, or within one of one half: five values in
/// `2^10`), the rounding is the same for all three neighbours. The rest take the full
/// product ([`to_f64_full`]), which gives the same result for any input. The test is
/// `(r + 1) mod half ≤ 2`, one addition and one comparison: it holds for those five values
/// and for `r = 1`, a sixth that the full product then decides.
#[inline(always)]
pub(super) fn to_f64(neg: bool, m: u64, q: i64) -> Option<f64> {
    let &(p_hi, _, e5) = POW5.get(usize::try_from(q - Q_MIN).ok()?)?;
    if m == 0 {
        return None;
    }
    let lz = m.leading_zeros();
    let w = m << lz;
    // The top 64 bits of X (bits 128 to 191), short of a possible carry from below.
    let x_top = ((u128::from(w) * u128::from(p_hi)) >> 64) as u64;
    // X's top bit is 190 + upper; the 53 significand bits sit above `s` remainder bits here.
    let upper = (x_top >> 63) as u32;
    let s = 10 + upper;
    let mask = (1u64 << s) - 1;
    let rem = x_top & mask;
    let half = 1u64 << (s - 1);
    if (rem + 1) & (half - 1) <= 2 {
        return to_f64_full(neg, m, q);
    }
    let sig = (x_top >> s) + u64::from(rem > half);
    finish(
        neg,
        sig,
        i64::from(s) + 128 + i64::from(e5) + q - i64::from(lz),
    )
}

/// [`to_f64`] from the full 192-bit product: the cases whose rounding the high product alone
/// cannot decide.
#[cold]
fn to_f64_full(neg: bool, m: u64, q: i64) -> Option<f64> {
    let &(p_hi, p_lo, e5) = POW5.get(usize::try_from(q - Q_MIN).ok()?)?;
    let lz = m.leading_zeros();
    let w = u128::from(m << lz);
    // X = w · P = a · 2^64 + b; `top` is X >> 64 (below 2^128, as X < 2^192) and `low` the
    // low 64 bits.
    let a = w * u128::from(p_hi);
    let b = w * u128::from(p_lo);
    let top = a + (b >> 64);
    let low = b as u64;
    // X's top bit is 190 + upper; the remainder below the 53 significand bits is
    // `rem · 2^64 + low`, `rem` of `sh` bits.
    let upper = (top >> 127) as u32;
    let sh = 74 + upper;
    let sig = (top >> sh) as u64;
    let mask = (1u128 << sh) - 1;
    let rem = top & mask;
    let half = 1u128 << (sh - 1);
    let up = if (0..=55).contains(&q) {
        // `P` exact: X is the exact product.
        rem > half || (rem == half && (low > 0 || sig & 1 == 1))
    } else {
        // Within 2^64 of a rounding boundary the error could cross it.
        if rem == 0 || rem == half - 1 || rem == half || rem == mask {
            return None;
        }
        rem > half
    };
    finish(
        neg,
        sig + u64::from(up),
        i64::from(sh) + 64 + i64::from(e5) + q - i64::from(lz),
    )
}

/// The `f64` `±sig · 2^e2` for a rounded 53- or 54-bit `sig` (`2^53` after rounding up
/// carries into the exponent); `None` outside the normal range.
#[inline(always)]
fn finish(neg: bool, sig: u64, e2: i64) -> Option<f64> {
    // v = sig · 2^e2; the biased exponent adds 52 + 1023. `sig` is in 2^52..=2^53: adding
    // `(biased - 1) · 2^52` puts `sig`'s top bit into the exponent, so a rounding up to
    // 2^53 carries into it by itself.
    let biased = e2 + 1075;
    if !(1..=2046).contains(&(biased + (sig >> 53) as i64)) {
        return None;
    }
    let bits = sig.wrapping_add(((biased - 1) as u64) << 52) | u64::from(neg) << 63;
    Some(f64::from_bits(bits))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cmp::Ordering::{self, Equal, Greater, Less};

    /// A non-negative integer as little-endian 32-bit digits (the test's own arithmetic,
    /// independent of the limb code that built the table).
    #[derive(Clone)]
    struct Big(Vec<u64>);

    impl Big {
        fn from(v: u128) -> Big {
            Big((0..4)
                .map(|k| (v >> (32 * k)) as u64 & 0xffff_ffff)
                .collect())
        }
        fn mul(&self, o: &Big) -> Big {
            let mut out = vec![0u64; self.0.len() + o.0.len() + 1];
            for (i, &a) in self.0.iter().enumerate() {
                let mut carry = 0;
                for (j, &b) in o.0.iter().enumerate() {
                    let v = out[i + j] + a * b + carry;
                    out[i + j] = v & 0xffff_ffff;
                    carry = v >> 32;
                }
                out[i + o.0.len()] += carry;
            }
            Big(out)
        }
        fn pow5(n: u32) -> Big {
            (0..n).fold(Big::from(1), |x, _| x.mul(&Big::from(5)))
        }
        /// `2^k`.
        fn two(k: u32) -> Big {
            let mut v = vec![0u64; k as usize / 32 + 1];
            v[k as usize / 32] = 1 << (k % 32);
            Big(v)
        }
        fn cmp(&self, o: &Big) -> Ordering {
            let n = self.0.len().max(o.0.len());
            let at = |b: &Big, i: usize| b.0.get(i).copied().unwrap_or(0);
            (0..n)
                .rev()
                .map(|i| at(self, i).cmp(&at(o, i)))
                .find(|c| *c != Equal)
                .unwrap_or(Equal)
        }
    }

    #[test]
    fn the_table_brackets_every_power_of_five() {
        // q >= 0, e5 <= 0 (q <= 55): P = 5^q · 2^-e5 exactly; e5 > 0: P · 2^e5 < 5^q <
        // (P + 1) · 2^e5. q = -n: (P - 1) · 5^n < 2^-e5 < P · 5^n.
        for q in Q_MIN..=Q_MAX {
            let (hi, lo, e5) = POW5[(q - Q_MIN) as usize];
            let p = u128::from(hi) << 64 | u128::from(lo);
            assert_eq!(hi >> 63, 1, "q {q}: top bit");
            let five = Big::pow5(q.unsigned_abs() as u32);
            if q >= 0 && e5 <= 0 {
                assert!(q <= 55, "q {q}");
                let want = five.mul(&Big::two((-e5) as u32));
                assert_eq!(Big::from(p).cmp(&want), Equal, "q {q}");
            } else if q >= 0 {
                assert!(q > 55, "q {q}");
                let scale = Big::two(e5 as u32);
                assert_eq!(Big::from(p).mul(&scale).cmp(&five), Less, "q {q}");
                assert_eq!(Big::from(p + 1).mul(&scale).cmp(&five), Greater, "q {q}");
            } else {
                let two = Big::two((-e5) as u32);
                assert_eq!(Big::from(p - 1).mul(&five).cmp(&two), Less, "q {q}");
                assert_eq!(Big::from(p).mul(&five).cmp(&two), Greater, "q {q}");
            }
        }
    }

    #[test]
    fn exact_halfway_integers_round_to_even() {
        // 2^53 + 1 lies halfway between 2^53 and 2^53 + 2: even is 2^53; 2^53 + 3 goes up.
        let two53 = 1u64 << 53;
        assert_eq!(to_f64(false, two53 + 1, 0), Some(two53 as f64));
        assert_eq!(to_f64(false, two53 + 3, 0), Some((two53 + 4) as f64));
        assert_eq!(to_f64(true, 1, 0), Some(-1.0));
        assert_eq!(to_f64(false, 0, 0), None);
        assert_eq!(to_f64(false, 1, Q_MAX + 1), None);
        assert_eq!(to_f64(false, 1, Q_MIN - 1), None);
    }
}
