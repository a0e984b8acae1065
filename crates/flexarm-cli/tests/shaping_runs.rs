//! `flexarm simulate --motion/--shaper` and `flexarm shaper study` as a user
//! meets them: a shaped run's added time against the shaper's closed form,
//! a motion file run with a shaper scheduled along it, the study's table,
//! and bad settings refused before anything runs.

mod common;

use common::{flexarm, read_json, scratch_dir};

const PICK_AND_PLACE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../flexarm-model/motions/pick-and-place.toml"
);

fn ok(out: &std::process::Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The measure `key` of a simulate run's summary.json.
fn measure(summary: &serde_json::Value, key: &str) -> f64 {
    summary["measures"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("no {key} in {summary}"))
}

/// ZV for an undamped 2 Hz mode is two impulses half a period apart
/// (Singer & Seering): the standard manoeuvre shaped by it ends 0.25 s
/// later, and the run lasts the command plus the 5 s residual window.
#[test]
fn a_given_mode_shapes_the_standard_manoeuvre_by_its_half_period() {
    let dir = scratch_dir("shaped-simulate");
    let out = dir.join("run");
    let text = ok(&flexarm(&[
        "simulate",
        "--shaper",
        "zv",
        "--shaper-frequency-hz",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("E_y residual vibration"), "{text}");
    let summary = read_json(out.join("summary.json"));
    let added_s = measure(&summary, "added_time_s");
    assert!((added_s - 0.25).abs() < 1e-12, "{added_s}");
    let csv = std::fs::read_to_string(out.join("run.csv")).unwrap();
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // The 1 s manoeuvre, 0.25 s of shaping, 5 s watched and 0.05 s of margin.
    assert!((last - 6.3).abs() < 1e-3, "{last}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Modes identified from measurements (identify modal's modes.json, other
/// keys ignored) shape the run: ZV for the lowest, 2 Hz undamped, adds its
/// half period; a file that is not such an array is refused, named.
#[test]
fn identified_modes_from_a_file_shape_the_run() {
    let dir = scratch_dir("shaped-from-file");
    std::fs::create_dir_all(&dir).unwrap();
    let modes = dir.join("modes.json");
    std::fs::write(
        &modes,
        r#"[{"frequency_hz": 5.0, "damping_ratio": 0.02, "shape": []},
            {"frequency_hz": 2.0, "damping_ratio": 0.0, "band_hz": [1, 3]}]"#,
    )
    .unwrap();
    let out = dir.join("run");
    ok(&flexarm(&[
        "simulate",
        "--shaper",
        "zv",
        "--shaper-modes-file",
        modes.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let added_s = measure(&read_json(out.join("summary.json")), "added_time_s");
    assert!((added_s - 0.25).abs() < 1e-12, "{added_s}");
    std::fs::write(&modes, r#"{"modes": 3}"#).unwrap();
    let bad = flexarm(&[
        "simulate",
        "--shaper",
        "zv",
        "--shaper-modes-file",
        modes.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("modes.json") && err.contains("frequency_hz"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A motion file runs with a shaper scheduled along it (one per moving
/// segment, from the model's PD-held modes where each ends), and the study
/// prints each shaper beside the unshaped command with its reduction.
#[test]
fn a_motion_runs_shaped_and_the_study_compares_the_shapers() {
    let dir = scratch_dir("shaped-motion");
    let out = dir.join("run");
    let text = ok(&flexarm(&[
        "simulate",
        "--motion",
        PICK_AND_PLACE,
        "--shaper",
        "zvd",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("pd + zvd motion"), "{text}");
    let summary = read_json(out.join("summary.json"));
    assert!(measure(&summary, "added_time_s") > 0.0);
    assert_eq!(summary["shaper"], "zvd");
    assert!(
        summary["test"].is_null() && summary["thesis_table_11_2"].is_null(),
        "{summary}"
    );
    let study = dir.join("study");
    let text = ok(&flexarm(&[
        "shaper",
        "study",
        "--motion",
        PICK_AND_PLACE,
        "--controllers",
        "pd",
        "--payloads",
        "0",
        "--shapers",
        "zv,zvd,ei2",
        "--out",
        study.to_str().unwrap(),
    ]));
    assert!(text.contains(" %"), "{text}");
    // EI2 has no solution at the pick-and-place's heavily damped PD-held
    // modes (ζ ≈ 0.35): the study leaves it out and says why.
    assert!(
        text.contains("ei2: n/a, not designed") && text.contains("did not converge"),
        "{text}"
    );
    let json = read_json(study.join("study.json"));
    assert_eq!(json["not_designed"][0]["shaper"], "ei2", "{json}");
    assert_eq!(json["rows"].as_array().map(Vec::len), Some(3), "{json}");
    let csv = std::fs::read_to_string(study.join("study.csv")).unwrap();
    let shapers: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert_eq!(shapers, ["none", "zv", "zvd"], "{csv}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Settings that cannot work are refused with their flag named, and no
/// folder is made.
#[test]
fn impossible_shaping_is_refused_before_running() {
    let dir = scratch_dir("shaped-bad");
    let out = dir.join("never");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (&["simulate", "--shaper-frequency-hz", "3"][..], "need --shaper"),
        (
            &["simulate", "--shaper", "zv", "--shaper-modes", "0"][..],
            "--shaper-modes 0",
        ),
        (
            &["simulate", "--shaper", "zv", "--shaper-frequency-hz", "-3"][..],
            "frequency",
        ),
        (
            &["simulate", "--motion", PICK_AND_PLACE, "--test", "disturbance"][..],
            "cannot be used with",
        ),
        (
            &["simulate", "--motion", "no-such-motion.toml"][..],
            "no-such-motion.toml",
        ),
        (
            &["shaper", "study", "--controllers", "pid"][..],
            "unknown controller \"pid\"",
        ),
        (&["shaper", "study", "--payloads", "nan"][..], "--payloads"),
    ] {
        let run = flexarm(&[args, &["--out", out]].concat());
        assert!(!run.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.join("never").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// `compare --motion` runs the motion as the tracking test: the same run as
/// `simulate --motion` (PD's measures equal to the CSV's 7 digits), with no Table 11.2
/// column beside it and no §11.3 claim evaluated on it; a motion that leaves
/// the workspace is refused before anything runs.
#[test]
fn compare_runs_a_motion_as_its_tracking_test() {
    let dir = scratch_dir("compare-motion");
    let (cmp, sim) = (dir.join("cmp"), dir.join("sim"));
    let text = ok(&flexarm(&[
        "compare",
        "--motion",
        PICK_AND_PLACE,
        "--controllers",
        "pd",
        "--payloads",
        "0",
        "--repeats",
        "1",
        "--out",
        cmp.to_str().unwrap(),
    ]));
    assert!(text.contains("claims of §11.3 are about its manoeuvre"), "{text}");
    ok(&flexarm(&[
        "simulate",
        "--motion",
        PICK_AND_PLACE,
        "--out",
        sim.to_str().unwrap(),
    ]));
    let simulated = read_json(sim.join("summary.json"));
    let table = std::fs::read_to_string(cmp.join("table_11_2.csv")).unwrap();
    for line in table.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.last(), Some(&""), "a thesis value beside a motion: {line}");
        let (key, mean) = (cells[0], cells[3].parse::<f64>().unwrap());
        let want = measure(&simulated, key);
        // table_11_2.csv prints 7 significant digits.
        assert!(
            (mean - want).abs() <= 5e-7 * want.abs() + 1e-12,
            "{key}: {mean} against {want}"
        );
    }
    let summary = read_json(cmp.join("summary.json"));
    assert!(summary["claims"].as_array().unwrap().is_empty());
    // The elbow's upper limit is 90° (Table 3.5): a step to 400° passes it.
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "angles = \"model\"\nstart_deg = [0, 90, 0]\n[[segment]]\nkind = \"step\"\nduration_s = 1.0\nto_deg = [0, 90, 400]\n",
    )
    .unwrap();
    let never = dir.join("never");
    let refused = flexarm(&[
        "compare",
        "--motion",
        bad.to_str().unwrap(),
        "--out",
        never.to_str().unwrap(),
    ]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("segment[0] (step)") && err.contains("elbow angle"),
        "{err}"
    );
    assert!(!never.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `compare --shapers` puts each shaper beside the unshaped command of each
/// controller and payload (shaping.csv, the report's table); the unshaped
/// row is the comparison's own tracking run: its δy max after the manoeuvre
/// equals Table 11.2's analogue to the CSVs' digits.
#[test]
fn compare_puts_each_shaper_beside_the_unshaped_command() {
    let dir = scratch_dir("compare-shapers");
    let out = dir.join("cmp");
    let text = ok(&flexarm(&[
        "compare",
        "--controllers",
        "pd",
        "--payloads",
        "0",
        "--repeats",
        "1",
        "--shapers",
        "zv",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("input shaping on the standard manoeuvre"), "{text}");
    let shaping = std::fs::read_to_string(out.join("shaping.csv")).unwrap();
    let rows: Vec<Vec<&str>> = shaping.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows.iter().map(|r| r[3]).collect::<Vec<_>>(),
        ["none", "zv"],
        "{shaping}"
    );
    let unshaped_dy: f64 = rows[0][7].parse().unwrap();
    let table = std::fs::read_to_string(out.join("table_11_2.csv")).unwrap();
    let dy: f64 = table
        .lines()
        .find(|l| l.starts_with("delta_y_max_mm,pd,"))
        .and_then(|l| l.split(',').nth(3))
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (unshaped_dy - dy).abs() <= 1e-6 * dy,
        "{unshaped_dy} against {dy}"
    );
    assert!(
        std::fs::read_to_string(out.join("report.html"))
            .unwrap()
            .contains("Input shaping")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
