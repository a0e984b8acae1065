//! flexarm-linear: linear systems and control design in the vocabulary of
//! python-control and MATLAB's Control System Toolbox — `lqr`, `dlqr`, `lqe`,
//! `care`, `dare`, `lyap`, `dlyap`, `c2d` — on nalgebra matrices. Independent of
//! any robot: flexarm-model linearises its models into these types.
//!
//! Conventions (as python-control):
//! - `lyap(a, q)` solves A X + X Aᵀ + Q = 0; `dlyap(a, q)` solves A X Aᵀ − X + Q = 0.
//!   The thesis' eq B.13, AᵀP + PA = −Q, is `lyap(&a.transpose(), q)`.
//! - `care` solves AᵀX + XA − (XB + N) R⁻¹ (BᵀX + Nᵀ) + Q = 0 and `dare`
//!   X = AᵀXA − (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) + Q, returning the stabilising X.
//! - Feedback is u = −K x.
//!
//! Every solver checks its residual and returns a typed [`LinearError`]
//! rather than a wrong answer.

pub mod analysis;
pub mod design;
pub mod discretize;
pub mod error;
mod inverse;
pub mod lyapunov;
pub mod riccati;
pub mod sample_systems;
pub mod state_space;

pub use error::LinearError;

/// Dense real matrix used throughout.
pub type Mat = nalgebra::DMatrix<f64>;
/// Complex number for poles and frequency responses.
pub type Complex = nalgebra::Complex<f64>;
