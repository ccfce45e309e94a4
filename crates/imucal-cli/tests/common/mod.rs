//! Helpers shared by the CLI tests: a scratch directory and running the `imucal` binary (every
//! test file runs it through these, so a change to how it is run is made once).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A scratch directory, unique to the name, the process and the call (tests of every module
/// run in one process, in parallel); removed on drop.
pub struct Dir(pub PathBuf);

impl Dir {
    pub fn new(name: &str) -> Dir {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let d = std::env::temp_dir().join(format!(
            "imucal-cli-{name}-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }

    /// A path inside the directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Writes `text` to `name` inside the directory and returns its path.
    pub fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The path of the `imucal` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_imucal");

/// A command for the `imucal` binary, for tests that set stdin, the environment or spawn it.
pub fn command() -> Command {
    Command::new(BIN)
}

/// Runs the `imucal` binary with `args` and returns its output.
pub fn imucal(args: &[&str]) -> Output {
    command().args(args).output().unwrap()
}

/// Runs the `imucal` binary with `args` and returns its exit code (-1 when killed by a
/// signal), stdout and stderr as text.
pub fn imucal_text(args: &[&str]) -> (i32, String, String) {
    let out = imucal(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A path as `&str`, for argument lists.
pub fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Runs the `imucal` binary with `args` in the working directory `dir`.
pub fn imucal_in(args: &[&str], dir: &Path) -> Output {
    command().args(args).current_dir(dir).output().unwrap()
}

/// Runs the `imucal` binary with `args` in `dir` with `SOURCE_DATE_EPOCH` set to `epoch`.
pub fn imucal_at(epoch: &str, dir: &Path, args: &[&str]) -> Output {
    command()
        .args(args)
        .current_dir(dir)
        .env("SOURCE_DATE_EPOCH", epoch)
        .output()
        .unwrap()
}

/// The tests' one deterministic random generator: a 64-bit LCG (Knuth's MMIX constants),
/// seeded by its field, so every run draws the same data.
pub struct Lcg(pub u64);

impl Lcg {
    /// The next 64-bit state.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// A uniform number in [0, 1) (the high 53 bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Approximately normal, mean 0, std 1 (sum of 12 uniforms).
    pub fn gauss(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// `naive six-position` on six logs, each after its flag, in the order +x, −x, +y, −y, +z,
/// −z: `naive six-position --x-plus F1 --x-minus F2 ... --z-minus F6`.
pub fn six_position(files: [&str; 6]) -> Vec<&str> {
    const FLAGS: [&str; 6] = [
        "--x-plus",
        "--x-minus",
        "--y-plus",
        "--y-minus",
        "--z-plus",
        "--z-minus",
    ];
    let mut args = vec!["naive", "six-position"];
    args.extend(FLAGS.into_iter().zip(files).flat_map(|(f, v)| [f, v]));
    args
}

/// The six positions of the shared BNO055 MATLAB file (`AccelerometerXYZData.m`, at `f`) as
/// `FILE:ARRAY` arguments, in the order [`six_position`] takes them: +x, −x, +y, −y, +z, −z.
pub fn matlab_six_positions(f: &Path) -> [String; 6] {
    ["xpos", "xneg", "ypos", "yneg", "zAccelUp", "zAccelDwn"].map(|n| format!("{}:{n}", p(f)))
}

/// A lab step's status and message in a `summary.json` (`s`); panics naming the steps when
/// `step` is not among them.
pub fn lab_step_status<'a>(s: &'a serde_json::Value, step: &str) -> (&'a str, &'a str) {
    let st = s["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["step"] == step)
        .unwrap_or_else(|| panic!("no step {step} in {}", s["steps"]));
    (
        st["status"].as_str().unwrap(),
        st["message"].as_str().unwrap(),
    )
}
