//! Model tuning (§6.5, Fig 6.1): numbers of a robot file fitted so that the
//! model's held natural frequencies (locked by the brakes, or held by a
//! joint PD: [`flexarm_model::arm_modal`]) match measured ones, by
//! Levenberg-Marquardt ([`lm`]) on the relative errors, with finite-difference
//! derivatives. The fit reports what the data determine: each parameter's
//! resolution (the diagonal of the resolution matrix V_r V_rᵀ of the
//! Jacobian in relative units; 1 = fixed by the data, 0 = not seen at all)
//! and, when there are more targets than determined combinations, its
//! standard error from the residual variance. A parameter the data cannot
//! see keeps its starting value (the steps are minimum-norm).
//!
//! Either kind of robot file works: the parameters are its dotted keys
//! ([`robot_keys`]), and the model is rebuilt from the edited file at each
//! evaluation.

pub mod file;
pub mod lm;
pub mod robot_keys;

use file::{TargetSpec, TuneFile};
use flexarm_model::arm_modal::{ArmModalError, Hold, held_modes};
use flexarm_model::modal::Plane;
use flexarm_model::robots::{self, ArmLoadError};
use lm::{LmError, LmOptions, Termination};
use nalgebra::{DMatrix, DVector};
use robot_keys::KeyError;
use serde::Serialize;
use thiserror::Error;
use toml::Table;

/// Why a tuning could not be run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TuneError {
    #[error("the robot file is not valid TOML: {0}")]
    RobotSyntax(String),
    #[error("the starting model's frequencies are not finite")]
    NonFiniteStart,
    #[error("in the robot file")]
    Key(#[from] KeyError),
    #[error("--max-evaluations {given} is below the {needed} that the start and its first Jacobian take")]
    CapTooSmall { given: usize, needed: usize },
    #[error(
        "parameter {key} starts at 0: the fit works in units of its starting value, so give it a nonzero start"
    )]
    ZeroStart { key: String },
    #[error("parameter {key} starts at {value}, outside its bounds [{lower}, {upper}]")]
    StartOutsideBounds {
        key: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("the robot with these parameter values does not build")]
    Robot(#[source] ArmLoadError),
    #[error("{label}: {theta_deg:?}° has {given} joint angles for an arm of {joints} joints")]
    JointCount {
        label: String,
        theta_deg: Vec<f64>,
        given: usize,
        joints: usize,
    },
    #[error("{label}: the modes at {theta_deg:?}°")]
    Modes {
        label: String,
        theta_deg: Vec<f64>,
        #[source]
        source: ArmModalError,
    },
    #[error(
        "{label}: the model has only {found} {plane:?} modes at {theta_deg:?}°, not a mode of rank {rank}"
    )]
    NoSuchMode {
        label: String,
        theta_deg: Vec<f64>,
        plane: Plane,
        rank: usize,
        found: usize,
    },
}

/// A measured frequency beside the model's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatchedFrequency {
    pub label: String,
    pub theta_deg: Vec<f64>,
    pub plane: Plane,
    pub rank: usize,
    pub measured_hz: f64,
    pub model_hz: f64,
    /// 100 (model − measured) / measured.
    pub error_percent: f64,
}

/// One fitted number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParameter {
    pub key: String,
    pub start: f64,
    pub fitted: f64,
    pub lower: f64,
    pub upper: f64,
    /// The fit ended on a bound.
    pub at_bound: bool,
    /// How much the data determine it, in [0, 1] (diagonal of V_r V_rᵀ).
    pub resolution: f64,
    /// Its standard error in percent of the fitted value; `None` when it is
    /// not determined on its own (resolution below 1 − [`RESOLVED`]) or the
    /// targets leave no residual degrees of freedom (see
    /// [`Tuning::degrees_of_freedom`]).
    pub standard_error_percent: Option<f64>,
}

/// A finished tuning.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tuning {
    pub parameters: Vec<FittedParameter>,
    /// The fitted targets with the starting and the fitted model.
    pub targets_start: Vec<MatchedFrequency>,
    pub targets_fitted: Vec<MatchedFrequency>,
    /// The checks (not fitted) with the starting and the fitted model.
    pub checks_start: Vec<MatchedFrequency>,
    pub checks_fitted: Vec<MatchedFrequency>,
    /// Singular values of the relative Jacobian (∂(relative error)/∂ ln p).
    pub singular_values: Vec<f64>,
    /// How many parameter combinations the targets determine.
    pub determined_combinations: usize,
    /// Targets less determined combinations: > 0 for standard errors.
    pub degrees_of_freedom: isize,
    pub termination: Termination,
    pub evaluations: usize,
    pub iterations: usize,
    /// The robot file with the fitted values.
    #[serde(skip)]
    pub tuned_robot: Table,
}

