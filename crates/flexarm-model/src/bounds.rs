//! Upper bounds that keep every run finite. Rates, counts, durations and sizes
//! come from files and arguments; rather than cap each value, the library
//! checks the total work they imply before it starts (integrator steps, logged
//! rows, grid points, runs) and refuses with an error that names the limit and
//! how to stay under it. The numbers are documented in docs/experiment-file.md
//! and docs/robot-file.md; an optimised build takes about 7 µs per integrator
//! step and well under 1 ms per grid point, so each limit is minutes of work.

/// Integrator steps in one simulation run: controller samples × accelerometer
/// samples per controller period × integrator steps per accelerometer sample.
/// The default run (10 s at the 0.1 ms RK4 step) takes 10⁵; this allows a
/// thousand times that (10⁴ s simulated at the default step).
pub const MAX_INTEGRATOR_STEPS: f64 = 1e8;

/// Rows logged in one simulation run (each about 200 bytes in memory): 1000 s
/// at the default 1 kHz log rate.
pub const MAX_LOG_ROWS: f64 = 1e6;

/// Full-rate signal samples of one simulation run, the measures' input
/// (`sim::SignalSample`, 48 bytes each): 2000 s of a 5 kHz controller, 10⁴ s
/// of a 1 kHz one.
pub const MAX_SIGNAL_SAMPLES: f64 = 1e7;

/// Configurations of a modal map or a gain schedule (shoulder × elbow points);
/// the thesis' schedule has 21 × 32.
pub const MAX_GRID_POINTS: usize = 100_000;

/// Runs of one controller comparison (controllers × payloads × 2 tests × repeats);
/// the thesis' comparison has 100.
pub const MAX_COMPARISON_RUNS: usize = 10_000;

/// Size of a robot or experiment file (bytes); the embedded ones are about 3 kB.
pub const MAX_SETTINGS_FILE_BYTES: usize = 1 << 20;

/// Size of a `runs.csv` that `flexarm welch` reads (bytes); the thesis'
/// comparison writes about 100 kB.
pub const MAX_RUNS_CSV_BYTES: u64 = 64 << 20;

/// Refuses a robot or experiment file longer than [`MAX_SETTINGS_FILE_BYTES`]
/// before parsing it.
pub fn check_settings_file_size(source_name: &str, text: &str) -> Result<(), crate::toml_file::FileError> {
    if text.len() <= MAX_SETTINGS_FILE_BYTES {
        return Ok(());
    }
    Err(crate::toml_file::FileError {
        source_name: source_name.to_string(),
        line: None,
        key: "(file)".to_string(),
        reason: format!(
            "{} bytes is more than the limit of {MAX_SETTINGS_FILE_BYTES} bytes (1 MiB) for a settings file",
            text.len()
        ),
    })
}
