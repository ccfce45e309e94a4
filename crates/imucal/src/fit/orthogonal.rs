//! The orthogonal distance of a sample to an ellipsoid, its gradient, and the normal equations
//! of the maximum-likelihood fit, in one pass.
//!
//! **Model.** Sample `i` is a point of the ellipsoid plus isotropic Gaussian noise on the raw
//! vector: `xᵢ = b + a⁻¹ uᵢ + eᵢ`, `|uᵢ| = 1`, `eᵢ ~ N(0, σ² I)`, with the direction `uᵢ` of
//! every sample unknown (a nuisance parameter). The likelihood is maximal where
//! `Σ |xᵢ − pᵢ|²` is least over the parameters and the foot points `pᵢ` on the ellipsoid
//! `|a(p − b)| = 1`; for given parameters each foot point is the point of the ellipsoid nearest
//! to its sample, so the fit minimises `Σ dᵢ²`, `dᵢ` the signed orthogonal distance (positive
//! outside).
//!
//! **Foot point.** With `a = Q diag(1/e) Qᵀ` (semi-axes `e`) and `y = Qᵀ(x − b)`, the nearest
//! point is `zₖ = eₖ² yₖ / (eₖ² + t)` for the root `t > −min eₖ²` of
//! `Σ (eₖ yₖ / (eₖ² + t))² = 1`, solved by a bracketed Newton iteration on
//! `ψ(t) = (Σ …)^(−½) − 1` (linear in `t` for a sphere, so one step from a good start). Then
//! `x − p = t·n̄` with `n̄ = Q (z/e²)` the (unnormalised) outward normal, `d = t |n̄|`.
//!
//! **Gradient (variable projection).** The foot points are eliminated inside every evaluation:
//! at the nearest point the residual is normal to the surface, so to first order only the
//! normal displacement of the surface changes `d` (the tangential freedom of `pᵢ` is projected
//! out, Kaufman's variable projection). With `u = a(p − b)` the direction, `q = p − b` and
//! `m = |a²q|`: `∂d/∂a_kk = u_k q_k / m`, `∂d/∂a_kl = (u_k q_l + u_l q_k)/m` for an
//! off-diagonal entry, `∂d/∂b = −n̂`. One evaluation is `O(N)`: a 3-vector foot point per
//! sample and a `p × p` accumulation, no `N × N` matrix.
//!
//! **Information.** The same rows give the Fisher information of the parameters with the
//! directions eliminated, `I = Σ gᵢgᵢᵀ / σ²` (the Schur complement of the direction blocks:
//! the residual's Jacobian `J_θ` projected on the normal `n̂ᵢ`, since the directions move `pᵢ`
//! in the tangent plane only); its inverse at the true parameters and directions is the
//! Cramér–Rao bound ([`super::ellipsoid::crlb`]).
//!
//! Coordinates are those of the solvers (see [`super::radial`]): `u = (x − o)/s`, `θ` from
//! [`super::model::pack`].

use nalgebra::{Matrix3, SymmetricEigen};

use super::coverage::Occupancy;
use super::lm::{Normal, Sums};
use super::model::{unpack, Model};
use super::parallel::par_sum;
use crate::core::mat3::{self, Mat3, Vec3};

/// The loss applied to each orthogonal distance `d` (frame units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Loss {
    /// `d²`: the maximum-likelihood fit under Gaussian noise.
    Squares,
    /// Huber's loss with threshold `c`: `d²` inside, `2c|d| − c²` outside.
    Huber(f64),
    /// Cauchy's loss with scale `c`: `c² ln(1 + d²/c²)`.
    Cauchy(f64),
}

impl Loss {
    /// The IRLS weight `ρ'(d)/d` (1 for least squares).
    pub(crate) fn weight(self, d: f64) -> f64 {
        self.eval(d).1
    }

    /// `2ρ(d)` (so that `Squares` gives `d²`) and the IRLS weight `ρ'(d)/d`.
    #[inline(always)]
    fn eval(self, d: f64) -> (f64, f64) {
        match self {
            Loss::Squares => (d * d, 1.0),
            Loss::Huber(c) => {
                let ad = d.abs();
                if ad <= c {
                    (d * d, 1.0)
                } else {
                    (2.0 * c * ad - c * c, c / ad)
                }
            }
            Loss::Cauchy(c) => {
                let s = d * d / (c * c);
                (c * c * s.ln_1p(), 1.0 / (1.0 + s))
            }
        }
    }
}

/// An ellipsoid `|a(u − b)| = 1` ready for foot-point computations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shape {
    /// Principal axes (columns), frame coordinates.
    q: Mat3,
    /// Semi-axes `eₖ = 1/λₖ(a)`.
    e: Vec3,
    /// `eₖ²`.
    e2: Vec3,
    /// `1/eₖ = λₖ(a)` and `1/eₖ²` (the per-sample passes multiply instead of dividing).
    inv_e: Vec3,
    inv_e2: Vec3,
    /// `Σ 1/eₖ²` (the mean curvature's trace term) and `min eₖ²` (the root's lower limit).
    trace_d: f64,
    e2_min: f64,
    /// The centre, frame coordinates.
    b: Vec3,
}

impl Shape {
    /// The shape of the symmetric `a` and centre `b`; `None` unless `a` is positive definite.
    pub(crate) fn new(a: &Mat3, b: Vec3) -> Option<Shape> {
        let m = Matrix3::from_fn(|i, j| 0.5 * (a[i][j] + a[j][i]));
        let eig = SymmetricEigen::new(m);
        let l = eig.eigenvalues;
        if !(l.iter().all(|v| v.is_finite() && *v > 0.0)) {
            return None;
        }
        let v = eig.eigenvectors;
        let e = [1.0 / l[0], 1.0 / l[1], 1.0 / l[2]];
        Some(Shape {
            q: [0, 1, 2].map(|i| [0, 1, 2].map(|j| v[(i, j)])),
            e,
            e2: e.map(|v| v * v),
            inv_e: [l[0], l[1], l[2]],
            inv_e2: [l[0] * l[0], l[1] * l[1], l[2] * l[2]],
            trace_d: l[0] * l[0] + l[1] * l[1] + l[2] * l[2],
            e2_min: e.map(|v| v * v).into_iter().fold(f64::INFINITY, f64::min),
            b,
        })
    }
}

/// The nearest point of the ellipsoid to `x` (frame coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foot {
    /// Signed orthogonal distance (positive outside).
    pub d: f64,
    /// The direction `u = a(p − b)`, a unit vector (frame coordinates).
    pub u: Vec3,
    /// `q = p − b`.
    pub q: Vec3,
    /// The outward unit normal at `p`.
    pub n: Vec3,
    /// `|a² q|`, the gradient norm of `|a(p − b)|` at `p`.
    pub m: f64,
    /// The mean curvature of the ellipsoid at `p` (1/frame units).
    pub h: f64,
}

