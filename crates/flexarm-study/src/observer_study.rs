//! The observer study of §8.4 and §8.9: a state observer watches the
//! high-gain PD on the trapezoidal trajectory of Figure 8.29, and its
//! estimates are compared with the true states (`flexarm observe`).
//!
//! The trajectory (Figure 8.29 gives its shape, not its numbers): from the
//! observers' linearisation point θ = (0°, 0°, 90°), a 1.5 s hold while the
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

use flexarm_control::observers::least_squares::{LeastSquaresConfig, LeastSquaresEstimator};
use flexarm_control::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use flexarm_control::observers::phase_compensation::PhaseCompensation;
use flexarm_control::observers::quasi_linear::{ObserverError, QuasiLinearConfig, QuasiLinearObserver};
use flexarm_control::observers::sliding::{SlidingObserver, THESIS_SWITCHING_GAIN};
use flexarm_control::observers::watch::{ObservedController, TimedEstimate};
use flexarm_control::observers::{Observer, StateEstimate};
use flexarm_control::pd::{PdConfig, PdController};
use flexarm_model::arm::ArmModel;
use flexarm_model::joint_limits::{JointLimits, TrajectoryOutsideLimits};
use flexarm_model::model::{Model, ModelError};
use flexarm_model::trajectory::Trajectory;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::{self, LogRow, RunConfig, SimError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use thiserror::Error;

/// Start and end of the trapezoid: the observers' linearisation point (rad).
const START: [f64; 3] = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
/// Hold before the motion (s): the sensors' band-pass settles; the RMS window starts here.
pub const SETTLE_S: f64 = 1.5;
/// Joint excursion of the trapezoid (rad) and its ramp time (s).
const EXCURSION_RAD: f64 = 0.5;
const RAMP_S: f64 = 1.0;
const TOP_HOLD_S: f64 = 2.0;
const END_HOLD_S: f64 = 1.5;

/// The compared quantities, key and label (display units), in the order of
/// every `[f64; 11]` of this module: joint velocities, vibration, vibration rates.
pub const QUANTITIES: [(&str, &str); 11] = [
    ("thd1_rad_s", "θ̇1 (rad/s)"),
    ("thd2_rad_s", "θ̇2 (rad/s)"),
    ("thd3_rad_s", "θ̇3 (rad/s)"),
    ("d2y_mm", "δ2y vibration (mm)"),
    ("d2z_mm", "δ2z vibration (mm)"),
    ("d3y_mm", "δ3y vibration (mm)"),
    ("d3z_mm", "δ3z vibration (mm)"),
    ("d2yd_mm_s", "δ̇2y vibration rate (mm/s)"),
    ("d2zd_mm_s", "δ̇2z vibration rate (mm/s)"),
    ("d3yd_mm_s", "δ̇3y vibration rate (mm/s)"),
    ("d3zd_mm_s", "δ̇3z vibration rate (mm/s)"),
];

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
}

impl ObserverChoice {
    /// Every observer, in the order of Chapter 8.
    pub const ALL: [ObserverChoice; 4] = [
        ObserverChoice::Ls,
        ObserverChoice::Linear,
        ObserverChoice::QuasiLinear,
        ObserverChoice::Sliding,
    ];

    /// The observer whose [`ObserverChoice::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.key() == key)
    }

    /// Report key (`ls`, `linear`, `quasi-linear`, `sliding`).
    pub fn key(self) -> &'static str {
        match self {
            ObserverChoice::Ls => "ls",
            ObserverChoice::Linear => "linear",
            ObserverChoice::QuasiLinear => "quasi-linear",
            ObserverChoice::Sliding => "sliding",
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
}

/// True and estimated quantities ([`QUANTITIES`], display units), one array
/// per controller sample that has an estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservedRun {
    pub time_s: Vec<f64>,
    pub truth: Vec<[f64; 11]>,
    pub estimate: Vec<[f64; 11]>,
}

/// A finished study: the run and its RMS values over [`ObserverStudy::window_s`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObserverStudy {
    pub plan: ObserverStudyPlan,
    /// The watched controller's name (the high-gain PD).
    pub controller: String,
    /// The RMS window: [`SETTLE_S`] to the end of the record (s).
    pub window_s: [f64; 2],
    /// RMS of estimate − truth per quantity.
    pub rms_error: [f64; 11],
    /// RMS of the truth per quantity, for scale.
    pub rms_true: [f64; 11],
    pub run: ObservedRun,
}

