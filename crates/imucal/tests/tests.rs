//! The integration tests of `imucal`, one binary (tests as modules: one link, not one per file).

mod align;
mod allan;
mod ellipsoid;
mod export;
mod field_constraint;
mod fit2d_lab;
mod gyro_lab;
mod gyro_sim;
mod imports_point_down;
mod lab_files;
mod lab_threads;
mod ml_accuracy;
mod multipos;
mod plot;
mod reader_classes;
mod report;
mod robust_fit;
mod serve;
mod serve_browser;
mod sim_compare;
mod sim_gyro;
mod sim_tumble;
mod support;

/// A test file that is not listed above would never be compiled or run: fail until it is.
#[test]
fn every_test_file_is_a_module_of_this_binary() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let missing = imucal_testdata::unlisted_test_modules(&dir, include_str!("tests.rs"));
    assert!(
        missing.is_empty(),
        "add `mod NAME;` to tests/tests.rs for {missing:?}"
    );
}
