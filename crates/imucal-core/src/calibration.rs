//! The calibration model and its application.
//!
//! A calibration maps a raw sample `r` (three counts, LSB) to a calibrated vector
//!
//! ```text
//! v = M · (s · r − b)
//! ```
//!
//! where `s` is the input scale (unit per LSB, e.g. `1/16384` g/LSB, or `1` to stay in counts),
//! `b` the offset (null shift, hard iron, gyro bias) in input-scaled units, and `M` a 3×3 matrix
//! (per-axis gain, cross-coupling / misalignment, soft iron). A naive calibration is the
//! special case of a diagonal `M`; a gyro bias-only calibration has `M = I`.
//!
//! # Example
//!
//! ```
//! use imucal_core::{Calibration, CoreError};
//!
//! // A gyro bias-only calibration: M = I, s = 1/131 deg/s per LSB, b = (0.8, -1.2, 0.45) deg/s.
//! let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let gyro = Calibration::new(i, [0.8, -1.2, 0.45], 1.0 / 131.0)?;
//! let w = gyro.apply([104.8, -157.2, 58.95]); // the bias alone, in counts
//! assert!(w.iter().all(|v: &f64| v.abs() < 1e-12));
//! // A singular matrix is refused.
//! assert_eq!(Calibration::new([[0.0; 3]; 3], [0.0; 3], 1.0), Err(CoreError::Singular));
//! # Ok::<(), CoreError>(())
//! ```

use core::fmt;
use core::ops::{Add, Mul, Sub};

/// The scalar types a [`Calibration`] can be applied in: `f32` (microcontroller FPUs) or `f64`.
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    /// Converts from `f64` (rounding to nearest for `f32`).
    fn from_f64(x: f64) -> Self;
    /// Converts to `f64` (exact).
    fn to_f64(self) -> f64;
}

impl Real for f64 {
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    #[inline]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// Which sensor a calibration is for, with its customary calibrated unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SensorKind {
    /// Accelerometer; calibrated unit g (standard gravity) unless the file says otherwise.
    Accel,
    /// Gyroscope; calibrated unit deg/s unless the file says otherwise.
    Gyro,
    /// Magnetometer; calibrated unit µT, or normalised to the local field when `field = 1`.
    Mag,
}

impl SensorKind {
    /// The lower-case name used in files and on the command line: `accel`, `gyro`, `mag`.
    pub const fn name(self) -> &'static str {
        match self {
            SensorKind::Accel => "accel",
            SensorKind::Gyro => "gyro",
            SensorKind::Mag => "mag",
        }
    }

    /// Parses the names accepted by [`SensorKind::name`] (and `accelerometer`, `gyroscope`,
    /// `magnetometer`).
    pub fn from_name(name: &str) -> Option<SensorKind> {
        match name {
            "accel" | "accelerometer" | "acc" => Some(SensorKind::Accel),
            "gyro" | "gyroscope" => Some(SensorKind::Gyro),
            "mag" | "magnetometer" => Some(SensorKind::Mag),
            _ => None,
        }
    }
}

impl fmt::Display for SensorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a calibration could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoreError {
    /// A matrix, offset or scale entry is NaN or infinite.
    NotFinite,
    /// The matrix is singular, so the calibration cannot be inverted.
    Singular,
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::NotFinite => f.write_str("calibration has a NaN or infinite entry"),
            CoreError::Singular => f.write_str("calibration matrix is singular"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for CoreError {}

/// An affine calibration `v = M · (s · r − b)`; see the module docs for the meaning of each part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration<T: Real = f64> {
    /// `M`, row-major, dimensionless or output-unit per input unit.
    pub matrix: [[T; 3]; 3],
    /// `b`, in input-scaled units (the unit of `s · r`).
    pub offset: [T; 3],
    /// `s`, input unit per raw LSB (1 when the input is already in physical units).
    pub input_scale: T,
}

impl<T: Real> Calibration<T> {
    /// The calibration that changes nothing: `M = I`, `b = 0`, `s = 1`.
    pub fn identity() -> Self {
        let o = T::from_f64(0.0);
        let l = T::from_f64(1.0);
        Calibration {
            matrix: [[l, o, o], [o, l, o], [o, o, l]],
            offset: [o; 3],
            input_scale: l,
        }
    }

    /// Builds a calibration after checking every entry is finite and `M` is invertible.
    pub fn new(matrix: [[T; 3]; 3], offset: [T; 3], input_scale: T) -> Result<Self, CoreError> {
        let cal = Calibration {
            matrix,
            offset,
            input_scale,
        };
        let wide = cal.to_f64();
        let finite = wide.matrix.iter().flatten().all(|x| x.is_finite())
            && wide.offset.iter().all(|x| x.is_finite())
            && wide.input_scale.is_finite();
        if !finite {
            return Err(CoreError::NotFinite);
        }
        if crate::mat3::inverse(&wide.matrix).is_none() || wide.input_scale == 0.0 {
            return Err(CoreError::Singular);
        }
        Ok(cal)
    }

