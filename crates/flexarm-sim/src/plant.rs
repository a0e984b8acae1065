//! The simulated arm: the model of Chapter 6 with the amplifier saturation of
//! eq 4.10, joint viscous damping and Coulomb friction with stiction (Table 5.7),
//! and stiffness-proportional structural damping (eq 4.11), integrated in time.
//!
//! Friction is the event-driven stick-slip model of docs/conventions.md §5:
//! a stuck joint is held exactly (q̈_i = 0, its friction torque is whatever
//! holds it) until the torque needed exceeds the breakaway torque; a sliding
//! joint feels −F_c·sign(direction) until its velocity reaches zero inside a
//! step, when it sticks. Mode changes happen only between integrator steps, so
//! the right-hand side is smooth inside every step and nothing chatters.

use crate::integrate::{DormandPrince, IntegrationError, Tolerances, rk4_step};
use flexarm_model::dynamics::{self, Damping, Matrix7, Vector7};
use flexarm_model::kinematics::DOF;
use flexarm_model::model::Model;

/// Friction state of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointMotion {
    /// Held by static friction; its velocity is exactly zero.
    Stuck,
    /// Moving; +1 or −1 is the direction of motion the friction opposes.
    Sliding { direction: f64 },
}

/// The mutable state of the simulated arm (generalised coordinates of eq 6.26).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    pub time_s: f64,
    /// q = [θ1, θ2, θ3 (rad), δ2y, δ2z, δ3y, δ3z (m)].
    pub q: [f64; DOF],
    /// q̇ in rad/s and m/s.
    pub qd: [f64; DOF],
    pub joints: [JointMotion; 3],
}

impl PlantState {
    /// At rest with the joints stuck at `theta` and the links at their static
    /// deflection under gravity (or straight if that cannot be solved).
    pub fn at_rest(model: &Model, theta: [f64; 3]) -> Self {
        let delta = dynamics::static_deflection(model, &theta).unwrap_or([0.0; 4]);
        PlantState {
            time_s: 0.0,
            q: [
                theta[0], theta[1], theta[2], delta[0], delta[1], delta[2], delta[3],
            ],
            qd: [0.0; DOF],
            joints: [JointMotion::Stuck; 3],
        }
    }
}

/// Which integrator advances the plant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Classical RK4 at a fixed step (s); the default, 0.1 ms.
    Rk4 { step_s: f64 },
    /// Adaptive Dormand-Prince 5(4).
    DormandPrince(Tolerances),
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Rk4 { step_s: 1e-4 }
    }
}

/// The integrator as a run used it, for records (summary files).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum IntegratorUsed {
    Rk4 {
        /// The longest step taken: the requested one, cut to the plant's
        /// advance between two samples when that is shorter.
        step_s: f64,
        requested_step_s: f64,
    },
    Dopri5 {
        relative_tolerance: f64,
        absolute_tolerance: f64,
        /// Also at most the plant's advance between two samples.
        max_step_s: f64,
        min_step_s: f64,
    },
}

impl Integrator {
    /// What a run that advances the plant `chunk_s` at a time used.
    pub fn as_used(&self, chunk_s: f64) -> IntegratorUsed {
        match *self {
            Integrator::Rk4 { step_s } => IntegratorUsed::Rk4 {
                step_s: step_s.min(chunk_s),
                requested_step_s: step_s,
            },
            Integrator::DormandPrince(t) => IntegratorUsed::Dopri5 {
                relative_tolerance: t.relative,
                absolute_tolerance: t.absolute,
                max_step_s: t.max_step_s.min(chunk_s),
                min_step_s: t.min_step_s,
            },
        }
    }
}

/// Switches for the dissipative and driving terms (all on for a real arm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantOptions {
    pub joint_friction: bool,
    pub viscous_damping: bool,
    pub structural_damping: bool,
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            joint_friction: true,
            viscous_damping: true,
            structural_damping: true,
        }
    }
}

/// The simulated arm: an immutable model plus how to integrate it.
#[derive(Debug, Clone)]
pub struct Plant {
    pub model: Model,
    pub options: PlantOptions,
    integrator: Integrator,
    adaptive: DormandPrince,
    /// Integrator steps taken since construction, against
    /// [`flexarm_model::bounds::MAX_INTEGRATOR_STEPS`]: the adaptive integrator's step
    /// count is known only as it runs.
    steps_taken: f64,
}

type State = [f64; 2 * DOF];

