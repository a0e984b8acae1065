//! Runs on a remote plant (issue 15 §1: the runtime's backends): the page's
//! run goes to a `flexarm plant` over UDP and is stored like any other,
//! its measures n/a with the reason (a remote plant reports its sensors,
//! not the true arm); what only the in-process arm has is refused naming
//! the field.

mod common;
use axum::http::StatusCode;
use common::{call, json, scratch, state_with};
use flexarm_rt::remote::{PlantServer, ServerConfig};
use flexarm_web::lab::Lab;
use std::sync::Arc;

/// The last frame's encoder angles (rad), from frames.csv.
fn last_angles(csv: &str) -> Vec<f64> {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let last: Vec<&str> = lines.next_back().unwrap().split(',').collect();
    (0..3)
        .map(|j| {
            let column = header
                .iter()
                .position(|h| *h == format!("angle_rad_{j}"))
                .unwrap();
            last[column].parse().unwrap()
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_on_a_remote_plant_is_stored_with_its_measures_marked() {
    let arm: Arc<dyn flexarm_model::arm::ArmModel> = Arc::new(flexarm_model::robots::thesis());
    let plant = PlantServer::bind("127.0.0.1:0", arm, ServerConfig::default())
        .unwrap()
        .spawn()
        .unwrap();
    let dir = scratch("remote");
    let lab = Lab::thesis().with_remote_plants(vec![plant.address()]);
    let s = state_with(&dir, lab);
    let run = |remote: bool| {
        let remote = match remote {
            true => format!(r#", "remote_plant": "{}""#, plant.address()),
            false => String::new(),
        };
        format!(r#"{{"controller": "pd", "duration_s": 1.0, "ideal_converters": true{remote}}}"#)
    };
    let (status, body) = call(&s, "POST", "/api/runs", &run(true)).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let remote = json(&body);
    assert_eq!(remote["ending"], "finished");
    for m in remote["measures"].as_array().unwrap() {
        assert!(m["value"].is_null());
        assert!(m["note"].as_str().unwrap().contains("remote plant"), "{m}");
    }
    let (_, remote_csv) = call(&s, "GET", &format!("/api/runs/{}/frames.csv", remote["id"]), "").await;
    // 1 s at 5 kHz and the stopping cycle.
    assert_eq!(
        remote_csv.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 5001
    );
    // The plant across the network is the same simulated arm (RK4 at 0.1 ms,
    // every plant term): the run ends where the in-process one does.
    let (status, body) = call(&s, "POST", "/api/runs", &run(false)).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let (_, local_csv) = call(
        &s,
        "GET",
        &format!("/api/runs/{}/frames.csv", json(&body)["id"]),
        "",
    )
    .await;
    assert_eq!(last_angles(&remote_csv), last_angles(&local_csv));
    // What only the in-process arm has, or a plant the server was not given, is refused.
    let address = plant.address();
    for (request, field) in [
        (
            r#"{"controller": "pd", "remote_plant": "127.0.0.1:9"}"#.to_string(),
            "remote_plant",
        ),
        (
            format!(
                r#"{{"controller": "pd", "remote_plant": "{address}", "fault": {{"at_time_s": 1, "fault": {{"kind": "accelerometer-dead", "channel": 3}}}}}}"#
            ),
            "fault",
        ),
        (
            format!(r#"{{"controller": "pd", "remote_plant": "{address}", "test": "disturbance"}}"#),
            "test",
        ),
        (
            format!(r#"{{"controller": "pd", "remote_plant": "{address}", "payload_delta_kg": 0.5}}"#),
            "payload_delta_kg",
        ),
    ] {
        let (status, body) = call(&s, "POST", "/api/runs", &request).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{request}: {body}");
        assert_eq!(json(&body)["field"], field, "{request}: {body}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
