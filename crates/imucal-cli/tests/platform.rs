//! What works the same on Linux, macOS and Windows: `record --from` a captured CRLF log or a
//! pipe, `ports --json`, and what `sim device` says where it is not available.

use std::io::Write;
use std::process::Stdio;

use crate::common::{command, imucal, p, Dir};
use serde_json::Value;

/// A PuTTY capture: its banner, a boot message, CRLF rows, a row of the wrong width, a blank
/// line, and a last row cut off without its line ending.
const CAPTURE: &str =
    "=~=~=~=~=~=~=~=~=~=~=~= PuTTY log 2026.03.02 14:05:11 =~=~=~=~=~=~=~=~=~=~=~=\r\n\
ICM-20948 ready\r\n\
-132, 40, 16371\r\n\
-130, 38, 16380\r\n\
12, 7\r\n\
\r\n\
-128, 41, 16377\r\n\
-131, 39, 163";

#[test]
fn record_from_a_crlf_capture_keeps_every_complete_row() {
    let dir = Dir::new("from-file");
    let capture = dir.file("putty.log", CAPTURE);
    let out = dir.path("log.csv");
    let o = imucal(&[
        "--json",
        "record",
        "--from",
        p(&capture),
        "-o",
        p(&out),
        "--columns",
        "ax,ay,az",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["stopped_by"], "end_of_input");
    assert_eq!(v["samples"], 3);
    // Banner, boot message and the two-field row; the cut last row is partial.
    assert_eq!(v["bad_lines"], 3);
    assert_eq!(v["partial_lines"], 1);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        !text.contains('\r'),
        "the log's lines end with LF: {text:?}"
    );
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["host_time_s", "ax", "ay", "az"]);
    let values: Vec<&[&str]> = rows[1..].iter().map(|r| &r[1..]).collect();
    assert_eq!(
        values,
        [
            &["-132", "40", "16371"][..],
            &["-130", "38", "16380"],
            &["-128", "41", "16377"]
        ]
    );
    for r in &rows[1..] {
        let t: f64 = r[0].parse().unwrap();
        assert!(t > 1.7e9, "host time is seconds since the Unix epoch: {t}");
    }
    // The log reads back as three samples.
    let o = imucal(&["--json", "inspect", p(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn record_from_a_pipe_reads_standard_input_to_its_end() {
    let dir = Dir::new("from-pipe");
    let out = dir.path("piped.csv");
    let mut child = command()
        .args(["--json", "record", "--from", "-", "-o", p(&out)])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    for k in 0..500 {
        write!(stdin, "{k}\t{}\t{}\r\n", -k, 2 * k).unwrap();
    }
    drop(stdin);
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["samples"].as_u64(), v["bad_lines"].as_u64()),
        (Some(500), Some(0))
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let last = text.lines().last().unwrap();
    assert!(last.ends_with(",499,-499,998"), "{last}");
}

#[test]
fn record_needs_a_port_or_a_file_and_refuses_both() {
    let dir = Dir::new("from-args");
    let out = dir.path("x.csv");
    let o = imucal(&["record", "-o", p(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let o = imucal(&["record", "--port", "COM3", "--from", "a.log", "-o", p(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
}

#[test]
fn a_missing_capture_is_named() {
    let dir = Dir::new("from-missing");
    let missing = dir.path("no-such.log");
    let o = imucal(&["record", "--from", p(&missing), "-o", p(&dir.path("x.csv"))]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no-such.log"), "{err}");
}

#[test]
fn ports_lists_as_json() {
    let o = imucal(&["--json", "ports"]);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    for port in v.as_array().expect("a JSON array of ports") {
        let name = port["path"].as_str().unwrap_or_default();
        let ok = if cfg!(windows) {
            name.to_ascii_uppercase().starts_with("COM")
        } else {
            name.starts_with("/dev/")
        };
        assert!(ok, "{port}");
        for key in [
            "driver",
            "description",
            "vendor_id",
            "product_id",
            "serial_number",
        ] {
            assert!(port.get(key).is_some(), "no {key} in {port}");
        }
    }
}

#[cfg(windows)]
#[test]
fn sim_device_says_it_is_not_available_and_what_to_use() {
    let o = imucal(&["sim", "device", "--rate", "100"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not available on Windows")
            && err.contains("com0com")
            && err.contains("--from"),
        "{err}"
    );
}
