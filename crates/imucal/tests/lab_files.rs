//! Every real log under `../shared/data` reads, with the right number of data rows and the
//! right first and last values.
//!
//! How the expected figures were derived, independently of imucal, with shell tools on the
//! files themselves (PROVENANCE.tsv's counts are non-empty lines, banners and headers included):
//!
//! * non-empty lines: `tr '\r' '\n' < F | grep -c '[^[:space:]]'` (tr turns CR-only and CRLF
//!   endings into LF; CRLF then yields empty lines, which `grep -c .` ignores);
//! * rows of three numbers: `tr '\r' '\n' < F | grep -cE "^ *$N *, *$N *, *$N *$"` with
//!   `N='[-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?'` (six fields for the 6-column files;
//!   `grep -c 'X: -\?[0-9]*, Y: -\?[0-9]*, Z: -\?[0-9]*.$'` for the labelled logs);
//! * leading all-zero rows: `head` of the file (`0,0,0` or `X: 0, Y: 0, Z: 0` on line 1);
//! * the lines that do not fit were looked at one by one (`grep -nv` of the pattern) and
//!   are listed per file below;
//! * first/last values: `head`/`tail` of the rows that fit, after the dropped zero rows.
//!
//! So `rows` = matching rows − leading zero rows, and `skipped` = non-empty lines − matching
//! rows − header line − comment lines; comment lines (counted apart, [`COMMENTS`]):
//! `tr '\r' '\n' < F | grep -caE '^[[:space:]]*[#%]'`.

use imucal::io::{read_path, ColumnSel, ReadOptions, Table};
use imucal_testdata::shared_file;

struct Case {
    path: &'static str,
    rows: usize,
    cols: usize,
    skipped: usize,
    zeros: usize,
    first: &'static [f64],
    last: &'static [f64],
}

const fn case(
    path: &'static str,
    rows: usize,
    cols: usize,
    skipped: usize,
    zeros: usize,
    first: &'static [f64],
    last: &'static [f64],
) -> Case {
    Case {
        path,
        rows,
        cols,
        skipped,
        zeros,
        first,
        last,
    }
}

