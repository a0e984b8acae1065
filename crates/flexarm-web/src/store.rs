//! The run history (issue 15 §2): every run kept in an embedded SQLite
//! database under the data folder (`DATA/flexarm.sqlite`), with its inputs
//! (the request as given, the software version) and its outputs (the
//! loop's outcome, the measures, every frame as CSV), so that any run can be
//! re-opened and reproduced. Write-ahead logging; a run is inserted in one
//! transaction, whole or not at all (a killed server loses no committed run
//! and leaves no half run); the schema's version is SQLite's `user_version`
//! and each migration is one step from the previous. The comparison
//! reports the page asks for (`crate::reports`) and its identifications
//! (`crate::identify`) are kept beside the runs, each in one row, committed whole.

use rusqlite::{Connection, OptionalExtension, params};
use serde::Serialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The schema this code reads and writes.
/// How long a write waits for another connection's transaction (s).
pub const BUSY_WAIT_S: f64 = 10.0;

pub const SCHEMA_VERSION: i64 = 5;

/// Most runs one listing returns.
pub const MAX_LISTED: usize = 10_000;

/// Each schema version's step from the one before (index 0: from empty to 1).
pub(crate) const MIGRATIONS: [&str; 5] = [
    "CREATE TABLE runs (
        id INTEGER PRIMARY KEY,
        created_unix_s REAL NOT NULL,
        controller TEXT NOT NULL,
        test TEXT NOT NULL,
        ending TEXT NOT NULL,
        software_version TEXT NOT NULL,
        request_json TEXT NOT NULL,
        outcome_json TEXT NOT NULL,
        measures_json TEXT NOT NULL,
        frames_csv TEXT NOT NULL
    );
    CREATE INDEX runs_by_controller ON runs (controller, id);",
    // 2: the fault count beside each run, so that a listing need not read the outcomes.
    "ALTER TABLE runs ADD COLUMN fault_count INTEGER NOT NULL DEFAULT 0;
     UPDATE runs SET fault_count = json_array_length(json_extract(outcome_json, '$.faults'));",
    // 3: the reports of the page (the comparison of Chapter 11), each whole:
    // the request, the HTML with its figures inline, and its tables as CSV.
    "CREATE TABLE reports (
        id INTEGER PRIMARY KEY,
        created_unix_s REAL NOT NULL,
        kind TEXT NOT NULL,
        request_json TEXT NOT NULL,
        software_version TEXT NOT NULL,
        html TEXT NOT NULL,
        table_11_2_csv TEXT NOT NULL,
        table_11_3_csv TEXT NOT NULL
    );",
    // 4: the comparisons of two sets of stored runs (`crate::comparisons`):
    // the sets' run ids and the comparison as computed then.
    "CREATE TABLE comparisons (
        id INTEGER PRIMARY KEY,
        created_unix_s REAL NOT NULL,
        a_json TEXT NOT NULL,
        b_json TEXT NOT NULL,
        software_version TEXT NOT NULL,
        result_json TEXT NOT NULL
    );",
    // 5: the identifications of the page (a modal test, `crate::identify`),
    // each whole: the request, the found modes beside the plant's as JSON,
    // and the HTML page with its figure inline.
    "CREATE TABLE identifications (
        id INTEGER PRIMARY KEY,
        created_unix_s REAL NOT NULL,
        kind TEXT NOT NULL,
        request_json TEXT NOT NULL,
        software_version TEXT NOT NULL,
        result_json TEXT NOT NULL,
        html TEXT NOT NULL
    );",
];

#[derive(Debug, Error)]
pub enum StoreError {
    /// (The database's error is in the message, not a source: a chain
    /// would say it twice.)
    #[error("the run history {path}: {cause}")]
    Database { path: PathBuf, cause: rusqlite::Error },
    #[error(
        "the run history {path} has schema version {found}, newer than this flexarm's {SCHEMA_VERSION}: use a newer flexarm"
    )]
    Newer { path: PathBuf, found: i64 },
}

/// One run as stored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StoredRun {
    pub id: i64,
    pub created_unix_s: f64,
    pub controller: String,
    pub test: String,
    pub ending: String,
    pub software_version: String,
    pub request: serde_json::Value,
    pub outcome: serde_json::Value,
    pub measures: serde_json::Value,
}

/// A run as a listing shows it: what it was and how it ended, not its record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub id: i64,
    pub created_unix_s: f64,
    pub controller: String,
    pub test: String,
    pub ending: String,
    pub fault_count: i64,
    pub measures: serde_json::Value,
}

