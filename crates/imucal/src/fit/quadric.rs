//! Algebraic ellipsoid fit: the quadric scatter matrix and Li & Griffiths' constrained solution.
//!
//! A quadric surface is `vᵀ d(x) = 0` with the design vector
//! `d = [x², y², z², 2yz, 2xz, 2xy, 2x, 2y, 2z, 1]` and coefficients
//! `v = [a, b, c, f, g, h, p, q, r, e]`, i.e. `xᵀ Q x + 2 uᵀ x + e = 0` with
//! `Q = [[a, h, g], [h, b, f], [g, f, c]]` and `u = [p, q, r]`.
//! The algebraic least-squares fit minimises `Σ (vᵀ dᵢ)² = vᵀ S v` with the 10×10 scatter matrix
//! `S = Σ dᵢ dᵢᵀ`. Li & Griffiths (2004) make the solution an ellipsoid by imposing
//! `k J − I² = 1` with `k = 4`, `I = a + b + c`, `J = ab + bc + ca − f² − g² − h²`
//! (a quadratic form `vᵀ C v`), which turns the fit into a generalised eigenproblem; this is
//! the fit Magneto uses.
//!
//! [`Scatter`] accumulates `S` in one streaming pass. Every entry of `S` is a power sum
//! `Σ xⁱ yʲ zᵏ` with `i + j + k ≤ 4`, so the accumulator keeps those 34 sums (and the count),
//! fewer than the 55 distinct entries of `S`, in lane-parallel form that the compiler
//! vectorises. Samples are shifted by a fixed `origin` first (for conditioning); the scale is
//! normalised after accumulation, which is exact because the sums are homogeneous.

use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen, Vector3};

use crate::core::mat3::{Mat3, Vec3};
use crate::error::{Error, Result};

/// Lanes of one vector register (four f64 with AVX2).
const W: usize = 4;
/// Samples gathered, shifted and transposed before one block of accumulation (a multiple of
/// [`W`]; small enough to stay in the L1 cache).
const BLOCK: usize = 256;
/// Power sums of degree 1 to 4 in three variables.
const SUMS: usize = 34;

/// Exponents `[i, j, k]` of the 34 monomials `xⁱ yʲ zᵏ` (degree 1 to 4), in accumulation order.
const EXPONENTS: [[u8; 3]; SUMS] = [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [2, 0, 0],
    [1, 1, 0],
    [1, 0, 1],
    [0, 2, 0],
    [0, 1, 1],
    [0, 0, 2],
    [3, 0, 0],
    [2, 1, 0],
    [2, 0, 1],
    [1, 2, 0],
    [1, 1, 1],
    [1, 0, 2],
    [0, 3, 0],
    [0, 2, 1],
    [0, 1, 2],
    [0, 0, 3],
    [4, 0, 0],
    [3, 1, 0],
    [3, 0, 1],
    [2, 2, 0],
    [2, 1, 1],
    [2, 0, 2],
    [1, 3, 0],
    [1, 2, 1],
    [1, 1, 2],
    [1, 0, 3],
    [0, 4, 0],
    [0, 3, 1],
    [0, 2, 2],
    [0, 1, 3],
    [0, 0, 4],
];

/// Exponents and constant factors of the design vector `d` (see the module docs).
const DESIGN: [([u8; 3], f64); 10] = [
    ([2, 0, 0], 1.0),
    ([0, 2, 0], 1.0),
    ([0, 0, 2], 1.0),
    ([0, 1, 1], 2.0),
    ([1, 0, 1], 2.0),
    ([1, 1, 0], 2.0),
    ([1, 0, 0], 2.0),
    ([0, 1, 0], 2.0),
    ([0, 0, 1], 2.0),
    ([0, 0, 0], 1.0),
];

type Lane = [f64; W];

/// Adds the lanes of each accumulator into `out` (pairwise, a fixed order).
#[inline(always)]
fn fold(acc: &[Lane], out: &mut [f64]) {
    for (o, a) in out.iter_mut().zip(acc) {
        *o += (a[0] + a[1]) + (a[2] + a[3]);
    }
}

