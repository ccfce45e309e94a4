//! The deviation kernels: each computes one deviation at one averaging factor `m` from phase
//! samples, in O(N) time and O(1) extra memory (no copy of the data per tau).
//!
//! Notation (NIST SP 1065): phase samples `x[0..N]` spaced `τ0` apart, averaging time
//! `τ = m·τ0`. For rate data `y` (a gyro's deg/s, an accelerometer's g) the phase is the
//! running integral `x[k] = τ0·Σ_{i<k} y[i]` ([`rate_to_phase`]), so `N` rate samples give
//! `N + 1` phase samples.
//!
//! * Allan (non-overlapping, `adev`), stride m, and overlapping (`oadev`), stride 1:
//!   `σ²(τ) = Σ (x[i+2m] − 2x[i+m] + x[i])² / (2 τ² n)` over the `n` terms.
//! * Modified Allan (`mdev`):
//!   `Mod σ²(τ) = Σ_j (Σ_{i=j}^{j+m−1} (x[i+2m] − 2x[i+m] + x[i]))² / (2 m² τ² (N − 3m + 1))`;
//!   the inner sum slides by one term per step (O(1) per j).
//! * Time deviation (`tdev`): `σx(τ) = τ/√3 · Mod σ(τ)`.
//! * Hadamard (`hdev`, stride m; `ohdev`, stride 1):
//!   `H σ²(τ) = Σ (x[i+3m] − 3x[i+2m] + 3x[i+m] − x[i])² / (6 τ² n)`.
//! * Total (`totdev`): `Tot σ²(τ) = Σ_{i=1}^{N−2} (x*[i−m] − 2x[i] + x*[i+m])² / (2 τ² (N − 2))`
//!   where `x*` extends `x` by reflection about both end points,
//!   `x*[−j] = 2x[0] − x[j]` and `x*[N−1+j] = 2x[N−1] − x[N−1−j]`.

use crate::threads::{spawn_or_run, Task};
use serde::{Deserialize, Serialize};

/// Which deviation to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Overlapping Allan deviation (the default; best use of the data).
    Oadev,
    /// Non-overlapping Allan deviation.
    Adev,
    /// Modified Allan deviation.
    Mdev,
    /// Non-overlapping Hadamard deviation (insensitive to a linear rate drift).
    Hdev,
    /// Overlapping Hadamard deviation.
    Ohdev,
    /// Time deviation, `τ/√3 · mdev` (units of phase: angle for a gyro).
    Tdev,
    /// Total deviation (reflected extension; better at long tau).
    Totdev,
}

impl Kind {
    /// All kinds, in the order the CLI lists them.
    pub const ALL: [Kind; 7] = [
        Kind::Oadev,
        Kind::Adev,
        Kind::Mdev,
        Kind::Hdev,
        Kind::Ohdev,
        Kind::Tdev,
        Kind::Totdev,
    ];

    /// The lower-case name (`"oadev"`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Oadev => "oadev",
            Kind::Adev => "adev",
            Kind::Mdev => "mdev",
            Kind::Hdev => "hdev",
            Kind::Ohdev => "ohdev",
            Kind::Tdev => "tdev",
            Kind::Totdev => "totdev",
        }
    }

    /// Parses a name as [`Kind::name`] prints it.
    pub fn parse(s: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Order of the phase difference the estimator uses (2 for Allan types, 3 for Hadamard).
    pub fn difference_order(self) -> usize {
        match self {
            Kind::Hdev | Kind::Ohdev => 3,
            _ => 2,
        }
    }

    /// Largest averaging factor `m` for which the estimator is defined on `n_phase` phase
    /// samples (at least one term); 0 when it is not defined for any `m`.
    pub fn max_m(self, n_phase: usize) -> usize {
        let span = n_phase.saturating_sub(1);
        match self {
            Kind::Oadev => span / 2,
            Kind::Adev => span / 2,
            Kind::Mdev | Kind::Tdev => span / 3,
            Kind::Hdev | Kind::Ohdev => span / 3,
            Kind::Totdev => {
                if n_phase >= 3 {
                    span
                } else {
                    0
                }
            }
        }
    }
}

/// One deviation at one tau.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DevPoint {
    /// Averaging factor (tau / tau0).
    pub m: usize,
    /// The deviation, in the data's units (rate units for rate input; phase units for `tdev`).
    pub dev: f64,
    /// Number of terms averaged into the variance.
    pub n: usize,
}

/// Converts rate samples to phase in place: `y[0..N]` becomes `x[0..=N]` with `x[0] = 0`
/// and `x[k] = τ0·Σ_{i<k} (y[i] − ȳ)`, on all cores ([`rate_to_phase_threads`] with
/// `available_parallelism`; the result does not depend on the thread count).
pub fn rate_to_phase(y: &mut Vec<f64>, tau0: f64) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    rate_to_phase_threads(y, tau0, threads);
}

/// Samples per block of the blocked prefix sum in [`rate_to_phase_threads`] (128 KiB). Under
/// Miri (`scripts/miri.sh`) 64, so that its tests run the same blocked code on arrays small
/// enough to interpret.
pub const PHASE_BLOCK: usize = if cfg!(miri) { 1 << 6 } else { 1 << 14 };

