//! Gain scheduling (§8.7): discrete LQR gains computed off line over a grid of
//! shoulder and elbow angles (the thesis stepped them by 0.1 rad) and
//! interpolated linearly in each angle at run time. The vertical gains vary
//! with the elbow, the horizontal ones with elbow and shoulder; a full 2-D grid
//! serves both. [`ScheduleLookup`] is the form the real-time loop reads.

mod lookup;

pub use flexarm_model::angle_grid::AngleGrid;
pub use lookup::{PackedGain, ScheduleLookup};

use crate::arm_design::{self, DesignError};
use flexarm_model::linearize::{LinearizeOptions, STATES};
use flexarm_model::model::Model;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Version of the stored schedule format; bump when the layout changes.
pub const FORMAT_VERSION: u32 = 1;

/// One gain matrix K (3 × 14, u = −K x in volts).
pub type Gain = [[f64; STATES]; 3];

/// Discrete LQR gains over shoulder × elbow, as stored on disk (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainSchedule {
    pub format_version: u32,
    pub robot: String,
    pub sample_time_s: f64,
    pub state_weights: Vec<f64>,
    pub input_weights: Vec<f64>,
    pub gravity: bool,
    pub damping: bool,
    pub shoulder: AngleGrid,
    pub elbow: AngleGrid,
    /// Row-major: shoulder index outer, elbow index inner.
    pub gains: Vec<Gain>,
}

/// What to schedule over and with which design.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleDesign {
    pub sample_time_s: f64,
    pub shoulder: AngleGrid,
    pub elbow: AngleGrid,
    pub state_weights: Vec<f64>,
    pub input_weights: Vec<f64>,
    pub options: LinearizeOptions,
}

impl ScheduleDesign {
    /// The thesis' schedule: 0.1 rad steps over the shoulder and elbow limits,
    /// eqs 8.8 and 8.9 weights, 1 kHz (the GS-LQR's rate, Table 11.1).
    pub fn thesis(model: &Model) -> Self {
        let grid = |j: usize| {
            let joint = &model.joints[j];
            AngleGrid::covering(joint.lower_limit_rad, joint.upper_limit_rad, 0.1)
        };
        ScheduleDesign {
            sample_time_s: 1e-3,
            shoulder: grid(1),
            elbow: grid(2),
            state_weights: arm_design::THESIS_STATE_WEIGHTS.to_vec(),
            input_weights: arm_design::THESIS_INPUT_WEIGHTS.to_vec(),
            options: LinearizeOptions::default(),
        }
    }
}

impl GainSchedule {
    /// Designs every grid point (discrete LQR at the static equilibrium there),
    /// spread over the available cores; at most [`flexarm_model::bounds::MAX_GRID_POINTS`].
    pub fn build(model: &Model, design: &ScheduleDesign) -> Result<Self, DesignError> {
        Self::build_reporting(model, design, &|_, _| {})
    }

    /// [`GainSchedule::build`], calling `progress(done, total)` from the
    /// worker threads after each grid point.
    pub fn build_reporting(
        model: &Model,
        design: &ScheduleDesign,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, DesignError> {
        let count = design.shoulder.points.saturating_mul(design.elbow.points);
        if count > flexarm_model::bounds::MAX_GRID_POINTS {
            return Err(DesignError::TooManyGridPoints {
                points: count,
                limit: flexarm_model::bounds::MAX_GRID_POINTS,
            });
        }
        let points: Vec<(f64, f64)> = (0..design.shoulder.points)
            .flat_map(|s| (0..design.elbow.points).map(move |e| (s, e)))
            .map(|(s, e)| (design.shoulder.angle(s), design.elbow.angle(e)))
            .collect();
        let done = AtomicUsize::new(0);
        let solve = |&(shoulder, elbow): &(f64, f64)| -> Result<Gain, DesignError> {
            let d = arm_design::lqr_at(
                model,
                [0.0, shoulder, elbow],
                design.options,
                &design.state_weights,
                &design.input_weights,
                Some(design.sample_time_s),
            )?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, points.len());
            Ok(std::array::from_fn(|r| {
                std::array::from_fn(|c| d.regulator.gain[(r, c)])
            }))
        };
        let gains = flexarm_model::parallel::try_map(&points, solve)?;
        Ok(GainSchedule {
            format_version: FORMAT_VERSION,
            robot: model.name.clone(),
            sample_time_s: design.sample_time_s,
            state_weights: design.state_weights.clone(),
            input_weights: design.input_weights.clone(),
            gravity: design.options.gravity,
            damping: design.options.damping,
            shoulder: design.shoulder,
            elbow: design.elbow,
            gains,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;

    #[test]
    fn thesis_grid_covers_the_joint_limits_in_tenth_radian_steps() {
        let model = robots::thesis();
        let d = ScheduleDesign::thesis(&model);
        assert_eq!(d.shoulder.points, 21); // −30° to 90°: 2.094 rad
        assert_eq!(d.elbow.points, 32); // ±90°: 3.142 rad
        approx::assert_abs_diff_eq!(d.elbow.angle(0), -std::f64::consts::FRAC_PI_2, epsilon = 1e-15);
    }
}
