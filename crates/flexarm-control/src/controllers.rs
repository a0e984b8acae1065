//! The controllers the standard tests can run, by name, and the off-line
//! designs they share (the gain schedule of §8.7, the fixed LQR of §8.3),
//! computed once per nominal model however many runs use them.

use crate::arm_design::{self, DesignError, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use crate::arm_lqr::{ArmLqr, ArmLqrConfig, ArmLqrDesigns, ArmLqrError};
use crate::gain_schedule::{AngleGrid, Gain, GainSchedule, PackedGain, ScheduleDesign, ScheduleLookup};
use crate::inverse_dynamics::{InverseDynamicsConfig, InverseDynamicsController, InverseDynamicsError};
use crate::joint_pd::{JointPd, JointPdError};
use crate::lqr::{GainSource, LqrConfig, LqrController};
use crate::mrac::{MracConfig, MracController, MracError};
use crate::observers::linearized::LinearizedEstimator;
use crate::pd::{PdConfig, PdController};
use crate::{Controller, JointReference, Measurement, ThesisMeasurement};
use flexarm_model::arm::ArmModel;
use flexarm_model::linearize::LinearizeOptions;
use flexarm_model::model::Model;
use flexarm_model::trajectory::OTHER_ARM_STEP_DEG;
use std::sync::{Arc, Mutex, OnceLock};
use thiserror::Error;

/// Why a controller could not be built on the nominal model: which
/// controller, and why (a design error names its design point).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{controller}: {reason}")]
pub struct BuildError {
    /// The controller's key (`lqr`, `gs-lqr`, …).
    pub controller: &'static str,
    pub reason: BuildFailure,
}

/// What failed in a controller's build.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildFailure {
    #[error(transparent)]
    Design(#[from] DesignError),
    #[error(transparent)]
    JointPd(#[from] JointPdError),
    #[error(transparent)]
    ArmLqr(#[from] ArmLqrError),
    /// The LQR, GS-LQR, MRAC and INV-GS designs linearise the thesis'
    /// reduced 7-DOF model (Chapters 8-10) and run on its signal layout.
    #[error(
        "designed on the thesis' reduced 7-DOF model (Chapters 8-10); the design robot \"{arm}\" is not one: \
         give a reduced robot file as --robot (the plant may still be any arm, --plant), or run pd, pd-high, lqr or gs-lqr"
    )]
    NeedsReducedModel { arm: String },
    /// The thesis-layout PD on gains of another size.
    #[error("{what} has {given} entries; the thesis arm has 3 joints")]
    ThesisGainCount { what: &'static str, given: usize },
    #[error(transparent)]
    Mrac(#[from] MracError),
    #[error(transparent)]
    InverseDynamics(#[from] InverseDynamicsError),
}

/// A controller of the thesis, as the CLI and reports name it (serde: its [`ControllerChoice::key`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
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

    /// A fresh controller instance on the nominal model and with the settings of `designs`.
    pub fn build(self, designs: &Designs) -> Result<Box<dyn Controller + Send>, BuildError> {
        self.build_unnamed(designs).map_err(|reason| BuildError {
            controller: self.key(),
            reason,
        })
    }

    /// The fallback a runtime switches to on a sensor fault (§12.2.4): the
    /// PD of `designs`' settings (Table 7.1, gravity and friction
    /// compensation; encoders only) sampled every `period_s` (s, the loop's).
    pub fn fallback_pd(designs: &Designs, period_s: f64) -> Result<Box<dyn Controller + Send>, BuildError> {
        let config = PdConfig {
            sample_period_s: period_s,
            ..designs.settings.pd.clone()
        };
        build_pd(designs, &config).map_err(|reason| BuildError {
            controller: ControllerChoice::Pd.key(),
            reason,
        })
    }

    fn build_unnamed(self, designs: &Designs) -> Result<Box<dyn Controller + Send>, BuildFailure> {
        let settings = &designs.settings;
        let pd = |config: &PdConfig| build_pd(designs, config);
        Ok(match self {
            ControllerChoice::Pd => pd(&settings.pd)?,
            ControllerChoice::PdHigh => pd(&settings.pd_high)?,
            ControllerChoice::GsLqr if designs.nominal.is_none() => {
                let config = designs.arm_lqr_config(&settings.gs_lqr);
                let schedule = designs.arm_schedule(&config)?;
                Box::new(ArmLqr::with_designs(config, designs.arm.clone(), schedule)?)
            }
            ControllerChoice::Lqr if designs.nominal.is_none() => {
                let config = designs.arm_lqr_config(&settings.lqr);
                Box::new(ArmLqr::new(config, designs.arm.clone())?)
            }
            ControllerChoice::Lqr => {
                let nominal = designs.reduced()?;
                let config = settings.lqr.clone();
                let estimator = LinearizedEstimator::new(config.estimator_at_rate(), nominal);
                let gain = GainSource::Fixed(Box::new(designs.fixed_lqr()?));
                Box::new(LqrController::new(config, gain, estimator, nominal))
            }
            ControllerChoice::GsLqr => {
                let nominal = designs.reduced()?;
                let config = settings.gs_lqr.clone();
                let estimator = LinearizedEstimator::new(config.estimator_at_rate(), nominal);
                let gain = GainSource::Scheduled(designs.schedule(config.sample_period_s)?);
                Box::new(LqrController::new(config, gain, estimator, nominal))
            }
            ControllerChoice::Mrac => {
                Box::new(MracController::new(settings.mrac.clone(), designs.reduced()?)?)
            }
            ControllerChoice::InvGs => {
                let config = settings.inv_gs.clone();
                let schedule = designs.schedule(config.sample_period_s)?;
                Box::new(InverseDynamicsController::new(
                    config,
                    designs.reduced()?,
                    Some(schedule),
                )?)
            }
        })
    }
}

/// `config`'s PD on `designs`' arm: the thesis-layout PD on the reduced
/// model (three joints), the joint PD on any other arm.
fn build_pd(designs: &Designs, config: &PdConfig) -> Result<Box<dyn Controller + Send>, BuildFailure> {
    let Some(nominal) = &designs.nominal else {
        return Ok(Box::new(JointPd::new(config.clone(), designs.arm.clone())?));
    };
    let gains = &config.gains;
    for (what, given) in [
        ("proportional_v_per_rad", gains.proportional_v_per_rad.len()),
        ("derivative_v_s_per_rad", gains.derivative_v_s_per_rad.len()),
    ] {
        if given != 3 {
            return Err(BuildFailure::ThesisGainCount { what, given });
        }
    }
    Ok(Box::new(PdController::new(config.clone(), nominal)))
}

/// The workload on which a controller step is timed (Table 11.1's cost), for
/// benches and reports alike: the standard test's end posture (model
/// coordinates), held, with the joints and tip sensors wobbling at the first
/// mode's 2.8 Hz, `count` samples at `period_s` (the thesis layout's
/// signals; [`ThesisMeasurement::from_sized`] gives its observers theirs).
pub fn cost_probe(period_s: f64, count: usize) -> (JointReference, Vec<Measurement>) {
    let posture = [0.70, 0.87, -0.70];
    let reference = JointReference::at_rest(&posture);
    let stream = (0..count)
        .map(|k| {
            let t = k as f64 * period_s;
            let wobble = (std::f64::consts::TAU * 2.8 * t).sin();
            ThesisMeasurement {
                time_s: t,
                joint_angles_rad: [
                    posture[0] + 1e-3 * wobble,
                    posture[1] - 1e-3 * wobble,
                    posture[2] + 5e-4 * wobble,
                ],
                tip_accelerations_m_s2: [0.3 * wobble, -0.2 * wobble, 0.5 * wobble, 0.4 * wobble],
            }
            .to_sized()
        })
        .collect();
    (reference, stream)
}

/// Every controller's parameters (thesis values by default; an experiment
/// file overrides them, `flexarm_study::experiment_file`).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSettings {
    pub pd: PdConfig,
    pub pd_high: PdConfig,
    pub lqr: LqrConfig,
    pub gs_lqr: LqrConfig,
    pub mrac: MracConfig,
    pub inv_gs: InverseDynamicsConfig,
}

impl ControllerSettings {
    pub fn thesis() -> Self {
        ControllerSettings {
            pd: PdConfig::thesis(),
            pd_high: PdConfig::thesis_high(),
            lqr: LqrConfig::thesis_fixed(),
            gs_lqr: LqrConfig::thesis_scheduled(),
            mrac: MracConfig::thesis(),
            inv_gs: InverseDynamicsConfig::thesis(),
        }
    }
}

/// Grid step of the GS-LQR of any arm (rad): twice the thesis' 0.1 rad
/// (§8.7), since each point is a design of the whole arm (24 states on
/// `thesis-high-order`, 176 points over its ranges).
pub const ARM_SCHEDULE_STEP_RAD: f64 = 0.2;

/// Off-line designs on one nominal (design) model, computed on first use and
/// shared (thread-safe) by every controller built from them. The design model
/// is any arm; the designs of Chapters 8-10 need it to be the thesis' reduced
/// model, and say so otherwise ([`BuildFailure::NeedsReducedModel`]).
#[derive(Debug)]
pub struct Designs {
    /// The design model through the arm interface.
    arm: Arc<dyn ArmModel>,
    /// The same model when it is the thesis' reduced model.
    nominal: Option<Model>,
    settings: ControllerSettings,
    /// Gain schedules by sample time (s): 1 kHz for GS-LQR, 500 Hz for INV-GS.
    schedules: Mutex<Vec<(f64, Arc<ScheduleLookup>)>>,
    fixed_lqr: OnceLock<Result<PackedGain, DesignError>>,
    /// The GS-LQR of any arm: its designs over the shoulder × elbow grid.
    arm_schedule: OnceLock<Result<Arc<ArmLqrDesigns>, ArmLqrError>>,
}

impl Designs {
    /// With the thesis' controller settings.
    pub fn new(nominal: &Model) -> Self {
        Self::with_settings(nominal, ControllerSettings::thesis())
    }

    /// On the thesis' reduced model: every controller can be built.
    pub fn with_settings(nominal: &Model, settings: ControllerSettings) -> Self {
        Designs {
            nominal: Some(nominal.clone()),
            ..Self::for_arm(Arc::new(nominal.clone()), settings)
        }
    }

    /// On any arm: the PDs ([`JointPd`], gains sized by its joints) can be built.
    pub fn for_arm(arm: Arc<dyn ArmModel>, settings: ControllerSettings) -> Self {
        Designs {
            arm,
            nominal: None,
            settings,
            schedules: Mutex::new(Vec::new()),
            fixed_lqr: OnceLock::new(),
            arm_schedule: OnceLock::new(),
        }
    }

    /// The design model.
    pub fn arm(&self) -> &Arc<dyn ArmModel> {
        &self.arm
    }

    /// The design model when it is the thesis' reduced model.
    pub fn nominal(&self) -> Option<&Model> {
        self.nominal.as_ref()
    }

    /// The LQR of any arm with the settings of `lqr` (the LQR's or the
    /// GS-LQR's): the thesis' design point on a three-joint arm (§8.5), else
    /// the standard test's end posture; Bryson's weights unless the settings
    /// give their own (the thesis' default weights, eqs 8.8 and 8.9, are the
    /// reduced model's).
    fn arm_lqr_config(&self, lqr: &LqrConfig) -> ArmLqrConfig {
        let joints = self.arm.dims().joints;
        let design_angles_rad = if joints == 3 {
            lqr.design_angles_rad.to_vec()
        } else {
            vec![OTHER_ARM_STEP_DEG.to_radians(); joints]
        };
        let mut config = ArmLqrConfig {
            sample_period_s: lqr.sample_period_s,
            gravity_compensation: lqr.gravity_compensation,
            friction_compensation: lqr.friction_compensation,
            ..ArmLqrConfig::bryson(&*self.arm, design_angles_rad)
        };
        if lqr.state_weights != THESIS_STATE_WEIGHTS || lqr.input_weights != THESIS_INPUT_WEIGHTS {
            config.state_weights.clone_from(&lqr.state_weights);
            config.input_weights.clone_from(&lqr.input_weights);
        }
        config
    }

    /// The GS-LQR designs of any arm over its shoulder × elbow ranges at
    /// [`ARM_SCHEDULE_STEP_RAD`], designed on the first use and shared.
    fn arm_schedule(&self, config: &ArmLqrConfig) -> Result<Arc<ArmLqrDesigns>, ArmLqrError> {
        self.arm_schedule
            .get_or_init(|| {
                let joints = self.arm.joints();
                let range = |j: usize| {
                    joints.get(j).map_or(AngleGrid::covering(0.0, 0.0, 1.0), |p| {
                        AngleGrid::covering(p.lower_limit_rad, p.upper_limit_rad, ARM_SCHEDULE_STEP_RAD)
                    })
                };
                let designs = ArmLqrDesigns::scheduled(config, &*self.arm, range(1), range(2))?;
                Ok(Arc::new(designs))
            })
            .clone()
    }

    /// The reduced model the designs of Chapters 8-10 need.
    fn reduced(&self) -> Result<&Model, BuildFailure> {
        self.nominal
            .as_ref()
            .ok_or_else(|| BuildFailure::NeedsReducedModel {
                arm: self.arm.name().to_string(),
            })
    }

    pub fn settings(&self) -> &ControllerSettings {
        &self.settings
    }

    /// The schedule of §8.7 over the thesis' grid (`ScheduleDesign::thesis`)
    /// with the GS-LQR's weights, discretised at `sample_time_s` (INV-GS
    /// schedules the same design at its own rate), built on both cores the
    /// first time it is asked for.
    pub fn schedule(&self, sample_time_s: f64) -> Result<Arc<ScheduleLookup>, BuildFailure> {
        let nominal = self.reduced()?;
        let mut schedules = self
            .schedules
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, s)) = schedules.iter().find(|(t, _)| *t == sample_time_s) {
            return Ok(s.clone());
        }
        let design = ScheduleDesign {
            sample_time_s,
            state_weights: self.settings.gs_lqr.state_weights.to_vec(),
            input_weights: self.settings.gs_lqr.input_weights.to_vec(),
            ..ScheduleDesign::thesis(nominal)
        };
        let schedule = Arc::new(ScheduleLookup::from(&GainSchedule::build(nominal, &design)?));
        schedules.push((sample_time_s, schedule.clone()));
        Ok(schedule)
    }

    /// The fixed LQR's discrete gain at its design point.
    pub fn fixed_lqr(&self) -> Result<PackedGain, BuildFailure> {
        let nominal = self.reduced()?;
        let config = &self.settings.lqr;
        self.fixed_lqr
            .get_or_init(|| {
                let d = arm_design::lqr_at(
                    nominal,
                    config.design_angles_rad,
                    LinearizeOptions::default(),
                    &config.state_weights,
                    &config.input_weights,
                    Some(config.sample_period_s),
                )?;
                let gain: Gain = std::array::from_fn(|r| std::array::from_fn(|c| d.regulator.gain[(r, c)]));
                Ok(PackedGain::from(&gain))
            })
            .clone()
            .map_err(BuildFailure::from)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On an assumed-modes arm the LQR takes Bryson's weights in place of the
    /// thesis' (the reduced model's 14 states), and weights a user gives must
    /// have one entry per state of that arm.
    #[test]
    fn the_lqr_of_another_arm_takes_weights_of_its_size() {
        let arm = flexarm_model::robots::embedded_arm("planar-two-link")
            .unwrap()
            .unwrap();
        let mut settings = ControllerSettings::thesis();
        settings.lqr.friction_compensation = None;
        let states = 2 * arm.dims().coordinates;
        assert!(
            ControllerChoice::Lqr
                .build(&Designs::for_arm(arm.clone(), settings.clone()))
                .is_ok()
        );
        settings.lqr.state_weights = vec![1.0; states];
        settings.lqr.input_weights = vec![0.1; 2];
        assert!(
            ControllerChoice::Lqr
                .build(&Designs::for_arm(arm.clone(), settings.clone()))
                .is_ok()
        );
        settings.lqr.state_weights.pop();
        let err = ControllerChoice::Lqr
            .build(&Designs::for_arm(arm, settings))
            .err()
            .expect("weights of the wrong size");
        assert!(
            err.to_string()
                .contains(&format!("state_weights has {} entries", states - 1)),
            "{err}"
        );
    }

    /// A design that fails names the controller and the design point: the
    /// fixed LQR's, or the schedule's grid point (a sample time of 1e300 s
    /// has no finite discrete model anywhere).
    #[test]
    fn a_failed_design_names_the_controller_and_the_point() {
        let mut settings = ControllerSettings::thesis();
        settings.lqr.sample_period_s = 1e300;
        settings.gs_lqr.sample_period_s = 1e300;
        let designs = Designs::with_settings(&flexarm_model::robots::thesis(), settings);
        let err = ControllerChoice::Lqr
            .build(&designs)
            .err()
            .expect("the design fails");
        assert_eq!(err.controller, "lqr");
        let text = err.to_string();
        assert!(text.starts_with("lqr: at θ = (0, 0, 90) deg: "), "{text}");
        assert!(text.ends_with("overflows at the sample time 1e300 s"), "{text}");
        let err = ControllerChoice::GsLqr
            .build(&designs)
            .err()
            .expect("the design fails");
        assert!(err.to_string().starts_with("gs-lqr: at θ = (0, "), "{err}");
    }
}