/// [`rate_to_phase`] on `threads` workers (0 or 1: the calling thread only).
///
/// Removing the mean rate `ȳ` changes no deviation (all are blind to a linear phase) but keeps
/// the phase small, so the differences the kernels take lose no digits to a large gyro bias.
/// The vector grows by one element (`reserve_exact`: no doubling of memory).
///
/// Precision: every sum is compensated (Kahan–Babuška: the exact rounding error of each
/// addition, from Knuth's TwoSum, is kept in a second accumulator), so each phase sample carries
/// the error of one rounding of the running sum plus `O(N ε²)·Σ|y − ȳ|`, not the `O(N ε)` of
/// a plain running sum: 10⁷ samples integrate to full precision.
///
/// Method (a blocked two-pass prefix sum over fixed blocks of [`PHASE_BLOCK`] samples, so the
/// arithmetic, and the result, is the same for any thread count):
/// 1. the mean `ȳ`: each block's compensated sum (sixteen interleaved lanes, so it vectorises),
///    the block sums combined compensated in block order;
/// 2. each block's compensated total of the residuals `r = y − ȳ`, the same way;
/// 3. a sequential compensated scan of those totals gives the exact-to-`ε²` state
///    `(sum, compensation)` at the start of every block;
/// 4. each block fills its phase by a compensated running sum that starts from its carried
///    state (four blocks interleaved per worker, so the additions' latency overlaps).
///
/// Steps 1, 2 and 4 split the blocks into `threads` contiguous runs.
pub fn rate_to_phase_threads(y: &mut Vec<f64>, tau0: f64, threads: usize) {
    let n = y.len();
    let blocks = n.div_ceil(PHASE_BLOCK);
    let threads = threads.clamp(1, blocks.max(1));
    let mean = if n == 0 {
        0.0
    } else {
        let sums = block_sums(y, 0.0, threads);
        sums.iter().fold(Comp::ZERO, |a, &b| a.merge(b)).total() / n as f64
    };
    let totals = block_sums(y, mean, threads);
    let mut starts = Vec::with_capacity(blocks);
    let mut carry = Comp::ZERO;
    for &t in &totals {
        starts.push(carry);
        carry = carry.merge(t);
    }
    let per = blocks.div_ceil(threads);
    let fill = |data: &mut [f64], starts: &[Comp]| {
        let mut blk = data.chunks_mut(PHASE_BLOCK).zip(starts);
        loop {
            let group: Vec<(&mut [f64], &Comp)> = blk.by_ref().take(FILL_LANES).collect();
            if group.is_empty() {
                break;
            }
            fill_blocks(group, mean, tau0);
        }
    };
    if threads == 1 {
        fill(y, &starts);
    } else {
        std::thread::scope(|s| {
            for (data, st) in y.chunks_mut(per * PHASE_BLOCK).zip(starts.chunks(per)) {
                spawn_or_run(s, move || fill(data, st));
            }
        });
    }
    y.reserve_exact(1);
    y.push(carry.total() * tau0);
}

/// Blocks the phase fill of [`rate_to_phase_threads`] interleaves on one worker.
const FILL_LANES: usize = 4;

/// A compensated sum: `s + c` approximates the exact sum, `c` collecting the exact rounding
/// error of every addition to `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Comp {
    s: f64,
    c: f64,
}

impl Comp {
    const ZERO: Comp = Comp { s: 0.0, c: 0.0 };

    /// Adds `v`: TwoSum gives the exact error of `s + v` without a branch.
    #[inline(always)]
    fn add(self, v: f64) -> Comp {
        let t = self.s + v;
        let z = t - self.s;
        Comp {
            s: t,
            c: self.c + ((self.s - (t - z)) + (v - z)),
        }
    }

    /// Adds another compensated sum.
    #[inline(always)]
    fn merge(self, o: Comp) -> Comp {
        let r = self.add(o.s);
        Comp {
            s: r.s,
            c: r.c + o.c,
        }
    }

    #[inline(always)]
    fn total(self) -> f64 {
        self.s + self.c
    }
}

/// The compensated sum of `v[i] − shift` over each [`PHASE_BLOCK`] block of `v`, in block order,
/// on `threads` workers.
fn block_sums(v: &[f64], shift: f64, threads: usize) -> Vec<Comp> {
    let blocks = v.len().div_ceil(PHASE_BLOCK);
    let mut out = vec![Comp::ZERO; blocks];
    let run = |v: &[f64], out: &mut [Comp]| {
        for (b, o) in v.chunks(PHASE_BLOCK).zip(out.iter_mut()) {
            *o = block_sum(b, shift);
        }
    };
    if threads <= 1 {
        run(v, &mut out);
    } else {
        let per = blocks.div_ceil(threads);
        std::thread::scope(|s| {
            for (vv, oo) in v.chunks(per * PHASE_BLOCK).zip(out.chunks_mut(per)) {
                spawn_or_run(s, move || run(vv, oo));
            }
        });
    }
    out
}

/// Compensated `Σ (v[i] − shift)`: [`LANES`] lanes (element `i` to lane `i mod 16`, so the
/// additions' latency overlaps), combined in lane order, then the tail. On x86-64 CPUs with AVX2
/// the lanes run four wide (same arithmetic, same result).
fn block_sum(v: &[f64], shift: f64) -> Comp {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { block_sum_avx2(v, shift) };
    }
    block_sum_portable(v, shift)
}

/// [`block_sum`] in plain Rust.
fn block_sum_portable(v: &[f64], shift: f64) -> Comp {
    let full = v.len() - v.len() % LANES;
    let mut s = [0.0f64; LANES];
    let mut c = [0.0f64; LANES];
    for ch in v[..full].chunks_exact(LANES) {
        for l in 0..LANES {
            let x = ch[l] - shift;
            let t = s[l] + x;
            let z = t - s[l];
            c[l] += (s[l] - (t - z)) + (x - z);
            s[l] = t;
        }
    }
    block_sum_finish(&s, &c, &v[full..], shift)
}

/// The lanes of [`block_sum`] merged in order, then the tail added.
fn block_sum_finish(s: &[f64; LANES], c: &[f64; LANES], tail: &[f64], shift: f64) -> Comp {
    let lanes = s.iter().zip(c).map(|(&s, &c)| Comp { s, c });
    let tot = lanes.fold(Comp::ZERO, Comp::merge);
    tail.iter().fold(tot, |t, &x| t.add(x - shift))
}

/// [`block_sum`], four AVX2 vectors of four lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn block_sum_avx2(v: &[f64], shift: f64) -> Comp {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_storeu_pd, _mm256_sub_pd,
    };
    let full = v.len() - v.len() % LANES;
    let sh = _mm256_set1_pd(shift);
    let mut s: [__m256d; 4] = [_mm256_setzero_pd(); 4];
    let mut c: [__m256d; 4] = [_mm256_setzero_pd(); 4];
    let mut i = 0;
    while i < full {
        for (k, (sk, ck)) in s.iter_mut().zip(c.iter_mut()).enumerate() {
            // SAFETY: i + 4k + 4 <= full <= v.len().
            let x = _mm256_sub_pd(unsafe { _mm256_loadu_pd(v.as_ptr().add(i + 4 * k)) }, sh);
            let t = _mm256_add_pd(*sk, x);
            let z = _mm256_sub_pd(t, *sk);
            let e = _mm256_add_pd(_mm256_sub_pd(*sk, _mm256_sub_pd(t, z)), _mm256_sub_pd(x, z));
            *ck = _mm256_add_pd(*ck, e);
            *sk = t;
        }
        i += LANES;
    }
    let mut ls = [0.0f64; LANES];
    let mut lc = [0.0f64; LANES];
    for k in 0..4 {
        // SAFETY: each array has room for 4 values at 4k (k < 4).
        unsafe {
            _mm256_storeu_pd(ls.as_mut_ptr().add(4 * k), s[k]);
            _mm256_storeu_pd(lc.as_mut_ptr().add(4 * k), c[k]);
        }
    }
    block_sum_finish(&ls, &lc, &v[full..], shift)
}

