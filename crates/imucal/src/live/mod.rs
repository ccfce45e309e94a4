//! `imucal live`: guided calibration while the sensor streams. The session shows the
//! coverage of the sphere filling up while the user turns the sensor, refits in the
//! background as samples arrive, says in words which side is still missing, and ends by
//! itself when the coverage and the fit meet the thresholds `imucal fit` judges by
//! (`docs/live.md` says what each figure is).
//!
//! **Rooms.** This file is the loop ([`run`]) over a [`Feed`] with a [`Session`], taking
//! [`Request`]s through a [`Control`] and handing each [`Snapshot`] to [`Hooks`] (a terminal
//! view, an events file, a browser page). Below it: `session.rs` (the samples, the running
//! fit, the criteria, the advice), `feed.rs` (a replayed log or a recorded device),
//! `refit.rs` (the background refit), `gyro_bias.rs` (the gyro-bias mode's judgement, on
//! `gyro`), `control.rs`, and at the bottom `event.rs` (the
//! snapshot's fields) and `motioncal.rs` (MotionCal's figures). On the workflow floor: it
//! uses `serial` for the stream, `fit` for the answers and `sphere` for the regions; nothing
//! below imports it.

mod control;
mod event;
mod feed;
pub mod gyro_bias;
pub mod motioncal;
mod refit;
mod session;

pub use control::{Control, Request};
pub use event::{Criterion, FitView, GyroBiasView, Mode, Pose, Snapshot, State};
pub use feed::{Feed, Pace, PortFeed, Replay, RowPick, UPDATE_INTERVAL_S};
pub use refit::{thin, RUNNING_FIT_SAMPLES};
pub use session::{
    page_snapshot, Session, SessionOptions, Until, MAX_SAMPLES, MISSING_CLUSTER, REFIT_INTERVAL_S,
    VIEW_POINTS,
};

use crate::error::Result;

/// What the loop hands out and asks for at each update.
pub trait Hooks {
    /// Called before each update: file the requests that came in (keys, a signal, the
    /// page's buttons) with [`Control::request`].
    fn poll(&mut self, control: &Control);
    /// One update (show it, write it).
    fn update(&mut self, session: &Session, snapshot: &Snapshot) -> Result<()>;
    /// A save request: fit every sample so far and write the calibration.
    fn save(&mut self, session: &Session) -> Result<()>;
}

/// Runs a session over `feed` until it ends (good, `--until samples:N`, timeout, a stop
/// request, or the end of the input), one update every [`UPDATE_INTERVAL_S`] of feed
/// time; returns the last update.
pub fn run(
    session: &mut Session,
    feed: &mut dyn Feed,
    control: &Control,
    hooks: &mut dyn Hooks,
) -> Result<Snapshot> {
    let mut batch = Vec::new();
    loop {
        let more = feed.fill(&mut batch);
        for v in batch.drain(..) {
            session.push(v);
        }
        session.set_bad_lines(feed.bad_lines());
        hooks.poll(control);
        if control.stop_requested() || !more {
            session.end(State::Stopped);
        }
        let snapshot = session.tick(feed.t_s());
        hooks.update(session, &snapshot)?;
        if control.take_save() {
            hooks.save(session)?;
        }
        if snapshot.state != State::Collecting {
            return Ok(snapshot);
        }
    }
}
