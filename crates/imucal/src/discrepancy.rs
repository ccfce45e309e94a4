//! The distance between two calibrations of the same raw counts (usually a fit and a
//! simulator's truth, or a calibration and what a target keeps of it), over the sphere of
//! true directions. [`crate::compare`] loads the two sides from any file imucal reads and
//! re-exports [`compare`] and [`Comparison`]; [`crate::export`] uses them to say what a
//! target drops. This module needs only the calibration file and rotation angles.
//!
//! Both calibrations map the same raw counts `r` to vectors: `t(r) = M_t (s_t r − b_t)` (the
//! reference, field `F_t`) and `c(r) = M_c (s_c r − b_c)` (field `F_c`). Normalising each by its
//! field and composing `c` with the inverse of `t` gives the map a perfect calibration would
//! make the identity, from the unit sphere of true directions to the calibrated output:
//!
//! ```text
//! g(u) = L u + d,   L = (s_c F_t)/(s_t F_c) · M_c M_t⁻¹,   d = M_c (s_c b_t / s_t − b_c) / F_c
//! ```
//!
//! From it:
//!
//! * `offset_error`: `|b_t/s_t − b_c/s_c| · s_t`, the distance between the two zero points, in
//!   the reference's input-scaled unit (g, µT); also in LSB;
//! * `matrix_error`: `‖L − I‖_F` (dimensionless; 0.01 is a 1 % error);
//! * the polar decomposition `L = R P` (`R` a rotation, `P` symmetric positive definite):
//!   `rotation_deg`, the angle of `R`, is the frame rotation a sphere fit cannot see, and
//!   `shape_error = ‖P − I‖_F` is the matrix error without it;
//! * `max_angle_error_deg`: the worst angle between `g(u)` and `u` over the unit sphere
//!   (found on a 4096-point Fibonacci grid, then refined locally from the 8 worst points by a
//!   shrinking pattern search to 1e-10 rad), and `max_angle_error_no_rotation_deg`, the same
//!   for `Rᵀ g(u)`;
//! * `max_norm_error`, `rms_norm_error`: the worst and RMS of `|g(u)| − 1` over the sphere,
//!   as a fraction of the field.

use nalgebra::Matrix3;
use serde::Serialize;

use crate::calfile::CalibrationFile;
use crate::core::mat3::{self, Mat3, Vec3};
use crate::error::{Error, Result};

/// How far a calibration is from a reference; see the module docs for each figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The sensor compared.
    pub sensor: String,
    /// Zero-point distance, in the reference's input-scaled unit (`offset_unit`).
    pub offset_error: f64,
    /// Zero-point distance, in raw LSB.
    pub offset_error_lsb: f64,
    /// Unit of `offset_error`: the reference's output unit (g, µT, deg/s).
    pub offset_unit: String,
    /// `‖L − I‖_F`, dimensionless.
    pub matrix_error: f64,
    /// `‖P − I‖_F`, the matrix error once the frame rotation is removed.
    pub shape_error: f64,
    /// Angle of the rotation factor `R` of `L`, degrees.
    pub rotation_deg: f64,
    /// Worst direction error over the sphere, degrees.
    pub max_angle_error_deg: f64,
    /// The true direction (unit vector) where the worst direction error occurs.
    pub worst_direction: Vec3,
    /// Worst direction error once the frame rotation is removed, degrees.
    pub max_angle_error_no_rotation_deg: f64,
    /// Worst `| |g(u)| − 1 |` over the sphere, fraction of the field.
    pub max_norm_error: f64,
    /// RMS of `|g(u)| − 1` over the sphere grid, fraction of the field.
    pub rms_norm_error: f64,
}