/// What a new run brings to the history.
/// Which runs a listing keeps: every condition given must hold.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunFilter {
    /// A controller key.
    pub controller: Option<String>,
    /// `tracking`, `disturbance` or `motion`.
    pub test: Option<String>,
    /// How the run ended: `finished`, `stopped`, `tripped`.
    pub ending: Option<String>,
    /// Runs with (true) or without (false) a detected fault.
    pub faulted: Option<bool>,
    /// Text anywhere in the run's request (a shaper, a plant, a motion's keys,
    /// an experiment file's), ignoring case.
    pub text: Option<String>,
    /// Stored at or after / before these times (s since 1970, UTC).
    pub after_unix_s: Option<f64>,
    pub before_unix_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct NewRun {
    pub controller: String,
    pub test: String,
    pub ending: String,
    pub request: serde_json::Value,
    pub outcome: serde_json::Value,
    pub measures: serde_json::Value,
    pub frames_csv: String,
}

/// The history's database, open.
pub struct RunStore {
    path: PathBuf,
    db: Connection,
}

impl RunStore {
    /// Opens (or creates) the history in `dir`, migrating it to [`SCHEMA_VERSION`].
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
        let path = dir.join("flexarm.sqlite");
        let fail = |cause| StoreError::Database {
            path: path.clone(),
            cause,
        };
        let mut db = Connection::open(&path).map_err(fail)?;
        // Another server (or a reader) on the same history holds its lock
        // for a transaction at a time: wait for it rather than fail.
        db.busy_timeout(std::time::Duration::from_secs_f64(BUSY_WAIT_S))
            .map_err(fail)?;
        db.pragma_update(None, "journal_mode", "WAL").map_err(fail)?;
        db.pragma_update(None, "synchronous", "NORMAL").map_err(fail)?;
        // The version is read and the migrations applied under the write
        // lock, taken first: two servers opening one history at once
        // migrate it once, the second finding it done.
        let tx = db
            .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
            .map_err(fail)?;
        let found: i64 = tx
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .map_err(fail)?;
        if found > SCHEMA_VERSION {
            return Err(StoreError::Newer { path, found });
        }
        for migration in MIGRATIONS.iter().skip(found as usize) {
            tx.execute_batch(migration).map_err(fail)?;
        }
        tx.pragma_update(None, "user_version", SCHEMA_VERSION)
            .map_err(fail)?;
        tx.commit().map_err(fail)?;
        Ok(RunStore { path, db })
    }

    fn fail(&self, cause: rusqlite::Error) -> StoreError {
        StoreError::Database {
            path: self.path.clone(),
            cause,
        }
    }

    /// `read` on the open database, its error naming the history's file:
    /// for the other tables' accessors (`crate::reports`).
    pub(crate) fn read<T>(
        &self,
        read: impl FnOnce(&Connection) -> rusqlite::Result<T>,
    ) -> Result<T, StoreError> {
        read(&self.db).map_err(|e| self.fail(e))
    }

    /// `write` in one transaction, committed only if it succeeds: for the
    /// other tables' accessors (`crate::reports`).
    pub(crate) fn write<T>(
        &mut self,
        write: impl FnOnce(&rusqlite::Transaction) -> rusqlite::Result<T>,
    ) -> Result<T, StoreError> {
        let written = self.db.transaction().and_then(|tx| {
            let value = write(&tx)?;
            tx.commit()?;
            Ok(value)
        });
        written.map_err(|e| self.fail(e))
    }

    /// Stores `run` in one transaction; its id.
    pub fn insert(&mut self, run: &NewRun) -> Result<i64, StoreError> {
        let created = now_unix_s();
        let path = self.path.clone();
        let fail = |cause| StoreError::Database {
            path: path.clone(),
            cause,
        };
        let tx = self.db.transaction().map_err(fail)?;
        tx.execute(
            "INSERT INTO runs (created_unix_s, controller, test, ending, software_version,
                request_json, outcome_json, measures_json, frames_csv, fault_count)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
            params![
                created,
                run.controller,
                run.test,
                run.ending,
                env!("CARGO_PKG_VERSION"),
                run.request.to_string(),
                run.outcome.to_string(),
                run.measures.to_string(),
                run.frames_csv,
                run.outcome["faults"].as_array().map_or(0, Vec::len) as i64,
            ],
        )
        .map_err(fail)?;
        let id = tx.last_insert_rowid();
        tx.commit().map_err(fail)?;
        Ok(id)
    }

    /// The newest `limit` runs (at most [`MAX_LISTED`]) that pass `filter`, newest first.
    pub fn list(&self, filter: &RunFilter, limit: usize) -> Result<Vec<RunSummary>, StoreError> {
        let mut query = self
            .db
            .prepare_cached(
                "SELECT id, created_unix_s, controller, test, ending, fault_count, measures_json
                 FROM runs WHERE (?1 IS NULL OR controller = ?1)
                    AND (?2 IS NULL OR test = ?2)
                    AND (?3 IS NULL OR ending = ?3)
                    AND (?4 IS NULL OR (fault_count > 0) = ?4)
                    AND (?5 IS NULL OR instr(lower(request_json), lower(?5)) > 0)
                    AND (?6 IS NULL OR created_unix_s >= ?6)
                    AND (?7 IS NULL OR created_unix_s < ?7)
                 ORDER BY id DESC LIMIT ?8",
            )
            .map_err(|e| self.fail(e))?;
        let f = filter;
        let rows = query
            .query_map(
                params![
                    f.controller,
                    f.test,
                    f.ending,
                    f.faulted,
                    f.text,
                    f.after_unix_s,
                    f.before_unix_s,
                    limit.min(MAX_LISTED) as i64
                ],
                |r| {
                    Ok(RunSummary {
                        id: r.get(0)?,
                        created_unix_s: r.get(1)?,
                        controller: r.get(2)?,
                        test: r.get(3)?,
                        ending: r.get(4)?,
                        fault_count: r.get(5)?,
                        measures: json_column(r, 6)?,
                    })
                },
            )
            .map_err(|e| self.fail(e))?;
        rows.collect::<Result<_, _>>().map_err(|e| self.fail(e))
    }

    /// Run `id`, if it is stored.
    pub fn get(&self, id: i64) -> Result<Option<StoredRun>, StoreError> {
        self.db
            .query_row(
                "SELECT id, created_unix_s, controller, test, ending, software_version,
                    request_json, outcome_json, measures_json FROM runs WHERE id = ?1",
                [id],
                read_run,
            )
            .optional()
            .map_err(|e| self.fail(e))
    }

    /// Run `id`'s frames as CSV (the recorder's `frames.csv`), if it is stored.
    pub fn frames_csv(&self, id: i64) -> Result<Option<String>, StoreError> {
        self.db
            .query_row("SELECT frames_csv FROM runs WHERE id = ?1", [id], |r| r.get(0))
            .optional()
            .map_err(|e| self.fail(e))
    }
}

