//! A live tumble session's state: every sample (for the final fit), a bounded view, the
//! region counts and MotionCal's sums under the current calibration, the running fit, and
//! the judgement of `--until good` ([`Session::tick`] makes each [`Snapshot`]).

use super::event::{Criterion, FitView, GyroBiasView, Mode, Snapshot, State};
use super::gyro_bias;
use super::motioncal::MotionCalSums;
use super::refit::{thin, Outcome, Refitter};
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::fit::coverage::MAX_GAP_SHARE;
use crate::fit::ellipsoid::{
    self, EllipsoidFit, FitOptions, MAX_RELATIVE_STD, MAX_RESIDUAL_OVER_NOISE,
};
use crate::sphere::{region_centre, REGIONS};

/// The most samples a session keeps for its final fit (24 bytes each: 24 MB; 2.8 hours at
/// 100 Hz). Reaching it ends the session as `--until samples:N` does; the raw recording
/// keeps every line regardless.
pub const MAX_SAMPLES: usize = 1_000_000;

/// The most points of the view ([`Session::view`]): an evenly thinned set.
pub const VIEW_POINTS: usize = 2000;

/// The empty regions name a missing side when the mean of their centre directions is at
/// least this long (as long as a hemisphere's: they lean to one side).
pub const MISSING_CLUSTER: f64 = 0.5;

/// Seconds of session time between two running fits.
pub const REFIT_INTERVAL_S: f64 = 1.0;

/// When a session ends by itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Until {
    /// When every criterion is met (`--until good`).
    Good,
    /// After this many samples (`--until samples:N`).
    Samples(u64),
}

/// What a session calibrates and when it ends.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    /// The sensor: accelerometer or magnetometer.
    pub sensor: SensorKind,
    /// The unit of calibrated values (`uT`, `g`, or the input's unit; written `uT` for
    /// `µT` in the snapshot).
    pub unit: String,
    /// `imucal fit`'s options, for the running and the final fit.
    pub fit: FitOptions,
    /// A component at or beyond this (input units) is saturated; `None`: not counted.
    pub saturation: Option<f64>,
    /// Refit in a background thread (false: on the calling thread, deterministic).
    pub background: bool,
    /// When the session ends by itself.
    pub until: Until,
    /// End after this many seconds of session time if not ended before.
    pub timeout_s: Option<f64>,
}

/// A live tumble session.
pub struct Session {
    opts: SessionOptions,
    all: Vec<Vec3>,
    view: Vec<Vec3>,
    view_step: usize,
    sums: MotionCalSums,
    /// The calibration the sums were made with: `M`, `b`.
    cal: (Mat3, Vec3),
    fit: Option<EllipsoidFit>,
    refusal: Option<String>,
    refitter: Refitter,
    last_submit_s: Option<f64>,
    saturated: u64,
    bad_lines: u64,
    state: State,
    guide: Guide,
}

/// How a session guides: the tumble's sphere, or a still mode's own judgement.
#[derive(Debug, Clone, Copy)]
enum Guide {
    Tumble,
    /// `max_se`: the limit of the bias's standard error, input rate unit.
    GyroBias {
        max_se: f64,
    },
}

