//! A controller's session on the plant server: the arm, the buffers sized
//! for it, the reply cache, the watchdog's deadline, and how each request
//! is answered.

use super::messages::{decode_outputs_into, encode_inputs};
use super::protocol::{Kind, encode_empty};
use crate::hardware::{ArmHardware, HardwareError, LifecycleState};
use crate::io::{RawInputs, RawOutputs};
use crate::sim_hardware::SimulatedHardware;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// One controller's session.
pub(super) struct Session {
    pub client: SocketAddr,
    pub last_sequence: u64,
    /// The reply to `last_sequence`, resent for a duplicate.
    pub reply: Vec<u8>,
    pub hardware: SimulatedHardware,
    pub outputs: RawOutputs,
    pub inputs: RawInputs,
    /// When the watchdog trips if no Write comes (active, not tripped).
    pub deadline: Option<Instant>,
    pub tripped: bool,
    /// The controller said Bye.
    pub ended: bool,
}

impl Session {
    /// Whether another controller may take the arm over.
    pub fn replaceable(&self) -> bool {
        self.ended || self.tripped || self.hardware.state() != LifecycleState::Active
    }
}

/// Runs a request of the session's client and leaves the reply in its
/// cache; `Err` is sent as an Error reply.
pub(super) fn answer(
    session: &mut Session,
    kind: Kind,
    sequence: u64,
    payload: &[u8],
    watchdog: Duration,
) -> Result<(), HardwareError> {
    let empty = |payload: &[u8]| match payload.len() {
        0 => Ok(()),
        n => Err(HardwareError::Protocol(format!(
            "a {kind:?} has no payload, this one {n} bytes"
        ))),
    };
    match kind {
        Kind::Configure => {
            empty(payload)?;
            session.hardware.configure()?;
        }
        Kind::Activate => {
            empty(payload)?;
            session.hardware.activate()?;
            session.tripped = false;
            session.deadline = Some(Instant::now() + watchdog);
        }
        Kind::Deactivate => {
            empty(payload)?;
            session.hardware.deactivate()?;
            session.deadline = None;
        }
        Kind::Bye => {
            empty(payload)?;
            // Best effort: whatever state the arm is in, it ends held.
            let _ = session.hardware.deactivate();
            session.deadline = None;
            session.ended = true;
        }
        Kind::Read => {
            empty(payload)?;
            return read_into_reply(session, sequence);
        }
        Kind::Write => {
            decode_outputs_into(payload, &mut session.outputs)?;
            if session.tripped {
                let zero_counts = session.hardware.info().dac.to_counts(0.0);
                session.outputs.dac_counts.fill(zero_counts);
                session.outputs.brakes_engaged.fill(true);
                session.outputs.amplifiers_enabled.fill(false);
            }
            session.hardware.write(&session.outputs)?;
            if session.deadline.is_some() {
                session.deadline = Some(Instant::now() + watchdog);
            }
            return read_into_reply(session, sequence);
        }
        Kind::Hello | Kind::Info | Kind::Ack | Kind::Inputs | Kind::Error => {
            return Err(HardwareError::Protocol(format!("{kind:?} is not a request here")));
        }
    }
    encode_empty(&mut session.reply, Kind::Ack, sequence)
}

/// The arm's inputs now, with the wall-clock watchdog's trip, as the reply.
fn read_into_reply(session: &mut Session, sequence: u64) -> Result<(), HardwareError> {
    session.hardware.read(&mut session.inputs)?;
    if session.tripped {
        session.inputs.watchdog_tripped.fill(true);
    }
    encode_inputs(&mut session.reply, sequence, &session.inputs)
}
