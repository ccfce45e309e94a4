//! `imucal lab --init DIR` on folders named as students name them: each naming family of six
//! positions, gyro logs, turns and tumbles maps to its step (sign pairing, angle, rate with
//! its reason, unplaced files listed with why, on stderr and in lab.toml); a whole folder of
//! simulated logs gets a manifest that runs and whose six-position table is the known truth
//! in LSB; the four shared students' folders map as their names say.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{imucal_text, p, Dir};

const AXES: [&str; 3] = ["X", "Y", "Z"];

/// The seed's accelerometer: offsets (LSB) and scale factors (LSB per g).
const ACC_OFFSET: [f64; 3] = [158.21, -48.40, -21.26];
const ACC_SCALE: [f64; 3] = [16434.71, 16439.00, 16492.86];

/// `n` still rows of one axis's six-position log: `axis` along (`sign` +1) or against
/// gravity, the others level; a zero-mean ±2 LSB pattern on every axis.
fn six_rows(axis: usize, sign: f64, offset: [f64; 3], scale: [f64; 3], n: usize) -> String {
    let mut t = String::new();
    for i in 0..n {
        let w = [1.0, -1.0, 2.0, -2.0][i % 4];
        let v: Vec<String> = (0..3)
            .map(|k| {
                let g = if k == axis { sign } else { 0.0 };
                format!("{:.2}", offset[k] + scale[k] * g + w)
            })
            .collect();
        t += &v.join(",");
        t.push('\n');
    }
    t
}

/// A still gyro log: `n` rows of the bias `b` (LSB) plus a zero-mean pattern.
fn still_rows(b: [i64; 3], n: usize) -> String {
    (0..n)
        .map(|i| {
            let w = [1, -1, 2, -2][i % 4];
            format!("{},{},{}\n", b[0] + w, b[1] - w, b[2] + w)
        })
        .collect()
}

/// A turn about axis `k` at 50 Hz: 1 s still, `secs` s at `rate` LSB, 1 s still, on `b`.
fn turn_rows(b: [i64; 3], k: usize, rate: i64, secs: usize) -> String {
    (0..(100 + 50 * secs))
        .map(|i| {
            let mut v = b;
            if (50..50 + 50 * secs).contains(&i) {
                v[k] += rate;
            }
            format!("{},{},{}\n", v[0], v[1], v[2])
        })
        .collect()
}

/// `n` directions spread over the sphere (a Fibonacci lattice), each as `offset + scale u`,
/// two decimals, comma-separated.
fn sphere_rows(offset: [f64; 3], scale: [f64; 3], n: usize) -> Vec<String> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let u = [
                r * (golden * i as f64).cos(),
                r * (golden * i as f64).sin(),
                z,
            ];
            (0..3)
                .map(|k| format!("{:.2}", offset[k] + scale[k] * u[k]))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// Runs `--init` on `dir`; returns (exit code, lab.toml text, stderr).
fn init(dir: &Path) -> (i32, String, String) {
    let (code, _, err) = imucal_text(&["lab", "--init", p(dir), "--force"]);
    let text = std::fs::read_to_string(dir.join("lab.toml")).unwrap_or_default();
    (code, text, err)
}

/// The manifest as TOML.
fn parsed(text: &str) -> toml::Table {
    text.parse()
        .unwrap_or_else(|e| panic!("lab.toml is not TOML: {e}\n{text}"))
}

fn get<'a>(t: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let mut v = t.get(parts.next()?)?;
    for p in parts {
        v = v.get(p)?;
    }
    Some(v)
}

/// A number of the manifest, integer or float.
fn number(t: &toml::Table, path: &str) -> Option<f64> {
    get(t, path).and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
}

fn string(t: &toml::Table, path: &str) -> String {
    get(t, path)
        .and_then(|v| v.as_str())
        .unwrap_or_else(|| panic!("no string {path} in {t:#?}"))
        .to_string()
}

