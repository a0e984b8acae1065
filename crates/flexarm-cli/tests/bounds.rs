//! No command hangs or aborts on settings that imply endless work: each is
//! refused quickly with a message naming the limit. The binary runs as a
//! child process killed after a timeout, so a hang fails the test.

mod common;

use common::{robot_file, scratch_dir};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `flexarm args`; panics if it has not finished after `seconds`.
fn flexarm_within(seconds: u64, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("flexarm runs");
    let started = Instant::now();
    while child.try_wait().expect("flexarm waits").is_none() {
        if started.elapsed() > Duration::from_secs(seconds) {
            child.kill().ok();
            child.wait().ok();
            panic!("flexarm {args:?} still running after {seconds} s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().expect("flexarm output")
}

/// Runs `flexarm args`, which must fail within 60 s; returns its stderr.
fn refused(args: &[&str]) -> String {
    let out = flexarm_within(60, args);
    assert!(!out.status.success(), "flexarm {args:?} succeeded");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A base inertia of 1e-20 kg·m² passed validation, and `modal` at
/// (0, 40°, −40°) looped forever in nalgebra's uncapped QR iteration. Now it
/// ends at once with an error naming the robot file.
#[test]
fn modal_on_an_ill_conditioned_robot_ends_with_an_error() {
    let dir = scratch_dir("modal");
    let robot = robot_file(
        &dir,
        "tiny-base.toml",
        "inertia_kg_m2 = 2.4",
        "inertia_kg_m2 = 1e-20",
    );
    let err = refused(&["modal", "--robot", &robot, "--at", "0,40,-40"]);
    assert!(err.contains("tiny-base.toml"), "{err}");
}

/// A 1e9 s run aborted on allocation; a 1 ps step or a 1e9 Hz controller ran
/// for days. Each is refused before it starts, naming the limit.
#[test]
fn simulate_refuses_runs_beyond_the_work_limits() {
    let dir = scratch_dir("simulate");
    let out = dir.to_str().unwrap();
    let err = refused(&["simulate", "--duration", "1e9", "--out", out]);
    assert!(
        err.contains("integrator steps, more than the limit of 1e8"),
        "{err}"
    );
    let err = refused(&["simulate", "--step", "1e-12", "--out", out]);
    assert!(err.contains("integrator steps"), "{err}");
    let err = refused(&["simulate", "--duration", "2000", "--out", out]);
    assert!(err.contains("logged rows, more than the limit of 1e6"), "{err}");
    let exp = dir.join("fast.toml");
    // A controller rate beyond the runtime's is refused at its key before any work is sized.
    std::fs::write(&exp, "[pd]\nsample_rate_hz = 1e9\n").unwrap();
    let err = refused(&["simulate", "--experiment", exp.to_str().unwrap(), "--out", out]);
    assert!(
        err.contains("fast.toml:2: pd.sample_rate_hz: must be in [1, 100000] Hz"),
        "{err}"
    );
    let err = refused(&["compare", "--repeats", "1000000000", "--out", out]);
    assert!(
        err.contains("comparison runs, more than the limit of 1e4"),
        "{err}"
    );
}

/// A 1000 × 1000 modal map or a schedule on a 10⁻⁵ rad grid ran for hours
/// (or aborted on allocation): refused at once.
#[test]
fn huge_grids_are_refused() {
    let dir = scratch_dir("grids");
    let out = dir.to_str().unwrap();
    let err = refused(&[
        "modal-map",
        "--shoulder",
        "-30:89.9:0.1",
        "--elbow",
        "-50:49.9:0.1",
        "--out",
        out,
    ]);
    assert!(
        err.contains("1200000 configurations exceeds the limit of 100000"),
        "{err}"
    );
    // A frequency range whose TO/FROM overflows hung the plot's log axis.
    let err = refused(&[
        "frf",
        "--at",
        "0,0,0",
        "--input",
        "base",
        "--output",
        "theta1",
        "--range",
        "1e-200:1e200",
        "--out",
        out,
    ]);
    assert!(err.contains("at most 30 decades"), "{err}");
    let file = dir.join("s.json");
    let err = refused(&["schedule", "--step", "1e-5", "--out", file.to_str().unwrap()]);
    assert!(err.contains("exceeds the limit of 100000"), "{err}");
}

/// Files read have a size limit: a 2 MB robot file and an oversize runs.csv
/// are refused with the limit.
#[test]
fn oversize_input_files_are_refused() {
    let dir = scratch_dir("files");
    let robot = robot_file(
        &dir,
        "big.toml",
        "[masses]",
        &format!("{}[masses]", "# pad\n".repeat(400_000)),
    );
    let err = refused(&["modal", "--robot", &robot, "--at", "0,40,-40"]);
    assert!(
        err.contains("big.toml is larger than the limit of 1048576 bytes"),
        "{err}"
    );
    let runs = dir.join("runs.csv");
    let row = "pd,0.0,tracking,0,1,theta1_max_deg,1.0\n";
    let text = format!(
        "controller,payload_delta_kg,test,repeat,seed,measure,value\n{}",
        row.repeat(1_800_000)
    );
    std::fs::write(&runs, text).unwrap();
    let err = refused(&[
        "welch",
        "--runs",
        runs.to_str().unwrap(),
        "--a",
        "pd",
        "--b",
        "mrac",
        "--measure",
        "theta1_max_deg",
    ]);
    assert!(err.contains("larger than the limit of 67108864 bytes"), "{err}");
}