/// Compares `cal` with `reference` (see the module docs). Errors: [`Error::Input`] when the
/// two are for different sensors, or a field is not positive.
pub fn compare(reference: &CalibrationFile, cal: &CalibrationFile) -> Result<Comparison> {
    if reference.sensor != cal.sensor {
        return Err(Error::Input(format!(
            "cannot compare a {} calibration with a {} calibration",
            reference.sensor, cal.sensor
        )));
    }
    for f in [reference, cal] {
        if !(f.field.is_finite() && f.field > 0.0) {
            return Err(Error::Input(format!(
                "calibration field must be positive, got {}",
                f.field
            )));
        }
    }
    let (st, sc) = (reference.input_scale, cal.input_scale);
    let (ft, fc) = (reference.field, cal.field);
    let inv_t = mat3::inverse(&reference.matrix)
        .ok_or_else(|| Error::Input("reference calibration matrix is singular".into()))?;
    let k = (sc * ft) / (st * fc);
    let l = mat3::mul(&cal.matrix, &inv_t).map(|row| row.map(|x| x * k));
    let zt = reference.offset.map(|b| b / st);
    let zc = cal.offset.map(|b| b / sc);
    let dz = mat3::sub(zt, zc);
    let d = mat3::scale(mat3::mul_vec(&cal.matrix, mat3::scale(dz, sc)), 1.0 / fc);

    let (rot, p) = polar(&l);
    let rot_t = mat3::transpose(&rot);
    let g = |u: Vec3| mat3::add(mat3::mul_vec(&l, u), d);
    let angle = |u: Vec3| angle_between(g(u), u);
    let angle_nr = |u: Vec3| angle_between(mat3::mul_vec(&rot_t, g(u)), u);
    let norm_err = |u: Vec3| (mat3::norm(g(u)) - 1.0).abs();

    let grid = fibonacci_sphere(4096);
    let (worst_a, max_a) = maximise(&grid, &angle);
    let (_, max_anr) = maximise(&grid, &angle_nr);
    let (_, max_n) = maximise(&grid, &norm_err);
    let rms_n = (grid.iter().map(|&u| norm_err(u).powi(2)).sum::<f64>() / grid.len() as f64).sqrt();
    let eye = mat3::IDENTITY;
    let c = Comparison {
        sensor: reference.sensor.clone(),
        offset_error: mat3::norm(dz) * st,
        offset_error_lsb: mat3::norm(dz),
        offset_unit: reference.output_unit.clone(),
        matrix_error: frobenius_diff(&l, &eye),
        shape_error: frobenius_diff(&p, &eye),
        rotation_deg: crate::sim::rotation::angle(&rot).to_degrees(),
        max_angle_error_deg: max_a.to_degrees(),
        worst_direction: worst_a,
        max_angle_error_no_rotation_deg: max_anr.to_degrees(),
        max_norm_error: max_n,
        rms_norm_error: rms_n,
    };
    let figures = [
        c.offset_error,
        c.offset_error_lsb,
        c.matrix_error,
        c.shape_error,
        c.rotation_deg,
        c.max_angle_error_deg,
        c.max_angle_error_no_rotation_deg,
        c.max_norm_error,
        c.rms_norm_error,
    ];
    if !figures
        .iter()
        .chain(&c.worst_direction)
        .all(|x| x.is_finite())
    {
        return Err(Error::Input(format!(
            "the two {} calibrations are too far apart to compare (a figure is not finite): \
             check that both take the same raw input (input_scale {} and {})",
            reference.sensor, reference.input_scale, cal.input_scale
        )));
    }
    Ok(c)
}

/// The angle between two vectors, radians, by `atan2(|a×b|, a·b)` (accurate near 0 and π).
fn angle_between(a: Vec3, b: Vec3) -> f64 {
    mat3::norm(mat3::cross(a, b)).atan2(mat3::dot(a, b))
}

fn frobenius_diff(a: &Mat3, b: &Mat3) -> f64 {
    let mut s = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            s += (a[i][j] - b[i][j]).powi(2);
        }
    }
    s.sqrt()
}

