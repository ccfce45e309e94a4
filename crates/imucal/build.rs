//! Marks the tests that need the shared reference data as ignored when it is absent
//! (`cfg(imucal_shared_absent)`, see `imucal_testdata::emit_build_cfg`).
fn main() {
    imucal_testdata::emit_build_cfg();
}
