//! What input shaping buys on a reference (the standard manoeuvre of
//! §11.3.1 or a user's motion): each shaper against the unshaped command,
//! with each controller, at each payload change. The shapers are designed
//! once on the design model (the nominal payload), so a payload change
//! detunes them as it would on the real arm: the robustness the thesis'
//! 2-8 Hz modes, which move with the payload, ask of a shaper (§12.2.4).
//!
//! The measure is the residual vibration energy after the command ends
//! ([`crate::motion_runs::MotionMeasures::residual_energy_mm2_s`], y and z
//! summed), each run's own command: the unshaped one ends with the
//! reference, a shaped one the shaper's duration later, and that delay is
//! reported beside it.

use crate::experiments::ExperimentError;
use crate::experiments::plant_arm;
use crate::experiments::{ControllerChoice, Experiment};
use crate::metrics::Measure;
use crate::motion_runs::{ModeSource, ShaperRequest, design_shaping, run_motion};
use flexarm_control::controllers::Designs;
use flexarm_control::shaping::ShaperKind;
use flexarm_control::shaping::command::Shaping;
use flexarm_control::shaping::modes::{ModalShaperError, arm_vibration_modes};
use flexarm_model::arm::ArmModel;
use flexarm_model::bounds::MAX_COMPARISON_RUNS;
use flexarm_model::motion::Reference;
use serde::Serialize;
use thiserror::Error;

/// The study's cases: every shaper (and none) × controller × payload.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapingStudy {
    /// The shapers to try; each is designed as `request` says, with its kind.
    pub shapers: Vec<ShaperKind>,
    pub request: ShaperRequest,
    pub controllers: Vec<ControllerChoice>,
    /// Added to the plant's tip mass (kg); the shapers keep the nominal model.
    pub payload_deltas_kg: Vec<f64>,
}

/// One run of the study beside the unshaped run of its controller and payload.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapingRow {
    pub controller: &'static str,
    pub payload_delta_kg: f64,
    /// The shaper's key, `None` for the unshaped command.
    pub shaper: Option<&'static str>,
    /// E_y + E_z after the command ends (mm²·s); a [`Measure::TooShort`]
    /// where the run did not last the window.
    pub residual_energy_mm2_s: Measure,
    /// 1 − E / E_unshaped (fraction); `None` without both energies or
    /// where the unshaped energy is 0.
    pub reduction: Option<f64>,
    /// The time the shaper adds (s).
    pub added_time_s: f64,
    /// The plant's first lightly damped mode where the reference ends, held
    /// as the shapers' modes are (Hz): the frequency the payload moves away
    /// from the one the shapers were designed for (`None` where the study's
    /// modes are given, not the model's).
    pub plant_first_mode_hz: Option<f64>,
    /// The largest end-point vibration after the command, [y, z] (mm).
    pub max_deflection_mm: [Measure; 2],
    /// Settling into 5 mm peak-to-peak after the command, [y, z] (s).
    pub settling_time_s: [Measure; 2],
}

/// A study's rows and the shapers it could not design (left out of the rows).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapingStudyResult {
    pub rows: Vec<ShapingRow>,
    pub not_designed: Vec<NotDesigned>,
}

/// A shaper the study left out, and why (its design's error, cause included).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NotDesigned {
    pub shaper: &'static str,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShapingStudyError {
    #[error("the study has no {0}: give at least one")]
    Empty(&'static str),
    #[error("{runs} runs is more than the limit of {MAX_COMPARISON_RUNS}")]
    TooManyRuns { runs: usize },
    #[error("the plant at Δm = {payload_delta_kg} kg")]
    Plant {
        payload_delta_kg: f64,
        source: Box<ExperimentError>,
    },
    #[error("the plant's modes at Δm = {payload_delta_kg} kg")]
    PlantModes {
        payload_delta_kg: f64,
        source: ModalShaperError,
    },
    #[error("the {controller} run at Δm = {payload_delta_kg} kg with {shaper}")]
    Run {
        controller: &'static str,
        payload_delta_kg: f64,
        shaper: &'static str,
        source: Box<ExperimentError>,
    },
}

