//! Fuzzes the MATLAB `.m` reader on arbitrary bytes: `parse_matlab` must return arrays or a
//! typed error, never panic, and every array it returns must be rectangular and finite.
#![no_main]

use imucal::io::matlab::parse_matlab;
use imucal::io::{read_bytes, ReadOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_matlab("fuzz.m", data) {
        for a in &m.arrays {
            let cols = a.columns();
            assert!(cols.iter().all(|c| c.len() == a.samples()));
            assert!(cols.iter().flatten().all(|v| v.is_finite()));
        }
    }
    // The same bytes through the whole reader, as `imucal inspect x.m` would see them.
    let _ = read_bytes("fuzz.m", data, &ReadOptions::default());
});