impl Plant {
    pub fn new(model: Model, integrator: Integrator, options: PlantOptions) -> Self {
        let tolerances = match integrator {
            Integrator::DormandPrince(t) => t,
            Integrator::Rk4 { .. } => Tolerances::default(),
        };
        Plant {
            model,
            options,
            integrator,
            adaptive: DormandPrince::new(tolerances),
            steps_taken: 0.0,
        }
    }

    /// How the plant is integrated.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Advances `state` by `duration_s` with the amplifier voltages held (ZOH).
    pub fn advance(
        &mut self,
        state: &mut PlantState,
        volts: &[f64; 3],
        duration_s: f64,
    ) -> Result<(), IntegrationError> {
        let torque = self.model.joint_torques(volts);
        let t_end = state.time_s + duration_s;
        let mut x: State = pack(state);
        while state.time_s < t_end - 1e-12 {
            let k1 = self.start_step(state, &mut x, &torque)?;
            let joints = state.joints;
            let mut f = |_t: f64, x: &State| self.derivative(x, &torque, joints).0;
            let (t_new, x_new) = match self.integrator {
                Integrator::Rk4 { step_s } => {
                    let h = step_s.min(t_end - state.time_s);
                    (state.time_s + h, rk4_step(&mut f, state.time_s, &x, &k1, h))
                }
                Integrator::DormandPrince(_) => {
                    let mut dp = self.adaptive.clone();
                    let r = dp.step(&mut f, state.time_s, &x, &k1, t_end)?;
                    self.adaptive = dp;
                    r
                }
            };
            if x_new.iter().any(|v| !v.is_finite()) {
                return Err(IntegrationError::NonFinite { time_s: state.time_s });
            }
            if t_new <= state.time_s {
                return Err(IntegrationError::NoProgress { time_s: state.time_s });
            }
            self.steps_taken += 1.0;
            if self.steps_taken > flexarm_model::bounds::MAX_INTEGRATOR_STEPS {
                return Err(IntegrationError::TooManySteps {
                    time_s: state.time_s,
                    limit: flexarm_model::bounds::MAX_INTEGRATOR_STEPS,
                });
            }
            x = x_new;
            state.time_s = t_new;
            self.finish_step(state, &mut x);
        }
        unpack(&x, state);
        Ok(())
    }

    /// Checks stuck joints for breakaway at the start of a step and returns
    /// k1 = f(x) for the friction modes that then hold.
    fn start_step(
        &self,
        state: &mut PlantState,
        x: &mut State,
        torque: &[f64; 3],
    ) -> Result<State, IntegrationError> {
        loop {
            let (dx, lock_torque) = self.derivative(x, torque, state.joints);
            if dx.iter().any(|v| !v.is_finite()) {
                return Err(IntegrationError::NonFinite { time_s: state.time_s });
            }
            // Release the joint that exceeds its breakaway torque by the most.
            let worst = (0..3)
                .filter(|&i| state.joints[i] == JointMotion::Stuck)
                .map(|i| (i, lock_torque[i].abs() - self.model.joints[i].stiction_n_m))
                .filter(|(_, excess)| *excess > 0.0)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match worst {
                Some((i, _)) => {
                    // The lock pushes against the motion it prevents.
                    state.joints[i] = JointMotion::Sliding {
                        direction: -lock_torque[i].signum(),
                    };
                }
                None => return Ok(dx),
            }
        }
    }

    /// After a step: a sliding joint whose velocity reached zero sticks.
    fn finish_step(&self, state: &mut PlantState, x: &mut State) {
        if !self.options.joint_friction {
            return;
        }
        for i in 0..3 {
            if let JointMotion::Sliding { direction } = state.joints[i]
                && x[DOF + i] * direction <= 0.0
            {
                x[DOF + i] = 0.0;
                state.joints[i] = JointMotion::Stuck;
            }
        }
    }

    /// Forward dynamics: q̈ (rad/s², m/s²) at `state` under `volts`, with every
    /// term of the plant (saturation, damping, the state's friction modes).
    pub fn accelerations(&self, state: &PlantState, volts: &[f64; 3]) -> [f64; DOF] {
        let (dx, _) = self.derivative(&pack(state), &self.model.joint_torques(volts), state.joints);
        std::array::from_fn(|i| dx[DOF + i])
    }

