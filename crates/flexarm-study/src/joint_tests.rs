//! The joint tests of §5.3.2 and §5.4 run on a simulated arm, as the thesis
//! ran them on the real one. Friction: one joint driven at several constant
//! voltages, its steady speed measured at each, and the least squares of
//! K_T u = b θ̇ + τ_c (eq 5.9 at constant speed, the torque K_T u of eq 5.1)
//! for the effective viscous damping b and the Coulomb friction τ_c.
//! Inertia: a voltage step, the 63.2 % time τ′ and I = b τ′ (eqs 5.10 and 5.11).
//! Torque constant (§5.2): known weights, the voltage raised until the joint
//! moves, and the least squares of eq 5.1 with a friction bias.
//!
//! The other joints are held where they are by the high-gain joint PD (its
//! gravity compensation on), the driven joint's own voltage replaced by the
//! test's. The speed is the mean over the last `window_s` of each run, when
//! the start's transient (a time constant of the joint's inertia over b) has
//! died away. On a simulated arm the answer is known — the plant's own
//! `viscous_damping_n_m_s_per_rad` and `coulomb_friction_n_m` — which is the
//! test of the procedure.

use flexarm_control::joint_pd::{JointPd, JointPdError};
use flexarm_control::pd::PdConfig;
use flexarm_control::{Controller, JointReference, Measurement};
use flexarm_model::arm::ArmModel;
use flexarm_model::trajectory::Trajectory;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sim::{RunConfig, SimError};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use thiserror::Error;

/// The test's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionTest {
    /// The driven joint (0-based).
    pub joint: usize,
    /// Where every joint starts (rad).
    pub posture_rad: Vec<f64>,
    /// The constant voltages, one run each (V, same sign: one direction).
    pub voltages_v: Vec<f64>,
    /// Length of each run (s).
    pub duration_s: f64,
    /// The end of each run over which the speed is averaged (s).
    pub window_s: f64,
}

