//! The accelerometer's multi-position fit: `a = T K (r − b)` with `|a| = g` in every pose.
//!
//! `r` is a still pose's mean raw sample (LSB), `b` the bias (LSB), `K = diag(k)` the scale
//! (output unit per LSB) and `T` imu_tk's upper-triangular misalignment
//!
//! ```text
//!     | 1  t₀₁ t₀₂ |
//! T = | 0   1  t₁₂ |      (the body frame is the accelerometer's: its x axis, and its
//!     | 0   0   1  |       y axis in the x-y plane, so the three lower entries are zero)
//! ```
//!
//! The nine parameters `θ = (t₀₁, t₀₂, t₁₂, k₀, k₁, k₂, b₀, b₁, b₂)` minimise
//! `Σ_j (|a_j| − g)²` over the `n` poses by Levenberg–Marquardt ([`crate::fit::lm`]) from a
//! linear start (the axis-aligned ellipsoid through the poses). With `u = r − b`,
//! `v = K u`, `a = T v` and `n̂ = a/|a|`, the residual's derivatives are
//! `∂/∂t₀₁ = n̂₀ v₁`, `∂/∂t₀₂ = n̂₀ v₂`, `∂/∂t₁₂ = n̂₁ v₂`, `∂/∂k_i = (Tᵀn̂)_i u_i` and
//! `∂/∂b_i = −(Tᵀn̂)_i k_i`. Standard errors are `√diag(σ² (JᵀJ)⁻¹)` with
//! `σ² = Σ r² / (n − 9)`: the scatter of the poses about the model, so a model error shows
//! in them as well as noise.

use nalgebra::{DMatrix, DVector};

use crate::core::mat3::{self, Mat3, Vec3};
use crate::error::{Error, Result};
use crate::fit::lm::{self, Normal};

/// Parameters of the accelerometer model.
pub const PARAMS: usize = 9;
/// Fewest distinct orientations the fit accepts (its nine parameters plus none to spare
/// would fit any nine poses exactly; nine is imu_tk's floor too, below its default of 12).
pub const MIN_POSES: usize = 9;
/// Poses whose gravity directions are closer than this (degrees) count as one orientation.
pub const SAME_ORIENTATION_DEG: f64 = 10.0;

/// The fitted accelerometer model with standard errors.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AccelFit {
    /// `T`, row-major (upper triangular, unit diagonal).
    pub t: Mat3,
    /// Diagonal of `K`, output unit per LSB.
    pub k: Vec3,
    /// `b`, LSB.
    pub b: Vec3,
    /// Standard errors of `t₀₁, t₀₂, t₁₂`.
    pub t_se: Vec3,
    /// Standard errors of `k`.
    pub k_se: Vec3,
    /// Standard errors of `b`, LSB.
    pub b_se: Vec3,
    /// `|a| − g` per pose, output unit.
    pub residuals: Vec<f64>,
    /// RMS of the residuals, output unit.
    pub residual_rms: f64,
    /// Levenberg–Marquardt steps taken.
    pub iterations: usize,
    /// Covariance of `θ = (t₀₁, t₀₂, t₁₂, k₀, k₁, k₂, b₀, b₁, b₂)`, `σ² (JᵀJ)⁻¹`.
    #[serde(skip)]
    pub covariance: [[f64; PARAMS]; PARAMS],
}

impl AccelFit {
    /// The derivatives of the calibrated unit gravity direction `a/|a|` of the mean raw
    /// sample `r` by `θ` (3 rows of 9): `(I − ââᵀ)/|a| · ∂a/∂θ`.
    pub fn direction_jacobian(&self, r: Vec3) -> [[f64; PARAMS]; 3] {
        let (t, k) = (self.t, self.k);
        let u = mat3::sub(r, self.b);
        let v = [k[0] * u[0], k[1] * u[1], k[2] * u[2]];
        let a = mat3::mul_vec(&t, v);
        let na = mat3::norm(a);
        let ah = mat3::scale(a, 1.0 / na);
        let mut da = [[0.0; PARAMS]; 3];
        da[0][0] = v[1];
        da[0][1] = v[2];
        da[1][2] = v[2];
        for i in 0..3 {
            for row in 0..3 {
                da[row][3 + i] = t[row][i] * u[i];
                da[row][6 + i] = -t[row][i] * k[i];
            }
        }
        std::array::from_fn(|row| {
            std::array::from_fn(|c| {
                let dot: f64 = (0..3).map(|x| ah[x] * da[x][c]).sum();
                (da[row][c] - ah[row] * dot) / na
            })
        })
    }

