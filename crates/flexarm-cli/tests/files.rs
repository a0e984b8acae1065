//! What `flexarm` does to the files and folders it writes into: it never
//! replaces what is not a regular file, never leaves a folder mixing two
//! runs (concurrent or interrupted), writes its files even when nobody reads
//! its standard output, and shows progress on a pipe.

mod common;

use common::{read_json, scratch_dir};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn flexarm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexarm"))
}

/// A short `simulate` run into `dir` with a payload change that tells the runs apart.
fn simulate(dir: &Path, duration: &str, payload: &str) -> Command {
    let mut cmd = flexarm();
    cmd.args(["simulate", "--duration", duration, "--payload-delta", payload])
        .arg("--out")
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    cmd
}

fn stderr_of(child: Child) -> (std::process::ExitStatus, String) {
    let out = child.wait_with_output().unwrap();
    (out.status, String::from_utf8_lossy(&out.stderr).into_owned())
}

const SIMULATE_FILES: [&str; 5] = [
    "run.csv",
    "summary.json",
    "joints.svg",
    "deflections.svg",
    "voltages.svg",
];

/// Every regular file under `dir` (relative path → content), the run
/// manifest included; the lock file, which holds nothing, left out.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, files: &mut BTreeMap<String, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let rel = path.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                walk(root, &path, files);
            } else if rel != ".flexarm.lock" {
                files.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    let mut files = BTreeMap::new();
    walk(dir, dir, &mut files);
    files
}

