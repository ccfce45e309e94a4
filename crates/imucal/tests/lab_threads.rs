//! A manifest lab (`imucal lab --data`) scheduled on two threads, as the built-in lab is, gives
//! the lab of a one-thread run: every output file byte for byte, and the same messages.

use std::path::PathBuf;

use imucal::lab::{data, output, Lab};
use imucal_testdata::shared_file;

/// Everything a run leaves besides its wall times.
struct Outcome {
    /// The files, names and bytes.
    files: Vec<(String, Vec<u8>)>,
    terminal_notes: Vec<String>,
    terminal_info: Vec<String>,
    /// The steps (and simulations) in the order the timings list them.
    timed: Vec<String>,
}

/// The outcome of `lab`, its calibration files all created at one fixed time, as
/// `SOURCE_DATE_EPOCH` fixes it for a run (set for the whole process, it cannot be set in a
/// test among others).
fn outcome(mut lab: Lab) -> Outcome {
    for (_, cal) in &mut lab.calfiles {
        cal.provenance.created = imucal::calfile::rfc3339_from_unix(1_781_222_400);
    }
    let files = output::files(&lab, 1)
        .expect("the lab renders")
        .into_iter()
        .map(|f| (f.name, f.bytes))
        .collect();
    let timed = lab.timings.iter().map(|(what, _)| what.clone()).collect();
    Outcome {
        files,
        terminal_notes: lab.terminal_notes.clone(),
        terminal_info: lab.terminal_info.clone(),
        timed,
    }
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn a_manifest_lab_on_two_threads_gives_the_one_thread_lab() {
    let mpu = |name: &str| shared_file(&format!("lab/xingyuzhou_2020_MPU9250/{name}"));
    let (Some(ell), Some(bias), Some(x), Some(y), Some(z), Some(acc), Some(mag)) = (
        shared_file("lab/EllipseXYData.m"),
        mpu("GYRO_DATA.csv"),
        mpu("part6_gyroX90.csv"),
        mpu("part6_gyroY90.csv"),
        mpu("part6_gyroZ90.csv"),
        mpu("part8_tumble_accel_3min.csv"),
        mpu("part8_tumble_mag_2min.csv"),
    ) else {
        return;
    };
    let dir: PathBuf =
        std::env::temp_dir().join(format!("imucal-lab-threads-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // A still log of our own inside the directory, with comment lines (a terminal note) and
    // a line that is not data (a warning in the summary).
    let mut still = String::from("# bench, 50 Hz\n");
    for i in 0..600 {
        if i == 300 {
            still += "sensor reset\n";
        }
        still += &format!("{},{},{}\n", -390 + i % 5, 150 + i % 3, (i % 7) - 3);
    }
    std::fs::write(dir.join("still.csv"), still).unwrap();
    // Steps on both threads: files outside the directory (listed in the order they are
    // read), a step that fails (its files are missing), steps with warnings and one left out.
    std::fs::write(
        dir.join("lab.toml"),
        format!(
            "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n\
             [ellipse]\nfile = {ell:?}\nx = \"Xmeas\"\ny = \"Ymeas\"\n\
             [six_position.accel]\nx_plus = \"xp.csv\"\nx_minus = \"xm.csv\"\n\
             y_plus = \"yp.csv\"\ny_minus = \"ym.csv\"\nz_plus = \"zp.csv\"\nz_minus = \"zm.csv\"\n\
             [gyro_bias]\nfile = \"still.csv\"\n[gyro_drift]\nfile = {bias:?}\n\
             [gyro_turns]\nangle = 90\nx = {x:?}\ny = {y:?}\nz = {z:?}\n\
             [tumble.accel]\nfile = {acc:?}\n[tumble.mag]\nfile = {mag:?}\nfield = \"auto\"\n\
             [allan]\nfile = \"still.csv\"\n"
        ),
    )
    .unwrap();
    let one = data::run_on(&dir, 1, &mut |_| {}).expect("the manifest loads");
    let two = data::run_on(&dir, 2, &mut |_| {}).expect("the manifest loads");
    let _ = std::fs::remove_dir_all(&dir);
    // The run holds what the comparison is about.
    let status = |step: &str| {
        one.summary
            .steps
            .iter()
            .find(|s| s.step == step)
            .map(|s| s.status.clone())
    };
    for step in [
        "ellipse",
        "gyro_bias",
        "gyro_drift",
        "gyro_turns",
        "tumble.accel",
        "tumble.mag",
    ] {
        assert_eq!(
            status(step).as_deref(),
            Some("ran"),
            "{step}: {:?}",
            one.summary.steps
        );
    }
    assert_eq!(status("six_position.accel").as_deref(), Some("failed"));
    assert_eq!(status("six_position.mag").as_deref(), Some("skipped"));
    assert!(status("allan").is_some());
    assert_eq!(
        one.summary.files_outside_dir.len(),
        7,
        "{:?}",
        one.summary.files_outside_dir
    );
    assert!(one
        .summary
        .warnings
        .iter()
        .any(|w| w.contains("still.csv: skipped 1 line")));
    // still.csv's comment line (read twice), and one routine-lines note for each of the two
    // steps whose MPU-9250 logs end with a line cut short.
    assert_eq!(one.terminal_info.len(), 4, "{:?}", one.terminal_info);
    // Those cut-short lines of files outside the directory are routine: their details are a
    // terminal note, not a warning.
    assert!(one
        .terminal_info
        .iter()
        .any(|n| n.contains("part6_gyroZ90.csv: 1 line before or after the data")));
    assert!(one.figures.len() >= 5);
    // Two threads: the same lab.
    let (a, b) = (outcome(one), outcome(two));
    assert_eq!(a.terminal_notes, b.terminal_notes, "terminal notes");
    assert_eq!(a.terminal_info, b.terminal_info, "terminal info");
    assert_eq!(a.timed, b.timed, "steps in order");
    let names = |o: &[(String, Vec<u8>)]| o.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a.files), names(&b.files));
    for ((name, x), (_, y)) in a.files.iter().zip(&b.files) {
        assert!(x == y, "{name} differs between one and two threads");
    }
    assert!(a.files.iter().any(|(n, _)| n.ends_with(".cal.json")));
}
