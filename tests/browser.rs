//! Opens the paper report, the zero atlas and the robustness report in a real headless browser (Debian's chromium): the page loads
//! without errors and every figure is displayed.
//!
//! Needs chromium (`.ci/run` installs it). Without it the test says so and passes, unless
//! `BAUV_REQUIRE_BROWSER` is set, as CI sets it, in which case a missing browser fails.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BAUV_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .iter()
    .map(PathBuf::from)
    .find(|p| p.exists())
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(tag[start..start + tag[start..].find('"')?].to_string())
}

#[test]
fn paper_report_renders_every_figure_in_chromium() {
    check_report("paper.json");
}

#[test]
fn zero_atlas_renders_every_figure_in_chromium() {
    check_report("zero-atlas.json");
}

#[test]
fn robustness_report_renders_every_figure_in_chromium() {
    check_report("robustness.json");
}

fn check_report(study_file: &str) {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("BAUV_REQUIRE_BROWSER").is_none(),
            "BAUV_REQUIRE_BROWSER is set but no chromium was found"
        );
        eprintln!("skipped: no chromium (set BAUV_CHROMIUM or install Debian's chromium)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let study = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(study_file);
    let status = common::bauv_command(&[
        "report",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .status()
    .unwrap();
    assert!(status.success());
    let svgs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    let profile = dir.path().join("profile");
    let url = format!("file://{}", out.join("index.html").display());
    let output = Command::new("timeout")
        .arg("120")
        .arg(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--allow-file-access-from-files",
            "--virtual-time-budget=15000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("run chromium");
    assert!(
        output.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let dom = String::from_utf8_lossy(&output.stdout);
    let body = dom
        .find("<body")
        .map(|i| &dom[i..i + dom[i..].find('>').unwrap()])
        .expect("a <body> in the rendered page");
    assert_eq!(
        attribute(body, "data-page-error"),
        None,
        "page error: {body}"
    );
    let expected: usize = attribute(body, "data-figures-expected")
        .unwrap()
        .parse()
        .unwrap();
    let total: usize = attribute(body, "data-figures-total")
        .expect("the load handler ran")
        .parse()
        .unwrap();
    let loaded: usize = attribute(body, "data-figures-loaded")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(expected, svgs, "figures on the page vs SVG files");
    assert_eq!(total, expected, "{body}");
    assert_eq!(
        loaded, expected,
        "{} of {expected} figures displayed",
        loaded
    );
}
