//! The standard tests of §11.3 as ready-made runs: the tracking manoeuvre and
//! the disturbance test, with a chosen controller and payload change.

use crate::metrics::{self, DisturbanceMeasures, TrackingMeasures};
pub use flexarm_control::controllers::ControllerChoice;
use flexarm_control::controllers::{BuildError, ControllerSettings, Designs};
use flexarm_control::shaping::command::Shaping;
use flexarm_model::arm::ArmModel;
use flexarm_model::joint_limits::{JointLimits, OutsideLimits, TrajectoryOutsideLimits};
use flexarm_model::model::{Model, ModelError};
use flexarm_model::motion::Reference;
use flexarm_model::trajectory::Trajectory;
pub use flexarm_model::trajectory::{
    OTHER_ARM_STEP_DEG, STANDARD_END_DEG, STANDARD_RISE_TIME_S, STANDARD_START_DEG, standard_manoeuvre,
};
use flexarm_rt::faults::Fault;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sim::{RunConfig, RunLog, SignalSample, SimError, TipImpulse};
use flexarm_sim::small_deflection;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use thiserror::Error;

/// When the disturbance test's impulse hits (s): after the controller has
/// held the posture for a while.
pub const DISTURBANCE_TIME_S: f64 = 0.5;
/// Recovery window observed after the impulse (s), eq 11.5.
pub const DISTURBANCE_WINDOW_S: f64 = 10.0;
/// Default impulse at the tip, [y, z] in the forearm frame (N·s).
pub const DEFAULT_IMPULSE_N_S: [f64; 2] = [0.5, 0.5];

/// Turns off the controllers' compensation of what `plant` leaves out: the
/// gravity compensation of PD, LQR, GS-LQR and MRAC without gravity, every
/// friction compensation (and its dither) without joint friction. The thesis
/// ran its gravity- and friction-free step responses so (§7.4, §8.5); the
/// inverse dynamics (INV-GS) keeps its model's gravity, which is part of its
/// computed torque.
pub fn match_compensation_to_plant(settings: &mut ControllerSettings, plant: PlantOptions) {
    let ControllerSettings {
        pd,
        pd_high,
        lqr,
        gs_lqr,
        mrac,
        inv_gs,
    } = settings;
    if !plant.gravity {
        pd.gravity_compensation = false;
        pd_high.gravity_compensation = false;
        lqr.gravity_compensation = false;
        gs_lqr.gravity_compensation = false;
        mrac.gravity_compensation = false;
    }
    if !plant.joint_friction {
        pd.friction_compensation = None;
        pd_high.friction_compensation = None;
        lqr.friction_compensation = None;
        gs_lqr.friction_compensation = None;
        mrac.friction_compensation = None;
        inv_gs.friction_compensation = None;
    }
}

/// Which standard test to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StandardTest {
    /// §11.3.1: 40° fifth-order steps in 1 s on every joint, ending elbow up.
    Tracking,
    /// §11.3.2: an impulsive load at the tip at the regulated end posture.
    Disturbance,
}

impl StandardTest {
    /// Both tests, in the order of Tables 11.2 and 11.3.
    pub const ALL: [StandardTest; 2] = [StandardTest::Tracking, StandardTest::Disturbance];

    /// The test whose [`StandardTest::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.key() == key)
    }

    /// Report key (`tracking`, `disturbance`), as in summary.json, runs.csv and
    /// the representative runs' folder names; also its serde name.
    pub fn key(self) -> &'static str {
        match self {
            StandardTest::Tracking => "tracking",
            StandardTest::Disturbance => "disturbance",
        }
    }
}

