//! The built-in lab: every step on simulated data with fixed seeds, all in memory, each
//! recovered figure checked against the simulator's truth.

use crate::compare::compare;
use crate::core::SensorKind;
use crate::fit::ellipse::EllipseMethod;
use crate::lab::steps::{self, TurnLog};
use crate::lab::{beside, Lab};
use crate::profile::Profile;
use crate::sim::rng::SimRng;
use crate::sim::{gyro as simgyro, six_position, tumble as simtumble, turns as simturns};
use crate::Result;

/// The true ellipse of the built-in 2-D step: centre, semi-axes, angle (deg), noise, all µT.
pub const ELLIPSE_TRUTH: EllipseTruth = EllipseTruth {
    x0: 12.0,
    y0: -7.5,
    a: 32.0,
    b: 21.0,
    angle_deg: 25.0,
    noise: 0.3,
    samples: 400,
};

/// The true gyro bias of the built-in still, hour and turn logs, deg/s.
pub const GYRO_BIAS_DPS: [f64; 3] = [0.8, -1.2, 0.45];

/// A known ellipse with noise (the built-in 2-D data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipseTruth {
    /// Centre x, µT.
    pub x0: f64,
    /// Centre y, µT.
    pub y0: f64,
    /// Semi-major axis, µT.
    pub a: f64,
    /// Semi-minor axis, µT.
    pub b: f64,
    /// Angle of the major axis from x, degrees.
    pub angle_deg: f64,
    /// Gaussian noise per coordinate, µT.
    pub noise: f64,
    /// Number of points.
    pub samples: usize,
}

impl EllipseTruth {
    /// Points evenly spread in angle around the ellipse, with Gaussian noise (seeded).
    pub fn points(&self, seed: u64) -> Vec<[f64; 2]> {
        let mut rng = SimRng::new(seed);
        let (s, c) = self.angle_deg.to_radians().sin_cos();
        (0..self.samples)
            .map(|i| {
                let t = std::f64::consts::TAU * (i as f64 + rng.uniform()) / self.samples as f64;
                let (u, v) = (self.a * t.cos(), self.b * t.sin());
                [
                    self.x0 + c * u - s * v + self.noise * rng.gaussian(),
                    self.y0 + s * u + c * v + self.noise * rng.gaussian(),
                ]
            })
            .collect()
    }
}

/// Runs the built-in lab; `progress(step)` is called, on the calling thread, as the steps
/// start.
///
/// The steps run on two threads (one on a machine of one core; see `lab::beside`): the gyro
/// steps (whose hour-long log is the longest simulation) on the calling one; the ellipse,
/// six-position and tumble steps on another, which then renders its figure files until the
/// gyro steps end. A manifest run ([`super::data::run`]) is scheduled the same way.
pub fn run(progress: &mut dyn FnMut(&str)) -> Result<Lab> {
    let mut lab = Lab::new("built-in simulated data (fixed seeds)");
    let profile = *Profile::find("icm20948")
        .ok_or_else(|| crate::Error::Input("the built-in profile icm20948 is missing".into()))?;
    progress("ellipse");
    let ([planar, tumbles], (gyro, allan)) = beside(
        super::output::cores(),
        || gyro_steps(profile, progress),
        || {
            let mut planar = Lab::part();
            ellipse_step(&mut planar);
            six_position_steps(&mut planar);
            let mut tumbles = Lab::part();
            tumble_steps(&mut tumbles);
            [planar, tumbles]
        },
    );
    lab.append(planar);
    lab.append(gyro);
    lab.append(tumbles);
    lab.append(allan);
    lab.finish();
    Ok(lab)
}

