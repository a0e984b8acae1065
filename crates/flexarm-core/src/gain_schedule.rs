//! Gain scheduling (§8.7): discrete LQR gains computed off line over a grid of
//! shoulder and elbow angles (the thesis stepped them by 0.1 rad) and
//! interpolated linearly in each angle at run time. The vertical gains vary
//! with the elbow, the horizontal ones with elbow and shoulder; a full 2-D grid
//! serves both. Lookup allocates nothing, for the real-time loop.

use crate::arm_design::{self, DesignError};
use crate::linearize::{LinearizeOptions, STATES};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// Version of the stored schedule format; bump when the layout changes.
pub const FORMAT_VERSION: u32 = 1;

/// A uniform grid of angles: start, step (rad) and number of points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AngleGrid {
    pub start_rad: f64,
    pub step_rad: f64,
    pub points: usize,
}

impl AngleGrid {
    /// Covers [from, to] with the given step (the last point may fall short of `to`).
    pub fn covering(from_rad: f64, to_rad: f64, step_rad: f64) -> Self {
        let points = ((to_rad - from_rad) / step_rad + 1e-9).floor() as usize + 1;
        AngleGrid {
            start_rad: from_rad,
            step_rad,
            points,
        }
    }

    pub fn angle(&self, index: usize) -> f64 {
        self.start_rad + index as f64 * self.step_rad
    }

    /// Cell index and fraction within it for `angle`, clamped to the grid.
    fn locate(&self, angle: f64) -> (usize, f64) {
        if self.points < 2 {
            return (0, 0.0);
        }
        let x = ((angle - self.start_rad) / self.step_rad).clamp(0.0, (self.points - 1) as f64);
        // x ≥ 0 after the clamp, so truncation is the floor (and cheaper).
        let cell = (x as usize).min(self.points - 2);
        (cell, x - cell as f64)
    }
}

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
    /// eqs 8.8-8.9 weights, 1 kHz (the GS-LQR's rate, Table 11.1).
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
    /// spread over the available cores.
    pub fn build(model: &Model, design: &ScheduleDesign) -> Result<Self, DesignError> {
        let points: Vec<(f64, f64)> = (0..design.shoulder.points)
            .flat_map(|s| (0..design.elbow.points).map(move |e| (s, e)))
            .map(|(s, e)| (design.shoulder.angle(s), design.elbow.angle(e)))
            .collect();
        let solve = |&(shoulder, elbow): &(f64, f64)| -> Result<Gain, DesignError> {
            let d = arm_design::lqr_at(
                model,
                [0.0, shoulder, elbow],
                design.options,
                &design.state_weights,
                &design.input_weights,
                Some(design.sample_time_s),
            )?;
            Ok(std::array::from_fn(|r| {
                std::array::from_fn(|c| d.regulator.gain[(r, c)])
            }))
        };
        let gains = crate::parallel::try_map(&points, solve)?;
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

    /// The gain at (shoulder, elbow) by bilinear interpolation, clamped at the
    /// grid's edges. No allocation.
    pub fn gain_at(&self, shoulder_rad: f64, elbow_rad: f64, out: &mut Gain) {
        let (s, fs) = self.shoulder.locate(shoulder_rad);
        let (e, fe) = self.elbow.locate(elbow_rad);
        let (s1, e1) = (
            (s + 1).min(self.shoulder.points - 1),
            (e + 1).min(self.elbow.points - 1),
        );
        let at = |si: usize, ei: usize| &self.gains[si * self.elbow.points + ei];
        let (k00, k01, k10, k11) = (at(s, e), at(s, e1), at(s1, e), at(s1, e1));
        // The bilinear blend as four corner weights: one pass the compiler vectorises.
        let weights = [(1.0 - fs) * (1.0 - fe), (1.0 - fs) * fe, fs * (1.0 - fe), fs * fe];
        blend(out, [k00, k01, k10, k11], weights);
    }
}

