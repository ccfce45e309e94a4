//! The radial residual of an ellipsoid fit and its normal equations, in one pass.
//!
//! The solvers work in frame coordinates `u = (x − o)/s` (origin `o` near the centre, scale `s`
//! the RMS radius, so the numbers are of order one). A unit-sphere solution is a symmetric
//! `a` and a centre `b` in those coordinates; sample `x` has the residual
//!
//! ```text
//! r = |a d| − 1,   d = u − b = (x − c)/s,   c = o + s·b
//! ```
//!
//! With `y = a d` and `w = y/|y|`, the gradient is `∂r/∂a_kk = w_k d_k`, `∂r/∂a_kl = w_k d_l +
//! w_l d_k` (an off-diagonal entry appears twice in the symmetric `a`) and `∂r/∂b = −a w`.
//! The parameter vector `θ` of each model holds its free entries of `a`, then `b`
//! ([`super::model`]). [`normal`] accumulates `JᵀJ`, `Jᵀr`, `Σ r²` and `Σ r` over all samples
//! without storing the Jacobian, on every core, with an AVX2 + FMA kernel for the full model
//! where the CPU has one.

use super::lm::{Normal, Sums};
use super::model::{unpack, Model};
use super::parallel::par_sum;
use crate::core::mat3::{self, Mat3, Vec3};

/// The solution being evaluated, ready for the per-sample arithmetic.
#[derive(Debug, Clone, Copy)]
struct Point {
    a: Mat3,
    /// The centre in input units, `o + s·b`.
    c: Vec3,
    /// `1/s`.
    inv_s: f64,
}

/// The residual of `x` and its gradient with respect to `θ` (`P` = 4, 6 or 9 parameters).
#[inline(always)]
fn row<const P: usize>(pt: &Point, x: Vec3) -> (f64, [f64; P]) {
    let d = mat3::scale(mat3::sub(x, pt.c), pt.inv_s);
    let y = mat3::mul_vec(&pt.a, d);
    let n = mat3::norm(y);
    let w = if n > 0.0 {
        mat3::scale(y, 1.0 / n)
    } else {
        [0.0; 3]
    };
    let mut j = [0.0; P];
    match P {
        4 => j[0] = mat3::dot(w, d),
        6 => {
            for k in 0..3 {
                j[k] = w[k] * d[k];
            }
        }
        _ => {
            for k in 0..3 {
                j[k] = w[k] * d[k];
            }
            j[3] = w[1] * d[2] + w[2] * d[1];
            j[4] = w[0] * d[2] + w[2] * d[0];
            j[5] = w[0] * d[1] + w[1] * d[0];
        }
    }
    let aw = mat3::mul_vec(&pt.a, w);
    for k in 0..3 {
        j[P - 3 + k] = -aw[k];
    }
    (n - 1.0, j)
}

/// The portable accumulation, one sample at a time.
fn sums_portable<const P: usize>(pt: &Point, xs: &[Vec3]) -> Sums<P> {
    let mut s = Sums::<P>::zero();
    for x in xs {
        let (r, j) = row::<P>(pt, *x);
        s.cost += r * r;
        s.sum += r;
        for p in 0..P {
            s.jtr[p] += j[p] * r;
            for q in p..P {
                s.jtj[p][q] += j[p] * j[q];
            }
        }
    }
    s
}