/// Singular values below this fraction of the largest count as zero.
const RANK_TOLERANCE: f64 = 1e-7;

/// A resolution within this of 1 counts as determined by the data alone.
pub const RESOLVED: f64 = 1e-6;

/// The model's frequencies for `targets`, the robot file `robot` held by `hold`
/// (each configuration's modes computed once).
pub fn model_frequencies(
    source_name: &str,
    robot: &Table,
    hold: &Hold,
    targets: &[TargetSpec],
) -> Result<Vec<MatchedFrequency>, TuneError> {
    let arm = robots::arm_from_toml_str(source_name, &robot.to_string()).map_err(TuneError::Robot)?;
    let joints = arm.dims().joints;
    let mut computed: Vec<(&[f64], Vec<flexarm_model::arm_modal::ArmMode>)> = Vec::new();
    let mut out = Vec::with_capacity(targets.len());
    for t in targets {
        if t.theta_deg.len() != joints {
            return Err(TuneError::JointCount {
                label: t.label.clone(),
                theta_deg: t.theta_deg.clone(),
                given: t.theta_deg.len(),
                joints,
            });
        }
        let index = match computed
            .iter()
            .position(|(theta, _)| *theta == t.theta_deg.as_slice())
        {
            Some(i) => i,
            None => {
                let rad: Vec<f64> = t.theta_deg.iter().map(|d| d.to_radians()).collect();
                let modes = held_modes(arm.as_ref(), &rad, hold).map_err(|source| TuneError::Modes {
                    label: t.label.clone(),
                    theta_deg: t.theta_deg.clone(),
                    source,
                })?;
                computed.push((&t.theta_deg, modes));
                computed.len() - 1
            }
        };
        let in_plane: Vec<f64> = computed[index]
            .1
            .iter()
            .filter(|m| m.plane == t.plane)
            .map(|m| m.frequency_hz)
            .collect();
        let model_hz = *in_plane.get(t.rank - 1).ok_or_else(|| TuneError::NoSuchMode {
            label: t.label.clone(),
            theta_deg: t.theta_deg.clone(),
            plane: t.plane,
            rank: t.rank,
            found: in_plane.len(),
        })?;
        out.push(MatchedFrequency {
            label: t.label.clone(),
            theta_deg: t.theta_deg.clone(),
            plane: t.plane,
            rank: t.rank,
            measured_hz: t.measured_hz,
            model_hz,
            error_percent: 100.0 * (model_hz - t.measured_hz) / t.measured_hz,
        });
    }
    Ok(out)
}

