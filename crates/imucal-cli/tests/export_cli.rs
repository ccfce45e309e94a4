//! `imucal export` and `imucal compare` with other tools' files, as a user runs them: a fit
//! exported to every target and compared back; ArduPilot's diagonal-only accelerometer
//! reported; Magneto's published output held against imucal's fit; Kalibr from an Allan
//! analysis; bad input refused with a clear message.

use crate::common::{imucal, p, Dir};

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn json(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_str(&ok(o)).unwrap()
}

#[test]
fn every_export_compares_back_to_its_source() {
    let d = Dir::new("roundtrip");
    let csv = d.path("t.csv");
    let truth = d.path("truth.json");
    ok(&imucal(&[
        "sim",
        "tumble",
        "-n",
        "800",
        "--seed",
        "4",
        "-o",
        p(&csv),
        "--truth",
        p(&truth),
        "-q",
    ]));
    let mag = d.path("mag.json");
    ok(&imucal(&[
        "fit",
        p(&csv),
        "--sensor",
        "mag",
        "--columns",
        "mx,my,mz",
        "--profile",
        "icm20948",
        "-o",
        p(&mag),
        "-q",
    ]));
    for format in [
        "c",
        "arduino",
        "ardupilot",
        "px4",
        "matlab",
        "magneto",
        "fusion",
        "json",
    ] {
        let out = d.path(&format!("exported.{format}"));
        let o = imucal(&["export", p(&mag), "--format", format, "-o", p(&out)]);
        ok(&o);
        assert!(
            o.stderr.is_empty(),
            "{format}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // Detected from the text, and the same calibration.
        let c = json(&imucal(&["compare", p(&mag), p(&out), "--json"]));
        for key in ["max_angle_error_deg", "max_norm_error", "offset_error_lsb"] {
            let v = c[key].as_f64().unwrap();
            assert!(v < 1e-6, "{format}: {key} = {v}");
        }
    }
    // The truth against the ArduPilot export of the fit is the truth against the fit.
    let direct = json(&imucal(&[
        "compare",
        p(&truth),
        p(&mag),
        "--sensor",
        "mag",
        "--json",
    ]));
    let via = json(&imucal(&[
        "compare",
        p(&truth),
        p(&d.path("exported.ardupilot")),
        "--sensor",
        "mag",
        "--json",
    ]));
    let (a, b) = (
        direct["max_angle_error_deg"].as_f64().unwrap(),
        via["max_angle_error_deg"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-6 * a.max(1e-3), "{a} vs {b}");
    // stdout without -o; the truth file's magnetometer as JSON.
    let text = ok(&imucal(&[
        "export",
        p(&truth),
        "--sensor",
        "mag",
        "--format",
        "matlab",
    ]));
    assert!(
        text.contains("A = [") && text.contains("expmfs = "),
        "{text}"
    );
}

#[test]
fn diagonal_only_target_warns_with_its_cost() {
    let d = Dir::new("diag");
    let csv = d.path("t.csv");
    let truth = d.path("truth.json");
    ok(&imucal(&[
        "sim",
        "tumble",
        "-n",
        "500",
        "--seed",
        "8",
        "-o",
        p(&csv),
        "--truth",
        p(&truth),
        "-q",
    ]));
    let out = d.path("acc.param");
    let o = imucal(&[
        "export",
        p(&truth),
        "--sensor",
        "accel",
        "--format",
        "ardupilot",
        "-o",
        p(&out),
    ]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("per-axis scale only") && err.contains("worst direction error"),
        "{err}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("INS_ACCOFFS_X,") && text.contains("INS_ACCSCAL_Z,"),
        "{text}"
    );
    // A magnetometer calibration is not an accelerometer's: no such PX4 slot is invented.
    let o = imucal(&["compare", p(&truth), p(&out), "--sensor", "mag"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no mag calibration"));
}

#[test]
fn magneto_output_compares_with_imucal_fit() {
    let (Some(csv), Some(lis)) = (
        imucal_testdata::shared_file("magnetometer/icm20948_mag.csv"),
        imucal_testdata::shared_file("magnetometer/icm20948_mag_magneto.lis"),
    ) else {
        return;
    };
    let d = Dir::new("magneto");
    let fit = d.path("fit.json");
    ok(&imucal(&[
        "fit",
        p(&csv),
        "--sensor",
        "mag",
        "--method",
        "linear",
        "--prefilter-norm",
        "2",
        "--field",
        "369.4",
        "-o",
        p(&fit),
        "-q",
    ]));
    let c = json(&imucal(&["compare", p(&fit), p(&lis), "--json"]));
    // Magneto prints B to 2 decimals: the zero points agree to that.
    assert!(c["offset_error_lsb"].as_f64().unwrap() < 0.01, "{c}");
    assert!(c["max_angle_error_deg"].as_f64().unwrap() < 0.02, "{c}");
}

#[test]
fn kalibr_from_an_allan_analysis() {
    let d = Dir::new("kalibr");
    let csv = d.path("g.csv");
    ok(&imucal(&[
        "sim",
        "gyro",
        "--duration",
        "600",
        "--rate",
        "50",
        "--seed",
        "2",
        "-o",
        p(&csv),
        "-q",
    ]));
    let direct = d.path("direct.yaml");
    let analysis = imucal(&[
        "allan",
        p(&csv),
        "--columns",
        "gx,gy,gz",
        "--rate",
        "50",
        "--sensor",
        "gyro",
        "--profile",
        "mpu9250",
        "--kalibr",
        p(&direct),
        "--json",
        "-q",
    ]);
    let allan = d.file("allan.json", &ok(&analysis));
    let out = d.path("imu.yaml");
    ok(&imucal(&[
        "export",
        p(&allan),
        "--format",
        "kalibr",
        "-o",
        p(&out),
    ]));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&direct).unwrap()
    );
}

#[test]
fn bad_input_is_refused_clearly() {
    let d = Dir::new("bad");
    let junk = d.file("junk.param", "COMPASS_OFS_X,12\nCOMPASS_OFS_Y,oops\n");
    let cal = d.file(
        "cal.json",
        r#"{"schema":"imucal-calibration","version":1,"sensor":"mag","input_unit":"LSB","input_scale":1.0,"output_unit":"field units","model":"full","method":"ml","matrix":[[1,0,0],[0,1,0],[0,0,1]],"offset":[0,0,0],"field":300}"#,
    );
    let o = imucal(&["compare", p(&cal), p(&junk)]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("junk.param") && e.contains("line 2"), "{e}");
    // A target in physical units needs the calibration's unit.
    let o = imucal(&["export", p(&cal), "--format", "ardupilot"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--unit"));
    ok(&imucal(&[
        "export",
        p(&cal),
        "--format",
        "ardupilot",
        "--unit",
        "uT",
    ]));
    let o = imucal(&["export", p(&cal), "--format", "yaml"]);
    assert_eq!(o.status.code(), Some(2));
    let o = imucal(&["export", p(&cal), "--format", "kalibr"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("allan"));
}
