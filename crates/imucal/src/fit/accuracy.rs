//! Monte Carlo accuracy of the ellipsoid fits against the Cramér–Rao bound ([`crlb`]).
//!
//! A [`Scenario`] says which directions a tumble sees; [`study`] simulates `trials` tumbles
//! of `n` samples with a fixed true calibration ([`TRUE_MATRIX`], [`TRUE_OFFSET`], unit field)
//! and isotropic Gaussian noise `sigma` per axis on the raw vector, fits each, and compares
//! the errors with the bound (evaluated at each trial's true directions) and with the fit's
//! own standard errors. `bench/fit_accuracy.sh` prints the table; the tests check the goals.

use crate::sim::rng::SimRng;

use super::ellipsoid::{crlb, fit, Field, FitOptions, Method};
use crate::core::mat3::{self, Mat3, Vec3};

/// The true matrix `M` of the simulations (scale errors of a few %, cross-coupling of 1–2 %).
pub const TRUE_MATRIX: Mat3 = [
    [1.05, 0.02, -0.01],
    [0.02, 0.97, 0.015],
    [-0.01, 0.015, 1.02],
];

/// The true offset `b` of the simulations (field units).
pub const TRUE_OFFSET: Vec3 = [0.1, -0.05, 0.08];

/// Which field directions (sensor axes) a tumble sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scenario {
    /// Uniform over the sphere.
    Full,
    /// Uniform over the cap of this half-angle (degrees) about +z: 90 is a hemisphere.
    Cap(f64),
    /// A vehicle: yaw over 360°, pitch and roll uniform within ±30°, the field dipping 60°
    /// below the horizon (a magnetometer in a car or a flat-flying drone).
    FlatVehicle,
}

impl Scenario {
    /// `full`, `cap120`, `hemisphere`, `cap60`, `flat`.
    pub fn name(self) -> String {
        match self {
            Scenario::Full => "full".into(),
            Scenario::Cap(90.0) => "hemisphere".into(),
            Scenario::Cap(a) => format!("cap{a:.0}"),
            Scenario::FlatVehicle => "flat".into(),
        }
    }

    /// One field direction (a unit vector, sensor axes).
    pub fn direction(self, rng: &mut SimRng) -> Vec3 {
        match self {
            Scenario::Full => {
                let g = rng.gaussian3();
                mat3::scale(g, 1.0 / mat3::norm(g))
            }
            Scenario::Cap(deg) => {
                // Uniform in z over [cos α, 1] is uniform in area (Archimedes).
                let zmin = deg.to_radians().cos();
                let z = zmin + (1.0 - zmin) * rng.uniform();
                let phi = std::f64::consts::TAU * rng.uniform();
                let r = (1.0 - z * z).max(0.0).sqrt();
                [r * phi.cos(), r * phi.sin(), z]
            }
            Scenario::FlatVehicle => {
                let yaw = std::f64::consts::TAU * rng.uniform();
                let pitch = (rng.uniform() * 60.0 - 30.0).to_radians();
                let roll = (rng.uniform() * 60.0 - 30.0).to_radians();
                let dip = 60f64.to_radians();
                let world = [dip.cos(), 0.0, -dip.sin()];
                // Sensor = Rx(roll)ᵀ Ry(pitch)ᵀ Rz(yaw)ᵀ · world.
                let rz = |v: Vec3, t: f64| {
                    [
                        t.cos() * v[0] + t.sin() * v[1],
                        -t.sin() * v[0] + t.cos() * v[1],
                        v[2],
                    ]
                };
                let ry = |v: Vec3, t: f64| {
                    [
                        t.cos() * v[0] - t.sin() * v[2],
                        v[1],
                        t.sin() * v[0] + t.cos() * v[2],
                    ]
                };
                let rx = |v: Vec3, t: f64| {
                    [
                        v[0],
                        t.cos() * v[1] + t.sin() * v[2],
                        -t.sin() * v[1] + t.cos() * v[2],
                    ]
                };
                rx(ry(rz(world, yaw), pitch), roll)
            }
        }
    }
}

/// One simulated tumble: the raw samples `b + M⁻¹u + e` and the true directions `u`.
pub fn simulate(
    scenario: Scenario,
    sigma: f64,
    n: usize,
    rng: &mut SimRng,
) -> (Vec<Vec3>, Vec<Vec3>) {
    let inv = mat3::inverse(&TRUE_MATRIX).expect("the true matrix is invertible");
    let dirs: Vec<Vec3> = (0..n).map(|_| scenario.direction(rng)).collect();
    let raw = dirs
        .iter()
        .map(|u| {
            let p = mat3::add(mat3::mul_vec(&inv, *u), TRUE_OFFSET);
            let e = rng.gaussian3();
            [
                p[0] + sigma * e[0],
                p[1] + sigma * e[1],
                p[2] + sigma * e[2],
            ]
        })
        .collect();
    (raw, dirs)
}

/// Gross outliers: each of `raw` with probability `share` is moved by a vector of random
/// direction and a length uniform in 0.2–1 field units (a spike, a magnet passing by, a
/// knock: 10–50 times the noise of 2 %). Draws nothing for `share` 0.
pub fn contaminate(raw: &mut [Vec3], share: f64, rng: &mut SimRng) {
    if share <= 0.0 {
        return;
    }
    for x in raw {
        if rng.uniform() < share {
            let g = rng.gaussian3();
            let length = 0.2 + 0.8 * rng.uniform();
            *x = mat3::add(*x, mat3::scale(g, length / mat3::norm(g)));
        }
    }
}

