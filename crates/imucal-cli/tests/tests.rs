//! The integration tests of `imucal-cli`, one binary (tests as modules: one link, not one per file).

mod allan_cli;
mod bad_input;
mod common;
mod doc_examples;
mod fit;
mod fit2d_cli;
mod gyro_cli;
mod help;
mod lab;
mod plots;
mod record;
mod sim_cli;

/// The tests marked ignored for want of the shared data were built when it was absent; fails
/// if it has appeared since (they would be ignored for no reason).
#[test]
fn shared_data_presence_matches_the_build() {
    imucal_testdata::assert_build_current(cfg!(imucal_shared_absent));
}
