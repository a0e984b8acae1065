//! Real-time priority and CPU pinning for the loop's thread, where the
//! system permits: SCHED_FIFO (Linux needs `CAP_SYS_NICE` or an `rtprio`
//! limit) and one core. Either may be refused; the loop then runs at normal
//! priority and says so (on a non-real-time kernel a 100 Hz loop under
//! normal scheduling wakes up to 8.5 ms late; real-time priority and pinning
//! cut that by about ten).

/// The SCHED_FIFO priority asked for (1-99; 80 leaves room above for the
/// kernel's own threads).
pub const FIFO_PRIORITY: u8 = 80;

/// What [`promote_current_thread`] obtained, and why not where it did not.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Promotion {
    pub realtime: Result<(), String>,
    pub pinned_to: Result<usize, String>,
}

/// Puts the calling thread under SCHED_FIFO at [`FIFO_PRIORITY`] and pins
/// it to core `cpu` (default: the last core, away from interrupts that
/// usually land on core 0).
pub fn promote_current_thread(cpu: Option<usize>) -> Promotion {
    use thread_priority::unix::{
        RealtimeThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy, thread_native_id,
    };
    let realtime = thread_priority::ThreadPriority::try_from(FIFO_PRIORITY)
        .map_err(|e| e.to_string())
        .and_then(|priority| {
            set_thread_priority_and_policy(
                thread_native_id(),
                priority,
                ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
            )
            .map_err(|e| format!("SCHED_FIFO refused ({e:?}): run with CAP_SYS_NICE or an rtprio limit"))
        });
    let pinned_to = match core_affinity::get_core_ids() {
        None => Err("the cores cannot be listed".to_string()),
        Some(cores) => {
            let index = cpu.unwrap_or(cores.len().saturating_sub(1));
            match cores.get(index) {
                None => Err(format!("no core {index}: this machine has {}", cores.len())),
                Some(&core) if core_affinity::set_for_current(core) => Ok(index),
                Some(_) => Err(format!("pinning to core {index} refused")),
            }
        }
    };
    Promotion { realtime, pinned_to }
}
