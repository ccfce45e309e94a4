//! `sim gyro`: a still gyroscope log with known bias, scale factor and noise parameters.
//!
//! The sensor output, in deg/s before quantisation, is
//!
//! ```text
//! y(t) = D ω(t) + b + f(t) + k(t) + c (T(t) − T₀) + N √rate · n(t)
//! ```
//!
//! with `ω = 0` (still; the Earth's rotation, 0.004 deg/s, is not simulated), `D` the scale
//! factor and cross-axis matrix, `b` the constant bias, `n` standard normal white noise
//! (angle random walk `N`, (deg/s)/√Hz, so the Allan deviation is `N/√τ`), `k` a random walk
//! of rate random walk `K`, (deg/s)·√Hz = deg/s/√s, `k(t + Δt) = k(t) + K √Δt · n` (Allan
//! deviation `K √(τ/3)`), and `f` flicker noise of bias instability `B`, deg/s, whose
//! Allan deviation plateau is `B √(2 ln 2 / π) ≈ 0.664 B`. Flicker is approximated by nine
//! Gauss–Markov processes with correlation times `0.5 s · √10^k` (k = 0..8, up to 5000 s), each
//! of variance `B² ln √10 / π`: their Allan deviations sum to the 1/f plateau within 2 % for
//! τ from 10 s to 300 s. The optional temperature term follows a warm-up
//! `T(t) = T₀ + ΔT (1 − e^(−t/τ_w))` with `T₀ = 25 °C`, `ΔT = 10 °C`, `τ_w = 300 s`.

use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::sim::csv;
use crate::sim::rng::SimRng;
use crate::sim::sensor::{diag, Quantise, SimSensor};
use crate::sim::truth::Truth;

/// Start temperature of the warm-up, °C.
pub const TEMP_START_C: f64 = 25.0;
/// Temperature rise of the warm-up, °C.
pub const TEMP_RISE_C: f64 = 10.0;
/// Time constant of the warm-up, s.
pub const TEMP_TAU_S: f64 = 300.0;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Length of the log, s.
    pub duration_s: f64,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Seed of the random stream.
    pub seed: u64,
    /// Resolution and range.
    pub profile: Profile,
    /// Constant bias per axis, deg/s (`None`: uniform in ±3 deg/s).
    pub bias_dps: Option<Vec3>,
    /// Angle random walk `N`, (deg/s)/√Hz (`None`: the profile's noise density).
    pub arw: Option<f64>,
    /// Bias instability `B`, deg/s.
    pub bias_instability: f64,
    /// Rate random walk `K`, (deg/s)·√Hz.
    pub rrw: f64,
    /// Temperature coefficient of the bias, (deg/s)/°C (`None`: no temperature drift and no
    /// `temp_c` column).
    pub temp_coeff: Option<f64>,
}

impl Config {
    /// Defaults of `imucal sim gyro`: 60 s at 50 Hz, ICM-20948, random bias, the profile's
    /// noise density, B = 0.002 deg/s (7.2 deg/h), K = 2e-4 (deg/s)·√Hz, no temperature drift.
    pub fn new(duration_s: f64, rate_hz: f64, seed: u64) -> Config {
        Config {
            duration_s,
            rate_hz,
            seed,
            profile: *Profile::find("icm20948").expect("built-in profile"),
            bias_dps: None,
            arw: None,
            bias_instability: 0.002,
            rrw: 2e-4,
            temp_coeff: None,
        }
    }
}

/// A simulated still gyro log in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct GyroData {
    /// Raw counts, LSB.
    pub raw: Vec<[f64; 3]>,
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Temperature, °C (with a temperature coefficient only).
    pub temp_c: Option<Vec<f64>>,
    /// The true total bias at each sample, deg/s (constant + flicker + random walk +
    /// temperature), in the sensor frame.
    pub bias_true: Vec<Vec3>,
    /// The truth (calibration under `gyro`, noise parameters under `parameters`).
    pub truth: Truth,
}