/// A complete experiment setup.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    pub test: StandardTest,
    pub controller: ControllerChoice,
    /// Added to the plant's tip mass; the controller keeps the nominal model.
    pub payload_delta_kg: f64,
    pub integrator: Integrator,
    /// Simulated time (s); the tests' defaults when `None`.
    pub duration_s: Option<f64>,
    pub log_period_s: f64,
    pub impulse_n_s: [f64; 2],
    /// Tip accelerometers; [`Experiment::new`] fits them to the controllers
    /// that use them (§8.4) and leaves them off for PD.
    pub accelerometers: Option<flexarm_sim::sensors::AccelerometerConfig>,
    /// Run even if the test's reference leaves the robot's joint ranges,
    /// recording a warning instead of refusing ([`ExperimentError::OutsideLimits`]).
    pub allow_outside_limits: bool,
    /// The plant's switches (all on by default): gravity and friction off
    /// for the step responses of §7.4 and §8.5 ([`crate::scenarios`]).
    #[serde(default)]
    pub plant_options: PlantOptions,
    /// Watch the sensors as the runtime does (`flexarm_rt::faults`) and fall
    /// back to PD with gravity and friction compensation on a sensor fault
    /// (§12.2.4's reconfiguration); off, a run is what the simulator always did.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub sensor_fallback: bool,
}

impl Experiment {
    pub fn new(test: StandardTest, controller: ControllerChoice) -> Self {
        Experiment {
            test,
            controller,
            payload_delta_kg: 0.0,
            integrator: Integrator::default(),
            duration_s: None,
            log_period_s: 1e-3,
            impulse_n_s: DEFAULT_IMPULSE_N_S,
            accelerometers: controller
                .uses_accelerometers()
                .then(flexarm_sim::sensors::AccelerometerConfig::default),
            allow_outside_limits: false,
            plant_options: PlantOptions::default(),
            sensor_fallback: false,
        }
    }

    /// Simulated time: 10 s for tracking (§11.3.1), the impulse plus 10 s of recovery.
    pub fn duration(&self) -> f64 {
        self.duration_s.unwrap_or(match self.test {
            StandardTest::Tracking => 10.0,
            StandardTest::Disturbance => DISTURBANCE_TIME_S + DISTURBANCE_WINDOW_S,
        })
    }
}

/// The measures of whichever test ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Measures {
    Tracking(TrackingMeasures),
    Disturbance(DisturbanceMeasures),
    /// A user's motion, shaped or not ([`crate::motion_runs`]).
    Motion(crate::motion_runs::MotionMeasures),
    /// One of the thesis' other experiments ([`crate::scenarios`]).
    Scenario(crate::scenarios::ScenarioMeasures),
}

impl Measures {
    pub fn named(&self) -> Vec<metrics::NamedMeasure> {
        match self {
            Measures::Tracking(m) => m.named(),
            Measures::Disturbance(m) => m.named(),
            Measures::Motion(m) => m.named(),
            Measures::Scenario(m) => m.named(),
        }
    }
}

/// Table 11.2 (experimental): the published numbers to
/// compare a tracking run with, keyed as [`metrics::TrackingMeasures::named`].
/// `None` when the thesis has no column for the case.
pub fn thesis_table_11_2(controller: ControllerChoice, payload_delta_kg: f64) -> Option<[f64; 10]> {
    // Table 11.2 has the nominal payload and +0.5 kg.
    let case = [0.0, 0.5].iter().position(|d| *d == payload_delta_kg)?;
    let columns = match controller {
        ControllerChoice::Pd => [
            [2.4, 0.4, 1.9, 8.2, 7.4, 4.1, 2.6, 2.0, 5.5, 5.0],
            [4.5, 1.9, 3.5, 10.5, 9.8, 6.5, 4.5, 4.0, 8.1, 7.2],
        ],
        ControllerChoice::PdHigh => [
            [-0.5, -0.1, 0.0, 3.6, 1.9, 1.5, 3.5, 4.8, 15.2, 8.5],
            [-0.5, -1.0, 0.5, 4.1, 3.2, 1.8, 6.5, 5.1, 17.5, 9.2],
        ],
        ControllerChoice::GsLqr => [
            [-0.4, 0.2, 0.9, 5.0, 4.2, 2.3, 1.1, 3.2, 1.3, 4.2],
            [-0.1, 0.9, 1.4, 3.0, 7.0, 4.5, 2.5, 6.2, 3.2, 7.5],
        ],
        ControllerChoice::Mrac => [
            [-0.2, 0.1, -0.1, 6.0, 2.0, 1.4, 1.2, 1.5, 3.8, 4.5],
            [-0.2, 0.3, -0.0, 6.0, 4.5, 1.0, 1.3, 1.7, 4.0, 4.8],
        ],
        ControllerChoice::InvGs => [
            [-1.6, 0.9, 0.1, -2.0, -2.7, -2.8, 1.4, 2.7, 4.0, 4.8],
            [-0.1, 1.0, 0.1, -1.0, -2.8, -2.0, 1.5, 2.5, 5.2, 4.7],
        ],
        ControllerChoice::Lqr => return None,
    };
    let column = columns[case];
    Some(column)
}