/// The six position keys and the file (or array) each holds.
fn positions(t: &toml::Table, step: &str) -> [String; 6] {
    [
        "x_plus", "x_minus", "y_plus", "y_minus", "z_plus", "z_minus",
    ]
    .map(|k| string(t, &format!("{step}.{k}")))
}

/// Each accelerometer six-position family: the six names in x+, x−, y+, y−, z+, z− order.
fn accel_families() -> Vec<[String; 6]> {
    let each = |f: &dyn Fn(&str, bool) -> String| -> [String; 6] {
        let mut out: [String; 6] = Default::default();
        for (k, a) in AXES.iter().enumerate() {
            out[2 * k] = f(a, true);
            out[2 * k + 1] = f(a, false);
        }
        out
    };
    vec![
        each(&|a, p| format!("part4_a_{a}_o{}.csv", if p { "+" } else { "-" })),
        each(&|a, p| format!("ACC_reading_{}{a}.csv", if p { "pos" } else { "neg" })),
        each(&|a, p| format!("{a}_{}.csv", if p { "accel_up" } else { "Accel_Down" })),
        each(&|a, p| format!("{a}accel_{}.csv", if p { "up" } else { "down" })),
        each(&|a, p| format!("{}{}.csv", a.to_lowercase(), if p { "up" } else { "down" })),
        each(&|a, p| format!("{}{}.csv", if p { "+" } else { "-" }, a.to_lowercase())),
        each(&|a, p| {
            format!(
                "accel_{}{}.csv",
                a.to_lowercase(),
                if p { "pos" } else { "neg" }
            )
        }),
    ]
}

#[test]
fn every_six_position_family_maps_each_file_to_its_axis_and_sign() {
    for (f, names) in accel_families().iter().enumerate() {
        let d = Dir::new(&format!("init-six-{f}"));
        for (k, n) in names.iter().enumerate() {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            write(&d.0, n, &six_rows(k / 2, sign, ACC_OFFSET, ACC_SCALE, 200));
        }
        let (code, text, err) = init(&d.0);
        assert_eq!(code, 0, "{names:?}: {err}");
        let t = parsed(&text);
        assert_eq!(positions(&t, "six_position.accel"), *names, "{text}");
        assert!(get(&t, "six_position.mag").is_none(), "{text}");
        assert!(
            text.contains("# six logs whose names give each axis and sign"),
            "{text}"
        );
    }
    // Magnetometer families: `m` and `MAG`, max/min as plus/minus.
    let mag = [
        [
            "part4_m_X_o+",
            "part4_m_X_o-",
            "part4_m_Y_o+",
            "part4_m_Y_o-",
            "part4_m_Z_o+",
            "part4_m_Z_o-",
        ],
        [
            "MAG_reading_maxX",
            "MAG_reading_minX",
            "MAG_reading_maxY",
            "MAG_reading_minY",
            "MAG_reading_maxZ",
            "MAG_reading_minZ",
        ],
    ];
    for (f, names) in mag.iter().enumerate() {
        let d = Dir::new(&format!("init-six-mag-{f}"));
        for (k, n) in names.iter().enumerate() {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let rows = six_rows(k / 2, sign, [40.0, -25.0, 60.0], [330.0, 320.0, 310.0], 200);
            write(&d.0, &format!("{n}.csv"), &rows);
        }
        let (code, text, err) = init(&d.0);
        assert_eq!(code, 0, "{err}");
        let t = parsed(&text);
        assert_eq!(
            positions(&t, "six_position.mag"),
            names.map(|n| format!("{n}.csv")),
            "{text}"
        );
        assert!(get(&t, "six_position.accel").is_none(), "{text}");
    }
}

