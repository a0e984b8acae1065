//! Feed-forward terms the thesis adds to every controller (§7.5): gravity
//! compensation (eqs 7.5 and 7.6) and Coulomb-friction compensation with dither
//! (eq 7.7, Table 7.3). Both use the controller's nominal model, never the
//! plant's (a payload change is not known to them).

use crate::cosine_table::CosineTable;
use crate::simd::{Lanes, Portable};
use flexarm_model::arm::ArmModel;
use flexarm_model::model::Model;

/// Voltages that balance gravity on the rigid arm with lumped masses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityCompensation {
    /// Shoulder volts per unit cos θ2: (m2 + m3) g l2 / K_T2.
    shoulder_v_per_cos2: f64,
    /// Shoulder volts per unit cos(θ2 + θ3): m3 g l3 / K_T2.
    shoulder_v_per_cos23: f64,
    /// Elbow volts per unit cos(θ2 + θ3): m3 g l3 / K_T3.
    elbow_v_per_cos23: f64,
    cosine: &'static CosineTable,
}

impl GravityCompensation {
    pub fn new(nominal: &Model) -> Self {
        let p = &nominal.params;
        let [_, shoulder, elbow] = nominal.joints.map(|j| j.torque_constant_n_m_per_v);
        let tip_moment_n_m = p.m3 * p.g * p.l3;
        GravityCompensation {
            shoulder_v_per_cos2: (p.m2 + p.m3) * p.g * p.l2 / shoulder,
            shoulder_v_per_cos23: tip_moment_n_m / shoulder,
            elbow_v_per_cos23: tip_moment_n_m / elbow,
            cosine: CosineTable::shared(),
        }
    }

    /// Eqs 7.5 and 7.6 with physical gravity (docs/conventions.md §7): the shoulder
    /// carries both masses, the elbow the tip mass over l3 cos(θ2 + θ3).
    #[inline(always)]
    pub fn volts(&self, joint_angles_rad: &[f64; 3]) -> [f64; 3] {
        let c2 = self.cosine.cos(joint_angles_rad[1]);
        let c23 = self.cosine.cos(joint_angles_rad[1] + joint_angles_rad[2]);
        [
            0.0,
            self.shoulder_v_per_cos2 * c2 + self.shoulder_v_per_cos23 * c23,
            self.elbow_v_per_cos23 * c23,
        ]
    }
}

/// Parameters of eq 7.7 and the dither of §7.5.2 (robot-side torques, N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionCompensationParams {
    /// T_v: fed forward while the joint moves.
    pub moving_torque_n_m: [f64; 3],
    /// T_T: fed forward in the direction of the control action near rest.
    pub at_rest_torque_n_m: [f64; 3],
    /// T_h: amplitude of the square-wave dither.
    pub dither_torque_n_m: [f64; 3],
    pub dither_frequency_hz: f64,
    /// |θ̇| below which the joint counts as at rest (eq 7.7: 0.015 rad/s).
    pub velocity_threshold_rad_s: f64,
}

impl FrictionCompensationParams {
    /// Table 7.3 with the 100 Hz dither of §7.5.2.
    pub fn thesis() -> Self {
        FrictionCompensationParams {
            moving_torque_n_m: [11.22, 8.88, 9.07],
            at_rest_torque_n_m: [7.95, 7.01, 7.26],
            dither_torque_n_m: [7.95, 7.01, 7.71],
            dither_frequency_hz: 100.0,
            velocity_threshold_rad_s: 0.015,
        }
    }
}

/// Eq 7.7 on an arm of other than three joints: Table 7.3's torques are the
/// thesis arm's three.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "friction_compensation (eq 7.7) is defined for three joints; the arm \"{arm}\" has {joints}: \
     switch it off (friction_compensation = false in the controller's section of the experiment file)"
)]
pub struct FrictionNeedsThreeJoints {
    pub arm: String,
    pub joints: usize,
}

/// Coulomb-friction compensation of eq 7.7 plus dither, in volts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionCompensation {
    pub params: FrictionCompensationParams,
    /// T_v, T_T and T_h over each joint's torque constant (V), a joint per
    /// lane and zero in the fourth: every lane the kernel loads is defined
    /// (an undefined one may hold a subnormal, which costs a microcode assist).
    moving_v: [f64; 4],
    at_rest_v: [f64; 4],
    dither_v: [f64; 4],
}

impl FrictionCompensation {
    pub fn new(params: FrictionCompensationParams, nominal: &Model) -> Self {
        Self::with_torque_constants(params, nominal.joints.map(|j| j.torque_constant_n_m_per_v))
    }

    /// The compensation for `arm`'s drives when `params` asks for it: `None`
    /// without, an error on an arm of other than three joints.
    pub fn for_arm(
        params: Option<FrictionCompensationParams>,
        arm: &dyn ArmModel,
    ) -> Result<Option<Self>, FrictionNeedsThreeJoints> {
        let Some(params) = params else {
            return Ok(None);
        };
        let kt: Vec<f64> = arm.joints().iter().map(|j| j.torque_constant_n_m_per_v).collect();
        let kt: [f64; 3] = kt.try_into().map_err(|kt: Vec<f64>| FrictionNeedsThreeJoints {
            arm: arm.name().to_string(),
            joints: kt.len(),
        })?;
        Ok(Some(Self::with_torque_constants(params, kt)))
    }

