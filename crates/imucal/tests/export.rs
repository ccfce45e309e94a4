//! Exports against the targets' own formulas, round trips through every format, the C header
//! compiled with the system compiler, and Magneto's published results re-imported.
//!
//! The target formulas below are written from each target's documentation and source (see
//! docs/export.md), not from imucal's export code:
//! * ArduPilot compass: `field = D · (m + OFS)`, `m` in milligauss, `D` symmetric from DIA/ODI;
//!   accelerometer `(a − INS_ACCOFFS) ∘ INS_ACCSCAL`, m/s²; gyro `g − INS_GYROFFS`, rad/s.
//! * PX4 magnetometer: `S · (m − OFF)`, gauss; accelerometer `(a − OFF) ∘ SCALE`, m/s².
//! * MATLAB magcal: `C = (D − b) · A` with samples as rows.
//! * Magneto: `Hcalc = Ainv · (H − B)`.
//! * Fusion: `misalignment · ((raw − offset) ∘ sensitivity)`; `softIron · (raw − hardIron)`.
// Matrix entries are compared by (row, column) index, which reads clearest as index loops.
#![allow(clippy::needless_range_loop)]

use std::collections::HashMap;
use std::path::Path;

use imucal::calfile::CalibrationFile;
use imucal::compare::compare;
use imucal::core::mat3::{self, Vec3};
use imucal::core::{Calibration, SensorKind};
use imucal::export::import::{import, ImportOptions};
use imucal::export::{export, units, ExportOptions, Format};
use imucal::fit::ellipsoid::{fit, Field, FitOptions, Method, Model};
use imucal::sim::tumble::{self, Config};

const G: f64 = 9.806_65;

struct Case {
    name: &'static str,
    cal: CalibrationFile,
    raw: Vec<Vec3>,
}

/// The simulated tumble: its truth calibrations (general, non-symmetric matrices), a full
/// and a diagonal fit of each sensor, and a gyro calibration with bias only and with scale.
fn cases() -> Vec<Case> {
    let t = tumble::generate(&Config::new(400, 11)).unwrap();
    let mut out = Vec::new();
    let acc_truth = t.truth.sensor(SensorKind::Accel).unwrap().clone();
    let mag_truth = t.truth.sensor(SensorKind::Mag).unwrap().clone();
    for (kind, truth, raw) in [
        (SensorKind::Accel, acc_truth, &t.accel_raw),
        (SensorKind::Mag, mag_truth, &t.mag_raw),
    ] {
        let s = truth.input_scale;
        let scaled: Vec<Vec3> = raw.iter().map(|r| r.map(|x| x * s)).collect();
        for (model, name) in [(Model::Full, "full"), (Model::Diag, "diag")] {
            let f = fit(
                &scaled,
                &FitOptions {
                    model,
                    method: Method::Ml,
                    field: Field::Value(truth.field),
                    ..FitOptions::default()
                },
            )
            .unwrap();
            let file = f.calibration_file(kind, s, &truth.output_unit).unwrap();
            out.push(Case {
                name: if kind == SensorKind::Accel {
                    if name == "full" {
                        "accel fit full"
                    } else {
                        "accel fit diag"
                    }
                } else if name == "full" {
                    "mag fit full"
                } else {
                    "mag fit diag"
                },
                cal: file,
                raw: raw.clone(),
            });
        }
        out.push(Case {
            name: if kind == SensorKind::Accel {
                "accel truth"
            } else {
                "mag truth"
            },
            cal: truth,
            raw: raw.clone(),
        });
    }
    // Gyro counts at 131 LSB/(deg/s): the accelerometer's counts reused as rates.
    let gyro_raw: Vec<Vec3> = t.accel_raw.iter().map(|r| r.map(|x| x / 20.0)).collect();
    let s = 1.0 / 131.0;
    let bias = Calibration::new(mat3::IDENTITY, [0.8, -1.3, 0.25], s).unwrap();
    let scaled = Calibration::new(
        [
            [1.01, 0.004, -0.002],
            [0.003, 0.985, 0.001],
            [-0.002, 0.002, 1.02],
        ],
        [0.8, -1.3, 0.25],
        s,
    )
    .unwrap();
    for (name, c) in [("gyro bias", bias), ("gyro scale", scaled)] {
        out.push(Case {
            name,
            cal: CalibrationFile::new(SensorKind::Gyro, "bias", "test", &c, "LSB", "deg/s", 1.0),
            raw: gyro_raw.clone(),
        });
    }
    out
}

