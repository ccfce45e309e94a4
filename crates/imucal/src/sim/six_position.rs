//! `sim six-position`: the six still positions of a naive calibration, for the accelerometer
//! (each body axis pointing up, then down) and for the magnetometer (each body axis along,
//! then against, the Earth field), with the truth of both sensors.
//!
//! Written as one CSV per position, `accel_x_plus.csv` ... `mag_z_minus.csv`, in a directory,
//! because `imucal naive six-position` takes one file per position (`--x-plus F ...`). Each
//! file is `t_s,ax,ay,az,mx,my,mz` (the device reads both sensors in every position). The
//! sensors are the realistic model's ([`crate::sim::sensor::realistic_pair`]). In an accel
//! position the heading is random; in a mag position the roll about the field is random.
//! `tilt_deg` adds a placement error: the aligned axis misses its target by an angle with
//! that standard deviation (Rayleigh-distributed), in a random direction.

use crate::core::mat3::{self, Vec3};
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::sim::rng::SimRng;
use crate::sim::sensor::{self, SimSensor};
use crate::sim::truth::Truth;
use crate::sim::{course, csv, rotation};

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Samples per position.
    pub samples: usize,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Seed of the random stream.
    pub seed: u64,
    /// Resolution, range and noise.
    pub profile: Profile,
    /// Placement error, degrees (standard deviation per tangent axis).
    pub tilt_deg: f64,
    /// Earth field, µT, NED.
    pub field_ut: Vec3,
}

impl Config {
    /// Defaults of `imucal sim six-position`: 200 samples per position at 50 Hz, ICM-20948,
    /// exact placement, the course's field.
    pub fn new(seed: u64) -> Config {
        Config {
            samples: 200,
            rate_hz: 50.0,
            seed,
            profile: *Profile::find("icm20948").expect("built-in profile"),
            tilt_deg: 0.0,
            field_ut: course::FIELD_UT,
        }
    }
}

/// One still position.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    /// Which sensor this position is for.
    pub sensor: SensorKind,
    /// Body axis aligned: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// `+1` along (up, or along the field), `−1` against.
    pub sign: f64,
    /// Accelerometer raw counts.
    pub accel_raw: Vec<[f64; 3]>,
    /// Magnetometer raw counts.
    pub mag_raw: Vec<[f64; 3]>,
}

impl Position {
    /// The file name: `accel_x_plus.csv` ... `mag_z_minus.csv`.
    pub fn file_name(&self) -> String {
        format!(
            "{}_{}_{}.csv",
            self.sensor.name(),
            ["x", "y", "z"][self.axis],
            if self.sign > 0.0 { "plus" } else { "minus" }
        )
    }

    /// CSV text: `t_s,ax,ay,az,mx,my,mz`.
    pub fn to_csv(&self, rate_hz: f64) -> String {
        let mut w = csv::Writer::new(&["t_s", "ax", "ay", "az", "mx", "my", "mz"]);
        for (k, (a, m)) in self.accel_raw.iter().zip(&self.mag_raw).enumerate() {
            w.time(k as f64 / rate_hz);
            w.counts(a);
            w.counts(m);
            w.end_row();
        }
        w.finish()
    }
}

/// The twelve positions (six accel, six mag) and the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SixPositionData {
    /// Accel x+, x−, y+, y−, z+, z−, then mag in the same order.
    pub positions: Vec<Position>,
    /// The simulated accelerometer.
    pub accel_sensor: SimSensor,
    /// The simulated magnetometer.
    pub mag_sensor: SimSensor,
    /// Truth of both sensors.
    pub truth: Truth,
}