/// Adds the 34 power sums of one block (shifted samples in SoA form) to `out`, in the order
/// of [`EXPONENTS`].
///
/// Four sweeps over the block, each with at most ten accumulators of `W` lanes, so that the
/// accumulators stay in vector registers (34 at once would not fit and would go through
/// memory on every sample). Each lane sums every `W`-th sample, each product of two monomials
/// is added with one fused multiply-add, so every build (portable or AVX2 + FMA) does the same
/// arithmetic and gets the same bits.
#[inline(always)]
fn block_sums(b: &[[f64; BLOCK]; 3], out: &mut [f64; SUMS]) {
    let (xs, _) = b[0].as_chunks::<W>();
    let (ys, _) = b[1].as_chunks::<W>();
    let (zs, _) = b[2].as_chunks::<W>();
    let lanes = || xs.iter().zip(ys).zip(zs).map(|((x, y), z)| (x, y, z));
    let mut a = [[0.0; W]; 9];
    for (x, y, z) in lanes() {
        for l in 0..W {
            let (x, y, z) = (x[l], y[l], z[l]);
            a[0][l] += x;
            a[1][l] += y;
            a[2][l] += z;
            a[3][l] = x.mul_add(x, a[3][l]);
            a[4][l] = x.mul_add(y, a[4][l]);
            a[5][l] = x.mul_add(z, a[5][l]);
            a[6][l] = y.mul_add(y, a[6][l]);
            a[7][l] = y.mul_add(z, a[7][l]);
            a[8][l] = z.mul_add(z, a[8][l]);
        }
    }
    fold(&a, &mut out[0..9]);
    let mut a = [[0.0; W]; 10];
    for (x, y, z) in lanes() {
        for l in 0..W {
            let (x, y, z) = (x[l], y[l], z[l]);
            let (xx, xy, xz, yy, yz, zz) = (x * x, x * y, x * z, y * y, y * z, z * z);
            a[0][l] = xx.mul_add(x, a[0][l]);
            a[1][l] = xx.mul_add(y, a[1][l]);
            a[2][l] = xx.mul_add(z, a[2][l]);
            a[3][l] = xy.mul_add(y, a[3][l]);
            a[4][l] = xy.mul_add(z, a[4][l]);
            a[5][l] = xz.mul_add(z, a[5][l]);
            a[6][l] = yy.mul_add(y, a[6][l]);
            a[7][l] = yy.mul_add(z, a[7][l]);
            a[8][l] = yz.mul_add(z, a[8][l]);
            a[9][l] = zz.mul_add(z, a[9][l]);
        }
    }
    fold(&a, &mut out[9..19]);
    let mut a = [[0.0; W]; 8];
    for (x, y, z) in lanes() {
        for l in 0..W {
            let (x, y, z) = (x[l], y[l], z[l]);
            let (xx, xy, xz, yy, yz, zz) = (x * x, x * y, x * z, y * y, y * z, z * z);
            a[0][l] = xx.mul_add(xx, a[0][l]);
            a[1][l] = xx.mul_add(xy, a[1][l]);
            a[2][l] = xx.mul_add(xz, a[2][l]);
            a[3][l] = xx.mul_add(yy, a[3][l]);
            a[4][l] = xx.mul_add(yz, a[4][l]);
            a[5][l] = xx.mul_add(zz, a[5][l]);
            a[6][l] = xy.mul_add(yy, a[6][l]);
            a[7][l] = xy.mul_add(yz, a[7][l]);
        }
    }
    fold(&a, &mut out[19..27]);
    let mut a = [[0.0; W]; 7];
    for (x, y, z) in lanes() {
        for l in 0..W {
            let (x, y, z) = (x[l], y[l], z[l]);
            let (xy, xz, yy, yz, zz) = (x * y, x * z, y * y, y * z, z * z);
            a[0][l] = xy.mul_add(zz, a[0][l]);
            a[1][l] = xz.mul_add(zz, a[1][l]);
            a[2][l] = yy.mul_add(yy, a[2][l]);
            a[3][l] = yy.mul_add(yz, a[3][l]);
            a[4][l] = yy.mul_add(zz, a[4][l]);
            a[5][l] = yz.mul_add(zz, a[5][l]);
            a[6][l] = zz.mul_add(zz, a[6][l]);
        }
    }
    fold(&a, &mut out[27..34]);
}