fn apply(cal: &CalibrationFile, raw: Vec3) -> Vec3 {
    cal.calibration().unwrap().apply(raw)
}

/// `|a − b| ≤ tol · |b|` for every sample.
fn close(a: Vec3, b: Vec3, tol: f64, what: &str) {
    let d = mat3::norm(mat3::sub(a, b));
    assert!(
        d <= tol * mat3::norm(b),
        "{what}: {a:?} vs {b:?} (relative {:.3e})",
        d / mat3::norm(b)
    );
}

/// Whether `format` holds `cal` whole (the others drop a named part, tested separately).
fn holds_whole(format: Format, case: &Case) -> bool {
    let kind = case.cal.sensor_kind().unwrap();
    let diag = mat3::max_abs_diff(
        &case.cal.matrix,
        &std::array::from_fn(|i| {
            std::array::from_fn(|j| if i == j { case.cal.matrix[i][i] } else { 0.0 })
        }),
    ) == 0.0;
    let symmetric =
        mat3::max_abs_diff(&case.cal.matrix, &mat3::transpose(&case.cal.matrix)) < 1e-12;
    let identity = mat3::max_abs_diff(&case.cal.matrix, &mat3::IDENTITY) == 0.0;
    match (format, kind) {
        (Format::Ardupilot | Format::Px4, SensorKind::Accel) => diag,
        (Format::Ardupilot | Format::Px4, SensorKind::Gyro) => identity,
        (Format::Ardupilot | Format::Px4, SensorKind::Mag) => symmetric,
        _ => true,
    }
}

#[test]
fn every_format_round_trips_to_imucal_apply() {
    // Every format but Kalibr's, which holds noise densities.
    let formats: Vec<Format> = Format::ALL
        .into_iter()
        .filter(|&f| f != Format::Kalibr)
        .collect();
    let mut checked = 0;
    for case in cases() {
        let kind = case.cal.sensor_kind().unwrap();
        for &format in &formats {
            if !holds_whole(format, &case) {
                continue;
            }
            let e = export(&case.cal, format, &ExportOptions::default()).unwrap();
            assert!(
                e.warnings.is_empty(),
                "{} {format:?}: {:?}",
                case.name,
                e.warnings
            );
            let foreign = import(
                format,
                &e.text,
                &ImportOptions {
                    sensor: Some(kind),
                    ..ImportOptions::default()
                },
            )
            .unwrap();
            assert_eq!(foreign.sensor, kind);
            let back = foreign.resolve_against(&case.cal, None, None).unwrap();
            // The target's output unit (mGauss, gauss, m/s², rad/s, or the file's own).
            let k = units::factor(&case.cal.output_unit, &back.output_unit).unwrap();
            for r in &case.raw {
                let want = apply(&case.cal, *r).map(|x| x * k);
                close(
                    apply(&back, *r),
                    want,
                    1e-6,
                    &format!("{} via {format:?}", case.name),
                );
            }
            // The field comes back in the target's unit, and compare sees no difference.
            assert!((back.field - case.cal.field * k).abs() <= 1e-9 * back.field);
            let c = compare(&case.cal, &back).unwrap();
            assert!(
                c.max_angle_error_deg < 1e-6 && c.max_norm_error < 1e-7,
                "{} via {format:?}: {c:?}",
                case.name
            );
            checked += 1;
        }
    }
    // 8 sensor cases x 8 formats, less the ones a target cannot hold whole: ArduPilot and PX4
    // lose the accelerometer's full fit and truth (cross-axis terms), the magnetometer truth
    // (a rotation) and the scaled gyro: 4 cases x 2 targets.
    assert_eq!(checked, 8 * 8 - 8);
}

