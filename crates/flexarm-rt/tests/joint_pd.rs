//! The joint PD of any arm (flexarm_control::joint_pd) in closed loop with
//! simulated arms that are not the thesis layout: the signals of the loop,
//! the controller and the simulated arm sized by the arm.

mod common;

use flexarm_control::Controller;
use flexarm_control::joint_pd::{ArmGravity, JointPd};
use flexarm_control::pd::{PdConfig, PdGains};
use flexarm_model::arm::ArmModel;
use flexarm_model::dynamics::Damping;
use flexarm_model::robots;
use flexarm_model::trajectory::{STANDARD_END_DEG, Trajectory};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sim::{RunConfig, RunLog, SimError};
use std::sync::Arc;

fn arm(name: &str) -> Arc<dyn ArmModel> {
    robots::embedded_arm(name).unwrap().unwrap()
}

fn pd(kp: &[f64], kd: &[f64], period_s: f64, gravity_compensation: bool, arm: Arc<dyn ArmModel>) -> JointPd {
    let config = PdConfig {
        name: "pd".into(),
        gains: PdGains {
            proportional_v_per_rad: kp.to_vec(),
            derivative_v_s_per_rad: kd.to_vec(),
            derivative_filter_s: 0.01,
        },
        sample_period_s: period_s,
        gravity_compensation,
        friction_compensation: None,
    };
    JointPd::new(config, arm).unwrap()
}

fn run(
    arm: &Arc<dyn ArmModel>,
    controller: &mut dyn Controller,
    trajectory: Trajectory,
    duration_s: f64,
) -> RunLog {
    let config = RunConfig {
        duration_s,
        log_period_s: 1e-2,
        initial_state: PlantState::at_rest(&**arm, trajectory.initial_angles_rad()),
        trajectory: trajectory.into(),
        shaping: Default::default(),
        impulse: None,
        accelerometers: None,
    };
    let options = PlantOptions {
        joint_friction: false,
        ..PlantOptions::default()
    };
    let plant = Plant::new(arm.clone(), Integrator::default(), options);
    flexarm_rt::simulation::run(plant, controller, &config, &mut |_| {}).unwrap()
}

/// A two-joint planar arm (vertical axes, so gravity does no work; ideal
/// actuators without friction) steps both joints under PD and comes to rest
/// on the reference: the loop is type 1 and nothing else acts on it, so the
/// steady-state error vanishes; the logged rows are sized by the arm.
#[test]
fn a_two_joint_arm_under_pd_comes_to_rest_on_its_reference() {
    let arm = arm("planar-two-link");
    let mut controller = pd(&[20.0, 10.0], &[4.0, 1.5], 1e-3, true, arm.clone());
    let trajectory = Trajectory::hold([0.0, 0.0]).then_step([0.5, -0.5], 1.0).unwrap();
    let log = run(&arm, &mut controller, trajectory, 8.0);
    let last = log.rows.last().unwrap();
    assert_eq!(last.joint_angles_rad.len(), 2);
    assert_eq!((last.voltages_v.len(), last.deflections_m.len()), (2, 4));
    assert_eq!(log.sensed_links, [1, 2]);
    for j in 0..2 {
        let error = last.reference_rad[j] - last.joint_angles_rad[j];
        assert!(error.abs() < 1e-4, "joint {j}: error {error} rad at the end");
        assert!(last.joint_velocities_rad_s[j].abs() < 1e-3);
    }
}

/// A controller for three joints on a two-joint arm is refused before the
/// run, naming both sizes.
#[test]
fn a_controller_of_another_size_is_refused() {
    let (two, three) = (arm("planar-two-link"), arm("thesis-high-order"));
    let mut controller = pd(&[1.0; 3], &[0.1; 3], 1e-3, false, three);
    let config = RunConfig {
        duration_s: 1.0,
        log_period_s: 1e-2,
        initial_state: PlantState::at_rest(&*two, &[0.0, 0.0]),
        trajectory: Trajectory::hold([0.0, 0.0]).into(),
        shaping: Default::default(),
        impulse: None,
        accelerometers: None,
    };
    let plant = Plant::new(two, Integrator::default(), PlantOptions::default());
    let err = flexarm_rt::simulation::run(plant, &mut controller, &config, &mut |_| {}).unwrap_err();
    assert!(matches!(err, SimError::SignalSizes(_)), "{err}");
    assert!(err.to_string().contains("drives 3 joints"), "{err}");
}