/// [`block_sums`] with AVX2 and FMA intrinsics: the same arithmetic in the same order (lane
/// `l` of each accumulator sums samples `l, l + 4, …`, the same products, the same fused
/// multiply-adds), so the result is bit for bit the portable one's.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn block_sums_avx2(b: &[[f64; BLOCK]; 3], out: &mut [f64; SUMS]) {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_mul_pd,
    };
    use std::arch::x86_64::{_mm256_setzero_pd, _mm256_storeu_pd};
    let [xs, ys, zs] = b;
    let load = |s: &[f64; BLOCK], i: usize| -> __m256d {
        // SAFETY: `i + W <= BLOCK` (the loops below step `i` by `W` up to `BLOCK`), so the
        // four lanes read lie inside `s`; loadu has no alignment requirement.
        unsafe { _mm256_loadu_pd(s.as_ptr().add(i)) }
    };
    let fold_into = |acc: &[__m256d], out: &mut [f64]| {
        for (o, a) in out.iter_mut().zip(acc) {
            let mut l = [0.0; W];
            // SAFETY: `l` holds four f64, as many as one vector; storeu needs no alignment.
            unsafe { _mm256_storeu_pd(l.as_mut_ptr(), *a) };
            *o += (l[0] + l[1]) + (l[2] + l[3]);
        }
    };
    let (add, mul, fma) = (_mm256_add_pd, _mm256_mul_pd, _mm256_fmadd_pd);
    let mut a = [_mm256_setzero_pd(); 9];
    for i in (0..BLOCK).step_by(W) {
        let (x, y, z) = (load(xs, i), load(ys, i), load(zs, i));
        a[0] = add(a[0], x);
        a[1] = add(a[1], y);
        a[2] = add(a[2], z);
        a[3] = fma(x, x, a[3]);
        a[4] = fma(x, y, a[4]);
        a[5] = fma(x, z, a[5]);
        a[6] = fma(y, y, a[6]);
        a[7] = fma(y, z, a[7]);
        a[8] = fma(z, z, a[8]);
    }
    fold_into(&a, &mut out[0..9]);
    let mut a = [_mm256_setzero_pd(); 10];
    for i in (0..BLOCK).step_by(W) {
        let (x, y, z) = (load(xs, i), load(ys, i), load(zs, i));
        let (xx, xy, xz) = (mul(x, x), mul(x, y), mul(x, z));
        a[0] = fma(xx, x, a[0]);
        a[1] = fma(xx, y, a[1]);
        a[2] = fma(xx, z, a[2]);
        a[3] = fma(xy, y, a[3]);
        a[4] = fma(xy, z, a[4]);
        a[5] = fma(xz, z, a[5]);
        let (yy, yz, zz) = (mul(y, y), mul(y, z), mul(z, z));
        a[6] = fma(yy, y, a[6]);
        a[7] = fma(yy, z, a[7]);
        a[8] = fma(yz, z, a[8]);
        a[9] = fma(zz, z, a[9]);
    }
    fold_into(&a, &mut out[9..19]);
    let mut a = [_mm256_setzero_pd(); 8];
    for i in (0..BLOCK).step_by(W) {
        let (x, y, z) = (load(xs, i), load(ys, i), load(zs, i));
        let (xx, xy) = (mul(x, x), mul(x, y));
        a[0] = fma(xx, xx, a[0]);
        a[1] = fma(xx, xy, a[1]);
        a[2] = fma(xx, mul(x, z), a[2]);
        a[3] = fma(xx, mul(y, y), a[3]);
        a[4] = fma(xx, mul(y, z), a[4]);
        a[5] = fma(xx, mul(z, z), a[5]);
        a[6] = fma(xy, mul(y, y), a[6]);
        a[7] = fma(xy, mul(y, z), a[7]);
    }
    fold_into(&a, &mut out[19..27]);
    let mut a = [_mm256_setzero_pd(); 7];
    for i in (0..BLOCK).step_by(W) {
        let (x, y, z) = (load(xs, i), load(ys, i), load(zs, i));
        let (yy, yz, zz) = (mul(y, y), mul(y, z), mul(z, z));
        a[0] = fma(mul(x, y), zz, a[0]);
        a[1] = fma(mul(x, z), zz, a[1]);
        a[2] = fma(yy, yy, a[2]);
        a[3] = fma(yy, yz, a[3]);
        a[4] = fma(yy, zz, a[4]);
        a[5] = fma(yz, zz, a[5]);
        a[6] = fma(zz, zz, a[6]);
    }
    fold_into(&a, &mut out[27..34]);
}

