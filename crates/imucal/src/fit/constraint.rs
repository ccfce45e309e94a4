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
//!
//! **The target's own uncertainty.** The target `t = 3 ln(s/F)` is only as right as the
//! sensor's nominal sensitivity and the field: the raw ellipsoid's true equal-volume radius is
//! `g·F_true`, `g` the sensor's geometric-mean gain over its nominal one, so the right target is
//! `3 ln(s/(g·F_true))`, off by `−3(δln g + δln F)`. With the relative standard deviations
//! `σ_gain` and `σ_field` ([`TargetTolerance`]), `var t = 9σ_t²`, `σ_t² = σ_gain² + σ_field²`.
//! At the penalised minimum the gradient `G(θ, t) = Jᵀr + w²c∇c` is zero; moving `t` (which
//! moves `c` by `−dt` at a fixed `θ`) and keeping `G = 0` gives, to first order (`c ≈ 0`, so the
//! term `w²c∇²c` drops), `(JᵀJ + w²∇c∇cᵀ)dθ = w²∇c·dt`: the solution's sensitivity is
//! `v = dθ/dt = w²(JᵀJ + w²∇c∇cᵀ)⁻¹∇c` (with `∇cᵀv ≈ 1`: the cheapest move of `c` by one), and
//! the covariance gains `9σ_t²·v vᵀ` ([`Volume::target_covariance`]).

use nalgebra::{DMatrix, DVector};

use super::lm::Normal;
use super::model::{self, Model};
use crate::core::{mat3, SensorKind};
use crate::profile::Profile;

/// The penalty weight per sample, `w²/N`.
const WEIGHT_PER_SAMPLE: f64 = 1e4;

/// The relative uncertainty of the known field's constraint target (1-sigma, fractions: `0.01`
/// is 1 %): how far the raw ellipsoid's true equal-volume radius may be from the field `F` in
/// input units. The standard errors of a constrained fit include it; `0` takes the target as
/// exact (the standard errors are then the data's alone, and too small by the target's error).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetTolerance {
    /// The relative standard deviation of the sensor's geometric-mean sensitivity against its
    /// nominal one (`--profile`, `--scale`): a datasheet's initial sensitivity tolerance.
    pub gain: f64,
    /// The relative standard deviation of the field's magnitude (`--field`): gravity's local
    /// variation for `1 g`, a geomagnetic model's and the site's error for a magnetic field.
    pub field: f64,
}

impl TargetTolerance {
    /// `σ_t = √(σ_gain² + σ_field²)`, relative.
    pub fn relative(&self) -> f64 {
        self.gain.hypot(self.field)
    }

    /// The tolerance to expect for `kind` read through `profile` (or `--scale`, `None`): the
    /// profile's datasheet sensitivity tolerance, its `±` figure taken as one standard
    /// deviation (a datasheet's typical spread, so the standard errors err on the large side),
    /// else [`DEFAULT_GAIN_TOLERANCE`]; the field's, [`GRAVITY_TOLERANCE`] for an
    /// accelerometer and [`MAGNETIC_FIELD_TOLERANCE`] for a magnetometer.
    pub fn expected(kind: SensorKind, profile: Option<&Profile>) -> TargetTolerance {
        TargetTolerance {
            gain: profile
                .and_then(|p| p.gain_tolerance(kind))
                .unwrap_or(DEFAULT_GAIN_TOLERANCE),
            field: match kind {
                SensorKind::Accel => GRAVITY_TOLERANCE,
                SensorKind::Mag => MAGNETIC_FIELD_TOLERANCE,
                SensorKind::Gyro => 0.0,
            },
        }
    }
}

/// Gravity's relative variation over the Earth's surface as the 1-sigma tolerance of a field of
/// `1 g` (standard gravity, 9.80665 m/s²): local gravity runs from about 9.78 m/s² (equator)
/// to 9.83 m/s² (poles), ±0.25 % about the middle; half that range is taken as one standard
/// deviation (every place on the surface within it).
pub const GRAVITY_TOLERANCE: f64 = 0.0025;

/// The 1-sigma relative tolerance of a magnetic field the user gives (`--field 47.64`) without
/// one: 1 %. A geomagnetic model's total intensity is good to about 0.3 % outdoors; a room's
/// steel and wiring commonly move it by a few percent, which only the user can measure.
pub const MAGNETIC_FIELD_TOLERANCE: f64 = 0.01;

/// The 1-sigma relative tolerance of a sensor's mean sensitivity where its profile gives none
/// (or the samples were scaled by `--scale`): 3 %, the initial sensitivity tolerance of the
/// common MEMS accelerometers (MPU-9250, MPU-6050).
pub const DEFAULT_GAIN_TOLERANCE: f64 = 0.03;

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
        let (a, _) = model::unpack(self.model, theta);
        let det = mat3::det(&a);
        if det.is_nan() || det <= 0.0 {
            return None;
        }
        let inv = mat3::inverse(&a)?;
        let mut g = vec![0.0; p];
        for (k, gk) in g.iter_mut().enumerate().take(p - 3) {
            let mut e = vec![0.0; p];
            e[k] = 1.0;
            let ek = model::unpack(self.model, &e).0;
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

    /// `v = dθ/dt = w²·H⁻¹∇c` at `θ`: how the penalised minimum moves per unit of the target
    /// `t` (module docs), `H = JᵀJ + w²∇c∇cᵀ` the penalised normal matrix `jtj` formed at
    /// this same `θ` (frame units; `∇c` from any other point, however near, leaves a part
    /// across the penalty row that `H⁻¹` multiplies by up to `w²`); `None` where the matrix is
    /// not positive definite or `H` singular.
    pub(crate) fn sensitivity(&self, jtj: &DMatrix<f64>, theta: &[f64]) -> Option<DVector<f64>> {
        let (_, g) = self.value(theta)?;
        let v = jtj.clone().cholesky()?.solve(&DVector::from_vec(g)) * self.weight;
        v.iter().all(|x| x.is_finite()).then_some(v)
    }

    /// The covariance the target's relative tolerance `sigma_t` adds to the fit's (frame
    /// units): `(3σ_t)²·v vᵀ` with `v` the [`Volume::sensitivity`] (`t = 3 ln(s/F)`, so a
    /// relative error `δ` of the radius `F` moves `t` by `−3δ`).
    pub(crate) fn target_covariance(
        &self,
        jtj: &DMatrix<f64>,
        theta: &[f64],
        sigma_t: f64,
    ) -> Option<DMatrix<f64>> {
        let v = self.sensitivity(jtj, theta)?;
        Some(&v * v.transpose() * (9.0 * sigma_t * sigma_t))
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
        let (a, _) = model::unpack(model, &on);
        assert!((0.9 / mat3::det(&a).cbrt() - 1.3).abs() < 1e-12);
    }
}
