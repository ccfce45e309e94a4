//! The reader's classes of log through the `imucal` binary (issue 27): NMEA sentences with
//! checksums, commented headers with units, serial logs of several record kinds
//! (`--record`), and the x, y, z columns picked for the sensor. Each file is written here;
//! 3000 rows or more, so the rows past the layout sample go through the two-core reader.

use crate::common::{imucal_text, p, Dir};

const ROWS: usize = 3000;

/// A still gyroscope's rate on axis `k` at row `i`: a bias and a small integer-derived
/// scatter, in deg/s.
fn rate(i: usize, k: usize) -> f64 {
    let bias = [0.25, -0.5, 1.0][k];
    bias + (((i * (7 + 5 * k)) % 23) as f64 - 11.0) / 1000.0
}

/// `$body*hh`, the checksum the XOR of `body`'s bytes (NMEA 0183).
fn sentence(body: &str) -> String {
    let x = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{x:02X}")
}

/// A VN-100 `$VNYMR` log: yaw, pitch, roll, mx, my, mz, ax, ay, az, gx, gy, gz (rad/s here),
/// with sentence `bad` corrupted after its checksum was taken.
fn vn100(bad: usize) -> String {
    let mut text = String::new();
    for i in 0..ROWS {
        let g: Vec<String> = (0..3).map(|k| format!("{:+010.6}", rate(i, k))).collect();
        let mut s = sentence(&format!(
            "VNYMR,-166.703,+001.162,-002.500,+000.101,+000.202,+000.303,-000.050,+000.010,\
             -009.800,{}",
            g.join(",")
        ));
        if i == bad {
            s = s.replacen("-166", "-167", 1);
        }
        text += &s;
        text += "\r\n";
    }
    text
}

#[test]
fn nmea_logs_read_their_last_field_and_skip_a_failed_checksum() {
    let dir = Dir::new("vn100");
    let f = dir.file("vn100.txt", &vn100(1234));
    let (code, out, err) = imucal_text(&[
        "gyro",
        "bias",
        p(&f),
        "--columns",
        "11,12,13",
        "--rate",
        "40",
    ]);
    assert_eq!(code, 0, "{err}");
    // The z axis is the sentence's last field, before `*hh`.
    let mean = |k: usize| {
        (0..ROWS)
            .filter(|&i| i != 1234)
            .map(|i| rate(i, k))
            .sum::<f64>()
            / (ROWS - 1) as f64
    };
    let z = out.lines().find(|l| l.starts_with("z ")).unwrap();
    let bias: f64 = z.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!((bias - mean(2)).abs() < 1e-6, "{out}");
    assert!(
        err.contains("skipped 1 line that is not data (first: line 1235: not data")
            || err.contains("line 1235: NMEA checksum *"),
        "{err}"
    );
    assert!(
        err.contains("NMEA checksum *") && err.contains("does not match"),
        "{err}"
    );
    let (code, out, _) = imucal_text(&["inspect", p(&f)]);
    assert_eq!(code, 0);
    assert!(out.contains("checksums NMEA *hh checked"), "{out}");
    assert!(out.contains("line 1235: NMEA checksum"), "{out}");
}

/// An Arduino sketch's serial output, one line per sensor per sample.
fn arduino() -> String {
    let mut text = String::from("BNO055 test sketch\n");
    for i in 0..ROWS {
        text += &format!("time : {}\n", 30709 + 10 * i);
        text += &format!(
            "Gyro:\tx= {:.3} |\ty= {:.3} |\tz= {:.3} |\n",
            rate(i, 0),
            rate(i, 1),
            rate(i, 2)
        );
        text += "Linear:\tx= -0.10 |\ty= 0.05 |\tz= 9.71 |\n";
        text += "Mag:\tx= 21.3 |\ty= -4.5 |\tz= -40.1 |\n";
    }
    text
}

