//! Speed of the reduced model (medians go in the issue notes).

use flexarm_model::dynamics::{self, Damping};
use flexarm_model::robots;
use flexarm_model::{ArmModel, DriveInputs};

fn main() {
    divan::main();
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

/// The same q̈ through the arm interface ([`ArmModel::accelerations`]: slices
/// in and out, dynamic dispatch, the friction and lock inputs the plant
/// passes): what the simulated plant pays per right-hand side.
#[divan::bench(sample_count = 200, sample_size = 1000)]
fn forward_dynamics_through_the_interface(bencher: divan::Bencher) {
    let model = robots::thesis();
    let arm: &dyn ArmModel = &model;
    let mut data = arm.new_data();
    let q = [0.3, 0.8, -0.6, 0.01, -0.005, 0.012, 0.003];
    let qd = [0.4, -0.3, 0.5, 0.01, -0.02, 0.03, 0.01];
    let drive = DriveInputs {
        torque_n_m: &[20.0, 50.0, 10.0],
        friction_n_m: &[0.0; 3],
        locked: &[false; 3],
        damping: Damping {
            viscous: true,
            structural: true,
        },
        external: &[],
    };
    let (mut qdd, mut lock) = ([0.0; 7], [0.0; 3]);
    bencher.bench_local(|| {
        arm.accelerations(&mut data, divan::black_box(&q), &qd, &drive, &mut qdd, &mut lock)
            .unwrap();
        qdd
    });
}
