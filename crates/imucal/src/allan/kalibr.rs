//! Kalibr's IMU noise file (`imu.yaml`): the continuous-time noise densities an estimator takes.
//!
//! Kalibr wants, per sensor, the white-noise density (our ARW / VRW `N`, read at τ = 1 s) and the
//! bias random walk (our rate random walk `K`, read at τ = 3 s), in SI units:
//! gyroscope `rad/s/sqrt(Hz)` and `rad/s^2/sqrt(Hz)`, accelerometer `m/s^2/sqrt(Hz)` and
//! `m/s^3/sqrt(Hz)`, plus `update_rate` (Hz). One value serves all axes: imucal writes the
//! largest axis (the conservative choice) and lists every axis in a comment.

use std::fmt::Write as _;

use super::noise::{Estimate, NoiseParams, RateUnit};
use crate::{Error, Result};

/// Which of Kalibr's two sensors the file describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// `gyroscope_noise_density`, `gyroscope_random_walk`.
    Gyro,
    /// `accelerometer_noise_density`, `accelerometer_random_walk`.
    Accel,
}

/// The text of a Kalibr `imu.yaml` for `sensor` from per-axis noise parameters of rate data in
/// `unit`, sampled at `update_rate_hz`; `axes` names the axes in messages (`x`, `y`, `z` or
/// the log's column names).
///
/// Errors: [`Error::Input`] when `unit` is not a physical unit imucal can convert to SI (give
/// `--unit`), [`Error::Degenerate`] when an axis has no white-noise (−½ slope) region.
pub fn imu_yaml(
    sensor: Sensor,
    noise: &[NoiseParams],
    axes: &[String],
    unit: &RateUnit,
    update_rate_hz: f64,
) -> Result<String> {
    let si = unit.to_si().ok_or_else(|| {
        Error::Input(format!(
            "Kalibr needs SI units, but the data's unit is {:?}: say what the samples are with \
             --unit deg/s|rad/s|g|m/s^2 (and --scale or --profile to get there from counts)",
            unit.name()
        ))
    })?;
    let expect_gyro = matches!(unit, RateUnit::DegPerS | RateUnit::RadPerS);
    if expect_gyro != (sensor == Sensor::Gyro) {
        return Err(Error::Input(format!(
            "--sensor {} does not match the unit {}",
            if sensor == Sensor::Gyro {
                "gyro"
            } else {
                "accel"
            },
            unit.name()
        )));
    }
    let mut nd = Vec::new();
    let mut rw = Vec::new();
    let mut bound = false;
    for (a, p) in noise.iter().enumerate() {
        let axis = axes
            .get(a)
            .map_or_else(|| format!("{}", a + 1), String::clone);
        let n = p.arw.as_ref().ok_or_else(|| {
            Error::Degenerate(format!(
                "axis {axis}: the Allan deviation shows no white-noise (slope -1/2) region, so \
                 the noise density cannot be read; record at a higher rate or check the data is \
                 noise"
            ))
        })?;
        nd.push(n.value * si);
        let k = p.rrw.as_ref().ok_or_else(|| {
            Error::Degenerate(format!("axis {axis}: no rate random walk estimate"))
        })?;
        bound |= k.estimate == Estimate::UpperBound;
        rw.push(k.value * si);
    }
    let max = |v: &[f64]| v.iter().copied().fold(0.0f64, f64::max);
    let (prefix, nu, ru) = match sensor {
        Sensor::Gyro => ("gyroscope", "rad/s/sqrt(Hz)", "rad/s^2/sqrt(Hz)"),
        Sensor::Accel => ("accelerometer", "m/s^2/sqrt(Hz)", "m/s^3/sqrt(Hz)"),
    };
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Kalibr IMU noise model, written by imucal allan (largest axis)."
    );
    let _ = writeln!(s, "# per-axis noise density [{nu}]: {}", list(&nd));
    let _ = writeln!(s, "# per-axis random walk [{ru}]: {}", list(&rw));
    if bound {
        let _ = writeln!(
            s,
            "# random walk is an upper bound: the log is too short to show the +1/2 slope"
        );
    }
    let _ = writeln!(
        s,
        "{prefix}_noise_density: {:.6e}   # [ {nu} ] (continuous time)",
        max(&nd)
    );
    let _ = writeln!(
        s,
        "{prefix}_random_walk: {:.6e}   # [ {ru} ] (bias random walk)",
        max(&rw)
    );
    let _ = writeln!(s, "rostopic: /imu0");
    let _ = writeln!(s, "update_rate: {update_rate_hz}   # [ Hz ]");
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::allan::noise::Param;

    fn param(value: f64) -> Option<Param> {
        Some(Param {
            value,
            unit: "deg/s/sqrt(Hz)".into(),
            value_alt: None,
            unit_alt: None,
            estimate: Estimate::Fit,
            read_at_tau: 1.0,
            tau_min: 0.01,
            tau_max: 10.0,
            line: None,
        })
    }

    fn axis(arw: Option<Param>) -> NoiseParams {
        NoiseParams {
            quantization: None,
            arw,
            bias_instability: None,
            rrw: param(1e-4),
            rate_ramp: None,
        }
    }

    #[test]
    fn an_axis_without_white_noise_is_named_as_the_log_names_it() {
        let noise = [axis(param(0.01)), axis(None), axis(param(0.01))];
        let names = ["gx", "gy", "gz"].map(String::from);
        let err = imu_yaml(Sensor::Gyro, &noise, &names, &RateUnit::DegPerS, 100.0).unwrap_err();
        assert!(matches!(err, Error::Degenerate(_)), "{err}");
        assert!(err.to_string().contains("axis gy: "), "{err}");
        // Without names the axis is counted from 1.
        let err = imu_yaml(Sensor::Gyro, &noise, &[], &RateUnit::DegPerS, 100.0).unwrap_err();
        assert!(err.to_string().contains("axis 2: "), "{err}");
    }

    #[test]
    fn the_largest_axis_is_written_in_si_units() {
        let noise = [axis(param(0.01)), axis(param(0.03)), axis(param(0.02))];
        let names = ["x", "y", "z"].map(String::from);
        let yaml = imu_yaml(Sensor::Gyro, &noise, &names, &RateUnit::DegPerS, 100.0).unwrap();
        let want = 0.03f64.to_radians();
        let line = yaml
            .lines()
            .find(|l| l.starts_with("gyroscope_noise_density:"))
            .unwrap();
        let got: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!((got / want - 1.0).abs() < 1e-6, "{line} vs {want}");
        assert!(yaml.contains("update_rate: 100"), "{yaml}");
    }
}
