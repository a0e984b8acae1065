//! The run history's speed (issue 15 §5): listing 10 000 runs (goal
//! ≤ 100 ms) and opening one with its 10 s of frames at 1 kHz (goal ≤ 200 ms).

use flexarm_web::store::{NewRun, RunStore};
use std::sync::OnceLock;

fn main() {
    divan::main();
}

const RUNS: usize = 10_000;

/// A history of 10 000 runs, made once: small measures, an outcome with
/// two faults, and 10 001 frame lines on the last one.
fn history() -> &'static (std::path::PathBuf, i64) {
    static HISTORY: OnceLock<(std::path::PathBuf, i64)> = OnceLock::new();
    HISTORY.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("flexarm-history-bench-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("a scratch folder");
        let mut store = RunStore::open(&dir).expect("a history");
        let measures = serde_json::json!([
            {"key": "theta1_ss_deg", "label": "θ1 steady-state error (deg)", "value": 0.11, "note": null},
            {"key": "delta_y_max_mm", "label": "δy max after manoeuvre (mm)", "value": 22.6, "note": null},
        ]);
        let frames: String = (0..=10_000)
            .map(|k| format!("{k},{},running,0,0.1,0.2,0.3\n", k as f64 * 1e-3))
            .collect();
        let mut last = 0;
        for k in 0..RUNS {
            let run = NewRun {
                controller: ["pd", "gs-lqr", "mrac"][k % 3].into(),
                test: "tracking".into(),
                ending: "finished".into(),
                request: serde_json::json!({"controller": "pd", "duration_s": 10.0}),
                outcome: serde_json::json!({"faults": [{"time_s": 1.2}, {"time_s": 1.3}], "cycles": 10_001}),
                measures: measures.clone(),
                frames_csv: if k + 1 == RUNS {
                    frames.clone()
                } else {
                    String::new()
                },
            };
            last = store.insert(&run).expect("inserted");
        }
        (dir, last)
    })
}

#[divan::bench(sample_count = 10)]
fn list_10000_runs(bencher: divan::Bencher) {
    let (dir, _) = history();
    let store = RunStore::open(dir).expect("the history");
    bencher.bench_local(|| {
        let runs = store
            .list(&flexarm_web::store::RunFilter::default(), RUNS)
            .expect("listed");
        assert_eq!(runs.len(), RUNS);
        runs
    });
}

#[divan::bench(sample_count = 10)]
fn open_a_run_and_its_frames(bencher: divan::Bencher) {
    let (dir, last) = history();
    let store = RunStore::open(dir).expect("the history");
    bencher.bench_local(|| {
        (
            store.get(*last).expect("read"),
            store.frames_csv(*last).expect("read"),
        )
    });
}
