//! The least-squares solution of the alignment invariant and its covariance.
//!
//! Unknowns: the rotation `R` (magnetometer frame → accelerometer frame) and `s = u · R m`,
//! the cosine of the angle between up and the field. Residual of sample `i`:
//! `r_i = u_i · R m_i − s`. Gauss–Newton on a left perturbation `R ← exp(δ) R`: since
//! `u · exp(δ) R m ≈ u · R m + δ · (R m × u)`, the Jacobian row is `[(R m_i × u_i)ᵀ, −1]`.

use nalgebra::{Matrix3, Matrix4, Vector4};

use crate::core::mat3::{self, Mat3, Vec3};
use crate::rotation::{self, AxisMap};

/// A converged solution.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solution {
    /// Magnetometer frame → accelerometer frame.
    pub rotation: Mat3,
    /// `u · R m`, the cosine of the angle between up and the field.
    pub cos_angle: f64,
    /// The sum of squared residuals.
    pub cost: f64,
}

/// The residuals and Jacobian rows of every sample at `(r, s)`.
fn rows<'a>(
    u: &'a [Vec3],
    m: &'a [Vec3],
    r: &Mat3,
    s: f64,
) -> impl Iterator<Item = (f64, Vector4<f64>)> + 'a {
    let r = *r;
    u.iter().zip(m).map(move |(ui, mi)| {
        let v = mat3::mul_vec(&r, *mi);
        let c = mat3::cross(v, *ui);
        (mat3::dot(*ui, v) - s, Vector4::new(c[0], c[1], c[2], -1.0))
    })
}

fn cost(u: &[Vec3], m: &[Vec3], r: &Mat3, s: f64) -> f64 {
    rows(u, m, r, s).map(|(e, _)| e * e).sum()
}

/// The mean of `u · R m` (the best `s` for a fixed `R`) and the sum of squared residuals.
fn best_s(u: &[Vec3], m: &[Vec3], r: &Mat3) -> (f64, f64) {
    let n = u.len() as f64;
    let s = u
        .iter()
        .zip(m)
        .map(|(ui, mi)| mat3::dot(*ui, mat3::mul_vec(r, *mi)))
        .sum::<f64>()
        / n;
    (s, cost(u, m, r, s))
}

/// Gauss–Newton from `start`, halving a step that raises the cost. `None` when the normal
/// equations are singular (the samples do not determine the rotation).
pub(crate) fn refine(u: &[Vec3], m: &[Vec3], start: &Mat3, max_iter: usize) -> Option<Solution> {
    let mut r = *start;
    let (mut s, mut c) = best_s(u, m, &r);
    for _ in 0..max_iter {
        let mut jtj = Matrix4::<f64>::zeros();
        let mut jtr = Vector4::<f64>::zeros();
        for (e, j) in rows(u, m, &r, s) {
            jtj += j * j.transpose();
            jtr += j * e;
        }
        let step = jtj.cholesky()?.solve(&(-jtr));
        let mut scale = 1.0;
        let mut improved = false;
        for _ in 0..20 {
            let d = step * scale;
            let r_new = mat3::mul(&rotation::exp([d[0], d[1], d[2]]), &r);
            let s_new = s + d[3];
            let c_new = cost(u, m, &r_new, s_new);
            if c_new <= c {
                let done = d.norm() < 1e-13 || c - c_new <= 1e-15 * c.max(f64::MIN_POSITIVE);
                r = r_new;
                s = s_new;
                c = c_new;
                improved = !done;
                break;
            }
            scale *= 0.5;
        }
        if !improved {
            break;
        }
    }
    Some(Solution {
        rotation: orthonormalise(&r),
        cos_angle: s,
        cost: c,
    })
}

/// The nearest rotation to `r` (repairs rounding after many products): the polar factor.
fn orthonormalise(r: &Mat3) -> Mat3 {
    let m = Matrix3::from_fn(|i, j| r[i][j]);
    let svd = m.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(a), Some(b)) => {
            let q = a * b;
            std::array::from_fn(|i| std::array::from_fn(|j| q[(i, j)]))
        }
        _ => *r,
    }
}

/// Every sample is scored under each of the 24 axis maps (the spread of `u · P m`); the few
/// best are refined and the best refined solution is returned. Works on `u`, `m` as given
/// (the caller passes a subsample of a long log).
pub(crate) fn search(u: &[Vec3], m: &[Vec3]) -> Option<Solution> {
    let mut scored: Vec<(f64, AxisMap)> = AxisMap::all()
        .into_iter()
        .map(|p| (best_s(u, m, &p.matrix()).1, p))
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored
        .iter()
        .take(4)
        .filter_map(|(_, p)| refine(u, m, &p.matrix(), 60))
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
}