/// The foot point of `x` on `shape`.
#[inline]
pub(crate) fn foot(shape: &Shape, x: Vec3) -> Foot {
    let e = shape.e;
    let qm = &shape.q;
    let dx = mat3::sub(x, shape.b);
    // y = Qᵀ dx.
    let y = [0, 1, 2].map(|k| qm[0][k] * dx[0] + qm[1][k] * dx[1] + qm[2][k] * dx[2]);
    let (e2, inv_e, dd) = (shape.e2, shape.inv_e, shape.inv_e2);
    let t = root(shape, y);
    let den = [e2[0] + t, e2[1] + t, e2[2] + t];
    let (z, np) = if den.iter().all(|v| *v > 0.0) && t.is_finite() {
        let np = [y[0] / den[0], y[1] / den[1], y[2] / den[2]];
        ([e2[0] * np[0], e2[1] * np[1], e2[2] * np[2]], np)
    } else {
        // The centre itself (or no finite root): the end of the shortest semi-axis.
        let k = (0..3).min_by(|i, j| e[*i].total_cmp(&e[*j])).unwrap_or(0);
        let mut z = [0.0; 3];
        z[k] = e[k];
        let mut np = [0.0; 3];
        np[k] = 1.0 / e[k];
        (z, np)
    };
    let m2 = np[0] * np[0] + np[1] * np[1] + np[2] * np[2];
    let m = m2.sqrt();
    // Mean curvature of Σ zₖ²/eₖ² = 1 at z: with g = z/e², D = diag(1/e²),
    // H = (|g|² tr D − gᵀDg) / (2|g|³).
    let gdg = dd[0] * np[0] * np[0] + dd[1] * np[1] * np[1] + dd[2] * np[2] * np[2];
    let h = (m2 * (dd[0] + dd[1] + dd[2]) - gdg) / (2.0 * m2 * m);
    let up = [z[0] * inv_e[0], z[1] * inv_e[1], z[2] * inv_e[2]];
    let rot = |v: Vec3| mat3::mul_vec(qm, v);
    let d = if den.iter().all(|v| *v > 0.0) && t.is_finite() {
        t * m
    } else {
        -mat3::norm(mat3::sub(y, z))
    };
    Foot {
        d,
        u: rot(up),
        q: rot(z),
        n: rot(np.map(|v| v * (1.0 / m))),
        m,
        h,
    }
}

/// The root `t` of `Σ (eₖ yₖ/(eₖ² + t))² = 1` (NaN for `y = 0`).
#[inline]
fn root(shape: &Shape, y: Vec3) -> f64 {
    let (e, e2, inv_e, inv_e2) = (shape.e, shape.e2, shape.inv_e, shape.inv_e2);
    let ny = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
    if ny == 0.0 || !ny.is_finite() {
        return f64::NAN;
    }
    if e[0] == e[1] && e[1] == e[2] {
        // A sphere: e|y|/(e² + t) = 1.
        return e[0] * ny - e2[0];
    }
    let (emin2, emax) = (e2[0].min(e2[1]).min(e2[2]), e[0].max(e[1]).max(e[2]));
    // Bracket: at lo one term alone is 1 (the sum ≥ 1), at hi every denominator is at least
    // e_max·|y| (the sum ≤ 1).
    let mut lo = (0..3)
        .map(|k| e[k] * y[k].abs() - e2[k])
        .fold(f64::NEG_INFINITY, f64::max);
    let mut hi = emax * ny - emin2;
    // Start from the first-order (gradient-weighted) estimate: exact for a sphere.
    let ye = [y[0] * inv_e[0], y[1] * inv_e[1], y[2] * inv_e[2]];
    let rho = (ye[0] * ye[0] + ye[1] * ye[1] + ye[2] * ye[2]).sqrt();
    let ye2 = [y[0] * inv_e2[0], y[1] * inv_e2[1], y[2] * inv_e2[2]];
    let g2 = ye2[0] * ye2[0] + ye2[1] * ye2[1] + ye2[2] * ye2[2];
    let mut t = (rho - 1.0) * rho * rho / g2;
    // The start may be the upper end itself (a sphere, whose start is the root).
    if !(t > lo && t <= hi) {
        t = 0.5 * (lo + hi);
    }
    for _ in 0..60 {
        let r = [1.0 / (e2[0] + t), 1.0 / (e2[1] + t), 1.0 / (e2[2] + t)];
        let c = [e[0] * y[0] * r[0], e[1] * y[1] * r[1], e[2] * y[2] * r[2]];
        let c2 = [c[0] * c[0], c[1] * c[1], c[2] * c[2]];
        let s = c2[0] + c2[1] + c2[2];
        let s3 = c2[0] * r[0] + c2[1] * r[1] + c2[2] * r[2];
        let inv = 1.0 / s.sqrt();
        let psi = inv - 1.0;
        if psi < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        // ψ' = s^(−3/2) Σ cₖ²/(eₖ² + t).
        let step = psi / (inv * inv * inv * s3);
        // Converged when the Newton step is below the rounding of t (tested before the
        // bracket: at the root, rounding can put t − step on a bracket end, and bisecting
        // there would throw the iteration away from the root).
        if step.abs() <= 1e-14 * (1.0 + t.abs()) || hi - lo <= 1e-15 * (1.0 + t.abs()) {
            return t - step;
        }
        let mut next = t - step;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        t = next;
    }
    t
}

/// `∂d/∂θ` at a foot point with direction `u`, `q = p − b`, outward unit normal `n` and
/// `m = |a²q|` (`P` = 4, 6 or 9 parameters).
#[inline(always)]
pub(crate) fn gradient<const P: usize>(u: Vec3, q: Vec3, n: Vec3, m: f64) -> [f64; P] {
    let im = 1.0 / m;
    let mut j = [0.0; P];
    match P {
        4 => j[0] = mat3::dot(u, q) * im,
        6 => {
            for k in 0..3 {
                j[k] = u[k] * q[k] * im;
            }
        }
        _ => {
            for k in 0..3 {
                j[k] = u[k] * q[k] * im;
            }
            j[3] = (u[1] * q[2] + u[2] * q[1]) * im;
            j[4] = (u[0] * q[2] + u[2] * q[0]) * im;
            j[5] = (u[0] * q[1] + u[1] * q[0]) * im;
        }
    }
    for k in 0..3 {
        j[P - 3 + k] = -n[k];
    }
    j
}

/// Samples solved side by side in the vectorised passes (one AVX2 vector of `f64`).
const LANES: usize = 4;

/// One value per lane.
type Lane = [f64; LANES];

/// Samples whose foot points are solved together: two vectors, so that the long latencies of
/// one's divisions and square roots overlap with the other's arithmetic.
const SOLVE: usize = 2 * LANES;

/// One value per sample solved together.
type Wide = [f64; SOLVE];

/// Lane groups per block: the block's gradient rows are computed first (the divisions and
/// square roots of different samples overlap), then accumulated.
const STEPS: usize = 16;

/// Newton steps the vectorised solve takes at most; a lane not converged by then (or whose
/// root is not the one of [`root`]) is solved again by [`foot`].
const NEWTON_MAX: usize = 6;

/// The vectorised solve hands a lane to [`foot`] where `min(eₖ² + t) / min eₖ²` or
/// `ρ = |a(x − b)|` is below this (a sample a thousandth of the radius from the centre, or
/// halfway to the centre of a flattened ellipsoid, where the denominators cancel): rare in a
/// calibration, where `eₖ² + t ≈ eₖ² (1 + 2d/eₖ)` for a distance `d` of the noise's size.
const FAR_FROM_THE_MEDIAL_SURFACE: f64 = 1e-3;

/// Accumulators of a block pass: the upper triangle of the `W × W` products of a row
/// `[√w·g (P entries), √w·d, √w·h]` restricted to the first `P` rows (`JᵀWJ`, then `JᵀWd`
/// and `Σ w h g` as its last two columns): `Σ_{p<P} (W − p)`, at most 63 for `P = 9`.
const ACCUMULATORS: usize = 63;