/// Tunes the robot file `robot_text` (named `source_name` in errors) as
/// `file` says; `progress(evaluations)` after each model evaluation.
pub fn tune(
    source_name: &str,
    robot_text: &str,
    file: &TuneFile,
    options: LmOptions,
    progress: &mut dyn FnMut(usize),
) -> Result<Tuning, TuneError> {
    let robot: Table = robot_text
        .parse()
        .map_err(|e: toml::de::Error| TuneError::RobotSyntax(e.message().to_string()))?;
    let hold = file.hold();
    let n = file.parameter.len();
    let mut start = Vec::with_capacity(n);
    for p in &file.parameter {
        let value = robot_keys::get(&robot, &p.key)?;
        if value == 0.0 {
            return Err(TuneError::ZeroStart { key: p.key.clone() });
        }
        if !(p.lower..=p.upper).contains(&value) {
            return Err(TuneError::StartOutsideBounds {
                key: p.key.clone(),
                value,
                lower: p.lower,
                upper: p.upper,
            });
        }
        start.push(value);
    }
    // Internal unknowns x_k = p_k / p_k(start): every parameter in its own scale.
    let (lower, upper) = {
        let scaled: Vec<(f64, f64)> = file
            .parameter
            .iter()
            .zip(&start)
            .map(|(p, s)| {
                let (a, b) = (p.lower / s, p.upper / s);
                (a.min(b), a.max(b))
            })
            .collect();
        (
            DVector::from_iterator(n, scaled.iter().map(|b| b.0)),
            DVector::from_iterator(n, scaled.iter().map(|b| b.1)),
        )
    };
    let with_values = |x: &DVector<f64>| -> Result<Table, TuneError> {
        let mut edited = robot.clone();
        for (k, p) in file.parameter.iter().enumerate() {
            robot_keys::set(&mut edited, &p.key, start[k] * x[k])?;
        }
        Ok(edited)
    };
    let mut evaluated = 0;
    let weights: Vec<f64> = file.target.iter().map(|t| t.weight).collect();
    let residuals = |x: &DVector<f64>| -> Result<DVector<f64>, TuneError> {
        let matched = model_frequencies(source_name, &with_values(x)?, &hold, &file.target)?;
        evaluated += 1;
        progress(evaluated);
        Ok(DVector::from_iterator(
            matched.len(),
            matched
                .iter()
                .zip(&weights)
                .map(|(m, w)| w * (m.model_hz - m.measured_hz) / m.measured_hz),
        ))
    };
    let ones = DVector::from_element(n, 1.0);
    let solution = lm::minimise(residuals, &ones, &lower, &upper, options).map_err(|e| match e {
        LmError::Residuals(e) => e,
        LmError::NonFiniteStart => TuneError::NonFiniteStart,
        LmError::CapTooSmall { given, needed } => TuneError::CapTooSmall { given, needed },
    })?;
    let tuned_robot = with_values(&solution.x)?;
    // Sensitivities to ln p: ∂r/∂x · x.
    let relative = DMatrix::from_fn(solution.jacobian.nrows(), n, |r, c| {
        solution.jacobian[(r, c)] * solution.x[c]
    });
    let svd = relative.clone().svd(false, true);
    let largest = svd.singular_values.max();
    let rank = svd
        .singular_values
        .iter()
        .filter(|s| **s > RANK_TOLERANCE * largest && **s > 0.0)
        .count();
    let v_t = svd.v_t.as_ref().expect("requested");
    let order: Vec<usize> = {
        let mut o: Vec<usize> = (0..svd.singular_values.len()).collect();
        o.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
        o
    };
    let kept = &order[..rank];
    let m = file.target.len();
    let dof = m as isize - rank as isize;
    let variance = (dof > 0).then(|| solution.residuals.norm_squared() / dof as f64);
    let parameters = file
        .parameter
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let resolution: f64 = kept.iter().map(|&i| v_t[(i, k)].powi(2)).sum();
            // A parameter that shares a direction the data cannot see has no
            // finite standard error.
            let determined = resolution > 1.0 - RESOLVED;
            let standard_error_percent = variance.filter(|_| determined).map(|s2| {
                let var: f64 = kept
                    .iter()
                    .map(|&i| (v_t[(i, k)] / svd.singular_values[i]).powi(2))
                    .sum();
                100.0 * (s2 * var).sqrt()
            });
            let fitted = start[k] * solution.x[k];
            FittedParameter {
                key: p.key.clone(),
                start: start[k],
                fitted,
                lower: p.lower,
                upper: p.upper,
                at_bound: solution.x[k] <= lower[k] || solution.x[k] >= upper[k],
                resolution,
                standard_error_percent,
            }
        })
        .collect();
    let mut singular_values: Vec<f64> = svd.singular_values.iter().copied().collect();
    singular_values.sort_by(|a, b| b.total_cmp(a));
    Ok(Tuning {
        parameters,
        targets_start: model_frequencies(source_name, &robot, &hold, &file.target)?,
        targets_fitted: model_frequencies(source_name, &tuned_robot, &hold, &file.target)?,
        checks_start: model_frequencies(source_name, &robot, &hold, &file.check)?,
        checks_fitted: model_frequencies(source_name, &tuned_robot, &hold, &file.check)?,
        singular_values,
        determined_combinations: rank,
        degrees_of_freedom: dof,
        termination: solution.termination,
        evaluations: solution.evaluations,
        iterations: solution.iterations,
        tuned_robot,
    })
}

/// Root-mean-square of the relative errors, in percent.
pub fn rms_error_percent(matched: &[MatchedFrequency]) -> f64 {
    (matched.iter().map(|m| m.error_percent.powi(2)).sum::<f64>() / matched.len().max(1) as f64).sqrt()
}
