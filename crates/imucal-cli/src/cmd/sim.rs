//! `imucal sim ...`: simulated raw logs with known truth, and a simulated device.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Subcommand, ValueEnum};
use imucal::profile::Profile;
#[cfg(unix)]
use imucal::serial::device::{
    parse_pause, parse_side, parse_vanish, run_device, DeviceOptions, ACCEL_LSB_PER_G, DISTORTION,
    FIELD_NED_UT, MAG_UT_PER_LSB,
};
#[cfg(unix)]
use imucal::serial::record::parse_duration;
#[cfg(unix)]
use imucal::serial::signal::stop_on_signals;
use imucal::sim::truth::Truth;
use imucal::sim::tumble;
use serde::Serialize;

use crate::output::{shown, stdout_result, Ctx};

/// Arguments of `imucal sim`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  imucal sim tumble -n 2000 --seed 7 -o tumble.csv --truth truth.json\n  imucal sim gyro --duration 3600 --rate 50 -o still_1h.csv"
)]
pub struct Args {
    #[command(subcommand)]
    pub command: SimCommand,
}

/// The simulators.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Accelerometer + magnetometer raw counts of a tumbled device, and its truth calibration.
    ///
    /// Writes CSV with header `ax,ay,az,mx,my,mz` (raw counts; `t_s,` first with --motion
    /// hand) and a truth file holding the perfect calibration of both sensors (`accel`, `mag`)
    /// in the calibration-file format, for `imucal compare`.
    #[command(
        verbatim_doc_comment,
        after_help = "Example:\n  imucal sim tumble -n 1000 --seed 1 -o tumble.csv --truth truth.json\n  imucal sim tumble --model course -n 1000 -o course.csv --truth course_truth.json"
    )]
    Tumble(TumbleArgs),

    /// Six-position still logs (accel: each axis up/down; mag: each axis along/against the
    /// field) as one CSV per position in a directory, plus the truth of both sensors.
    ///
    /// Files: DIR/accel_x_plus.csv, accel_x_minus.csv, ... mag_z_minus.csv, each
    /// `t_s,ax,ay,az,mx,my,mz` (raw counts), and DIR/truth.json (or --truth).
    #[command(
        verbatim_doc_comment,
        after_help = "Example:\n  imucal sim six-position -o sixpos --seed 3\n  imucal naive six-position --x-plus sixpos/accel_x_plus.csv \\\n      --x-minus sixpos/accel_x_minus.csv ..."
    )]
    SixPosition(SixPositionArgs),

    /// A still gyro log with known bias, scale factor and noise (N, B, K), in raw counts.
    ///
    /// CSV `t_s,gx,gy,gz` (and `temp_c` with --temp-coeff). The truth holds the gyro
    /// calibration (bias, scale) and the noise parameters with their units.
    #[command(
        verbatim_doc_comment,
        after_help = "Example:\n  imucal sim gyro --duration 3600 --rate 50 -o still_1h.csv --truth gyro_truth.json"
    )]
    Gyro(GyroArgs),

    /// +/-angle turns about one axis with still periods, from a gyro with a known scale error.
    ///
    /// CSV `t_s,gx,gy,gz` (raw counts). The truth holds the scale error, the scale-factor
    /// correction 1/(1+e) that `imucal gyro scale` should find, the bias and the turn times.
    #[command(
        verbatim_doc_comment,
        after_help = "Example:\n  imucal sim turns --axis z --angle 180 -o turn_z.csv --truth turn_truth.json"
    )]
    Turns(TurnsArgs),

    /// A multi-position session (still poses, hand-held turns between them) read by an
    /// accelerometer and a gyroscope of known misalignment, scale and bias.
    ///
    /// CSV `t_s,ax,ay,az,gx,gy,gz` (raw counts). The truth holds both calibrations (accel in
    /// g, gyro in deg/s), their T, K, b in imu_tk's form and the still intervals.
    #[command(
        verbatim_doc_comment,
        after_help = "Example:\n  imucal sim multipos --poses 30 -o session.csv --truth mp_truth.json\n  imucal multipos session.csv --acc-columns ax,ay,az --gyro-columns gx,gy,gz --time-column t_s"
    )]
    Multipos(MultiposArgs),

    Device(DeviceArgs),
}

