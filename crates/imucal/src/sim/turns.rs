//! `sim turns`: ±angle turns about one axis, with still periods, from a gyro with a known
//! scale error — the lab's scale-factor calibration.
//!
//! The log is `still, (turn +angle, still, turn −angle, still) × turns`. Each turn's rate is
//! the raised cosine `ω(t) = (θ/T)(1 − cos 2πt/T)` on the turn axis, of duration `T` a whole
//! number of samples with peak `2θ/T` at most `--peak-rate`; its samples sum (rectangle or
//! trapezoid rule, `Δt` each) to exactly `θ`. The gyro reads `y = S ω + b + σ n` with
//! `S = diag(1 + e)` (no cross-axis coupling, so the scale error of the turn axis is alone),
//! bias `b` and white noise `σ = N √rate` (`N` the noise density, 0 for a noiseless log);
//! counts are rounded at the profile's resolution and saturate at its range. The scale-factor
//! correction a bias-corrected integration should find is `θ / (θ (1 + e)) = 1 / (1 + e)`.

use crate::core::mat3::Vec3;
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::sim::csv;
use crate::sim::rng::SimRng;
use crate::sim::sensor::{diag, Quantise, SimSensor};
use crate::sim::truth::Truth;
use crate::warning::{SaturationRemedy, Warning};

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Turn axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Turn angle, degrees (each turn goes +angle, then back −angle).
    pub angle_deg: f64,
    /// Number of +/− turn pairs.
    pub turns: usize,
    /// Largest rate during a turn, deg/s.
    pub peak_rate_dps: f64,
    /// Still time before, between and after turns, s.
    pub still_s: f64,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Seed of the random stream.
    pub seed: u64,
    /// Resolution and range.
    pub profile: Profile,
    /// Scale error `e` per axis (`None`: uniform in ±3 %).
    pub scale_error: Option<Vec3>,
    /// Constant bias per axis, deg/s (`None`: uniform in ±2 deg/s).
    pub bias_dps: Option<Vec3>,
    /// White noise density `N`, (deg/s)/√Hz (`None`: the profile's).
    pub noise_density: Option<f64>,
}

impl Config {
    /// Defaults of `imucal sim turns`: ±180° about z, one pair, 90 deg/s peak, 5 s still,
    /// 50 Hz, ICM-20948, random scale error and bias, the profile's noise.
    pub fn new(seed: u64) -> Config {
        Config {
            axis: 2,
            angle_deg: 180.0,
            turns: 1,
            peak_rate_dps: 90.0,
            still_s: 5.0,
            rate_hz: 50.0,
            seed,
            profile: *Profile::find("icm20948").expect("built-in profile"),
            scale_error: None,
            bias_dps: None,
            noise_density: None,
        }
    }
}

/// A simulated turn log in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct TurnsData {
    /// Raw counts, LSB.
    pub raw: Vec<[f64; 3]>,
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// The true rate, deg/s.
    pub rate_true: Vec<Vec3>,
    /// Each turn as `(first sample, one past the last sample, signed angle in degrees)`.
    pub segments: Vec<(usize, usize, f64)>,
    /// The truth (calibration under `gyro`, scale factors and timing under `parameters`).
    pub truth: Truth,
    /// Samples with a saturated axis (the truth's `saturated_samples`).
    pub saturated: usize,
}

impl TurnsData {
    /// The verdict on the simulated log: counts that saturated.
    pub fn warnings(&self) -> Vec<Warning> {
        (self.saturated > 0)
            .then_some(Warning::SomeSaturated {
                remedy: SaturationRemedy::LowerPeakRate,
            })
            .into_iter()
            .collect()
    }

    /// CSV text: `t_s,gx,gy,gz`, raw counts.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::new(&["t_s", "gx", "gy", "gz"]);
        for (t, r) in self.time_s.iter().zip(&self.raw) {
            w.time(*t);
            w.counts(r);
            w.end_row();
        }
        w.finish()
    }
}

