//! The identifications in the history (the `identifications` table of
//! schema 5, `crate::store`): one row each, inserted in one transaction,
//! whole or not at all.

use crate::reports::history::{Listed, summaries};
use crate::store::{RunStore, StoreError, now_unix_s};
use rusqlite::{OptionalExtension, params};

/// What a finished identification brings to the history.
#[derive(Debug, Clone, PartialEq)]
pub struct NewIdentification {
    /// What made it: `modal-test` (the only kind so far).
    pub kind: String,
    /// The request as the page sent it, with the defaults filled in.
    pub request: serde_json::Value,
    /// The found modes beside the plant's (`super::result::ModalTestResult`).
    pub result: serde_json::Value,
    /// The self-contained HTML page, its figure inline.
    pub html: String,
}

/// An identification as a listing shows it: what made it, not its result.
pub type IdentificationSummary = crate::reports::history::ReportSummary;

/// Which of an identification's stored texts to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Html,
    /// The result as JSON text.
    Result,
}

/// Stores `new` in one transaction; its id.
pub fn insert(store: &mut RunStore, new: &NewIdentification) -> Result<i64, StoreError> {
    let created = now_unix_s();
    store.write(|tx| {
        tx.execute(
            "INSERT INTO identifications (created_unix_s, kind, request_json, software_version,
                result_json, html)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![
                created,
                new.kind,
                new.request.to_string(),
                env!("CARGO_PKG_VERSION"),
                new.result.to_string(),
                new.html,
            ],
        )?;
        Ok(tx.last_insert_rowid())
    })
}

/// The newest identifications first, at most
/// [`crate::reports::history::MAX_LISTED_REPORTS`].
pub fn list(store: &RunStore) -> Result<Vec<IdentificationSummary>, StoreError> {
    summaries(store, Listed::Identifications)
}

/// One stored text of identification `id`, if it is stored.
pub fn part(store: &RunStore, id: i64, part: Part) -> Result<Option<String>, StoreError> {
    let sql = match part {
        Part::Html => "SELECT html FROM identifications WHERE id = ?1",
        Part::Result => "SELECT result_json FROM identifications WHERE id = ?1",
    };
    store.read(|db| db.query_row(sql, [id], |r| r.get(0)).optional())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::{MIGRATIONS, RunFilter};
    use rusqlite::Connection;

    /// A history of the schema before this table's (runs and reports, no
    /// identifications) opens under the current schema with its runs and
    /// reports kept and an empty `identifications` table that takes one,
    /// read back as written. The migration is found by what it creates, so
    /// the test holds wherever it stands in the list.
    #[test]
    fn the_schema_before_gains_the_identifications_table() {
        let dir = std::env::temp_dir().join(format!("flexarm-identify-migrate-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mine = MIGRATIONS
            .iter()
            .position(|m| m.contains("CREATE TABLE identifications"))
            .unwrap();
        {
            let db = Connection::open(dir.join("flexarm.sqlite")).unwrap();
            for migration in &MIGRATIONS[..mine] {
                db.execute_batch(migration).unwrap();
            }
            db.pragma_update(None, "user_version", mine as i64).unwrap();
            db.execute_batch(
                "INSERT INTO runs (created_unix_s, controller, test, ending, software_version,
                    request_json, outcome_json, measures_json, frames_csv, fault_count)
                 VALUES (0, 'pd', 'tracking', 'finished', '0.1.0', '{}', '{}', '[]', '', 0);
                 INSERT INTO reports (created_unix_s, kind, request_json, software_version,
                    html, table_11_2_csv, table_11_3_csv)
                 VALUES (0, 'comparison', '{}', '0.1.0', '<html>', 'a', 'b');",
            )
            .unwrap();
        }
        let mut store = RunStore::open(&dir).unwrap();
        let version: i64 = store
            .read(|db| db.pragma_query_value(None, "user_version", |r| r.get(0)))
            .unwrap();
        assert_eq!(version, crate::store::SCHEMA_VERSION);
        assert_eq!(store.list(&RunFilter::default(), 10).unwrap().len(), 1);
        assert_eq!(crate::reports::history::list(&store).unwrap().len(), 1);
        assert!(list(&store).unwrap().is_empty());
        let new = NewIdentification {
            kind: "modal-test".into(),
            request: serde_json::json!({"seed": 3}),
            result: serde_json::json!({"found": []}),
            html: "<html>".into(),
        };
        let id = insert(&mut store, &new).unwrap();
        let listed = list(&store).unwrap();
        assert_eq!(
            (listed.len(), listed[0].id, &listed[0].request),
            (1, id, &new.request)
        );
        assert_eq!(part(&store, id, Part::Html).unwrap().as_deref(), Some("<html>"));
        assert_eq!(
            part(&store, id, Part::Result).unwrap().as_deref(),
            Some(r#"{"found":[]}"#)
        );
        assert_eq!(part(&store, id + 1, Part::Html).unwrap(), None);
        drop(store);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
