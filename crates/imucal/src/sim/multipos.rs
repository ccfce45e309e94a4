//! `sim multipos`: a multi-position session, the device held still in many orientations and
//! turned by hand between them, read by an accelerometer and a gyroscope of known
//! misalignment, scale and bias (the model of [`crate::multipos`]).
//!
//! Truth, in imu_tk's form `v = T K (r − b)`:
//!
//! * accelerometer `T` upper triangular with off-diagonal entries `N(0, 0.005²)`, `K` the
//!   profile's g per LSB times `1 + N(0, 0.01²)` per axis, bias `N(0, (0.03 g)²)` in LSB;
//! * gyroscope `T` with six off-diagonal entries `N(0, 0.01²)`, `K` the profile's rad/s per
//!   LSB times `1 + N(0, 0.01²)`, bias `N(0, (1 deg/s)²)` in LSB.
//!
//! The session: pose 0 held for `init_still_s`, then for each next pose a motion of
//! `U(move_min_s, move_max_s)` seconds and `still_s` seconds still. The poses' up directions
//! are a Fibonacci spiral over the sphere visited in nearest-neighbour order, each with a
//! heading that wanders by up to ±60° from the last. A motion from `R₀` to `R₁` (body to
//! world, NED) follows `R(τ) = R₀ exp(s(τ) φ) exp(w(τ) ψ)`, with `φ` the rotation vector of
//! `R₀ᵀR₁`, `s` the minimum-jerk profile `10τ³ − 15τ⁴ + 6τ⁵`, and a wobble `w = A sin²(πτ)`
//! (`A ~ N(0, 0.3²)` rad) about a random unit axis `ψ`: a hand's non-planar turn that starts
//! and ends at rest. The body rate is exact, `ω = exp(wψ)ᵀ φ ṡ + ψ ẇ`, and the hand's linear
//! acceleration `N(0, 0.1²)` g per axis times `sin 2πτ` (back at rest at the end) adds to
//! gravity in the specific force `f = Rᵀ(a − g)`, `g = (0, 0, 1)` g. Both sensors add white
//! noise at the profile's density, round to counts and saturate at its range.

use crate::calfile::CalibrationFile;
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::rotation::log;
use crate::sim::motion::tilted;
use crate::sim::rng::SimRng;
use crate::sim::sensor::{self, Quantise, SimSensor};
use crate::sim::truth::Truth;
use crate::sim::{csv, rotation};
use crate::warning::{SaturationRemedy, Warning};

/// Most poses a session may have.
pub const MAX_POSES: usize = 1000;
/// Longest session, samples (both sensors), so memory stays bounded.
pub const MAX_SAMPLES: usize = 20_000_000;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Still poses, including the first.
    pub poses: usize,
    /// Time the first pose is held, s.
    pub init_still_s: f64,
    /// Time each later pose is held, s.
    pub still_s: f64,
    /// Shortest motion between poses, s.
    pub move_min_s: f64,
    /// Longest motion, s.
    pub move_max_s: f64,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Seed of the random stream.
    pub seed: u64,
    /// Resolution, range and noise of both sensors.
    pub profile: Profile,
    /// Noise multiplier (0 for noiseless counts, 1 for the profile's density).
    pub noise: f64,
}

impl Config {
    /// Defaults of `imucal sim multipos`: 30 poses, 30 s initial still period, 3 s per pose,
    /// motions of 1.5 to 3 s, 100 Hz, MPU-9250 noise.
    pub fn new(seed: u64) -> Config {
        Config {
            poses: 30,
            init_still_s: 30.0,
            still_s: 3.0,
            move_min_s: 1.5,
            move_max_s: 3.0,
            rate_hz: 100.0,
            seed,
            profile: *Profile::find("mpu9250").expect("built-in profile"),
            noise: 1.0,
        }
    }
}

/// One sensor's truth in imu_tk's form.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TruthTkb {
    /// `T`, row-major.
    pub t: Mat3,
    /// Diagonal of `K`, output unit per LSB (g for the accelerometer, rad/s for the gyro).
    pub k: Vec3,
    /// Bias, LSB.
    pub b: Vec3,
}

impl TruthTkb {
    fn matrix(&self) -> Mat3 {
        let mut m = self.t;
        for row in &mut m {
            for (c, v) in row.iter_mut().enumerate() {
                *v *= self.k[c];
            }
        }
        m
    }
}

