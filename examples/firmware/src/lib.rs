//! A firmware-style use of `imucal-core`: `no_std`, no allocation, a magnetometer
//! calibration applied to raw 16-bit counts in `f32` (the single-precision FPU of a
//! Cortex-M4F / M7, `thumbv7em-none-eabihf`).
//!
//! The calibration is the one `imucal` fitted to a simulated tumble:
//!
//! ```text
//! imucal sim tumble -n 2000 --seed 3 -o t.csv --truth truth.json
//! imucal fit t.csv --sensor mag --columns mx,my,mz --profile icm20948 -o mag.json
//! ```
//!
//! written here as a `const` (a C firmware would take `imucal export mag.json --format c`
//! instead). [`imucal_mag_apply`] has the C ABI, so the crate also links into a C firmware
//! as a static library. Build it for the target with
//!
//! ```text
//! cargo build --release -p imucal-firmware-example --target thumbv7em-none-eabihf
//! ```
//!
//! Code size and the `f32` error against `f64` over the whole 16-bit input range are measured
//! in `docs/export.md` ("On the device").
#![no_std]
#![deny(missing_docs)]

use imucal_core::Calibration;

/// The calibration as `imucal fit` wrote it (`f64`); the host-side tests measure the `f32`
/// error against it.
pub const MAG_F64: Calibration<f64> = Calibration {
    matrix: [
        [
            0.9856251765264454,
            0.010823922962320317,
            -0.004802474807982181,
        ],
        [
            0.010823922962320317,
            1.034438922709647,
            -0.044162633135408094,
        ],
        [
            -0.004802474807982181,
            -0.044162633135408094,
            0.9828237903848362,
        ],
    ],
    offset: [-20.485562211325906, 3.476630903590324, -26.814397525200818],
    input_scale: 0.15,
};

/// The magnetometer calibration in `f32`: `v = M (s·raw − b)`, `s` = 0.15 µT per LSB, `b` in
/// µT, `v` in µT (|v| close to 48.318 µT). Rounded from [`MAG_F64`] at compile time: the
/// firmware holds 13 floats.
pub const MAG: Calibration<f32> = narrow(&MAG_F64);

/// A calibration rounded to `f32` (to nearest), usable in a `const`.
pub const fn narrow(c: &Calibration<f64>) -> Calibration<f32> {
    let m = &c.matrix;
    let b = &c.offset;
    Calibration {
        matrix: [
            [m[0][0] as f32, m[0][1] as f32, m[0][2] as f32],
            [m[1][0] as f32, m[1][1] as f32, m[1][2] as f32],
            [m[2][0] as f32, m[2][1] as f32, m[2][2] as f32],
        ],
        offset: [b[0] as f32, b[1] as f32, b[2] as f32],
        input_scale: c.input_scale as f32,
    }
}

/// Calibrates one raw sample (three 16-bit counts) into µT.
#[inline]
pub fn calibrate(raw: [i16; 3]) -> [f32; 3] {
    MAG.apply(raw.map(f32::from))
}