#[rustfmt::skip]
const CASES: &[Case] = &[
    // 1000 six-integer rows.
    case("lab/course_tumble_sim_1000.csv", 1000, 6, 0, 0, &[-24351.0, -16888.0, -13607.0, -482.0, -295.0, -102.0], &[3896.0, -8635.0, -2267.0, -18.0, -174.0, 54.0]),
    // 1001 rows, line 1 is 0,0,0.
    case("lab/jakerevino_2022_BNO055/AccelTumbleData.csv", 1000, 3, 0, 1, &[73.0, 28.0, 996.0], &[-201.0, -750.0, -632.0]),
    // 500 rows, line 1 is 0,0,0.
    case("lab/jakerevino_2022_BNO055/Gyro10sec_data.csv", 499, 3, 0, 1, &[-26.0, -27.0, 8.0], &[-9.0, -62.0, 38.0]),
    // 180052 non-empty lines: 180046 rows (line 1 is 0,0,0; a second 0,0,0 on line 53 is not
    // leading) and six `,,` lines (47-52).
    case("lab/jakerevino_2022_BNO055/Gyro1hr_data.csv", 180045, 3, 6, 1, &[1.0, -48.0, -11.0], &[-4.0, 5.0, 2.0]),
    case("lab/jakerevino_2022_BNO055/MagTumbleData.csv", 983, 3, 0, 0, &[-485.0, 782.0, -336.0], &[226.0, 272.0, 754.0]),
    // Header + 2302 quoted rows with a trailing comma; the last, `"24205","4",,,,,,`, is cut.
    case("lab/jameshuan_2025_BNO055/Lab4_AccelMagTumble2Min.csv", 2301, 7, 1, 0, &[0.0, -96081.117188, 0.036926, 0.191248, 0.924208, -6974.095703, 3122.419922], &[117.517, -93027.570312, 0.462919, -0.707695, -0.478141, 10156.396484, -39070.0625]),
    // Header + 3750 rows; the last, `24205,NaN,NaN,NaN,NaN,NaN,4`, is not data.
    case("lab/jameshuan_2025_BNO055/Lab4_AccelMagTumble3min.csv", 3749, 7, 1, 0, &[0.0, 0.086436, 0.016398, 0.997237, -7017.907715, 3035.959961, -96081.117188], &[117.517, 0.462919, -0.707695, -0.478141, 10156.396484, -39070.0625, -93027.570312]),
    // Header + 3576 quoted rows.
    case("lab/jameshuan_2025_BNO055/Lab4_AccelMagTumble3minBest.csv", 3576, 7, 0, 0, &[113.725, -0.056937, -0.072508, 1.002171, 1077.0, 242.0, -1318.0], &[278.773, 0.766168, -0.188087, 0.593605, 107.0, 999.0, -752.0]),
    // Header + 3257 quoted rows; the last, `"150.973","42",,,,,,`, is cut.
    case("lab/jameshuan_2025_BNO055/Lab4_AccelMagTumbleNoCal.csv", 3256, 7, 1, 0, &[0.0, 191.0, 107.0, 1070.0, 581.0, 349.0, -1161.0], &[150.926, 36.0, 331.0, 998.0, 843.0, 166.0, -1227.0]),
    // 1404 lines; line 1 (`.01`) is the tail of a cut row.
    case("lab/jameshuan_2025_BNO055/acc_calibrated.csv", 1403, 3, 1, 0, &[0.02, -0.01, 1.01], &[0.02, -0.01, 1.00]),
    case("lab/jameshuan_2025_BNO055/acc_raw.csv", 2148, 3, 0, 0, &[-24.0, -38.0, 979.0], &[129.0, -205.0, 1037.0]),
    // CR-only line endings.
    case("lab/jameshuan_2025_BNO055/gyro_10min.csv", 23278, 3, 0, 0, &[230.0, -14.0, 9.0], &[-45.0, -20.0, -253.0]),
    case("lab/jameshuan_2025_BNO055/gyro_10sec.csv", 498, 3, 0, 0, &[2.0, -61.0, 44.0], &[-23.0, -22.0, 29.0]),
    case("lab/jameshuan_2025_BNO055/gyro_x.csv", 306, 3, 0, 0, &[9.0, -36.0, 4.0], &[0.0, 21.0, -226.0]),
    case("lab/jameshuan_2025_BNO055/gyro_y.csv", 298, 3, 0, 0, &[-29.0, -7.0, 21.0], &[-24.0, -3.0, 0.0]),
    case("lab/jameshuan_2025_BNO055/gyro_z.csv", 345, 3, 0, 0, &[-33.0, -27.0, 36.0], &[-16.0, 23.0, -14.0]),
    // CR-only; first line `, 13898.48, 42930.87` and last line cut mid-row.
    case("lab/jameshuan_2025_BNO055/mag_calibrated.csv", 7113, 3, 2, 0, &[21570.54, 13437.99, 42489.04], &[15164.85, 20010.46, 39248.98]),
    case("lab/jameshuan_2025_BNO055/mag_raw.csv", 1632, 3, 0, 0, &[-506.0, 203.0, -1040.0], &[-576.0, 209.0, -918.0]),
    // One integer per line.
    case("lab/kuipman_2022_BNO055/accelx.txt", 3427, 1, 0, 0, &[962.0], &[-1022.0]),
    case("lab/kuipman_2022_BNO055/accely.txt", 3427, 1, 0, 0, &[942.0], &[-1022.0]),
    case("lab/kuipman_2022_BNO055/accelz.txt", 3427, 1, 0, 0, &[977.0], &[-1016.0]),
    case("lab/kuipman_2022_BNO055/magx.txt", 3332, 1, 0, 0, &[-882.0], &[1037.0]),
    case("lab/kuipman_2022_BNO055/magy.txt", 3332, 1, 0, 0, &[-640.0], &[1207.0]),
    // Blank lines at the end.
    case("lab/kuipman_2022_BNO055/magz.txt", 3332, 1, 0, 0, &[28.0], &[815.0]),
    // Labelled `X: a, Y: b, Z: c` lines.
    case("lab/kuipman_2022_BNO055/gyro_XYZ_hour.txt", 2023, 3, 0, 0, &[19.0, -40.0, 24.0], &[0.0, -36.0, 14.0]),
    case("lab/kuipman_2022_BNO055/gyro_fast.txt", 437, 3, 0, 1, &[-13.0, -29.0, 6.0], &[16.0, -13.0, -2.0]),
    case("lab/kuipman_2022_BNO055/gyro_slow.txt", 436, 3, 0, 1, &[91.0, -66.0, -13.0], &[-20.0, 22.0, 33.0]),
    // 6527 CRLF lines: 6526 integers (lines 1-2 are 0) and line 439, a run of 54919 NUL
    // bytes before a `0` (`grep -caP '\x00'` = 1 line).
    case("lab/kuipman_2022_BNO055/gyro_slow_y.txt", 6524, 1, 1, 2, &[-204.0], &[17.0]),
    // PuTTY banner, then 12192 labelled lines of which the first is X: 0, Y: 0, Z: 0.
    case("lab/kuipman_2022_BNO055/tumblea.txt", 12191, 3, 1, 1, &[-23.0, -56.0, 984.0], &[54.0, -46.0, 975.0]),
    case("lab/kuipman_2022_BNO055/tumblem.txt", 2023, 3, 0, 0, &[298.0, 1237.0, -84.0], &[441.0, 469.0, -988.0]),
    // CRLF, no header. PROVENANCE says 180000 rows; the file has 180001.
    case("lab/xingyuzhou_2020_MPU9250/GYRO_1HR.csv", 180001, 3, 0, 0, &[-392.0, 163.0, 12.0], &[-372.0, 168.0, 18.0]),
    case("lab/xingyuzhou_2020_MPU9250/GYRO_DATA.csv", 501, 3, 0, 0, &[-383.0, 153.0, -4.0], &[-373.0, 157.0, 4.0]),
    case("lab/xingyuzhou_2020_MPU9250/Lab4_Part5_BIAS.csv", 501, 3, 0, 0, &[-387.0, 169.0, -3.0], &[-370.0, 164.0, -3.0]),
    case("lab/xingyuzhou_2020_MPU9250/Lab4_Part5_GyroData.csv", 1547, 3, 0, 0, &[-316.0, 174.0, -11.0], &[-23378.0, -5755.0, -874.0]),
    case("lab/xingyuzhou_2020_MPU9250/Lab4_part8_tumble_accel_3min.csv", 4684, 3, 0, 0, &[1240.0, 808.0, 17168.0], &[12888.0, 15128.0, 8.0]),
    case("lab/xingyuzhou_2020_MPU9250/magdata.csv", 2222, 3, 0, 0, &[-117.0, 187.0, -279.0], &[-55.0, 127.0, -95.0]),
    case("lab/xingyuzhou_2020_MPU9250/part6_gyroX90.csv", 907, 3, 0, 0, &[-399.0, 148.0, 15.0], &[-378.0, 137.0, -10.0]),
    case("lab/xingyuzhou_2020_MPU9250/part6_gyroY90.csv", 1739, 3, 0, 0, &[-379.0, 144.0, 12.0], &[-390.0, 154.0, 11.0]),
    // Last line `-3,,` is cut.
    case("lab/xingyuzhou_2020_MPU9250/part6_gyroZ90.csv", 1044, 3, 1, 0, &[-405.0, 130.0, 32.0], &[-409.0, 152.0, 16.0]),
    case("lab/xingyuzhou_2020_MPU9250/part6_rawgyro.csv", 501, 3, 0, 0, &[-387.0, 138.0, 9.0], &[-401.0, 143.0, 13.0]),
    case("lab/xingyuzhou_2020_MPU9250/part8_tumble_accel_3min.csv", 6355, 3, 0, 0, &[1240.0, 808.0, 17168.0], &[-6488.0, 9472.0, 13296.0]),
    // Last line `33,2,` is cut.
    case("lab/xingyuzhou_2020_MPU9250/part8_tumble_mag_2min.csv", 4683, 3, 1, 0, &[129.0, 285.0, -75.0], &[34.0, 246.0, -398.0]),
    case("magnetometer/icm20948_acc.csv", 300, 3, 0, 0, &[-1416.0, 6632.0, 15360.0], &[-15472.0, 4296.0, -1664.0]),
    case("magnetometer/icm20948_mag.csv", 300, 3, 0, 0, &[-231.0, 29.0, 161.0], &[155.0, -88.0, -142.0]),
    // Two `#` comment lines, then 1001 phase values of which the first is 0.
    case("allan/PHASE.DAT", 1000, 1, 0, 1, &[8.511601033439709e-02], &[9.908740494779522e-14]),
    // Three `#` comment lines, the header `index,phase,freq`, ten rows; the last, `9,0.00000,`,
    // has no freq (9 values, as its comment says).
    case("allan/nbs14_10point.csv", 9, 3, 1, 0, &[0.0, 0.0, 892.0], &[8.0, 111.88889, 677.0]),
    // Whitespace-separated, time in column 1 (see xsens_matrices_with_time).
    case("multiposition/xsens_acc.txt", 51175, 4, 0, 0, &[0.02984, 33108.0, 33329.0, 36429.0], &[511.718, 35290.0, 35137.0, 27631.0]),
    case("multiposition/xsens_gyro.txt", 51175, 4, 0, 0, &[0.02984, 32786.0, 32429.0, 32499.0], &[511.718, 48789.0, 17563.0, 13676.0]),
];

