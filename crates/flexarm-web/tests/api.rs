//! The API end to end through the router (issue 15 §4): a run is started,
//! listed, opened and its frames read; bad requests are refused naming the
//! field; two runs at once both land; the history survives a reopen.

use axum::http::StatusCode;
use flexarm_web::api::router;
use flexarm_web::store::RunStore;
use std::sync::Arc;

mod common;
use common::{call, json, scratch, state};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_is_started_listed_opened_and_its_frames_read() {
    let dir = scratch("run");
    let s = state(&dir);
    let (status, page) = call(&s, "GET", "/", "").await;
    assert_eq!(status, StatusCode::OK);
    assert!(page.contains("/static/app.js"));
    let (status, script) = call(&s, "GET", "/static/app.js", "").await;
    assert_eq!(status, StatusCode::OK);
    assert!(script.contains("/api/runs"));
    let request = r#"{"controller": "gs-lqr", "duration_s": 2.0,
        "fault": {"at_time_s": 1.2, "fault": {"kind": "accelerometer-dead", "channel": 3}}}"#;
    let (status, body) = call(&s, "POST", "/api/runs", request).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let run = json(&body);
    let id = run["id"].as_i64().unwrap();
    assert_eq!(run["controller"], "gs-lqr");
    assert_eq!(run["ending"], "finished");
    // The dead sensor was detected and the fallback took over, as in `flexarm run`.
    assert_eq!(run["outcome"]["faults"][0]["cause"]["kind"], "accelerometer-dead");
    assert!(run["outcome"]["fallback_from_cycle"].as_u64().is_some());
    // Table 11.2's measures, a missing one null with its reason.
    let measures = run["measures"].as_array().unwrap();
    assert!(
        measures
            .iter()
            .any(|m| m["key"] == "theta1_ss_deg" && m["value"].is_number())
    );
    assert!(
        measures
            .iter()
            .all(|m| m["value"].is_number() || m["note"].is_string())
    );
    let (status, list) = call(&s, "GET", "/api/runs", "").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(json(&list)[0]["id"], id);
    let (status, opened) = call(&s, "GET", &format!("/api/runs/{id}"), "").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(json(&opened)["request"]["controller"], "gs-lqr");
    let (status, csv) = call(&s, "GET", &format!("/api/runs/{id}/frames.csv"), "").await;
    assert_eq!(status, StatusCode::OK);
    // 2 s at 1 kHz and the stopping cycle, after the header.
    assert_eq!(csv.lines().count(), 1 + 2001);
    // The history outlives the server: reopened, the run is there.
    drop(s);
    let reopened = RunStore::open(&dir).unwrap();
    assert_eq!(reopened.get(id).unwrap().unwrap().controller, "gs-lqr");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_requests_are_refused_naming_the_field() {
    let dir = scratch("bad");
    let s = state(&dir);
    for (method, uri, body, status, field) in [
        ("POST", "/api/runs", r#"{"controller": "pid"}"#, 400, "controller"),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "duration_s": -1}"#,
            400,
            "duration_s",
        ),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "duration_s": 1e9}"#,
            400,
            "duration_s",
        ),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "payload_delta_kg": 99}"#,
            400,
            "payload_delta_kg",
        ),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "speed": 3}"#,
            400,
            "body",
        ),
        ("POST", "/api/runs", "not json", 400, "body"),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "fault": {"at_time_s": 1, "fault": {"kind": "accelerometer-dead", "channel": 9}}}"#,
            400,
            "fault",
        ),
        ("GET", "/api/runs?limit=0", "", 400, "limit"),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "duration_s": 1e-9}"#,
            400,
            "duration_s",
        ),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "fault": {"at_time_s": -5, "fault": {"kind": "encoder-cable", "joint": 0}}}"#,
            400,
            "fault",
        ),
        (
            "POST",
            "/api/runs",
            r#"{"controller": "pd", "fault": {"at_time_s": 1, "fault": {"kind": "accelerometer-noisy", "channel": 0, "std_m_s2": -3}}}"#,
            400,
            "fault",
        ),
        ("GET", "/api/runs/abc", "", 400, "id"),
        ("GET", "/api/runs/abc/frames.csv", "", 400, "id"),
        ("POST", "/api/live/abc/estop", "", 400, "id"),
        ("GET", "/api/runs?colour=red", "", 400, "query"),
    ] {
        let (got, text) = call(&s, method, uri, body).await;
        assert_eq!(got.as_u16(), status, "{uri} {body}: {text}");
        assert_eq!(json(&text)["field"], field, "{uri} {body}: {text}");
    }
    let (got, text) = call(&s, "GET", "/api/runs/42", "").await;
    assert_eq!(got, StatusCode::NOT_FOUND, "{text}");
    assert!(
        RunStore::open(&dir)
            .unwrap()
            .list(&flexarm_web::store::RunFilter::default(), 10)
            .unwrap()
            .is_empty()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_runs_at_once_both_land() {
    let dir = scratch("two");
    let s = state(&dir);
    let body = r#"{"controller": "pd", "duration_s": 1.0}"#;
    let (a, b) = tokio::join!(
        call(&s, "POST", "/api/runs", body),
        call(&s, "POST", "/api/runs", body)
    );
    assert_eq!(
        (a.0, b.0),
        (StatusCode::CREATED, StatusCode::CREATED),
        "{} {}",
        a.1,
        b.1
    );
    let (ia, ib) = (
        json(&a.1)["id"].as_i64().unwrap(),
        json(&b.1)["id"].as_i64().unwrap(),
    );
    assert_ne!(ia, ib);
    // The same request, the same run: the measures agree to the bit.
    assert_eq!(json(&a.1)["measures"], json(&b.1)["measures"]);
    let (_, list) = call(&s, "GET", "/api/runs?controller=pd", "").await;
    assert_eq!(json(&list).as_array().unwrap().len(), 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The router served on a free loopback port in the background, and a live
/// run of `request` started on it: the address and the run's live id.
async fn serve_and_start_live(
    s: &Arc<flexarm_web::api::AppState>,
    request: &str,
) -> (std::net::SocketAddr, u64) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let app = router(Arc::clone(s));
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    let (status, body) = call(s, "POST", "/api/live", request).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    (address, json(&body)["live"].as_u64().unwrap())
}

/// The text messages of the WebSocket at `path` until the server closes
/// it, `on_message` told each one's count as it arrives.
async fn websocket_messages(
    address: std::net::SocketAddr,
    path: &str,
    on_message: impl Fn(usize),
) -> Vec<String> {
    use futures_util::StreamExt;
    let (mut socket, _) = tokio_tungstenite::connect_async(format!("ws://{address}{path}"))
        .await
        .unwrap();
    let mut messages = Vec::new();
    while let Some(message) = socket.next().await {
        match message.unwrap() {
            tokio_tungstenite::tungstenite::Message::Text(text) => {
                messages.push(text.to_string());
                on_message(messages.len());
            }
            tokio_tungstenite::tungstenite::Message::Close(_) => break,
            _ => {}
        }
    }
    messages
}

/// A run on the wall clock watched over a WebSocket: samples arrive at the
/// display rate while it runs; the E-stop from the API stops it within a
/// cycle; the stored run says so, its frames complete up to the stop.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_live_run_streams_its_samples_and_stops_on_the_estop() {
    let dir = scratch("live");
    let s = state(&dir);
    let (address, live) = serve_and_start_live(&s, r#"{"controller": "pd", "duration_s": 20}"#).await;
    // After 20 messages (the start's state changes, then batches at 60 a second) press the E-stop.
    let estop = Arc::clone(&s);
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let messages = tokio::spawn(async move {
        websocket_messages(address, &format!("/api/live/{live}/ws"), move |n| {
            if n == 20 {
                let _ = tx.send(());
            }
        })
        .await
    });
    rx.recv().await.expect("20 messages before the run ended");
    let (status, _) = call(&estop, "POST", &format!("/api/live/{live}/estop"), "").await;
    assert_eq!(status, StatusCode::OK);
    let messages = messages.await.unwrap();
    let last = json(messages.last().unwrap());
    assert_eq!(last["done"], true);
    assert_eq!(last["ending"], "tripped");
    let (events, batches): (Vec<serde_json::Value>, Vec<serde_json::Value>) = messages[..messages.len() - 1]
        .iter()
        .map(|m| json(m))
        .partition(|m| m.get("event").is_some());
    // The safety chain's events went live too: the E-stop and the state it put the arm in.
    assert!(
        events
            .iter()
            .any(|e| e["event"]["event"] == "fault"
                && e["event"]["fault"]["cause"]["kind"] == "emergency-stop"),
        "{events:?}"
    );
    assert!(batches.len() >= 10, "{} batches", batches.len());
    // At the display rate: a batch every 1/60 s of the arm's clock, each
    // with every cycle's sample (PD at 5 kHz: 83 of them), the batches
    // contiguous from the first one received to the stopping cycle.
    let rate = flexarm_web::live::DISPLAY_RATE_HZ;
    let t0 = |b: &serde_json::Value| b["t"][0].as_f64().unwrap();
    let dt = t0(&batches[2]) - t0(&batches[1]);
    assert!((dt - (5000.0 / rate).round() / 5000.0).abs() < 1e-9, "{dt}");
    let mut next = batches[0]["cycle"].as_u64().unwrap();
    for b in &batches {
        assert_eq!(
            b["cycle"].as_u64().unwrap(),
            next,
            "a batch begins where the last ended"
        );
        let n = b["t"].as_array().unwrap().len();
        for joint in b["angles_rad"].as_array().unwrap() {
            assert_eq!(joint.as_array().unwrap().len(), n);
        }
        next += n as u64;
    }
    assert_eq!(
        batches[1]["t"].as_array().unwrap().len() as f64,
        (5000.0 / rate).round()
    );
    // PD estimates nothing: no estimate columns, the 3D view's arm rigid at
    // the encoders (the tip where the rigid kinematics of App. C.3 put it).
    let kinematics = flexarm_model::inverse_kinematics::ElbowArm::of(&flexarm_model::robots::thesis());
    for b in &batches {
        assert!(b["estimates"].as_array().unwrap().is_empty());
        assert_eq!(b["arm_m"]["deflected"], false);
        let theta: [f64; 3] = std::array::from_fn(|j| {
            b["angles_rad"][j]
                .as_array()
                .unwrap()
                .last()
                .unwrap()
                .as_f64()
                .unwrap()
        });
        let tip = kinematics.tip_position(&theta);
        for i in 0..3 {
            assert!((b["arm_m"]["tip_m"][i].as_f64().unwrap() - tip[i]).abs() < 1e-12);
        }
    }
    let run = last["run"].as_i64().unwrap();
    let (_, stored) = call(&s, "GET", &format!("/api/runs/{run}"), "").await;
    let stored = json(&stored);
    assert_eq!(stored["outcome"]["faults"][0]["cause"]["kind"], "emergency-stop");
    // Stopped long before its 20 s: within a second of the 15th sample.
    let cycles = stored["outcome"]["cycles"].as_u64().unwrap();
    assert!(cycles < 5000 * 2, "{cycles}");
    let (_, csv) = call(&s, "GET", &format!("/api/runs/{run}/frames.csv"), "").await;
    assert_eq!(csv.lines().count() as u64, 1 + cycles);
    // The page received every sample from its first batch on: none lost to the plot's rate.
    assert_eq!(next, cycles);
    let (status, _) = call(&s, "POST", "/api/live/999/estop", "").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two sets side by side: GS-LQR at the nominal payload and at +0.5 kg,
/// three noise seeds each. The means are the runs' own measures averaged
/// (read back here), Welch's test is there where the values vary; PD
/// repeated (no sensor noise: the same run) gets no test and says why.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_sets_of_runs_are_compared_measure_by_measure() {
    let dir = scratch("compare");
    let s = state(&dir);
    let mut ids = [Vec::new(), Vec::new(), Vec::new()];
    for seed in 1..=3 {
        for (side, body) in [
            (
                0,
                format!(r#"{{"controller": "gs-lqr", "duration_s": 3, "seed": {seed}}}"#),
            ),
            (
                1,
                format!(
                    r#"{{"controller": "gs-lqr", "duration_s": 3, "seed": {seed}, "payload_delta_kg": 0.5}}"#
                ),
            ),
            (2, r#"{"controller": "pd", "duration_s": 3}"#.to_string()),
        ] {
            let (status, text) = call(&s, "POST", "/api/runs", &body).await;
            assert_eq!(status, StatusCode::CREATED, "{text}");
            ids[side].push(json(&text)["id"].as_i64().unwrap());
        }
    }
    let body = serde_json::json!({"a": ids[0], "b": ids[1]}).to_string();
    let (status, text) = call(&s, "POST", "/api/compare", &body).await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let stored = json(&text);
    let rows = stored["rows"].clone();
    // The comparison is kept: re-opened as it was, and after the history is reopened.
    let id = stored["id"].as_i64().unwrap();
    let reopened = flexarm_web::api::AppState::new(RunStore::open(&dir).unwrap());
    let (status, kept) = call(&Arc::new(reopened), "GET", &format!("/api/comparisons/{id}"), "").await;
    assert_eq!(status, StatusCode::OK, "{kept}");
    let kept = json(&kept);
    assert_eq!(
        (&kept["rows"], &kept["a"], &kept["b"]),
        (&rows, &json(&body)["a"], &json(&body)["b"])
    );
    let (_, listed) = call(&s, "GET", "/api/comparisons", "").await;
    assert_eq!(json(&listed)[0]["id"], id);
    let row = rows
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["key"] == "delta_y_max_mm")
        .unwrap()
        .clone();
    let mut own = Vec::new();
    for id in &ids[0] {
        let (_, run) = call(&s, "GET", &format!("/api/runs/{id}"), "").await;
        let run = json(&run);
        let m = run["measures"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["key"] == "delta_y_max_mm")
            .unwrap()
            .clone();
        own.push(m["value"].as_f64().unwrap());
    }
    let mean = own.iter().sum::<f64>() / 3.0;
    assert!(
        (row["a"]["stats"]["mean"].as_f64().unwrap() - mean).abs() < 1e-12,
        "{row}"
    );
    assert_eq!(row["a"]["entered"], 3);
    assert!(row["welch"]["p_value"].is_number(), "{row}");
    // The payload moves the peak deflection far beyond the noise's spread.
    assert!(row["welch"]["p_value"].as_f64().unwrap() < 0.01, "{row}");
    let body = serde_json::json!({"a": ids[2], "b": ids[2]}).to_string();
    let (_, text) = call(&s, "POST", "/api/compare", &body).await;
    let pd = json(&text)["rows"].clone();
    let row = pd
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["key"] == "delta_y_max_mm")
        .unwrap()
        .clone();
    assert!(
        row["welch"].is_null() && row["note"].as_str().unwrap().contains("neither side varies"),
        "{row}"
    );
    let (status, text) = call(&s, "POST", "/api/compare", r#"{"a": [], "b": [1]}"#).await;
    assert_eq!(
        (status, json(&text)["field"].as_str()),
        (StatusCode::BAD_REQUEST, Some("a"))
    );
    let (status, _) = call(&s, "POST", "/api/compare", r#"{"a": [1], "b": [999]}"#).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A page that goes away mid-stream costs the run nothing: it runs to its
/// end and is stored with every frame.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_disconnects_mid_stream_leaves_the_run_whole() {
    use futures_util::StreamExt;
    let dir = scratch("disconnect");
    let s = state(&dir);
    let (address, live) = serve_and_start_live(&s, r#"{"controller": "pd", "duration_s": 1.5}"#).await;
    let (mut socket, _) = tokio_tungstenite::connect_async(format!("ws://{address}/api/live/{live}/ws"))
        .await
        .unwrap();
    for _ in 0..3 {
        socket.next().await.unwrap().unwrap();
    }
    drop(socket);
    // The run ends on its own and lands in the history (within a minute on a loaded machine).
    let mut stored_id = None;
    for _ in 0..600 {
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        let (_, list) = call(&s, "GET", "/api/runs", "").await;
        if let Some(run) = json(&list).as_array().unwrap().first() {
            stored_id = run["id"].as_i64();
            break;
        }
    }
    let run = stored_id.expect("the run stored within a minute");
    let (_, stored) = call(&s, "GET", &format!("/api/runs/{run}"), "").await;
    let stored = json(&stored);
    assert_eq!(stored["ending"], "finished");
    // 1.5 s at PD's 5 kHz and the stopping cycle.
    let (_, csv) = call(&s, "GET", &format!("/api/runs/{run}/frames.csv"), "").await;
    assert_eq!(csv.lines().count(), 1 + 7501);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Live runs are bounded: one more than the most at once is refused (429)
/// until one ends; the E-stop ends them.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_runs_beyond_the_most_at_once_are_refused() {
    let dir = scratch("live-bound");
    let s = state(&dir);
    let request = r#"{"controller": "gs-lqr", "duration_s": 30}"#;
    let mut going = Vec::new();
    for _ in 0..flexarm_web::live::MAX_LIVE_RUNS {
        let (status, body) = call(&s, "POST", "/api/live", request).await;
        assert_eq!(status, StatusCode::ACCEPTED, "{body}");
        going.push(json(&body)["live"].as_u64().unwrap());
    }
    let (status, body) = call(&s, "POST", "/api/live", request).await;
    assert_eq!(status, StatusCode::TOO_MANY_REQUESTS, "{body}");
    for id in &going {
        let (status, _) = call(&s, "POST", &format!("/api/live/{id}/estop"), "").await;
        assert_eq!(status, StatusCode::OK);
    }
    // Once they have stopped (stored), a new one starts.
    let mut stored = 0;
    for _ in 0..600 {
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        let (_, list) = call(&s, "GET", "/api/runs", "").await;
        stored = json(&list).as_array().unwrap().len();
        if stored == going.len() {
            break;
        }
    }
    assert_eq!(stored, going.len());
    // (A run leaves the runs going on just after it is stored.)
    let (mut status, mut body) = call(&s, "POST", "/api/live", request).await;
    for _ in 0..50 {
        if status != StatusCode::TOO_MANY_REQUESTS {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        (status, body) = call(&s, "POST", "/api/live", request).await;
    }
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let id = json(&body)["live"].as_u64().unwrap();
    call(&s, "POST", &format!("/api/live/{id}/estop"), "").await;
    std::fs::remove_dir_all(&dir).unwrap();
}

/// App. C.2's panel on a live run: tele-operation pauses the motion, a jog
/// drives the base joint's reference at the runtime's jog speed, a resume
/// away from where the motion paused is refused, a stop ends the run.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_live_run_is_teleoperated_jogged_and_stopped_from_the_panel() {
    use futures_util::StreamExt;
    let dir = scratch("teleop");
    let s = state(&dir);
    let (address, live) = serve_and_start_live(
        &s,
        r#"{"controller": "gs-lqr", "test": "disturbance", "duration_s": 30}"#,
    )
    .await;
    let (mut socket, _) = tokio_tungstenite::connect_async(format!("ws://{address}/api/live/{live}/ws"))
        .await
        .unwrap();
    let send = |command: &'static str| {
        let s = Arc::clone(&s);
        async move {
            let (status, body) = call(&s, "POST", &format!("/api/live/{live}/command"), command).await;
            assert_eq!(status, StatusCode::OK, "{command}: {body}");
        }
    };
    // Each message in turn; the time and base reference of the last sample of a batch.
    let mut phase = 0;
    let mut jog = Vec::new();
    let mut refused = None;
    let mut ending = None;
    let mut first_estimate = None;
    let mut run_id = None;
    while let Some(message) = socket.next().await {
        let tokio_tungstenite::tungstenite::Message::Text(text) = message.unwrap() else {
            continue;
        };
        let m = json(&text);
        if m["done"] == true {
            ending = Some(m["ending"].clone());
            run_id = m["run"].as_i64();
            break;
        }
        if m["event"]["event"] == "resume-refused" {
            refused = Some(m["event"].clone());
            send(r#""stop""#).await;
            continue;
        }
        let Some(t) = m["t"].as_array() else { continue };
        // GS-LQR's estimate of the reduced model's 7 coordinates, every
        // cycle, and the arm deflected by it for the 3D view.
        let estimates = m["estimates"].as_array().unwrap();
        assert_eq!(estimates.len(), 7);
        assert!(estimates.iter().all(|q| q.as_array().unwrap().len() == t.len()));
        // (A cycle no controller drove, before the run starts, has none: null.)
        let last = estimates[6].as_array().unwrap().last().unwrap();
        assert_eq!(m["arm_m"]["deflected"], !last.is_null(), "{}", m["arm_m"]);
        if first_estimate.is_none() && !last.is_null() {
            let k = t.len() - 1;
            first_estimate = Some((m["cycle"].as_u64().unwrap() + k as u64, last.as_f64().unwrap()));
        }
        let (t, reference) = (
            t.last().unwrap().as_f64().unwrap(),
            m["reference_rad"][0]
                .as_array()
                .unwrap()
                .last()
                .unwrap()
                .as_f64()
                .unwrap(),
        );
        match (phase, m["state"].as_str().unwrap()) {
            (0, "running") if t > 0.5 => {
                send(r#""teleoperate""#).await;
                phase = 1;
            }
            (1, "teleoperation") => {
                send(r#"{"jog": {"joint": 0, "direction": 1}}"#).await;
                phase = 2;
            }
            (2, "teleoperation") => {
                jog.push((t, reference));
                if jog.len() == 20 {
                    send(r#"{"jog": {"joint": 0, "direction": 0}}"#).await;
                    send(r#""resume""#).await;
                    phase = 3;
                }
            }
            _ => {}
        }
    }
    // The base reference moved at the runtime's jog speed while jogged (between two
    // batches well inside the jog: the first may straddle its start).
    let speed = flexarm_rt::runtime::LoopSettings::default().jog_speed_rad_s;
    let ((t0, r0), (t1, r1)) = (jog[2], jog[18]);
    assert!(
        ((r1 - r0) / (t1 - t0) - speed).abs() < 1e-9 * speed.max(1.0),
        "{jog:?}"
    );
    // The resume was refused, the base joint named, as far off as it was jogged.
    let refused = refused.expect("the resume refused");
    assert_eq!(refused["joint"], 0);
    assert!(refused["offset_rad"].as_f64().unwrap().abs() >= (t1 - t0) * speed);
    assert_eq!(ending.unwrap(), "stopped");
    // The stored frames carry the same estimates, to the bit (δ3z of the first batch's first cycle).
    let (cycle, value) = first_estimate.unwrap();
    let (_, csv) = call(
        &s,
        "GET",
        &format!("/api/runs/{}/frames.csv", run_id.unwrap()),
        "",
    )
    .await;
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = header.iter().position(|h| *h == "estimated_q_6").unwrap();
    let row: Vec<&str> = lines.nth(cycle as usize).unwrap().split(',').collect();
    assert_eq!(row[0].parse::<u64>().unwrap(), cycle);
    assert_eq!(row[column].parse::<f64>().unwrap(), value);
    // A jog of a joint the arm does not have is refused naming it.
    let (status, body) = call(
        &s,
        "POST",
        "/api/live/999/command",
        r#"{"jog": {"joint": 7, "direction": 1}}"#,
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_eq!(json(&body)["field"], "jog");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs on the simulated clock are bounded too: with the most going on,
/// one more is a 429 naming the bound; once one ends, it runs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn runs_beyond_the_most_at_once_are_refused() {
    let dir = scratch("runs-bound");
    let s = state(&dir);
    let held = s
        .runs_at_once
        .try_acquire_many(flexarm_web::api::MAX_RUNS_AT_ONCE as u32)
        .unwrap();
    let request = r#"{"controller": "pd", "duration_s": 0.5}"#;
    let (status, body) = call(&s, "POST", "/api/runs", request).await;
    assert_eq!(status, StatusCode::TOO_MANY_REQUESTS, "{body}");
    assert!(
        json(&body)["error"]
            .as_str()
            .unwrap()
            .contains("the most at once")
    );
    drop(held);
    let (status, body) = call(&s, "POST", "/api/runs", request).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    std::fs::remove_dir_all(&dir).unwrap();
}