    /// x' for x = [q; q̇] with the friction modes fixed; also the torque each
    /// stuck joint's static friction supplies.
    fn derivative(&self, x: &State, torque: &[f64; 3], joints: [JointMotion; 3]) -> (State, [f64; 3]) {
        let q: [f64; DOF] = std::array::from_fn(|i| x[i]);
        let qd: [f64; DOF] = std::array::from_fn(|i| x[DOF + i]);
        let t = dynamics::terms(&self.model, &q, &qd);
        let damping = Damping {
            viscous: self.options.viscous_damping,
            structural: self.options.structural_damping,
        };
        let mut force = dynamics::applied_forces(&self.model, &t, &qd, torque, damping);
        let mut locked = [false; 3];
        if self.options.joint_friction {
            for i in 0..3 {
                match joints[i] {
                    JointMotion::Stuck => locked[i] = true,
                    JointMotion::Sliding { direction } => {
                        force[i] -= self.model.joints[i].coulomb_friction_n_m * direction
                    }
                }
            }
        }
        let Some((qdd, lock_torque)) = dynamics::solve_accelerations(&t.mass_matrix, &force, locked) else {
            return ([f64::NAN; 2 * DOF], [0.0; 3]);
        };
        let mut dx = [0.0; 2 * DOF];
        dx[..DOF].copy_from_slice(&qd);
        dx[DOF..].copy_from_slice(&qdd);
        (dx, lock_torque)
    }

    /// Applies an impulse (N·s) at the tip mass along the undeformed forearm's
    /// y (vertical plane) and z (out of plane) axes: Δq̇ = D⁻¹ Jᵀ P. Joints set in
    /// motion start sliding.
    pub fn apply_tip_impulse(&self, state: &mut PlantState, impulse_n_s: [f64; 2]) {
        let k = flexarm_model::kinematics::evaluate(&self.model, &state.q, &state.qd);
        let (s3, c3) = state.q[2].sin_cos();
        // Forearm y and z axes in F2: columns of R23.
        let p_f2 = [-s3 * impulse_n_s[0], c3 * impulse_n_s[0], impulse_n_s[1]];
        let generalized = Vector7::from_fn(|j, _| flexarm_model::kinematics::dot(k.tip.jacobian[j], p_f2));
        let d = Matrix7::from(dynamics::mass_matrix(&self.model, &state.q));
        if let Some(dq) = d.cholesky().map(|c| c.solve(&generalized)) {
            for i in 0..DOF {
                state.qd[i] += dq[i];
            }
            for i in 0..3 {
                if state.qd[i] != 0.0 {
                    state.joints[i] = JointMotion::Sliding {
                        direction: state.qd[i].signum(),
                    };
                }
            }
        }
    }
}

fn pack(state: &PlantState) -> State {
    let mut x = [0.0; 2 * DOF];
    x[..DOF].copy_from_slice(&state.q);
    x[DOF..].copy_from_slice(&state.qd);
    x
}

