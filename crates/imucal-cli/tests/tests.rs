//! The integration tests of `imucal-cli`, one binary (tests as modules: one link, not one per file).

mod align_cli;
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
mod lab_init;
mod lab_verdicts;
mod live_cli;
mod live_modes_cli;
mod multipos_cli;
mod naive_cli;
mod platform;
mod plots;
mod provenance;
mod reader_cli;
mod record;
mod sim_cli;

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