/// What the test found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionEstimate {
    /// (voltage, steady speed in rad/s) of each run.
    pub points: Vec<(f64, f64)>,
    /// b (N·m·s/rad, the joint side).
    pub viscous_n_m_s_per_rad: f64,
    /// τ_c (N·m).
    pub coulomb_n_m: f64,
    /// RMS of K_T u − (b θ̇ + τ_c) over the runs (N·m).
    pub residual_n_m: f64,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum JointTestError {
    #[error("joint {joint} of an arm of {joints}")]
    NoSuchJoint { joint: usize, joints: usize },
    #[error("the report of Tables 5.6-5.8 is of a base, shoulder and elbow; this arm has {joints} joints")]
    NeedsThreeJoints { joints: usize },
    #[error("{given} voltages: the fit of b and τ_c needs two at least")]
    TooFewRuns { given: usize },
    #[error(
        "the voltage {volts} V did not move joint {joint} (speed {speed_rad_s} rad/s): below the breakaway"
    )]
    DidNotMove {
        joint: usize,
        volts: f64,
        speed_rad_s: f64,
    },
    #[error("the runs' values are all the same: the fit is undetermined")]
    Degenerate,
    #[error("the payload: {0}")]
    Payload(String),
    #[error("the voltage ramp must be positive and finite, got {0} V/s")]
    Ramp(f64),
    #[error("the window of {window_s} s must lie within the run's {duration_s} s, at most {MAX_RUN_S} s")]
    Window { window_s: f64, duration_s: f64 },
    #[error(transparent)]
    Hold(#[from] JointPdError),
    #[error(transparent)]
    Simulation(#[from] SimError),
}

/// The hold controller with one joint's voltage replaced by a ramp
/// u(t) = volts + rate t (a constant at rate 0).
struct ConstantVoltage {
    hold: JointPd,
    joint: usize,
    volts: f64,
    rate_v_per_s: f64,
}

impl Controller for ConstantVoltage {
    fn name(&self) -> &str {
        "constant voltage"
    }

    fn sample_period_s(&self) -> f64 {
        self.hold.sample_period_s()
    }

    fn joint_count(&self) -> usize {
        self.hold.joint_count()
    }

    fn tip_channel_count(&self) -> usize {
        0
    }

    fn reset(&mut self, measurement: &Measurement, reference: &JointReference) {
        self.hold.reset(measurement, reference);
    }

    fn update(&mut self, measurement: &Measurement, reference: &JointReference, volts_v: &mut [f64]) {
        self.hold.update(measurement, reference, volts_v);
        volts_v[self.joint] = self.volts + self.rate_v_per_s * measurement.time_s;
    }
}

/// Joint `joint`'s speed (time, rad/s) every millisecond of a run from rest
/// at `posture_rad` with its voltage at `volts[0] + volts[1] t` (V, V/s), the
/// others held by the PD.
fn constant_voltage_run(
    plant: &Arc<dyn ArmModel>,
    joint: usize,
    posture_rad: &[f64],
    volts: [f64; 2],
    duration_s: f64,
) -> Result<Vec<(f64, f64)>, JointTestError> {
    let mut controller = ConstantVoltage {
        hold: JointPd::new(PdConfig::thesis_high(), plant.clone())?,
        joint,
        volts: volts[0],
        rate_v_per_s: volts[1],
    };
    let trajectory = Trajectory::hold(posture_rad)
        .then_hold(duration_s)
        .expect("a positive, finite duration");
    let config = RunConfig {
        duration_s,
        log_period_s: LOG_PERIOD_S,
        initial_state: PlantState::at_rest(&**plant, posture_rad),
        trajectory: trajectory.into(),
        shaping: Default::default(),
        impulse: None,
        accelerometers: None,
    };
    let simulated = Plant::new(
        plant.clone(),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions::default(),
    );
    let log = flexarm_rt::simulation::run(simulated, &mut controller, &config, &mut |_| {})?;
    Ok(log
        .rows
        .iter()
        .map(|r| (r.time_s, r.joint_velocities_rad_s[joint]))
        .collect())
}

/// The mean speed from `from_s` on; `Err` if the joint did not move.
fn steady_speed(speeds: &[(f64, f64)], from_s: f64, joint: usize, volts: f64) -> Result<f64, JointTestError> {
    let window: Vec<f64> = speeds
        .iter()
        .filter(|(t, _)| *t >= from_s)
        .map(|(_, w)| *w)
        .collect();
    let speed = window.iter().sum::<f64>() / window.len().max(1) as f64;
    if speed.abs() < 1e-3 {
        return Err(JointTestError::DidNotMove {
            joint,
            volts,
            speed_rad_s: speed,
        });
    }
    Ok(speed)
}

/// The least-squares line y = a x + c through `points`: (a, c); `None`
/// when the x are all equal.
fn line_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len() as f64;
    let mean_x = points.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    (sxx > 0.0).then(|| {
        let a = sxy / sxx;
        (a, mean_y - a * mean_x)
    })
}

/// `Err` unless `joint` is one of `plant`'s.
fn check_joint(plant: &dyn ArmModel, joint: usize) -> Result<(), JointTestError> {
    let joints = plant.dims().joints;
    if joint < joints {
        Ok(())
    } else {
        Err(JointTestError::NoSuchJoint { joint, joints })
    }
}

/// `Err` unless the run lasts (0, [`MAX_RUN_S`]] and its window lies within it.
fn check_window(window_s: f64, duration_s: f64) -> Result<(), JointTestError> {
    if window_s > 0.0 && window_s < duration_s && duration_s <= MAX_RUN_S {
        Ok(())
    } else {
        Err(JointTestError::Window { window_s, duration_s })
    }
}

/// Longest run of a test (s).
pub const MAX_RUN_S: f64 = 600.0;

/// The interval of the speed records (s).
const LOG_PERIOD_S: f64 = 1e-3;

