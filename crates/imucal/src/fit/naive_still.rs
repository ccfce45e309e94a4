//! Are the six positions of a naive calibration still? A position's mean is a reading of the
//! field only while the sensor rests; three judgements, each against what a resting sensor
//! shows:
//!
//! * **moving** (refused, [`check_moving`]): the robust scatter of a position's readings,
//!   `1.4826 · median |v − median v|`, above [`MOVING_LIMIT`] of the field, taken as the
//!   largest of the three axes' half-ranges `|median₊ − median₋| / 2` (input units; the
//!   largest, so that an axis that was not flipped is left to its own error). A resting
//!   sensor scatters by its
//!   noise, well under 1 % of the field (2 % for a noisy magnetometer); a tumble's component
//!   sweeps the whole range (a uniform tumble's half of one component scatters by 70 % of it).
//!   Robust, so that the few samples of a flip between two positions do not count.
//! * **scatter** (warned, [`scatter_warnings`]): a position's standard deviation against the
//!   datasheet's per-sample noise when known (above [`DATASHEET_LIMIT`] times it), else
//!   against the median standard deviation of the other five positions (above
//!   [`OTHERS_LIMIT`] times it): the sensor moved or vibrated during part of that position,
//!   which shifts its mean. A scatter under [`NEGLIGIBLE`] of the half-range is never warned
//!   of (it cannot move the mean by more than that).
//! * **one tumble split into files** (refused, [`check_split_tumble`]): the course's mistake of
//!   saving the x, y and z columns of one tumble as `accelx.txt`, `accely.txt`, `accelz.txt`
//!   and giving them as `--x --y --z`: three files of the same length, each of a moving
//!   sensor. The refusal says so, with the rows' norm, and what `imucal fit` does instead.

use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::stats::MeanStd;
use crate::warning::{ScatterReference, Warning};

/// A position whose robust scatter exceeds this fraction of the field (the largest half-range)
/// is a moving sensor, not a still position.
pub const MOVING_LIMIT: f64 = 0.05;
/// A position scattering more than this many times the datasheet's per-sample noise moved or
/// vibrated (real parts are up to ten times noisier than their datasheets).
pub const DATASHEET_LIMIT: f64 = 20.0;
/// A position scattering more than this many times the median of the other five moved.
pub const OTHERS_LIMIT: f64 = 4.0;
/// A standard deviation under this fraction of the half-range is never warned of.
pub const NEGLIGIBLE: f64 = 0.002;
/// Three files whose row counts differ by at most this fraction are read as one recording.
const SAME_LENGTH: f64 = 0.01;

/// The names of the six positions, in the order x+, x−, y+, y−, z+, z−.
pub const POSITIONS: [&str; 6] = ["x+", "x−", "y+", "y−", "z+", "z−"];

/// The datasheet's noise of one reading of `kind` for `profile`, in its physical unit (g,
/// µT, deg/s): the noise density times `√(rate_hz / 2)` for the accelerometer and the gyro
/// (`None` without a rate), the per-sample RMS noise for the magnetometer.
pub fn datasheet_noise(profile: &Profile, kind: SensorKind, rate_hz: Option<f64>) -> Option<f64> {
    let band = || {
        rate_hz
            .filter(|r| r.is_finite() && *r > 0.0)
            .map(|r| (r / 2.0).sqrt())
    };
    match kind {
        SensorKind::Accel => band().map(|b| profile.accel_noise_ug_per_rthz * 1e-6 * b),
        SensorKind::Gyro => band().map(|b| profile.gyro_noise_dps_per_rthz * b),
        SensorKind::Mag => (profile.mag_noise_ut > 0.0).then_some(profile.mag_noise_ut),
    }
}

