//! Fault injection on the in-process arm (issue 14 §4): each fault is
//! detected, the loop reaches the safe outcome, and nothing panics.

mod common;

use common::{Watched, rig, run, simulated};
use flexarm_control::controllers::ControllerChoice;
use flexarm_rt::faults::FaultCause;
use flexarm_rt::io::Converter;
use flexarm_rt::runtime::{Ending, OperatorCommand, ScriptedCommand};
use flexarm_rt::safety::SafetyState;
use flexarm_rt::sim_hardware::{ScheduledFault, SensorFaultInjection, SimulatedBoards};

const FAULT_AT_S: f64 = 1.2;

fn boards(fault: SensorFaultInjection, twelve_bit: bool) -> SimulatedBoards {
    SimulatedBoards {
        accelerometer_adc: if twelve_bit {
            Converter::twelve_bit(5.0 * 9.81)
        } else {
            Converter::Ideal
        },
        dac: if twelve_bit {
            Converter::twelve_bit(10.0)
        } else {
            Converter::Ideal
        },
        faults: vec![ScheduledFault {
            at_time_s: FAULT_AT_S,
            fault,
        }],
        ..SimulatedBoards::default()
    }
}

/// Every accelerometer fault under GS-LQR (which reads them) switches to
/// the fallback PD within the monitor's window (40 samples at 4 kHz,
/// 10 ms) plus one period, and the run goes on to its end on the encoders;
/// the faults are typed and timed.
#[test]
fn accelerometer_faults_fall_back_to_pd_and_the_run_goes_on() {
    for (fault, twelve_bit, window_s) in [
        (
            SensorFaultInjection::AccelerometerDead { channel: 1 },
            true,
            0.010,
        ),
        (
            SensorFaultInjection::AccelerometerDead { channel: 1 },
            false,
            0.010,
        ),
        (
            SensorFaultInjection::AccelerometerStuck { channel: 2 },
            false,
            0.010,
        ),
        (
            SensorFaultInjection::AccelerometerSaturated { channel: 0 },
            true,
            0.001,
        ),
        (SensorFaultInjection::AccelerometerNan { channel: 3 }, false, 0.0),
        (
            SensorFaultInjection::AccelerometerNoisy {
                channel: 0,
                std_m_s2: 5.0,
            },
            false,
            0.040,
        ),
    ] {
        let mut r = rig(ControllerChoice::GsLqr, boards(fault, twelve_bit), None);
        let period_s = r.hardware.info_period_s();
        let (outcome, frames) = run(
            &mut r.hardware,
            &mut r.controllers,
            &r.reference,
            &simulated(2.0),
            4096,
        );
        assert_eq!(
            outcome.ending,
            Ending::Finished,
            "{fault:?}: {:?}",
            outcome.faults
        );
        let first = outcome
            .faults
            .first()
            .unwrap_or_else(|| panic!("{fault:?} not detected"));
        assert!(first.cause.encoders_still_good(), "{fault:?}: {:?}", first.cause);
        let latency_s = first.time_s - FAULT_AT_S;
        assert!(
            (-1e-9..=window_s + 2.0 * period_s).contains(&latency_s),
            "{fault:?} detected {latency_s} s after it began"
        );
        let from = outcome.fallback_from_cycle.expect("fell back") as usize;
        assert_eq!(from as u64, first.cycle);
        assert!(frames[..from].iter().all(|f| !f.fallback) && frames[from..].iter().all(|f| f.fallback));
    }
}