/// Polar decomposition `L = R P` by the SVD `L = U Σ Vᵀ`: `R = U Vᵀ`, `P = V Σ Vᵀ`. For
/// `det L < 0` (a reflection) the smallest singular direction is flipped, so that `R` stays a
/// proper rotation and `P` absorbs the sign.
pub(crate) fn polar(l: &Mat3) -> (Mat3, Mat3) {
    let m = Matrix3::from_fn(|i, j| l[i][j]);
    let svd = m.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return (mat3::IDENTITY, *l);
    };
    let mut sigma = svd.singular_values;
    let mut u = u;
    if (u * vt).determinant() < 0.0 {
        let (imin, _) = sigma.argmin();
        for r in 0..3 {
            u[(r, imin)] = -u[(r, imin)];
        }
        sigma[imin] = -sigma[imin];
    }
    let r = u * vt;
    let p = vt.transpose() * Matrix3::from_diagonal(&sigma) * vt;
    let to =
        |x: Matrix3<f64>| -> Mat3 { std::array::from_fn(|i| std::array::from_fn(|j| x[(i, j)])) };
    (to(r), to(p))
}

/// `n` nearly uniform points on the unit sphere (Fibonacci lattice).
pub fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect()
}

/// The maximum of `f` over the unit sphere: the grid's 8 best points, each refined by a
/// pattern search in its tangent plane (step from the grid spacing down to 1e-10 rad).
fn maximise(grid: &[Vec3], f: &dyn Fn(Vec3) -> f64) -> (Vec3, f64) {
    let mut scored: Vec<(f64, Vec3)> = grid.iter().map(|&u| (f(u), u)).collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let spacing = (4.0 * std::f64::consts::PI / grid.len() as f64).sqrt();
    let mut best = (scored[0].1, scored[0].0);
    for &(v0, u0) in scored.iter().take(8) {
        let (mut u, mut v) = (u0, v0);
        let mut step = spacing;
        while step > 1e-10 {
            let (e1, e2) = tangent_basis(u);
            let mut moved = false;
            for dir in [e1, e2, mat3::scale(e1, -1.0), mat3::scale(e2, -1.0)] {
                let c = mat3::add(u, mat3::scale(dir, step));
                let c = mat3::scale(c, 1.0 / mat3::norm(c));
                let fc = f(c);
                if fc > v {
                    u = c;
                    v = fc;
                    moved = true;
                    break;
                }
            }
            if !moved {
                step /= 2.0;
            }
        }
        if v > best.1 {
            best = (u, v);
        }
    }
    best
}

