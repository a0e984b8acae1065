//! Riccati and Lyapunov solver timings on random flexible-arm-like systems.
//!
//! The systems are block-diagonal lightly damped modes (ζ = 0.5–2 %, 1–50 Hz) in
//! normalised modal coordinates, put through a random similarity transform, with 3 inputs;
//! the discrete ones are their zero-order-hold discretisation at 1 kHz. Goals for 14
//! states: continuous LQR ≤ 0.3 ms, discrete LQR ≤ 0.6 ms.
//!
//! `cargo bench -p flexarm-linear --bench solvers`

use divan::{Bencher, black_box};
use flexarm_linear::Mat;
use flexarm_linear::design::{dlqr, lqr};
use flexarm_linear::discretize::c2d;
use flexarm_linear::lyapunov::lyap;
use flexarm_linear::riccati::{care, dare};
use flexarm_linear::sample_systems::flexible_arm;

fn main() {
    divan::main();
}

const INPUTS: usize = 3;
const DT: f64 = 1e-3;

struct Problem {
    a: Mat,
    b: Mat,
    q: Mat,
    r: Mat,
}

fn continuous(n: usize) -> Problem {
    let (a, b) = flexible_arm(n, INPUTS, 1000 + n as u64);
    Problem {
        a,
        b,
        q: Mat::identity(n, n),
        r: Mat::identity(INPUTS, INPUTS),
    }
}

fn discrete(n: usize) -> Problem {
    let p = continuous(n);
    let (a, b) = c2d(&p.a, &p.b, DT).unwrap();
    Problem { a, b, ..p }
}

#[divan::bench(args = [14, 28])]
fn care_flexible(bencher: Bencher, n: usize) {
    let p = continuous(n);
    bencher.bench_local(|| {
        care(
            black_box(&p.a),
            black_box(&p.b),
            black_box(&p.q),
            black_box(&p.r),
            None,
        )
        .unwrap()
    });
}

#[divan::bench(args = [14, 28])]
fn dare_flexible(bencher: Bencher, n: usize) {
    let p = discrete(n);
    bencher.bench_local(|| {
        dare(
            black_box(&p.a),
            black_box(&p.b),
            black_box(&p.q),
            black_box(&p.r),
            None,
        )
        .unwrap()
    });
}

#[divan::bench(args = [14, 28])]
fn lqr_flexible(bencher: Bencher, n: usize) {
    let p = continuous(n);
    bencher.bench_local(|| {
        lqr(
            black_box(&p.a),
            black_box(&p.b),
            black_box(&p.q),
            black_box(&p.r),
            None,
        )
        .unwrap()
    });
}

#[divan::bench(args = [14, 28])]
fn dlqr_flexible(bencher: Bencher, n: usize) {
    let p = discrete(n);
    bencher.bench_local(|| {
        dlqr(
            black_box(&p.a),
            black_box(&p.b),
            black_box(&p.q),
            black_box(&p.r),
            None,
        )
        .unwrap()
    });
}

#[divan::bench(args = [14])]
fn lyap_flexible(bencher: Bencher, n: usize) {
    let p = continuous(n);
    let q = &p.b * p.b.transpose();
    bencher.bench_local(|| lyap(black_box(&p.a), black_box(&q)).unwrap());
}