/// The covariance of `(δ, s)` at a solution, and how it was estimated.
#[derive(Debug, Clone)]
pub(crate) struct Covariance {
    /// 4×4, row-major: the rotation vector (rad², accelerometer frame) then `s`.
    pub matrix: Matrix4<f64>,
    /// Contiguous blocks of the cluster-robust estimate, when it was the larger.
    pub blocks: Option<usize>,
    /// `(JᵀJ)⁻¹`: the covariance per unit variance of the residual.
    pub information_inverse: Matrix4<f64>,
}

/// Two estimates, the larger (by the rotation block's trace) is kept: the textbook
/// `σ² (JᵀJ)⁻¹`, right for independent errors, and the cluster-robust sandwich
/// `B (Σ_b g_b g_bᵀ) B · K/(K−1)` over `K` contiguous blocks (`g_b = Σ_{i∈b} J_iᵀ r_i`,
/// `B = (JᵀJ)⁻¹`), right when errors are correlated in time (motion, a slowly changing
/// disturbance), as in a hand tumble.
pub(crate) fn covariance(
    u: &[Vec3],
    m: &[Vec3],
    sol: &Solution,
    blocks: usize,
) -> Option<Covariance> {
    let n = u.len();
    let mut jtj = Matrix4::<f64>::zeros();
    let mut ss = 0.0;
    for (e, j) in rows(u, m, &sol.rotation, sol.cos_angle) {
        jtj += j * j.transpose();
        ss += e * e;
    }
    let bread = jtj.try_inverse()?;
    let sigma2 = ss / (n.saturating_sub(4).max(1)) as f64;
    let iid = bread * sigma2;
    let k = blocks.min(n / 10);
    let trace3 = |c: &Matrix4<f64>| c[(0, 0)] + c[(1, 1)] + c[(2, 2)];
    let mut out = Covariance {
        matrix: iid,
        blocks: None,
        information_inverse: bread,
    };
    if k >= 8 {
        let mut meat = Matrix4::<f64>::zeros();
        for b in 0..k {
            let (lo, hi) = (b * n / k, (b + 1) * n / k);
            let g: Vector4<f64> = rows(&u[lo..hi], &m[lo..hi], &sol.rotation, sol.cos_angle)
                .map(|(e, j)| j * e)
                .sum();
            meat += g * g.transpose();
        }
        let cluster = bread * meat * bread * (k as f64 / (k - 1) as f64);
        if trace3(&cluster) > trace3(&iid) {
            out.matrix = cluster;
            out.blocks = Some(k);
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Lcg;

    fn unit(v: Vec3) -> Vec3 {
        mat3::scale(v, 1.0 / mat3::norm(v))
    }

    /// Noiseless poses: the search finds the mounting rotation (an axis flip and a small
    /// turn) to rounding, and the cosine of the up–field angle.
    #[test]
    fn recovers_a_rotation_without_noise() {
        let mut rng = Lcg(7);
        let truth = mat3::mul(
            &rotation::exp([0.02, -0.03, 0.04]),
            &AxisMap::parse("+x,-y,-z").unwrap().matrix(),
        );
        let up_w = [0.0, 0.0, 1.0];
        let field_w = unit([0.4, 0.0, -0.9]);
        let (mut u, mut m) = (Vec::new(), Vec::new());
        for _ in 0..200 {
            let w: Vec3 = std::array::from_fn(|_| (rng.uniform() - 0.5) * 6.0);
            let body = mat3::transpose(&rotation::exp(w));
            u.push(mat3::mul_vec(&body, up_w));
            let h_acc = mat3::mul_vec(&body, field_w);
            m.push(mat3::mul_vec(&mat3::transpose(&truth), h_acc));
        }
        let sol = search(&u, &m).unwrap();
        assert!(
            mat3::max_abs_diff(&sol.rotation, &truth) < 1e-9,
            "{:?}",
            sol.rotation
        );
        assert!((sol.cos_angle - mat3::dot(up_w, field_w)).abs() < 1e-12);
        assert!(sol.cost < 1e-20);
    }

    /// Gravity in one direction only: the rotation about it is not determined, and the
    /// normal equations say so.
    #[test]
    fn one_up_direction_is_singular() {
        let u = vec![[0.0, 0.0, 1.0]; 50];
        let m: Vec<Vec3> = (0..50)
            .map(|k| {
                let a = k as f64 * 0.1;
                unit([a.cos() * 0.4, a.sin() * 0.4, -0.9])
            })
            .collect();
        let c = refine(&u, &m, &mat3::IDENTITY, 30)
            .and_then(|s| covariance(&u, &m, &s, 0).map(|c| c.matrix));
        if let Some(c) = c {
            let eig = c.fixed_view::<3, 3>(0, 0).into_owned().symmetric_eigen();
            assert!(eig.eigenvalues.max() > 1e6 || !eig.eigenvalues.max().is_finite());
        }
    }
}