/// The logs of [`CASES`] with `#` or `%` comment lines, and how many; every other has none.
const COMMENTS: &[(&str, usize)] = &[("allan/PHASE.DAT", 2), ("allan/nbs14_10point.csv", 3)];

/// The MATLAB array `name` of the script `path`, read alone.
fn read_array(path: &std::path::Path, name: &str) -> Table {
    let opts = ReadOptions {
        arrays: Some(vec![name.into()]),
        ..ReadOptions::default()
    };
    read_path(path, &opts).unwrap()
}

/// MATLAB scripts, read by the tests below (`matlab_*`); and the files under the shared
/// directory that are not logs but reference results (tool outputs, calibration files).
const OTHER_FILES: &[&str] = &[
    "PROVENANCE.tsv",
    "lab/EllipseXYData.m",
    "lab/jakerevino_2022_BNO055/AccelMagXYZData.m",
    "lab/jakerevino_2022_BNO055/AccelerometerXYZData.m",
    "lab/jakerevino_2022_BNO055/MagnetometerXYZData.m",
    "lab/jakerevino_2022_BNO055/RotationalXYZData.m",
    "allan/PHASE_stable32_adev.txt",
    "allan/PHASE_stable32_oadev.txt",
    "lab/course_reference_outputs.txt",
    "magnetometer/icm20948_acc_magneto.lis",
    "magnetometer/icm20948_mag_magneto.lis",
    "multiposition/xsens_acc_imu_tk.calib",
    "multiposition/xsens_gyro_imu_tk.calib",
];

