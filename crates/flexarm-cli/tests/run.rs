//! `flexarm run` (issue 14 §5): a sensor fault falls back and the run goes
//! on; an encoder fault, a killed plant or a killed run leave a complete,
//! readable record, and the run exits non-zero naming the fault; bad input
//! is refused before anything moves.

mod common;

use common::{flexarm, scratch_dir};
use flexarm_rt::replay::ReplayHardware;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn text(o: &std::process::Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Every data line of a recorded frames.csv has the header's columns.
fn whole_lines(frames: &str) -> usize {
    let mut lines = frames.lines();
    let columns = lines.next().unwrap().split(',').count();
    lines
        .filter(|l| !l.starts_with('#'))
        .inspect(|l| assert_eq!(l.split(',').count(), columns, "{l}"))
        .count()
}

#[test]
fn a_dead_accelerometer_under_gs_lqr_falls_back_and_the_run_goes_on() {
    let dir = scratch_dir("run-fallback");
    let out = dir.join("out");
    let o = flexarm(&[
        "run",
        "--controller",
        "gs-lqr",
        "--duration",
        "2",
        "--fault",
        "accelerometer-dead:3@1.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("accelerometer channel 3 is dead") && stderr.contains("fell back to PD"),
        "{stderr}"
    );
    assert!(
        stdout.contains("Finished after 2001 cycles") && stdout.contains("on the fallback from cycle"),
        "{stdout}"
    );
    let frames = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    assert_eq!(whole_lines(&frames), 2001);
    assert!(
        frames
            .trim_end()
            .lines()
            .last()
            .unwrap()
            .starts_with("# end: 2001 cycles")
    );
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(events.contains("\"fell_back\":true"), "{events}");
    let timing = std::fs::read_to_string(out.join("timing.csv")).unwrap();
    assert!(
        timing.starts_with("histogram,upper_bound_ns,count\ncompute,"),
        "{timing}"
    );
    // The record replays: the same controller writes the same volts.
    let replayed = dir.join("replayed");
    let o = flexarm(&[
        "run",
        "--controller",
        "gs-lqr",
        "--duration",
        "2",
        "--backend",
        "replay",
        "--replay",
        out.to_str().unwrap(),
        "--out",
        replayed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_encoder_fault_stops_the_arm_and_the_run_exits_naming_it() {
    let dir = scratch_dir("run-encoder");
    let out = dir.join("out");
    let o = flexarm(&[
        "run",
        "--duration",
        "2",
        "--fault",
        "encoder-cable:1@0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, stderr) = text(&o);
    assert!(!o.status.success());
    assert!(stderr.contains("encoder 2 cable failure at 0.5000 s"), "{stderr}");
    let frames = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    assert!(
        frames.trim_end().ends_with("ending Tripped"),
        "{}",
        frames.lines().last().unwrap()
    );
    // 0.5 s at 5 kHz, and the stopping cycle.
    assert_eq!(whole_lines(&frames), 2501);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `flexarm plant` killed 0.5 s into a wall-clock run: the run stops the
/// arm with the plant lost, exits non-zero naming it, its record complete.
#[test]
fn a_killed_plant_stops_the_run_with_its_record_complete() {
    let dir = scratch_dir("run-killed-plant");
    let out = dir.join("out");
    let mut plant = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        // A patient watchdog: a loaded machine may stall the run for 20 ms.
        .args(["plant", "--listen", "127.0.0.1:0", "--watchdog-ms", "5000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(plant.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line.trim().strip_prefix("listening on ").unwrap().to_string();
    let run = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args([
            "run",
            // A shared CI machine stalls: overruns must not end the run first.
            "--max-overruns",
            "4000000000",
            "--backend",
            "remote",
            "--connect",
            &address,
            "--duration",
            "20",
        ])
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    plant.kill().unwrap();
    plant.wait().unwrap();
    let killed = Instant::now();
    let o = run.wait_with_output().unwrap();
    assert!(
        killed.elapsed() < Duration::from_secs(5),
        "{:?}",
        killed.elapsed()
    );
    let (_, stderr) = text(&o);
    assert!(!o.status.success());
    assert!(stderr.contains("the plant does not answer"), "{stderr}");
    let frames = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    assert!(frames.trim_end().ends_with("ending Tripped"));
    assert!(whole_lines(&frames) > 100);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The run itself killed (SIGKILL) mid-run: what it recorded so far is in
/// its staging folder, in whole lines, and opens as a replay (incomplete).
#[test]
fn a_killed_run_leaves_a_readable_record() {
    let dir = scratch_dir("run-killed");
    let out = dir.join("out");
    let mut run = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args([
            "run",
            "--max-overruns",
            "4000000000",
            "--clock",
            "wall",
            "--duration",
            "30",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    run.kill().unwrap();
    run.wait().unwrap();
    let staging = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".flexarm-staging-")
        })
        .expect("the staging folder stays");
    let frames = std::fs::read_to_string(staging.join("frames.csv")).unwrap();
    let lines = frames[..frames.rfind('\n').unwrap() + 1].to_string();
    let whole = whole_lines(&lines);
    assert!(whole > 100, "{whole}");
    let replay = ReplayHardware::open(&staging).unwrap();
    assert!(!replay.complete());
    assert_eq!(replay.len(), whole);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn impossible_runs_are_refused_before_anything_moves() {
    let dir = scratch_dir("run-bad");
    let out = dir.join("never");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (&["run", "--controller", "pid"][..], "unknown controller \"pid\""),
        (&["run", "--backend", "remote"][..], "needs --connect"),
        (&["run", "--backend", "replay"][..], "needs --replay"),
        (
            &[
                "run",
                "--test",
                "disturbance",
                "--backend",
                "remote",
                "--connect",
                "127.0.0.1:9",
            ][..],
            "--test disturbance",
        ),
        (
            &["run", "--fault", "accelerometer-dead:9@1"][..],
            "accelerometer channel 9",
        ),
        (&["run", "--fault", "tired:1@1"][..], "unknown kind \"tired\""),
        (&["run", "--fault", "encoder-jump:1"][..], "KIND:INDEX@SECONDS"),
        (&["run", "--rate", "1e9"][..], "--rate"),
        (&["run", "--duration", "-1"][..], "--duration"),
        (
            &["run", "--duration", "1e-9"][..],
            "under ten of the loop's periods",
        ),
        (&["run", "--fault", "accelerometer-dead:1@-1"][..], "not a time"),
        (&["run", "--homing-speed", "100"][..], "homing speed"),
    ] {
        let o = flexarm(&[args, &["--out", out]].concat());
        assert!(!o.status.success(), "{args:?}");
        let err = text(&o).1;
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.join("never").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// With ideal converters the runtime on the in-process arm (its monitor and
/// limits watching) writes the same run.csv as `simulate`, byte for byte:
/// the tracking test, and the disturbance test's impulse.
#[test]
fn run_with_ideal_converters_writes_what_simulate_writes() {
    let dir = scratch_dir("run-as-simulate");
    for (controller, test) in [("pd", "tracking"), ("gs-lqr", "tracking"), ("pd", "disturbance")] {
        let (run, sim) = (
            dir.join(format!("run-{controller}-{test}")),
            dir.join(format!("sim-{controller}-{test}")),
        );
        let settings = ["--controller", controller, "--test", test, "--duration", "2"];
        let o = flexarm(
            &[
                &["run"][..],
                &settings,
                &["--ideal-converters", "--out", run.to_str().unwrap()],
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", text(&o).1);
        let o = flexarm(&[&["simulate"][..], &settings, &["--out", sim.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", text(&o).1);
        let (a, b) = (
            std::fs::read(run.join("run.csv")).unwrap(),
            std::fs::read(sim.join("run.csv")).unwrap(),
        );
        assert!(a == b, "{controller} {test}: run.csv differs from simulate's");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