// `std::array::from_fn` and `array::map` are not inlined into the AVX2 scan (their bodies are
// compiled without its target features, each a call with a `vzeroupper`, lanes one at a time):
// these loops are, so the lane loops become vector instructions.
#[inline(always)]
fn wide(mut f: impl FnMut(usize) -> f64) -> Wide {
    let mut out = [0.0; SOLVE];
    for (l, v) in out.iter_mut().enumerate() {
        *v = f(l);
    }
    out
}

/// `[f(0), f(1), f(2)]`, inlined (see [`wide`]).
#[inline(always)]
fn three<T>(mut f: impl FnMut(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// A pass's constants: the shape, and the map from input units to the frame,
/// `u − b = x/s − (o/s + b)`.
#[derive(Clone, Copy)]
struct Pass {
    shape: Shape,
    inv_s: f64,
    /// `o/s + b`.
    c0: Vec3,
    /// `o`, for the reference solver's frame coordinates `(x − o)/s`.
    origin: Vec3,
}

impl Pass {
    fn new(shape: Shape, origin: Vec3, scale: f64) -> Pass {
        let inv_s = 1.0 / scale;
        Pass {
            shape,
            inv_s,
            c0: [0, 1, 2].map(|k| origin[k] * inv_s + shape.b[k]),
            origin,
        }
    }
}

/// The foot points of [`SOLVE`] samples (what [`Foot`] holds per sample), and the samples'
/// own `a(u − b)` in the principal frame (`ye = Qᵀ a (u − b)`, length `ρ`).
#[derive(Clone, Copy)]
struct Feet {
    d: Wide,
    u: [Wide; 3],
    q: [Wide; 3],
    n: [Wide; 3],
    inv_m: Wide,
    h: Wide,
    ye: [Wide; 3],
    rho: Wide,
}

/// The foot points of the samples `x` (input units) by Newton's method on
/// `ψ(t) = S(t)^(−½) − 1`, `S = Σ (eₖyₖ/(eₖ² + t))²`, all lanes together without branches,
/// from [`root`]'s first-order start: a near-spherical ellipsoid needs two or three steps.
/// The step is `ψ/ψ' = S(1 − √S)/S₃` (`S₃ = Σ cₖ²/(eₖ² + t)`) and the three reciprocals
/// come from one division. A lane whose iteration did not converge, or converged outside
/// `t > −min eₖ²` (where the root is unique, `ψ` increasing), is solved by [`foot`].
#[inline(always)]
fn feet<F: Fn(f64, f64, f64) -> f64 + Copy>(p: &Pass, x: &[Vec3; SOLVE], fma: F) -> Feet {
    let sh = &p.shape;
    let dx: [Wide; 3] = three(|j| wide(|l| fma(x[l][j], p.inv_s, -p.c0[j])));
    let qm = &sh.q;
    let y: [Wide; 3] = three(|k| {
        wide(|l| {
            fma(
                qm[0][k],
                dx[0][l],
                fma(qm[1][k], dx[1][l], qm[2][k] * dx[2][l]),
            )
        })
    });
    let ye: [Wide; 3] = three(|k| wide(|l| y[k][l] * sh.inv_e[k]));
    let norm2 =
        |v: &[Wide; 3]| wide(|l| fma(v[0][l], v[0][l], fma(v[1][l], v[1][l], v[2][l] * v[2][l])));
    let rho2 = norm2(&ye);
    let rho = wide(|l| rho2[l].sqrt());
    let yd: [Wide; 3] = three(|k| wide(|l| y[k][l] * sh.inv_e2[k]));
    let g2 = norm2(&yd);
    let ey: [Wide; 3] = three(|k| wide(|l| sh.e[k] * y[k][l]));
    let mut t = wide(|l| (rho[l] - 1.0) * rho2[l] / g2[l]);
    let reciprocals = |t: &Wide| -> [Wide; 3] {
        let den: [Wide; 3] = three(|k| wide(|l| sh.e2[k] + t[l]));
        let d01 = wide(|l| den[0][l] * den[1][l]);
        let inv = wide(|l| 1.0 / (d01[l] * den[2][l]));
        [
            wide(|l| den[1][l] * den[2][l] * inv[l]),
            wide(|l| den[0][l] * den[2][l] * inv[l]),
            wide(|l| d01[l] * inv[l]),
        ]
    };
    let mut done = [false; SOLVE];
    for _ in 0..NEWTON_MAX {
        let r = reciprocals(&t);
        let c2: [Wide; 3] = three(|k| {
            wide(|l| {
                let c = ey[k][l] * r[k][l];
                c * c
            })
        });
        let s = wide(|l| c2[0][l] + c2[1][l] + c2[2][l]);
        let s3 = wide(|l| {
            fma(
                c2[0][l],
                r[0][l],
                fma(c2[1][l], r[1][l], c2[2][l] * r[2][l]),
            )
        });
        let step: Wide = wide(|l| s[l] * (1.0 - s[l].sqrt()) / s3[l]);
        t = wide(|l| t[l] - step[l]);
        // Quadratic convergence: after a step this small the error is below the rounding.
        for (l, done) in done.iter_mut().enumerate() {
            *done = step[l].abs() <= 1e-8 * (1.0 + t[l].abs());
        }
        if done.iter().all(|v| *v) {
            break;
        }
    }
    let r = reciprocals(&t);
    let np: [Wide; 3] = three(|k| wide(|l| y[k][l] * r[k][l]));
    let z: [Wide; 3] = three(|k| wide(|l| sh.e2[k] * np[k][l]));
    let m2 = norm2(&np);
    let inv_m = wide(|l| 1.0 / m2[l].sqrt());
    let gdg = wide(|l| {
        fma(
            sh.inv_e2[0] * np[0][l],
            np[0][l],
            fma(
                sh.inv_e2[1] * np[1][l],
                np[1][l],
                sh.inv_e2[2] * np[2][l] * np[2][l],
            ),
        )
    });
    let h = wide(|l| 0.5 * inv_m[l] * (sh.trace_d - gdg[l] * inv_m[l] * inv_m[l]));
    let up: [Wide; 3] = three(|k| wide(|l| z[k][l] * sh.inv_e[k]));
    let nn: [Wide; 3] = three(|k| wide(|l| np[k][l] * inv_m[l]));
    let rot = |v: &[Wide; 3]| -> [Wide; 3] {
        three(|i| {
            wide(|l| {
                fma(
                    qm[i][0],
                    v[0][l],
                    fma(qm[i][1], v[1][l], qm[i][2] * v[2][l]),
                )
            })
        })
    };
    let mut out = Feet {
        d: wide(|l| t[l] * m2[l] * inv_m[l]),
        u: rot(&up),
        q: rot(&z),
        n: rot(&nn),
        inv_m,
        h,
        ye,
        rho,
    };
    for l in 0..SOLVE {
        // `!(… > …)` also catches NaN (a sample at the centre, or no finite root). Near the
        // centre (ρ small) or the medial surface (a denominator near 0) the start and the
        // foot point lose digits to cancellation; the reference solves those.
        if !(done[l]
            && sh.e2_min + t[l] > FAR_FROM_THE_MEDIAL_SURFACE * sh.e2_min
            && rho[l] > FAR_FROM_THE_MEDIAL_SURFACE
            && out.d[l].is_finite())
        {
            let f = foot(sh, mat3::scale(mat3::sub(x[l], p.origin), p.inv_s));
            out.d[l] = f.d;
            for k in 0..3 {
                out.u[k][l] = f.u[k];
                out.q[k][l] = f.q[k];
                out.n[k][l] = f.n[k];
            }
            out.inv_m[l] = 1.0 / f.m;
            out.h[l] = f.h;
        }
    }
    out
}

/// The rows `[√w·g, √w·d, √w·h]` (`W = P + 2`, `g` the gradient of [`gradient`]) of the
/// samples `half·LANES …` of `f`, weighted by `sw`.
#[inline(always)]
fn weighted_row<const P: usize, const W: usize>(f: &Feet, half: usize, sw: Lane) -> [Lane; W] {
    let mut row = [[0.0; LANES]; W];
    for w in 0..LANES {
        let l = half * LANES + w;
        let u = [f.u[0][l], f.u[1][l], f.u[2][l]];
        let q = [f.q[0][l], f.q[1][l], f.q[2][l]];
        let im = f.inv_m[l] * sw[w];
        match P {
            4 => row[0][w] = mat3::dot(u, q) * im,
            6 => {
                for k in 0..3 {
                    row[k][w] = u[k] * q[k] * im;
                }
            }
            _ => {
                for k in 0..3 {
                    row[k][w] = u[k] * q[k] * im;
                }
                row[3][w] = (u[1] * q[2] + u[2] * q[1]) * im;
                row[4][w] = (u[0] * q[2] + u[2] * q[0]) * im;
                row[5][w] = (u[0] * q[1] + u[1] * q[0]) * im;
            }
        }
        for k in 0..3 {
            row[P - 3 + k][w] = -f.n[k][l] * sw[w];
        }
        row[P][w] = f.d[l] * sw[w];
        row[P + 1][w] = f.h[l] * sw[w];
    }
    row
}

/// Adds the products `row[T]·row[q]` (`q = T…W−1`) of a block's rows to their accumulators
/// (`Σ_{p<T} (W − p)` onwards), held in registers over the whole block.
#[inline(always)]
fn tile<const T: usize, const W: usize, F: Fn(f64, f64, f64) -> f64 + Copy>(
    rows: &[[Lane; W]],
    acc: &mut [Lane; ACCUMULATORS],
    fma: F,
) {
    let base = T * W - T * T.saturating_sub(1) / 2;
    let mut t = [[0.0; LANES]; W];
    for q in T..W {
        t[q - T] = acc[base + q - T];
    }
    for row in rows {
        for q in T..W {
            for l in 0..LANES {
                t[q - T][l] = fma(row[T][l], row[q][l], t[q - T][l]);
            }
        }
    }
    for q in T..W {
        acc[base + q - T] = t[q - T];
    }
}

/// [`tile`] for every row `T < P`.
#[inline(always)]
fn accumulate<const P: usize, const W: usize, F: Fn(f64, f64, f64) -> f64 + Copy>(
    rows: &[[Lane; W]],
    acc: &mut [Lane; ACCUMULATORS],
    fma: F,
) {
    tile::<0, W, F>(rows, acc, fma);
    tile::<1, W, F>(rows, acc, fma);
    tile::<2, W, F>(rows, acc, fma);
    tile::<3, W, F>(rows, acc, fma);
    if P > 4 {
        tile::<4, W, F>(rows, acc, fma);
        tile::<5, W, F>(rows, acc, fma);
    }
    if P > 6 {
        tile::<6, W, F>(rows, acc, fma);
        tile::<7, W, F>(rows, acc, fma);
        tile::<8, W, F>(rows, acc, fma);
    }
}

/// What a block pass adds up: the accumulators of [`accumulate`], and per lane the loss
/// `Σ 2ρ(d)` and `Σ d`.
#[derive(Clone, Copy)]
struct Block {
    acc: [Lane; ACCUMULATORS],
    cost: Lane,
    sum: Lane,
}

impl Block {
    fn zero() -> Block {
        Block {
            acc: [[0.0; LANES]; ACCUMULATORS],
            cost: [0.0; LANES],
            sum: [0.0; LANES],
        }
    }

    /// The normal equations and `Σ w h g` of model `P` (`W = P + 2`).
    // Entry (p, q) goes to JᵀWJ, JᵀWd or Σ w h g by q, which reads clearest as index loops.
    #[allow(clippy::needless_range_loop)]
    fn sums<const P: usize, const W: usize>(&self) -> (Sums<P>, [f64; P]) {
        let total = |v: &Lane| (v[0] + v[1]) + (v[2] + v[3]);
        let mut s = Sums::<P>::zero();
        let mut curvature = [0.0; P];
        let mut i = 0;
        for p in 0..P {
            for q in p..W {
                let v = total(&self.acc[i]);
                match q {
                    q if q < P => s.jtj[p][q] = v,
                    q if q == P => s.jtr[p] = v,
                    _ => curvature[p] = v,
                }
                i += 1;
            }
        }
        s.cost = total(&self.cost);
        s.sum = total(&self.sum);
        (s, curvature)
    }
}

/// Every sample of `xs` through [`feet`], [`SOLVE`] at a time (the last group padded with
/// the last sample, its lanes masked out), `each` called per group with the feet and the
/// number of real samples; with a loss, the weighted rows are accumulated into a [`Block`].
#[inline(always)]
fn scan<const P: usize, const W: usize, F: Fn(f64, f64, f64) -> f64 + Copy>(
    p: &Pass,
    xs: &[Vec3],
    loss: Option<Loss>,
    fma: F,
    mut each: impl FnMut(&Feet, usize),
) -> Block {
    let mut out = Block::zero();
    let mut rows = [[[0.0; LANES]; W]; STEPS];
    let Some(last) = xs.last() else {
        return out;
    };
    for block in xs.chunks(LANES * STEPS) {
        let groups = block.len().div_ceil(SOLVE);
        for g in 0..groups {
            let start = g * SOLVE;
            let real = (block.len() - start).min(SOLVE);
            let mut x = [*last; SOLVE];
            x[..real].copy_from_slice(&block[start..start + real]);
            let f = feet(p, &x, fma);
            each(&f, real);
            if let Some(loss) = loss {
                let mut sw = [0.0; SOLVE];
                for (l, (sw, d)) in sw.iter_mut().zip(f.d).enumerate().take(real) {
                    let (c, w) = loss.eval(d);
                    out.cost[l % LANES] += c;
                    out.sum[l % LANES] += d;
                    *sw = match loss {
                        Loss::Squares => 1.0,
                        _ => w.sqrt(),
                    };
                }
                for half in 0..SOLVE / LANES {
                    let mut lane = [0.0; LANES];
                    lane.copy_from_slice(&sw[half * LANES..(half + 1) * LANES]);
                    rows[g * (SOLVE / LANES) + half] = weighted_row::<P, W>(&f, half, lane);
                }
            }
        }
        let used = block.len().div_ceil(SOLVE) * (SOLVE / LANES);
        if loss.is_some() {
            accumulate::<P, W, F>(&rows[..used], &mut out.acc, fma);
        }
    }
    out
}

/// [`scan`] with the fastest arithmetic the CPU has (fused multiply-adds on AVX2).
fn scan_fast<const P: usize, const W: usize>(
    p: &Pass,
    xs: &[Vec3],
    loss: Option<Loss>,
    each: impl FnMut(&Feet, usize),
) -> Block {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports AVX2 and FMA, checked just above.
        return unsafe { scan_avx2::<P, W>(p, xs, loss, each) };
    }
    scan::<P, W, _>(p, xs, loss, |a, b, c| a * b + c, each)
}

/// [`scan`] compiled for AVX2 and FMA: the lane loops become vector instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn scan_avx2<const P: usize, const W: usize>(
    p: &Pass,
    xs: &[Vec3],
    loss: Option<Loss>,
    each: impl FnMut(&Feet, usize),
) -> Block {
    // `f64::mul_add` itself, not a closure defined here: such a closure carries this
    // function's target features, so the closures of [`feet`] (which have none) could not
    // inline it, and were themselves left as calls, one sample at a time.
    scan::<P, W, _>(p, xs, loss, f64::mul_add, each)
}