/// The full model's accumulation with AVX2 + FMA, four samples per step (the remainder goes
/// through [`sums_portable`]). The same formulas as [`row`]; only the rounding differs (fused
/// multiply-adds, four lanes summed separately).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sums_full_avx2(pt: &Point, xs: &[Vec3]) -> Sums<9> {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_and_pd, _mm256_cmp_pd, _mm256_div_pd, _mm256_fmadd_pd,
        _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute2f128_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_shuffle_pd, _mm256_sqrt_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm_prefetch,
        _CMP_GT_OQ, _MM_HINT_T0,
    };
    // Closures (which the shared generic parts take), with this function's CPU features.
    let mul = |x: __m256d, y: __m256d| _mm256_mul_pd(x, y);
    let fma = |x: __m256d, y: __m256d, z: __m256d| _mm256_fmadd_pd(x, y, z);
    let add = |x: __m256d, y: __m256d| _mm256_add_pd(x, y);
    let a = pt.a.map(|r| r.map(|v| _mm256_set1_pd(v)));
    let c = pt.c.map(|v| _mm256_set1_pd(v));
    let inv_s = _mm256_set1_pd(pt.inv_s);
    let one = _mm256_set1_pd(1.0);
    let zero = _mm256_setzero_pd();
    let whole = xs.len() / 4 * 4;
    let flat = xs[..whole].as_flattened();
    // 45 entries of the upper triangle of JᵀJ, then 9 of Jᵀr, then Σ r² and Σ r.
    let mut acc = [zero; 56];
    // Two phases per block of STEPS × 4 samples: first every sample's gradient row and
    // residual (the square roots and divisions of the block are independent of each other, so
    // they overlap instead of each stalling the long accumulation that follows), then the
    // accumulation of the block's rows.
    const STEPS: usize = 32;
    let mut rows = [[zero; 10]; STEPS];
    for block in flat.chunks(12 * STEPS) {
        let steps = block.len() / 12;
        for (k, row) in rows.iter_mut().enumerate().take(steps) {
            // SAFETY: `block` holds 12·steps values and 12k + 12 <= 12·steps; loadu needs no
            // alignment. The prefetch (a hint, which never faults) asks for the samples 32
            // steps ahead, so memory traffic overlaps this arithmetic; `wrapping_add` keeps
            // the address computation defined past the end.
            let (p, q, r) = unsafe {
                let ptr = block.as_ptr().add(12 * k);
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(12 * 32).cast());
                (
                    _mm256_loadu_pd(ptr),
                    _mm256_loadu_pd(ptr.add(4)),
                    _mm256_loadu_pd(ptr.add(8)),
                )
            };
            // p = x0 y0 z0 x1, q = y1 z1 x2 y2, r = z2 x3 y3 z3: transpose to x, y, z.
            let lo = _mm256_permute2f128_pd::<0x30>(p, q);
            let mid = _mm256_permute2f128_pd::<0x21>(p, r);
            let hi = _mm256_permute2f128_pd::<0x30>(q, r);
            let x = [
                _mm256_shuffle_pd::<0b1010>(lo, mid),
                _mm256_shuffle_pd::<0b0101>(lo, hi),
                _mm256_shuffle_pd::<0b1010>(mid, hi),
            ];
            let d = [0, 1, 2].map(|i| mul(_mm256_sub_pd(x[i], c[i]), inv_s));
            let y = [0, 1, 2].map(|i| fma(a[i][0], d[0], fma(a[i][1], d[1], mul(a[i][2], d[2]))));
            let n = _mm256_sqrt_pd(fma(y[0], y[0], fma(y[1], y[1], mul(y[2], y[2]))));
            // 1/|y|, and 0 where |y| = 0 (as the portable path's w = 0).
            let inv_n = _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(n, zero), _mm256_div_pd(one, n));
            let w = y.map(|v| mul(v, inv_n));
            let aw = [0, 1, 2].map(|i| fma(a[i][0], w[0], fma(a[i][1], w[1], mul(a[i][2], w[2]))));
            let neg_aw = aw.map(|v| _mm256_sub_pd(zero, v));
            *row = gradient_row(w, d, neg_aw, _mm256_sub_pd(n, one), mul, fma);
        }
        accumulate(&rows[..steps], &mut acc, fma, add);
    }
    let lanes = |v: __m256d| {
        let mut l = [0.0; 4];
        // SAFETY: `l` holds four f64, one vector; storeu needs no alignment.
        unsafe { _mm256_storeu_pd(l.as_mut_ptr(), v) };
        (l[0] + l[1]) + (l[2] + l[3])
    };
    sums_of(&acc, lanes).add(sums_portable::<9>(pt, &xs[whole..]))
}

/// One sample lane-vector's gradient row and residual from `w = y/|y|`, `d`, `−a w` and `r`
/// (the layout of [`row`]: the six entries of `a`, then `b`, then the residual). Generic over
/// the vector type: `mul` and `fma` are closures made inside each kernel, where its CPU
/// features are enabled, so one body serves every vector width.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn gradient_row<V: Copy>(
    w: [V; 3],
    d: [V; 3],
    neg_aw: [V; 3],
    r: V,
    mul: impl Fn(V, V) -> V,
    fma: impl Fn(V, V, V) -> V,
) -> [V; 10] {
    [
        mul(w[0], d[0]),
        mul(w[1], d[1]),
        mul(w[2], d[2]),
        fma(w[1], d[2], mul(w[2], d[1])),
        fma(w[0], d[2], mul(w[2], d[0])),
        fma(w[0], d[1], mul(w[1], d[0])),
        neg_aw[0],
        neg_aw[1],
        neg_aw[2],
        r,
    ]
}

