//! Runs on the wall clock that the page watches as they go (issue 15 §1):
//! each runs on its own thread through the runtime's loop; its frames are
//! gathered into batches sent at the display rate as JSON to any WebSocket
//! that listens, every cycle's sample in them (the plot decimates what it
//! draws, not what it receives; a page too slow to keep up misses whole
//! batches, never the stored run, which keeps every frame); the E-stop is a
//! flag the loop reads every cycle. Events (state changes, faults and the
//! fallback) go as they happen, `{"event": …}`. When the run ends it is
//! stored in the history and the listeners are told.

use crate::runs::{Controls, Prepared, Watched, run_prepared};
use crate::store::RunStore;
use flexarm_model::arm_points::arm_points;
use flexarm_model::kinematics::DOF;
use flexarm_model::model::Model;
use flexarm_rt::runtime::Frame;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::broadcast;

/// Batches a second a page is sent: twice the 30 frames a second the plots
/// must keep up (issue 15 §5), so a redraw never waits for data.
pub const DISPLAY_RATE_HZ: f64 = 60.0;

/// Most runs going on at once: each takes a thread on the wall clock, and
/// more would only make each other late.
pub const MAX_LIVE_RUNS: usize = 4;

/// Messages a listener may fall behind by before it misses some.
const BACKLOG: usize = 1024;

/// One run going on.
pub struct LiveRun {
    pub samples: broadcast::Sender<String>,
    pub controls: Controls,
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

    /// Presses the E-stop of every run going on (the server stopping).
    pub fn estop_all(&self) {
        for run in self.locked().values() {
            run.controls.estop();
        }
    }

    /// How many runs are going on (not yet stored).
    pub fn going(&self) -> usize {
        self.locked().len()
    }

    /// Run `id`, if it is still going.
    pub fn get(&self, id: u64) -> Option<Arc<LiveRun>> {
        self.locked().get(&id).cloned()
    }

    /// Starts `prepared` on its own thread; its live id, or `None` when
    /// [`MAX_LIVE_RUNS`] are going on. When it ends it is stored in `store`,
    /// and a last message says so: `{"done": true, "run": ID, "ending": …}`
    /// (or `{"done": true, "error": …}`).
    /// The 3D view's points come from `model`, the design model, at each
    /// batch's last estimate.
    pub fn start(
        self: &Arc<Self>,
        prepared: Prepared,
        store: Arc<Mutex<RunStore>>,
        model: Model,
    ) -> Option<u64> {
        let id = self.next.fetch_add(1, Ordering::Relaxed) + 1;
        let (samples, _) = broadcast::channel(BACKLOG);
        let run = Arc::new(LiveRun {
            samples,
            controls: Controls::default(),
        });
        {
            let mut going = self.locked();
            if going.len() >= MAX_LIVE_RUNS {
                return None;
            }
            going.insert(id, Arc::clone(&run));
        }
        let every = ((1.0 / DISPLAY_RATE_HZ) / prepared.period_s()).round().max(1.0) as usize;
        let runs = Arc::clone(self);
        std::thread::spawn(move || {
            let mut batch = Batch::with_capacity(every, model, prepared.estimate_columns());
            let mut watch = |watched: Watched| match watched {
                Watched::Frame(frame) => {
                    batch.push(frame);
                    if batch.len() == every {
                        let _ = run.samples.send(batch.take_json());
                    }
                }
                // An event goes at once, after the samples before it.
                Watched::Event(event) => {
                    if !batch.is_empty() {
                        let _ = run.samples.send(batch.take_json());
                    }
                    let _ = run
                        .samples
                        .send(serde_json::json!({ "event": event }).to_string());
                }
            };
            let last = match run_prepared(prepared, &mut watch, &run.controls) {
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
            if !batch.is_empty() {
                let _ = run.samples.send(batch.take_json());
            }
            let _ = run.samples.send(last.to_string());
            runs.locked().remove(&id);
        });
        Some(id)
    }
}

/// The 3D view's points of `model` at q (eq 6.26: rad, m), rigid and
/// deflected (m, base frame), and whether q deflects it at all.
pub(crate) fn points_json(model: &Model, q: &[f64; DOF]) -> serde_json::Value {
    let p = arm_points(model, q);
    serde_json::json!({
        "deflected": q[3..].iter().any(|&d| d != 0.0),
        "shoulder_m": p.shoulder_m, "elbow_rigid_m": p.elbow_rigid_m, "elbow_m": p.elbow_m,
        "tip_rigid_m": p.tip_rigid_m, "tip_m": p.tip_m,
    })
}

/// Consecutive cycles' samples, by channel, as the page plots them: the
/// time (s), each joint's measured and desired angle (rad) and volts (V),
/// each accelerometer channel (m/s², conditioned; [a2y, a2z, a3y, a3z] on
/// the thesis arm, docs/conventions.md), the controller's estimated
/// coordinates (rad, m), with the safety state and the fallback flag of the
/// batch's last cycle, the frames the ring dropped, and the arm's points
/// at the last cycle for the 3D view (`flexarm_model::arm_points`: deflected
/// by the estimate where the controller has one of the design model's q).
struct Batch {
    model: Model,
    estimates: Vec<Vec<f64>>,
    last_q: Option<[f64; DOF]>,
    first_cycle: u64,
    time_s: Vec<f64>,
    angles_rad: Vec<Vec<f64>>,
    reference_rad: Vec<Vec<f64>>,
    volts_v: Vec<Vec<f64>>,
    accelerations_m_s2: Vec<Vec<f64>>,
    lost: u64,
    state: &'static str,
    fallback: bool,
    capacity: usize,
}

impl Batch {
    fn with_capacity(capacity: usize, model: Model, estimate_columns: usize) -> Self {
        Batch {
            model,
            estimates: vec![Vec::with_capacity(capacity); estimate_columns],
            last_q: None,
            first_cycle: 0,
            time_s: Vec::with_capacity(capacity),
            angles_rad: Vec::new(),
            reference_rad: Vec::new(),
            volts_v: Vec::new(),
            accelerations_m_s2: Vec::new(),
            lost: 0,
            state: "",
            fallback: false,
            capacity,
        }
    }