/// Shifts one block of samples by `o` into the coordinate-major block, with AVX2: three
/// loads and six shuffles per four samples instead of twelve scalar moves.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn transpose_avx2(samples: &[Vec3; BLOCK], o: Vec3, block: &mut [[f64; BLOCK]; 3]) {
    use std::arch::x86_64::{
        _mm256_loadu_pd, _mm256_permute2f128_pd, _mm256_set1_pd, _mm256_shuffle_pd,
        _mm256_storeu_pd, _mm256_sub_pd,
    };
    let flat = samples.as_flattened();
    let (ox, oy, oz) = (
        _mm256_set1_pd(o[0]),
        _mm256_set1_pd(o[1]),
        _mm256_set1_pd(o[2]),
    );
    let [bx, by, bz] = block;
    for k in 0..BLOCK / W {
        // SAFETY: `flat` holds 3·BLOCK values and `12k + 12 <= 3·BLOCK`; each block row holds
        // BLOCK values and `4k + 4 <= BLOCK`. loadu/storeu need no alignment.
        unsafe {
            let p = flat.as_ptr().add(12 * k);
            // a = x0 y0 z0 x1, b = y1 z1 x2 y2, c = z2 x3 y3 z3.
            let (a, b, c) = (
                _mm256_loadu_pd(p),
                _mm256_loadu_pd(p.add(4)),
                _mm256_loadu_pd(p.add(8)),
            );
            let lo = _mm256_permute2f128_pd::<0x30>(a, b); // x0 y0 x2 y2
            let mid = _mm256_permute2f128_pd::<0x21>(a, c); // z0 x1 z2 x3
            let hi = _mm256_permute2f128_pd::<0x30>(b, c); // y1 z1 y3 z3
            let x = _mm256_shuffle_pd::<0b1010>(lo, mid);
            let y = _mm256_shuffle_pd::<0b0101>(lo, hi);
            let z = _mm256_shuffle_pd::<0b1010>(mid, hi);
            _mm256_storeu_pd(bx.as_mut_ptr().add(W * k), _mm256_sub_pd(x, ox));
            _mm256_storeu_pd(by.as_mut_ptr().add(W * k), _mm256_sub_pd(y, oy));
            _mm256_storeu_pd(bz.as_mut_ptr().add(W * k), _mm256_sub_pd(z, oz));
        }
    }
}

/// Asks the CPU to start loading `vs` into cache (so the next block's memory traffic overlaps
/// this block's arithmetic). A hint only: no effect on results.
#[cfg(target_arch = "x86_64")]
fn prefetch(vs: &[Vec3]) {
    use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
    let flat = vs.as_flattened();
    for k in (0..flat.len()).step_by(8) {
        // SAFETY: `k < flat.len()`, so the address is inside `vs`; prefetching never faults.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(flat.as_ptr().add(k).cast()) };
    }
}

/// Streaming accumulator of the quadric scatter matrix `S = Σ d(x − origin) d(x − origin)ᵀ`.
///
/// `push` one sample at a time (from a row iterator) or `extend` a slice (faster). Samples are
/// gathered into blocks of 256 and accumulated block by block, so the sums are the same
/// whichever way the samples arrive. Units: whatever the samples are in; the fitted ellipsoid
/// is in the same units.
#[derive(Debug, Clone)]
pub struct Scatter {
    origin: Vec3,
    /// Samples whose blocks have been accumulated into `sums`.
    count: u64,
    sums: [f64; SUMS],
    /// The current block: shifted samples by coordinate, `len` of them filled.
    block: Box<[[f64; BLOCK]; 3]>,
    len: usize,
}

impl Scatter {
    /// An empty accumulator whose samples are shifted by `origin` (any point near the data's
    /// centre; the first sample will do for a stream).
    pub fn new(origin: Vec3) -> Scatter {
        Scatter {
            origin,
            count: 0,
            sums: [0.0; SUMS],
            block: Box::new([[0.0; BLOCK]; 3]),
            len: 0,
        }
    }

    /// The shift applied to every sample.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// Samples accumulated.
    pub fn count(&self) -> u64 {
        self.count + self.len as u64
    }