    /// `T K`, the matrix a calibration file applies to `r − b`.
    pub fn matrix(&self) -> Mat3 {
        let mut m = self.t;
        for row in &mut m {
            for (c, v) in row.iter_mut().enumerate() {
                *v *= self.k[c];
            }
        }
        m
    }

    /// The calibrated vector `T K (r − b)` of one raw sample.
    pub fn apply(&self, r: Vec3) -> Vec3 {
        mat3::mul_vec(&self.matrix(), mat3::sub(r, self.b))
    }
}

fn unpack(p: &[f64]) -> (Mat3, Vec3, Vec3) {
    (
        [[1.0, p[0], p[1]], [0.0, 1.0, p[2]], [0.0, 0.0, 1.0]],
        [p[3], p[4], p[5]],
        [p[6], p[7], p[8]],
    )
}

fn normal(means: &[Vec3], g: f64, p: &[f64]) -> Normal {
    let (t, k, b) = unpack(p);
    let mut jtj = DMatrix::zeros(PARAMS, PARAMS);
    let mut jtr = DVector::zeros(PARAMS);
    let (mut cost, mut sum) = (0.0, 0.0);
    for m in means {
        let u = mat3::sub(*m, b);
        let v = [k[0] * u[0], k[1] * u[1], k[2] * u[2]];
        let a = mat3::mul_vec(&t, v);
        let na = mat3::norm(a);
        let r = na - g;
        let n = mat3::scale(a, 1.0 / na.max(1e-300));
        let tn = mat3::mul_vec(&mat3::transpose(&t), n);
        let j = [
            n[0] * v[1],
            n[0] * v[2],
            n[1] * v[2],
            tn[0] * u[0],
            tn[1] * u[1],
            tn[2] * u[2],
            -tn[0] * k[0],
            -tn[1] * k[1],
            -tn[2] * k[2],
        ];
        for x in 0..PARAMS {
            jtr[x] += j[x] * r;
            for y in 0..PARAMS {
                jtj[(x, y)] += j[x] * j[y];
            }
        }
        cost += r * r;
        sum += r;
    }
    Normal {
        jtj,
        jtr,
        cost,
        sum,
    }
}

/// The axis-aligned ellipsoid `Σ k_i² (r_i − b_i)² = g²` through the poses, by linear least
/// squares on centred, scaled coordinates: the start of the nonlinear fit.
fn linear_start(means: &[Vec3], g: f64) -> Option<[f64; PARAMS]> {
    let n = means.len();
    let mut c = [0.0; 3];
    for m in means {
        for a in 0..3 {
            c[a] += m[a] / n as f64;
        }
    }
    let s = means
        .iter()
        .map(|m| mat3::norm(mat3::sub(*m, c)))
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut a = DMatrix::zeros(n, 6);
    for (j, m) in means.iter().enumerate() {
        for ax in 0..3 {
            let x = (m[ax] - c[ax]) / s;
            a[(j, ax)] = x * x;
            a[(j, 3 + ax)] = x;
        }
    }
    let ones = DVector::from_element(n, 1.0);
    let p = a.svd(true, true).solve(&ones, 1e-12).ok()?;
    let mut rhs = 1.0;
    let mut centre = [0.0; 3];
    for ax in 0..3 {
        if p[ax] <= 0.0 {
            return None;
        }
        centre[ax] = -p[3 + ax] / (2.0 * p[ax]);
        rhs += p[3 + ax] * p[3 + ax] / (4.0 * p[ax]);
    }
    if rhs <= 0.0 {
        return None;
    }
    let mut out = [0.0; PARAMS];
    for ax in 0..3 {
        out[3 + ax] = g * (p[ax] / rhs).sqrt() / s;
        out[6 + ax] = c[ax] + s * centre[ax];
    }
    Some(out)
}