    /// Applies the calibration to one raw sample: `M · (s · r − b)`.
    #[inline]
    pub fn apply(&self, raw: [T; 3]) -> [T; 3] {
        let s = self.input_scale;
        let d = [
            raw[0] * s - self.offset[0],
            raw[1] * s - self.offset[1],
            raw[2] * s - self.offset[2],
        ];
        let m = &self.matrix;
        [
            m[0][0] * d[0] + m[0][1] * d[1] + m[0][2] * d[2],
            m[1][0] * d[0] + m[1][1] * d[1] + m[1][2] * d[2],
            m[2][0] * d[0] + m[2][1] * d[1] + m[2][2] * d[2],
        ]
    }

    /// Applies the calibration in place to every sample of a buffer (no allocation).
    pub fn apply_all(&self, samples: &mut [[T; 3]]) {
        for v in samples.iter_mut() {
            *v = self.apply(*v);
        }
    }

    /// The same calibration in `f64`.
    pub fn to_f64(&self) -> Calibration<f64> {
        Calibration {
            matrix: self.matrix.map(|row| row.map(T::to_f64)),
            offset: self.offset.map(T::to_f64),
            input_scale: self.input_scale.to_f64(),
        }
    }
}

impl Calibration<f64> {
    /// The same calibration in `f32`, for microcontrollers with a single-precision FPU.
    pub fn to_f32(&self) -> Calibration<f32> {
        Calibration {
            matrix: self.matrix.map(|row| row.map(|x| x as f32)),
            offset: self.offset.map(|x| x as f32),
            input_scale: self.input_scale as f32,
        }
    }

    /// Maps a calibrated vector back to the raw sample that produces it:
    /// `r = (M⁻¹ v + b) / s`. Used by simulators to distort a true vector into raw counts.
    pub fn invert(&self, calibrated: [f64; 3]) -> Result<[f64; 3], CoreError> {
        let inv = crate::mat3::inverse(&self.matrix).ok_or(CoreError::Singular)?;
        if self.input_scale == 0.0 {
            return Err(CoreError::Singular);
        }
        let d = crate::mat3::mul_vec(&inv, calibrated);
        let s = self.input_scale;
        Ok([
            (d[0] + self.offset[0]) / s,
            (d[1] + self.offset[1]) / s,
            (d[2] + self.offset[2]) / s,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Calibration<f64> {
        Calibration::new(
            [[1.1, 0.02, -0.01], [0.02, 0.95, 0.03], [-0.01, 0.03, 1.05]],
            [0.1, -0.2, 0.05],
            1.0 / 16384.0,
        )
        .unwrap()
    }

    #[test]
    fn apply_matches_hand_computation() {
        let cal = example();
        let raw = [16384.0, 0.0, 0.0];
        // s·r − b = [1 − 0.1, 0 + 0.2, 0 − 0.05] = [0.9, 0.2, −0.05]
        let v = cal.apply(raw);
        let expect = [
            1.1 * 0.9 + 0.02 * 0.2 + (-0.01) * (-0.05),
            0.02 * 0.9 + 0.95 * 0.2 + 0.03 * (-0.05),
            -0.01 * 0.9 + 0.03 * 0.2 + 1.05 * (-0.05),
        ];
        for i in 0..3 {
            assert!((v[i] - expect[i]).abs() < 1e-15, "axis {i}");
        }
    }

    #[test]
    fn invert_round_trips() {
        let cal = example();
        let v = [0.3, -0.8, 0.52];
        let raw = cal.invert(v).unwrap();
        let back = cal.apply(raw);
        for i in 0..3 {
            assert!((back[i] - v[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn f32_agrees_with_f64() {
        let cal = example();
        let c32 = cal.to_f32();
        let raw = [1234.0, -16000.0, 8000.0];
        let a = cal.apply(raw);
        let b = c32.apply(raw.map(|x| x as f32));
        for i in 0..3 {
            assert!((a[i] - b[i] as f64).abs() < 1e-5);
        }
    }

    #[test]
    fn rejects_singular_and_nan() {
        let z = [[0.0; 3]; 3];
        assert_eq!(
            Calibration::new(z, [0.0; 3], 1.0).unwrap_err(),
            CoreError::Singular
        );
        let mut m = Calibration::<f64>::identity().matrix;
        m[1][1] = f64::NAN;
        assert_eq!(
            Calibration::new(m, [0.0; 3], 1.0).unwrap_err(),
            CoreError::NotFinite
        );
    }

    #[test]
    fn sensor_names_round_trip() {
        for k in [SensorKind::Accel, SensorKind::Gyro, SensorKind::Mag] {
            assert_eq!(SensorKind::from_name(k.name()), Some(k));
        }
    }
}
