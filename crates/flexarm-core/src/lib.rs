//! flexarm-core: models, simulation and control of manipulators with flexible
//! links, after *Modelling and experimental vibration control of a two-link 3D
//! manipulator with flexible links* (1994). No I/O: apps read and write files.
//!
//! Frames, sign conventions, units and state ordering are written once in
//! `docs/conventions.md`; doc comments refer to its sections.
//!
//! - [`robot`], [`robots`]: the robot file and the embedded robots.
//! - [`model`], [`kinematics`], [`dynamics`]: the reduced-order model of Chapter 6.
//! - [`inverse_kinematics`]: Appendix C.3; [`joint_limits`]: the ranges every angle is checked against.
//! - [`small_deflection`]: where the linear-deflection model stops being valid.
//! - [`integrate`], [`plant`], [`sim`]: the simulated arm and the sampled-data loop.
//! - [`trajectory`], [`control`]: eq 7.8 references and the controllers.
//! - [`metrics`], [`experiments`]: the measures and standard tests of Chapter 11.
//! - [`bounds`], [`eigen`]: the limits that keep every run finite, and
//!   eigenvalues with an iteration cap.

pub mod accelerometers;
pub mod angle_grid;
pub mod arm_design;
pub mod bounds;
pub mod comparison;
pub mod control;
pub mod controllers;
mod cosine_table;
pub mod dynamics;
pub mod eigen;
pub mod experiment_file;
pub mod experiments;
pub mod gain_schedule;
pub mod integrate;
pub mod inverse_kinematics;
pub mod joint_limits;
pub mod kinematics;
pub mod linearize;
pub mod metrics;
pub mod modal;
pub mod model;
pub mod observers;
pub mod parallel;
pub mod plant;
pub mod robot;
pub mod robots;
pub mod sensors;
pub mod sim;
pub mod simd;
pub mod small_deflection;
mod spd_solve;
pub mod static_sag;
pub mod statistics;
pub mod thesis_claims;
pub mod toml_file;
pub mod trajectory;

pub use model::Model;
pub use robot::RobotSpec;
