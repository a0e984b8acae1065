//! The history's search and export (issue 15 §2-3): a listing keeps the
//! runs every given condition holds for, and a set of runs leaves as CSV,
//! JSON or an HTML report carrying the stored measures, a missing one
//! marked with its reason.

mod common;
use axum::http::StatusCode;
use common::{call, json, scratch, state};
use flexarm_web::store::{NewRun, RunFilter, RunStore};

/// What the filter test stored: id, controller, test, ending, faults, shaped.
type Stored = (i64, &'static str, &'static str, &'static str, usize, bool);

/// A stored run of `controller` on `test` that ended as `ending`, with
/// `faults` faults and `request`.
fn record(controller: &str, test: &str, ending: &str, faults: usize, request: serde_json::Value) -> NewRun {
    NewRun {
        controller: controller.into(),
        test: test.into(),
        ending: ending.into(),
        request,
        outcome: serde_json::json!({ "faults": vec![serde_json::json!({}); faults] }),
        measures: serde_json::json!([]),
        frames_csv: String::new(),
    }
}

#[test]
fn a_listing_keeps_the_runs_every_condition_holds_for() {
    let dir = scratch("filter");
    let mut store = RunStore::open(&dir).unwrap();
    let controllers = ["pd", "gs-lqr", "mrac"];
    let tests = ["tracking", "disturbance", "motion"];
    let endings = ["finished", "tripped"];
    let mut runs: Vec<Stored> = Vec::new();
    for i in 0..36 {
        let (c, t, e) = (controllers[i % 3], tests[(i / 3) % 3], endings[(i / 9) % 2]);
        let faults = i % 4 / 3;
        let shaper = (i % 5 == 0).then(|| serde_json::json!({"kind": "zvd", "modes": 2}));
        let request = serde_json::json!({ "controller": c, "shaper": shaper });
        let id = store.insert(&record(c, t, e, faults, request)).unwrap();
        runs.push((id, c, t, e, faults, shaper.is_some()));
    }
    type Kept<'a> = &'a dyn Fn(&Stored) -> bool;
    let cases: [(RunFilter, Kept); 5] = [
        (RunFilter::default(), &|_| true),
        (
            RunFilter {
                controller: Some("gs-lqr".into()),
                test: Some("motion".into()),
                ..RunFilter::default()
            },
            &|r| r.1 == "gs-lqr" && r.2 == "motion",
        ),
        (
            RunFilter {
                ending: Some("tripped".into()),
                faulted: Some(true),
                ..RunFilter::default()
            },
            &|r| r.3 == "tripped" && r.4 > 0,
        ),
        (
            RunFilter {
                faulted: Some(false),
                ..RunFilter::default()
            },
            &|r| r.4 == 0,
        ),
        (
            RunFilter {
                text: Some("ZVD".into()),
                ..RunFilter::default()
            },
            &|r| r.5,
        ),
    ];
    for (filter, keep) in cases {
        let listed: Vec<i64> = store.list(&filter, 100).unwrap().iter().map(|r| r.id).collect();
        let expected: Vec<i64> = runs.iter().rev().filter(|r| keep(r)).map(|r| r.0).collect();
        assert!(!expected.is_empty(), "{filter:?}");
        assert_eq!(listed, expected, "{filter:?}");
    }
    // Times: everything is stored after 1970 and before the far future.
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    let later = RunFilter {
        after_unix_s: Some(now + 3600.0),
        ..RunFilter::default()
    };
    assert!(store.list(&later, 100).unwrap().is_empty());
    let earlier = RunFilter {
        before_unix_s: Some(now + 3600.0),
        ..RunFilter::default()
    };
    assert_eq!(store.list(&earlier, 100).unwrap().len(), runs.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_set_of_runs_is_exported_with_its_measures_and_missing_ones_marked() {
    let dir = scratch("export");
    let s = state(&dir);
    let mut ids = Vec::new();
    for seed in [1, 2] {
        for payload in [0.0, 0.5] {
            let request = format!(
                r#"{{"controller": "gs-lqr", "duration_s": 1.5, "seed": {seed}, "payload_delta_kg": {payload}}}"#
            );
            let (status, body) = call(&s, "POST", "/api/runs", &request).await;
            assert_eq!(status, StatusCode::CREATED, "{body}");
            ids.push(json(&body));
        }
    }
    let id = |i: usize| ids[i]["id"].as_i64().unwrap();
    let (a, b) = (format!("{},{}", id(0), id(2)), format!("{},{}", id(1), id(3)));
    let (status, text) = call(&s, "GET", &format!("/api/export?a={a}&b={b}&format=csv"), "").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4);
    // Each row's measures are the stored run's, a missing one "n/a: reason".
    let mut marked = 0;
    for row in &rows {
        let run = ids
            .iter()
            .find(|r| r["id"].as_i64().unwrap().to_string() == row[1])
            .unwrap();
        assert_eq!(
            &row[0],
            if run["request"]["payload_delta_kg"] == 0.0 {
                "A"
            } else {
                "B"
            }
        );
        for m in run["measures"].as_array().unwrap() {
            let column = header.iter().position(|h| h == m["key"]).unwrap();
            match m["value"].as_f64() {
                Some(v) => assert_eq!(row[column].parse::<f64>().unwrap(), v),
                None => {
                    // "n/a: reason", once (a reason may say n/a itself).
                    let note = m["note"].as_str().unwrap();
                    assert!(
                        row[column].starts_with("n/a") && row[column].ends_with(note),
                        "{}",
                        &row[column]
                    );
                    assert_eq!(
                        row[column].matches("n/a").count(),
                        note.matches("n/a").count().max(1)
                    );
                    marked += 1;
                }
            }
        }
    }
    // 1.5 s is too short for the tip to settle: the settling times have no value.
    assert!(marked > 0, "{text}");
    // JSON: the runs whole and the comparison the API gives for the same sets.
    let (_, exported) = call(&s, "GET", &format!("/api/export?a={a}&b={b}&format=json"), "").await;
    let exported = json(&exported);
    let compared = format!(r#"{{"a": [{a}], "b": [{b}]}}"#);
    let (_, comparison) = call(&s, "POST", "/api/compare", &compared).await;
    assert_eq!(exported["comparison"], json(&comparison)["rows"]);
    assert_eq!(exported["A"][0]["measures"], ids[0]["measures"]);
    // HTML: self-contained, the p-values of that comparison in it.
    let (status, page) = call(&s, "GET", &format!("/api/export?a={a}&b={b}&format=html"), "").await;
    assert_eq!(status, StatusCode::OK);
    assert!(!page.contains("<script") && !page.contains("http"));
    assert!(page.contains("Welch") && page.contains("n/a: "));
    // Bad requests name the field.
    for (query, field) in [
        ("a=1,x&format=csv", "a"),
        (&format!("a={a}&format=xls") as &str, "format"),
        ("a=99999&format=csv", "a"),
        ("format=csv", "query"),
    ] {
        let (_, body) = call(&s, "GET", &format!("/api/export?{query}"), "").await;
        assert_eq!(json(&body)["field"], field, "{query}: {body}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
