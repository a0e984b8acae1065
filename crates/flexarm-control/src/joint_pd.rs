//! The collocated joint PD of eq 7.2 with the feed-forward terms of §7.5,
//! for an arm of any shape: gains, references, measurements and voltages sized
//! by the arm's joints, gravity taken from the design model through the arm
//! interface ([`ArmModel`]) instead of the thesis arm's closed form (eqs 7.5
//! and 7.6, [`crate::compensation::GravityCompensation`]). The settings are
//! the thesis PD's ([`PdConfig`]).
//!
//! The Coulomb-friction compensation of eq 7.7 with its dither is defined by
//! three joints' torques (Table 7.3, the experiment file's
//! `friction_compensation`); it runs on three-joint arms, and an arm of
//! another shape is refused with it on rather than run without it.

use crate::compensation::{FrictionCompensation, FrictionNeedsThreeJoints};
use crate::filters::FilteredDerivative;
use crate::pd::PdConfig;
use crate::{Controller, JointReference, Measurement};
use flexarm_model::arm::ArmModel;
use std::sync::Arc;
use thiserror::Error;

/// A joint PD that cannot be built for the arm it was asked for.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum JointPdError {
    #[error(
        "{what} has {given} entries; the arm \"{arm}\" has {joints} joints: give one per joint \
         (the controller's section of the experiment file, --experiment)"
    )]
    WrongLength {
        what: &'static str,
        given: usize,
        joints: usize,
        arm: String,
    },
    #[error("{what} of joint {joint} is {value}; it must be finite and not negative")]
    BadGain {
        what: &'static str,
        joint: usize,
        value: f64,
    },
    #[error("{what} must be positive and finite, got {value}")]
    BadTime { what: &'static str, value: f64 },
    #[error(transparent)]
    Friction(#[from] FrictionNeedsThreeJoints),
}

/// The torques that hold an arm's undeformed configuration against gravity:
/// ∂V/∂θ at the joint angles θ with every flexible coordinate at zero (and
/// each flexible drive's motor at its link angle), what eqs 7.5 and 7.6 give
/// in closed form for the thesis arm. Buffers sized once.
#[derive(Debug, Clone)]
pub struct ArmGravity {
    arm: Arc<dyn ArmModel>,
    q: Vec<f64>,
    gradient: Vec<f64>,
}

impl ArmGravity {
    pub fn new(arm: Arc<dyn ArmModel>) -> Self {
        let n = arm.dims().coordinates;
        ArmGravity {
            q: vec![0.0; n],
            gradient: vec![0.0; n],
            arm,
        }
    }

    /// Joint torques (N·m) balancing gravity at `theta_rad` (one per joint),
    /// into `torque_n_m`; no allocation.
    pub fn torques_n_m(&mut self, theta_rad: &[f64], torque_n_m: &mut [f64]) {
        self.q.fill(0.0);
        for (j, &angle) in theta_rad.iter().enumerate() {
            self.q[j] = angle;
            self.q[self.arm.drive_coordinate(j)] = angle;
        }
        self.arm.potential_gradient(&self.q, &mut self.gradient);
        // The joint's own angle carries its gravity load (the drive spring of
        // a flexible joint passes it to the motor unchanged in statics).
        torque_n_m.copy_from_slice(&self.gradient[..torque_n_m.len()]);
    }
}

/// Joint PD of eq 7.2 plus the compensations of §7.5, on any arm.
#[derive(Debug, Clone)]
pub struct JointPd {
    config: PdConfig,
    gravity: Option<ArmGravity>,
    friction: Option<FrictionCompensation>,
    /// K_T per joint (N·m/V), to turn torques into volts.
    torque_constants: Vec<f64>,
    /// One filtered differentiator per joint on its tracking error, and one
    /// on its measured angle (the velocity estimate of eq 7.7).
    error_rate: Vec<FilteredDerivative<1>>,
    velocity: Vec<FilteredDerivative<1>>,
    /// Scratch: the gravity torques (N·m), the velocity estimates (rad/s)
    /// and the feedback voltages (V).
    gravity_n_m: Vec<f64>,
    velocity_rad_s: Vec<f64>,
    feedback_v: Vec<f64>,
}

impl JointPd {
    /// Builds the controller for the `nominal` arm (what the controller
    /// believes the arm to be, not the simulated plant).
    pub fn new(config: PdConfig, nominal: Arc<dyn ArmModel>) -> Result<Self, JointPdError> {
        let joints = nominal.dims().joints;
        let g = &config.gains;
        for (what, gains) in [
            ("proportional_v_per_rad", &g.proportional_v_per_rad),
            ("derivative_v_s_per_rad", &g.derivative_v_s_per_rad),
        ] {
            if gains.len() != joints {
                return Err(JointPdError::WrongLength {
                    what,
                    given: gains.len(),
                    joints,
                    arm: nominal.name().to_string(),
                });
            }
            if let Some((joint, &value)) = gains
                .iter()
                .enumerate()
                .find(|(_, v)| !(**v >= 0.0 && v.is_finite()))
            {
                return Err(JointPdError::BadGain { what, joint, value });
            }
        }
        for (what, value) in [
            ("derivative_filter_s", g.derivative_filter_s),
            ("sample_period_s", config.sample_period_s),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(JointPdError::BadTime { what, value });
            }
        }
        let torque_constants: Vec<f64> = nominal
            .joints()
            .iter()
            .map(|j| j.torque_constant_n_m_per_v)
            .collect();
        let friction = FrictionCompensation::for_arm(config.friction_compensation, &*nominal)?;
        let filter = FilteredDerivative::new(g.derivative_filter_s, config.sample_period_s);
        Ok(JointPd {
            torque_constants,
            gravity: config.gravity_compensation.then(|| ArmGravity::new(nominal)),
            friction,
            error_rate: vec![filter; joints],
            velocity: vec![filter; joints],
            gravity_n_m: vec![0.0; joints],
            velocity_rad_s: vec![0.0; joints],
            feedback_v: vec![0.0; joints],
            config,
        })
    }
}