#[test]
fn serial_logs_of_several_kinds_need_record() {
    let dir = Dir::new("serial");
    let f = dir.file("serial.txt", &arduino());
    let (code, _, err) = imucal_text(&["gyro", "bias", p(&f), "--rate", "100"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "error: {}: lines of 4 kinds of record, each starting with its label in the first \
             1000 lines: time (250 lines: time), Gyro (250 lines: x, y, z), Linear (250 lines: \
             x, y, z), Mag (249 lines: x, y, z); read one kind at a time with --record LABEL \
             (e.g. --record Gyro)",
            p(&f)
        )),
        "{err}"
    );
    let (code, out, err) = imucal_text(&[
        "gyro",
        "bias",
        p(&f),
        "--rate",
        "100",
        "--record",
        "Gyro",
        "--columns",
        "x,y,z",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("read the Gyro records; passed over 9000 lines of other kinds"),
        "{err}"
    );
    assert!(out.contains("(3000 samples"), "{out}");
    // inspect lists the kinds with their counts in the whole file and their columns.
    let (code, out, _) = imucal_text(&["inspect", p(&f)]);
    assert_eq!(code, 0);
    for k in [
        "record    time: 3000 lines (1 column: time)",
        "record    Gyro: 3000 lines (3 columns: x, y, z)",
        "record    Mag: 3000 lines (3 columns: x, y, z)",
        "--record LABEL, e.g. --record Gyro",
    ] {
        assert!(out.contains(k), "{k:?} in {out}");
    }
    let (code, out, _) = imucal_text(&["inspect", p(&f), "--record", "mag"]);
    assert_eq!(code, 0);
    assert!(out.contains("record    Mag (read): 3000 lines"), "{out}");
    assert!(
        out.contains("rows      3000 data rows in 12001 lines"),
        "{out}"
    );
    let (code, _, err) = imucal_text(&["inspect", p(&f), "--record", "Accel"]);
    assert_eq!(code, 2);
    assert!(
        err.contains(
            "--record Accel: no record kind \"Accel\" in the first 1000 lines; the kinds are time"
        ),
        "{err}"
    );
}

#[test]
fn commented_headers_give_names_and_units() {
    let dir = Dir::new("euroc");
    let mut text = String::from(
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],\
         a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
    );
    for i in 0..ROWS {
        text += &format!(
            "{},{},{},{},0.1,-0.2,9.8\n",
            1_403_636_579_758_555_392u64 + 5_000_000 * i as u64,
            rate(i, 0),
            rate(i, 1),
            rate(i, 2)
        );
    }
    let f = dir.file("data.csv", &text);
    let (code, out, _) = imucal_text(&["inspect", p(&f)]);
    assert_eq!(code, 0);
    assert!(out.contains("header    line 1"), "{out}");
    assert!(
        out.contains("units     timestamp [ns], w_RS_S_x [rad s^-1], w_RS_S_y [rad s^-1]"),
        "{out}"
    );
    let (code, out, err) = imucal_text(&[
        "gyro",
        "bias",
        p(&f),
        "--columns",
        "w_RS_S_x,w_RS_S_y,w_RS_S_z",
        "--time-column",
        "timestamp",
        "--time-scale",
        "1e-9",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(3000 samples, 15.00 s)"), "{out}");
    // Without --columns: the triple named for the gyroscope (w_...), with a note why.
    let (code, _, err) = imucal_text(&[
        "gyro",
        "bias",
        p(&f),
        "--time-column",
        "timestamp",
        "--time-scale",
        "1e-9",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("read columns w_RS_S_x, w_RS_S_y, w_RS_S_z (fields 2, 3, 4) of 6: named for the gyroscope"),
        "{err}"
    );
}

#[test]
fn two_triples_for_the_sensor_are_refused_naming_both() {
    let dir = Dir::new("two-gyros");
    let mut text = String::from("t,gx,gy,gz,gyro2_x,gyro2_y,gyro2_z\n");
    for i in 0..ROWS {
        let g: Vec<String> = (0..3).map(|k| rate(i, k).to_string()).collect();
        text += &format!("{},{},{}\n", i, g.join(","), g.join(","));
    }
    let f = dir.file("two.csv", &text);
    let (code, _, err) = imucal_text(&["gyro", "bias", p(&f), "--time-column", "t"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("2 column triples are named for the gyroscope: gx,gy,gz (--columns 2,3,4) and gyro2_x,gyro2_y,gyro2_z (--columns 5,6,7); choose one with --columns"),
        "{err}"
    );
}
