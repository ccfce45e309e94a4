//! Finds the shared reference data for imucal's tests.
//!
//! The data lives outside the repository (it is public material we may use but not copy):
//! `$IMUCAL_SHARED_DATA` if set, else `../shared/data` next to the repository root. A test asks
//! for a file with [`shared_file`]; when the file is absent the test is skipped with a notice on
//! stderr, unless `IMUCAL_REQUIRE_SHARED=1` (as CI sets), in which case it fails.
//!
//! Skipped is not passed: the test packages' build scripts call [`emit_build_cfg`], which sets
//! `cfg(imucal_shared_absent)` when the directory is absent (and not required), and every test
//! that needs the data carries `#[cfg_attr(imucal_shared_absent, ignore = "...")]`, so the
//! test runner's own summary counts those tests as ignored, not passed. With the directory
//! present, a single missing file is still skipped at run time by [`shared_file`] with a
//! notice (or fails under `IMUCAL_REQUIRE_SHARED=1`).

use std::path::PathBuf;

/// The shared data directory: `$IMUCAL_SHARED_DATA`, else `<repo root>/../shared/data`.
pub fn shared_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("IMUCAL_SHARED_DATA") {
        return PathBuf::from(dir);
    }
    // This crate sits at <root>/crates/imucal-testdata.
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .components()
        .collect()
}

/// Whether a missing shared file must fail the test (`IMUCAL_REQUIRE_SHARED=1`).
pub fn required() -> bool {
    std::env::var("IMUCAL_REQUIRE_SHARED").is_ok_and(|v| v == "1")
}

/// The path of `rel` (e.g. `"lab/EllipseXYData.m"`) under the shared data directory.
///
/// Returns `None`, after printing a skip notice, when the file does not exist; panics instead
/// when [`required`] is true, so that CI cannot pass by skipping.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let path = shared_dir().join(rel);
    if path.is_file() {
        return Some(path);
    }
    if required() {
        panic!(
            "shared data file {} is missing and IMUCAL_REQUIRE_SHARED=1",
            path.display()
        );
    }
    eprintln!(
        "note: skipping, shared data file {} not found (set IMUCAL_SHARED_DATA)",
        path.display()
    );
    None
}

/// For a test package's `build.rs`: sets `cfg(imucal_shared_absent)` when the shared data
/// directory does not exist and [`required`] is false, and asks Cargo to run the script again
/// when `IMUCAL_SHARED_DATA` or `IMUCAL_REQUIRE_SHARED` change or the directory's contents do.
///
/// A directory that appears later, with neither variable changed, is caught by
/// [`assert_build_current`].
pub fn emit_build_cfg() {
    println!("cargo::rustc-check-cfg=cfg(imucal_shared_absent)");
    println!("cargo::rerun-if-env-changed=IMUCAL_SHARED_DATA");
    println!("cargo::rerun-if-env-changed=IMUCAL_REQUIRE_SHARED");
    let dir = shared_dir();
    if dir.is_dir() {
        println!("cargo::rerun-if-changed={}", dir.display());
    } else if !required() {
        println!("cargo::rustc-cfg=imucal_shared_absent");
    }
}

/// Fails when the test binary was built without the shared data (`built_absent`, pass
/// `cfg!(imucal_shared_absent)`) but the directory exists now: its tests would be ignored for
/// no reason. Each test package runs this in one test of its own.
pub fn assert_build_current(built_absent: bool) {
    let dir = shared_dir();
    assert!(
        !(built_absent && dir.is_dir()),
        "the shared data at {} appeared after these tests were built, so the tests that need it \
         are marked ignored; rebuild them with IMUCAL_SHARED_DATA={} cargo test",
        dir.display(),
        dir.display()
    );
}

/// The test files of `tests_dir` (`NAME.rs`, or `NAME/mod.rs`) that `listed` (the text of the
/// integration binary's `tests/tests.rs`) does not declare as `mod NAME;`: each crate's tests
/// are one binary, so a file missing there would never be compiled or run.
pub fn unlisted_test_modules(tests_dir: &std::path::Path, listed: &str) -> Vec<String> {
    let mut missing = Vec::new();
    let Ok(entries) = std::fs::read_dir(tests_dir) else {
        return vec![format!("{} (unreadable)", tests_dir.display())];
    };
    for path in entries.flatten().map(|e| e.path()) {
        let Some(stem) = path.file_stem().map(|s| s.to_string_lossy().into_owned()) else {
            continue;
        };
        let is_file = path.extension().is_some_and(|e| e == "rs") && stem != "tests";
        let is_dir = path.join("mod.rs").exists();
        if (is_file || is_dir) && !listed.contains(&format!("mod {stem};")) {
            missing.push(stem);
        }
    }
    missing.sort();
    missing
}
