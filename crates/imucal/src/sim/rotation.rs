//! Rotations as 3×3 matrices: rotation vectors, uniform random rotations, alignments.
//!
//! A rotation `R` here maps body-frame vectors to world-frame vectors (`v_w = R v_b`), so a
//! world vector is seen by the sensor as `v_b = Rᵀ v_w`.

use crate::core::mat3::{self, Mat3, Vec3};
use crate::sim::rng::SimRng;

pub use crate::rotation::{angle, exp};

/// The identity rotation.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The rotation of the unit quaternion `(w, x, y, z)` (normalised here).
pub fn from_quaternion(q: [f64; 4]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let [w, x, y, z] = q.map(|c| c / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// A rotation drawn uniformly from SO(3) (Haar measure), by Shoemake's uniform unit
/// quaternion from three uniform variates.
pub fn uniform(rng: &mut SimRng) -> Mat3 {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    from_quaternion([
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ])
}

/// A unit vector drawn uniformly from the spherical cap of half-angle `cap` rad around the
/// unit vector `axis` (`cap ≥ π` gives the whole sphere): `cos θ` uniform in `[cos cap, 1]`,
/// azimuth uniform.
pub fn uniform_in_cap(rng: &mut SimRng, axis: Vec3, cap: f64) -> Vec3 {
    let cmin = cap.min(std::f64::consts::PI).cos();
    let c = 1.0 - rng.uniform() * (1.0 - cmin);
    let s = (1.0 - c * c).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * rng.uniform();
    let local = [s * phi.cos(), s * phi.sin(), c];
    mat3::mul_vec(&align([0.0, 0.0, 1.0], axis), local)
}

/// The smallest rotation taking the unit vector `from` to the unit vector `to`. For opposite
/// vectors (no unique smallest rotation) it turns by π about an axis perpendicular to `from`.
pub fn align(from: Vec3, to: Vec3) -> Mat3 {
    let c = mat3::dot(from, to);
    let axis = mat3::cross(from, to);
    let s = mat3::norm(axis);
    if s < 1e-12 {
        if c > 0.0 {
            return IDENTITY;
        }
        // Any axis perpendicular to `from`.
        let helper = if from[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let p = mat3::cross(from, helper);
        let p = mat3::scale(p, 1.0 / mat3::norm(p));
        return exp(mat3::scale(p, std::f64::consts::PI));
    }
    exp(mat3::scale(axis, s.atan2(c) / s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orthonormal(r: &Mat3) -> bool {
        let p = mat3::mul(&mat3::transpose(r), r);
        mat3::max_abs_diff(&p, &IDENTITY) < 1e-12 && (mat3::det(r) - 1.0).abs() < 1e-12
    }

    #[test]
    fn exp_turns_about_its_axis() {
        // 90° about z takes x to y; the axis itself is fixed; the angle is recovered.
        let r = exp([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = mat3::mul_vec(&r, [1.0, 0.0, 0.0]);
        assert!(mat3::norm(mat3::sub(v, [0.0, 1.0, 0.0])) < 1e-15);
        let w = [0.3, -1.2, 0.7];
        let r = exp(w);
        assert!(orthonormal(&r));
        assert!(mat3::norm(mat3::sub(mat3::mul_vec(&r, w), w)) < 1e-14);
        assert!((angle(&r) - mat3::norm(w)).abs() < 1e-12);
    }

    #[test]
    fn align_maps_from_onto_to() {
        let mut rng = SimRng::new(3);
        for _ in 0..100 {
            let a = uniform_in_cap(&mut rng, [0.0, 0.0, 1.0], 4.0);
            let b = uniform_in_cap(&mut rng, [0.0, 0.0, 1.0], 4.0);
            for (f, t) in [(a, b), (a, mat3::scale(a, -1.0)), (a, a)] {
                let r = align(f, t);
                assert!(orthonormal(&r));
                assert!(mat3::norm(mat3::sub(mat3::mul_vec(&r, f), t)) < 1e-12);
            }
        }
    }

    #[test]
    fn uniform_rotations_are_haar() {
        // For Haar-distributed rotations the angle θ has density (1 − cos θ)/π on [0, π], whose
        // mean is π/2 + 2/π, and R·e is uniform on the sphere (each coordinate has mean 0 and
        // mean square 1/3).
        let mut rng = SimRng::new(11);
        let n = 100_000;
        let mut sum_angle = 0.0;
        let mut m1 = [0.0; 3];
        let mut m2 = [0.0; 3];
        for _ in 0..n {
            let r = uniform(&mut rng);
            assert!(orthonormal(&r));
            sum_angle += angle(&r);
            let v = mat3::mul_vec(&r, [0.0, 0.0, 1.0]);
            for i in 0..3 {
                m1[i] += v[i];
                m2[i] += v[i] * v[i];
            }
        }
        let mean_angle = sum_angle / n as f64;
        let expect = std::f64::consts::FRAC_PI_2 + 2.0 / std::f64::consts::PI;
        // The angle's standard deviation is about 0.63 rad; 5 standard errors.
        assert!(
            (mean_angle - expect).abs() < 0.01,
            "{mean_angle} vs {expect}"
        );
        for i in 0..3 {
            assert!((m1[i] / n as f64).abs() < 0.01);
            assert!((m2[i] / n as f64 - 1.0 / 3.0).abs() < 0.005);
        }
    }

    #[test]
    fn cap_samples_stay_in_the_cap_and_fill_it() {
        let mut rng = SimRng::new(5);
        let axis = [1.0, 0.0, 0.0];
        let cap = 30f64.to_radians();
        let n = 50_000;
        let mut mean_cos = 0.0;
        for _ in 0..n {
            let v = uniform_in_cap(&mut rng, axis, cap);
            assert!((mat3::norm(v) - 1.0).abs() < 1e-12);
            let c = mat3::dot(v, axis);
            assert!(c >= cap.cos() - 1e-12);
            mean_cos += c;
        }
        // cos θ is uniform on [cos cap, 1].
        let expect = (1.0 + cap.cos()) / 2.0;
        assert!((mean_cos / n as f64 - expect).abs() < 0.001);
    }
}
