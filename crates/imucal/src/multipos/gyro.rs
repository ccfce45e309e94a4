//! The gyroscope's multi-position fit: `ω = T K (r − b)` such that the rotation integrated
//! over each motion between two still poses carries the first pose's gravity onto the next's.
//!
//! `r` is a raw sample (LSB), `b` the bias (LSB), `K = diag(k)` the scale (rad/s per LSB) and
//! `T` a misalignment with unit diagonal and six free off-diagonal entries (the gyro's axes
//! relative to the accelerometer's, whose frame is the body frame):
//!
//! ```text
//!     |  1  t₀₁ t₀₂ |
//! T = | t₁₀  1  t₁₂ |
//!     | t₂₀ t₂₁  1  |
//! ```
//!
//! For a motion from still pose `j` to pose `j + 1`, with `ĝ_j` the unit vector of pose `j`'s
//! calibrated mean acceleration, the calibrated rates are integrated from the identity by
//! fourth-order Runge–Kutta on the unit quaternion, `q̇ = ½ q ⊗ (0, ω)` (the body-to-start
//! rotation; imu_tk's scheme: the stage rates are the samples at the step's ends and their
//! mean in the middle, and the quaternion is renormalised after each step). With `R` the
//! rotation of the final `q`, gravity read in the body frame at the end is `Rᵀ ĝ_j`, and the
//! residual is the 3-vector `Rᵀ ĝ_j − ĝ_{j+1}`.
//!
//! The parameters minimise the sum of squared residuals by Levenberg–Marquardt
//! ([`crate::fit::lm`]); their derivatives come exact from the integration itself (forward-mode
//! dual numbers carried through every Runge–Kutta stage). The start is `T = I` with one
//! common scale chosen by a search over a geometric grid. Both vectors are unit, so the
//! residual lies (to first order) in the plane normal to `ĝ_{j+1}`: each motion gives two
//! independent equations, and the standard errors are `√diag(σ² (JᵀJ)⁻¹)` with
//! `σ² = Σ r² / (2m − p)` for `m` motions and `p` parameters. A bias taken from a still
//! interval (not fitted) is uncertain by its sample variance over the interval's length, and
//! its error is common to every motion, so it is propagated:
//! `Cov = σ² A⁻¹ + A⁻¹ C Σ_b Cᵀ A⁻¹` with `A = J_θᵀJ_θ`, `C = J_θᵀJ_b` and `Σ_b` the bias
//! mean's covariance (diagonal). The accelerometer's parameter errors move every gravity
//! direction together and are propagated the same way: `+ G Σ_a Gᵀ` with
//! `G = A⁻¹ J_θᵀ J_a`, `J_a` the residuals' derivatives by the accelerometer's parameters
//! (`Rᵀ ∂ĝ_j − ∂ĝ_{j+1}`) and `Σ_a` their covariance.

use std::ops::{Add, Mul, Sub};

use nalgebra::{DMatrix, DVector};

use crate::core::mat3::{self, Mat3, Vec3};
use crate::error::{Error, Result};
use crate::fit::lm::{self, Normal};
use crate::threads::spawn_or_run;

/// The misalignment and scale parameters (the bias adds three when it is fitted).
pub const PARAMS: usize = 9;

/// One motion between two still poses.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Unit gravity direction of the pose before (calibrated accelerometer, body frame).
    pub g_before: Vec3,
    /// Unit gravity direction of the pose after.
    pub g_after: Vec3,
    /// Raw gyro samples over the motion, LSB.
    pub raw: Vec<Vec3>,
    /// Time steps between consecutive samples, s (one fewer than `raw`).
    pub dt: Vec<f64>,
    /// Derivatives of `g_before` by the accelerometer's parameters (zero if taken as exact).
    pub dg_before: [[f64; ACC_PARAMS]; 3],
    /// Derivatives of `g_after` by the accelerometer's parameters.
    pub dg_after: [[f64; ACC_PARAMS]; 3],
}

/// The accelerometer parameters the gravity directions depend on.
pub const ACC_PARAMS: usize = super::accel::PARAMS;