#[test]
fn a_matlab_file_of_six_arrays_maps_its_arrays() {
    let d = Dir::new("init-six-matlab");
    let mut m = String::new();
    for (name, axis, sign) in [
        ("yneg", 1, -1.0),
        ("ypos", 1, 1.0),
        ("xneg", 0, -1.0),
        ("xpos", 0, 1.0),
        ("zAccelUp", 2, 1.0),
        ("zAccelDwn", 2, -1.0),
    ] {
        let v: Vec<String> = (0..50)
            .map(|i| format!("{}", (1000.0 * sign) as i64 + [1, -1][i % 2] + axis))
            .collect();
        m += &format!("{name} = [{}];\n", v.join("\n"));
    }
    write(&d.0, "AccelerometerXYZData.m", &m);
    let (code, text, err) = init(&d.0);
    assert_eq!(code, 0, "{err}");
    let t = parsed(&text);
    assert_eq!(
        string(&t, "six_position.accel.file"),
        "AccelerometerXYZData.m"
    );
    assert_eq!(
        positions(&t, "six_position.accel"),
        ["xpos", "xneg", "ypos", "yneg", "zAccelUp", "zAccelDwn"].map(String::from)
    );
    assert!(
        get(&t, "ellipse").is_none(),
        "six arrays are not an ellipse:\n{text}"
    );
}

#[test]
fn gyro_families_give_bias_drift_turn_pairs_angles_and_rates_with_reasons() {
    let bias = ["gyro_10sec", "GYR_reading_10s", "gyro10secs"];
    let long = ["gyro_1hour", "GYRO_1HR", "GYR_reading_10m"];
    for (b, l) in bias.iter().zip(long) {
        let d = Dir::new("init-gyro");
        write(&d.0, &format!("{b}.csv"), &still_rows([131, -262, 0], 500));
        // Fewer rows than 50 Hz would give: the rates disagree, each is written with its reason.
        write(&d.0, &format!("{l}.csv"), &still_rows([131, -262, 0], 9000));
        let (code, text, err) = init(&d.0);
        assert_eq!(code, 0, "{err}");
        let t = parsed(&text);
        assert_eq!(string(&t, "gyro_bias.file"), format!("{b}.csv"), "{text}");
        assert_eq!(string(&t, "gyro_drift.file"), format!("{l}.csv"), "{text}");
        assert_eq!(string(&t, "allan.file"), format!("{l}.csv"), "{text}");
        let secs = if l.ends_with("10m") { 600.0 } else { 3600.0 };
        let rate = number(&t, "defaults.rate").unwrap();
        assert!((rate - 9000.0 / secs).abs() < 1e-3, "{rate}\n{text}");
        assert!(text.contains("9000 rows in "), "{text}");
        let own = number(&t, "gyro_bias.rate").unwrap();
        assert_eq!(own, 50.0, "{text}");
        assert!(text.contains("500 rows in 10 s"), "{text}");
    }
    // `gyro_XYZ_hour` names no duration: the longest still log, no rate from it.
    let d = Dir::new("init-gyro-hour");
    write(&d.0, "gyro_XYZ_hour.txt", &still_rows([10, 20, 30], 2000));
    write(&d.0, "gyro_10sec.txt", &still_rows([10, 20, 30], 500));
    let (_, text, _) = init(&d.0);
    let t = parsed(&text);
    assert_eq!(string(&t, "gyro_drift.file"), "gyro_XYZ_hour.txt", "{text}");
    assert_eq!(string(&t, "gyro_bias.file"), "gyro_10sec.txt", "{text}");
    assert_eq!(number(&t, "defaults.rate"), Some(50.0));

    // Turns: a +180/−180 pair per axis, the angle from the names, bias_from of the session.
    let d = Dir::new("init-turns");
    write(
        &d.0,
        "part5_gyro_10sec.csv",
        &still_rows([131, -262, 0], 500),
    );
    write(
        &d.0,
        "part5_gyro_1hour.csv",
        &still_rows([131, -262, 0], 9000),
    );
    write(
        &d.0,
        "part6_gyro_still.csv",
        &still_rows([131, -262, 0], 400),
    );
    for (k, a) in AXES.iter().enumerate() {
        write(
            &d.0,
            &format!("part6_gyro_{a}_180.csv"),
            &turn_rows([131, -262, 0], k, 11790, 2),
        );
        write(
            &d.0,
            &format!("part6_gyro_{a}_-180.csv"),
            &turn_rows([131, -262, 0], k, -11790, 2),
        );
    }
    // A turn of another angle about x: not placed, with why.
    write(
        &d.0,
        "part6_gyro_X_90.csv",
        &turn_rows([131, -262, 0], 0, 11790, 1),
    );
    let (code, text, err) = init(&d.0);
    assert_eq!(code, 0, "{err}");
    let t = parsed(&text);
    assert_eq!(
        get(&t, "gyro_turns.angle").and_then(|v| v.as_integer()),
        Some(180),
        "{text}"
    );
    for a in AXES {
        let pair = get(&t, &format!("gyro_turns.{}", a.to_lowercase()))
            .and_then(|v| v.as_array())
            .unwrap_or_else(|| panic!("no pair for {a}:\n{text}"));
        let pair: Vec<&str> = pair.iter().filter_map(|v| v.as_str()).collect();
        assert_eq!(
            pair,
            [
                format!("part6_gyro_{a}_180.csv"),
                format!("part6_gyro_{a}_-180.csv")
            ],
            "{text}"
        );
    }
    assert_eq!(
        string(&t, "gyro_turns.bias_from"),
        "part6_gyro_still.csv",
        "{text}"
    );
    assert_eq!(
        string(&t, "gyro_bias.file"),
        "part5_gyro_10sec.csv",
        "{text}"
    );
    assert_eq!(string(&t, "gyro_drift.file"), "part5_gyro_1hour.csv");
    assert!(
        err.contains(
            "note: --init: not placed: part6_gyro_X_90.csv: another turn about x of 90 degrees"
        ),
        "{err}"
    );
    assert!(
        text.contains("#   part6_gyro_X_90.csv: another turn about x"),
        "{text}"
    );
}