/// The 2-D ellipse step.
fn ellipse_step(lab: &mut Lab) {
    lab.run_step("ellipse", |lab| {
        let e = ELLIPSE_TRUTH;
        let pts = e.points(11);
        let r = (e.a * e.b).sqrt();
        // The simulated ellipse is rotated: the general conic fit, not the axis-aligned one.
        let fit = steps::ellipse(lab, &pts, r, "µT", EllipseMethod::General)?;
        let tol = 4.0 * e.noise / (e.samples as f64).sqrt() * 3.0;
        lab.check("ellipse.x0", fit.x0, e.x0, tol, "µT");
        lab.check("ellipse.y0", fit.y0, e.y0, tol, "µT");
        lab.check("ellipse.a", fit.a * r, e.a, tol, "µT");
        lab.check("ellipse.b", fit.b * r, e.b, tol, "µT");
        let da = (fit.angle_deg - e.angle_deg + 90.0).rem_euclid(180.0) - 90.0;
        lab.check("ellipse.angle_deg (error)", da, 0.0, 0.5, "deg");
        Ok(())
    });
}

/// The six-position accelerometer and magnetometer steps.
fn six_position_steps(lab: &mut Lab) {
    let six = lab.timed("six_position (simulation)", || {
        six_position::generate(&six_position::Config::new(21))
    });
    match six {
        Ok(six) => {
            for kind in [SensorKind::Accel, SensorKind::Mag] {
                let step = format!("six_position.{}", kind.name());
                lab.run_step(&step, |lab| {
                    let sensor = if kind == SensorKind::Accel {
                        &six.accel_sensor
                    } else {
                        &six.mag_sensor
                    };
                    let s = sensor.unit_per_lsb;
                    let mut plus: [Vec<f64>; 3] = Default::default();
                    let mut minus: [Vec<f64>; 3] = Default::default();
                    for p in six.positions.iter().filter(|p| p.sensor == kind) {
                        let raw = if kind == SensorKind::Accel {
                            &p.accel_raw
                        } else {
                            &p.mag_raw
                        };
                        let vals = raw.iter().map(|v| v[p.axis] * s);
                        if p.sign > 0.0 {
                            plus[p.axis].extend(vals);
                        } else {
                            minus[p.axis].extend(vals);
                        }
                    }
                    let file = steps::six_position(
                        lab,
                        kind,
                        [&plus[0], &plus[1], &plus[2]],
                        [&minus[0], &minus[1], &minus[2]],
                        Some(sensor.field),
                        s,
                        None,
                    )?;
                    if let Some(t) = six.truth.sensor(kind) {
                        let c = compare(t, &file)?;
                        let name = format!("naive.{}.compare", kind.name());
                        lab.value(
                            &format!("{name}.max_angle_error_no_rotation_deg"),
                            c.max_angle_error_no_rotation_deg,
                        );
                        lab.value(&format!("{name}.rms_norm_error"), c.rms_norm_error);
                        // Naive ignores cross-axis terms (soft iron), so its tolerance is wider for mag.
                        let tol = if kind == SensorKind::Accel {
                            0.02
                        } else {
                            0.05
                        };
                        lab.check(
                            &format!("{name}.rms_norm_error"),
                            c.rms_norm_error,
                            0.0,
                            tol,
                            "fraction of field",
                        );
                    }
                    Ok(())
                });
            }
        }
        Err(e) => lab.fail(
            "six_position",
            crate::lab::Failure::of(&e),
            &format!("simulating: {e}"),
        ),
    }
}

