//! The lab's `[ellipse]` step: the 2-D ellipse fit, its table, figure and verdict. Its
//! neighbours in `lab/steps/` are the other steps; it uses only `verdict.rs` below them.

use crate::fit::ellipse::{fit_ellipse, EllipseFit, EllipseMethod};
use crate::lab::Lab;
use crate::plot;
use crate::report::Inline;
use crate::Result;

use super::verdict::{verdict_on, Limits};

/// The 2-D ellipse fit of `points` (units `unit`) to a circle of `radius`, by `method`.
pub fn ellipse(
    lab: &mut Lab,
    points: &[[f64; 2]],
    radius: f64,
    unit: &str,
    method: EllipseMethod,
) -> Result<EllipseFit> {
    let fit = fit_ellipse(points, radius, method)?;
    lab.value("ellipse.method", fit.method);
    let rows = vec![
        (
            "centre x0, y0".to_string(),
            vec![
                lab.fig("ellipse.x0", fit.x0),
                Inline::text(", "),
                lab.fig("ellipse.y0", fit.y0),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "semi-axes a, b".to_string(),
            vec![
                lab.fig("ellipse.a", fit.a * fit.radius),
                Inline::text(", "),
                lab.fig("ellipse.b", fit.b * fit.radius),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "angle of a from x".to_string(),
            vec![
                lab.fig("ellipse.angle_deg", fit.angle_deg),
                Inline::text(" deg"),
            ],
        ),
        (
            "circle radius R".to_string(),
            vec![
                lab.fig("ellipse.radius", fit.radius),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "samples".to_string(),
            vec![lab.fig("ellipse.samples", fit.samples as f64)],
        ),
        (
            "norm before".to_string(),
            vec![
                lab.fig("ellipse.norm_before.mean", fit.norm_before.mean),
                Inline::text(" ± "),
                lab.fig("ellipse.norm_before.std", fit.norm_before.std),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "norm after".to_string(),
            vec![
                lab.fig("ellipse.norm_after.mean", fit.norm_after.mean),
                Inline::text(" ± "),
                lab.fig("ellipse.norm_after.std", fit.norm_after.std),
                Inline::text(&format!(" {unit}")),
            ],
        ),
    ];
    let rel = 100.0 * fit.norm_after.std / fit.norm_after.mean;
    if let Some(w) = fit.radius_warning() {
        lab.warn(&w.to_string());
    }
    let corrected = fit.correct_all(points);
    let fig = plot::ellipse_2d(&plot::EllipsePlot {
        raw: points,
        corrected: &corrected,
        fit: plot::Ellipse2 {
            center: [fit.x0, fit.y0],
            matrix: fit.matrix,
            radius: fit.radius,
        },
        unit,
    })?;
    lab.report.section("2-D ellipse");
    let caption = match method {
        EllipseMethod::Lab => "Fitted ellipse (axis-aligned, the lab's linear least squares)",
        EllipseMethod::General => "Fitted ellipse (general conic, direct least squares)",
        EllipseMethod::Course { .. } => "Fitted ellipse (the course's iterative method)",
    };
    lab.report.figures(caption, rows);
    let name = "ellipse.norm_after.rel_std_percent";
    verdict_on(
        lab,
        name,
        rel,
        "Corrected radius std ",
        " % of its mean",
        Limits {
            good: 1.0,
            fair: 5.0,
            unit: " %",
            advice: "the points may not lie on one ellipse",
        },
    );
    lab.figure(
        "ellipse",
        fig,
        false,
        "Raw and corrected points, fitted ellipse and circle.",
    )?;
    Ok(fit)
}