/// Simulates the turns (see the module docs).
pub fn generate(c: &Config) -> Result<TurnsData> {
    let bad = |m: String| Err(Error::Input(format!("sim turns: {m}")));
    if c.axis > 2 {
        return bad(format!("axis index {} is not 0, 1 or 2", c.axis));
    }
    if !(c.angle_deg.is_finite() && c.angle_deg > 0.0) {
        return bad(format!(
            "--angle must be positive degrees, got {}",
            c.angle_deg
        ));
    }
    if !(c.peak_rate_dps.is_finite() && c.peak_rate_dps > 0.0) {
        return bad(format!(
            "--peak-rate must be positive deg/s, got {}",
            c.peak_rate_dps
        ));
    }
    if c.turns == 0 {
        return bad("--turns must be at least 1".into());
    }
    let still = crate::sim::gyro::samples_for(c.still_s.max(1e-9), c.rate_hz, "sim turns")?;
    let still = if c.still_s > 0.0 { still } else { 0 };
    let noise = c.noise_density.unwrap_or(c.profile.gyro_noise_dps_per_rthz);
    if !(noise.is_finite() && noise >= 0.0) {
        return bad(format!("--noise-density must be ≥ 0, got {noise}"));
    }
    // Turn length: whole samples, peak 2θ/T ≤ the requested peak.
    let turn_len_f = ((2.0 * c.angle_deg / c.peak_rate_dps) * c.rate_hz)
        .ceil()
        .max(2.0);
    crate::sim::check_rows(
        "sim turns",
        still as f64 + c.turns as f64 * 2.0 * (turn_len_f + still as f64),
        "lower --turns, --angle or --still, or raise --peak-rate",
    )?;
    let turn_len = turn_len_f as usize;
    let mut rng = SimRng::new(c.seed);
    let e = c
        .scale_error
        .unwrap_or_else(|| std::array::from_fn(|_| rng.range(-0.03, 0.03)));
    let bias = c
        .bias_dps
        .unwrap_or_else(|| std::array::from_fn(|_| rng.range(-2.0, 2.0)));
    let sensor = SimSensor {
        kind: SensorKind::Gyro,
        distortion: diag(e.map(|x| 1.0 + x)),
        offset: bias,
        noise_sigma: noise * c.rate_hz.sqrt(),
        unit_per_lsb: 1.0 / c.profile.gyro_lsb_per_dps,
        quantise: Quantise::Round,
        saturation: SimSensor::profile_saturation(&c.profile, SensorKind::Gyro),
        field: 1.0,
    };
    let period = turn_len as f64 / c.rate_hz;
    let mut rates: Vec<Vec3> = vec![[0.0; 3]; still];
    let mut segments = Vec::new();
    for _ in 0..c.turns {
        for sign in [1.0, -1.0] {
            let start = rates.len();
            for k in 0..turn_len {
                // Samples at k Δt of a whole raised-cosine period sum to exactly θ / Δt.
                let ph = std::f64::consts::TAU * k as f64 / turn_len as f64;
                let w = sign * (c.angle_deg / period) * (1.0 - ph.cos());
                let mut v = [0.0; 3];
                v[c.axis] = w;
                rates.push(v);
            }
            segments.push((start, rates.len(), sign * c.angle_deg));
            rates.extend(std::iter::repeat_n([0.0; 3], still));
        }
    }
    let dt = 1.0 / c.rate_hz;
    let mut saturated = 0usize;
    let mut raw = Vec::with_capacity(rates.len());
    for w in &rates {
        let (r, s) = sensor.raw(*w, &mut rng);
        saturated += usize::from(s);
        raw.push(r);
    }
    let n = rates.len();
    let mut truth = Truth::new("turns", c.seed);
    let command = format!(
        "imucal sim turns --axis {} --angle {} --turns {} --seed {}",
        ["x", "y", "z"][c.axis],
        c.angle_deg,
        c.turns,
        c.seed
    );
    truth.gyro = Some(sensor.truth_file(&command)?);
    truth.set("axis", ["x", "y", "z"][c.axis]);
    truth.set("angle_deg", c.angle_deg);
    truth.set("turns", c.turns);
    truth.set("peak_rate_dps", 2.0 * c.angle_deg / period);
    truth.set("turn_duration_s", period);
    truth.set("still_s", still as f64 * dt);
    truth.set("rate_hz", c.rate_hz);
    truth.set("samples", n);
    truth.set("profile", c.profile.name);
    truth.set("bias_dps", bias.to_vec());
    truth.set("scale_error", e.to_vec());
    truth.set(
        "scale_factor",
        e.iter().map(|x| 1.0 / (1.0 + x)).collect::<Vec<_>>(),
    );
    truth.set("noise_density_dps_per_rthz", noise);
    truth.set(
        "turn_start_s",
        segments.iter().map(|s| s.0 as f64 * dt).collect::<Vec<_>>(),
    );
    truth.set(
        "turn_end_s",
        segments.iter().map(|s| s.1 as f64 * dt).collect::<Vec<_>>(),
    );
    truth.set("saturated_samples", saturated);
    Ok(TurnsData {
        raw,
        time_s: (0..n).map(|k| k as f64 * dt).collect(),
        rate_true: rates,
        segments,
        truth,
        saturated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Turns faster than the profile's ±250 deg/s saturate, and say what to change; the
    /// default turns do not.
    #[test]
    fn turns_beyond_the_range_warn_of_saturation() {
        assert!(generate(&Config::new(1)).unwrap().warnings().is_empty());
        let mut c = Config::new(1);
        c.peak_rate_dps = 400.0;
        let d = generate(&c).unwrap();
        assert!(d.saturated > 0);
        assert_eq!(
            d.warnings(),
            [Warning::SomeSaturated {
                remedy: SaturationRemedy::LowerPeakRate
            }]
        );
        assert!(d.warnings()[0].to_string().contains("lower --peak-rate"));
    }
}
