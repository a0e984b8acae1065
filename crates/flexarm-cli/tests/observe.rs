//! `flexarm observe` as a user meets it: the thesis' observers on the thesis
//! arm, the encoder-only Kalman filter on any arm, the quantities sized by
//! the design arm, and the thesis' observers refused where there is no
//! reduced model.

mod common;

use common::{flexarm, scratch_dir};
use serde_json::Value;

/// The sliding observer watching the high-gain PD: the JSON table has every
/// quantity, finite; the true joint velocities are those of the trapezoid
/// (0.5 rad in 1 s twice, held otherwise: RMS over the 5.5 s window about
/// √(2·∫ẋ²dt/5.5) = 0.36 rad/s for the fifth-order step, ẋ = (30τ²−60τ³+30τ⁴)·0.5);
/// and the CSV and both plots are written.
#[test]
fn observe_sliding_json_reports_rms_errors() {
    let dir = scratch_dir("observe");
    let out = flexarm(&[
        "observe",
        "--observer",
        "sliding",
        "--json",
        "--allow-outside-limits",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["observer"], "sliding");
    // The elbow goes from its 90° limit to 90° + 0.5 rad = 118.648°.
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1);
    assert!(
        warnings[0]
            .as_str()
            .unwrap()
            .contains("elbow angle 118.648° is above its limit 90.000°")
    );
    let errors = v["rms_error"].as_object().unwrap();
    assert_eq!(errors.len(), 11);
    assert!(errors.values().all(|e| e.as_f64().is_some_and(f64::is_finite)));
    // ∫₀¹ (30τ² − 60τ³ + 30τ⁴)² dτ = 10/7, so the RMS is 0.5·√(2·(10/7)/5.5) (tracking lag aside).
    let expected = 0.5 * (2.0 * (10.0 / 7.0) / 5.5f64).sqrt();
    for key in ["thd1_rad_s", "thd2_rad_s", "thd3_rad_s"] {
        let truth = v["rms_true"][key].as_f64().unwrap();
        assert!(
            (truth - expected).abs() < 0.05 * expected,
            "{key}: {truth} vs {expected}"
        );
    }
    for file in ["observe.csv", "observe_velocities.svg", "observe_deflections.svg"] {
        assert!(dir.join(file).exists(), "{file}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `observe --json` with `args`, its JSON.
fn observe_json(name: &str, args: &[&str]) -> Value {
    let dir = scratch_dir(name);
    let mut all = vec!["observe", "--json", "--out", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = flexarm(&all);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The Kalman filter on the thesis arm reports the eleven quantities of the
/// thesis observers (the linearised estimator's) under the same keys, and its joint-velocity and link-2
/// vibration estimates beat the trivial estimate (zero): RMS error below the
/// RMS of the truth.
#[test]
fn kalman_on_the_thesis_arm_reports_the_thesis_quantities() {
    let v = observe_json(
        "observe-kalman-thesis",
        &["--observer", "kalman", "--allow-outside-limits"],
    );
    assert_eq!(v["observer"], "kalman");
    let linear = observe_json(
        "observe-linear-thesis",
        &["--observer", "linear", "--allow-outside-limits"],
    );
    let keys = |v: &Value| -> Vec<String> { v["rms_error"].as_object().unwrap().keys().cloned().collect() };
    assert_eq!(keys(&v).len(), 11);
    assert_eq!(keys(&v), keys(&linear));
    for key in ["thd1_rad_s", "thd2_rad_s", "thd3_rad_s", "d2y_mm", "d2z_mm"] {
        let (error, truth) = (
            v["rms_error"][key].as_f64().unwrap(),
            v["rms_true"][key].as_f64().unwrap(),
        );
        assert!(
            error < truth,
            "{key}: RMS error {error} against the truth's {truth}"
        );
    }
}

/// On an assumed-modes arm of two joints (gains from the experiment file):
/// the quantities are its two joints' velocities and its two sensed links'
/// vibration (links numbered by their joints, 1 and 2); the Kalman filter, on a frictionless arm that is its own design model, estimates the
/// in-plane vibration and its rate with an RMS error under a tenth of the
/// truth's. The accelerometer observers of §8.4 and §8.9 are refused, with
/// the reason.
#[test]
fn kalman_observes_a_two_joint_assumed_modes_arm() {
    let dir = scratch_dir("observe-two-joint");
    let gains = dir.join("gains.toml");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        &gains,
        "[pd_high]\nproportional_v_per_rad = [20.0, 10.0]\nderivative_v_s_per_rad = [4.0, 1.5]\nfriction_compensation = false\n",
    )
    .unwrap();
    let arm = [
        "--robot",
        "planar-two-link",
        "--experiment",
        gains.to_str().unwrap(),
    ];
    let mut args = vec!["--observer", "kalman"];
    args.extend_from_slice(&arm);
    let v = observe_json("observe-two-joint-run", &args);
    let errors = v["rms_error"].as_object().unwrap();
    let mut keys: Vec<&str> = errors.keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut expected = vec![
        "thd1_rad_s",
        "thd2_rad_s",
        "d1y_mm",
        "d1z_mm",
        "d2y_mm",
        "d2z_mm",
        "d1yd_mm_s",
        "d1zd_mm_s",
        "d2yd_mm_s",
        "d2zd_mm_s",
    ];
    expected.sort_unstable();
    assert_eq!(keys, expected);
    for key in ["d1y_mm", "d2y_mm", "d1yd_mm_s", "d2yd_mm_s"] {
        let (error, truth) = (
            v["rms_error"][key].as_f64().unwrap(),
            v["rms_true"][key].as_f64().unwrap(),
        );
        assert!(
            truth > 0.0 && error < 0.1 * truth,
            "{key}: RMS error {error} against the truth's {truth}"
        );
    }
    let mut refused = vec!["observe", "--observer", "linear", "--out", dir.to_str().unwrap()];
    refused.extend_from_slice(&arm);
    let out = flexarm(&refused);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("linear observer")
            && stderr.contains("reduced model")
            && stderr.contains("planar-two-link"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
