//! The reports end to end through the router (issue 15 §3): a comparison
//! started from the page runs to done as a job, its stored tables equal
//! what the library writes for the same plan and its report carries its
//! figures; the modal map's frequencies are the model's at each point; bad
//! requests are refused naming the field; a report outlives the server.

mod common;

use axum::http::StatusCode;
use common::{call_typed as call, job_ended, json, scratch, state};
use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_model::linearize::{LinearizeOptions, OperatingPoint, linearize};
use flexarm_model::modal::{Plane, modes};
use flexarm_report::compare::{TABLES, table_csv};
use flexarm_study::comparison::{self, ComparisonPlan};
use flexarm_study::measures::measure_rows;

/// A short comparison: one repeat, one payload, the two PDs (the cheapest
/// controllers), the tests' own durations so that every measure is taken.
const REQUEST: &str = r#"{"repeats": 1, "controllers": ["pd", "pd-high"], "payloads_kg": [0]}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_comparison_runs_to_done_and_its_report_is_stored_whole() {
    let dir = scratch("reports-compare");
    let s = state(&dir);
    let (status, _, body) = call(&s, "POST", "/api/reports/compare", REQUEST).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let job = json(&body)["job"].as_u64().unwrap();
    let status = job_ended(&s, job).await;
    assert_eq!(status["state"], "done", "{status}");
    assert_eq!(status["error"], serde_json::Value::Null);
    // 2 controllers × 1 payload × 2 tests × 1 repeat.
    assert_eq!(
        (status["runs_done"].as_u64(), status["runs_total"].as_u64()),
        (Some(4), Some(4))
    );
    assert_eq!(status["fraction"], 1.0);
    let report = status["report"].as_i64().unwrap();

    let (code, _, list) = call(&s, "GET", "/api/reports", "").await;
    assert_eq!(code, StatusCode::OK);
    let listed = &json(&list)[0];
    assert_eq!(
        (listed["id"].as_i64(), &listed["kind"]),
        (Some(report), &"comparison".into())
    );
    assert_eq!(
        listed["request"]["controllers"],
        serde_json::json!(["pd", "pd-high"])
    );
    assert_eq!(listed["request"]["repeats"], 1);

    // The same plan run here through the library: the stored tables are its CSV.
    let plan = ComparisonPlan {
        controllers: vec![ControllerChoice::Pd, ControllerChoice::PdHigh],
        payload_deltas_kg: vec![0.0],
        repeats: 1,
        ..ComparisonPlan::thesis()
    };
    let designs = Designs::new(&flexarm_model::robots::thesis());
    let direct = comparison::run(&designs, &plan, &|_, _| {}).unwrap();
    let mut tables = Vec::new();
    for (test, file) in TABLES {
        let (code, content_type, csv) = call(&s, "GET", &format!("/api/reports/{report}/{file}"), "").await;
        assert_eq!((code, content_type.as_str()), (StatusCode::OK, "text/csv"));
        assert_eq!(csv, table_csv(&direct, test).unwrap(), "{file}");
        // A header and a row per measure and controller.
        assert_eq!(csv.lines().count(), 1 + 2 * measure_rows(test).len(), "{file}");
        // Each row's one run has its value (a mean) or is counted as not
        // settled or too short: n + not_settled + too_short = runs = 1.
        let mut measured = 0;
        for row in csv.lines().skip(1) {
            let cells: Vec<&str> = row.split(',').collect();
            let count = |i: usize| cells[i].parse::<usize>().unwrap();
            assert_eq!(count(5) + count(7) + count(8), count(6), "{file}: {row}");
            assert_eq!(count(6), 1, "{file}: {row}");
            if count(5) == 1 {
                assert!(cells[3].parse::<f64>().is_ok_and(f64::is_finite), "{file}: {row}");
                measured += 1;
            }
        }
        assert!(measured > 0, "{file}: nothing measured");
        tables.push(csv);
    }

    let (code, content_type, html) = call(&s, "GET", &format!("/api/reports/{report}"), "").await;
    assert_eq!(
        (code, content_type.as_str()),
        (StatusCode::OK, "text/html; charset=utf-8")
    );
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("Table 11.2 analogue"));
    // The figures inline: three per case (joints, deflections, voltages), 2 × 2 cases.
    assert_eq!(html.matches("<svg").count(), 12);
    assert!(html.contains("Controller comparison on robot \"thesis\": 4 runs (1 repeats)"));
    // Self-contained: nothing it would fetch.
    for fetched in ["<script", "<link", "<img", "src="] {
        assert!(!html.contains(fetched), "{fetched}");
    }

    // The history outlives the server: reopened, the report is there, unchanged.
    drop(s);
    let reopened = state(&dir);
    let (code, _, again) = call(&reopened, "GET", &format!("/api/reports/{report}"), "").await;
    assert_eq!((code, again == html), (StatusCode::OK, true));
    let (code, _, table) = call(
        &reopened,
        "GET",
        &format!("/api/reports/{report}/table_11_3.csv"),
        "",
    )
    .await;
    assert_eq!((code, &table), (StatusCode::OK, &tables[1]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test]
async fn bad_requests_are_refused_naming_the_field() {
    let dir = scratch("reports-bad");
    let s = state(&dir);
    for (body, field) in [
        (r#"{"controllers": ["pd", "bang-bang"]}"#, "controllers"),
        (r#"{"repeats": 0}"#, "repeats"),
        (r#"{"repeats": 21}"#, "repeats"),
        (r#"{"payloads_kg": [6]}"#, "payloads_kg"),
        (r#"{"duration_s": -1}"#, "duration_s"),
        (r#"{"repeats": 1, "colour": "red"}"#, "body"),
        ("not json", "body"),
    ] {
        let (status, _, answer) = call(&s, "POST", "/api/reports/compare", body).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{body}: {answer}");
        assert_eq!(json(&answer)["field"], field, "{body}: {answer}");
        assert!(json(&answer)["error"].as_str().is_some_and(|e| !e.is_empty()));
    }
    for (query, field) in [
        ("shoulder=0:90&elbow=0:10:5", "shoulder"),
        ("shoulder=0:90:30&elbow=10:0:5", "elbow"),
        ("shoulder=0:90:30", "elbow"),
        ("shoulder=0:90:1&elbow=-90:90:1", "elbow"),
        ("shoulder=0:90:30&elbow=0:10:5&locked=yes", "locked"),
        // Beyond the thesis arm's elbow range (±90°).
        ("shoulder=0:90:30&elbow=0:120:60", "elbow"),
        ("shoulder=-60:0:30&elbow=0:10:5", "shoulder"),
        ("shoulder=0:90:30&elbow=0:10:5&colour=red", "query"),
    ] {
        for kind in ["svg", "csv"] {
            let (status, _, answer) = call(&s, "GET", &format!("/api/modal-map.{kind}?{query}"), "").await;
            assert_eq!(status, StatusCode::BAD_REQUEST, "{query}: {answer}");
            assert_eq!(json(&answer)["field"], field, "{query}: {answer}");
        }
    }
    for (uri, status) in [
        ("/api/reports/7", StatusCode::NOT_FOUND),
        ("/api/reports/7/table_11_2.csv", StatusCode::NOT_FOUND),
        ("/api/reports/1/tables.zip", StatusCode::NOT_FOUND),
        ("/api/reports/seven", StatusCode::BAD_REQUEST),
        ("/api/jobs/999999", StatusCode::NOT_FOUND),
        ("/api/jobs/-1", StatusCode::BAD_REQUEST),
    ] {
        let (code, _, answer) = call(&s, "GET", uri, "").await;
        assert_eq!(code, status, "{uri}: {answer}");
        assert!(json(&answer)["error"].is_string(), "{uri}: {answer}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every point of the map's CSV has the frequencies of the model's own
/// modal analysis there (the joint-locked modes at the static
/// equilibrium), to the CSV's six decimals; the SVG draws a curve per
/// shoulder angle.
#[tokio::test]
async fn the_modal_map_has_the_models_modes_at_each_point() {
    let dir = scratch("reports-map");
    let s = state(&dir);
    let query = "shoulder=0:90:45&elbow=-90:90:90&locked=true";
    let (status, content_type, csv) = call(&s, "GET", &format!("/api/modal-map.csv?{query}"), "").await;
    assert_eq!(
        (status, content_type.as_str()),
        (StatusCode::OK, "text/csv"),
        "{csv}"
    );
    let model = flexarm_model::robots::thesis();
    let options = LinearizeOptions {
        joints_locked: true,
        ..LinearizeOptions::default()
    };
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("shoulder_deg,elbow_deg,f_in1_hz,f_in2_hz,f_out1_hz"));
    assert_eq!(lines.len(), 1 + 3 * 3);
    for line in &lines[1..] {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let theta = [0.0, cells[0].to_radians(), cells[1].to_radians()];
        let lin = linearize(&model, OperatingPoint::StaticEquilibrium { theta }, options).unwrap();
        let all = modes(&lin).unwrap();
        let nth = |plane: Plane, n: usize| {
            all.iter()
                .filter(|m| m.plane == plane)
                .nth(n)
                .unwrap()
                .frequency_hz
        };
        let expected = [
            nth(Plane::InPlane, 0),
            nth(Plane::InPlane, 1),
            nth(Plane::OutOfPlane, 0),
        ];
        for (k, f) in expected.iter().enumerate() {
            assert!((cells[2 + k] - f).abs() <= 5e-7, "{line}: {f}");
        }
        assert!(cells[2] > 0.0, "{line}: a flexible mode has a frequency");
    }
    let (status, content_type, svg) = call(&s, "GET", &format!("/api/modal-map.svg?{query}"), "").await;
    assert_eq!((status, content_type.as_str()), (StatusCode::OK, "image/svg+xml"));
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for label in [
        "Dominant joint-locked modes",
        "first in-plane (vertical)",
        "θ2 = 45°",
        "elbow angle θ3 (deg)",
    ] {
        assert!(svg.contains(label), "{label}");
    }
    let (status, _, page_script) = call(&s, "GET", "/static/reports.js", "").await;
    assert_eq!(status, StatusCode::OK);
    assert!(page_script.contains("/api/modal-map.svg") && page_script.contains("followJob("));
    // The job it follows is polled by the page's shared script.
    let (status, _, shared) = call(&s, "GET", "/static/api.js", "").await;
    assert_eq!(status, StatusCode::OK);
    assert!(shared.contains("/api/jobs/"));
    let (_, _, page) = call(&s, "GET", "/", "").await;
    assert!(page.contains("<section id=\"reports\"><script src=\"/static/reports.js\"></script></section>"));
    std::fs::remove_dir_all(&dir).unwrap();
}
