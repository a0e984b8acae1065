//! Speed of the simulated arm (medians go in the issue notes).

use flexarm_model::robots;
use flexarm_sim::plant::{Integrator, JointMotion, Plant, PlantOptions, PlantState};
use std::sync::Arc;

fn main() {
    divan::main();
}

fn moving_state(plant: &Plant) -> PlantState {
    let mut state = PlantState::at_rest(plant.arm(), &[0.3, 0.8, -0.6]);
    state.qd = vec![0.4, -0.3, 0.5, 0.01, -0.02, 0.03, 0.01];
    state.joints = vec![JointMotion::Sliding { direction: 1.0 }; 3];
    state
}

/// The simulated arm's right-hand side: the above plus amplifier saturation and
/// the stick-slip friction modes.
#[divan::bench(sample_count = 200, sample_size = 1000)]
fn plant_right_hand_side(bencher: divan::Bencher) {
    let mut plant = Plant::new(
        Arc::new(robots::thesis()),
        Integrator::default(),
        PlantOptions::default(),
    );
    let state = moving_state(&plant);
    let mut qdd = [0.0; 7];
    bencher.bench_local(|| {
        plant.accelerations(
            divan::black_box(&state),
            divan::black_box(&[0.5, 1.0, 0.3]),
            &mut qdd,
        );
        qdd
    });
}

/// One RK4 step of 0.1 ms, friction events included.
#[divan::bench(sample_count = 200, sample_size = 200)]
fn rk4_step(bencher: divan::Bencher) {
    let mut plant = Plant::new(
        Arc::new(robots::thesis()),
        Integrator::default(),
        PlantOptions::default(),
    );
    let start = moving_state(&plant);
    bencher
        .with_inputs(|| start.clone())
        .bench_local_values(|mut state| {
            plant
                .advance(&mut state, divan::black_box(&[0.5, 1.0, 0.3]), 1e-4)
                .unwrap();
            state
        });
}
