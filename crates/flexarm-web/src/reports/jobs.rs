//! Long work the page starts and polls: a comparison (its runs spread over
//! all cores) or an identification (`crate::identify`) runs on its own
//! thread, reports its progress, and ends stored in the history or failed
//! with the reason.
//!
//! The table of jobs is the process's own ([`JOBS`]), not the app state's:
//! the state is shared with the other handlers, and a router is made anew
//! for each request in the tests, so a job must outlive any one router.

use crate::api::AppState;
use crate::reports::history::{self, NewReport};
use flexarm_report::compare::{self, ComparisonReport, TABLES};
use flexarm_study::comparison::ComparisonPlan;
use flexarm_study::experiments::StandardTest;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock, Mutex, MutexGuard};

/// Most jobs running at once, of either kind: each comparison already uses every core.
pub const MAX_RUNNING: usize = 2;
/// Finished jobs remembered for polling; the oldest are forgotten first
/// (their reports stay in the history).
pub const MAX_REMEMBERED: usize = 1000;

/// The process's jobs.
pub static JOBS: LazyLock<Jobs> = LazyLock::new(Jobs::default);

/// Where a job is.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobState {
    Running,
    Done,
    Failed,
}

/// What a job makes, and where it is stored once done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobKind {
    /// The comparison of Chapter 11: a report (`reports` table).
    #[default]
    Comparison,
    /// A modal test: an identification (`identifications` table).
    Identification,
}

impl JobKind {
    fn name(self) -> &'static str {
        match self {
            JobKind::Comparison => "comparison",
            JobKind::Identification => "identification",
        }
    }
}

/// A job as `GET /api/jobs/{id}` shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JobStatus {
    pub job: u64,
    pub kind: JobKind,
    pub state: JobState,
    /// Steps done over steps planned, 0-1; 1 once done.
    pub fraction: f64,
    /// A comparison's runs done of those planned; an identification's
    /// samples of the record simulated (its analysis is the last step).
    pub runs_done: usize,
    pub runs_total: usize,
    /// Why it failed; `null` otherwise.
    pub error: Option<String>,
    /// A comparison's stored report's id once done; `null` before and for an identification.
    pub report: Option<i64>,
    /// An identification's stored id once done; `null` before and for a comparison.
    pub identification: Option<i64>,
}

/// One job's progress, written by its thread and read by the handlers.
#[derive(Debug, Default)]
struct Job {
    kind: JobKind,
    done: AtomicUsize,
    total: AtomicUsize,
    /// `None` while running; the report's id or the error once finished.
    ending: Mutex<Option<Result<i64, String>>>,
}

/// The table of jobs by id.
#[derive(Debug, Default)]
pub struct Jobs {
    next: AtomicU64,
    jobs: Mutex<BTreeMap<u64, Arc<Job>>>,
}

/// Why a job was not started.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{running} jobs (comparisons or identifications) are running, the most at once: wait for one to finish"
)]
pub struct Busy {
    pub running: usize,
}

fn guard<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Job {
    fn running(&self) -> bool {
        guard(&self.ending).is_none()
    }
}

impl Jobs {
    /// Starts the comparison `plan` on the arm of `state` (the thesis arm) on a
    /// thread of its own; the report, once made, is stored with `request`.
    /// Its id, or [`Busy`] when [`MAX_RUNNING`] are running.
    pub fn start_comparison(
        &self,
        state: Arc<AppState>,
        plan: ComparisonPlan,
        request: serde_json::Value,
    ) -> Result<u64, Busy> {
        let tests = StandardTest::ALL.len();
        let runs = [
            plan.controllers.len(),
            plan.payload_deltas_kg.len(),
            tests,
            plan.repeats,
        ];
        let work =
            move |progress: &(dyn Fn(usize, usize) + Sync)| comparison(&state, &plan, request, progress);
        self.start(JobKind::Comparison, runs.iter().product(), work)
    }