/// What `flexarm observe --json` prints: the study without its time series,
/// the RMS values keyed by [`QUANTITIES`].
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
        let table = |values: &[f64; 11]| {
            QUANTITIES
                .iter()
                .zip(values)
                .map(|((key, _), v)| (key.to_string(), *v))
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
    Simulation(#[from] SimError),
    #[error("the deflection high-pass applies to the linear observer only")]
    HighPassNotLinear,
    #[error(
        "the deflection high-pass corner must lie between 0 and the accelerometers' {band_low_hz} Hz, got {corner_hz}"
    )]
    HighPassOutsideBand { corner_hz: f64, band_low_hz: f64 },
    /// A diverged estimate is an error, not a table of NaN.
    #[error(
        "observer {observer} diverged: the RMS error of its {quantity} estimate over {from_s}-{to_s:.1} s is {rms_error}"
    )]
    Diverged {
        observer: &'static str,
        quantity: &'static str,
        from_s: f64,
        to_s: f64,
        rms_error: f64,
    },
}

/// The trapezoid of Figure 8.29 (module docs).
pub fn trapezoid() -> Trajectory {
    let top = START.map(|a| a + EXCURSION_RAD);
    Trajectory::hold(START)
        .then_hold(SETTLE_S)
        .and_then(|t| t.then_step(top, RAMP_S))
        .and_then(|t| t.then_hold(TOP_HOLD_S))
        .and_then(|t| t.then_step(START, RAMP_S))
        .and_then(|t| t.then_hold(END_HOLD_S))
        .expect("the trapezoid's durations and angles are positive, finite constants")
}

/// `Err` when the trapezoid leaves `model`'s joint ranges (it does on the
/// thesis arm, module docs); [`run`] does not check it, the caller decides.
pub fn check_limits(model: &Model) -> Result<(), TrajectoryOutsideLimits> {
    JointLimits::of(model).check_trajectory(&trapezoid())
}

/// Runs the study of `plan` on a plant built from `nominal` (plus the
/// payload change), the controller and observer designed on `nominal`.
/// `progress` is called with the fraction simulated.
pub fn run(
    nominal: &Model,
    plan: &ObserverStudyPlan,
    progress: &mut dyn FnMut(f64),
) -> Result<ObserverStudy, ObserverStudyError> {
    run_on(nominal, None, plan, progress)
}

/// [`run`] on a simulated arm other than the design model: the plant is
/// built from `plant` (any arm; `nominal` when `None`) carrying the payload
/// change; the controller and observer are designed on `nominal`.
pub fn run_on(
    nominal: &Model,
    plant: Option<&dyn ArmModel>,
    plan: &ObserverStudyPlan,
    progress: &mut dyn FnMut(f64),
) -> Result<ObserverStudy, ObserverStudyError> {
    let sensor_band_hz = AccelerometerConfig::default().band_hz;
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
    let plant_model: Arc<dyn ArmModel> = match plant {
        None => Arc::new(nominal.with_payload_delta(plan.payload_delta_kg)?),
        Some(arm) => arm.with_payload_delta(plan.payload_delta_kg)?,
    };
    let pd = PdConfig::thesis_high();
    let period = pd.sample_period_s;
    let (log, estimates) = match plan.observer {
        ObserverChoice::Ls => {
            let config = LeastSquaresConfig {
                sample_period_s: period,
                ..LeastSquaresConfig::thesis()
            };
            let observer = LeastSquaresEstimator::new(config, nominal);
            watch(observer, &plant_model, nominal, progress)?
        }
        ObserverChoice::Linear => {
            let config = LinearizedEstimatorConfig {
                sample_period_s: period,
                phase_compensation: plan.deflection_high_pass_hz.map(|corner_hz| PhaseCompensation {
                    sensor_band_hz,
                    corner_hz,
                }),
                ..LinearizedEstimatorConfig::thesis()
            };
            let observer = LinearizedEstimator::new(config, nominal);
            watch(observer, &plant_model, nominal, progress)?
        }
        ObserverChoice::QuasiLinear => {
            let observer = QuasiLinearObserver::new(&QuasiLinearConfig::thesis(period), nominal)?;
            watch(observer, &plant_model, nominal, progress)?
        }
        ObserverChoice::Sliding => {
            let config = QuasiLinearConfig::thesis(period);
            let observer = SlidingObserver::new(&config, THESIS_SWITCHING_GAIN, nominal)?;
            watch(observer, &plant_model, nominal, progress)?
        }
    };
    let run = compare(&log, &estimates, &*plant_model);
    let end = run.time_s.last().copied().unwrap_or(0.0);
    let (rms_error, rms_true) = rms(&run, SETTLE_S);
    if let Some(((quantity, _), error)) = QUANTITIES.iter().zip(&rms_error).find(|(_, v)| !v.is_finite()) {
        return Err(ObserverStudyError::Diverged {
            observer: plan.observer.key(),
            quantity,
            from_s: SETTLE_S,
            to_s: end,
            rms_error: *error,
        });
    }
    Ok(ObserverStudy {
        plan: *plan,
        controller: pd.name,
        window_s: [SETTLE_S, end],
        rms_error,
        rms_true,
        run,
    })
}