/// Runs `study` on `reference` (from `base`: integrator, log rate, duration,
/// the accelerometers of the controllers that read them; its controller and
/// payload are the study's), calling
/// `progress(done, total)` after each run. The rows are in the order
/// controller, payload, then the unshaped run and each shaper; a shaper that
/// cannot be designed for the reference (EI3's equations at a heavily
/// damped mode) is left out and named in the result with the reason.
pub fn run_shaping_study(
    designs: &Designs,
    plant: Option<&dyn ArmModel>,
    base: &Experiment,
    reference: &Reference,
    study: &ShapingStudy,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ShapingStudyResult, ShapingStudyError> {
    for (what, empty) in [
        ("controller", study.controllers.is_empty()),
        ("payload", study.payload_deltas_kg.is_empty()),
    ] {
        if empty {
            return Err(ShapingStudyError::Empty(what));
        }
    }
    let mut shapings = vec![(None, Shaping::None)];
    let mut not_designed = Vec::new();
    for &kind in &study.shapers {
        let request = ShaperRequest {
            kind,
            ..study.request.clone()
        };
        match design_shaping(designs, reference, &request) {
            Ok(shaping) => shapings.push((Some(kind.key()), shaping)),
            Err(e) => not_designed.push(NotDesigned {
                shaper: kind.key(),
                reason: error_chain(&e),
            }),
        }
    }
    let mut first_modes = Vec::with_capacity(study.payload_deltas_kg.len());
    for &payload in &study.payload_deltas_kg {
        first_modes.push(match &study.request.modes {
            ModeSource::Given(_) => None,
            ModeSource::Model { hold, .. } => {
                let plant = plant_arm(
                    designs,
                    plant,
                    &Experiment {
                        payload_delta_kg: payload,
                        ..base.clone()
                    },
                )
                .map_err(|e| ShapingStudyError::Plant {
                    payload_delta_kg: payload,
                    source: Box::new(e),
                })?;
                let end = reference_end_angles(reference);
                let modes =
                    arm_vibration_modes(&*plant, &end, &hold.resolve(designs), 1).map_err(|source| {
                        ShapingStudyError::PlantModes {
                            payload_delta_kg: payload,
                            source,
                        }
                    })?;
                modes.first().map(|m| m.frequency_hz)
            }
        });
    }
    let mut cases = Vec::new();
    for &controller in &study.controllers {
        for (&payload, &first_mode) in study.payload_deltas_kg.iter().zip(&first_modes) {
            for (shaper, shaping) in &shapings {
                cases.push((controller, payload, first_mode, *shaper, shaping));
            }
        }
    }
    if cases.len() > MAX_COMPARISON_RUNS {
        return Err(ShapingStudyError::TooManyRuns { runs: cases.len() });
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let measured = flexarm_model::parallel::try_map(
        &cases,
        |&(controller, payload, plant_first_mode_hz, shaper, shaping)| {
            let experiment = Experiment {
                controller,
                payload_delta_kg: payload,
                accelerometers: controller
                    .uses_accelerometers()
                    .then(|| base.accelerometers.unwrap_or_default()),
                ..base.clone()
            };
            let result = run_motion(
                designs,
                plant,
                &experiment,
                reference.clone(),
                shaping.clone(),
                &mut |_| {},
            )
            .map_err(|source| ShapingStudyError::Run {
                controller: controller.key(),
                payload_delta_kg: payload,
                shaper: shaper.unwrap_or("no shaper"),
                source: Box::new(source),
            })?;
            progress(
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                cases.len(),
            );
            let m = result.measures;
            let energy = match m.residual_energy_mm2_s {
                [Measure::Value(y), Measure::Value(z)] => Measure::Value(y + z),
                [Measure::Value(_), other] | [other, _] => other,
            };
            Ok(ShapingRow {
                controller: controller.key(),
                payload_delta_kg: payload,
                shaper,
                residual_energy_mm2_s: energy,
                reduction: None,
                added_time_s: m.added_time_s,
                plant_first_mode_hz,
                max_deflection_mm: m.tracking.max_deflection_mm,
                settling_time_s: m.tracking.settling_time_s,
            })
        },
    )?;
    Ok(ShapingStudyResult {
        rows: with_reductions(measured),
        not_designed,
    })
}

/// An error and its causes, `: `-separated.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text += &format!(": {c}");
        cause = c.source();
    }
    text
}

/// Each row's reduction against the unshaped row of its controller and payload.
fn with_reductions(mut rows: Vec<ShapingRow>) -> Vec<ShapingRow> {
    let unshaped: Vec<(&'static str, f64, Option<f64>)> = rows
        .iter()
        .filter(|r| r.shaper.is_none())
        .map(|r| (r.controller, r.payload_delta_kg, r.residual_energy_mm2_s.value()))
        .collect();
    for row in rows.iter_mut().filter(|r| r.shaper.is_some()) {
        let reference = unshaped
            .iter()
            .find(|(c, p, _)| *c == row.controller && *p == row.payload_delta_kg)
            .and_then(|(_, _, e)| *e);
        row.reduction = match (reference, row.residual_energy_mm2_s.value()) {
            (Some(e0), Some(e)) if e0 > 0.0 => Some(1.0 - e / e0),
            _ => None,
        };
    }
    rows
}

/// Where `reference` ends (rad).
fn reference_end_angles(reference: &Reference) -> Vec<f64> {
    match reference {
        Reference::Motion(plan) => plan.final_angles_rad().to_vec(),
        Reference::Trajectory(t) => t.final_angles_rad().to_vec(),
    }
}