#[test]
fn tumble_families_and_a_side_by_side_file_with_a_spacer() {
    let acc = sphere_rows([100.0, -50.0, 20.0], [16400.0, 16300.0, 16500.0], 1500);
    let mag = sphere_rows([40.0, -25.0, 60.0], [330.0, 320.0, 310.0], 1500);
    for (a, m) in [
        ("tumble_ACC.csv", "tumble_MAG.csv"),
        ("tumblea.txt", "tumblem.txt"),
    ] {
        let d = Dir::new("init-tumble");
        write(&d.0, a, &(acc.join("\n") + "\n"));
        write(&d.0, m, &(mag.join("\n") + "\n"));
        let (code, text, err) = init(&d.0);
        assert_eq!(code, 0, "{err}");
        let t = parsed(&text);
        assert_eq!(string(&t, "tumble.accel.file"), a, "{text}");
        assert_eq!(string(&t, "tumble.mag.file"), m, "{text}");
    }
    // Accel and mag side by side, a blank spacer field between: each its own columns.
    let d = Dir::new("init-tumble-both");
    let rows: Vec<String> = acc
        .iter()
        .zip(&mag)
        .map(|(a, m)| format!("{a},,{m}"))
        .collect();
    write(
        &d.0,
        "tumble.csv",
        &format!("ax,ay,az,,mx,my,mz\n{}\n", rows.join("\n")),
    );
    let (code, text, err) = init(&d.0);
    assert_eq!(code, 0, "{err}");
    let t = parsed(&text);
    assert_eq!(string(&t, "tumble.accel.file"), "tumble.csv");
    assert_eq!(string(&t, "tumble.accel.columns"), "1,2,3", "{text}");
    assert_eq!(string(&t, "tumble.mag.columns"), "5,6,7", "{text}");
    // Without a header the values tell the triples apart.
    let d = Dir::new("init-tumble-values");
    write(&d.0, "tumble.csv", &format!("{}\n", rows.join("\n")));
    let (_, text, _) = init(&d.0);
    let t = parsed(&text);
    assert_eq!(string(&t, "tumble.accel.columns"), "1,2,3", "{text}");
    assert_eq!(string(&t, "tumble.mag.columns"), "5,6,7", "{text}");
}

