//! The controllers the standard tests can run, by name, and the off-line
//! designs they share (the gain schedule of §8.7, the fixed LQR of §8.3),
//! computed once per nominal model however many runs use them.

use crate::arm_design::{self, DesignError, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use crate::control::Controller;
use crate::control::inverse_dynamics::{
    InverseDynamicsConfig, InverseDynamicsController, InverseDynamicsError,
};
use crate::control::lqr::{GainSource, LqrConfig, LqrController};
use crate::control::mrac::{MracConfig, MracController, MracError};
use crate::control::pd::{PdConfig, PdController};
use crate::gain_schedule::{Gain, GainSchedule, ScheduleDesign};
use crate::linearize::{LinearizeOptions, STATES};
use crate::model::Model;
use crate::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use std::sync::{Arc, Mutex, OnceLock};
use thiserror::Error;

/// Why a controller could not be built on the nominal model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildError {
    #[error(transparent)]
    Design(#[from] DesignError),
    #[error("MRAC design: {0}")]
    Mrac(#[from] MracError),
    #[error("inverse dynamics: {0}")]
    InverseDynamics(#[from] InverseDynamicsError),
}

/// A controller of the thesis, as the CLI and reports name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerChoice {
    /// Table 7.1 gains (Chapter 7).
    Pd,
    /// The high gains of §7.4.
    PdHigh,
    /// LQR designed at the fixed point of §8.5 (θ2 = 0, θ3 = 90°).
    Lqr,
    /// Gain-scheduled LQR of §8.7-8.8.
    GsLqr,
    /// Model reference adaptive control with the enhanced reference model (§9.8-9.10).
    Mrac,
    /// Adaptive inverse dynamics with the scheduled vibration regulator (eq 10.52, §10.11).
    InvGs,
}

impl ControllerChoice {
    /// Every controller, in the column order of Table 11.2 (LQR, not in the
    /// table, after GS-LQR).
    pub const ALL: [ControllerChoice; 6] = [
        ControllerChoice::Pd,
        ControllerChoice::PdHigh,
        ControllerChoice::GsLqr,
        ControllerChoice::Mrac,
        ControllerChoice::InvGs,
        ControllerChoice::Lqr,
    ];

    /// The controller whose [`ControllerChoice::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.key() == key)
    }

    /// Report key (`pd`, `pd-high`, `lqr`, `gs-lqr`), as in summary.json.
    pub fn key(self) -> &'static str {
        match self {
            ControllerChoice::Pd => "pd",
            ControllerChoice::PdHigh => "pd-high",
            ControllerChoice::Lqr => "lqr",
            ControllerChoice::GsLqr => "gs-lqr",
            ControllerChoice::Mrac => "mrac",
            ControllerChoice::InvGs => "inv-gs",
        }
    }

    /// Whether the controller reads the tip accelerometers (Table 11.1's sensors row).
    pub fn uses_accelerometers(self) -> bool {
        !matches!(self, ControllerChoice::Pd | ControllerChoice::PdHigh)
    }

    /// A fresh controller instance on the nominal model of `designs`.
    pub fn build(self, designs: &Designs) -> Result<Box<dyn Controller + Send>, BuildError> {
        let nominal = &designs.nominal;
        let estimator = || LinearizedEstimator::new(LinearizedEstimatorConfig::thesis(), nominal);
        Ok(match self {
            ControllerChoice::Pd => Box::new(PdController::new(PdConfig::thesis(), nominal)),
            ControllerChoice::PdHigh => Box::new(PdController::new(PdConfig::thesis_high(), nominal)),
            ControllerChoice::Lqr => Box::new(LqrController::new(
                LqrConfig::thesis_fixed(),
                GainSource::Fixed(Box::new(designs.fixed_lqr()?)),
                estimator(),
                nominal,
            )),
            ControllerChoice::GsLqr => Box::new(LqrController::new(
                LqrConfig::thesis_scheduled(),
                GainSource::Scheduled(designs.schedule(LqrConfig::thesis_scheduled().sample_period_s)?),
                estimator(),
                nominal,
            )),
            ControllerChoice::Mrac => Box::new(MracController::new(MracConfig::thesis(), nominal)?),
            ControllerChoice::InvGs => {
                let config = InverseDynamicsConfig::thesis();
                let schedule = designs.schedule(config.sample_period_s)?;
                Box::new(InverseDynamicsController::new(config, nominal, Some(schedule))?)
            }
        })
    }
}

/// The fixed LQR's design point of §8.5 (rad): θ2 = 0, θ3 = 90°.
pub const FIXED_LQR_DESIGN_POINT_RAD: [f64; 3] = [0.0, 0.0, std::f64::consts::FRAC_PI_2];

/// Off-line designs on one nominal model, computed on first use and shared
/// (thread-safe) by every controller built from them.
#[derive(Debug)]
pub struct Designs {
    nominal: Model,
    /// Gain schedules by sample time (s): 1 kHz for GS-LQR, 500 Hz for INV-GS.
    schedules: Mutex<Vec<(f64, Arc<GainSchedule>)>>,
    fixed_lqr: OnceLock<Result<Gain, DesignError>>,
}

impl Designs {
    pub fn new(nominal: &Model) -> Self {
        Designs {
            nominal: nominal.clone(),
            schedules: Mutex::new(Vec::new()),
            fixed_lqr: OnceLock::new(),
        }
    }

    pub fn nominal(&self) -> &Model {
        &self.nominal
    }

    /// The thesis' schedule (`ScheduleDesign::thesis`) discretised at
    /// `sample_time_s`, built on both cores the first time it is asked for.
    pub fn schedule(&self, sample_time_s: f64) -> Result<Arc<GainSchedule>, DesignError> {
        let mut schedules = self
            .schedules
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, s)) = schedules.iter().find(|(t, _)| *t == sample_time_s) {
            return Ok(s.clone());
        }
        let design = ScheduleDesign {
            sample_time_s,
            ..ScheduleDesign::thesis(&self.nominal)
        };
        let schedule = Arc::new(GainSchedule::build(&self.nominal, &design)?);
        schedules.push((sample_time_s, schedule.clone()));
        Ok(schedule)
    }

    /// The discrete LQR at [`FIXED_LQR_DESIGN_POINT_RAD`], thesis weights, 1 kHz.
    pub fn fixed_lqr(&self) -> Result<Gain, DesignError> {
        self.fixed_lqr
            .get_or_init(|| {
                let d = arm_design::lqr_at(
                    &self.nominal,
                    FIXED_LQR_DESIGN_POINT_RAD,
                    LinearizeOptions::default(),
                    &THESIS_STATE_WEIGHTS,
                    &THESIS_INPUT_WEIGHTS,
                    Some(LqrConfig::thesis_fixed().sample_period_s),
                )?;
                Ok(std::array::from_fn(|r| {
                    std::array::from_fn(|c| d.regulator.gain[(r, c)])
                }))
            })
            .clone()
    }
}

const _: () = assert!(STATES == 14);
