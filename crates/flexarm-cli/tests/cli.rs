//! The `flexarm` binary as a user runs it.

mod common;

use common::{flexarm, read_json, scratch_dir};

/// The straight horizontal rigid arm: tip at l2 + l3 = 1.6 m along x0, D symmetric,
/// and the shoulder gravity torque (m2 l2 + m3 (l2 + l3)) g of eq 7.5.
#[test]
fn dynamics_json_reports_the_straight_arm() {
    let out = flexarm(&["dynamics", "--q", "0,0,0,0,0,0,0", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let tip: Vec<f64> = serde_json::from_value(v["tip_position"].clone()).unwrap();
    assert!((tip[0] - 1.6).abs() < 1e-12 && tip[1].abs() < 1e-12 && tip[2].abs() < 1e-12);
    let d: Vec<Vec<f64>> = serde_json::from_value(v["mass_matrix"].clone()).unwrap();
    assert_eq!(d.len(), 7);
    for i in 0..7 {
        for j in 0..7 {
            assert!((d[i][j] - d[j][i]).abs() < 1e-12);
        }
    }
    let g: Vec<f64> = serde_json::from_value(v["gravity_stiffness"].clone()).unwrap();
    let expected = (9.1 * 0.85 + 1.9 * 1.6) * 9.81;
    assert!((g[1] - expected).abs() < 1e-9, "{} vs {expected}", g[1]);
    let c: Vec<f64> = serde_json::from_value(v["coriolis"].clone()).unwrap();
    assert!(c.iter().all(|x| *x == 0.0), "no velocity, no Coriolis forces");
}

#[test]
fn bad_robot_file_names_file_line_key_and_reason() {
    let dir = scratch_dir("badrobot");
    let text = flexarm(&["robot", "--show", "thesis"]).stdout;
    let text = String::from_utf8(text)
        .unwrap()
        .replacen("tip_mass_kg = 1.9", "tip_mass_kg = 0.0", 1);
    let line = text.lines().position(|l| l.starts_with("tip_mass_kg")).unwrap() + 1;
    let file = dir.join("my-arm.toml");
    std::fs::write(&file, text).unwrap();
    let out = flexarm(&[
        "dynamics",
        "--robot",
        file.to_str().unwrap(),
        "--q",
        "0,0,0,0,0,0,0",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "my-arm.toml:{line}: masses.tip_mass_kg: must be positive"
        )),
        "{err}"
    );
    let out = flexarm(&["simulate", "--robot", "no-such-robot"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("embedded: thesis, thesis-estimated"));
}

#[test]
fn simulate_writes_table_csv_json_and_plots() {
    let dir = scratch_dir("simulate");
    let out = flexarm(&["simulate", "--duration", "1.5", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("θ1 max tracking error (deg)") && stdout.contains("thesis Table 11.2"));
    let summary: serde_json::Value = read_json(dir.join("summary.json"));
    for key in ["theta1_ss_deg", "theta3_max_deg", "delta_y_max_mm", "settle_z_s"] {
        assert!(summary["measures"].get(key).is_some(), "missing {key}");
    }
    assert_eq!(summary["thesis_table_11_2"]["theta1_ss_deg"], 2.4);
    let csv = std::fs::read_to_string(dir.join("run.csv")).unwrap();
    // 1 kHz log over 1.5 s: 1500 samples plus the final state, plus the header.
    assert_eq!(csv.lines().count(), 1502);
    assert!(csv.starts_with("time_s,theta1_rad"));
    for plot in ["joints.svg", "deflections.svg", "voltages.svg"] {
        assert!(
            std::fs::read_to_string(dir.join(plot))
                .unwrap()
                .trim_end()
                .ends_with("</svg>")
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn nonsense_arguments_are_refused() {
    let out = flexarm(&["simulate", "--step", "-1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--step must be a positive number"));
    let out = flexarm(&["simulate", "--payload-delta", "-5"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("tip mass"));
    let out = flexarm(&["dynamics", "--q", "0,0,0"]);
    assert!(!out.status.success());
}

/// `linearize --json`: 14 states velocities first; the locked modal frequencies
/// of the straight arm come in in-plane/out-of-plane pairs, ascending.
#[test]
fn linearize_and_modal_json() {
    let out = flexarm(&["linearize", "--at", "0,40,-40", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["state"][0], "thd1");
    assert_eq!(v["state"][7], "th1");
    let a: Vec<Vec<f64>> = serde_json::from_value(v["a"].clone()).unwrap();
    assert_eq!((a.len(), a[0].len()), (14, 14));
    // The lower half is q̇ = q̇: rows 7.. are [I 0].
    for r in 7..14 {
        for c in 0..14 {
            assert_eq!(a[r][c], if c == r - 7 { 1.0 } else { 0.0 });
        }
    }
    let out = flexarm(&["modal", "--at", "0,0,0", "--locked", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f: Vec<f64> = serde_json::from_value(v["frequencies_hz"].clone()).unwrap();
    assert_eq!(f.len(), 4);
    assert!(f.windows(2).all(|w| w[0] <= w[1]));
    assert_ne!(v["modes"][0]["plane"], v["modes"][1]["plane"]);
    let out = flexarm(&["modal", "--at", "0,0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--at needs three joint angles"));
}

/// §8.1.1: with the arm straight up the out-of-plane modes cannot be
/// controlled from the base; elsewhere everything is controllable.
#[test]
fn ctrb_finds_the_out_of_plane_modes_uncontrollable_straight_up() {
    let json = |args: &[&str]| -> serde_json::Value {
        let out = flexarm(args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let up = json(&["ctrb", "--at", "0,90,0", "--json"]);
    assert_eq!(up["controllable"], false);
    let hz: Vec<f64> = serde_json::from_value(up["uncontrollable_modes_hz"].clone()).unwrap();
    assert_eq!(hz.len(), 2, "{hz:?}");
    // They are the out-of-plane locked modes of the vertical arm (the base cannot move them).
    let modal = json(&["modal", "--at", "0,90,0", "--locked", "--json"]);
    for f in &hz {
        let found = modal["modes"].as_array().unwrap().iter().any(|m| {
            m["plane"] == "out-of-plane" && (m["frequency_hz"].as_f64().unwrap() - f).abs() < 1e-3 * f
        });
        assert!(found, "{f} Hz is not an out-of-plane locked mode");
    }
    for at in ["0,40,-40", "30,0,90", "0,-20,60"] {
        assert_eq!(
            json(&["ctrb", "--at", at, "--json"])["controllable"],
            true,
            "at {at}"
        );
    }
}

/// `lqr --json` gives a 3 × 14 gain whose closed loop is stable, continuous
/// and discrete (|z| < 1), and `poles` agrees with it.
#[test]
fn lqr_and_poles_json() {
    let out = flexarm(&["lqr", "--at", "0,0,90", "--no-gravity", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let k: Vec<Vec<f64>> = serde_json::from_value(v["gain"].clone()).unwrap();
    assert_eq!((k.len(), k[0].len()), (3, 14));
    let poles: Vec<[f64; 2]> = serde_json::from_value(v["closed_loop_poles"].clone()).unwrap();
    assert!(poles.iter().all(|p| p[0] < 0.0));
    let out = flexarm(&["lqr", "--at", "0,0,90", "--no-gravity", "--ts", "0.001", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let z: Vec<[f64; 2]> = serde_json::from_value(v["closed_loop_poles"].clone()).unwrap();
    assert!(z.iter().all(|p| p[0].hypot(p[1]) < 1.0));
    let out = flexarm(&[
        "poles",
        "--controller",
        "lqr",
        "--at",
        "0,0,90",
        "--no-gravity",
        "--json",
    ]);
    let same: Vec<[f64; 2]> = serde_json::from_value(
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["poles"].clone(),
    )
    .unwrap();
    assert_eq!(same.len(), poles.len());
    let out = flexarm(&["poles", "--controller", "pd", "--at", "0,0,0", "--json"]);
    let pd: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 14 arm states plus the three derivative filters.
    assert_eq!(pd["poles"].as_array().unwrap().len(), 17);
    let out = flexarm(&["lqr", "--at", "0,0,90", "--ruu", "1,2"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("input weights must have 3 entries"));
}

/// `modal-map` writes one CSV row per grid point and the SVG; without gravity
/// the locked in-plane frequency depends on the elbow alone (§5.1.4).
#[test]
fn modal_map_and_frf_write_their_files() {
    let dir = scratch_dir("maps");
    let out = flexarm(&[
        "modal-map",
        "--shoulder",
        "-30:60:30",
        "--elbow",
        "-60:60:60",
        "--locked",
        "--no-gravity",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("modal_map.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4 * 3);
    for r in &rows {
        let same_elbow = rows.iter().find(|o| o[1] == r[1]).unwrap();
        assert!((r[2] - same_elbow[2]).abs() < 1e-6 * r[2]);
    }
    assert!(
        std::fs::read_to_string(dir.join("modal_map.svg"))
            .unwrap()
            .contains("first in-plane")
    );
    let out = flexarm(&[
        "frf",
        "--at",
        "0,0,0",
        "--input",
        "base",
        "--output",
        "theta1",
        "--out",
        dir.join("frf").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let frf = std::fs::read_to_string(dir.join("frf/frf.csv")).unwrap();
    assert_eq!(frf.lines().count(), 401);
    let bad = flexarm(&["modal-map", "--shoulder", "0:10", "--elbow", "0:10:5"]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("expected FROM:TO:STEP"));
}

/// `schedule` stores a versioned grid of 3 × 14 gains covering the joint limits.
#[test]
fn schedule_writes_a_versioned_gain_file() {
    let dir = scratch_dir("schedule");
    let file = dir.join("gs.json");
    let out = flexarm(&["schedule", "--step", "0.5", "--out", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = read_json(&file);
    assert_eq!(v["format_version"], 1);
    let (s, e) = (
        v["shoulder"]["points"].as_u64().unwrap(),
        v["elbow"]["points"].as_u64().unwrap(),
    );
    // Shoulder −30°..90° and elbow ±90° in 0.5 rad steps.
    assert_eq!((s, e), (5, 7));
    let gains = v["gains"].as_array().unwrap();
    assert_eq!(gains.len() as u64, s * e);
    assert_eq!(gains[0].as_array().unwrap().len(), 3);
    assert_eq!(gains[0][0].as_array().unwrap().len(), 14);
}

/// `ik` inverts `dynamics`' tip position of the rigid arm, and refuses points out of reach.
#[test]
fn ik_recovers_the_joint_angles() {
    let out = flexarm(&["dynamics", "--q", "0.5,0.7,-0.6,0,0,0,0", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let tip: Vec<f64> = serde_json::from_value(v["tip_position"].clone()).unwrap();
    let arg = format!("{},{},{}", tip[0], tip[1], tip[2]);
    let out = flexarm(&["ik", "--tip", &arg, "--elbow", "up", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let theta: Vec<f64> = serde_json::from_value(v["theta_rad"].clone()).unwrap();
    for (a, b) in theta.iter().zip([0.5, 0.7, -0.6]) {
        assert!((a - b).abs() < 1e-9, "{theta:?}");
    }
    let out = flexarm(&["ik", "--tip", "2,0,0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("outside the workspace"));
}

/// `flexarm compare` writes the report and the summary in the schema,
/// and its numbers are those of the same run made by `flexarm simulate`.
#[test]
fn compare_writes_report_and_summary_matching_simulate() {
    let dir = scratch_dir("compare");
    let out = flexarm(&[
        "compare",
        "--controllers",
        "pd,gs-lqr",
        "--payloads",
        "0.0",
        "--repeats",
        "2",
        "--duration",
        "1.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = read_json(dir.join("summary.json"));
    let pd = &summary["tracking"]["pd"]["0.0"]["theta1_max_deg"];
    // 1.5 s runs hold the first peak after the impulse, not the 10 s energy window.
    let gs = &summary["disturbance"]["gs-lqr"]["0.0"]["peak_z_mm"];
    let energy = &summary["disturbance"]["gs-lqr"]["0.0"]["energy_z_mm2"];
    assert_eq!(
        (&energy["mean"], &energy["too_short"], &energy["runs"]),
        (
            &serde_json::Value::Null,
            &serde_json::json!(2),
            &serde_json::json!(2)
        )
    );
    assert!(
        energy["note"]
            .as_str()
            .unwrap()
            .contains("needs the record until 10.50 s"),
        "{energy}"
    );
    assert!(pd["mean"].is_f64() && pd["std"].is_f64() && gs["mean"].is_f64());
    assert_eq!(pd["std"], 0.0, "PD reads no noisy sensor: its repeats coincide");
    let settings = &summary["settings"];
    assert_eq!(settings["duration_s"]["disturbance"], 1.5);
    approx_eq(
        settings["controllers"]["gs-lqr"]["controller_rate_hz"]
            .as_f64()
            .unwrap(),
        1000.0,
    );
    approx_eq(
        settings["controllers"]["pd"]["integrator"]["step_s"]
            .as_f64()
            .unwrap(),
        1e-4,
    );
    assert!(
        gs["std"].as_f64().unwrap() > 0.0,
        "GS-LQR repeats see different noise"
    );

    let single = scratch_dir("compare-single");
    let out = flexarm(&["simulate", "--duration", "1.5", "--out", single.to_str().unwrap()]);
    assert!(out.status.success());
    let simulated: serde_json::Value = read_json(single.join("summary.json"));
    let direct = simulated["measures"]["theta1_max_deg"].as_f64().unwrap();
    approx_eq(pd["mean"].as_f64().unwrap(), direct);

    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("Table 11.2 analogue") && html.contains("Table 11.1 analogue"));
    assert!(html.trim_end().ends_with("</html>") && html.matches("<svg").count() >= 12);
    for file in ["runs.csv", "table_11_2.csv", "table_11_3.csv"] {
        assert!(dir.join(file).exists(), "{file}");
    }

    // Welch's test reads the same runs back: its sample means are the summary's.
    let runs = dir.join("runs.csv");
    let out = flexarm(&[
        "welch",
        "--runs",
        runs.to_str().unwrap(),
        "--a",
        "gs-lqr",
        "--b",
        "pd",
        "--measure",
        "peak_z_mm",
        "--test",
        "disturbance",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let welch: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    approx_eq(welch["a"]["mean"].as_f64().unwrap(), gs["mean"].as_f64().unwrap());
    assert!(welch["welch"]["p_value"].is_f64());
    let out = flexarm(&[
        "welch",
        "--runs",
        runs.to_str().unwrap(),
        "--a",
        "nope",
        "--b",
        "pd",
        "--measure",
        "x",
    ]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("no runs of \"nope\""));
}

/// A run too short for a measure's window reports "n/a" with the reason, in
/// the table and as `null` in summary.json, never a 0; the settings are
/// recorded as used (the RK4 step cut to the 5 kHz controller's period).
#[test]
fn simulate_marks_measures_without_data_and_records_settings_as_used() {
    let dir = scratch_dir("short");
    let out = flexarm(&[
        "simulate",
        "--duration",
        "0.8",
        "--step",
        "0.01",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let row = stdout
        .lines()
        .find(|l| l.starts_with("δy max after manoeuvre"))
        .unwrap();
    assert!(row.contains("n/a") && !row.contains("0.00"), "{row}");
    assert!(
        stdout.contains("the run ends at 0.80 s, this measure needs the record until 1.50 s"),
        "{stdout}"
    );
    let summary: serde_json::Value = read_json(dir.join("summary.json"));
    for key in ["delta_y_max_mm", "settle_z_s", "theta1_ss_deg", "theta1_max_deg"] {
        assert_eq!(summary["measures"][key], serde_json::Value::Null, "{key}");
        assert!(
            summary["measure_notes"][key].as_str().unwrap().starts_with("n/a"),
            "{key}"
        );
    }
    let integrator = &summary["integrator"];
    assert_eq!(integrator["method"], "rk4");
    approx_eq(integrator["step_s"].as_f64().unwrap(), 2e-4);
    approx_eq(integrator["requested_step_s"].as_f64().unwrap(), 0.01);
    approx_eq(summary["controller_rate_hz"].as_f64().unwrap(), 5000.0);
}

/// `welch` refuses a malformed value with its line instead of skipping it,
/// and counts the runs that did not settle instead of dropping them unmarked.
#[test]
fn welch_refuses_malformed_values_and_counts_unsettled_runs() {
    let dir = scratch_dir("welch");
    let runs = dir.join("runs.csv");
    let header = "controller,payload_delta_kg,test,repeat,seed,measure,value,status\n";
    let row = |c: &str, r: usize, v: &str, status: &str| {
        format!("{c},0.0,tracking,{r},{},settle_y_s,{v},{status}\n", r + 1)
    };
    let mut text = header.to_string();
    for (r, v) in ["1.0", "2.0", "3.0"].iter().enumerate() {
        text += &row("a", r, v, "measured");
    }
    text += &row("a", 3, "", "not-settled");
    for (r, v) in ["5.0", "6.0", "7.0"].iter().enumerate() {
        text += &row("b", r, v, "measured");
    }
    std::fs::write(&runs, &text).unwrap();
    let args = [
        "welch",
        "--runs",
        runs.to_str().unwrap(),
        "--a",
        "a",
        "--b",
        "b",
        "--measure",
        "settle_y_s",
    ];
    let out = flexarm(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("2.0000 ± 1.0000 (n = 3 of 4 runs; 1 not settled, left out)"),
        "{stdout}"
    );
    // Means 2 and 6, both variances 1, n = 3: t = −4 / sqrt(2/3).
    assert!(
        stdout.contains(&format!("Welch t = {:.3}", -4.0 / (2.0f64 / 3.0).sqrt())),
        "{stdout}"
    );
    std::fs::write(&runs, text.replacen("2.0,measured", "2.O,measured", 1)).unwrap();
    let out = flexarm(&args);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("runs.csv:3: value \"2.O\" is not a finite number"),
        "{err}"
    );
}

fn approx_eq(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
}

/// The printed experiment file is the thesis' settings: a run with it equals a
/// run without it; a changed gain changes the run; a bad value is located.
#[test]
fn experiment_file_round_trips_overrides_and_reports_errors() {
    let dir = scratch_dir("experiment");
    let out = flexarm(&["experiment"]);
    assert!(out.status.success());
    let defaults = dir.join("defaults.toml");
    std::fs::write(&defaults, &out.stdout).unwrap();
    let theta1_max = |name: &str, extra: &[&str]| {
        let run_dir = dir.join(name);
        let mut args = vec![
            "simulate",
            "--duration",
            "1.5",
            "--out",
            run_dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = flexarm(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value = read_json(run_dir.join("summary.json"));
        s["measures"]["theta1_max_deg"].as_f64().unwrap()
    };
    let plain = theta1_max("plain", &[]);
    assert_eq!(
        theta1_max("defaults", &["--experiment", defaults.to_str().unwrap()]),
        plain
    );
    // Twice the base joint's proportional gain: a stiffer servo lags less.
    let stiffer = dir.join("stiffer.toml");
    std::fs::write(&stiffer, "[pd]\nproportional_v_per_rad = [5.2, 4.5, 2.8]\n").unwrap();
    let stiffer_lag = theta1_max("stiffer", &["--experiment", stiffer.to_str().unwrap()]);
    assert!(stiffer_lag.abs() < plain.abs(), "{stiffer_lag} vs {plain}");

    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[mrac]\nalpha = -1.0\n").unwrap();
    let out = flexarm(&["simulate", "--experiment", bad.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("bad.toml:2: mrac.alpha: must not be negative"),
        "{stderr}"
    );
}

/// `--disconnect` cuts one accelerometer: from then on its logged reading is
/// the band-pass's free response to a zero input, bounded by the 1 Hz
/// Butterworth high-pass envelope (|a_before| e^{−ζωt}/√(1 − ζ²), ζ = 1/√2,
/// ω = 2π rad/s, a_before = gravity's g plus the vibration's peak), while the
/// other channels keep reading.
#[test]
fn disconnect_cuts_one_accelerometer() {
    let dir = scratch_dir("disconnect");
    let out = flexarm(&[
        "simulate",
        "--controller",
        "gs-lqr",
        "--test",
        "disturbance",
        "--duration",
        "2.0",
        "--disconnect",
        "a3y@1.2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("run.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, a3y, a3z) = (col("time_s"), col("acc3y_m_s2"), col("acc3z_m_s2"));
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let peak = |c: usize, from: f64, to: f64| {
        rows.iter()
            .filter(|r| r[t] >= from && r[t] < to)
            .map(|r| r[c].abs())
            .fold(0.0, f64::max)
    };
    let vibration = peak(a3y, 0.6, 1.2);
    assert!(vibration > 0.05, "the impulse shakes the forearm: {vibration}");
    let (zeta, omega) = (std::f64::consts::FRAC_1_SQRT_2, 2.0 * std::f64::consts::PI);
    let envelope = |dt: f64| (9.81 + vibration) * (-zeta * omega * dt).exp() / (1.0 - zeta * zeta).sqrt();
    let late = peak(a3y, 1.8, 2.0);
    assert!(late <= envelope(0.6), "{late} vs {}", envelope(0.6));
    assert!(peak(a3z, 1.8, 2.0) > 0.01, "the other channels still read");

    let out = flexarm(&["simulate", "--controller", "gs-lqr", "--disconnect", "a9@1"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("unknown channel"));
    let out = flexarm(&["simulate", "--controller", "pd", "--disconnect", "a3y@1"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("reads no accelerometer"));
}

/// Model-level and file-level errors say each thing once: the robot file,
/// then where and why (no static equilibrium: which angles, which link,
/// which keys); a file error names its file once; a negative first list
/// entry is a number.
#[test]
fn errors_name_the_robot_and_the_cause_once() {
    let dir = scratch_dir("heavy");
    let text = String::from_utf8(flexarm(&["robot", "--show", "thesis"]).stdout)
        .unwrap()
        .replacen("tip_mass_kg = 1.9", "tip_mass_kg = 190.0", 1);
    let file = dir.join("heavy.toml");
    std::fs::write(&file, &text).unwrap();
    let out = flexarm(&[
        "modal",
        "--robot",
        file.to_str().unwrap(),
        "--at",
        "-0,0,90",
        "--locked",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    // After the robot's small-deflection warning, the error, once.
    let error = err.lines().find(|l| l.starts_with("error:")).unwrap_or_default();
    assert!(
        error.starts_with(&format!(
            "error: robot {}: no static equilibrium at θ = (0, 0, 90) deg: link3 gives way",
            file.display()
        )),
        "{err}"
    );
    assert_eq!(err.matches("no static equilibrium").count(), 1, "{err}");
    assert!(err.contains("masses.tip_mass_kg"), "{err}");

    std::fs::write(
        &file,
        text.replacen("tip_mass_kg = 190.0", "tip_mass_kg = [1.9]", 1),
    )
    .unwrap();
    let out = flexarm(&["modal", "--robot", file.to_str().unwrap(), "--at", "0,0,90"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("heavy.toml").count(), 1, "{err}");
    let line = text.lines().position(|l| l.starts_with("tip_mass_kg")).unwrap() + 1;
    assert!(
        err.contains(&format!(":{line}: masses.tip_mass_kg: invalid type")),
        "{err}"
    );
}

/// A rate of 1e-300 Hz is refused at its key, the number shown as written
/// (the design it once reached would have overflowed); a failed design
/// says the controller, the design point and the reason once, with a
/// period of 1e300 s as written.
#[test]
fn a_failed_design_says_its_reason_once() {
    let dir = scratch_dir("design");
    let file = dir.join("slow.toml");
    std::fs::write(&file, "[mrac]\nsample_rate_hz = 1e-300\n").unwrap();
    let out = flexarm(&[
        "simulate",
        "--controller",
        "mrac",
        "--experiment",
        file.to_str().unwrap(),
        "--duration",
        "0.1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("slow.toml:2: mrac.sample_rate_hz: must be in [1, 100000] Hz, got 1e-300"),
        "{err}"
    );

    let out = flexarm(&["lqr", "--at", "0,0,90", "--ts", "1e300"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error: robot thesis: at θ = (0, 0, 90) deg: "),
        "{err}"
    );
    assert_eq!(err.matches("overflows").count(), 1, "{err}");
}

/// `modal` on an assumed-modes robot: single-link-hub locked without gravity
/// has its torsion mode where the one-coordinate model of eq 4.18 puts it,
/// ω² = (GJ/L) / (ρI_p L/3 + I_tip,x) = 10 / (1e-3/3 + 1e-4) (24.18 Hz); the
/// zeros of the hub angle (held, rigid drive) are the locked modes (§4.5);
/// `--at` takes one angle per joint.
#[test]
fn modal_on_an_assumed_modes_robot_names_its_modes() {
    let json = |args: &[&str]| -> serde_json::Value {
        let out = flexarm(args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let base = ["modal", "--robot", "single-link-hub", "--at", "0", "--no-gravity"];
    let locked = json(&[&base[..], &["--locked", "--json"]].concat());
    let modes = locked["modes"].as_array().unwrap();
    let torsion: Vec<f64> = modes
        .iter()
        .filter(|m| m["kind"]["kind"] == "torsion")
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    let expected = (10.0f64 / (1e-3 / 3.0 + 1e-4)).sqrt() / std::f64::consts::TAU;
    assert_eq!(torsion.len(), 1, "{modes:?}");
    assert!(
        (torsion[0] / expected - 1.0).abs() < 1e-9,
        "{} vs {expected}",
        torsion[0]
    );
    let zeros = json(&[&base[..], &["--zeros", "--json"]].concat());
    let hub = &zeros["poles_zeros"]["joints"][0];
    assert_eq!(hub["joint"], "hub");
    let frequencies = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|m| m["frequency_hz"].as_f64().unwrap())
            .collect()
    };
    let (z, l) = (frequencies(&hub["zeros"]), frequencies(&locked["modes"]));
    assert_eq!(z.len(), l.len());
    assert!(
        z.iter().zip(&l).all(|(a, b)| (a - b).abs() < 1e-9 * b),
        "{z:?} vs {l:?}"
    );
    // Locked, each mode has the (positive, underdamped) ratio of the damped braked arm.
    let thesis = json(&[
        "modal",
        "--robot",
        "thesis-high-order",
        "--at",
        "0,0,0",
        "--locked",
        "--json",
    ]);
    let (damping, modes) = (
        thesis["damping"].as_array().unwrap(),
        thesis["modes"].as_array().unwrap(),
    );
    assert_eq!(damping.len(), modes.len());
    assert!(
        damping
            .iter()
            .all(|z| z.as_f64().is_some_and(|z| z > 0.0 && z < 1.0)),
        "{damping:?}"
    );
    let out = flexarm(&["modal", "--robot", "single-link-hub", "--at", "0,0,0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--at needs 1 finite joint angles"));
    let out = flexarm(&["modal", "--at", "0,0,0", "--zeros"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--zeros is for assumed-modes robots"));
}

/// The worked example of docs/robot-file.md loads, prints back, is analysed
/// and simulated: 3 joints + 2 × (2 + 2) bending + 2 torsion + 3 motor angles
/// = 16 coordinates, 13 of them free with the brakes on; `simulate --plant`
/// runs the thesis' PD on it and its summary names the plant.
#[test]
fn the_worked_example_robot_file_loads_and_simulates() {
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/examples/carbon-forearm.toml"
    );
    let shown = flexarm(&["robot", "--show", example]);
    assert!(
        shown.status.success(),
        "{}",
        String::from_utf8_lossy(&shown.stderr)
    );
    assert!(String::from_utf8_lossy(&shown.stdout).contains("name = \"carbon-forearm\""));
    let out = flexarm(&["modal", "--robot", example, "--at", "0,0,0", "--locked", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["coordinates"].as_array().unwrap().len(), 16);
    assert_eq!(v["modes"].as_array().unwrap().len(), 13);
    let dir = scratch_dir("example-plant");
    let folder = dir.join("run");
    let run = flexarm(&[
        "simulate",
        "--plant",
        example,
        "--controller",
        "pd",
        "--duration",
        "1",
        "--out",
        folder.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary: serde_json::Value = read_json(folder.join("summary.json"));
    assert_eq!(summary["plant"], "carbon-forearm", "{summary}");
}

/// `compare --plant`: the title and the summary name the plant the
/// controllers ran on, not only the design robot.
#[test]
fn compare_on_another_plant_names_it() {
    let dir = scratch_dir("compare-plant");
    let folder = dir.join("cmp");
    let out = short_compare(&folder, &["--plant", "thesis-high-order", "--controllers", "pd"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("Controller comparison on robot \"thesis\" on plant \"thesis-high-order\""),
        "{text}"
    );
    let summary: serde_json::Value = read_json(folder.join("summary.json"));
    assert_eq!(summary["plant"], "thesis-high-order");
}

/// `simulate --robot` on an assumed-modes arm of two joints: the joint PD
/// with gains from the experiment file, signals and files sized by the arm.
/// Its links move in a horizontal plane and its actuators have no friction,
/// so nothing holds the joints off their reference at rest: the type-1 loop's
/// steady-state errors vanish. Table 11.2 (three joints) is not shown beside
/// it; without two gains per joint, or with a controller designed on the
/// reduced model, the run is refused with the reason.
#[test]
fn simulate_drives_a_two_joint_arm_with_the_joint_pd() {
    let dir = scratch_dir("two-joint");
    let settings = dir.join("gains.toml");
    std::fs::write(
        &settings,
        "[pd]\nproportional_v_per_rad = [20.0, 10.0]\nderivative_v_s_per_rad = [4.0, 1.5]\nfriction_compensation = false\n",
    )
    .unwrap();
    let folder = dir.join("run");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "--robot",
            "planar-two-link",
            "--out",
            folder.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        flexarm(&args)
    };
    let out = run(&["--experiment", settings.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("θ2 steady-state error") && !text.contains("θ3"),
        "{text}"
    );
    assert!(!text.contains("Table 11.2"), "{text}");
    let csv = std::fs::read_to_string(folder.join("run.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"theta2_rad") && header.contains(&"u2_v") && header.contains(&"delta2y_m"));
    assert!(!header.iter().any(|h| h.starts_with("theta3")), "{header:?}");
    let summary: serde_json::Value = read_json(folder.join("summary.json"));
    assert!(summary["thesis_table_11_2"].is_null());
    for key in ["theta1_ss_deg", "theta2_ss_deg"] {
        let error = summary["measures"][key].as_f64().unwrap();
        assert!(error.abs() < 1e-3, "{key} = {error} deg");
    }
    assert!(summary["measures"].get("theta3_ss_deg").is_none());

    let refused = run(&[]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("proportional_v_per_rad has 3 entries") && err.contains("2 joints"),
        "{err}"
    );
    let refused = run(&["--controller", "mrac"]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("reduced 7-DOF model"), "{err}");
    // The LQR of any arm runs once eq 7.7 (three joints) is off, and
    // regulates both joints onto the reference as well.
    let refused = run(&["--controller", "lqr"]);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("friction_compensation = false"), "{err}");
    std::fs::write(&settings, "[lqr]\nfriction_compensation = false\n").unwrap();
    let out = run(&["--controller", "lqr", "--experiment", settings.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = read_json(folder.join("summary.json"));
    for key in ["theta1_ss_deg", "theta2_ss_deg"] {
        let error = summary["measures"][key].as_f64().unwrap();
        assert!(error.abs() < 1e-2, "lqr {key} = {error} deg");
    }
}

/// `compare --robot` on the assumed-modes thesis arm: the PD and the LQR of
/// any arm, fixed and gain-scheduled, are designed on it and run on it; an arm of two joints is refused
/// (Tables 11.2-11.3 are per base, shoulder and elbow), and so is a
/// controller that needs the reduced model.
#[test]
fn compare_designs_on_an_assumed_modes_arm() {
    let dir = scratch_dir("compare-design");
    let folder = dir.join("cmp");
    let compare = |robot: &str, controllers: &str| {
        short_compare(&folder, &["--robot", robot, "--controllers", controllers])
    };
    let out = compare("thesis-high-order", "pd,lqr,gs-lqr");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("Controller comparison on robot \"thesis-high-order\""),
        "{text}"
    );
    let summary: serde_json::Value = read_json(folder.join("summary.json"));
    assert_eq!(summary["robot"], "thesis-high-order");
    let refused = compare("planar-two-link", "pd");
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("three-joint arms"),
        "{err}"
    );
    let refused = compare("thesis-high-order", "mrac");
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("reduced 7-DOF model"),
        "{err}"
    );
}

/// `linearize` and `ctrb` on an assumed-modes arm: A and B sized by its
/// coordinates and named by them; on the planar arm (vertical axes, gravity does no work) a
/// rotation of the whole arm about the first axis changes no force, so A's
/// column of that angle is zero, and the holding voltages are zero.
#[test]
fn linearize_an_assumed_modes_arm() {
    let out = flexarm(&[
        "linearize",
        "--robot",
        "planar-two-link",
        "--at",
        "10,20",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let a = v["a"].as_array().unwrap();
    let states = v["state"].as_array().unwrap();
    assert_eq!(
        (a.len(), states.len(), v["b"][0].as_array().unwrap().len()),
        (12, 12, 2)
    );
    let first = states.iter().position(|s| s == "q:shoulder.angle_rad").unwrap();
    assert!(a.iter().all(|row| row[first].as_f64().unwrap() == 0.0));
    assert!(
        v["u0_v"]
            .as_array()
            .unwrap()
            .iter()
            .all(|u| u.as_f64().unwrap().abs() < 1e-12)
    );
    let wrong = flexarm(&["linearize", "--robot", "planar-two-link", "--at", "10,20,30"]);
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("--at needs 2 finite joint angles"));
    // The planar arm has no out-of-plane modes to lose, and its two torques
    // move every in-plane mode: controllable (PBH).
    let ctrb = flexarm(&["ctrb", "--robot", "planar-two-link", "--at", "10,20", "--json"]);
    assert!(ctrb.status.success(), "{}", String::from_utf8_lossy(&ctrb.stderr));
    let v: serde_json::Value = serde_json::from_slice(&ctrb.stdout).unwrap();
    assert_eq!(v["controllable"], true);
}

/// `compare` with one payload, one repeat and 1 s runs into `folder`, plus `extra`.
fn short_compare(folder: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["compare", "--payloads", "0", "--repeats", "1", "--duration", "1"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", folder.to_str().unwrap()]);
    flexarm(&args)
}
