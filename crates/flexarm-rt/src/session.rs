//! A recorded session: the loop on its own thread, the recorder on the
//! caller's, the rings between them ([`crate::runtime`], [`crate::recorder`]).
//! The caller sees every event as it happens (for the operator) and may
//! press the E-stop through `stop` (Ctrl-C in `flexarm run`).

use crate::hardware::ArmHardware;
use crate::realtime::Promotion;
use crate::recorder::{Recorder, RecorderError};
use crate::runtime::{
    Controllers, Event, LoopChannels, LoopError, LoopOutcome, LoopSettings, OperatorCommand, run_loop,
};
use flexarm_control::shaping::command::Shaping;
use flexarm_model::motion::Reference;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use thiserror::Error;

/// Frames the ring holds: 1 s at 4 kHz.
pub const FRAME_RING: usize = 4096;

#[derive(Debug, Error)]
pub enum SessionError {
    #[error(transparent)]
    Loop(#[from] LoopError),
    #[error("the run's record")]
    Record(#[from] RecorderError),
    #[error("the loop's thread ended abnormally")]
    LoopThread,
}

/// How the loop's thread is scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Scheduling {
    /// Ask for real-time priority and pin to `cpu` ([`crate::realtime`]).
    pub realtime: bool,
    pub cpu: Option<usize>,
}

/// What a recorded session did: the loop's outcome and, when real-time
/// scheduling was asked for, what the system granted.
#[derive(Debug)]
pub struct SessionOutcome {
    pub outcome: LoopOutcome,
    pub promotion: Option<Promotion>,
}

/// Runs the loop on `hardware` on its own thread with a recorder writing
/// into `dir`; `on_event` sees each event, `on_frame` every frame (a
/// progress line, a live plot); `stop`, once set, presses the E-stop.
#[allow(clippy::too_many_arguments)]
pub fn run_recorded(
    hardware: &mut (dyn ArmHardware + Send),
    controllers: &mut Controllers,
    reference: &Reference,
    shaping: &Shaping,
    settings: &LoopSettings,
    scheduling: Scheduling,
    dir: &Path,
    stop: &AtomicBool,
    on_event: &mut dyn FnMut(&Event),
    on_frame: &mut dyn FnMut(&crate::runtime::Frame),
) -> Result<SessionOutcome, SessionError> {
    let mut recorder = Recorder::create(dir, hardware.info(), controllers.estimate_columns())?;
    let (frames_in, mut frames) = rtrb::RingBuffer::new(FRAME_RING);
    let (events_in, mut events) = rtrb::RingBuffer::new(256);
    let (mut operator_in, operator) = rtrb::RingBuffer::new(16);
    let mut channels = LoopChannels {
        frames: frames_in,
        events: events_in,
        operator,
    };
    let finished = AtomicBool::new(false);
    let mut stop_sent = false;
    let session = std::thread::scope(
        |scope| -> Result<Result<SessionOutcome, LoopError>, SessionError> {
            let looping = scope.spawn(|| {
                let promotion = scheduling
                    .realtime
                    .then(|| crate::realtime::promote_current_thread(scheduling.cpu));
                let result = run_loop(
                    hardware,
                    controllers.borrowed(),
                    reference,
                    shaping,
                    settings,
                    &mut channels,
                );
                finished.store(true, Ordering::Release);
                result.map(|outcome| SessionOutcome { outcome, promotion })
            });
            let mut drain = |recorder: &mut Recorder| -> Result<bool, SessionError> {
                let mut any = false;
                while let Ok(event) = events.pop() {
                    recorder.event(&event)?;
                    on_event(&event);
                    any = true;
                }
                while let Ok(frame) = frames.pop() {
                    recorder.frame(&frame)?;
                    on_frame(&frame);
                    any = true;
                }
                Ok(any)
            };
            while !finished.load(Ordering::Acquire) {
                if stop.load(Ordering::Relaxed) && !stop_sent {
                    stop_sent = operator_in.push(OperatorCommand::EStop).is_ok();
                }
                if !drain(&mut recorder)? {
                    std::thread::sleep(std::time::Duration::from_micros(200));
                }
            }
            let result = looping.join().map_err(|_| SessionError::LoopThread)?;
            drain(&mut recorder)?;
            Ok(result)
        },
    )??;
    recorder.finish(&session.outcome)?;
    Ok(session)
}
