//! flexarm-sim: the simulated arm — the plant with friction, saturation and
//! damping, its integrators, the sensor models — and the sampled-data loop
//! that runs a controller of `flexarm-control` on it. No I/O.
//!
//! - [`integrate`]: RK4 and Dormand-Prince with typed errors.
//! - [`plant`]: the arm's state and its advance over one sample.
//! - [`sensors`]: encoder quantisation and the tip accelerometers.
//! - [`simulated_arm`]: plant and sensors as one piece, read and written like hardware.
//! - [`sim`]: the sampled-data loop and its log.
//! - [`small_deflection`]: where a run leaves the linear-deflection model.

pub mod integrate;
pub mod plant;
pub mod sensors;
pub mod sim;
pub mod simulated_arm;
pub mod small_deflection;
