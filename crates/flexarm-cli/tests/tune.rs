//! `flexarm tune` as a user meets it: the thesis' run of §6.5, a user's
//! tuning file on an assumed-modes robot, and bad tuning files refused.

mod common;

use common::{flexarm, read_json, scratch_dir};
use serde_json::Value;

fn stdout(out: &std::process::Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The default run (thesis-estimated to Table 6.2) writes a tuned robot file
/// whose own locked modes, computed by `flexarm modal` (the reduced model's
/// locked linearisation, another path), are the frequencies the fit reports.
#[test]
fn the_tuned_robot_file_has_the_reported_frequencies() {
    let dir = scratch_dir("tune-thesis");
    let out_dir = dir.join("run");
    let json: Value = serde_json::from_str(&stdout(&flexarm(&[
        "tune",
        "--json",
        "--out",
        out_dir.to_str().unwrap(),
    ])))
    .unwrap();
    assert_eq!(json, read_json(out_dir.join("tuning.json")));
    let tuned = out_dir.join("tuned.toml");
    let modal: Value = serde_json::from_str(&stdout(&flexarm(&[
        "modal",
        "--robot",
        tuned.to_str().unwrap(),
        "--locked",
        "--at",
        "0,0,0",
        "--json",
    ])))
    .unwrap();
    let modes = modal["modes"].as_array().unwrap();
    for target in json["tuning"]["targets_fitted"].as_array().unwrap() {
        let (plane, rank) = (
            target["plane"].as_str().unwrap(),
            target["rank"].as_u64().unwrap() as usize,
        );
        let of_plane: Vec<f64> = modes
            .iter()
            .filter(|m| m["plane"] == plane)
            .map(|m| m["frequency_hz"].as_f64().unwrap())
            .collect();
        let reported = target["model_hz"].as_f64().unwrap();
        assert!(
            (of_plane[rank - 1] / reported - 1.0).abs() < 1e-9,
            "{target} vs {of_plane:?}"
        );
    }
    let text = std::fs::read_to_string(&tuned).unwrap();
    assert!(text.contains("name = \"thesis-estimated-tuned\""), "{text}");
    // The table names what the locked test cannot see.
    let table = stdout(&flexarm(&[
        "tune",
        "--reference",
        "thesis",
        "--out",
        dir.join("t").to_str().unwrap(),
    ]));
    assert!(
        table.contains("n/a (not determined alone)") && table.contains("thesis"),
        "{table}"
    );
}

/// A user's tuning file on the assumed-modes arm: the shoulder link's two
/// bending rigidities, started 17 % high, are recovered from the locked
/// frequencies `flexarm modal` gives for the true robot (undamped; the
/// fit's damped |λ| differs by the structural damping's ~1e-6).
#[test]
fn recovers_an_assumed_modes_robots_rigidities_from_its_frequencies() {
    let dir = scratch_dir("tune-high-order");
    let truth = stdout(&flexarm(&["robot", "--show", "thesis-high-order"]));
    let modal: Value = serde_json::from_str(&stdout(&flexarm(&[
        "modal",
        "--robot",
        "thesis-high-order",
        "--locked",
        "--at",
        "0,0,0",
        "--json",
    ])))
    .unwrap();
    let f: Vec<f64> = modal["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let robot = dir.join("start.toml");
    std::fs::write(
        &robot,
        truth
            .replace(
                "bending_rigidity_y_n_m2 = 1108.31",
                "bending_rigidity_y_n_m2 = 1300.0",
            )
            .replace(
                "bending_rigidity_z_n_m2 = 1108.31",
                "bending_rigidity_z_n_m2 = 1300.0",
            ),
    )
    .unwrap();
    let targets = dir.join("targets.toml");
    let mut text = String::new();
    for axis in ["y", "z"] {
        text += &format!(
            "[[parameter]]\nkey = \"arm.joints[1].link.bending_rigidity_{axis}_n_m2\"\nlower = 500\nupper = 2000\n\n"
        );
    }
    for (plane, hz) in [("in-plane", f[0]), ("out-of-plane", f[1])] {
        text += &format!(
            "[[target]]\nlabel = \"{plane}\"\ntheta_deg = [0, 0, 0]\nplane = \"{plane}\"\nrank = 1\nmeasured_hz = {hz:e}\n\n"
        );
    }
    std::fs::write(&targets, text).unwrap();
    let json: Value = serde_json::from_str(&stdout(&flexarm(&[
        "tune",
        "--robot",
        robot.to_str().unwrap(),
        "--targets",
        targets.to_str().unwrap(),
        "--json",
        "--out",
        dir.join("run").to_str().unwrap(),
    ])))
    .unwrap();
    for p in json["tuning"]["parameters"].as_array().unwrap() {
        let fitted = p["fitted"].as_f64().unwrap();
        assert!((fitted / 1108.31 - 1.0).abs() < 1e-4, "{p}");
        assert!(p["resolution"].as_f64().unwrap() > 0.999, "{p}");
    }
}

/// Bad tuning files and keys are refused with the file, the key and the
/// reason, before any folder is made.
#[test]
fn bad_tuning_files_are_refused_naming_the_key() {
    let dir = scratch_dir("tune-bad");
    let case = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out_dir = dir.join(format!("{name}.out"));
        let out = flexarm(&[
            "tune",
            "--targets",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(!out.status.success());
        assert!(!out_dir.exists(), "{name}: a refused run made a folder");
        String::from_utf8(out.stderr).unwrap()
    };
    let target = "[[target]]\nlabel = \"m\"\ntheta_deg = [0, 0, 0]\nplane = \"in-plane\"\nrank = 1\nmeasured_hz = 2.3\n";
    let e = case(
        "unknown.toml",
        &format!("[[parameter]]\nkey = \"link4.bending_rigidity_n_m2\"\nlower = 1\nupper = 2\n{target}"),
    );
    assert!(
        e.contains("link4.bending_rigidity_n_m2") && e.contains("no \"link4\""),
        "{e}"
    );
    let e = case(
        "outside.toml",
        &format!("[[parameter]]\nkey = \"link2.bending_rigidity_n_m2\"\nlower = 1\nupper = 2\n{target}"),
    );
    assert!(e.contains("outside its bounds"), "{e}");
    let e = case(
        "rank.toml",
        &format!(
            "[[parameter]]\nkey = \"link2.bending_rigidity_n_m2\"\nlower = 100\nupper = 2000\n{}",
            target.replace("rank = 1", "rank = 9")
        ),
    );
    assert!(e.contains("only 2") && e.contains("rank 9"), "{e}");
    let e = case("empty.toml", "parameter = []\ntarget = []\n");
    assert!(e.contains("empty.toml") && e.contains("parameter"), "{e}");
    // The key's error is said once, not repeated by its cause.
    let unknown = case(
        "unknown-again.toml",
        &format!("[[parameter]]\nkey = \"link4.x\"\nlower = 1\nupper = 2\n{target}"),
    );
    assert_eq!(unknown.matches("no \"link4\"").count(), 1, "{unknown}");
    // A cap below the start and its Jacobian (1 + 2 × 9 for §6.5) is refused.
    let out_dir = dir.join("cap.out");
    let out = flexarm(&[
        "tune",
        "--max-evaluations",
        "5",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(
        !out.status.success() && e.contains("19") && !out_dir.exists(),
        "{e}"
    );
}
