//! The HTTP/JSON API under `/api/` and the page at `/` (issue 15 §1),
//! over the library's own types: every request is validated with an error
//! naming the field and the reason (`{"error": …, "field": …}`, status 400),
//! an unknown run is 404, and nothing a browser sends runs anything but
//! flexarm's own operations or writes outside the data folder.

use crate::lab::Lab;
use crate::live::LiveRuns;
use crate::refusal::{ApiError, json_body, path_id};
use crate::runs::{RunRequest, execute, prepare};
use crate::store::{MAX_LISTED, RunFilter, RunStore, StoredRun};
use axum::body::Bytes;
use axum::extract::rejection::PathRejection;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use flexarm_control::controllers::ControllerChoice;
use serde::Deserialize;
use std::sync::{Arc, Mutex};

/// What the handlers share: the history, the thesis arm with its designs
/// and plants, and the runs going on.
pub struct AppState {
    pub store: Arc<Mutex<RunStore>>,
    pub lab: Arc<Lab>,
    pub live: Arc<LiveRuns>,
    /// The runs on the simulated clock going on (`POST /api/runs`), at
    /// most [`MAX_RUNS_AT_ONCE`]: each holds its every frame until stored.
    pub runs_at_once: tokio::sync::Semaphore,
}

/// Most runs on the simulated clock at once; one more is a 429. A 60 s run
/// of PD at 5 kHz holds its 300 001 frames (about 100 MB of CSV) until it is stored.
pub const MAX_RUNS_AT_ONCE: usize = 4;

impl AppState {
    /// The state over `store` for the thesis arm.
    pub fn new(store: RunStore) -> Self {
        Self::with_lab(store, Lab::thesis())
    }

    /// The state over `store` for `lab`'s arm and plants.
    pub fn with_lab(store: RunStore, lab: Lab) -> Self {
        AppState {
            store: Arc::new(Mutex::new(store)),
            lab: Arc::new(lab),
            live: Arc::new(LiveRuns::default()),
            runs_at_once: tokio::sync::Semaphore::new(MAX_RUNS_AT_ONCE),
        }
    }
}

/// The server's routes over `state`.
pub fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/api/controllers", get(controllers))
        .route("/api/arm", get(arm))
        .route("/api/arm/points", post(arm_points))
        .route("/api/motions/preview", post(preview_motion))
        .route("/api/runs", get(list_runs).post(start_run))
        .route("/api/runs/{id}", get(get_run))
        .route("/api/runs/{id}/frames.csv", get(frames_csv))
        .route("/api/compare", post(compare_runs))
        .route("/api/comparisons", get(list_comparisons))
        .route("/api/comparisons/{id}", get(get_comparison))
        .route("/api/export", get(export_runs))
        .route("/api/live", post(start_live))
        .route("/api/live/{id}/ws", get(watch_live))
        .route("/api/live/{id}/estop", post(estop_live))
        .route("/api/live/{id}/command", post(command_live))
        .merge(crate::assets::routes())
        .merge(crate::reports::routes())
        .merge(crate::identify::routes())
        .with_state(state)
}

fn not_found(id: i64) -> ApiError {
    ApiError::not_found(format!("no run {id} in the history"))
}

/// The history, for one request.
pub(crate) fn locked(state: &AppState) -> std::sync::MutexGuard<'_, RunStore> {
    state
        .store
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

async fn controllers() -> Json<Vec<serde_json::Value>> {
    Json(
        ControllerChoice::ALL
            .iter()
            .map(|c| serde_json::json!({ "key": c.key(), "uses_accelerometers": c.uses_accelerometers() }))
            .collect(),
    )
}

/// What the page needs to know of the arm: its name, the rigid link lengths
/// (the 3D view, the builder's tips), each joint's range and amplifier
/// limit, the plants and shapers a run may use, and the experiment file
/// with the thesis' defaults (every key).
async fn arm(State(state): State<Arc<AppState>>) -> Json<serde_json::Value> {
    let lab = &state.lab;
    let arm = lab.designs().arm();
    let kinematics = lab.kinematics();
    let joints: Vec<_> = arm
        .joints()
        .iter()
        .enumerate()
        .map(|(j, p)| {
            serde_json::json!({
                "name": flexarm_model::joint_limits::joint_name(j, arm.dims().joints),
                "lower_limit_deg": p.lower_limit_rad.to_degrees(),
                "upper_limit_deg": p.upper_limit_rad.to_degrees(),
                "voltage_limit_v": p.voltage_limit_v,
            })
        })
        .collect();
    Json(serde_json::json!({
        "name": arm.name(),
        "upper_arm_m": kinematics.upper_m,
        "forearm_m": kinematics.fore_m,
        "joints": joints,
        "plants": Lab::plant_names(),
        "remote_plants": lab.remote_plants(),
        "shapers": flexarm_control::shaping::ShaperKind::ALL.iter().map(|k| k.key()).collect::<Vec<_>>(),
        "experiment_toml": flexarm_study::experiment_file::ExperimentSettings::thesis().to_toml_string(),
        "max_duration_s": crate::runs::MAX_DURATION_S,
        "max_payload_delta_kg": crate::runs::MAX_PAYLOAD_DELTA_KG,
    }))
}

