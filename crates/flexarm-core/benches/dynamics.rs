//! Speed of the model and the simulator (medians go in the issue notes).

use flexarm_core::dynamics::{self, Damping};
use flexarm_core::experiments::{self, ControllerChoice, Experiment, StandardTest};
use flexarm_core::plant::{Integrator, JointMotion, Plant, PlantOptions, PlantState};
use flexarm_core::robots;

fn main() {
    divan::main();
}

fn moving_state(plant: &Plant) -> PlantState {
    let mut state = PlantState::at_rest(&plant.model, [0.3, 0.8, -0.6]);
    state.qd = [0.4, -0.3, 0.5, 0.01, -0.02, 0.03, 0.01];
    state.joints = [JointMotion::Sliding { direction: 1.0 }; 3];
    state
}

/// q̈ from q, q̇ and the joint torques (eq 6.25 with joint and structural
/// damping): kinematics, D, C q̇, ∂V/∂q, the 7×7 solve.
#[divan::bench(sample_count = 200, sample_size = 1000)]
fn forward_dynamics(bencher: divan::Bencher) {
    let model = robots::thesis();
    let q = [0.3, 0.8, -0.6, 0.01, -0.005, 0.012, 0.003];
    let qd = [0.4, -0.3, 0.5, 0.01, -0.02, 0.03, 0.01];
    let damping = Damping {
        viscous: true,
        structural: true,
    };
    bencher.bench(|| {
        dynamics::forward_dynamics(&model, divan::black_box(&q), &qd, &[20.0, 50.0, 10.0], damping)
    });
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

/// The 10 s standard manoeuvre under PD at 5 kHz, RK4 at 0.1 ms, 1 kHz log.
#[divan::bench(sample_count = 20)]
fn standard_manoeuvre_under_pd() {
    let model = robots::thesis();
    let experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
    divan::black_box(experiments::run(&model, &experiment, &mut |_| {}).unwrap());
}

/// The whole gain schedule of §8.7: discrete LQR (1 kHz, eqs 8.8-8.9) at
/// 21 × 32 configurations over the joint limits, on all cores.
#[divan::bench(sample_count = 5)]
fn gain_schedule_thesis_grid() {
    let model = robots::thesis();
    let design = flexarm_core::gain_schedule::ScheduleDesign::thesis(&model);
    divan::black_box(flexarm_core::gain_schedule::GainSchedule::build(&model, &design).unwrap());
}
