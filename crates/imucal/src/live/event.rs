//! What a live session reports at each update ([`Snapshot`], one `--events` line and the
//! browser page's payload), and the names its fields take. The bottom of `live/`: it uses
//! only `motioncal` for the figures it carries.

use serde::Serialize;

use super::motioncal::MotionCal;
use crate::core::mat3::{Mat3, Vec3};

/// What a session calibrates, and how it guides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The sphere: turn the sensor through every direction (`--sensor mag|accel`).
    Tumble,
    /// The six still poses, every axis up and down.
    SixPosition,
    /// Many distinct still poses (imu_tk's 30 to 50).
    Multipos,
    /// A still board until the gyro's bias is known well enough.
    GyroBias,
}

impl Mode {
    /// The mode's name, as `--mode` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Tumble => "tumble",
            Mode::SixPosition => "six-position",
            Mode::Multipos => "multipos",
            Mode::GyroBias => "gyro-bias",
        }
    }
}

/// Where a session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Taking samples; not every criterion is met yet.
    Collecting,
    /// Every criterion is met (with `--until good` the session ends here).
    Good,
    /// Stopped before good: by the user (q, Ctrl-C, the page), or the input ended.
    Stopped,
    /// `--timeout` passed before good.
    Timeout,
    /// `--until samples:N` was reached.
    Samples,
}

/// One criterion of `--until good`: its figure, its limit, and whether it is met.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criterion {
    /// `gaps` (% of the regions empty), `determinacy` (largest relative standard error, %),
    /// `residual` (RMS orthogonal distance over the noise the samples show).
    pub name: &'static str,
    /// The figure now; `None` before it can be computed (no fit yet).
    pub value: Option<f64>,
    /// The limit, in the figure's unit.
    pub limit: f64,
    /// Whether the figure is within its limit.
    pub met: bool,
}

/// The running fit's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitView {
    /// RMS of `|M(x − b)| − F` over the field `F`, %.
    pub residual_percent: f64,
    /// The largest relative standard error, as `imucal fit` judges determinacy (at the
    /// algebraic sphere fit), as a fraction.
    pub max_relative_std: f64,
    /// The determinacy judgement in words.
    pub determinacy: String,
    /// `b`, input units.
    pub offset: Vec3,
    /// `M`, output unit per input unit.
    pub matrix: Mat3,
}

/// A pose of the pose modes: its name, whether it is captured, and its samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pose {
    /// `+z`, `-x`, ... (the sensor axis that points up), or `pose 7`.
    pub name: String,
    /// Held still long enough to count.
    pub captured: bool,
    /// Samples in it.
    pub samples: u64,
}

/// The figures of a gyro-bias update (the snapshot's `gyro_bias`), in the input's rate unit
/// (deg/s after `--profile` / `--scale`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GyroBiasView {
    /// Per-axis mean rate over every sample so far: the bias.
    pub bias: Vec3,
    /// Per-axis sample standard deviation (`N − 1`).
    pub std: Vec3,
    /// Per-axis standard error of the bias, `std / √N`.
    pub std_error: Vec3,
    /// The limit of the largest standard error (`--max-bias-se`).
    pub max_std_error: f64,
    /// Whether the samples are still (neither the wander nor the trend test of
    /// `imucal gyro bias` fired).
    pub still: bool,
}

/// One update of a live session (see `docs/live.md`, field by field).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Snapshot {
    /// Seconds since the session started (the input's own time when replayed).
    pub t_s: f64,
    /// The mode.
    pub mode: Mode,
    /// `mag`, `accel` or `gyro`.
    pub sensor: &'static str,
    /// The unit of calibrated values: `uT`, `g`, `deg/s` (or the input's).
    pub unit: String,
    /// Where the session is.
    pub state: State,
    /// Samples taken.
    pub samples: u64,
    /// Lines not taken (text, noise, the wrong number of fields, partial lines).
    pub bad_lines: u64,
    /// Samples with a component at the sensor's full-scale limit.
    pub saturated: u64,
    /// The share of the 100 equal-area regions that hold no calibrated sample, %.
    pub gaps_percent: f64,
    /// Samples per region ([`crate::sphere::region`] numbering).
    pub regions: Vec<u64>,
    /// MotionCal's four figures.
    pub motioncal: MotionCal,
    /// The running fit; `None` before the first one.
    pub fit: Option<FitView>,
    /// The criteria of `--until good`.
    pub criteria: Vec<Criterion>,
    /// The side of the sensor that still lacks samples: `-z`.
    pub missing: Option<String>,
    /// What to do next, in words.
    pub advice: String,
    /// The poses (pose modes only).
    pub poses: Option<Vec<Pose>>,
    /// The bias so far (gyro-bias mode only; absent from the other modes' updates).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias: Option<GyroBiasView>,
}