/// Largest deflection `/api/arm/points` draws (m).
pub const MAX_DEFLECTION_M: f64 = 1.0;

/// `POST /api/arm/points {"q": [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z]}` (rad, m;
/// eq 6.26): the arm's shoulder, elbow and tip in the base frame (m), rigid
/// and deflected (`flexarm_model::arm_points`), for the 3D view of a stored run.
async fn arm_points(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Coordinates {
        q: [f64; flexarm_model::kinematics::DOF],
    }
    let Coordinates { q } = json_body(&body, "q", "the reduced model's 7 coordinates (rad, m)")?;
    if let Some(k) = q.iter().position(|v| !v.is_finite()) {
        return Err(ApiError::bad("q", format!("q[{k}] is not finite")));
    }
    // The reduced model's deflections are small beside its links (0.75 to
    // 0.85 m): one of a metre or more is a slip, not a deflection.
    if let Some(k) = (3..q.len()).find(|&k| q[k].abs() >= MAX_DEFLECTION_M) {
        return Err(ApiError::bad(
            "q",
            format!(
                "q[{k}] = {} m: a deflection must be under {MAX_DEFLECTION_M} m",
                q[k]
            ),
        ));
    }
    Ok(Json(crate::live::points_json(state.lab.model(), &q)).into_response())
}

/// A motion from the builder checked and sampled (`crate::motions`).
async fn preview_motion(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    let spec: flexarm_model::motion::MotionSpec = json_body(&body, "motion", "the motion")?;
    let lab = Arc::clone(&state.lab);
    let preview = tokio::task::spawn_blocking(move || crate::motions::preview(&lab, &spec))
        .await
        .map_err(|e| ApiError::internal(format!("the check failed: {e}")))??;
    Ok(Json(preview).into_response())
}

/// `GET /api/runs?controller=&test=&ending=&faulted=&text=&after_unix_s=&before_unix_s=&limit=`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ListQuery {
    controller: Option<String>,
    test: Option<String>,
    ending: Option<String>,
    faulted: Option<bool>,
    text: Option<String>,
    after_unix_s: Option<f64>,
    before_unix_s: Option<f64>,
    limit: Option<usize>,
}

/// The history's newest runs that pass the query's filter (`store::RunFilter`).
async fn list_runs(
    State(state): State<Arc<AppState>>,
    query: Result<Query<ListQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    let query = crate::refusal::query(query)?;
    let limit = query.limit.unwrap_or(100);
    if limit == 0 || limit > MAX_LISTED {
        return Err(ApiError::bad(
            "limit",
            format!("{limit}: it must be in 1..={MAX_LISTED}"),
        ));
    }
    let filter = RunFilter {
        controller: query.controller,
        test: query.test,
        ending: query.ending,
        faulted: query.faulted,
        // An empty search box searches nothing out.
        text: query.text.filter(|t| !t.is_empty()),
        after_unix_s: query.after_unix_s,
        before_unix_s: query.before_unix_s,
    };
    let runs = locked(&state).list(&filter, limit)?;
    Ok(Json(runs).into_response())
}

async fn start_run(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    let request: RunRequest = json_body(&body, "body", "the run's description")?;
    let _going = state.runs_at_once.try_acquire().map_err(|_| {
        ApiError::too_many(format!(
            "{MAX_RUNS_AT_ONCE} runs are going on, the most at once: wait for one to end"
        ))
    })?;
    let worker = Arc::clone(&state);
    let record = tokio::task::spawn_blocking(move || execute(&worker.lab, &request))
        .await
        .map_err(|e| ApiError::internal(format!("the run failed: {e}")))??;
    let id = locked(&state).insert(&record)?;
    let run = locked(&state).get(id)?.ok_or_else(|| not_found(id))?;
    Ok((StatusCode::CREATED, Json(run)).into_response())
}