/// Runs the high-gain PD with `observer` watching, logging every controller sample.
fn watch<O: Observer>(
    observer: O,
    plant_model: &Arc<dyn ArmModel>,
    nominal: &Model,
    progress: &mut dyn FnMut(f64),
) -> Result<(sim::RunLog, Vec<TimedEstimate>), SimError> {
    let trajectory = trapezoid();
    let duration = trajectory.end_time_s();
    let pd = PdController::new(PdConfig::thesis_high(), nominal);
    let period = PdConfig::thesis_high().sample_period_s;
    let mut watched = ObservedController::new(pd, observer, nominal, duration);
    let config = RunConfig {
        duration_s: duration,
        log_period_s: period,
        initial_state: PlantState::at_rest(&**plant_model, &START),
        trajectory,
        impulse: None,
        accelerometers: Some(AccelerometerConfig::default()),
    };
    let plant = Plant::new(
        Arc::clone(plant_model),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions::default(),
    );
    let log = sim::run(plant, &mut watched, &config, progress)?;
    Ok((log, watched.estimates().to_vec()))
}

/// True and estimated quantities (display units) at the logged samples that
/// have an estimate. The true vibration is δ minus the plant's static
/// deflection at the true angles; its rate the central difference of that.
fn compare(log: &sim::RunLog, estimates: &[TimedEstimate], plant: &dyn ArmModel) -> ObservedRun {
    let rows: Vec<&LogRow> = log.rows.iter().take(estimates.len()).collect();
    let mut rest = vec![0.0; plant.dims().coordinates];
    let vibration: Vec<[f64; 4]> = rows
        .iter()
        .map(|r| {
            plant.rest_configuration(&r.joint_angles_rad, &mut rest);
            let mut sag = [0.0; 4];
            plant.link_tip_deflections_m(&rest, &mut sag);
            std::array::from_fn(|i| r.deflections_m[i] - sag[i])
        })
        .collect();
    let n = rows.len();
    let rate = |k: usize, i: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (vibration[b][i] - vibration[a][i]) / (rows[b].time_s - rows[a].time_s)
    };
    let pack = |w: &[f64], d: [f64; 4], dd: [f64; 4]| -> [f64; 11] {
        std::array::from_fn(|i| match i {
            0..3 => w[i],
            3..7 => 1e3 * d[i - 3],
            _ => 1e3 * dd[i - 7],
        })
    };
    let truth = (0..n)
        .map(|k| {
            pack(
                &rows[k].joint_velocities_rad_s,
                vibration[k],
                std::array::from_fn(|i| rate(k, i)),
            )
        })
        .collect();
    let estimate = estimates[..n]
        .iter()
        .map(|e| {
            let StateEstimate {
                joint_velocities_rad_s,
                vibration_m,
                vibration_rates_m_s,
                ..
            } = e.estimate;
            pack(&joint_velocities_rad_s, vibration_m, vibration_rates_m_s)
        })
        .collect();
    ObservedRun {
        time_s: rows.iter().map(|r| r.time_s).collect(),
        truth,
        estimate,
    }
}

/// RMS of the estimation error and of the true values from `from_s` on.
fn rms(c: &ObservedRun, from_s: f64) -> ([f64; 11], [f64; 11]) {
    let window: Vec<usize> = (0..c.time_s.len()).filter(|&k| c.time_s[k] >= from_s).collect();
    let count = window.len().max(1) as f64;
    let mean_square = |f: &dyn Fn(usize, usize) -> f64, i: usize| {
        (window.iter().map(|&k| f(k, i).powi(2)).sum::<f64>() / count).sqrt()
    };
    let error = |k: usize, i: usize| c.estimate[k][i] - c.truth[k][i];
    let truth = |k: usize, i: usize| c.truth[k][i];
    (
        std::array::from_fn(|i| mean_square(&error, i)),
        std::array::from_fn(|i| mean_square(&truth, i)),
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
            truth: vec![[100.0; 11], [3.0; 11], [-4.0; 11], [3.0; 11]],
            estimate: vec![[0.0; 11], [5.0; 11], [-2.0; 11], [5.0; 11]],
        };
        let (error, truth) = rms(&run, 1.0);
        assert_eq!(error, [2.0; 11]);
        approx::assert_abs_diff_eq!(truth[0], (34.0f64 / 3.0).sqrt(), epsilon = 1e-12);
    }

    /// The trapezoid lasts 7 s and, on the thesis arm, leaves the elbow's range.
    #[test]
    fn the_trapezoid_lasts_seven_seconds_and_leaves_the_thesis_elbow_range() {
        approx::assert_abs_diff_eq!(trapezoid().end_time_s(), 7.0, epsilon = 1e-12);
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
}
