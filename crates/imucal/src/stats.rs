//! Means, sample standard deviations and vector norms.
//!
//! Standard deviations use the `N − 1` (Bessel-corrected) denominator everywhere, as MATLAB's
//! `std` does, so imucal's figures compare directly with the lab's.
//!
//! # Example
//!
//! ```
//! use imucal::stats::{mean_std, norm_stats};
//!
//! let m = mean_std([1.0, 2.0, 3.0, 4.0]);
//! assert_eq!(m.mean, 2.5);
//! assert!((m.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-12); // N − 1, as MATLAB's std
//! let n = norm_stats(&[[3.0, 4.0, 0.0], [0.0, 0.0, 5.0]]);
//! assert_eq!((n.mean, n.std), (5.0, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::core::mat3;

/// A mean and an `N − 1` sample standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (`N − 1` denominator; 0 for a single sample).
    pub std: f64,
}

/// A numerically stable running mean and variance (Welford's algorithm); one pass, O(1) memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct Running {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

/// [`Running::push_rows`] for rows of `W` values.
#[inline]
fn rows_fixed<const W: usize>(runs: &mut [Running], rows: &[f64]) {
    let (rows, _) = rows.as_chunks::<W>();
    let n = rows.len();
    // `Iterator::sum` of `f64` starts from -0.0; so does each column's sum.
    let mut sum = [-0.0; W];
    for r in rows {
        for k in 0..W {
            sum[k] += r[k];
        }
    }
    let nb = n as f64;
    let mean = sum.map(|s| s / nb);
    let (mut m2, mut lo, mut hi) = ([0.0; W], [f64::INFINITY; W], [f64::NEG_INFINITY; W]);
    for r in rows {
        for k in 0..W {
            let d = r[k] - mean[k];
            m2[k] += d * d;
            lo[k] = lo[k].min(r[k]);
            hi[k] = hi[k].max(r[k]);
        }
    }
    for (k, run) in runs.iter_mut().enumerate() {
        run.merge(&Running {
            n: n as u64,
            mean: mean[k],
            m2: m2[k],
            min: lo[k],
            max: hi[k],
        });
    }
}