/// The joint inertia test of §5.4: a voltage step from rest, the time τ′ the
/// speed takes to reach 63.3 % of its steady value (eq 5.11: a first-order
/// response θ̇/τ = 1/(b(τ′s + 1)) with τ′ = I/b), and I = b τ′ (eq 5.10) with
/// the effective damping b from the friction test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InertiaEstimate {
    pub steady_speed_rad_s: f64,
    /// τ′ (s).
    pub time_constant_s: f64,
    /// I = b τ′ (kg·m², the joint side).
    pub inertia_kg_m2: f64,
}

/// The settings of the inertia test: a step of `volts` on `joint` from rest
/// at `posture_rad`, `duration_s` long, the steady speed from its last `window_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepTest {
    pub joint: usize,
    pub posture_rad: Vec<f64>,
    pub volts: f64,
    pub duration_s: f64,
    pub window_s: f64,
}

/// The inertia test, `viscous_n_m_s_per_rad` the b the friction test found.
pub fn inertia_test(
    plant: Arc<dyn ArmModel>,
    test: &StepTest,
    viscous_n_m_s_per_rad: f64,
) -> Result<InertiaEstimate, JointTestError> {
    let volts = test.volts;
    check_joint(&*plant, test.joint)?;
    check_window(test.window_s, test.duration_s)?;
    let speeds = constant_voltage_run(
        &plant,
        test.joint,
        &test.posture_rad,
        [volts, 0.0],
        test.duration_s,
    )?;
    let steady = steady_speed(&speeds, test.duration_s - test.window_s, test.joint, volts)?;
    // The first crossing of 63.2 % (1 − 1/e) of the steady speed, linear between samples.
    let level = (1.0 - (-1.0f64).exp()) * steady;
    let crossing = speeds
        .windows(2)
        .find(|w| (w[0].1 - level) * (w[1].1 - level) <= 0.0 && w[1].1 != w[0].1)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .ok_or(JointTestError::Degenerate)?;
    Ok(InertiaEstimate {
        steady_speed_rad_s: steady,
        time_constant_s: crossing,
        inertia_kg_m2: viscous_n_m_s_per_rad * crossing,
    })
}

/// The torque-constant test of §5.2: known weights (payloads added at the
/// tip) on the arm, the joint's voltage raised from the one that balances
/// their torque until the joint starts to move, and the least squares of
/// eq 5.1 with a bias for the friction, K_T u = τ_load + τ_bias, over the weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TorqueConstantTest {
    pub joint: usize,
    pub posture_rad: Vec<f64>,
    /// The weights (kg added at the tip), one run each.
    pub payloads_kg: Vec<f64>,
    /// How fast the voltage is raised (V/s).
    pub ramp_v_per_s: f64,
    /// Longest run (s): a joint that has not moved by then is an error.
    pub duration_s: f64,
}

/// What the torque-constant test found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TorqueConstantEstimate {
    /// (load torque N·m, breakaway voltage V) of each run.
    pub points: Vec<(f64, f64)>,
    /// K_T (N·m/V).
    pub torque_constant_n_m_per_v: f64,
    /// τ_bias: the friction the voltage overcame at the breakaway (N·m).
    pub bias_n_m: f64,
}

