//! `sim tumble`: accelerometer and magnetometer raw counts of a device turned through many
//! orientations, with the truth calibration of both sensors.
//!
//! Two models:
//!
//! * [`Model::Realistic`] (default): separate accelerometer and magnetometer distortions
//!   ([`sensor::realistic_accel`], [`sensor::realistic_mag`]), the profile's noise
//!   (accelerometer: noise density × √(rate/2); magnetometer: RMS noise per sample),
//!   rounding to counts, saturation at the profile's range, orientations uniform on SO(3)
//!   ([`Motion::Uniform`]) or a smooth hand-held trajectory with its linear accelerations
//!   ([`Motion::Hand`]), optional coverage cap and outliers;
//! * [`Model::Course`]: the course's generator ([`course`]), optionally with its scalar-bias
//!   quirk.
//!
//! The accelerometer measures specific force: `Rᵀ (a − g)` with `g = [0, 0, 1]` g (NED, down)
//! and `a` the hand's linear acceleration; still, it reads 1 g pointing up. The magnetometer
//! measures `Rᵀ h`.

use crate::core::mat3::{self, Vec3};
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::rotation::AxisMap;
use crate::sim::motion::{self, Pose};
use crate::sim::rng::SimRng;
use crate::sim::sensor::{self, SimSensor};
use crate::sim::truth::Truth;
use crate::sim::{course, csv};
use crate::warning::Warning;

/// Which generator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Realistic parts (see the module docs).
    Realistic,
    /// The course's `CreateTumbleData`.
    Course {
        /// Apply the course's bias quirk: the same scalar on every axis.
        scalar_bias: bool,
    },
}

/// How the device is turned (realistic model only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Independent orientations uniform on SO(3) (no time column).
    Uniform,
    /// A smooth hand-held tumble sampled at the rate (with a `t_s` column).
    Hand,
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Number of samples.
    pub samples: usize,
    /// Seed of the random stream.
    pub seed: u64,
    /// The generator.
    pub model: Model,
    /// The motion (ignored by the course model).
    pub motion: Motion,
    /// Sample rate, Hz: the time step of hand motion and the bandwidth (rate/2) of the
    /// accelerometer noise.
    pub rate_hz: f64,
    /// The sensor profile (resolution, range, noise; ignored by the course model).
    pub profile: Profile,
    /// Confine the up direction to within this many degrees of the body z axis.
    pub cap_deg: Option<f64>,
    /// Fraction of samples, in `[0, 1)`, hit by an outlier (half magnetic disturbances of
    /// 20–100 µT, half motion spikes of 0.5–3 g, each in a random direction).
    pub outliers: f64,
    /// The Earth field, µT, NED (realistic model; the course model uses its own).
    pub field_ut: Vec3,
    /// The magnetometer's mounting error: the rotation vector, radians, of the rotation `R`
    /// that takes the magnetometer's frame onto the accelerometer's (`imucal align`'s
    /// answer); the magnetometer then senses `Rᵀ h` where the accelerometer's frame has `h`.
    pub mag_misalignment_rad: Vec3,
    /// The magnetometer's axes against the accelerometer's (`accel = P · mag`), before the
    /// misalignment: the full mounting is `R = exp(mag_misalignment_rad) · P`.
    pub mag_axes: AxisMap,
}

impl Config {
    /// The defaults of `imucal sim tumble`: 1000 samples, seed 1, realistic model, uniform
    /// orientations, 50 Hz, ICM-20948, no cap, no outliers, the course's field.
    pub fn new(samples: usize, seed: u64) -> Config {
        Config {
            samples,
            seed,
            model: Model::Realistic,
            motion: Motion::Uniform,
            rate_hz: 50.0,
            profile: *Profile::find("icm20948").expect("built-in profile"),
            cap_deg: None,
            outliers: 0.0,
            field_ut: course::FIELD_UT,
            mag_misalignment_rad: [0.0; 3],
            mag_axes: AxisMap::IDENTITY,
        }
    }
}

/// What `outliers` did to a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outlier {
    /// A clean sample.
    None,
    /// The magnetometer saw a disturbance field.
    Magnetic,
    /// The accelerometer saw a shock.
    Spike,
}

/// A simulated tumble in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct TumbleData {
    /// Accelerometer raw counts, LSB.
    pub accel_raw: Vec<[f64; 3]>,
    /// Magnetometer raw counts, LSB.
    pub mag_raw: Vec<[f64; 3]>,
    /// Sample times, s (hand motion only).
    pub time_s: Option<Vec<f64>>,
    /// The true specific force in the body frame, g (without outlier spikes).
    pub accel_true: Vec<Vec3>,
    /// The true field in the magnetometer's frame, µT (without outlier disturbances): the
    /// body (accelerometer) frame's field turned by the mounting misalignment.
    pub mag_true: Vec<Vec3>,
    /// Which samples carry an outlier.
    pub outlier: Vec<Outlier>,
    /// Samples with at least one saturated accelerometer or magnetometer axis.
    pub saturated: usize,
    /// The simulated sensors.
    pub accel_sensor: SimSensor,
    /// The simulated sensors.
    pub mag_sensor: SimSensor,
    /// The truth file contents.
    pub truth: Truth,
}