/// out = Σ w_i k_i over the four corners. On x86-64 with AVX2 the same loop
/// is compiled four-wide (no FMA contraction: the results are the same bits
/// as the portable two-wide loop).
fn blend(out: &mut Gain, corners: [&Gain; 4], weights: [f64; 4]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { blend_avx2(out, corners, weights) };
    }
    blend_portable(out, corners, weights);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn blend_avx2(out: &mut Gain, corners: [&Gain; 4], weights: [f64; 4]) {
    blend_portable(out, corners, weights);
}

#[inline(always)]
fn blend_portable(out: &mut Gain, [k00, k01, k10, k11]: [&Gain; 4], [w00, w01, w10, w11]: [f64; 4]) {
    for r in 0..3 {
        for c in 0..STATES {
            out[r][c] = w00 * k00[r][c] + w01 * k01[r][c] + w10 * k10[r][c] + w11 * k11[r][c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;

    fn small(model: &Model) -> ScheduleDesign {
        ScheduleDesign {
            shoulder: AngleGrid {
                start_rad: 0.2,
                step_rad: 0.1,
                points: 3,
            },
            elbow: AngleGrid {
                start_rad: -0.5,
                step_rad: 0.1,
                points: 4,
            },
            ..ScheduleDesign::thesis(model)
        }
    }

    /// At grid points the lookup is a fresh discrete LQR solve there.
    #[test]
    fn lookup_at_grid_points_equals_a_fresh_design() {
        let model = robots::thesis();
        let design = small(&model);
        let schedule = GainSchedule::build(&model, &design).unwrap();
        let mut k = [[0.0; STATES]; 3];
        for (s, e) in [(0, 0), (1, 2), (2, 3)] {
            let (shoulder, elbow) = (design.shoulder.angle(s), design.elbow.angle(e));
            schedule.gain_at(shoulder, elbow, &mut k);
            let fresh = arm_design::lqr_at(
                &model,
                [0.0, shoulder, elbow],
                design.options,
                &design.state_weights,
                &design.input_weights,
                Some(design.sample_time_s),
            )
            .unwrap();
            for r in 0..3 {
                for c in 0..STATES {
                    approx::assert_abs_diff_eq!(k[r][c], fresh.regulator.gain[(r, c)], epsilon = 1e-12);
                }
            }
        }
    }

    /// Inside a cell the gain is the bilinear blend of its corners; outside
    /// the grid it is the edge value.
    #[test]
    fn lookup_interpolates_bilinearly_and_clamps() {
        let model = robots::thesis();
        let design = small(&model);
        let schedule = GainSchedule::build(&model, &design).unwrap();
        let corner = |s: usize, e: usize| schedule.gains[s * design.elbow.points + e];
        let mut k = [[0.0; STATES]; 3];
        let (fs, fe) = (0.25, 0.6);
        schedule.gain_at(
            design.shoulder.angle(1) + fs * 0.1,
            design.elbow.angle(2) + fe * 0.1,
            &mut k,
        );
        for r in 0..3 {
            for c in 0..STATES {
                let expected = (1.0 - fs) * ((1.0 - fe) * corner(1, 2)[r][c] + fe * corner(1, 3)[r][c])
                    + fs * ((1.0 - fe) * corner(2, 2)[r][c] + fe * corner(2, 3)[r][c]);
                approx::assert_abs_diff_eq!(k[r][c], expected, epsilon = 1e-12 * expected.abs().max(1.0));
            }
        }
        schedule.gain_at(5.0, -5.0, &mut k);
        assert_eq!(k, corner(2, 0));
    }

    #[test]
    fn thesis_grid_covers_the_joint_limits_in_tenth_radian_steps() {
        let model = robots::thesis();
        let d = ScheduleDesign::thesis(&model);
        assert_eq!(d.shoulder.points, 21); // −30° to 90°: 2.094 rad
        assert_eq!(d.elbow.points, 32); // ±90°: 3.142 rad
        approx::assert_abs_diff_eq!(d.elbow.angle(0), -std::f64::consts::FRAC_PI_2, epsilon = 1e-15);
    }
}
