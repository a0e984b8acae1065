//! The remote simulated arm: a documented loopback UDP protocol standing
//! in for the thesis' DSP/PC split (App. C.1), so a controller can run in
//! one process against a plant in another, as it would against a lab's
//! I/O computer (docs/runtime.md, "Remote plant protocol").
//!
//! - [`protocol`]: the header, the kinds, field encoding.
//! - [`messages`]: each kind's payload.
//! - [`server`]: [`PlantServer`], a [`crate::sim_hardware::SimulatedHardware`]
//!   behind a socket, with the wall-clock watchdog and the reply cache that
//!   makes retransmission idempotent.
//! - [`client`]: [`RemoteHardware`], the [`crate::hardware::ArmHardware`]
//!   that talks to it, with timeouts and bounded retransmission.

pub mod client;
pub mod messages;
pub mod protocol;
pub mod server;

pub use client::{ClientCounters, RemoteConfig, RemoteHardware};
pub use messages::PlantSettings;
pub use server::{PlantServer, RunningServer, ServerConfig, ServerStats};

#[cfg(test)]
mod tests;
