//! The known field as a constraint on the ellipsoid's size (`FieldConstraint`).
//!
//! A known field magnitude `F` in output units alone says nothing about the raw ellipsoid:
//! the samples `x = b + F·M⁻¹u` are the same for `(M, F)` and `(cM, cF)`. It becomes
//! information when the raw samples are in the output's unit by the sensor's nominal
//! sensitivity (a profile, `--scale`): then the ellipsoid's equal-volume radius, in input
//! units, is `F` exactly when the calibration keeps volumes, `det M = 1` (the sensor's
//! geometric-mean gain is its nominal one). Imposing it removes the one combination a partial
//! coverage leaves free: on a cap about `z` the ellipsoids through the samples form a family
//! whose radius along `z` grows with the offset along `z` moving the other way (and the
//! radii across with its square root), and the family's members differ in volume.
//!
//! In the solvers' frame (`a_u = s·a`, `s` the frame scale) the constraint is
//! `c(θ) = ln det a_u(θ) − 3 ln(s/F) = 0`, with `∂c/∂θₖ = tr(a_u⁻¹ ∂a_u/∂θₖ)` for the
//! matrix's parameters and 0 for the offset's. It is imposed on the orthogonal fit as a
//! penalty row `w·c(θ)` of weight `w² = 10⁴·N` (frame units, where a sample's own rows are of
//! order one): the constraint then holds to about `10⁻⁴` of what the data alone would move
//! it by, and the standard errors `σ²(JᵀJ + w²∇c∇cᵀ)⁻¹` are those of the constrained fit
//! (the information along the constraint's normal made infinite).

use nalgebra::{DMatrix, DVector};

use super::ellipsoid::Model;
use super::lm::Normal;
use super::radial;
use crate::core::mat3;

/// The penalty weight per sample, `w²/N`.
const WEIGHT_PER_SAMPLE: f64 = 1e4;

/// `ln det a_u = target` on the parameters of `model`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Volume {
    model: Model,
    /// `3 ln(s/F)`.
    target: f64,
    /// `w²`.
    weight: f64,
}

impl Volume {
    /// The constraint that the ellipsoid's equal-volume radius is `field` input units, for a
    /// frame of scale `scale` and `samples` samples.
    pub(crate) fn new(model: Model, field: f64, scale: f64, samples: usize) -> Volume {
        Volume {
            model,
            target: 3.0 * (scale / field).ln(),
            weight: WEIGHT_PER_SAMPLE * samples.max(1) as f64,
        }
    }

    /// `c(θ)` and `∇c`; `None` where the matrix is not positive definite.
    fn value(&self, theta: &[f64]) -> Option<(f64, Vec<f64>)> {
        let p = self.model.params();
        let (a, _) = radial::unpack(self.model, theta);
        let det = mat3::det(&a);
        if det.is_nan() || det <= 0.0 {
            return None;
        }
        let inv = mat3::inverse(&a)?;
        let mut g = vec![0.0; p];
        for (k, gk) in g.iter_mut().enumerate().take(p - 3) {
            let mut e = vec![0.0; p];
            e[k] = 1.0;
            let ek = radial::unpack(self.model, &e).0;
            *gk = (0..3)
                .map(|i| (0..3).map(|j| inv[i][j] * ek[j][i]).sum::<f64>())
                .sum();
        }
        Some((det.ln() - self.target, g))
    }

    /// The normal equations `ne` at `θ` with the penalty row added.
    pub(crate) fn penalise(&self, mut ne: Normal, theta: &[f64]) -> Normal {
        let Some((c, g)) = self.value(theta) else {
            ne.cost = f64::INFINITY;
            return ne;
        };
        let g = DVector::from_vec(g);
        let w = self.weight;
        ne.jtj += DMatrix::from_fn(g.len(), g.len(), |i, j| w * g[i] * g[j]);
        ne.jtr += &g * (w * c);
        ne.cost += w * c * c;
        ne
    }

    /// `θ` with its matrix scaled onto the constraint (`a_u ← a_u·e^{−c/3}`; the offset kept).
    pub(crate) fn project(&self, theta: &[f64]) -> Vec<f64> {
        let Some((c, _)) = self.value(theta) else {
            return theta.to_vec();
        };
        let k = (-c / 3.0).exp();
        let p = self.model.params();
        theta
            .iter()
            .enumerate()
            .map(|(i, t)| if i < p - 3 { t * k } else { *t })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gradient against central differences, and the projection lands on the constraint.
    #[test]
    fn gradient_and_projection() {
        let model = Model::Full;
        let v = Volume::new(model, 1.3, 0.9, 100);
        let theta = vec![1.1, 0.95, 1.02, 0.03, -0.02, 0.05, 0.1, 0.2, -0.1];
        let (c, g) = v.value(&theta).expect("positive definite");
        for k in 0..9 {
            let h = 1e-6;
            let mut tp = theta.clone();
            tp[k] += h;
            let mut tm = theta.clone();
            tm[k] -= h;
            let fd = (v.value(&tp).expect("pd").0 - v.value(&tm).expect("pd").0) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-8, "{k}: {fd} vs {}", g[k]);
        }
        assert!(c.abs() > 0.1);
        let on = v.project(&theta);
        assert!(v.value(&on).expect("pd").0.abs() < 1e-12);
        assert_eq!(&on[6..], &theta[6..]);
        // det a_u = (s/F)³: the equal-volume radius in input units, s/det(a_u)^(1/3), is F.
        let (a, _) = radial::unpack(model, &on);
        assert!((0.9 / mat3::det(&a).cbrt() - 1.3).abs() < 1e-12);
    }
}