    /// [`FrictionCompensation::volts`] added to the first three entries of
    /// `volts_v` (a three-joint arm's, [`FrictionCompensation::for_arm`]),
    /// from joint velocities and feedback voltages on slices.
    pub fn add_to(&self, time_s: f64, velocity_rad_s: &[f64], feedback_v: &[f64], volts_v: &mut [f64]) {
        let at = |v: &[f64], j: usize| v.get(j).copied().unwrap_or(0.0);
        let velocity: [f64; 3] = std::array::from_fn(|j| at(velocity_rad_s, j));
        let feedback: [f64; 3] = std::array::from_fn(|j| at(feedback_v, j));
        for (volts, c) in volts_v.iter_mut().zip(self.volts(time_s, &velocity, &feedback)) {
            *volts += c;
        }
    }

    /// The compensation for three drives of torque constants K_T (N·m/V).
    pub fn with_torque_constants(params: FrictionCompensationParams, torque_constants: [f64; 3]) -> Self {
        let volts = |torques_n_m: [f64; 3]| -> [f64; 4] {
            let mut lanes = [0.0; 4];
            for (j, lane) in lanes.iter_mut().take(3).enumerate() {
                *lane = torques_n_m[j] / torque_constants[j];
            }
            lanes
        };
        FrictionCompensation {
            moving_v: volts(params.moving_torque_n_m),
            at_rest_v: volts(params.at_rest_torque_n_m),
            dither_v: volts(params.dither_torque_n_m),
            params,
        }
    }

    /// Eq 7.7: T_v sgn(θ̇) when moving, T_T sgn(u) near rest (u the feedback
    /// voltage), plus the square-wave dither ±T_h at `time_s`.
    pub fn volts(&self, time_s: f64, velocity_rad_s: &[f64; 3], feedback_v: &[f64; 3]) -> [f64; 3] {
        self.volts_in::<Portable>(time_s, velocity_rad_s, feedback_v)
    }

    /// [`FrictionCompensation::volts`] in the lanes `V` of the running variant
    /// (module [`crate::simd`]), the joints side by side: selects, so that the
    /// real-time step has no data-dependent branches.
    #[inline(always)]
    pub(crate) fn volts_in<V: Lanes>(
        &self,
        time_s: f64,
        velocity_rad_s: &[f64; 3],
        feedback_v: &[f64; 3],
    ) -> [f64; 3] {
        let p = &self.params;
        let phase = (time_s * p.dither_frequency_hz).fract();
        let square = if phase < 0.5 { 1.0 } else { -1.0 };
        let lanes = |[a, b, c]: [f64; 3]| V::new([a, b, c, 0.0]);
        let (velocity, feedback) = (lanes(*velocity_rad_s), lanes(*feedback_v));
        let at_rest = feedback.where_nonzero(V::load(&self.at_rest_v).mul(feedback.sign()));
        let coulomb = velocity.abs().select_ge(
            V::splat(p.velocity_threshold_rad_s),
            V::load(&self.moving_v).mul(velocity.sign()),
            at_rest,
        );
        let [a, b, c, _] = coulomb
            .add(V::splat(square).mul(V::load(&self.dither_v)))
            .to_array();
        [a, b, c]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::{dynamics, robots};

    /// Balancing voltages times K_T equal the model's gravity torques on the
    /// undeflected arm (∂V/∂θ at δ = 0).
    #[test]
    fn gravity_compensation_balances_the_model() {
        let model = robots::thesis();
        let g = GravityCompensation::new(&model);
        for theta in [[0.0, 0.0, 0.0], [0.5, 0.9, -0.7], [-1.0, -0.3, 1.2]] {
            let q = [theta[0], theta[1], theta[2], 0.0, 0.0, 0.0, 0.0];
            let t = dynamics::terms(&model, &q, &[0.0; 7]);
            let v = g.volts(&theta);
            for j in 0..3 {
                let torque = v[j] * model.joints[j].torque_constant_n_m_per_v;
                approx::assert_abs_diff_eq!(torque, t.potential_gradient[j], epsilon = 1e-11);
            }
        }
    }

    #[test]
    fn friction_compensation_follows_eq_7_7() {
        let model = robots::thesis();
        let mut params = FrictionCompensationParams::thesis();
        params.dither_torque_n_m = [0.0; 3];
        let f = FrictionCompensation::new(params, &model);
        let kt = model.joints[0].torque_constant_n_m_per_v;
        // Moving: T_v in the direction of motion, whatever the feedback says.
        let v = f.volts(0.0, &[-0.2, 0.0, 0.0], &[1.0, 0.0, 0.0]);
        approx::assert_abs_diff_eq!(v[0], -11.22 / kt, epsilon = 1e-15);
        // Near rest: T_T in the direction of the control action.
        let v = f.volts(0.0, &[0.01, 0.0, 0.0], &[-0.3, 0.0, 0.0]);
        approx::assert_abs_diff_eq!(v[0], -7.95 / kt, epsilon = 1e-15);
    }

    #[test]
    fn dither_is_a_100_hz_square_wave() {
        let model = robots::thesis();
        let f = FrictionCompensation::new(FrictionCompensationParams::thesis(), &model);
        let kt = model.joints[2].torque_constant_n_m_per_v;
        let at = |t: f64| f.volts(t, &[0.0; 3], &[0.0; 3])[2] * kt;
        approx::assert_abs_diff_eq!(at(0.001), 7.71, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(at(0.006), -7.71, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(at(0.011), 7.71, epsilon = 1e-12);
    }
}
