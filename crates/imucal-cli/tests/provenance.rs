//! The calibration file's `created` stamp and `SOURCE_DATE_EPOCH`.

use crate::common::{imucal_at, Dir};

const FIT: [&str; 9] = [
    "fit",
    "tumble.csv",
    "--sensor",
    "accel",
    "--columns",
    "ax,ay,az",
    "-o",
    "cal.json",
    "-q",
];

/// Two fits of the same log with the same `SOURCE_DATE_EPOCH` write the same bytes, and the
/// stamp is that time.
#[test]
fn source_date_epoch_fixes_the_created_stamp() {
    let dirs = [Dir::new("sde-a"), Dir::new("sde-b")];
    let mut files = Vec::new();
    for d in &dirs {
        let sim = [
            "sim",
            "tumble",
            "-n",
            "300",
            "--seed",
            "5",
            "-o",
            "tumble.csv",
            "-q",
        ];
        assert!(imucal_at("", &d.0, &sim).status.success());
        let out = imucal_at("1781222400", &d.0, &FIT);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        files.push(std::fs::read_to_string(d.path("cal.json")).unwrap());
    }
    assert!(
        files[0].contains("\"created\": \"2026-06-12T00:00:00Z\""),
        "{}",
        files[0]
    );
    assert_eq!(files[0], files[1]);
}

/// A malformed value is refused before any work (exit 2, the variable named), rather than
/// replaced by the clock.
#[test]
fn a_malformed_source_date_epoch_is_refused() {
    let d = Dir::new("sde-bad");
    let sim = ["sim", "tumble", "-n", "300", "-o", "tumble.csv", "-q"];
    assert!(imucal_at("", &d.0, &sim).status.success());
    for bad in ["yesterday", "-5", "1.5", "99999999999999999999"] {
        let out = imucal_at(bad, &d.0, &FIT);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("SOURCE_DATE_EPOCH={bad}")),
            "{bad}: {err}"
        );
        assert!(!d.path("cal.json").exists(), "{bad}");
    }
}