/// Simulates the positions (see the module docs).
pub fn generate(c: &Config) -> Result<SixPositionData> {
    if c.samples == 0 {
        return Err(Error::Input(
            "sim six-position: --samples must be at least 1".into(),
        ));
    }
    crate::sim::gyro::samples_for(1.0, c.rate_hz, "sim six-position")?;
    crate::sim::check_rows(
        "sim six-position",
        c.samples as f64 * 12.0,
        "lower --samples (twelve files of --samples rows each)",
    )?;
    if !(c.tilt_deg.is_finite() && (0.0..45.0).contains(&c.tilt_deg)) {
        return Err(Error::Input(format!(
            "sim six-position: --tilt is a placement error in degrees in [0, 45), got {}",
            c.tilt_deg
        )));
    }
    if c.profile.mag_ut_per_lsb.is_none() {
        return Err(Error::Input(format!(
            "sim six-position: profile {} has no magnetometer; choose one with a magnetometer (imucal profiles)",
            c.profile.name
        )));
    }
    let mut rng = SimRng::new(c.seed);
    let (acc, mag) = sensor::realistic_pair(&mut rng, &c.profile, c.rate_hz, c.field_ut);
    let up_w = [0.0, 0.0, -1.0];
    let h_w = c.field_ut;
    let h_dir = mat3::scale(h_w, 1.0 / mat3::norm(h_w));
    let mut positions = Vec::new();
    for kind in [SensorKind::Accel, SensorKind::Mag] {
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                let mut e = [0.0; 3];
                e[axis] = sign;
                let e = misplace(&mut rng, e, c.tilt_deg.to_radians());
                let target = if kind == SensorKind::Accel {
                    up_w
                } else {
                    h_dir
                };
                // Body-to-world rotation taking e to the target, then a free turn about it.
                let spin =
                    rotation::exp(mat3::scale(target, rng.range(0.0, std::f64::consts::TAU)));
                let r = mat3::mul(&spin, &rotation::align(e, target));
                let rt = mat3::transpose(&r);
                let f_b = mat3::mul_vec(&rt, up_w);
                let h_b = mat3::mul_vec(&rt, h_w);
                let mut p = Position {
                    sensor: kind,
                    axis,
                    sign,
                    accel_raw: Vec::with_capacity(c.samples),
                    mag_raw: Vec::with_capacity(c.samples),
                };
                for _ in 0..c.samples {
                    p.accel_raw.push(acc.raw(f_b, &mut rng).0);
                    p.mag_raw.push(mag.raw(h_b, &mut rng).0);
                }
                positions.push(p);
            }
        }
    }
    let command = format!(
        "imucal sim six-position --samples {} --rate {} --seed {} --profile {} --tilt {}",
        c.samples, c.rate_hz, c.seed, c.profile.name, c.tilt_deg
    );
    let mut truth = Truth::new("six-position", c.seed);
    truth.accel = Some(acc.truth_file(&command)?);
    truth.mag = Some(mag.truth_file(&command)?);
    truth.set("samples_per_position", c.samples);
    truth.set("rate_hz", c.rate_hz);
    truth.set("profile", c.profile.name);
    truth.set("tilt_deg", c.tilt_deg);
    truth.set("field_ut", c.field_ut.to_vec());
    truth.set("accel_noise_g", acc.noise_sigma);
    truth.set("mag_noise_ut", mag.noise_sigma);
    Ok(SixPositionData {
        positions,
        accel_sensor: acc,
        mag_sensor: mag,
        truth,
    })
}

/// Tilts the unit vector `e` by a Rayleigh-distributed angle of scale `sigma` rad in a
/// random direction.
fn misplace(rng: &mut SimRng, e: Vec3, sigma: f64) -> Vec3 {
    if sigma == 0.0 {
        return e;
    }
    let helper = if e[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = mat3::cross(e, helper);
    let t1 = mat3::scale(t1, 1.0 / mat3::norm(t1));
    let t2 = mat3::cross(e, t1);
    let w = mat3::add(
        mat3::scale(t1, sigma * rng.gaussian()),
        mat3::scale(t2, sigma * rng.gaussian()),
    );
    mat3::mul_vec(&rotation::exp(w), e)
}
