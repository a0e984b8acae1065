//! The observer study of §8.4 and §8.9: a state observer watches the
//! high-gain PD on the trapezoidal trajectory of Figure 8.29, and its
//! estimates are compared with the true states (`flexarm observe`), on an arm
//! of any shape: the compared quantities ([`quantities`]) are every joint's
//! velocity and each sensed link's tip vibration (y and z) and its rate.
//!
//! The trajectory (Figure 8.29 gives its shape, not its numbers): from the
//! observers' linearisation point θ = (0°, 0°, 90°) on a three-joint arm (all
//! joints at 0 on another), a 1.5 s hold while the
//! accelerometers' 1 Hz band-pass settles after switch-on, every joint +0.5 rad
//! in 1 s (fifth order), a 2 s hold, back in 1 s, a 1.5 s hold: 7 s. The RMS
//! errors are taken from the start of the motion (1.5 s) to the end.
//!
//! The trapezoid is checked against the robot's joint limits
//! ([`check_limits`]), and on the thesis arm it leaves them: the elbow starts
//! at its 90° limit (Table 3.5) and reaches 118.6°, so a front end must allow
//! it explicitly and record the warning. Turning the elbow's excursion inward
//! (to 61.4°) is not a drop-in fix: there the sliding observer diverges (NaN
//! from t ≈ 2.6 s) and the least-squares δ3y error grows to 30 mm.

use flexarm_control::controllers::{BuildError, ControllerChoice, Designs};
use flexarm_control::observers::ArmObserver;
use flexarm_control::observers::arm_kalman::{ArmKalmanConfig, ArmKalmanError, ArmKalmanObserver};
use flexarm_control::observers::least_squares::{LeastSquaresConfig, LeastSquaresEstimator};
use flexarm_control::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use flexarm_control::observers::phase_compensation::PhaseCompensation;
use flexarm_control::observers::quasi_linear::{ObserverError, QuasiLinearConfig, QuasiLinearObserver};
use flexarm_control::observers::sliding::{SlidingObserver, THESIS_SWITCHING_GAIN};
use flexarm_control::observers::watch::{ObservedController, TimedEstimate};
use flexarm_model::arm::ArmModel;
use flexarm_model::joint_limits::{JointLimits, TrajectoryOutsideLimits};
use flexarm_model::model::{Model, ModelError};
use flexarm_model::trajectory::Trajectory;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::{LogRow, RunConfig, RunLog, SimError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use thiserror::Error;

/// Start and end of the trapezoid on a three-joint arm: the thesis
/// observers' linearisation point (rad).
const THREE_JOINT_START: [f64; 3] = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
/// Hold before the motion (s): the sensors' band-pass settles; the RMS window starts here.
pub const SETTLE_S: f64 = 1.5;
/// Joint excursion of the trapezoid (rad) and its ramp time (s).
const EXCURSION_RAD: f64 = 0.5;
const RAMP_S: f64 = 1.0;
const TOP_HOLD_S: f64 = 2.0;
const END_HOLD_S: f64 = 1.5;

/// A compared quantity: its key (CSV, JSON), its label (display units) and kind.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Quantity {
    pub key: String,
    pub label: String,
    pub kind: QuantityKind,
}

/// What a [`Quantity`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QuantityKind {
    /// A joint's (link-side) velocity, rad/s.
    JointVelocity,
    /// A sensed link's tip vibration in one plane, mm.
    Vibration,
    /// Its rate, mm/s.
    VibrationRate,
}

/// The compared quantities of `arm`, in the order of every per-quantity
/// vector of this module: the joint velocities (`thd1_rad_s`, …), the sensed
/// links' tip vibration (`d2y_mm`, `d2z_mm`, …, links numbered by the joint
/// that moves them, from 1, as the run CSV numbers them), their rates
/// (`d2yd_mm_s`, …). On the thesis arm: θ̇1-θ̇3, δ2y, δ2z, δ3y, δ3z and their rates.
pub fn quantities(arm: &dyn ArmModel) -> Vec<Quantity> {
    let quantity = |key: String, label: String, kind| Quantity { key, label, kind };
    let links: Vec<usize> = arm.sensed_links().iter().map(|l| l.joint + 1).collect();
    let planes = || links.iter().flat_map(|&l| ["y", "z"].map(move |p| (l, p)));
    let velocities = (1..=arm.dims().joints).map(|j| {
        quantity(
            format!("thd{j}_rad_s"),
            format!("θ̇{j} (rad/s)"),
            QuantityKind::JointVelocity,
        )
    });
    let vibration = planes().map(|(l, p)| {
        quantity(
            format!("d{l}{p}_mm"),
            format!("δ{l}{p} vibration (mm)"),
            QuantityKind::Vibration,
        )
    });
    let rates = planes().map(|(l, p)| {
        quantity(
            format!("d{l}{p}d_mm_s"),
            format!("δ̇{l}{p} vibration rate (mm/s)"),
            QuantityKind::VibrationRate,
        )
    });
    velocities.chain(vibration).chain(rates).collect()
}

