//! The calibration files the lab writes from its naive and least-squares fits (`naive_file`
//! for six-position and min/max, `ls_file` for the ellipsoid), stamped `imucal lab`. Used by
//! `six_position.rs` and `tumble.rs` beside it; uses no other step module.

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::fit::ellipsoid::EllipsoidFit;
use crate::fit::naive::NaiveFit;
use crate::profile::Profile;
use crate::{Error, Result};

/// The naive calibration file of `fit` (input units) for raw counts (`scale` input units
/// per count), calibrated to `field`.
pub(super) fn naive_file(
    kind: SensorKind,
    fit: &NaiveFit,
    field: f64,
    scale: f64,
    method: &str,
) -> Result<CalibrationFile> {
    // The fit is in input units; the file maps raw counts: v = diag(field/s)(scale*raw - o).
    let cal = fit
        .calibration(field, scale)
        .map_err(|e| Error::Degenerate(format!("the naive calibration is unusable: {e}")))?;
    let mut f = CalibrationFile::new(
        kind,
        "diag",
        method,
        &cal,
        "LSB",
        Profile::unit(kind),
        field,
    );
    f.provenance.command = "imucal lab".into();
    Ok(f)
}

/// The least-squares calibration file of `fit` for raw counts (`scale` input units per
/// count).
pub(super) fn ls_file(kind: SensorKind, fit: &EllipsoidFit, scale: f64) -> Result<CalibrationFile> {
    let mut f = fit.calibration_file(kind, scale, Profile::unit(kind))?;
    f.provenance.command = "imucal lab".into();
    Ok(f)
}