/// `NAME → value` of an autopilot parameter file, parsed here: Mission Planner's
/// `NAME,VALUE` or QGroundControl's `1<TAB>1<TAB>NAME<TAB>VALUE<TAB>9`.
fn params(text: &str) -> HashMap<String, f64> {
    let mut p = HashMap::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split([',', '\t']).collect();
        let (name, value) = match f.len() {
            2 => (f[0], f[1]),
            5 => (f[2], f[3]),
            _ => panic!("unexpected parameter line {line:?}"),
        };
        p.insert(name.to_string(), value.parse::<f64>().unwrap());
    }
    p
}

/// The parameters `format` exports for `cal` with the default options.
fn exported(cal: &CalibrationFile, format: Format) -> HashMap<String, f64> {
    params(&export(cal, format, &ExportOptions::default()).unwrap().text)
}

/// An autopilot's accelerometer formula on the "accel fit diag" case, a in m/s²:
/// `(a − offset) ∘ scale`, with the parameter names `offset(axis)` and `scale(axis)` (axis
/// `X`, `Y`, `Z`), gives imucal's vector.
fn accel_formula_gives_imucal_vectors(
    format: Format,
    offset: impl Fn(&str) -> String,
    scale: impl Fn(&str) -> String,
) {
    let c = case("accel fit diag");
    let p = exported(&c.cal, format);
    for r in &c.raw {
        let a = r.map(|x| x * c.cal.input_scale * G);
        let v = [0, 1, 2].map(|i| {
            let ax = ["X", "Y", "Z"][i];
            (a[i] - p[&offset(ax)]) * p[&scale(ax)]
        });
        close(
            v,
            apply(&c.cal, *r).map(|x| x * G),
            1e-9,
            &format!("{format:?} accel"),
        );
    }
}

fn case(name: &str) -> Case {
    cases().into_iter().find(|c| c.name == name).unwrap()
}

#[test]
fn ardupilot_formula_gives_imucal_vectors() {
    // Compass: the driver's field in milligauss (1 uT = 10 mGauss) is raw·s·10;
    // ArduPilot adds OFS, then multiplies by D = [DIA_X ODI_X ODI_Y; ODI_X DIA_Y ODI_Z; ...].
    let c = case("mag fit full");
    let p = exported(&c.cal, Format::Ardupilot);
    let ofs = [p["COMPASS_OFS_X"], p["COMPASS_OFS_Y"], p["COMPASS_OFS_Z"]];
    let d = [
        [p["COMPASS_DIA_X"], p["COMPASS_ODI_X"], p["COMPASS_ODI_Y"]],
        [p["COMPASS_ODI_X"], p["COMPASS_DIA_Y"], p["COMPASS_ODI_Z"]],
        [p["COMPASS_ODI_Y"], p["COMPASS_ODI_Z"], p["COMPASS_DIA_Z"]],
    ];
    assert_eq!(p["COMPASS_SCALE"], 1.0);
    for r in &c.raw {
        let m = r.map(|x| x * c.cal.input_scale * 10.0);
        let field = mat3::mul_vec(&d, mat3::add(m, ofs));
        close(
            field,
            apply(&c.cal, *r).map(|x| x * 10.0),
            1e-9,
            "ArduPilot compass",
        );
    }
    // Accelerometer: a in m/s², (a − INS_ACCOFFS) ∘ INS_ACCSCAL.
    accel_formula_gives_imucal_vectors(
        Format::Ardupilot,
        |ax| format!("INS_ACCOFFS_{ax}"),
        |ax| format!("INS_ACCSCAL_{ax}"),
    );
    // Gyro: g in rad/s, g − INS_GYROFFS; the second IMU's names for --instance 1.
    let c = case("gyro bias");
    let opts = ExportOptions {
        instance: 1,
        ..ExportOptions::default()
    };
    let p = params(&export(&c.cal, Format::Ardupilot, &opts).unwrap().text);
    let rad = std::f64::consts::PI / 180.0;
    for r in &c.raw {
        let g = r.map(|x| x * c.cal.input_scale * rad);
        let v = [0, 1, 2].map(|i| g[i] - p[&format!("INS_GYR2OFFS_{}", ["X", "Y", "Z"][i])]);
        close(
            v,
            apply(&c.cal, *r).map(|x| x * rad),
            1e-9,
            "ArduPilot gyro",
        );
    }
}

