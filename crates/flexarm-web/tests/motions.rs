//! The motion builder's API and the run settings the page sends (issue 15
//! §3): a motion is previewed with its limit checks, refused naming the key
//! that is wrong, and run, shaped or not; an experiment file and a plant
//! are taken or refused naming the field.

mod common;
use axum::http::StatusCode;
use common::{call, json, scratch, state};
use flexarm_model::inverse_kinematics::ElbowArm;

/// The thesis arm's rigid kinematics, from its model's link lengths.
fn kinematics() -> ElbowArm {
    ElbowArm::of(&flexarm_model::robots::thesis())
}

/// crates/flexarm-model/motions/line.toml as the page sends it.
const LINE: &str = r#"{"angles": "operator", "start_deg": [40, 40, 40], "segment": [
    {"kind": "line", "to_m": [1.1, 0.3, 0.6], "duration_s": 2.0},
    {"kind": "hold", "duration_s": 1.0}]}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_line_is_previewed_on_the_straight_line_with_its_limits() {
    let s = state(&scratch("preview-line"));
    let (status, body) = call(&s, "POST", "/api/motions/preview", LINE).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let p = json(&body);
    assert_eq!(p["ok"], true, "{body}");
    // Operator 40°, 40°, 40° is model 40°, 50°, −40° (Appendix C.3).
    let start = [40f64.to_radians(), 50f64.to_radians(), (-40f64).to_radians()];
    let from = kinematics().tip_position(&start);
    let to = [1.1, 0.3, 0.6];
    let tips = p["tip_m"].as_array().unwrap();
    let times = p["time_s"].as_array().unwrap();
    assert_eq!(tips.len(), times.len());
    assert_eq!(tips.len(), 2 * flexarm_web::motions::PREVIEW_POINTS_PER_SEGMENT);
    let point = |v: &serde_json::Value| -> [f64; 3] { std::array::from_fn(|i| v[i].as_f64().unwrap()) };
    let first = point(&tips[0]);
    let last = point(tips.last().unwrap());
    for i in 0..3 {
        assert!((first[i] - from[i]).abs() < 1e-12, "{first:?} vs {from:?}");
        assert!((last[i] - to[i]).abs() < 1e-9, "{last:?} vs {to:?}");
    }
    // Every sampled tip lies on the segment between the two (distance from
    // the line), to 10 nm: a two-thousandth of what one encoder count of
    // the base joint moves the tip (Table 3.5's resolution at 1.3 m).
    let d: [f64; 3] = std::array::from_fn(|i| to[i] - from[i]);
    let length = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    for tip in tips {
        let r: [f64; 3] = std::array::from_fn(|i| point(tip)[i] - from[i]);
        let along = (0..3).map(|i| r[i] * d[i]).sum::<f64>() / length;
        let off = (r.iter().map(|x| x * x).sum::<f64>() - along * along)
            .max(0.0)
            .sqrt();
        assert!(
            off < 1e-8 && along > -1e-8 && along < length + 1e-8,
            "{tip}: {off} m off the line"
        );
    }
    assert_eq!(p["segments"][1]["start_s"], 2.0);
    assert_eq!(p["end_s"], 3.0);
    assert_eq!(p["manoeuvre_end_s"], 2.0);
    // The check's report: Table 3.5's ranges and a margin for each joint.
    let joints = p["report"]["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 3);
    for j in joints {
        assert!(j["lower_margin_deg"].as_f64().unwrap() >= 0.0);
        assert!(j["voltage_v"].as_f64().unwrap() <= j["voltage_limit_v"].as_f64().unwrap());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_motion_out_of_reach_or_beyond_a_limit_is_shown_where_it_fails() {
    let s = state(&scratch("preview-bad"));
    let k = kinematics();
    // A point farther than l2 + l3 from the shoulder is out of reach.
    let far = 1.01 * (k.upper_m + k.fore_m);
    let motion = format!(
        r#"{{"angles": "model", "start_deg": [0, 40, -50], "segment": [
        {{"kind": "hold", "duration_s": 0.5}},
        {{"kind": "line", "to_m": [{far}, 0, 0], "duration_s": 1}}]}}"#
    );
    let (status, body) = call(&s, "POST", "/api/motions/preview", &motion).await;
    // The end point cannot be planned: the request itself is refused.
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_eq!(json(&body)["field"], "motion");
    assert!(body.contains("segment[1]"), "{body}");
    // A step past the base joint's range plans, and fails its check in that segment.
    let upper = flexarm_model::arm::ArmModel::joints(&flexarm_model::robots::thesis())[0]
        .upper_limit_rad
        .to_degrees();
    let motion = format!(
        r#"{{"angles": "model", "start_deg": [0, 40, -50], "segment": [
        {{"kind": "hold", "duration_s": 0.5}},
        {{"kind": "step", "to_deg": [{}, 40, -50], "duration_s": 1}}]}}"#,
        upper + 10.0
    );
    let (status, body) = call(&s, "POST", "/api/motions/preview", &motion).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let p = json(&body);
    assert_eq!(p["ok"], false);
    assert_eq!(p["failure"]["segment"], 1);
    // The step reaches the limit (upper − 0 of a +upper+10° move) part way.
    let t = p["failure"]["time_s"].as_f64().unwrap();
    assert!(t > 0.5 && t < 1.5, "{t}");
    // Running it is refused for the same reason.
    let run = format!(r#"{{"controller": "pd", "motion": {motion}}}"#);
    let (status, body) = call(&s, "POST", "/api/runs", &run).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_eq!(json(&body)["field"], "motion");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_key_of_a_motion_or_a_setting_is_named() {
    let s = state(&scratch("bad-keys"));
    let cases = [
        (
            "/api/motions/preview",
            r#"{"angles": "model", "start_deg": [0, 40, -50], "segment": [{"kind": "step", "duration_s": 1}]}"#,
            "motion.segment[0].to_deg",
        ),
        (
            "/api/motions/preview",
            r#"{"angles": "model", "start_deg": [0, 40], "segment": [{"kind": "hold", "duration_s": 1}]}"#,
            "motion.start_deg",
        ),
        (
            "/api/motions/preview",
            r#"{"angles": "model", "start_deg": [0, 40, -50], "segment": [{"kind": "hold", "duration_s": -1}]}"#,
            "motion.segment[0].duration_s",
        ),
        (
            "/api/runs",
            r#"{"controller": "pd", "experiment": "[pd]\nsample_rate_hz = -5\n"}"#,
            "experiment",
        ),
        // A rate the runtime cannot run (1e12 Hz would ask for 1e13 cycles of record).
        (
            "/api/runs",
            r#"{"controller": "pd", "experiment": "[pd]\nsample_rate_hz = 1e12\n"}"#,
            "experiment",
        ),
        // The fastest rate it can, for the longest run: more cycles than a run keeps.
        (
            "/api/runs",
            r#"{"controller": "pd", "duration_s": 60, "experiment": "[pd]\nsample_rate_hz = 100000\n"}"#,
            "duration_s",
        ),
        (
            "/api/runs",
            r#"{"controller": "pd", "plant": "no-such-arm"}"#,
            "plant",
        ),
        (
            "/api/runs",
            r#"{"controller": "pd", "plant": "single-link-hub"}"#,
            "plant",
        ),
        (
            "/api/runs",
            r#"{"controller": "pd", "shaper": {"kind": "zvd", "modes": 9}}"#,
            "shaper.modes",
        ),
        (
            "/api/runs",
            r#"{"controller": "pd", "test": "disturbance", "shaper": {"kind": "zvd"}}"#,
            "shaper",
        ),
    ];
    for (uri, body, field) in cases {
        let (status, answer) = call(&s, "POST", uri, body).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{body}: {answer}");
        assert_eq!(json(&answer)["field"], field, "{body}: {answer}");
    }
}

/// The frames' last reference row (rad) and their count, from frames.csv.
async fn last_reference(s: &std::sync::Arc<flexarm_web::api::AppState>, id: i64) -> (Vec<f64>, usize) {
    let (_, csv) = call(s, "GET", &format!("/api/runs/{id}/frames.csv"), "").await;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<&str> = lines.collect();
    let last: Vec<&str> = rows.last().unwrap().split(',').collect();
    let reference = (0..3)
        .map(|j| {
            let column = header
                .iter()
                .position(|h| *h == format!("reference_rad_{j}"))
                .unwrap();
            last[column].parse().unwrap()
        })
        .collect();
    (reference, rows.len())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_shaped_step_ends_where_the_unshaped_one_does_one_damped_period_later() {
    let s = state(&scratch("shaped-motion"));
    let motion = r#"{"angles": "model", "start_deg": [0, 40, -50], "segment": [
        {"kind": "step", "to_deg": [20, 50, -40], "duration_s": 0.6}]}"#;
    let mut runs = Vec::new();
    for shaper in ["", r#", "shaper": {"kind": "zvd", "modes": 1}"#] {
        let request =
            format!(r#"{{"controller": "pd", "ideal_converters": true, "motion": {motion}{shaper}}}"#);
        let (status, body) = call(&s, "POST", "/api/runs", &request).await;
        assert_eq!(status, StatusCode::CREATED, "{body}");
        let run = json(&body);
        assert_eq!(run["test"], "motion");
        assert_eq!(run["ending"], "finished");
        runs.push(last_reference(&s, run["id"].as_i64().unwrap()).await);
    }
    // A shaper's impulses sum to one: the shaped command ends where the step does.
    let target = [20f64, 50.0, -40.0].map(f64::to_radians);
    for (reference, _) in &runs {
        for j in 0..3 {
            assert!((reference[j] - target[j]).abs() < 1e-12, "{reference:?}");
        }
    }
    // ZVD lasts one damped period of the mode it cancels (Singer & Seering):
    // the PD-held first mode where the step ends, by the modal analysis.
    let model = flexarm_model::robots::thesis();
    let designs = flexarm_control::controllers::Designs::new(&model);
    let hold = flexarm_study::motion_runs::ModelHold::Pd.resolve(&designs);
    let mode = flexarm_control::shaping::modes::arm_vibration_modes(&model, &target, &hold, 1).unwrap()[0];
    let period_s = 1.0 / (mode.frequency_hz * (1.0 - mode.damping_ratio * mode.damping_ratio).sqrt());
    // Each run lasts its command plus 5 s, at PD's 5 kHz.
    let added_cycles = runs[1].1 as f64 - runs[0].1 as f64;
    assert!(
        (added_cycles / 5000.0 - period_s).abs() <= 1.0 / 5000.0,
        "{added_cycles} cycles added, a damped period is {period_s} s"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_experiment_file_changes_the_controller() {
    let s = state(&scratch("experiment"));
    // PD at half the thesis' proportional gains (Table 7.1) lags further behind.
    let thesis = flexarm_control::controllers::ControllerSettings::thesis();
    let kp: Vec<String> = thesis
        .pd
        .gains
        .proportional_v_per_rad
        .iter()
        .map(|k| (k / 2.0).to_string())
        .collect();
    let experiment = format!("[pd]\nproportional_v_per_rad = [{}]\n", kp.join(", "));
    let mut lag = Vec::new();
    for extra in [
        String::new(),
        format!(
            ", \"experiment\": {}",
            serde_json::to_string(&experiment).unwrap()
        ),
    ] {
        let request =
            format!(r#"{{"controller": "pd", "ideal_converters": true, "duration_s": 1.5{extra}}}"#);
        let (status, body) = call(&s, "POST", "/api/runs", &request).await;
        assert_eq!(status, StatusCode::CREATED, "{body}");
        let run = json(&body);
        let max = run["measures"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["key"] == "theta2_max_deg")
            .unwrap()["value"]
            .as_f64()
            .unwrap();
        lag.push(max);
        if !extra.is_empty() {
            assert_eq!(run["request"]["experiment"], experiment);
        }
    }
    assert!(
        lag[1] > 1.2 * lag[0],
        "max θ2 tracking error: thesis {} deg, half kp {} deg",
        lag[0],
        lag[1]
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_arm_points_are_the_rigid_kinematics_without_deflection() {
    let s = state(&scratch("arm-points"));
    let theta = [0.3, 0.9, -0.7];
    let body = format!(
        r#"{{"q": [{}, {}, {}, 0, 0, 0, 0]}}"#,
        theta[0], theta[1], theta[2]
    );
    let (status, answer) = call(&s, "POST", "/api/arm/points", &body).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    let p = json(&answer);
    assert_eq!(p["deflected"], false);
    let tip = kinematics().tip_position(&theta);
    for i in 0..3 {
        assert!((p["tip_m"][i].as_f64().unwrap() - tip[i]).abs() < 1e-12, "{p}");
        assert_eq!(p["tip_m"][i], p["tip_rigid_m"][i]);
    }
    // A forearm deflection moves the tip and not the elbow.
    let body = format!(
        r#"{{"q": [{}, {}, {}, 0, 0, 0, 0.01]}}"#,
        theta[0], theta[1], theta[2]
    );
    let p = json(&call(&s, "POST", "/api/arm/points", &body).await.1);
    assert_eq!(p["deflected"], true);
    assert_eq!(p["elbow_m"], p["elbow_rigid_m"]);
    assert_ne!(p["tip_m"], p["tip_rigid_m"]);
    for bad in [
        r#"{"q": [0, 0, 0]}"#,
        r#"{"q": [0, 0, 0, 0, 0, 0, 1e999]}"#,
        r#"{"q": [0, 0, 0, 1e300, 0, 0, 0]}"#,
    ] {
        let (status, answer) = call(&s, "POST", "/api/arm/points", bad).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{bad}: {answer}");
        assert_eq!(json(&answer)["field"], "q");
    }
}
