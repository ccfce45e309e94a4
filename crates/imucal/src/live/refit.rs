//! The running fit: `imucal fit`'s method (the same [`FitOptions`]) refitted in a background
//! thread as samples arrive, on at most [`RUNNING_FIT_SAMPLES`] of them (evenly thinned),
//! so that each refit stays well under 100 ms; the final fit takes every sample.

use std::sync::mpsc::{self, Receiver, Sender};

use crate::core::mat3::Vec3;
use crate::fit::ellipsoid::{self, EllipsoidFit, FitOptions};

/// The most samples a running fit takes: every `k`-th sample, `k = ⌈N / 3000⌉`. Thinning
/// raises the standard errors by about `√k`, so a running fit judged determined is
/// determined on all samples too.
pub const RUNNING_FIT_SAMPLES: usize = 3000;

/// The samples a running fit takes from `all`: every `⌈N / RUNNING_FIT_SAMPLES⌉`-th.
pub fn thin(all: &[Vec3]) -> Vec<Vec3> {
    let k = all.len().div_ceil(RUNNING_FIT_SAMPLES).max(1);
    all.iter().step_by(k).copied().collect()
}

/// A running fit's outcome: the fit, or why the samples do not determine it yet (the fit's
/// own refusal).
pub type Outcome = std::result::Result<EllipsoidFit, String>;

/// Refits in a background thread (or on the calling thread: deterministic, for `--fast`).
pub struct Refitter {
    opts: FitOptions,
    jobs: Option<Sender<Vec<Vec3>>>,
    results: Option<Receiver<Outcome>>,
    busy: bool,
    done: Option<Outcome>,
}

fn run(samples: &[Vec3], opts: &FitOptions) -> Outcome {
    ellipsoid::fit(samples, opts).map_err(|e| e.to_string())
}

impl Refitter {
    /// A refitter with `imucal fit`'s options; `background` false (or no thread to be had)
    /// fits on the calling thread in [`Refitter::submit`].
    pub fn new(opts: FitOptions, background: bool) -> Refitter {
        let mut r = Refitter {
            opts,
            jobs: None,
            results: None,
            busy: false,
            done: None,
        };
        if background {
            let (job_tx, job_rx) = mpsc::channel::<Vec<Vec3>>();
            let (res_tx, res_rx) = mpsc::channel::<Outcome>();
            let worker = move || {
                while let Ok(samples) = job_rx.recv() {
                    if res_tx.send(run(&samples, &opts)).is_err() {
                        return;
                    }
                }
            };
            if std::thread::Builder::new()
                .name("live-refit".into())
                .spawn(worker)
                .is_ok()
            {
                r.jobs = Some(job_tx);
                r.results = Some(res_rx);
            }
        }
        r
    }

    /// Whether a refit is under way.
    pub fn busy(&self) -> bool {
        self.busy
    }

    /// Starts a refit of `samples` (input units) unless one is under way.
    pub fn submit(&mut self, samples: Vec<Vec3>) {
        if self.busy {
            return;
        }
        let samples = match &self.jobs {
            Some(tx) => match tx.send(samples) {
                Ok(()) => return self.busy = true,
                Err(back) => back.0,
            },
            None => samples,
        };
        self.done = Some(run(&samples, &self.opts));
    }

    /// The outcome of the last refit, once it is done.
    pub fn poll(&mut self) -> Option<Outcome> {
        if let Some(d) = self.done.take() {
            return Some(d);
        }
        let got = self.results.as_ref()?.try_recv().ok()?;
        self.busy = false;
        Some(got)
    }
}