fn median(values: &mut [f64]) -> f64 {
    let n = values.len();
    values.sort_unstable_by(f64::total_cmp);
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Median and robust standard deviation (`1.4826 · MAD`) of non-empty `values`.
fn robust(values: &[f64]) -> (f64, f64) {
    let mut v = values.to_vec();
    let m = median(&mut v);
    for x in &mut v {
        *x = (*x - m).abs();
    }
    (m, 1.4826 * median(&mut v))
}

/// `a / b`, and 0.0 for 0/0 (a position that does not scatter at all is still).
fn ratio(a: f64, b: f64) -> f64 {
    crate::stats::ratio(a, b, 0.0)
}

/// Refuses ([`Error::Degenerate`], exit 3) positions of a moving sensor: the first position
/// (x+, x−, y+, y−, z+, z−) whose robust scatter exceeds [`MOVING_LIMIT`] of the field (the
/// largest of the axes' half-ranges). `positions` in that order, each non-empty and finite,
/// input units.
pub fn check_moving(positions: [&[f64]; 6]) -> Result<()> {
    let r = positions.map(robust);
    let field = (0..3).fold(0.0f64, |m, k| {
        m.max(0.5 * (r[2 * k].0 - r[2 * k + 1].0).abs())
    });
    for (i, (_, scatter)) in r.iter().enumerate() {
        let share = ratio(*scatter, field);
        if share > MOVING_LIMIT {
            let name = POSITIONS[i];
            return Err(Error::Degenerate(format!(
                "position {name} is not still: its readings scatter by {:.1} % of the field \
                 (robust std {scatter:.4} against the largest half-range {field:.4}, input \
                 units), where a resting sensor scatters by its noise, under {:.0} %: the \
                 sensor moved while {name} was recorded; record each position with the board \
                 at rest, or calibrate a log of a moving sensor (a tumble) with imucal fit",
                100.0 * share,
                100.0 * MOVING_LIMIT
            )));
        }
    }
    Ok(())
}

/// Warnings for positions that scatter far more than a resting sensor: against `noise`, the
/// datasheet's per-sample noise in input units, when given, else against the median of the
/// other five positions. `stats` in the order x+, x−, y+, y−, z+, z−; `scale` the axes'
/// half-ranges (input units).
pub fn scatter_warnings(stats: &[MeanStd; 6], scale: [f64; 3], noise: Option<f64>) -> Vec<Warning> {
    let mut out = Vec::new();
    for (i, s) in stats.iter().enumerate() {
        if s.std <= NEGLIGIBLE * scale[i / 2].abs() {
            continue;
        }
        let (reference, against, limit) = match noise.filter(|n| *n > 0.0) {
            Some(n) => (n, ScatterReference::Datasheet, DATASHEET_LIMIT),
            None => {
                let mut others: Vec<f64> =
                    (0..6).filter(|j| *j != i).map(|j| stats[j].std).collect();
                (
                    median(&mut others),
                    ScatterReference::OtherPositions,
                    OTHERS_LIMIT,
                )
            }
        };
        let r = ratio(s.std, reference);
        if r > limit {
            out.push(Warning::PositionNotStill {
                position: POSITIONS[i],
                std: s.std,
                reference,
                ratio: r,
                against,
            });
        }
    }
    out
}

/// Refuses ([`Error::Degenerate`], exit 3) three one-axis files (`names`, `axes`: the x, y
/// and z files of `--x --y --z`, input units) that are the x, y and z columns of one tumble:
/// of the same length (within 1 %), each half (split by sign) of a moving sensor as
/// [`check_moving`] judges it. Files of still positions, or of different lengths, pass (the
/// six positions are then judged as such).
pub fn check_split_tumble(names: [&str; 3], axes: [&[f64]; 3]) -> Result<()> {
    let lens = axes.map(<[f64]>::len);
    let (lo, hi) = (
        *lens.iter().min().unwrap_or(&0),
        *lens.iter().max().unwrap_or(&0),
    );
    if lo < 2 || (hi - lo) as f64 > SAME_LENGTH * hi as f64 {
        return Ok(());
    }
    let mut shares = [0.0; 3];
    for (k, v) in axes.iter().enumerate() {
        let plus: Vec<f64> = v.iter().copied().filter(|x| *x > 0.0).collect();
        let minus: Vec<f64> = v.iter().copied().filter(|x| *x < 0.0).collect();
        if plus.is_empty() || minus.is_empty() {
            return Ok(());
        }
        let (p, m) = (robust(&plus), robust(&minus));
        let half_range = 0.5 * (p.0 - m.0).abs();
        shares[k] = ratio(p.1.max(m.1), half_range);
    }
    if shares.iter().any(|s| *s <= MOVING_LIMIT) {
        return Ok(());
    }
    let norms: Vec<f64> = (0..lo)
        .map(|i| (axes[0][i].powi(2) + axes[1][i].powi(2) + axes[2][i].powi(2)).sqrt())
        .collect();
    let n = crate::stats::mean_std(norms.iter().copied());
    let worst = shares.iter().fold(0.0f64, |m, s| m.max(*s));
    let rows = if lo == hi {
        format!("{lo} each")
    } else {
        format!("{lo} to {hi}")
    };
    Err(Error::Degenerate(format!(
        "{}, {} and {} look like the x, y and z columns of one tumble split into three files, \
         not six still positions: they hold the same number of rows ({rows}), each \
         file's readings sweep the range instead of resting at two levels (scatter up to \
         {:.0} % of the half-range, where a resting sensor shows under {:.0} %), and row by \
         row their norm is {:.4} ± {:.4} input units. naive six-position needs each axis held \
         still along and against the field. To calibrate from this tumble, put the three \
         columns side by side (paste -d, {} {} {} > tumble.csv) and run imucal fit tumble.csv, \
         which fits the offset, scale and cross-axis terms to every direction the tumble \
         covered",
        names[0],
        names[1],
        names[2],
        100.0 * worst,
        100.0 * MOVING_LIMIT,
        n.mean,
        n.std,
        names[0],
        names[1],
        names[2]
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::rng::SimRng;
    use crate::stats::mean_std;

    /// Readings of a resting axis: `level` plus noise `sigma`.
    fn still(rng: &mut SimRng, n: usize, level: f64, sigma: f64) -> Vec<f64> {
        (0..n).map(|_| level + sigma * rng.gaussian()).collect()
    }

    /// Six simulated still positions of an accelerometer (field 1 g, noise 1.15 mg, the
    /// ICM-20948 at 50 Hz; offsets and scale errors of a few %) pass every judgement.
    #[test]
    fn still_positions_pass() {
        let mut rng = SimRng::new(3);
        let (o, s) = ([0.02, -0.035, 0.01], [1.01, 0.98, 1.03]);
        let pos: Vec<Vec<f64>> = (0..6)
            .map(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                still(&mut rng, 500, o[i / 2] + sign * s[i / 2], 0.00115)
            })
            .collect();
        let six = [&pos[0][..], &pos[1], &pos[2], &pos[3], &pos[4], &pos[5]];
        check_moving(six).unwrap();
        let stats = six.map(|p| mean_std(p.iter().copied()));
        assert!(scatter_warnings(&stats, s, None).is_empty());
        let ds = datasheet_noise(
            Profile::find("icm20948").unwrap(),
            SensorKind::Accel,
            Some(50.0),
        );
        assert!((ds.unwrap() - 0.00115).abs() < 1e-12);
        assert!(scatter_warnings(&stats, s, ds).is_empty());
        // Three files of still positions (each axis up, then down) are no split tumble.
        let files: Vec<Vec<f64>> = (0..3)
            .map(|k| [pos[2 * k].clone(), pos[2 * k + 1].clone()].concat())
            .collect();
        check_split_tumble(["x", "y", "z"], [&files[0], &files[1], &files[2]]).unwrap();
    }

    /// A position during which the hand moved the board (0.15 g of motion for 30 % of its
    /// samples) is warned of, against the other positions and against the datasheet; one that
    /// moved all along is refused.
    #[test]
    fn a_moved_position_is_warned_of_and_a_moving_one_refused() {
        let mut rng = SimRng::new(4);
        let mut pos: Vec<Vec<f64>> = (0..6)
            .map(|i| still(&mut rng, 500, if i % 2 == 0 { 1.0 } else { -1.0 }, 0.00115))
            .collect();
        for v in pos[3].iter_mut().take(150) {
            *v += 0.15 * rng.gaussian();
        }
        let six = [&pos[0][..], &pos[1], &pos[2], &pos[3], &pos[4], &pos[5]];
        check_moving(six).unwrap();
        let stats = six.map(|p| mean_std(p.iter().copied()));
        for noise in [None, Some(0.00115)] {
            let w = scatter_warnings(&stats, [1.0; 3], noise);
            assert_eq!(w.len(), 1, "{w:?}");
            assert!(matches!(
                w[0],
                Warning::PositionNotStill {
                    position: "y−", ..
                }
            ));
            assert!(w[0].to_string().contains("record y− again"), "{}", w[0]);
        }
        for v in pos[4].iter_mut() {
            *v += 0.15 * rng.gaussian();
        }
        let six = [&pos[0][..], &pos[1], &pos[2], &pos[3], &pos[4], &pos[5]];
        let e = check_moving(six).unwrap_err();
        assert_eq!(e.exit_code(), 3);
        assert!(e.to_string().contains("position z+ is not still"), "{e}");
    }

    /// The x, y and z columns of a simulated tumble (directions uniform on the sphere, 1 g,
    /// offsets of a few %) saved as three files are refused as a split tumble, naming the
    /// files, the norm and `imucal fit`; the six positions split from them by sign are refused
    /// as moving.
    #[test]
    fn a_tumble_split_into_three_files_is_refused() {
        let mut rng = SimRng::new(5);
        let (o, s) = ([0.02, -0.035, 0.01], [1.01, 0.98, 1.03]);
        let mut cols = [Vec::new(), Vec::new(), Vec::new()];
        for _ in 0..3000 {
            let g = rng.gaussian3();
            let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            for k in 0..3 {
                cols[k].push(o[k] + s[k] * g[k] / n + 0.00115 * rng.gaussian());
            }
        }
        let e = check_split_tumble(
            ["accelx.txt", "accely.txt", "accelz.txt"],
            [&cols[0], &cols[1], &cols[2]],
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 3);
        let t = e.to_string();
        for w in [
            "accelx.txt, accely.txt and accelz.txt",
            "one tumble",
            "imucal fit tumble.csv",
            "paste -d,",
        ] {
            assert!(t.contains(w), "{w}: {t}");
        }
        let halves: Vec<Vec<f64>> = cols
            .iter()
            .flat_map(|c| {
                let (p, m) = crate::fit::naive::split_by_sign(c);
                [p, m]
            })
            .collect();
        let six = [
            &halves[0][..],
            &halves[1],
            &halves[2],
            &halves[3],
            &halves[4],
            &halves[5],
        ];
        assert!(check_moving(six)
            .unwrap_err()
            .to_string()
            .contains("is not still"));
        // Files of different lengths are not read as one recording.
        check_split_tumble(["a", "b", "c"], [&cols[0][..2000], &cols[1], &cols[2]]).unwrap();
    }

    #[test]
    fn datasheet_noise_per_sensor() {
        let p = Profile::find("mpu9250").unwrap();
        assert!(
            (datasheet_noise(p, SensorKind::Accel, Some(200.0)).unwrap() - 300e-6 * 10.0).abs()
                < 1e-15
        );
        assert_eq!(datasheet_noise(p, SensorKind::Accel, None), None);
        assert_eq!(datasheet_noise(p, SensorKind::Mag, None), Some(0.6));
        assert!((datasheet_noise(p, SensorKind::Gyro, Some(50.0)).unwrap() - 0.05).abs() < 1e-15);
    }
}