/// The fitted gyroscope model with standard errors (rates in rad/s).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GyroFit {
    /// `T`, row-major (unit diagonal).
    pub t: Mat3,
    /// Diagonal of `K`, rad/s per LSB.
    pub k: Vec3,
    /// `b`, LSB.
    pub b: Vec3,
    /// Standard errors of `T` (0 on the diagonal).
    pub t_se: Mat3,
    /// Standard errors of `k`, rad/s per LSB.
    pub k_se: Vec3,
    /// Standard errors of `b`, LSB: from the fit, or of the still mean it was taken from.
    pub b_se: Option<Vec3>,
    /// Angle between `Rᵀ ĝ_j` and `ĝ_{j+1}` per motion, degrees.
    pub residual_deg: Vec<f64>,
    /// RMS of the residual vectors' components, dimensionless (radians for small errors).
    pub residual_rms: f64,
    /// Levenberg–Marquardt steps taken.
    pub iterations: usize,
}

impl GyroFit {
    /// `T K`, the matrix a calibration file applies to `r − b` (rad/s per LSB).
    pub fn matrix(&self) -> Mat3 {
        tk(&self.t, &self.k)
    }
}

fn tk(t: &Mat3, k: &Vec3) -> Mat3 {
    let mut m = *t;
    for row in &mut m {
        for (c, v) in row.iter_mut().enumerate() {
            *v *= k[c];
        }
    }
    m
}

/// A number with its derivatives by `N` parameters.
#[derive(Debug, Clone, Copy)]
struct Dual<const N: usize> {
    v: f64,
    d: [f64; N],
}

impl<const N: usize> Dual<N> {
    fn cst(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }
    fn var(v: f64, i: usize) -> Self {
        let mut d = [0.0; N];
        if i < N {
            d[i] = 1.0;
        }
        Dual { v, d }
    }
    fn scale(self, k: f64) -> Self {
        Dual {
            v: self.v * k,
            d: self.d.map(|x| x * k),
        }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Dual {
            v: self.v - o.v,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    // The product rule: (uv)' = u'v + uv'.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Self) -> Self {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]),
        }
    }
}

type Quat<const N: usize> = [Dual<N>; 4];
type V3<const N: usize> = [Dual<N>; 3];

/// `½ q ⊗ (0, ω)`.
fn qdot<const N: usize>(q: &Quat<N>, w: &V3<N>) -> Quat<N> {
    let [a, b, c, d] = *q;
    [
        (Dual::cst(0.0) - b * w[0] - c * w[1] - d * w[2]).scale(0.5),
        (a * w[0] + c * w[2] - d * w[1]).scale(0.5),
        (a * w[1] - b * w[2] + d * w[0]).scale(0.5),
        (a * w[2] + b * w[1] - c * w[0]).scale(0.5),
    ]
}

fn axpy<const N: usize>(q: &Quat<N>, h: f64, k: &Quat<N>) -> Quat<N> {
    std::array::from_fn(|i| q[i] + k[i].scale(h))
}

/// One Runge–Kutta step of `dt` seconds from the rate `w0` to `w1`, renormalised.
fn rk4<const N: usize>(q: &Quat<N>, w0: &V3<N>, w1: &V3<N>, dt: f64) -> Quat<N> {
    let wm: V3<N> = std::array::from_fn(|i| (w0[i] + w1[i]).scale(0.5));
    let k1 = qdot(q, w0);
    let k2 = qdot(&axpy(q, 0.5 * dt, &k1), &wm);
    let k3 = qdot(&axpy(q, 0.5 * dt, &k2), &wm);
    let k4 = qdot(&axpy(q, dt, &k3), w1);
    let next: Quat<N> = std::array::from_fn(|i| {
        q[i] + (k1[i] + k2[i].scale(2.0) + k3[i].scale(2.0) + k4[i]).scale(dt / 6.0)
    });
    let n2 = next[0] * next[0] + next[1] * next[1] + next[2] * next[2] + next[3] * next[3];
    let n = n2.v.sqrt();
    // d(q/|q|) = dq/|q| − q (q·dq)/|q|³, with q·dq = ½ d|q|².
    let inv = 1.0 / n;
    next.map(|x| Dual {
        v: x.v * inv,
        d: std::array::from_fn(|i| x.d[i] * inv - x.v * 0.5 * n2.d[i] * inv * inv * inv),
    })
}

