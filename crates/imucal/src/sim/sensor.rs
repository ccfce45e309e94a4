//! A simulated 3-axis sensor: distortion, noise, quantisation and saturation, and the truth
//! calibration that undoes them.
//!
//! A true vector `t` (physical units: g, µT, deg/s) becomes raw counts
//!
//! ```text
//! r = Q( (D t + o + σ n) / s )      clamped to [min_count, max_count]
//! ```
//!
//! with `D` the distortion (scale, cross-coupling, soft iron), `o` the offset (null shift, hard
//! iron, bias), `n` standard normal noise of standard deviation `σ` per axis, `s` the unit per
//! LSB and `Q` rounding to the nearest count or, for the course's generator, `floor`.
//!
//! The perfect calibration of those counts is `v = D⁻¹ (s r − o')` with `o' = o` for rounding and
//! `o' = o − s/2` for `floor` (flooring lowers a count by half an LSB on average). Applied to
//! noiseless, unsaturated counts it returns `t` to within the quantisation step.

use crate::calfile::{CalibrationFile, Provenance};
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::sim::rng::SimRng;

/// How analogue values become integer counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantise {
    /// To the nearest count, as real converters do.
    Round,
    /// Downwards, as the course's generator (`floor`) does.
    Floor,
}

/// One simulated 3-axis sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSensor {
    /// Which sensor this is.
    pub kind: SensorKind,
    /// `D`: the true vector's distortion, dimensionless.
    pub distortion: Mat3,
    /// `o`: offset added after distortion, in physical units.
    pub offset: Vec3,
    /// `σ`: noise standard deviation per axis and sample, in physical units.
    pub noise_sigma: f64,
    /// `s`: physical unit per raw LSB.
    pub unit_per_lsb: f64,
    /// Quantisation rule.
    pub quantise: Quantise,
    /// Saturation limits in counts (`None`: no saturation, as in the course's generator).
    pub saturation: Option<(f64, f64)>,
    /// Magnitude of the true vector when the device is still (1 g, the local field in µT).
    pub field: f64,
}

impl SimSensor {
    /// Raw counts for the true vector `t`, drawing the noise from `rng`. The second value tells
    /// whether any axis saturated.
    pub fn raw(&self, t: Vec3, rng: &mut SimRng) -> ([f64; 3], bool) {
        let n = if self.noise_sigma > 0.0 {
            rng.gaussian3()
        } else {
            [0.0; 3]
        };
        self.raw_with_noise(t, n)
    }

    /// [`raw`](Self::raw) with the three standard normal variates of its noise given: the ones
    /// it would draw, or zeros when `noise_sigma` is zero (it then draws none).
    pub fn raw_with_noise(&self, t: Vec3, n: [f64; 3]) -> ([f64; 3], bool) {
        let analogue = mat3::add(
            mat3::add(mat3::mul_vec(&self.distortion, t), self.offset),
            mat3::scale(n, self.noise_sigma),
        );
        let mut saturated = false;
        let r = analogue.map(|x| {
            let c = x / self.unit_per_lsb;
            let q = match self.quantise {
                Quantise::Round => c.round(),
                Quantise::Floor => c.floor(),
            };
            match self.saturation {
                Some((lo, hi)) if q < lo || q > hi => {
                    saturated = true;
                    q.clamp(lo, hi)
                }
                _ => q,
            }
        });
        (r, saturated)
    }

    /// The calibration that maps this sensor's noiseless counts back to the true vector (see
    /// the module docs): `matrix = D⁻¹`, `offset = o` (`o − s/2` for floor), `input_scale = s`.
    pub fn truth_calibration(&self) -> Result<Calibration<f64>> {
        let inv = mat3::inverse(&self.distortion)
            .ok_or_else(|| Error::Degenerate("simulated distortion matrix is singular".into()))?;
        let shift = match self.quantise {
            Quantise::Round => 0.0,
            Quantise::Floor => self.unit_per_lsb / 2.0,
        };
        Calibration::new(inv, self.offset.map(|o| o - shift), self.unit_per_lsb)
            .map_err(|e| Error::Degenerate(format!("simulated calibration is unusable: {e}")))
    }