/// The gyro bias, drift and turn steps, then (in a part of its own, as the report prints it
/// after the tumbles) the Allan deviation of the hour-long log.
fn gyro_steps(profile: Profile, progress: &mut dyn FnMut(&str)) -> (Lab, Lab) {
    let mut gyro = Lab::part();
    let lab = &mut gyro;
    progress("gyro_bias");
    let still = simgyro::Config {
        bias_dps: Some(GYRO_BIAS_DPS),
        ..simgyro::Config::new(10.0, 50.0, 31)
    };
    let mut bias = None;
    lab.run_step("gyro_bias", |lab| {
        let d = simgyro::generate(&still)?;
        let s = 1.0 / profile.gyro_lsb_per_dps;
        let rate: Vec<[f64; 3]> = d.raw.iter().map(|v| v.map(|x| x * s)).collect();
        let est = steps::gyro_bias(
            lab,
            "built-in still (10 s)",
            &rate,
            &d.time_s,
            Some(&profile),
        )?;
        for k in 0..3 {
            let tol = 5.0 * est.std_error[k] + still.bias_instability;
            lab.check(
                &format!("gyro.bias.{}", ["x", "y", "z"][k]),
                est.bias[k],
                GYRO_BIAS_DPS[k],
                tol,
                "deg/s",
            );
        }
        bias = Some(est.bias);
        Ok(())
    });
    let bias = bias.unwrap_or(GYRO_BIAS_DPS);

    progress("gyro_drift");
    let hour = simgyro::Config {
        bias_dps: Some(GYRO_BIAS_DPS),
        ..simgyro::Config::new(3600.0, 50.0, 32)
    };
    let mut hour_rate = None;
    lab.run_step("gyro_drift", |lab| {
        let d = simgyro::generate(&hour)?;
        let s = 1.0 / profile.gyro_lsb_per_dps;
        let rate: Vec<[f64; 3]> = d.raw.iter().map(|v| v.map(|x| x * s)).collect();
        let dr = steps::gyro_drift(lab, "built-in hour (50 Hz)", &rate, &d.time_s, bias)?;
        // The expected final angle: the integral of the true bias left after removing ours.
        let dt = 1.0 / hour.rate_hz;
        let arw = hour.arw.unwrap_or(profile.gyro_noise_dps_per_rthz);
        for k in 0..3 {
            let expect: f64 = d.bias_true.iter().map(|b| (b[k] - bias[k]) * dt).sum();
            let tol = 4.0 * arw * hour.duration_s.sqrt() + 0.5;
            lab.check(
                &format!("gyro.drift.final_angle.{}", ["x", "y", "z"][k]),
                dr.final_angle[k],
                expect,
                tol,
                "deg",
            );
        }
        hour_rate = Some(rate);
        Ok(())
    });

    progress("gyro_turns");
    lab.run_step("gyro_turns", |lab| {
        let mut sims = Vec::new();
        for axis in 0..3 {
            let c = simturns::Config {
                axis,
                bias_dps: Some(GYRO_BIAS_DPS),
                ..simturns::Config::new(41 + axis as u64)
            };
            sims.push(simturns::generate(&c)?);
        }
        let s = 1.0 / profile.gyro_lsb_per_dps;
        let rates: Vec<Vec<[f64; 3]>> = sims
            .iter()
            .map(|d| d.raw.iter().map(|v| v.map(|x| x * s)).collect())
            .collect();
        let mut logs = Vec::new();
        for (axis, d) in sims.iter().enumerate() {
            // Split the log between the + and the − turn.
            let cut = (d.segments[0].1 + d.segments[1].0) / 2;
            logs.push(TurnLog {
                axis,
                logs: vec![
                    (
                        format!("built-in turn {} +180", ["x", "y", "z"][axis]),
                        &rates[axis][..cut],
                        &d.time_s[..cut],
                        180.0,
                    ),
                    (
                        format!("built-in turn {} -180", ["x", "y", "z"][axis]),
                        &rates[axis][cut..],
                        &d.time_s[cut..],
                        -180.0,
                    ),
                ],
            });
        }
        let sf = steps::gyro_turns(lab, &logs, bias, 180.0)?;
        for (axis, f) in sf {
            let truth = sims[axis]
                .truth
                .parameters
                .get("scale_factor")
                .and_then(|v| v.get(axis))
                .and_then(|v| v.as_f64())
                .unwrap_or(f64::NAN);
            lab.check(
                &format!("gyro.turns.{}.scale_factor", ["x", "y", "z"][axis]),
                f,
                truth,
                0.002,
                "",
            );
        }
        Ok(())
    });

    let mut allan = Lab::part();
    let lab = &mut allan;
    progress("allan");
    if let Some(rate) = hour_rate {
        lab.run_step("allan", |lab| {
            let p = steps::allan(lab, &rate, hour.rate_hz, Some(&profile))?;
            let arw = hour.arw.unwrap_or(profile.gyro_noise_dps_per_rthz);
            for k in 0..3 {
                let ax = ["x", "y", "z"][k];
                lab.check(
                    &format!("allan.noise.arw.{ax}"),
                    p[0][k],
                    arw,
                    0.15 * arw,
                    "deg/s/sqrt(Hz)",
                );
                if p[1][k].is_finite() {
                    lab.check(
                        &format!("allan.noise.bias_instability.{ax}"),
                        p[1][k],
                        hour.bias_instability,
                        0.6 * hour.bias_instability,
                        "deg/s",
                    );
                }
            }
            Ok(())
        });
    } else {
        lab.fail(
            "allan",
            crate::lab::Failure::Data,
            "the hour-long drift log could not be simulated",
        );
    }
    (gyro, allan)
}

