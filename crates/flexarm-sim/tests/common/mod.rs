//! What the closed-loop tests of the controllers of any arm share.

use flexarm_control::{Controller, JointReference};
use flexarm_model::arm::ArmModel;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::simulated_arm::{PeriodCut, SimulatedArm};
use std::sync::Arc;

/// The plant's state after `duration_s` under `controller` holding
/// `reference`, from rest at `start_rad` (friction off, one plant advance
/// per sample), driven sample by sample through the simulated arm's
/// read/write surface as a real-time loop drives an arm.
pub fn state_after_holding(
    arm: &Arc<dyn ArmModel>,
    controller: &mut dyn Controller,
    start_rad: &[f64],
    reference: &JointReference,
    duration_s: f64,
) -> PlantState {
    let period_s = controller.sample_period_s();
    let options = PlantOptions {
        joint_friction: false,
        ..PlantOptions::default()
    };
    let plant = Plant::new(arm.clone(), Integrator::default(), options);
    let cut = PeriodCut {
        sub_steps: 1,
        chunks: 1,
        chunk_s: period_s,
    };
    let initial = PlantState::at_rest(&**arm, start_rad);
    let mut simulated = SimulatedArm::new(plant, initial, None, cut, period_s).unwrap();
    let mut volts = vec![0.0; arm.dims().joints];
    controller.reset(simulated.read(), reference);
    for k in 0..(duration_s / period_s).round() as usize {
        simulated.set_time(k as f64 * period_s);
        controller.update(simulated.read(), reference, &mut volts);
        simulated.write(&volts);
        simulated.advance_period(&mut |_, _, _| {}).unwrap();
    }
    simulated.state().clone()
}