/// The state observers of the study (serde: its [`ObserverChoice::key`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObserverChoice {
    /// Least squares on the integrated accelerometers (eqs 8.11, 8.12 and 8.13).
    Ls,
    /// The linearised estimator (eqs 8.15, 8.16, 8.17, 8.18 and 8.19).
    Linear,
    /// The quasi-linear observer (eqs 8.20, 8.21, 8.22, 8.23 and 8.24).
    QuasiLinear,
    /// The sliding observer, K_s = 25 B (eqs 8.25, 8.26 and 8.27).
    Sliding,
    /// The encoder-only steady-state Kalman filter of any arm (the arm
    /// LQR's, [`flexarm_control::observers::arm_kalman`]), designed at the trapezoid's start.
    Kalman,
}

impl ObserverChoice {
    /// Every observer, in the order of Chapter 8, then the Kalman filter of any arm.
    pub const ALL: [ObserverChoice; 5] = [
        ObserverChoice::Ls,
        ObserverChoice::Linear,
        ObserverChoice::QuasiLinear,
        ObserverChoice::Sliding,
        ObserverChoice::Kalman,
    ];

    /// The observer whose [`ObserverChoice::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.key() == key)
    }

    /// Report key (`ls`, `linear`, `quasi-linear`, `sliding`, `kalman`).
    pub fn key(self) -> &'static str {
        match self {
            ObserverChoice::Ls => "ls",
            ObserverChoice::Linear => "linear",
            ObserverChoice::QuasiLinear => "quasi-linear",
            ObserverChoice::Sliding => "sliding",
            ObserverChoice::Kalman => "kalman",
        }
    }
}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObserverStudyPlan {
    pub observer: ObserverChoice,
    /// Mass added to the plant's tip (kg); controller and observer keep the nominal model.
    pub payload_delta_kg: f64,
    /// [`ObserverChoice::Linear`] only: the high-pass corner its deflections
    /// see (Hz), below the accelerometers' band ([`PhaseCompensation`]);
    /// `None`: the thesis' band-passed estimate.
    pub deflection_high_pass_hz: Option<f64>,
    /// The plant's tip accelerometers (the thesis': `AccelerometerConfig::default`).
    pub accelerometers: AccelerometerConfig,
}

/// True and estimated quantities ([`quantities`], display units), one row
/// per controller sample that has an estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservedRun {
    pub time_s: Vec<f64>,
    pub truth: Vec<Vec<f64>>,
    pub estimate: Vec<Vec<f64>>,
}

/// A finished study: the run and its RMS values over [`ObserverStudy::window_s`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObserverStudy {
    pub plan: ObserverStudyPlan,
    /// The watched controller's name (the high-gain PD).
    pub controller: String,
    /// What the rows of the run and the RMS values hold, in order.
    pub quantities: Vec<Quantity>,
    /// The RMS window: [`SETTLE_S`] to the end of the record (s).
    pub window_s: [f64; 2],
    /// RMS of estimate − truth per quantity.
    pub rms_error: Vec<f64>,
    /// RMS of the truth per quantity, for scale.
    pub rms_true: Vec<f64>,
    pub run: ObservedRun,
}

/// What `flexarm observe --json` prints: the study without its time series,
/// the RMS values keyed by [`Quantity::key`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObserverSummary {
    pub observer: ObserverChoice,
    pub controller: String,
    pub payload_delta_kg: f64,
    /// The simulated arm's robot when it is not the design model (`--plant`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<String>,
    pub window_s: [f64; 2],
    pub rms_error: BTreeMap<String, f64>,
    pub rms_true: BTreeMap<String, f64>,
    /// What makes the numbers doubtful, one sentence each.
    pub warnings: Vec<String>,
}