/// The torque-constant test on `plant`; the load torques are the plant's
/// own gravity torques at the posture with each payload (the known weights
/// on the known lever).
pub fn torque_constant_test(
    plant: Arc<dyn ArmModel>,
    test: &TorqueConstantTest,
) -> Result<TorqueConstantEstimate, JointTestError> {
    check_joint(&*plant, test.joint)?;
    if test.payloads_kg.len() < 2 {
        return Err(JointTestError::TooFewRuns {
            given: test.payloads_kg.len(),
        });
    }
    if !(test.ramp_v_per_s > 0.0 && test.ramp_v_per_s.is_finite()) {
        return Err(JointTestError::Ramp(test.ramp_v_per_s));
    }
    check_window(test.duration_s / 2.0, test.duration_s)?;
    let kt = plant.joints()[test.joint].torque_constant_n_m_per_v;
    let mut points = Vec::with_capacity(test.payloads_kg.len());
    for &payload in &test.payloads_kg {
        let loaded = plant
            .with_payload_delta(payload)
            .map_err(|e| JointTestError::Payload(e.to_string()))?;
        let mut q = vec![0.0; loaded.dims().coordinates];
        loaded.rest_configuration(&test.posture_rad, &mut q);
        let mut gradient = vec![0.0; q.len()];
        loaded.potential_gradient(&q, &mut gradient);
        let load = gradient[loaded.drive_coordinate(test.joint)];
        // From the balance upwards (in the direction that lifts the load).
        let direction = if load >= 0.0 { 1.0 } else { -1.0 };
        let volts = [load / kt, direction * test.ramp_v_per_s];
        let speeds = constant_voltage_run(&loaded, test.joint, &test.posture_rad, volts, test.duration_s)?;
        let moved = speeds
            .iter()
            .find(|(_, w)| w * direction > BREAKAWAY_SPEED_RAD_S)
            .ok_or(JointTestError::DidNotMove {
                joint: test.joint,
                volts: volts[0] + volts[1] * test.duration_s,
                speed_rad_s: speeds.last().map_or(0.0, |(_, w)| *w),
            })?;
        points.push((load.abs(), volts[0].abs() + test.ramp_v_per_s * moved.0));
    }
    // Least squares of K_T u = τ_load + τ_bias: τ_load against u.
    let line: Vec<(f64, f64)> = points.iter().map(|&(load, u)| (u, load)).collect();
    let (slope, intercept) = line_fit(&line).ok_or(JointTestError::Degenerate)?;
    Ok(TorqueConstantEstimate {
        points,
        torque_constant_n_m_per_v: slope,
        bias_n_m: -intercept,
    })
}

/// The speed that counts as the joint having started to move (rad/s).
pub const BREAKAWAY_SPEED_RAD_S: f64 = 1e-3;

/// Runs `test` on `plant` (designed on as the hold's model too).
pub fn friction_test(
    plant: Arc<dyn ArmModel>,
    test: &FrictionTest,
) -> Result<FrictionEstimate, JointTestError> {
    check_joint(&*plant, test.joint)?;
    if test.voltages_v.len() < 2 {
        return Err(JointTestError::TooFewRuns {
            given: test.voltages_v.len(),
        });
    }
    check_window(test.window_s, test.duration_s)?;
    let kt = plant.joints()[test.joint].torque_constant_n_m_per_v;
    let mut points = Vec::with_capacity(test.voltages_v.len());
    for &volts in &test.voltages_v {
        let speeds = constant_voltage_run(
            &plant,
            test.joint,
            &test.posture_rad,
            [volts, 0.0],
            test.duration_s,
        )?;
        let speed = steady_speed(&speeds, test.duration_s - test.window_s, test.joint, volts)?;
        points.push((volts, speed));
    }
    // Least squares of K_T u = b ω + τ_c (one direction: magnitudes).
    let line: Vec<(f64, f64)> = points.iter().map(|&(u, w)| (w.abs(), kt * u.abs())).collect();
    let (b, coulomb) = line_fit(&line).ok_or(JointTestError::Degenerate)?;
    let residual = (line
        .iter()
        .map(|&(w, t)| (t - b * w - coulomb).powi(2))
        .sum::<f64>()
        / line.len() as f64)
        .sqrt();
    Ok(FrictionEstimate {
        points,
        viscous_n_m_s_per_rad: b,
        coulomb_n_m: coulomb,
        residual_n_m: residual,
    })
}