impl Running {
    /// An empty accumulator.
    pub fn new() -> Running {
        Running {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// Adds one value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Adds a block of values at once: the block's mean and sum of squared deviations are
    /// computed in two passes and merged with the running ones (Chan, Golub & LeVeque):
    /// `n = nₐ + n_b`, `δ = x̄_b − x̄ₐ`, `x̄ = x̄ₐ + δ·n_b/n`, `M₂ = M₂ₐ + M₂_b + δ²·nₐ·n_b/n`.
    /// One division per block instead of one per value, and at least as accurate as
    /// [`Running::push`] on each value.
    pub fn push_block(&mut self, xs: &[f64]) {
        if xs.is_empty() {
            return;
        }
        let nb = xs.len() as f64;
        let mean_b = xs.iter().sum::<f64>() / nb;
        let (mut m2_b, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
        for &x in xs {
            let d = x - mean_b;
            m2_b += d * d;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        self.merge(&Running {
            n: xs.len() as u64,
            mean: mean_b,
            m2: m2_b,
            min: lo,
            max: hi,
        });
    }

    /// [`Running::push_block`] on the columns of a block of rows: `rows` holds rows of
    /// `runs.len()` values one after the other, and `runs[k]` takes column `k`, with exactly
    /// `push_block`'s results bit for bit (each column's sums run in row order), all columns
    /// at once (their additions overlap, and a row's are one vector operation) and without
    /// copying the columns out. `scratch` is reused between calls.
    pub fn push_rows(runs: &mut [Running], rows: &[f64], scratch: &mut Vec<f64>) {
        let width = runs.len();
        if width == 0 || rows.len() < width {
            return;
        }
        // Rows of a width known at compile time: a row's operations become a few vector ones.
        macro_rules! fixed {
            ($($w:literal)*) => {
                match width {
                    $($w => return rows_fixed::<$w>(runs, rows),)*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
        let n = rows.len() / width;
        let rows = &rows[..n * width];
        scratch.clear();
        // `Iterator::sum` of `f64` starts from -0.0; so does each column's sum.
        scratch.extend(std::iter::repeat_n(-0.0, width));
        scratch.extend(std::iter::repeat_n(0.0, width));
        scratch.extend(std::iter::repeat_n(f64::INFINITY, width));
        scratch.extend(std::iter::repeat_n(f64::NEG_INFINITY, width));
        let (sum, rest) = scratch.split_at_mut(width);
        let (m2, rest) = rest.split_at_mut(width);
        let (lo, hi) = rest.split_at_mut(width);
        for row in rows.chunks_exact(width) {
            for (s, x) in sum.iter_mut().zip(row) {
                *s += *x;
            }
        }
        let nb = n as f64;
        sum.iter_mut().for_each(|s| *s /= nb);
        let mean = &*sum;
        for row in rows.chunks_exact(width) {
            for k in 0..width {
                let x = row[k];
                let d = x - mean[k];
                m2[k] += d * d;
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
        for (k, r) in runs.iter_mut().enumerate() {
            r.merge(&Running {
                n: n as u64,
                mean: mean[k],
                m2: m2[k],
                min: lo[k],
                max: hi[k],
            });
        }
    }

    /// Adds everything `other` has seen (Chan, Golub & LeVeque's merge, as in
    /// [`Running::push_block`]), so parts of a sequence can be accumulated in parallel.
    pub fn merge(&mut self, other: &Running) {
        if other.n == 0 {
            return;
        }
        let (na, nb) = (self.n as f64, other.n as f64);
        self.n += other.n;
        let n = self.n as f64;
        let delta = other.mean - self.mean;
        self.mean += delta * (nb / n);
        self.m2 += other.m2 + delta * delta * (na * nb / n);
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Number of values seen.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Mean of the values (NaN when empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.mean
        }
    }

    /// Sample variance with the `N − 1` denominator (0 for one value, NaN when empty).
    pub fn variance(&self) -> f64 {
        match self.n {
            0 => f64::NAN,
            1 => 0.0,
            n => self.m2 / (n - 1) as f64,
        }
    }

    /// Sample standard deviation (`N − 1`).
    pub fn std(&self) -> f64 {
        self.variance().sqrt()
    }

    /// Smallest value (+inf when empty).
    pub fn min(&self) -> f64 {
        self.min
    }

    /// Largest value (−inf when empty).
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Mean and standard deviation together.
    pub fn mean_std(&self) -> MeanStd {
        MeanStd {
            mean: self.mean(),
            std: self.std(),
        }
    }
}

/// Mean and `N − 1` standard deviation of a sequence.
pub fn mean_std(values: impl IntoIterator<Item = f64>) -> MeanStd {
    let mut r = Running::new();
    values.into_iter().for_each(|x| r.push(x));
    r.mean_std()
}

/// Mean and `N − 1` standard deviation of the Euclidean norms of 3-vectors.
pub fn norm_stats(samples: &[[f64; 3]]) -> MeanStd {
    mean_std(samples.iter().map(|v| mat3::norm(*v)))
}

/// `a / b` of two non-negative figures (a scatter over a noise): `a / b` when `b > 0`,
/// infinite when only `b` is zero, and `zero_over_zero` when both are (a judgement's own
/// convention: 0 for "no scatter at all", 1 for "as large as the noise").
pub fn ratio(a: f64, b: f64, zero_over_zero: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else if a > 0.0 {
        f64::INFINITY
    } else {
        zero_over_zero
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_and_their_zero_over_zero() {
        assert_eq!(ratio(3.0, 2.0, 0.0), 1.5);
        assert_eq!(ratio(3.0, 0.0, 0.0), f64::INFINITY);
        assert_eq!(ratio(0.0, 0.0, 0.0), 0.0);
        assert_eq!(ratio(0.0, 0.0, 1.0), 1.0);
        assert_eq!(ratio(0.0, 2.0, 1.0), 0.0);
    }

    #[test]
    fn merged_halves_equal_one_pass() {
        let xs: Vec<f64> = (0..1001).map(|i| 1e6 + f64::from(i % 37) * 0.25).collect();
        let mut whole = Running::new();
        xs.iter().for_each(|x| whole.push(*x));
        let (mut left, mut right) = (Running::new(), Running::new());
        xs[..400].iter().for_each(|x| left.push(*x));
        right.push_block(&xs[400..]);
        left.merge(&right);
        left.merge(&Running::new());
        assert_eq!(left.count(), 1001);
        assert!((left.mean() - whole.mean()).abs() < 1e-9);
        assert!((left.std() - whole.std()).abs() < 1e-9 * whole.std());
        assert_eq!((left.min(), left.max()), (1e6, 1e6 + 9.0));
    }

    #[test]
    fn matches_closed_form() {
        // 1..=10: mean 5.5, variance (N−1) = 55/6.
        let m = mean_std((1..=10).map(f64::from));
        assert!((m.mean - 5.5).abs() < 1e-15);
        assert!((m.std - (55.0f64 / 6.0).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn stable_with_large_offset() {
        let m = mean_std([1e9 + 4.0, 1e9 + 7.0, 1e9 + 13.0, 1e9 + 16.0]);
        assert!((m.mean - (1e9 + 10.0)).abs() < 1e-6);
        assert!((m.std - 30.0f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn blocks_match_closed_form_and_offsets() {
        // 1..=1000 in uneven blocks: mean 500.5, variance (N−1) = N(N+1)/12 = 83416.67.
        let xs: Vec<f64> = (1..=1000).map(f64::from).collect();
        let mut r = Running::new();
        for chunk in xs.chunks(97) {
            r.push_block(chunk);
        }
        r.push_block(&[]);
        assert_eq!(r.count(), 1000);
        assert!((r.mean() - 500.5).abs() < 1e-12);
        assert!((r.variance() - 1000.0 * 1001.0 / 12.0).abs() < 1e-8);
        assert_eq!((r.min(), r.max()), (1.0, 1000.0));
        // A large offset must not cost precision; mixed with single pushes.
        let mut r = Running::new();
        r.push(1e9 + 4.0);
        r.push_block(&[1e9 + 7.0, 1e9 + 13.0]);
        r.push(1e9 + 16.0);
        assert!((r.mean() - (1e9 + 10.0)).abs() < 1e-6);
        assert!((r.std() - 30.0f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn rows_at_once_are_push_block_bit_for_bit() {
        // One to nine columns of awkward values (offsets, -0.0, mixed magnitudes), in blocks
        // of uneven lengths (0, 1, 7, 512 rows): every column must give push_block's bits.
        let mut g = crate::testing::Lcg(7);
        let mut next = || {
            let x = g.next_u64();
            match (x >> 60) % 4 {
                0 => -0.0,
                1 => 1e9 + (x >> 40) as f64 * 0.125,
                2 => ((x >> 20) as f64).sqrt() * -3.0,
                _ => (x >> 11) as f64 / (1u64 << 53) as f64,
            }
        };
        let mut scratch = Vec::new();
        for width in [1, 2, 3, 5, 9, 12, 13, 17] {
            let (mut one, mut all) = (vec![Running::new(); width], vec![Running::new(); width]);
            for len in [0, 1, 7, 512, 3] {
                let cols: Vec<Vec<f64>> = (0..width)
                    .map(|k| {
                        (0..len)
                            .map(|_| if k == 1 { -0.0 } else { next() })
                            .collect()
                    })
                    .collect();
                let rows: Vec<f64> = (0..len)
                    .flat_map(|i| cols.iter().map(move |c| c[i]))
                    .collect();
                Running::push_rows(&mut all, &rows, &mut scratch);
                for (r, c) in one.iter_mut().zip(&cols) {
                    r.push_block(c);
                }
            }
            for (a, b) in one.iter().zip(&all) {
                let bits = |r: &Running| [r.mean, r.m2, r.min, r.max].map(f64::to_bits);
                assert_eq!((a.n, bits(a)), (b.n, bits(b)), "width {width}");
            }
        }
    }

    #[test]
    fn norms() {
        let m = norm_stats(&[[3.0, 4.0, 0.0], [0.0, 0.0, 7.0]]);
        assert!((m.mean - 6.0).abs() < 1e-15);
        assert!((m.std - 2f64.sqrt()).abs() < 1e-15);
    }
}
