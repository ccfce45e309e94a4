//! Fuzzes the `lab.toml` manifest parser on arbitrary text: a manifest or a typed error,
//! never a panic; a bad step is a listed problem, not a failure of the whole manifest.
#![no_main]

use std::path::Path;

use imucal::lab::manifest::Manifest;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = Manifest::parse(Path::new("fuzzdir"), Path::new("fuzzdir/lab.toml"), text);
    }
});