    /// Starts `work` of `kind` in `total` steps on a thread of its own:
    /// `work` reports (steps done, steps planned) to the progress it is given
    /// and ends with the stored row's id or the reason it failed. The job's
    /// id, or [`Busy`] when [`MAX_RUNNING`] are running.
    pub(crate) fn start(
        &self,
        kind: JobKind,
        total: usize,
        work: impl FnOnce(&(dyn Fn(usize, usize) + Sync)) -> Result<i64, String> + Send + 'static,
    ) -> Result<u64, Busy> {
        let job = Arc::new(Job {
            kind,
            ..Job::default()
        });
        job.total.store(total, Ordering::Relaxed);
        let id = {
            let mut jobs = guard(&self.jobs);
            let running = jobs.values().filter(|j| j.running()).count();
            if running >= MAX_RUNNING {
                return Err(Busy { running });
            }
            let finished: Vec<u64> = jobs
                .iter()
                .filter(|(_, j)| !j.running())
                .map(|(&id, _)| id)
                .collect();
            for old in finished
                .iter()
                .take(finished.len().saturating_sub(MAX_REMEMBERED - 1))
            {
                jobs.remove(old);
            }
            let id = self.next.fetch_add(1, Ordering::Relaxed) + 1;
            jobs.insert(id, Arc::clone(&job));
            id
        };
        std::thread::spawn(move || {
            let progress = |done: usize, total: usize| {
                job.total.store(total, Ordering::Relaxed);
                job.done.fetch_max(done, Ordering::Relaxed);
            };
            // A panic is a failed job, never a job that runs for ever.
            let work = std::panic::AssertUnwindSafe(|| work(&progress));
            let ending = std::panic::catch_unwind(work)
                .unwrap_or_else(|_| Err(format!("the {} stopped on an internal error", kind.name())));
            *guard(&job.ending) = Some(ending);
        });
        Ok(id)
    }

    /// Job `id`'s status, if it is remembered.
    pub fn status(&self, id: u64) -> Option<JobStatus> {
        let job = guard(&self.jobs).get(&id).cloned()?;
        let ending = guard(&job.ending).clone();
        let (runs_done, runs_total) = (
            job.done.load(Ordering::Relaxed),
            job.total.load(Ordering::Relaxed),
        );
        let (state, error, stored) = match ending {
            None => (JobState::Running, None, None),
            Some(Ok(stored)) => (JobState::Done, None, Some(stored)),
            Some(Err(error)) => (JobState::Failed, Some(error), None),
        };
        let of = |kind: JobKind| stored.filter(|_| job.kind == kind);
        let fraction = match (&state, runs_total) {
            (JobState::Done, _) => 1.0,
            (_, 0) => 0.0,
            _ => runs_done as f64 / runs_total as f64,
        };
        Some(JobStatus {
            job: id,
            kind: job.kind,
            state,
            fraction,
            runs_done,
            runs_total,
            error,
            report: of(JobKind::Comparison),
            identification: of(JobKind::Identification),
        })
    }
}

/// Runs `plan`, makes its report and stores it; the report's id.
fn comparison(
    state: &AppState,
    plan: &ComparisonPlan,
    request: serde_json::Value,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<i64, String> {
    let failed = |e: &dyn std::fmt::Display| e.to_string();
    let designs = state.lab.designs();
    let report = ComparisonReport::run(designs, None, plan, progress).map_err(|e| failed(&e))?;
    let new = new_report(&report, &state.lab.model().name, request).map_err(|e| failed(&e))?;
    let mut store = guard(&state.store);
    history::insert(&mut store, &new).map_err(|e| failed(&e))
}

/// The stored form of `report` of the comparison on `robot`: its HTML with
/// the figures inline and its tables.
pub fn new_report(
    report: &ComparisonReport,
    robot: &str,
    request: serde_json::Value,
) -> Result<NewReport, flexarm_report::ReportError> {
    let title = report.title(robot, None);
    let figures = compare::run_figures(&report.comparison)?;
    let html = report.html(&title, &figures, None);
    let [tracking, disturbance] = TABLES.map(|(test, _)| compare::table_csv(&report.comparison, test));
    Ok(NewReport {
        kind: "comparison".into(),
        request,
        html,
        tables_csv: [tracking?, disturbance?],
    })
}
