//! `--plot FILE` on every analysis command, on the lab's real logs (through
//! `imucal_testdata::shared_file`) and on data simulated here with known truth, as PNG and as
//! SVG. Each image is checked independently of the renderer: the PNG is decoded by the `png`
//! crate and must have the figure's size, many colours and a sensible share of ink; the SVG
//! must declare the same size, carry the figure's title as text, and hold the data's markers.

use std::collections::HashSet;
use std::path::Path;

use imucal_testdata::shared_file;

use crate::common::{imucal, matlab_six_positions, p as s, six_position, Dir, Lcg};

/// Writes a file in `d` and returns its path as a string, for argument lists.
fn file(d: &Dir, name: &str, text: &str) -> String {
    s(&d.file(name, text)).to_string()
}

/// What every image of one figure must show.
struct Expect {
    width: u32,
    height: u32,
    title: &'static str,
    /// Fewest `<circle>` markers in the SVG (data points drawn as markers).
    min_markers: usize,
}

/// Runs `args` twice, with `--plot NAME.png` and `--plot NAME.svg`, and checks both images.
fn check_both(dir: &Dir, name: &str, args: &[&str], e: &Expect) {
    for ext in ["png", "svg"] {
        let out = dir.path(&format!("{name}.{ext}"));
        let mut a = args.to_vec();
        a.extend(["--plot", s(&out)]);
        let o = imucal(&a);
        assert!(
            o.status.success(),
            "{name}.{ext}: {:?} failed: {}",
            a,
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("wrote the plot to"),
            "{name}.{ext}: no note on stderr"
        );
        if ext == "png" {
            check_png(&out, e);
        } else {
            check_svg(&out, e);
        }
    }
}

