//! The `imucal` binary on bad input: a clear message naming the file, the line and the
//! reason, exit code 2, never a panic. And on good input through stdin and `--json`.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Output, Stdio};

use crate::common::{command, Dir, Lcg};

/// `bytes` in the file `name` of a scratch directory of its own (removed with the `Dir`).
fn scratch(name: &str, bytes: &[u8]) -> (Dir, PathBuf) {
    let dir = Dir::new(name);
    let p = dir.path(name);
    std::fs::write(&p, bytes).unwrap();
    (dir, p)
}

fn inspect(path: &PathBuf, extra: &[&str]) -> Output {
    command()
        .arg("inspect")
        .arg(path)
        .args(extra)
        .output()
        .unwrap()
}

/// Runs `imucal inspect` on `bytes` and checks: exit code 2, no panic, and stderr naming
/// the file, `line` (when given) and every word of `reason`.
fn refused(name: &str, bytes: &[u8], extra: &[&str], line: Option<usize>, reason: &[&str]) {
    let (_dir, p) = scratch(name, bytes);
    let out = inspect(&p, extra);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    let at = match line {
        Some(l) => format!("{}:{l}:", p.display()),
        None => format!("{}:", p.display()),
    };
    assert!(err.contains(&at), "{name}: expected {at:?} in {err}");
    for r in reason {
        assert!(err.contains(r), "{name}: expected {r:?} in {err}");
    }
}

fn lcg_bytes(n: usize, seed: u64) -> Vec<u8> {
    let mut r = Lcg(seed);
    (0..n).map(|_| (r.next_u64() >> 56) as u8).collect()
}

#[test]
fn binary_garbage() {
    refused(
        "garbage.bin",
        &lcg_bytes(100_000, 7),
        &[],
        None,
        &["binary file"],
    );
}

#[test]
fn nul_bytes() {
    refused("nul.csv", &[0u8; 4096], &[], Some(1), &["binary"]);
    // A NUL run inside a good log is a skipped line; --strict refuses it by line.
    let text = b"1,2,3\n4,5,6\n\0\0\0\0,7\n7,8,9\n";
    let (_dir, p) = scratch("nul-line.csv", text);
    let out = inspect(&p, &["--json"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rows"], 3);
    assert_eq!(v["skipped"], 1);
    assert_eq!(v["skipped_lines"][0]["line"], 3);
    refused(
        "nul-line-strict.csv",
        text,
        &["--strict"],
        Some(3),
        &["binary", "--strict"],
    );
}

#[test]
fn a_line_of_ten_megabytes() {
    let mut big = b"1,2,3\n".to_vec();
    big.extend(std::iter::repeat_n(b'7', 10 << 20));
    big.extend_from_slice(b"\n4,5,6\n");
    refused("long.csv", &big, &[], Some(2), &["longer than 1 MiB"]);
}

#[test]
fn no_numbers() {
    refused(
        "words.txt",
        b"hello world\nthis is not a log\n",
        &[],
        Some(1),
        &["no rows of numbers", "not a number"],
    );
    refused("empty.csv", b"", &[], None, &["empty"]);
    refused("blank.csv", b"\n\n  \r\n", &[], None, &["empty"]);
}

#[test]
fn inconsistent_column_counts() {
    let text: String = (0..30)
        .map(|i| match i % 3 {
            0 => "1,2,3\n",
            1 => "1,2\n",
            _ => "1,2,3,4,5\n",
        })
        .collect();
    refused(
        "mixed.csv",
        text.as_bytes(),
        &[],
        None,
        &["inconsistent column counts"],
    );
    // A few rows of another width are skipped, and --strict names the first.
    refused(
        "odd-row.csv",
        b"1,2,3\n4,5,6\n7,8\n9,10,11\n",
        &["--strict"],
        Some(3),
        &["2 values where the file's rows have 3"],
    );
}

#[test]
fn nan_inf_and_out_of_range() {
    refused(
        "nan.csv",
        b"NaN,NaN,NaN\nNaN,1,2\n",
        &[],
        Some(1),
        &["NaN or infinite"],
    );
    refused(
        "inf.csv",
        b"inf inf\n-inf 3\n",
        &[],
        Some(1),
        &["NaN or infinite"],
    );
    refused("huge.csv", b"1e999,2\n", &[], Some(1), &["out of range"]);
    refused(
        "nan-strict.csv",
        b"1,2,3\n4,5,6\n7,NaN,9\n",
        &["--strict"],
        Some(3),
        &["field 2", "NaN"],
    );
    refused(
        "huge-strict.csv",
        b"1,2,3\n4,1e400,6\n",
        &["--strict"],
        Some(2),
        &["out of range"],
    );
}

#[test]
fn bad_options_and_files() {
    refused(
        "ok.csv",
        b"1,2,3\n",
        &["--columns", "7"],
        None,
        &["column 7"],
    );
    refused(
        "ok2.csv",
        b"a,b\n1,2\n",
        &["--columns", "zz"],
        None,
        &["no column named"],
    );
    refused(
        "zeros.csv",
        b"0,0\n0,0\n",
        &[],
        None,
        &["all 2 data rows are zero"],
    );
    let out = command()
        .args(["inspect", "/nonexistent/imucal.csv"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "an input that cannot be opened is exit 2"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/imucal.csv"));
}

#[test]
fn stdin_and_json_fields() {
    let mut child = command()
        .args(["inspect", "-", "--json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"=~=~= PuTTY log =~=~=\r\nX: 0, Y: 0, Z: 0\r\nX: 3, Y: 4, Z: 0\r\nX: 0, Y: 0, Z: 5\r\n")
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["source"], "<stdin>");
    assert_eq!(v["format"], "labelled");
    assert_eq!(v["rows"], 2);
    assert_eq!(v["columns"], 3);
    assert_eq!(v["skipped"], 1);
    assert_eq!(v["column_names"], serde_json::json!(["X", "Y", "Z"]));
    assert_eq!(v["leading_zero_rows"], 1);
    // X is 3 and 0: mean 1.5, N-1 std sqrt(4.5).
    let x = &v["stats"][0];
    assert_eq!(
        (x["min"].as_f64(), x["max"].as_f64()),
        (Some(0.0), Some(3.0))
    );
    assert_eq!(x["mean"].as_f64(), Some(1.5));
    assert!((x["std"].as_f64().unwrap() - 4.5f64.sqrt()).abs() < 1e-12);
    // Both rows have norm 5.
    assert_eq!(v["groups"][0]["norm_mean"].as_f64(), Some(5.0));
}

/// A log with a spacer column: `inspect` shows both numberings and the column left out;
/// `--columns` takes the file's fields.
#[test]
fn inspect_shows_both_numberings_of_a_spacer_log() {
    let d = crate::common::Dir::new("spacer");
    let rows: String = (0..50)
        .map(|i| format!("{},2,3, ,{},5,6\n", i % 7, i % 3))
        .collect();
    let f = d.file("spacer.csv", &rows);
    let o = crate::common::imucal(&["inspect", crate::common::p(&f)]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("c5 = column 4 = field 5"), "{out}");
    assert!(
        out.contains("not data  field 4: blank in 50 of the first 50 rows"),
        "{out}"
    );
    let o = crate::common::imucal(&["inspect", "--columns", "4", crate::common::p(&f)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("column 4 is not a numeric column"));
}
