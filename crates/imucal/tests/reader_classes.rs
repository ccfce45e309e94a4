//! The classes of real log the reader must read the first time (issue "Read every real log
//! the first time"), each on a file this test writes: spacer and text columns, the reason
//! when nothing reads, terminal banners, MATLAB scripts with expressions, `#` / `%`
//! comments, UTF-16, and `--strict`.
//!
//! Each file is 3000 rows, longer than the reader's layout sample (1000 lines), so the rows
//! after it go through the two-core block reader (`read_path`); the same file is also read
//! row by row (`for_each_row`, as `inspect` reads) and both must agree. Expected rows and
//! column means come from the generator's own integers (exact sums, divided once).

use std::path::{Path, PathBuf};

use imucal::core::SensorKind;
use imucal::io::inspect::inspect_path;
use imucal::io::{
    for_each_row, open_path, read_bytes, read_path, read_path_vec3s, ColumnSel, ReadOptions, Table,
};

const ROWS: usize = 3000;

/// Row `i`'s six values: integers of both signs, different per column.
fn values(i: usize) -> [i64; 6] {
    let i = i as i64;
    [
        i % 101 - 50,
        (i * 7) % 23,
        -(i % 13),
        16000 + i % 17,
        (i * 3) % 29 - 14,
        i % 5,
    ]
}

/// The mean of column `c` over rows `rows` (exact: integer sum, one division).
fn mean(rows: impl Iterator<Item = usize> + Clone, c: usize) -> f64 {
    let n = rows.clone().count();
    rows.map(|i| values(i)[c]).sum::<i64>() as f64 / n as f64
}

fn col_mean(t: &Table, c: usize) -> f64 {
    t.columns[c].iter().sum::<f64>() / t.rows() as f64
}

struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str, bytes: &[u8]) -> Scratch {
        let dir = std::env::temp_dir().join(format!("imucal-classes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        Scratch(p)
    }
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
        if let Some(d) = self.0.parent() {
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// Reads a file both ways; checks they agree (values bit for bit, report) and returns the
/// table.
fn read_both(p: &Path, opts: &ReadOptions) -> Table {
    let t = read_path(p, opts).unwrap_or_else(|e| panic!("{e}"));
    let (name, input) = open_path(p).unwrap();
    let mut rows: Vec<Vec<u64>> = Vec::new();
    let report = for_each_row(&name, input, opts, |r| {
        rows.push(r.values.iter().map(|v| v.to_bits()).collect());
        Ok(())
    })
    .unwrap();
    let parallel: Vec<Vec<u64>> = (0..t.rows())
        .map(|i| t.columns.iter().map(|c| c[i].to_bits()).collect())
        .collect();
    assert_eq!(rows, parallel, "{}: row by row vs blocks", p.display());
    assert_eq!(
        format!("{report:?}"),
        format!("{:?}", t.report),
        "{}: reports",
        p.display()
    );
    t
}

fn strict() -> ReadOptions {
    ReadOptions {
        strict: true,
        ..ReadOptions::default()
    }
}

#[test]
fn a_spacer_column_in_every_row() {
    // Firmware's "%d, %d, %d, , %d, %d, %d", with and without a header naming the groups.
    for header in [true, false] {
        let mut text = String::new();
        if header {
            text += "ax, ay, az, , gx, gy, gz\n";
        }
        for i in 0..ROWS {
            let v = values(i);
            text += &format!(
                "{}, {}, {}, , {}, {}, {}\n",
                v[0], v[1], v[2], v[3], v[4], v[5]
            );
        }
        let f = Scratch::new("spacer.csv", text.as_bytes());
        let t = read_both(f.path(), &ReadOptions::default());
        assert_eq!((t.rows(), t.columns.len()), (ROWS, 6));
        for c in 0..6 {
            assert_eq!(col_mean(&t, c), mean(0..ROWS, c), "column {c}");
        }
        let r = &t.report;
        assert_eq!(r.skipped, 0);
        assert_eq!(
            (r.fields, r.column_fields.clone()),
            (7, vec![1, 2, 3, 5, 6, 7])
        );
        assert_eq!(r.skipped_columns.len(), 1);
        assert_eq!(
            (
                r.skipped_columns[0].field,
                r.skipped_columns[0].kind.as_str()
            ),
            (4, "blank")
        );
        let names = if header {
            vec!["ax", "ay", "az", "gx", "gy", "gz"]
        } else {
            vec!["c1", "c2", "c3", "c5", "c6", "c7"]
        };
        assert_eq!(t.names, names);
        // --columns counts the file's fields: 5,6,7 is the second group.
        let g = read_both(
            f.path(),
            &ReadOptions {
                columns: Some(ColumnSel::parse_list("5,6,7").unwrap()),
                ..ReadOptions::default()
            },
        );
        assert_eq!(g.columns, t.columns[3..].to_vec());
        let e = read_path(
            f.path(),
            &ReadOptions {
                columns: Some(ColumnSel::parse_list("4").unwrap()),
                ..ReadOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("column 4 is not a numeric column") && e.contains("1,2,3,5,6,7"),
            "{e}"
        );
        // Spacer rows are data: --strict reads them.
        assert_eq!(read_both(f.path(), &strict()).rows(), ROWS);
    }
}

#[test]
fn text_columns_in_every_row() {
    // A MAC address, a sensor tag, three values and a status word.
    let mut text = String::new();
    for i in 0..ROWS {
        let v = values(i);
        let status = if i % 4 == 0 { "OK" } else { "CAL" };
        text += &format!(
            "00:1A:7D:DA:71:13,imu9,{},{},{},{status}\r\n",
            v[0], v[3], v[5]
        );
    }
    let f = Scratch::new("tagged.csv", text.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!((t.rows(), t.columns.len()), (ROWS, 3));
    assert_eq!(t.names, ["c3", "c4", "c5"]);
    for (k, c) in [0, 3, 5].into_iter().enumerate() {
        assert_eq!(col_mean(&t, k), mean(0..ROWS, c));
    }
    let skipped: Vec<(usize, String, String)> = t
        .report
        .skipped_columns
        .iter()
        .map(|c| (c.field, c.kind.clone(), c.sample.clone()))
        .collect();
    assert_eq!(
        skipped,
        [
            (1, "text".into(), "00:1A:7D:DA:71:13".into()),
            (2, "text".into(), "imu9".into()),
            (6, "text".into(), "OK".into()),
        ]
    );
    let i = inspect_path(f.path(), &ReadOptions::default()).unwrap();
    assert_eq!(i.column_fields, [3, 4, 5]);
    assert_eq!(i.skipped_columns.len(), 3);
}

#[test]
fn a_bad_field_in_a_column_not_selected_keeps_the_row() {
    // Every tenth row has NaN in column 4 and an empty column 6.
    let mut text = String::from("ax,ay,az,t,c,d\n");
    for i in 0..ROWS {
        let v = values(i);
        if i % 10 == 3 {
            text += &format!("{},{},{},NaN,{},\n", v[0], v[1], v[2], v[4]);
        } else {
            text += &format!("{},{},{},{},{},{}\n", v[0], v[1], v[2], v[3], v[4], v[5]);
        }
    }
    let f = Scratch::new("nan.csv", text.as_bytes());
    let all = read_both(f.path(), &ReadOptions::default());
    let kept = (0..ROWS).filter(|i| i % 10 != 3);
    assert_eq!((all.rows(), all.columns.len()), (kept.clone().count(), 6));
    assert_eq!(all.report.skipped, ROWS / 10);
    assert_eq!(col_mean(&all, 3), mean(kept, 3));
    let opts = ReadOptions {
        columns: Some(ColumnSel::parse_list("1,2,3").unwrap()),
        ..ReadOptions::default()
    };
    let xyz = read_both(f.path(), &opts);
    assert_eq!(
        (xyz.rows(), xyz.columns.len(), xyz.report.skipped),
        (ROWS, 3, 0)
    );
    for c in 0..3 {
        assert_eq!(col_mean(&xyz, c), mean(0..ROWS, c));
    }
}

#[test]
fn the_error_names_the_field_that_fails_in_most_rows() {
    // A banner, then rows whose field 2 is `nan` in every row (a sensor not connected) and
    // whose other fields alternate between text and numbers: nothing reads.
    let mut text = String::from("=~=~=~=~=~=~= PuTTY log 2021.05.17 13:47:03 =~=~=~=~=~=~=\n");
    for i in 0..ROWS {
        if i % 2 == 0 {
            text += &format!("{i},nan,x\n");
        } else {
            text += &format!("y,nan,{i}\n");
        }
    }
    let f = Scratch::new("none.csv", text.as_bytes());
    let e = read_path(f.path(), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("field 2 is NaN or infinite value in 3,000 of 3,000 lines"),
        "{e}"
    );
    assert!(!e.contains("PuTTY"), "{e}");
}

#[test]
fn a_terminal_banner_is_never_the_header() {
    // PuTTY's banner followed by separators, then one value per line (the banner used to
    // become the column's name), and a Tera Term header before three columns.
    let mut one = String::from("=~=~=~=~=~=~= PuTTY log 2021.05.17 13:47:03 =~=~=~=~=~=~=,,,\n");
    let mut three = String::from("[Tera Term: 2021/05/17 13:47:03.123]\n");
    for i in 0..ROWS {
        let v = values(i);
        one += &format!("{}\n", v[4]);
        three += &format!("{} {} {}\n", v[0], v[1], v[2]);
    }
    let f = Scratch::new("putty.txt", one.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!((t.rows(), t.columns.len()), (ROWS, 1));
    assert_eq!(t.names, ["c1"]);
    assert_eq!(t.report.header_line, None);
    assert_eq!(t.report.skipped, 1);
    assert!(t.report.skipped_lines[0].reason.contains("banner"));
    assert_eq!(col_mean(&t, 0), mean(0..ROWS, 4));
    let f = Scratch::new("teraterm.txt", three.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!((t.rows(), t.columns.len(), t.report.skipped), (ROWS, 3, 1));
    assert_eq!(t.names, ["c1", "c2", "c3"]);
    assert!(read_path(f.path(), &strict())
        .unwrap_err()
        .to_string()
        .contains(":1: terminal banner"));
}

#[test]
fn comment_lines_are_not_the_header_unless_they_name_every_field() {
    // `#` lines before the header and the data, `%` lines among the rows. (A comment that
    // names every field is the header: `commented_headers_name_the_columns_with_units`.)
    let mut text = String::from("# logged by imu.ino\n# rate 50 Hz\nmx\tmy\tmz\n# start\n");
    for i in 0..ROWS {
        let v = values(i);
        if i % 500 == 250 {
            text += "% moved the board\n";
        }
        text += &format!("{}\t{}\t{}\n", v[1], v[2], v[3]);
    }
    let f = Scratch::new("comments.txt", text.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!((t.rows(), t.columns.len()), (ROWS, 3));
    assert_eq!(t.names, ["mx", "my", "mz"]);
    assert_eq!(t.report.header_line, Some(3));
    // Comments are counted apart from the skipped lines, which list none of them.
    assert_eq!(
        (t.report.comment_lines, t.report.skipped),
        (3 + ROWS / 500, 0)
    );
    assert!(t.report.skipped_lines.is_empty());
    assert_eq!(t.report.warning("comments.txt"), None);
    assert_eq!(
        t.report.note("comments.txt").as_deref(),
        Some(format!("comments.txt: {} comment lines skipped", 3 + ROWS / 500).as_str())
    );
    for (k, c) in [1, 2, 3].into_iter().enumerate() {
        assert_eq!(col_mean(&t, k), mean(0..ROWS, c));
    }
    // A comment with no header (prose, not one name per field): names by field, the
    // comment skipped.
    let bare: String = std::iter::once("# logged by imu.ino at 50 Hz\n".to_string())
        .chain((0..ROWS).map(|i| format!("{},{},{}\n", values(i)[0], values(i)[1], values(i)[2])))
        .collect();
    let f = Scratch::new("bare.csv", bare.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!(
        (t.rows(), t.report.comment_lines, t.report.header_line),
        (ROWS, 1, None)
    );
    assert_eq!(
        t.report.note("bare.csv").as_deref(),
        Some("bare.csv: 1 comment line skipped")
    );
    assert_eq!(t.names, ["c1", "c2", "c3"]);
    let e = read_path(f.path(), &strict()).unwrap_err().to_string();
    assert!(e.contains(":1: comment"), "{e}");
}

#[test]
fn matlab_scripts_with_expressions_after_the_data() {
    // The commonest tumble script: the data, then the least-squares set-up.
    let mut text = String::from("close all; clear all;\n% tumble data\nXYZ = [\n");
    for i in 0..ROWS {
        let v = values(i);
        text += &format!("{} {} {}\n", v[0], v[1], v[3]);
    }
    text += "];\nX = XYZ(:,1);\nY = XYZ(:,2);\nZ = XYZ(:,3);\nlen = length(X);\n";
    text += "A = [X Y.^2 Y Z.^2 Z ones(len, 1)];\nB = -X.^2;\np = A \\ B;\n";
    text += "plot3(X, Y, Z, '.')\nfigure; hold on;\n";
    let f = Scratch::new("tumble.m", text.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!((t.rows(), t.columns.len()), (ROWS, 3));
    assert_eq!(t.names, ["XYZ.1", "XYZ.2", "XYZ.3"]);
    for (k, c) in [0, 1, 3].into_iter().enumerate() {
        assert_eq!(col_mean(&t, k), mean(0..ROWS, c));
    }
    assert_eq!(t.report.skipped, 8, "{:?}", t.report.skipped_lines);
    let a = t
        .report
        .skipped_lines
        .iter()
        .find(|s| s.text.starts_with("A = "))
        .unwrap();
    assert!(a.reason.contains("expression"), "{a:?}");
    // --array asks for what it needs; asking for an expression gives its reason.
    let e = read_path(
        f.path(),
        &ReadOptions {
            arrays: Some(vec!["A".into()]),
            ..ReadOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("expression"), "{e}");
    assert!(read_path(f.path(), &strict()).is_err());
}

#[test]
fn utf16_logs_are_decoded() {
    let mut text = String::from("ax,ay,az\r\n");
    for i in 0..ROWS {
        let v = values(i);
        text += &format!("{},{},{}\r\n", v[0], v[2], v[4]);
    }
    let utf8 = Scratch::new("utf8.csv", text.as_bytes());
    let want = read_both(utf8.path(), &ReadOptions::default());
    for (be, bom) in [(false, true), (false, false), (true, true), (true, false)] {
        let mut units: Vec<u16> = Vec::new();
        if bom {
            units.push(0xfeff);
        }
        units.extend(text.encode_utf16());
        let bytes: Vec<u8> = units
            .iter()
            .flat_map(|u| if be { u.to_be_bytes() } else { u.to_le_bytes() })
            .collect();
        let f = Scratch::new("utf16.csv", &bytes);
        let t = read_both(f.path(), &ReadOptions::default());
        assert_eq!(t.columns, want.columns, "be {be} bom {bom}");
        assert_eq!(t.names, ["ax", "ay", "az"]);
        assert_eq!(t.report.encoding, if be { "UTF-16BE" } else { "UTF-16LE" });
        assert_eq!(t.report.bom, bom);
        assert_eq!((t.rows(), t.report.skipped), (ROWS, 0));
        for (k, c) in [0, 2, 4].into_iter().enumerate() {
            assert_eq!(col_mean(&t, k), mean(0..ROWS, c));
        }
    }
}

#[test]
fn inspect_ranks_a_still_gyroscope_first_and_hints_nanoseconds() {
    // A still MPU-9250 gyro at 100 Hz: bias (-380, 165, 5) counts plus white noise of about
    // 7 counts (uniform, from an LCG), time stamps in nanoseconds.
    let mut g = crate::support::Lcg(1);
    let mut noise = || ((g.next_u64() >> 33) % 25) as i64 - 12;
    let mut text = String::from("t_ns,gx,gy,gz\n");
    for i in 0..ROWS {
        let t = 1_700_000_000_000_000_000u64 + i as u64 * 10_000_000;
        text += &format!("{t},{},{},{}\n", -380 + noise(), 165 + noise(), 5 + noise());
    }
    let f = Scratch::new("log.csv", text.as_bytes());
    let i = inspect_path(f.path(), &ReadOptions::default()).unwrap();
    let t = i.time.as_ref().unwrap();
    assert_eq!(t.column, 1);
    assert!(
        t.hint
            .contains("100.00 Hz if in nanoseconds (--time-column 1 --time-scale 1e-9)"),
        "{t:?}"
    );
    let g = &i.groups[0];
    assert_eq!(g.columns, ["gx", "gy", "gz"]);
    assert_eq!(g.ranked[0].sensor, "gyroscope", "{:?}", g.ranked);
    assert!(g.guesses[0].contains("gyroscope"), "{:?}", g.guesses);
    // The same numbers under names that say nothing: the noise and the bias still rank the
    // gyroscope above a magnetometer whose |B| would be plausible (61.9 µT at 0.15 µT/LSB).
    let plain = text.replacen("t_ns,gx,gy,gz", "a,b,c,d", 1);
    let f = Scratch::new("still.csv", plain.as_bytes());
    let i = inspect_path(f.path(), &ReadOptions::default()).unwrap();
    let g = &i.groups[0];
    assert_eq!(g.ranked[0].sensor, "gyroscope", "{:?}", g.ranked);
    assert!(g.ranked.iter().any(|r| r.sensor == "magnetometer"));
}

/// Sizes of file each new class is written at: over the layout sample (the two-core block
/// reader reads the rest) and within it (read row by row only).
const SIZES: [usize; 2] = [ROWS, 40];

fn cols(list: &str) -> Option<Vec<ColumnSel>> {
    Some(ColumnSel::parse_list(list).unwrap())
}

/// `$` + `body` + `*hh`, the checksum the XOR of `body`'s bytes (NMEA 0183).
fn sentence(body: &str) -> String {
    let x = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{x:02X}")
}

/// A VN-100 `$VNYMR` body for row `i`: yaw, pitch, roll, mx, my, mz, ax, ay, az, gx, gy, gz
/// (the six values of row `i` and their negatives, in thousandths).
fn vnymr(i: usize) -> String {
    let v = values(i);
    let f: Vec<String> = (0..12)
        .map(|k| {
            let x = if k < 6 { v[k] } else { -v[k - 6] };
            format!("{:+011.6}", x as f64 / 1000.0)
        })
        .collect();
    format!("VNYMR,{}", f.join(","))
}

/// The mean of row values `c` (0..6 as in `values`, 6..12 their negatives) in thousandths.
fn vn_mean(rows: impl Iterator<Item = usize> + Clone, c: usize) -> f64 {
    let m = if c < 6 {
        mean(rows, c)
    } else {
        -mean(rows, c - 6)
    };
    m / 1000.0
}

#[test]
fn nmea_sentences_read_to_the_last_field_with_checksums_checked() {
    for n in SIZES {
        let mut text = String::new();
        let mut bad = Vec::new();
        for i in 0..n {
            let mut line = sentence(&vnymr(i));
            if i % 700 == 350 {
                // A corrupted sentence: one digit changed after the checksum was taken.
                line = line.replacen("+0", "+1", 1);
                bad.push(i);
            }
            text += &line;
            text += "\r\n";
        }
        let f = Scratch::new("vn100.txt", text.as_bytes());
        let t = read_both(f.path(), &ReadOptions::default());
        let r = &t.report;
        assert!(r.checksums);
        assert_eq!(t.columns.len(), 12, "{:?}", t.names);
        assert_eq!(r.column_fields, (2..=13).collect::<Vec<_>>());
        assert_eq!((t.rows(), r.skipped), (n - bad.len(), bad.len()));
        for (k, s) in r.skipped_lines.iter().enumerate() {
            assert_eq!(s.line, bad[k] + 1);
            assert!(s.reason.starts_with("NMEA checksum *"), "{}", s.reason);
            assert!(s.reason.contains("does not match"), "{}", s.reason);
        }
        let kept = (0..n).filter(|i| !bad.contains(i));
        // The last field (gz, before `*hh`) is data like the others.
        for c in 0..12 {
            let want = vn_mean(kept.clone(), c);
            assert!((col_mean(&t, c) - want).abs() < 1e-9, "column {c}");
        }
        // Fields as the file counts them, the label field 1: 11,12,13 are gx, gy, gz.
        let g = read_both(
            f.path(),
            &ReadOptions {
                columns: cols("11,12,13"),
                ..ReadOptions::default()
            },
        );
        for (k, c) in [9, 10, 11].into_iter().enumerate() {
            assert!((col_mean(&g, k) - vn_mean(kept.clone(), c)).abs() < 1e-9);
        }
        if n == ROWS {
            assert!(read_path(f.path(), &strict())
                .unwrap_err()
                .to_string()
                .contains(&format!(":{}: NMEA checksum", bad[0] + 1)));
        }
    }
}

#[test]
fn sentences_of_two_kinds_are_records() {
    // `$VNYMR` at every row, `$VNINS` (six fields) at every tenth.
    let mut text = String::new();
    for i in 0..ROWS {
        text += &sentence(&vnymr(i));
        text += "\n";
        if i % 10 == 0 {
            text += &sentence(&format!("VNINS,{i},1.5,-2.25,3,4,5"));
            text += "\n";
        }
    }
    let f = Scratch::new("vn-two.txt", text.as_bytes());
    let e = read_path(f.path(), &ReadOptions::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let m = e.to_string();
    assert!(
        m.contains("lines of 2 kinds of record") && m.contains("--record"),
        "{m}"
    );
    assert!(
        m.contains("$VNYMR (909 lines: c2, c3,") && m.contains("$VNINS (91 lines"),
        "{m}"
    );
    let opts = ReadOptions {
        record: Some("vnymr".into()),
        ..ReadOptions::default()
    };
    let t = read_both(f.path(), &opts);
    assert_eq!((t.rows(), t.columns.len(), t.report.skipped), (ROWS, 12, 0));
    assert_eq!(t.report.record.as_deref(), Some("$VNYMR"));
    let counts: Vec<(&str, usize)> = t
        .report
        .records
        .iter()
        .map(|k| (k.label.as_str(), k.lines))
        .collect();
    assert_eq!(counts, [("$VNYMR", ROWS), ("$VNINS", ROWS / 10)]);
    assert!((col_mean(&t, 11) - vn_mean(0..ROWS, 11)).abs() < 1e-9);
    let ins = read_both(
        f.path(),
        &ReadOptions {
            record: Some("$VNINS".into()),
            ..ReadOptions::default()
        },
    );
    assert_eq!((ins.rows(), ins.columns.len()), (ROWS / 10, 6));
    assert_eq!(ins.columns[2][7], -2.25);
}

#[test]
fn commented_headers_name_the_columns_with_units() {
    for n in SIZES {
        // EuRoC / TUM-VI / Kalibr imu0/data.csv.
        let mut euroc = String::from(
            "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],\
             a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
        );
        for i in 0..n {
            let v = values(i);
            euroc += &format!(
                "{},{},{},{},{},{},{}\n",
                1_403_636_579_758_555_392u64 + 5_000_000 * i as u64,
                v[0],
                v[1],
                v[2],
                v[3],
                v[4],
                v[5]
            );
        }
        let f = Scratch::new("data.csv", euroc.as_bytes());
        let t = read_both(f.path(), &ReadOptions::default());
        let r = &t.report;
        assert_eq!(r.header_line, Some(1));
        assert_eq!(r.comment_lines, 0);
        assert_eq!(
            t.names,
            [
                "timestamp",
                "w_RS_S_x",
                "w_RS_S_y",
                "w_RS_S_z",
                "a_RS_S_x",
                "a_RS_S_y",
                "a_RS_S_z"
            ]
        );
        assert_eq!(
            r.column_units,
            ["ns", "rad s^-1", "rad s^-1", "rad s^-1", "m s^-2", "m s^-2", "m s^-2"]
        );
        let opts = ReadOptions {
            columns: cols("w_RS_S_x,w_RS_S_y,w_RS_S_z"),
            time_column: Some(ColumnSel::Name("timestamp".into())),
            time_scale: 1e-9,
            ..ReadOptions::default()
        };
        let g = read_both(f.path(), &opts);
        assert_eq!(g.names, ["w_RS_S_x", "w_RS_S_y", "w_RS_S_z"]);
        for c in 0..3 {
            assert_eq!(col_mean(&g, c), mean(0..n, c));
        }
        let time = g.time_s.unwrap();
        assert!((time[1] - time[0] - 0.005).abs() < 1e-6);
        // The header's own spelling, unit and all, names the same column.
        let same = ReadOptions {
            columns: cols("a_RS_S_y [m s^-2]"),
            ..ReadOptions::default()
        };
        assert_eq!(read_both(f.path(), &same).columns[0], t.columns[5]);

        // ROS `rostopic echo -p`: `%` header, a text frame_id column.
        let mut ros = String::from(
            "%time,field.header.seq,field.header.stamp,field.header.frame_id,\
             field.angular_velocity.x,field.angular_velocity.y,field.angular_velocity.z\n",
        );
        for i in 0..n {
            let v = values(i);
            ros += &format!(
                "{},{i},{},imu_link,{},{},{}\n",
                1_500_000_000_000_000_000u64 + 10_000_000 * i as u64,
                1_500_000_000_000_000_000u64 + 10_000_000 * i as u64,
                v[3],
                v[4],
                v[5]
            );
        }
        let f = Scratch::new("imu.csv", ros.as_bytes());
        let t = read_both(
            f.path(),
            &ReadOptions {
                columns: cols(
                    "field.angular_velocity.x,field.angular_velocity.y,field.angular_velocity.z",
                ),
                ..ReadOptions::default()
            },
        );
        assert_eq!(t.report.header_line, Some(1));
        assert_eq!(
            t.report.skipped_columns[0].name.as_deref(),
            Some("field.header.frame_id")
        );
        for c in 0..3 {
            assert_eq!(col_mean(&t, c), mean(0..n, c + 3));
        }

        // A C++ logger: `# time tx ty tz wx wy wz`, spaces between values.
        let mut cpp = String::from("# pose log\n# time tx ty tz wx wy wz\n");
        for i in 0..n {
            let v = values(i);
            cpp += &format!(
                "{i} {} {} {} {} {} {}\n",
                v[0], v[1], v[2], v[3], v[4], v[5]
            );
        }
        let f = Scratch::new("pose.txt", cpp.as_bytes());
        let t = read_both(f.path(), &ReadOptions::default());
        assert_eq!(t.names, ["time", "tx", "ty", "tz", "wx", "wy", "wz"]);
        assert_eq!((t.report.header_line, t.report.comment_lines), (Some(2), 1));
        assert!(t.report.column_units.iter().all(String::is_empty));
    }
}

/// An Arduino sketch's serial output: a banner, then per sample a `time` line and one line
/// per sensor, `key= value |` pairs; every 997th sample a line the sketch printed by hand.
fn arduino(samples: usize) -> String {
    let mut text = String::from("MPU9250 + BNO055 test sketch\n");
    for i in 0..samples {
        let v = values(i);
        text += &format!("time : {}\n", 30709 + 10 * i);
        text += &format!("Gyro:\tx= {}.00 |\ty= {}.50 |\tz= {} |\n", v[0], v[1], v[2]);
        text += &format!("Linear:\tx= {} |\ty= {} |\tz= {} |\n", v[3], v[4], v[5]);
        text += &format!("Mag:\tx= {} |\ty= {} |\tz= {} |\n", v[2], v[1], v[0]);
        if i % 997 == 500 {
            text += "recalibrating...\n";
        }
    }
    text
}

#[test]
fn serial_logs_of_several_records_are_read_one_kind_at_a_time() {
    for n in SIZES {
        let f = Scratch::new("serial.txt", arduino(n).as_bytes());
        let e = read_path(f.path(), &ReadOptions::default()).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let m = e.to_string();
        for want in [
            "lines of 4 kinds of record",
            "time (",
            "Gyro (",
            ": x, y, z)",
            "Linear (",
            "Mag (",
            "--record LABEL (e.g. --record Gyro)",
        ] {
            assert!(m.contains(want), "{want:?} in {m}");
        }
        let gyro = ReadOptions {
            record: Some("gyro".into()),
            columns: cols("x,y,z"),
            ..ReadOptions::default()
        };
        let t = read_both(f.path(), &gyro);
        let r = &t.report;
        assert_eq!(t.names, ["x", "y", "z"]);
        assert_eq!(t.rows(), n);
        // The banner and the hand-printed lines stay skipped lines; the other kinds are not.
        let junk = 1 + (0..n).filter(|i| i % 997 == 500).count();
        assert_eq!(r.skipped, junk, "{:?}", r.skipped_lines);
        let counts: Vec<(&str, usize)> = r
            .records
            .iter()
            .map(|k| (k.label.as_str(), k.lines))
            .collect();
        assert_eq!(
            counts,
            [("time", n), ("Gyro", n), ("Linear", n), ("Mag", n)]
        );
        assert_eq!(mean_of(&t, 0), mean(0..n, 0));
        assert_eq!(mean_of(&t, 1), mean(0..n, 1) + 0.5);
        assert_eq!(mean_of(&t, 2), mean(0..n, 2));
        assert_eq!(
            r.note("serial.txt").as_deref(),
            Some(
                format!(
                    "serial.txt: read the Gyro records; passed over {} lines of other kinds",
                    3 * n
                )
                .as_str()
            )
        );
        let time = read_both(
            f.path(),
            &ReadOptions {
                record: Some("time".into()),
                ..ReadOptions::default()
            },
        );
        assert_eq!(time.names, ["time"]);
        assert_eq!(time.columns[0][n - 1], (30709 + 10 * (n - 1)) as f64);
        let e = read_path(
            f.path(),
            &ReadOptions {
                record: Some("Accel".into()),
                ..ReadOptions::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("no record kind \"Accel\""), "{e}");
        assert_eq!(e.exit_code(), 2);
    }
}

fn mean_of(t: &Table, c: usize) -> f64 {
    // Sums of values exact in binary (integers and halves) divided once.
    t.columns[c].iter().sum::<f64>() / t.rows() as f64
}

#[test]
fn one_label_on_every_line_reads_as_before() {
    // `Gyro: 1 2 3` on every line and `X: 0, Y: 0, Z: 0` are one kind: no --record needed.
    for n in SIZES {
        let mut plain = String::new();
        let mut xyz = String::from("=~=~=~= PuTTY log 2022.05.13 19:12:20 =~=~=~=\n");
        for i in 0..n {
            let v = values(i);
            plain += &format!("Gyro: {} {} {}\n", v[0], v[1], v[2]);
            xyz += &format!("X: {}, Y: {}, Z: {}\n", v[0], v[1], v[3]);
        }
        let f = Scratch::new("gyro.txt", plain.as_bytes());
        let t = read_both(f.path(), &ReadOptions::default());
        assert!(t.report.records.is_empty());
        assert_eq!((t.rows(), t.columns.len()), (n, 3));
        assert_eq!(col_mean(&t, 2), mean(0..n, 2));
        let f = Scratch::new("tumble.txt", xyz.as_bytes());
        let t = read_both(f.path(), &ReadOptions::default());
        assert_eq!(t.names, ["X", "Y", "Z"]);
        assert_eq!((t.rows(), t.report.skipped), (n, 1));
        assert_eq!(col_mean(&t, 2), mean(0..n, 3));
    }
}

#[test]
fn columns_named_for_the_sensor_are_picked() {
    let mut text = String::from("t,ax,ay,az,gx,gy,gz,mx,my,mz\n");
    for i in 0..ROWS {
        let v = values(i);
        text += &format!(
            "{i},{},{},{},{},{},{},{},{},{}\n",
            v[0], v[1], v[2], v[3], v[4], v[5], v[2], v[0], v[4]
        );
    }
    let f = Scratch::new("nine.csv", text.as_bytes());
    let by = |sensor| ReadOptions {
        sensor: Some(sensor),
        time_column: Some(ColumnSel::Index(1)),
        ..ReadOptions::default()
    };
    let g = read_path_vec3s(f.path(), &by(SensorKind::Gyro)).unwrap();
    assert_eq!(g.names, ["gx", "gy", "gz"]);
    let n = g.samples.len() as f64;
    assert_eq!(
        g.samples.iter().map(|s| s[1]).sum::<f64>() / n,
        mean(0..ROWS, 4)
    );
    let why = g.report.picked.as_deref().unwrap();
    assert!(
        why.contains("gx, gy, gz (fields 5, 6, 7) of 9: named for the gyroscope"),
        "{why}"
    );
    assert!(g.report.note("nine.csv").unwrap().contains(why));
    let t = read_both(f.path(), &by(SensorKind::Mag));
    assert_eq!(t.names, ["mx", "my", "mz"]);
    assert_eq!(col_mean(&t, 2), mean(0..ROWS, 4));
    // No sensor and three columns needed: two triples or more, refused naming them.
    let e = read_path_vec3s(f.path(), &ReadOptions::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let m = e.to_string();
    assert!(
        m.contains("3 column triples could be the x, y, z read: ax,ay,az (--columns 2,3,4) and gx,gy,gz (--columns 5,6,7) and mx,my,mz (--columns 8,9,10)")
            && m.contains("--sensor"),
        "{m}"
    );
    // No sensor, a table: every column, as before.
    assert_eq!(
        read_both(f.path(), &ReadOptions::default()).columns.len(),
        10
    );
    // Two triples named for the same sensor.
    let two = "ax,ay,az,acc_x,acc_y,acc_z\n1,2,3,4,5,6\n2,3,4,5,6,7\n";
    let accel = ReadOptions {
        sensor: Some(SensorKind::Accel),
        ..ReadOptions::default()
    };
    let e = read_bytes("two.csv", two.as_bytes(), &accel).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("2 column triples are named for the accelerometer: ax,ay,az (--columns 1,2,3) and acc_x,acc_y,acc_z (--columns 4,5,6)"),
        "{e}"
    );
    // The only x, y, z of a record, whatever the sensor.
    let f = Scratch::new("serial.txt", arduino(ROWS).as_bytes());
    let m = read_path_vec3s(
        f.path(),
        &ReadOptions {
            record: Some("Mag".into()),
            sensor: Some(SensorKind::Mag),
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert_eq!(m.names, ["x", "y", "z"]);
    assert_eq!(
        m.samples[3],
        [
            values(3)[2] as f64,
            values(3)[1] as f64,
            values(3)[0] as f64
        ]
    );
}

/// A serial log of one record kind (`Gyro:` lines) for its first 5000 lines, then `Mag:` lines
/// between them: both reader paths notice the new kind past the layout sample and refuse the
/// log as they refuse one whose first lines hold two kinds (exit 2, naming the kinds, the line
/// the new kind starts on and `--record`); `--record Gyro` reads every gyro line. A labelled
/// line that recurs only now and then (three `Error: 5` lines in 12000) stays a skipped line.
#[test]
fn a_record_kind_that_starts_past_the_sample_is_refused_on_both_paths() {
    let gyro_line = |i: usize| {
        let v = values(i);
        format!("Gyro:\tx= {} |\ty= {} |\tz= {} |\n", v[0], v[1], v[2])
    };
    let (mut text, mut line, mut first_mag) = (String::new(), 0, 0);
    for i in 0..8000 {
        text += &gyro_line(i);
        line += 1;
        if line >= 5000 {
            let v = values(i);
            text += &format!("Mag:\tx= {} |\ty= {} |\tz= {} |\n", v[3], v[4], v[5]);
            line += 1;
            if first_mag == 0 {
                first_mag = line;
            }
        }
    }
    assert_eq!(first_mag, 5001);
    let f = Scratch::new("late.txt", text.as_bytes());
    let blocks = read_path(f.path(), &ReadOptions::default()).unwrap_err();
    let (name, input) = open_path(f.path()).unwrap();
    let rows = for_each_row(&name, input, &ReadOptions::default(), |_| Ok(())).unwrap_err();
    assert_eq!(blocks.to_string(), rows.to_string(), "blocks vs row by row");
    assert_eq!(blocks.exit_code(), 2);
    let m = blocks.to_string();
    for want in [
        "5001",
        "a new kind of record starts here: lines labelled Mag (3001 lines from line 5001 on)",
        "after the first lines held only Gyro records",
        "2 kinds of record (Gyro, Mag)",
        "--record LABEL (e.g. --record Mag)",
    ] {
        assert!(m.contains(want), "{want:?} in {m}");
    }
    let t = read_both(
        f.path(),
        &ReadOptions {
            record: Some("Gyro".into()),
            columns: cols("x,y,z"),
            ..ReadOptions::default()
        },
    );
    assert_eq!(t.rows(), 8000);
    assert_eq!(mean_of(&t, 2), mean(0..8000, 2));
    // Now and then a labelled line: skipped, counted, not a kind.
    let mut text = String::new();
    for i in 0..12000 {
        text += &gyro_line(i);
        if i % 3000 == 2999 {
            text += "Error: 5\n";
        }
    }
    let f = Scratch::new("stray.txt", text.as_bytes());
    let t = read_both(f.path(), &ReadOptions::default());
    assert_eq!(t.rows(), 12000);
    assert_eq!(t.report.skipped, 4, "{:?}", t.report.skipped_lines);
}