/// The normal equations of `Σ 2ρ(dᵢ)` at `θ` and the curvature gradient `Σ wᵢ hᵢ gᵢ` from the
/// same pass (see [`evaluate`]).
pub(crate) struct Evaluation {
    pub normal: Normal,
    /// `Σ wᵢ hᵢ gᵢ`: the gradient rows weighted by the mean curvature `hᵢ` at each foot point
    /// (and the loss's IRLS weight), frame units. The noise pushes samples outwards on
    /// average by `σ² hᵢ`, which is the second-order bias of the orthogonal fit;
    /// `σ² (JᵀWJ)⁻¹ Σ wᵢhᵢgᵢ` is the Gauss–Newton step that removes it.
    pub curvature: Vec<f64>,
}

/// The normal equations of `Σ 2ρ(dᵢ)` at `θ` (frame `origin`, `scale`), on every core:
/// `JᵀWJ`, `JᵀWd` with the IRLS weights `W` of `loss`, the loss as `cost` and `Σ d` as `sum`
/// (frame units), and the curvature gradient. A `θ` whose matrix is not positive definite
/// has an infinite cost.
pub(crate) fn evaluate(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    loss: Loss,
) -> Evaluation {
    fn go<const P: usize, const W: usize>(pass: &Pass, xs: &[Vec3], loss: Loss) -> Evaluation {
        let (s, c) = par_sum(
            xs,
            |xs| scan_fast::<P, W>(pass, xs, Some(loss), |_, _| {}).sums::<P, W>(),
            |(s, c), (t, d)| (s.add(t), std::array::from_fn(|k| c[k] + d[k])),
        );
        Evaluation {
            normal: s.normal(),
            curvature: c.to_vec(),
        }
    }
    let (a, b) = unpack(model, theta);
    let p = model.params();
    let Some(shape) = Shape::new(&a, b) else {
        return Evaluation {
            normal: Normal {
                jtj: nalgebra::DMatrix::zeros(p, p),
                jtr: nalgebra::DVector::zeros(p),
                cost: f64::INFINITY,
                sum: f64::NAN,
            },
            curvature: vec![f64::NAN; p],
        };
    };
    let pass = Pass::new(shape, origin, scale);
    match model {
        Model::Sphere => go::<4, 6>(&pass, samples, loss),
        Model::Diag => go::<6, 8>(&pass, samples, loss),
        Model::Full => go::<9, 11>(&pass, samples, loss),
    }
}

