//! The lab's `[multipos]` step: records the joint accelerometer and gyroscope calibration of
//! a multi-position session and its figure. Uses nothing else in `lab/steps/`.

use crate::lab::Lab;
use crate::plot;
use crate::Result;

/// `[multipos]`: records the multi-position calibration (T, K, b of both sensors with their
/// standard errors, the poses and residuals) and its figure. `gravity` is the local gravity
/// in m/s² when the accelerometer was fitted in m/s² (else in g). The verdicts of `imucal
/// multipos` ([`crate::multipos::Multipos::warnings`]: few degrees of freedom, clipped gyro
/// samples inside turns) are the step's warnings, in their words.
pub fn multipos(
    lab: &mut Lab,
    r: &crate::multipos::Multipos,
    acc: &[[f64; 3]],
    acc_t: &[f64],
    gravity: Option<f64>,
) -> Result<()> {
    for w in r.warnings() {
        lab.warn(&w.to_string());
    }
    let (a, g) = (&r.accel, &r.gyro);
    lab.value("multipos.poses", r.poses.len());
    lab.value("multipos.accel.T", serde_json::json!(a.t));
    lab.value3("multipos.accel.K", a.k);
    lab.value3("multipos.accel.K_std", a.k_se);
    lab.value3("multipos.accel.b_lsb", a.b);
    lab.value3("multipos.accel.b_std_lsb", a.b_se);
    lab.value("multipos.accel.residual_rms", a.residual_rms);
    lab.value("multipos.gyro.T", serde_json::json!(g.t));
    lab.value("multipos.gyro.T_std", serde_json::json!(g.t_se));
    lab.value3("multipos.gyro.K_rad_s", g.k);
    lab.value3("multipos.gyro.K_std_rad_s", g.k_se);
    lab.value3("multipos.gyro.b_lsb", g.b);
    lab.value("multipos.gyro.residual_rms", g.residual_rms);
    let m = a.matrix();
    let norm: Vec<f64> = acc
        .iter()
        .map(|v| {
            use crate::core::mat3;
            mat3::norm(mat3::mul_vec(&m, mat3::sub(*v, a.b)))
        })
        .collect();
    let iv: Vec<[f64; 2]> = r.poses.iter().map(|p| [p.start_s, p.end_s]).collect();
    let res: Vec<f64> = r.poses.iter().map(|p| p.acc_residual).collect();
    let gres: Vec<f64> = r.motions.iter().map(|m| m.residual_deg).collect();
    let fig = plot::multipos(&plot::MultiposPlot {
        time_s: acc_t,
        acc_norm: &norm,
        intervals: &iv,
        acc_residual: &res,
        acc_unit: if gravity.is_some() { "m/s^2" } else { "g" },
        gravity: gravity.unwrap_or(1.0),
        gyro_residual_deg: &gres,
    })?;
    lab.figures.push(("multipos".into(), fig));
    Ok(())
}