/// A simulated board printing raw counts on a pseudo-terminal, like the lab's firmware.
///
/// Prints the pty's path as the first line of stdout (and the path of every new pty after a
/// --vanish), then streams `%d, %d, %d\r\n` lines: a seeded random tumble in ICM-20948 /
/// MPU-9250 counts (16384 LSB/g; with --format 9 also 131 LSB/(deg/s) and 0.15 µT/LSB).
/// Runs until --samples / --duration or Ctrl-C, then prints what it sent.
///
/// Linux and macOS only: Windows has no pseudo-terminals (there, a com0com pair of virtual
/// COM ports or `imucal record --from FILE` takes its place).
#[derive(Debug, clap::Args)]
#[cfg_attr(windows, allow(dead_code))]
#[command(
    verbatim_doc_comment,
    after_help = "Example, in two terminals:\n  imucal sim device --rate 100 --link /tmp/imu\n  imucal record --port /tmp/imu -o try.csv --columns ax,ay,az --duration 10s"
)]
pub struct DeviceArgs {
    /// Samples per second (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate: f64,

    /// Fields per line: 3 (accelerometer) or 9 (accelerometer, gyroscope, magnetometer).
    #[arg(long, value_name = "3|9", default_value_t = 3)]
    pub format: usize,

    /// Print the sample number (0, 1, 2, ...) as an extra first field.
    #[arg(long)]
    pub counter: bool,

    /// Seed of the values and faults (same seed, same stream).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,

    /// Probability of a garbage line (text or binary noise) before each sample, 0..1.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.0)]
    pub garbage: f64,

    /// End lines with CR alone instead of CRLF.
    #[arg(long)]
    pub cr_only: bool,

    /// Start each pty with the tail of a line (as a port opened mid-line sees).
    #[arg(long)]
    pub partial_first: bool,

    /// Go silent for SECONDS at AT seconds: 0.5@2.
    #[arg(long, value_name = "SECONDS@AT")]
    pub pause: Option<String>,

    /// Stop after N samples.
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,

    /// Stop after this long: seconds or 10s, 5m, 1h.
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,

    /// Unplug at AT seconds for FOR seconds (close the pty; a new one appears after): 2:1.
    #[arg(long, value_name = "AT:FOR")]
    pub vanish: Option<String>,

    /// Keep a symlink at PATH to the current pty (removed while unplugged).
    #[arg(long, value_name = "PATH")]
    pub link: Option<PathBuf>,

    /// Give the sensors fixed errors (offsets, gains, soft and hard iron) and write their
    /// perfect calibration to FILE (the truth format of `sim tumble --truth`), for `imucal
    /// compare` (accelerometer counts at 16384 LSB/g, magnetometer at 0.15 uT/LSB).
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,

    /// How the board is turned: `random` (default: rates up to 1 rad/s about each axis,
    /// redrawn every second) or `hand` (up to 2 rad/s: the sphere is covered in about a
    /// minute at 100 Hz).
    #[arg(long, value_name = "MOTION", default_value = "random", value_parser = ["random", "hand"])]
    pub motion: String,

    /// Never let this side of the board face gravity or the magnetic field (within 60
    /// degrees): +x, -x, +y, -y, +z or -z.
    #[arg(long, value_name = "SIDE", allow_hyphen_values = true)]
    pub avoid: Option<String>,
}

/// Options shared by every simulator's outputs.
#[derive(Debug, Clone, clap::Args)]
pub struct OutputArgs {
    /// Seed of the random stream (ChaCha20): the same seed writes the same bytes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,

    /// The raw-count CSV to write (default: standard output).
    #[arg(short = 'o', long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// The truth file (JSON) to write.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,

    /// Overwrite output files that already exist.
    #[arg(long)]
    pub force: bool,
}

/// Which tumble generator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// Separate accel and mag distortions, profile noise, quantisation, saturation.
    Realistic,
    /// The course's CreateTumbleData (distortion, 5 % noise, floor to counts).
    Course,
}

/// How the device is turned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MotionArg {
    /// Independent orientations, uniform on SO(3).
    Uniform,
    /// A smooth hand-held tumble at --rate, with the hand's linear accelerations.
    Hand,
}

