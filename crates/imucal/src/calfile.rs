//! The calibration file: a versioned JSON document holding one calibration.
//!
//! ```json
//! {
//!   "schema": "imucal-calibration",
//!   "version": 1,
//!   "sensor": "accel",
//!   "input_unit": "LSB",
//!   "input_scale": 6.103515625e-5,
//!   "output_unit": "g",
//!   "model": "full",
//!   "method": "ml",
//!   "matrix": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!   "offset": [0.0, 0.0, 0.0],
//!   "field": 1.0,
//!   "quality": { "samples": 1000, "residual_rms": 0.004 },
//!   "provenance": { "input": "tumble.csv", "command": "imucal fit tumble.csv",
//!                   "imucal_version": "0.1.0", "created": "2026-12-13T12:00:00Z" }
//! }
//! ```
//!
//! The calibrated vector is `matrix · (input_scale · raw − offset)` (see
//! [`imucal_core::Calibration`]); `offset` is in input units times `input_scale`
//! (`input_unit` names the raw unit), the result is in `output_unit`, and `field` is the
//! magnitude a calibrated sample should have (1 for g, the local field in µT, or 1 when
//! normalised). Files of another `schema` or a newer `version` are refused with a clear error.
//! `created` is the time of writing, or the time [`SOURCE_DATE_EPOCH`] gives when it is set
//! (reproducible outputs).
//!
//! # Example
//!
//! ```
//! use imucal::calfile::CalibrationFile;
//! use imucal::core::{Calibration, SensorKind};
//!
//! let cal = Calibration::new([[1.02, 0.0, 0.0], [0.0, 0.98, 0.0], [0.0, 0.0, 1.0]], [0.05, -0.01, 0.02], 1.0 / 16384.0)?;
//! let file = CalibrationFile::new(SensorKind::Accel, "diag", "ml", &cal, "LSB", "g", 1.0);
//! let json = file.to_json();
//! let back = CalibrationFile::from_json(std::path::Path::new("accel.json"), &json)?;
//! assert_eq!(back.calibration()?, cal);
//! assert_eq!(back.output_unit, "g");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::stats::MeanStd;

/// The `schema` string of every imucal calibration file.
pub const SCHEMA: &str = "imucal-calibration";
/// The newest schema version this build reads and the one it writes.
pub const VERSION: u32 = 1;

/// The ranges [`CalibrationFile::validate`] accepts: wide enough for any sensor's units
/// (raw counts, g, m/s², µT, gauss, deg/s, rad/s), narrow enough that applying a calibration to
/// any raw value up to 2⁶³ stays far from overflow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Smallest and largest `input_scale`.
    pub input_scale: (f64, f64),
    /// Smallest and largest `field`.
    pub field: (f64, f64),
    /// Largest magnitude of a matrix entry.
    pub matrix: f64,
    /// Largest magnitude of an offset component.
    pub offset: f64,
    /// Largest condition number of the matrix (ratio of its largest to smallest singular value).
    pub condition: f64,
}

/// The limits of every calibration file read.
pub const LIMITS: Limits = Limits {
    input_scale: (1e-12, 1e6),
    field: (1e-12, 1e12),
    matrix: 1e6,
    offset: 1e12,
    condition: 1e6,
};

/// A JSON document walked only to refuse an object that names a key twice: `serde_json`
/// keeps the last value silently, so a file edited by hand with two `"offset"` entries would
/// load as whichever came last.
struct UniqueKeys;

impl<'de> Deserialize<'de> for UniqueKeys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(UniqueKeysVisitor)
    }
}

struct UniqueKeysVisitor;