/// The normal equations of [`evaluate`].
pub(crate) fn normal(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    loss: Loss,
) -> Normal {
    evaluate(model, samples, origin, scale, theta, loss).normal
}

/// What one pass at the solution tells: every sample's signed orthogonal distance (input
/// units, in order), the radial residuals' sums `(Σ r, Σ r²)` with `r = |a(x − b)| − 1`, which
/// equal-area regions of the sphere of directions hold a sample
/// ([`super::coverage::region`]), and, when asked for, the normal equations at the same
/// foot points (as [`normal`] gives them).
pub(crate) struct Summary {
    pub d: Vec<f64>,
    pub radial: (f64, f64),
    pub occupied: Vec<bool>,
    pub normal: Option<Normal>,
}

/// The vector of a part's distances: for the first part, room for every sample's, so that the
/// other parts' are appended ([`Part::add`]) without moving it to a larger allocation.
fn distances_for(samples: &[Vec3], part: &[Vec3]) -> Vec<f64> {
    if part.as_ptr() == samples.as_ptr() {
        Vec::with_capacity(samples.len())
    } else {
        Vec::with_capacity(part.len())
    }
}

/// One part's share of a [`Summary`].
struct Part<const P: usize> {
    d: Vec<f64>,
    radial: (f64, f64),
    occupied: Occupancy,
    sums: Option<Sums<P>>,
}

impl<const P: usize> Part<P> {
    fn add(mut self, o: Self) -> Self {
        self.d.extend(o.d);
        self.radial = (self.radial.0 + o.radial.0, self.radial.1 + o.radial.1);
        self.occupied.merge(&o.occupied);
        self.sums = match (self.sums, o.sums) {
            (Some(x), Some(y)) => Some(x.add(y)),
            _ => None,
        };
        self
    }
}

/// [`evaluate`] of least squares at `θ` and, from the same foot points, the [`Summary`] at a
/// nearby `θ'` (`then`; its `normal` is `None`), in one pass: where a fit's last evaluation is
/// followed by a small step (the bias correction's, about `σ²` times the curvature), the
/// summary at the step's end needs no pass of its own. The radial residuals and the
/// directions are exact at `θ'`: `a'(u − b') = T·a(u − b) + c` with `T = a' a⁻¹` and
/// `c = a'(b − b')`, an affine map of what the pass has. Each distance is taken to first
/// order, `dᵢ(θ') = dᵢ(θ) + gᵢ·(θ' − θ)` (`gᵢ` its gradient, [`gradient`]): the error is of the
/// second order in the step (`|θ' − θ|²` times the curvature). `None` unless both matrices
/// are positive definite.
pub(crate) fn evaluate_and_summarise(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    then: &[f64],
) -> Option<(Evaluation, Summary)> {
    fn go<const P: usize, const W: usize>(
        pass: &Pass,
        samples: &[Vec3],
        scale: f64,
        step: (Mat3, Vec3),
        (t, c): (Mat3, Vec3),
    ) -> (Evaluation, Summary) {
        let (part, (s, curvature)) = par_sum(
            samples,
            |xs| {
                let mut d = distances_for(samples, xs);
                let mut radial = (0.0, 0.0);
                let mut occupied = Occupancy::new();
                let block = scan_fast::<P, W>(pass, xs, Some(Loss::Squares), |f, real| {
                    for l in 0..real {
                        // gᵢ·δ = uᵀ δa q / m − n·δb ([`gradient`]'s rows, summed).
                        let u = [f.u[0][l], f.u[1][l], f.u[2][l]];
                        let q = [f.q[0][l], f.q[1][l], f.q[2][l]];
                        let n = [f.n[0][l], f.n[1][l], f.n[2][l]];
                        let moved = mat3::dot(u, mat3::mul_vec(&step.0, q)) * f.inv_m[l]
                            - mat3::dot(n, step.1);
                        d.push(scale * (f.d[l] + moved));
                        let v =
                            mat3::add(mat3::mul_vec(&t, [f.ye[0][l], f.ye[1][l], f.ye[2][l]]), c);
                        let r = mat3::norm(v) - 1.0;
                        radial.0 += r;
                        radial.1 += r * r;
                        occupied.add(v);
                    }
                });
                let part = Part::<P> {
                    d,
                    radial,
                    occupied,
                    sums: None,
                };
                (part, block.sums::<P, W>())
            },
            |(p, (s, c)), (q, (t, e))| (p.add(q), (s.add(t), std::array::from_fn(|k| c[k] + e[k]))),
        );
        (
            Evaluation {
                normal: s.normal(),
                curvature: curvature.to_vec(),
            },
            Summary {
                d: part.d,
                radial: part.radial,
                occupied: part.occupied.regions(),
                normal: None,
            },
        )
    }
    let (a, b) = unpack(model, theta);
    let (a1, b1) = unpack(model, then);
    let shape = Shape::new(&a, b)?;
    Shape::new(&a1, b1)?;
    // a(u − b) = Q·ye in the pass, so a'(u − b') = (a' a⁻¹ Q)·ye + a'(b − b').
    let t = mat3::mul(&mat3::mul(&a1, &mat3::inverse(&a)?), &shape.q);
    let c = mat3::mul_vec(&a1, mat3::sub(b, b1));
    let pass = Pass::new(shape, origin, scale);
    // The step as a matrix and an offset: θ is linear in them.
    let delta: Vec<f64> = then.iter().zip(theta).map(|(x, y)| x - y).collect();
    let step = unpack(model, &delta);
    Some(match model {
        Model::Sphere => go::<4, 6>(&pass, samples, scale, step, (t, c)),
        Model::Diag => go::<6, 8>(&pass, samples, scale, step, (t, c)),
        Model::Full => go::<9, 11>(&pass, samples, scale, step, (t, c)),
    })
}