/// Checks that the simulate files in `dir` all come from one run: the
/// summary's duration is the CSV's last time, and its payload change is
/// the one in every plot's title. Returns that payload change.
fn assert_one_run(dir: &Path) -> f64 {
    let summary: serde_json::Value = read_json(dir.join("summary.json"));
    let csv = std::fs::read_to_string(dir.join("run.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    let last_time: f64 = last.split(',').next().unwrap().parse().unwrap();
    let duration = summary["duration_s"].as_f64().unwrap();
    assert!(
        (last_time - duration).abs() < 1e-9,
        "run.csv ends at {last_time} s, summary says {duration} s"
    );
    let payload = summary["payload_delta_kg"].as_f64().unwrap();
    for svg in &SIMULATE_FILES[2..] {
        let text = std::fs::read_to_string(dir.join(svg)).unwrap();
        assert!(
            text.contains(&format!("(Δm = {payload} kg)")),
            "{svg} is not from the run of Δm = {payload} kg"
        );
    }
    assert!(!dir.join(".flexarm-run-simulate.incomplete.json").exists());
    let manifest: serde_json::Value = read_json(dir.join(".flexarm-run-simulate.json"));
    let mut listed: Vec<&str> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    listed.sort_unstable();
    let mut expected = SIMULATE_FILES.to_vec();
    expected.sort_unstable();
    assert_eq!(listed, expected);
    payload
}

/// Staging folders and temporary files left in `dir`.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".flexarm-staging") || n.ends_with(".tmp"))
        .collect()
}

/// A kind of non-regular file, named as the refusal must name it, and how to make one at a path.
type OddThing = (&'static str, fn(&Path));

/// The kinds of non-regular file a user may have at an output path.
fn odd_things() -> Vec<OddThing> {
    let mut kinds: Vec<OddThing> = vec![
        ("symbolic link", |p| {
            let target = p.with_file_name("elsewhere.txt");
            std::fs::write(&target, "precious").unwrap();
            std::os::unix::fs::symlink(&target, p).unwrap();
        }),
        ("directory", |p| {
            std::fs::create_dir(p).unwrap();
            std::fs::write(p.join("inside.txt"), "precious").unwrap();
        }),
        ("fifo", |p| {
            assert!(Command::new("mkfifo").arg(p).status().unwrap().success());
        }),
    ];
    // A character device like /dev/null's, where the incident happened; only root may make one.
    let probe = std::env::temp_dir().join(format!("flexarm-files-mknod-{}", std::process::id()));
    if Command::new("mknod")
        .arg(&probe)
        .args(["c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success())
    {
        std::fs::remove_file(&probe).unwrap();
        kinds.push(("device", |p| {
            assert!(
                Command::new("mknod")
                    .arg(p)
                    .args(["c", "1", "3"])
                    .status()
                    .unwrap()
                    .success()
            );
        }));
    }
    kinds
}

/// Describes what is at `path` without following a link.
fn what_is(path: &Path) -> String {
    use std::os::unix::fs::FileTypeExt;
    let meta = std::fs::symlink_metadata(path).unwrap();
    let t = meta.file_type();
    let kind = if t.is_symlink() {
        "symbolic link"
    } else if t.is_dir() {
        "directory"
    } else if t.is_fifo() {
        "fifo"
    } else if t.is_char_device() {
        "device"
    } else {
        "regular file"
    };
    kind.into()
}

#[test]
fn an_output_path_that_is_not_a_regular_file_is_refused_and_left_untouched() {
    for (kind, make) in odd_things() {
        for target in ["summary.json", "run.csv"] {
            let dir = scratch_dir(&format!("odd-{}-{target}", kind.replace(' ', "-")));
            make(&dir.join(target));
            let before = what_is(&dir.join(target));
            assert_eq!(before, kind);
            let (status, err) = stderr_of(simulate(&dir, "0.2", "0").spawn().unwrap());
            assert!(!status.success(), "{kind} at {target} was accepted");
            assert!(
                err.contains(target) && err.contains(&format!("is a {kind}, not a regular file")),
                "{kind} at {target}: {err}"
            );
            assert_eq!(what_is(&dir.join(target)), kind, "{target} was replaced");
            match kind {
                "symbolic link" => assert_eq!(std::fs::read_to_string(dir.join(target)).unwrap(), "precious"),
                "directory" => assert!(dir.join(target).join("inside.txt").exists()),
                _ => {}
            }
            // Refused before anything was moved in: none of the run's files is there.
            for file in SIMULATE_FILES.iter().filter(|f| **f != target) {
                assert!(
                    !dir.join(file).exists(),
                    "{file} was written although {target} was refused"
                );
            }
            assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        }
    }
    // The single file of `schedule --out` too.
    for (kind, make) in odd_things() {
        let dir = scratch_dir(&format!("odd-schedule-{}", kind.replace(' ', "-")));
        let target = dir.join("gains.json");
        make(&target);
        let out = flexarm()
            .args(["schedule", "--step", "1.0", "--out"])
            .arg(&target)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "schedule onto a {kind} was accepted");
        assert!(
            err.contains("gains.json") && err.contains(&format!("is a {kind}, not a regular file")),
            "{err}"
        );
        assert_eq!(what_is(&target), kind);
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    }
}

#[test]
fn concurrent_runs_into_one_folder_leave_the_files_of_one_run() {
    let dir = scratch_dir("concurrent");
    for round in 0..3 {
        let runs: Vec<Child> = [("0.4", "0"), ("0.5", "0.1"), ("0.6", "0.2"), ("0.45", "0.3")]
            .iter()
            .map(|(duration, payload)| simulate(&dir, duration, payload).spawn().unwrap())
            .collect();
        for child in runs {
            let (status, err) = stderr_of(child);
            assert!(status.success(), "round {round}: {err}");
        }
        assert_one_run(&dir);
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    }
}

#[test]
fn an_interrupted_run_leaves_the_previous_run_intact() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = scratch_dir(&format!("interrupted-{signal}"));
        let (status, err) = stderr_of(simulate(&dir, "0.3", "0").spawn().unwrap());
        assert!(status.success(), "{err}");
        let before = snapshot(&dir);
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();

        // A longer run, interrupted as soon as it starts writing files.
        let mut child = simulate(&dir, "2.0", "0.3").spawn().unwrap();
        let started = Instant::now();
        let writing = loop {
            let new = std::fs::read_dir(&dir)
                .unwrap()
                .any(|e| !names.contains(&e.unwrap().file_name()));
            if new {
                break true;
            }
            if child.try_wait().unwrap().is_some() || started.elapsed() > Duration::from_secs(60) {
                break false;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        assert!(writing, "the run never started writing");
        let pid = child.id().to_string();
        assert!(
            Command::new("kill")
                .args([&format!("-{signal}"), &pid])
                .status()
                .unwrap()
                .success()
        );
        let (status, err) = stderr_of(child);

        assert!(leftovers(&dir).is_empty(), "SIG{signal}: {:?}", leftovers(&dir));
        assert!(
            status.success() || status.code() == Some(code),
            "SIG{signal}: {status:?} {err}"
        );
        if snapshot(&dir) == before {
            assert_eq!(status.code(), Some(code), "SIG{signal}: {err}");
        } else {
            // The signal came while the finished run was moved into place,
            // which completes first: then the folder is the new run's, whole.
            assert_eq!(assert_one_run(&dir), 0.3, "SIG{signal}");
        }
    }
}

/// A second `compare` with other controllers leaves only its own case
/// folders under `runs/`, and the user's own files where they were.
#[test]
fn a_new_comparison_removes_the_previous_ones_case_folders_only() {
    let dir = scratch_dir("compare-stale");
    std::fs::write(dir.join("notes.txt"), "the user's").unwrap();
    for controller in ["pd", "pd-high"] {
        let out = flexarm()
            .args([
                "compare",
                "--controllers",
                controller,
                "--payloads",
                "0",
                "--repeats",
                "1",
            ])
            .args(["--duration", "0.5", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let mut cases: Vec<String> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    cases.sort();
    assert_eq!(cases, ["pd-high_0.0_disturbance", "pd-high_0.0_tracking"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "the user's"
    );
}

#[test]
fn a_closed_standard_output_does_not_stop_the_files() {
    let dir = scratch_dir("closed-stdout");
    let mut child = simulate(&dir, "0.3", "0").stdout(Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take());
    let (status, err) = stderr_of(child);
    assert!(status.success(), "{err}");
    assert_one_run(&dir);
}

/// The interval of the plain progress lines is set by the hidden variable
/// FLEXARM_PROGRESS_INTERVAL_S (default 5 s) to keep this test short.
#[test]
fn long_work_reports_progress_on_a_pipe() {
    let dir = scratch_dir("progress");
    let mut child = simulate(&dir, "10.0", "0")
        .env("FLEXARM_PROGRESS_INTERVAL_S", "0.02")
        .spawn()
        .unwrap();
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(child.wait().unwrap().success(), "{err}");
    let percents: Vec<f64> = err
        .lines()
        .filter_map(|l| l.strip_prefix("pd tracking (Δm = 0 kg): "))
        .map(|rest| rest.split(" %").next().unwrap().parse().unwrap())
        .collect();
    assert!(percents.len() >= 2, "progress lines: {err}");
    assert!(percents.windows(2).all(|w| w[0] <= w[1]) && percents.iter().all(|p| (0.0..=100.0).contains(p)));
    assert!(
        !err.contains('\r') && !err.contains('\u{1b}'),
        "a terminal bar on a pipe: {err:?}"
    );

    // The gain schedule over the joint ranges at 0.1 rad: 21 × 32 designs, a second or so.
    let out = flexarm()
        .args(["schedule", "--out"])
        .arg(dir.join("gains.json"))
        .env("FLEXARM_PROGRESS_INTERVAL_S", "0.02")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let counts: Vec<(usize, usize)> = err
        .lines()
        .filter_map(|l| l.strip_prefix("gain schedule: "))
        .map(|rest| {
            let counts = rest
                .split('(')
                .nth(1)
                .unwrap()
                .split(" configurations")
                .next()
                .unwrap();
            let (done, total) = counts.split_once(" of ").unwrap();
            (done.parse().unwrap(), total.parse().unwrap())
        })
        .collect();
    assert!(!counts.is_empty(), "progress lines: {err}");
    assert!(
        counts
            .iter()
            .all(|&(done, total)| total == 21 * 32 && done <= total),
        "{counts:?}"
    );
}

/// `compare` into a folder holding a `simulate` run is refused before it
/// runs, and the simulate run's files stay as they were (they used to be
/// left beside compare's, with compare's summary.json over simulate's).
#[test]
fn compare_refuses_a_folder_holding_a_simulate_run() {
    let dir = scratch_dir("mixed-runs");
    let folder = dir.join("out");
    let folder_arg = folder.to_str().unwrap();
    let run = |args: &[&str]| flexarm().args(args).output().unwrap();
    let sim = run(&["simulate", "--duration", "0.1", "--out", folder_arg]);
    assert!(sim.status.success(), "{}", String::from_utf8_lossy(&sim.stderr));
    let before = std::fs::read(folder.join("summary.json")).unwrap();
    let cmp = run(&[
        "compare",
        "--repeats",
        "1",
        "--duration",
        "0.1",
        "--out",
        folder_arg,
    ]);
    assert!(!cmp.status.success());
    let err = String::from_utf8_lossy(&cmp.stderr);
    assert!(err.contains("holds the files of a `simulate` run"), "{err}");
    assert_eq!(std::fs::read(folder.join("summary.json")).unwrap(), before);
    assert!(!folder.join("report.html").exists());
}