/// The time now (s since 1970, UTC), as the history stamps what it stores.
pub(crate) fn now_unix_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Column `i` of `r`, JSON text, parsed.
pub(crate) fn json_column(r: &rusqlite::Row, i: usize) -> rusqlite::Result<serde_json::Value> {
    let text: String = r.get(i)?;
    serde_json::from_str(&text)
        .map_err(|e| rusqlite::Error::FromSqlConversionFailure(i, rusqlite::types::Type::Text, Box::new(e)))
}

fn read_run(r: &rusqlite::Row) -> rusqlite::Result<StoredRun> {
    let json = |i: usize| json_column(r, i);
    Ok(StoredRun {
        id: r.get(0)?,
        created_unix_s: r.get(1)?,
        controller: r.get(2)?,
        test: r.get(3)?,
        ending: r.get(4)?,
        software_version: r.get(5)?,
        request: json(6)?,
        outcome: json(7)?,
        measures: json(8)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two servers on one history (two connections, opened at once, each
    /// inserting from its own thread) wait for each other: every run lands,
    /// each once.
    #[test]
    fn two_stores_on_one_history_both_write_every_run() {
        let dir = scratch("two-stores");
        let writers: Vec<_> = (0..2)
            .map(|w| {
                let dir = dir.clone();
                std::thread::spawn(move || {
                    let mut store = RunStore::open(&dir).unwrap();
                    for i in 0..20 {
                        let run = NewRun {
                            controller: format!("writer-{w}"),
                            test: "tracking".into(),
                            ending: "finished".into(),
                            request: serde_json::json!({ "i": i }),
                            outcome: serde_json::json!({ "faults": [] }),
                            measures: serde_json::json!([]),
                            frames_csv: String::new(),
                        };
                        store.insert(&run).unwrap();
                    }
                })
            })
            .collect();
        for w in writers {
            w.join().unwrap();
        }
        let store = RunStore::open(&dir).unwrap();
        for w in 0..2 {
            let filter = RunFilter {
                controller: Some(format!("writer-{w}")),
                ..RunFilter::default()
            };
            assert_eq!(store.list(&filter, 100).unwrap().len(), 20);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The history in `dir` marked one schema newer than this software's is refused, naming it.
    fn refuses_a_newer_schema(dir: &Path) {
        let db = Connection::open(dir.join("flexarm.sqlite")).unwrap();
        db.pragma_update(None, "user_version", SCHEMA_VERSION + 1)
            .unwrap();
        drop(db);
        let Err(StoreError::Newer { found, .. }) = RunStore::open(dir) else {
            panic!("a newer schema must be refused")
        };
        assert_eq!(found, SCHEMA_VERSION + 1);
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("flexarm-store-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A history written by schema 1 (no fault counts) opens under the
    /// current schema with each run's count taken from its outcome; a history from a
    /// newer flexarm is refused, naming the versions.
    #[test]
    fn migrations_carry_old_histories_forward_and_newer_ones_are_refused() {
        let dir = scratch("migrate");
        {
            let db = Connection::open(dir.join("flexarm.sqlite")).unwrap();
            db.execute_batch(MIGRATIONS[0]).unwrap();
            db.pragma_update(None, "user_version", 1).unwrap();
            db.execute(
                "INSERT INTO runs (created_unix_s, controller, test, ending, software_version,
                    request_json, outcome_json, measures_json, frames_csv)
                 VALUES (0, 'gs-lqr', 'tracking', 'finished', '0.1.0', '{}', ?1, '[]', '')",
                [r#"{"faults": [{"cause": 1}, {"cause": 2}]}"#],
            )
            .unwrap();
        }
        let store = RunStore::open(&dir).unwrap();
        let listed = store.list(&RunFilter::default(), 10).unwrap();
        assert_eq!((listed.len(), listed[0].fault_count), (1, 2));
        drop(store);
        refuses_a_newer_schema(&dir);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A history of schema 2 (runs, no reports) opens under the current
    /// schema with its runs kept and empty `reports` and `comparisons`
    /// tables, `reports` taking a report; a newer history is refused and
    /// left as it was.
    #[test]
    fn schema_2_gains_the_later_tables_and_a_newer_schema_is_refused() {
        const ONE_REPORT: &str = "INSERT INTO reports (created_unix_s, kind, request_json,
            software_version, html, table_11_2_csv, table_11_3_csv)
            VALUES (0, 'comparison', '{}', '0.1.0', '<html>', 'a', 'b')";
        let dir = scratch("migrate-2");
        {
            let db = Connection::open(dir.join("flexarm.sqlite")).unwrap();
            db.execute_batch(MIGRATIONS[0]).unwrap();
            db.execute_batch(MIGRATIONS[1]).unwrap();
            db.pragma_update(None, "user_version", 2).unwrap();
            db.execute(
                "INSERT INTO runs (created_unix_s, controller, test, ending, software_version,
                    request_json, outcome_json, measures_json, frames_csv, fault_count)
                 VALUES (0, 'pd', 'tracking', 'finished', '0.1.0', '{}', '{}', '[]', '', 0)",
                [],
            )
            .unwrap();
        }
        let mut store = RunStore::open(&dir).unwrap();
        assert_eq!(store.list(&RunFilter::default(), 10).unwrap().len(), 1);
        let version: i64 = store
            .read(|db| db.pragma_query_value(None, "user_version", |r| r.get(0)))
            .unwrap();
        assert_eq!(version, SCHEMA_VERSION);
        let rows_of = |store: &RunStore, table: &str| -> i64 {
            store
                .read(|db| db.query_row(&format!("SELECT count(*) FROM {table}"), [], |r| r.get(0)))
                .unwrap()
        };
        let count = |store: &RunStore| rows_of(store, "reports");
        assert_eq!(count(&store), 0);
        assert_eq!(rows_of(&store, "comparisons"), 0);
        store.write(|tx| tx.execute(ONE_REPORT, [])).unwrap();
        assert_eq!(count(&store), 1);
        // A failed write is rolled back whole.
        let failed = store.write(|tx| {
            tx.execute(ONE_REPORT, [])?;
            tx.execute("INSERT INTO no_such_table VALUES (1)", [])
        });
        assert!(matches!(failed, Err(StoreError::Database { .. })));
        assert_eq!(count(&store), 1);
        drop(store);
        refuses_a_newer_schema(&dir);
        let db = Connection::open(dir.join("flexarm.sqlite")).unwrap();
        let reports: i64 = db
            .query_row("SELECT count(*) FROM reports", [], |r| r.get(0))
            .unwrap();
        assert_eq!(reports, 1, "a refused history is left as it was");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