/// Arguments of `imucal sim tumble`.
#[derive(Debug, clap::Args)]
pub struct TumbleArgs {
    /// Number of samples.
    #[arg(short = 'n', long, default_value_t = 1000)]
    pub samples: usize,

    /// Generator: `realistic` (default) or the course's `course`.
    #[arg(long, value_enum, default_value_t = ModelArg::Realistic)]
    pub model: ModelArg,

    /// With --model course: add the bias as the course does, the same scalar
    /// (B1 + B2 + B3) on every axis, instead of the vector B.
    #[arg(long)]
    pub course_scalar_bias: bool,

    /// Orientations: `uniform` (independent) or `hand` (smooth trajectory, with `t_s`).
    #[arg(long, value_enum, default_value_t = MotionArg::Uniform)]
    pub motion: MotionArg,

    /// Sample rate, Hz (time step of --motion hand; accel noise bandwidth is rate/2).
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub rate: f64,

    /// Sensor profile (resolution, range, noise): see `imucal profiles`.
    #[arg(long, value_name = "NAME", default_value = "icm20948")]
    pub profile: String,

    /// Partial coverage: keep the up direction within DEG degrees of the body z axis.
    #[arg(long, value_name = "DEG")]
    pub cap: Option<f64>,

    /// Fraction of samples (0 to 1) hit by outliers: magnetic disturbances and motion spikes.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.0)]
    pub outliers: f64,

    /// Mount the magnetometer turned by this rotation vector, radians (`RX,RY,RZ`): the
    /// rotation from its frame onto the accelerometer's, which `imucal align` recovers
    /// (recorded in the truth as mag_to_accel_rotation).
    #[arg(long, value_name = "RX,RY,RZ", value_parser = parse_rotation_vector, allow_hyphen_values = true)]
    pub mag_misalignment: Option<[f64; 3]>,

    /// Mount the magnetometer with these axes against the accelerometer's (`accel = P ·
    /// mag`, e.g. `+x,-y,-z` as in the ICM-20948), or `datasheet` for the profile's.
    #[arg(long, value_name = "AXES", allow_hyphen_values = true)]
    pub mag_axes: Option<String>,

    #[command(flatten)]
    pub out: OutputArgs,
}

/// Arguments of `imucal sim six-position`.
#[derive(Debug, clap::Args)]
pub struct SixPositionArgs {
    /// Directory for the twelve CSV files (created if missing).
    #[arg(short = 'o', long, value_name = "DIR")]
    pub output: PathBuf,

    /// The truth file (default: DIR/truth.json).
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,

    /// Samples per position.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,

    /// Sample rate, Hz (sets the accel noise bandwidth, rate/2, and the `t_s` step).
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub rate: f64,

    /// Placement error, degrees (standard deviation per tangent axis; 0 = exact).
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    pub tilt: f64,

    /// Sensor profile (resolution, range, noise): see `imucal profiles`.
    #[arg(long, value_name = "NAME", default_value = "icm20948")]
    pub profile: String,

    /// Seed of the random stream (ChaCha20): the same seed writes the same bytes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,

    /// Overwrite output files that already exist.
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `imucal sim gyro`.
#[derive(Debug, clap::Args)]
pub struct GyroArgs {
    /// Length of the log, seconds.
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    pub duration: f64,

    /// Sample rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub rate: f64,

    /// Constant bias, deg/s, `x,y,z` (default: random within +/-3 deg/s).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3)]
    pub bias: Option<[f64; 3]>,

    /// Angle random walk N, (deg/s)/sqrt(Hz) (default: the profile's noise density).
    #[arg(long, value_name = "N")]
    pub arw: Option<f64>,

    /// Bias instability B, deg/s (Allan plateau 0.664 B).
    #[arg(long, value_name = "B", default_value_t = 0.002)]
    pub bias_instability: f64,

    /// Rate random walk K, (deg/s)*sqrt(Hz) (Allan deviation K sqrt(tau/3)).
    #[arg(long, value_name = "K", default_value_t = 2e-4)]
    pub rrw: f64,

    /// Temperature coefficient of the bias, (deg/s)/degC: adds a 25 -> 35 degC warm-up
    /// (time constant 300 s) and a `temp_c` column.
    #[arg(long, value_name = "DPS_PER_C")]
    pub temp_coeff: Option<f64>,

