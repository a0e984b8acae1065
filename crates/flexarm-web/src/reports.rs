//! The comparison and the modal maps as pictures on the page (issue 15 §3):
//! the comparison of Chapter 11 started from the page and polled as a job,
//! its report (the HTML of `flexarm compare`, its figures inline) and its
//! tables kept in the history, and the modal map of Figures 5.10-5.12 of
//! the thesis arm as SVG or CSV.
//!
//! - `POST /api/reports/compare` (JSON [`CompareRequest`]) → `202 {"job": ID}`
//! - `GET /api/jobs/{id}` → [`jobs::JobStatus`]
//! - `GET /api/reports` → the stored reports, newest first
//! - `GET /api/reports/{id}` → the HTML report, self-contained
//! - `GET /api/reports/{id}/table_11_2.csv`, `…/table_11_3.csv`
//! - `GET /api/modal-map.svg?shoulder=FROM:TO:STEP&elbow=FROM:TO:STEP&locked=true|false`
//!   (degrees), and `/api/modal-map.csv` with the same query
//! - `GET /static/reports.js`: the page's section that drives them
//!
//! ApiErrors are `400 {"error", "field"}` naming the field, as the rest of the API's.

pub mod history;
pub mod jobs;
pub mod request;

use crate::api::{AppState, locked};
use crate::refusal::{ApiError, json_body, path_id};
use crate::runs::refuse;
use axum::body::Bytes;
use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::linearize::LinearizeOptions;
use flexarm_report::modal_map::ModalMap;
use history::ReportPart;
use jobs::JOBS;
use request::{CompareRequest, ModalMapQuery};
use std::sync::Arc;

/// The routes of the reports, to be merged into `crate::api::router`.
pub fn routes() -> Router<Arc<AppState>> {
    Router::new()
        .route("/api/reports/compare", post(start_comparison))
        .route("/api/jobs/{id}", get(job_status))
        .route("/api/reports", get(list_reports))
        .route("/api/reports/{id}", get(report_html))
        .route("/api/reports/{id}/{table}", get(report_table))
        .route("/api/modal-map.svg", get(modal_map_svg))
        .route("/api/modal-map.csv", get(modal_map_csv))
}

/// Starts a comparison; `202 {"job": ID}` to poll at `/api/jobs/ID`.
async fn start_comparison(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    let request: CompareRequest = json_body(&body, "body", "the comparison's description")?;
    let plan = request.plan()?;
    let stored = serde_json::to_value(&request).map_err(|e| ApiError::internal(e.to_string()))?;
    let job = JOBS
        .start_comparison(state, plan, stored)
        .map_err(|busy| ApiError::too_many(busy.to_string()))?;
    Ok((StatusCode::ACCEPTED, Json(serde_json::json!({ "job": job }))).into_response())
}

async fn job_status(id: Result<Path<u64>, PathRejection>) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let status = JOBS
        .status(id)
        .ok_or_else(|| ApiError::not_found(format!("no job {id}")))?;
    Ok(Json(status).into_response())
}

async fn list_reports(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let reports = history::list(&locked(&state))?;
    Ok(Json(reports).into_response())
}

/// Report `id`'s `part` with `content_type`, or 404.
fn report_part(
    state: &AppState,
    id: i64,
    part: ReportPart,
    content_type: &'static str,
) -> Result<Response, ApiError> {
    let text = history::part(&locked(state), id, part)?
        .ok_or_else(|| ApiError::not_found(format!("no report {id} in the history")))?;
    Ok(([(header::CONTENT_TYPE, content_type)], text).into_response())
}

async fn report_html(
    State(state): State<Arc<AppState>>,
    id: Result<Path<i64>, PathRejection>,
) -> Result<Response, ApiError> {
    report_part(&state, path_id(id)?, ReportPart::Html, "text/html; charset=utf-8")
}

/// `table_11_2.csv` or `table_11_3.csv` of a report; any other name is 404.
async fn report_table(
    State(state): State<Arc<AppState>>,
    path: Result<Path<(i64, String)>, PathRejection>,
) -> Result<Response, ApiError> {
    let (id, table) = path_id(path)?;
    let part = match table.as_str() {
        "table_11_2.csv" => ReportPart::Table11_2,
        "table_11_3.csv" => ReportPart::Table11_3,
        _ => {
            let error = format!("a report has no {table:?}: table_11_2.csv or table_11_3.csv");
            return Err(ApiError::not_found(error));
        }
    };
    report_part(&state, id, part, "text/csv")
}

/// The modal map the query asks for, on the thesis arm with gravity and
/// damping (as `flexarm modal-map`'s defaults), computed off the async threads.
async fn modal_map(
    state: Arc<AppState>,
    query: Result<Query<ModalMapQuery>, QueryRejection>,
) -> Result<ModalMap, ApiError> {
    let query = crate::refusal::query(query)?;
    let grid = query.grid()?;
    let model = state.lab.model().clone();
    let rad = |v: &[f64]| v.iter().map(|d| d.to_radians()).collect::<Vec<_>>();
    let check = JointLimits::of(&model).check_grid(&rad(&grid.shoulder_deg), &rad(&grid.elbow_deg));
    if let Err(outside) = check {
        let field = if outside.joint == "shoulder" {
            "shoulder"
        } else {
            "elbow"
        };
        return Err(refuse(field, outside.to_string()).into());
    }
    let options = LinearizeOptions {
        joints_locked: grid.locked,
        ..LinearizeOptions::default()
    };
    let compute = move || ModalMap::compute(&model, grid.shoulder_deg, grid.elbow_deg, options, &|_, _| {});
    tokio::task::spawn_blocking(compute)
        .await
        .map_err(|e| ApiError::internal(format!("the modal map failed: {e}")))?
        .map_err(|e| ApiError::internal(format!("the modal map failed: {e}")))
}

async fn modal_map_svg(
    State(state): State<Arc<AppState>>,
    query: Result<Query<ModalMapQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let map = modal_map(state, query).await?;
    let svg = map.svg().map_err(|e| ApiError::internal(e.to_string()))?;
    Ok(([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response())
}

async fn modal_map_csv(
    State(state): State<Arc<AppState>>,
    query: Result<Query<ModalMapQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let map = modal_map(state, query).await?;
    Ok(([(header::CONTENT_TYPE, "text/csv")], map.csv()).into_response())
}
