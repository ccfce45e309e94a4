//! Allan-family deviations (overlapping, modified, Hadamard, total, time), their confidence
//! intervals from equivalent degrees of freedom, and the noise parameters read from them.
//!
//! [`analyse`] takes one sample vector per axis (rate samples, e.g. deg/s, or phase samples),
//! turns rate into phase in place ([`dev::rate_to_phase`]: memory stays one `f64` array per
//! axis), and computes, for every tau of the grid and every axis in parallel:
//! the deviation ([`dev`]), the number of terms averaged, the noise type (lag-1 autocorrelation,
//! [`noise::acf_noise_id`], or B1 for short records), the equivalent degrees of freedom
//! ([`edf::edf`]) and the chi-squared confidence interval. For Allan deviations of rate data it
//! also reads the inertial noise parameters ([`noise::noise_params`]).
//!
//! # Example
//!
//! ```
//! use imucal::allan::{analyse, Options, RateUnit};
//!
//! // White rate noise (a fixed pseudo-random sequence): the Allan deviation falls as 1/√τ.
//! let mut state = 1u64;
//! let mut noise = || {
//!     state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
//!     (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
//! };
//! let rate: Vec<f64> = (0..20_000).map(|_| noise()).collect();
//! let mut opts = Options::new(0.02); // 50 Hz
//! opts.unit = RateUnit::DegPerS;
//! let result = analyse(vec![rate], &opts, &|| {})?;
//! let dev = &result.axes[0].dev;
//! let slope = (dev[4] / dev[0]).ln() / (result.tau[4] / result.tau[0]).ln();
//! assert!((slope + 0.5).abs() < 0.1, "slope {slope}");
//! assert!(result.axes[0].noise.as_ref().is_some_and(|n| n.arw.is_some()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod dev;
pub mod edf;
pub mod kalibr;
pub mod noise;
pub mod still;
pub mod taus;
pub mod timebase;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::Serialize;

pub use dev::{DevPoint, Kind};
pub use noise::{NoiseParams, RateUnit};
pub use taus::TauGrid;
pub use timebase::interval_from_timestamps;

use crate::threads::spawn_or_run;
use crate::{Error, Result};

/// What the samples are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InputKind {
    /// Rate samples (gyro deg/s, accelerometer g, fractional frequency): integrated to phase.
    Rate,
    /// Phase samples (angle, clock time error), used as they are.
    Phase,
}

/// What to compute.
#[derive(Debug, Clone)]
pub struct Options {
    /// The deviation.
    pub kind: Kind,
    /// Rate or phase samples.
    pub input: InputKind,
    /// Sample interval τ0, s (1 / rate).
    pub tau0: f64,
    /// Which taus.
    pub grid: TauGrid,
    /// Confidence of the intervals (0.683 = ±1σ, as Stable32).
    pub confidence: f64,
    /// Unit of rate samples (names the noise parameters' units).
    pub unit: RateUnit,
    /// Worker threads (0 = all cores).
    pub threads: usize,
}

impl Options {
    /// Overlapping ADEV of rate data at octave taus, ±1σ intervals, all cores.
    pub fn new(tau0: f64) -> Options {
        Options {
            kind: Kind::Oadev,
            input: InputKind::Rate,
            tau0,
            grid: TauGrid::Octave,
            confidence: 0.683,
            unit: RateUnit::Other("input units".into()),
            threads: 0,
        }
    }
}

/// Results for one axis.
#[derive(Debug, Clone, Serialize)]
pub struct AxisResult {
    /// Deviation per tau (rate units; phase units for `tdev`).
    pub dev: Vec<f64>,
    /// Identified noise type per tau (α of S_y ∝ f^α), when it could be identified.
    pub alpha: Vec<Option<i32>>,
    /// Equivalent degrees of freedom per tau.
    pub edf: Vec<Option<f64>>,
    /// Lower confidence bound per tau.
    pub ci_low: Vec<Option<f64>>,
    /// Upper confidence bound per tau.
    pub ci_high: Vec<Option<f64>>,
    /// Noise parameters (Allan deviations of rate data only).
    pub noise: Option<NoiseParams>,
}