    /// Accumulates the full block.
    fn flush(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX2 and FMA, checked just above.
            unsafe { block_sums_avx2(&self.block, &mut self.sums) };
            self.count += BLOCK as u64;
            self.len = 0;
            return;
        }
        block_sums(&self.block, &mut self.sums);
        self.count += BLOCK as u64;
        self.len = 0;
    }

    /// Adds one sample.
    #[inline]
    pub fn push(&mut self, v: Vec3) {
        for (c, (x, o)) in self.block.iter_mut().zip(v.iter().zip(self.origin)) {
            c[self.len] = x - o;
        }
        self.len += 1;
        if self.len == BLOCK {
            self.flush();
        }
    }

    /// Copies `vs` (at most the room left in the block) into the block, shifted.
    fn fill(&mut self, vs: &[Vec3]) {
        let o = self.origin;
        let at = self.len;
        let [bx, by, bz] = &mut *self.block;
        for (k, v) in vs.iter().enumerate() {
            bx[at + k] = v[0] - o[0];
            by[at + k] = v[1] - o[1];
            bz[at + k] = v[2] - o[2];
        }
        self.len += vs.len();
        if self.len == BLOCK {
            self.flush();
        }
    }

    /// Adds every sample of a slice (on x86-64 with AVX2 the blocks are transposed and
    /// accumulated four lanes wide; the arithmetic, and so the result, is the same as the
    /// portable path's).
    pub fn extend(&mut self, samples: &[Vec3]) {
        let mut rest = samples;
        if self.len > 0 {
            let (now, later) = rest.split_at((BLOCK - self.len).min(rest.len()));
            self.fill(now);
            rest = later;
        }
        let mut blocks = rest.chunks_exact(BLOCK);
        for (i, blk) in (&mut blocks).enumerate() {
            // The block index only picks the block to prefetch on x86-64.
            #[cfg(not(target_arch = "x86_64"))]
            let _ = i;
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let blk: &[Vec3; BLOCK] = blk.try_into().expect("chunks_exact gives BLOCK");
                // SAFETY: the CPU supports AVX2, checked just above.
                unsafe { transpose_avx2(blk, self.origin, &mut self.block) };
                if let Some(next) = rest.get((i + 1) * BLOCK..(i + 2) * BLOCK) {
                    prefetch(next);
                }
                self.len = BLOCK;
                self.flush();
                continue;
            }
            self.fill(blk);
        }
        self.fill(blocks.remainder());
    }

    /// Merges another accumulator with the same origin (for parallel accumulation).
    pub fn merge(&mut self, other: &Scatter) {
        assert_eq!(self.origin, other.origin, "scatter origins differ");
        for (a, b) in self.sums.iter_mut().zip(other.sums.iter()) {
            *a += b;
        }
        self.count += other.count;
        for l in 0..other.len {
            self.push([
                other.block[0][l] + other.origin[0],
                other.block[1][l] + other.origin[1],
                other.block[2][l] + other.origin[2],
            ]);
        }
    }

    /// The power sums `Σ xⁱ yʲ zᵏ` by exponent (including pending samples), and the count.
    fn power_sums(&self) -> (Vec<([u8; 3], f64)>, f64) {
        let mut sums = self.sums;
        if self.len > 0 {
            // The partial block, zero-padded: a zero sample adds nothing to any power sum.
            let mut tail = self.block.clone();
            for c in tail.iter_mut() {
                c[self.len..].fill(0.0);
            }
            block_sums(&tail, &mut sums);
        }
        let out = EXPONENTS.iter().copied().zip(sums).collect();
        (out, self.count() as f64)
    }

    /// Mean (sample units) and covariance (`1/N` denominator, squared sample units) of the
    /// samples, from the power sums of degree one and two.
    pub fn moments(&self) -> (Vec3, Mat3) {
        let (sums, n) = self.power_sums();
        let get = |e: [u8; 3]| sums.iter().find(|(k, _)| *k == e).map_or(0.0, |(_, s)| *s) / n;
        let m = [get([1, 0, 0]), get([0, 1, 0]), get([0, 0, 1])];
        let mut cov = [[0.0; 3]; 3];
        for (i, row) in cov.iter_mut().enumerate() {
            for (j, c) in row.iter_mut().enumerate() {
                let mut e = [0u8; 3];
                e[i] += 1;
                e[j] += 1;
                *c = get(e) - m[i] * m[j];
            }
        }
        let o = self.origin;
        ([o[0] + m[0], o[1] + m[1], o[2] + m[2]], cov)
    }

    /// The 10×10 scatter matrix in coordinates `(x − origin) / scale`.
    pub fn matrix(&self, scale: f64) -> DMatrix<f64> {
        let (sums, n) = self.power_sums();
        let lookup = |e: [u8; 3]| -> f64 {
            if e == [0, 0, 0] {
                return n;
            }
            let deg = i32::from(e[0] + e[1] + e[2]);
            let s = sums.iter().find(|(k, _)| *k == e).map_or(0.0, |(_, s)| *s);
            s / scale.powi(deg)
        };
        DMatrix::from_fn(10, 10, |i, j| {
            let (ei, ci) = DESIGN[i];
            let (ej, cj) = DESIGN[j];
            ci * cj * lookup([ei[0] + ej[0], ei[1] + ej[1], ei[2] + ej[2]])
        })
    }

    /// RMS distance of the samples from the origin (the natural scale of the data).
    pub fn rms_radius(&self) -> f64 {
        let (sums, n) = self.power_sums();
        let sq: f64 = sums
            .iter()
            .filter(|(e, _)| matches!(e, [2, 0, 0] | [0, 2, 0] | [0, 0, 2]))
            .map(|(_, s)| s)
            .sum();
        (sq / n).sqrt()
    }
}

