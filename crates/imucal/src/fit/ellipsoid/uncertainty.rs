//! How well an ellipsoid fit is determined: the standard errors from the
//! Fisher information or the sandwich covariance (`ml` at high noise, a robust loss), what a
//! fit the data cannot determine should add ([`undetermined`]), and the Cramér–Rao bound
//! ([`crlb`]). Used by the driver (`mod.rs`); uses the solvers and their frame
//! (`solve.rs`).

use nalgebra::{Matrix3, SymmetricEigen};

use super::options::{Field, FitOptions};
use super::result::MAX_RELATIVE_STD;
use super::solve::Frame;
use crate::core::mat3::{self, Mat3, Vec3};
use crate::fit::constraint::Volume;
use crate::fit::coverage::{self, Coverage};
use crate::fit::lm::Normal;
use crate::fit::model::{self, Model};
use crate::fit::orthogonal::{self, Loss};

/// Noise (per axis, over the radius) above which the standard errors of a least-squares fit
/// come from the sandwich covariance ([`sandwich_covariance`]). Below it the information describes the fit (its
/// standard errors are within a few % of the Monte Carlo errors from a full sphere down to a
/// hemisphere), and the sandwich would add only its own sampling noise.
pub(super) const SANDWICH_NOISE: f64 = 0.04;

/// Samples (an evenly spaced subset) the sandwich covariance is estimated on.
const SANDWICH_SAMPLES: usize = 2000;

/// The step (frame units, where the parameters are of order one) of the central differences
/// that give the Hessian in [`sandwich_covariance`].
const HESSIAN_STEP: f64 = 1e-4;

/// The covariance of the fit whose minimum of `Σ ρ(dᵢ)` is `θ` (frame units; `ρ` the loss,
/// `d²/2` for least squares) by the sandwich (Huber–White) estimator of an M-estimator:
/// `H⁻¹ (Σ ψᵢ² gᵢgᵢᵀ) H⁻¹ · n/(n − p)`, with `gᵢ = ∂dᵢ/∂θ` the rows of the normal equations,
/// `ψᵢ = ρ'(dᵢ) = wᵢdᵢ` the score (`wᵢ` the IRLS weight: `dᵢ` itself for least squares,
/// bounded for Huber's loss, falling to zero for Cauchy's) and `H` the Hessian of `Σ ρ(dᵢ)`
/// (the central differences of its exact gradient `Σ ψᵢgᵢ`, which carry the IRLS Hessian
/// `Σ ρ''(dᵢ) gᵢgᵢᵀ` and the curvature term `Σ ψᵢ ∇²dᵢ`; with the known field's constraint,
/// plus the penalty's rows). It is estimated on an evenly spaced subset of
/// [`SANDWICH_SAMPLES`], scaled to all `N` samples, and returned as the information's
/// covariance `info` (all samples, `σ² (JᵀWJ)⁻¹`) plus the sandwich's excess over the
/// subset's own `σ² (Σ wᵢgᵢgᵢᵀ)⁻¹`, `σ² = Σ wᵢdᵢ²/(Σ wᵢ − p)` as [`noise_variance`]; `None`
/// where the Hessian is not positive definite or the sum is not a covariance (then `info`
/// stands).
///
/// Why: the information `Σ gᵢgᵢᵀ/σ²` (the Gauss–Newton part of `H`) describes the fit only
/// while the noise is small. Each foot point moves with its sample's tangential noise, so the
/// rows at the fitted foot points spread wider than at the true directions and overstate the
/// information; `H` carries the correction (`Σ dᵢ ∇²dᵢ`, which correlates with that spread),
/// and `Σ dᵢ² gᵢgᵢᵀ` the scores' true variance, σ⁴ terms and heavier tails included. On a
/// hemisphere at 10 % noise the information gives 0.72 of the actual errors, the sandwich
/// 0.92; at low noise the two agree within the sandwich's own sampling noise (a few %). With a
/// robust loss the IRLS information is not a covariance of the estimate at any noise: it
/// counts a down-weighted sample as a fraction of one and leaves out how the weights bend
/// the cost; the sandwich is the M-estimator's asymptotic covariance (Huber 1967).
pub(super) fn sandwich_covariance(
    samples: &[Vec3],
    frame: &Frame,
    model: Model,
    theta: &[f64],
    (loss, volume): (Loss, Option<Volume>),
    info: &nalgebra::DMatrix<f64>,
) -> Option<nalgebra::DMatrix<f64>> {
    let step = (samples.len() / SANDWICH_SAMPLES).max(1);
    let xs: Vec<Vec3> = samples
        .iter()
        .step_by(step)
        .map(|x| frame.normalise(*x))
        .collect();
    let (n, p) = (xs.len(), model.params());
    if n <= 2 * p {
        return None;
    }
    let at = scores(model, &xs, theta, loss)?;
    let mut hess = nalgebra::DMatrix::<f64>::zeros(p, p);
    for k in 0..p {
        let gradient = |sign: f64| {
            let mut t = theta.to_vec();
            t[k] += sign * HESSIAN_STEP;
            scores(model, &xs, &t, loss).map(|s| s.gradient)
        };
        let column = (gradient(1.0)? - gradient(-1.0)?) / (2.0 * HESSIAN_STEP);
        hess.set_column(k, &column);
    }
    // The subset's sums scaled to all samples, with the constraint's rows.
    let to_all = samples.len() as f64 / n as f64;
    let with_constraint = |m: nalgebra::DMatrix<f64>| {
        let ne = Normal {
            jtj: m * to_all,
            jtr: nalgebra::DVector::zeros(p),
            cost: 0.0,
            sum: 0.0,
        };
        match volume {
            Some(v) => v.penalise(ne, theta).jtj,
            None => ne.jtj,
        }
    };
    let hess = with_constraint((&hess + hess.transpose()) * 0.5);
    let jtj = with_constraint(at.jtj);
    let meat = at.meat * (to_all * n as f64 / (n - p) as f64);
    let sigma2 = at.cost / (at.weights - p as f64).max(1.0);
    let h_inv = hess.cholesky()?.inverse();
    let sandwich = &h_inv * meat * &h_inv;
    let cov = info + sandwich - jtj.cholesky()?.inverse() * sigma2;
    let eig = cov.clone().symmetric_eigen().eigenvalues;
    let largest = eig.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (eig.iter().all(|v| v.is_finite() && *v >= -1e-9 * largest) && largest > 0.0).then_some(cov)
}

