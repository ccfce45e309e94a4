//! Kalibr's `imu.yaml` from a saved Allan analysis (`imucal allan LOG --json > allan.json`).
//!
//! Kalibr's IMU file holds noise densities, not a calibration; the text is written by
//! [`crate::allan::kalibr::imu_yaml`] (the same function as `imucal allan --kalibr`), from
//! the per-axis white-noise density `N` (`arw`) and bias random walk `K` (`rrw`) of the
//! JSON, in its `unit`, at its `rate_hz`.

use crate::allan::kalibr::{imu_yaml, Sensor};
use crate::allan::noise::{Estimate, NoiseParams, Param, RateUnit};
use crate::error::{Error, Result};

fn param(v: &serde_json::Value, what: &str, axis: usize) -> Result<Option<Param>> {
    if v.is_null() {
        return Ok(None);
    }
    let f = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let value = f("value").ok_or_else(|| {
        Error::Input(format!(
            "allan JSON: noise[{axis}].{what} has no numeric \"value\""
        ))
    })?;
    let estimate = match v.get("estimate").and_then(|e| e.as_str()) {
        Some("upper_bound") => Estimate::UpperBound,
        _ => Estimate::Fit,
    };
    Ok(Some(Param {
        value,
        unit: v
            .get("unit")
            .and_then(|u| u.as_str())
            .unwrap_or_default()
            .to_string(),
        value_alt: None,
        unit_alt: None,
        estimate,
        read_at_tau: f("read_at_tau").unwrap_or(f64::NAN),
        tau_min: f("tau_min").unwrap_or(f64::NAN),
        tau_max: f("tau_max").unwrap_or(f64::NAN),
        line: None,
    }))
}

/// The `imu.yaml` text for the Allan analysis in `json` (the output of
/// `imucal allan --json`). Errors: [`Error::Input`] for JSON that is not an Allan analysis
/// of rate data in a physical unit; [`Error::Degenerate`] when an axis has no white-noise
/// region.
pub fn from_allan_json(json: &str) -> Result<String> {
    let v: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| Error::Input(format!("allan JSON: not valid JSON: {e}")))?;
    let unit = v.get("unit").and_then(|u| u.as_str()).ok_or_else(|| {
        Error::Input("allan JSON: no \"unit\": not the output of imucal allan --json".into())
    })?;
    let rate = v
        .get("rate_hz")
        .and_then(|r| r.as_f64())
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| Error::Input("allan JSON: no positive \"rate_hz\"".into()))?;
    let unit = RateUnit::parse(unit);
    let sensor = match unit {
        RateUnit::DegPerS | RateUnit::RadPerS => Sensor::Gyro,
        RateUnit::G | RateUnit::MPerS2 => Sensor::Accel,
        RateUnit::Other(ref u) => {
            return Err(Error::Input(format!(
                "allan JSON: unit {u:?} is not a gyro (deg/s, rad/s) or accelerometer (g, m/s^2) unit: run imucal allan with --sensor and --unit"
            )))
        }
    };
    let noise = v
        .get("noise")
        .and_then(|n| n.as_array())
        .ok_or_else(|| Error::Input("allan JSON: no \"noise\" array".into()))?;
    let mut params = Vec::with_capacity(noise.len());
    for (axis, n) in noise.iter().enumerate() {
        if n.is_null() {
            return Err(Error::Input(format!(
                "allan JSON: axis {} has no noise parameters (an analysis of phase data, or of \
                 a kind other than adev/oadev)",
                axis + 1
            )));
        }
        let get = |k: &str| n.get(k).unwrap_or(&serde_json::Value::Null);
        params.push(NoiseParams {
            quantization: param(get("quantization"), "quantization", axis)?,
            arw: param(get("arw"), "arw", axis)?,
            bias_instability: param(get("bias_instability"), "bias_instability", axis)?,
            rrw: param(get("rrw"), "rrw", axis)?,
            rate_ramp: param(get("rate_ramp"), "rate_ramp", axis)?,
        });
    }
    if params.is_empty() {
        return Err(Error::Input("allan JSON: the noise array is empty".into()));
    }
    // The axes as `imucal allan --json` names them (x, y, z or the log's columns).
    let axes: Vec<String> = v
        .get("axes")
        .and_then(|a| a.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|n| n.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    imu_yaml(sensor, &params, &axes, &unit, rate)
}