/// The C entry point: `void imucal_mag_apply(const int16_t raw[3], float out[3])`.
#[no_mangle]
pub extern "C" fn imucal_mag_apply(raw: &[i16; 3], out: &mut [f32; 3]) {
    *out = calibrate(*raw);
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;

    /// The worst `|v_f32 − v_f64|` (µT) with axis `axis` swept over all 65536 counts and the
    /// other two over a 17-point grid spanning the range: 3 × 65536 × 289 samples.
    fn sweep() -> (f64, [i16; 3]) {
        let grid: [i16; 17] = core::array::from_fn(|k| {
            let v = -32768 + 4096 * k as i32;
            v.min(32767) as i16
        });
        let mut worst = (0.0f64, [0i16; 3]);
        for axis in 0..3 {
            for a in i16::MIN..=i16::MAX {
                for &b in &grid {
                    for &c in &grid {
                        let mut raw = [b, c, 0];
                        raw.rotate_right(2 - axis);
                        raw[axis] = a;
                        let v32 = calibrate(raw);
                        let v64 = MAG_F64.apply(raw.map(f64::from));
                        let e = (0..3)
                            .map(|i| (f64::from(v32[i]) - v64[i]).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        if e > worst.0 {
                            worst = (e, raw);
                        }
                    }
                }
            }
        }
        worst
    }

    #[test]
    fn f32_error_over_the_16_bit_range_is_within_rounding() {
        // The f32 constants are the f64 ones rounded to nearest (relative 2^-24 each).
        assert_eq!(MAG_F64.to_f32(), MAG);
        let (worst, at) = sweep();
        // Bound: each of the ~3 roundings on the way to d = s·r − b (|d| ≤ s·32768 + |b|) and
        // the 5 of a matrix row (row sum ≤ 1.08) is at most 2^-24 relative, plus the constants'
        // own rounding; |d| ≤ 0.15·32768 + 26.8 = 4942 µT gives ≈ 4942 · 1.08 · 10 · 2^-24
        // ≈ 3.2e-3 µT per axis, √3 times that for the vector.
        let eps = f64::from(f32::EPSILON) / 2.0;
        let d_max = 0.15 * 32768.0 + 26.82;
        let bound = 3f64.sqrt() * d_max * 1.08 * 10.0 * eps;
        let line = std::format!(
            "f32 vs f64 over the 16-bit range: worst |error| {worst:.3e} µT at raw {at:?} \
             (bound {bound:.3e} µT; field 48.318 µT: {:.2e} of it)",
            worst / 48.318
        );
        std::eprintln!("{line}");
        // docs/export.md shows this line as the output of this test.
        assert!(
            include_str!("../../../docs/export.md").contains(&line),
            "docs/export.md does not show the line this test prints:\n{line}"
        );
        assert!(worst < bound, "{worst} >= {bound} at {at:?}");
        assert!(worst > 0.0, "f32 cannot be exact everywhere");
    }

    /// A tool the size check needs is missing: a failure under `IMUCAL_REQUIRE_SHARED=1`
    /// (`required`; CI sets it and installs the tools, so a skip there would hide that the
    /// check never ran), else the notice on stderr and the test passes as skipped.
    fn skip_or_fail(required: bool, notice: &str) {
        assert!(
            !required,
            "{notice}, and IMUCAL_REQUIRE_SHARED=1 requires the size check to run"
        );
        std::eprintln!("skipped: {notice}");
    }

    #[test]
    #[should_panic(expected = "IMUCAL_REQUIRE_SHARED=1 requires the size check to run")]
    fn a_missing_tool_fails_the_size_check_when_required() {
        skip_or_fail(true, "the thumbv7em-none-eabihf target is not installed");
    }

    #[test]
    fn a_missing_tool_skips_the_size_check_otherwise() {
        skip_or_fail(false, "the thumbv7em-none-eabihf target is not installed");
    }

    /// docs/export.md shows the size of `imucal_mag_apply` as `readelf` gives it for the
    /// Cortex-M4F build: build that object (in a target directory of its own, as the page's
    /// command does) and compare. Skipped with a notice where the target or `readelf` is
    /// missing, a failure then under `IMUCAL_REQUIRE_SHARED=1` (CI installs both).
    #[test]
    fn the_code_size_the_docs_show_is_the_built_one() {
        use std::process::Command;
        let doc = include_str!("../../../docs/export.md");
        let shown = doc
            .lines()
            .find(|l| l.contains(" FUNC ") && l.trim_end().ends_with(" imucal_mag_apply"))
            .expect("docs/export.md shows readelf's line for imucal_mag_apply");
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = root.join("../../target/firmware-size");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        // imucal-testdata's rule (this crate does not depend on it).
        let required = std::env::var("IMUCAL_REQUIRE_SHARED").is_ok_and(|v| v == "1");
        let target = "thumbv7em-none-eabihf";
        let build = Command::new(cargo)
            .current_dir(root)
            .env("CARGO_PROFILE_RELEASE_LTO", "off")
            .env("CARGO_PROFILE_RELEASE_CODEGEN_UNITS", "1")
            .args([
                "rustc",
                "--release",
                "-q",
                "-p",
                "imucal-firmware-example",
                "--target",
            ])
            .arg(target)
            .arg("--target-dir")
            .arg(&dir)
            .args(["--", "--emit=obj"])
            .output()
            .expect("cargo runs");
        let err = std::string::String::from_utf8_lossy(&build.stderr);
        if !build.status.success() {
            assert!(
                err.contains("may not be installed") || err.contains("can't find crate for `core`"),
                "the firmware build failed:\n{err}"
            );
            skip_or_fail(
                required,
                &std::format!("the {target} target is not installed (rustup target add {target})"),
            );
            return;
        }
        let deps = dir.join(target).join("release/deps");
        let object = std::fs::read_dir(&deps)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                let name = p.file_name().unwrap().to_string_lossy();
                name.starts_with("imucal_firmware_example-") && name.ends_with(".o")
            })
            .max_by_key(|p| p.metadata().and_then(|m| m.modified()).ok())
            .expect("the build wrote an object file");
        let Ok(elf) = Command::new("readelf").arg("-sW").arg(&object).output() else {
            skip_or_fail(required, "readelf is not installed (binutils)");
            return;
        };
        let symbols = std::string::String::from_utf8_lossy(&elf.stdout);
        let built = symbols
            .lines()
            .find(|l| l.trim_end().ends_with(" imucal_mag_apply"))
            .expect("the object has imucal_mag_apply");
        // Fields: Num, Value, Size, Type, Bind, Vis, Ndx, Name; the index and section vary.
        let fields = |l: &str| {
            let f: std::vec::Vec<std::string::String> = l
                .split_whitespace()
                .map(std::string::String::from)
                .collect();
            [f[2].clone(), f[3].clone(), f[4].clone()]
        };
        assert_eq!(
            fields(shown),
            fields(built),
            "docs/export.md shows\n{shown}\nbut the build gives\n{built}"
        );
    }

    #[test]
    fn c_entry_point_matches() {
        let mut out = [0.0f32; 3];
        imucal_mag_apply(&[-1234, 567, 8901], &mut out);
        assert_eq!(out, calibrate([-1234, 567, 8901]));
    }
}