/// Statics at the end of a hold on the high-order thesis arm (joint
/// flexibility, bending and torsion; friction off): the PD's torque
/// K_T k_p e balances what the arm needs to stay where it is, ∂V/∂q at each
/// drive coordinate of the final state. Without compensation e carries the
/// whole gravity load; with it, only what the undeformed-arm torques
/// (∂V/∂θ at the measured angles) leave out.
#[test]
fn at_rest_the_pd_torque_balances_the_arms_statics() {
    let arm = arm("thesis-high-order");
    let hold = Trajectory::hold(STANDARD_END_DEG.map(f64::to_radians));
    let (kp, kd) = ([5.0, 10.0, 8.0], [4.0, 8.0, 6.0]);
    let mut errors = Vec::new();
    for compensated in [false, true] {
        let mut controller = pd(&kp, &kd, 1e-3, compensated, arm.clone());
        let state = common::state_after_holding(
            &arm,
            &mut controller,
            hold.initial_angles_rad(),
            &hold.sample(0.0),
            10.0,
        );
        // At rest to within the dither that one encoder count (6.3 µrad) of
        // feedback keeps up: ~1e-5 rad at the 10 Hz forearm mode.
        assert!(
            state.qd.iter().all(|v| v.abs() < 1e-3),
            "not at rest: {:?}",
            state.qd
        );
        let residual_rate = state.qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut data = arm.new_data();
        let n = arm.dims().coordinates;
        let none = Damping {
            viscous: false,
            structural: false,
        };
        arm.mass_and_forces(&mut data, &state.q, &vec![0.0; n], &[0.0; 3], none);
        let theta_motor: Vec<f64> = (0..3).map(|j| state.q[arm.drive_coordinate(j)]).collect();
        let mut rigid = [0.0; 3];
        if compensated {
            ArmGravity::new(arm.clone()).torques_n_m(&theta_motor, &mut rigid);
        }
        let mut joint_errors = [0.0; 3];
        for j in 0..3 {
            let kt = arm.joints()[j].torque_constant_n_m_per_v;
            let error = hold.initial_angles_rad()[j] - theta_motor[j];
            let needed = -data.force[arm.drive_coordinate(j)];
            // Tolerance: what the dither adds, the derivative term
            // K_T k_d |q̇| at the largest residual rate and 0.05 N·m for its
            // inertia forces and half a count of quantisation.
            let slack = kt * kd[j] * residual_rate + 0.05;
            approx::assert_abs_diff_eq!(kt * kp[j] * error + rigid[j], needed, epsilon = slack);
            joint_errors[j] = error;
        }
        errors.push(joint_errors);
    }
    // The shoulder carries most of the load; compensation removes nearly all of it.
    assert!(errors[0][1].abs() > 1e-2, "{errors:?}");
    assert!(errors[1][1].abs() < 0.1 * errors[0][1].abs(), "{errors:?}");
}

/// An arm with one sensed link has two accelerometer channels: at rest they
/// read nothing (the band-pass has settled on gravity and bias), and a tip
/// impulse shows in them; the readings are logged per channel.
#[test]
fn a_one_link_arm_has_two_accelerometer_channels() {
    use flexarm_sim::sensors::AccelerometerConfig;
    use flexarm_sim::sim::TipImpulse;
    let arm = arm("single-link-hub");
    assert_eq!(arm.dims().tip_channels, 2);
    let mut controller = pd(&[5.0], &[1.0], 1e-3, true, arm.clone());
    let hold = Trajectory::hold([0.3]);
    let quiet = AccelerometerConfig {
        noise_std_m_s2: 0.0,
        ..AccelerometerConfig::default()
    };
    let config = RunConfig {
        duration_s: 2.0,
        log_period_s: 1e-2,
        initial_state: PlantState::at_rest(&*arm, hold.initial_angles_rad()),
        trajectory: hold.into(),
        shaping: Default::default(),
        impulse: Some(TipImpulse {
            time_s: 1.0,
            impulse_n_s: [0.05, 0.05],
        }),
        accelerometers: Some(quiet),
    };
    let plant = Plant::new(arm.clone(), Integrator::default(), PlantOptions::default());
    let log = flexarm_rt::simulation::run(plant, &mut controller, &config, &mut |_| {}).unwrap();
    let (before, after): (Vec<_>, Vec<_>) = log.rows.iter().partition(|r| r.time_s < 1.0);
    assert!(before.iter().all(|r| r.tip_accelerations_m_s2.len() == 2));
    let largest = |rows: &[&flexarm_sim::sim::LogRow]| {
        rows.iter()
            .flat_map(|r| r.tip_accelerations_m_s2.iter())
            .fold(0.0f64, |m, a| m.max(a.abs()))
    };
    assert!(largest(&before) < 1e-9, "{}", largest(&before));
    assert!(largest(&after) > 1e-2, "{}", largest(&after));
}