impl TumbleData {
    /// The verdict on the simulated log: samples clamped at the profile's full scale.
    pub fn warnings(&self) -> Vec<Warning> {
        (self.saturated > 0)
            .then_some(Warning::Clamped {
                count: self.saturated,
            })
            .into_iter()
            .collect()
    }

    /// The CSV text: header `ax,ay,az,mx,my,mz` (preceded by `t_s` for hand motion), integer
    /// counts, times with 6 decimals.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::new(if self.time_s.is_some() {
            &["t_s", "ax", "ay", "az", "mx", "my", "mz"]
        } else {
            &["ax", "ay", "az", "mx", "my", "mz"]
        });
        for i in 0..self.accel_raw.len() {
            if let Some(t) = &self.time_s {
                w.time(t[i]);
            }
            w.counts(&self.accel_raw[i]);
            w.counts(&self.mag_raw[i]);
            w.end_row();
        }
        w.finish()
    }
}

/// Checks a configuration, with messages that name the option.
fn validate(c: &Config) -> Result<()> {
    if c.samples == 0 {
        return Err(Error::Input("sim tumble: -n must be at least 1".into()));
    }
    crate::sim::check_rows("sim tumble", c.samples as f64, "lower -n")?;
    crate::io::check_rate("sim tumble: --rate", c.rate_hz)?;
    if !(0.0..1.0).contains(&c.outliers) {
        return Err(Error::Input(format!(
            "sim tumble: --outliers is a fraction in [0, 1), got {}",
            c.outliers
        )));
    }
    if let Some(cap) = c.cap_deg {
        if !(cap.is_finite() && cap > 0.0 && cap <= 180.0) {
            return Err(Error::Input(format!(
                "sim tumble: --cap is a half-angle in degrees in (0, 180], got {cap}"
            )));
        }
    }
    if !c
        .mag_misalignment_rad
        .iter()
        .all(|w| w.is_finite() && w.abs() <= std::f64::consts::PI)
    {
        return Err(Error::Input(format!(
            "sim tumble: --mag-misalignment is a rotation vector in radians, each component in [-pi, pi], got {:?}",
            c.mag_misalignment_rad
        )));
    }
    if let Model::Course { .. } = c.model {
        if c.cap_deg.is_some() || c.outliers > 0.0 || c.motion != Motion::Uniform {
            return Err(Error::Input(
                "sim tumble: --model course is the course's generator as it is; --cap, --outliers and --motion need --model realistic".into(),
            ));
        }
    } else if c.profile.mag_ut_per_lsb.is_none() {
        return Err(Error::Input(format!(
            "sim tumble: profile {} has no magnetometer; choose one with a magnetometer (imucal profiles)",
            c.profile.name
        )));
    }
    Ok(())
}