/// Which quadric family the algebraic fit solves for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuadricShape {
    /// `a = b = c = 1`, no cross terms: a sphere (Kåsa's fit).
    Sphere,
    /// No cross terms (`f = g = h = 0`): an axis-aligned ellipsoid.
    Diagonal,
    /// The general ellipsoid.
    General,
}

/// An ellipsoid `(x − centre)ᵀ Q (x − centre) = 1` as a centre and the symmetric square root
/// `A = Q^½`, so that `|A (x − centre)| = 1` on the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Centre, in sample units.
    pub centre: Vec3,
    /// Symmetric positive-definite `A` with `AᵀA = Q`, in 1/sample units.
    pub matrix: Mat3,
}

/// Solves the algebraic fit for `shape` from an accumulated scatter matrix.
///
/// The accumulated sums are rescaled by their RMS radius first (exact, and it makes the
/// problem well conditioned). Fails with [`Error::Degenerate`] when the samples cannot
/// determine a unique ellipsoid (too few, coplanar, or the best quadric is not an ellipsoid).
pub fn fit(scatter: &Scatter, shape: QuadricShape) -> Result<Ellipsoid> {
    let scale = scatter.rms_radius();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::Degenerate(
            "all samples are identical: the algebraic fit needs samples spread over the \
             whole sphere of orientations; rotate the sensor through every orientation"
                .into(),
        ));
    }
    let s = scatter.matrix(scale);
    let not_determined = || {
        Error::Degenerate(
            "the samples do not determine an ellipsoid (they lie on a plane, a line or too \
             few points); record a tumble that turns the sensor through all orientations"
                .into(),
        )
    };
    // Free quadratic coefficients per shape and the constraint on them.
    let (quad_idx, constraint): (Vec<usize>, DMatrix<f64>) = match shape {
        QuadricShape::Sphere => (vec![], DMatrix::zeros(0, 0)),
        QuadricShape::Diagonal => (
            vec![0, 1, 2],
            DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0, -1.0]),
        ),
        QuadricShape::General => {
            let mut c = DMatrix::zeros(6, 6);
            for i in 0..3 {
                for j in 0..3 {
                    c[(i, j)] = if i == j { -1.0 } else { 1.0 };
                }
                c[(i + 3, i + 3)] = -4.0;
            }
            (vec![0, 1, 2, 3, 4, 5], c)
        }
    };
    let lin_idx = [6usize, 7, 8, 9];
    let s22 = s.select_rows(&lin_idx).select_columns(&lin_idx);
    let s22_chol = s22.clone().cholesky().ok_or_else(not_determined)?;
    let v1: DVector<f64> = if quad_idx.is_empty() {
        DVector::from_column_slice(&[1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    } else {
        let s11 = s.select_rows(&quad_idx).select_columns(&quad_idx);
        let s21 = s.select_rows(&lin_idx).select_columns(&quad_idx);
        let reduced = &s11 - s21.transpose() * s22_chol.solve(&s21);
        let reduced = (&reduced + reduced.transpose()) * 0.5;
        let v = constrained_minimiser(&reduced, &constraint).ok_or_else(not_determined)?;
        let mut full = DVector::zeros(6);
        for (k, &i) in quad_idx.iter().enumerate() {
            full[i] = v[k];
        }
        full
    };
    let quad6 = [0usize, 1, 2, 3, 4, 5];
    let s21 = s.select_rows(&lin_idx).select_columns(&quad6);
    let v2 = -s22_chol.solve(&(s21 * &v1));
    let (a, b, c, f, g, h) = (v1[0], v1[1], v1[2], v1[3], v1[4], v1[5]);
    let mut q = Matrix3::new(a, h, g, h, b, f, g, f, c);
    let mut u = Vector3::new(v2[0], v2[1], v2[2]);
    let mut e = v2[3];
    if q.trace() < 0.0 {
        q = -q;
        u = -u;
        e = -e;
    }
    let not_ellipsoid = || {
        Error::Degenerate(
            "the best-fitting quadric is not an ellipsoid: the samples do not cover enough \
             orientations; record a tumble that turns every axis of the sensor up and down"
                .into(),
        )
    };
    let q_chol = q.cholesky().ok_or_else(not_ellipsoid)?;
    let centre = -q_chol.solve(&u);
    let k2 = (centre.transpose() * q * centre)[(0, 0)] - e;
    if !(k2.is_finite() && k2 > 0.0) {
        return Err(not_ellipsoid());
    }
    let eig = SymmetricEigen::new(q / k2);
    if eig.eigenvalues.iter().any(|l| *l <= 0.0) {
        return Err(not_ellipsoid());
    }
    let sqrt_q = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt))
        * eig.eigenvectors.transpose();
    let o = scatter.origin();
    let mut matrix = [[0.0; 3]; 3];
    for (i, row) in matrix.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = 0.5 * (sqrt_q[(i, j)] + sqrt_q[(j, i)]) / scale;
        }
    }
    Ok(Ellipsoid {
        centre: [
            o[0] + scale * centre[0],
            o[1] + scale * centre[1],
            o[2] + scale * centre[2],
        ],
        matrix,
    })
}

