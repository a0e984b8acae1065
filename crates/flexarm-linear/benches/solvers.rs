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
use flexarm_linear::lyapunov::lyap;
use flexarm_linear::riccati::{care, dare};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn main() {
    divan::main();
}

const INPUTS: usize = 3;
const DT: f64 = 1e-3;

/// Same construction as the crate's test systems (`lyapunov::test_systems::flexible_arm`).
fn flexible_arm(n_states: usize, seed: u64) -> (Mat, Mat) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut modal = Mat::zeros(n_states, n_states);
    for mode in 0..n_states / 2 {
        let f_hz: f64 = (rng.random_range(0.0..1.0) * 50f64.ln()).exp();
        let zeta: f64 = rng.random_range(0.005..0.02);
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let i = 2 * mode;
        modal[(i, i)] = -zeta * w;
        modal[(i, i + 1)] = wd;
        modal[(i + 1, i)] = -wd;
        modal[(i + 1, i + 1)] = -zeta * w;
    }
    let t = Mat::identity(n_states, n_states)
        + Mat::from_fn(n_states, n_states, |_, _| 0.3 * rng.random_range(-1.0..1.0));
    let a = &t * modal * t.clone().try_inverse().unwrap();
    let b = Mat::from_fn(n_states, INPUTS, |_, _| rng.random_range(-1.0..1.0));
    (a, b)
}

/// Zero-order hold via exp([[A, B], [0, 0]] T).
fn zoh(a: &Mat, b: &Mat) -> (Mat, Mat) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = Mat::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * DT));
    big.view_mut((0, n), (n, m)).copy_from(&(b * DT));
    let e = big.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

struct Problem {
    a: Mat,
    b: Mat,
    q: Mat,
    r: Mat,
}

fn continuous(n: usize) -> Problem {
    let (a, b) = flexible_arm(n, 1000 + n as u64);
    Problem {
        a,
        b,
        q: Mat::identity(n, n),
        r: Mat::identity(INPUTS, INPUTS),
    }
}

fn discrete(n: usize) -> Problem {
    let p = continuous(n);
    let (a, b) = zoh(&p.a, &p.b);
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
