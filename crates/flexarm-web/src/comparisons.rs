//! The comparisons of two sets of stored runs, kept (issue 15 §2): each
//! `POST /api/compare` is stored with the sets' run ids and the comparison
//! as it was computed (`crate::compare`), so that it can be re-opened as
//! it was and recomputed from the same runs.

use crate::compare::MeasureComparison;
use crate::store::{RunStore, StoreError, json_column, now_unix_s};
use rusqlite::{OptionalExtension, params};
use serde::Serialize;

/// Most comparisons a listing gives.
pub const MAX_LISTED_COMPARISONS: usize = 1000;

/// A stored comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StoredComparison {
    pub id: i64,
    pub created_unix_s: f64,
    /// The run ids of set A and of set B.
    pub a: serde_json::Value,
    pub b: serde_json::Value,
    pub software_version: String,
    /// Per measure, as `POST /api/compare` gave it (`crate::compare::compare`).
    pub rows: serde_json::Value,
}

/// Stores the comparison `rows` of sets `a` and `b` in one transaction; its id.
pub fn insert(
    store: &mut RunStore,
    a: &[i64],
    b: &[i64],
    rows: &[MeasureComparison],
) -> Result<i64, StoreError> {
    let rows = serde_json::to_string(rows).unwrap_or_else(|_| "null".into());
    store.write(|tx| {
        tx.execute(
            "INSERT INTO comparisons (created_unix_s, a_json, b_json, software_version, result_json)
             VALUES (?1, ?2, ?3, ?4, ?5)",
            params![
                now_unix_s(),
                serde_json::json!(a).to_string(),
                serde_json::json!(b).to_string(),
                env!("CARGO_PKG_VERSION"),
                rows
            ],
        )?;
        Ok(tx.last_insert_rowid())
    })
}

fn read(r: &rusqlite::Row) -> rusqlite::Result<StoredComparison> {
    Ok(StoredComparison {
        id: r.get(0)?,
        created_unix_s: r.get(1)?,
        a: json_column(r, 2)?,
        b: json_column(r, 3)?,
        software_version: r.get(4)?,
        rows: json_column(r, 5)?,
    })
}

const COLUMNS: &str = "id, created_unix_s, a_json, b_json, software_version, result_json";

/// The newest comparisons first, at most [`MAX_LISTED_COMPARISONS`].
pub fn list(store: &RunStore) -> Result<Vec<StoredComparison>, StoreError> {
    store.read(|db| {
        let mut query = db.prepare_cached(&format!(
            "SELECT {COLUMNS} FROM comparisons ORDER BY id DESC LIMIT ?1"
        ))?;
        let rows = query.query_map([MAX_LISTED_COMPARISONS as i64], read)?;
        rows.collect()
    })
}

/// Comparison `id`, if it is stored.
pub fn get(store: &RunStore, id: i64) -> Result<Option<StoredComparison>, StoreError> {
    store.read(|db| {
        db.query_row(
            &format!("SELECT {COLUMNS} FROM comparisons WHERE id = ?1"),
            [id],
            read,
        )
        .optional()
    })
}