/// The [`Summary`] of `samples` at `θ` (frame `origin`, `scale`), with the normal equations
/// of `loss` when `normal` is given; `None` unless the matrix is positive definite.
pub(crate) fn summary(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    normal: Option<Loss>,
) -> Option<Summary> {
    fn go<const P: usize, const W: usize>(
        pass: &Pass,
        samples: &[Vec3],
        scale: f64,
        loss: Option<Loss>,
    ) -> Summary {
        let qm = pass.shape.q;
        let part = par_sum(
            samples,
            |xs| {
                let mut d = distances_for(samples, xs);
                let mut radial = (0.0, 0.0);
                let mut occupied = Occupancy::new();
                let block = scan_fast::<P, W>(pass, xs, loss, |f, real| {
                    for l in 0..real {
                        d.push(scale * f.d[l]);
                        let r = f.rho[l] - 1.0;
                        radial.0 += r;
                        radial.1 += r * r;
                        // The direction of the sample itself (not of its foot point): a(u − b),
                        // the calibrated vector's direction.
                        occupied.add(mat3::mul_vec(&qm, [f.ye[0][l], f.ye[1][l], f.ye[2][l]]));
                    }
                });
                Part::<P> {
                    d,
                    radial,
                    occupied,
                    sums: loss.map(|_| block.sums::<P, W>().0),
                }
            },
            Part::add,
        );
        Summary {
            d: part.d,
            radial: part.radial,
            occupied: part.occupied.regions(),
            normal: part.sums.map(Sums::normal),
        }
    }
    let (a, b) = unpack(model, theta);
    let pass = Pass::new(Shape::new(&a, b)?, origin, scale);
    Some(match model {
        Model::Sphere => go::<4, 6>(&pass, samples, scale, normal),
        Model::Diag => go::<6, 8>(&pass, samples, scale, normal),
        Model::Full => go::<9, 11>(&pass, samples, scale, normal),
    })
}