    /// The truth as a calibration file (model `truth`, method `simulated`, input unit `LSB`).
    /// The file carries no creation time, so that the same seed writes the same bytes.
    pub fn truth_file(&self, command: &str) -> Result<CalibrationFile> {
        let cal = self.truth_calibration()?;
        Ok(truth_file(
            self.kind,
            &cal,
            Profile::unit(self.kind),
            self.field,
            command,
        ))
    }

    /// Saturation limits of a profile's sensor in counts: the tighter of the sample width
    /// (±2^(bits−1)) and the full-scale range.
    pub fn profile_saturation(profile: &Profile, kind: SensorKind) -> Option<(f64, f64)> {
        let per = profile.unit_per_lsb(kind)?;
        let range = match kind {
            SensorKind::Accel => profile.accel_range_g,
            SensorKind::Gyro => profile.gyro_range_dps,
            SensorKind::Mag => profile.mag_range_ut,
        };
        let half = f64::from(1u32 << (profile.bits - 1));
        let by_range = (range / per).floor();
        Some(((-half).max(-by_range), (half - 1.0).min(by_range)))
    }
}

/// A realistic accelerometer distortion: per-axis scale errors uniform in ±3 %, cross-axis
/// coupling (misalignment) uniform in ±1 %, zero-g offsets uniform in ±60 mg. Returns `(D, o)`.
pub fn realistic_accel(rng: &mut SimRng) -> (Mat3, Vec3) {
    let scale = diag(std::array::from_fn(|_| 1.0 + rng.range(-0.03, 0.03)));
    let cross = coupling(rng, 0.01);
    let d = mat3::mul(&scale, &cross);
    let o = std::array::from_fn(|_| rng.range(-0.06, 0.06));
    (d, o)
}

/// A realistic magnetometer distortion: a symmetric soft-iron matrix (diagonal within ±6 %,
/// off-diagonal within ±4 %) times per-axis sensor gains (±3 %) and misalignment (±1 %), and
/// hard-iron offsets uniform in ±40 µT. Returns `(D, o)`.
pub fn realistic_mag(rng: &mut SimRng) -> (Mat3, Vec3) {
    let mut soft = diag(std::array::from_fn(|_| 1.0 + rng.range(-0.06, 0.06)));
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let x = rng.range(-0.04, 0.04);
        soft[i][j] = x;
        soft[j][i] = x;
    }
    let gain = diag(std::array::from_fn(|_| 1.0 + rng.range(-0.03, 0.03)));
    let cross = coupling(rng, 0.01);
    let d = mat3::mul(&soft, &mat3::mul(&gain, &cross));
    let o = std::array::from_fn(|_| rng.range(-40.0, 40.0));
    (d, o)
}

/// A realistic accelerometer and magnetometer of `profile` ([`realistic_accel`],
/// [`realistic_mag`]): accelerometer noise `density × √(rate/2)` (white noise over the
/// Nyquist band), magnetometer RMS noise per sample, rounding, saturation at full scale. The
/// magnetometer's field is `|field_ut|`. A profile without a magnetometer gets the lab's
/// 0.15 µT/LSB.
pub fn realistic_pair(
    rng: &mut SimRng,
    p: &Profile,
    rate_hz: f64,
    field_ut: Vec3,
) -> (SimSensor, SimSensor) {
    let (da, oa) = realistic_accel(rng);
    let (dm, om) = realistic_mag(rng);
    let acc = SimSensor {
        kind: SensorKind::Accel,
        distortion: da,
        offset: oa,
        noise_sigma: p.accel_noise_ug_per_rthz * 1e-6 * (rate_hz / 2.0).sqrt(),
        unit_per_lsb: 1.0 / p.accel_lsb_per_g,
        quantise: Quantise::Round,
        saturation: SimSensor::profile_saturation(p, SensorKind::Accel),
        field: 1.0,
    };
    let mag = SimSensor {
        kind: SensorKind::Mag,
        distortion: dm,
        offset: om,
        noise_sigma: p.mag_noise_ut,
        unit_per_lsb: p.mag_ut_per_lsb.unwrap_or(0.15),
        quantise: Quantise::Round,
        saturation: SimSensor::profile_saturation(p, SensorKind::Mag),
        field: mat3::norm(field_ut),
    };
    (acc, mag)
}