/// Writes the phase of each block of `group` (exclusive compensated running sum of
/// `v − mean`, times `tau0`, from the block's carried state). Up to [`FILL_LANES`] blocks of equal
/// length run interleaved; the arithmetic per block is the same either way.
fn fill_blocks(group: Vec<(&mut [f64], &Comp)>, mean: f64, tau0: f64) {
    let len = group.first().map_or(0, |g| g.0.len());
    let same = group.iter().all(|g| g.0.len() == len);
    match <[(&mut [f64], &Comp); FILL_LANES]>::try_from(group) {
        Ok(four) if same => {
            let st = four.each_ref().map(|g| *g.1);
            fill_four(four.map(|g| g.0), st, mean, tau0);
        }
        Ok(four) => four
            .into_iter()
            .for_each(|(d, st)| fill_one(d, *st, mean, tau0)),
        Err(few) => few
            .into_iter()
            .for_each(|(d, st)| fill_one(d, *st, mean, tau0)),
    }
}

/// Four blocks of equal length filled interleaved (element `i` of each block in turn), each
/// as [`fill_one`] fills it. On x86-64 CPUs with AVX2 the four blocks are the four lanes of
/// one vector (same arithmetic, same result).
fn fill_four(d: [&mut [f64]; FILL_LANES], st: [Comp; FILL_LANES], mean: f64, tau0: f64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { fill_four_avx2(d, st, mean, tau0) };
    }
    fill_four_portable(d, st, mean, tau0);
}

/// [`fill_four`] in plain Rust.
fn fill_four_portable(
    d: [&mut [f64]; FILL_LANES],
    mut st: [Comp; FILL_LANES],
    mean: f64,
    tau0: f64,
) {
    let [d0, d1, d2, d3] = d;
    let rows = d0.iter_mut().zip(d1.iter_mut()).zip(d2.iter_mut()).zip(d3);
    for (((p0, p1), p2), p3) in rows {
        for (p, st) in [p0, p1, p2, p3].into_iter().zip(st.iter_mut()) {
            fill_step(p, st, mean, tau0);
        }
    }
}

/// One phase sample: `p` (a rate sample) becomes the carried state times `tau0`, and the
/// state takes in `p − mean`.
#[inline(always)]
fn fill_step(p: &mut f64, st: &mut Comp, mean: f64, tau0: f64) {
    let r = *p - mean;
    *p = st.total() * tau0;
    *st = st.add(r);
}

/// [`fill_four`] with AVX2: block `b` in lane `b`, four elements of each block loaded at a
/// time and transposed, so that each step is one vector of [`Comp::add`]'s operations in the
/// same order (no fused multiply-add), then transposed back and stored.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_four_avx2(
    d: [&mut [f64]; FILL_LANES],
    st: [Comp; FILL_LANES],
    mean: f64,
    tau0: f64,
) {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute2f128_pd,
        _mm256_set1_pd, _mm256_setr_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_unpackhi_pd,
        _mm256_unpacklo_pd,
    };
    /// Rows of a 4 x 4 matrix become its columns (the transpose is its own inverse).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn transpose(r: [__m256d; 4]) -> [__m256d; 4] {
        let a = _mm256_unpacklo_pd(r[0], r[1]);
        let b = _mm256_unpackhi_pd(r[0], r[1]);
        let c = _mm256_unpacklo_pd(r[2], r[3]);
        let e = _mm256_unpackhi_pd(r[2], r[3]);
        [
            _mm256_permute2f128_pd(a, c, 0x20),
            _mm256_permute2f128_pd(b, e, 0x20),
            _mm256_permute2f128_pd(a, c, 0x31),
            _mm256_permute2f128_pd(b, e, 0x31),
        ]
    }
    let len = d[0].len();
    let full = len - len % 4;
    let mv = _mm256_set1_pd(mean);
    let tv = _mm256_set1_pd(tau0);
    let mut s = _mm256_setr_pd(st[0].s, st[1].s, st[2].s, st[3].s);
    let mut c = _mm256_setr_pd(st[0].c, st[1].c, st[2].c, st[3].c);
    let mut d = d;
    let p = d.each_mut().map(|b| b.as_mut_ptr());
    let mut i = 0;
    while i < full {
        // SAFETY: every block holds `len >= i + 4` elements.
        let rows = p.map(|b| unsafe { _mm256_loadu_pd(b.add(i)) });
        let mut cols = transpose(rows);
        for v in cols.iter_mut() {
            let r = _mm256_sub_pd(*v, mv);
            *v = _mm256_mul_pd(_mm256_add_pd(s, c), tv);
            let t = _mm256_add_pd(s, r);
            let z = _mm256_sub_pd(t, s);
            let e = _mm256_add_pd(_mm256_sub_pd(s, _mm256_sub_pd(t, z)), _mm256_sub_pd(r, z));
            c = _mm256_add_pd(c, e);
            s = t;
        }
        for (b, row) in p.iter().zip(transpose(cols)) {
            // SAFETY: as for the loads.
            unsafe { _mm256_storeu_pd(b.add(i), row) };
        }
        i += 4;
    }
    let mut ls = [0.0f64; 4];
    let mut lc = [0.0f64; 4];
    // SAFETY: each array has room for the 4 lanes.
    unsafe {
        _mm256_storeu_pd(ls.as_mut_ptr(), s);
        _mm256_storeu_pd(lc.as_mut_ptr(), c);
    }
    for (b, (s, c)) in d.iter_mut().zip(ls.into_iter().zip(lc)) {
        fill_one(&mut b[full..], Comp { s, c }, mean, tau0);
    }
}

fn fill_one(data: &mut [f64], mut st: Comp, mean: f64, tau0: f64) {
    for v in data.iter_mut() {
        fill_step(v, &mut st, mean, tau0);
    }
}