/// `Rᵀ v` for the rotation of the unit quaternion `q` (body to start frame).
fn rotate_back<const N: usize>(q: &Quat<N>, v: Vec3) -> V3<N> {
    let [w, x, y, z] = *q;
    let two = |a: Dual<N>, b: Dual<N>| (a * b).scale(2.0);
    let one = Dual::cst(1.0);
    let r = [
        [
            one - two(y, y) - two(z, z),
            two(x, y) - two(w, z),
            two(x, z) + two(w, y),
        ],
        [
            two(x, y) + two(w, z),
            one - two(x, x) - two(z, z),
            two(y, z) - two(w, x),
        ],
        [
            two(x, z) - two(w, y),
            two(y, z) + two(w, x),
            one - two(x, x) - two(y, y),
        ],
    ];
    std::array::from_fn(|c| r[0][c].scale(v[0]) + r[1][c].scale(v[1]) + r[2][c].scale(v[2]))
}

/// The parameters `(t₀₁, t₀₂, t₁₀, t₁₂, t₂₀, t₂₁, k₀, k₁, k₂[, b₀, b₁, b₂])` as duals
/// (derivatives for the first `N` of them).
fn params<const N: usize>(p: &[f64]) -> ([[Dual<N>; 3]; 3], V3<N>, V3<N>) {
    let v = |i: usize| Dual::var(p[i], i);
    let one = Dual::cst(1.0);
    let t = [[one, v(0), v(1)], [v(2), one, v(3)], [v(4), v(5), one]];
    let k = [v(6), v(7), v(8)];
    let b = if p.len() > PARAMS {
        [v(9), v(10), v(11)]
    } else {
        [Dual::cst(0.0); 3]
    };
    (t, k, b)
}

fn rate<const N: usize>(
    t: &[[Dual<N>; 3]; 3],
    k: &V3<N>,
    b: &V3<N>,
    base: &Vec3,
    r: &Vec3,
) -> V3<N> {
    let v: V3<N> = std::array::from_fn(|i| k[i] * (Dual::cst(r[i] - base[i]) - b[i]));
    std::array::from_fn(|row| t[row][0] * v[0] + t[row][1] * v[1] + t[row][2] * v[2])
}

/// The residual `Rᵀ ĝ_before − ĝ_after` of one motion, with derivatives, for parameters `p`
/// (the bias entries, if any, are corrections to `base`).
fn residual<const N: usize>(m: &Motion, base: &Vec3, p: &[f64]) -> V3<N> {
    let q = integrate::<N>(m, base, p);
    let g = rotate_back(&q, m.g_before);
    std::array::from_fn(|i| g[i] - Dual::cst(m.g_after[i]))
}

/// The final quaternion of one motion.
fn integrate<const N: usize>(m: &Motion, base: &Vec3, p: &[f64]) -> Quat<N> {
    let (t, k, b) = params::<N>(p);
    let mut q: Quat<N> = [
        Dual::cst(1.0),
        Dual::cst(0.0),
        Dual::cst(0.0),
        Dual::cst(0.0),
    ];
    let mut w0 = rate(&t, &k, &b, base, &m.raw[0]);
    for (i, dt) in m.dt.iter().enumerate() {
        let w1 = rate(&t, &k, &b, base, &m.raw[i + 1]);
        q = rk4(&q, &w0, &w1, *dt);
        w0 = w1;
    }
    q
}

/// `Σ J_θᵀ J_a` over every residual, `N × ACC_PARAMS`.
fn acc_cross<const N: usize>(motions: &[Motion], base: &Vec3, p: &[f64]) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(N, ACC_PARAMS);
    for m in motions {
        let q = integrate::<N>(m, base, p);
        let g = rotate_back(&q, m.g_before);
        // Rᵀ ∂ĝ_before: rotate each column of the Jacobian back.
        let q0: Quat<0> = q.map(|x| Dual::cst(x.v));
        let cols: Vec<V3<0>> = (0..ACC_PARAMS)
            .map(|c| rotate_back(&q0, std::array::from_fn(|r| m.dg_before[r][c])))
            .collect();
        for row in 0..3 {
            for c in 0..ACC_PARAMS {
                let ja = cols[c][row].v - m.dg_after[row][c];
                for x in 0..N {
                    out[(x, c)] += g[row].d[x] * ja;
                }
            }
        }
    }
    out
}