/// Table 11.2's column for a run: for a tracking run of a three-joint arm
/// with gravity and friction on, as the thesis' arm had them (the thesis'
/// measures, in the order of `named()`), `None` otherwise.
pub fn thesis_reference(experiment: &Experiment, measures: &Measures) -> Option<[f64; 10]> {
    match measures {
        // The thesis measured its arm with gravity and friction.
        _ if experiment.plant_options != PlantOptions::default() => None,
        Measures::Tracking(m) if m.steady_state_error_deg.len() == 3 => {
            thesis_table_11_2(experiment.controller, experiment.payload_delta_kg)
        }
        _ => None,
    }
}

/// The thesis' experimental value of the `index`-th measure (in the order of
/// `named()`) for a test, controller and payload change: Table 11.2 for
/// tracking; `None` for the disturbance test, whose Table 11.3 did not survive
/// the text's OCR in a readable form.
pub fn thesis_value(
    test: StandardTest,
    controller: ControllerChoice,
    payload_delta_kg: f64,
    index: usize,
) -> Option<f64> {
    match test {
        StandardTest::Tracking => {
            thesis_table_11_2(controller, payload_delta_kg).and_then(|t| t.get(index).copied())
        }
        StandardTest::Disturbance => None,
    }
}

/// Table 11.1's maximum allowable sampling rate on the thesis' 33 MFLOPS DSP
/// (Hz), for the controllers it lists.
pub fn thesis_table_11_1_max_rate_hz(controller: ControllerChoice) -> Option<f64> {
    match controller {
        ControllerChoice::Pd | ControllerChoice::PdHigh => Some(10e3),
        ControllerChoice::GsLqr => Some(6e3),
        ControllerChoice::Mrac => Some(2.5e3),
        ControllerChoice::InvGs => Some(700.0),
        ControllerChoice::Lqr => None,
    }
}

/// What a run gives (Serialize only, see [`crate::comparison::CaseResult`]):
/// the standard tests' [`Measures`], or a motion run's own
/// ([`crate::motion_runs::MotionMeasures`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentResult<M = Measures> {
    pub log: RunLog,
    pub measures: M,
    /// What makes the numbers doubtful, one sentence each: a reference
    /// outside the joint ranges (allowed by the experiment), deflections
    /// beyond the small-deflection model ([`flexarm_sim::small_deflection`]).
    pub warnings: Vec<String>,
    /// The sensor faults detected where [`Experiment::sensor_fallback`] is on.
    pub faults: Vec<Fault>,
}

