//! What the API tests share: a scratch data folder, the server's state
//! over it, one request through the router, and JSON parsing that says
//! what it could not parse.

use axum::body::Body;
use axum::http::{Request, StatusCode};
use flexarm_web::api::{AppState, router};
use flexarm_web::store::RunStore;
use std::sync::Arc;
use tower::ServiceExt;

pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-web-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[allow(dead_code)] // tests/remote.rs builds its own lab
pub fn state(dir: &std::path::Path) -> Arc<AppState> {
    state_with(dir, flexarm_web::lab::Lab::thesis())
}

/// The server's state over `dir` for `lab`'s arm and plants.
pub fn state_with(dir: &std::path::Path, lab: flexarm_web::lab::Lab) -> Arc<AppState> {
    Arc::new(AppState::with_lab(RunStore::open(dir).unwrap(), lab))
}

#[allow(dead_code)] // tests/reports.rs reads content types too (call_typed)
pub async fn call(state: &Arc<AppState>, method: &str, uri: &str, body: &str) -> (StatusCode, String) {
    let (status, _, body) = call_typed(state, method, uri, body).await;
    (status, body)
}

/// [`call`] with the response's content type (empty when it has none).
pub async fn call_typed(
    state: &Arc<AppState>,
    method: &str,
    uri: &str,
    body: &str,
) -> (StatusCode, String, String) {
    let request = Request::builder()
        .method(method)
        .uri(uri)
        .header("content-type", "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    let response = router(Arc::clone(state)).oneshot(request).await.unwrap();
    let status = response.status();
    let content_type = response
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .map_or(String::new(), |v| v.to_str().unwrap_or_default().to_string());
    let bytes = axum::body::to_bytes(response.into_body(), 1 << 30).await.unwrap();
    (status, content_type, String::from_utf8_lossy(&bytes).into_owned())
}

pub fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// Polls job `job` (`GET /api/jobs/ID`, its fraction in 0-1 throughout)
/// until it ends, for at most 300 s; its last status.
#[allow(dead_code)] // only the job tests poll
pub async fn job_ended(state: &Arc<AppState>, job: u64) -> serde_json::Value {
    let started = std::time::Instant::now();
    loop {
        let (code, body) = call(state, "GET", &format!("/api/jobs/{job}"), "").await;
        assert_eq!(code, StatusCode::OK, "{body}");
        let status = json(&body);
        let fraction = status["fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&fraction), "{status}");
        if status["state"] != "running" {
            return status;
        }
        let waited = started.elapsed();
        assert!(
            waited < std::time::Duration::from_secs(300),
            "still running: {status}"
        );
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
}
