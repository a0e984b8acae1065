//! The joint ranges of the robot file (`lower_limit_deg`, `upper_limit_deg`,
//! Table 3.5), checked wherever joint angles enter a computation: a result
//! computed at angles the arm cannot reach looks as plausible as any other.
//!
//! The limits are in **model coordinates** (docs/conventions.md §2), the
//! convention of every angle the library takes; the error says so, because
//! the operator's angles (from the vertical home) differ by sign and offset.

use crate::arm::ArmModel;
use crate::trajectory::Trajectory;
use thiserror::Error;

/// Joint names in the order of θ1, θ2, θ3, as the robot file's `[joints.*]` tables.
pub const JOINT_NAMES: [&str; 3] = ["base", "shoulder", "elbow"];

/// The name of joint `j` (0-based) of an arm of `joints` joints: the thesis'
/// names ([`JOINT_NAMES`]) on a three-joint arm, else `joint N` counted from 1.
pub fn joint_name(j: usize, joints: usize) -> String {
    match JOINT_NAMES.get(j) {
        Some(name) if joints == JOINT_NAMES.len() => (*name).to_string(),
        _ => format!("joint {}", j + 1),
    }
}

/// Slack on the limits (rad), for the rounding of degree-radian conversions
/// and of grid arithmetic: an angle written as the limit itself is inside.
const TOLERANCE_RAD: f64 = 1e-9;

/// Which end of a joint's range was crossed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    Lower,
    Upper,
}

impl Bound {
    fn relation(self) -> &'static str {
        match self {
            Bound::Lower => "below",
            Bound::Upper => "above",
        }
    }

    fn key(self) -> &'static str {
        match self {
            Bound::Lower => "lower_limit_deg",
            Bound::Upper => "upper_limit_deg",
        }
    }
}

/// A joint angle outside its range: which joint, the angle and the limit
/// (degrees, model convention) and the robot file key that sets the limit.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{joint} angle {angle_deg:.3}° is {} its limit {limit_deg:.3}° (model convention, \
     docs/conventions.md §2; robot file key {key_prefix}.{})",
    .bound.relation(),
    .bound.key()
)]
pub struct OutsideLimits {
    /// The joint's name ([`JOINT_NAMES`] on a three-joint arm, else `joint N`, from 1).
    pub joint: String,
    /// Where its range is set in the robot file (`joints.shoulder`, `actuators[1]`).
    pub key_prefix: String,
    pub angle_deg: f64,
    pub limit_deg: f64,
    pub bound: Bound,
}

/// A trajectory that asks for an angle outside the limits, and when.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("the reference at t = {time_s:.3} s: {outside}")]
pub struct TrajectoryOutsideLimits {
    pub time_s: f64,
    pub outside: OutsideLimits,
}

/// Every joint's range (rad, model coordinates), in joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub lower_rad: Vec<f64>,
    pub upper_rad: Vec<f64>,
}

impl JointLimits {
    /// The limits of every joint of `arm`.
    pub fn of(arm: &dyn ArmModel) -> Self {
        let joints = arm.joints();
        JointLimits {
            lower_rad: joints.iter().map(|p| p.lower_limit_rad).collect(),
            upper_rad: joints.iter().map(|p| p.upper_limit_rad).collect(),
        }
    }

    /// Every joint whose angle (rad, model coordinates) is outside its range;
    /// an angle missing from `theta_rad` counts as outside (NaN).
    pub fn violations<'a>(&'a self, theta_rad: &'a [f64]) -> impl Iterator<Item = OutsideLimits> + 'a {
        let joints = self.lower_rad.len();
        (0..joints).filter_map(move |j| {
            let (lo, hi) = (self.lower_rad[j], self.upper_rad[j]);
            let angle = theta_rad.get(j).copied().unwrap_or(f64::NAN);
            // NaN counts as outside.
            let (bound, limit) = if angle.is_nan() || angle < lo - TOLERANCE_RAD {
                (Bound::Lower, lo)
            } else if angle > hi + TOLERANCE_RAD {
                (Bound::Upper, hi)
            } else {
                return None;
            };
            let joint = joint_name(j, joints);
            let key_prefix = if joints == JOINT_NAMES.len() {
                format!("joints.{joint}")
            } else {
                format!("actuators[{j}]")
            };
            Some(OutsideLimits {
                joint,
                key_prefix,
                angle_deg: angle.to_degrees(),
                limit_deg: limit.to_degrees(),
                bound,
            })
        })
    }