impl ObserverSummary {
    /// The summary of `study`, with the warnings the caller collected.
    pub fn of(study: &ObserverStudy, warnings: Vec<String>) -> Self {
        let table = |values: &[f64]| {
            study
                .quantities
                .iter()
                .zip(values)
                .map(|(q, v)| (q.key.clone(), *v))
                .collect()
        };
        ObserverSummary {
            observer: study.plan.observer,
            controller: study.controller.clone(),
            payload_delta_kg: study.plan.payload_delta_kg,
            plant: None,
            window_s: study.window_s,
            rms_error: table(&study.rms_error),
            rms_true: table(&study.rms_true),
            warnings,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObserverStudyError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Observer(#[from] ObserverError),
    #[error(transparent)]
    Controller(#[from] BuildError),
    #[error("the kalman observer")]
    Kalman(#[from] ArmKalmanError),
    #[error(transparent)]
    Simulation(#[from] SimError),
    #[error("the deflection high-pass applies to the linear observer only")]
    HighPassNotLinear,
    #[error(
        "the deflection high-pass corner must lie between 0 and the accelerometers' {band_low_hz} Hz, got {corner_hz}"
    )]
    HighPassOutsideBand { corner_hz: f64, band_low_hz: f64 },
    #[error(
        "the {observer} observer (§8.4, §8.9) reads the thesis' accelerometers through the reduced model; \
         the design model \"{arm}\" is not one"
    )]
    NeedsReducedModel { observer: &'static str, arm: String },
    #[error(
        "the plant \"{plant}\" does not carry the design model's sensors: {plant_joints} joints and tip \
         accelerometers on the links of joints {plant_links:?}, against {design_joints} and {design_links:?}"
    )]
    PlantLayout {
        plant: String,
        plant_joints: usize,
        plant_links: Vec<usize>,
        design_joints: usize,
        design_links: Vec<usize>,
    },
    /// A diverged estimate is an error, not a table of NaN.
    #[error(
        "observer {observer} diverged: the RMS error of its {quantity} estimate over {from_s}-{to_s:.1} s is {rms_error}"
    )]
    Diverged {
        observer: &'static str,
        quantity: String,
        from_s: f64,
        to_s: f64,
        rms_error: f64,
    },
}

/// Where the trapezoid starts and ends on an arm of `joints` joints (rad).
pub fn start_angles_rad(joints: usize) -> Vec<f64> {
    match joints {
        3 => THREE_JOINT_START.to_vec(),
        _ => vec![0.0; joints],
    }
}

/// The trapezoid of Figure 8.29 for an arm of `joints` joints (module docs).
pub fn trapezoid(joints: usize) -> Trajectory {
    let start = start_angles_rad(joints);
    let top: Vec<f64> = start.iter().map(|a| a + EXCURSION_RAD).collect();
    Trajectory::hold(&start)
        .then_hold(SETTLE_S)
        .and_then(|t| t.then_step(&top, RAMP_S))
        .and_then(|t| t.then_hold(TOP_HOLD_S))
        .and_then(|t| t.then_step(&start, RAMP_S))
        .and_then(|t| t.then_hold(END_HOLD_S))
        .expect("the trapezoid's durations and angles are positive, finite constants")
}

/// `Err` when the trapezoid leaves `arm`'s joint ranges (it does on the
/// thesis arm, module docs); [`run`] does not check it, the caller decides.
pub fn check_limits(arm: &dyn ArmModel) -> Result<(), TrajectoryOutsideLimits> {
    JointLimits::of(arm).check_trajectory(&trapezoid(arm.dims().joints))
}

/// Runs the study of `plan` on a plant built from `nominal` (plus the
/// payload change), the controller and observer designed on `nominal` with
/// the thesis' settings. `progress` is called with the fraction simulated.
pub fn run(
    nominal: &Model,
    plan: &ObserverStudyPlan,
    progress: &mut dyn FnMut(f64),
) -> Result<ObserverStudy, ObserverStudyError> {
    run_on(&Designs::new(nominal), None, plan, progress)
}

