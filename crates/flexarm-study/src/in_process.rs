//! The in-process simulated arm behind the runtime's hardware interface,
//! set up for a standard test of §11.3 or a motion, as `flexarm run` and
//! the operator page start it: the plant at rest at the reference's start
//! (RK4 at the simulator's default step, every plant term on), the tip
//! impulse of §11.3.2 for the disturbance test, the given boards.

use crate::experiments::{DEFAULT_IMPULSE_N_S, DISTURBANCE_TIME_S, StandardTest};
use flexarm_model::arm::ArmModel;
use flexarm_model::motion::Reference;
use flexarm_rt::hardware::HardwareError;
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::TipImpulse;
use std::sync::Arc;

/// `arm` following `reference` for `test` (`None`: a motion), exchanging
/// every `period_s` behind `boards`, with `accelerometers` if any.
pub fn simulated_hardware(
    arm: Arc<dyn ArmModel>,
    reference: &Reference,
    test: Option<StandardTest>,
    accelerometers: Option<AccelerometerConfig>,
    period_s: f64,
    boards: SimulatedBoards,
) -> Result<SimulatedHardware, HardwareError> {
    let initial = PlantState::at_rest(&*arm, reference.initial_angles_rad());
    let plant = Plant::new(arm, Integrator::default(), PlantOptions::default());
    let impulse = (test == Some(StandardTest::Disturbance)).then_some(TipImpulse {
        time_s: DISTURBANCE_TIME_S,
        impulse_n_s: DEFAULT_IMPULSE_N_S,
    });
    Ok(SimulatedHardware::new(plant, initial, accelerometers, period_s, boards)?.with_tip_impulse(impulse))
}