/// Greedy clusters of the gravity directions `d` closer than [`SAME_ORIENTATION_DEG`]: the
/// number of distinct orientations.
pub fn distinct_orientations(d: &[Vec3]) -> usize {
    let cos = SAME_ORIENTATION_DEG.to_radians().cos();
    let mut reps: Vec<Vec3> = Vec::new();
    for v in d {
        if !reps.iter().any(|r| mat3::dot(*r, *v) > cos) {
            reps.push(*v);
        }
    }
    reps.len()
}

/// The body directions (`+x`, `−x`, ...) that no pose's gravity reading comes within 45° of.
pub fn missing_directions(d: &[Vec3]) -> Vec<&'static str> {
    const NAMES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];
    let cos45 = std::f64::consts::FRAC_1_SQRT_2;
    NAMES
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            let (axis, sign) = (i / 2, if i % 2 == 0 { 1.0 } else { -1.0 });
            !d.iter().any(|v| sign * v[axis] > cos45)
        })
        .map(|(_, n)| *n)
        .collect()
}

fn unit_directions(means: &[Vec3], centre: Vec3) -> Vec<Vec3> {
    means
        .iter()
        .map(|m| {
            let u = mat3::sub(*m, centre);
            mat3::scale(u, 1.0 / mat3::norm(u).max(1e-300))
        })
        .collect()
}

fn refusal(means: &[Vec3], centre: Vec3, why: &str) -> Error {
    let d = unit_directions(means, centre);
    let distinct = distinct_orientations(&d);
    let missing = missing_directions(&d);
    let gap = if missing.is_empty() {
        String::new()
    } else {
        format!(
            "; no pose has gravity within 45 deg of the body's {} axis{}",
            missing.join(", "),
            if missing.len() == 1 { "" } else { "es" }
        )
    };
    Error::Degenerate(format!(
        "the accelerometer's still poses cannot determine its 9 parameters ({why}): {} still \
         pose{} in {distinct} distinct orientation{} (need at least {MIN_POSES} well spread over \
         the sphere, imu_tk's protocol uses 30 to 50){gap}; record more poses, each held still \
         for a few seconds, with every axis pointing up and down in turn",
        means.len(),
        if means.len() == 1 { "" } else { "s" },
        if distinct == 1 { "" } else { "s" },
    ))
}