/// Two unit vectors orthogonal to `u` and each other.
fn tangent_basis(u: Vec3) -> (Vec3, Vec3) {
    let helper = if u[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = mat3::cross(u, helper);
    let e1 = mat3::scale(e1, 1.0 / mat3::norm(e1));
    (e1, mat3::cross(u, e1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{Calibration, SensorKind};
    use crate::sim::rotation;

    fn truth() -> CalibrationFile {
        let cal = Calibration::new(
            [
                [1.02, 0.01, -0.02],
                [0.005, 0.97, 0.01],
                [-0.01, 0.02, 1.04],
            ],
            [0.05, -0.03, 0.02],
            1.0 / 16384.0,
        )
        .unwrap();
        CalibrationFile::new(
            SensorKind::Accel,
            "truth",
            "simulated",
            &cal,
            "LSB",
            "g",
            1.0,
        )
    }

    fn with(base: &CalibrationFile, matrix: Mat3, offset: Vec3) -> CalibrationFile {
        let mut f = base.clone();
        f.matrix = matrix;
        f.offset = offset;
        f
    }

    #[test]
    fn identical_is_zero() {
        let t = truth();
        let c = compare(&t, &t).unwrap();
        assert!(c.offset_error == 0.0 && c.matrix_error < 1e-15);
        assert!(c.max_angle_error_deg < 1e-6 && c.max_norm_error < 1e-14);
    }

    #[test]
    fn offset_perturbation_matches_closed_form() {
        // Shifting the offset by δ gives g(u) = u + d with d = −M_t δ / F: the worst angle
        // between u and u + d is asin(|d|), the worst norm error |d|.
        let t = truth();
        let delta = [0.004, -0.002, 0.003];
        let c = with(&t, t.matrix, mat3::add(t.offset, delta));
        let r = compare(&t, &c).unwrap();
        assert!((r.offset_error - mat3::norm(delta)).abs() < 1e-15);
        assert!((r.offset_error_lsb - mat3::norm(delta) * 16384.0).abs() < 1e-9);
        assert!(r.matrix_error < 1e-14 && r.rotation_deg < 1e-9);
        let d = mat3::norm(mat3::mul_vec(&t.matrix, delta));
        assert!((r.max_angle_error_deg - d.asin().to_degrees()).abs() < 1e-7);
        assert!((r.max_norm_error - d).abs() < 1e-10);
    }

    #[test]
    fn rotation_perturbation_matches_closed_form() {
        // c = R_θ ∘ t: L = R_θ, so ‖L − I‖_F = 2√2 sin(θ/2), the worst angle is θ (directions
        // perpendicular to the axis), and without the rotation nothing is left.
        let t = truth();
        let theta = 2f64.to_radians();
        let r = rotation::exp(mat3::scale([0.6, 0.0, 0.8], theta));
        let c = with(&t, mat3::mul(&r, &t.matrix), t.offset);
        let x = compare(&t, &c).unwrap();
        let expect = 2.0 * 2f64.sqrt() * (theta / 2.0).sin();
        assert!((x.matrix_error - expect).abs() < 1e-12);
        assert!((x.rotation_deg - 2.0).abs() < 1e-9);
        assert!(x.shape_error < 1e-12);
        assert!((x.max_angle_error_deg - 2.0).abs() < 1e-7);
        assert!(x.max_angle_error_no_rotation_deg < 1e-6);
        assert!(x.max_norm_error < 1e-12);
        assert!(mat3::dot(x.worst_direction, [0.6, 0.0, 0.8]).abs() < 1e-4);
    }

    #[test]
    fn axis_scale_error_matches_closed_form() {
        // L = diag(1 + ε, 1, 1): ‖L − I‖ = ε, worst norm error ε (along x), and the worst angle
        // atan(√(1+ε)) − atan(1/√(1+ε)), at tan φ = 1/√(1+ε) in any plane containing x.
        let t = truth();
        let eps = 0.03;
        let mut m = t.matrix;
        m[0] = m[0].map(|x| x * (1.0 + eps));
        let c = with(&t, m, t.offset);
        let x = compare(&t, &c).unwrap();
        assert!((x.matrix_error - eps).abs() < 1e-12);
        assert!((x.shape_error - eps).abs() < 1e-12);
        assert!((x.max_norm_error - eps).abs() < 1e-10);
        let q = (1.0 + eps).sqrt();
        let expect = (q.atan() - (1.0 / q).atan()).to_degrees();
        assert!(
            (x.max_angle_error_deg - expect).abs() < 1e-7,
            "{} vs {expect}",
            x.max_angle_error_deg
        );
    }

    #[test]
    fn units_and_fields_are_normalised() {
        // The same map written in counts with field 16384, or normalised to field 1 with a
        // scale, is the same calibration.
        let t = truth();
        let mut c = t.clone();
        c.input_scale = 1.0;
        c.offset = t.offset.map(|b| b * 16384.0);
        c.field = 16384.0;
        let x = compare(&t, &c).unwrap();
        assert!(x.offset_error < 1e-12 && x.matrix_error < 1e-12, "{x:?}");
        assert!(x.max_angle_error_deg < 1e-6 && x.max_norm_error < 1e-12);
        let mut m = t.clone();
        m.sensor = "mag".into();
        assert!(compare(&t, &m).is_err());
    }
}
