//! Sensor profiles: raw-count resolution, range and noise of common IMUs.
//!
//! A profile turns raw counts into physical units (`--profile icm20948`) and tells the
//! simulator how a sensor quantises, saturates and how noisy it is. Figures are the datasheets'
//! typical values at the range the lab uses (±2 g, ±250 deg/s for the InvenSense parts).
//!
//! # Example
//!
//! ```
//! use imucal::core::SensorKind;
//! use imucal::profile::{resolve_scale, Profile};
//!
//! let p = Profile::find("mpu9250").expect("a built-in profile");
//! assert_eq!(p.accel_lsb_per_g, 16384.0);
//! // `--profile mpu9250 --sensor gyro` turns counts into deg/s at 1/131 deg/s per LSB.
//! let s = resolve_scale(None, Some("mpu9250"), Some(SensorKind::Gyro))?;
//! assert!((s - 1.0 / 131.0).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::rotation::AxisMap;

/// Datasheet figures of one IMU at the configured range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// Short name used on the command line, e.g. `icm20948`.
    pub name: &'static str,
    /// Human description.
    pub description: &'static str,
    /// Accelerometer resolution, LSB per g.
    pub accel_lsb_per_g: f64,
    /// Accelerometer full-scale range, ± g.
    pub accel_range_g: f64,
    /// Accelerometer noise density, µg/√Hz.
    pub accel_noise_ug_per_rthz: f64,
    /// Gyroscope resolution, LSB per deg/s.
    pub gyro_lsb_per_dps: f64,
    /// Gyroscope full-scale range, ± deg/s.
    pub gyro_range_dps: f64,
    /// Gyroscope rate noise density, (deg/s)/√Hz.
    pub gyro_noise_dps_per_rthz: f64,
    /// Magnetometer resolution, µT per LSB (`None` for parts without a magnetometer).
    pub mag_ut_per_lsb: Option<f64>,
    /// Magnetometer full-scale range, ± µT.
    pub mag_range_ut: f64,
    /// Magnetometer RMS noise per sample, µT.
    pub mag_noise_ut: f64,
    /// Width of a raw sample in bits (for saturation: counts lie in ±2^(bits−1)).
    pub bits: u32,
    /// The accelerometer's initial sensitivity tolerance, relative (the datasheet's `±` figure
    /// at 25 °C, `0.03` for ±3 %; `None` where the datasheet gives none).
    pub accel_gain_tolerance: Option<f64>,
    /// The magnetometer's initial sensitivity tolerance, relative, as `accel_gain_tolerance`.
    pub mag_gain_tolerance: Option<f64>,
    /// How the magnetometer's axes lie against the accelerometer's, from the data sheet's
    /// figure of the axes of sensitivity: `accel frame = mag_axes.matrix() · mag frame`
    /// (`None` for parts without a magnetometer). `imucal align` compares what it finds with it.
    pub mag_axes: Option<AxisMap>,
}