    /// Sensor profile (resolution, range, noise): see `imucal profiles`.
    #[arg(long, value_name = "NAME", default_value = "icm20948")]
    pub profile: String,

    #[command(flatten)]
    pub out: OutputArgs,
}

/// Turn axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AxisArg {
    /// Body x.
    X,
    /// Body y.
    Y,
    /// Body z.
    Z,
}

/// Arguments of `imucal sim turns`.
#[derive(Debug, clap::Args)]
pub struct TurnsArgs {
    /// Turn axis.
    #[arg(long, value_enum, default_value_t = AxisArg::Z)]
    pub axis: AxisArg,

    /// Turn angle, degrees (each turn goes to +angle, then back).
    #[arg(long, value_name = "DEG", default_value_t = 180.0)]
    pub angle: f64,

    /// Number of +/- turn pairs.
    #[arg(long, default_value_t = 1)]
    pub turns: usize,

    /// Largest rate during a turn, deg/s.
    #[arg(long, value_name = "DPS", default_value_t = 90.0)]
    pub peak_rate: f64,

    /// Still time before, between and after turns, seconds.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub still: f64,

    /// Sample rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub rate: f64,

    /// Scale error e per axis, `x,y,z` (reading = (1+e) x true; default: random within +/-3 %).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3)]
    pub scale_error: Option<[f64; 3]>,

    /// Constant bias, deg/s, `x,y,z` (default: random within +/-2 deg/s).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3)]
    pub bias: Option<[f64; 3]>,

    /// White noise density, (deg/s)/sqrt(Hz) (default: the profile's; 0 for none).
    #[arg(long, value_name = "N")]
    pub noise_density: Option<f64>,

    /// Sensor profile (resolution, range, noise): see `imucal profiles`.
    #[arg(long, value_name = "NAME", default_value = "icm20948")]
    pub profile: String,

    #[command(flatten)]
    pub out: OutputArgs,
}

/// Arguments of `imucal sim multipos`.
#[derive(Debug, clap::Args)]
pub struct MultiposArgs {
    /// Still poses, the first included.
    #[arg(long, default_value_t = 30)]
    pub poses: usize,

    /// Time the first pose is held, seconds (the calibration's initial still period).
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub init_still: f64,

    /// Time each later pose is held, seconds.
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub still: f64,

    /// Shortest hand-held motion between poses, seconds.
    #[arg(long, value_name = "S", default_value_t = 1.5)]
    pub move_min: f64,

    /// Longest motion, seconds.
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub move_max: f64,

    /// Sample rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate: f64,

    /// Noise multiplier: 1 for the profile's noise densities, 0 for none.
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    pub noise: f64,

    /// Sensor profile (resolution, range, noise): see `imucal profiles`.
    #[arg(long, value_name = "NAME", default_value = "mpu9250")]
    pub profile: String,

    #[command(flatten)]
    pub out: OutputArgs,
}

fn run_multipos(a: MultiposArgs, ctx: &Ctx) -> Result<()> {
    check_outputs(&a.out)?;
    let mut c = imucal::sim::multipos::Config::new(a.out.seed);
    c.poses = a.poses;
    c.init_still_s = a.init_still;
    c.still_s = a.still;
    c.move_min_s = a.move_min;
    c.move_max_s = a.move_max;
    c.rate_hz = a.rate;
    c.noise = a.noise;
    c.profile = profile(&a.profile)?;
    let d = imucal::sim::multipos::generate(&c)?;
    for w in d.warnings() {
        ctx.warn(&w.to_string());
    }
    finish(&a.out, &d.to_csv(), d.time_s.len(), &d.truth, ctx)
}

/// Parses `x,y,z`.
fn parse_vec3(s: &str) -> std::result::Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| format!("expected three numbers x,y,z: {e}"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|a| a.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(format!("expected three finite numbers x,y,z, got {s:?}")),
    }
}

