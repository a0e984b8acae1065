//! flexarm's real-time runtime: what a lab runs on its arm (issue 14).
//!
//! - [`io`]: the boards' view of the arm (encoder counts, A/D, D/A, brakes,
//!   enables, heartbeat) and the converters between counts and SI units.
//! - [`hardware`]: the interface a backend implements, with ros2_control's
//!   lifecycle.
//! - [`sim_hardware`]: the in-process simulated arm behind that interface,
//!   with the plant-side watchdog and injectable sensor faults.
//! - [`remote`]: the same arm in another process over a UDP protocol (the
//!   thesis' DSP/PC split), client and server.
//!
//! The crate sits above the simulator and the controllers and below the
//! applications (`flexarm run`, `flexarm plant`).

pub mod hardware;
pub mod io;
pub mod remote;
pub mod sim_hardware;
