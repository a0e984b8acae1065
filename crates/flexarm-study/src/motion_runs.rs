//! A user's motion (docs/motion-file.md) or the standard manoeuvre run with
//! a chosen controller, its reference shaped or not (§12.2.4's "impulse
//! shaping and command filtering", `flexarm_control::shaping`), and the
//! measures that say what shaping bought: the residual vibration after the
//! command ends and the time the shaper added.
//!
//! A shaper is designed on the design model (the controller's, not the
//! plant's, so a payload the controller does not know detunes it as it would
//! on the real arm), from the modes the arm rings at after a move: held by
//! the PD of Table 7.1 (the loop a shaped PD motion runs in) or by the
//! brakes. Along a motion it is scheduled: each segment gets the shaper of
//! the modes where it ends ([`flexarm_control::shaping::modes::design_along_motion`]).

use crate::experiments::{
    Experiment, ExperimentError, ExperimentResult, Run, check_design_point, plant_arm, simulate,
};
use crate::metrics::{self, Measure, NamedMeasure, TrackingMeasures};
use flexarm_control::controllers::Designs;
use flexarm_control::shaping::command::Shaping;
use flexarm_control::shaping::modes::{ModalShaperError, design_along_motion, design_for_arm};
use flexarm_control::shaping::{Shaper, ShaperError, ShaperKind, ShaperOptions, VibrationMode};
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_modal::Hold;
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::motion::Reference;
use serde::Serialize;
use thiserror::Error;

/// How long the residual vibration is watched after the command ends (s):
/// a run's default length is the command plus this. Long enough for the
/// thesis arm's slowest mode (about 2.5 Hz held by the PD) to ring a dozen
/// times and, lightly damped, to show in the energy.
pub const RESIDUAL_WINDOW_S: f64 = 5.0;

/// How far past the residual window a run lasts by default (s): rounding
/// its duration to whole controller samples cannot then cut the window.
const RECORD_MARGIN_S: f64 = 0.05;

/// Where a shaper's modes come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ModeSource {
    /// The design model's first `count` lightly damped modes, held as
    /// `hold` says: at each motion segment's end, or at a trajectory's end.
    Model { count: usize, hold: ModelHold },
    /// Modes the user gives (a modal test's, or a file's): one shaper for
    /// the whole reference.
    Given(Vec<VibrationMode>),
}

/// How the design model is held when its modes are computed for a shaper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelHold {
    /// By the PD of the controller settings (Table 7.1 by default).
    Pd,
    /// By the brakes (the modes a modal test sees).
    Brakes,
}

impl ModelHold {
    /// The hold itself: the PD's gains are the controller settings' of `designs`.
    pub fn resolve(self, designs: &Designs) -> Hold {
        match self {
            ModelHold::Brakes => Hold::Locked,
            ModelHold::Pd => {
                let gains = &designs.settings().pd.gains;
                Hold::Pd {
                    kp_v_per_rad: gains.proportional_v_per_rad.clone(),
                    kd_v_s_per_rad: gains.derivative_v_s_per_rad.clone(),
                }
            }
        }
    }
}

/// A shaper to design for a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaperRequest {
    pub kind: ShaperKind,
    pub modes: ModeSource,
    pub options: ShaperOptions,
}

/// Why a shaper could not be designed for a run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShapingDesignError {
    #[error("the shaper from the model's modes")]
    Modes(#[from] ModalShaperError),
    #[error("the shaper from the given modes")]
    Shaper(#[from] ShaperError),
    #[error("no mode to shape: give at least one (--shaper-modes)")]
    NoModes,
}

/// The shaping `request` asks for on `reference`, designed on `designs`'
/// model.
pub fn design_shaping(
    designs: &Designs,
    reference: &Reference,
    request: &ShaperRequest,
) -> Result<Shaping, ShapingDesignError> {
    match &request.modes {
        ModeSource::Given(modes) if modes.is_empty() => Err(ShapingDesignError::NoModes),
        ModeSource::Given(modes) => Ok(Shaping::Whole(Shaper::design_for_modes(
            request.kind,
            modes,
            &request.options,
        )?)),
        ModeSource::Model { count: 0, .. } => Err(ShapingDesignError::NoModes),
        ModeSource::Model { count, hold } => {
            let arm = &**designs.arm();
            let hold = hold.resolve(designs);
            Ok(match reference {
                Reference::Motion(plan) => Shaping::PerSegment(design_along_motion(
                    request.kind,
                    arm,
                    plan,
                    &hold,
                    *count,
                    &request.options,
                )?),
                Reference::Trajectory(t) => Shaping::Whole(design_for_arm(
                    request.kind,
                    arm,
                    t.final_angles_rad(),
                    &hold,
                    *count,
                    &request.options,
                )?),
            })
        }
    }
}

/// The measures of a motion run: §11.2's tracking measures after the
/// command ends, and the residual vibration energy then.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionMeasures {
    pub tracking: TrackingMeasures,
    /// ∫ δ² dt of the end-point vibration over [`RESIDUAL_WINDOW_S`] after the
    /// command ends, [y, z] (mm²·s), eq 11.5 over that window.
    pub residual_energy_mm2_s: [Measure; 2],
    /// When the (shaped) command stops moving (s).
    pub command_end_s: f64,
    /// How much later than the unshaped reference it stops (s).
    pub added_time_s: f64,
}

