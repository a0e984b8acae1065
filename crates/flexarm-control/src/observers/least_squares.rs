//! The least-squares estimator of eqs 8.11, 8.12 and 8.13: deflection rates from the
//! integrated tip accelerometers, joint velocities by filtered differentiation.
//!
//! The tip velocities along the sensor axes are v = ψ δ̇ + η (eq 8.12), ψ the
//! deflection columns of the elbow and tip Jacobians projected on the axes
//! (4×4) and η their joint-rate part. The measured v (eq 8.11) is only the
//! band-passed part of the truth (the sensors remove what is below 1 Hz), so η
//! is passed through the same band-pass and integrator before it is
//! subtracted ([`super::tip_velocities`]); otherwise the rigid-body motion
//! would pass into δ̇. What is left is ψ times the band-passed δ̇ (ψ changes
//! slowly with θ3), so eq 8.13 gives the vibration rate, and its leaky
//! integral the vibration (the deflection beyond the sag): the estimate
//! [`StateEstimate`] asks for.

use super::tip_velocities::{LeakyIntegrator, SensorVelocities, TipVelocityFilters, sensor_velocities};
use super::{Observer, StateEstimate};
use crate::ThesisMeasurement;
use crate::filters::FilteredDerivative;
use flexarm_model::dynamics::Matrix4;
use flexarm_model::kinematics::DOF;
use flexarm_model::model::Model;
use flexarm_model::static_sag::StaticSagTable;
use nalgebra::Vector4;

/// Settings of the least-squares estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresConfig {
    /// Sample period of the loop it runs in (s).
    pub sample_period_s: f64,
    /// Time constant of the joint-angle differentiators (s).
    pub rate_filter_s: f64,
    /// The accelerometers' band-pass (Hz), mirrored on the model side.
    pub band_hz: [f64; 2],
    /// Corner of the leaky integrators (Hz).
    pub leak_hz: f64,
}

impl LeastSquaresConfig {
    /// At 1 kHz, the rate the thesis reached with it (§8.4), with the 1-40 Hz
    /// band of §8.4, 5 ms differentiators (as the linearised estimator) and
    /// integrators leaking below 0.2 Hz.
    pub fn thesis() -> Self {
        LeastSquaresConfig {
            sample_period_s: 1e-3,
            rate_filter_s: 5e-3,
            band_hz: [1.0, 40.0],
            leak_hz: 0.2,
        }
    }
}

/// Eq 8.13: δ̇ = (ψᵀψ)⁻¹ψᵀ(v − η), `velocity_m_s` = v − η; `None` if ψ is rank deficient.
pub fn least_squares_rates(psi: &Matrix4, velocity_m_s: &[f64; 4]) -> Option<[f64; 4]> {
    let normal = psi.transpose() * psi;
    let rhs = psi.transpose() * Vector4::from(*velocity_m_s);
    let rates = normal.cholesky()?.solve(&rhs);
    Some([rates[0], rates[1], rates[2], rates[3]])
}

/// Encoders and tip accelerometers → the 14 states, with the arm's
/// kinematics but not its dynamics (eqs 8.11, 8.12 and 8.13).
#[derive(Debug, Clone)]
pub struct LeastSquaresEstimator {
    model: Model,
    /// The nominal model's static sag, tabulated for the per-step lookup.
    sag: StaticSagTable,
    joint_rates: FilteredDerivative<3>,
    velocities: TipVelocityFilters,
    vibration: [LeakyIntegrator; 4],
    vibration_rates_m_s: [f64; 4],
    last_time_s: f64,
}

impl LeastSquaresEstimator {
    /// `nominal` is the controller's model of the arm.
    pub fn new(config: LeastSquaresConfig, nominal: &Model) -> Self {
        let period = config.sample_period_s;
        LeastSquaresEstimator {
            model: nominal.clone(),
            sag: StaticSagTable::new(nominal),
            joint_rates: FilteredDerivative::new(config.rate_filter_s, period),
            velocities: TipVelocityFilters::new(config.band_hz, config.leak_hz, period),
            vibration: [LeakyIntegrator::new(config.leak_hz, period); 4],
            vibration_rates_m_s: [0.0; 4],
            last_time_s: f64::NEG_INFINITY,
        }
    }

