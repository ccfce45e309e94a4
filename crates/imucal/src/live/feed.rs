//! Where a live session's samples come from: a log replayed ([`Replay`], at its own pace
//! or as fast as it can be read) or a device's lines followed as `imucal record` records
//! them ([`PortFeed`]: the same port layer, line checks, reconnect and syncing).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::core::mat3::Vec3;
use crate::error::{Error, Result};
use crate::serial::record::{record_rows, RecordOptions, RecordSummary, Status};

/// Seconds between two updates of a session (10 a second).
pub const UPDATE_INTERVAL_S: f64 = 0.1;

/// A source of samples, one update's worth at a time.
pub trait Feed {
    /// Adds to `out` the samples of the next update (waiting for them in real time when the
    /// input is paced); `false` once the input is over.
    fn fill(&mut self, out: &mut Vec<Vec3>) -> bool;
    /// The session time of the samples handed over so far, seconds.
    fn t_s(&self) -> f64;
    /// Lines refused so far (bad and partial).
    fn bad_lines(&self) -> u64;
}

/// How a log is replayed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// At its own pace: sample `i` is handed over `tᵢ − t₀` seconds after the start.
    RealTime,
    /// As fast as it goes: each update takes [`UPDATE_INTERVAL_S`] of the log's own time.
    Fast,
}

/// A log replayed by its time stamps.
pub struct Replay {
    samples: Vec<Vec3>,
    time_s: Vec<f64>,
    pace: Pace,
    next: usize,
    start: Instant,
    ticks: u64,
    t_s: f64,
}

impl Replay {
    /// A replay of `samples` (input units) taken at `time_s` (seconds, one per sample,
    /// not decreasing).
    pub fn new(samples: Vec<Vec3>, time_s: Vec<f64>, pace: Pace) -> Result<Replay> {
        if time_s.len() != samples.len() {
            return Err(Error::Input(format!(
                "{} time stamps for {} samples",
                time_s.len(),
                samples.len()
            )));
        }
        Ok(Replay {
            samples,
            time_s,
            pace,
            next: 0,
            start: Instant::now(),
            ticks: 0,
            t_s: 0.0,
        })
    }
}

impl Feed for Replay {
    fn fill(&mut self, out: &mut Vec<Vec3>) -> bool {
        let t0 = self.time_s.first().copied().unwrap_or(0.0);
        self.ticks += 1;
        let until = self.ticks as f64 * UPDATE_INTERVAL_S;
        if self.pace == Pace::RealTime {
            let due = self.start + Duration::from_secs_f64(until);
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
        }
        while self.next < self.samples.len() && self.time_s[self.next] - t0 <= until {
            out.push(self.samples[self.next]);
            self.next += 1;
        }
        self.t_s = until;
        self.next < self.samples.len()
    }

    fn t_s(&self) -> f64 {
        self.t_s
    }

    fn bad_lines(&self) -> u64 {
        0
    }
}

/// Which of a device's fields make the sample, and their unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowPick {
    /// 0-based field numbers of x, y, z.
    pub columns: [usize; 3],
    /// Unit per raw count.
    pub scale: f64,
}

impl RowPick {
    /// The sample of a row's fields; `None` when a field is missing or not a number.
    pub fn pick(&self, fields: &[&str]) -> Option<Vec3> {
        let mut v = [0.0; 3];
        for (k, c) in self.columns.iter().enumerate() {
            let x: f64 = fields.get(*c)?.trim().parse().ok()?;
            v[k] = x * self.scale;
        }
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

/// A device's lines, recorded on a thread of its own by [`record_rows`] (to `--save-raw`,
/// or nowhere) and handed over as they arrive.
pub struct PortFeed {
    rows: Receiver<Vec3>,
    refused: Arc<AtomicU64>,
    recorder: Option<JoinHandle<Result<RecordSummary>>>,
    stop: Arc<AtomicBool>,
    start: Instant,
    ticks: u64,
}

impl PortFeed {
    /// Starts recording `opts` (written to `opts.output` when `keep`), picking each row's
    /// sample with `pick`.
    pub fn start(opts: RecordOptions, keep: bool, pick: RowPick) -> Result<PortFeed> {
        let (tx, rows) = mpsc::channel();
        let refused = Arc::new(AtomicU64::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let (r2, s2) = (refused.clone(), stop.clone());
        let path: PathBuf = opts.source.path().to_path_buf();
        let recorder = std::thread::Builder::new()
            .name("live-record".into())
            .spawn(move || {
                let unpicked = AtomicU64::new(0);
                let mut on_row = |fields: &[&str]| match pick.pick(fields) {
                    Some(v) => drop(tx.send(v)),
                    None => drop(unpicked.fetch_add(1, Ordering::Relaxed)),
                };
                let mut status = |s: &Status| {
                    let own = unpicked.load(Ordering::Relaxed);
                    r2.store(s.bad_lines + s.partial_lines + own, Ordering::Relaxed);
                };
                let summary = record_rows(&opts, keep, &s2, &mut status, &mut on_row);
                if let Ok(s) = &summary {
                    let own = unpicked.load(Ordering::Relaxed);
                    r2.store(s.bad_lines + s.partial_lines + own, Ordering::Relaxed);
                }
                summary
            })
            .map_err(|e| Error::io(&path, e))?;
        Ok(PortFeed {
            rows,
            refused,
            recorder: Some(recorder),
            stop,
            start: Instant::now(),
            ticks: 0,
        })
    }

    /// Stops the recording (it reads what is waiting, syncs and closes the log) and sums
    /// it up.
    pub fn finish(mut self) -> Result<RecordSummary> {
        self.stop.store(true, Ordering::SeqCst);
        match self.recorder.take().map(JoinHandle::join) {
            Some(Ok(summary)) => summary,
            _ => Err(Error::Degenerate("the recording thread failed".into())),
        }
    }
}

impl Feed for PortFeed {
    fn fill(&mut self, out: &mut Vec<Vec3>) -> bool {
        self.ticks += 1;
        let due = self.start + Duration::from_secs_f64(self.ticks as f64 * UPDATE_INTERVAL_S);
        loop {
            let wait = due.saturating_duration_since(Instant::now());
            match self.rows.recv_timeout(wait) {
                Ok(v) => out.push(v),
                Err(RecvTimeoutError::Timeout) => return true,
                Err(RecvTimeoutError::Disconnected) => return false,
            }
        }
    }

    fn t_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn bad_lines(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }
}
