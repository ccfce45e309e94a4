//! The browser view in a real browser: headless Chromium (Debian's `chromium`) loads the
//! page of a server publishing a simulated tumble that never pointed the field along −z,
//! and the DOM it leaves shows the 100 regions with exactly the empty ones marked, the
//! numbers and the canvas; without the token it gets the 403 page. Without Chromium the
//! test says so and passes, unless `IMUCAL_REQUIRE_BROWSER=1` or `IMUCAL_REQUIRE_SHARED=1`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use imucal::serve::{ServeOptions, Server};
use imucal::sphere;

use crate::support::live_snapshot::live_snapshot;

/// `chromium` on the `PATH`, if any.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("chromium"))
        .find(|p| p.is_file())
}

/// Whether a missing browser fails the test.
fn browser_required() -> bool {
    ["IMUCAL_REQUIRE_BROWSER", "IMUCAL_REQUIRE_SHARED"]
        .iter()
        .any(|v| std::env::var(v).is_ok_and(|v| v == "1"))
}

/// The DOM Chromium leaves after loading `url` (its own profile in `profile`, killed after
/// 30 s). `--timeout` bounds the load: the event stream never ends, so a virtual-time budget
/// (which waits for every fetch) would never run out; the page draws the snapshot it comes
/// with before its load event, so the dump at that event shows it.
fn dump_dom(chromium: &Path, url: &str, profile: &Path) -> String {
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--timeout=5000", "--dump-dom", url])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut out = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut out);
        out
    });
    let deadline = Instant::now() + Duration::from_secs(30);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 30 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().unwrap()
}

/// The value of attribute `name` in the tag text `tag`.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    tag[start..].split('"').next()
}

/// The regions of the coverage drawing: `(region number, class)` of each element whose
/// class starts with `region`.
fn coverage_regions(dom: &str) -> Vec<(usize, String)> {
    let start = dom
        .find("<svg id=\"coverage\"")
        .expect("the coverage drawing");
    let svg = &dom[start..start + dom[start..].find("</svg>").expect("its end")];
    svg.split('<')
        .filter_map(|tag| {
            let class = attribute(tag, "class")?;
            let k = attribute(tag, "data-region")?.parse().ok()?;
            class.starts_with("region").then(|| (k, class.to_string()))
        })
        .collect()
}

#[test]
fn chromium_draws_the_coverage_and_the_numbers_and_gets_403_without_the_token() {
    let Some(chromium) = chromium() else {
        assert!(
            !browser_required(),
            "chromium is not installed and IMUCAL_REQUIRE_BROWSER or IMUCAL_REQUIRE_SHARED is 1"
        );
        eprintln!("skipped: chromium is not installed (Debian: apt-get install chromium)");
        return;
    };
    let min_z = -0.55;
    let snap = live_snapshot(4000, 11, min_z, 42.5);
    // Closed form: a region wholly below the cap can hold no sample, and a uniform tumble
    // of 3000 samples (30 expected per region) leaves no region above it empty.
    for k in 0..sphere::REGIONS {
        let ((z_low, z_high), _) = sphere::region_bounds(k);
        if z_high < min_z {
            assert!(snap.empty.contains(&k), "region {k} below the cap");
        }
        if snap.empty.contains(&k) {
            assert!(z_low < min_z, "region {k} empty above the cap");
        }
    }
    assert!(snap.empty.len() >= 10, "{:?}", snap.empty);

    let server = Server::start(&ServeOptions {
        addr: "127.0.0.1:0".into(),
        allow_remote: false,
    })
    .unwrap();
    server.publish(&snap.json);
    let url = server.url().to_string();
    let without_token = url.split('?').next().unwrap().to_string();
    let dir = std::env::temp_dir().join(format!("imucal-serve-browser-{}", std::process::id()));
    let (page_profile, bare_profile) = (dir.join("page"), dir.join("bare"));
    // The two runs side by side, to keep the wall time to one browser's start.
    let bare = {
        let (chromium, profile) = (chromium.clone(), bare_profile.clone());
        std::thread::spawn(move || dump_dom(&chromium, &without_token, &profile))
    };
    let dom = dump_dom(&chromium, &url, &page_profile);
    let forbidden = bare.join().unwrap();
    server.shutdown();
    let _ = std::fs::remove_dir_all(&dir);

    let regions = coverage_regions(&dom);
    assert_eq!(regions.len(), sphere::REGIONS, "{dom}");
    let mut numbers: Vec<usize> = regions.iter().map(|r| r.0).collect();
    numbers.sort_unstable();
    assert_eq!(numbers, (0..sphere::REGIONS).collect::<Vec<_>>());
    let empty: Vec<usize> = regions
        .iter()
        .filter(|(_, class)| class.split(' ').any(|c| c == "empty"))
        .map(|r| r.0)
        .collect();
    let mut empty_sorted = empty.clone();
    empty_sorted.sort_unstable();
    assert_eq!(empty_sorted, snap.empty, "the regions the page marks empty");
    let filled = regions.iter().filter(|(_, c)| c.contains("filled")).count();
    assert_eq!(filled + empty.len(), sphere::REGIONS);

    assert!(dom.contains("<canvas id=\"view3d\""), "no canvas");
    for text in [
        format!("{} samples", snap.samples),
        format!(
            "{:.1} %",
            100.0 * snap.empty.len() as f64 / sphere::REGIONS as f64
        ),
        format!("{} of 100 regions empty", snap.empty.len()),
        "42.5 s".to_string(),
        "0.84 % of the field".to_string(),
        "turn the board so that its -z side faces the field".to_string(),
        ">collecting<".to_string(),
        "axes to".to_string(),
        "µT".to_string(),
    ] {
        assert!(dom.contains(&text), "{text:?} is not on the page");
    }

    assert!(forbidden.contains("403 Forbidden"), "{forbidden}");
    assert!(!forbidden.contains("coverage"), "{forbidden}");
}