/// The sums [`sandwich_covariance`] takes over samples (frame units), with the IRLS weights
/// `wᵢ` of the loss (1 for least squares) and the scores `ψᵢ = wᵢdᵢ`.
struct Scores {
    /// `Σ wᵢgᵢgᵢᵀ`.
    pub(super) jtj: nalgebra::DMatrix<f64>,
    /// `Σ ψᵢ² gᵢgᵢᵀ`.
    pub(super) meat: nalgebra::DMatrix<f64>,
    /// `Σ ψᵢgᵢ`, the gradient of `Σ ρ(dᵢ)`.
    pub(super) gradient: nalgebra::DVector<f64>,
    /// `Σ wᵢdᵢ²`.
    pub(super) cost: f64,
    /// `Σ wᵢ`.
    pub(super) weights: f64,
}

/// The [`Scores`] of the normalised samples `xs` at `θ` under `loss` (the foot points by
/// [`orthogonal::foot`], the rows by [`orthogonal::gradient`]); `None` unless the matrix is
/// positive definite.
fn scores(model: Model, xs: &[Vec3], theta: &[f64], loss: Loss) -> Option<Scores> {
    fn sums<const P: usize>(shape: &orthogonal::Shape, xs: &[Vec3], loss: Loss) -> Scores {
        let mut s = Scores {
            jtj: nalgebra::DMatrix::zeros(P, P),
            meat: nalgebra::DMatrix::zeros(P, P),
            gradient: nalgebra::DVector::zeros(P),
            cost: 0.0,
            weights: 0.0,
        };
        for x in xs {
            let f = orthogonal::foot(shape, *x);
            let g = orthogonal::gradient::<P>(f.u, f.q, f.n, f.m);
            let w = loss.weight(f.d);
            let psi = w * f.d;
            s.cost += w * f.d * f.d;
            s.weights += w;
            for i in 0..P {
                s.gradient[i] += psi * g[i];
                for j in 0..P {
                    let gg = g[i] * g[j];
                    s.jtj[(i, j)] += w * gg;
                    s.meat[(i, j)] += psi * psi * gg;
                }
            }
        }
        s
    }
    let (a, b) = model::unpack(model, theta);
    let shape = orthogonal::Shape::new(&a, b)?;
    Some(match model {
        Model::Sphere => sums::<4>(&shape, xs, loss),
        Model::Diag => sums::<6>(&shape, xs, loss),
        Model::Full => sums::<9>(&shape, xs, loss),
    })
}

/// Standard errors of a fit, from the Fisher information with the directions eliminated.
#[derive(Clone)]
pub(super) struct Uncertainty {
    /// `σ² (JᵀJ)⁻¹`, frame units.
    pub(super) cov: nalgebra::DMatrix<f64>,
    pub(super) offset_std: Vec3,
    pub(super) matrix_std: Mat3,
    pub(super) field_std: f64,
    /// The largest relative standard error ([`EllipsoidFit::relative_std`]).
    pub(super) relative: f64,
    /// The direction (sensor axes) along which the offset is least determined.
    pub(super) worst: Vec3,
}

