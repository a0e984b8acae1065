//! Uniform grids of angles, and locating an angle in one: the shared index
//! arithmetic of the gain schedule (§8.7) and the per-step tables in θ3
//! (the deflection map of eq 8.15, the static sag).

use crate::model::Model;
use serde::{Deserialize, Serialize};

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
        // Saturating: a tiny step asks for more points than a usize holds.
        let points = (((to_rad - from_rad) / step_rad + 1e-9).floor() as usize).saturating_add(1);
        AngleGrid {
            start_rad: from_rad,
            step_rad,
            points,
        }
    }

    /// The elbow's joint range plus a margin of 0.1 rad on each side, at
    /// `step_rad`: the grid of the per-step tables in θ3.
    pub fn elbow_range(model: &Model, step_rad: f64) -> Self {
        let joint = &model.joints[2];
        let start_rad = joint.lower_limit_rad - 0.1;
        let points = ((joint.upper_limit_rad + 0.1 - start_rad) / step_rad).ceil() as usize + 1;
        AngleGrid {
            start_rad,
            step_rad,
            points,
        }
    }

    pub fn angle(&self, index: usize) -> f64 {
        self.start_rad + index as f64 * self.step_rad
    }

    /// The grid prepared for locating angles in it.
    pub fn locator(&self) -> CellLocator {
        CellLocator::new(self)
    }
}

/// An [`AngleGrid`] prepared for locating angles in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellLocator {
    start_rad: f64,
    steps_per_rad: f64,
    /// Index of the last point, as a float for the clamp.
    last_point: f64,
    /// Indices as signed integers: converting them to and from floats is
    /// one instruction each, where unsigned conversions take several.
    last_cell: i64,
    /// 1, or 0 on a one-point grid (the "next" point is the point itself).
    next: i64,
}

impl CellLocator {
    fn new(grid: &AngleGrid) -> Self {
        let last_point = grid.points.saturating_sub(1);
        CellLocator {
            start_rad: grid.start_rad,
            steps_per_rad: 1.0 / grid.step_rad,
            last_point: last_point as f64,
            last_cell: grid.points.saturating_sub(2) as i64,
            next: last_point.min(1) as i64,
        }
    }

    /// The cell holding `angle_rad` (clamped to the grid): its first point,
    /// the point after it, and the fraction of the way between them.
    #[inline(always)]
    pub fn locate(&self, angle_rad: f64) -> (usize, usize, f64) {
        let x = ((angle_rad - self.start_rad) * self.steps_per_rad).clamp(0.0, self.last_point);
        // x ≥ 0 after the clamp, so truncation is the floor.
        let cell = (x as i64).min(self.last_cell);
        (cell as usize, (cell + self.next) as usize, x - cell as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-point grid in either angle is a constant in that angle.
    #[test]
    fn one_point_grid_is_constant() {
        let grid = AngleGrid {
            start_rad: 0.4,
            step_rad: 0.1,
            points: 1,
        };
        let locator = CellLocator::new(&grid);
        for angle in [-3.0, 0.4, 0.45, 7.0] {
            assert_eq!(locator.locate(angle), (0, 0, 0.0));
        }
    }

    /// Inside the grid: the cell below and the fraction of the way up;
    /// outside: the end cells at fraction 0 or 1.
    #[test]
    fn locate_finds_the_cell_and_clamps() {
        let locator = AngleGrid {
            start_rad: -0.5,
            step_rad: 0.25,
            points: 5,
        }
        .locator();
        let (cell, next, f) = locator.locate(0.1);
        assert_eq!((cell, next), (2, 3));
        approx::assert_abs_diff_eq!(f, 0.4, epsilon = 1e-14);
        assert_eq!(locator.locate(-9.0), (0, 1, 0.0));
        assert_eq!(locator.locate(9.0), (3, 4, 1.0));
    }
}
