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
/// off) for `duration_s`; returns the final true state, the controller's
/// estimate and the design's q0.
fn regulate(
    name: &str,
    design_deg: &[f64],
    offset_deg: f64,
    duration_s: f64,
) -> (PlantState, Vec<f64>, Vec<f64>) {
    let arm = ideal_encoders(name);
    let design: Vec<f64> = design_deg.iter().map(|d| d.to_radians()).collect();
    let mut lqr = ArmLqr::new(ArmLqrConfig::bryson(&*arm, design.clone()), arm.clone()).unwrap();
    let start: Vec<f64> = design.iter().map(|d| d + offset_deg.to_radians()).collect();
    let reference = JointReference::at_rest(&design);
    let state = common::state_after_holding(&arm, &mut lqr, &start, &reference, duration_s);
    let q0 = lqr.design().linear.q0.clone();
    (state, lqr.estimate().to_vec(), q0)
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
    let (state, estimate, q0) = regulate(name, design_deg, 2.0, 4.0);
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
        let truth = state.q[i] - q0[i];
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
