//! The loop allocates nothing per cycle (issue 14 §2): a run twice as long
//! allocates exactly as often, counted by a global allocator, with GS-LQR
//! (conditioning, monitor and observer at work) and with a sensor fault
//! switching to the fallback mid-run.

mod common;

use common::{rig, simulated};
use flexarm_control::controllers::ControllerChoice;
use flexarm_control::shaping::command::Shaping;
use flexarm_rt::runtime::{LoopChannels, run_loop};
use flexarm_rt::sim_hardware::{ScheduledFault, SensorFaultInjection, SimulatedBoards};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by one run of `duration_s` (the rig built beforehand).
fn allocations_of_a_run(duration_s: f64) -> usize {
    let boards = SimulatedBoards {
        faults: vec![ScheduledFault {
            at_time_s: 0.3,
            fault: SensorFaultInjection::AccelerometerDead { channel: 1 },
        }],
        ..SimulatedBoards::default()
    };
    let mut r = rig(ControllerChoice::GsLqr, boards, None);
    let (frames_in, _frames) = rtrb::RingBuffer::new(4000);
    let (events_in, _events) = rtrb::RingBuffer::new(64);
    let (_operator, operator) = rtrb::RingBuffer::new(8);
    let mut channels = LoopChannels {
        frames: frames_in,
        events: events_in,
        operator,
    };
    let settings = simulated(duration_s);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let outcome = run_loop(
        &mut r.hardware,
        r.controllers.borrowed(),
        &r.reference,
        &Shaping::None,
        &settings,
        &mut channels,
    )
    .unwrap();
    let made = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert!(outcome.fallback_from_cycle.is_some());
    made
}

#[test]
fn the_loop_allocates_nothing_per_cycle() {
    let (short, long) = (allocations_of_a_run(1.0), allocations_of_a_run(2.0));
    assert_eq!(
        short,
        long,
        "1000 more cycles made {} more allocations",
        long as i64 - short as i64
    );
}