impl<M> ExperimentResult<M> {
    /// The same run with its measures turned by `f`.
    pub fn map_measures<N>(self, f: impl FnOnce(M) -> N) -> ExperimentResult<N> {
        ExperimentResult {
            log: self.log,
            measures: f(self.measures),
            warnings: self.warnings,
            faults: self.faults,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// A motion that leaves the plant's limits or its workspace ([`crate::motion_runs`]).
    #[error(transparent)]
    Motion(#[from] flexarm_model::motion::MotionError),
    /// The message includes the build error's; it is not also the
    /// `source`, so an error chain (`{:#}`) says it once.
    #[error("controller design failed: {0}")]
    Controller(BuildError),
    /// Refused before running unless [`Experiment::allow_outside_limits`].
    #[error("the {test} test leaves the joint range of robot {robot:?}: {outside}")]
    OutsideLimits {
        test: &'static str,
        robot: String,
        outside: TrajectoryOutsideLimits,
    },
    /// A controller designed at angles outside the joint ranges (an
    /// experiment file's `design_point_deg`); refused like the reference.
    #[error("the {controller} controller's design point (design_point_deg): {outside}")]
    DesignPointOutsideLimits {
        controller: &'static str,
        outside: OutsideLimits,
    },
}

impl From<BuildError> for ExperimentError {
    fn from(e: BuildError) -> Self {
        ExperimentError::Controller(e)
    }
}

/// The joint reference of a standard test in model coordinates (rad) for an
/// arm of `joints` joints: on three joints (base, shoulder, elbow) the
/// manoeuvre of §11.3.1, or a hold of its end posture for the disturbance
/// test; on another number, every joint from 0 to [`OTHER_ARM_STEP_DEG`] by
/// the same fifth-order step in [`STANDARD_RISE_TIME_S`] (docs/conventions.md §8),
/// or a hold there.
pub fn reference(test: StandardTest, joints: usize) -> Trajectory {
    if joints == STANDARD_END_DEG.len() {
        return match test {
            StandardTest::Tracking => standard_manoeuvre(),
            StandardTest::Disturbance => Trajectory::hold(STANDARD_END_DEG.map(f64::to_radians)),
        };
    }
    let end = vec![OTHER_ARM_STEP_DEG.to_radians(); joints];
    match test {
        StandardTest::Tracking => Trajectory::hold(vec![0.0; joints]).then_step(end, STANDARD_RISE_TIME_S),
        StandardTest::Disturbance => Ok(Trajectory::hold(end)),
    }
    .expect("finite angles and a positive rise time")
}

/// `Err` when `test`'s reference leaves `model`'s joint ranges: [`run_with`]
/// checks it before designing or simulating anything, so a robot whose
/// limits exclude the standard manoeuvre is refused, not run.
pub fn check_limits(arm: &dyn ArmModel, test: StandardTest) -> Result<(), ExperimentError> {
    JointLimits::of(arm)
        .check_trajectory(&reference(test, arm.dims().joints))
        .map_err(|outside| ExperimentError::OutsideLimits {
            test: test.key(),
            robot: arm.name().to_string(),
            outside,
        })
}

/// `Err` when `controller` is designed at one configuration (the fixed
/// LQR, §8.5; the MRAC's reference model, §9.8) outside `designs`' joint ranges.
pub fn check_design_point(designs: &Designs, controller: ControllerChoice) -> Result<(), ExperimentError> {
    let settings = designs.settings();
    let theta = match controller {
        ControllerChoice::Lqr => settings.lqr.design_angles_rad,
        ControllerChoice::Mrac => settings.mrac.design_angles_rad,
        _ => return Ok(()),
    };
    JointLimits::of(&**designs.arm())
        .check(&theta)
        .map_err(|outside| ExperimentError::DesignPointOutsideLimits {
            controller: controller.key(),
            outside,
        })
}

/// Runs `experiment` on a plant built from `nominal` (plus the payload change)
/// under a controller built on `nominal`, designing what it needs afresh.
pub fn run(
    nominal: &Model,
    experiment: &Experiment,
    progress: &mut dyn FnMut(f64),
) -> Result<ExperimentResult, ExperimentError> {
    run_with(&Designs::new(nominal), experiment, progress)
}

/// [`run`] with designs shared between runs (a comparison's repeats).
pub fn run_with(
    designs: &Designs,
    experiment: &Experiment,
    progress: &mut dyn FnMut(f64),
) -> Result<ExperimentResult, ExperimentError> {
    run_on(designs, None, experiment, progress)
}

/// [`run_with`] on a simulated arm other than the design model: the plant
/// is built from `plant` (any arm; the design model when `None`) carrying
/// the experiment's payload change, with its own sensors; the controllers
/// are designed on `designs`' model as always (issue 11 §4).
pub fn run_on(
    designs: &Designs,
    plant: Option<&dyn ArmModel>,
    experiment: &Experiment,
    progress: &mut dyn FnMut(f64),
) -> Result<ExperimentResult, ExperimentError> {
    let plant_arm = plant_arm(designs, plant, experiment)?;
    let trajectory = reference(experiment.test, plant_arm.dims().joints);
    let impulse = (experiment.test == StandardTest::Disturbance).then_some(TipImpulse {
        time_s: DISTURBANCE_TIME_S,
        impulse_n_s: experiment.impulse_n_s,
    });
    let checks = [
        check_limits(&*plant_arm, experiment.test),
        check_design_point(designs, experiment.controller),
    ];
    let run = Run {
        plant_arm,
        reference: trajectory.into(),
        shaping: Shaping::None,
        duration_s: experiment.duration(),
        impulse,
    };
    simulate(
        designs,
        run,
        experiment,
        checks,
        progress,
        |signals| match experiment.test {
            StandardTest::Tracking => {
                Measures::Tracking(metrics::tracking_measures(signals, STANDARD_RISE_TIME_S))
            }
            StandardTest::Disturbance => Measures::Disturbance(metrics::disturbance_measures(
                signals,
                DISTURBANCE_TIME_S,
                DISTURBANCE_WINDOW_S,
            )),
        },
    )
}

/// The simulated arm of a run: `plant` (the design model when `None`)
/// carrying the experiment's payload change.
pub(crate) fn plant_arm(
    designs: &Designs,
    plant: Option<&dyn ArmModel>,
    experiment: &Experiment,
) -> Result<Arc<dyn ArmModel>, ExperimentError> {
    let delta = experiment.payload_delta_kg;
    Ok(match plant {
        None => designs.arm().with_payload_delta(delta)?,
        Some(arm) => arm.with_payload_delta(delta)?,
    })
}

/// What one run follows on which arm, for how long, with which disturbance.
pub(crate) struct Run {
    pub plant_arm: Arc<dyn ArmModel>,
    pub reference: Reference,
    /// How the reference is shaped before the controller sees it.
    pub shaping: Shaping,
    pub duration_s: f64,
    pub impulse: Option<TipImpulse>,
}

/// Runs `experiment`'s controller on `run`: `checks` that failed refuse the
/// run unless the experiment allows it (then they are warnings); the
/// measures come from the full-rate signals by `measures`.
pub(crate) fn simulate<M>(
    designs: &Designs,
    run: Run,
    experiment: &Experiment,
    checks: impl IntoIterator<Item = Result<(), ExperimentError>>,
    progress: &mut dyn FnMut(f64),
    measures: impl FnOnce(&[SignalSample]) -> M,
) -> Result<ExperimentResult<M>, ExperimentError> {
    let mut warnings = Vec::new();
    for err in checks.into_iter().filter_map(Result::err) {
        if !experiment.allow_outside_limits {
            return Err(err);
        }
        warnings.push(err.to_string());
    }
    let mut controller = experiment.controller.build(designs)?;
    let plant = Plant::new(
        Arc::clone(&run.plant_arm),
        experiment.integrator,
        experiment.plant_options,
    );
    // At rest on the arm simulated: straight links without gravity.
    let config = RunConfig {
        duration_s: run.duration_s,
        log_period_s: experiment.log_period_s,
        initial_state: PlantState::at_rest(plant.arm(), run.reference.initial_angles_rad()),
        trajectory: run.reference,
        shaping: run.shaping,
        impulse: run.impulse,
        accelerometers: experiment.accelerometers,
    };
    let (log, faults) = match experiment.sensor_fallback {
        false => (
            flexarm_rt::simulation::run(plant, controller.as_mut(), &config, progress)?,
            Vec::new(),
        ),
        true => {
            let mut fallback = ControllerChoice::fallback_pd(designs, controller.sample_period_s())?;
            let monitor = flexarm_rt::faults::MonitorSettings::default();
            flexarm_rt::simulation::run_monitored(
                plant,
                controller.as_mut(),
                fallback.as_mut(),
                monitor,
                &config,
                progress,
            )?
        }
    };
    let measures = measures(&log.signals);
    if let Err(beyond) = small_deflection::check_run(&*run.plant_arm, &log) {
        warnings.push(beyond.to_string());
    }
    Ok(ExperimentResult {
        log,
        measures,
        warnings,
        faults,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robot::RobotSpec;
    use flexarm_model::robots;

    /// Table 11.2 was measured with gravity and friction: a run without
    /// either is not set beside it.
    #[test]
    fn a_run_without_gravity_or_friction_has_no_thesis_column() {
        let measures = Measures::Tracking(TrackingMeasures {
            steady_state_error_deg: vec![metrics::Measure::Value(0.0); 3],
            ..metrics::tracking_measures(&[], STANDARD_RISE_TIME_S)
        });
        let mut experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
        assert_eq!(
            thesis_reference(&experiment, &measures),
            thesis_table_11_2(ControllerChoice::Pd, 0.0)
        );
        assert!(thesis_reference(&experiment, &measures).is_some());
        experiment.plant_options.gravity = false;
        assert_eq!(thesis_reference(&experiment, &measures), None);
    }

    /// The thesis robot with one line of its file changed.
    fn thesis_with(from: &str, to: &str) -> Model {
        let text = robots::embedded_text("thesis").unwrap().replacen(from, to, 1);
        flexarm_model::compile(&RobotSpec::from_toml_str("changed.toml", &text).unwrap()).unwrap()
    }

    /// A shoulder stopping at 80° cannot start the manoeuvre at the vertical
    /// home (θ2 = 90°): refused before anything runs, naming the joint and the
    /// time; its disturbance test (θ2 = 50°) is inside and runs; allowed, the
    /// tracking test runs and records why its numbers are doubtful.
    #[test]
    fn a_robot_whose_limits_exclude_the_manoeuvre_is_refused_before_running() {
        // The shoulder's is the first upper limit of 90° in the file.
        let model = thesis_with("upper_limit_deg = 90.0\n", "upper_limit_deg = 80.0\n");
        let mut experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
        experiment.duration_s = Some(0.01);
        let mut calls = 0;
        let err = run(&model, &experiment, &mut |_| calls += 1).unwrap_err();
        assert_eq!(calls, 0, "nothing ran");
        let ExperimentError::OutsideLimits { outside, .. } = &err else {
            panic!("{err}");
        };
        assert_eq!(
            (outside.time_s, outside.outside.joint.as_str()),
            (0.0, "shoulder")
        );
        assert!(
            err.to_string()
                .contains("shoulder angle 90.000° is above its limit 80.000°"),
            "{err}"
        );
        let mut disturbance = experiment.clone();
        disturbance.test = StandardTest::Disturbance;
        assert!(
            run(&model, &disturbance, &mut |_| {})
                .unwrap()
                .warnings
                .is_empty()
        );
        experiment.allow_outside_limits = true;
        let result = run(&model, &experiment, &mut |_| calls += 1).unwrap();
        assert!(calls > 0);
        assert_eq!(result.warnings, vec![err.to_string()]);
    }

    /// An LQR designed at an elbow of 120° (beyond the thesis' 90°) is refused
    /// before running, naming the controller and the key; PD has no design point.
    #[test]
    fn a_design_point_outside_the_limits_is_refused() {
        let model = robots::thesis();
        let mut settings = flexarm_control::controllers::ControllerSettings::thesis();
        settings.lqr.design_angles_rad = [0.0, 0.0, 120f64.to_radians()];
        let designs = Designs::with_settings(&model, settings);
        let mut experiment = Experiment::new(StandardTest::Disturbance, ControllerChoice::Lqr);
        experiment.duration_s = Some(0.01);
        let err = run_with(&designs, &experiment, &mut |_| {}).unwrap_err();
        assert!(matches!(
            err,
            ExperimentError::DesignPointOutsideLimits {
                controller: "lqr",
                ..
            }
        ));
        assert!(
            err.to_string()
                .contains("design_point_deg): elbow angle 120.000° is above its limit 90.000°"),
            "{err}"
        );
        assert!(check_design_point(&designs, ControllerChoice::Pd).is_ok());
    }

    /// A forearm of EI = 0.5 N·m² hangs 3.2 m below a 0.635 m tube at the
    /// disturbance posture: the run says so in its warnings.
    #[test]
    fn a_run_beyond_small_deflections_is_flagged() {
        let model = thesis_with("bending_rigidity_n_m2 = 140.0", "bending_rigidity_n_m2 = 0.5");
        let mut experiment = Experiment::new(StandardTest::Disturbance, ControllerChoice::Pd);
        experiment.duration_s = Some(0.01);
        let result = run(&model, &experiment, &mut |_| {}).unwrap();
        assert_eq!(result.warnings.len(), 1, "{:?}", result.warnings);
        let text = &result.warnings[0];
        assert!(text.contains("largest deflection in the run: link3"), "{text}");
        let thesis = run(&robots::thesis(), &experiment, &mut |_| {}).unwrap();
        assert!(thesis.warnings.is_empty(), "{:?}", thesis.warnings);
    }

    /// The measures come from the full-rate signals: logging every sample or
    /// one row a second gives the same numbers to the bit.
    #[test]
    fn measures_do_not_depend_on_the_log_rate() {
        let designs = Designs::new(&robots::thesis());
        let mut e = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
        e.duration_s = Some(2.0);
        let dense = run_with(&designs, &e, &mut |_| {}).unwrap();
        e.log_period_s = 1.0;
        let sparse = run_with(&designs, &e, &mut |_| {}).unwrap();
        assert_eq!(sparse.log.rows.len(), 3, "rows at 0, 1, 2 s");
        assert!(dense.log.rows.len() > 1000);
        assert_eq!(dense.measures, sparse.measures);
        // The peak error is mid-manoeuvre, between the sparse rows.
        let Measures::Tracking(m) = dense.measures else {
            unreachable!()
        };
        let peak = m.max_tracking_error_deg[0].value().unwrap().abs();
        let at_rows = sparse
            .log
            .rows
            .iter()
            .map(|r| (r.reference_rad[0] - r.joint_angles_rad[0]).to_degrees().abs())
            .fold(0.0, f64::max);
        assert!(peak > 2.0 * at_rows, "{peak} vs {at_rows}");
        // The signals pass through every logged row (same clock, same state).
        let rows = &dense.log.rows[..dense.log.rows.len() - 1];
        let mut signals = dense.log.signals.iter();
        for row in rows {
            let s = signals
                .find(|s| s.time_s == row.time_s)
                .expect("a signal sample at each row's time");
            assert_eq!(s.tip_vibration_m, row.tip_vibration_m, "at {} s", row.time_s);
        }
    }

    /// A controller rate that leaves fewer than a few samples in the run is refused.
    #[test]
    fn too_few_controller_samples_are_refused() {
        let designs = Designs::new(&robots::thesis());
        let mut e = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
        // PD runs at 5 kHz: 1 ms is 5 samples.
        e.duration_s = Some(1e-3);
        let err = run_with(&designs, &e, &mut |_| {}).unwrap_err();
        assert!(
            matches!(
                err,
                ExperimentError::Simulation(SimError::TooFewSamples { samples: 5, .. })
            ),
            "{err}"
        );
        assert!(err.to_string().contains("at least 10"), "{err}");
    }
}