/// The standard errors of `b` (input units), `M` and `F` of `model` at `θ` (frame units) from
/// the covariance `σ² (JᵀJ)⁻¹` of the orthogonal normal equations `ne`; `None` when `JᵀJ` is
/// singular (a parameter not determined at all).
///
/// `M = F·a` with `a = a_u/s`: for a given `F`, `∂M/∂θ = (F/s)·∂a_u/∂θ`; for `--field auto`,
/// `M = a_u·det(a_u)^(−1/3)` and `F = s·det(a_u)^(−1/3)`, whose derivatives carry
/// `∂ ln det(a_u)/∂θ = tr(a_u⁻¹ ∂a_u/∂θ)`.
pub(super) fn uncertainty(
    cov: nalgebra::DMatrix<f64>,
    frame: &Frame,
    model: Model,
    theta: &[f64],
    field: Field,
) -> Option<Uncertainty> {
    let p = model.params();
    if !cov.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (a, _) = model::unpack(model, theta);
    let det = mat3::det(&a);
    let ainv = mat3::inverse(&a)?;
    let dcube = det.cbrt().recip();
    let s = frame.scale;
    // Patterns ∂a_u/∂θ_k and tr(a_u⁻¹ ∂a_u/∂θ_k).
    let pattern = |k: usize| {
        let mut e = vec![0.0; p];
        e[k] = 1.0;
        model::unpack(model, &e).0
    };
    let trace = |e: &Mat3| {
        (0..3)
            .map(|i| (0..3).map(|j| ainv[i][j] * e[j][i]).sum::<f64>())
            .sum::<f64>()
    };
    let var = |g: &[f64]| {
        let mut v = 0.0;
        for i in 0..p {
            for j in 0..p {
                v += g[i] * cov[(i, j)] * g[j];
            }
        }
        v.max(0.0)
    };
    let patterns: Vec<(Mat3, f64)> = (0..p - 3)
        .map(|k| {
            let e = pattern(k);
            let t = trace(&e);
            (e, t)
        })
        .collect();
    let (f_scale, matrix_scale) = match field {
        Field::Value(f) => (f / s, f / s * dcube),
        Field::Auto => (dcube, 1.0),
    };
    let mut matrix_std = [[0.0; 3]; 3];
    let mut relative: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let mut g = vec![0.0; p];
            for (k, (e, t)) in patterns.iter().enumerate() {
                g[k] = match field {
                    Field::Value(_) => f_scale * e[i][j],
                    Field::Auto => dcube * (e[i][j] - a[i][j] * t / 3.0),
                };
            }
            matrix_std[i][j] = var(&g).sqrt();
            relative = relative.max(matrix_std[i][j] / matrix_scale);
        }
    }
    let field_std = match field {
        Field::Value(_) => 0.0,
        Field::Auto => {
            let mut g = vec![0.0; p];
            for (k, (_, t)) in patterns.iter().enumerate() {
                g[k] = -s * dcube * t / 3.0;
            }
            var(&g).sqrt()
        }
    };
    let radius = dcube;
    let mut offset_std = [0.0; 3];
    for k in 0..3 {
        let sd = cov[(p - 3 + k, p - 3 + k)].max(0.0).sqrt();
        offset_std[k] = sd * s;
        relative = relative.max(sd / radius);
    }
    let block = Matrix3::from_fn(|i, j| cov[(p - 3 + i, p - 3 + j)]);
    let eig = SymmetricEigen::new(block);
    let (k, _) = (0..3)
        .map(|k| (k, eig.eigenvalues[k]))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or((0, 0.0));
    let w = eig.eigenvectors.column(k);
    Some(Uncertainty {
        cov,
        offset_std,
        matrix_std,
        field_std,
        relative,
        worst: [w[0], w[1], w[2]],
    })
}