/// A broken encoder leaves nothing to control with: the arm is stopped in
/// the cycle the fault is seen (zero volts, brakes engaged), latched.
#[test]
fn encoder_faults_stop_the_arm_at_once() {
    for fault in [
        SensorFaultInjection::EncoderJump {
            joint: 1,
            counts: 5000.0,
        },
        SensorFaultInjection::EncoderCable { joint: 2 },
    ] {
        let mut r = rig(ControllerChoice::Pd, boards(fault, false), None);
        let (outcome, frames) = run(
            &mut r.hardware,
            &mut r.controllers,
            &r.reference,
            &simulated(2.0),
            16_384,
        );
        assert_eq!(outcome.ending, Ending::Tripped, "{fault:?}");
        assert_eq!(outcome.final_state, SafetyState::EStopped);
        let fault_seen = &outcome.faults[0];
        assert!(
            matches!(
                fault_seen.cause,
                FaultCause::EncoderJump { joint: 1, .. } | FaultCause::EncoderCable { joint: 2 }
            ),
            "{fault_seen:?}"
        );
        assert!((fault_seen.time_s - FAULT_AT_S).abs() < 1e-9, "{fault_seen:?}");
        let last = frames.last().unwrap();
        assert_eq!(
            last.cycle, fault_seen.cycle,
            "the loop stops in the fault's cycle"
        );
        assert!(last.volts_v.iter().all(|v| *v == 0.0));
        assert_eq!(r.hardware.state(), flexarm_rt::hardware::LifecycleState::Inactive);
    }
}

/// The heartbeat stops reaching the plant at 0.5 s: its watchdog disables
/// the arm after 10 ms (App. C.2's 100 Hz), the loop sees the flag on the
/// next read and stops: within two heartbeat periods (20 ms).
#[test]
fn a_lost_heartbeat_trips_the_plant_watchdog_and_the_loop_stops() {
    let r = rig(ControllerChoice::Pd, SimulatedBoards::default(), None);
    let (mut controllers, reference) = (r.controllers, r.reference);
    let mut watched = Watched::new(r.hardware);
    watched.freeze_heartbeat_from_s = Some(0.5);
    let (outcome, _) = run(
        &mut watched,
        &mut controllers,
        &reference,
        &simulated(2.0),
        16_384,
    );
    assert_eq!(outcome.ending, Ending::Tripped);
    let fault = outcome.faults[0];
    assert_eq!(fault.cause, FaultCause::PlantWatchdog);
    assert!(fault.time_s - 0.5 <= 0.020 + 1e-9, "{fault:?}");
    assert!(watched.inner.watchdog_tripped());
}

/// The plant vanishes mid-run: the loop stops with the plant lost, naming
/// the backend's error, without a panic.
#[test]
fn a_vanished_plant_stops_the_run_with_the_cause() {
    let r = rig(ControllerChoice::Pd, SimulatedBoards::default(), None);
    let (mut controllers, reference) = (r.controllers, r.reference);
    let mut watched = Watched::new(r.hardware);
    watched.vanish_after_writes = Some(1000);
    let (outcome, frames) = run(
        &mut watched,
        &mut controllers,
        &reference,
        &simulated(2.0),
        16_384,
    );
    assert_eq!(outcome.ending, Ending::Tripped);
    assert_eq!(outcome.faults[0].cause, FaultCause::PlantLost);
    assert!(
        outcome
            .hardware_error
            .as_deref()
            .unwrap()
            .contains("pulled the plug")
    );
    assert_eq!(frames.len(), 1000);
}

/// The operator's E-stop at 0.7 s stops the arm in that cycle; a stop at
/// 0.7 s ends the run normally, stopped.
#[test]
fn the_operator_stops_the_arm() {
    for (command, ending, state) in [
        (OperatorCommand::EStop, Ending::Tripped, SafetyState::EStopped),
        (OperatorCommand::Stop, Ending::Stopped, SafetyState::Stopped),
    ] {
        let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), None);
        let mut settings = simulated(2.0);
        settings.script = vec![ScriptedCommand { at_s: 0.7, command }];
        let (outcome, frames) = run(
            &mut r.hardware,
            &mut r.controllers,
            &r.reference,
            &settings,
            16_384,
        );
        assert_eq!((outcome.ending, outcome.final_state), (ending, state));
        assert!((frames.last().unwrap().time_s - 0.7).abs() < 1e-9);
    }
}