    /// The sensor velocities at the measured angles, the sag there plus the
    /// estimated vibration, and the joint and vibration rates; ψ, and η = v − ψ δ̇.
    fn joint_rate_part(&self, theta: &[f64; 3], theta_rates: &[f64; 3]) -> SensorVelocities {
        let sag = self.sag.at(theta).unwrap_or([0.0; 4]);
        let q: [f64; DOF] = std::array::from_fn(|i| {
            if i < 3 {
                theta[i]
            } else {
                sag[i - 3] + self.vibration[i - 3].value()
            }
        });
        let qd: [f64; DOF] = std::array::from_fn(|i| {
            if i < 3 {
                theta_rates[i]
            } else {
                self.vibration_rates_m_s[i - 3]
            }
        });
        let mut sv = sensor_velocities(&self.model, &q, &qd);
        for c in 0..4 {
            sv.along_axes_m_s[c] -= (0..4).map(|i| sv.psi[(c, i)] * qd[3 + i]).sum::<f64>();
        }
        sv
    }
}

impl Observer for LeastSquaresEstimator {
    fn name(&self) -> &str {
        "ls"
    }

    fn reset(&mut self, measurement: &ThesisMeasurement) {
        self.joint_rates.reset(&measurement.joint_angles_rad);
        self.vibration.iter_mut().for_each(LeakyIntegrator::reset);
        self.vibration_rates_m_s = [0.0; 4];
        // At rest: no velocity along any axis.
        self.velocities.reset(&[0.0; 4]);
        self.last_time_s = measurement.time_s;
    }

    fn update(&mut self, measurement: &ThesisMeasurement, _applied_volts: &[f64; 3]) -> StateEstimate {
        let theta = measurement.joint_angles_rad;
        let theta_rates = self.joint_rates.update(&theta);
        // The readings of an update at the reset's instant cover no period.
        if measurement.time_s > self.last_time_s {
            let eta = self.joint_rate_part(&theta, &theta_rates);
            let v = self.velocities.update(&measurement.tip_accelerations_m_s2, &eta);
            let residual: [f64; 4] = std::array::from_fn(|c| v.measured_m_s[c] - v.predicted_m_s[c]);
            if let Some(rates) = least_squares_rates(&eta.psi, &residual) {
                self.vibration_rates_m_s = rates;
            }
            for i in 0..4 {
                self.vibration[i].update(self.vibration_rates_m_s[i]);
            }
        }
        self.last_time_s = measurement.time_s;
        StateEstimate {
            joint_angles_rad: theta,
            joint_velocities_rad_s: theta_rates,
            vibration_m: self.vibration.map(|i| i.value()),
            vibration_rates_m_s: self.vibration_rates_m_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::kinematics::{self, link2_frame, rotate};
    use flexarm_model::robots;
    use num_dual::Dual64;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// From exact tip velocities — the time derivative of the masses' base-frame
    /// positions (dual numbers along q + q̇ t), projected on the sensor axes —
    /// and ψ, η from the kinematics, eq 8.13 returns δ̇ exactly, at random states.
    #[test]
    fn exact_tip_velocities_give_the_deflection_rates() {
        let model = robots::thesis();
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..20 {
            let q: [f64; DOF] = std::array::from_fn(|i| {
                if i < 3 {
                    rng.random_range(-1.5..1.5)
                } else {
                    rng.random_range(-0.03..0.03)
                }
            });
            let qd: [f64; DOF] = std::array::from_fn(|i| {
                if i < 3 {
                    rng.random_range(-1.0..1.0)
                } else {
                    rng.random_range(-0.2..0.2)
                }
            });
            let moving: [Dual64; DOF] = std::array::from_fn(|i| Dual64::new(q[i], qd[i]));
            let k = kinematics::evaluate(&model, &moving, &[Dual64::from(0.0); DOF]);
            let frame = link2_frame(moving[0], moving[1]);
            let world = |p| rotate(&frame, p).map(|x: Dual64| x.eps);
            let (elbow, tip) = (world(k.elbow.position), world(k.tip.position));
            let frame_now = link2_frame(q[0], q[1]);
            let axes = flexarm_model::accelerometers::sensor_axes(&model, &q);
            let v: [f64; 4] = std::array::from_fn(|c| {
                let axis = rotate(&frame_now, axes[c]);
                let velocity = if c < 2 { elbow } else { tip };
                (0..3).map(|a| axis[a] * velocity[a]).sum()
            });
            let joint_only = [qd[0], qd[1], qd[2], 0.0, 0.0, 0.0, 0.0];
            let eta = sensor_velocities(&model, &q, &joint_only).along_axes_m_s;
            let psi = sensor_velocities(&model, &q, &qd).psi;
            let rates = least_squares_rates(&psi, &std::array::from_fn(|c| v[c] - eta[c])).unwrap();
            for i in 0..4 {
                approx::assert_abs_diff_eq!(rates[i], qd[3 + i], epsilon = 1e-12);
            }
        }
    }
}