/// Fits the model to the still poses' mean raw samples (LSB), `g` the magnitude a
/// calibrated still sample should have (in the output unit: 1 for g, 9.81 for m/s²).
///
/// Refuses ([`Error::Degenerate`]) fewer than [`MIN_POSES`] distinct orientations, poses
/// that leave the model undetermined, and a fit that does not converge, naming the body
/// directions no pose covered.
pub fn fit(means: &[Vec3], g: f64) -> Result<AccelFit> {
    if !(g.is_finite() && g > 0.0) {
        return Err(Error::Input(format!(
            "gravity {g} must be a positive number"
        )));
    }
    let rough_centre = {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for m in means {
            for a in 0..3 {
                lo[a] = lo[a].min(m[a]);
                hi[a] = hi[a].max(m[a]);
            }
        }
        std::array::from_fn(|a| {
            if means.is_empty() {
                0.0
            } else {
                0.5 * (lo[a] + hi[a])
            }
        })
    };
    let Some(start) = (means.len() >= MIN_POSES)
        .then(|| linear_start(means, g))
        .flatten()
    else {
        return Err(refusal(means, rough_centre, "too few or too narrow poses"));
    };
    let centre = [start[6], start[7], start[8]];
    if distinct_orientations(&unit_directions(means, centre)) < MIN_POSES {
        return Err(refusal(means, centre, "too few distinct orientations"));
    }
    let dof = means.len() - PARAMS;
    let sol = lm::minimise(
        start.to_vec(),
        |p| normal(means, g, p),
        200,
        lm::tolerance_for(1e-3, dof),
    );
    let (t, k, b) = unpack(&sol.theta);
    let centre = b;
    let Some(inv) = sol.normal.jtj.clone().try_inverse() else {
        return Err(refusal(means, centre, "the normal equations are singular"));
    };
    let sigma2 = if dof > 0 {
        sol.normal.cost / dof as f64
    } else {
        f64::NAN
    };
    let se: Vec<f64> = (0..PARAMS)
        .map(|i| (sigma2 * inv[(i, i)]).max(0.0).sqrt())
        .collect();
    let finite = sol.theta.iter().all(|v| v.is_finite()) && k.iter().all(|v| *v > 0.0);
    // A parameter known no better than its own size (a scale) or than the span of the data
    // (a bias) is not determined by these poses.
    let span = means
        .iter()
        .map(|m| mat3::norm(mat3::sub(*m, centre)))
        .fold(0.0, f64::max);
    let undetermined = (0..3).any(|i| se[3 + i] > 0.5 * k[i] || se[6 + i] > span)
        || se[..3].iter().any(|s| *s > 0.5);
    if !finite || undetermined {
        return Err(refusal(
            means,
            centre,
            "the fit leaves parameters undetermined",
        ));
    }
    let residuals: Vec<f64> = means
        .iter()
        .map(|m| {
            let u = mat3::sub(*m, b);
            mat3::norm(mat3::mul_vec(&t, [k[0] * u[0], k[1] * u[1], k[2] * u[2]])) - g
        })
        .collect();
    let residual_rms =
        (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
    Ok(AccelFit {
        t,
        k,
        b,
        t_se: [se[0], se[1], se[2]],
        k_se: [se[3], se[4], se[5]],
        b_se: [se[6], se[7], se[8]],
        residuals,
        residual_rms,
        iterations: sol.iterations,
        covariance: std::array::from_fn(|i| std::array::from_fn(|j| sigma2 * inv[(i, j)])),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Well spread pose directions: a Fibonacci spiral over the sphere.
    fn poses(n: usize) -> Vec<Vec3> {
        crate::testing::spiral(n)
    }

    /// Noiseless poses of a known sensor: the fit returns its parameters.
    #[test]
    fn recovers_exact_parameters() {
        let t: Mat3 = [[1.0, -0.004, 0.009], [0.0, 1.0, -0.02], [0.0, 0.0, 1.0]];
        let k = [0.00241, 0.00243, 0.00240];
        let b = [33124.0, 33275.0, 32364.0];
        let g = 9.81;
        let tk_inv = mat3::inverse(&[
            [t[0][0] * k[0], t[0][1] * k[1], t[0][2] * k[2]],
            [0.0, k[1], t[1][2] * k[2]],
            [0.0, 0.0, k[2]],
        ])
        .unwrap();
        let means: Vec<Vec3> = poses(14)
            .iter()
            .map(|d| mat3::add(mat3::mul_vec(&tk_inv, mat3::scale(*d, g)), b))
            .collect();
        let f = fit(&means, g).unwrap();
        for i in 0..3 {
            assert!((f.k[i] / k[i] - 1.0).abs() < 1e-9, "{:?}", f.k);
            assert!((f.b[i] - b[i]).abs() < 1e-5, "{:?}", f.b);
        }
        assert!(mat3::max_abs_diff(&f.t, &t) < 1e-9, "{:?}", f.t);
        assert!(f.residual_rms < 1e-9);
    }

    /// Eight poses, or poses all near one hemisphere: refused, naming what is missing.
    #[test]
    fn refuses_too_few_or_one_sided_poses() {
        let b = [100.0, -50.0, 20.0];
        let at = |d: &Vec3| mat3::add(mat3::scale(*d, 400.0), b);
        let eight: Vec<Vec3> = poses(8).iter().map(at).collect();
        let e = fit(&eight, 1.0).unwrap_err().to_string();
        assert!(
            e.contains("8 still poses") && e.contains("at least 9"),
            "{e}"
        );
        // Twelve poses within 40 deg of +z: nothing near -z, +-x, +-y.
        let cap: Vec<Vec3> = (0..12)
            .map(|i| {
                let tilt = (10.0 + 30.0 * (i % 2) as f64).to_radians();
                let az = i as f64 * 0.5;
                [tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos()]
            })
            .map(|d| at(&d))
            .collect();
        let e = fit(&cap, 1.0).unwrap_err();
        assert_eq!(e.exit_code(), 3);
        let m = e.to_string();
        assert!(m.contains("-z"), "{m}");
    }
}
