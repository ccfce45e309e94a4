//! What a frame error costs a tilt-compensated compass: the heading it reads.
//!
//! A compass levelled by the accelerometer takes the field's component perpendicular to up,
//! `h − (h · u) u`, and reads the heading from its direction. Two estimates of the field in
//! the accelerometer's frame (the magnetometer as mounted, and as aligned) read headings
//! that differ by the signed angle between their horizontal parts, whatever the board's
//! forward axis: that difference is the heading error of the worse one.

use nalgebra::{Matrix3, Vector3};

use crate::core::mat3::{self, Mat3, Vec3};
use crate::rotation;

/// The heading difference, degrees in `(−180, 180]`, between fields `a` and `b` seen with the
/// unit up direction `u` (positive when `b` is turned counter-clockwise from `a` seen from
/// above); `None` when either field is within rounding of vertical.
pub(crate) fn difference_deg(u: Vec3, a: Vec3, b: Vec3) -> Option<f64> {
    let horizontal = |h: Vec3| mat3::sub(h, mat3::scale(u, mat3::dot(h, u)));
    let (ha, hb) = (horizontal(a), horizontal(b));
    if mat3::norm(ha) <= 1e-9 * mat3::norm(a) || mat3::norm(hb) <= 1e-9 * mat3::norm(b) {
        return None;
    }
    let c = mat3::cross(ha, hb);
    Some(mat3::dot(c, u).atan2(mat3::dot(ha, hb)).to_degrees())
}

/// The RMS and the largest heading difference over the samples between the fields
/// `from · m_i` and `to · m_i`, degrees.
pub(crate) fn change_deg(u: &[Vec3], m: &[Vec3], from: &Mat3, to: &Mat3) -> (f64, f64) {
    let (mut ss, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
    for (ui, mi) in u.iter().zip(m) {
        if let Some(d) = difference_deg(*ui, mat3::mul_vec(from, *mi), mat3::mul_vec(to, *mi)) {
            ss += d * d;
            max = max.max(d.abs());
            n += 1;
        }
    }
    ((ss / n.max(1) as f64).sqrt(), max)
}

/// The RMS over the samples of the heading's standard deviation, degrees, when the
/// alignment `r` is uncertain by a rotation vector (left perturbation, accelerometer frame)
/// with covariance `cov` (rad²): `√(mean gᵢᵀ C gᵢ)` with `gᵢ` the heading's gradient.
pub(crate) fn std_deg(u: &[Vec3], m: &[Vec3], r: &Mat3, cov: &Matrix3<f64>) -> f64 {
    const EPS: f64 = 1e-6;
    let turned: [Mat3; 3] = std::array::from_fn(|k| {
        let mut w = [0.0; 3];
        w[k] = EPS;
        mat3::mul(&rotation::exp(w), r)
    });
    let (mut sum, mut n) = (0.0, 0usize);
    for (ui, mi) in u.iter().zip(m) {
        let base = mat3::mul_vec(r, *mi);
        let grad: Option<Vec<f64>> = turned
            .iter()
            .map(|t| difference_deg(*ui, base, mat3::mul_vec(t, *mi)).map(|d| d / EPS))
            .collect();
        if let Some(g) = grad {
            let g = Vector3::new(g[0], g[1], g[2]);
            sum += (g.transpose() * cov * g)[(0, 0)];
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A field turned about up by 10° reads a heading 10° different, at any tilt of the
    /// field; a field turned about a horizontal axis that keeps its horizontal part reads
    /// the same heading.
    #[test]
    fn heading_difference_is_the_turn_about_up() {
        let u = [0.0, 0.0, 1.0];
        let h = [0.3, 0.1, -0.9];
        let turned = mat3::mul_vec(&rotation::exp([0.0, 0.0, 10f64.to_radians()]), h);
        assert!((difference_deg(u, h, turned).unwrap() - 10.0).abs() < 1e-9);
        assert!(difference_deg(u, h, [0.6, 0.2, 0.5]).unwrap().abs() < 1e-9);
        assert_eq!(difference_deg(u, [0.0, 0.0, -1.0], h), None);
    }

    /// The propagated standard deviation of a rotation uncertain only about up, by σ, is σ
    /// in heading (for a horizontal field).
    #[test]
    fn heading_std_of_a_turn_about_up() {
        let u = vec![[0.0, 0.0, 1.0]; 4];
        let m = vec![
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.5, 0.5, 0.0],
        ];
        let sigma = 0.01f64;
        let cov = Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, sigma * sigma));
        let s = std_deg(&u, &m, &mat3::IDENTITY, &cov);
        assert!((s - sigma.to_degrees()).abs() < 1e-6, "{s}");
    }
}
