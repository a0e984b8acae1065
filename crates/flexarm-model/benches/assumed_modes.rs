//! Forward dynamics of the assumed-modes arm on the thesis-sized layout.
//! Goals: 12 coordinates (1 bending mode per plane and torsion per link,
//! flexible drives) ≤ 2 µs median; about 22 coordinates (4 bending modes per
//! plane and torsion per link) ≤ 10 µs.
//!
//! `cargo bench -p flexarm-model --bench assumed_modes`

use divan::{Bencher, black_box};
use flexarm_model::assumed_modes::{
    AssumedModesData, compile, forward_dynamics, thesis_layout, thesis_sized_layout,
};

fn main() {
    divan::main();
}

/// (bending modes per plane, flexible drives): 12, 21 and 24 coordinates.
const CASES: [(usize, bool); 3] = [(1, true), (4, false), (4, true)];

#[divan::bench(args = CASES)]
fn forward_dynamics_thesis_layout(bencher: Bencher, (modes, drives): (usize, bool)) {
    let model = compile(&thesis_layout(&thesis_sized_layout(modes, drives))).unwrap();
    let mut data = AssumedModesData::new(&model);
    let n = model.coordinate_count();
    let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.01 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.03 * i as f64).collect();
    let tau = vec![1.0; model.joint_count()];
    bencher.bench_local(|| {
        forward_dynamics(&model, &mut data, black_box(&q), black_box(&qd), black_box(&tau))
            .unwrap()
            .sum()
    });
}