/// The result of [`analyse`].
#[derive(Debug, Clone, Serialize)]
pub struct AllanResult {
    /// The deviation computed.
    pub kind: Kind,
    /// Rate or phase input.
    pub input: InputKind,
    /// Sample interval, s.
    pub tau0: f64,
    /// Taus, s.
    pub tau: Vec<f64>,
    /// Averaging factors m = tau / tau0.
    pub m: Vec<usize>,
    /// Terms averaged per tau (the same for every axis).
    pub n: Vec<usize>,
    /// Confidence of the intervals.
    pub confidence: f64,
    /// Per-axis results, in input order.
    pub axes: Vec<AxisResult>,
}

/// Checks inputs and returns the number of phase samples each axis will have.
fn check(columns: &[Vec<f64>], opts: &Options, threads: usize) -> Result<usize> {
    if !(opts.tau0.is_finite() && opts.tau0 > 0.0) {
        return Err(Error::Input(format!(
            "the sample interval must be a positive number of seconds (got {}); give the sample \
             rate with --rate HZ",
            opts.tau0
        )));
    }
    if !(opts.confidence > 0.0 && opts.confidence < 1.0) {
        return Err(Error::Input(format!(
            "confidence {} must lie strictly between 0 and 1 (0.683 for ±1 sigma)",
            opts.confidence
        )));
    }
    let Some(first) = columns.first() else {
        return Err(Error::Input("no data columns to analyse".into()));
    };
    for (a, c) in columns.iter().enumerate() {
        if c.len() != first.len() {
            return Err(Error::Input(format!(
                "axis {} has {} samples but axis 1 has {}",
                a + 1,
                c.len(),
                first.len()
            )));
        }
        if let Some(i) = first_non_finite(c, threads) {
            return Err(Error::Input(format!(
                "axis {}, sample {}: {} is not a finite number",
                a + 1,
                i + 1,
                c[i]
            )));
        }
    }
    Ok(match opts.input {
        InputKind::Rate => first.len() + 1,
        InputKind::Phase => first.len(),
    })
}

/// The index of the first value of `c` that is not finite, from a branch-free pass (it
/// vectorises) over `threads` contiguous parts at once; the position is looked for only when
/// a part fails.
fn first_non_finite(c: &[f64], threads: usize) -> Option<usize> {
    let all_finite = |part: &[f64]| part.iter().fold(true, |ok, v| ok & v.is_finite());
    let per = c.len().div_ceil(threads.max(1)).max(1 << 16);
    let ok = if c.len() <= per {
        all_finite(c)
    } else {
        std::thread::scope(|s| {
            let parts: Vec<_> = c
                .chunks(per)
                .skip(1)
                .map(|part| spawn_or_run(s, move || all_finite(part)))
                .collect();
            let first = all_finite(&c[..per]);
            parts.into_iter().fold(first, |ok, p| ok & p.join())
        })
    };
    (!ok)
        .then(|| c.iter().position(|v| !v.is_finite()))
        .flatten()
}

/// The averaging factors [`analyse`] will use for this many samples (rate samples give one
/// more phase sample), so callers can estimate cost or report the taus before computing.
pub fn plan(n_samples: usize, opts: &Options) -> Result<Vec<usize>> {
    let n_phase = match opts.input {
        InputKind::Rate => n_samples + 1,
        InputKind::Phase => n_samples,
    };
    taus::factors(&opts.grid, opts.kind, n_phase, opts.tau0)
}

