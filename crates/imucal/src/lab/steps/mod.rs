//! The lab's analysis steps on plain data, shared by the built-in and the manifest runs. Each
//! step records its figures under dotted names, adds its section to the report and its
//! figure to the lab, and returns what later steps or truth checks need.
//!
//! One module per step kind, each re-exported here: `ellipse.rs` ([`ellipse`]),
//! `six_position.rs` ([`six_position`]), `gyro.rs` ([`gyro_bias`], [`gyro_drift`],
//! [`gyro_turns`]), `tumble.rs` ([`tumble`]), `allan.rs` ([`allan`]) and `multipos.rs`
//! ([`multipos`]). Below them: `calfiles.rs` (the calibration files the lab writes) and, at the
//! bottom, `verdict.rs` (the rating words every verdict shares, [`norms`]).

mod allan;
mod calfiles;
mod ellipse;
mod gyro;
mod multipos;
mod six_position;
mod tumble;
mod verdict;

pub use allan::allan;
pub use ellipse::ellipse;
pub use gyro::{gyro_bias, gyro_drift, gyro_turns, TurnLog, TurnSegment};
pub use multipos::multipos;
pub use six_position::six_position;
pub use tumble::{tumble, TumbleResult};
pub use verdict::norms;
