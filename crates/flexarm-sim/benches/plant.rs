//! Speed of the simulated arm (medians go in the issue notes).

use flexarm_model::robots;
use flexarm_sim::plant::{Integrator, JointMotion, Plant, PlantOptions, PlantState};

fn main() {
    divan::main();
}

fn moving_state(plant: &Plant) -> PlantState {
    let mut state = PlantState::at_rest(&plant.model, [0.3, 0.8, -0.6]);
    state.qd = [0.4, -0.3, 0.5, 0.01, -0.02, 0.03, 0.01];
    state.joints = [JointMotion::Sliding { direction: 1.0 }; 3];
    state
}

/// The simulated arm's right-hand side: the above plus amplifier saturation and
/// the stick-slip friction modes.
#[divan::bench(sample_count = 200, sample_size = 1000)]
fn plant_right_hand_side(bencher: divan::Bencher) {
    let plant = Plant::new(robots::thesis(), Integrator::default(), PlantOptions::default());
    let state = moving_state(&plant);
    bencher.bench(|| plant.accelerations(divan::black_box(&state), divan::black_box(&[0.5, 1.0, 0.3])));
}

/// One RK4 step of 0.1 ms, friction events included.
#[divan::bench(sample_count = 200, sample_size = 200)]
fn rk4_step(bencher: divan::Bencher) {
    let mut plant = Plant::new(robots::thesis(), Integrator::default(), PlantOptions::default());
    let start = moving_state(&plant);
    bencher.bench_local(|| {
        let mut state = start;
        plant
            .advance(&mut state, divan::black_box(&[0.5, 1.0, 0.3]), 1e-4)
            .unwrap();
        state
    });
}
