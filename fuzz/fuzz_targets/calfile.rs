//! Fuzzes the calibration-file and truth-file parsers on arbitrary text. Beyond "never
//! panics": every file accepted passes validation, gives a usable calibration whose output
//! on a full-scale raw sample is finite, and survives a write / read round trip unchanged.
#![no_main]

use std::path::Path;

use imucal::calfile::CalibrationFile;
use imucal::sim::truth::Truth;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.json");
    if let Ok(f) = CalibrationFile::from_json(p, text) {
        assert!(f.validate().is_ok());
        let cal = f.calibration().expect("an accepted file is usable");
        let v = cal.apply([32768.0, -32768.0, 32767.0]);
        assert!(v.iter().all(|x| x.is_finite()), "{v:?}");
        let back = CalibrationFile::from_json(p, &f.to_json()).expect("round trip");
        assert_eq!(back.to_json(), f.to_json());
    }
    if let Ok(t) = Truth::from_json(p, text) {
        let _ = t.to_json();
    }
});