/// Computes deviation `kind` at averaging factor `m` from phase `x` (spacing `tau0` s).
///
/// Returns `None` when `m` is 0 or larger than [`Kind::max_m`] for this many samples.
pub fn deviation(kind: Kind, x: &[f64], tau0: f64, m: usize) -> Option<DevPoint> {
    if m == 0 || m > kind.max_m(x.len()) {
        return None;
    }
    let tau = m as f64 * tau0;
    // Each variance is its sum of squares over `k tau^2 n` (NIST SP 1065's normalisations).
    let mf = m as f64;
    let ((s, n), k) = match kind {
        Kind::Oadev => (sum_sq_second_diff(x, m, 1), 2.0),
        Kind::Adev => (sum_sq_second_diff(x, m, m), 2.0),
        Kind::Mdev | Kind::Tdev => (sum_sq_modified(x, m), 2.0 * mf * mf),
        Kind::Ohdev => (sum_sq_third_diff(x, m, 1), 6.0),
        Kind::Hdev => (sum_sq_third_diff(x, m, m), 6.0),
        Kind::Totdev => (sum_sq_total(x, m), 2.0),
    };
    let var = s / (k * tau * tau * n as f64);
    let dev = if kind == Kind::Tdev {
        tau / 3f64.sqrt() * var.sqrt()
    } else {
        var.sqrt()
    };
    Some(DevPoint { m, dev, n })
}

/// `Σ (x[i+2m] − 2x[i+m] + x[i])²` over `i = 0, s, 2s, …` with `i + 2m < N`, and the count.
fn sum_sq_second_diff(x: &[f64], m: usize, stride: usize) -> (f64, usize) {
    let n = (x.len() - 2 * m - 1) / stride + 1;
    if stride == 1 {
        (
            sq_second_diff(&x[..n], &x[m..m + n], &x[2 * m..2 * m + n]),
            n,
        )
    } else {
        let s = (0..n)
            .map(|k| {
                let i = k * stride;
                let d = x[i + 2 * m] - 2.0 * x[i + m] + x[i];
                d * d
            })
            .sum();
        (s, n)
    }
}

/// Independent accumulators of the portable [`sq_second_diff`] and of [`block_sum`] (four AVX2
/// vectors, so the additions' 4-cycle latency is not the limit).
const LANES: usize = 16;

/// `Σ_i (c[i] − 2b[i] + a[i])²` over equal-length slices.
///
/// Element `i` is accumulated in lane `i mod 16` of 16 independent accumulators, which are summed
/// pairwise at the end, then the tail terms are added. On x86-64 CPUs with AVX2 and FMA the lanes
/// run as four vectors of four and `d² + acc` is one fused multiply-add; elsewhere it is a
/// separate multiply and add. The two paths agree to about 10⁻¹⁵ relative, so on one CPU the
/// result is fixed, across CPUs it may differ in the last bits.
fn sq_second_diff(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let n = a.len().min(b.len()).min(c.len());
    let (a, b, c) = (&a[..n], &b[..n], &c[..n]);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX2 and FMA, checked just above.
            return unsafe { sq_second_diff_avx2(a, b, c) };
        }
    }
    sq_second_diff_portable(a, b, c)
}

/// [`sq_second_diff`] on equal-length slices, in plain Rust.
fn sq_second_diff_portable(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let full = a.len() - a.len() % LANES;
    let mut acc = [0.0f64; LANES];
    for ((pa, pb), pc) in a[..full]
        .chunks_exact(LANES)
        .zip(b[..full].chunks_exact(LANES))
        .zip(c[..full].chunks_exact(LANES))
    {
        for k in 0..LANES {
            let d = pc[k] - 2.0 * pb[k] + pa[k];
            acc[k] += d * d;
        }
    }
    sq_second_diff_finish(&mut acc, &a[full..], &b[full..], &c[full..])
}

/// The lanes of [`sq_second_diff`] summed pairwise, plus the tail terms.
fn sq_second_diff_finish(acc: &mut [f64], a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let mut tail = 0.0;
    for ((&va, &vb), &vc) in a.iter().zip(b).zip(c) {
        let d = vc - 2.0 * vb + va;
        tail += d * d;
    }
    let mut w = acc.len();
    while w > 1 {
        w /= 2;
        for k in 0..w {
            acc[k] += acc[k + w];
        }
    }
    acc[0] + tail
}

/// [`sq_second_diff`] on equal-length slices: four AVX2 vectors of four lanes, fused
/// multiply-add.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sq_second_diff_avx2(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_storeu_pd,
    };
    const L: usize = 16;
    let n = a.len();
    let full = n - n % L;
    let minus2 = _mm256_set1_pd(-2.0);
    let mut acc: [__m256d; 4] = [_mm256_setzero_pd(); 4];
    let mut i = 0;
    while i < full {
        for (v, s) in acc.iter_mut().enumerate() {
            let o = i + 4 * v;
            // SAFETY: o + 4 <= full <= n = a.len() = b.len() = c.len().
            let (xa, xb, xc) = unsafe {
                (
                    _mm256_loadu_pd(a.as_ptr().add(o)),
                    _mm256_loadu_pd(b.as_ptr().add(o)),
                    _mm256_loadu_pd(c.as_ptr().add(o)),
                )
            };
            let d = _mm256_add_pd(_mm256_fmadd_pd(minus2, xb, xc), xa);
            *s = _mm256_fmadd_pd(d, d, *s);
        }
        i += L;
    }
    let mut lanes = [0.0f64; L];
    for (v, s) in acc.iter().enumerate() {
        // SAFETY: lanes has room for 4 values at 4v (v < 4).
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr().add(4 * v), *s) };
    }
    sq_second_diff_finish(&mut lanes, &a[full..], &b[full..], &c[full..])
}

/// Samples per block of [`oadev_many`]'s tiled sweep (32 KiB of phase per stream).
pub const SWEEP_BLOCK: usize = 4096;

/// Blocks per unit of work (and per partial sum) of [`oadev_many`].
const CHUNK_BLOCKS: usize = 16;

/// Most partial sums (chunks × taus) [`oadev_many`] holds at once (8 MiB); more taus than this
/// allows are swept in groups.
const MAX_PARTIALS: usize = 1 << 20;