/// Every file of the shared directory is a case above or listed in [`OTHER_FILES`]: a real
/// log added there fails this test until its expected rows and columns are written down.
#[test]
fn every_shared_file_is_covered() {
    let Some(root) =
        shared_file("PROVENANCE.tsv").and_then(|p| p.parent().map(|d| d.to_path_buf()))
    else {
        return;
    };
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(&root, &mut files);
    let missing: Vec<String> = files
        .iter()
        .map(|p| {
            p.strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/")
        })
        .filter(|rel| !CASES.iter().any(|c| c.path == rel) && !OTHER_FILES.contains(&rel.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "shared files without an expected reading: {missing:?}"
    );
}

fn row(t: &Table, i: usize) -> Vec<f64> {
    t.columns.iter().map(|c| c[i]).collect()
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn every_lab_log_reads_with_the_right_rows_and_values() {
    let mut failures = Vec::new();
    for c in CASES {
        let Some(path) = shared_file(c.path) else {
            continue;
        };
        let t = match read_path(&path, &ReadOptions::default()) {
            Ok(t) => t,
            Err(e) => {
                failures.push(format!("{}: {e}", c.path));
                continue;
            }
        };
        let got = (
            t.rows(),
            t.columns.len(),
            t.report.skipped,
            t.report.comment_lines,
            t.report.leading_zero_rows,
        );
        let comments = COMMENTS
            .iter()
            .find(|(p, _)| *p == c.path)
            .map_or(0, |(_, n)| *n);
        let want = (c.rows, c.cols, c.skipped, comments, c.zeros);
        if got != want {
            failures.push(format!(
                "{}: (rows, cols, skipped, comments, zeros) {got:?} != {want:?}",
                c.path
            ));
            continue;
        }
        if row(&t, 0) != c.first || row(&t, t.rows() - 1) != c.last {
            failures.push(format!(
                "{}: first {:?} last {:?}",
                c.path,
                row(&t, 0),
                row(&t, t.rows() - 1)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn header_and_label_names() {
    let names =
        |rel: &str| shared_file(rel).map(|p| read_path(&p, &ReadOptions::default()).unwrap().names);
    if let Some(n) = names("lab/jameshuan_2025_BNO055/Lab4_AccelMagTumble2Min.csv") {
        assert_eq!(
            n,
            [
                "timestamp",
                "Mag_z",
                "Accel_x",
                "Accel_y",
                "Accel_z",
                "Mag_x",
                "Mag_y"
            ]
        );
    }
    if let Some(n) = names("lab/kuipman_2022_BNO055/tumblea.txt") {
        assert_eq!(n, ["X", "Y", "Z"]);
    }
    // Columns by name, in a different order from the file's; the time column by the header's
    // own spelling (`timestamp(ms)`: `timestamp` in `ms`).
    if let Some(p) = shared_file("lab/jameshuan_2025_BNO055/Lab4_AccelMagTumble2Min.csv") {
        let opts = ReadOptions {
            columns: Some(ColumnSel::parse_list("Mag_x,Mag_y,Mag_z").unwrap()),
            time_column: Some(ColumnSel::Name("timestamp(ms)".into())),
            ..ReadOptions::default()
        };
        let t = read_path(&p, &opts).unwrap();
        assert_eq!(row(&t, 0), [-6974.095703, 3122.419922, -96081.117188]);
        assert_eq!(t.time_s.as_ref().unwrap()[1], 0.049);
    }
}

/// The course's 2-D ellipse data: two 150-sample arrays and `R = 1`, as the lead's ellipse fit
/// will read it (`arrays: Xmeas, Ymeas`). Counts from
/// `sed -n '/^Xmeas = \[/,/\]/p' F | tr -s ' [];' '\n' | grep -cE '^-?[0-9.]+$'` (150 each).
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn matlab_ellipse_arrays() {
    let Some(p) = shared_file("lab/EllipseXYData.m") else {
        return;
    };
    let opts = ReadOptions {
        arrays: Some(vec!["Xmeas".into(), "Ymeas".into()]),
        ..ReadOptions::default()
    };
    let t = read_path(&p, &opts).unwrap();
    assert_eq!(t.names, ["Xmeas", "Ymeas"]);
    assert_eq!(t.rows(), 150);
    assert_eq!(row(&t, 0), [0.9347, -2.2060]);
    assert_eq!(row(&t, 149), [1.5444, -0.3000]);
    assert_eq!(t.report.scalar("R"), Some(1.0));
    assert_eq!(t.report.format, "matlab");
    // Both arrays have 150 samples, so without a selection they are read side by side too.
    let all = read_path(&p, &ReadOptions::default()).unwrap();
    assert_eq!(all.columns, t.columns);
}

/// Six-position arrays of the BNO055 lab. Array sizes by the same sed/grep count as above:
/// six arrays of 500 in AccelerometerXYZData.m; magZNeg 496, magZPos 496 (its `];` stands on
/// a line of its own), magYNeg 546, magYPos 546, magXPos 496, magXNeg 496 in
/// MagnetometerXYZData.m; 501 each in RotationalXYZData.m.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn matlab_six_position_arrays() {
    if let Some(p) = shared_file("lab/jakerevino_2022_BNO055/AccelerometerXYZData.m") {
        let t = read_path(&p, &ReadOptions::default()).unwrap();
        assert_eq!(
            t.names,
            ["yneg", "ypos", "xneg", "xpos", "zAccelUp", "zAccelDwn"]
        );
        assert_eq!(t.rows(), 500);
        assert_eq!(row(&t, 0), [-980.0, 1003.0, -1028.0, 987.0, 984.0, -1017.0]);
        assert_eq!(
            row(&t, 499),
            [-986.0, 1009.0, -1031.0, 990.0, 984.0, -1009.0]
        );
        assert_eq!(t.report.scalar("Gravity"), Some(16384.0));
        assert_eq!(
            t.report.skipped, 0,
            "close all; clear all; are not data but not junk"
        );
    }
    if let Some(p) = shared_file("lab/jakerevino_2022_BNO055/MagnetometerXYZData.m") {
        let e = read_path(&p, &ReadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("--array"), "{e}");
        let sizes: Vec<(String, usize)> = {
            let opts = ReadOptions {
                arrays: Some(vec!["magYNeg".into(), "magYPos".into()]),
                ..ReadOptions::default()
            };
            let t = read_path(&p, &opts).unwrap();
            assert_eq!(t.rows(), 546);
            assert_eq!(row(&t, 0), [-949.0, 966.0]);
            assert_eq!(row(&t, 545), [-1495.0, 758.0]);
            t.report
                .arrays
                .iter()
                .map(|a| (a.name.clone(), a.rows))
                .collect()
        };
        let want = [
            ("magZNeg", 496),
            ("magZPos", 496),
            ("magYNeg", 546),
            ("magYPos", 546),
            ("magXPos", 496),
            ("magXNeg", 496),
        ];
        assert_eq!(sizes, want.map(|(n, r)| (n.to_string(), r)));
        let t = read_array(&p, "magZPos");
        assert_eq!((t.columns[0][0], t.columns[0][495]), (274.0, 118.0));
        assert_eq!(t.report.scalar("HorizInt"), Some(23.3328));
    }
    if let Some(p) = shared_file("lab/jakerevino_2022_BNO055/RotationalXYZData.m") {
        let t = read_path(&p, &ReadOptions::default()).unwrap();
        assert_eq!(t.names, ["Xrotation", "Zrotation", "Yrotation"]);
        assert_eq!(t.rows(), 500, "501 samples, the first 0,0,0");
        assert_eq!(t.report.leading_zero_rows, 1);
    }
    if let Some(p) = shared_file("lab/jakerevino_2022_BNO055/AccelMagXYZData.m") {
        let t = read_array(&p, "magXNeg");
        assert_eq!(t.rows(), 496);
        assert_eq!(t.report.arrays.len(), 12);
    }
}

/// imu_tk's Xsens recordings: whitespace-separated `%e` numbers, time in column 1.
/// 51175 lines (`wc -l`), all rows of four numbers; first/last by head/tail.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn xsens_matrices_with_time() {
    for (rel, first, last) in [
        (
            "multiposition/xsens_acc.txt",
            [33108.0, 33329.0, 36429.0],
            [35290.0, 35137.0, 27631.0],
        ),
        (
            "multiposition/xsens_gyro.txt",
            [32786.0, 32429.0, 32499.0],
            [48789.0, 17563.0, 13676.0],
        ),
    ] {
        let Some(p) = shared_file(rel) else { continue };
        let opts = ReadOptions {
            time_column: Some(ColumnSel::Index(1)),
            ..ReadOptions::default()
        };
        let t = read_path(&p, &opts).unwrap();
        assert_eq!(t.report.separator, "whitespace");
        assert_eq!(t.rows(), 51175);
        assert_eq!(row(&t, 0), first);
        assert_eq!(row(&t, 51174), last);
        let time = t.time_s.unwrap();
        assert_eq!((time[0], time[51174]), (0.02984, 511.718));
    }
}