/// Simulates a tumble (see the module docs). Errors: [`Error::Input`] for an invalid
/// configuration.
pub fn generate(c: &Config) -> Result<TumbleData> {
    validate(c)?;
    let mut rng = SimRng::new(c.seed);
    let n = c.samples;
    let (accel_sensor, mag_sensor, poses, field, world_to_body) = match c.model {
        Model::Course { scalar_bias } => {
            let (a, b) = course::distortion(&mut rng);
            let (acc, mag) = course::course_sensors(a, b, scalar_bias);
            let poses: Vec<Pose> = (0..n)
                .map(|_| Pose {
                    rotation: course::orientation(&mut rng),
                    accel_g: [0.0; 3],
                })
                .collect();
            (acc, mag, poses, course::FIELD_UT, true)
        }
        Model::Realistic => {
            let (acc, mag) = sensor::realistic_pair(&mut rng, &c.profile, c.rate_hz, c.field_ut);
            let cap = c.cap_deg.filter(|&d| d < 180.0).map(f64::to_radians);
            let poses = match c.motion {
                Motion::Uniform => motion::uniform_poses(&mut rng, n, cap),
                Motion::Hand => motion::hand_poses(&mut rng, n, c.rate_hz, cap),
            };
            (acc, mag, poses, c.field_ut, false)
        }
    };
    let mount = mat3::mul(
        &crate::rotation::exp(c.mag_misalignment_rad),
        &c.mag_axes.matrix(),
    );
    let mount_t = mat3::transpose(&mount);
    let mut outlier_rng = rng.fork();
    let mut data = TumbleData {
        accel_raw: Vec::with_capacity(n),
        mag_raw: Vec::with_capacity(n),
        time_s: (c.motion == Motion::Hand).then(|| (0..n).map(|k| k as f64 / c.rate_hz).collect()),
        accel_true: Vec::with_capacity(n),
        mag_true: Vec::with_capacity(n),
        outlier: Vec::with_capacity(n),
        saturated: 0,
        accel_sensor,
        mag_sensor,
        truth: Truth::new("tumble", c.seed),
    };
    for pose in &poses {
        let (f_b, h_b) = if world_to_body {
            (
                mat3::mul_vec(&pose.rotation, course::GRAVITY_G),
                mat3::mul_vec(&pose.rotation, field),
            )
        } else {
            let rt = mat3::transpose(&pose.rotation);
            let specific = mat3::sub(pose.accel_g, course::GRAVITY_G);
            (mat3::mul_vec(&rt, specific), mat3::mul_vec(&rt, field))
        };
        let h_b = mat3::mul_vec(&mount_t, h_b);
        let mut f_meas = f_b;
        let mut h_meas = h_b;
        let mut kind = Outlier::None;
        if c.outliers > 0.0 && outlier_rng.uniform() < c.outliers {
            let dir = crate::sim::rotation::uniform_in_cap(&mut outlier_rng, [0.0, 0.0, 1.0], 4.0);
            if outlier_rng.uniform() < 0.5 {
                kind = Outlier::Magnetic;
                h_meas = mat3::add(h_meas, mat3::scale(dir, outlier_rng.range(20.0, 100.0)));
            } else {
                kind = Outlier::Spike;
                f_meas = mat3::add(f_meas, mat3::scale(dir, outlier_rng.range(0.5, 3.0)));
            }
        }
        let (ra, sa) = data.accel_sensor.raw(f_meas, &mut rng);
        let (rm, sm) = data.mag_sensor.raw(h_meas, &mut rng);
        data.saturated += usize::from(sa || sm);
        data.accel_raw.push(ra);
        data.mag_raw.push(rm);
        data.accel_true.push(f_b);
        data.mag_true.push(h_b);
        data.outlier.push(kind);
    }
    let command = describe(c);
    let t = &mut data.truth;
    t.accel = Some(data.accel_sensor.truth_file(&command)?);
    t.mag = Some(data.mag_sensor.truth_file(&command)?);
    t.set("samples", n);
    match c.model {
        Model::Realistic => {
            t.set("model", "realistic");
            t.set("profile", c.profile.name);
            t.set(
                "motion",
                match c.motion {
                    Motion::Uniform => "uniform",
                    Motion::Hand => "hand",
                },
            );
            t.set("rate_hz", c.rate_hz);
            t.set("cap_deg", c.cap_deg);
            t.set("outlier_fraction", c.outliers);
        }
        Model::Course { scalar_bias } => {
            t.set("model", "course");
            t.set("course_scalar_bias", scalar_bias);
        }
    }
    t.set("field_ut", field.to_vec());
    t.set("mag_misalignment_rad", c.mag_misalignment_rad.to_vec());
    t.set("mag_axes", c.mag_axes.to_string());
    t.set("mag_to_accel_rotation", mount.map(|r| r.to_vec()).to_vec());
    t.set("gravity_g", course::GRAVITY_G.to_vec());
    t.set("accel_noise_g", data.accel_sensor.noise_sigma);
    t.set("mag_noise_ut", data.mag_sensor.noise_sigma);
    let count = |k| data.outlier.iter().filter(|&&o| o == k).count();
    let (om, os) = (count(Outlier::Magnetic), count(Outlier::Spike));
    let t = &mut data.truth;
    t.set("outliers_magnetic", om);
    t.set("outliers_spike", os);
    t.set("saturated_samples", data.saturated);
    Ok(data)
}

/// The equivalent command line, recorded in the truth's provenance.
fn describe(c: &Config) -> String {
    let mut s = format!("imucal sim tumble -n {} --seed {}", c.samples, c.seed);
    match c.model {
        Model::Course { scalar_bias } => {
            s += " --model course";
            if scalar_bias {
                s += " --course-scalar-bias";
            }
        }
        Model::Realistic => {
            s += &format!(" --profile {} --rate {}", c.profile.name, c.rate_hz);
            if c.motion == Motion::Hand {
                s += " --motion hand";
            }
            if let Some(cap) = c.cap_deg {
                s += &format!(" --cap {cap}");
            }
            if c.outliers > 0.0 {
                s += &format!(" --outliers {}", c.outliers);
            }
        }
    }
    if c.mag_axes != AxisMap::IDENTITY {
        s += &format!(" --mag-axes {}", c.mag_axes);
    }
    if c.mag_misalignment_rad != [0.0; 3] {
        let [x, y, z] = c.mag_misalignment_rad;
        s += &format!(" --mag-misalignment {x},{y},{z}");
    }
    s
}