/// Runs `imucal sim`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    match args.command {
        SimCommand::Tumble(a) => run_tumble(a, ctx),
        SimCommand::SixPosition(a) => run_six_position(a, ctx),
        SimCommand::Gyro(a) => run_gyro(a, ctx),
        SimCommand::Turns(a) => run_turns(a, ctx),
        SimCommand::Multipos(a) => run_multipos(a, ctx),
        SimCommand::Device(a) => device(a, ctx),
    }
}

fn run_gyro(a: GyroArgs, ctx: &Ctx) -> Result<()> {
    check_outputs(&a.out)?;
    let mut c = imucal::sim::gyro::Config::new(a.duration, a.rate, a.out.seed);
    c.profile = profile(&a.profile)?;
    c.bias_dps = a.bias;
    c.arw = a.arw;
    c.bias_instability = a.bias_instability;
    c.rrw = a.rrw;
    c.temp_coeff = a.temp_coeff;
    let d = imucal::sim::gyro::generate(&c)?;
    finish(&a.out, &d.to_csv(), d.raw.len(), &d.truth, ctx)
}

fn run_turns(a: TurnsArgs, ctx: &Ctx) -> Result<()> {
    check_outputs(&a.out)?;
    let mut c = imucal::sim::turns::Config::new(a.out.seed);
    c.axis = match a.axis {
        AxisArg::X => 0,
        AxisArg::Y => 1,
        AxisArg::Z => 2,
    };
    c.angle_deg = a.angle;
    c.turns = a.turns;
    c.peak_rate_dps = a.peak_rate;
    c.still_s = a.still;
    c.rate_hz = a.rate;
    c.scale_error = a.scale_error;
    c.bias_dps = a.bias;
    c.noise_density = a.noise_density;
    c.profile = profile(&a.profile)?;
    let d = imucal::sim::turns::generate(&c)?;
    for w in d.warnings() {
        ctx.warn(&w.to_string());
    }
    finish(&a.out, &d.to_csv(), d.raw.len(), &d.truth, ctx)
}

/// What `sim six-position` wrote, for `--json`.
#[derive(Serialize)]
struct WrittenDir<'a> {
    generator: &'a str,
    seed: u64,
    files: Vec<String>,
    truth: String,
    rows_per_file: usize,
}