#[test]
fn px4_formula_gives_imucal_vectors() {
    // Magnetometer: m in gauss (1 gauss = 100 uT), S (m − OFF), S from SCALE and ODIAG.
    let c = case("mag fit full");
    let p = exported(&c.cal, Format::Px4);
    let off = [p["CAL_MAG0_XOFF"], p["CAL_MAG0_YOFF"], p["CAL_MAG0_ZOFF"]];
    let s = [
        [
            p["CAL_MAG0_XSCALE"],
            p["CAL_MAG0_XODIAG"],
            p["CAL_MAG0_YODIAG"],
        ],
        [
            p["CAL_MAG0_XODIAG"],
            p["CAL_MAG0_YSCALE"],
            p["CAL_MAG0_ZODIAG"],
        ],
        [
            p["CAL_MAG0_YODIAG"],
            p["CAL_MAG0_ZODIAG"],
            p["CAL_MAG0_ZSCALE"],
        ],
    ];
    for r in &c.raw {
        let m = r.map(|x| x * c.cal.input_scale / 100.0);
        let field = mat3::mul_vec(&s, mat3::sub(m, off));
        close(field, apply(&c.cal, *r).map(|x| x / 100.0), 1e-9, "PX4 mag");
    }
    // Accelerometer: (a − OFF) ∘ SCALE in m/s².
    accel_formula_gives_imucal_vectors(
        Format::Px4,
        |ax| format!("CAL_ACC0_{ax}OFF"),
        |ax| format!("CAL_ACC0_{ax}SCALE"),
    );
}

/// The numbers inside `[...]` after `name =` in a MATLAB line.
fn matlab_array(text: &str, name: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{name} =")))
        .unwrap();
    let inner = &line[line.find('[').unwrap() + 1..line.find(']').unwrap()];
    inner
        .split([' ', ';'])
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect()
}

#[test]
fn matlab_magcal_formula_gives_imucal_vectors() {
    // C = (D − b) · A: the row vector d − b times A (rows of A written row by row).
    for name in ["mag truth", "accel fit full"] {
        let c = case(name);
        let text = export(&c.cal, Format::Matlab, &ExportOptions::default())
            .unwrap()
            .text;
        let a = matlab_array(&text, "A");
        let b = matlab_array(&text, "b");
        assert_eq!((a.len(), b.len()), (9, 3));
        for r in &c.raw {
            let row = [r[0] - b[0], r[1] - b[1], r[2] - b[2]];
            let cal: Vec3 = [0, 1, 2].map(|j| (0..3).map(|i| row[i] * a[3 * i + j]).sum());
            close(cal, apply(&c.cal, *r), 1e-12, name);
        }
    }
}

