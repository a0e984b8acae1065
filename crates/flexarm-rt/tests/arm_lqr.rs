//! The LQR of any arm (flexarm_control::arm_lqr) in closed loop with the
//! simulated arm it was designed on: from an offset of the design posture it
//! brings the arm back and comes to rest, and its Kalman filter, fed the
//! encoders only, ends up knowing every coordinate, flexible ones included.

mod common;

use flexarm_control::arm_lqr::{ArmLqr, ArmLqrConfig};
use flexarm_model::arm::ArmModel;
use flexarm_model::flexible_robot::compile_flexible;
use flexarm_model::robots;
use flexarm_model::trajectory::JointReference;
use flexarm_sim::plant::PlantState;
use std::sync::Arc;

/// Regulates `name` at `design_deg` from rest `offset_deg` away (friction
/// off) for `duration_s`; returns the final true state and the controller's
/// estimate.
fn regulate(name: &str, design_deg: &[f64], offset_deg: f64, duration_s: f64) -> (PlantState, Vec<f64>) {
    let arm = ideal_encoders(name);
    let design: Vec<f64> = design_deg.iter().map(|d| d.to_radians()).collect();
    let mut lqr = ArmLqr::new(ArmLqrConfig::bryson(&*arm, design.clone()), arm.clone()).unwrap();
    let start: Vec<f64> = design.iter().map(|d| d + offset_deg.to_radians()).collect();
    let reference = JointReference::at_rest(&design);
    let state = common::state_after_holding(&arm, &mut lqr, &start, &reference, duration_s);
    (state, lqr.estimate().to_vec())
}

/// The embedded arm `name` with encoders that do not quantise: a quantised
/// encoder keeps a high-gain loop dithering by a few counts, which would
/// blur "comes to rest".
fn ideal_encoders(name: &str) -> Arc<dyn ArmModel> {
    let mut spec = robots::embedded_flexible_spec(name).unwrap();
    for actuator in &mut spec.actuators {
        actuator.encoder_resolution_deg = 0.0;
    }
    Arc::new(compile_flexible(&spec).unwrap())
}

fn check(name: &str, design_deg: &[f64]) {
    let (state, estimate) = regulate(name, design_deg, 2.0, 4.0);
    let n = state.q.len();
    for j in 0..design_deg.len() {
        let error = state.q[j] - design_deg[j].to_radians();
        assert!(
            error.abs() < 2e-3,
            "{name}: joint {j} {error} rad from the design posture"
        );
    }
    assert!(
        state.qd.iter().all(|v| v.abs() < 1e-3),
        "{name}: not at rest {:?}",
        state.qd
    );
    // The estimate of every coordinate, a priori one sample ahead: at rest
    // the state does not move in a sample.
    for i in 0..n {
        let truth = state.q[i];
        approx::assert_abs_diff_eq!(estimate[n + i], truth, epsilon = 1e-4);
        approx::assert_abs_diff_eq!(estimate[i], state.qd[i], epsilon = 1e-3);
    }
}

#[test]
fn lqr_brings_the_high_order_thesis_arm_back_and_knows_its_state() {
    check("thesis-high-order", &[40.0, 50.0, -40.0]);
}

#[test]
fn lqr_brings_a_two_joint_arm_back_and_knows_its_state() {
    check("planar-two-link", &[20.0, 30.0]);
}

/// The gain-scheduled LQR of any arm switches designs as the arm moves
/// (a 1.5° grid around the posture, starting 2° off it, so it begins on
/// another grid point's design) and, once at rest on a grid point, knows
/// every coordinate as the fixed one does.
#[test]
fn scheduled_lqr_switches_designs_and_knows_the_state_at_rest() {
    use flexarm_control::arm_lqr::ArmLqrDesigns;
    use flexarm_control::gain_schedule::AngleGrid;
    let arm = ideal_encoders("thesis-high-order");
    let posture: Vec<f64> = [40.0f64, 50.0, -40.0].iter().map(|d| d.to_radians()).collect();
    let config = ArmLqrConfig::bryson(&*arm, posture.clone());
    let step = 1.5f64.to_radians();
    let grid = |centre: f64| AngleGrid {
        start_rad: centre - 2.0 * step,
        step_rad: step,
        points: 5,
    };
    let designs = ArmLqrDesigns::scheduled(&config, &*arm, grid(posture[1]), grid(posture[2])).unwrap();
    assert_eq!(designs.points.len(), 25);
    let mut lqr = ArmLqr::with_designs(config, arm.clone(), Arc::new(designs)).unwrap();
    let start: Vec<f64> = posture.iter().map(|d| d + 2f64.to_radians()).collect();
    let reference = JointReference::at_rest(&posture);
    let state = common::state_after_holding(&arm, &mut lqr, &start, &reference, 4.0);
    let n = state.q.len();
    for j in 0..3 {
        assert!(
            (state.q[j] - posture[j]).abs() < 2e-3,
            "joint {j}: {}",
            state.q[j]
        );
    }
    for i in 0..n {
        approx::assert_abs_diff_eq!(lqr.estimate()[n + i], state.q[i], epsilon = 1e-4);
    }
}