/// Computes the deviation, noise types, edf and confidence intervals for every axis
/// (`columns[axis][sample]`), consuming the columns (rate columns become phase in place).
///
/// `on_step` is called once per (axis, tau) computed, from worker threads (for progress bars).
///
/// Errors: [`Error::Input`] for a non-positive τ0, a confidence outside (0, 1), unequal or
/// non-finite columns; [`Error::Degenerate`] when the log is too short for the taus.
pub fn analyse(
    mut columns: Vec<Vec<f64>>,
    opts: &Options,
    on_step: &(dyn Fn() + Sync),
) -> Result<AllanResult> {
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.threads
    };
    let n_phase = check(&columns, opts, threads)?;
    let ms = taus::factors(&opts.grid, opts.kind, n_phase, opts.tau0)?;
    if opts.input == InputKind::Rate {
        // Each axis integrated on all workers (the result does not depend on their number),
        // into a column one longer: its room is asked for first, fallibly.
        for c in columns.iter_mut() {
            c.try_reserve_exact(1).map_err(|_| {
                let what = format!("the phase of an axis of {} samples", c.len());
                crate::memory::out_of_memory(&what, (c.len() + 1) * 8)
            })?;
        }
        for c in columns.iter_mut() {
            dev::rate_to_phase_threads(c, opts.tau0, threads);
        }
    }
    let jobs: Vec<(usize, usize)> = (0..columns.len())
        .flat_map(|a| (0..ms.len()).map(move |t| (a, t)))
        .collect();
    // Overlapping ADEV (the default) is computed for all taus at once per axis, tiled.
    let pre: Option<Vec<Vec<Option<DevPoint>>>> = (opts.kind == Kind::Oadev).then(|| {
        columns
            .iter()
            .map(|x| dev::oadev_many(x, opts.tau0, &ms, threads))
            .collect()
    });
    let next = AtomicUsize::new(0);
    type Cell = (DevPoint, Option<i32>, Option<f64>, Option<(f64, f64)>);
    let out: Mutex<Vec<Option<Cell>>> = Mutex::new(vec![None; jobs.len()]);
    let d_max = opts.kind.difference_order();
    std::thread::scope(|s| {
        for _ in 0..threads.min(jobs.len()).max(1) {
            spawn_or_run(s, || loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(a, t)) = jobs.get(j) else { break };
                let x = &columns[a];
                let m = ms[t];
                let p = match &pre {
                    Some(v) => v[a][t],
                    None => dev::deviation(opts.kind, x, opts.tau0, m),
                };
                let Some(p) = p else {
                    continue;
                };
                let alpha = noise::acf_noise_id(x, m, d_max)
                    .or_else(|| noise::b1_noise_id(x, m, opts.tau0));
                let nu = alpha.and_then(|al| edf::edf(opts.kind, al, n_phase, m, p.n));
                let ci = nu.map(|v| edf::confidence_interval(p.dev, v, opts.confidence));
                if let Ok(mut o) = out.lock() {
                    o[j] = Some((p, alpha, nu, ci));
                }
                on_step();
            });
        }
    });
    let cells = out.into_inner().unwrap_or_else(|e| e.into_inner());
    let tau: Vec<f64> = ms.iter().map(|&m| m as f64 * opts.tau0).collect();
    let mut n = vec![0usize; ms.len()];
    let mut axes = Vec::with_capacity(columns.len());
    for a in 0..columns.len() {
        let mut r = AxisResult {
            dev: Vec::with_capacity(ms.len()),
            alpha: Vec::with_capacity(ms.len()),
            edf: Vec::with_capacity(ms.len()),
            ci_low: Vec::with_capacity(ms.len()),
            ci_high: Vec::with_capacity(ms.len()),
            noise: None,
        };
        for t in 0..ms.len() {
            let Some((p, alpha, nu, ci)) = cells[a * ms.len() + t] else {
                return Err(Error::Degenerate(format!(
                    "{} is not defined at tau = {} s for this log",
                    opts.kind.name(),
                    tau[t]
                )));
            };
            n[t] = p.n;
            r.dev.push(p.dev);
            r.alpha.push(alpha);
            r.edf.push(nu);
            r.ci_low.push(ci.map(|c| c.0));
            r.ci_high.push(ci.map(|c| c.1));
        }
        if opts.input == InputKind::Rate && matches!(opts.kind, Kind::Oadev | Kind::Adev) {
            r.noise = Some(noise::noise_params(&tau, &r.dev, &opts.unit));
        }
        axes.push(r);
    }
    Ok(AllanResult {
        kind: opts.kind,
        input: opts.input,
        tau0: opts.tau0,
        tau,
        m: ms,
        n,
        confidence: opts.confidence,
        axes,
    })
}