/// The study on the design model of `designs` (any arm; the thesis'
/// observers need its reduced model) and its controller settings: the
/// plant is built from `plant` (any arm; the design model when `None`)
/// carrying the payload change.
pub fn run_on(
    designs: &Designs,
    plant: Option<&dyn ArmModel>,
    plan: &ObserverStudyPlan,
    progress: &mut dyn FnMut(f64),
) -> Result<ObserverStudy, ObserverStudyError> {
    let sensor_band_hz = plan.accelerometers.band_hz;
    if let Some(corner_hz) = plan.deflection_high_pass_hz {
        if plan.observer != ObserverChoice::Linear {
            return Err(ObserverStudyError::HighPassNotLinear);
        }
        if !(corner_hz > 0.0 && corner_hz < sensor_band_hz[0]) {
            return Err(ObserverStudyError::HighPassOutsideBand {
                corner_hz,
                band_low_hz: sensor_band_hz[0],
            });
        }
    }
    let design = designs.arm();
    let plant_model = plant
        .unwrap_or(&**design)
        .with_payload_delta(plan.payload_delta_kg)?;
    check_layout(&**design, &*plant_model)?;
    let controller = ControllerChoice::PdHigh.build(designs)?;
    let period = controller.sample_period_s();
    let observer = build_observer(designs, plan, period)?;
    let (log, estimates) = watch(controller, observer, designs, &plant_model, plan, progress)?;
    let quantities = quantities(&**design);
    let run = compare(&log, &estimates, &*plant_model);
    let end = run.time_s.last().copied().unwrap_or(0.0);
    let (rms_error, rms_true) = rms(&run, SETTLE_S);
    if let Some((quantity, error)) = quantities.iter().zip(&rms_error).find(|(_, v)| !v.is_finite()) {
        return Err(ObserverStudyError::Diverged {
            observer: plan.observer.key(),
            quantity: quantity.key.clone(),
            from_s: SETTLE_S,
            to_s: end,
            rms_error: *error,
        });
    }
    Ok(ObserverStudy {
        plan: *plan,
        controller: log.controller,
        quantities,
        window_s: [SETTLE_S, end],
        rms_error,
        rms_true,
        run,
    })
}

/// The plant must have the design model's joints and sensed links, so that
/// the estimates and the truth are of the same quantities.
fn check_layout(design: &dyn ArmModel, plant: &dyn ArmModel) -> Result<(), ObserverStudyError> {
    let links =
        |arm: &dyn ArmModel| -> Vec<usize> { arm.sensed_links().iter().map(|l| l.joint + 1).collect() };
    let (design_links, plant_links) = (links(design), links(plant));
    let (design_joints, plant_joints) = (design.dims().joints, plant.dims().joints);
    if design_links == plant_links && design_joints == plant_joints {
        return Ok(());
    }
    Err(ObserverStudyError::PlantLayout {
        plant: plant.name().to_string(),
        plant_joints,
        plant_links,
        design_joints,
        design_links,
    })
}

/// The observer of `plan` on the design model, sampled at `period_s`.
fn build_observer(
    designs: &Designs,
    plan: &ObserverStudyPlan,
    period_s: f64,
) -> Result<Box<dyn ArmObserver + Send>, ObserverStudyError> {
    let reduced = || {
        designs
            .nominal()
            .ok_or_else(|| ObserverStudyError::NeedsReducedModel {
                observer: plan.observer.key(),
                arm: designs.arm().name().to_string(),
            })
    };
    Ok(match plan.observer {
        ObserverChoice::Ls => {
            let config = LeastSquaresConfig {
                sample_period_s: period_s,
                ..LeastSquaresConfig::thesis()
            };
            Box::new(LeastSquaresEstimator::new(config, reduced()?))
        }
        ObserverChoice::Linear => {
            let config = LinearizedEstimatorConfig {
                sample_period_s: period_s,
                phase_compensation: plan.deflection_high_pass_hz.map(|corner_hz| PhaseCompensation {
                    sensor_band_hz: plan.accelerometers.band_hz,
                    corner_hz,
                }),
                ..LinearizedEstimatorConfig::thesis()
            };
            Box::new(LinearizedEstimator::new(config, reduced()?))
        }
        ObserverChoice::QuasiLinear => Box::new(QuasiLinearObserver::new(
            &QuasiLinearConfig::thesis(period_s),
            reduced()?,
        )?),
        ObserverChoice::Sliding => Box::new(SlidingObserver::new(
            &QuasiLinearConfig::thesis(period_s),
            THESIS_SWITCHING_GAIN,
            reduced()?,
        )?),
        ObserverChoice::Kalman => {
            let arm = designs.arm();
            let start = start_angles_rad(arm.dims().joints);
            let config = ArmKalmanConfig::for_arm(&**arm, start, period_s);
            Box::new(ArmKalmanObserver::new(&config, arm.clone())?)
        }
    })
}

