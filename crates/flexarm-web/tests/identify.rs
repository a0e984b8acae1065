//! The identifications end to end through the router (issue 15 §2): a
//! modal test started from the page runs to done as a job and the modes
//! it stores agree with the plant's own held modes at that configuration;
//! bad requests are refused naming the field; an identification outlives
//! the server.

mod common;

use axum::http::StatusCode;
use common::{call_typed as call, job_ended, json, scratch, state};
use flexarm_model::arm_modal::{Hold, held_modes};
use flexarm_model::modal::Plane;
use flexarm_web::api::AppState;
use flexarm_web::identify::request::BAND_HZ;
use std::sync::Arc;
use std::time::Instant;

/// Runs the modal test of `body` to done; its id, its stored result and its job's last status.
async fn identified(s: &Arc<AppState>, body: &str) -> (i64, serde_json::Value, serde_json::Value) {
    let started = Instant::now();
    let (code, _, answer) = call(s, "POST", "/api/identify/modal-test", body).await;
    assert_eq!(code, StatusCode::ACCEPTED, "{answer}");
    let status = job_ended(s, json(&answer)["job"].as_u64().unwrap()).await;
    println!("{body}: {:.1} s", started.elapsed().as_secs_f64());
    assert_eq!(status["state"], "done", "{status}");
    let id = status["identification"].as_i64().unwrap();
    let (code, content_type, result) = call(s, "GET", &format!("/api/identifications/{id}/result"), "").await;
    assert_eq!(
        (code, content_type.as_str()),
        (StatusCode::OK, "application/json")
    );
    (id, json(&result), status)
}