fn normal<const N: usize>(motions: &[Motion], base: &Vec3, p: &[f64]) -> Normal {
    let per: Vec<V3<N>> = std::thread::scope(|s| {
        let half = motions.len() / 2;
        let (a, b) = motions.split_at(half);
        let other = spawn_or_run(s, || {
            b.iter()
                .map(|m| residual::<N>(m, base, p))
                .collect::<Vec<_>>()
        });
        let mut out: Vec<V3<N>> = a.iter().map(|m| residual::<N>(m, base, p)).collect();
        out.extend(other.join());
        out
    });
    let mut jtj = DMatrix::zeros(N, N);
    let mut jtr = DVector::zeros(N);
    let (mut cost, mut sum) = (0.0, 0.0);
    for r in per.iter().flatten() {
        for x in 0..N {
            jtr[x] += r.d[x] * r.v;
            for y in 0..N {
                jtj[(x, y)] += r.d[x] * r.d[y];
            }
        }
        cost += r.v * r.v;
        sum += r.v;
    }
    Normal {
        jtj,
        jtr,
        cost,
        sum,
    }
}

fn cost(motions: &[Motion], base: &Vec3, p: &[f64]) -> f64 {
    motions
        .iter()
        .map(|m| {
            residual::<0>(m, base, p)
                .iter()
                .map(|r| r.v * r.v)
                .sum::<f64>()
        })
        .sum()
}

/// The common scale (rad/s per LSB, `T = I`) that best carries gravity across the motions,
/// from a geometric grid of eight steps per decade over 10⁻⁸ to 1, refined once.
fn scale_start(motions: &[Motion], base: &Vec3) -> f64 {
    let at = |k: f64| cost(motions, base, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k, k, k]);
    let grid = |lo: f64, step: f64, n: usize| {
        (0..n)
            .map(|i| lo * step.powi(i as i32))
            .map(|k| (k, at(k)))
            .fold((lo, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
    };
    let step = 10f64.powf(1.0 / 8.0);
    let (best, _) = grid(1e-8, step, 65);
    let fine = step.powf(1.0 / 8.0);
    grid(best / step, fine, 17).0
}

/// The angle (degrees) between the unit vectors `a` and `b`.
pub fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    mat3::norm(mat3::cross(a, b))
        .atan2(mat3::dot(a, b))
        .to_degrees()
}

/// Turns smaller than this (degrees, between consecutive gravity directions) carry no
/// information on the gyro's scale.
pub const MIN_TURN_DEG: f64 = 10.0;

