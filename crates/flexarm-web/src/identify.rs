//! Identification on the operator's page (issue 15 §2: "every run,
//! comparison and identification is stored"): the modal test of §5.1 on
//! the simulated arm (`flexarm_study::modal_test`, as `flexarm modal-test`
//! runs it) started from the page and polled as a job, the modes LSCF
//! finds in its record kept in the history beside the plant's own held
//! modes at that configuration, with a page showing both and the
//! stabilisation diagram.
//!
//! - `POST /api/identify/modal-test` (JSON [`request::ModalTestRequest`]) → `202 {"job": ID}`,
//!   polled at `GET /api/jobs/{id}` (`crate::reports::jobs`, shared with the comparisons)
//! - `GET /api/identifications` → the stored identifications, newest first
//! - `GET /api/identifications/{id}` → the HTML page, self-contained
//! - `GET /api/identifications/{id}/result` → the result JSON ([`result::ModalTestResult`])
//! - `GET /static/identify.js`: the page's section that drives them

pub mod history;
pub mod request;
pub mod result;

use crate::api::{AppState, locked};
use crate::refusal::{ApiError, path_id};
use crate::reports::jobs::{JOBS, JobKind};
use axum::body::Bytes;
use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use flexarm_model::arm_modal::{Hold, held_modes};
use flexarm_report::plots::stabilisation::stabilisation_figure;
use flexarm_study::modal_test::{identify, run_modal_test};
use history::{NewIdentification, Part};
use request::{HoldChoice, ModalTestRequest, Planned};
use result::ModalTestResult;
use std::sync::Arc;

/// The routes of the identifications, to be merged into `crate::api::router`.
pub fn routes() -> Router<Arc<AppState>> {
    Router::new()
        .route("/api/identify/modal-test", post(start_modal_test))
        .route("/api/identifications", get(list))
        .route("/api/identifications/{id}", get(page))
        .route("/api/identifications/{id}/result", get(result_json))
}

/// Starts a modal test; `202 {"job": ID}` to poll at `/api/jobs/ID`.
async fn start_modal_test(State(state): State<Arc<AppState>>, body: Bytes) -> Result<Response, ApiError> {
    let request = ModalTestRequest::parse(&body)?;
    let arm = state.lab.plant(None).map_err(ApiError::internal)?;
    let planned = request.plan(&*arm)?;
    let steps = planned.samples;
    let work =
        move |progress: &(dyn Fn(usize, usize) + Sync)| modal_test(&state, &request, &planned, progress);
    let job = JOBS
        .start(JobKind::Identification, steps, work)
        .map_err(|busy| ApiError::too_many(busy.to_string()))?;
    Ok((StatusCode::ACCEPTED, Json(serde_json::json!({ "job": job }))).into_response())
}

/// Runs `planned` on the design model, finds its modes, and stores them
/// beside the plant's with the page; the identification's id.
fn modal_test(
    state: &AppState,
    request: &ModalTestRequest,
    planned: &Planned,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<i64, String> {
    let failed = |what: &str, e: &dyn std::fmt::Display| format!("{what}: {e}");
    let Planned {
        test,
        analysis,
        samples,
    } = planned;
    let arm = state.lab.plant(None)?;
    let held = |hold: &Hold| {
        held_modes(&*arm, &test.theta_rad, hold).map_err(|e| failed("the plant's held modes", &e))
    };
    let mut truth = vec![(request.hold, held(&test.hold)?)];
    if request.hold == HoldChoice::Pd {
        truth.push((HoldChoice::Brakes, held(&Hold::Locked)?));
    }
    // The simulation is all but the last step; the analysis is that step.
    let simulated =
        |fraction: f64| progress(((fraction * *samples as f64) as usize).min(samples - 1), *samples);
    let record = run_modal_test(Arc::clone(&arm), test, &mut |f| simulated(f))
        .map_err(|e| failed("the modal test", &e))?;
    let identified = identify(&record, analysis).map_err(|e| failed("the record's modes", &e))?;
    let result = ModalTestResult::new(
        arm.name(),
        request,
        analysis.segment_s,
        analysis.band_hz,
        &identified.modes,
        &truth,
    );
    let title = format!("modal test of {} at θ = {:?} deg", arm.name(), request.at_deg);
    let figure =
        stabilisation_figure(&identified.diagram, &title, "LSCF").map_err(|e| failed("the figure", &e))?;
    let json = |v: serde_json::Result<serde_json::Value>| v.map_err(|e| failed("the result", &e));
    let new = NewIdentification {
        kind: "modal-test".into(),
        request: json(serde_json::to_value(request))?,
        result: json(serde_json::to_value(&result))?,
        html: result.html(&title, &figure),
    };
    let mut store = locked(state);
    let id = history::insert(&mut store, &new).map_err(|e| failed("storing it", &e))?;
    progress(*samples, *samples);
    Ok(id)
}

async fn list(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    Ok(Json(history::list(&locked(&state))?).into_response())
}

/// Identification `id`'s `part` with `content_type`, or 404.
fn part(
    state: &AppState,
    id: Result<Path<i64>, PathRejection>,
    part: Part,
    content_type: &'static str,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let text = history::part(&locked(state), id, part)?
        .ok_or_else(|| ApiError::not_found(format!("no identification {id} in the history")))?;
    Ok(([(header::CONTENT_TYPE, content_type)], text).into_response())
}

async fn page(
    State(state): State<Arc<AppState>>,
    id: Result<Path<i64>, PathRejection>,
) -> Result<Response, ApiError> {
    part(&state, id, Part::Html, "text/html; charset=utf-8")
}

async fn result_json(
    State(state): State<Arc<AppState>>,
    id: Result<Path<i64>, PathRejection>,
) -> Result<Response, ApiError> {
    part(&state, id, Part::Result, "application/json")
}