/// Runs the controller with `observer` watching, logging every controller sample.
fn watch(
    controller: Box<dyn flexarm_control::Controller + Send>,
    observer: Box<dyn ArmObserver + Send>,
    designs: &Designs,
    plant_model: &Arc<dyn ArmModel>,
    plan: &ObserverStudyPlan,
    progress: &mut dyn FnMut(f64),
) -> Result<(RunLog, Vec<TimedEstimate>), SimError> {
    let trajectory = trapezoid(plant_model.dims().joints);
    let duration = trajectory.end_time_s();
    let period = controller.sample_period_s();
    let limits = designs.arm().joints().iter().map(|j| j.voltage_limit_v).collect();
    let mut watched = ObservedController::new(controller, observer, limits, duration);
    if let Some(nominal) = designs.nominal() {
        // Its estimate as q, for a record of the run through the runtime.
        watched = watched.with_design_model(nominal);
    }
    let config = RunConfig {
        duration_s: duration,
        log_period_s: period,
        initial_state: PlantState::at_rest(&**plant_model, trajectory.initial_angles_rad()),
        trajectory: trajectory.into(),
        shaping: Default::default(),
        impulse: None,
        accelerometers: Some(plan.accelerometers),
    };
    let plant = Plant::new(
        Arc::clone(plant_model),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions::default(),
    );
    let log = flexarm_rt::simulation::run(plant, &mut watched, &config, progress)?;
    Ok((log, watched.estimates()))
}

/// True and estimated quantities (display units) at the logged samples that
/// have an estimate. The true vibration is δ minus the plant's static
/// deflection at the true angles; its rate the central difference of that.
fn compare(log: &RunLog, estimates: &[TimedEstimate], plant: &dyn ArmModel) -> ObservedRun {
    let rows: Vec<&LogRow> = log.rows.iter().take(estimates.len()).collect();
    let mut rest = vec![0.0; plant.dims().coordinates];
    let mut sag = vec![0.0; plant.dims().tip_channels];
    let vibration: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            plant.rest_configuration(&r.joint_angles_rad, &mut rest);
            plant.link_tip_deflections_m(&rest, &mut sag);
            r.deflections_m.iter().zip(&sag).map(|(d, s)| d - s).collect()
        })
        .collect();
    let n = rows.len();
    let rate = |k: usize, i: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (vibration[b][i] - vibration[a][i]) / (rows[b].time_s - rows[a].time_s)
    };
    let pack = |w: &[f64], d: &[f64], dd: &[f64]| -> Vec<f64> {
        let millimetres = |v: &[f64]| v.iter().map(|x| 1e3 * x).collect::<Vec<_>>();
        w.iter()
            .copied()
            .chain(millimetres(d))
            .chain(millimetres(dd))
            .collect()
    };
    let truth = (0..n)
        .map(|k| {
            let rates: Vec<f64> = (0..vibration[k].len()).map(|i| rate(k, i)).collect();
            pack(&rows[k].joint_velocities_rad_s, &vibration[k], &rates)
        })
        .collect();
    let estimate = estimates[..n]
        .iter()
        .map(|e| {
            let e = &e.estimate;
            pack(&e.joint_velocities_rad_s, &e.vibration_m, &e.vibration_rates_m_s)
        })
        .collect();
    ObservedRun {
        time_s: rows.iter().map(|r| r.time_s).collect(),
        truth,
        estimate,
    }
}

