//! Levenberg–Marquardt for small nonlinear least-squares problems with many residuals.
//!
//! The caller supplies, for a parameter vector `θ`, the normal equations `JᵀJ`, `Jᵀr` and the
//! sum of squares `Σ r²`, accumulated in one pass over the data, so no Jacobian is ever
//! stored: memory is `O(p²)` for `p` parameters whatever the number of residuals.
//! Steps solve `(JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr` (Marquardt's scaling) by Cholesky; `λ` shrinks
//! tenfold after a step that lowers the cost and grows tenfold after one that does not.
//!
//! Each trial step costs one pass (the normal equations at the trial point, which become the
//! current ones when the step is accepted). At every point the undamped Gauss–Newton step
//! `δ = −(JᵀJ)⁻¹Jᵀr` is predicted by the local quadratic model to gain
//! `Δ = ½ (Jᵀr)ᵀ(JᵀJ)⁻¹Jᵀr`; since `δᵀJᵀJδ = 2Δ`, the step measured in standard errors
//! (`σ² = Σr²/dof`, covariance `σ²(JᵀJ)⁻¹`) is `(δ/σ)² = 2Δ·dof/Σr²`, which bounds every
//! single parameter's step in units of its own standard error. When `Δ/Σr²` is below the
//! caller's tolerance the minimisation ends where it is (every parameter within that fraction
//! of a standard error of the minimum, and the normal equations in hand belong to the point
//! returned); a caller that wants that within `ε` standard errors passes `ε²/(2·dof)`
//! ([`tolerance_for`]).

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
    /// `Σ r` (for the residuals' mean; not used by the minimisation).
    pub sum: f64,
}

/// `JᵀJ` (upper triangle), `Jᵀr`, `Σ r²` and `Σ r` over part of the residuals of a problem with
/// `P` parameters: what one thread's share of a pass adds up, before the shares are combined
/// ([`Sums::add`]) into the [`Normal`] equations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sums<const P: usize> {
    pub jtj: [[f64; P]; P],
    pub jtr: [f64; P],
    pub cost: f64,
    pub sum: f64,
}

impl<const P: usize> Sums<P> {
    pub(crate) fn zero() -> Self {
        Sums {
            jtj: [[0.0; P]; P],
            jtr: [0.0; P],
            cost: 0.0,
            sum: 0.0,
        }
    }

    pub(crate) fn add(mut self, o: Self) -> Self {
        for p in 0..P {
            self.jtr[p] += o.jtr[p];
            for q in p..P {
                self.jtj[p][q] += o.jtj[p][q];
            }
        }
        self.cost += o.cost;
        self.sum += o.sum;
        self
    }

    /// The normal equations, `JᵀJ` filled in from its upper triangle.
    pub(crate) fn normal(self) -> Normal {
        Normal {
            jtj: DMatrix::from_fn(P, P, |p, q| self.jtj[p.min(q)][p.max(q)]),
            jtr: DVector::from_column_slice(&self.jtr),
            cost: self.cost,
            sum: self.sum,
        }
    }
}

/// The outcome of a minimisation.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Parameters at the minimum.
    pub theta: Vec<f64>,
    /// Normal equations at `theta` (for the covariance `σ² (JᵀJ)⁻¹`).
    pub normal: Normal,
    /// Steps taken.
    pub iterations: usize,
}

/// A relative gain below which an accepted step is no progress at the precision of the sums
/// (a safeguard: the stop on the Gauss–Newton step comes first on any well-posed fit).
pub const NO_PROGRESS: f64 = 1e-15;

/// The relative gain tolerance for [`minimise`] that stops once the Gauss–Newton step is
/// below `steps` standard errors, for a fit with `dof` degrees of freedom (residuals minus
/// parameters): `steps² / (2·dof)`.
pub fn tolerance_for(steps: f64, dof: usize) -> f64 {
    steps * steps / (2.0 * dof.max(1) as f64)
}

/// The gain the quadratic model predicts for the Gauss–Newton step at `ne`,
/// `½ (Jᵀr)ᵀ(JᵀJ)⁻¹Jᵀr`; `None` when `JᵀJ` is not positive definite.
pub(crate) fn gauss_newton_gain(ne: &Normal) -> Option<f64> {
    let delta = ne.jtj.clone().cholesky()?.solve(&ne.jtr);
    Some(0.5 * delta.dot(&ne.jtr))
}