fn run_six_position(a: SixPositionArgs, ctx: &Ctx) -> Result<()> {
    imucal::io::check_output_dir("-o", &a.output)?;
    let mut c = imucal::sim::six_position::Config::new(a.seed);
    c.samples = a.samples;
    c.rate_hz = a.rate;
    c.tilt_deg = a.tilt;
    c.profile = profile(&a.profile)?;
    imucal::io::check_output_dir("-o", &a.output)?;
    let d = imucal::sim::six_position::generate(&c)?;
    std::fs::create_dir_all(&a.output)
        .map_err(|e| imucal::Error::io(&a.output, e))
        .with_context(|| format!("creating {}", a.output.display()))?;
    let truth_path = a.truth.unwrap_or_else(|| a.output.join("truth.json"));
    let paths: Vec<PathBuf> = d
        .positions
        .iter()
        .map(|p| a.output.join(p.file_name()))
        .collect();
    let named: Vec<(&str, &Path)> = paths
        .iter()
        .map(|p| ("-o", p.as_path()))
        .chain(std::iter::once(("--truth", truth_path.as_path())))
        .collect();
    imucal::io::check_outputs(&named, &[])?;
    for (_, p) in &named {
        check_new(p, a.force)?;
    }
    for (p, pos) in paths.iter().zip(&d.positions) {
        imucal::io::write_atomic(p, pos.to_csv(c.rate_hz).as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
    }
    d.truth
        .write(&truth_path)
        .with_context(|| format!("writing truth file {}", truth_path.display()))?;
    let w = WrittenDir {
        generator: "six-position",
        seed: a.seed,
        files: paths.iter().map(|p| p.display().to_string()).collect(),
        truth: truth_path.display().to_string(),
        rows_per_file: a.samples,
    };
    ctx.emit(&w, || {
        format!(
            "wrote {} files of {} rows to {}; truth in {}",
            w.files.len(),
            a.samples,
            shown(&a.output.display().to_string()),
            shown(&w.truth)
        )
    })
}

/// Resolves `--profile`.
pub fn profile(name: &str) -> Result<Profile> {
    Profile::find(name).copied().ok_or_else(|| {
        imucal::Error::Input(format!(
            "unknown profile {name:?}; known profiles: {}",
            Profile::names().join(", ")
        ))
        .into()
    })
}

/// Refuses to overwrite an existing regular file unless `--force` (a device or FIFO such as
/// `/dev/null` is written into, not overwritten).
fn check_new(path: &Path, force: bool) -> Result<()> {
    if !force && !imucal::io::is_stdio(path) && std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        bail!(imucal::Error::Input(format!(
            "{} exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(())
}

/// The checks on a simulator's outputs, before anything is simulated: -o and --truth are two
/// files, and neither replaces an existing file without --force.
fn check_outputs(out: &OutputArgs) -> Result<()> {
    let mut named = Vec::new();
    if let Some(p) = &out.output {
        named.push(("-o", p.as_path()));
    }
    if let Some(p) = &out.truth {
        named.push(("--truth", p.as_path()));
    }
    imucal::io::check_outputs(&named, &[])?;
    for (_, p) in named {
        check_new(p, out.force)?;
    }
    Ok(())
}

/// What a simulator wrote, for `--json`.
#[derive(Serialize)]
struct Written<'a> {
    generator: &'a str,
    seed: u64,
    output: Option<String>,
    truth: Option<String>,
    rows: usize,
    parameters: &'a std::collections::BTreeMap<String, serde_json::Value>,
}

/// Writes the CSV (file or stdout) and the truth file, then reports.
fn finish(out: &OutputArgs, csv: &str, rows: usize, truth: &Truth, ctx: &Ctx) -> Result<()> {
    check_outputs(out)?;
    if out.output.is_none() && ctx.json {
        bail!(imucal::Error::Input(
            "--json reports what was written: give -o FILE for the CSV".into()
        ));
    }
    if let Some(p) = &out.truth {
        truth
            .write(p)
            .with_context(|| format!("writing truth file {}", p.display()))?;
    }
    match &out.output {
        None => {
            let mut stdout = ctx.stdout()?;
            let r = stdout
                .write_all(csv.as_bytes())
                .and_then(|()| stdout.flush());
            stdout_result(r)
        }
        Some(p) => {
            imucal::io::write_atomic(p, csv.as_bytes())
                .with_context(|| format!("writing {}", p.display()))?;
            let w = Written {
                generator: &truth.generator,
                seed: truth.seed,
                output: Some(p.display().to_string()),
                truth: out.truth.as_ref().map(|t| t.display().to_string()),
                rows,
                parameters: &truth.parameters,
            };
            ctx.emit(&w, || {
                let mut s = format!("wrote {rows} rows to {}", shown(&p.display().to_string()));
                if let Some(t) = &out.truth {
                    s += &format!("; truth in {}", shown(&t.display().to_string()));
                }
                s
            })
        }
    }
}

fn run_tumble(a: TumbleArgs, ctx: &Ctx) -> Result<()> {
    check_outputs(&a.out)?;
    let model = match a.model {
        ModelArg::Realistic => {
            if a.course_scalar_bias {
                bail!(imucal::Error::Input(
                    "--course-scalar-bias only applies to --model course".into()
                ));
            }
            tumble::Model::Realistic
        }
        ModelArg::Course => {
            if !a.course_scalar_bias {
                ctx.note("--model course adds the bias vector B per axis; --course-scalar-bias reproduces the course's same scalar (B1+B2+B3) on every axis");
            }
            tumble::Model::Course {
                scalar_bias: a.course_scalar_bias,
            }
        }
    };
    let mut cfg = tumble::Config::new(a.samples, a.out.seed);
    cfg.model = model;
    cfg.motion = match a.motion {
        MotionArg::Uniform => tumble::Motion::Uniform,
        MotionArg::Hand => tumble::Motion::Hand,
    };
    cfg.rate_hz = a.rate;
    cfg.profile = profile(&a.profile)?;
    cfg.cap_deg = a.cap;
    cfg.outliers = a.outliers;
    if let Some(w) = a.mag_misalignment {
        cfg.mag_misalignment_rad = w;
    }
    if let Some(axes) = &a.mag_axes {
        cfg.mag_axes = if axes == "datasheet" {
            cfg.profile.mag_axes.ok_or_else(|| {
                imucal::Error::Input(format!(
                    "--mag-axes datasheet: profile {} gives no magnetometer axes",
                    cfg.profile.name
                ))
            })?
        } else {
            imucal::rotation::AxisMap::parse(axes)
                .map_err(|e| imucal::Error::Input(format!("--mag-axes {e}")))?
        };
    }
    let data = tumble::generate(&cfg)?;
    for w in data.warnings() {
        ctx.warn(&w.to_string());
    }
    finish(
        &a.out,
        &data.to_csv(),
        data.accel_raw.len(),
        &data.truth,
        ctx,
    )
}

#[cfg(windows)]
fn device(_a: DeviceArgs, _ctx: &Ctx) -> anyhow::Result<()> {
    bail!(imucal::Error::Input(
        imucal::serial::NO_DEVICE_ON_WINDOWS.to_string()
    ))
}

#[cfg(unix)]
fn device(a: DeviceArgs, ctx: &Ctx) -> anyhow::Result<()> {
    let opts = DeviceOptions {
        rate_hz: a.rate,
        fields: a.format,
        counter: a.counter,
        seed: a.seed,
        garbage: a.garbage,
        cr_only: a.cr_only,
        partial_first: a.partial_first,
        pause: a.pause.as_deref().map(parse_pause).transpose()?,
        vanish: a.vanish.as_deref().map(parse_vanish).transpose()?,
        samples: a.samples,
        duration: a.duration.as_deref().map(parse_duration).transpose()?,
        link: a.link,
        distorted: a.truth.is_some(),
        hand: a.motion == "hand",
        avoid: a.avoid.as_deref().map(parse_side).transpose()?,
    };
    if let Some(path) = &a.truth {
        device_truth(a.seed, a.rate, a.avoid.as_deref())
            .write(path)
            .with_context(|| format!("writing truth file {}", path.display()))?;
    }
    let stop = stop_on_signals()?;
    let mut on_pty = |p: &std::path::Path| -> imucal::Result<()> {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{}", p.display())
            .and_then(|()| out.flush())
            .map_err(|e| imucal::Error::io("stdout", e))
    };
    let summary = run_device(&opts, stop, &mut on_pty)?;
    ctx.emit(&summary, || {
        format!(
            "sent {} samples, {} garbage lines, {} partial lines in {:.1} s\n",
            summary.samples_sent, summary.garbage_lines, summary.partial_lines, summary.duration_s
        )
    })
}

/// The perfect calibration of a distorted `sim device`: `M = A⁻¹`, offset `b`, for the
/// sensors' `A·v + b` ([`DISTORTION`]).
#[cfg(unix)]
fn device_truth(seed: u64, rate_hz: f64, avoid: Option<&str>) -> Truth {
    use imucal::core::{mat3, Calibration, SensorKind};
    let d = DISTORTION;
    let file = |kind, a: &mat3::Mat3, b: mat3::Vec3, scale: f64, unit: &str, field: f64| {
        let m = mat3::inverse(a).unwrap_or(*a);
        let cal = Calibration::new(m, b, scale).unwrap_or_else(|_| Calibration::identity());
        imucal::calfile::CalibrationFile::new(kind, "truth", "simulated", &cal, "LSB", unit, field)
    };
    let mut t = Truth::new("device", seed);
    t.set("rate_hz", rate_hz);
    t.set("avoid", avoid.map(str::to_string));
    t.set("field_ut", FIELD_NED_UT.to_vec());
    t.accel = Some(file(
        SensorKind::Accel,
        &d.accel_matrix,
        d.accel_offset,
        1.0 / ACCEL_LSB_PER_G,
        "g",
        1.0,
    ));
    t.mag = Some(file(
        SensorKind::Mag,
        &d.mag_matrix,
        d.mag_offset,
        MAG_UT_PER_LSB,
        "µT",
        mat3::norm(FIELD_NED_UT),
    ));
    t
}

/// Parses `RX,RY,RZ` (three numbers) for clap.
fn parse_rotation_vector(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{s:?}: expected three numbers RX,RY,RZ (radians)"))?;
    <[f64; 3]>::try_from(v).map_err(|_| format!("{s:?}: expected three numbers RX,RY,RZ (radians)"))
}