/// Fits `T`, `K` (and `b` when `fit_bias`) to the motions, the bias starting at (or fixed
/// to) `bias` (LSB); `bias_var` is the variance of a fixed bias's estimate per axis (LSB²,
/// the sample variance over the samples averaged divided by their number), propagated into
/// the standard errors.
///
/// Refuses ([`Error::Degenerate`]) when no motion turns the gravity direction by
/// [`MIN_TURN_DEG`] or more, when the motions are too few for the parameters, and when the
/// fit leaves a parameter undetermined.
pub fn fit(
    motions: &[Motion],
    bias: Vec3,
    bias_var: Vec3,
    fit_bias: bool,
    acc_cov: &[[f64; ACC_PARAMS]; ACC_PARAMS],
) -> Result<GyroFit> {
    let turning = motions
        .iter()
        .filter(|m| angle_deg(m.g_before, m.g_after) >= MIN_TURN_DEG)
        .count();
    if turning == 0 {
        return Err(Error::Degenerate(format!(
            "no motion between the still poses turns the gravity direction by {MIN_TURN_DEG} deg \
             or more ({} motion{} found): the gyroscope's scale and misalignment cannot be seen; \
             turn the device to a new orientation between every two still poses",
            motions.len(),
            if motions.len() == 1 { "" } else { "s" }
        )));
    }
    let p = PARAMS + if fit_bias { 3 } else { 0 };
    if 2 * motions.len() < p + 3 {
        return Err(Error::Degenerate(format!(
            "{} motion{} between still poses cannot determine the gyroscope's {p} parameters \
             (each gives two equations; need at least {}); record more poses",
            motions.len(),
            if motions.len() == 1 { "" } else { "s" },
            (p + 3).div_ceil(2)
        )));
    }
    for m in motions {
        if m.raw.len() != m.dt.len() + 1 || m.raw.is_empty() {
            return Err(Error::Input(format!(
                "a motion has {} samples and {} time steps (expected one fewer step)",
                m.raw.len(),
                m.dt.len()
            )));
        }
    }
    let k0 = scale_start(motions, &bias);
    let mut start = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k0, k0, k0];
    if fit_bias {
        start.extend([0.0; 3]);
    }
    let dof = 2 * motions.len() - p;
    let tol = lm::tolerance_for(1e-3, dof);
    let sol = if fit_bias {
        lm::minimise(start, |x| normal::<12>(motions, &bias, x), 100, tol)
    } else {
        lm::minimise(start, |x| normal::<9>(motions, &bias, x), 100, tol)
    };
    let th = &sol.theta;
    let undetermined = || {
        Error::Degenerate(format!(
            "the {} motions between still poses leave the gyroscope's parameters undetermined \
             (the turns do not exercise every axis): turn about each of x, y and z between poses",
            motions.len()
        ))
    };
    let inv = sol
        .normal
        .jtj
        .clone()
        .try_inverse()
        .ok_or_else(undetermined)?;
    let sigma2 = sol.normal.cost / dof as f64;
    let mut cov = &inv * sigma2;
    if !fit_bias {
        let mut at = th.clone();
        at.extend([0.0; 3]);
        let full = normal::<12>(motions, &bias, &at);
        let c = full.jtj.view((0, PARAMS), (PARAMS, 3)).into_owned();
        let sb = DMatrix::from_diagonal(&DVector::from_column_slice(&bias_var));
        let g = &inv * c;
        cov += &g * sb * g.transpose();
    }
    let cross = if fit_bias {
        acc_cross::<12>(motions, &bias, th)
    } else {
        acc_cross::<9>(motions, &bias, th)
    };
    let sa = DMatrix::from_fn(ACC_PARAMS, ACC_PARAMS, |i, j| acc_cov[i][j]);
    let g = &inv * cross;
    cov += &g * sa * g.transpose();
    let se: Vec<f64> = (0..p).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
    let k = [th[6], th[7], th[8]];
    if th.iter().any(|v| !v.is_finite())
        || (0..3).any(|i| k[i] <= 0.0 || se[6 + i] > 0.5 * k[i])
        || se[..6].iter().any(|s| *s > 0.5)
    {
        return Err(undetermined());
    }
    let t = [
        [1.0, th[0], th[1]],
        [th[2], 1.0, th[3]],
        [th[4], th[5], 1.0],
    ];
    let t_se = [
        [0.0, se[0], se[1]],
        [se[2], 0.0, se[3]],
        [se[4], se[5], 0.0],
    ];
    let (b, b_se) = if fit_bias {
        (
            [bias[0] + th[9], bias[1] + th[10], bias[2] + th[11]],
            Some([se[9], se[10], se[11]]),
        )
    } else {
        (bias, Some(bias_var.map(f64::sqrt)))
    };
    let residual_deg = motions
        .iter()
        .map(|m| {
            let r = residual::<0>(m, &bias, th);
            let end: Vec3 = std::array::from_fn(|i| r[i].v + m.g_after[i]);
            angle_deg(end, m.g_after)
        })
        .collect();
    Ok(GyroFit {
        t,
        k,
        b,
        t_se,
        k_se: [se[6], se[7], se[8]],
        b_se,
        residual_deg,
        residual_rms: (sol.normal.cost / (3 * motions.len()) as f64).sqrt(),
        iterations: sol.iterations,
    })
}