/// The `v` minimising `vᵀ T v` subject to `vᵀ C v = 1` (C with one positive eigenvalue), or
/// `None` when the data leave it undetermined.
///
/// `T` (symmetric positive semi-definite) has a null vector exactly when the samples lie on a
/// quadric without error; one null vector is that quadric (if it satisfies the constraint's
/// sign), more than one means the samples do not determine it. Otherwise, with `T = L Lᵀ`,
/// `w = Lᵀ v` is an eigenvector of the symmetric `L⁻¹ C L⁻ᵀ`, whose single positive
/// eigenvalue (Sylvester's law of inertia) belongs to the solution.
fn constrained_minimiser(t: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DVector<f64>> {
    let eig_t = SymmetricEigen::new(t.clone());
    let top = eig_t.eigenvalues.amax();
    if !(top.is_finite() && top > 0.0) {
        return None;
    }
    let null: Vec<usize> = (0..t.nrows())
        .filter(|&i| eig_t.eigenvalues[i] < 1e-12 * top)
        .collect();
    match null.len() {
        0 => {}
        1 => {
            let v = eig_t.eigenvectors.column(null[0]).into_owned();
            return ((v.transpose() * c * &v)[(0, 0)] > 0.0).then_some(v);
        }
        _ => return None,
    }
    let l = t.clone().cholesky()?.l();
    let linv = l.try_inverse()?;
    let m = &linv * c * linv.transpose();
    let m = (&m + m.transpose()) * 0.5;
    let eig = SymmetricEigen::new(m);
    let (best, top) = eig
        .eigenvalues
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    if top <= 0.0 {
        return None;
    }
    Some(linv.transpose() * eig.eigenvectors.column(best))
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// Points exactly on a known ellipsoid: every shape that contains it must return it.
    fn on_ellipsoid(a: &Mat3, c: Vec3, n: usize) -> Vec<Vec3> {
        let inv = crate::core::mat3::inverse(a).unwrap();
        // Fibonacci sphere: deterministic, even coverage.
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = i as f64 * 2.399_963_229_728_653;
                let u = [r * phi.cos(), r * phi.sin(), z];
                crate::core::mat3::add(crate::core::mat3::mul_vec(&inv, u), c)
            })
            .collect()
    }

    #[test]
    fn exact_points_give_exact_ellipsoids() {
        let cases: [(Mat3, QuadricShape); 3] = [
            (
                [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]],
                QuadricShape::Sphere,
            ),
            (
                [[0.9, 0.0, 0.0], [0.0, 1.2, 0.0], [0.0, 0.0, 1.05]],
                QuadricShape::Diagonal,
            ),
            (
                [[1.1, 0.05, -0.02], [0.05, 0.9, 0.03], [-0.02, 0.03, 1.0]],
                QuadricShape::General,
            ),
        ];
        for (a, shape) in cases {
            let c = [120.0, -40.0, 300.0];
            let a: Mat3 = a.map(|r| r.map(|x| x / 400.0));
            let pts = on_ellipsoid(&a, c, 500);
            let mut sc = Scatter::new(pts[0]);
            sc.extend(&pts[..123]);
            for p in &pts[123..] {
                sc.push(*p);
            }
            assert_eq!(sc.count(), 500);
            let e = fit(&sc, shape).unwrap();
            for i in 0..3 {
                assert!(
                    (e.centre[i] - c[i]).abs() < 1e-8,
                    "{shape:?} {:?}",
                    e.centre
                );
                for j in 0..3 {
                    assert!(
                        (e.matrix[i][j] - a[i][j]).abs() < 1e-12,
                        "{shape:?} {:?}",
                        e.matrix
                    );
                }
            }
        }
    }

    #[test]
    fn merge_equals_single_pass() {
        let a = [[0.01, 0.0, 0.0], [0.0, 0.011, 0.0], [0.0, 0.0, 0.009]];
        let pts = on_ellipsoid(&a, [3.0, 2.0, 1.0], 101);
        let mut one = Scatter::new([0.0; 3]);
        one.extend(&pts);
        let mut left = Scatter::new([0.0; 3]);
        left.extend(&pts[..37]);
        let mut right = Scatter::new([0.0; 3]);
        right.extend(&pts[37..]);
        left.merge(&right);
        let (m1, m2) = (one.matrix(1.0), left.matrix(1.0));
        assert!((&m1 - &m2).amax() <= 1e-12 * m1.amax());
    }

    /// `extend` (vector lanes, AVX2 where available) and `push` (one sample at a time, the
    /// portable path) accumulate the same sums.
    #[test]
    fn extend_equals_push() {
        let a = [
            [0.002, 0.0001, 0.0],
            [0.0001, 0.0021, 0.0],
            [0.0, 0.0, 0.0019],
        ];
        let pts = on_ellipsoid(&a, [30.0, -20.0, 10.0], 1003);
        let mut fast = Scatter::new(pts[0]);
        fast.extend(&pts);
        let mut slow = Scatter::new(pts[0]);
        for p in &pts {
            slow.push(*p);
        }
        // Both go through the same blocks, so the sums agree to the bit.
        assert_eq!(fast.matrix(500.0), slow.matrix(500.0));
        assert_eq!(fast.count(), 1003);
        let mut split = Scatter::new(pts[0]);
        split.extend(&pts[..100]);
        split.extend(&pts[100..700]);
        split.extend(&pts[700..]);
        assert_eq!(fast.matrix(500.0), split.matrix(500.0));
    }

    /// The power sums against `Σ xⁱ yʲ zᵏ` evaluated term by term with `powi`.
    #[test]
    fn power_sums_match_direct_evaluation() {
        let a = [[0.01, 0.001, 0.0], [0.001, 0.012, 0.0], [0.0, 0.0, 0.009]];
        let pts = on_ellipsoid(&a, [7.0, -3.0, 2.0], 1003);
        let origin = [6.5, -2.0, 1.0];
        let mut sc = Scatter::new(origin);
        sc.extend(&pts);
        let (sums, n) = sc.power_sums();
        assert_eq!(n, 1003.0);
        for (e, got) in sums {
            let want: f64 = pts
                .iter()
                .map(|p| {
                    let d = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
                    (0..3).map(|k| d[k].powi(e[k].into())).product::<f64>()
                })
                .sum();
            let scale: f64 = pts
                .iter()
                .map(|p| {
                    let d = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
                    (0..3)
                        .map(|k| d[k].abs().powi(e[k].into()))
                        .product::<f64>()
                })
                .sum();
            assert!(
                (got - want).abs() <= 1e-13 * scale,
                "{e:?}: {got} vs {want}"
            );
        }
    }

    /// The AVX2 kernel and the portable one agree to the bit on an arbitrary block.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_kernel_equals_portable() {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            eprintln!("no AVX2+FMA on this CPU: nothing to compare");
            return;
        }
        let mut state: u64 = 12345;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2000.0 - 1000.0
        };
        let samples: Vec<Vec3> = (0..BLOCK).map(|_| [next(), next(), next()]).collect();
        let origin = [3.0, -5.0, 11.0];
        let mut fast_block = [[0.0; BLOCK]; 3];
        let blk: &[Vec3; BLOCK] = samples.as_slice().try_into().unwrap();
        // SAFETY: AVX2 and FMA are present, checked above.
        unsafe { transpose_avx2(blk, origin, &mut fast_block) };
        let mut slow_block = [[0.0; BLOCK]; 3];
        for (k, v) in samples.iter().enumerate() {
            for c in 0..3 {
                slow_block[c][k] = v[c] - origin[c];
            }
        }
        assert_eq!(fast_block, slow_block);
        let (mut fast, mut slow) = ([0.0; SUMS], [0.0; SUMS]);
        // SAFETY: as above.
        unsafe { block_sums_avx2(&fast_block, &mut fast) };
        block_sums(&slow_block, &mut slow);
        assert_eq!(fast, slow);
    }

    #[test]
    fn coplanar_samples_are_degenerate() {
        let pts: Vec<Vec3> = (0..100)
            .map(|i| {
                let t = i as f64 * 0.1;
                [t.cos(), t.sin(), 0.0]
            })
            .collect();
        let mut sc = Scatter::new([0.0; 3]);
        sc.extend(&pts);
        assert!(matches!(
            fit(&sc, QuadricShape::General),
            Err(Error::Degenerate(_))
        ));
    }
}
