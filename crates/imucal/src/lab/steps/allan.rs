//! The lab's `[allan]` step: the Allan deviation of a long still gyro log, its noise terms
//! (N, B, K), the figure and the verdict on the angle random walk against the datasheet.
//! Uses `verdict.rs` below it in `lab/steps/`; the other gyro steps are `gyro.rs`.

use crate::gyro::still;
use crate::lab::Lab;
use crate::plot;
use crate::profile::Profile;
use crate::report::Inline;
use crate::warning::Warning;
use crate::{allan, Result};

use super::verdict::{judged, rating, AXES};

/// Allan deviation of a still gyro log (deg/s at `rate_hz`), with its noise parameters;
/// `profile` gives the datasheet noise density the angle random walk is judged against.
/// Returns `(arw, bias instability, rrw)` per axis in (deg/s)/√Hz, deg/s, (deg/s)·√Hz
/// (NaN where a term could not be read). The log is judged still first, as `imucal allan`
/// judges it ([`allan::still::check_still`]: a trend or motion is a warning naming the axis
/// and the test).
pub fn allan(
    lab: &mut Lab,
    rate: &[[f64; 3]],
    rate_hz: f64,
    profile: Option<&Profile>,
) -> Result<[[f64; 3]; 3]> {
    let columns: Vec<Vec<f64>> = (0..3)
        .map(|k| rate.iter().map(|v| v[k]).collect())
        .collect();
    let mut opts = allan::Options::new(1.0 / rate_hz);
    opts.unit = allan::RateUnit::DegPerS;
    for (c, axis) in columns.iter().zip(AXES) {
        for w in allan::still::check_still(c, opts.tau0, axis, opts.unit.name()) {
            lab.warn(&w.to_string());
        }
    }
    let res = allan::analyse(columns, &opts, &|| {})?;
    let mut params = [[f64::NAN; 3]; 3];
    let mut units = ["", "", ""].map(String::from);
    for (a, ax) in res.axes.iter().enumerate() {
        let Some(noise) = &ax.noise else { continue };
        for (j, p) in [&noise.arw, &noise.bias_instability, &noise.rrw]
            .into_iter()
            .enumerate()
        {
            if let Some(p) = p {
                params[j][a] = p.value;
                units[j].clone_from(&p.unit);
            }
        }
    }
    lab.value("allan.tau_s", res.tau.clone());
    for (a, ax) in res.axes.iter().enumerate() {
        lab.value(&format!("allan.dev.{}", AXES[a]), ax.dev.clone());
    }
    let mut rows = Vec::new();
    for (j, (name, label)) in [
        ("arw", "angle random walk N"),
        ("bias_instability", "bias instability B"),
        ("rrw", "rate random walk K"),
    ]
    .into_iter()
    .enumerate()
    {
        let unit = if units[j].is_empty() {
            "(not read)".to_string()
        } else {
            units[j].clone()
        };
        rows.push((
            label.to_string(),
            lab.fig3(&format!("allan.noise.{name}"), params[j], &unit),
        ));
    }
    let fig = plot::allan_of(&res, &["gyro x", "gyro y", "gyro z"], "deg/s")?;
    lab.report.section("Allan deviation");
    lab.report.figures("Noise parameters per axis", rows);
    let worst = params[0]
        .iter()
        .fold(0.0f64, |m, x| if x.is_finite() { m.max(*x) } else { m });
    match profile {
        Some(p) if p.gyro_noise_dps_per_rthz > 0.0 && worst > 0.0 => {
            let ratio = worst / p.gyro_noise_dps_per_rthz;
            if ratio > still::NOISE_LIMIT {
                let w = Warning::ArwAboveDatasheet {
                    arw: worst,
                    ratio,
                    profile: p.name.to_string(),
                    datasheet: p.gyro_noise_dps_per_rthz,
                };
                lab.warn(&w.to_string());
            }
            let name = "allan.noise.arw_datasheet_ratio";
            let (good, fair) = rating(ratio, 2.0, still::NOISE_LIMIT);
            let sentence = vec![
                Inline::text("Largest angle random walk "),
                lab.named(&format!(
                    "allan.noise.arw.{}",
                    AXES[params[0].iter().position(|x| *x == worst).unwrap_or(0)]
                )),
                Inline::text(" (deg/s)/√Hz, "),
                lab.fig(name, ratio),
                Inline::text(&format!(
                    " times the datasheet's{}",
                    judged(
                        ratio,
                        2.0,
                        still::NOISE_LIMIT,
                        "x",
                        "check the profile or scale, or vibration during the log"
                    )
                )),
            ];
            lab.verdict(name, good, fair, sentence);
        }
        _ => {
            let read = params.iter().flatten().filter(|x| x.is_finite()).count();
            let name = "allan.noise.terms_read";
            let sentence = vec![
                lab.fig(name, read as f64),
                Inline::text(&format!(
                    " of 9 noise terms could be read from the curves{}",
                    if read >= 6 {
                        ": good (at least 6)"
                    } else {
                        ": check (fewer than 6); a longer still log shows more of the curve"
                    }
                )),
            ];
            lab.verdict(name, read >= 6, read >= 3, sentence);
        }
    }
    lab.figure(
        "allan",
        fig,
        false,
        "Overlapping Allan deviation per axis (x red, y green, z blue) with confidence bars, \
         the fitted N (dashed) and K (dotted) lines and the N, B, K read points.",
    )?;
    Ok(params)
}
