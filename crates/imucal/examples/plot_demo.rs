//! Writes every figure (PNG and SVG) and a demo HTML report from synthetic data.
//!
//! ```text
//! cargo run -p imucal --example plot_demo -- /tmp/plots
//! ```

#[path = "../tests/support/demo_data.rs"]
mod demo_data;

use std::path::PathBuf;

use imucal::plot::{self, Figure};
use imucal::report::Report;

fn figures() -> imucal::Result<Vec<(&'static str, Figure)>> {
    let (raw, cor, fit) = demo_data::ellipse();
    let ellipse = plot::ellipse_2d(&plot::EllipsePlot {
        raw: &raw,
        corrected: &cor,
        fit,
        unit: "µT",
    })?;

    let positions = [
        ("+X up", [0.998, 0.004, -0.003]),
        ("−X up", [-1.002, -0.002, 0.006]),
        ("+Y up", [0.003, 1.001, 0.002]),
        ("−Y up", [-0.001, -0.999, -0.004]),
        ("+Z up", [0.005, -0.003, 1.003]),
        ("−Z up", [-0.004, 0.002, -0.997]),
    ];
    let naive = plot::naive(&plot::NaivePlot {
        scale: [1.021, 0.984, 1.012],
        ideal_scale: Some(1.0),
        scale_unit: "1",
        null_shift: [0.031, -0.018, 0.052],
        null_unit: "g",
        positions: &positions,
        reference: 1.0,
        unit: "g",
    })?;

    let tb = demo_data::tumble();
    let tumble = plot::tumble(&plot::TumblePlot {
        raw: &tb.raw,
        naive: Some(&tb.naive),
        corrected: &tb.ls,
        fit: tb.fit,
        unit: "g",
    })?;

    let (t, rate, angle) = demo_data::drift();
    let drift = plot::gyro_drift(&plot::DriftPlot {
        time_s: &t,
        rate_dps: &rate,
        angle_deg: &angle,
    })?;

    let turns: Vec<(String, demo_data::Trace)> = [("+X", 181.2), ("−X", -179.1), ("+Z", 180.4)]
        .iter()
        .map(|(l, a)| (format!("{l} turn"), demo_data::turn(*a)))
        .collect();
    let turn_refs: Vec<plot::Turn> = turns
        .iter()
        .map(|(l, (t, a))| plot::Turn {
            label: l,
            axis: if l.contains('Z') { 2 } else { 0 },
            time_s: t,
            angle_deg: a,
        })
        .collect();
    let turn = plot::gyro_turn(&turn_refs, 180.0)?;

    let curves = [
        demo_data::allan(0.012, 0.002, 0.0004),
        demo_data::allan(0.010, 0.003, 0.0003),
        demo_data::allan(0.014, 0.0025, 0.0005),
    ];
    let names = ["gyro x", "gyro y", "gyro z"];
    let axes: Vec<plot::AllanAxis> = curves
        .iter()
        .zip(names)
        .map(|(c, label)| plot::AllanAxis {
            label,
            tau_s: &c.0,
            deviation: &c.1,
            lo: &c.2,
            hi: &c.3,
        })
        .collect();
    let lines = [
        plot::NoiseLine {
            label: "N/√τ (x)",
            slope: -0.5,
            at_1s: 0.012,
            axis: 0,
        },
        plot::NoiseLine {
            label: "0.664 B (x)",
            slope: 0.0,
            at_1s: 0.664 * 0.002,
            axis: 0,
        },
        plot::NoiseLine {
            label: "K √(τ/3) (x)",
            slope: 0.5,
            at_1s: 0.0004 / 3f64.sqrt(),
            axis: 0,
        },
    ];
    let points = [
        plot::ReadPoint {
            label: "N = 0.012 deg/√s",
            tau_s: 1.0,
            deviation: 0.012,
        },
        plot::ReadPoint {
            label: "B = 0.002 deg/s",
            tau_s: 60.0,
            deviation: 0.664 * 0.002,
        },
        plot::ReadPoint {
            label: "K = 0.0004 deg/s/√s",
            tau_s: 3.0,
            deviation: 0.0004,
        },
    ];
    let allan = plot::allan(&plot::AllanPlot {
        axes: &axes,
        lines: &lines,
        points: &points,
        unit: "deg/s",
    })?;
    Ok(vec![
        ("ellipse", ellipse),
        ("naive", naive),
        ("tumble", tumble),
        ("drift", drift),
        ("turn", turn),
        ("allan", allan),
    ])
}

fn main() -> imucal::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "plots".into()));
    std::fs::create_dir_all(&dir).map_err(|e| imucal::Error::io(&dir, e))?;
    let figs = figures()?;
    for (name, fig) in &figs {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{name}.{ext}"));
            let start = std::time::Instant::now();
            fig.save(&path)?;
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            eprintln!(
                "{} ({} bytes, {:.0} ms)",
                path.display(),
                size,
                start.elapsed().as_secs_f64() * 1e3
            );
        }
    }
    let mut report = Report::new("imucal demo report <synthetic data>");
    report
        .paragraph(
            "Every figure of the plot library, drawn from synthetic data with known truth. \
             Text such as <b>this</b> & \"that\" is escaped.",
        )
        .section("Accelerometer, six positions")
        .params(
            "Naive calibration",
            &[
                ("scale x, y, z", "1.021, 0.984, 1.012"),
                ("null shift x, y, z", "0.031, -0.018, 0.052 g"),
            ],
        )
        .warning("coverage of -Z is thin: rotate about X");
    let captions = [
        (
            "ellipse",
            "Magnetometer turned flat: raw and corrected, with the fit.",
        ),
        (
            "naive",
            "Scale, null shift and the calibrated value of every position.",
        ),
        (
            "tumble",
            "Tumble: projections, 3-D view, norms and the norm error.",
        ),
        ("drift", "One hour at 50 Hz (decimated per pixel column)."),
        ("turn", "Integrated turns against the 180-degree target."),
        (
            "allan",
            "Allan deviation with confidence bars and noise lines.",
        ),
    ];
    for ((name, fig), (_, caption)) in figs.iter().zip(captions) {
        if *name == "ellipse" {
            report.section("Figures");
        }
        report.figure(fig, caption)?;
    }
    report.section("Export").code(
        "C",
        "static const float ACC_BIAS[3] = {0.031f, -0.018f, 0.052f}; /* g */",
    );
    let path = dir.join("report.html");
    report.write(&path)?;
    eprintln!("{}", path.display());
    Ok(())
}
