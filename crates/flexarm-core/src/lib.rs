//! flexarm-core: models, simulation and control of manipulators with flexible
//! links, after *Modelling and experimental vibration control of a two-link 3D
//! manipulator with flexible links* (1994). No I/O: apps read and write files.
//!
//! Frames, sign conventions, units and state ordering are written once in
//! `docs/conventions.md`; doc comments refer to its sections.

pub mod dynamics;
pub mod integrate;
pub mod inverse_kinematics;
pub mod kinematics;
pub mod model;
pub mod plant;
pub mod robot;
pub mod robots;

pub use model::Model;
pub use robot::RobotSpec;