/// The profiles imucal knows, by name.
pub const PROFILES: &[Profile] = &[
    Profile {
        name: "icm20948",
        description: "TDK InvenSense ICM-20948 (AK09916 magnetometer), ±2 g, ±250 deg/s",
        accel_lsb_per_g: 16384.0,
        accel_range_g: 2.0,
        accel_noise_ug_per_rthz: 230.0,
        gyro_lsb_per_dps: 131.0,
        gyro_range_dps: 250.0,
        gyro_noise_dps_per_rthz: 0.015,
        mag_ut_per_lsb: Some(0.15),
        mag_range_ut: 4900.0,
        mag_noise_ut: 0.6,
        bits: 16,
        // DS-000189 rev 1.3, table 2: accelerometer initial tolerance ±0.5 % (component
        // level); table 3 gives the AK09916's 0.15 µT/LSB without a tolerance.
        accel_gain_tolerance: Some(0.005),
        mag_gain_tolerance: None,
        // DS-000189 rev 1.3, figure 13 (orientation of axes of sensitivity): the AK09916's x
        // is the accelerometer's x, its y and z point the other way.
        mag_axes: Some(AxisMap {
            axes: [(0, 1), (1, -1), (2, -1)],
        }),
    },
    Profile {
        name: "mpu9250",
        description: "InvenSense MPU-9250 (AK8963 magnetometer, 16-bit), ±2 g, ±250 deg/s",
        accel_lsb_per_g: 16384.0,
        accel_range_g: 2.0,
        accel_noise_ug_per_rthz: 300.0,
        gyro_lsb_per_dps: 131.0,
        gyro_range_dps: 250.0,
        gyro_noise_dps_per_rthz: 0.01,
        mag_ut_per_lsb: Some(0.15),
        mag_range_ut: 4800.0,
        mag_noise_ut: 0.6,
        bits: 16,
        // PS-MPU-9250A-01 rev 1.0, table 2: accelerometer initial tolerance ±3 % (component
        // level); the AK8963's 0.15 µT/LSB comes without a tolerance (its fuse ROM holds
        // per-part sensitivity adjustments).
        accel_gain_tolerance: Some(0.03),
        mag_gain_tolerance: None,
        // PS-MPU-9250A-01 rev 1.0, section 9.1 (orientation of axes of sensitivity): the
        // AK8963's x lies along the accelerometer's y, its y along x, its z against z.
        mag_axes: Some(AxisMap {
            axes: [(1, 1), (0, 1), (2, -1)],
        }),
    },
    Profile {
        name: "mpu6050",
        description: "InvenSense MPU-6050 (no magnetometer), ±2 g, ±250 deg/s",
        accel_lsb_per_g: 16384.0,
        accel_range_g: 2.0,
        accel_noise_ug_per_rthz: 400.0,
        gyro_lsb_per_dps: 131.0,
        gyro_range_dps: 250.0,
        gyro_noise_dps_per_rthz: 0.005,
        mag_ut_per_lsb: None,
        mag_range_ut: 0.0,
        mag_noise_ut: 0.0,
        bits: 16,
        // PS-MPU-6000A-00 rev 3.4, section 6.2: accelerometer initial calibration tolerance ±3 %.
        accel_gain_tolerance: Some(0.03),
        mag_gain_tolerance: None,
        mag_axes: None,
    },
    Profile {
        name: "bno055",
        description: "Bosch BNO055 raw output: 1 mg/LSB (±4 g), 16 LSB/(deg/s), 16 LSB/µT",
        accel_lsb_per_g: 1000.0,
        accel_range_g: 4.0,
        accel_noise_ug_per_rthz: 150.0,
        gyro_lsb_per_dps: 16.0,
        gyro_range_dps: 2000.0,
        gyro_noise_dps_per_rthz: 0.014,
        mag_ut_per_lsb: Some(0.0625),
        mag_range_ut: 1300.0,
        mag_noise_ut: 0.3,
        bits: 16,
        // No sensitivity tolerance taken from the BNO055 data sheet (none at hand).
        accel_gain_tolerance: None,
        mag_gain_tolerance: None,
        // The BNO055 reports all three sensors in one frame (data sheet 3.4, axis remap).
        mag_axes: Some(AxisMap::IDENTITY),
    },
];

impl Profile {
    /// [`Profile::find`], or an [`Error::Input`] naming the known profiles.
    pub fn named(name: &str) -> Result<&'static Profile> {
        Profile::find(name).ok_or_else(|| {
            Error::Input(format!(
                "unknown profile {name:?}; known profiles: {}",
                Profile::names().join(", ")
            ))
        })
    }

    /// Looks a profile up by name (case-insensitive; `-` and `_` ignored, so `ICM-20948` works).
    pub fn find(name: &str) -> Option<&'static Profile> {
        let key: String = name
            .chars()
            .filter(|c| *c != '-' && *c != '_')
            .flat_map(char::to_lowercase)
            .collect();
        PROFILES.iter().find(|p| p.name == key)
    }

    /// The names of all known profiles, for help texts and error messages.
    pub fn names() -> Vec<&'static str> {
        PROFILES.iter().map(|p| p.name).collect()
    }

    /// Physical unit per raw LSB for one sensor: g/LSB, (deg/s)/LSB or µT/LSB.
    /// `None` when the part has no such sensor.
    pub fn unit_per_lsb(&self, kind: SensorKind) -> Option<f64> {
        match kind {
            SensorKind::Accel => Some(1.0 / self.accel_lsb_per_g),
            SensorKind::Gyro => Some(1.0 / self.gyro_lsb_per_dps),
            SensorKind::Mag => self.mag_ut_per_lsb,
        }
    }

    /// The initial sensitivity tolerance of one sensor, relative (the datasheet's `±` figure);
    /// `None` where the datasheet gives none or the part has no such sensor.
    pub fn gain_tolerance(&self, kind: SensorKind) -> Option<f64> {
        match kind {
            SensorKind::Accel => self.accel_gain_tolerance,
            SensorKind::Mag => self.mag_gain_tolerance,
            SensorKind::Gyro => None,
        }
    }

    /// The physical unit a profile converts that sensor to: `g`, `deg/s` or `µT`.
    pub fn unit(kind: SensorKind) -> &'static str {
        match kind {
            SensorKind::Accel => "g",
            SensorKind::Gyro => "deg/s",
            SensorKind::Mag => "µT",
        }
    }
}