fn check_png(path: &Path, e: &Expect) {
    let bytes = std::fs::read(path).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap_or_else(|err| panic!("{}: not a PNG: {err}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size().expect("a PNG of our own size")];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(
        (info.width, info.height),
        (e.width, e.height),
        "{}",
        path.display()
    );
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let colours: HashSet<[u8; 3]> = px.iter().copied().collect();
    assert!(
        colours.len() > 64,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    let ink = px.iter().filter(|p| **p != [255, 255, 255]).count() as f64 / px.len() as f64;
    assert!(
        (0.03..0.9).contains(&ink),
        "{}: {:.1}% non-white pixels",
        path.display(),
        100.0 * ink
    );
    // The title band (top 4 % of the image) holds dark text.
    let band = (e.height as usize * 4 / 100) * e.width as usize;
    let dark = px[..band]
        .iter()
        .filter(|p| p.iter().all(|c| *c < 80))
        .count();
    assert!(
        dark > 50,
        "{}: no title text ({dark} dark pixels)",
        path.display()
    );
}

fn check_svg(path: &Path, e: &Expect) {
    let svg = std::fs::read_to_string(path).unwrap();
    assert!(
        svg.starts_with(&format!(
            "<svg width=\"{}\" height=\"{}\"",
            e.width, e.height
        )),
        "{}: header {:?}",
        path.display(),
        &svg[..svg.len().min(80)]
    );
    assert!(svg.trim_end().ends_with("</svg>"), "{}", path.display());
    assert!(
        svg.contains(e.title),
        "{}: title {:?} missing",
        path.display(),
        e.title
    );
    let markers = svg.matches("<circle").count();
    assert!(
        markers >= e.min_markers,
        "{}: {markers} markers, expected at least {}",
        path.display(),
        e.min_markers
    );
}

const ELLIPSE: Expect = expect(1400, 640, "2-D ellipse fit");
const NAIVE: Expect = expect(1500, 560, "Naive");
/// Six-position: each position reads ±reference on its own axis by construction, so the
/// per-position panel is dropped and two panels remain.
const NAIVE_SIX: Expect = expect(1000, 560, "Naive");
const TUMBLE: Expect = expect(1500, 1800, "3-D tumble");
const DRIFT: Expect = expect(1400, 900, "drift");
const TURN: Expect = expect(1200, 640, "turns");
const ALLAN: Expect = expect(1100, 800, "Overlapping Allan deviation");

/// An image of `width` x `height` pixels whose title holds `title`, markers or not.
const fn expect(width: u32, height: u32, title: &'static str) -> Expect {
    Expect {
        width,
        height,
        title,
        min_markers: 0,
    }
}

fn with_markers(e: &Expect, n: usize) -> Expect {
    Expect {
        min_markers: n,
        ..*e
    }
}

#[test]
fn ellipse_plots_real_and_simulated() {
    let d = Dir::new("ellipse");
    if let Some(f) = shared_file("lab/EllipseXYData.m") {
        let e = with_markers(&ELLIPSE, 100);
        check_both(
            &d,
            "real",
            &["ellipse", s(&f), "--x", "Xmeas", "--y", "Ymeas"],
            &e,
        );
    }
    // 300 points on an ellipse centred at (20, -10) µT, semi-axes 55 and 38, with noise:
    // every raw and corrected point is a marker.
    let mut r = Lcg(7);
    let mut csv = String::from("mx,my\n");
    for i in 0..300 {
        let t = i as f64 * 0.021;
        csv += &format!(
            "{},{}\n",
            20.0 + 55.0 * t.cos() + 0.3 * r.gauss(),
            -10.0 + 38.0 * t.sin() + 0.3 * r.gauss()
        );
    }
    let f = file(&d, "sim.csv", &csv);
    let e = with_markers(&ELLIPSE, 600);
    let args = ["ellipse", &f, "--x", "mx", "--y", "my", "--radius", "47.6"];
    check_both(&d, "sim", &args, &e);
}

#[test]
fn naive_plots_real_and_simulated() {
    let d = Dir::new("naive");
    if let Some(f) = shared_file("lab/jakerevino_2022_BNO055/AccelerometerXYZData.m") {
        let [xp, xm, yp, ym, zp, zm] = matlab_six_positions(&f);
        let args = [
            &six_position([&xp, &xm, &yp, &ym, &zp, &zm])[..],
            &["--profile", "bno055", "--sensor", "accel"],
        ]
        .concat();
        check_both(&d, "six-real", &args, &NAIVE_SIX);
    }
    // A real hand-held tumble that stays within range (a saturated one is refused).
    if let Some(f) = shared_file("lab/jakerevino_2022_BNO055/AccelTumbleData.csv") {
        let args = [
            "naive",
            "minmax",
            s(&f),
            "--profile",
            "bno055",
            "--sensor",
            "accel",
        ];
        check_both(&d, "minmax-real", &args, &NAIVE);
    }
    // Six simulated positions in raw counts: 16384 LSB/g scaled by 1.02, 0.98, 1.01 and
    // offset by 300, -200, 100 LSB.
    let (gain, off) = ([1.02, 0.98, 1.01], [300.0, -200.0, 100.0]);
    let mut r = Lcg(3);
    let mut specs = Vec::new();
    for k in 0..3 {
        for (sign, name) in [(1.0, "plus"), (-1.0, "minus")] {
            let mut text = String::new();
            for _ in 0..200 {
                let v = off[k] + sign * gain[k] * 16384.0 + 4.0 * r.gauss();
                text += &format!("{v}\n");
            }
            let f = file(&d, &format!("{k}{name}.csv"), &text);
            specs.push((format!("--{}-{name}", ["x", "y", "z"][k]), f));
        }
    }
    let mut args = vec!["naive", "six-position", "--scale", "0.00006103515625"];
    for (flag, f) in &specs {
        args.extend([flag.as_str(), f.as_str()]);
    }
    check_both(&d, "six-sim", &args, &NAIVE_SIX);
    let tumble = file(&d, "tumble.csv", &tumble_counts(2000));
    let args = [
        "naive",
        "minmax",
        &tumble,
        "--profile",
        "mpu9250",
        "--sensor",
        "accel",
    ];
    check_both(&d, "minmax-sim", &args, &NAIVE);
}

/// A tumble of an accelerometer in raw counts: unit vectors spread over the sphere, through
/// gains 16384·(1.02, 0.97, 1.0), offsets (250, -180, 90) LSB, with 20 LSB of noise.
fn tumble_counts(n: usize) -> String {
    let mut r = Lcg(11);
    let mut csv = String::new();
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let phi = i as f64 * 2.399963;
        let rho = (1.0 - z * z).sqrt();
        let v = [rho * phi.cos(), rho * phi.sin(), z];
        let (g, o) = ([1.02, 0.97, 1.0], [250.0, -180.0, 90.0]);
        let c: Vec<String> = (0..3)
            .map(|k| format!("{:.0}", o[k] + 16384.0 * g[k] * v[k] + 20.0 * r.gauss()))
            .collect();
        csv += &(c.join(",") + "\n");
    }
    csv
}

#[test]
fn fit_plots_real_and_simulated() {
    let d = Dir::new("fit");
    if let Some(f) = shared_file("lab/xingyuzhou_2020_MPU9250/part8_tumble_accel_3min.csv") {
        let args = [
            "fit",
            s(&f),
            "--sensor",
            "accel",
            "--profile",
            "mpu9250",
            "--drop-saturated",
        ];
        check_both(&d, "real", &args, &with_markers(&TUMBLE, 1000));
    }
    if let Some(f) = shared_file("lab/xingyuzhou_2020_MPU9250/magdata.csv") {
        let args = ["fit", s(&f), "--sensor", "mag", "--profile", "mpu9250"];
        check_both(&d, "mag-real", &args, &with_markers(&TUMBLE, 1000));
    }
    let f = file(&d, "tumble.csv", &tumble_counts(1500));
    let args = ["fit", &f, "--sensor", "accel", "--profile", "mpu9250"];
    check_both(&d, "sim", &args, &with_markers(&TUMBLE, 1500));
}

/// A still gyro log in raw counts at 50 Hz: bias (-376, 165, 4) LSB and 3 LSB of noise.
fn still_counts(n: usize, seed: u64) -> String {
    let mut r = Lcg(seed);
    (0..n)
        .map(|_| {
            format!(
                "{:.0},{:.0},{:.0}\n",
                -376.0 + 3.0 * r.gauss(),
                165.0 + 3.0 * r.gauss(),
                4.0 + 3.0 * r.gauss()
            )
        })
        .collect()
}

#[test]
fn gyro_plots_real_and_simulated() {
    let d = Dir::new("gyro");
    let base = "lab/xingyuzhou_2020_MPU9250/";
    if let (Some(long), Some(still)) = (
        shared_file(&format!("{base}GYRO_1HR.csv")),
        shared_file(&format!("{base}GYRO_DATA.csv")),
    ) {
        let args = [
            "gyro",
            "drift",
            s(&long),
            "--profile",
            "mpu9250",
            "--rate",
            "50",
            "--bias-from",
            s(&still),
        ];
        check_both(&d, "drift-real", &args, &DRIFT);
    }
    if let (Some(turn), Some(still)) = (
        shared_file(&format!("{base}part6_gyroY90.csv")),
        shared_file(&format!("{base}part6_rawgyro.csv")),
    ) {
        let args = [
            "gyro",
            "scale",
            s(&turn),
            "--axis",
            "y",
            "--angle",
            "90",
            "--profile",
            "mpu9250",
            "--rate",
            "50",
            "--bias-from",
            s(&still),
        ];
        check_both(&d, "turn-real", &args, &TURN);
    }
    let still = file(&d, "still.csv", &still_counts(500, 1));
    let long = file(&d, "long.csv", &still_counts(30_000, 2));
    let args = [
        "gyro",
        "drift",
        &long,
        "--profile",
        "mpu9250",
        "--rate",
        "50",
        "--bias-from",
        &still,
    ];
    check_both(&d, "drift-sim", &args, &DRIFT);
    // Turns to +180 and -180 deg about z: 4 s at rest, a raised-cosine turn of 180 deg over
    // 6 s, 4 s at rest, and back, at 50 Hz on top of the still log's bias.
    let turn = |sign: f64, seed: u64| {
        let mut r = Lcg(seed);
        let mut csv = String::new();
        for i in 0..1400 {
            let t = i as f64 / 50.0;
            let rate = |t0: f64| {
                if (t0..t0 + 6.0).contains(&t) {
                    30.0 * (1.0 - (2.0 * std::f64::consts::PI * (t - t0) / 6.0).cos())
                } else {
                    0.0
                }
            };
            let w = sign * (rate(4.0) - rate(14.0));
            csv += &format!(
                "{:.0},{:.0},{:.0}\n",
                -376.0 + 3.0 * r.gauss(),
                165.0 + 3.0 * r.gauss(),
                4.0 + 131.0 * w + 3.0 * r.gauss()
            );
        }
        csv
    };
    let plus = file(&d, "plus.csv", &turn(1.0, 5));
    let minus = file(&d, "minus.csv", &turn(-1.0, 6));
    let args = [
        "gyro",
        "scale",
        &plus,
        &minus,
        "--axis",
        "z",
        "--angle",
        "180",
        "--profile",
        "mpu9250",
        "--rate",
        "50",
        "--bias-from",
        &still,
    ];
    check_both(&d, "turn-sim", &args, &TURN);
}

#[test]
fn allan_plots_real_and_simulated() {
    let d = Dir::new("allan");
    if let Some(f) = shared_file("lab/xingyuzhou_2020_MPU9250/GYRO_1HR.csv") {
        let args = [
            "allan",
            s(&f),
            "--rate",
            "50",
            "--profile",
            "mpu9250",
            "--sensor",
            "gyro",
        ];
        check_both(&d, "real", &args, &with_markers(&ALLAN, 3));
    }
    // White rate noise plus a slow random walk, 3 axes, 100 Hz for 20 minutes.
    let mut r = Lcg(9);
    let mut walk = [0.0; 3];
    let mut csv = String::new();
    for _ in 0..120_000 {
        let mut row = Vec::new();
        for w in &mut walk {
            *w += 2e-5 * r.gauss();
            row.push(format!("{:.6}", 0.01 * r.gauss() + *w));
        }
        csv += &(row.join(",") + "\n");
    }
    let f = file(&d, "sim.csv", &csv);
    let args = ["allan", &f, "--rate", "100", "--sensor", "gyro"];
    check_both(&d, "sim", &args, &with_markers(&ALLAN, 3));
}

#[test]
fn bad_plot_names_are_refused_before_any_work() {
    let d = Dir::new("bad");
    let f = file(&d, "pts.csv", "1,0\n0,1\n-1,0\n0,-1\n0.7,0.7\n");
    let o = imucal(&["ellipse", &f, "--plot", s(&d.path("fig.jpg"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("must end in .png or .svg"));
    // An input that happens to end in .svg is still not overwritten.
    let svg_named = file(&d, "pts.svg", "1,0\n0,1\n-1,0\n0,-1\n0.7,0.7\n");
    let o = imucal(&["ellipse", &svg_named, "--plot", &svg_named]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite"));
    let missing = d.path("no/such/dir/fig.png");
    let o = imucal(&["ellipse", &f, "--plot", s(&missing)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no/such/dir does not exist"), "{err}");
}
