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
use flexarm_model::dynamics::Damping;
use flexarm_model::flexible_robot::compile_flexible;
use flexarm_model::{ArmModel, DriveInputs, robots};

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

/// The embedded `thesis-high-order` robot (12 coordinates) through the arm
/// interface, as the simulated plant calls it: D, C q̇, ∂V/∂q, B τ, the
/// damping and the locked-joint Cholesky solve (issue 11 §5: ≤ 2 µs).
#[divan::bench]
fn thesis_high_order_through_the_interface(bencher: Bencher) {
    let spec = robots::embedded_flexible_spec("thesis-high-order").unwrap();
    let robot = compile_flexible(&spec).unwrap();
    let arm: &dyn ArmModel = &robot;
    let mut data = arm.new_data();
    let n = arm.dims().coordinates;
    let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.01 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.03 * i as f64).collect();
    let drive = DriveInputs {
        torque_n_m: &[20.0, 50.0, 10.0],
        friction_n_m: &[9.35, 0.0, 0.0],
        locked: &[false, true, false],
        damping: Damping {
            viscous: true,
            structural: true,
        },
        external: &[],
    };
    let (mut qdd, mut lock) = (vec![0.0; n], vec![0.0; 3]);
    bencher.bench_local(|| {
        arm.accelerations(
            &mut data,
            black_box(&q),
            black_box(&qd),
            &drive,
            &mut qdd,
            &mut lock,
        )
        .unwrap();
        qdd[n - 1]
    });
}
