//! The operator's page in a real headless Chromium (issue 15 §4): the page
//! served by `flexarm serve` loads, fetches the controllers and the history
//! from the API, renders a run started through the API in its history
//! table and plots its joint angles from its frames. `.ci/run` installs Debian's chromium and sets
//! FLEXARM_REQUIRE_BROWSER=1, so there a missing browser fails the test;
//! elsewhere it is skipped, saying so.

mod common;

use common::scratch_dir;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};

const CHROMIUM: &str = "/usr/bin/chromium";

/// A POST of `body` to `path` on `address` over a plain HTTP/1.1 connection; the response body.
fn post(address: &str, path: &str, body: &str) -> String {
    let mut stream = TcpStream::connect(address).unwrap();
    write!(
        stream,
        "POST {path} HTTP/1.1\r\nHost: {address}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut response = String::new();
    stream.read_to_string(&mut response).unwrap();
    assert!(response.starts_with("HTTP/1.1 201"), "{response}");
    response
}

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
    let mut server = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args([
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--data",
            dir.join("data").to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .split_whitespace()
        .nth(1)
        .and_then(|url| url.strip_prefix("http://"))
        .unwrap_or_else(|| panic!("{line:?}"))
        .to_string();
    post(
        &address,
        "/api/runs",
        r#"{"controller": "mrac", "duration_s": 1.5}"#,
    );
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
        dom.contains("<td>1</td><td>mrac</td><td>tracking</td><td>finished</td>"),
        "{dom}"
    );
    // The newest run's joint angles plotted from its frames: 3 measured, 3 desired.
    // (The rendered lines have their colours; the script's template has none.)
    assert_eq!(dom.matches(r##"<polyline fill="none" stroke="#"##).count(), 6);
    std::fs::remove_dir_all(&dir).unwrap();
}