impl<'de> serde::de::Visitor<'de> for UniqueKeysVisitor {
    type Value = UniqueKeys;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> std::result::Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_i64<E>(self, _: i64) -> std::result::Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_u64<E>(self, _: u64) -> std::result::Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_f64<E>(self, _: f64) -> std::result::Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_str<E>(self, _: &str) -> std::result::Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_unit<E>(self) -> std::result::Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(
        self,
        mut seq: A,
    ) -> std::result::Result<UniqueKeys, A::Error> {
        while seq.next_element::<UniqueKeys>()?.is_some() {}
        Ok(UniqueKeys)
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(
        self,
        mut map: A,
    ) -> std::result::Result<UniqueKeys, A::Error> {
        let mut seen = std::collections::BTreeSet::new();
        while let Some(key) = map.next_key::<String>()? {
            map.next_value::<UniqueKeys>()?;
            if !seen.insert(key.clone()) {
                return Err(serde::de::Error::custom(format!(
                    "the key {key:?} appears twice in one object; which value is meant is not \
                     clear: keep one and remove the other"
                )));
            }
        }
        Ok(UniqueKeys)
    }
}

/// Checks a field magnitude the user gave (`--field`, a manifest's `field`; `name` says which
/// in the message): finite, positive and within [`LIMITS`]`.field`, the range a calibration
/// file holds, so that no command computes a calibration it could not write.
pub fn check_field(name: &str, f: f64) -> Result<f64> {
    let (lo, hi) = LIMITS.field;
    if f.is_finite() && (lo..=hi).contains(&f) {
        return Ok(f);
    }
    Err(Error::Input(format!(
        "{name} {f} must be a positive magnitude from {lo:e} to {hi:e} in the output unit (1 \
         for g, the local field in µT, e.g. 48)"
    )))
}

/// Fit quality figures stored with a calibration; every field is optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// Samples used by the fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Samples rejected as outliers or by a prefilter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rejected: Option<usize>,
    /// RMS of the fit residual `|v| − field`, in output units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_rms: Option<f64>,
    /// Norm of the input (scaled, uncalibrated) samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub norm_before: Option<MeanStd>,
    /// Norm of the calibrated samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub norm_after: Option<MeanStd>,
    /// Standard errors of the offset, same units as `offset`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_std: Option<[f64; 3]>,
    /// How much of the sphere of directions the fitted samples covered (ellipsoid fits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<CoverageFigure>,
    /// Other figures, by name (kept when a file is read and written again).
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

/// Sphere coverage of a fit's samples: of `regions` equal-area regions of the sphere of
/// directions, `empty` held no sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CoverageFigure {
    /// Regions counted.
    pub regions: usize,
    /// Regions without a sample.
    pub empty: usize,
}

/// Where a calibration came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The input log(s), as given on the command line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<String>,
    /// The command line that produced the file.
    #[serde(default)]
    pub command: String,
    /// The imucal version that wrote it.
    #[serde(default)]
    pub imucal_version: String,
    /// UTC creation time, RFC 3339.
    #[serde(default)]
    pub created: String,
}

/// A calibration file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationFile {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Schema version, at most [`VERSION`].
    pub version: u32,
    /// `accel`, `gyro` or `mag`.
    pub sensor: String,
    /// Unit of the raw input, e.g. `LSB`.
    pub input_unit: String,
    /// Multiplier applied to raw input before the offset (unit per raw LSB).
    pub input_scale: f64,
    /// Unit of calibrated output, e.g. `g`, `µT`, `deg/s` (`uT` in a file is read as `µT`).
    pub output_unit: String,
    /// Model name: `sphere`, `diag`, `full`, `six-position`, `minmax`, `bias`, `truth`...
    pub model: String,
    /// Method name: `linear`, `course`, `ml`, `naive`, `simulated`...
    pub method: String,
    /// The 3×3 matrix `M`, row-major.
    pub matrix: [[f64; 3]; 3],
    /// The offset `b`, in input-scaled units.
    pub offset: [f64; 3],
    /// Magnitude a calibrated sample should have, in output units.
    pub field: f64,
    /// Fit quality.
    #[serde(default)]
    pub quality: Quality,
    /// Where it came from.
    #[serde(default)]
    pub provenance: Provenance,
}