/// The diagonal matrix of `d`.
pub fn diag(d: Vec3) -> Mat3 {
    [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]
}

/// `I` plus off-diagonal entries uniform in ±`max`.
fn coupling(rng: &mut SimRng, max: f64) -> Mat3 {
    let mut m = diag([1.0; 3]);
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            if i != j {
                *x = rng.range(-max, max);
            }
        }
    }
    m
}

/// The calibration file of a simulated truth `cal` (raw counts, `LSB`, to `unit`; field `field`
/// in `unit`): model `truth`, method `simulated`, `command` as the provenance, and no creation
/// time, so that the same seed writes the same bytes.
pub(crate) fn truth_file(
    kind: SensorKind,
    cal: &Calibration,
    unit: &str,
    field: f64,
    command: &str,
) -> CalibrationFile {
    let mut f = CalibrationFile::new(kind, "truth", "simulated", cal, "LSB", unit, field);
    f.provenance = Provenance {
        input: None,
        command: command.into(),
        imucal_version: env!("CARGO_PKG_VERSION").into(),
        created: String::new(),
    };
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensor(quantise: Quantise) -> SimSensor {
        let mut rng = SimRng::new(9);
        let (distortion, offset) = realistic_mag(&mut rng);
        SimSensor {
            kind: SensorKind::Mag,
            distortion,
            offset,
            noise_sigma: 0.0,
            unit_per_lsb: 0.15,
            quantise,
            saturation: None,
            field: 47.6442,
        }
    }

    #[test]
    fn truth_undoes_noiseless_counts_within_quantisation() {
        let mut rng = SimRng::new(2);
        for q in [Quantise::Round, Quantise::Floor] {
            let s = sensor(q);
            let cal = s.truth_calibration().unwrap();
            // D⁻¹ amplifies the ±s/2 rounding error by at most its largest row norm.
            let amp = cal
                .matrix
                .iter()
                .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            for _ in 0..1000 {
                let t = crate::sim::rotation::uniform_in_cap(&mut rng, [0.0, 0.0, 1.0], 4.0);
                let t = mat3::scale(t, s.field);
                let (r, sat) = s.raw(t, &mut rng);
                assert!(!sat);
                let v = cal.apply(r);
                for i in 0..3 {
                    assert!(
                        (v[i] - t[i]).abs() <= amp * 0.075 + 1e-9,
                        "{q:?} {v:?} {t:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn floor_truth_is_unbiased() {
        // Averaged over many samples the floor correction makes the error mean zero.
        let mut rng = SimRng::new(4);
        let s = sensor(Quantise::Floor);
        let cal = s.truth_calibration().unwrap();
        let mut mean = [0.0; 3];
        let n = 20_000;
        for _ in 0..n {
            let t = crate::sim::rotation::uniform_in_cap(&mut rng, [0.0, 0.0, 1.0], 4.0);
            let t = mat3::scale(t, s.field);
            let v = cal.apply(s.raw(t, &mut rng).0);
            for i in 0..3 {
                mean[i] += (v[i] - t[i]) / n as f64;
            }
        }
        // One LSB is 0.15 µT; an uncorrected floor would leave a mean error near 0.075 µT.
        assert!(mean.iter().all(|m| m.abs() < 0.005), "{mean:?}");
    }

    #[test]
    fn saturation_clamps_and_reports() {
        let p = Profile::find("icm20948").unwrap();
        assert_eq!(
            SimSensor::profile_saturation(p, SensorKind::Accel),
            Some((-32768.0, 32767.0))
        );
        let mut s = sensor(Quantise::Round);
        s.saturation = Some((-100.0, 100.0));
        let mut rng = SimRng::new(1);
        let (r, sat) = s.raw([1000.0, 0.0, 0.0], &mut rng);
        assert!(sat);
        assert!(r.iter().all(|x| x.abs() <= 100.0));
    }
}
