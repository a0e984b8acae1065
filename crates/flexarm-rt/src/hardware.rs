//! The hardware interface a backend implements, with the lifecycle of
//! ros2_control's hardware components: **unconfigured** → `configure` →
//! **inactive** → `activate` (brakes released, amplifiers enabled) →
//! **active** → `deactivate` (zero volts, brakes engaged) → **inactive**;
//! any failure → **error**, from which only `deactivate` (best effort: make
//! the arm safe) leads out.
//!
//! One cycle is `read` then `write`: the loop reads the boards, computes,
//! and writes the outputs for the next period; between a write and the next
//! read the arm runs for one period (a simulated arm integrates it, a
//! remote one is told to, a real one lives it while the loop's clock sleeps).
//!
//! Backends: [`crate::sim_hardware::SimulatedHardware`] (in-process),
//! [`crate::remote`] (a plant in another process), [`crate::replay`] (a
//! recorded run). A lab's own arm implements [`ArmHardware`] over its I/O
//! boards (docs/runtime.md).

use crate::io::{HardwareInfo, RawInputs, RawOutputs};
use serde::Serialize;
use thiserror::Error;

/// Where a backend is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LifecycleState {
    Unconfigured,
    Inactive,
    Active,
    Error,
}

/// Why a backend call failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HardwareError {
    #[error("{call} is not allowed while the hardware is {state:?}")]
    WrongState {
        call: &'static str,
        state: LifecycleState,
    },
    #[error("outputs of the wrong size: {what} has {given} entries, the arm {expected}")]
    OutputSize {
        what: &'static str,
        given: usize,
        expected: usize,
    },
    /// The plant did not answer in time (a remote plant, a dead board).
    #[error("no reply from the plant within {timeout_s} s (cycle {sequence})")]
    Timeout { sequence: u64, timeout_s: f64 },
    /// The plant is gone (its process ended, its socket closed).
    #[error("the plant is gone: {0}")]
    Disconnected(String),
    /// A message that is not the protocol's (version, size, kind).
    #[error("a bad message from the plant: {0}")]
    Protocol(String),
    /// The simulated plant diverged or could not be integrated.
    #[error("the simulated plant failed: {0}")]
    Plant(String),
    /// A recording ran out or does not fit the run.
    #[error("replay: {0}")]
    Replay(String),
}

/// A backend for the arm's I/O. Implementations keep their buffers sized
/// at `configure`; `read` and `write` allocate nothing.
pub trait ArmHardware: Send {
    /// Sizes and converters (valid from construction).
    fn info(&self) -> &HardwareInfo;

    /// Unconfigured → inactive: the boards set up, the arm held (brakes
    /// engaged, amplifiers off).
    fn configure(&mut self) -> Result<(), HardwareError>;

    /// Inactive → active: brakes released and amplifiers enabled as the
    /// outputs then say.
    fn activate(&mut self) -> Result<(), HardwareError>;

    /// Active (or error) → inactive: zero volts, brakes engaged.
    fn deactivate(&mut self) -> Result<(), HardwareError>;

    /// The boards now into `inputs` (sized by [`RawInputs::sized`]).
    fn read(&mut self, inputs: &mut RawInputs) -> Result<(), HardwareError>;

    /// The outputs for the next period; the arm then runs one period.
    fn write(&mut self, outputs: &RawOutputs) -> Result<(), HardwareError>;
}

/// The lifecycle's bookkeeping, for backends to share: which calls each
/// state allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lifecycle {
    state: LifecycleState,
}

impl Default for Lifecycle {
    fn default() -> Self {
        Lifecycle {
            state: LifecycleState::Unconfigured,
        }
    }
}

impl Lifecycle {
    pub fn state(&self) -> LifecycleState {
        self.state
    }

    /// Moves on `call` (`configure`, `activate`, `deactivate`) when the
    /// state allows it; `Err` and no move otherwise.
    pub fn transition(&mut self, call: &'static str) -> Result<(), HardwareError> {
        use LifecycleState::*;
        let next = match (call, self.state) {
            ("configure", Unconfigured) => Inactive,
            ("activate", Inactive) => Active,
            ("deactivate", Active | Error | Inactive) => Inactive,
            (_, state) => return Err(HardwareError::WrongState { call, state }),
        };
        self.state = next;
        Ok(())
    }

    /// `Ok` where `call` (`read`: inactive or active; `write`: active) may run.
    pub fn allow(&self, call: &'static str) -> Result<(), HardwareError> {
        use LifecycleState::*;
        match (call, self.state) {
            ("read", Inactive | Active) | ("write", Active) => Ok(()),
            (_, state) => Err(HardwareError::WrongState { call, state }),
        }
    }

    /// Into the error state (a failed read or write).
    pub fn fail(&mut self) {
        self.state = LifecycleState::Error;
    }
}

/// `Ok` when `outputs` fit `info`'s joints.
pub fn check_output_sizes(outputs: &RawOutputs, info: &HardwareInfo) -> Result<(), HardwareError> {
    for (what, given) in [
        ("dac_counts", outputs.dac_counts.len()),
        ("brakes_engaged", outputs.brakes_engaged.len()),
        ("amplifiers_enabled", outputs.amplifiers_enabled.len()),
    ] {
        if given != info.joints {
            return Err(HardwareError::OutputSize {
                what,
                given,
                expected: info.joints,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The transitions of ros2_control's lifecycle, and the refusals.
    #[test]
    fn the_lifecycle_allows_its_transitions_only() {
        let mut l = Lifecycle::default();
        assert!(l.allow("read").is_err());
        assert!(l.transition("activate").is_err());
        l.transition("configure").unwrap();
        assert_eq!(l.state(), LifecycleState::Inactive);
        assert!(l.allow("read").is_ok() && l.allow("write").is_err());
        l.transition("activate").unwrap();
        assert!(l.allow("write").is_ok());
        l.fail();
        assert!(l.allow("read").is_err());
        assert_eq!(
            l.transition("activate"),
            Err(HardwareError::WrongState {
                call: "activate",
                state: LifecycleState::Error
            })
        );
        l.transition("deactivate").unwrap();
        assert_eq!(l.state(), LifecycleState::Inactive);
        assert!(l.transition("configure").is_err());
    }
}
