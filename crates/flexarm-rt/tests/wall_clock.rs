//! The loop on the wall clock (issue 14 §2, §4): frames a stalled recorder
//! cannot take are counted, never waited for; a controller that overruns
//! its period stops the arm; a CPU hog beside the loop leaves it safe.

mod common;

use common::{rig, run};
use flexarm_control::controllers::ControllerChoice;
use flexarm_control::{Controller, JointReference, Measurement};
use flexarm_rt::faults::FaultCause;
use flexarm_rt::runtime::{Ending, LoopSettings, Pacing};
use flexarm_rt::sim_hardware::SimulatedBoards;
use std::sync::atomic::{AtomicBool, Ordering};

fn wall_clock(duration_s: f64) -> LoopSettings {
    LoopSettings {
        pacing: Pacing::WallClock,
        duration_s,
        homing_speed_rad_s: None,
        ..LoopSettings::default()
    }
}

/// [`wall_clock`] that no overrun stops: a shared machine stalls the loop
/// now and then, and these tests are about something else.
fn patient(duration_s: f64) -> LoopSettings {
    LoopSettings {
        max_consecutive_overruns: u32::MAX,
        ..wall_clock(duration_s)
    }
}

/// A ring of 16 frames nobody drains during a 0.2 s run at 1 kHz: the loop
/// keeps its rate, 16 frames reach the ring and the other 185 of its 201
/// cycles are counted lost (a gap before the next frame that arrives).
#[test]
fn frames_the_recorder_cannot_take_are_counted_not_waited_for() {
    let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), Some(1e-3));
    let (outcome, frames) = run(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &patient(0.2),
        16,
    );
    assert_eq!(outcome.ending, Ending::Finished, "{:?}", outcome.faults);
    assert_eq!(
        (frames.len(), outcome.cycles, outcome.frames_lost),
        (16, 201, 185)
    );
    let wake = outcome.wake_late.expect("timed");
    assert_eq!(wake.count, outcome.cycles);
}

/// PD that sleeps 3 ms per update from 0.05 s on, at a 1 ms period.
struct Overrunning(Box<dyn Controller + Send>);

impl Controller for Overrunning {
    fn name(&self) -> &str {
        "overrunning"
    }
    fn sample_period_s(&self) -> f64 {
        1e-3
    }
    fn joint_count(&self) -> usize {
        self.0.joint_count()
    }
    fn tip_channel_count(&self) -> usize {
        0
    }
    fn reset(&mut self, m: &Measurement, r: &JointReference) {
        self.0.reset(m, r)
    }
    fn update(&mut self, m: &Measurement, r: &JointReference, volts_v: &mut [f64]) {
        if m.time_s >= 0.05 {
            std::thread::sleep(std::time::Duration::from_millis(3));
        }
        self.0.update(m, r, volts_v)
    }
}

#[test]
fn a_controller_that_overruns_its_period_stops_the_arm() {
    let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), Some(1e-3));
    let pd = std::mem::replace(
        &mut r.controllers.main,
        ControllerChoice::Pd.build(&designs()).unwrap(),
    );
    r.controllers.main = Box::new(Overrunning(pd));
    let (outcome, _) = run(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &wall_clock(1.0),
        4096,
    );
    assert_eq!(outcome.ending, Ending::Tripped);
    let fault = outcome.faults.last().unwrap();
    assert!(
        matches!(fault.cause, FaultCause::Overrun { compute_s } if compute_s > 3e-3),
        "{fault:?}"
    );
    // Three overruns in a row from 50 ms: stopped by the 54th cycle.
    assert!(outcome.cycles <= 54, "{}", outcome.cycles);
    assert!(outcome.deadline_misses >= 3);
}

fn designs() -> flexarm_control::controllers::Designs {
    flexarm_control::controllers::Designs::new(&flexarm_model::robots::thesis())
}

/// Two threads spinning beside a 0.5 s run at 1 kHz on this 2-core machine:
/// the run ends finished or stopped by overruns (the safe outcomes), and
/// every cycle is timed and every frame is in the ring or counted lost.
#[test]
fn a_cpu_hog_beside_the_loop_leaves_it_safe() {
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            });
        }
        let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), Some(1e-3));
        let (outcome, frames) = run(
            &mut r.hardware,
            &mut r.controllers,
            &r.reference,
            &wall_clock(0.5),
            1024,
        );
        stop.store(true, Ordering::Relaxed);
        match outcome.ending {
            Ending::Finished => assert!(outcome.faults.is_empty()),
            Ending::Tripped => assert!(matches!(outcome.faults[0].cause, FaultCause::Overrun { .. })),
            Ending::Stopped => panic!("nobody stopped it"),
        }
        assert_eq!(frames.len() as u64 + outcome.frames_lost, outcome.cycles);
        assert_eq!(outcome.compute.unwrap().count, outcome.cycles);
        eprintln!(
            "under a CPU hog: {:?}, wake-up lateness {:?}",
            outcome.ending, outcome.wake_late
        );
    });
}