/// Checks a unit multiplier given by the user (`--scale`, `--gyro-scale`, a manifest's
/// `scale`; `name` says which in the message): positive and within the range a calibration
/// file holds ([`crate::calfile::LIMITS`]`.input_scale`), so that every command, the lab and
/// the calibration files it writes accept the same values.
pub fn check_scale(name: &str, s: f64) -> Result<f64> {
    let (lo, hi) = crate::calfile::LIMITS.input_scale;
    if s.is_finite() && (lo..=hi).contains(&s) {
        return Ok(s);
    }
    Err(Error::Input(format!(
        "{name} {s} must be a positive unit per raw count from {lo:e} to {hi:e} (the range a \
         calibration file holds), e.g. 0.15 for µT from AK8963 counts; an axis that reads \
         backwards is corrected by the calibration's matrix, not by the scale"
    )))
}

/// The multiplier from raw values to physical units for `kind`: an explicit `scale`, else the
/// named profile's unit per LSB, else 1 (values already in physical units).
///
/// Errors when both are given, when the scale fails [`check_scale`], when the profile is
/// unknown, or when it has no such sensor (or `kind` is unknown but a profile was named).
pub fn resolve_scale(
    scale: Option<f64>,
    profile: Option<&str>,
    kind: Option<SensorKind>,
) -> Result<f64> {
    if let Some(s) = scale {
        check_scale("scale", s)?;
        if profile.is_some() {
            return Err(Error::Input("give a scale or a profile, not both".into()));
        }
        return Ok(s);
    }
    let Some(name) = profile else {
        return Ok(1.0);
    };
    let p = Profile::named(name)?;
    let kind = kind.ok_or_else(|| {
        Error::Input(format!(
            "profile {} needs to know the sensor (accel, gyro or mag), or give a scale",
            p.name
        ))
    })?;
    p.unit_per_lsb(kind)
        .ok_or_else(|| Error::Input(format!("profile {} has no {kind}", p.name)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_is_forgiving() {
        assert_eq!(Profile::find("ICM-20948").unwrap().name, "icm20948");
        assert!(Profile::find("nope").is_none());
    }

    #[test]
    fn scale_resolution() {
        assert_eq!(resolve_scale(Some(0.15), None, None).unwrap(), 0.15);
        assert_eq!(resolve_scale(None, None, None).unwrap(), 1.0);
        let g = resolve_scale(None, Some("bno055"), Some(SensorKind::Gyro)).unwrap();
        assert_eq!(g, 1.0 / 16.0);
        assert!(resolve_scale(Some(1.0), Some("bno055"), None).is_err());
        assert!(resolve_scale(None, Some("bno055"), None).is_err());
        assert!(resolve_scale(None, Some("mpu6050"), Some(SensorKind::Mag)).is_err());
        assert!(resolve_scale(Some(0.0), None, None).is_err());
    }

    #[test]
    fn lab_resolutions() {
        let p = Profile::find("mpu9250").unwrap();
        assert_eq!(p.unit_per_lsb(SensorKind::Accel), Some(1.0 / 16384.0));
        assert_eq!(p.unit_per_lsb(SensorKind::Gyro), Some(1.0 / 131.0));
        assert_eq!(p.unit_per_lsb(SensorKind::Mag), Some(0.15));
        assert_eq!(
            Profile::find("mpu6050")
                .unwrap()
                .unit_per_lsb(SensorKind::Mag),
            None
        );
    }
}