#[test]
fn magneto_formula_gives_imucal_vectors() {
    // Hcalc = Ainv · (H − B): the line after "Combined bias vector B:" and the three after
    // "Correction matrix Ainv".
    let c = case("mag truth");
    let text = export(&c.cal, Format::Magneto, &ExportOptions::default())
        .unwrap()
        .text;
    let lines: Vec<&str> = text.lines().collect();
    let nums = |l: &str| -> Vec<f64> { l.split_whitespace().map(|t| t.parse().unwrap()).collect() };
    let bi = lines
        .iter()
        .position(|l| l.starts_with("Combined bias vector B"))
        .unwrap();
    let b = nums(lines[bi + 1]);
    let ai = lines
        .iter()
        .position(|l| l.starts_with("Correction matrix Ainv"))
        .unwrap();
    let a: Vec<Vec<f64>> = (1..=3).map(|k| nums(lines[ai + k])).collect();
    let hm: f64 = lines[ai]
        .split("Hm=")
        .nth(1)
        .unwrap()
        .trim_end_matches(':')
        .trim()
        .parse()
        .unwrap();
    assert_eq!(hm, c.cal.field);
    for r in &c.raw {
        let d = [r[0] - b[0], r[1] - b[1], r[2] - b[2]];
        let h: Vec3 = [0, 1, 2].map(|i| (0..3).map(|j| a[i][j] * d[j]).sum());
        close(h, apply(&c.cal, *r), 1e-12, "Magneto");
    }
}

/// The numbers of `const FusionX name = {...};`.
fn c_init(text: &str, name: &str) -> Vec<f64> {
    let at = text.find(&format!(" {name} = {{")).unwrap();
    let rest = &text[at..];
    let inner = &rest[rest.find('{').unwrap() + 1..rest.find('}').unwrap()];
    inner
        .split([',', ' ', '\n'])
        .filter(|t| !t.is_empty())
        .map(|t| t.trim_end_matches('f').parse().unwrap())
        .collect()
}

#[test]
fn fusion_formula_gives_imucal_vectors() {
    // Inertial: misalignment · ((raw − offset) ∘ sensitivity), in g for the accelerometer
    // and deg/s for the gyroscope.
    for (name, stem) in [
        ("accel truth", "accelerometer"),
        ("gyro scale", "gyroscope"),
    ] {
        let c = case(name);
        let text = export(&c.cal, Format::Fusion, &ExportOptions::default())
            .unwrap()
            .text;
        let mis = c_init(&text, &format!("{stem}Misalignment"));
        let sens = c_init(&text, &format!("{stem}Sensitivity"));
        let off = c_init(&text, &format!("{stem}Offset"));
        for r in &c.raw {
            let h = [0, 1, 2].map(|i| (r[i] - off[i]) * sens[i]);
            let v: Vec3 = [0, 1, 2].map(|i| (0..3).map(|j| mis[3 * i + j] * h[j]).sum());
            close(v, apply(&c.cal, *r), 1e-12, name);
        }
    }
    // Magnetic: softIronMatrix · (raw − hardIronOffset).
    let c = case("mag truth");
    let text = export(&c.cal, Format::Fusion, &ExportOptions::default())
        .unwrap()
        .text;
    let soft = c_init(&text, "softIronMatrix");
    let hard = c_init(&text, "hardIronOffset");
    for r in &c.raw {
        let d = [0, 1, 2].map(|i| r[i] - hard[i]);
        let v: Vec3 = [0, 1, 2].map(|i| (0..3).map(|j| soft[3 * i + j] * d[j]).sum());
        close(v, apply(&c.cal, *r), 1e-12, "Fusion magnetic");
    }
}