impl CalibrationFile {
    /// A new file for `sensor` with the given model, method and parameters, stamped with this
    /// imucal version and the current time.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sensor: SensorKind,
        model: &str,
        method: &str,
        cal: &Calibration<f64>,
        input_unit: &str,
        output_unit: &str,
        field: f64,
    ) -> CalibrationFile {
        CalibrationFile {
            schema: SCHEMA.into(),
            version: VERSION,
            sensor: sensor.name().into(),
            input_unit: input_unit.into(),
            input_scale: cal.input_scale,
            output_unit: output_unit.into(),
            model: model.into(),
            method: method.into(),
            matrix: cal.matrix,
            offset: cal.offset,
            field,
            quality: Quality::default(),
            provenance: Provenance {
                input: None,
                command: String::new(),
                imucal_version: env!("CARGO_PKG_VERSION").into(),
                created: utc_now_rfc3339(),
            },
        }
    }

    /// The sensor kind, parsed from `sensor`.
    pub fn sensor_kind(&self) -> Option<SensorKind> {
        SensorKind::from_name(&self.sensor)
    }

    /// The calibration itself, checked finite and invertible.
    pub fn calibration(&self) -> std::result::Result<Calibration<f64>, crate::core::CoreError> {
        Calibration::new(self.matrix, self.offset, self.input_scale)
    }

    /// Parses and validates a calibration file's text; `path` is used in messages.
    pub fn from_json(path: &Path, text: &str) -> Result<CalibrationFile> {
        let err = |message: String| Error::CalFile {
            path: path.to_path_buf(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(format!("not valid JSON: {e}")))?;
        serde_json::from_str::<UniqueKeys>(text).map_err(|e| err(e.to_string()))?;
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            Some(other) => {
                return Err(err(format!(
                    "schema is {other:?}, expected {SCHEMA:?}: not an imucal calibration file"
                )))
            }
            None => return Err(err(format!("no \"schema\" field: not an imucal calibration file (expected \"schema\": {SCHEMA:?})"))),
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v >= 1 && v <= VERSION as u64 => {}
            Some(v) => {
                return Err(err(format!(
                    "schema version {v} is not supported by imucal {} (it reads versions 1 to {VERSION}); upgrade imucal",
                    env!("CARGO_PKG_VERSION")
                )))
            }
            None => return Err(err("no numeric \"version\" field".into())),
        }
        let mut file: CalibrationFile =
            serde_json::from_value(value).map_err(|e| err(format!("invalid field: {e}")))?;
        // Earlier versions wrote `uT`: read every spelling of a unit as the one written now.
        file.input_unit = crate::units::canonical(&file.input_unit);
        file.output_unit = crate::units::canonical(&file.output_unit);
        file.check().map_err(err)?;
        Ok(file)
    }

    /// Every rule a file must meet to be read back: a known sensor, the numbers of
    /// [`CalibrationFile::validate`], and a calibration that [`Calibration::new`] accepts.
    /// [`CalibrationFile::from_json`] applies it on load and [`CalibrationFile::checked_json`]
    /// before anything is written, so imucal never writes a file it would refuse to load.
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.sensor_kind().is_none() {
            return Err(format!(
                "sensor {:?} is not one of accel, gyro, mag",
                self.sensor
            ));
        }
        self.validate()?;
        self.calibration()
            .map_err(|e| format!("unusable calibration: {e}"))?;
        Ok(())
    }

    /// Checks that the numbers describe a calibration a sensor can have (see [`LIMITS`]),
    /// naming the field that does not: finite values within the limits, a matrix that does not
    /// mirror the axes (determinant > 0), is not nearly singular (condition number at most
    /// [`Limits::condition`]) and, when symmetric (what every ellipsoid fit produces), is
    /// positive definite.
    pub fn validate(&self) -> std::result::Result<(), String> {
        let l = &LIMITS;
        let within = |name: &str, v: f64, lo: f64, hi: f64, what: &str| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(format!("{name} is {v}: {what} (from {lo:e} to {hi:e})"))
            }
        };
        within(
            "input_scale",
            self.input_scale,
            l.input_scale.0,
            l.input_scale.1,
            "it must be a positive unit per raw count, e.g. 6.103515625e-5 for 16384 LSB/g",
        )?;
        within(
            "field",
            self.field,
            l.field.0,
            l.field.1,
            "it must be the positive magnitude of a calibrated sample, e.g. 1 (g) or 48 (µT)",
        )?;
        for (i, row) in self.matrix.iter().enumerate() {
            for (j, &m) in row.iter().enumerate() {
                within(
                    &format!("matrix[{i}][{j}]"),
                    m,
                    -l.matrix,
                    l.matrix,
                    "matrix entries are gains and must be finite and of sensible size",
                )?;
            }
        }
        for (i, &b) in self.offset.iter().enumerate() {
            within(
                &format!("offset[{i}]"),
                b,
                -l.offset,
                l.offset,
                "offsets must be finite and of sensible size",
            )?;
        }
        let m = nalgebra::Matrix3::from_fn(|i, j| self.matrix[i][j]);
        let det = m.determinant();
        if det.is_nan() || det <= 0.0 {
            return Err(format!(
                "matrix has determinant {det:e}: {}; a calibration matrix maps the sensor's axes onto themselves and has a positive determinant",
                if det == 0.0 {
                    "it is singular"
                } else {
                    "it mirrors the axes (a reflection)"
                }
            ));
        }
        let sv = m.singular_values();
        let cond = sv.max() / sv.min();
        if cond.is_nan() || cond > l.condition {
            return Err(format!(
                "matrix is nearly singular (condition number {cond:.3e}, at most {:e}): it would amplify noise along one axis by that factor",
                l.condition
            ));
        }
        let asym = (m - m.transpose()).abs().max();
        if asym <= 1e-9 * m.abs().max() {
            let eig = nalgebra::SymmetricEigen::new(m).eigenvalues;
            if eig.iter().any(|&e| e <= 0.0) {
                return Err(format!(
                    "matrix is symmetric but not positive definite (eigenvalues {:.6e}, {:.6e}, {:.6e}): it turns some directions around, which no ellipsoid fit gives",
                    eig[0], eig[1], eig[2]
                ));
            }
        }
        Ok(())
    }

    /// Reads and validates a calibration file.
    pub fn read(path: &Path) -> Result<CalibrationFile> {
        let text = crate::io::read_small_file(path, "calibration file")?;
        CalibrationFile::from_json(path, &text)
    }

    /// The file as pretty-printed JSON (with a trailing newline).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("calibration serialises");
        s.push('\n');
        s
    }

    /// The file's JSON (as [`CalibrationFile::to_json`]) once [`CalibrationFile::check`] has
    /// passed; otherwise [`Error::Degenerate`] saying why imucal would refuse to load it, so a
    /// command writes nothing rather than a calibration that cannot be used.
    pub fn checked_json(&self) -> Result<String> {
        self.check().map_err(|why| {
            Error::Degenerate(format!(
                "the {} calibration cannot be written: {why}; it would be refused when loaded, \
                 so nothing was written (check the scale, the columns and the data)",
                self.sensor
            ))
        })?;
        Ok(self.to_json())
    }

    /// Writes the file atomically, after [`CalibrationFile::checked_json`]'s check.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.checked_json()?.as_bytes())
    }
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ`.
///
/// With [`SOURCE_DATE_EPOCH`] set to a valid value, that time instead (so that two runs on the
/// same input write the same bytes).
pub fn utc_now_rfc3339() -> String {
    let secs = source_date_epoch().ok().flatten().unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs())
    });
    rfc3339_from_unix(secs)
}

/// The environment variable that fixes the time written into files (the calibration file's
/// `created`), as the reproducible-builds convention defines it: whole seconds since
/// 1970-01-01T00:00:00Z.
pub const SOURCE_DATE_EPOCH: &str = "SOURCE_DATE_EPOCH";

/// The time [`SOURCE_DATE_EPOCH`] gives, in seconds since the Unix epoch: `None` when it is
/// unset or empty, an error naming the value when it is not a whole number of seconds (the
/// CLI checks it before any work, so that a typo is not silently replaced by the clock).
pub fn source_date_epoch() -> Result<Option<u64>> {
    match std::env::var_os(SOURCE_DATE_EPOCH) {
        None => Ok(None),
        Some(v) if v.is_empty() => Ok(None),
        Some(v) => v
            .to_str()
            .and_then(|s| s.parse::<u64>().ok())
            .filter(|&s| s <= MAX_EPOCH)
            .map(Some)
            .ok_or_else(|| {
                Error::Input(format!(
                    "{SOURCE_DATE_EPOCH}={}: expected whole seconds since 1970-01-01 UTC \
                     (for example 1781222400), or unset it",
                    v.to_string_lossy()
                ))
            }),
    }
}

/// The last second of year 9999, the largest time the four-digit year of RFC 3339 holds.
const MAX_EPOCH: u64 = 253_402_300_799;

/// Formats seconds since the Unix epoch as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian, UTC).
pub fn rfc3339_from_unix(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil-from-days (Howard Hinnant's algorithm), days since 1970-01-01.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(rfc3339_from_unix(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 12:34:56 UTC
        assert_eq!(rfc3339_from_unix(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(rfc3339_from_unix(4_102_444_799), "2099-12-31T23:59:59Z");
    }

    /// Found by the `calfile` fuzz target: a value with more digits than an f64 holds must be
    /// read as the correctly rounded double (serde_json's `float_roundtrip`), so that the file
    /// written back reads as the same numbers.
    #[test]
    fn long_decimals_read_exactly() {
        let text = r#"{"schema": "imucal-calibration", "version": 1, "sensor": "accel",
            "input_unit": "LSB", "input_scale": 6.103515625e-5, "output_unit": "g",
            "model": "fuln", "method": "ml",
            "matrix": [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.1, 1.0]],
            "offset": [0.0, 0.0, 0.0],
            "field": 1.0666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666666}"#;
        let p = Path::new("fuzz.json");
        let f = CalibrationFile::from_json(p, text).unwrap();
        assert_eq!(f.field, "1.0666666666666667".parse::<f64>().unwrap());
        let back = CalibrationFile::from_json(p, &f.to_json()).unwrap();
        assert_eq!(back.to_json(), f.to_json());
    }

    #[test]
    fn round_trip_and_version_check() {
        let cal = Calibration::new(
            [[1.0, 0.01, 0.0], [0.01, 0.99, 0.0], [0.0, 0.0, 1.02]],
            [0.1, 0.2, -0.3],
            1.0 / 16384.0,
        )
        .unwrap();
        let mut f = CalibrationFile::new(SensorKind::Accel, "full", "ml", &cal, "LSB", "g", 1.0);
        f.quality.samples = Some(12);
        f.quality.extra.insert("note".into(), "kept".into());
        let p = Path::new("x.json");
        let back = CalibrationFile::from_json(p, &f.to_json()).unwrap();
        assert_eq!(back, f);

        let newer = f.to_json().replace("\"version\": 1", "\"version\": 99");
        let e = CalibrationFile::from_json(p, &newer)
            .unwrap_err()
            .to_string();
        assert!(e.contains("version 99 is not supported"), "{e}");
        let foreign = f.to_json().replace(SCHEMA, "something-else");
        assert!(CalibrationFile::from_json(p, &foreign).is_err());
        let singular = f.to_json().replace("1.02", "0.0").replace("0.99", "0.0");
        let e = CalibrationFile::from_json(p, &singular)
            .unwrap_err()
            .to_string();
        assert!(e.contains("singular"), "{e}");
    }

    /// What would be refused on load is never written: a zero field (what `multipos` once
    /// wrote for its gyroscope), a mirrored matrix; the target is left as it was.
    #[test]
    fn a_file_that_would_be_refused_is_not_written() {
        let dir = std::env::temp_dir().join(format!("imucal-calfile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cal.json");
        std::fs::write(&path, "old").unwrap();
        let cal = Calibration::new(
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [0.0; 3],
            1.0,
        )
        .unwrap();
        let good =
            CalibrationFile::new(SensorKind::Gyro, "bias", "naive", &cal, "LSB", "deg/s", 1.0);
        let mut zero_field = good.clone();
        zero_field.field = 0.0;
        let mut mirrored = good.clone();
        mirrored.matrix[2][2] = -1.0;
        for (bad, words) in [(zero_field, "field is 0"), (mirrored, "determinant")] {
            let e = bad.write(&path).unwrap_err();
            assert_eq!(e.exit_code(), 3, "{e}");
            assert!(e.to_string().contains(words), "{e}");
            assert!(e.to_string().contains("nothing was written"), "{e}");
            assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        }
        good.write(&path).unwrap();
        CalibrationFile::read(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A magnetometer file as imucal 0.1 wrote it (`"output_unit": "uT"`) still loads, and
    /// reads as the unit written now; the file written back reads the same.
    #[test]
    fn files_with_the_old_microtesla_spelling_load() {
        let old = r#"{"schema": "imucal-calibration", "version": 1, "sensor": "mag",
            "input_unit": "LSB", "input_scale": 0.15, "output_unit": "uT",
            "model": "full", "method": "ml",
            "matrix": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            "offset": [12.5, -3.0, 40.0], "field": 47.6}"#;
        let p = Path::new("old.json");
        let f = CalibrationFile::from_json(p, old).unwrap();
        assert_eq!(f.output_unit, "\u{b5}T");
        assert_eq!(f.offset, [12.5, -3.0, 40.0]);
        let back = CalibrationFile::from_json(p, &f.to_json()).unwrap();
        assert_eq!(back, f);
        assert!(f.to_json().contains("\"output_unit\": \"\u{b5}T\""));
    }
}