async fn get_run(
    State(state): State<Arc<AppState>>,
    id: Result<Path<i64>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let run = locked(&state).get(id)?.ok_or_else(|| not_found(id))?;
    Ok(Json(run).into_response())
}

async fn frames_csv(
    State(state): State<Arc<AppState>>,
    id: Result<Path<i64>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let csv = locked(&state).frames_csv(id)?.ok_or_else(|| not_found(id))?;
    Ok(([(header::CONTENT_TYPE, "text/csv")], csv).into_response())
}

/// Most runs on one side of a comparison.
pub const MAX_COMPARED: usize = 1000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CompareRequest {
    a: Vec<i64>,
    b: Vec<i64>,
}

/// The stored runs `ids` of side `field`: 1 to [`MAX_COMPARED`] of them, each stored.
fn load_set(state: &AppState, field: &str, ids: &[i64]) -> Result<Vec<StoredRun>, ApiError> {
    if ids.is_empty() || ids.len() > MAX_COMPARED {
        return Err(ApiError::bad(
            field,
            format!("{} runs: a side has 1 to {MAX_COMPARED}", ids.len()),
        ));
    }
    let store = locked(state);
    ids.iter()
        .map(|&id| {
            store.get(id)?.ok_or_else(|| ApiError {
                field: Some(field.to_string()),
                ..not_found(id)
            })
        })
        .collect()
}

/// Two sets of stored runs side by side: `{"a": [ids], "b": [ids]}`; the
/// comparison is stored (`crate::comparisons`): `{"id": …, "rows": […]}`.
async fn compare_runs(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    let request: CompareRequest = json_body(&body, "body", "the comparison's description")?;
    let a = load_set(&state, "a", &request.a)?;
    let b = load_set(&state, "b", &request.b)?;
    let rows = crate::compare::compare(&a, &b);
    let id = crate::comparisons::insert(&mut locked(&state), &request.a, &request.b, &rows)?;
    Ok(Json(serde_json::json!({ "id": id, "rows": rows })).into_response())
}

/// The stored comparisons, newest first.
async fn list_comparisons(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    Ok(Json(crate::comparisons::list(&locked(&state))?).into_response())
}

/// A stored comparison as it was computed.
async fn get_comparison(
    State(state): State<Arc<AppState>>,
    id: Result<Path<i64>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let comparison = crate::comparisons::get(&locked(&state), id)?
        .ok_or_else(|| ApiError::not_found(format!("no comparison {id} in the history")))?;
    Ok(Json(comparison).into_response())
}

/// `GET /api/export?a=1,2,3[&b=4,5]&format=csv|json|html`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ExportQuery {
    a: String,
    b: Option<String>,
    format: String,
}

/// Comma-separated run ids, or a 400 naming `field`.
fn ids(field: &str, text: &str) -> Result<Vec<i64>, ApiError> {
    text.split(',')
        .map(|id| {
            id.trim().parse().map_err(|_| {
                ApiError::bad(
                    field,
                    format!("{id:?} is not a run id (give ids separated by commas)"),
                )
            })
        })
        .collect()
}

/// A set of runs, or two, as a file: CSV, JSON or an HTML report (`crate::export`).
async fn export_runs(
    State(state): State<Arc<AppState>>,
    query: Result<Query<ExportQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    let query = crate::refusal::query(query)?;
    let a = load_set(&state, "a", &ids("a", &query.a)?)?;
    let b = match &query.b {
        Some(text) => Some(load_set(&state, "b", &ids("b", text)?)?),
        None => None,
    };
    let mut sets: Vec<(&str, &[StoredRun])> = vec![("A", &a)];
    if let Some(b) = &b {
        sets.push(("B", b));
    }
    let (content_type, extension, body) = match query.format.as_str() {
        "csv" => ("text/csv", "csv", crate::export::csv(&sets)),
        "json" => ("application/json", "json", crate::export::json(&sets).to_string()),
        "html" => ("text/html; charset=utf-8", "html", crate::export::html(&sets)),
        other => {
            return Err(ApiError::bad(
                "format",
                format!("{other:?}: export as csv, json or html"),
            ));
        }
    };
    let disposition = format!("attachment; filename=\"flexarm-runs.{extension}\"");
    Ok((
        [
            (header::CONTENT_TYPE, content_type.to_string()),
            (header::CONTENT_DISPOSITION, disposition),
        ],
        body,
    )
        .into_response())
}

