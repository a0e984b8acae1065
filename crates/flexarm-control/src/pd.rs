//! The collocated PD controller of Chapter 7 with gravity and friction
//! compensation, as run on the arm at 5 kHz (§7.7).

use super::compensation::{FrictionCompensation, FrictionCompensationParams, GravityCompensation};
use super::filters::FilteredDerivative;
use super::{JointReference, ThesisLayoutController, ThesisMeasurement};
use flexarm_model::model::Model;

/// Gains of eq 7.2 per joint: u = (k_p + k_d s/(τs + 1)) (θ_r − θ), one
/// entry per joint of the arm (three for the thesis arm).
#[derive(Debug, Clone, PartialEq)]
pub struct PdGains {
    /// k_p (V/rad).
    pub proportional_v_per_rad: Vec<f64>,
    /// k_d (V·s/rad).
    pub derivative_v_s_per_rad: Vec<f64>,
    /// τ of the derivative filter (s); the thesis used 0.01 (§7.3).
    pub derivative_filter_s: f64,
}

impl PdGains {
    /// Table 7.1, designed by successive loop closure at θ2 = 40°, θ3 = −40°.
    pub fn thesis() -> Self {
        PdGains {
            proportional_v_per_rad: vec![2.6, 4.5, 2.8],
            derivative_v_s_per_rad: vec![2.08, 3.6, 2.24],
            derivative_filter_s: 0.01,
        }
    }

    /// The high-gain set of §7.4 (k_p = 5, 10, 8; k_d = 4, 8, 6).
    pub fn thesis_high() -> Self {
        PdGains {
            proportional_v_per_rad: vec![5.0, 10.0, 8.0],
            derivative_v_s_per_rad: vec![4.0, 8.0, 6.0],
            derivative_filter_s: 0.01,
        }
    }
}

/// Everything that defines a PD controller instance.
#[derive(Debug, Clone, PartialEq)]
pub struct PdConfig {
    pub name: String,
    pub gains: PdGains,
    /// 5 kHz on the arm (§7.7).
    pub sample_period_s: f64,
    pub gravity_compensation: bool,
    /// `None` runs without friction compensation and dither.
    pub friction_compensation: Option<FrictionCompensationParams>,
}

impl PdConfig {
    /// The thesis' low-gain PD (Table 7.1) with both compensations, 5 kHz.
    pub fn thesis() -> Self {
        PdConfig {
            name: "pd".into(),
            gains: PdGains::thesis(),
            sample_period_s: 2e-4,
            gravity_compensation: true,
            friction_compensation: Some(FrictionCompensationParams::thesis()),
        }
    }

    /// The high-gain PD of §7.4 with both compensations, 5 kHz.
    pub fn thesis_high() -> Self {
        PdConfig {
            name: "pd-high".into(),
            gains: PdGains::thesis_high(),
            ..Self::thesis()
        }
    }
}

/// Joint PD of eq 7.2 plus the feed-forward terms of §7.5, on the thesis
/// layout with the closed-form gravity of eqs 7.5 and 7.6 (the reduced
/// model's lumped masses); [`crate::joint_pd::JointPd`] is the same law for an
/// arm of any shape. Its gains must have three entries
/// ([`crate::controllers::ControllerChoice::build`] checks).
#[derive(Debug, Clone)]
pub struct PdController {
    config: PdConfig,
    gravity: Option<GravityCompensation>,
    friction: Option<FrictionCompensation>,
    error_rate: FilteredDerivative<3>,
    /// Velocity estimate for eq 7.7: the same filter on the measured angle.
    velocity: FilteredDerivative<3>,
}

impl PdController {
    /// Builds the controller on the `nominal` model (what the controller
    /// believes the arm to be, not the simulated plant).
    pub fn new(config: PdConfig, nominal: &Model) -> Self {
        let filter = FilteredDerivative::new(config.gains.derivative_filter_s, config.sample_period_s);
        PdController {
            gravity: config
                .gravity_compensation
                .then(|| GravityCompensation::new(nominal)),
            friction: config
                .friction_compensation
                .map(|p| FrictionCompensation::new(p, nominal)),
            error_rate: filter,
            velocity: filter,
            config,
        }
    }
}

impl ThesisLayoutController for PdController {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    fn reset(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) {
        let error: [f64; 3] =
            std::array::from_fn(|j| reference.angles_rad[j] - measurement.joint_angles_rad[j]);
        self.error_rate.reset(&error);
        self.velocity.reset(&measurement.joint_angles_rad);
    }

    fn update(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3] {
        let g = &self.config.gains;
        let error: [f64; 3] =
            std::array::from_fn(|j| reference.angles_rad[j] - measurement.joint_angles_rad[j]);
        let error_rate = self.error_rate.update(&error);
        let feedback: [f64; 3] = std::array::from_fn(|j| {
            g.proportional_v_per_rad[j] * error[j] + g.derivative_v_s_per_rad[j] * error_rate[j]
        });
        let velocity = self.velocity.update(&measurement.joint_angles_rad);
        let gravity = self
            .gravity
            .map_or([0.0; 3], |c| c.volts(&measurement.joint_angles_rad));
        let friction = self
            .friction
            .map_or([0.0; 3], |c| c.volts(measurement.time_s, &velocity, &feedback));
        std::array::from_fn(|j| feedback[j] + gravity[j] + friction[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;

    /// Without compensation the output is k_p e + k_d ė for a ramp error
    /// e = v t, once the derivative filter has settled (ė → v exactly).
    #[test]
    fn pd_on_a_ramp_error_is_kp_e_plus_kd_v() {
        let model = robots::thesis();
        let config = PdConfig {
            gravity_compensation: false,
            friction_compensation: None,
            ..PdConfig::thesis()
        };
        let mut pd = PdController::new(config.clone(), &model);
        let dt = config.sample_period_s;
        let v = 0.1;
        let meas = |t: f64| ThesisMeasurement {
            time_s: t,
            ..Default::default()
        };
        let reference = |t: f64| JointReference {
            angles_rad: vec![v * t; 3],
            ..Default::default()
        };
        pd.reset(&meas(0.0), &reference(0.0));
        let mut u = [0.0; 3];
        let n = 5000;
        for k in 0..=n {
            let t = k as f64 * dt;
            u = pd.update(&meas(t), &reference(t));
        }
        let t = n as f64 * dt;
        for j in 0..3 {
            let expected =
                config.gains.proportional_v_per_rad[j] * v * t + config.gains.derivative_v_s_per_rad[j] * v;
            approx::assert_abs_diff_eq!(u[j], expected, epsilon = 1e-9);
        }
    }
}
