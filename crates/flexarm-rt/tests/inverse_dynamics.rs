//! Adaptive inverse dynamics (Chapter 10) in closed loop with the simulated arm.

use flexarm_control::Controller;
use flexarm_control::gain_schedule::ScheduleLookup;
use flexarm_control::gain_schedule::{AngleGrid, GainSchedule, ScheduleDesign};
use flexarm_control::inverse_dynamics::*;
use flexarm_control::pd::{PdConfig, PdController};
use flexarm_model::dynamics;
use flexarm_model::robots;
use flexarm_model::trajectory::{STANDARD_START_DEG, standard_manoeuvre};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::{RunConfig, RunLog};
use std::sync::{Arc, OnceLock};

/// Simulated time of the tracking runs: the 1 s manoeuvre and 2 s of settling.
const RUN_S: f64 = 3.0;

/// A 2 ms schedule over the standard manoeuvre's range (shoulder 50°-90°,
/// elbow −40°-0°), coarser than the thesis' 0.1 rad to keep the tests quick.
fn schedule() -> Arc<ScheduleLookup> {
    static SCHEDULE: OnceLock<Arc<ScheduleLookup>> = OnceLock::new();
    SCHEDULE
        .get_or_init(|| {
            let model = robots::thesis();
            let design = ScheduleDesign {
                sample_time_s: 2e-3,
                shoulder: AngleGrid::covering(0.8, 1.6, 0.2),
                elbow: AngleGrid::covering(-0.8, 0.0, 0.2),
                ..ScheduleDesign::thesis(&model)
            };
            Arc::new(ScheduleLookup::from(
                &GainSchedule::build(&model, &design).unwrap(),
            ))
        })
        .clone()
}

/// The standard manoeuvre (§11.3.1) on a plant carrying `payload_delta_kg`
/// more than the nominal model, tip accelerometers on.
fn run(controller: &mut dyn Controller, payload_delta_kg: f64, options: PlantOptions) -> RunLog {
    let plant_model = robots::thesis().with_payload_delta(payload_delta_kg).unwrap();
    let start = STANDARD_START_DEG.map(f64::to_radians);
    let config = RunConfig {
        duration_s: RUN_S,
        log_period_s: 2e-3,
        initial_state: PlantState::at_rest(&plant_model, &start),
        trajectory: standard_manoeuvre().into(),
        shaping: Default::default(),
        impulse: None,
        accelerometers: Some(AccelerometerConfig::default()),
    };
    let plant = Plant::new(Arc::new(plant_model), Integrator::default(), options);
    flexarm_rt::simulation::run(plant, controller, &config, &mut |_| {}).unwrap()
}

fn inverse_dynamics(config: InverseDynamicsConfig) -> InverseDynamicsController {
    let schedule = config.vibration_regulator.then(schedule);
    InverseDynamicsController::new(config, &robots::thesis(), schedule).unwrap()
}

fn max_joint_error_rad(log: &RunLog) -> [f64; 3] {
    let mut worst = [0.0f64; 3];
    for row in &log.rows {
        for j in 0..3 {
            worst[j] = worst[j].max((row.joint_angles_rad[j] - row.reference_rad[j]).abs());
        }
    }
    worst
}

