//! The quick report opens in a real browser (headless Chromium) with every image
//! loaded. In CI a missing browser fails the test; elsewhere the test says it skipped.

mod common;

use common::TempDir;
use std::process::Command;

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| Command::new(b).arg("--version").output().is_ok_and(|o| o.status.success()))
}

#[test]
fn the_quick_report_loads_every_image_in_a_browser() {
    let tmp = TempDir::new("report");
    let dir = tmp.join("report");
    let out =
        Command::new(env!("CARGO_BIN_EXE_vislab")).args(["report", "--quick", "--out"]).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let index = dir.join("index.html");
    let html = std::fs::read_to_string(&index).unwrap();
    assert!(html.contains("\">Online occlusion culling (thesis chapter 4)</h2>"), "the culling section is missing");
    assert!(html.contains("\">The rasterizer on this machine</h2>"), "the rasterizer section is missing");
    let sections = html.matches("<h2 id=\"s").count();
    assert!(sections >= 6, "sections without ids: {sections} with");
    assert_eq!(html.matches("<li><a href=\"#s").count(), sections, "the contents list every section");
    assert!(html.contains("claims reproduced"), "the contents count the claims");
    let bench: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("raster_bench.json")).unwrap()).unwrap();
    let names: Vec<&str> = bench["workloads"].as_array().unwrap().iter().map(|w| w["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["query_hiz_reject", "query_partial", "query_hiz_reject", "query_partial"],
        "one and two threads"
    );
    let Some(browser) = chromium() else {
        assert!(std::env::var_os("CI").is_none(), "CI needs chromium for the browser test (.ci/run installs it)");
        eprintln!("skipped: no chromium on this machine");
        return;
    };
    let profile = dir.join("chromium-profile");
    let flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ];
    let url = format!("file://{}", index.display());
    let dom = Command::new(browser)
        .args(flags)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--virtual-time-budget=10000", "--dump-dom"])
        .arg(&url)
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    let line = dom
        .split("id=\"image-check\">images loaded: ")
        .nth(1)
        .expect("the page's image check did not run")
        .split('<')
        .next()
        .unwrap_or("")
        .to_string();
    let (ok, all) = line.split_once(" of ").expect("image check line");
    let (ok, all): (u32, u32) = (ok.trim().parse().unwrap(), all.trim().parse().unwrap());
    assert!(all >= 20, "too few images on the page: {all}");
    assert_eq!(ok, all, "images that did not load: {}", all - ok);
    let shot = dir.join("screenshot.png");
    let s = Command::new(browser)
        .args(flags)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--window-size=1200,3000"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .unwrap();
    assert!(s.status.success() && std::fs::metadata(&shot).is_ok_and(|m| m.len() > 10_000), "no screenshot");
}
