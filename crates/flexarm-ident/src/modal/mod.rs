//! Modal parameters from frequency response functions (§5.1.2) or from the
//! responses alone: the modal model they are fitted to ([`ModalModel`]),
//! the thesis' single-degree-of-freedom methods — peak amplitude with
//! half-power damping and the circle fit ([`sdof`]) — the multi-degree-of-
//! freedom LSCF with its stabilisation diagram ([`lscf`]) and the LSFD
//! shapes ([`lsfd`]), the output-only covariance-driven stochastic subspace
//! identification with the same diagram ([`ssi`]), the modal assurance
//! criterion between sets of shapes ([`mac`]), and a virtual random test of
//! a known model ([`synthetic`]).
//!
//! The model: N modes of natural frequency ω_r (rad/s), viscous damping
//! ratio ζ_r and mass-normalised shape φ_r, so that the receptance from the
//! input at station j to the response at station i is
//! α_ij(ω) = Σ_r φ_ir φ_jr / (ω_r² − ω² + 2jζ_r ω_r ω) (Ewins, Modal Testing,
//! the thesis' reference [23]). Mobility is jω α, accelerance −ω² α.

pub mod lscf;
pub mod lsfd;
pub mod mac;
pub mod sdof;
pub mod ssi;
pub mod synthetic;

use crate::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// What an FRF relates to the force: displacement, velocity or acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrfKind {
    /// m/N.
    Receptance,
    /// (m/s)/N.
    Mobility,
    /// (m/s²)/N: what accelerometers and a force transducer give.
    Accelerance,
}

impl FrfKind {
    /// The factor that turns a receptance into this kind at ω (rad/s): 1, jω or −ω².
    pub fn from_receptance(self, omega_rad_s: f64) -> Complex64 {
        match self {
            FrfKind::Receptance => Complex64::new(1.0, 0.0),
            FrfKind::Mobility => Complex64::new(0.0, omega_rad_s),
            FrfKind::Accelerance => Complex64::new(-omega_rad_s * omega_rad_s, 0.0),
        }
    }
}

/// One mode: its natural frequency, damping ratio and shape at the stations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    pub frequency_hz: f64,
    /// ζ (viscous, fraction of critical).
    pub damping_ratio: f64,
    /// φ at each measured station (mass-normalised in a model; scaled as the
    /// modal constants allow in an estimate).
    pub shape: Vec<f64>,
}

/// A modal model: the FRFs it implies are the ground truth of the tests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalModel {
    pub modes: Vec<Mode>,
}

impl ModalModel {
    /// The FRF of `kind` from the force at station `input` to the response at
    /// station `output`, at `frequency_hz`.
    pub fn frf(&self, output: usize, input: usize, kind: FrfKind, frequency_hz: f64) -> Complex64 {
        let omega = TAU * frequency_hz;
        let receptance: Complex64 = self
            .modes
            .iter()
            .map(|m| {
                let wr = TAU * m.frequency_hz;
                let denominator = Complex64::new(wr * wr - omega * omega, 2.0 * m.damping_ratio * wr * omega);
                m.shape[output] * m.shape[input] / denominator
            })
            .sum();
        receptance * kind.from_receptance(omega)
    }
}
