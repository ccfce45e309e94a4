//! The integration tests of `imucal`, one binary (tests as modules: one link, not one per file).

mod allan;
mod ellipsoid;
mod fit2d_lab;
mod gyro_lab;
mod gyro_sim;
mod lab_files;
mod plot;
mod report;
mod sim_compare;
mod sim_gyro;
mod sim_tumble;
mod support;

/// The tests marked ignored for want of the shared data were built when it was absent; fails
/// if it has appeared since (they would be ignored for no reason).
#[test]
fn shared_data_presence_matches_the_build() {
    imucal_testdata::assert_build_current(cfg!(imucal_shared_absent));
}