/// The outcome of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Trials run.
    pub trials: usize,
    /// Trials the fit refused.
    pub refused: usize,
    /// RMS offset error length over the RMS of the bound's `offset_rms` (fitted trials).
    pub offset_over_bound: f64,
    /// RMS Frobenius matrix error over the RMS of the bound's `matrix_rms`.
    pub matrix_over_bound: f64,
    /// RMS reported offset standard error over the RMS actual error, per component.
    pub offset_reported_over_actual: f64,
    /// The same for the matrix's diagonal entries.
    pub matrix_reported_over_actual: f64,
    /// Share of offset components and diagonal matrix entries within one reported standard
    /// error of the truth.
    pub inside_one_se: f64,
    /// The largest error of an offset component or diagonal entry in its reported standard
    /// errors.
    pub max_z: f64,
    /// Offset components and diagonal entries judged (6 per fitted trial).
    pub values: usize,
    /// Of those, how many lie more than 2, 3 and 4 reported standard errors from the truth
    /// (calibrated Gaussian errors: [`GAUSSIAN_BEYOND`] of them): tails heavier than
    /// Gaussian show here before they show in [`Cell::max_z`], whose expected value grows
    /// with the number of values.
    pub beyond: [usize; 3],
    /// The RMS of those errors in reported standard errors (1 for honest ones): a uniform
    /// over- or understatement, which moves the tail shares as much as a heavy tail does.
    pub z_rms: f64,
    /// Mean relative error of the matrix's diagonal (the gain bias; `M̂ᵢᵢ/Mᵢᵢ − 1`).
    pub gain_bias: f64,
}

/// The share of a standard Gaussian beyond 2, 3 and 4 standard deviations on either side,
/// `erfc(k/√2)`: what [`Cell::beyond`] over [`Cell::values`] is for honest standard errors.
pub const GAUSSIAN_BEYOND: [f64; 3] = [4.550_026_4e-2, 2.699_796_1e-3, 6.334_248_4e-5];

/// Runs `trials` fits with `opts` (the field known, 1; the model should be `full`, whose
/// truth is [`TRUE_MATRIX`]) on tumbles of `scenario`.
pub fn study(
    scenario: Scenario,
    sigma: f64,
    n: usize,
    trials: usize,
    opts: &FitOptions,
    seed: u64,
) -> Cell {
    study_with_outliers(scenario, (sigma, 0.0), n, trials, opts, seed)
}

/// [`study`] on tumbles with a share `outliers` of gross outliers ([`contaminate`]) beside
/// the Gaussian noise `sigma`. The bound is the clean samples' (all `n`, noise `sigma`).
pub fn study_with_outliers(
    scenario: Scenario,
    (sigma, outliers): (f64, f64),
    n: usize,
    trials: usize,
    opts: &FitOptions,
    seed: u64,
) -> Cell {
    let mut rng = SimRng::new(seed);
    let opts = FitOptions {
        field: Field::Value(1.0),
        ..*opts
    };
    let (mut refused, mut fitted) = (0usize, 0usize);
    let (mut eo, mut em, mut bo, mut bm) = (0.0, 0.0, 0.0, 0.0);
    let (mut so2, mut ao2, mut sm2, mut am2) = (0.0, 0.0, 0.0, 0.0);
    let (mut inside, mut count, mut max_z, mut bias) = (0usize, 0usize, 0.0f64, 0.0);
    let mut beyond = [0usize; 3];
    let mut z2 = 0.0;
    for _ in 0..trials {
        let (mut raw, dirs) = simulate(scenario, sigma, n, &mut rng);
        contaminate(&mut raw, outliers, &mut rng);
        let Ok(f) = fit(&raw, &opts) else {
            refused += 1;
            continue;
        };
        fitted += 1;
        if let Some(b) = crlb(opts.model, &TRUE_MATRIX, 1.0, &dirs, sigma) {
            bo += b.offset_rms * b.offset_rms;
            bm += b.matrix_rms * b.matrix_rms;
        }
        let truth = TRUE_MATRIX;
        let off = mat3::sub(f.offset, TRUE_OFFSET);
        eo += mat3::dot(off, off);
        em += (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| (f.matrix[i][j] - truth[i][j]).powi(2))
            .sum::<f64>();
        for k in 0..3 {
            so2 += f.offset_std[k].powi(2);
            ao2 += off[k].powi(2);
            let dm = f.matrix[k][k] - truth[k][k];
            sm2 += f.matrix_std[k][k].powi(2);
            am2 += dm * dm;
            bias += f.matrix[k][k] / truth[k][k] - 1.0;
            for (e, s) in [(off[k], f.offset_std[k]), (dm, f.matrix_std[k][k])] {
                let z = (e / s).abs();
                inside += usize::from(z <= 1.0);
                count += 1;
                z2 += z * z;
                max_z = max_z.max(z);
                for (b, k) in beyond.iter_mut().zip([2.0, 3.0, 4.0]) {
                    *b += usize::from(z > k);
                }
            }
        }
    }
    let ratio = |a: f64, b: f64| if b > 0.0 { (a / b).sqrt() } else { f64::NAN };
    Cell {
        trials,
        refused,
        offset_over_bound: ratio(eo, bo),
        matrix_over_bound: ratio(em, bm),
        offset_reported_over_actual: ratio(so2, ao2),
        matrix_reported_over_actual: ratio(sm2, am2),
        inside_one_se: inside as f64 / count.max(1) as f64,
        max_z,
        values: count,
        beyond,
        z_rms: (z2 / count.max(1) as f64).sqrt(),
        gain_bias: bias / (3 * fitted.max(1)) as f64,
    }
}

/// The methods a study compares: `ml`, `radial`, `linear`, `course` (20 iterations).
pub const METHODS: [Method; 4] = [
    Method::Ml,
    Method::Radial,
    Method::Linear,
    Method::Course(20),
];