impl GyroData {
    /// CSV text: `t_s,gx,gy,gz` (and `temp_c` with 3 decimals), raw counts.
    pub fn to_csv(&self) -> String {
        let header: &[&str] = if self.temp_c.is_some() {
            &["t_s", "gx", "gy", "gz", "temp_c"]
        } else {
            &["t_s", "gx", "gy", "gz"]
        };
        let mut w = csv::Writer::new(header);
        for i in 0..self.raw.len() {
            w.time(self.time_s[i]);
            w.counts(&self.raw[i]);
            if let Some(t) = &self.temp_c {
                w.fixed(t[i], 3);
            }
            w.end_row();
        }
        w.finish()
    }
}

/// Checks a duration and rate, naming the options.
pub(crate) fn samples_for(duration_s: f64, rate_hz: f64, what: &str) -> Result<usize> {
    crate::io::check_rate(&format!("{what}: --rate"), rate_hz)?;
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(Error::Input(format!(
            "{what}: --duration must be a positive number of seconds, got {duration_s}"
        )));
    }
    let n = crate::sim::check_rows(
        what,
        (duration_s * rate_hz).round(),
        "shorten --duration or lower --rate",
    )?;
    Ok(n.max(1))
}

/// A gyro of `profile`: scale factors within ±2 %, cross-axis within ±0.5 %, bias `bias`.
pub(crate) fn gyro_sensor(
    rng: &mut SimRng,
    p: &Profile,
    bias: Vec3,
    noise_sigma: f64,
) -> SimSensor {
    let scale = diag(std::array::from_fn(|_| 1.0 + rng.range(-0.02, 0.02)));
    let mut cross: Mat3 = diag([1.0; 3]);
    for (i, row) in cross.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            if i != j {
                *x = rng.range(-0.005, 0.005);
            }
        }
    }
    SimSensor {
        kind: SensorKind::Gyro,
        distortion: mat3::mul(&scale, &cross),
        offset: bias,
        noise_sigma,
        unit_per_lsb: 1.0 / p.gyro_lsb_per_dps,
        quantise: Quantise::Round,
        saturation: SimSensor::profile_saturation(p, SensorKind::Gyro),
        field: 1.0,
    }
}

/// Samples whose normal variates [`generate`] draws at once (about 2 MiB of them).
const NORMALS_CHUNK: usize = 8192;