/// Overlapping Allan deviation at every `m` of `ms` in one tiled sweep, on `threads` workers.
/// Entries are `None` where `m` is invalid.
///
/// The phase is walked in blocks of [`SWEEP_BLOCK`] samples and, inside a block, every tau is
/// accumulated in ascending `m` while the block's streams are in cache. The term
/// `x[i+2m] − 2x[i+m] + x[i]` reads streams at offsets 0, m and 2m; for octave taus
/// (m = 2^k) the offset-2m stream of one tau is the offset-m stream of the next, so a block
/// reads K + 2 distinct streams for K taus (not 3K) from memory, each once, and the rest from
/// L1/L2. Other grids share the offset-0 stream and whatever offsets coincide.
///
/// Work is split into fixed chunks of 16 blocks taken by the workers in turn;
/// each chunk's sum per tau is kept and the chunks are added in order, so the result is the
/// same, to the last bit, for any thread count. Extra memory: one `f64` per (chunk, tau), at
/// most 8 MiB (no copy of `x`).
pub fn oadev_many(x: &[f64], tau0: f64, ms: &[usize], threads: usize) -> Vec<Option<DevPoint>> {
    let max_m = Kind::Oadev.max_m(x.len());
    let mut order: Vec<usize> = (0..ms.len())
        .filter(|&k| ms[k] >= 1 && ms[k] <= max_m)
        .collect();
    order.sort_by_key(|&k| ms[k]);
    let terms = |m: usize| x.len() - 2 * m;
    let sums = oadev_sums(x, ms, &order, threads, MAX_PARTIALS);
    ms.iter()
        .enumerate()
        .map(|(k, &m)| {
            if m < 1 || m > max_m {
                return None;
            }
            let n = terms(m);
            let tau = m as f64 * tau0;
            Some(DevPoint {
                m,
                dev: (sums[k] / (2.0 * tau * tau * n as f64)).sqrt(),
                n,
            })
        })
        .collect()
}

/// `Σ (x[i+2m] − 2x[i+m] + x[i])²` for `ms[k]`, `k` in `order` (valid, ascending `m`), at index
/// `k` of the result (0 elsewhere), holding at most `max_partials` chunk sums at once.
fn oadev_sums(
    x: &[f64],
    ms: &[usize],
    order: &[usize],
    threads: usize,
    max_partials: usize,
) -> Vec<f64> {
    let chunk = SWEEP_BLOCK * CHUNK_BLOCKS;
    let chunks = order
        .first()
        .map_or(0, |&k| (x.len() - 2 * ms[k]).div_ceil(chunk));
    let group = (max_partials / chunks.max(1)).max(1);
    let mut sums = vec![0.0f64; ms.len()];
    for g in order.chunks(group) {
        let gms: Vec<usize> = g.iter().map(|&k| ms[k]).collect();
        let partials = chunk_partials(x, &gms, chunks, threads);
        for (j, &k) in g.iter().enumerate() {
            sums[k] = partials.iter().map(|row| row[j]).sum();
        }
    }
    sums
}

/// The sum of squared second differences of every chunk (row) at every `m` of `ms` (ascending,
/// valid), the chunks taken in turn by `threads` workers.
fn chunk_partials(x: &[f64], ms: &[usize], chunks: usize, threads: usize) -> Vec<Vec<f64>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let c = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if c >= chunks {
                return done;
            }
            let mut row = vec![0.0f64; ms.len()];
            chunk_sums(x, ms, c * CHUNK_BLOCKS, &mut row);
            done.push((c, row));
        }
    };
    let threads = threads.clamp(1, chunks.max(1));
    let done: Vec<(usize, Vec<f64>)> = if threads == 1 {
        work()
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads).map(|_| spawn_or_run(s, work)).collect();
            handles.into_iter().flat_map(Task::join).collect()
        })
    };
    let mut rows = vec![Vec::new(); chunks];
    for (c, row) in done {
        rows[c] = row;
    }
    rows
}

/// Adds, for every `m` of `ms`, the squared second differences of the terms in blocks
/// `blk0 .. blk0 + CHUNK_BLOCKS` to `row`, block by block, ascending `m` inside a block.
///
/// Three octave taus `m, 2m, 4m` whose terms fill the whole block are summed in one pass
/// ([`octave_three`]), with exactly the bits of three [`sq_second_diff`] calls.
fn chunk_sums(x: &[f64], ms: &[usize], blk0: usize, row: &mut [f64]) {
    for blk in blk0..blk0 + CHUNK_BLOCKS {
        let lo = blk * SWEEP_BLOCK;
        let mut k = 0;
        while k < ms.len() {
            let m = ms[k];
            let hi = (lo + SWEEP_BLOCK).min(x.len() - 2 * m);
            if lo >= hi {
                break;
            }
            if ms.get(k + 1) == Some(&(2 * m))
                && ms.get(k + 2) == Some(&(4 * m))
                && lo + SWEEP_BLOCK + 8 * m <= x.len()
            {
                if let Some(s) = octave_three(&x[lo..lo + SWEEP_BLOCK + 8 * m], m) {
                    for (slot, v) in row[k..k + 3].iter_mut().zip(s) {
                        *slot += v;
                    }
                    k += 3;
                    continue;
                }
            }
            row[k] += sq_second_diff(&x[lo..hi], &x[lo + m..hi + m], &x[lo + 2 * m..hi + 2 * m]);
            k += 1;
        }
    }
}

/// [`sq_second_diff`] for `m`, `2m` and `4m` over the first [`SWEEP_BLOCK`] terms of `x`
/// (which holds `SWEEP_BLOCK + 8m` samples), in one pass that loads each of the five
/// streams `x[i]`, `x[i+m]`, `x[i+2m]`, `x[i+4m]`, `x[i+8m]` once (three calls load nine):
/// the same terms accumulated in the same lanes and order, so the same bits. `None` where
/// the CPU lacks AVX2 or FMA (the separate calls are then the portable ones).
fn octave_three(x: &[f64], m: usize) -> Option<[f64; 3]> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            assert!(x.len() >= SWEEP_BLOCK + 8 * m);
            // SAFETY: the CPU supports AVX2 and FMA (checked above), and `x` holds the
            // `SWEEP_BLOCK + 8m` samples the loads reach (asserted).
            return Some(unsafe { octave_three_avx2(x, m) });
        }
    }
    let _ = (x, m);
    None
}