#[test]
fn diagonal_and_symmetric_targets_say_what_they_drop() {
    // A full accelerometer fit in ArduPilot or PX4 keeps its diagonal: the target's vectors
    // are those of the same calibration with the off-diagonal terms set to zero, and the
    // warning gives the worst direction error that costs, which compare() confirms.
    let c = case("accel fit full");
    for format in [Format::Ardupilot, Format::Px4] {
        let e = export(&c.cal, format, &ExportOptions::default()).unwrap();
        assert_eq!(e.warnings.len(), 2, "{:?}", e.warnings);
        assert!(e.warnings[0].contains("off-diagonal"), "{}", e.warnings[0]);
        let mut diag = c.cal.clone();
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    diag.matrix[i][j] = 0.0;
                }
            }
        }
        let back = import(format, &e.text, &ImportOptions::default())
            .unwrap()
            .resolve_against(&c.cal, None, None)
            .unwrap();
        for r in &c.raw {
            close(
                apply(&back, *r),
                apply(&diag, *r).map(|x| x * G),
                1e-9,
                "diagonal part",
            );
        }
        let cost = compare(&c.cal, &diag).unwrap();
        let said = format!("worst direction error {:.4} deg", cost.max_angle_error_deg);
        assert!(e.warnings[1].contains(&said), "{} / {said}", e.warnings[1]);
        assert!(
            cost.max_angle_error_deg > 0.01,
            "the fit has cross-axis terms to lose"
        );
    }
    // A non-symmetric magnetometer truth: the symmetric factor keeps every field strength.
    let c = case("mag truth");
    let e = export(&c.cal, Format::Ardupilot, &ExportOptions::default()).unwrap();
    assert!(e.warnings[0].contains("rotation"), "{:?}", e.warnings);
    let back = import(Format::Ardupilot, &e.text, &ImportOptions::default())
        .unwrap()
        .resolve_against(&c.cal, None, None)
        .unwrap();
    let x = compare(&c.cal, &back).unwrap();
    assert!(x.max_norm_error < 1e-9 && x.rotation_deg > 0.01, "{x:?}");
    // A magnetometer normalised to field 1 µT is not a field ArduPilot or PX4 accept.
    let mut unit_field = case("mag fit full").cal;
    unit_field.matrix = unit_field.matrix.map(|r| r.map(|m| m / unit_field.field));
    unit_field.field = 1.0;
    for format in [Format::Ardupilot, Format::Px4] {
        let e = export(&unit_field, format, &ExportOptions::default()).unwrap();
        assert_eq!(e.warnings.len(), 1, "{:?}", e.warnings);
        assert!(e.warnings[0].contains("real strength"), "{:?}", e.warnings);
    }
    // Gyro scale in ArduPilot: offsets only.
    let c = case("gyro scale");
    let e = export(&c.cal, Format::Ardupilot, &ExportOptions::default()).unwrap();
    assert!(
        e.warnings[0].contains("gyro offsets only"),
        "{:?}",
        e.warnings
    );
}

