//! How to read one input of the lab manifest: [`InputOptions`] (the keys every step and
//! `[defaults]` accept), their inheritance from `[defaults]` and the reader options they make.
//! At the bottom of `lab/manifest/`: `schema.rs` (the steps) and `check.rs` (the checks) use it.

use serde::Deserialize;

use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::io::{ColumnSel, ReadOptions};

/// The input-option keys every step accepts (the fields of [`InputOptions`]).
pub(super) const INPUT_KEYS: &[&str] = &[
    "columns",
    "array",
    "scale",
    "profile",
    "rate",
    "time_column",
    "time_scale",
    "keep_zeros",
    "record",
];

/// How to read one input: every field optional, inherited from `[defaults]`.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InputOptions {
    /// Columns by 1-based index or name, comma-separated.
    pub columns: Option<String>,
    /// MATLAB array name(s), comma-separated.
    pub array: Option<String>,
    /// Raw-to-physical multiplier.
    pub scale: Option<f64>,
    /// Sensor profile name.
    pub profile: Option<String>,
    /// Sample rate, Hz.
    pub rate: Option<f64>,
    /// Time-stamp column.
    pub time_column: Option<String>,
    /// Seconds per unit of the time column.
    pub time_scale: Option<f64>,
    /// Keep leading all-zero rows.
    pub keep_zeros: Option<bool>,
    /// The record kind to read (`Gyro`, `$VNYMR`), in a log that prints one line per sensor
    /// or message: `--record LABEL` of the commands.
    pub record: Option<String>,
}

impl InputOptions {
    /// These options with every unset field taken from `defaults`. The unit (`scale` or
    /// `profile`) is inherited as a pair: an input that sets either keeps only its own.
    pub fn or(&self, defaults: &InputOptions) -> InputOptions {
        let (scale, profile) = if self.scale.is_some() || self.profile.is_some() {
            (self.scale, self.profile.clone())
        } else {
            (defaults.scale, defaults.profile.clone())
        };
        InputOptions {
            columns: self.columns.clone().or_else(|| defaults.columns.clone()),
            array: self.array.clone().or_else(|| defaults.array.clone()),
            scale,
            profile,
            rate: self.rate.or(defaults.rate),
            time_column: self
                .time_column
                .clone()
                .or_else(|| defaults.time_column.clone()),
            time_scale: self.time_scale.or(defaults.time_scale),
            keep_zeros: self.keep_zeros.or(defaults.keep_zeros),
            record: self.record.clone().or_else(|| defaults.record.clone()),
        }
    }

    /// Reader options for a sensor of `kind` (which picks the profile's unit).
    pub fn read_options(&self, kind: Option<SensorKind>) -> Result<ReadOptions> {
        let sel = |s: &str| ColumnSel::parse_list(s).map_err(Error::Input);
        if let Some(r) = self.rate {
            crate::io::check_rate("rate", r)?;
        }
        if let Some(t) = self.time_scale {
            crate::io::check_time_scale("time_scale", t)?;
        }
        Ok(ReadOptions {
            columns: self.columns.as_deref().map(sel).transpose()?,
            arrays: self
                .array
                .as_ref()
                .map(|a| a.split(',').map(|s| s.trim().to_string()).collect()),
            scale: crate::profile::resolve_scale(self.scale, self.profile.as_deref(), kind)?,
            time_column: self
                .time_column
                .as_deref()
                .map(|s| ColumnSel::parse(s).map_err(Error::Input))
                .transpose()?,
            time_scale: self.time_scale.unwrap_or(1.0),
            rate_hz: self.rate,
            keep_zeros: self.keep_zeros.unwrap_or(false),
            strict: false,
            record: self.record.clone(),
            sensor: None,
        })
    }
}