/// [`octave_three`] with AVX2 and FMA: per tau the four accumulators of
/// [`sq_second_diff_avx2`], element `i` in lane `i mod 16`.
///
/// # Safety
/// The CPU must support AVX2 and FMA, and `x.len() >= SWEEP_BLOCK + 8m`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn octave_three_avx2(x: &[f64], m: usize) -> [f64; 3] {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_storeu_pd,
    };
    const L: usize = 16;
    let minus2 = _mm256_set1_pd(-2.0);
    let mut acc: [[__m256d; 4]; 3] = [[_mm256_setzero_pd(); 4]; 3];
    let p = x.as_ptr();
    let mut i = 0;
    while i < SWEEP_BLOCK {
        for v in 0..4 {
            let o = i + 4 * v;
            // SAFETY: o + 4 + 8m <= SWEEP_BLOCK + 8m <= x.len().
            let (x0, x1, x2, x4, x8) = unsafe {
                (
                    _mm256_loadu_pd(p.add(o)),
                    _mm256_loadu_pd(p.add(o + m)),
                    _mm256_loadu_pd(p.add(o + 2 * m)),
                    _mm256_loadu_pd(p.add(o + 4 * m)),
                    _mm256_loadu_pd(p.add(o + 8 * m)),
                )
            };
            for (a, (b, c)) in acc.iter_mut().zip([(x1, x2), (x2, x4), (x4, x8)]) {
                let d = _mm256_add_pd(_mm256_fmadd_pd(minus2, b, c), x0);
                a[v] = _mm256_fmadd_pd(d, d, a[v]);
            }
        }
        i += L;
    }
    acc.map(|a| {
        let mut lanes = [0.0f64; L];
        for (v, s) in a.iter().enumerate() {
            // SAFETY: lanes has room for 4 values at 4v (v < 4).
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr().add(4 * v), *s) };
        }
        sq_second_diff_finish(&mut lanes, &[], &[], &[])
    })
}

/// `Σ (x[i+3m] − 3x[i+2m] + 3x[i+m] − x[i])²` over `i = 0, s, 2s, …` with `i + 3m < N`.
fn sum_sq_third_diff(x: &[f64], m: usize, stride: usize) -> (f64, usize) {
    let n = (x.len() - 3 * m - 1) / stride + 1;
    if stride == 1 {
        let a = &x[..n];
        let b = &x[m..m + n];
        let c = &x[2 * m..2 * m + n];
        let d = &x[3 * m..3 * m + n];
        let mut acc = [0.0f64; 4];
        let mut k = 0;
        while k + 4 <= n {
            for (j, slot) in acc.iter_mut().enumerate() {
                let i = k + j;
                let v = d[i] - 3.0 * c[i] + 3.0 * b[i] - a[i];
                *slot += v * v;
            }
            k += 4;
        }
        let mut tail = 0.0;
        for i in k..n {
            let v = d[i] - 3.0 * c[i] + 3.0 * b[i] - a[i];
            tail += v * v;
        }
        ((acc[0] + acc[1]) + (acc[2] + acc[3]) + tail, n)
    } else {
        let s = (0..n)
            .map(|k| {
                let i = k * stride;
                let v = x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i];
                v * v
            })
            .sum();
        (s, n)
    }
}

/// `Σ_j (Σ_{i=j}^{j+m−1} d[i])²` with `d[i] = x[i+2m] − 2x[i+m] + x[i]`, `j = 0 ..= N − 3m`.
///
/// The window sum slides by adding `d[j+m]` and removing `d[j]`; it is recomputed exactly every
/// 1024 steps so rounding cannot accumulate over 10⁷ samples.
fn sum_sq_modified(x: &[f64], m: usize) -> (f64, usize) {
    let n = x.len() - 3 * m + 1;
    let d = |i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
    let window = |j: usize| (j..j + m).map(d).sum::<f64>();
    let mut w = window(0);
    let mut total = w * w;
    for j in 1..n {
        if j % 1024 == 0 {
            w = window(j);
        } else {
            w += d(j + m - 1) - d(j - 1);
        }
        total += w * w;
    }
    (total, n)
}