#[test]
fn files_it_cannot_place_are_listed_with_why_and_a_folder_of_none_is_refused() {
    let d = Dir::new("init-unplaced");
    write(&d.0, "gyro_10sec.csv", &still_rows([1, 2, 3], 500));
    write(
        &d.0,
        "notes.txt",
        "remember to bring the turntable\nand the charger\n",
    );
    write(
        &d.0,
        "accelx.csv",
        &(0..300)
            .map(|i| format!("{}\n", 1000 + i % 3))
            .collect::<String>(),
    );
    write(&d.0, "gyro_fast.csv", &turn_rows([0, 0, 0], 1, 5000, 3));
    write(
        &d.0,
        "ACC_reading_posX.csv",
        &six_rows(0, 1.0, ACC_OFFSET, ACC_SCALE, 100),
    );
    let (code, text, err) = init(&d.0);
    assert_eq!(code, 0, "{err}");
    for (file, why) in [
        ("notes.txt", "not readable as a log"),
        ("accelx.csv", "one column of axis x of an accelerometer"),
        ("gyro_fast.csv", "moving, with no axis in its name"),
        (
            "ACC_reading_posX.csv",
            "whose set is incomplete (no x_minus, y_plus, y_minus, z_plus, z_minus)",
        ),
    ] {
        assert!(
            err.contains(&format!("note: --init: not placed: {file}: ")) && err.contains(why),
            "{file}: {why}:\n{err}"
        );
        assert!(text.contains(&format!("#   {file}: ")), "{file}:\n{text}");
    }
    // Nothing placeable at all: refused (exit 2), each file named with why.
    let d = Dir::new("init-none");
    write(&d.0, "notes.txt", "remember the turntable\n");
    write(&d.0, "accelx.csv", "1\n2\n3\n");
    let (code, _, err) = imucal_text(&["lab", "--init", p(&d.0)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no file looks like a lab log")
            && err.contains("notes.txt: not readable as a log")
            && err.contains("accelx.csv: one column"),
        "{err}"
    );
    assert!(!d.0.join("lab.toml").exists());
}

/// The seed author's folder, simulated: six-position accel and mag logs with a terminal
/// banner, a 10 s and a 2 min still log, ±180° turn pairs, tumbles. The guessed manifest runs,
/// and its six-position table is the truth the logs were made from, in LSB.
#[test]
fn a_whole_simulated_folder_gets_a_manifest_that_runs_and_gives_the_known_table() {
    let d = Dir::new("init-seed");
    let data = d.0.join("Lab3");
    std::fs::create_dir_all(&data).unwrap();
    let banner = "=~=~=~=~=~=~=~=~=~=~=~= PuTTY log 2024.01.01 12:00:00 =~=~=~=~=~=~=~=~=~=~=~=\n";
    let mag_offset = [40.0, -25.0, 60.0];
    let mag_scale = [330.0, 320.0, 310.0];
    for k in 0..6 {
        let (axis, sign) = (k / 2, if k % 2 == 0 { 1.0 } else { -1.0 });
        let o = if sign > 0.0 { "o+" } else { "o-" };
        let a = six_rows(axis, sign, ACC_OFFSET, ACC_SCALE, 300);
        write(
            &data,
            &format!("part4_a_{}_{o}.csv", AXES[axis]),
            &format!("{banner}{a}"),
        );
        let m = six_rows(axis, sign, mag_offset, mag_scale, 300);
        write(
            &data,
            &format!("part4_m_{}_{o}.csv", AXES[axis]),
            &format!("{banner}{m}"),
        );
    }
    let b = [131, -262, 0];
    write(&data, "gyro_10sec.csv", &still_rows(b, 500));
    write(&data, "gyro_2min.csv", &still_rows(b, 6000));
    for (k, a) in AXES.iter().enumerate() {
        write(
            &data,
            &format!("gyro_{a}_180.csv"),
            &turn_rows(b, k, 11790, 2),
        );
        write(
            &data,
            &format!("gyro_{a}_-180.csv"),
            &turn_rows(b, k, -11790, 2),
        );
    }
    let acc = sphere_rows([100.0, -50.0, 20.0], [16400.0, 16300.0, 16500.0], 2000);
    write(&data, "tumble_ACC.csv", &(acc.join("\n") + "\n"));
    let mag = sphere_rows(mag_offset, mag_scale, 2000);
    write(&data, "tumble_MAG.csv", &(mag.join("\n") + "\n"));

    let (code, text, err) = init(&data);
    assert_eq!(code, 0, "{err}");
    let t = parsed(&text);
    assert_eq!(string(&t, "defaults.profile"), "mpu9250", "{text}");
    assert!(
        text.contains("rate = 50   # Hz: 6000 rows in 2 min"),
        "{text}"
    );
    assert_eq!(string(&t, "six_position.accel.x_plus"), "part4_a_X_o+.csv");
    assert_eq!(string(&t, "six_position.mag.z_minus"), "part4_m_Z_o-.csv");
    assert_eq!(string(&t, "gyro_bias.file"), "gyro_10sec.csv");
    assert_eq!(string(&t, "gyro_drift.file"), "gyro_2min.csv");
    assert_eq!(string(&t, "gyro_turns.bias_from"), "gyro_10sec.csv");
    assert_eq!(
        get(&t, "gyro_turns.angle").and_then(|v| v.as_integer()),
        Some(180)
    );
    assert_eq!(string(&t, "tumble.accel.file"), "tumble_ACC.csv");
    assert_eq!(string(&t, "tumble.mag.file"), "tumble_MAG.csv");
    assert!(!text.contains("not placed"), "{text}");

    let out = d.0.join("out");
    let (code, _, err) = imucal_text(&["lab", "--data", p(&data), "-o", p(&out)]);
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for step in s["steps"].as_array().unwrap() {
        assert_ne!(step["status"], "failed", "{step}\n{err}");
    }
    assert!(code == 0 || code == 3, "{err}");
    let v = |name: &str| s["values"][name].as_f64().unwrap_or(f64::NAN);
    for k in 0..3 {
        let a = ["x", "y", "z"][k];
        let off = v(&format!("naive.accel.offset_lsb.{a}"));
        let sf = v(&format!("naive.accel.scale_lsb_per_unit.{a}"));
        assert!((off - ACC_OFFSET[k]).abs() < 0.005, "offset {a} {off}");
        assert!((sf - ACC_SCALE[k]).abs() < 0.005, "scale {a} {sf}");
    }
    // The report's table: the seed's numbers, two decimals, in LSB and LSB per g.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for n in [
        "158.21",
        "-48.40",
        "-21.26",
        "16434.71",
        "16439.00",
        "16492.86",
        "LSB per g",
    ] {
        assert!(html.contains(n), "report lacks {n}");
    }
    // The magnetometer's reference is the mean half-range (no field given), not 1.
    let field = v("naive.mag.field");
    let want = (330.0 + 320.0 + 310.0) / 3.0 * 0.15;
    assert!(
        (field - want).abs() < 1e-6,
        "mag reference {field}, want {want} µT"
    );
    assert!(v("naive.mag.max_abs_scale_error_percent") < 3.5);
    // The turns recover a unit scale factor.
    for a in ["x", "y", "z"] {
        let k = v(&format!("gyro.turns.{a}.scale_factor"));
        assert!((k - 1.0).abs() < 0.02, "turn scale {a} {k}");
    }
    // The banners: one note per step, no warning.
    let notes: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("passed over routine lines"))
        .collect();
    assert_eq!(notes.len(), 2, "{err}");
    assert!(
        notes.iter().all(|l| l.starts_with("note: six_position.")),
        "{err}"
    );
    assert!(!err.contains("warning: six_position"), "{err}");
}

