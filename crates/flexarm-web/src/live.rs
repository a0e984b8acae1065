//! Runs on the wall clock that the page watches as they go (issue 15 §1):
//! each runs on its own thread through the runtime's loop, its frames
//! decimated to the display rate and broadcast as JSON to any WebSocket
//! that listens (a slow page misses samples, never the stored run, which
//! keeps every frame); the E-stop is a flag the loop reads every cycle. When
//! the run ends it is stored in the history and the listeners are told.

use crate::runs::{Prepared, run_prepared};
use crate::store::RunStore;
use flexarm_rt::runtime::Frame;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::broadcast;

/// Samples a second a page is sent (at most).
pub const DISPLAY_RATE_HZ: f64 = 30.0;

/// Messages a listener may fall behind by before it misses some.
const BACKLOG: usize = 1024;

/// One run going on.
pub struct LiveRun {
    pub samples: broadcast::Sender<String>,
    pub estop: Arc<AtomicBool>,
}

/// The runs going on, by their live id.
#[derive(Default)]
pub struct LiveRuns {
    next: AtomicU64,
    runs: Mutex<HashMap<u64, Arc<LiveRun>>>,
}

impl LiveRuns {
    fn locked(&self) -> std::sync::MutexGuard<'_, HashMap<u64, Arc<LiveRun>>> {
        self.runs.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Run `id`, if it is still going.
    pub fn get(&self, id: u64) -> Option<Arc<LiveRun>> {
        self.locked().get(&id).cloned()
    }

    /// Starts `prepared` on its own thread; its live id. When it ends it is
    /// stored in `store`, and a last message says so: `{"done": true,
    /// "run": ID, "ending": …}` (or `{"done": true, "error": …}`).
    pub fn start(self: &Arc<Self>, prepared: Prepared, store: Arc<Mutex<RunStore>>) -> u64 {
        let id = self.next.fetch_add(1, Ordering::Relaxed) + 1;
        let (samples, _) = broadcast::channel(BACKLOG);
        let run = Arc::new(LiveRun {
            samples,
            estop: Arc::new(AtomicBool::new(false)),
        });
        self.locked().insert(id, Arc::clone(&run));
        let every = ((1.0 / DISPLAY_RATE_HZ) / prepared.period_s()).round().max(1.0) as u64;
        let runs = Arc::clone(self);
        std::thread::spawn(move || {
            let mut watch = |frame: &Frame| {
                if frame.cycle.is_multiple_of(every) {
                    let _ = run.samples.send(sample_json(frame));
                }
            };
            let last = match run_prepared(prepared, &mut watch, &run.estop) {
                Ok(record) => {
                    let stored = store.lock().unwrap_or_else(|p| p.into_inner()).insert(&record);
                    match stored {
                        Ok(run_id) => {
                            serde_json::json!({ "done": true, "run": run_id, "ending": record.ending })
                        }
                        Err(e) => serde_json::json!({ "done": true, "error": e.to_string() }),
                    }
                }
                Err(e) => serde_json::json!({ "done": true, "error": e.to_string() }),
            };
            let _ = run.samples.send(last.to_string());
            runs.locked().remove(&id);
        });
        id
    }
}

/// A frame as the page plots it.
fn sample_json(f: &Frame) -> String {
    serde_json::json!({
        "t": f.time_s,
        "state": f.state.key(),
        "fallback": f.fallback,
        "angles": &f.angles_rad[..f.joints],
        "reference": &f.reference_rad[..f.joints],
        "volts": &f.volts_v[..f.joints],
        "accelerations": &f.accelerations_m_s2[..f.channels],
    })
    .to_string()
}
