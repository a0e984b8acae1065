//! flexarm's real-time runtime: what a lab runs on its arm (issue 14).
//!
//! - [`io`]: the boards' view of the arm (encoder counts, A/D, D/A, brakes,
//!   enables, heartbeat) and the converters between counts and SI units.
//! - [`hardware`]: the interface a backend implements, with ros2_control's
//!   lifecycle.
//! - [`sim_hardware`]: the in-process simulated arm behind that interface,
//!   with the plant-side watchdog and injectable sensor faults.
//! - [`remote`]: the same arm in another process over a UDP protocol (the
//!   thesis' DSP/PC split), client and server; [`replay`]: a recorded run.
//! - [`runtime`]: the fixed-rate loop, with [`conditioning`] (counts to
//!   SI, the band-pass), [`faults`] (the sensor monitor), [`safety`] (the
//!   state machine and limits) and [`timing`] (histograms); [`session`] runs
//!   it on its own thread with the [`recorder`]; [`simulation`] is the loop
//!   on the in-process arm recording the truth, the simulator's run.
//!
//! The crate sits above the simulator and the controllers and below the
//! applications (`flexarm run`, `flexarm plant`).

pub mod conditioning;
pub mod faults;
pub mod hardware;
pub mod io;
pub mod realtime;
pub mod recorder;
pub mod remote;
pub mod replay;
pub mod runtime;
pub mod safety;
pub mod session;
pub mod sim_hardware;
pub mod simulation;
pub mod timing;