/// RMS of the estimation error and of the true values from `from_s` on, per quantity.
fn rms(c: &ObservedRun, from_s: f64) -> (Vec<f64>, Vec<f64>) {
    let window: Vec<usize> = (0..c.time_s.len()).filter(|&k| c.time_s[k] >= from_s).collect();
    let count = window.len().max(1) as f64;
    let quantities = c.truth.first().map_or(0, Vec::len);
    let mean_square = |f: &dyn Fn(usize, usize) -> f64, i: usize| {
        (window.iter().map(|&k| f(k, i).powi(2)).sum::<f64>() / count).sqrt()
    };
    let error = |k: usize, i: usize| c.estimate[k][i] - c.truth[k][i];
    let truth = |k: usize, i: usize| c.truth[k][i];
    (
        (0..quantities).map(|i| mean_square(&error, i)).collect(),
        (0..quantities).map(|i| mean_square(&truth, i)).collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;

    /// The RMS values are taken over the window only: samples before
    /// `from_s` do not count, and an estimate off by a constant has that RMS error.
    #[test]
    fn rms_is_over_the_window_only() {
        let run = ObservedRun {
            time_s: vec![0.0, 1.0, 2.0, 3.0],
            truth: [100.0, 3.0, -4.0, 3.0].map(|v| vec![v; 11]).to_vec(),
            estimate: [0.0, 5.0, -2.0, 5.0].map(|v| vec![v; 11]).to_vec(),
        };
        let (error, truth) = rms(&run, 1.0);
        assert_eq!(error, vec![2.0; 11]);
        approx::assert_abs_diff_eq!(truth[0], (34.0f64 / 3.0).sqrt(), epsilon = 1e-12);
    }

    /// The trapezoid lasts 7 s and, on the thesis arm, leaves the elbow's range.
    #[test]
    fn the_trapezoid_lasts_seven_seconds_and_leaves_the_thesis_elbow_range() {
        approx::assert_abs_diff_eq!(trapezoid(3).end_time_s(), 7.0, epsilon = 1e-12);
        assert!(check_limits(&robots::thesis()).is_err());
    }

    /// The high-pass corner is refused for an observer other than the linear
    /// one and outside the sensors' band, before anything runs.
    #[test]
    fn the_high_pass_is_checked_before_running() {
        let model = robots::thesis();
        let plan = |observer, hz| ObserverStudyPlan {
            observer,
            payload_delta_kg: 0.0,
            deflection_high_pass_hz: Some(hz),
            accelerometers: AccelerometerConfig::default(),
        };
        let refuse = |p: ObserverStudyPlan| run(&model, &p, &mut |_| {}).unwrap_err();
        assert_eq!(
            refuse(plan(ObserverChoice::Sliding, 0.5)),
            ObserverStudyError::HighPassNotLinear
        );
        assert!(matches!(
            refuse(plan(ObserverChoice::Linear, 2.0)),
            ObserverStudyError::HighPassOutsideBand { .. }
        ));
        for o in ObserverChoice::ALL {
            assert_eq!(ObserverChoice::from_key(o.key()), Some(o));
            assert_eq!(serde_json::to_value(o).unwrap(), o.key());
        }
    }

    /// On the thesis arm the quantities are the thesis observers' eleven, in
    /// the order and under the keys the JSON and CSV have always had; on the
    /// two-joint planar arm, two velocities and its two sensed links' (1, 2).
    #[test]
    fn the_quantities_are_sized_by_the_arm() {
        let keys =
            |arm: &dyn ArmModel| -> Vec<String> { quantities(arm).into_iter().map(|q| q.key).collect() };
        let thesis = [
            "thd1_rad_s",
            "thd2_rad_s",
            "thd3_rad_s",
            "d2y_mm",
            "d2z_mm",
            "d3y_mm",
            "d3z_mm",
            "d2yd_mm_s",
            "d2zd_mm_s",
            "d3yd_mm_s",
            "d3zd_mm_s",
        ];
        assert_eq!(keys(&robots::thesis()), thesis);
        let planar = robots::embedded_arm("planar-two-link").unwrap().unwrap();
        let planar_keys = keys(&*planar);
        assert_eq!(planar_keys.len(), 2 + 2 * 2 * 2);
        assert_eq!(planar_keys[..3], ["thd1_rad_s", "thd2_rad_s", "d1y_mm"]);
        assert_eq!(quantities(&*planar)[2].label, "δ1y vibration (mm)");
    }

    /// A plant whose joints or sensed links are not the design model's is
    /// refused before anything runs: its truth would not be the estimates' quantities.
    #[test]
    fn a_plant_of_another_layout_is_refused() {
        let planar = robots::embedded_arm("planar-two-link").unwrap().unwrap();
        let plan = ObserverStudyPlan {
            observer: ObserverChoice::Kalman,
            payload_delta_kg: 0.0,
            deflection_high_pass_hz: None,
            accelerometers: AccelerometerConfig::default(),
        };
        let designs = Designs::new(&robots::thesis());
        let err = run_on(&designs, Some(&*planar), &plan, &mut |_| {}).unwrap_err();
        assert!(
            matches!(
                err,
                ObserverStudyError::PlantLayout {
                    plant_joints: 2,
                    design_joints: 3,
                    ..
                }
            ),
            "{err}"
        );
    }
}
