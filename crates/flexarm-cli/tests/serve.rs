//! `flexarm serve` killed mid-run (issue 15 §2): the runs it committed are
//! all there when it starts again, whole, and the run it was doing when it
//! died is not there at all (a run is committed whole or not at all).

mod common;
use common::{http, scratch_dir, serve};

#[test]
fn a_killed_server_keeps_every_committed_run_and_no_half_run() {
    let dir = scratch_dir("serve-killed");
    let data = dir.join("data");
    let (mut server, address) = serve(&data);
    let (status, body) = http(
        &address,
        "POST",
        "/api/runs",
        r#"{"controller": "pd", "duration_s": 1.0}"#,
    );
    assert_eq!(status, 201, "{body}");
    // A long live run, killed with the server (SIGKILL: no shutdown) while it goes.
    let (status, body) = http(
        &address,
        "POST",
        "/api/live",
        r#"{"controller": "pd", "duration_s": 30}"#,
    );
    assert_eq!(status, 202, "{body}");
    std::thread::sleep(std::time::Duration::from_millis(500));
    server.kill().unwrap();
    server.wait().unwrap();
    let (mut server, address) = serve(&data);
    let (status, list) = http(&address, "GET", "/api/runs", "");
    assert_eq!(status, 200, "{list}");
    let runs: serde_json::Value = serde_json::from_str(&list).unwrap();
    assert_eq!(runs.as_array().unwrap().len(), 1, "{runs}");
    assert_eq!(runs[0]["controller"], "pd");
    let (_, csv) = http(&address, "GET", "/api/runs/1/frames.csv", "");
    // 1 s at PD's 5 kHz and the stopping cycle, after the header.
    assert_eq!(csv.lines().filter(|l| !l.starts_with('#')).count(), 1 + 5001);
    server.kill().unwrap();
    server.wait().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Ctrl-C (SIGINT) while a live run goes: the server presses its E-stop,
/// stores what it did and exits; started again, the run is there, stopped
/// by the E-stop, with every frame up to the stop.
#[test]
fn an_interrupted_server_estops_and_keeps_its_live_run() {
    let dir = scratch_dir("serve-interrupted");
    let data = dir.join("data");
    let (mut server, address) = serve(&data);
    let (status, body) = http(
        &address,
        "POST",
        "/api/live",
        r#"{"controller": "pd", "duration_s": 30}"#,
    );
    assert_eq!(status, 202, "{body}");
    std::thread::sleep(std::time::Duration::from_millis(500));
    let interrupted = std::process::Command::new("kill")
        .args(["-INT", &server.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    // It exits on its own, well before the run's 30 s.
    let started = std::time::Instant::now();
    let exit = loop {
        if let Some(exit) = server.try_wait().unwrap() {
            break exit;
        }
        assert!(started.elapsed().as_secs() < 20, "the server did not stop");
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert!(exit.success(), "{exit:?}");
    let (mut server, address) = serve(&data);
    let (_, list) = http(&address, "GET", "/api/runs", "");
    let runs: serde_json::Value = serde_json::from_str(&list).unwrap();
    assert_eq!(runs.as_array().unwrap().len(), 1, "{runs}");
    let (_, run) = http(&address, "GET", "/api/runs/1", "");
    let run: serde_json::Value = serde_json::from_str(&run).unwrap();
    assert_eq!(run["outcome"]["faults"][0]["cause"]["kind"], "emergency-stop");
    let cycles = run["outcome"]["cycles"].as_u64().unwrap();
    assert!(cycles > 0 && cycles < 30 * 5000, "{cycles}");
    let (_, csv) = http(&address, "GET", "/api/runs/1/frames.csv", "");
    assert_eq!(
        csv.lines().filter(|l| !l.starts_with('#')).count() as u64,
        1 + cycles
    );
    server.kill().unwrap();
    server.wait().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