/// The plant's inertia about joint `joint`'s axis at rest at `posture_rad`,
/// as a rigid body (kg·m²): the link side's diagonal entry of D(q) and, with
/// a flexible drive (eq 4.48), the motor side's, which the drive spring
/// couples rigidly at a step's low frequencies. What [`inertia_test`] measures.
pub fn inertia_about_joint(plant: &dyn ArmModel, joint: usize, posture_rad: &[f64]) -> f64 {
    let dims = plant.dims();
    let n = dims.coordinates;
    let mut q = vec![0.0; n];
    plant.rest_configuration(posture_rad, &mut q);
    let mut data = plant.new_data();
    let no_damping = flexarm_model::dynamics::Damping {
        viscous: false,
        structural: false,
    };
    plant.mass_and_forces(&mut data, &q, &vec![0.0; n], &vec![0.0; dims.joints], no_damping);
    let drive = plant.drive_coordinate(joint);
    let motor = if drive == joint {
        0.0
    } else {
        data.mass[drive * n + drive]
    };
    data.mass[joint * n + joint] + motor
}

/// Table 5.6: the torque constants identified on the arm (N·m/V), base, shoulder, elbow.
pub const TABLE_5_6_TORQUE_CONSTANTS: [f64; 3] = [46.75, 46.75, 45.75];
/// Table 5.7: effective viscous damping (N·m·s/rad) and Coulomb friction (N·m), robot side.
pub const TABLE_5_7_VISCOUS: [f64; 3] = [13.05, 9.55, 2.65];
pub const TABLE_5_7_COULOMB: [f64; 3] = [9.35, 7.05, 7.78];
/// Table 5.8: the joints' inertia identified experimentally (kg·m²): the
/// motor and gearbox alone.
pub const TABLE_5_8_INERTIA: [f64; 3] = [1.79, 1.69, 1.1];

/// The joint tests of Chapter 5 on a simulated three-joint arm, as `flexarm
/// identify joint` reports them beside Tables 5.6-5.8: the torque constants
/// of the shoulder and elbow (the arm straight and horizontal, 0-1.5 kg at
/// the tip; the base carries no gravity load to hang weights on), and the
/// base's friction and inertia (elbow at 90°; the other joints' speed would
/// not be steady under gravity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointReport {
    pub plant: String,
    /// Shoulder and elbow (joints 1 and 2).
    pub torque_constants: Vec<(usize, TorqueConstantEstimate)>,
    pub base_friction: FrictionEstimate,
    pub base_inertia: InertiaEstimate,
    /// The plant's inertia about the base axis at the test posture (D_00,
    /// plus the motor side's with a flexible drive), kg·m².
    pub base_inertia_of_the_plant_kg_m2: f64,
}