#[test]
fn c_header_compiles_and_prints_the_rust_vector() {
    let dir = std::env::temp_dir().join(format!("imucal-export-cc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, flavour, raw_type) in [
        ("mag truth", Format::C, "float"),
        ("accel fit full", Format::Arduino, "int16_t"),
    ] {
        let c = case(name);
        let kind = c.cal.sensor_kind().unwrap();
        let header = export(&c.cal, flavour, &ExportOptions::default())
            .unwrap()
            .text;
        let hname = format!("imucal_{}.h", kind.name());
        std::fs::write(dir.join(&hname), &header).unwrap();
        let raws: Vec<Vec3> = c.raw.iter().take(5).copied().collect();
        let mut main = format!(
            "#include <stdio.h>\n#include <stdint.h>\n#include \"{hname}\"\nint main(void)\n{{\n"
        );
        for r in &raws {
            main += &format!(
                "    {{ const {raw_type} raw[3] = {{{}, {}, {}}}; float v[3]; imucal_{}_apply(raw, v); printf(\"%.9g %.9g %.9g\\n\", v[0], v[1], v[2]); }}\n",
                r[0], r[1], r[2], kind.name()
            );
        }
        main += "    return 0;\n}\n";
        let src = dir.join(format!("main_{}.c", kind.name()));
        std::fs::write(&src, main).unwrap();
        let exe = dir.join(format!("main_{}", kind.name()));
        let out = std::process::Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o"])
            .arg(&exe)
            .arg(&src)
            .output()
            .expect("the system C compiler `cc` runs");
        assert!(
            out.status.success(),
            "cc failed on the {flavour:?} header:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let run = std::process::Command::new(&exe).output().unwrap();
        assert!(run.status.success());
        let text = String::from_utf8(run.stdout).unwrap();
        let c32 = c.cal.calibration().unwrap().to_f32();
        for (line, r) in text.lines().zip(&raws) {
            let v: Vec<f64> = line.split(' ').map(|t| t.parse().unwrap()).collect();
            let rust32 = c32.apply(r.map(|x| x as f32)).map(f64::from);
            // Same float operations in the same order: equal to the printed 9 digits.
            close([v[0], v[1], v[2]], rust32, 1e-8, "C vs Rust f32");
            // And within float rounding of the f64 calibration.
            close([v[0], v[1], v[2]], apply(&c.cal, *r), 1e-5, "C vs Rust f64");
        }
        assert_eq!(text.lines().count(), raws.len());
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Magneto 1.4's published results (`magnetometer/*_magneto.lis`) against imucal's own
/// linear (Li–Griffiths) fit of the same samples, with Magneto's 2-sigma norm prefilter and
/// its Hm: the two agree to Magneto's print rounding (B to 2 decimals, Ainv to 5, Hm to 1).
#[test]
fn magneto_outputs_reimport_and_match_imucal_linear_fit() {
    for (csv, lis, kind) in [
        (
            "magnetometer/icm20948_mag.csv",
            "magnetometer/icm20948_mag_magneto.lis",
            SensorKind::Mag,
        ),
        (
            "magnetometer/icm20948_acc.csv",
            "magnetometer/icm20948_acc_magneto.lis",
            SensorKind::Accel,
        ),
    ] {
        let (Some(csv), Some(lis)) = (
            imucal_testdata::shared_file(csv),
            imucal_testdata::shared_file(lis),
        ) else {
            return;
        };
        let text = std::fs::read_to_string(&lis).unwrap();
        assert_eq!(imucal::export::import::detect(&text), Some(Format::Magneto));
        let opts = ImportOptions {
            sensor: Some(kind),
            ..ImportOptions::default()
        };
        let magneto = import(Format::Magneto, &text, &opts)
            .unwrap()
            .resolve(None, None)
            .unwrap();
        let hm = magneto.field;
        let samples = imucal::io::read_path(
            Path::new(&csv),
            &imucal::io::ReadOptions {
                columns: Some((1..=3).map(imucal::io::ColumnSel::Index).collect()),
                keep_zeros: true,
                ..imucal::io::ReadOptions::default()
            },
        )
        .unwrap()
        .vec3s()
        .unwrap();
        let f = fit(
            &samples,
            &FitOptions {
                model: Model::Full,
                method: Method::Linear,
                field: Field::Value(hm),
                prefilter_norm_sigma: Some(2.0),
                ..FitOptions::default()
            },
        )
        .unwrap();
        let ours = f.calibration_file(kind, 1.0, "field units").unwrap();
        let c = compare(&ours, &magneto).unwrap();
        eprintln!("{}: {c:?}", lis.display());
        // Print rounding bounds the differences: B to 0.005 per axis (|.| ≤ 0.005·√3), each
        // Ainv entry to 5e-6 (Frobenius ≤ 3·5e-6), and Hm to 0.05, which scales the whole
        // matrix by up to 0.05/Hm (Frobenius ≤ √3·1.13·0.05/Hm for |Ainv| ≤ 1.13).
        let offset_tol = 0.005 * 3f64.sqrt();
        let matrix_tol = 3.0 * 5e-6 + 3f64.sqrt() * 1.13 * 0.05 / hm;
        assert!(c.offset_error_lsb < offset_tol, "{c:?}");
        assert!(c.matrix_error < matrix_tol, "{c:?} (tol {matrix_tol:.2e})");
        assert!(c.max_angle_error_deg < matrix_tol.to_degrees(), "{c:?}");
        assert!(c.max_norm_error < matrix_tol, "{c:?}");
    }
}

#[test]
fn calibration_report_carries_the_c_header() {
    let c = case("mag fit full");
    let (report, _) = imucal::lab::calreport::build("mag.json", &c.cal, "tumble", &c.raw).unwrap();
    let html = report.to_html();
    let header = imucal::export::c::header(&c.cal, SensorKind::Mag, imucal::export::c::Flavour::C);
    let matrix_line = header
        .lines()
        .find(|l| l.contains("IMUCAL_MAG_OFFSET[3] ="))
        .unwrap();
    assert!(
        html.contains("imucal_mag_apply") && html.contains(matrix_line),
        "no C header in the report"
    );
}

#[test]
fn autopilot_files_as_users_have_them() {
    // A Mission Planner dump: other parameters around, a second compass, DIA unset (0).
    let ardupilot = "# saved by a ground station\nARMING_CHECK,1\nCOMPASS_OFS_X,10\n\
                     COMPASS_OFS_Y,-20\nCOMPASS_OFS_Z,30\nCOMPASS_OFS2_X,-100.5\n\
                     COMPASS_OFS2_Y,50\nCOMPASS_OFS2_Z,0\nCOMPASS_DIA2_X,0\nCOMPASS_DIA2_Y,0\n\
                     COMPASS_DIA2_Z,0\nCOMPASS_ODI2_X,0.01\nINS_ACCOFFS_X,0.1\n";
    let opts = |sensor, instance| ImportOptions {
        sensor: Some(sensor),
        instance,
        ..ImportOptions::default()
    };
    let f = import(Format::Ardupilot, ardupilot, &opts(SensorKind::Mag, 1)).unwrap();
    // field = D (m + OFS): offset subtracted is −OFS; DIA all zero means unset (1).
    assert_eq!(f.offset, [100.5, -50.0, 0.0]);
    assert_eq!(
        f.matrix,
        [[1.0, 0.01, 0.0], [0.01, 1.0, 0.0], [0.0, 0.0, 1.0]]
    );
    let f = import(Format::Ardupilot, ardupilot, &opts(SensorKind::Accel, 0)).unwrap();
    assert_eq!(f.offset, [0.1, 0.0, 0.0]);
    assert_eq!(f.matrix, mat3::IDENTITY);
    // Two sensors in the file: which one must be said.
    let e = import(Format::Ardupilot, ardupilot, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("--sensor"), "{e}");
    // PX4's `param show` listing.
    let px4 = "nsh> param show CAL_MAG*\nSymbols: x = used, + = saved, * = unsaved\n\
               x + CAL_MAG0_ID [56,122] : 396833\nx   CAL_MAG0_XODIAG [62,128] : 0.0100\n\
               x   CAL_MAG0_XOFF [63,129] : -0.1947\nx   CAL_MAG0_XSCALE [64,130] : 1.0200\n\
               x   CAL_MAG0_YOFF [68,134] : -0.1922\nx   CAL_MAG0_ZOFF [72,138] : -0.1665\n";
    assert_eq!(imucal::export::import::detect(px4), Some(Format::Px4));
    let f = import(Format::Px4, px4, &ImportOptions::default()).unwrap();
    assert_eq!(f.sensor, SensorKind::Mag);
    assert_eq!(f.offset, [-0.1947, -0.1922, -0.1665]);
    assert_eq!(f.matrix[0], [1.02, 0.01, 0.0]);
    assert_eq!(f.matrix[1][0], 0.01);
    // In µT for a reference at 0.15 µT/LSB: input scale 0.0015 gauss per LSB.
    let reference = case("mag fit full").cal;
    let cal = f.resolve_against(&reference, None, None).unwrap();
    assert!((cal.input_scale - 0.15 / 100.0).abs() < 1e-15);
    assert!((cal.field - reference.field / 100.0).abs() < 1e-12);
}
