//! Applying a calibration file to a log and writing the calibrated samples as CSV.
//!
//! Each raw sample `r` (three columns, raw units as the file stores them) becomes
//! `v = M · (s · r − b)` ([`imucal_core::Calibration::apply`], with `s` the file's
//! `input_scale`), in the calibration's `output_unit`. The CSV has a header naming each
//! column with its unit: `time_s` (when the log has time stamps), `x_<unit>`, `y_<unit>`,
//! `z_<unit>` and `norm_<unit>` (`|v|`, which should be close to the file's `field`).
//!
//! # Example
//!
//! ```
//! use imucal::apply::write_csv;
//! use imucal::core::Calibration;
//!
//! // Offset 0.5 g on x, 16384 LSB/g: the raw sample (24576, 0, 16384) becomes (1, 0, 1) g.
//! let cal = Calibration::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.5, 0.0, 0.0], 1.0 / 16384.0)?;
//! let mut csv = Vec::new();
//! let (_before, after) = write_csv(&mut csv, &cal, "g", &[[24576.0, 0.0, 16384.0]], None)?;
//! let text = String::from_utf8(csv)?;
//! assert!(text.starts_with("x_g,y_g,z_g,norm_g\n1"));
//! assert!((after.mean - 2f64.sqrt()).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::calfile::CalibrationFile;
use crate::core::Calibration;
use crate::error::{Error, Result};
use crate::io::{AtomicFile, Vec3Log};
use crate::stats::{MeanStd, Running};

/// What [`apply_to_csv`] did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApplySummary {
    /// Samples written.
    pub rows: usize,
    /// Unit of the calibrated columns.
    pub unit: String,
    /// Magnitude a calibrated sample should have (the calibration's `field`), `unit`.
    pub field: f64,
    /// Norm of the input samples times `input_scale`, uncalibrated (mean, `N − 1` std).
    pub norm_before: MeanStd,
    /// Norm of the calibrated samples (mean, `N − 1` std), `unit`.
    pub norm_after: MeanStd,
}

/// A unit as it can appear in a CSV column name: `deg/s` → `deg_per_s`, spaces, control
/// characters, commas and quotes dropped.
pub fn unit_token(unit: &str) -> String {
    unit.replace('/', "_per_")
        .chars()
        .filter(|c| !c.is_whitespace() && !c.is_control() && *c != ',' && *c != '"')
        .collect()
}

/// The CSV header line (without newline) for calibrated output in `unit`.
pub fn csv_header(unit: &str, with_time: bool) -> String {
    let u = unit_token(unit);
    let cols = format!("x_{u},y_{u},z_{u},norm_{u}");
    if with_time {
        format!("time_s,{cols}")
    } else {
        cols
    }
}

/// Applies `cal` to `samples` and writes CSV to `out`: the header of [`csv_header`], then one
/// row per sample. Returns the norm statistics before and after.
pub fn write_csv<W: Write>(
    mut out: W,
    cal: &Calibration<f64>,
    unit: &str,
    samples: &[[f64; 3]],
    time_s: Option<&[f64]>,
) -> std::io::Result<(MeanStd, MeanStd)> {
    writeln!(out, "{}", csv_header(unit, time_s.is_some()))?;
    let (mut before, mut after) = (Running::new(), Running::new());
    for (i, r) in samples.iter().enumerate() {
        let v = cal.apply(*r);
        let n = crate::core::mat3::norm(v);
        before.push(crate::core::mat3::norm(r.map(|x| x * cal.input_scale)));
        after.push(n);
        if let Some(t) = time_s {
            write!(out, "{},", t[i])?;
        }
        writeln!(out, "{},{},{},{}", v[0], v[1], v[2], n)?;
    }
    Ok((before.mean_std(), after.mean_std()))
}

pub use crate::io::same_file;