fn shared_folder(name: &str, file: &str) -> Option<PathBuf> {
    imucal_testdata::shared_file(&format!("lab/{name}/{file}"))
        .map(|f| f.parent().unwrap().to_path_buf())
}

/// `--init` on a copy of a shared folder (it writes lab.toml into the folder).
fn init_copy(src: &Path, name: &str) -> (String, String) {
    let d = Dir::new(name);
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), d.0.join(e.file_name())).unwrap();
    }
    let (code, text, err) = init(&d.0);
    assert_eq!(code, 0, "{err}");
    (text, err)
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn the_shared_students_folders_map_as_their_names_say() {
    if let Some(src) = shared_folder("jakerevino_2022_BNO055", "Gyro10sec_data.csv") {
        let (text, err) = init_copy(&src, "init-jake");
        let t = parsed(&text);
        assert_eq!(
            string(&t, "six_position.accel.file"),
            "AccelerometerXYZData.m"
        );
        assert_eq!(string(&t, "six_position.accel.z_minus"), "zAccelDwn");
        assert_eq!(string(&t, "six_position.mag.file"), "MagnetometerXYZData.m");
        assert_eq!(string(&t, "six_position.mag.x_plus"), "magXPos");
        assert_eq!(string(&t, "gyro_bias.file"), "Gyro10sec_data.csv");
        assert_eq!(string(&t, "gyro_drift.file"), "Gyro1hr_data.csv");
        assert_eq!(string(&t, "tumble.accel.file"), "AccelTumbleData.csv");
        assert_eq!(string(&t, "tumble.mag.file"), "MagTumbleData.csv");
        assert!(get(&t, "ellipse").is_none(), "{text}");
        assert!(
            err.contains("not placed: RotationalXYZData.m: a MATLAB file"),
            "{err}"
        );
    }
    if let Some(src) = shared_folder("jameshuan_2025_BNO055", "gyro_10sec.csv") {
        let (text, _) = init_copy(&src, "init-james");
        let t = parsed(&text);
        assert_eq!(string(&t, "gyro_bias.file"), "gyro_10sec.csv");
        assert_eq!(string(&t, "gyro_drift.file"), "gyro_10min.csv");
        assert_eq!(string(&t, "gyro_turns.x"), "gyro_x.csv");
        assert_eq!(string(&t, "gyro_turns.bias_from"), "gyro_10sec.csv");
        assert!(text.contains("in 10 min (gyro_10min.csv's name)"), "{text}");
        assert_eq!(
            string(&t, "tumble.accel.file"),
            "Lab4_AccelMagTumbleNoCal.csv"
        );
        assert_eq!(string(&t, "tumble.accel.columns"), "2,3,4");
        assert_eq!(string(&t, "tumble.mag.columns"), "5,6,7");
    }
    if let Some(src) = shared_folder("kuipman_2022_BNO055", "tumblea.txt") {
        let (text, err) = init_copy(&src, "init-kuip");
        let t = parsed(&text);
        assert_eq!(string(&t, "tumble.accel.file"), "tumblea.txt");
        assert_eq!(string(&t, "tumble.mag.file"), "tumblem.txt");
        assert_eq!(string(&t, "gyro_drift.file"), "gyro_XYZ_hour.txt");
        assert_eq!(string(&t, "allan.file"), "gyro_XYZ_hour.txt");
        for f in ["accelx.txt", "magz.txt", "gyro_slow_y.txt", "gyro_fast.txt"] {
            assert!(err.contains(&format!("not placed: {f}: ")), "{f}: {err}");
        }
    }
    if let Some(src) = shared_folder("xingyuzhou_2020_MPU9250", "GYRO_DATA.csv") {
        let (text, _) = init_copy(&src, "init-xing");
        let t = parsed(&text);
        assert_eq!(string(&t, "gyro_bias.file"), "GYRO_DATA.csv");
        assert_eq!(string(&t, "gyro_drift.file"), "GYRO_1HR.csv");
        assert_eq!(
            get(&t, "gyro_turns.angle").and_then(|v| v.as_integer()),
            Some(90)
        );
        assert_eq!(string(&t, "gyro_turns.bias_from"), "part6_rawgyro.csv");
        assert!(
            text.contains("rate = 50   # Hz: 180001 rows in 1 hr"),
            "{text}"
        );
        // The tumbles' names give other rates: each its own, with its reason.
        assert!(
            text.contains("rate = 35.306   # Hz: 6355 rows in 3 min"),
            "{text}"
        );
    }
}
