//! Fixed-size 3-vector and 3×3-matrix operations (row-major `[[T; 3]; 3]`).
//!
//! Everything here is `const`-sized and allocation-free; matrices are indexed `m[row][col]`.
//!
//! # Example
//!
//! ```
//! use imucal_core::mat3;
//!
//! let m = [[2.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 0.5]];
//! let inv = mat3::inverse(&m).expect("invertible");
//! assert_eq!(mat3::mul_vec(&inv, [2.0, 4.0, 0.5]), [1.0, 1.0, 1.0]);
//! assert_eq!(mat3::norm([3.0, 4.0, 0.0]), 5.0);
//! ```

/// A 3-vector of `f64`.
pub type Vec3 = [f64; 3];
/// A row-major 3×3 matrix of `f64`.
pub type Mat3 = [[f64; 3]; 3];

/// The 3×3 identity matrix.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Euclidean norm `|v| = sqrt(v·v)`.
#[inline]
pub fn norm(v: Vec3) -> f64 {
    libm::sqrt(dot(v, v))
}

/// Dot product `a·b`.
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product `a × b`.
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Difference `a − b`.
#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Sum `a + b`.
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Scalar multiple `k·v`.
#[inline]
pub fn scale(v: Vec3, k: f64) -> Vec3 {
    [v[0] * k, v[1] * k, v[2] * k]
}

/// Matrix–vector product `M v`.
#[inline]
pub fn mul_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// Matrix product `A B`.
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}

/// Transpose `Mᵀ`.
pub fn transpose(m: &Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// Determinant `det M`.
pub fn det(m: &Mat3) -> f64 {
    dot(m[0], cross(m[1], m[2]))
}

/// Inverse `M⁻¹` by the adjugate, or `None` when `|det M|` is below `1e-300` or not finite.
pub fn inverse(m: &Mat3) -> Option<Mat3> {
    let d = det(m);
    if !d.is_finite() || libm::fabs(d) < 1e-300 {
        return None;
    }
    // Columns of the inverse are the cross products of the rows, divided by the determinant.
    let c0 = cross(m[1], m[2]);
    let c1 = cross(m[2], m[0]);
    let c2 = cross(m[0], m[1]);
    let inv_d = 1.0 / d;
    Some([
        [c0[0] * inv_d, c1[0] * inv_d, c2[0] * inv_d],
        [c0[1] * inv_d, c1[1] * inv_d, c2[1] * inv_d],
        [c0[2] * inv_d, c1[2] * inv_d, c2[2] * inv_d],
    ])
}

/// Largest absolute entry of `A − B` (the max-norm of the difference).
pub fn max_abs_diff(a: &Mat3, b: &Mat3) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..3 {
        for j in 0..3 {
            worst = worst.max(libm::fabs(a[i][j] - b[i][j]));
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_known_matrix() {
        let m = [[2.0, 0.0, 1.0], [1.0, 3.0, 0.0], [0.0, 1.0, 4.0]];
        // det = 2(12 − 0) − 0 + 1(1 − 0) = 25
        assert!((det(&m) - 25.0).abs() < 1e-12);
        let inv = inverse(&m).unwrap();
        let p = mul(&m, &inv);
        assert!(max_abs_diff(&p, &IDENTITY) < 1e-12);
        // One entry by cofactor: inv[0][0] = (3·4 − 0·1)/25 = 0.48.
        assert!((inv[0][0] - 0.48).abs() < 1e-12);
    }

    #[test]
    fn singular_has_no_inverse() {
        let m = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert!(inverse(&m).is_none());
    }

    #[test]
    fn cross_and_norm() {
        assert_eq!(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert!((norm([3.0, 4.0, 12.0]) - 13.0).abs() < 1e-12);
    }
}
