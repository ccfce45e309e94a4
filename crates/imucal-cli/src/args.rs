//! Argument groups shared by several commands.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use imucal::core::SensorKind;
use imucal::io::{ColumnSel, ReadOptions};

/// How to read an input log: which columns, what units, what time base.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// Columns to use, by 1-based index or header name: `2,3,4` or `mx,my,mz`.
    #[arg(long, value_name = "LIST")]
    pub columns: Option<String>,

    /// MATLAB array(s) to read from a .m file, comma-separated: `Xmeas,Ymeas`.
    #[arg(long, value_name = "NAME")]
    pub array: Option<String>,

    /// Multiply raw values by this to get physical units (e.g. 0.15 for µT from AK8963 counts).
    #[arg(long, value_name = "FACTOR")]
    pub scale: Option<f64>,

    /// Sensor profile giving the unit per LSB (see `imucal profiles`): icm20948, mpu9250, ...
    #[arg(long, value_name = "NAME")]
    pub profile: Option<String>,

    /// Column holding time stamps (index or name).
    #[arg(long, value_name = "COL")]
    pub time_column: Option<String>,

    /// Seconds per unit of the time column (0.001 for milliseconds).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub time_scale: f64,

    /// Sample rate in Hz when the log has no time column.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,

    /// Keep leading all-zero rows (sensors print them before they are ready).
    #[arg(long)]
    pub keep_zeros: bool,

    /// Fail on any line that is not data, instead of skipping it.
    #[arg(long)]
    pub strict: bool,

    /// Read only the lines of this record kind, from a log that prints one line per sensor or
    /// message (`Gyro: x= ...`, `Mag: x= ...`; `$VNYMR,...`): the label starting its lines.
    #[arg(long, value_name = "LABEL")]
    pub record: Option<String>,
}

impl InputArgs {
    /// The unit multiplier: `--scale`, else the profile's unit per LSB for `kind`, else 1.
    pub fn unit_scale(&self, kind: Option<SensorKind>) -> Result<f64> {
        Ok(imucal::profile::resolve_scale(
            self.scale,
            self.profile.as_deref(),
            kind,
        )?)
    }

    /// Reader options for these arguments; `kind` picks the profile's unit.
    pub fn read_options(&self, kind: Option<SensorKind>) -> Result<ReadOptions> {
        let parse = |s: &str| ColumnSel::parse_list(s).map_err(imucal::Error::Input);
        if let Some(r) = self.rate {
            imucal::io::check_rate("--rate", r)?;
        }
        imucal::io::check_time_scale("--time-scale", self.time_scale)?;
        Ok(ReadOptions {
            columns: self.columns.as_deref().map(parse).transpose()?,
            arrays: self
                .array
                .as_ref()
                .map(|a| a.split(',').map(|s| s.trim().to_string()).collect()),
            scale: self.unit_scale(kind)?,
            time_column: self
                .time_column
                .as_deref()
                .map(|s| ColumnSel::parse(s).map_err(imucal::Error::Input))
                .transpose()?,
            time_scale: self.time_scale,
            rate_hz: self.rate,
            keep_zeros: self.keep_zeros,
            strict: self.strict,
            record: self.record.clone(),
            sensor: kind,
        })
    }
}

/// An output file argument.
#[derive(Debug, Clone, Args)]
pub struct OutputArg {
    /// Write the result to this file (atomically: an interrupted run leaves the old file).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// The command line as typed, for provenance records.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Parses an export format name for clap (`c`, `ardupilot`, ...).
pub fn parse_format(s: &str) -> std::result::Result<imucal::export::Format, String> {
    use imucal::export::Format;
    Format::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
        format!("{s:?}: expected one of {}", names.join(", "))
    })
}