    fn len(&self) -> usize {
        self.time_s.len()
    }

    fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    fn push(&mut self, f: &Frame) {
        if self.is_empty() {
            self.first_cycle = f.cycle;
        }
        let capacity = self.capacity;
        let append = |columns: &mut Vec<Vec<f64>>, values: &[f64]| {
            columns.resize_with(values.len(), || Vec::with_capacity(capacity));
            for (column, &v) in columns.iter_mut().zip(values) {
                column.push(v);
            }
        };
        self.time_s.push(f.time_s);
        append(&mut self.angles_rad, &f.angles_rad[..f.joints]);
        append(&mut self.reference_rad, &f.reference_rad[..f.joints]);
        append(&mut self.volts_v, &f.volts_v[..f.joints]);
        append(&mut self.accelerations_m_s2, &f.accelerations_m_s2[..f.channels]);
        // A fixed set of estimate columns, a cycle without an estimate (the
        // fallback PD drove it) a gap: NaN, JSON's null.
        let estimate = f.estimated_coordinates();
        for (k, column) in self.estimates.iter_mut().enumerate() {
            column.push(estimate.get(k).copied().unwrap_or(f64::NAN));
        }
        self.last_q = match <[f64; DOF]>::try_from(f.estimated_coordinates()) {
            Ok(q) => Some(q),
            // No estimate of the design model's q: the rigid arm at the encoders.
            Err(_) => (f.joints == 3).then(|| {
                let mut q = [0.0; DOF];
                q[..3].copy_from_slice(&f.angles_rad[..3]);
                q
            }),
        };
        self.lost += f.lost_before;
        self.state = f.state.key();
        self.fallback = f.fallback;
    }

    /// The batch as JSON, emptied for the next one.
    fn take_json(&mut self) -> String {
        let arm = self.last_q.map(|q| points_json(&self.model, &q));
        let text = serde_json::json!({
            "cycle": self.first_cycle,
            "state": self.state,
            "fallback": self.fallback,
            "lost": self.lost,
            "t": &self.time_s,
            "angles_rad": &self.angles_rad,
            "reference_rad": &self.reference_rad,
            "volts_v": &self.volts_v,
            "accelerations_m_s2": &self.accelerations_m_s2,
            "estimates": &self.estimates,
            "arm_m": arm,
        })
        .to_string();
        self.time_s.clear();
        for column in [
            &mut self.angles_rad,
            &mut self.reference_rad,
            &mut self.volts_v,
            &mut self.accelerations_m_s2,
            &mut self.estimates,
        ] {
            column.iter_mut().for_each(Vec::clear);
        }
        self.lost = 0;
        text
    }
}
