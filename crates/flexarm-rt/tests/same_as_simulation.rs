//! The runtime's loop on the in-process simulated arm with ideal
//! converters and the simulated clock drives the arm exactly as the
//! simulator does: the same volts and accelerometer readings every period,
//! bit for bit (issue 14 §1: "the same results as today").

use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_control::shaping::command::Shaping;
use flexarm_model::motion::Reference;
use flexarm_model::robots;
use flexarm_rt::runtime::{Controllers, LoopChannels, LoopSettings, Pacing, run_loop};
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::{RunConfig, run};
use std::sync::Arc;

fn compare(choice: ControllerChoice, duration_s: f64) {
    let model = robots::thesis();
    let designs = Designs::new(&model);
    let arm = Arc::clone(designs.arm());
    let plant = || {
        Plant::new(
            Arc::clone(&arm),
            Integrator::Rk4 { step_s: 1e-4 },
            PlantOptions::default(),
        )
    };
    let reference = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    let initial = PlantState::at_rest(&*arm, reference.initial_angles_rad());
    let accelerometers = choice.uses_accelerometers().then(AccelerometerConfig::default);
    let mut simulated = choice.build(&designs).unwrap();
    let period_s = simulated.sample_period_s();
    let config = RunConfig {
        duration_s,
        log_period_s: period_s,
        initial_state: initial.clone(),
        trajectory: reference.clone(),
        shaping: Shaping::None,
        impulse: None,
        accelerometers,
    };
    let log = run(plant(), simulated.as_mut(), &config, &mut |_| {}).unwrap();

    let mut hardware = SimulatedHardware::new(
        plant(),
        initial,
        accelerometers,
        period_s,
        SimulatedBoards::default(),
    )
    .unwrap();
    let mut controllers = Controllers {
        main: choice.build(&designs).unwrap(),
        fallback: ControllerChoice::Pd.build(&designs).unwrap(),
    };
    let cycles = (duration_s / period_s).round() as usize;
    let (frames_in, mut frames) = rtrb::RingBuffer::new(cycles + 8);
    let (events_in, _events) = rtrb::RingBuffer::new(64);
    let (_operator, operator_out) = rtrb::RingBuffer::new(8);
    let mut channels = LoopChannels {
        frames: frames_in,
        events: events_in,
        operator: operator_out,
    };
    let settings = LoopSettings {
        pacing: Pacing::Simulated,
        duration_s,
        homing_speed_rad_s: None,
        ..LoopSettings::default()
    };
    let outcome = run_loop(
        &mut hardware,
        controllers.borrowed(),
        &reference,
        &Shaping::None,
        &settings,
        &mut channels,
    )
    .unwrap();
    assert!(outcome.faults.is_empty(), "{:?}", outcome.faults);
    assert_eq!(outcome.cycles as usize, cycles + 1);
    for k in 0..cycles {
        let frame = frames.pop().unwrap();
        let row = &log.rows[k];
        assert_eq!(frame.cycle as usize, k);
        assert_eq!(frame.time_s.to_bits(), row.time_s.to_bits(), "cycle {k}");
        for j in 0..3 {
            assert_eq!(
                frame.volts_v[j].to_bits(),
                row.voltages_v[j].to_bits(),
                "{choice:?} cycle {k} joint {j}"
            );
        }
        for (c, a) in row.tip_accelerations_m_s2.iter().enumerate() {
            assert_eq!(
                frame.accelerations_m_s2[c].to_bits(),
                a.to_bits(),
                "{choice:?} cycle {k} channel {c}"
            );
        }
    }
    // The arm ends where the simulation's does.
    let end = log.rows[cycles].joint_angles_rad.clone();
    let q = &hardware.arm().state().q;
    for j in 0..3 {
        assert_eq!(q[arm.drive_coordinate(j)].to_bits(), end[j].to_bits());
    }
}

#[test]
fn pd_runs_as_in_the_simulator() {
    compare(ControllerChoice::Pd, 2.0);
}

#[test]
fn gs_lqr_with_its_accelerometers_runs_as_in_the_simulator() {
    compare(ControllerChoice::GsLqr, 2.0);
}
