//! The 2-D ellipse and naive fits on the lab's real files, against published and
//! independently computed numbers.
//!
//! The `.m` files are parsed here by a few lines of test code (not by imucal's reader), so
//! these tests check the fits alone.

use imucal::fit::ellipse::{fit_ellipse, EllipseMethod};
use imucal::fit::naive::{six_position, split_by_sign, SixPositionOptions};
use imucal_testdata::shared_file;

/// The numbers of the MATLAB array `name = [ ... ];` in `text`, first column.
fn matlab_column(text: &str, name: &str) -> Vec<f64> {
    let start = text
        .lines()
        .position(|l| l.trim_start().starts_with(name) && l.contains('['))
        .unwrap_or_else(|| panic!("array {name} not found"));
    let mut out = Vec::new();
    for line in text.lines().skip(start) {
        let body = line.split_once('[').map_or(line, |(_, b)| b);
        let body_end = body.split_once(']');
        let row = body_end.map_or(body, |(b, _)| b);
        if let Some(first) = row
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .find(|t| !t.is_empty())
        {
            out.push(first.parse::<f64>().unwrap());
        }
        if body_end.is_some() {
            break;
        }
    }
    out
}

fn close(x: f64, y: f64, tol: f64, what: &str) {
    assert!((x - y).abs() <= tol, "{what}: got {x}, expected {y}");
}

fn ellipse_points() -> Option<Vec<[f64; 2]>> {
    let path = shared_file("lab/EllipseXYData.m")?;
    let text = std::fs::read_to_string(path).unwrap();
    let x = matlab_column(&text, "Xmeas");
    let y = matlab_column(&text, "Ymeas");
    assert_eq!((x.len(), y.len()), (150, 150));
    Some(x.into_iter().zip(y).map(|(x, y)| [x, y]).collect())
}

/// Issue #3 and `lab/course_reference_outputs.txt` section 1 (Octave run of the course files).
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn lab_method_reproduces_the_course_reference() {
    let Some(pts) = ellipse_points() else { return };
    let f = fit_ellipse(&pts, 1.0, EllipseMethod::Lab).unwrap();
    let k = f.k.clone().unwrap();
    for (got, want) in k.iter().zip([0.792342, 0.265799, -0.180097, 1.034866]) {
        close(*got, want, 5e-7, "k");
    }
    close(f.x0, 0.396171, 5e-7, "x0");
    close(f.y0, -0.338785, 5e-7, "y0");
    close(f.a, 1.105588, 5e-7, "a");
    close(f.b, 2.144455, 5e-7, "b");
    close(f.norm_after.mean, 0.998372, 5e-7, "radius mean");
    close(f.norm_after.std, 0.057227, 5e-7, "radius std");
    close(f.norm_before.mean, 1.704979, 5e-7, "raw radius mean");
    close(f.norm_before.std, 0.473825, 5e-7, "raw radius std");
}

/// `CalibrateEllipseData2D` with kstep = 1, 10, 20 in `course_reference_outputs.txt`:
/// Atilde, Btilde printed to 10 decimals, norm mean and std to 6.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn course_method_reproduces_the_course_reference() {
    let Some(pts) = ellipse_points() else { return };
    let cases = [
        (
            1,
            [[0.6880148480, 0.0129532345], [0.0466522855, 0.5224346025]],
            [-0.1137500368, 0.0415994036],
            (0.960010, 0.174873),
        ),
        (
            10,
            [[0.8898001140, -0.0082602625], [0.0175835135, 0.4720997117]],
            [-0.3549014080, 0.1509754896],
            (0.996833, 0.056366),
        ),
        (
            20,
            [[0.8908260607, -0.0089000786], [0.0162799678, 0.4716255055]],
            [-0.3568462967, 0.1524182281],
            (0.996837, 0.056344),
        ),
    ];
    for (iterations, a, b, (mean, std)) in cases {
        let f = fit_ellipse(&pts, 1.0, EllipseMethod::Course { iterations }).unwrap();
        for r in 0..2 {
            for (c, want) in a[r].iter().enumerate() {
                let what = format!("A[{r}][{c}] k={iterations}");
                close(f.matrix[r][c], *want, 1e-9, &what);
            }
            close(
                f.translation[r],
                b[r],
                1e-9,
                &format!("B[{r}] k={iterations}"),
            );
        }
        close(f.norm_after.mean, mean, 5e-7, "norm mean");
        close(f.norm_after.std, std, 5e-7, "norm std");
    }
}