impl Controller for JointPd {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    fn joint_count(&self) -> usize {
        self.error_rate.len()
    }

    fn tip_channel_count(&self) -> usize {
        0
    }

    fn reset(&mut self, measurement: &Measurement, reference: &JointReference) {
        let theta = &measurement.joint_angles_rad;
        for (j, (rate, velocity)) in self.error_rate.iter_mut().zip(&mut self.velocity).enumerate() {
            rate.reset(&[reference.angles_rad[j] - theta[j]]);
            velocity.reset(&[theta[j]]);
        }
    }

    fn update(&mut self, measurement: &Measurement, reference: &JointReference, volts_v: &mut [f64]) {
        let theta = &measurement.joint_angles_rad;
        match self.gravity.as_mut() {
            Some(gravity) => gravity.torques_n_m(theta, &mut self.gravity_n_m),
            None => self.gravity_n_m.fill(0.0),
        }
        let g = &self.config.gains;
        for (j, volts) in volts_v.iter_mut().enumerate() {
            let error = reference.angles_rad[j] - theta[j];
            let [error_rate] = self.error_rate[j].update(&[error]);
            *volts = g.proportional_v_per_rad[j] * error + g.derivative_v_s_per_rad[j] * error_rate;
        }
        if let Some(friction) = &self.friction {
            // Eq 7.7 reads the feedback voltages before the feed-forward is added.
            for (j, (velocity, filter)) in self.velocity_rad_s.iter_mut().zip(&mut self.velocity).enumerate()
            {
                [*velocity] = filter.update(&[theta[j]]);
            }
            self.feedback_v.copy_from_slice(volts_v);
            friction.add_to(
                measurement.time_s,
                &self.velocity_rad_s,
                &self.feedback_v,
                volts_v,
            );
        }
        for (j, volts) in volts_v.iter_mut().enumerate() {
            *volts += self.gravity_n_m[j] / self.torque_constants[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compensation::{FrictionCompensationParams, GravityCompensation};
    use crate::pd::{PdController, PdGains};
    use crate::thesis_layout::ThesisMeasurement;
    use flexarm_model::robots;

    /// On the thesis' reduced arm the model's gravity torques are eqs 7.5 and
    /// 7.6, the closed form of [`GravityCompensation`] (lumped masses).
    #[test]
    fn arm_gravity_on_the_thesis_arm_is_eqs_7_5_and_7_6() {
        let model = robots::thesis();
        let closed_form = GravityCompensation::new(&model);
        let mut gravity = ArmGravity::new(Arc::new(model.clone()));
        let mut torque = [0.0; 3];
        for theta in [[0.0, 0.0, 0.0], [0.5, 0.9, -0.7], [-1.0, -0.3, 1.2]] {
            gravity.torques_n_m(&theta, &mut torque);
            let volts = closed_form.volts(&theta);
            for j in 0..3 {
                let expected = volts[j] * model.joints[j].torque_constant_n_m_per_v;
                approx::assert_abs_diff_eq!(torque[j], expected, epsilon = 1e-9);
            }
        }
    }

    /// Without gravity compensation the output is k_p e + k_d ė for a ramp
    /// error e = v t on each joint of a two-joint arm, once the derivative
    /// filter has settled (ė → v exactly, module `filters`).
    #[test]
    fn joint_pd_on_a_ramp_error_is_kp_e_plus_kd_v() {
        let arm = robots::embedded_arm("planar-two-link").unwrap().unwrap();
        let config = PdConfig {
            name: "pd".into(),
            gains: PdGains {
                proportional_v_per_rad: vec![3.0, 2.0],
                derivative_v_s_per_rad: vec![0.5, 0.25],
                derivative_filter_s: 0.01,
            },
            sample_period_s: 1e-3,
            gravity_compensation: false,
            friction_compensation: None,
        };
        let mut pd = JointPd::new(config.clone(), arm).unwrap();
        assert_eq!((pd.joint_count(), pd.tip_channel_count()), (2, 0));
        let (v, dt) = ([0.1, -0.2], 1e-3);
        let mut m = Measurement::zeros(2, 4);
        let mut r = JointReference::at_rest(&[0.0; 2]);
        let mut u = [0.0; 2];
        pd.reset(&m, &r);
        for k in 0..=2000 {
            m.time_s = k as f64 * dt;
            for j in 0..2 {
                r.angles_rad[j] = v[j] * m.time_s;
            }
            pd.update(&m, &r, &mut u);
        }
        for j in 0..2 {
            let g = &config.gains;
            let expected = g.proportional_v_per_rad[j] * v[j] * 2.0 + g.derivative_v_s_per_rad[j] * v[j];
            approx::assert_abs_diff_eq!(u[j], expected, epsilon = 1e-9);
        }
    }

    /// On the thesis' reduced model, with both compensations, it is the
    /// thesis-layout PD (closed-form gravity, the same eq 7.7) to round-off.
    #[test]
    fn on_the_thesis_arm_it_is_the_thesis_pd() {
        let model = robots::thesis();
        let mut thesis = PdController::new(PdConfig::thesis(), &model);
        let mut joint = JointPd::new(PdConfig::thesis(), Arc::new(model)).unwrap();
        let r = JointReference::at_rest(&[0.7, 0.87, -0.7]);
        let at = |k: usize| {
            let t = k as f64 * 2e-4;
            let wobble = (std::f64::consts::TAU * 2.8 * t).sin();
            ThesisMeasurement {
                time_s: t,
                joint_angles_rad: [0.69 + 1e-3 * wobble, 0.86 - 0.1 * t, -0.7 + 5e-4 * wobble],
                ..Default::default()
            }
            .to_sized()
        };
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        thesis.reset(&at(0), &r);
        joint.reset(&at(0), &r);
        for k in 0..500 {
            let m = at(k);
            thesis.update(&m, &r, &mut a);
            joint.update(&m, &r, &mut b);
            for j in 0..3 {
                approx::assert_abs_diff_eq!(a[j], b[j], epsilon = 1e-10);
            }
        }
    }

    /// Gains of the wrong length or sign are refused, naming the key.
    #[test]
    fn joint_pd_refuses_gains_that_do_not_fit_the_arm() {
        let arm = robots::embedded_arm("planar-two-link").unwrap().unwrap();
        let config = |kp: Vec<f64>| PdConfig {
            name: "pd".into(),
            gains: PdGains {
                proportional_v_per_rad: kp,
                derivative_v_s_per_rad: vec![0.5, 0.25],
                derivative_filter_s: 0.01,
            },
            sample_period_s: 1e-3,
            gravity_compensation: true,
            friction_compensation: None,
        };
        let err = JointPd::new(config(vec![1.0; 3]), arm.clone()).unwrap_err();
        assert!(
            err.to_string().contains("proportional_v_per_rad has 3 entries"),
            "{err}"
        );
        let err = JointPd::new(config(vec![1.0, f64::NAN]), arm.clone()).unwrap_err();
        assert!(matches!(err, JointPdError::BadGain { joint: 1, .. }), "{err}");
        let with_friction = PdConfig {
            friction_compensation: Some(FrictionCompensationParams::thesis()),
            ..config(vec![1.0, 1.0])
        };
        let err = JointPd::new(with_friction, arm).unwrap_err();
        assert!(err.to_string().contains("friction_compensation = false"), "{err}");
    }
}
