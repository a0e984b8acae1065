//! How the API says no (issue 15 §1): a refusal or a failure as JSON,
//! `{"error": reason, "field": name}` with its status — 400 naming the
//! field for a bad request, 404 for what is not there, 429 for too much at
//! once, 500 for a failure — and the extractors' rejections turned into it.

use crate::runs::RequestError;
use crate::store::StoreError;
use axum::Json;
use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

/// A refusal or a failure, as JSON.
#[derive(Debug)]
pub(crate) struct ApiError {
    pub status: StatusCode,
    pub error: String,
    pub field: Option<String>,
}

impl ApiError {
    /// A bad request: `field` and why.
    pub fn bad(field: &str, error: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::BAD_REQUEST,
            error: error.into(),
            field: Some(field.to_string()),
        }
    }

    /// What is not there.
    pub fn not_found(error: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::NOT_FOUND,
            error: error.into(),
            field: None,
        }
    }

    /// Too much at once: wait, or stop something.
    pub fn too_many(error: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::TOO_MANY_REQUESTS,
            error: error.into(),
            field: None,
        }
    }

    /// A failure of the server's own.
    pub fn internal(error: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            error: error.into(),
            field: None,
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": self.error, "field": self.field });
        (self.status, Json(body)).into_response()
    }
}

impl From<RequestError> for ApiError {
    fn from(e: RequestError) -> Self {
        ApiError::bad(&e.field, e.reason)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        ApiError::internal(e.to_string())
    }
}

/// An id from the path, or a 400 naming `id`.
pub(crate) fn path_id<T>(id: Result<Path<T>, PathRejection>) -> Result<T, ApiError> {
    id.map(|Path(id)| id)
        .map_err(|e| ApiError::bad("id", e.body_text()))
}

/// A query string, or a 400 naming `query`.
pub(crate) fn query<T>(query: Result<Query<T>, QueryRejection>) -> Result<T, ApiError> {
    query
        .map(|Query(q)| q)
        .map_err(|e| ApiError::bad("query", e.body_text()))
}

/// A JSON body (`what` it describes, for the message), or a 400 naming `field`.
pub(crate) fn json_body<T: serde::de::DeserializeOwned>(
    body: &[u8],
    field: &str,
    what: &str,
) -> Result<T, ApiError> {
    serde_json::from_slice(body).map_err(|e| ApiError::bad(field, format!("{what}: {e}")))
}