/// A simulated session.
#[derive(Debug, Clone)]
pub struct MultiposData {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Accelerometer counts.
    pub acc: Vec<Vec3>,
    /// Gyroscope counts.
    pub gyro: Vec<Vec3>,
    /// The still intervals as simulated, `[start, end]` s.
    pub still: Vec<[f64; 2]>,
    /// Accelerometer truth (K in g per LSB).
    pub acc_truth: TruthTkb,
    /// Gyroscope truth (K in rad/s per LSB).
    pub gyro_truth: TruthTkb,
    /// Truth file contents.
    pub truth: Truth,
    /// Whether any count saturated.
    pub saturated: bool,
}

impl MultiposData {
    /// The verdict on the simulated session: counts that saturated.
    pub fn warnings(&self) -> Vec<Warning> {
        self.saturated
            .then_some(Warning::SomeSaturated {
                remedy: SaturationRemedy::WiderProfile,
            })
            .into_iter()
            .collect()
    }

    /// The session as one CSV: `t_s,ax,ay,az,gx,gy,gz` (counts).
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::new(&["t_s", "ax", "ay", "az", "gx", "gy", "gz"]);
        for ((t, a), g) in self.time_s.iter().zip(&self.acc).zip(&self.gyro) {
            w.time(*t);
            w.counts(a);
            w.counts(g);
            w.end_row();
        }
        w.finish()
    }
}

fn unit(rng: &mut SimRng) -> Vec3 {
    let g = rng.gaussian3();
    mat3::scale(g, 1.0 / mat3::norm(g).max(1e-300))
}

/// Up directions of `n` poses: a Fibonacci spiral visited in nearest-neighbour order from a
/// random start.
fn directions(rng: &mut SimRng, n: usize) -> Vec<Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let spin = rng.range(0.0, std::f64::consts::TAU);
    let mut left: Vec<Vec3> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64 + spin;
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect();
    let mut out = vec![left.swap_remove((rng.uniform() * n as f64) as usize % n)];
    while !left.is_empty() {
        let last = out[out.len() - 1];
        let (i, _) = left
            .iter()
            .enumerate()
            .map(|(i, d)| (i, mat3::dot(*d, last)))
            .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        out.push(left.swap_remove(i));
    }
    out
}

fn sensor(kind: SensorKind, tkb: &TruthTkb, noise: f64, profile: &Profile) -> Result<SimSensor> {
    // Counts r = (T K)⁻¹ v + b, as a SimSensor with unit 1 per count: D = (T K)⁻¹, o = b.
    let d = mat3::inverse(&tkb.matrix())
        .ok_or_else(|| Error::Degenerate("simulated T K is singular".into()))?;
    Ok(SimSensor {
        kind,
        distortion: d,
        offset: tkb.b,
        noise_sigma: noise,
        unit_per_lsb: 1.0,
        quantise: Quantise::Round,
        saturation: SimSensor::profile_saturation(profile, kind),
        field: 1.0,
    })
}

fn truth_file(
    kind: SensorKind,
    tkb: &TruthTkb,
    unit: &str,
    factor: f64,
    command: &str,
) -> Result<CalibrationFile> {
    let m = tkb.matrix().map(|row| row.map(|v| v * factor));
    let cal = Calibration::new(m, tkb.b, 1.0)
        .map_err(|e| Error::Degenerate(format!("simulated calibration is unusable: {e}")))?;
    Ok(sensor::truth_file(kind, &cal, unit, 1.0, command))
}