/// `Σ_{i=1}^{N−2} (x*[i−m] − 2x[i] + x*[i+m])²` with the reflected extension `x*`.
fn sum_sq_total(x: &[f64], m: usize) -> (f64, usize) {
    let len = x.len();
    let last = len - 1;
    let at = |k: isize| -> f64 {
        if k < 0 {
            2.0 * x[0] - x[(-k) as usize]
        } else if k as usize > last {
            2.0 * x[last] - x[2 * last - k as usize]
        } else {
            x[k as usize]
        }
    };
    let mi = m as isize;
    let s = (1..last as isize)
        .map(|i| {
            let d = at(i - mi) - 2.0 * x[i as usize] + at(i + mi);
            d * d
        })
        .sum();
    (s, len - 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_to_phase_integrates_and_removes_mean() {
        let mut y = vec![1.0, 3.0, 2.0, 6.0];
        rate_to_phase(&mut y, 0.5);
        // mean 3: residuals -2, 0, -1, 3; cumulative -2, -2, -3, 0; times 0.5.
        assert_eq!(y, vec![0.0, -1.0, -1.0, -1.5, 0.0]);
    }

    #[test]
    fn linear_phase_has_zero_deviation() {
        // A constant rate (linear phase) has no Allan-family deviation at all.
        let x: Vec<f64> = (0..200).map(|i| 3.0 + 0.25 * i as f64).collect();
        for kind in Kind::ALL {
            for m in [1, 2, 5, 13] {
                let p = deviation(kind, &x, 1.0, m).unwrap();
                assert!(p.dev.abs() < 1e-12, "{kind:?} m={m}: {}", p.dev);
            }
        }
    }

    #[test]
    fn quadratic_phase_closed_form() {
        // x = c·t² (a rate ramp): every second difference at spacing m is 2c·(mτ0)²,
        // so ADEV = OADEV = √2·c·τ and MDEV is the same (window of identical terms).
        let c = 0.3;
        let tau0 = 0.5;
        let x: Vec<f64> = (0..101).map(|i| c * (i as f64 * tau0).powi(2)).collect();
        for m in [1, 3, 7] {
            let tau = m as f64 * tau0;
            for kind in [Kind::Adev, Kind::Oadev, Kind::Mdev] {
                let p = deviation(kind, &x, tau0, m).unwrap();
                let want = 2f64.sqrt() * c * tau;
                assert!((p.dev - want).abs() < 1e-12 * want, "{kind:?} {m}");
            }
            // Hadamard is blind to a rate ramp.
            assert!(deviation(Kind::Ohdev, &x, tau0, m).unwrap().dev < 1e-9);
        }
    }

    #[test]
    fn counts_and_limits() {
        let x = vec![0.0; 11]; // N = 11 phase samples
        assert_eq!(deviation(Kind::Oadev, &x, 1.0, 2).unwrap().n, 7);
        assert_eq!(deviation(Kind::Adev, &x, 1.0, 3).unwrap().n, 2);
        assert_eq!(deviation(Kind::Mdev, &x, 1.0, 2).unwrap().n, 6);
        assert_eq!(deviation(Kind::Ohdev, &x, 1.0, 2).unwrap().n, 5);
        assert_eq!(deviation(Kind::Hdev, &x, 1.0, 2).unwrap().n, 3);
        assert_eq!(deviation(Kind::Totdev, &x, 1.0, 4).unwrap().n, 9);
        assert!(deviation(Kind::Oadev, &x, 1.0, 6).is_none());
        assert!(deviation(Kind::Hdev, &x, 1.0, 4).is_none());
        assert!(deviation(Kind::Oadev, &x, 1.0, 0).is_none());
        assert!(deviation(Kind::Totdev, &[1.0, 2.0], 1.0, 1).is_none());
    }

    /// The straightforward sequential integration (Neumaier mean, then one compensated running
    /// sum), as a reference for the blocked parallel one.
    fn sequential_phase(y: &[f64], tau0: f64) -> Vec<f64> {
        let neumaier = |s: f64, c: f64, v: f64| {
            let t = s + v;
            let e = if s.abs() >= v.abs() {
                (s - t) + v
            } else {
                (v - t) + s
            };
            (t, c + e)
        };
        let (s, c) = y.iter().fold((0.0, 0.0), |(s, c), &v| neumaier(s, c, v));
        let mean = if y.is_empty() {
            0.0
        } else {
            (s + c) / y.len() as f64
        };
        let mut out = vec![0.0];
        let (mut s, mut c) = (0.0, 0.0);
        for &v in y {
            (s, c) = neumaier(s, c, v - mean);
            out.push((s + c) * tau0);
        }
        out
    }

    /// A pseudo-random rate with a large bias and a random walk (a splitmix generator, so the
    /// test needs no crate).
    fn biased_rate(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        let mut walk = 0.0;
        (0..n)
            .map(|_| {
                state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = state;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                let u = (z ^ (z >> 31)) as f64 / u64::MAX as f64 - 0.5;
                walk += 1e-3 * u;
                250.0 + u + walk
            })
            .collect()
    }

    #[test]
    fn blocked_phase_matches_sequential_integration() {
        let b = PHASE_BLOCK;
        for n in [0, 1, 17, b - 1, b, b + 1, 4 * b, 4 * b + 3, 9 * b + 5] {
            let y = biased_rate(n, n as u64);
            let want = sequential_phase(&y, 0.01);
            let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            let mut first: Option<Vec<f64>> = None;
            for threads in [1, 2, 3] {
                let mut x = y.clone();
                rate_to_phase_threads(&mut x, 0.01, threads);
                assert_eq!(x.len(), n + 1);
                for (i, (a, w)) in x.iter().zip(&want).enumerate() {
                    assert!((a - w).abs() <= 1e-12 * scale, "n={n} t={threads} i={i}");
                }
                // The same bits for every thread count.
                match &first {
                    None => first = Some(x),
                    Some(f) => assert_eq!(f, &x, "n={n} threads={threads}"),
                }
            }
        }
    }

    #[test]
    fn blocked_phase_is_exact_on_integers() {
        // Integers whose sum is a multiple of n: the mean and every partial sum are exact, so
        // the blocked and the sequential integration must agree to the bit.
        for n in [5, PHASE_BLOCK, 6 * PHASE_BLOCK + 7] {
            let mut y: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1009) as f64).collect();
            let partial: f64 = y[..n - 1].iter().sum();
            y[n - 1] = (partial / n as f64).ceil() * n as f64 - partial;
            let want = sequential_phase(&y, 0.5);
            for threads in [1, 2, 3] {
                let mut x = y.clone();
                rate_to_phase_threads(&mut x, 0.5, threads);
                assert_eq!(x, want, "n={n} threads={threads}");
            }
            assert_eq!(*want.last().unwrap_or(&1.0), 0.0);
        }
    }

    #[test]
    fn simd_kernels_equal_portable_ones() {
        let y = biased_rate(1000, 7);
        let (a, b, c) = (&y[..977], &y[5..982], &y[10..987]);
        let naive: f64 = (0..977).map(|i| (c[i] - 2.0 * b[i] + a[i]).powi(2)).sum();
        let p = sq_second_diff_portable(a, b, c);
        assert!((p - naive).abs() <= 1e-12 * naive);
        let fast = sq_second_diff(a, b, c);
        assert!((fast - p).abs() <= 1e-14 * p, "{fast} {p}");
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX2 and FMA, checked just above.
            let v = unsafe { sq_second_diff_avx2(a, b, c) };
            assert!((v - p).abs() <= 1e-14 * p, "{v} {p}");
        }
        let naive: f64 = y.iter().map(|v| v - 200.0).sum();
        let q = block_sum_portable(&y[..999], 200.0);
        let want = naive - (y[999] - 200.0);
        assert!((q.total() - want).abs() <= 1e-12 * want.abs());
        assert_eq!(block_sum(&y[..999], 200.0), q);
    }

    #[test]
    fn vector_phase_fill_gives_the_bits_of_the_portable_one() {
        #[cfg(target_arch = "x86_64")]
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("note: no AVX2 here; the vector phase fill is not used");
        }
        for len in [0, 1, 3, 4, 5, 1000, 1003] {
            let y = biased_rate(4 * len, len as u64 + 11);
            let st =
                [(0.5, 1e-17), (-3.0, 0.0), (1e6, -2e-11), (0.0, 0.0)].map(|(s, c)| Comp { s, c });
            let mut a = y.clone();
            let mut b = y.clone();
            fn split(v: &mut [f64], len: usize) -> [&mut [f64]; FILL_LANES] {
                let mut it = v.chunks_mut(len.max(1));
                [(); FILL_LANES].map(|_| it.next().unwrap_or_default())
            }
            fill_four_portable(split(&mut a, len), st, 250.0, 0.01);
            fill_four(split(&mut b, len), st, 250.0, 0.01);
            assert_eq!(
                a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "len={len}"
            );
            // The fill did something: each block starts at its carried state.
            if len > 0 {
                assert_eq!(a[0], st[0].total() * 0.01);
                assert_eq!(a[len], st[1].total() * 0.01);
                assert_ne!(a, y);
            }
        }
    }

    /// The overlapping ADEV sum written out term by term, for `x` of length `n`.
    fn naive_oadev(x: &[f64], tau0: f64, m: usize) -> f64 {
        let n = x.len() - 2 * m;
        let s: f64 = (0..n)
            .map(|i| (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2))
            .sum();
        let tau = m as f64 * tau0;
        (s / (2.0 * tau * tau * n as f64)).sqrt()
    }

    #[test]
    fn three_octave_taus_in_one_pass_give_the_bits_of_three_calls() {
        let mut x = biased_rate(SWEEP_BLOCK + 8 * 3000 + 17, 5);
        rate_to_phase_threads(&mut x, 0.1, 1);
        let mut fused = 0;
        for m in [1, 2, 3, 7, 64, 1000, 3000] {
            let block = &x[..SWEEP_BLOCK + 8 * m];
            let Some(got) = octave_three(block, m) else {
                eprintln!("note: no AVX2 and FMA here; the three-tau pass is not used");
                return;
            };
            let one = |m: usize| {
                sq_second_diff(
                    &x[..SWEEP_BLOCK],
                    &x[m..SWEEP_BLOCK + m],
                    &x[2 * m..SWEEP_BLOCK + 2 * m],
                )
            };
            let want = [one(m), one(2 * m), one(4 * m)];
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "m={m}");
            fused += 1;
        }
        assert_eq!(fused, 7);
    }

    #[test]
    fn octave_sweep_matches_single_tau_kernel() {
        // An odd length spanning several chunks and a partial one.
        let len = 2 * SWEEP_BLOCK * CHUNK_BLOCKS + 3 * SWEEP_BLOCK + 1235;
        let mut x = biased_rate(len - 1, 3);
        rate_to_phase_threads(&mut x, 0.1, 1);
        let max_m = Kind::Oadev.max_m(len);
        let octave: Vec<usize> = std::iter::successors(Some(1usize), |m| Some(m * 2))
            .take_while(|&m| m <= max_m)
            .collect();
        let odd = vec![
            max_m,
            3,
            1,
            max_m - 1,
            7777,
            5,
            2 * SWEEP_BLOCK + 1,
            0,
            max_m + 1,
        ];
        for ms in [octave, odd] {
            let mut first = None;
            for threads in [1, 2, 3] {
                let many = oadev_many(&x, 0.1, &ms, threads);
                for (k, &m) in ms.iter().enumerate() {
                    let one = deviation(Kind::Oadev, &x, 0.1, m);
                    match (many[k], one) {
                        (Some(a), Some(b)) => {
                            assert_eq!((a.m, a.n), (b.m, b.n));
                            assert!((a.dev - b.dev).abs() <= 1e-12 * b.dev, "m={m}");
                            let naive = naive_oadev(&x, 0.1, m);
                            assert!((b.dev - naive).abs() <= 1e-12 * naive, "m={m}");
                        }
                        (a, b) => assert_eq!(a, b, "m={m}"),
                    }
                }
                // The same bits for every thread count.
                match &first {
                    None => first = Some(many),
                    Some(f) => assert_eq!(f, &many, "threads={threads}"),
                }
            }
        }
    }

    #[test]
    fn tau_groups_give_the_same_sums() {
        // With room for only a few partial sums the taus are swept in groups; every tau's sum
        // is the same chunk-ordered sum either way.
        let len = 3 * SWEEP_BLOCK * CHUNK_BLOCKS + 999;
        let mut x = biased_rate(len - 1, 11);
        rate_to_phase_threads(&mut x, 0.1, 1);
        let ms = [9000, 1, 2, 64, 4096, 40_000, 3, 98_000];
        let mut order: Vec<usize> = (0..ms.len()).collect();
        order.sort_by_key(|&k| ms[k]);
        let one = oadev_sums(&x, &ms, &order, 2, MAX_PARTIALS);
        for cap in [1, 5, 9] {
            assert_eq!(oadev_sums(&x, &ms, &order, 2, cap), one, "cap={cap}");
        }
        for (k, &m) in ms.iter().enumerate() {
            let want =
                naive_oadev(&x, 1.0, m).powi(2) * 2.0 * (m * m) as f64 * (len - 2 * m) as f64;
            assert!((one[k] - want).abs() <= 1e-12 * want, "m={m}");
        }
    }

    #[test]
    fn tiled_oadev_matches_single_tau_kernel() {
        let x: Vec<f64> = (0..50_000)
            .map(|i| ((i * 7919) % 1013) as f64 * 1e-3 + (i as f64).sqrt())
            .collect();
        let ms = [1, 3, 64, 5000, 9000, 30_000];
        for threads in [1, 2, 3] {
            let many = oadev_many(&x, 0.1, &ms, threads);
            for (k, &m) in ms.iter().enumerate() {
                let one = deviation(Kind::Oadev, &x, 0.1, m);
                match (many[k], one) {
                    (Some(a), Some(b)) => {
                        assert_eq!(a.n, b.n);
                        assert!((a.dev - b.dev).abs() <= 1e-12 * b.dev, "m={m}");
                    }
                    (a, b) => assert_eq!(a, b, "m={m}"),
                }
            }
        }
    }

    #[test]
    fn modified_sliding_sum_matches_direct() {
        // Long enough to cross the 1024-step resynchronisation.
        let x: Vec<f64> = (0..3000)
            .map(|i| ((i * 7919) % 1013) as f64 * 1e-3)
            .collect();
        let m = 5;
        let (s, n) = sum_sq_modified(&x, m);
        let direct: f64 = (0..n)
            .map(|j| {
                let w: f64 = (j..j + m)
                    .map(|i| x[i + 2 * m] - 2.0 * x[i + m] + x[i])
                    .sum();
                w * w
            })
            .sum();
        assert!((s - direct).abs() < 1e-12 * direct);
    }
}