/// Simulates a still log (see the module docs).
pub fn generate(c: &Config) -> Result<GyroData> {
    let n = samples_for(c.duration_s, c.rate_hz, "sim gyro")?;
    for (v, name) in [(c.bias_instability, "--bias-instability"), (c.rrw, "--rrw")] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::Input(format!(
                "sim gyro: {name} must be ≥ 0, got {v}"
            )));
        }
    }
    let arw = c.arw.unwrap_or(c.profile.gyro_noise_dps_per_rthz);
    if !(arw.is_finite() && arw >= 0.0) {
        return Err(Error::Input(format!(
            "sim gyro: --arw must be ≥ 0, got {arw}"
        )));
    }
    let mut rng = SimRng::new(c.seed);
    let bias = c
        .bias_dps
        .unwrap_or_else(|| std::array::from_fn(|_| rng.range(-3.0, 3.0)));
    let dt = 1.0 / c.rate_hz;
    let sensor = gyro_sensor(&mut rng, &c.profile, bias, arw * c.rate_hz.sqrt());
    // Flicker: Gauss–Markov bank.
    let r10 = 10f64.sqrt();
    let var = c.bias_instability.powi(2) * r10.ln() / std::f64::consts::PI;
    let taus: Vec<f64> = (0..9).map(|k| 0.5 * r10.powi(k)).collect();
    let phis: Vec<f64> = taus.iter().map(|t| (-dt / t).exp()).collect();
    let mut gm: Vec<Vec3> = taus
        .iter()
        .map(|_| mat3::scale(rng.gaussian3(), var.sqrt()))
        .collect();
    let mut walk = [0.0; 3];
    let mut data = GyroData {
        raw: Vec::with_capacity(n),
        time_s: Vec::with_capacity(n),
        temp_c: c.temp_coeff.map(|_| Vec::with_capacity(n)),
        bias_true: Vec::with_capacity(n),
        truth: Truth::new("gyro", c.seed),
    };
    let mut saturated = 0usize;
    let mut still = sensor.clone();
    // The innovations' standard deviations, computed once (the same values as per sample).
    let gm_q: Vec<f64> = phis
        .iter()
        .map(|phi| (var * (1.0 - phi * phi)).sqrt())
        .collect();
    let walk_step = c.rrw * dt.sqrt();
    // The normal variates are drawn a chunk of samples at a time (on two threads, the same
    // values as one at a time), in the order the loop below uses them: per sample the
    // sensor's noise (when it has any), each Gauss–Markov process's innovation, the walk's.
    let noisy = still.noise_sigma > 0.0;
    let per_sample = 3 * (usize::from(noisy) + gm.len() + 1);
    let mut normals = Vec::new();
    let mut at = 0;
    for k in 0..n {
        if at == normals.len() {
            normals.resize((n - k).min(NORMALS_CHUNK) * per_sample, 0.0);
            rng.gaussians(&mut normals);
            at = 0;
        }
        let mut draw3 = || {
            let w = [normals[at], normals[at + 1], normals[at + 2]];
            at += 3;
            w
        };
        let t = k as f64 * dt;
        let flicker = gm.iter().fold([0.0; 3], |acc, x| mat3::add(acc, *x));
        let mut drift = mat3::add(flicker, walk);
        if let (Some(coeff), Some(temps)) = (c.temp_coeff, data.temp_c.as_mut()) {
            let temp = TEMP_START_C + TEMP_RISE_C * (1.0 - (-t / TEMP_TAU_S).exp());
            temps.push(temp);
            drift = mat3::add(drift, [coeff * (temp - TEMP_START_C); 3]);
        }
        still.offset = mat3::add(bias, drift);
        let noise = if noisy { draw3() } else { [0.0; 3] };
        let (r, sat) = still.raw_with_noise([0.0; 3], noise);
        saturated += usize::from(sat);
        data.raw.push(r);
        data.time_s.push(t);
        data.bias_true.push(still.offset);
        for ((x, &phi), &q) in gm.iter_mut().zip(&phis).zip(&gm_q) {
            let w = draw3();
            *x = std::array::from_fn(|i| phi * x[i] + q * w[i]);
        }
        let w = draw3();
        walk = std::array::from_fn(|i| walk[i] + walk_step * w[i]);
    }
    let mean_bias: Vec3 =
        std::array::from_fn(|i| data.bias_true.iter().map(|b| b[i]).sum::<f64>() / n as f64);
    let command = format!(
        "imucal sim gyro --duration {} --rate {} --seed {} --profile {}",
        c.duration_s, c.rate_hz, c.seed, c.profile.name
    );
    let t = &mut data.truth;
    t.gyro = Some(sensor.truth_file(&command)?);
    t.set("profile", c.profile.name);
    t.set("duration_s", c.duration_s);
    t.set("rate_hz", c.rate_hz);
    t.set("samples", n);
    t.set("bias_dps", bias.to_vec());
    t.set("bias_mean_realised_dps", mean_bias.to_vec());
    t.set(
        "scale_factor",
        (0..3).map(|i| sensor.distortion[i][i]).collect::<Vec<_>>(),
    );
    t.set("arw_dps_per_rthz", arw);
    t.set("arw_deg_per_rthour", arw * 60.0);
    t.set("bias_instability_dps", c.bias_instability);
    t.set("bias_instability_deg_per_hour", c.bias_instability * 3600.0);
    t.set("rrw_dps_rthz", c.rrw);
    t.set("rrw_deg_per_hour_rthour", c.rrw * 3600.0 * 60.0);
    t.set("white_noise_sigma_dps", sensor.noise_sigma);
    t.set("saturated_samples", saturated);
    if let Some(coeff) = c.temp_coeff {
        t.set("temp_coeff_dps_per_c", coeff);
        t.set("temp_start_c", TEMP_START_C);
        t.set("temp_rise_c", TEMP_RISE_C);
        t.set("temp_tau_s", TEMP_TAU_S);
    }
    Ok(data)
}