    /// `Ok` when every angle (rad, model coordinates) is within its range;
    /// otherwise the first joint outside.
    pub fn check(&self, theta_rad: &[f64]) -> Result<(), OutsideLimits> {
        self.violations(theta_rad).next().map_or(Ok(()), Err)
    }

    /// Checks every angle `trajectory` will ever ask for: its waypoints bound
    /// it ([`Trajectory::waypoints`]).
    pub fn check_trajectory(&self, trajectory: &Trajectory) -> Result<(), TrajectoryOutsideLimits> {
        for (time_s, angles) in trajectory.waypoints() {
            self.check(angles)
                .map_err(|outside| TrajectoryOutsideLimits { time_s, outside })?;
        }
        Ok(())
    }

    /// Checks every point of a shoulder × elbow grid (rad), the maps over
    /// the workspace. The base angle changes no mode or deflection
    /// (docs/conventions.md §1) and is not checked.
    pub fn check_grid(&self, shoulder_rad: &[f64], elbow_rad: &[f64]) -> Result<(), OutsideLimits> {
        let base = self.lower_rad.first().copied().unwrap_or(0.0);
        for &s in shoulder_rad {
            for &e in elbow_rad {
                self.check(&[base, s, e])?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;

    /// The thesis' ranges (Table 3.5: base ±135°, shoulder −30..90°,
    /// elbow ±90°): the ends are inside, a hair beyond them is not, and the
    /// error names the joint, the angle, the limit, the convention and the key.
    #[test]
    fn thesis_limits_accept_their_ends_and_name_what_is_outside() {
        let limits = JointLimits::of(&robots::thesis());
        let rad = |d: [f64; 3]| d.map(f64::to_radians);
        assert!(limits.check(&rad([-135.0, -30.0, 90.0])).is_ok());
        assert!(limits.check(&rad([135.0, 90.0, -90.0])).is_ok());
        let err = limits.check(&rad([0.0, 90.01, 0.0])).unwrap_err();
        assert_eq!((err.joint.as_str(), err.bound), ("shoulder", Bound::Upper));
        approx::assert_abs_diff_eq!(err.angle_deg, 90.01, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(err.limit_deg, 90.0, epsilon = 1e-9);
        let text = err.to_string();
        for part in [
            "shoulder angle 90.010°",
            "above",
            "90.000°",
            "model convention",
            "joints.shoulder.upper_limit_deg",
        ] {
            assert!(text.contains(part), "{text:?} lacks {part:?}");
        }
        let err = limits.check(&rad([0.0, 0.0, -100.0])).unwrap_err();
        assert_eq!((err.joint.as_str(), err.bound), ("elbow", Bound::Lower));
        let all: Vec<_> = limits
            .violations(&rad([140.0, 0.0, -100.0]))
            .map(|v| v.joint)
            .collect();
        assert_eq!(all, ["base", "elbow"]);
        // NaN is never inside.
        assert!(limits.check(&[f64::NAN, 0.0, 0.0]).is_err());
    }

    /// A trajectory is refused at the first waypoint outside, with its time;
    /// a grid at the first point outside.
    #[test]
    fn trajectories_and_grids_are_checked_point_by_point() {
        let limits = JointLimits::of(&robots::thesis());
        let inside = Trajectory::hold([0.0, 1.0, 0.0])
            .then_step([0.5, 0.5, -0.5], 1.0)
            .unwrap();
        assert!(limits.check_trajectory(&inside).is_ok());
        let beyond = inside.then_step([0.5, 0.5, 2.0], 1.0).unwrap();
        let err = limits.check_trajectory(&beyond).unwrap_err();
        assert_eq!(err.time_s, 2.0);
        assert_eq!(err.outside.joint, "elbow");
        assert!(limits.check_grid(&[0.0, 1.0], &[-1.0, 1.0]).is_ok());
        let err = limits.check_grid(&[0.0, 1.6], &[0.0]).unwrap_err();
        assert_eq!(err.joint, "shoulder");
    }
}