/// Hammer blows at the forearm's tip of the braked bent arm of Tables
/// 5.4-5.5, pushing in the arm's plane (y) and out of it (z), as the
/// library's `hammer_blows_at_the_elbow_find_the_locked_modes` does
/// (crates/flexarm-study/tests/modal_test.rs): each test finds its plane's
/// locked modes in the band, every one, to that test's tolerances
/// (`assert_each_plane_found_on`: frequency within 0.1 %, damping within 3 %),
/// against the plant's held modes computed here by the library
/// (`held_modes`, the arm's linearisation). 120 s, the request's default:
/// three blows, the fewest that find the in-plane modes (measured).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_modal_test_runs_to_done_and_finds_the_plant_s_held_modes() {
    let dir = scratch("identify-modal-test");
    let s = state(&dir);
    let at_deg = [0.0, 45.0, 90.0];
    let theta: Vec<f64> = at_deg.iter().map(|d: &f64| d.to_radians()).collect();
    let arm = s.lab.plant(None).unwrap();
    let truth = held_modes(&*arm, &theta, &Hold::Locked).unwrap();
    let mut stored = Vec::new();
    for (direction, plane) in [("y", Plane::InPlane), ("z", Plane::OutOfPlane)] {
        let body =
            format!(r#"{{"at_deg": [0, 45, 90], "excitation": "hammer", "direction": "{direction}"}}"#);
        let (id, result, status) = identified(&s, &body).await;
        assert_eq!(
            (&status["kind"], &status["report"]),
            (&"identification".into(), &serde_json::Value::Null)
        );
        assert_eq!(
            (status["fraction"].as_f64(), status["runs_done"].as_u64()),
            (Some(1.0), Some(24_000))
        );
        assert_eq!(status["runs_total"], 24_000, "120 s at 200 Hz");
        let plant = result["plant_modes"].as_array().unwrap();
        let in_band: Vec<_> = truth
            .iter()
            .filter(|m| m.frequency_hz >= BAND_HZ[0] && m.frequency_hz <= BAND_HZ[1])
            .collect();
        assert_eq!(plant.len(), in_band.len(), "{result}");
        for (row, mode) in plant.iter().zip(&in_band) {
            assert_eq!(row["frequency_hz"].as_f64(), Some(mode.frequency_hz));
            assert_eq!(row["damping_ratio"].as_f64(), Some(mode.damping_ratio));
            assert_eq!(row["hold"], "brakes");
        }
        let found = result["found"].as_array().unwrap();
        let expected: Vec<usize> = (0..in_band.len())
            .filter(|&j| in_band[j].plane == plane)
            .collect();
        assert_eq!(found.len(), expected.len(), "{plane:?}: {result}");
        for (i, (f, &j)) in found.iter().zip(&expected).enumerate() {
            let mode = in_band[j];
            assert_eq!(f["plant_mode"].as_u64(), Some(j as u64), "{result}");
            assert_eq!(plant[j]["found"].as_u64(), Some(i as u64), "{result}");
            let (hz, zeta) = (
                f["frequency_hz"].as_f64().unwrap(),
                f["damping_ratio"].as_f64().unwrap(),
            );
            println!(
                "{plane:?} {:.4} Hz {:.5} → {hz:.4} Hz {zeta:.5}",
                mode.frequency_hz, mode.damping_ratio
            );
            assert!((hz / mode.frequency_hz - 1.0).abs() < 1e-3, "{mode:?} {f}");
            assert!((zeta / mode.damping_ratio - 1.0).abs() < 0.03, "{mode:?} {f}");
            assert_eq!(f["frequency_error"].as_f64(), Some(hz / mode.frequency_hz - 1.0));
        }
        stored.push((id, result));
    }

    let (code, _, list) = call(&s, "GET", "/api/identifications", "").await;
    assert_eq!(code, StatusCode::OK);
    let listed = json(&list);
    let ids: Vec<_> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_i64().unwrap())
        .collect();
    assert_eq!(ids, [stored[1].0, stored[0].0], "newest first");
    assert_eq!(
        (&listed[0]["kind"], &listed[0]["request"]["direction"]),
        (&"modal-test".into(), &"z".into())
    );
    assert_eq!(listed[0]["request"]["duration_s"], 120.0, "the default, stored");

    let (id, result) = &stored[0];
    let (code, content_type, html) = call(&s, "GET", &format!("/api/identifications/{id}"), "").await;
    assert_eq!(
        (code, content_type.as_str()),
        (StatusCode::OK, "text/html; charset=utf-8")
    );
    assert!(
        html.contains("<svg") && html.contains("Stabilisation diagram"),
        "{html}"
    );
    assert!(
        !html.contains("<script") && !html.contains("src=\"http"),
        "self-contained"
    );

    // The history reopened, as a restarted server would: the identification is there whole.
    drop(s);
    let reopened = state(&dir);
    let (code, _, again) = call(&reopened, "GET", &format!("/api/identifications/{id}/result"), "").await;
    assert_eq!((code, &json(&again)), (StatusCode::OK, result));
    let (code, _, page) = call(&reopened, "GET", &format!("/api/identifications/{id}"), "").await;
    assert_eq!((code, page), (StatusCode::OK, html));
    let (code, _, missing) = call(&reopened, "GET", "/api/identifications/999", "").await;
    assert_eq!(code, StatusCode::NOT_FOUND, "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A PD-held test lists the plant's PD-held modes and, beside them, the
/// brake-locked ones (the low gains' joints stick in friction: Fig 5.1),
/// and the shaker's modes found are the locked ones' (the library's
/// `a_low_gain_pd_hold_gives_the_locked_modes_as_in_fig_5_1`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pd_held_test_is_compared_with_both_holds() {
    let dir = scratch("identify-pd");
    let s = state(&dir);
    let (_, result, _) = identified(
        &s,
        r#"{"at_deg": [0, 45, 90], "hold": "pd", "excitation": "hammer", "direction": "z"}"#,
    )
    .await;
    let plant = result["plant_modes"].as_array().unwrap();
    let holds: Vec<_> = plant.iter().map(|p| p["hold"].as_str().unwrap()).collect();
    assert!(holds.contains(&"pd") && holds.contains(&"brakes"), "{result}");
    let found = result["found"].as_array().unwrap();
    assert!(!found.is_empty(), "{result}");
    for f in found {
        let nearest = &plant[f["plant_mode"].as_u64().unwrap() as usize];
        assert_eq!(nearest["hold"], "brakes", "{result}");
        assert!(f["frequency_error"].as_f64().unwrap().abs() < 1e-3, "{result}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every bad request is a 400 naming its field, and starts nothing.
#[tokio::test]
async fn bad_modal_tests_are_refused_naming_the_field() {
    let dir = scratch("identify-refused");
    let s = state(&dir);
    for (body, field) in [
        (r#"{"at_deg": [0, 0]}"#, "at_deg"),
        (r#"{"at_deg": [0, 500, 0]}"#, "at_deg"),
        (r#"{"at_deg": [0, "x", 0]}"#, "at_deg"),
        (r#"{"hold": "magnets"}"#, "hold"),
        (r#"{"excitation": "sine"}"#, "excitation"),
        (r#"{"duration_s": 1e9}"#, "duration_s"),
        (r#"{"duration_s": 600.5}"#, "duration_s"),
        (r#"{"duration_s": 10}"#, "duration_s"),
        (r#"{"duration_s": -80}"#, "duration_s"),
        (r#"{"seed": -1}"#, "seed"),
        (r#"{"seed": 1, "plant": "thesis"}"#, "plant"),
        (r#"{"direction": "x"}"#, "direction"),
        ("[1, 2]", "body"),
        ("not json", "body"),
    ] {
        let (code, _, answer) = call(&s, "POST", "/api/identify/modal-test", body).await;
        assert_eq!(code, StatusCode::BAD_REQUEST, "{body}: {answer}");
        assert_eq!(json(&answer)["field"], field, "{body}: {answer}");
    }
    let (code, _, list) = call(&s, "GET", "/api/identifications", "").await;
    assert_eq!((code, json(&list)), (StatusCode::OK, serde_json::json!([])));
    let (code, _, _) = call(&s, "GET", "/api/identifications/x", "").await;
    assert_eq!(code, StatusCode::BAD_REQUEST);
    std::fs::remove_dir_all(&dir).unwrap();
}