/// Minimises `Σ r(θ)²` from `theta0`, `normal(θ)` giving the normal equations at `θ`.
///
/// Stops when the Gauss–Newton step is predicted to lower the cost by at most `tolerance`
/// relatively, when an accepted step lowered it by less than [`NO_PROGRESS`], when no step
/// lowers it any more, or after `max_iter` iterations.
pub fn minimise(
    theta0: Vec<f64>,
    normal: impl Fn(&[f64]) -> Normal,
    max_iter: usize,
    tolerance: f64,
) -> Solution {
    let p = theta0.len();
    let mut theta = theta0;
    let mut ne = normal(&theta);
    let mut lambda = 1e-4;
    let mut iterations = 0;
    'outer: while iterations < max_iter {
        if gauss_newton_gain(&ne).is_some_and(|g| g <= tolerance * ne.cost) {
            break;
        }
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
            let next = normal(&trial);
            if next.cost.is_finite() && next.cost < ne.cost {
                let gain = (ne.cost - next.cost) / ne.cost.max(1e-300);
                theta = trial;
                ne = next;
                lambda = (lambda * 0.1).max(1e-12);
                if gain < NO_PROGRESS {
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
                sum: r[0] + r[1],
            }
        };
        let s = minimise(vec![-1.2, 1.0], normal, 200, 1e-20);
        assert!((s.theta[0] - 1.0).abs() < 1e-9, "{:?}", s.theta);
        assert!((s.theta[1] - 1.0).abs() < 1e-9, "{:?}", s.theta);
    }

    /// y = a·exp(−b·t) + noise, started half a standard error (in the covariance metric)
    /// from the minimum: a tolerance for 0.6 standard errors stops there at once (one pass);
    /// one for 0.4 takes steps (more passes) and lands on the minimum.
    #[test]
    fn stops_on_the_step_in_standard_errors() {
        let n = 2000;
        let mut g = crate::testing::Lcg(12345);
        let data: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let u = g.uniform() - 0.5;
                let t = i as f64 / 200.0;
                (t, 3.0 * (-0.7 * t).exp() + 0.05 * u)
            })
            .collect();
        let passes = std::cell::Cell::new(0);
        let normal = |th: &[f64]| {
            passes.set(passes.get() + 1);
            let mut jtj = DMatrix::zeros(2, 2);
            let mut jtr = DVector::zeros(2);
            let mut cost = 0.0;
            for &(t, y) in &data {
                let e = (-th[1] * t).exp();
                let r = th[0] * e - y;
                let j = [e, -th[0] * t * e];
                for a in 0..2 {
                    jtr[a] += j[a] * r;
                    for b in 0..2 {
                        jtj[(a, b)] += j[a] * j[b];
                    }
                }
                cost += r * r;
            }
            Normal {
                jtj,
                jtr,
                cost,
                sum: 0.0,
            }
        };
        let best = minimise(vec![1.0, 0.3], normal, 200, 0.0);
        assert!((best.theta[0] - 3.0).abs() < 0.01 && (best.theta[1] - 0.7).abs() < 0.01);
        let sigma = (best.normal.cost / (n - 2) as f64).sqrt();
        // Along the first parameter, (δ/σ)² = δ² (JᵀJ)₀₀ / σ².
        let half = 0.5 * sigma / best.normal.jtj[(0, 0)].sqrt();
        let start = vec![best.theta[0] + half, best.theta[1]];
        passes.set(0);
        let once = minimise(start.clone(), normal, 200, tolerance_for(0.6, n - 2));
        assert_eq!((passes.get(), once.iterations), (1, 0));
        assert_eq!(once.theta, start);
        passes.set(0);
        let more = minimise(start, normal, 200, tolerance_for(0.4, n - 2));
        assert!(passes.get() > 1);
        let off = (more.theta[0] - best.theta[0]).abs();
        assert!(off < 1e-3 * half, "{:?}", more.theta);
    }
}