/// The refusal of a fit whose data leaves a parameter undetermined: how badly, along which
/// direction, which rotation would determine it, and which smaller model the data does
/// determine.
pub(super) fn undetermined(opts: &FitOptions, unc: Option<&Uncertainty>, cov: &Coverage) -> String {
    let mut msg = match unc {
        Some(u) if u.relative.is_finite() => format!(
            "the samples do not determine the {} model: a parameter's standard error is {:.1} % \
             of the field (the limit is {:.0} %; the offset is least determined along the \
             sensor's {})",
            opts.model.name(),
            100.0 * u.relative,
            100.0 * MAX_RELATIVE_STD,
            coverage::direction_words(u.worst).trim_start_matches(['+', '-'])
        ),
        Some(u) => format!(
            "the samples do not determine the {} model: the likelihood is too flat for its \
             standard errors to hold (or has two minima the data cannot tell apart); the \
             offset is least determined along the sensor's {}",
            opts.model.name(),
            coverage::direction_words(u.worst).trim_start_matches(['+', '-'])
        ),
        None => format!(
            "the samples do not determine the {} model (its parameters are not independent \
             for this data)",
            opts.model.name()
        ),
    };
    msg += &format!(
        "; {} of {} equal-area regions of the sphere have no sample",
        cov.empty, cov.regions
    );
    match (cov.missing_towards, unc) {
        (Some(v), _) => {
            msg += &format!(
                "; no sample had the field along the sensor's {}: {} until that side has faced \
                 the field, and record again",
                coverage::direction_words(v),
                coverage::rotation_words(v)
            );
        }
        (None, Some(u)) => {
            msg += &format!(
                "; {} so that the sensor's {} points along and against the field, and record \
                 again",
                coverage::rotation_words(u.worst),
                coverage::direction_words(u.worst).trim_start_matches(['+', '-'])
            );
        }
        (None, None) => {
            msg += "; record a tumble that turns every axis up and down";
        }
    }
    msg
}

/// The Cramér–Rao bound of an ellipsoid fit: the smallest standard errors any unbiased
/// estimator can have.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Of each offset component, input units.
    pub offset_std: Vec3,
    /// Of each matrix entry, output per input unit (0 for entries the model fixes).
    pub matrix_std: Mat3,
    /// `√(Σ var bₖ)`: the RMS length of the offset error, input units.
    pub offset_rms: f64,
    /// `√(Σᵢⱼ var Mᵢⱼ)`: the RMS Frobenius norm of the matrix error.
    pub matrix_rms: f64,
}

/// The Cramér–Rao bound for `model` with the true matrix `matrix` (`M`, symmetric), field
/// `field` (known), the true calibrated directions `directions` of the samples (any length;
/// the field's direction in sensor axes at each sample) and isotropic Gaussian noise `sigma`
/// per axis on the raw vector (input units).
///
/// **Derivation.** Sample `i` is `xᵢ = b + a⁻¹uᵢ + eᵢ` with `a = M/F`, the direction `uᵢ` (two
/// angles) unknown. The log-likelihood is `−Σ|xᵢ − b − a⁻¹uᵢ|²/(2σ²)`; its Fisher information
/// over `(θ, u₁ … u_N)` is `JᵀJ/σ²`, block-arrow shaped: the block of `uᵢ` is
/// `TᵢᵀTᵢ` (`Tᵢ = ∂pᵢ/∂uᵢ`, spanning the tangent plane at the foot point `pᵢ`) and couples only
/// to `θ`. Eliminating the directions (the Schur complement, which is the information about
/// `θ` when the directions are unknown) leaves `Σ Jᵢᵀ(I − Pᵢ)Jᵢ/σ²`, `Pᵢ` the projection on
/// the tangent plane, i.e. `Σ gᵢgᵢᵀ/σ²` with `gᵢ = n̂ᵢᵀJᵢ` the normal component of the foot
/// point's derivative: exactly the rows of the orthogonal fit's normal equations (the
/// orthogonal model of `fit/orthogonal.rs`), taken at the true parameters and directions. The
/// bound is its inverse; the matrix's follows by `M = F·a`. `None` when the information is singular (the
/// directions do not determine the model).
// The matrix's entries are computed by (row, column), which reads clearest as index loops.
#[allow(clippy::needless_range_loop)]
pub fn crlb(
    model: Model,
    matrix: &Mat3,
    field: f64,
    directions: &[Vec3],
    sigma: f64,
) -> Option<Bound> {
    let a = matrix.map(|r| r.map(|v| v / field));
    let info = orthogonal::information(model, &a, directions)?;
    let p = model.params();
    let cov = info.cholesky()?.inverse() * (sigma * sigma);
    let sd = |k: usize| cov[(k, k)].max(0.0).sqrt();
    let offset_std = [sd(p - 3), sd(p - 2), sd(p - 1)];
    let mut matrix_std = [[0.0; 3]; 3];
    let mut matrix_var = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let mut g = vec![0.0; p];
            for (k, gk) in g.iter_mut().enumerate().take(p - 3) {
                let mut e = vec![0.0; p];
                e[k] = 1.0;
                *gk = field * model::unpack(model, &e).0[i][j];
            }
            let mut v = 0.0;
            for x in 0..p {
                for y in 0..p {
                    v += g[x] * cov[(x, y)] * g[y];
                }
            }
            matrix_std[i][j] = v.max(0.0).sqrt();
            matrix_var += v.max(0.0);
        }
    }
    Some(Bound {
        offset_std,
        matrix_std,
        offset_rms: offset_std.iter().map(|v| v * v).sum::<f64>().sqrt(),
        matrix_rms: matrix_var.sqrt(),
    })
}