/// Runs [`JointReport`]'s tests on `plant` (three joints).
pub fn joint_report(plant: Arc<dyn ArmModel>) -> Result<JointReport, JointTestError> {
    let joints = plant.dims().joints;
    if joints != 3 {
        return Err(JointTestError::NeedsThreeJoints { joints });
    }
    let straight = vec![0.0, 0.0, 0.0];
    let bent = vec![0.0, 0.0, std::f64::consts::FRAC_PI_2];
    let torque_constants = [1, 2]
        .into_iter()
        .map(|joint| {
            let test = TorqueConstantTest {
                joint,
                posture_rad: straight.clone(),
                payloads_kg: vec![0.0, 0.5, 1.0, 1.5],
                ramp_v_per_s: 0.05,
                duration_s: 10.0,
            };
            torque_constant_test(plant.clone(), &test).map(|e| (joint, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let friction = FrictionTest {
        joint: 0,
        posture_rad: bent.clone(),
        voltages_v: vec![0.45, 0.6, 0.75, 0.9],
        duration_s: 6.0,
        window_s: 2.0,
    };
    let base_friction = friction_test(plant.clone(), &friction)?;
    let step = StepTest {
        joint: 0,
        posture_rad: bent.clone(),
        volts: 0.6,
        duration_s: 6.0,
        window_s: 2.0,
    };
    let base_inertia = inertia_test(plant.clone(), &step, base_friction.viscous_n_m_s_per_rad)?;
    Ok(JointReport {
        plant: plant.name().to_string(),
        torque_constants,
        base_friction,
        base_inertia,
        base_inertia_of_the_plant_kg_m2: inertia_about_joint(&*plant, 0, &bent),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;

    /// On the thesis arm's base (Table 5.7's b = 13.05 N·m·s/rad and a
    /// sliding friction of 11.81 N·m in the plant, with its Stribeck curve and
    /// ripple), four constant voltages above the breakaway: the fit gives the
    /// plant's own b and sliding level to 1 % (measured: 13.08 and 11.806; the
    /// ripple averages out over its 200 cycles a turn). The speeds are
    /// averaged over the last 2 s of 6 s runs, by when the start's transient
    /// has decayed below 1e-3.
    #[test]
    fn the_friction_test_recovers_the_plants_friction() {
        let plant: Arc<dyn ArmModel> = Arc::new(robots::thesis());
        let test = FrictionTest {
            joint: 0,
            posture_rad: vec![0.0, 0.0, std::f64::consts::FRAC_PI_2],
            voltages_v: vec![0.45, 0.6, 0.75, 0.9],
            duration_s: 6.0,
            window_s: 2.0,
        };
        let estimate = friction_test(plant.clone(), &test).unwrap();
        let truth = &plant.joints()[0];
        approx::assert_relative_eq!(
            estimate.viscous_n_m_s_per_rad,
            truth.viscous_damping_n_m_s_per_rad,
            max_relative = 0.01
        );
        approx::assert_relative_eq!(
            estimate.coulomb_n_m,
            truth.friction.coulomb_n_m,
            max_relative = 0.01
        );
    }

    /// The inertia test on the same base: I = b τ′ is the arm's inertia about
    /// the base axis at the posture, D_00 of the plant's mass matrix (the
    /// drive's 1.79 kg·m² of Table 5.8 and the links'), to 3 % (the flexible
    /// links make the step response only nearly first order; measured 10.39
    /// against 10.41 kg·m²).
    #[test]
    fn the_inertia_test_recovers_the_inertia_about_the_joint() {
        let plant: Arc<dyn ArmModel> = Arc::new(robots::thesis());
        let test = StepTest {
            joint: 0,
            posture_rad: vec![0.0, 0.0, std::f64::consts::FRAC_PI_2],
            volts: 0.6,
            duration_s: 6.0,
            window_s: 2.0,
        };
        let b = plant.joints()[0].viscous_damping_n_m_s_per_rad;
        let estimate = inertia_test(plant.clone(), &test, b).unwrap();
        let d00 = inertia_about_joint(&*plant, 0, &test.posture_rad);
        approx::assert_relative_eq!(estimate.inertia_kg_m2, d00, max_relative = 0.03);
    }

    /// The torque-constant test on the thesis shoulder, the straight arm
    /// horizontal, with 0 to 1.5 kg hung at the tip: the fit gives the
    /// plant's K_T (Table 5.6's 46.75 N·m/V) to 1 % (measured 46.744), and a
    /// bias that is the shoulder's breakaway friction at that angle (the
    /// plant's 14.02 N·m) to 5 %: the ramp has risen a little further by the
    /// time the joint's speed reaches the detection threshold (measured 14.14 N·m).
    #[test]
    fn the_torque_constant_test_recovers_the_plants_constant() {
        let plant: Arc<dyn ArmModel> = Arc::new(robots::thesis());
        let test = TorqueConstantTest {
            joint: 1,
            posture_rad: vec![0.0, 0.0, 0.0],
            payloads_kg: vec![0.0, 0.5, 1.0, 1.5],
            ramp_v_per_s: 0.05,
            duration_s: 10.0,
        };
        let estimate = torque_constant_test(plant.clone(), &test).unwrap();
        let truth = &plant.joints()[1];
        approx::assert_relative_eq!(
            estimate.torque_constant_n_m_per_v,
            truth.torque_constant_n_m_per_v,
            max_relative = 0.01
        );
        approx::assert_relative_eq!(
            estimate.bias_n_m,
            truth.friction.breakaway_at(test.posture_rad[1]),
            max_relative = 0.05
        );
    }
}
