//! The page and everything it loads, inside the binary (no network, works offline): the
//! HTML, its script and style sheet, and the sphere's regions as JSON, made from
//! [`crate::sphere`] so that the page draws the regions the library counts.

use crate::sphere;

/// The page; `{{TOKEN}}` stands for the session's token in its links, `{{INITIAL}}` for
/// what it shows at once (the regions and the newest snapshot).
const PAGE_HTML: &str = include_str!("assets/index.html");
/// The page's script (hand-written, no framework).
pub(crate) const APP_JS: &str = include_str!("assets/app.js");
/// The page's style sheet.
pub(crate) const STYLE_CSS: &str = include_str!("assets/style.css");

/// The content types of the assets.
pub(crate) const HTML: &str = "text/html; charset=utf-8";
/// JavaScript.
pub(crate) const JS: &str = "text/javascript; charset=utf-8";
/// CSS.
pub(crate) const CSS: &str = "text/css; charset=utf-8";
/// JSON.
pub(crate) const JSON: &str = "application/json";

/// Every path the server answers (others are 404).
pub(crate) const PATHS: [&str; 7] = [
    "/",
    "/app.js",
    "/style.css",
    "/regions.json",
    "/events",
    "/stop",
    "/save",
];

/// The page with its links carrying `token` (32 hex digits, so nothing to escape) and, in
/// a JSON data block, `{"regions": [...], "snapshot": ... | null}`: the [`regions_json`]
/// and the newest snapshot `snapshot` (JSON text), so that the page draws the session as
/// soon as it loads, before its event stream opens.
pub(crate) fn page(token: &str, snapshot: Option<&str>) -> String {
    let initial = format!(
        "{{\"regions\":{},\"snapshot\":{}}}",
        regions_json(),
        snapshot.unwrap_or("null")
    );
    PAGE_HTML
        .replace("{{TOKEN}}", token)
        .replace("{{INITIAL}}", &script_safe(&initial))
}

/// JSON text made safe inside an HTML `<script>` element: `<`, `>` and `&` (which in JSON
/// occur only inside strings) as `\u` escapes, so that no `</script>` or `<!--` can end it.
fn script_safe(json: &str) -> String {
    json.replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

/// The [`sphere::REGIONS`] equal-area regions, in [`sphere::region`]'s numbering, as JSON:
/// `[{"z": [low, high], "lon_deg": [from, to]}, ...]`, `z` the direction's component along
/// the sensor's z axis and `lon_deg` the longitude `atan2(y, x)` in degrees
/// ([`sphere::region_bounds`]).
pub(crate) fn regions_json() -> String {
    let regions: Vec<serde_json::Value> = (0..sphere::REGIONS)
        .map(|k| {
            let ((z0, z1), (a, b)) = sphere::region_bounds(k);
            serde_json::json!({"z": [z0, z1], "lon_deg": [a, b]})
        })
        .collect();
    serde_json::Value::Array(regions).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_regions_json_has_every_region_with_its_bounds() {
        let v: serde_json::Value = serde_json::from_str(&regions_json()).unwrap();
        let regions = v.as_array().unwrap();
        assert_eq!(regions.len(), sphere::REGIONS);
        // The centre of each region's bounds lies in that region.
        for (k, r) in regions.iter().enumerate() {
            let z = (r["z"][0].as_f64().unwrap() + r["z"][1].as_f64().unwrap()) / 2.0;
            let lon = (r["lon_deg"][0].as_f64().unwrap() + r["lon_deg"][1].as_f64().unwrap()) / 2.0;
            let (s, c) = lon.to_radians().sin_cos();
            let rho = (1.0 - z * z).sqrt();
            assert_eq!(sphere::region([rho * c, rho * s, z]), k, "region {k}");
        }
    }

    #[test]
    fn the_page_carries_the_newest_snapshot_safely_inside() {
        let snap = serde_json::json!({"advice": "</script><script>alert(1)</script> & <!--"});
        let p = page("00ff", Some(&snap.to_string()));
        assert!(
            !p.contains("alert(1)</script>") && !p.contains("<!--"),
            "{p}"
        );
        let start = p.find("type=\"application/json\">").unwrap() + 24;
        let end = start + p[start..].find("</script>").unwrap();
        let initial: serde_json::Value = serde_json::from_str(&p[start..end]).unwrap();
        assert_eq!(initial["snapshot"], snap);
        assert_eq!(
            initial["regions"].as_array().unwrap().len(),
            sphere::REGIONS
        );
        let empty = page("00ff", None);
        assert!(empty.contains(r#""snapshot":null}</script>"#), "{empty}");
    }

    #[test]
    fn the_page_links_carry_the_token_and_load_nothing_from_elsewhere() {
        let p = page("00ff", None);
        assert!(!p.contains("{{TOKEN}}") && !p.contains("{{INITIAL}}"));
        assert!(p.contains("app.js?token=00ff"), "{p}");
        // The SVG namespace is a name, not a download.
        for a in [PAGE_HTML, APP_JS, STYLE_CSS] {
            let a = a.replace("http://www.w3.org/2000/svg", "");
            assert!(!a.contains("http://") && !a.contains("https://"), "{a}");
            assert!(!a.contains("//cdn") && !a.contains("@import"), "{a}");
        }
    }
}
