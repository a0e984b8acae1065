//! Tele-operation (App. C.2: the operator drives a joint CW or CCW from the
//! panel): the motion pauses, a jog moves the joint's reference at the jog
//! speed and the arm follows; the motion resumes only once the joint is
//! back where it was, and then goes on from where it paused.

mod common;

use common::{rig, run, simulated};
use flexarm_control::controllers::ControllerChoice;
use flexarm_rt::runtime::{Ending, OperatorCommand, ScriptedCommand};
use flexarm_rt::safety::SafetyState;
use flexarm_rt::sim_hardware::SimulatedBoards;

#[test]
fn a_jogged_joint_moves_and_the_motion_resumes_only_when_it_is_back() {
    let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), None);
    let mut settings = simulated(3.0);
    let at = |at_s: f64, command: OperatorCommand| ScriptedCommand { at_s, command };
    let jog = |direction: i8| OperatorCommand::Jog { joint: 0, direction };
    settings.script = vec![
        at(1.5, OperatorCommand::Teleoperate),
        at(1.5, jog(1)),
        at(2.5, jog(0)),
        at(3.0, OperatorCommand::Resume),
        at(3.0, jog(-1)),
        at(4.0, jog(0)),
        at(4.5, OperatorCommand::Resume),
    ];
    let (outcome, frames) = run(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &settings,
        40_000,
    );
    assert_eq!(outcome.ending, Ending::Finished, "{:?}", outcome.faults);
    let at_time = |t: f64| frames.iter().find(|f| (f.time_s - t).abs() < 1e-7).unwrap();
    // 1 s at the jog speed (0.05 rad/s, 5000 periods of 0.2 ms): the base's
    // reference 0.05 rad on, less the step already in the frame at 1.5 s;
    // and the base follows it (it was still 27 mrad short of the manoeuvre's
    // end at 1.5 s, and lags a ramp under PD).
    let (paused, jogged) = (at_time(1.5), at_time(2.9));
    assert_eq!(jogged.state, SafetyState::Teleoperation);
    let moved = jogged.reference_rad[0] - paused.reference_rad[0];
    assert!((moved - 0.05 * (1.0 - 2e-4)).abs() < 1e-9, "{moved}");
    // Resume at 3.0 s refused (0.05 rad off); at 4.5 s, jogged back, accepted.
    assert_eq!(at_time(3.5).state, SafetyState::Teleoperation);
    assert_eq!(at_time(4.6).state, SafetyState::Running);
    // The motion went on from where it paused: 3 s of motion after 3 s paused.
    let last = frames.last().unwrap();
    assert!((last.time_s - 6.0).abs() < 1e-6, "{}", last.time_s);
    assert!((last.reference_rad[0] - 40f64.to_radians()).abs() < 1e-9);
    assert!((last.angles_rad[0] - last.reference_rad[0]).abs() < 1f64.to_radians());
}