/// `Σ gᵢgᵢᵀ` at the foot points `pᵢ = b + a⁻¹uᵢ` of the unit directions `uᵢ` on the ellipsoid
/// `|a(p − b)| = 1` (any consistent length unit): the Fisher information of `θ` (the model's
/// free entries of `a`, then `b`) times `σ²`, with the directions eliminated.
pub(crate) fn information(
    model: Model,
    a: &Mat3,
    directions: &[Vec3],
) -> Option<nalgebra::DMatrix<f64>> {
    fn acc<const P: usize>(a: &Mat3, inv: &Mat3, dirs: &[Vec3]) -> nalgebra::DMatrix<f64> {
        let mut m = nalgebra::DMatrix::zeros(P, P);
        for u in dirs {
            let nu = mat3::norm(*u);
            if nu.is_nan() || nu <= 0.0 {
                continue;
            }
            let u = mat3::scale(*u, 1.0 / nu);
            let q = mat3::mul_vec(inv, u);
            let au = mat3::mul_vec(a, u);
            let mm = mat3::norm(au);
            let g = gradient::<P>(u, q, mat3::scale(au, 1.0 / mm), mm);
            for i in 0..P {
                for j in 0..P {
                    m[(i, j)] += g[i] * g[j];
                }
            }
        }
        m
    }
    let inv = mat3::inverse(a)?;
    Some(match model {
        Model::Sphere => acc::<4>(a, &inv, directions),
        Model::Diag => acc::<6>(a, &inv, directions),
        Model::Full => acc::<9>(a, &inv, directions),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::model::pack;

    /// The distance of `x` and its gradient with respect to `θ` (`P` = 4, 6 or 9 parameters).
    fn row<const P: usize>(shape: &Shape, x: Vec3) -> (f64, [f64; P]) {
        let f = foot(shape, x);
        (f.d, gradient::<P>(f.u, f.q, f.n, f.m))
    }

    fn shape() -> (Mat3, Vec3, Shape) {
        let a = [[1.3, 0.1, -0.05], [0.1, 0.8, 0.07], [-0.05, 0.07, 1.05]];
        let b = [0.2, -0.1, 0.3];
        (a, b, Shape::new(&a, b).unwrap())
    }

    /// The foot point is on the ellipsoid, `x − p` is along its normal, and no point of a
    /// fine grid of the surface is nearer (brute force, independent of the root finder).
    #[test]
    fn foot_point_is_the_nearest_point() {
        let (a, b, sh) = shape();
        let inv = mat3::inverse(&a).unwrap();
        for (i, x) in [
            [2.0, 0.3, -0.4],
            [0.25, -0.05, 0.35],
            [0.9, 0.8, 0.7],
            [-0.3, 1.4, 0.3],
            [0.2, -0.1, 1.2],
        ]
        .iter()
        .enumerate()
        {
            let f = foot(&sh, *x);
            let p = mat3::add(b, f.q);
            assert!(
                (mat3::norm(mat3::mul_vec(&a, f.q)) - 1.0).abs() < 1e-12,
                "{i}"
            );
            let r = mat3::sub(*x, p);
            let along = mat3::dot(r, f.n);
            assert!((along - f.d).abs() < 1e-12, "{i}: {along} vs {}", f.d);
            assert!(
                mat3::norm(mat3::sub(r, mat3::scale(f.n, along))) < 1e-12,
                "{i}"
            );
            let mut best = f64::INFINITY;
            let k = 400;
            for ti in 0..=k {
                let th = std::f64::consts::PI * ti as f64 / k as f64;
                for pi in 0..2 * k {
                    let ph = std::f64::consts::PI * pi as f64 / k as f64;
                    let u = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                    let p = mat3::add(b, mat3::mul_vec(&inv, u));
                    best = best.min(mat3::norm(mat3::sub(*x, p)));
                }
            }
            assert!(f.d.abs() <= best + 1e-12, "{i}: {} vs grid {best}", f.d);
            assert!(best - f.d.abs() < 1e-4, "{i}: {} vs grid {best}", f.d);
            // Sign: outside positive.
            let outside = mat3::norm(mat3::mul_vec(&a, mat3::sub(*x, b))) > 1.0;
            assert_eq!(f.d > 0.0, outside, "{i}");
        }
    }

    /// The variable-projection gradient equals the derivative of the exact distance by
    /// central differences, for every model's parameters.
    #[test]
    fn gradient_matches_finite_differences() {
        let (a, b, _) = shape();
        let x = [1.4, -0.6, 0.9];
        for model in [Model::Sphere, Model::Diag, Model::Full] {
            let theta = pack(model, &a, b);
            let dist = |t: &[f64]| {
                let (a, b) = unpack(model, t);
                foot(&Shape::new(&a, b).unwrap(), x).d
            };
            let (a0, b0) = unpack(model, &theta);
            let sh = Shape::new(&a0, b0).unwrap();
            let (d, j): (f64, Vec<f64>) = match model {
                Model::Sphere => {
                    let (d, j) = row::<4>(&sh, x);
                    (d, j.to_vec())
                }
                Model::Diag => {
                    let (d, j) = row::<6>(&sh, x);
                    (d, j.to_vec())
                }
                Model::Full => {
                    let (d, j) = row::<9>(&sh, x);
                    (d, j.to_vec())
                }
            };
            assert!((d - dist(&theta)).abs() < 1e-15);
            for k in 0..theta.len() {
                let h = 1e-6;
                let mut tp = theta.clone();
                tp[k] += h;
                let mut tm = theta.clone();
                tm[k] -= h;
                let fd = (dist(&tp) - dist(&tm)) / (2.0 * h);
                assert!((fd - j[k]).abs() < 1e-7, "{model:?} θ{k}: {fd} vs {}", j[k]);
            }
        }
    }

    #[test]
    fn sphere_distance_is_radial() {
        let a = mat3::IDENTITY.map(|r| r.map(|v| v * 0.5));
        let sh = Shape::new(&a, [0.0; 3]).unwrap();
        let f = foot(&sh, [0.0, 3.0, 4.0]);
        assert!((f.d - 3.0).abs() < 1e-14);
        let f = foot(&sh, [0.0; 3]);
        assert!((f.d + 2.0).abs() < 1e-14);
    }

    /// Ellipsoids from a sphere to a strongly flattened one, with two nearly equal axes and a
    /// rotation, and the samples (input units) that make the foot-point solve hard: near and
    /// at the centre, on and near the principal planes inside, on the surface, far outside.
    fn hard_cases() -> Vec<(Mat3, Vec3, Vec<Vec3>)> {
        let rot = |a: Mat3| {
            // A rotation by 0.7 rad about (1, 2, 2)/3, applied as R a Rᵀ.
            let k = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
            let (s, c) = 0.7f64.sin_cos();
            let r: Mat3 = std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    let cross = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
                    c * f64::from(u8::from(i == j)) + s * cross[i][j] + (1.0 - c) * k[i] * k[j]
                })
            });
            let ra = mat3::mul(&r, &a);
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|m| ra[i][m] * r[j][m]).sum::<f64>())
            })
        };
        let diag = |e: Vec3| {
            [
                [1.0 / e[0], 0.0, 0.0],
                [0.0, 1.0 / e[1], 0.0],
                [0.0, 0.0, 1.0 / e[2]],
            ]
        };
        let shapes = [
            mat3::IDENTITY.map(|r| r.map(|v| 0.8 * v)),
            shape().0,
            rot(diag([1.0, 1.0 + 1e-9, 1.3])),
            rot(diag([1.0, 1.05, 0.97])),
            rot(diag([0.1, 1.0, 1.0])),
            diag([0.3, 1.0, 3.0]),
        ];
        let mut state: u64 = 11;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        shapes
            .iter()
            .map(|a| {
                let b = [0.2, -0.1, 0.3];
                let sh = Shape::new(a, b).unwrap();
                let inv = mat3::inverse(a).unwrap();
                let mut xs = vec![b, mat3::add(b, [1e-12, 0.0, 0.0])];
                for _ in 0..400 {
                    let g = [next(), next(), next()];
                    let u = mat3::scale(g, 1.0 / mat3::norm(g));
                    let p = mat3::add(b, mat3::mul_vec(&inv, u));
                    for f in [0.0, 1e-8, 0.01, 0.3, 0.9, 1.0, 1.1, 3.0, 1e6] {
                        xs.push(mat3::add(b, mat3::scale(mat3::sub(p, b), f)));
                    }
                    // Inside, near each principal plane (the medial surface's neighbourhood).
                    for k in 0..3 {
                        let mut y = [next(), next(), next()].map(|v| v * sh.e[0].min(sh.e[2]));
                        y[k] = 1e-3 * next();
                        xs.push(mat3::add(b, mat3::mul_vec(&sh.q, y)));
                    }
                }
                (*a, b, xs)
            })
            .collect()
    }

    /// The vectorised solve (with the kernel the CPU runs) against the bracketed reference
    /// [`foot`], sample by sample: distances, foot points, normals and curvatures agree to
    /// rounding on every hard case (the frame has an origin and a scale, as in a fit).
    #[test]
    fn vectorised_feet_match_the_reference() {
        let (origin, scale) = ([0.05, 0.1, -0.2], 2.5);
        for (case, (a, b, xs)) in hard_cases().into_iter().enumerate() {
            // The shape in frame coordinates: u = (x − o)/s, so the samples are x = o + s·u.
            let sh = Shape::new(&a, b).unwrap();
            let pass = Pass::new(sh, origin, scale);
            let input: Vec<Vec3> = xs
                .iter()
                .map(|u| mat3::add(origin, mat3::scale(*u, scale)))
                .collect();
            let mut got = Vec::new();
            scan_fast::<9, 11>(&pass, &input, None, |f, real| {
                for l in 0..real {
                    got.push((
                        f.d[l],
                        [f.u[0][l], f.u[1][l], f.u[2][l]],
                        [f.q[0][l], f.q[1][l], f.q[2][l]],
                        [f.n[0][l], f.n[1][l], f.n[2][l]],
                        1.0 / f.inv_m[l],
                        f.h[l],
                        f.rho[l],
                    ))
                }
            });
            assert_eq!(got.len(), xs.len());
            for (i, (x, g)) in input.iter().zip(&got).enumerate() {
                let u = mat3::scale(mat3::sub(*x, origin), 1.0 / scale);
                let r = foot(&sh, u);
                let tol = 1e-10 * (1.0 + r.d.abs());
                assert!(
                    (g.0 - r.d).abs() <= tol,
                    "case {case} sample {i}: d {} vs {}",
                    g.0,
                    r.d
                );
                // Away from the centre and the medial surface the foot point is well
                // conditioned and agrees closely; near them, to the conditioning.
                let vtol = 1e-7 * (1.0 + r.d.abs());
                for (what, v, w) in [("u", g.1, r.u), ("q", g.2, r.q), ("n", g.3, r.n)] {
                    assert!(
                        mat3::norm(mat3::sub(v, w)) <= vtol,
                        "case {case} sample {i}: {what} {v:?} vs {w:?}"
                    );
                }
                assert!((g.4 - r.m).abs() <= 1e-7 * r.m, "case {case} sample {i}: m");
                assert!(
                    (g.5 - r.h).abs() <= 1e-7 * r.h.abs().max(1.0),
                    "case {case} sample {i}: h"
                );
                let rho = mat3::norm(mat3::mul_vec(&a, mat3::sub(u, b)));
                assert!(
                    (g.6 - rho).abs() <= 1e-12 * (1.0 + rho),
                    "case {case} sample {i}: ρ"
                );
            }
        }
    }

    /// 200,003 samples (more than two threads' minimum, and not a multiple of the lanes) on
    /// the ellipsoid `(a, b)` in the frame `(x − origin)/scale`, each moved by uniform noise of
    /// `noise` (frame units) per axis, from a seeded generator.
    fn samples_about(
        a: &Mat3,
        b: Vec3,
        origin: Vec3,
        scale: f64,
        seed: u64,
        noise: f64,
    ) -> Vec<Vec3> {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let inv = mat3::inverse(a).unwrap();
        (0..200_003)
            .map(|_| {
                let g = [next(), next(), next()];
                let u = mat3::scale(g, 1.0 / mat3::norm(g));
                let p = mat3::add(b, mat3::mul_vec(&inv, u));
                let p = mat3::add(p, [noise * next(), noise * next(), noise * next()]);
                mat3::add(origin, mat3::scale(p, scale))
            })
            .collect()
    }

    /// The pass's normal equations and curvature gradient (threads, lanes, padding, weights)
    /// against the per-sample reference sums, for every model and loss.
    #[test]
    fn evaluation_matches_per_sample_sums() {
        let (a, b, _) = shape();
        let (origin, scale) = ([0.05, 0.1, -0.2], 2.5);
        let xs = samples_about(&a, b, origin, scale, 3, 0.05);
        for model in [Model::Sphere, Model::Diag, Model::Full] {
            let theta = pack(model, &a, b);
            let (am, bm) = unpack(model, &theta);
            let sh = Shape::new(&am, bm).unwrap();
            for loss in [Loss::Squares, Loss::Huber(0.02), Loss::Cauchy(0.03)] {
                let e = evaluate(model, &xs, origin, scale, &theta, loss);
                let p = model.params();
                let mut jtj = nalgebra::DMatrix::<f64>::zeros(p, p);
                let mut jtr = vec![0.0; p];
                let mut hg = vec![0.0; p];
                let (mut cost, mut sum) = (0.0, 0.0);
                for x in &xs {
                    let f = foot(&sh, mat3::scale(mat3::sub(*x, origin), 1.0 / scale));
                    let g: Vec<f64> = match model {
                        Model::Sphere => gradient::<4>(f.u, f.q, f.n, f.m).to_vec(),
                        Model::Diag => gradient::<6>(f.u, f.q, f.n, f.m).to_vec(),
                        Model::Full => gradient::<9>(f.u, f.q, f.n, f.m).to_vec(),
                    };
                    let (c, w) = loss.eval(f.d);
                    cost += c;
                    sum += f.d;
                    for i in 0..p {
                        jtr[i] += w * g[i] * f.d;
                        hg[i] += w * f.h * g[i];
                        for j in 0..p {
                            jtj[(i, j)] += w * g[i] * g[j];
                        }
                    }
                }
                let n = xs.len() as f64;
                let close = |x: f64, y: f64, what: &str| {
                    assert!(
                        (x - y).abs() <= 1e-9 * (x.abs() + n * 1e-3),
                        "{model:?} {loss:?} {what}: {x} vs {y}"
                    );
                };
                close(e.normal.cost, cost, "cost");
                close(e.normal.sum, sum, "sum");
                for i in 0..p {
                    close(e.normal.jtr[i], jtr[i], "jtr");
                    close(e.curvature[i], hg[i], "curvature");
                    for j in 0..p {
                        close(e.normal.jtj[(i, j)], jtj[(i, j)], "jtj");
                    }
                }
            }
        }
    }

    /// The fused pass gives the evaluation at `θ` as [`evaluate`] does and the summary at a
    /// nearby `θ'` as [`summary`] does: radial sums and regions to rounding, each distance to
    /// the second order of the step.
    #[test]
    fn fused_summary_matches_the_separate_passes() {
        let (a, b, _) = shape();
        let (origin, scale) = ([0.05, 0.1, -0.2], 2.5);
        let xs = samples_about(&a, b, origin, scale, 5, 0.02);
        for model in [Model::Sphere, Model::Diag, Model::Full] {
            let theta = pack(model, &a, b);
            // A step of the bias correction's size (1e-4 of the radius per parameter), and
            // its half: the distances' error is of the second order, a quarter at the half.
            let at_step = |h: f64| {
                let then: Vec<f64> = theta
                    .iter()
                    .enumerate()
                    .map(|(k, t)| t + h * (1.0 + k as f64 / 4.0))
                    .collect();
                let (e, s) =
                    evaluate_and_summarise(model, &xs, origin, scale, &theta, &then).unwrap();
                let at = summary(model, &xs, origin, scale, &then, None).unwrap();
                (e, s, at)
            };
            let (e, s, at) = at_step(1e-4);
            let reference = evaluate(model, &xs, origin, scale, &theta, Loss::Squares);
            let n = xs.len() as f64;
            let close = |x: f64, y: f64, tol: f64, what: &str| {
                assert!((x - y).abs() <= tol, "{model:?} {what}: {x} vs {y}");
            };
            let p = model.params();
            close(e.normal.cost, reference.normal.cost, 1e-12 * n, "cost");
            for i in 0..p {
                close(e.normal.jtr[i], reference.normal.jtr[i], 1e-12 * n, "jtr");
                close(
                    e.curvature[i],
                    reference.curvature[i],
                    1e-12 * n,
                    "curvature",
                );
                for j in 0..p {
                    let (x, y) = (e.normal.jtj[(i, j)], reference.normal.jtj[(i, j)]);
                    close(x, y, 1e-12 * n, "jtj");
                }
            }
            assert!(s.normal.is_none());
            close(s.radial.0, at.radial.0, 1e-12 * n, "Σr");
            close(s.radial.1, at.radial.1, 1e-12 * n, "Σr²");
            assert_eq!(s.occupied, at.occupied, "{model:?}");
            assert_eq!(s.d.len(), at.d.len());
            let worst = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            let before = summary(model, &xs, origin, scale, &theta, None).unwrap();
            let shift = worst(&before.d, &at.d);
            let off = worst(&s.d, &at.d);
            assert!(
                shift > 1e-4,
                "{model:?}: the step moves the distances ({shift})"
            );
            assert!(
                off < 1e-2 * shift,
                "{model:?}: distances off by {off} of {shift}"
            );
            let (_, s_half, at_half) = at_step(0.5e-4);
            let off_half = worst(&s_half.d, &at_half.d);
            assert!(
                off_half < 0.3 * off,
                "{model:?}: not second order: {off} at the step, {off_half} at its half"
            );
        }
    }

    #[test]
    fn losses_weight_large_residuals_down() {
        assert_eq!(Loss::Squares.eval(3.0), (9.0, 1.0));
        assert_eq!(Loss::Huber(1.0).eval(0.5), (0.25, 1.0));
        assert_eq!(Loss::Huber(1.0).eval(-3.0), (5.0, 1.0 / 3.0));
        let (c, w) = Loss::Cauchy(2.0).eval(2.0);
        assert!((c - 4.0 * 2f64.ln()).abs() < 1e-15 && (w - 0.5).abs() < 1e-15);
    }
}
