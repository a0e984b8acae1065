//! The reports in the history (the `reports` table of schema 3,
//! `crate::store`): one row each, inserted in one transaction, whole or not
//! at all.

use crate::store::{RunStore, StoreError};
use rusqlite::{OptionalExtension, params};
use serde::Serialize;

/// Most reports one listing returns.
pub const MAX_LISTED_REPORTS: usize = 1000;

/// What a finished report brings to the history.
#[derive(Debug, Clone, PartialEq)]
pub struct NewReport {
    /// What made it: `comparison` (the only kind so far).
    pub kind: String,
    /// The request as the page sent it, with the defaults filled in.
    pub request: serde_json::Value,
    /// The self-contained HTML report, its figures inline.
    pub html: String,
    /// `table_11_2.csv` and `table_11_3.csv`.
    pub tables_csv: [String; 2],
}

/// A report (or an identification, `crate::identify`) as a listing shows
/// it: what made it, not its content.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportSummary {
    pub id: i64,
    pub created_unix_s: f64,
    pub kind: String,
    pub software_version: String,
    pub request: serde_json::Value,
}

/// Which of a report's stored texts to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportPart {
    Html,
    /// Table 11.2's statistics as CSV.
    Table11_2,
    /// Table 11.3's statistics as CSV.
    Table11_3,
}

impl ReportPart {
    fn column(self) -> &'static str {
        match self {
            ReportPart::Html => "html",
            ReportPart::Table11_2 => "table_11_2_csv",
            ReportPart::Table11_3 => "table_11_3_csv",
        }
    }
}

/// Stores `report` in one transaction; its id.
pub fn insert(store: &mut RunStore, report: &NewReport) -> Result<i64, StoreError> {
    let created = crate::store::now_unix_s();
    store.write(|tx| {
        tx.execute(
            "INSERT INTO reports (created_unix_s, kind, request_json, software_version,
                html, table_11_2_csv, table_11_3_csv)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            params![
                created,
                report.kind,
                report.request.to_string(),
                env!("CARGO_PKG_VERSION"),
                report.html,
                report.tables_csv[0],
                report.tables_csv[1],
            ],
        )?;
        Ok(tx.last_insert_rowid())
    })
}

/// The newest reports first, at most [`MAX_LISTED_REPORTS`].
pub fn list(store: &RunStore) -> Result<Vec<ReportSummary>, StoreError> {
    summaries(store, Listed::Reports)
}

/// The tables of the page's stored products, listed alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Listed {
    Reports,
    /// `crate::identify`'s.
    Identifications,
}

/// The newest rows of `table` first, at most [`MAX_LISTED_REPORTS`]: what
/// made each (its id, time, kind, software version and request), not its content.
pub(crate) fn summaries(store: &RunStore, table: Listed) -> Result<Vec<ReportSummary>, StoreError> {
    let table = match table {
        Listed::Reports => "reports",
        Listed::Identifications => "identifications",
    };
    let sql = format!(
        "SELECT id, created_unix_s, kind, software_version, request_json
         FROM {table} ORDER BY id DESC LIMIT ?1"
    );
    store.read(|db| {
        let mut query = db.prepare_cached(&sql)?;
        let rows = query.query_map([MAX_LISTED_REPORTS as i64], |r| {
            let request: String = r.get(4)?;
            Ok(ReportSummary {
                id: r.get(0)?,
                created_unix_s: r.get(1)?,
                kind: r.get(2)?,
                software_version: r.get(3)?,
                // Written by `insert` from a JSON value; unreadable text is shown as text.
                request: serde_json::from_str(&request).unwrap_or(serde_json::Value::String(request)),
            })
        })?;
        rows.collect()
    })
}

/// One stored text of report `id`, if it is stored.
pub fn part(store: &RunStore, id: i64, part: ReportPart) -> Result<Option<String>, StoreError> {
    let sql = format!("SELECT {} FROM reports WHERE id = ?1", part.column());
    store.read(|db| db.query_row(&sql, [id], |r| r.get(0)).optional())
}