/// Adds a block's gradient rows into the 56 accumulators (45 of the upper triangle of `JᵀJ`,
/// 9 of `Jᵀr`, `Σr²`, `Σr`), a tile per parameter ([`tile`]).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn accumulate<V: Copy>(
    rows: &[[V; 10]],
    acc: &mut [V; 56],
    fma: impl Fn(V, V, V) -> V + Copy,
    add: impl Fn(V, V) -> V,
) {
    tile::<0, V>(rows, acc, fma);
    tile::<1, V>(rows, acc, fma);
    tile::<2, V>(rows, acc, fma);
    tile::<3, V>(rows, acc, fma);
    tile::<4, V>(rows, acc, fma);
    tile::<5, V>(rows, acc, fma);
    tile::<6, V>(rows, acc, fma);
    tile::<7, V>(rows, acc, fma);
    tile::<8, V>(rows, acc, fma);
    for row in rows {
        acc[54] = fma(row[9], row[9], acc[54]);
        acc[55] = add(row[9], acc[55]);
    }
}

/// Adds the block's products `J_P·J_q` (`q = P…8`) and `J_P·r` to their accumulators in
/// `acc`: at most ten accumulators, held in registers over the whole block instead of going
/// through memory for every sample.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn tile<const P: usize, V: Copy>(rows: &[[V; 10]], acc: &mut [V; 56], fma: impl Fn(V, V, V) -> V) {
    // Index of (P, P) in the row-major upper triangle.
    let base = 9 * P - P * P.saturating_sub(1) / 2;
    let mut t = [acc[0]; 10];
    for q in P..9 {
        t[q - P] = acc[base + q - P];
    }
    t[9 - P] = acc[45 + P];
    for row in rows {
        for q in P..10 {
            t[q - P] = fma(row[P], row[q], t[q - P]);
        }
    }
    for q in P..9 {
        acc[base + q - P] = t[q - P];
    }
    acc[45 + P] = t[9 - P];
}

/// The sums from the 56 accumulators, each vector's lanes added by `lanes`.
#[cfg(target_arch = "x86_64")]
fn sums_of<V: Copy>(acc: &[V; 56], lanes: impl Fn(V) -> f64) -> Sums<9> {
    let mut s = Sums::<9>::zero();
    let mut i = 0;
    for p in 0..9 {
        for q in p..9 {
            s.jtj[p][q] = lanes(acc[i]);
            i += 1;
        }
        s.jtr[p] = lanes(acc[45 + p]);
    }
    s.cost = lanes(acc[54]);
    s.sum = lanes(acc[55]);
    s
}