/// Tip vibration after 1.2 s (rms and peak of the true end point, m) of
/// GS-LQR on the standard manoeuvre, with `fault` injected then (or none),
/// with or without the fallback.
fn vibration_after(fault: Option<SensorFaultInjection>, fallback: bool) -> (f64, f64) {
    let b = SimulatedBoards {
        faults: fault
            .map(|fault| ScheduledFault {
                at_time_s: FAULT_AT_S,
                fault,
            })
            .into_iter()
            .collect(),
        ..SimulatedBoards::default()
    };
    let r = rig(ControllerChoice::GsLqr, b, None);
    let (mut controllers, reference) = (r.controllers, r.reference);
    let mut watched = Watched::new(r.hardware);
    let mut settings = simulated(6.0);
    settings.fallback_on_sensor_fault = fallback;
    let (outcome, _) = run(&mut watched, &mut controllers, &reference, &settings, 16_384);
    assert_eq!(outcome.ending, Ending::Finished);
    let after: Vec<f64> = watched.vibration_m[(FAULT_AT_S * 1000.0) as usize..]
        .iter()
        .map(|v| v[0] * v[0] + v[1] * v[1])
        .collect();
    let rms = (after.iter().sum::<f64>() / after.len() as f64).sqrt();
    (rms, after.iter().cloned().fold(0.0, f64::max).sqrt())
}

/// §12.2.4's hazard, a3z (the forearm's out-of-plane accelerometer) dead
/// at 1.2 s under GS-LQR. The simulated arm does not go unstable: the dead
/// channel's constant zero volts is a step the 1-40 Hz band-pass removes
/// within a few of its 0.16 s time constants, and GS-LQR then runs on the
/// other three channels; so without the fallback the vibration after the
/// fault stays near the fault-free run's, while the fallback PD (which
/// damps the links only through the joints, §7.3) leaves more.
#[test]
fn a_dead_accelerometer_with_and_without_the_fallback() {
    let dead = Some(SensorFaultInjection::AccelerometerDead { channel: 3 });
    let (healthy, _) = vibration_after(None, true);
    let (without, _) = vibration_after(dead, false);
    let (with, _) = vibration_after(dead, true);
    eprintln!(
        "tip vibration rms after 1.2 s: fault-free {:.3} mm, a3z dead without fallback {:.3} mm, with fallback {:.3} mm",
        healthy * 1e3,
        without * 1e3,
        with * 1e3
    );
    assert!(
        (without - healthy).abs() < 0.25 * healthy,
        "{without} against {healthy}"
    );
    assert!(with > without);
}

/// A blow at the tip far beyond the disturbance test's (30 N·s against
/// 0.5): the band-passed tip accelerometers read beyond Table 3.5's 11.5 g
/// and the arm is stopped (not mistaken for a noisy sensor: the blow is one
/// spike in the noise estimate); the test's own impulse leaves it running.
#[test]
fn a_tip_acceleration_beyond_the_arms_limit_stops_it() {
    for (impulse_n_s, stopped) in [(30.0, true), (0.5, false)] {
        let r = rig(ControllerChoice::GsLqr, SimulatedBoards::default(), None);
        let (mut controllers, reference) = (r.controllers, r.reference);
        let mut hardware = r.hardware.with_tip_impulse(Some(flexarm_sim::sim::TipImpulse {
            time_s: 1.5,
            impulse_n_s: [0.0, impulse_n_s],
        }));
        let (outcome, _) = run(&mut hardware, &mut controllers, &reference, &simulated(2.0), 4096);
        match stopped {
            true => {
                assert_eq!(outcome.ending, Ending::Tripped);
                let fault = outcome.faults[0];
                assert!(
                    matches!(fault.cause, FaultCause::TipAcceleration { acceleration_m_s2, .. } if acceleration_m_s2.abs() > 11.5 * 9.80665),
                    "{fault:?}"
                );
                // Within the band-pass's rise to the blow (a few periods of its 40 Hz corner).
                assert!((1.5..1.55).contains(&fault.time_s), "{fault:?}");
            }
            false => assert_eq!(outcome.ending, Ending::Finished, "{:?}", outcome.faults),
        }
    }
}
