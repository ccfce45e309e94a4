//! The integration tests of `imucal-cli`, one binary (tests as modules: one link, not one per file).

mod allan_cli;
mod bad_input;
mod common;
mod doc_examples;
mod export_cli;
mod fit;
mod fit2d_cli;
mod gyro_cli;
mod help;
mod hostile;
mod lab;
mod multipos_cli;
mod platform;
mod plots;
mod record;
mod sim_cli;
