//! The API end to end through the router (issue 15 §4): a run is started,
//! listed, opened and its frames read; bad requests are refused naming the
//! field; two runs at once both land; the history survives a reopen.

use axum::body::Body;
use axum::http::{Request, StatusCode};
use flexarm_control::controllers::Designs;
use flexarm_web::api::{AppState, router};
use flexarm_web::store::RunStore;
use std::sync::{Arc, Mutex};
use tower::ServiceExt;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-web-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn state(dir: &std::path::Path) -> Arc<AppState> {
    Arc::new(AppState {
        store: Mutex::new(RunStore::open(dir).unwrap()),
        designs: Designs::new(&flexarm_model::robots::thesis()),
    })
}

async fn call(state: &Arc<AppState>, method: &str, uri: &str, body: &str) -> (StatusCode, String) {
    let request = Request::builder()
        .method(method)
        .uri(uri)
        .header("content-type", "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    let response = router(Arc::clone(state)).oneshot(request).await.unwrap();
    let status = response.status();
    let bytes = axum::body::to_bytes(response.into_body(), 1 << 30).await.unwrap();
    (status, String::from_utf8_lossy(&bytes).into_owned())
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_is_started_listed_opened_and_its_frames_read() {
    let dir = scratch("run");
    let s = state(&dir);
    let (status, page) = call(&s, "GET", "/", "").await;
    assert_eq!(status, StatusCode::OK);
    assert!(page.contains("/api/runs"));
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
        ("GET", "/api/runs?colour=red", "", 400, "query"),
    ] {
        let (got, text) = call(&s, method, uri, body).await;
        assert_eq!(got.as_u16(), status, "{uri} {body}: {text}");
        assert_eq!(json(&text)["field"], field, "{uri} {body}: {text}");
    }
    let (got, text) = call(&s, "GET", "/api/runs/42", "").await;
    assert_eq!(got, StatusCode::NOT_FOUND, "{text}");
    assert!(RunStore::open(&dir).unwrap().list(None, 10).unwrap().is_empty());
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