impl MotionMeasures {
    /// Table 11.2's rows, then the residual energies and the added time.
    pub fn named(&self) -> Vec<NamedMeasure> {
        let mut rows = self.tracking.named();
        for (axis, value) in ["y", "z"].iter().zip(self.residual_energy_mm2_s) {
            rows.push(NamedMeasure {
                key: format!("residual_energy_{axis}_mm2_s").into(),
                label: format!(
                    "E_{axis} residual vibration, {RESIDUAL_WINDOW_S} s after the command (mm²·s)"
                )
                .into(),
                value,
            });
        }
        rows.push(NamedMeasure {
            key: "added_time_s".into(),
            label: "time the shaper adds (s)".into(),
            value: Measure::Value(self.added_time_s),
        });
        rows
    }
}

/// Runs `experiment`'s controller (its payload change, integrator, log rate
/// and accelerometers) on `reference` shaped by `shaping`, for the
/// experiment's duration or, by default, until [`RESIDUAL_WINDOW_S`] after
/// the command ends. A motion is checked against the plant's joint limits
/// point by point before anything runs (refused unless the experiment
/// allows it, then a warning).
pub fn run_motion(
    designs: &Designs,
    plant: Option<&dyn ArmModel>,
    experiment: &Experiment,
    reference: Reference,
    shaping: Shaping,
    progress: &mut dyn FnMut(f64),
) -> Result<ExperimentResult<MotionMeasures>, ExperimentError> {
    let plant_arm = plant_arm(designs, plant, experiment)?;
    let limits = match &reference {
        Reference::Motion(plan) => {
            flexarm_model::motion::check(plan, &*plant_arm)?;
            Ok(())
        }
        Reference::Trajectory(t) => JointLimits::of(&*plant_arm)
            .check_trajectory(t)
            .map_err(|outside| ExperimentError::OutsideLimits {
                test: "given",
                robot: plant_arm.name().to_string(),
                outside,
            }),
    };
    let added_time_s = shaping.added_time_s(&reference);
    let command_end_s = shaping.motion_end_s(&reference);
    let run = Run {
        plant_arm,
        reference,
        shaping,
        duration_s: experiment
            .duration_s
            .unwrap_or(command_end_s + RESIDUAL_WINDOW_S + RECORD_MARGIN_S),
        impulse: None,
    };
    let checks = [limits, check_design_point(designs, experiment.controller)];
    simulate(designs, run, experiment, checks, progress, |signals| {
        let t: Vec<f64> = signals.iter().map(|s| s.time_s).collect();
        let ends_s = t.last().copied().unwrap_or(0.0);
        let until = command_end_s + RESIDUAL_WINDOW_S;
        let energy = |axis: usize| {
            if ends_s + 1e-6 < until {
                return Measure::TooShort {
                    needed_until_s: until,
                    record_ends_s: ends_s,
                };
            }
            let mm: Vec<f64> = signals.iter().map(|s| 1e3 * s.tip_vibration_m[axis]).collect();
            Measure::Value(metrics::energy(&t, &mm, command_end_s, until))
        };
        MotionMeasures {
            tracking: metrics::tracking_measures(signals, command_end_s),
            residual_energy_mm2_s: [energy(0), energy(1)],
            command_end_s,
            added_time_s,
        }
    })
}
