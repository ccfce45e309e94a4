//! Levenberg–Marquardt for small nonlinear least-squares problems with many residuals.
//!
//! The caller supplies, for a parameter vector `θ`, the normal equations `JᵀJ`, `Jᵀr` and the
//! sum of squares `Σ r²`, accumulated in one pass over the data, so no Jacobian is ever
//! stored: memory is `O(p²)` for `p` parameters whatever the number of residuals.
//! Steps solve `(JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr` (Marquardt's scaling) by Cholesky; `λ` shrinks
//! tenfold after a step that lowers the cost and grows tenfold after one that does not.
//!
//! Each trial step costs one pass (the normal equations at the trial point, which become the
//! current ones when the step is accepted). The local quadratic model predicts what a step
//! gains, `Δ = −(δᵀJᵀr + ½ δᵀJᵀJ δ)`; when that is below `1e-15` of the cost the step is taken
//! without another pass and the minimisation ends: the parameters move by a negligible
//! fraction of their standard errors (`(δ/σ)² ≈ 2·10⁻¹⁵·N` for `N` residuals).

use nalgebra::{DMatrix, DVector};

/// Normal equations at one parameter vector.
#[derive(Debug, Clone)]
pub struct Normal {
    /// `JᵀJ`, `p × p`.
    pub jtj: DMatrix<f64>,
    /// `Jᵀr`, length `p`.
    pub jtr: DVector<f64>,
    /// `Σ r²`.
    pub cost: f64,
}

/// The outcome of a minimisation.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Parameters at the minimum.
    pub theta: Vec<f64>,
    /// Normal equations at `theta` or, when the last step was taken on the model's prediction
    /// alone, at the point one negligible step before it (for the covariance `σ² (JᵀJ)⁻¹`).
    pub normal: Normal,
    /// Steps taken.
    pub iterations: usize,
}

/// Relative gain, predicted or achieved, below which the minimisation stops.
const TOLERANCE: f64 = 1e-15;

/// Minimises `Σ r(θ)²` from `theta0`, `normal(θ)` giving the normal equations at `θ`.
///
/// Stops when a step is predicted (or found) to lower the cost by less than `1e-15`
/// relatively, when no step lowers it any more, or after `max_iter` iterations.
pub fn minimise(theta0: Vec<f64>, normal: impl Fn(&[f64]) -> Normal, max_iter: usize) -> Solution {
    let p = theta0.len();
    let mut theta = theta0;
    let mut ne = normal(&theta);
    let mut lambda = 1e-4;
    let mut iterations = 0;
    'outer: while iterations < max_iter {
        iterations += 1;
        loop {
            let mut h = ne.jtj.clone();
            for i in 0..p {
                h[(i, i)] += lambda * ne.jtj[(i, i)].max(1e-300);
            }
            let Some(chol) = h.cholesky() else {
                lambda *= 10.0;
                if lambda > 1e16 {
                    break 'outer;
                }
                continue;
            };
            let delta = chol.solve(&(-&ne.jtr));
            let trial: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
            let predicted = -(delta.dot(&ne.jtr) + 0.5 * (&ne.jtj * &delta).dot(&delta));
            if predicted.is_finite() && predicted <= TOLERANCE * ne.cost {
                if trial.iter().all(|t| t.is_finite()) {
                    theta = trial;
                }
                break 'outer;
            }
            let next = normal(&trial);
            if next.cost.is_finite() && next.cost < ne.cost {
                let gain = (ne.cost - next.cost) / ne.cost.max(1e-300);
                theta = trial;
                ne = next;
                lambda = (lambda * 0.1).max(1e-12);
                if gain < TOLERANCE {
                    break 'outer;
                }
                break;
            }
            lambda *= 10.0;
            if lambda > 1e16 {
                break 'outer;
            }
        }
    }
    Solution {
        theta,
        normal: ne,
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = [10 (y − x²), 1 − x]; minimum at (1, 1).
    #[test]
    fn finds_rosenbrock_minimum() {
        let res = |t: &[f64]| [10.0 * (t[1] - t[0] * t[0]), 1.0 - t[0]];
        let normal = |t: &[f64]| {
            let r = res(t);
            let j = DMatrix::from_row_slice(2, 2, &[-20.0 * t[0], 10.0, -1.0, 0.0]);
            Normal {
                jtj: j.transpose() * &j,
                jtr: j.transpose() * DVector::from_column_slice(&r),
                cost: r[0] * r[0] + r[1] * r[1],
            }
        };
        let s = minimise(vec![-1.2, 1.0], normal, 200);
        assert!((s.theta[0] - 1.0).abs() < 1e-9, "{:?}", s.theta);
        assert!((s.theta[1] - 1.0).abs() < 1e-9, "{:?}", s.theta);
    }
}
