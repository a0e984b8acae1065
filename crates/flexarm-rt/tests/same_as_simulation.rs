//! The runtime's loop on the in-process simulated arm with ideal
//! converters and the simulated clock drives the arm exactly as the
//! simulator did before the runtime (issue 14 §1: "the same results as
//! today"): the run logs' digests below were made by that simulator (its own
//! sampled-data loop, `flexarm_sim::sim::run` up to 4e15886) and the
//! simulations through the loop reproduce them bit for bit; and a loop
//! streaming to rings drives the arm as a simulation does.

use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_control::shaping::command::Shaping;
use flexarm_model::motion::Reference;
use flexarm_model::robots;
use flexarm_rt::runtime::{Controllers, LoopChannels, LoopSettings, Pacing, run_loop};
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_rt::simulation::run;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::RunConfig;
use std::sync::Arc;

/// The loop streaming frames to rings (as `flexarm run` does) against a
/// simulation of the same run: the same volts and readings every period.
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
        fallback: ControllerChoice::fallback_pd(&designs, period_s).unwrap(),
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

/// [`flexarm_rt::simulation::run`] (the loop on the in-process arm, the
/// truth recorded) gives the former simulator's whole run log, rows and
/// full-rate signals, bit for bit (FNV-1a digests of their `Debug` text):
/// every controller, the disturbance test's impulse, a shaped Cartesian motion.
#[test]
fn a_simulation_through_the_loop_is_the_simulators_run_bit_for_bit() {
    use flexarm_control::shaping::{Shaper, ShaperKind, ShaperOptions, VibrationMode};
    use flexarm_model::inverse_kinematics::ElbowArm;
    use flexarm_model::motion::MotionPlan;
    use flexarm_sim::sim::TipImpulse;
    let model = robots::thesis();
    let designs = Designs::new(&model);
    let arm = Arc::clone(designs.arm());
    let standard = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    let text = include_str!("../../flexarm-model/motions/pick-and-place.toml");
    let plan = MotionPlan::from_toml_str("pick-and-place.toml", text, 3, Some(ElbowArm::of(&model))).unwrap();
    let motion = Reference::Motion(Arc::new(plan));
    let mode = VibrationMode {
        frequency_hz: 3.9,
        damping_ratio: 0.2,
    };
    let zvd = Shaping::Whole(Shaper::design(ShaperKind::Zvd, &mode, &ShaperOptions::default()).unwrap());
    let cases = [
        (
            ControllerChoice::Pd,
            standard.clone(),
            Shaping::None,
            None,
            1.5,
            0xc7e8ee17aff3b3b2,
        ),
        (
            ControllerChoice::GsLqr,
            standard.clone(),
            Shaping::None,
            None,
            1.5,
            0x3cb95ae6cba221c6,
        ),
        (
            ControllerChoice::Mrac,
            standard.clone(),
            Shaping::None,
            None,
            1.0,
            0xb08cfae9b5538d55,
        ),
        (
            ControllerChoice::InvGs,
            standard.clone(),
            Shaping::None,
            None,
            1.0,
            0x7b09419d232b5091,
        ),
        (
            ControllerChoice::Lqr,
            standard.clone(),
            zvd.clone(),
            Some([0.0, 0.5]),
            1.5,
            0x3539025322c84921,
        ),
        (ControllerChoice::Pd, motion, zvd, None, 3.0, 0x0dd5bd8f849f88a9),
    ];
    for (choice, reference, shaping, impulse, duration_s, digest) in cases {
        let plant = || {
            Plant::new(
                Arc::clone(&arm),
                Integrator::Rk4 { step_s: 1e-4 },
                PlantOptions::default(),
            )
        };
        let config = RunConfig {
            duration_s,
            log_period_s: 2e-3,
            initial_state: PlantState::at_rest(&*arm, reference.initial_angles_rad()),
            trajectory: reference.clone(),
            shaping: shaping.clone(),
            impulse: impulse.map(|impulse_n_s| TipImpulse {
                time_s: 0.8,
                impulse_n_s,
            }),
            accelerometers: choice.uses_accelerometers().then(AccelerometerConfig::default),
        };
        let log = run(
            plant(),
            choice.build(&designs).unwrap().as_mut(),
            &config,
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(fnv(&format!("{log:?}")), digest, "{choice:?}");
    }
}

fn fnv(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
