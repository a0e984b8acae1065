//! `flexarm serve` in a real headless Chromium (issue 15 §4): the binary's
//! page loads its scripts, fetches the controllers and the history from the
//! API, renders a run started through the API in its history table and
//! plots it. (The page's workings, clicked through, are
//! crates/flexarm-web/tests/browser.rs.) `.ci/run` installs Debian's chromium and sets
//! FLEXARM_REQUIRE_BROWSER=1, so there a missing browser fails the test;
//! elsewhere it is skipped, saying so.

mod common;

use common::{http, scratch_dir, serve};
use std::process::Command;

const CHROMIUM: &str = "/usr/bin/chromium";

#[test]
fn the_page_lists_a_run_in_a_real_browser() {
    if !std::path::Path::new(CHROMIUM).exists() {
        assert!(
            std::env::var_os("FLEXARM_REQUIRE_BROWSER").is_none(),
            "{CHROMIUM} is missing: apt-get install chromium"
        );
        eprintln!("skipped: no {CHROMIUM} (.ci/run installs it)");
        return;
    }
    let dir = scratch_dir("browser");
    let (mut server, address) = serve(&dir.join("data"));
    let (status, body) = http(
        &address,
        "POST",
        "/api/runs",
        r#"{"controller": "mrac", "duration_s": 1.5}"#,
    );
    assert_eq!(status, 201, "{body}");
    let dom = Command::new(CHROMIUM)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("http://{address}/"))
        .output()
        .unwrap();
    server.kill().unwrap();
    server.wait().unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    // The controllers came from the API, and the run is in the history table.
    assert!(dom.contains("<option>gs-lqr</option>"), "{dom}");
    assert!(
        dom.contains(
            r#"<td>1</td><td class="l">mrac</td><td class="l">tracking</td><td class="l">finished</td>"#
        ),
        "{dom}"
    );
    // The scripts ran to the end, and the newest run is shown: its plots
    // (uPlot, from the binary), its measures.
    assert!(dom.contains(r#"data-ready="yes""#), "{dom}");
    assert!(dom.contains("run 1: mrac, tracking, finished"), "{dom}");
    assert!(dom.matches(r#"class="uplot"#).count() >= 3, "{dom}");
    std::fs::remove_dir_all(&dir).unwrap();
}