/// Starts a run on the wall clock that the page watches; `202 {"live": ID}`.
async fn start_live(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    let request: RunRequest = json_body(&body, "body", "the run's description")?;
    let lab = Arc::clone(&state.lab);
    let prepared =
        tokio::task::spawn_blocking(move || prepare(&lab, &request, flexarm_rt::runtime::Pacing::WallClock))
            .await
            .map_err(|e| ApiError::internal(format!("preparing the run failed: {e}")))??;
    let id = state
        .live
        .start(prepared, Arc::clone(&state.store), state.lab.model().clone())
        .ok_or_else(|| {
            ApiError::too_many(format!(
                "{} runs are going on, the most at once: stop one or wait for it to end",
                crate::live::MAX_LIVE_RUNS
            ))
        })?;
    Ok((StatusCode::ACCEPTED, Json(serde_json::json!({ "live": id }))).into_response())
}

fn no_live(id: u64) -> ApiError {
    ApiError::not_found(format!("no run {id} going on"))
}

/// The E-stop of a run going on: the loop stops the arm in its next cycle.
async fn estop_live(
    State(state): State<Arc<AppState>>,
    id: Result<Path<u64>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let run = state.live.get(id).ok_or_else(|| no_live(id))?;
    run.controls.estop();
    Ok(Json(serde_json::json!({ "estop": id })).into_response())
}

/// One of App. C.2's panel commands for a run going on, the runtime's own
/// `OperatorCommand` as JSON: `"stop"`, `"teleoperate"`, `{"jog": {"joint":
/// 0, "direction": 1}}` (−1, 0, +1), `"resume"`, `"reset-fallback"`
/// (`"e-stop"` too, though the E-stop has its own route, which nothing holds up).
async fn command_live(
    State(state): State<Arc<AppState>>,
    id: Result<Path<u64>, PathRejection>,
    body: Bytes,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let command: flexarm_rt::runtime::OperatorCommand = json_body(&body, "body", "the command")?;
    if let flexarm_rt::runtime::OperatorCommand::Jog { joint, direction } = command {
        let joints = state.lab.designs().arm().dims().joints;
        if joint >= joints || !(-1..=1).contains(&direction) {
            return Err(ApiError::bad(
                "jog",
                format!("joint {joint} of {joints} (from 0), direction {direction} (−1, 0 or +1)"),
            ));
        }
    }
    let run = state.live.get(id).ok_or_else(|| no_live(id))?;
    if !run.controls.send(command) {
        return Err(ApiError::too_many(format!(
            "{} commands wait for the loop already",
            crate::runs::MAX_QUEUED_COMMANDS
        )));
    }
    Ok(Json(serde_json::json!({ "sent": command })).into_response())
}

/// A WebSocket on a run going on: its samples at the display rate, then
/// the message that it is done.
async fn watch_live(
    State(state): State<Arc<AppState>>,
    id: Result<Path<u64>, PathRejection>,
    upgrade: WebSocketUpgrade,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let run = state.live.get(id).ok_or_else(|| no_live(id))?;
    let mut samples = run.samples.subscribe();
    Ok(upgrade.on_upgrade(move |mut socket: WebSocket| async move {
        loop {
            let text = match samples.recv().await {
                Ok(text) => text,
                // Fell behind: the page misses samples, the stored run none.
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => continue,
                Err(tokio::sync::broadcast::error::RecvError::Closed) => break,
            };
            let done = text.starts_with("{\"done\"");
            if socket.send(Message::Text(text.into())).await.is_err() || done {
                break;
            }
        }
        let _ = socket.send(Message::Close(None)).await;
    }))
}

/// How long a stopping server waits for its live runs, E-stopped, to be stored.
pub const STOP_WAIT_S: f64 = 10.0;

/// Serves the page and the API on `listener` with the history `store`
/// and `lab`'s arm and plants until `shutdown` resolves; then presses the
/// E-stop of every live run and waits (at most [`STOP_WAIT_S`]) for each to
/// be stored, so that an interrupted server keeps what its runs did.
pub async fn serve(
    listener: tokio::net::TcpListener,
    store: RunStore,
    lab: Lab,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), ServeError> {
    let state = Arc::new(AppState::with_lab(store, lab));
    let live = Arc::clone(&state.live);
    let stopping = Arc::clone(&state.live);
    let served = axum::serve(listener, router(state))
        .with_graceful_shutdown(async move {
            shutdown.await;
            stopping.estop_all();
        })
        .await
        .map_err(ServeError::Io);
    // The E-stopped runs end in a cycle; their records are stored by their threads.
    let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs_f64(STOP_WAIT_S);
    while live.going() > 0 && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    served
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("serving: {0}")]
    Io(std::io::Error),
}
