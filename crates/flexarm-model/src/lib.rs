//! flexarm-model: robot models of manipulators with flexible links, after
//! *Modelling and experimental vibration control of a two-link 3D manipulator
//! with flexible links* (1994). A robot spec is compiled once into an
//! immutable model; the dynamics are functions of the model and the state.
//! No I/O: apps read and write files.
//!
//! Frames, sign conventions, units and state ordering are written once in
//! `docs/conventions.md`; doc comments refer to its sections.
//!
//! - [`arm`]: the model interface every arm implements ([`arm::ArmModel`], [`arm::ArmData`]);
//!   [`reduced_arm`]: the reduced model behind it; [`assumed_modes`]: the general
//!   assumed-modes arm of Chapter 4; [`flexible_robot`]: its robot file and its place behind
//!   the interface.
//! - [`robot`], [`robots`], [`toml_file`]: the robot file and the embedded robots.
//! - [`mod@compile`], [`model`], [`kinematics`], [`dynamics`]: the reduced-order model of Chapter 6;
//!   [`accelerometers`]: the specific force at the tip sensors; [`arm_points`]: the arm as
//!   points in the base frame, rigid and deflected, for a 3D view; [`station`]: points along the
//!   sensed links, where a modal test's transducers sit.
//! - [`linearize`], [`modal`], [`static_sag`]: linear models, modes, static deflection;
//!   [`arm_modal`]: the locked or PD-held modes of any arm (the modal tests of §5.1, the tuning of §6.5).
//! - [`inverse_kinematics`]: Appendix C.3; [`joint_limits`]: the ranges every angle is checked against.
//! - [`trajectory`]: eq 7.8 references and the standard manoeuvre of §11.3; [`motion`]: user
//!   motion files (steps, holds, Cartesian lines and arcs) and the reference a run follows.
//! - [`bounds`], [`eigen`], [`parallel`], [`angle_grid`]: the limits that keep every run
//!   finite, eigenvalues with an iteration cap, work split over cores, grids of joint angles.

pub mod accelerometers;
pub mod angle_grid;
pub mod arm;
pub mod arm_linear;
pub mod arm_modal;
pub mod arm_points;
pub mod assumed_modes;
pub mod bounds;
pub mod compile;
pub mod dynamics;
pub mod eigen;
pub mod flexible_robot;
pub mod friction;
pub mod inverse_kinematics;
pub mod joint_limits;
pub mod kinematics;
pub mod linearize;
pub mod modal;
mod modal_damping;
pub mod model;
pub mod motion;
pub mod parallel;
pub mod reduced_arm;
pub mod robot;
pub mod robots;
mod spd_solve;
pub mod static_sag;
pub mod station;
pub mod toml_file;
pub mod trajectory;

pub use arm::{ArmData, ArmModel, Dims, DriveInputs};
pub use compile::compile;
pub use model::Model;
pub use robot::RobotSpec;