/// The course and hand-held tumbles, accelerometer and magnetometer each.
fn tumble_steps(lab: &mut Lab) {
    for (prefix, cfg, angle_tol, norm_tol) in [
        (
            "tumble",
            simtumble::Config {
                model: simtumble::Model::Course { scalar_bias: false },
                ..simtumble::Config::new(5000, 51)
            },
            1.5,
            0.01,
        ),
        (
            "real",
            simtumble::Config {
                motion: simtumble::Motion::Hand,
                ..simtumble::Config::new(3000, 52)
            },
            3.0,
            0.05,
        ),
    ] {
        match lab.timed(&format!("{prefix} (simulation)"), || {
            simtumble::generate(&cfg)
        }) {
            Ok(d) => {
                for kind in [SensorKind::Accel, SensorKind::Mag] {
                    let (sensor, raw) = if kind == SensorKind::Accel {
                        (&d.accel_sensor, &d.accel_raw)
                    } else {
                        (&d.mag_sensor, &d.mag_raw)
                    };
                    let p = if kind == SensorKind::Accel {
                        prefix.to_string()
                    } else {
                        format!("{prefix}_mag")
                    };
                    lab.run_step(&p.clone(), |lab| {
                        let s = sensor.unit_per_lsb;
                        let x: Vec<[f64; 3]> = raw.iter().map(|v| v.map(|c| c * s)).collect();
                        let r = steps::tumble(lab, &p, kind, &x, Some(sensor.field), s, None)?;
                        if let Some(t) = d.truth.sensor(kind) {
                            for (name, file) in [("naive", &r.naive), ("ls", &r.ls)] {
                                let c = compare(t, file)?;
                                let n = format!("{p}.{name}.compare");
                                lab.value(
                                    &format!("{n}.max_angle_error_deg"),
                                    c.max_angle_error_deg,
                                );
                                lab.value(&format!("{n}.offset_error"), c.offset_error);
                                lab.value(&format!("{n}.rms_norm_error"), c.rms_norm_error);
                                lab.value(&format!("{n}.max_norm_error"), c.max_norm_error);
                                if name == "ls" {
                                    lab.check(
                                        &format!("{n}.max_angle_error_deg"),
                                        c.max_angle_error_deg,
                                        0.0,
                                        angle_tol,
                                        "deg",
                                    );
                                    lab.check(
                                        &format!("{n}.rms_norm_error"),
                                        c.rms_norm_error,
                                        0.0,
                                        norm_tol,
                                        "fraction of field",
                                    );
                                }
                            }
                            lab.check_difference(
                                &format!("{p}.ls_minus_naive.norm_after.rms_error"),
                                &format!("{p}.ls.norm_after.rms_error"),
                                &format!("{p}.naive.norm_after.rms_error"),
                                0.0,
                                sensor_unit(kind),
                            );
                        }
                        Ok(())
                    });
                }
            }
            Err(e) => lab.fail(
                prefix,
                crate::lab::Failure::of(&e),
                &format!("simulating: {e}"),
            ),
        }
    }
}

fn sensor_unit(kind: SensorKind) -> &'static str {
    Profile::unit(kind)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_points_lie_on_the_true_ellipse() {
        let e = EllipseTruth {
            noise: 0.0,
            ..ELLIPSE_TRUTH
        };
        let (s, c) = e.angle_deg.to_radians().sin_cos();
        for p in e.points(3) {
            let (dx, dy) = (p[0] - e.x0, p[1] - e.y0);
            let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
            let q = (u / e.a).powi(2) + (v / e.b).powi(2);
            assert!((q - 1.0).abs() < 1e-12, "{q}");
        }
        assert_eq!(e.points(3), e.points(3));
        assert_ne!(ELLIPSE_TRUTH.points(3), ELLIPSE_TRUTH.points(4));
    }
}