/// Fails ([`Error::Input`]) when applying `cal` to some sample would not give finite numbers
/// (a raw value far beyond any sensor's range for this calibration), naming the first such
/// sample: the calibrated output never holds NaN or infinity.
pub fn check_finite(cal: &Calibration<f64>, samples: &[[f64; 3]]) -> Result<()> {
    match samples
        .iter()
        .position(|r| !cal.apply(*r).iter().all(|v| v.is_finite()))
    {
        None => Ok(()),
        Some(i) => Err(Error::Input(format!(
            "sample {} ({}, {}, {}) gives a non-finite calibrated value: it is far beyond the \
             range this calibration was made for (check --columns and the file)",
            i + 1,
            samples[i][0],
            samples[i][1],
            samples[i][2]
        ))),
    }
}

/// Fails ([`Error::Input`]) when `out` is one of `protected` (the same file by another path
/// too): what [`apply_to_csv`] checks first, for a caller that wants it before reading.
pub fn refuse_to_overwrite(out: &Path, protected: &[&Path]) -> Result<()> {
    crate::io::check_outputs(&[("-o", out)], protected)
}

/// Applies the calibration file `cal` to the raw samples of `log` (read without scaling, by
/// [`crate::io::read_path_vec3s`]) and writes the CSV to `out` atomically.
///
/// Refuses ([`Error::Input`]) to write over any of `protected` (the input log and the
/// calibration file).
pub fn apply_to_csv(
    cal: &CalibrationFile,
    log: &Vec3Log,
    out: &Path,
    protected: &[&Path],
) -> Result<ApplySummary> {
    refuse_to_overwrite(out, protected)?;
    let samples = &log.samples;
    let calibration = cal.calibration().map_err(|e| Error::CalFile {
        path: out.to_path_buf(),
        message: format!("unusable calibration: {e}"),
    })?;
    check_finite(&calibration, samples)?;
    let mut f = AtomicFile::create(out)?;
    let (norm_before, norm_after) = write_csv(
        &mut f,
        &calibration,
        &cal.output_unit,
        samples,
        log.time_s.as_deref(),
    )
    .map_err(|e| Error::io(out, e))?;
    f.commit()?;
    Ok(ApplySummary {
        rows: samples.len(),
        unit: cal.output_unit.clone(),
        field: cal.field,
        norm_before,
        norm_after,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::SensorKind;

    #[test]
    fn writes_calibrated_rows_with_units() {
        let cal = Calibration::new(
            [[2.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 1.0]],
            [1.0, -1.0, 0.0],
            0.5,
        )
        .unwrap();
        let mut buf = Vec::new();
        let (_, after) = write_csv(
            &mut buf,
            &cal,
            "deg/s",
            &[[4.0, 2.0, 6.0], [2.0, -2.0, 0.0]],
            Some(&[0.0, 0.02]),
        )
        .unwrap();
        let text = String::from_utf8(buf).unwrap();
        // Row 1: s·r − b = [1, 2, 3] → M· = [2, 1, 3], |v| = √14. Row 2: [0, 0, 0].
        let expect = format!(
            "time_s,x_deg_per_s,y_deg_per_s,z_deg_per_s,norm_deg_per_s\n0,2,1,3,{}\n0.02,0,0,0,0\n",
            14f64.sqrt()
        );
        assert_eq!(text, expect);
        assert!((after.mean - 14f64.sqrt() / 2.0).abs() < 1e-15);
    }

    #[test]
    fn refuses_to_overwrite_inputs() {
        let dir = std::env::temp_dir().join(format!("imucal-apply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input = dir.join("in.csv");
        std::fs::write(&input, "1,2,3\n").unwrap();
        let table = crate::io::read_path_vec3s(&input, &Default::default()).unwrap();
        let cal = CalibrationFile::new(
            SensorKind::Accel,
            "truth",
            "simulated",
            &Calibration::identity(),
            "LSB",
            "g",
            1.0,
        );
        let e = apply_to_csv(&cal, &table, &dir.join("./in.csv"), &[&input]).unwrap_err();
        assert!(e.to_string().contains("refusing to overwrite"), "{e}");
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "1,2,3\n");
        let out = dir.join("out.csv");
        let s = apply_to_csv(&cal, &table, &out, &[&input]).unwrap();
        assert_eq!(s.rows, 1);
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            format!("x_g,y_g,z_g,norm_g\n1,2,3,{}\n", 14f64.sqrt())
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