/// The full model's accumulation with AVX-512, eight samples per step: [`sums_full_avx2`]'s
/// two phases and tiles on vectors twice as wide (the remainder goes through
/// [`sums_portable`]). Only the rounding differs (eight lanes summed separately).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn sums_full_avx512(pt: &Point, xs: &[Vec3]) -> Sums<9> {
    use std::arch::x86_64::{
        __m512d, _mm512_add_pd, _mm512_cmp_pd_mask, _mm512_fmadd_pd, _mm512_loadu_pd,
        _mm512_maskz_div_pd, _mm512_mul_pd, _mm512_permutex2var_pd, _mm512_reduce_add_pd,
        _mm512_set1_pd, _mm512_set_epi64, _mm512_setzero_pd, _mm512_sqrt_pd, _mm512_sub_pd,
        _mm_prefetch, _CMP_GT_OQ, _MM_HINT_T0,
    };
    // Closures (which the shared generic parts take), with this function's CPU features.
    let mul = |x: __m512d, y: __m512d| _mm512_mul_pd(x, y);
    let fma = |x: __m512d, y: __m512d, z: __m512d| _mm512_fmadd_pd(x, y, z);
    let add = |x: __m512d, y: __m512d| _mm512_add_pd(x, y);
    let a = pt.a.map(|r| r.map(|v| _mm512_set1_pd(v)));
    let c = pt.c.map(|v| _mm512_set1_pd(v));
    let inv_s = _mm512_set1_pd(pt.inv_s);
    let one = _mm512_set1_pd(1.0);
    let zero = _mm512_setzero_pd();
    // Coordinate k of the eight samples in p (values 0-7), q (8-15), r (16-23): values
    // k, k+3, ..., k+21. The first permutation takes those in p and q (index 8 + j is q[j]),
    // the second keeps them and takes the rest from r (index 8 + j is r[j]).
    let from_pq = [0, 1, 2].map(|k: i64| {
        let i = |j: i64| if k + 3 * j < 16 { k + 3 * j } else { 0 };
        _mm512_set_epi64(i(7), i(6), i(5), i(4), i(3), i(2), i(1), i(0))
    });
    let with_r = [0, 1, 2].map(|k: i64| {
        let i = |j: i64| {
            if k + 3 * j < 16 {
                j
            } else {
                8 + k + 3 * j - 16
            }
        };
        _mm512_set_epi64(i(7), i(6), i(5), i(4), i(3), i(2), i(1), i(0))
    });
    let whole = xs.len() / 8 * 8;
    let flat = xs[..whole].as_flattened();
    // 45 entries of the upper triangle of JᵀJ, then 9 of Jᵀr, then Σ r² and Σ r.
    let mut acc = [zero; 56];
    const STEPS: usize = 16;
    let mut rows = [[zero; 10]; STEPS];
    for block in flat.chunks(24 * STEPS) {
        let steps = block.len() / 24;
        for (k, row) in rows.iter_mut().enumerate().take(steps) {
            // SAFETY: `block` holds 24·steps values and 24k + 24 <= 24·steps; loadu needs no
            // alignment. The prefetch (a hint, which never faults) asks for the samples 16
            // steps ahead; `wrapping_add` keeps the address computation defined past the end.
            let (p, q, r) = unsafe {
                let ptr = block.as_ptr().add(24 * k);
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(24 * 16).cast());
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(24 * 16 + 8).cast());
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(24 * 16 + 16).cast());
                (
                    _mm512_loadu_pd(ptr),
                    _mm512_loadu_pd(ptr.add(8)),
                    _mm512_loadu_pd(ptr.add(16)),
                )
            };
            let x = [0, 1, 2].map(|i| {
                _mm512_permutex2var_pd(_mm512_permutex2var_pd(p, from_pq[i], q), with_r[i], r)
            });
            let d = [0, 1, 2].map(|i| mul(_mm512_sub_pd(x[i], c[i]), inv_s));
            let y = [0, 1, 2].map(|i| fma(a[i][0], d[0], fma(a[i][1], d[1], mul(a[i][2], d[2]))));
            let n = _mm512_sqrt_pd(fma(y[0], y[0], fma(y[1], y[1], mul(y[2], y[2]))));
            // 1/|y|, and 0 where |y| = 0 (as the portable path's w = 0).
            let inv_n = _mm512_maskz_div_pd(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(n, zero), one, n);
            let w = y.map(|v| mul(v, inv_n));
            let aw = [0, 1, 2].map(|i| fma(a[i][0], w[0], fma(a[i][1], w[1], mul(a[i][2], w[2]))));
            let neg_aw = aw.map(|v| _mm512_sub_pd(zero, v));
            *row = gradient_row(w, d, neg_aw, _mm512_sub_pd(n, one), mul, fma);
        }
        accumulate(&rows[..steps], &mut acc, fma, add);
    }
    sums_of(&acc, |v| _mm512_reduce_add_pd(v)).add(sums_portable::<9>(pt, &xs[whole..]))
}

/// The full model's sums over part of the samples, with the fastest kernel the CPU runs.
fn sums_full(pt: &Point, xs: &[Vec3]) -> Sums<9> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F, checked just above.
        return unsafe { sums_full_avx512(pt, xs) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports AVX2 and FMA, checked just above.
        return unsafe { sums_full_avx2(pt, xs) };
    }
    sums_portable::<9>(pt, xs)
}