const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Session {
    /// A session with no samples yet.
    pub fn new(opts: SessionOptions) -> Session {
        Session {
            refitter: Refitter::new(opts.fit, opts.background),
            opts,
            all: Vec::new(),
            view: Vec::new(),
            view_step: 1,
            sums: MotionCalSums::new(1.0),
            cal: (IDENTITY, [0.0; 3]),
            fit: None,
            refusal: None,
            last_submit_s: None,
            saturated: 0,
            bad_lines: 0,
            state: State::Collecting,
            guide: Guide::Tumble,
        }
    }

    /// A gyro-bias session (`--mode gyro-bias`): the samples are gyro rates; it is good
    /// when they are still and the largest standard error of the bias is at most `max_se`
    /// (input rate unit; see [`crate::live::gyro_bias`]). No running fit is made.
    pub fn gyro_bias(opts: SessionOptions, max_se: f64) -> Session {
        Session {
            guide: Guide::GyroBias { max_se },
            ..Session::new(opts)
        }
    }

    /// The session's mode.
    pub fn mode(&self) -> Mode {
        match self.guide {
            Guide::Tumble => Mode::Tumble,
            Guide::GyroBias { .. } => Mode::GyroBias,
        }
    }

    /// Takes one sample (input units); ignored once the session has ended or holds
    /// [`MAX_SAMPLES`].
    pub fn push(&mut self, v: Vec3) {
        if self.state != State::Collecting || self.all.len() >= MAX_SAMPLES {
            return;
        }
        if self
            .opts
            .saturation
            .is_some_and(|l| v.iter().any(|c| c.abs() >= l))
        {
            self.saturated += 1;
        }
        if self.all.len().is_multiple_of(self.view_step) {
            self.view.push(v);
            if self.view.len() > VIEW_POINTS {
                self.view = self.view.iter().step_by(2).copied().collect();
                self.view_step *= 2;
            }
        }
        self.all.push(v);
        self.sums.add(self.calibrate(v));
    }

    /// Sets the count of lines the input refused.
    pub fn set_bad_lines(&mut self, n: u64) {
        self.bad_lines = n;
    }

    /// Every sample taken (input units), for the final fit.
    pub fn samples(&self) -> &[Vec3] {
        &self.all
    }

    /// Where the session is.
    pub fn state(&self) -> State {
        self.state
    }

    /// Ends the session in `state` (stopped, timeout) unless it has ended already.
    pub fn end(&mut self, state: State) {
        if self.state == State::Collecting {
            self.state = state;
        }
    }

    /// The final fit: `imucal fit`'s method on every sample.
    pub fn final_fit(&self) -> Result<EllipsoidFit> {
        ellipsoid::fit(&self.all, &self.opts.fit)
    }

    /// The view: at most [`VIEW_POINTS`] raw samples (every `k`-th, `k` a power of two),
    /// and the same calibrated by the running fit (empty before the first fit).
    pub fn view(&self) -> (Vec<Vec3>, Vec<Vec3>) {
        let cal = match &self.fit {
            Some(_) => self.view.iter().map(|v| self.calibrate(*v)).collect(),
            None => Vec::new(),
        };
        (self.view.clone(), cal)
    }

    fn calibrate(&self, v: Vec3) -> Vec3 {
        mat3::mul_vec(&self.cal.0, mat3::sub(v, self.cal.1))
    }

    /// Recounts the regions and MotionCal's sums under the running fit's calibration, or
    /// before the first fit about the samples' min/max midrange.
    fn recount(&mut self) {
        let (cal, field) = match &self.fit {
            Some(f) => ((f.matrix, f.offset), f.field),
            None => {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for v in &self.all {
                    for k in 0..3 {
                        lo[k] = lo[k].min(v[k]);
                        hi[k] = hi[k].max(v[k]);
                    }
                }
                let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
                let mean = self
                    .all
                    .iter()
                    .map(|v| mat3::norm(mat3::sub(*v, centre)))
                    .sum::<f64>()
                    / self.all.len().max(1) as f64;
                ((IDENTITY, centre), mean)
            }
        };
        self.cal = cal;
        self.sums = MotionCalSums::new(field);
        for k in 0..self.all.len() {
            let c = self.calibrate(self.all[k]);
            self.sums.add(c);
        }
    }

    fn take(&mut self, outcome: Outcome) {
        match outcome {
            Ok(f) => {
                self.fit = Some(f);
                self.refusal = None;
            }
            Err(why) => self.refusal = Some(why),
        }
        self.recount();
    }

    /// Takes a finished running fit, starts the next one when due (every
    /// [`REFIT_INTERVAL_S`] of session time `t_s`), judges the criteria and returns the
    /// update.
    pub fn tick(&mut self, t_s: f64) -> Snapshot {
        if let Guide::GyroBias { max_se } = self.guide {
            return self.tick_gyro_bias(t_s, max_se);
        }
        if let Some(o) = self.refitter.poll() {
            self.take(o);
        } else if self.fit.is_none() {
            self.recount();
        }
        let due = self
            .last_submit_s
            .is_none_or(|last| t_s - last >= REFIT_INTERVAL_S);
        if due && !self.refitter.busy() && self.all.len() >= 20 && self.state == State::Collecting {
            self.last_submit_s = Some(t_s);
            self.refitter.submit(thin(&self.all));
            if let Some(o) = self.refitter.poll() {
                self.take(o);
            }
        }
        let criteria = self.criteria();
        self.judge_end(&criteria, t_s);
        let regions = self.sums.regions().to_vec();
        let empty = regions.iter().filter(|c| **c == 0).count();
        let missing = self.missing(&regions);
        Snapshot {
            t_s,
            mode: Mode::Tumble,
            sensor: self.opts.sensor.name(),
            unit: self.opts.unit.replace('µ', "u"),
            state: self.state,
            samples: self.all.len() as u64,
            bad_lines: self.bad_lines,
            saturated: self.saturated,
            gaps_percent: 100.0 * empty as f64 / REGIONS as f64,
            motioncal: self.sums.figures(),
            fit: self.fit.as_ref().map(|f| FitView {
                residual_percent: 100.0 * f.residual_rms / f.field,
                max_relative_std: f.relative_std,
                determinacy: match &self.refusal {
                    Some(why) => format!("not determined on the latest samples: {why}"),
                    None => determinacy_words(f.relative_std),
                },
                offset: f.offset,
                matrix: f.matrix,
            }),
            advice: self.advice(&criteria, missing.as_deref(), empty),
            criteria,
            missing,
            regions,
            poses: None,
            gyro_bias: None,
        }
    }

    /// Ends the session when every criterion is met (`--until good`), at `--until
    /// samples:N` or [`MAX_SAMPLES`], or at `--timeout`.
    fn judge_end(&mut self, criteria: &[Criterion], t_s: f64) {
        if self.state == State::Collecting {
            let n = self.all.len() as u64;
            if criteria.iter().all(|c| c.met) && self.opts.until == Until::Good {
                self.state = State::Good;
            } else if matches!(self.opts.until, Until::Samples(m) if n >= m)
                || self.all.len() >= MAX_SAMPLES
            {
                self.state = State::Samples;
            } else if self.opts.timeout_s.is_some_and(|t| t_s >= t) {
                self.state = State::Timeout;
            }
        }
    }

    /// A gyro-bias update: the bias and the still judgement of every sample so far. The
    /// tumble's fields describe no sphere here: `gaps_percent` 100, `regions` and `fit`
    /// empty, MotionCal's figures those of no samples.
    fn tick_gyro_bias(&mut self, t_s: f64, max_se: f64) -> Snapshot {
        let judged = gyro_bias::judge(&self.all);
        let criteria = gyro_bias::criteria(judged.as_ref(), max_se);
        self.judge_end(&criteria, t_s);
        let unit = self.opts.unit.replace('µ', "u");
        Snapshot {
            t_s,
            mode: Mode::GyroBias,
            sensor: SensorKind::Gyro.name(),
            state: self.state,
            samples: self.all.len() as u64,
            bad_lines: self.bad_lines,
            saturated: self.saturated,
            gaps_percent: 100.0,
            regions: Vec::new(),
            motioncal: MotionCalSums::new(1.0).figures(),
            fit: None,
            advice: gyro_bias::advice(judged.as_ref(), self.all.len(), max_se, &unit),
            criteria,
            missing: None,
            poses: None,
            gyro_bias: judged.map(|(e, s)| GyroBiasView {
                bias: e.bias,
                std: e.std,
                std_error: e.std_error,
                max_std_error: max_se,
                still: s.still,
            }),
            unit,
        }
    }

    /// The side of the sensor the empty regions lie on: the sensor axis nearest to the mean
    /// of their centre directions, signed (`-z`), when they cluster on one side (that mean
    /// is at least [`MISSING_CLUSTER`] long; a cap of empty regions of angular radius `θ`
    /// gives `(1 + cos θ) / 2`); `None` without empty regions or when they are spread out.
    fn missing(&self, regions: &[u64]) -> Option<String> {
        let (mut sum, mut n) = ([0.0; 3], 0usize);
        for (k, c) in regions.iter().enumerate() {
            if *c == 0 {
                sum = mat3::add(sum, region_centre(k));
                n += 1;
            }
        }
        if n == 0 || self.all.is_empty() || mat3::norm(sum) < MISSING_CLUSTER * n as f64 {
            return None;
        }
        let k = (0..3).max_by(|a, b| sum[*a].abs().total_cmp(&sum[*b].abs()))?;
        Some(format!(
            "{}{}",
            if sum[k] < 0.0 { "-" } else { "+" },
            AXES[k]
        ))
    }

    /// The criteria of `--until good`, with `imucal fit`'s thresholds: gaps under
    /// [`MAX_GAP_SHARE`] (the regions' coverage warning), the largest relative standard
    /// error at most [`MAX_RELATIVE_STD`] (the fit's determinacy), and the residual at most
    /// [`MAX_RESIDUAL_OVER_NOISE`] times the samples' own noise (the residual warning).
    fn criteria(&self) -> Vec<Criterion> {
        let empty = self.sums.regions().iter().filter(|c| **c == 0).count();
        let gaps = 100.0 * empty as f64 / REGIONS as f64;
        let fit = self.fit.as_ref().filter(|_| self.refusal.is_none());
        let rel = fit.map(|f| 100.0 * f.relative_std);
        let resid = fit.and_then(|f| f.noise().map(|(n, _)| f.distance_rms / n));
        vec![
            Criterion {
                name: "gaps",
                value: Some(gaps),
                limit: 100.0 * MAX_GAP_SHARE,
                met: gaps < 100.0 * MAX_GAP_SHARE,
            },
            Criterion {
                name: "determinacy",
                value: rel,
                limit: 100.0 * MAX_RELATIVE_STD,
                met: rel.is_some_and(|r| r <= 100.0 * MAX_RELATIVE_STD),
            },
            Criterion {
                name: "residual",
                value: resid,
                limit: MAX_RESIDUAL_OVER_NOISE,
                met: resid.is_some_and(|r| r <= MAX_RESIDUAL_OVER_NOISE),
            },
        ]
    }

    /// What to do next, in words.
    fn advice(&self, criteria: &[Criterion], missing: Option<&str>, empty: usize) -> String {
        let faces = match self.opts.sensor {
            SensorKind::Accel => "points up",
            _ => "faces the field",
        };
        let met = |name: &str| criteria.iter().any(|c| c.name == name && c.met);
        if self.all.len() < 20 {
            return "start turning the board slowly through every direction".into();
        }
        if self.state == State::Good || criteria.iter().all(|c| c.met) {
            return "good: every criterion is met; the calibration is determined".into();
        }
        if !met("gaps") {
            if let Some(m) = missing {
                let axis = &m[1..];
                let others: Vec<&str> = AXES.iter().copied().filter(|a| *a != axis).collect();
                return format!(
                    "turn the board so that its {m} side {faces}: rotate about {} or {}",
                    others[0], others[1]
                );
            }
            return format!(
                "keep turning the board through every direction: {empty} of {REGIONS} regions \
                 are still empty"
            );
        }
        if !met("determinacy") {
            return match &self.refusal {
                Some(why) => format!("keep turning: the fit is not determined yet ({why})"),
                None => "keep turning: the fit is not determined yet".into(),
            };
        }
        "turn more slowly and keep the board away from steel: the residual is above the \
         noise the samples show"
            .into()
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The determinacy judgement of a fit `imucal fit` accepted, in words.
fn determinacy_words(relative_std: f64) -> String {
    format!(
        "determined: largest relative standard error {:.2} % (limit {:.0} %)",
        100.0 * relative_std,
        100.0 * MAX_RELATIVE_STD
    )
}

/// The page snapshot: the update and its view (`view.raw`, `view.calibrated`).
pub fn page_snapshot(session: &Session, snapshot: &Snapshot) -> Result<serde_json::Value> {
    let mut v = serde_json::to_value(snapshot)
        .map_err(|e| Error::Input(format!("cannot render the live update: {e}")))?;
    let (raw, calibrated) = session.view();
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "view".into(),
            serde_json::json!({ "raw": raw, "calibrated": calibrated }),
        );
    }
    Ok(v)
}