/// ‖h‖₁ of the error filter e = −p²/(p³ + K_v p² + K_p p + K_I) s that s = 0
/// imposes (module docs), from its impulse response (RK4, 0.1 ms, 60 s).
fn error_filter_l1_norm(kp: f64, kv: f64, ki: f64) -> f64 {
    // x = [z, ż, z̈], e = z̈; the impulse sets z̈(0+) = 1.
    let f = |x: [f64; 3]| [x[1], x[2], -ki * x[0] - kp * x[1] - kv * x[2]];
    let (dt, mut x, mut norm): (f64, [f64; 3], f64) = (1e-4, [0.0, 0.0, 1.0], 0.0);
    let axpy = |x: [f64; 3], k: [f64; 3], h: f64| std::array::from_fn(|i| x[i] + h * k[i]);
    for _ in 0..600_000 {
        norm += x[2].abs() * dt;
        let k1 = f(x);
        let k2 = f(axpy(x, k1, dt / 2.0));
        let k3 = f(axpy(x, k2, dt / 2.0));
        let k4 = f(axpy(x, k3, dt));
        x = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    norm
}

/// With exact parameters and no adaptation, on the arm without joint friction
/// and viscous damping (so the controller's model differs from the plant only
/// by the flexible coupling it leaves out), the tracking error comes from the
/// lag of the estimated velocity. The filter y = (1 − a)/T (1 − z⁻¹)/(1 − a z⁻¹)
/// lags a ramp by t_l = aT/(1 − a) + T/2, so θ̇ is short by δv ≤ t_l |θ̈_d|max.
/// In closed loop D ṡ + (C + K_D) s = (K_D + D K_v) δv (q̈_r sees K_v δv through
/// ė): per joint |s| ≤ (1 + D_max K_v/K_D) δv, and |e| ≤ ‖h‖₁ |s|. Each joint's
/// maximum error must stay below that bound.
#[test]
fn exact_parameters_track_within_the_velocity_lag_bound() {
    let config = InverseDynamicsConfig {
        adaptation_weights: None,
        vibration_regulator: false,
        friction_compensation: None,
        ..InverseDynamicsConfig::thesis()
    };
    let (period, filter) = (config.sample_period_s, config.rate_filter_s);
    let gains = config.outer_loop;
    let k_d = config.sliding_gain_n_m_s_per_rad;
    let mut controller = inverse_dynamics(config);
    let rigid_joints = PlantOptions {
        joint_friction: false,
        viscous_damping: false,
        structural_damping: true,
        gravity: true,
    };
    let log = run(&mut controller, 0.0, rigid_joints);
    let worst = max_joint_error_rad(&log);

    let model = robots::thesis();
    let trajectory = standard_manoeuvre();
    let a = (-period / filter).exp();
    let lag_s = a * period / (1.0 - a) + period / 2.0;
    let mut peak_acceleration = [0.0f64; 3];
    let mut peak_inertia = [0.0f64; 3];
    for k in 0..=1000 {
        let r = trajectory.sample(k as f64 * 1e-3);
        let t = r.angles_rad;
        let d = dynamics::mass_matrix(&model, &[t[0], t[1], t[2], 0.0, 0.0, 0.0, 0.0]);
        for j in 0..3 {
            peak_acceleration[j] = peak_acceleration[j].max(r.accelerations_rad_s2[j].abs());
            peak_inertia[j] = peak_inertia[j].max(d[j][j]);
        }
    }
    for j in 0..3 {
        let (kp, kv, ki) = (
            gains.proportional_per_s2[j],
            gains.derivative_per_s[j],
            gains.integral_per_s3[j],
        );
        let s_bound = (1.0 + peak_inertia[j] * kv / k_d[j]) * lag_s * peak_acceleration[j];
        let bound = error_filter_l1_norm(kp, kv, ki) * s_bound;
        assert!(
            worst[j] < bound,
            "joint {j}: max error {:.3}° above the bound {:.3}°",
            worst[j].to_degrees(),
            bound.to_degrees()
        );
    }
}

/// The composite controller as run on the arm (§10.11: friction compensation,
/// adaptation, scheduled vibration regulator) on the full simulated arm
/// (friction, damping, accelerometer noise) tracks the standard manoeuvre
/// better on every joint than the Table 7.1 PD on the same plant, the thesis'
/// claim for the inverse dynamics (§10.8, §10.10).
#[test]
fn composite_controller_tracks_better_than_the_pd() {
    let mut inv = inverse_dynamics(InverseDynamicsConfig::thesis());
    let inv_error = max_joint_error_rad(&run(&mut inv, 0.0, PlantOptions::default()));
    let mut pd = PdController::new(PdConfig::thesis(), &robots::thesis());
    let pd_error = max_joint_error_rad(&run(&mut pd, 0.0, PlantOptions::default()));
    for j in 0..3 {
        assert!(
            inv_error[j] < pd_error[j],
            "joint {j}: {inv_error:?} vs PD {pd_error:?}"
        );
    }
}

/// With a 0.5 kg heavier payload than the controller's model (§10.11,
/// Figs 10.25-10.29) the composite controller still tracks (better than the
/// PD on the same heavier plant) and the tip-mass estimate moves toward the
/// plant's m3 (V = ½ sᵀ D s + ½ ãᵀ Γ ã decreasing pulls â toward a).
#[test]
fn wrong_payload_is_tracked_and_its_estimate_moves_toward_the_truth() {
    let delta = 0.5;
    let nominal = robots::thesis();
    let truth = regressor::parameters(&nominal.with_payload_delta(delta).unwrap())[4];
    let initial = regressor::parameters(&nominal)[4];
    let mut inv = inverse_dynamics(InverseDynamicsConfig::thesis());
    let inv_error = max_joint_error_rad(&run(&mut inv, delta, PlantOptions::default()));
    let estimate = inv.parameter_estimates()[4];
    assert!(
        (estimate - truth).abs() < (initial - truth).abs() && estimate > initial,
        "m3: {initial} → {estimate} kg, plant {truth} kg"
    );
    let mut pd = PdController::new(PdConfig::thesis(), &nominal);
    let pd_error = max_joint_error_rad(&run(&mut pd, delta, PlantOptions::default()));
    for j in 0..3 {
        assert!(
            inv_error[j] < pd_error[j],
            "joint {j}: {inv_error:?} vs PD {pd_error:?}"
        );
    }
}

#[test]
fn the_regulator_needs_a_schedule_at_the_controller_rate() {
    let model = robots::thesis();
    let missing = InverseDynamicsController::new(InverseDynamicsConfig::thesis(), &model, None);
    assert_eq!(missing.err(), Some(InverseDynamicsError::MissingSchedule));
    let slow = InverseDynamicsConfig {
        sample_period_s: 1e-3,
        ..InverseDynamicsConfig::thesis()
    };
    let mismatch = InverseDynamicsController::new(slow, &model, Some(schedule()));
    assert!(matches!(
        mismatch.err(),
        Some(InverseDynamicsError::SchedulePeriodMismatch { .. })
    ));
    assert!(
        InverseDynamicsController::new(InverseDynamicsConfig::thesis_without_regulator(), &model, None)
            .is_ok()
    );
}
