//! The remote simulated arm: a documented loopback UDP protocol standing
//! in for the thesis' DSP/PC split (App. C.1), so a controller can run in
//! one process against a plant in another, as it would against a lab's
//! I/O computer (docs/runtime.md, "Remote plant protocol").
//!
//! - [`protocol`]: the header, the kinds, field encoding.
//! - [`messages`]: each kind's payload.
//! - [`server`]: [`PlantServer`], a [`crate::sim_hardware::SimulatedHardware`]
//!   behind a socket, with the wall-clock watchdog and the reply cache that
//!   makes retransmission idempotent (each controller's session and how its
//!   requests are answered: `session`); [`RunningServer`], one on a thread.
//! - [`client`]: [`RemoteHardware`], the [`crate::hardware::ArmHardware`]
//!   that talks to it, with timeouts and bounded retransmission.

pub mod client;
pub mod messages;
pub mod protocol;
mod running;
pub mod server;
mod session;

pub use client::{ClientCounters, RemoteConfig, RemoteHardware};
pub use messages::PlantSettings;
pub use running::RunningServer;
pub use server::{PlantServer, ServerConfig, ServerStats};

#[cfg(test)]
mod tests;
