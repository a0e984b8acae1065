//! A virtual modal test on a known modal model: a white-noise force at one
//! station, the accelerations at every station, with measurement noise at a
//! given signal-to-noise ratio. The ground truth of the identification tests
//! and benches (issue 12's goals: 40 dB, 60 s at 1 kHz or more).
//!
//! Each mode r is integrated exactly between samples with the force held
//! (zero-order hold): x = [q_r, q̇_r], ẋ = [[0, 1], [−ω_r², −2ζ_r ω_r]] x +
//! [0, φ_r,in f], discretised in closed form (e^{AT} of an underdamped
//! oscillator); the acceleration at station i is Σ_r φ_ir q̈_r.

use super::{ModalModel, Mode};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::TAU;

/// The sample modal model of the tests, benches and `flexarm identify
/// synthetic`: three well-separated modes at three stations (5, 12 and
/// 31 Hz; 2, 1.5 and 1 % damping, the range of Tables 5.2-5.5), the
/// force at station 0 exciting all three.
pub fn three_mode_example() -> ModalModel {
    let mode = |frequency_hz, damping_ratio, shape: [f64; 3]| Mode {
        frequency_hz,
        damping_ratio,
        shape: shape.to_vec(),
    };
    ModalModel {
        modes: vec![
            mode(5.0, 0.02, [0.5, 0.9, 1.3]),
            mode(12.0, 0.015, [0.8, 0.4, -0.9]),
            mode(31.0, 0.01, [0.6, -0.7, 0.3]),
        ],
    }
}

/// The test's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomTest {
    /// The station the force acts at.
    pub input_station: usize,
    pub sample_rate_hz: f64,
    pub duration_s: f64,
    /// Standard deviation of the force (N).
    pub force_rms_n: f64,
    /// Of each response's RMS over its noise's (dB); `None`: no noise.
    pub snr_db: Option<f64>,
    pub seed: u64,
}

/// The measured signals: the force and one acceleration per station.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    pub force_n: Vec<f64>,
    pub accelerations_m_s2: Vec<Vec<f64>>,
}

/// The exact zero-order-hold step of one underdamped mode (ζ < 1):
/// (Φ, Γ) with x[k+1] = Φ x[k] + Γ u[k].
fn mode_step(omega: f64, zeta: f64, period_s: f64) -> ([[f64; 2]; 2], [f64; 2]) {
    let sigma = zeta * omega;
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    let (s, c) = (omega_d * period_s).sin_cos();
    let decay = (-sigma * period_s).exp();
    let phi = [
        [decay * (c + sigma / omega_d * s), decay * s / omega_d],
        [
            -decay * omega * omega / omega_d * s,
            decay * (c - sigma / omega_d * s),
        ],
    ];
    // Γ = A⁻¹ (Φ − I) [0, 1]ᵀ, A⁻¹ = [[−2ζω, −1], [ω², 0]] / ω².
    let gamma = [
        (-2.0 * zeta * omega * phi[0][1] - (phi[1][1] - 1.0)) / (omega * omega),
        phi[0][1],
    ];
    (phi, gamma)
}

/// Runs `test` on `model` (every mode underdamped).
pub fn random_test(model: &ModalModel, test: &RandomTest) -> Measurement {
    let samples = (test.sample_rate_hz * test.duration_s).round() as usize;
    let period = 1.0 / test.sample_rate_hz;
    let mut rng = StdRng::seed_from_u64(test.seed);
    let unit = Normal::new(0.0, 1.0).expect("a unit normal");
    let force: Vec<f64> = (0..samples)
        .map(|_| test.force_rms_n * unit.sample(&mut rng))
        .collect();
    let stations = model.modes.first().map_or(0, |m| m.shape.len());
    let mut accelerations = vec![vec![0.0; samples]; stations];
    for mode in &model.modes {
        let omega = TAU * mode.frequency_hz;
        let zeta = mode.damping_ratio;
        let (phi, gamma) = mode_step(omega, zeta, period);
        let participation = mode.shape[test.input_station];
        let (mut q, mut qd) = (0.0, 0.0);
        for (k, &f) in force.iter().enumerate() {
            let u = participation * f;
            let qdd = -omega * omega * q - 2.0 * zeta * omega * qd + u;
            for (station, series) in accelerations.iter_mut().enumerate() {
                series[k] += mode.shape[station] * qdd;
            }
            (q, qd) = (
                phi[0][0] * q + phi[0][1] * qd + gamma[0] * u,
                phi[1][0] * q + phi[1][1] * qd + gamma[1] * u,
            );
        }
    }
    if let Some(snr_db) = test.snr_db {
        for series in &mut accelerations {
            let rms = (series.iter().map(|a| a * a).sum::<f64>() / samples.max(1) as f64).sqrt();
            let sigma = rms * 10f64.powf(-snr_db / 20.0);
            for a in series.iter_mut() {
                *a += sigma * unit.sample(&mut rng);
            }
        }
    }
    Measurement {
        force_n: force,
        accelerations_m_s2: accelerations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form step is the oscillator's: held under a constant
    /// input u it settles at q = u/ω² (the static deflection), and without
    /// input its state's area shrinks by e^{−2ζωT} per sample (Φ's determinant).
    #[test]
    fn the_mode_step_is_the_oscillator() {
        let (omega, zeta, t) = (TAU * 7.0, 0.02, 1e-3);
        let (phi, gamma) = mode_step(omega, zeta, t);
        let det = phi[0][0] * phi[1][1] - phi[0][1] * phi[1][0];
        approx::assert_relative_eq!(det, (-2.0 * zeta * omega * t).exp(), max_relative = 1e-12);
        let (mut q, mut qd) = (0.0, 0.0);
        // 40 s: the transient e^{−ζωt} is below 1e-15 of the start.
        for _ in 0..40_000 {
            (q, qd) = (
                phi[0][0] * q + phi[0][1] * qd + gamma[0],
                phi[1][0] * q + phi[1][1] * qd + gamma[1],
            );
        }
        approx::assert_relative_eq!(q, 1.0 / (omega * omega), max_relative = 1e-9);
        assert!(qd.abs() < 1e-12);
    }
}
