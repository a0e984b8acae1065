//! Our solvers on exactly the matrices SciPy is timed on (`tests/fixtures`, made by
//! `make_fixtures.py`), for `benches/compare_scipy.py`; `solvers.rs` draws its own systems.
//!
//! `cargo bench -p flexarm-linear --bench fixtures`

use divan::{Bencher, black_box};
use flexarm_linear::Mat;
use flexarm_linear::design::{dlqr, lqr};
use flexarm_linear::discretize;
use flexarm_linear::lyapunov::lyap;
use flexarm_linear::riccati::{care, dare};
use serde_json::Value;

fn main() {
    divan::main();
}

/// The plain flexible-arm case of each fixture file (14 or 28 states).
fn case(states: usize) -> Value {
    let text = match states {
        14 => include_str!("../tests/fixtures/arm14.json"),
        _ => include_str!("../tests/fixtures/arm28.json"),
    };
    let file: Value = serde_json::from_str(text).expect("fixture JSON");
    let name = format!("arm{states}");
    file["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .find(|c| c["name"] == name.as_str())
        .expect("case")
        .clone()
}

fn mat(v: &Value) -> Mat {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).expect("matrix as nested lists");
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

struct Problem {
    a: Mat,
    b: Mat,
    q: Mat,
    r: Mat,
    ad: Mat,
    bd: Mat,
    lyap_q: Mat,
    a_dt: Mat,
}

fn problem(states: usize) -> Problem {
    let c = case(states);
    Problem {
        a: mat(&c["a"]),
        b: mat(&c["b"]),
        q: mat(&c["q"]),
        r: mat(&c["r"]),
        ad: mat(&c["ad"]),
        bd: mat(&c["bd"]),
        lyap_q: mat(&c["lyap"]["q"]),
        a_dt: mat(&c["a"]) * c["dt"].as_f64().expect("dt"),
    }
}

#[divan::bench(args = [14, 28])]
fn care_flexible(bencher: Bencher, states: usize) {
    let p = problem(states);
    bencher.bench(|| care(black_box(&p.a), &p.b, &p.q, &p.r, None).unwrap());
}

#[divan::bench(args = [14, 28])]
fn dare_flexible(bencher: Bencher, states: usize) {
    let p = problem(states);
    bencher.bench(|| dare(black_box(&p.ad), &p.bd, &p.q, &p.r, None).unwrap());
}

#[divan::bench(args = [14, 28])]
fn lqr_flexible(bencher: Bencher, states: usize) {
    let p = problem(states);
    bencher.bench(|| lqr(black_box(&p.a), &p.b, &p.q, &p.r, None).unwrap());
}

#[divan::bench(args = [14, 28])]
fn dlqr_flexible(bencher: Bencher, states: usize) {
    let p = problem(states);
    bencher.bench(|| dlqr(black_box(&p.ad), &p.bd, &p.q, &p.r, None).unwrap());
}

#[divan::bench(args = [14, 28])]
fn lyap_flexible(bencher: Bencher, states: usize) {
    let p = problem(states);
    bencher.bench(|| lyap(black_box(&p.a), &p.lyap_q).unwrap());
}

#[divan::bench(args = [14, 28])]
fn expm(bencher: Bencher, states: usize) {
    let p = problem(states);
    bencher.bench(|| discretize::expm(black_box(&p.a_dt)));
}
