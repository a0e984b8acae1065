//! Joint limits and the small-deflection model's validity, as a user meets
//! them: every command that takes or produces joint angles refuses angles
//! outside the robot file's ranges unless `--allow-outside-limits` turns the
//! error into a recorded warning; absurd robots are refused or flagged.

mod common;

use common::{flexarm, read_json, robot_file, scratch_dir};
use std::path::Path;
use std::process::Output;

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `modal --at` with the shoulder at 100° (the thesis' range is −30..90°,
/// Table 3.5) is refused, naming the joint, the angle, the limit, the
/// convention and the switch; with the switch it runs, warns on stderr and
/// records the warning in its JSON. Inside the range there is no warning.
#[test]
fn modal_at_outside_the_limits_is_refused_unless_allowed() {
    let out = flexarm(&["modal", "--at", "0,100,0", "--json"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    for part in [
        "--at: shoulder angle 100.000° is above its limit 90.000°",
        "model convention",
        "joints.shoulder.upper_limit_deg",
        "--allow-outside-limits",
    ] {
        assert!(err.contains(part), "{err:?} lacks {part:?}");
    }
    assert!(out.stdout.is_empty());
    let out = flexarm(&["modal", "--at", "0,100,0", "--json", "--allow-outside-limits"]);
    let v = json(&out);
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1);
    assert!(warnings[0].as_str().unwrap().contains("shoulder angle 100.000°"));
    assert!(stderr(&out).contains("warning: --at: shoulder angle 100.000°"));
    assert!(!v["frequencies_hz"].as_array().unwrap().is_empty());
    let inside = json(&flexarm(&["modal", "--at", "0,90,0", "--json"]));
    assert_eq!(inside["warnings"], serde_json::json!([]));
}

/// The other commands that take angles check them the same way: the linear
/// commands' `--at`, `dynamics --q` (radians), the modal map's grid, `ik`'s
/// answer; and the switch is accepted by each.
#[test]
fn every_command_taking_angles_checks_them() {
    let dir = scratch_dir("commands");
    let out_dir = dir.to_str().unwrap();
    let refused: [&[&str]; 6] = [
        &["lqr", "--at", "0,0,95", "--json"],
        &["poles", "--at", "140,0,0", "--json"],
        &["ctrb", "--at", "0,-31,0", "--json"],
        &["dynamics", "--q", "0,0,1.6,0,0,0,0", "--json"],
        &[
            "modal-map",
            "--shoulder",
            "-40:0:20",
            "--elbow",
            "0:0:1",
            "--out",
            out_dir,
        ],
        // Reaching this point (0.58 m from the shoulder) needs |θ3| = 138°, beyond the elbow's 90°.
        &["ik", "--tip", "0.5,0,0.3", "--elbow", "down", "--json"],
    ];
    for args in refused {
        let out = flexarm(args);
        assert!(!out.status.success(), "{args:?} ran");
        let err = stderr(&out);
        assert!(
            err.contains("--allow-outside-limits") && err.contains("limit"),
            "{args:?}: {err}"
        );
        let mut allowed = args.to_vec();
        allowed.push("--allow-outside-limits");
        let out = flexarm(&allowed);
        assert!(out.status.success(), "{allowed:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("warning:"), "{allowed:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A robot whose shoulder stops at 80° cannot start the standard manoeuvre
/// at the vertical home (θ2 = 90°): `simulate` and `compare` refuse it before
/// running and write nothing; with the switch `simulate` runs and records
/// the warning in summary.json.
#[test]
fn simulate_and_compare_refuse_a_robot_whose_limits_exclude_the_manoeuvre() {
    let dir = scratch_dir("narrow");
    // The shoulder's is the first upper limit of 90° in the file.
    let robot = robot_file(
        &dir,
        "narrow.toml",
        "upper_limit_deg = 90.0\n",
        "upper_limit_deg = 80.0\n",
    );
    let out_dir = dir.join("out");
    let out_arg = out_dir.to_str().unwrap();
    let out = flexarm(&[
        "simulate",
        "--robot",
        &robot,
        "--duration",
        "0.01",
        "--out",
        out_arg,
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    for part in [
        "the tracking test leaves the joint range",
        "at t = 0.000 s",
        "shoulder angle 90.000° is above its limit 80.000°",
        "--allow-outside-limits",
    ] {
        assert!(err.contains(part), "{err:?} lacks {part:?}");
    }
    assert!(!out_dir.exists(), "nothing written");
    let out = flexarm(&[
        "compare",
        "--robot",
        &robot,
        "--repeats",
        "1",
        "--controllers",
        "pd",
        "--payloads",
        "0",
        "--duration",
        "0.01",
        "--out",
        out_arg,
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("shoulder angle 90.000° is above its limit 80.000°"),
        "{}",
        stderr(&out)
    );
    assert!(!out_dir.exists(), "nothing written");
    // The disturbance test holds θ2 = 50°: inside, it runs without a warning.
    let out = flexarm(&[
        "simulate",
        "--robot",
        &robot,
        "--test",
        "disturbance",
        "--duration",
        "0.01",
        "--out",
        out_arg,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = |dir: &Path| -> serde_json::Value { read_json(dir.join("summary.json")) };
    assert_eq!(summary(&out_dir)["warnings"], serde_json::json!([]));
    let out = flexarm(&[
        "simulate",
        "--robot",
        &robot,
        "--duration",
        "0.01",
        "--out",
        out_arg,
        "--allow-outside-limits",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let warnings = summary(&out_dir)["warnings"].clone();
    assert_eq!(warnings.as_array().unwrap().len(), 1, "{warnings}");
    assert!(
        warnings[0].as_str().unwrap().contains("shoulder angle 90.000°"),
        "{warnings}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An experiment file that designs the LQR at an elbow of 120° (beyond the
/// thesis' 90°) is refused by `simulate` before running, naming the key.
#[test]
fn a_design_point_outside_the_limits_is_refused() {
    let dir = scratch_dir("design-point");
    let text = String::from_utf8(flexarm(&["experiment"]).stdout).unwrap();
    let from = "design_point_deg = [0.0, 0.0, 90.0]";
    assert!(text.contains(from));
    let file = dir.join("exp.toml");
    std::fs::write(
        &file,
        text.replacen(from, "design_point_deg = [0.0, 0.0, 120.0]", 1),
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = flexarm(&[
        "simulate",
        "--controller",
        "lqr",
        "--experiment",
        file.to_str().unwrap(),
        "--duration",
        "0.01",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("the lqr controller's design point (design_point_deg): elbow angle 120.000° is above its limit 90.000°")
            && err.contains("--allow-outside-limits"),
        "{err}"
    );
    assert!(!out_dir.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `observe`'s trapezoid takes the elbow from its 90° limit to
/// 90° + 0.5 rad = 118.648° at t = 2.5 s: refused on the thesis robot before
/// the run (the allowed run is `cli.rs`' observe test).
#[test]
fn observe_refuses_a_trapezoid_outside_the_limits() {
    let dir = scratch_dir("observe");
    let out = flexarm(&["observe", "--observer", "ls", "--out", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("the observe trapezoid: the reference at t = 2.500 s: elbow angle 118.648° is above its limit 90.000°"),
        "{err}"
    );
    assert!(!dir.join("observe.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A forearm whose flexible tube is longer than the link is refused at load,
/// naming the file, the line and the key.
#[test]
fn flexible_length_beyond_the_link_is_refused_at_load() {
    let dir = scratch_dir("long-tube");
    let from = "position_length_m = 0.75\nflexible_length_m = 0.635";
    let robot = robot_file(
        &dir,
        "long-tube.toml",
        from,
        "position_length_m = 0.75\nflexible_length_m = 0.9",
    );
    let text = std::fs::read_to_string(&robot).unwrap();
    let line = text.lines().position(|l| l == "flexible_length_m = 0.9").unwrap() + 1;
    let out = flexarm(&["modal", "--robot", &robot, "--at", "0,0,0"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains(&format!(
            "long-tube.toml:{line}: link3.flexible_length_m: flexible length 0.9 m exceeds"
        )),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The upper arm of EI = 3.2 N·m², a cantilever of L = 0.635 m carrying the
/// elbow and tip masses and the forearm's moment, sags
/// (m2 + m3) g L³/(3EI) + m3 g l3 L²/(2EI) = 2.878 + 0.881 = 3.76 m on a
/// 0.85 m link (the "3.8 m on a 0.85 m link"): every command
/// loading it warns, with the link, the deflection and the validity limit, and
/// records the warning in its JSON; a run records its own largest deflection
/// in summary.json. The thesis robot has no warning.
#[test]
fn a_limp_robot_warns_that_the_model_does_not_apply() {
    let dir = scratch_dir("limp");
    let robot = robot_file(
        &dir,
        "limp.toml",
        "bending_rigidity_n_m2 = 890.0",
        "bending_rigidity_n_m2 = 3.2",
    );
    let out = flexarm(&["modal", "--robot", &robot, "--at", "0,0,0", "--json"]);
    let v = json(&out);
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let text = warnings[0].as_str().unwrap();
    for part in [
        "limp.toml",
        "static deflection under gravity",
        "link2 deflects 3.75",
        "validity of about 10 %",
    ] {
        assert!(text.contains(part), "{text:?} lacks {part:?}");
    }
    assert!(stderr(&out).contains("warning: "), "{}", stderr(&out));
    let out_dir = dir.join("out");
    let out = flexarm(&[
        "simulate",
        "--robot",
        &robot,
        "--test",
        "disturbance",
        "--duration",
        "0.01",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary: serde_json::Value = read_json(out_dir.join("summary.json"));
    let warnings: Vec<&str> = summary["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("static deflection under gravity")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("largest deflection in the run: link2")),
        "{warnings:?}"
    );
    let thesis = json(&flexarm(&["modal", "--at", "0,0,0", "--json"]));
    assert_eq!(thesis["warnings"], serde_json::json!([]));
    std::fs::remove_dir_all(&dir).unwrap();
}
