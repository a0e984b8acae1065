//! flexarm-model: robot models of manipulators with flexible links. A robot
//! spec is compiled once into an immutable model; a workspace sized at compile
//! time holds the scratch buffers; the dynamics are functions of
//! (model, workspace, q, q̇, τ). No I/O.
pub mod assumed_modes;