/// The general (rotated) fit on the same data: its residual can only be at most the
/// axis-aligned model's, up to the difference between algebraic and radial criteria.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn general_method_on_lab_data_is_consistent() {
    let Some(pts) = ellipse_points() else { return };
    let lab = fit_ellipse(&pts, 1.0, EllipseMethod::Lab).unwrap();
    let gen = fit_ellipse(&pts, 1.0, EllipseMethod::General).unwrap();
    close(gen.x0, lab.x0, 0.05, "x0");
    close(gen.y0, lab.y0, 0.05, "y0");
    close(gen.a, lab.a, 0.05, "a");
    close(gen.b, lab.b, 0.1, "b");
    assert!(gen.norm_after.std < 0.07, "{}", gen.norm_after.std);
    close(gen.norm_after.mean, 1.0, 0.01, "mean");
}

fn read_m(rel: &str) -> Option<String> {
    Some(std::fs::read_to_string(shared_file(rel)?).unwrap())
}

/// Six-position on JakeRevino's BNO055 accelerometer arrays (raw mg, 500 samples each).
/// Expected values computed independently with numpy:
/// `(mean(xpos) − mean(xneg))/2` etc.
/// x: scale 1004.865, offset −20.289; y: 994.885, 8.379; z: 999.205, −11.287.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn six_position_jakerevino_accel() {
    let Some(text) = read_m("lab/jakerevino_2022_BNO055/AccelerometerXYZData.m") else {
        return;
    };
    let col = |n| matlab_column(&text, n);
    let (xp, xm, yp, ym, zp, zm) = (
        col("xpos"),
        col("xneg"),
        col("ypos"),
        col("yneg"),
        col("zAccelUp"),
        col("zAccelDwn"),
    );
    let f = six_position(
        [&xp, &yp, &zp],
        [&xm, &ym, &zm],
        SixPositionOptions::default(),
    )
    .unwrap();
    let want_s = [1004.865, 994.885, 999.205];
    let want_o = [-20.289, 8.379, -11.287];
    for i in 0..3 {
        close(f.scale[i], want_s[i], 1e-9, "scale");
        close(f.offset[i], want_o[i], 1e-9, "offset");
        assert_eq!(f.samples[i], 1000);
    }
}

/// Six-position on JakeRevino's magnetometer arrays (BNO055 raw): the board was swept, not
/// still, in each "position" (numpy: the arrays' standard deviations are 59 to 427 LSB, their
/// ranges 280 to 1330 LSB, against a half-range of about 900 LSB and a BNO055 noise of about
/// 5 LSB), so the means (numpy: x+ 114.76, x− −1644.34) are no readings of the field and the
/// calibration is refused (exit 3), naming the first moving position.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn six_position_jakerevino_mag_is_refused_as_moving() {
    let Some(text) = read_m("lab/jakerevino_2022_BNO055/MagnetometerXYZData.m") else {
        return;
    };
    let col = |n| matlab_column(&text, n);
    let (xp, xm, yp, ym, zp, zm) = (
        col("magXPos"),
        col("magXNeg"),
        col("magYPos"),
        col("magYNeg"),
        col("magZPos"),
        col("magZNeg"),
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    close(mean(&xp), 114.7600806451613, 1e-9, "x+ mean");
    close(mean(&xm), -1644.3387096774193, 1e-9, "x− mean");
    let e = six_position(
        [&xp, &yp, &zp],
        [&xm, &ym, &zm],
        SixPositionOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.exit_code(), 3);
    assert!(e.to_string().contains("position x− is not still"), "{e}");
}

/// Kuipman's single-column files hold both positions of one axis (positive run, then
/// negative). numpy on the sign-split values:
/// x: scale 997.9374482409272, offset −20.472215624619025 (1999 + 1428 samples);
/// y: 994.1604487467823, −57.46910307394592; z: 995.5740070665585, −15.024732429239862.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn six_position_kuipman_split_files() {
    let mut plus = Vec::new();
    let mut minus = Vec::new();
    for ax in ["x", "y", "z"] {
        let Some(path) = shared_file(&format!("lab/kuipman_2022_BNO055/accel{ax}.txt")) else {
            return;
        };
        let v: Vec<f64> = std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.trim().parse().unwrap())
            .collect();
        let (p, m) = split_by_sign(&v);
        plus.push(p);
        minus.push(m);
    }
    let f = six_position(
        [&plus[0], &plus[1], &plus[2]],
        [&minus[0], &minus[1], &minus[2]],
        SixPositionOptions::default(),
    )
    .unwrap();
    let want_s = [997.9374482409272, 994.1604487467823, 995.5740070665585];
    let want_o = [-20.472215624619025, -57.46910307394592, -15.024732429239862];
    for i in 0..3 {
        close(f.scale[i], want_s[i], 1e-9, "scale");
        close(f.offset[i], want_o[i], 1e-9, "offset");
        assert_eq!(f.samples[i], 3427);
    }
}