/// The normal equations of the radial residual at `θ` over all `samples` (input units), for
/// the frame with origin `origin` and scale `scale` (see the module docs).
pub(crate) fn normal(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
) -> Normal {
    let (a, b) = unpack(model, theta);
    let pt = Point {
        a,
        c: mat3::add(origin, mat3::scale(b, scale)),
        inv_s: 1.0 / scale,
    };
    match model {
        Model::Sphere => par_sum(samples, |c| sums_portable::<4>(&pt, c), Sums::add).normal(),
        Model::Diag => par_sum(samples, |c| sums_portable::<6>(&pt, c), Sums::add).normal(),
        Model::Full => par_sum(samples, |c| sums_full(&pt, c), Sums::add).normal(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::model::pack;

    /// Arbitrary samples around an ellipsoid (an LCG, no rand), with a few exactly at the centre.
    fn samples(n: usize) -> Vec<Vec3> {
        let mut state: u64 = 7;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        (0..n)
            .map(|i| {
                if i % 97 == 5 {
                    return [300.0, -120.0, 450.0];
                }
                [
                    300.0 + 16000.0 * next(),
                    -120.0 + 15000.0 * next(),
                    450.0 + 17000.0 * next(),
                ]
            })
            .collect()
    }

    fn theta() -> Vec<f64> {
        let a = [
            [1.03, 0.02, -0.015],
            [0.02, 0.96, 0.01],
            [-0.015, 0.01, 1.01],
        ];
        pack(Model::Full, &a, [0.01, -0.02, 0.015])
    }

    /// The gradient rows against central finite differences of the residual.
    #[test]
    fn gradient_matches_finite_differences() {
        let (origin, scale) = ([290.0, -110.0, 440.0], 9000.0);
        let t = theta();
        let x = [9000.0, -3000.0, 5000.0];
        let point = |t: &[f64]| {
            let (a, b) = unpack(Model::Full, t);
            Point {
                a,
                c: mat3::add(origin, mat3::scale(b, scale)),
                inv_s: 1.0 / scale,
            }
        };
        let (_, j) = row::<9>(&point(&t), x);
        for k in 0..9 {
            let h = 1e-6;
            let (mut up, mut down) = (t.clone(), t.clone());
            up[k] += h;
            down[k] -= h;
            let fd = (row::<9>(&point(&up), x).0 - row::<9>(&point(&down), x).0) / (2.0 * h);
            assert!((fd - j[k]).abs() < 1e-7, "θ[{k}]: {fd} vs {}", j[k]);
        }
    }

    /// The vector kernel (where the CPU has it), the portable one and the threaded sum agree.
    #[test]
    fn kernels_and_threads_agree() {
        let xs = samples(250_003);
        let (origin, scale) = ([290.0, -110.0, 440.0], 9000.0);
        let t = theta();
        let (a, b) = unpack(Model::Full, &t);
        let pt = Point {
            a,
            c: mat3::add(origin, mat3::scale(b, scale)),
            inv_s: 1.0 / scale,
        };
        let slow = sums_portable::<9>(&pt, &xs);
        let fast = sums_full(&pt, &xs);
        let threaded = normal(Model::Full, &xs, origin, scale, &t);
        // Sums of ~N terms of order one: rounding differs by about N·ε at most.
        let n = xs.len() as f64;
        let close = |x: f64, y: f64, what: &str| {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(n),
                "{what}: {x} vs {y}"
            );
        };
        close(slow.cost, fast.cost, "cost");
        close(slow.cost, threaded.cost, "threaded cost");
        close(slow.sum, fast.sum, "sum");
        close(slow.sum, threaded.sum, "threaded sum");
        let direct: f64 = xs.iter().map(|x| row::<9>(&pt, *x).0).sum();
        close(direct, slow.sum, "direct sum");
        for p in 0..9 {
            close(slow.jtr[p], fast.jtr[p], "jtr");
            close(slow.jtr[p], threaded.jtr[p], "threaded jtr");
            for q in p..9 {
                close(slow.jtj[p][q], fast.jtj[p][q], "jtj");
                close(slow.jtj[p][q], threaded.jtj[(p, q)], "threaded jtj");
                assert_eq!(threaded.jtj[(p, q)], threaded.jtj[(q, p)]);
            }
        }
        // Each vector kernel the CPU runs, not only the one `sums_full` picks.
        #[cfg(target_arch = "x86_64")]
        {
            let mut kernels: Vec<(&str, Sums<9>)> = Vec::new();
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                kernels.push(("avx2", unsafe { sums_full_avx2(&pt, &xs) }));
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                kernels.push(("avx512", unsafe { sums_full_avx512(&pt, &xs) }));
            }
            for (name, k) in kernels {
                close(slow.cost, k.cost, name);
                close(slow.sum, k.sum, name);
                for p in 0..9 {
                    close(slow.jtr[p], k.jtr[p], name);
                    for q in p..9 {
                        close(slow.jtj[p][q], k.jtj[p][q], name);
                    }
                }
            }
        }
    }
}
