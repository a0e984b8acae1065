//! The standard tests of §11.3 as ready-made runs: the tracking manoeuvre and
//! the disturbance test, with a chosen controller and payload change.

pub use crate::controllers::ControllerChoice;
use crate::controllers::{BuildError, Designs};
use crate::metrics::{self, DisturbanceMeasures, TrackingMeasures};
use crate::model::{Model, ModelError};
use crate::plant::{Integrator, Plant, PlantOptions, PlantState};
use crate::sim::{self, RunConfig, RunLog, SimError, TipImpulse};
use crate::trajectory::Trajectory;
use serde::Serialize;
use thiserror::Error;

/// Start of the standard manoeuvre in model coordinates: the vertical home
/// (operator angles 0, 0, 0; docs/conventions.md §2), degrees.
pub const STANDARD_START_DEG: [f64; 3] = [0.0, 90.0, 0.0];
/// End of it: every joint 40° away, elbow up (operator 40°, 40°, 40°), degrees.
pub const STANDARD_END_DEG: [f64; 3] = [40.0, 50.0, -40.0];
/// Duration of the fifth-order step (s).
pub const STANDARD_RISE_TIME_S: f64 = 1.0;
/// When the disturbance test's impulse hits (s): after the controller has
/// held the posture for a while.
pub const DISTURBANCE_TIME_S: f64 = 0.5;
/// Recovery window observed after the impulse (s), eq 11.5.
pub const DISTURBANCE_WINDOW_S: f64 = 10.0;
/// Default impulse at the tip, [y, z] in the forearm frame (N·s).
pub const DEFAULT_IMPULSE_N_S: [f64; 2] = [0.5, 0.5];

/// Which standard test to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StandardTest {
    /// §11.3.1: 40° fifth-order steps in 1 s on every joint, ending elbow up.
    Tracking,
    /// §11.3.2: an impulsive load at the tip at the regulated end posture.
    Disturbance,
}

/// A complete experiment setup.
#[derive(Debug, Clone, PartialEq)]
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
    pub accelerometers: Option<crate::sensors::AccelerometerConfig>,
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
                .then(crate::sensors::AccelerometerConfig::default),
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Measures {
    Tracking(TrackingMeasures),
    Disturbance(DisturbanceMeasures),
}

impl Measures {
    pub fn named(&self) -> Vec<metrics::NamedMeasure> {
        match self {
            Measures::Tracking(m) => m.named(),
            Measures::Disturbance(m) => m.named(),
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

#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentResult {
    pub log: RunLog,
    pub measures: Measures,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// The message includes the build error's; it is not also the
    /// `source`, so an error chain (`{:#}`) says it once.
    #[error("controller design failed: {0}")]
    Controller(BuildError),
}

impl From<BuildError> for ExperimentError {
    fn from(e: BuildError) -> Self {
        ExperimentError::Controller(e)
    }
}

/// The standard manoeuvre of §11.3.1 in model coordinates (rad).
pub fn standard_manoeuvre() -> Trajectory {
    Trajectory::hold(STANDARD_START_DEG.map(f64::to_radians))
        .then_step(STANDARD_END_DEG.map(f64::to_radians), STANDARD_RISE_TIME_S)
        .expect("the standard manoeuvre is well formed")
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
    let plant_model = designs
        .nominal()
        .with_payload_delta(experiment.payload_delta_kg)?;
    let mut controller = experiment.controller.build(designs)?;
    let end = STANDARD_END_DEG.map(f64::to_radians);
    let (trajectory, start, impulse) = match experiment.test {
        StandardTest::Tracking => (
            standard_manoeuvre(),
            STANDARD_START_DEG.map(f64::to_radians),
            None,
        ),
        StandardTest::Disturbance => (
            Trajectory::hold(end),
            end,
            Some(TipImpulse {
                time_s: DISTURBANCE_TIME_S,
                impulse_n_s: experiment.impulse_n_s,
            }),
        ),
    };
    let config = RunConfig {
        duration_s: experiment.duration(),
        log_period_s: experiment.log_period_s,
        initial_state: PlantState::at_rest(&plant_model, start),
        trajectory,
        impulse,
        accelerometers: experiment.accelerometers,
    };
    let mut plant = Plant::new(plant_model, experiment.integrator, PlantOptions::default());
    let log = sim::run(&mut plant, controller.as_mut(), &config, progress)?;
    let measures = match experiment.test {
        StandardTest::Tracking => Measures::Tracking(metrics::tracking_measures(&log, STANDARD_RISE_TIME_S)),
        StandardTest::Disturbance => Measures::Disturbance(metrics::disturbance_measures(
            &log,
            DISTURBANCE_TIME_S,
            DISTURBANCE_WINDOW_S,
        )),
    };
    Ok(ExperimentResult { log, measures })
}