/// Integrates calibrated rates (rad/s) by the same Runge–Kutta scheme and returns `Rᵀ v`:
/// a vector fixed in the start frame, read in the body frame at the end.
pub fn carry(rates: &[Vec3], dt: &[f64], v: Vec3) -> Vec3 {
    let c = |x: &Vec3| -> V3<0> { x.map(Dual::cst) };
    let mut q: Quat<0> = [
        Dual::cst(1.0),
        Dual::cst(0.0),
        Dual::cst(0.0),
        Dual::cst(0.0),
    ];
    for (i, h) in dt.iter().enumerate().take(rates.len().saturating_sub(1)) {
        q = rk4(&q, &c(&rates[i]), &c(&rates[i + 1]), *h);
    }
    rotate_back(&q, v).map(|x| x.v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant rate ω about z for 1 s: `Rᵀ x = (cos ω, −sin ω, 0)` (RK4 error `O(ωΔt)⁵` per step).
    #[test]
    fn rk4_matches_a_constant_rotation() {
        let w = 1.3;
        let n = 101;
        let rates = vec![[0.0, 0.0, w]; n];
        let dt = vec![0.01; n - 1];
        let v = carry(&rates, &dt, [1.0, 0.0, 0.0]);
        assert!(
            (v[0] - w.cos()).abs() < 1e-9 && (v[1] + w.sin()).abs() < 1e-9,
            "{v:?}"
        );
    }

    /// The dual-number derivatives agree with central differences.
    #[test]
    fn derivatives_match_finite_differences() {
        let raw: Vec<Vec3> = (0..60)
            .map(|i| {
                let s = i as f64 / 60.0;
                [
                    100.0 + 3000.0 * (3.0 * s).sin(),
                    -50.0 + 2000.0 * s,
                    7.0 - 2500.0 * (2.0 * s).cos(),
                ]
            })
            .collect();
        let m = Motion {
            g_before: [0.0, 0.0, 1.0],
            g_after: [0.0, 1.0, 0.0],
            dt: vec![0.01; raw.len() - 1],
            raw,
            dg_before: [[0.0; ACC_PARAMS]; 3],
            dg_after: [[0.0; ACC_PARAMS]; 3],
        };
        let base = [10.0, -5.0, 3.0];
        let p = [
            0.01, -0.02, 0.005, 0.03, -0.01, 0.02, 2.1e-4, 2.0e-4, 1.9e-4, 1.0, -2.0, 0.5,
        ];
        let r = residual::<12>(&m, &base, &p);
        for j in 0..12 {
            // Steps large enough that rounding stays below 1e-9 of the derivative.
            let h = [
                1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-9, 1e-9, 1e-9, 1e-3, 1e-3, 1e-3,
            ][j];
            let mut a = p;
            let mut b = p;
            a[j] += h;
            b[j] -= h;
            let ra = residual::<0>(&m, &base, &a);
            let rb = residual::<0>(&m, &base, &b);
            for i in 0..3 {
                let fd = (ra[i].v - rb[i].v) / (2.0 * h);
                let tol = 1e-6 * (fd.abs() + r[i].d[j].abs()) + 1e-9;
                assert!(
                    (fd - r[i].d[j]).abs() < tol,
                    "param {j} axis {i}: {fd} vs {}",
                    r[i].d[j]
                );
            }
        }
    }

    /// Poses that all read the same gravity direction: no turn to see the scale by.
    #[test]
    fn refuses_motions_that_do_not_turn() {
        let m = Motion {
            g_before: [0.0, 0.0, 1.0],
            g_after: [0.0, 0.0, 1.0],
            raw: vec![[1.0, 2.0, 3.0]; 50],
            dt: vec![0.01; 49],
            dg_before: [[0.0; ACC_PARAMS]; 3],
            dg_after: [[0.0; ACC_PARAMS]; 3],
        };
        let motions = vec![m; 12];
        let e = fit(
            &motions,
            [0.0; 3],
            [0.0; 3],
            false,
            &[[0.0; ACC_PARAMS]; ACC_PARAMS],
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 3);
        assert!(
            e.to_string().contains("no motion between the still poses"),
            "{e}"
        );
    }
}