fn unpack(x: &State, state: &mut PlantState) {
    state.q.copy_from_slice(&x[..DOF]);
    state.qd.copy_from_slice(&x[DOF..]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;

    /// Total mechanical energy T + V of a state.
    fn energy(model: &Model, s: &PlantState) -> f64 {
        dynamics::kinetic_energy(model, &s.q, &s.qd) + dynamics::potential_energy(model, &s.q)
    }

    fn conservative(integrator: Integrator) -> (Plant, PlantState) {
        let model = robots::thesis();
        let options = PlantOptions {
            joint_friction: false,
            viscous_damping: false,
            structural_damping: false,
        };
        let plant = Plant::new(model, integrator, options);
        let mut state = PlantState::at_rest(&plant.model, [0.2, 0.6, -0.5]);
        state.q[3] += 0.02;
        state.q[6] -= 0.015;
        state.qd = [0.5, -0.4, 0.8, 0.0, 0.1, -0.2, 0.0];
        state.joints = [JointMotion::Sliding { direction: 1.0 }; 3];
        (plant, state)
    }

    /// With damping, friction and input off the arm is a Lagrangian system:
    /// its energy is constant (adaptive integrator, 10 s).
    #[test]
    fn energy_is_conserved_without_dissipation() {
        let tol = Tolerances {
            relative: 1e-12,
            absolute: 1e-14,
            ..Default::default()
        };
        let (mut plant, mut state) = conservative(Integrator::DormandPrince(tol));
        let e0 = energy(&plant.model, &state);
        let kinetic0 = dynamics::kinetic_energy(&plant.model, &state.q, &state.qd);
        let mut max_drift: f64 = 0.0;
        for _ in 0..100 {
            plant.advance(&mut state, &[0.0; 3], 0.1).unwrap();
            max_drift = max_drift.max((energy(&plant.model, &state) - e0).abs());
        }
        assert!((state.time_s - 10.0).abs() < 1e-9);
        // Relative to the energy that moves (the kinetic energy given).
        assert!(max_drift / kinetic0 < 1e-8, "drift {:e}", max_drift / kinetic0);
        // The arm did move.
        assert!((state.q[0] - 0.2).abs() > 0.1);
    }

    /// RK4 at the default 0.1 ms agrees with the adaptive solution.
    #[test]
    fn rk4_agrees_with_dormand_prince() {
        let tol = Tolerances {
            relative: 1e-11,
            absolute: 1e-13,
            ..Default::default()
        };
        let (mut reference, mut a) = conservative(Integrator::DormandPrince(tol));
        let (mut rk4, mut b) = conservative(Integrator::default());
        reference.advance(&mut a, &[0.3, 0.0, -0.2], 1.0).unwrap();
        rk4.advance(&mut b, &[0.3, 0.0, -0.2], 1.0).unwrap();
        for i in 0..DOF {
            approx::assert_abs_diff_eq!(a.q[i], b.q[i], epsilon = 1e-9);
        }
    }

    /// A joint held by a torque below its breakaway stays exactly where it is;
    /// above it the joint slides and then sticks again once the torque is removed.
    #[test]
    fn stiction_holds_below_breakaway_and_releases_above() {
        let model = robots::thesis();
        let mut plant = Plant::new(model.clone(), Integrator::default(), PlantOptions::default());
        // Base joint: no gravity torque, so the applied torque meets friction alone.
        let mut state = PlantState::at_rest(&model, [0.0, 0.0, 0.0]);
        // Hold the shoulder and elbow against gravity with the exact static torque.
        let t = dynamics::terms(&model, &state.q, &[0.0; DOF]);
        let hold = |i: usize| t.potential_gradient[i] / model.joints[i].torque_constant_n_m_per_v;
        let below = 0.9 * model.joints[0].stiction_n_m / model.joints[0].torque_constant_n_m_per_v;
        plant
            .advance(&mut state, &[below, hold(1), hold(2)], 0.5)
            .unwrap();
        assert_eq!(state.q[0], 0.0);
        assert_eq!(state.joints[0], JointMotion::Stuck);

        let above = 1.5 * model.joints[0].stiction_n_m / model.joints[0].torque_constant_n_m_per_v;
        plant
            .advance(&mut state, &[above, hold(1), hold(2)], 0.5)
            .unwrap();
        assert!(state.q[0] > 1e-3, "base moved {}", state.q[0]);
        plant.advance(&mut state, &[0.0, hold(1), hold(2)], 2.0).unwrap();
        assert_eq!(state.joints[0], JointMotion::Stuck);
        assert_eq!(state.qd[0], 0.0);
    }

    /// A joint coasting against Coulomb friction alone decelerates at F_c/I
    /// and stops at v²I/(2F_c), the closed-form single-joint result.
    #[test]
    fn coulomb_friction_stops_a_coasting_joint_at_the_closed_form_distance() {
        let model = robots::thesis();
        let options = PlantOptions {
            joint_friction: true,
            viscous_damping: false,
            structural_damping: false,
        };
        let mut plant = Plant::new(model.clone(), Integrator::default(), options);
        // Arm straight up: the base sees only the joint inertia and the masses on its axis.
        let mut state = PlantState::at_rest(&model, [0.0, std::f64::consts::FRAC_PI_2, 0.0]);
        let v0 = 0.3;
        state.qd[0] = v0;
        state.joints[0] = JointMotion::Sliding { direction: 1.0 };
        let t = dynamics::terms(&model, &state.q, &state.qd);
        let inertia = t.mass_matrix[0][0];
        let hold = |i: usize| t.potential_gradient[i] / model.joints[i].torque_constant_n_m_per_v;
        plant.advance(&mut state, &[0.0, hold(1), hold(2)], 1.0).unwrap();
        let expected = v0 * v0 * inertia / (2.0 * model.joints[0].coulomb_friction_n_m);
        assert_eq!(state.joints[0], JointMotion::Stuck);
        approx::assert_abs_diff_eq!(state.q[0], expected, epsilon = 1e-6);
    }
}
