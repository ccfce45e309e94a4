//! The HTML report: one self-contained file with escaped text and inline SVG figures.

use crate::support::demo_data;
use imucal::plot;
use imucal::report::Report;

/// The figure of a demo turn of 180.7 deg about +Z.
fn turn_figure() -> plot::Figure {
    let (t, a) = demo_data::turn(180.7);
    plot::gyro_turn(
        &[plot::Turn {
            label: "+Z turn",
            axis: 2,
            time_s: &t,
            angle_deg: &a,
        }],
        180.0,
    )
    .unwrap()
}

fn demo() -> Report {
    let fig = turn_figure();
    let mut r = Report::new("Lab <1> & \"friends\"");
    r.paragraph("Recorded at 50 Hz; <script>alert(1)</script> stays text.")
        .section("Gyroscope")
        .params("Turn", &[("scale factor", "1.0039"), ("<k>", "a & b")])
        .figure(&fig, "Turn about +Z")
        .unwrap();
    r.warning("coverage of -Z is thin: rotate about X")
        .code("C", "float b[3] = {0.1f, 0.2f}; // a < b && c > d")
        .section("Empty section");
    r
}

#[test]
fn report_is_one_well_structured_document() {
    let html = demo().to_html();
    assert!(html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">"));
    assert!(html.trim_end().ends_with("</html>"));
    assert_eq!(html.matches("<head>").count(), 1);
    assert_eq!(html.matches("<body>").count(), 1);
    assert_eq!(html.matches("<h1>").count(), 1);
    assert_eq!(html.matches("<section>").count(), 2);
    assert_eq!(html.matches("</section>").count(), 2);
    assert_eq!(html.matches("<figure>").count(), 1);
    assert_eq!(html.matches("<svg ").count(), 1);
    assert_eq!(html.matches("</svg>").count(), 1);
    assert_eq!(html.matches("<table>").count(), 1);
    assert_eq!(html.matches("<tr>").count(), 2);
    assert_eq!(html.matches("class=\"warning\"").count(), 1);
    assert!(html.contains("<meta charset=\"utf-8\">"));
    assert!(html.contains("<style>"));
    // The figure's own text is inside the inline SVG.
    assert!(html.contains(">\nGyroscope turns\n</text>"));
}

#[test]
fn report_has_no_external_references() {
    let html = demo().to_html().to_ascii_lowercase();
    for needle in [
        "http", "src=", "href=", "<script", "<link", "@import", "url(",
    ] {
        assert!(!html.contains(needle), "report contains {needle:?}");
    }
}

#[test]
fn report_text_is_escaped() {
    let html = demo().to_html();
    assert!(html.contains("<title>Lab &lt;1&gt; &amp; &quot;friends&quot;</title>"));
    assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt; stays text."));
    assert!(html.contains("<tr><th>&lt;k&gt;</th><td>a &amp; b</td></tr>"));
    assert!(html.contains("// a &lt; b &amp;&amp; c &gt; d</code></pre>"));
    assert!(html.contains("coverage of -Z is thin: rotate about X"));
    assert_eq!(demo().warnings(), 1);
}

#[test]
fn report_is_written_atomically_and_replaces_the_old_file() {
    let dir = std::env::temp_dir().join(format!("imucal-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("report.html");
    std::fs::write(&path, "old").unwrap();
    let r = demo();
    r.write(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), r.to_html());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "report.html")
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let e = r.write(&dir.join("no/such/dir/report.html")).unwrap_err();
    assert_eq!(
        e.exit_code(),
        2,
        "a missing directory is a bad output path: {e}"
    );
    assert!(e.to_string().contains("no/such/dir does not exist"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn named_figures_verdicts_and_png_images_render_self_contained() {
    use imucal::report::Inline;
    let fig = turn_figure();
    let mut r = Report::new("rich");
    r.figures(
        "Fit",
        vec![(
            "offset <b>".to_string(),
            vec![
                Inline::value("fit.offset.x", "1.25"),
                Inline::text(" & "),
                Inline::value("a\"b", "-3"),
            ],
        )],
    )
    .verdict(
        "good",
        vec![
            Inline::text("std "),
            Inline::value("s", "0.1"),
            Inline::text(" < 1 %"),
        ],
    );
    r.figure_png(&fig, "turn as PNG").unwrap();
    let html = r.to_html();
    assert!(html.contains(
        "<td><span class=\"v\" data-name=\"fit.offset.x\">1.25</span> &amp; <span class=\"v\" data-name=\"a&quot;b\">-3</span></td>"
    ));
    assert!(html.contains("<th>offset &lt;b&gt;</th>"));
    assert!(html.contains(
        "<p class=\"verdict good\">std <span class=\"v\" data-name=\"s\">0.1</span> &lt; 1 %</p>"
    ));
    // The PNG is inline, base64: decoding it gives back the figure's own PNG bytes.
    let b64 = html
        .split("data:image/png;base64,")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let png = fig.to_png().unwrap();
    assert_eq!(b64.len(), png.len().div_ceil(3) * 4);
    assert!(
        b64.starts_with("iVBORw0KGgo"),
        "the PNG signature in base64"
    );
    assert!(!html.contains("http"));
}