/// Generates a session (see the module docs).
///
/// Errors ([`Error::Input`]): fewer than 2 or more than [`MAX_POSES`] poses, non-positive or
/// non-finite durations, a rate outside [`crate::io::RATE_HZ`], motions whose longest is shorter than the shortest, a
/// session longer than [`MAX_SAMPLES`] samples, a profile without a gyro or accel scale.
pub fn generate(c: &Config) -> Result<MultiposData> {
    if !(2..=MAX_POSES).contains(&c.poses) {
        return Err(Error::Input(format!(
            "poses {} must be from 2 to {MAX_POSES}",
            c.poses
        )));
    }
    crate::io::check_rate("sim multipos: --rate", c.rate_hz)?;
    let pos = |x: f64| x.is_finite() && x > 0.0;
    let motions_ok = c.move_max_s.is_finite() && c.move_max_s >= c.move_min_s;
    let durations_ok = pos(c.init_still_s) && pos(c.still_s) && pos(c.move_min_s);
    if !(durations_ok && motions_ok && c.noise.is_finite() && c.noise >= 0.0) {
        return Err(Error::Input(
            "durations must be positive numbers (the longest motion at least the shortest), \
             the noise multiplier zero or more"
                .into(),
        ));
    }
    let total_s = c.init_still_s + (c.poses - 1) as f64 * (c.still_s + c.move_max_s);
    if total_s * c.rate_hz > MAX_SAMPLES as f64 {
        return Err(Error::Input(format!(
            "the session would hold up to {:.0} samples, more than {MAX_SAMPLES}; lower the \
             poses, durations or rate",
            total_s * c.rate_hz
        )));
    }
    let p = &c.profile;
    let acc_unit = p
        .unit_per_lsb(SensorKind::Accel)
        .ok_or_else(|| Error::Input(format!("profile {} has no accelerometer scale", p.name)))?;
    let gyro_unit = p
        .unit_per_lsb(SensorKind::Gyro)
        .ok_or_else(|| Error::Input(format!("profile {} has no gyroscope scale", p.name)))?
        .to_radians();
    let mut rng = SimRng::new(c.seed);
    let acc_truth = TruthTkb {
        t: [
            [1.0, 0.005 * rng.gaussian(), 0.005 * rng.gaussian()],
            [0.0, 1.0, 0.005 * rng.gaussian()],
            [0.0, 0.0, 1.0],
        ],
        k: std::array::from_fn(|_| acc_unit * (1.0 + 0.01 * rng.gaussian())),
        b: std::array::from_fn(|_| 0.03 * rng.gaussian() / acc_unit),
    };
    let mut off = || 0.01 * rng.gaussian();
    let gyro_truth = TruthTkb {
        t: [
            [1.0, off(), off()],
            [off(), 1.0, off()],
            [off(), off(), 1.0],
        ],
        k: std::array::from_fn(|_| gyro_unit * (1.0 + 0.01 * rng.gaussian())),
        b: std::array::from_fn(|_| rng.gaussian().to_radians() / gyro_unit),
    };
    // Noise per sample, in the sensors' output units (g, rad/s), made counts by T K's inverse.
    let acc_sigma = c.noise * p.accel_noise_ug_per_rthz * 1e-6 * c.rate_hz.sqrt();
    let gyro_sigma = c.noise * p.gyro_noise_dps_per_rthz.to_radians() * c.rate_hz.sqrt();
    let acc_sensor = sensor(SensorKind::Accel, &acc_truth, 0.0, p)?;
    let gyro_sensor = sensor(SensorKind::Gyro, &gyro_truth, 0.0, p)?;
    let ups = directions(&mut rng, c.poses);
    let mut yaw = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
    let rots: Vec<Mat3> = ups
        .iter()
        .map(|u| {
            yaw += rng.range(-1.0, 1.0) * 60f64.to_radians();
            tilted(*u, yaw)
        })
        .collect();
    let dt = 1.0 / c.rate_hz;
    let mut time_s = Vec::new();
    let mut acc = Vec::new();
    let mut gyro = Vec::new();
    let mut still = Vec::new();
    let mut saturated = false;
    let gravity: Vec3 = [0.0, 0.0, 1.0];
    let mut emit = |r: &Mat3, w: Vec3, a_world: Vec3, rng: &mut SimRng| {
        let f = mat3::mul_vec(&mat3::transpose(r), mat3::sub(a_world, gravity));
        let f = mat3::add(f, mat3::scale(rng.gaussian3(), acc_sigma));
        let w = mat3::add(w, mat3::scale(rng.gaussian3(), gyro_sigma));
        let (ra, sa) = acc_sensor.raw(f, rng);
        let (rg, sg) = gyro_sensor.raw(w, rng);
        saturated |= sa || sg;
        time_s.push(acc.len() as f64 * dt);
        acc.push(ra);
        gyro.push(rg);
    };
    let hold = |n: usize,
                r: &Mat3,
                rng: &mut SimRng,
                emit: &mut dyn FnMut(&Mat3, Vec3, Vec3, &mut SimRng)| {
        for _ in 0..n {
            emit(r, [0.0; 3], [0.0; 3], rng);
        }
    };
    let start = 0usize;
    let n0 = (c.init_still_s * c.rate_hz).round().max(1.0) as usize;
    hold(n0, &rots[0], &mut rng, &mut emit);
    still.push([start as f64 * dt, (n0 - 1) as f64 * dt]);
    let mut count = n0;
    for j in 1..c.poses {
        let (r0, r1) = (rots[j - 1], rots[j]);
        let phi = log(&mat3::mul(&mat3::transpose(&r0), &r1));
        let psi = unit(&mut rng);
        let amp = 0.3 * rng.gaussian();
        let lin: Vec3 = std::array::from_fn(|_| 0.1 * rng.gaussian());
        let dur = rng.range(c.move_min_s, c.move_max_s);
        let n = (dur * c.rate_hz).round().max(2.0) as usize;
        let big_t = n as f64 * dt;
        for i in 1..=n {
            let tau = i as f64 / n as f64;
            let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            let sd = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / big_t;
            let (sn, cs) = (std::f64::consts::PI * tau).sin_cos();
            let w = amp * sn * sn;
            let wd = amp * 2.0 * sn * cs * std::f64::consts::PI / big_t;
            let b = rotation::exp(mat3::scale(psi, w));
            let r = mat3::mul(&mat3::mul(&r0, &rotation::exp(mat3::scale(phi, s))), &b);
            let omega = mat3::add(
                mat3::mul_vec(&mat3::transpose(&b), mat3::scale(phi, sd)),
                mat3::scale(psi, wd),
            );
            let a = mat3::scale(lin, (std::f64::consts::TAU * tau).sin());
            emit(&r, omega, a, &mut rng);
        }
        count += n;
        let ns = (c.still_s * c.rate_hz).round().max(1.0) as usize;
        // The motion's last sample is already at rest in the new pose.
        let r_end = mat3::mul(&r0, &rotation::exp(phi));
        hold(ns, &r_end, &mut rng, &mut emit);
        still.push([count as f64 * dt, (count + ns - 1) as f64 * dt]);
        count += ns;
    }
    let command = format!(
        "imucal sim multipos --poses {} --init-still {} --still {} --move-min {} --move-max {} \
         --rate {} --seed {} --profile {} --noise {}",
        c.poses,
        c.init_still_s,
        c.still_s,
        c.move_min_s,
        c.move_max_s,
        c.rate_hz,
        c.seed,
        p.name,
        c.noise
    );
    let mut truth = Truth::new("multipos", c.seed);
    truth.accel = Some(truth_file(
        SensorKind::Accel,
        &acc_truth,
        "g",
        1.0,
        &command,
    )?);
    truth.gyro = Some(truth_file(
        SensorKind::Gyro,
        &gyro_truth,
        "deg/s",
        180.0 / std::f64::consts::PI,
        &command,
    )?);
    let json = |v: &TruthTkb| serde_json::to_value(v).expect("truth serialises");
    truth.set("accel_tkb_g", json(&acc_truth));
    truth.set("gyro_tkb_rad_s", json(&gyro_truth));
    truth.set(
        "still_intervals_s",
        serde_json::to_value(&still).expect("serialises"),
    );
    truth.set("poses", c.poses);
    truth.set("rate_hz", c.rate_hz);
    truth.set("profile", p.name);
    truth.set("accel_noise_g", acc_sigma);
    truth.set("gyro_noise_rad_s", gyro_sigma);
    Ok(MultiposData {
        time_s,
        acc,
        gyro,
        still,
        acc_truth,
        gyro_truth,
        truth,
        saturated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Noiseless: integrating the simulated rate over each motion carries the first pose's
    /// up direction onto the next's (the trajectory and its rate agree).
    #[test]
    fn rate_matches_the_trajectory() {
        let mut c = Config::new(3);
        c.poses = 6;
        c.init_still_s = 1.0;
        c.noise = 0.0;
        let d = generate(&c).unwrap();
        let tk = d.gyro_truth.matrix();
        let rates: Vec<Vec3> = d
            .gyro
            .iter()
            .map(|r| mat3::mul_vec(&tk, mat3::sub(*r, d.gyro_truth.b)))
            .collect();
        let ak = d.acc_truth.matrix();
        let up = |i: usize| {
            let a = mat3::mul_vec(&ak, mat3::sub(d.acc[i], d.acc_truth.b));
            mat3::scale(a, 1.0 / mat3::norm(a))
        };
        for w in d.still.windows(2) {
            let i0 = (w[0][1] * c.rate_hz).round() as usize;
            let i1 = (w[1][0] * c.rate_hz).round() as usize;
            let steps = vec![1.0 / c.rate_hz; i1 - i0];
            let carried = crate::multipos::gyro::carry(&rates[i0..=i1], &steps, up(i0));
            let err = crate::multipos::gyro::angle_deg(carried, up(i1));
            // Counts are rounded: 1 LSB of rate is 0.0076 deg/s.
            assert!(err < 0.05, "{err} deg");
        }
    }
}
