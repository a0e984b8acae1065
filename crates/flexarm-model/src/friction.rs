//! Joint friction of a harmonic drive, robot side (docs/conventions.md §5):
//! a breakaway torque above the sliding level, a Stribeck curve between them,
//! and a ripple with the joint angle.
//!
//! The sliding friction at speed |θ̇| and angle θ is
//!
//!   F(θ̇, θ) = [F_c + (F_s − F_c) exp(−(θ̇/v_s)²)] · (1 + a sin(n θ + φ)),
//!
//! and a joint at rest breaks away when the torque that holds it exceeds
//! F(0, θ) = F_s (1 + a sin(n θ + φ)). F_c is `coulomb_friction_n_m`, F_s
//! `stiction_n_m`, v_s the Stribeck velocity, a the ripple's fraction and n its
//! cycles per joint revolution (a harmonic drive's friction repeats twice per
//! wave-generator turn: n = 2 × the gear ratio, 200 for the thesis' 100:1
//! drives, App. A; §5.3.2: "it may vary with the joint angle due to the
//! irregularity of the drive"). Without a curve (v_s = 0, a = 0) F is F_c at
//! every speed and angle, the classical Coulomb model with a separate breakaway.

use crate::toml_file::Bound;
use serde::{Deserialize, Serialize};

/// Most ripple cycles per joint revolution accepted (a 1000:1 drive's 2000,
/// with margin); the plant's fixed step must resolve them.
pub const MAX_RIPPLE_CYCLES_PER_REVOLUTION: f64 = 1e4;

/// The optional shape of a joint's friction beyond its two levels, as a robot
/// file gives it (`[joints.base.friction_curve]`, or `friction_curve = {…}` in
/// an `[[actuators]]` entry). Every key defaults to 0: no Stribeck curve, no ripple.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionCurveSpec {
    /// v_s (rad/s): how fast the friction falls from breakaway to the sliding
    /// level; 0 for a drop on the first step of motion.
    #[serde(default)]
    pub stribeck_velocity_rad_s: f64,
    /// a: the ripple's amplitude as a fraction of the friction (0 ≤ a < 1).
    #[serde(default)]
    pub ripple_fraction: f64,
    /// n: ripple cycles per joint revolution.
    #[serde(default)]
    pub ripple_cycles_per_revolution: f64,
    /// φ: the ripple's phase at θ = 0 (degrees).
    #[serde(default)]
    pub ripple_phase_deg: f64,
}

impl FrictionCurveSpec {
    /// `Err((key under the curve's table, reason))` for a curve no drive has.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let checks = [
            (
                "stribeck_velocity_rad_s",
                self.stribeck_velocity_rad_s,
                Bound::NonNegative,
            ),
            ("ripple_fraction", self.ripple_fraction, Bound::NonNegative),
            (
                "ripple_cycles_per_revolution",
                self.ripple_cycles_per_revolution,
                Bound::NonNegative,
            ),
            ("ripple_phase_deg", self.ripple_phase_deg, Bound::Finite),
        ];
        for (key, value, bound) in checks {
            bound.check(value).map_err(|reason| (key.to_string(), reason))?;
        }
        if self.ripple_fraction >= 1.0 {
            return Err((
                "ripple_fraction".into(),
                format!(
                    "{} would make the friction negative at the ripple's trough; give a fraction below 1",
                    self.ripple_fraction
                ),
            ));
        }
        if self.ripple_cycles_per_revolution > MAX_RIPPLE_CYCLES_PER_REVOLUTION {
            return Err((
                "ripple_cycles_per_revolution".into(),
                format!(
                    "{} is above the limit of {MAX_RIPPLE_CYCLES_PER_REVOLUTION}",
                    self.ripple_cycles_per_revolution
                ),
            ));
        }
        Ok(())
    }
}

/// One joint's friction (N·m, rad/s, rad): the two levels and the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    /// F_c: the sliding level, reached at speeds well above v_s (Table 5.7).
    pub coulomb_n_m: f64,
    /// F_s: the breakaway torque at the ripple's mean, at least F_c.
    pub breakaway_n_m: f64,
    pub stribeck_velocity_rad_s: f64,
    pub ripple_fraction: f64,
    /// n: cycles per joint revolution, so that sin(n θ) with θ in rad repeats n times a turn.
    pub ripple_cycles_per_revolution: f64,
    pub ripple_phase_rad: f64,
}

impl JointFriction {
    /// From a robot file's levels and optional curve.
    pub fn new(coulomb_n_m: f64, breakaway_n_m: f64, curve: &FrictionCurveSpec) -> Self {
        JointFriction {
            coulomb_n_m,
            breakaway_n_m,
            stribeck_velocity_rad_s: curve.stribeck_velocity_rad_s,
            ripple_fraction: curve.ripple_fraction,
            ripple_cycles_per_revolution: curve.ripple_cycles_per_revolution,
            ripple_phase_rad: curve.ripple_phase_deg.to_radians(),
        }
    }

    /// Friction with no breakaway excess and no curve: F_c at rest and moving.
    pub fn coulomb(level_n_m: f64) -> Self {
        Self::new(level_n_m, level_n_m, &FrictionCurveSpec::default())
    }

    /// The ripple's factor 1 + a sin(n θ + φ) at joint angle `angle_rad`
    /// (exactly 1 without a ripple).
    fn ripple(&self, angle_rad: f64) -> f64 {
        if self.ripple_fraction == 0.0 {
            return 1.0;
        }
        1.0 + self.ripple_fraction
            * (self.ripple_cycles_per_revolution * angle_rad + self.ripple_phase_rad).sin()
    }

    /// The torque (N·m, ≥ 0) above which a joint at rest at `angle_rad` starts to move.
    pub fn breakaway_at(&self, angle_rad: f64) -> f64 {
        self.breakaway_n_m * self.ripple(angle_rad)
    }

    /// The magnitude (N·m) of the friction on a joint sliding at `speed_rad_s`
    /// (either sign) at `angle_rad`; it opposes the motion.
    pub fn sliding_at(&self, speed_rad_s: f64, angle_rad: f64) -> f64 {
        let level = if self.stribeck_velocity_rad_s > 0.0 {
            let x = speed_rad_s / self.stribeck_velocity_rad_s;
            self.coulomb_n_m + (self.breakaway_n_m - self.coulomb_n_m) * (-x * x).exp()
        } else {
            self.coulomb_n_m
        };
        level * self.ripple(angle_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn curved() -> JointFriction {
        JointFriction::new(
            10.0,
            15.0,
            &FrictionCurveSpec {
                stribeck_velocity_rad_s: 0.01,
                ripple_fraction: 0.1,
                ripple_cycles_per_revolution: 200.0,
                ripple_phase_deg: 30.0,
            },
        )
    }

    /// The Stribeck curve starts at the breakaway level, is (F_s − F_c)/e above
    /// F_c at v_s, and within 1e-9 of F_c at 5 v_s (e^−25); it is even in the speed.
    #[test]
    fn stribeck_curve_joins_breakaway_to_sliding() {
        let f = JointFriction {
            ripple_fraction: 0.0,
            ..curved()
        };
        assert_relative_eq!(f.sliding_at(0.0, 0.3), 15.0, max_relative = 1e-15);
        assert_relative_eq!(
            f.sliding_at(0.01, 0.3),
            10.0 + 5.0 / std::f64::consts::E,
            max_relative = 1e-14
        );
        assert_relative_eq!(
            f.sliding_at(-0.01, 0.3),
            f.sliding_at(0.01, 0.3),
            max_relative = 1e-15
        );
        assert!((f.sliding_at(0.05, 0.3) - 10.0).abs() < 1e-9);
        assert_eq!(f.breakaway_at(0.3), 15.0);
    }

    /// The ripple multiplies both levels by 1 + a sin(nθ + φ): its extremes are
    /// 1 ± a a quarter period either side of the zero crossing at θ = −φ/n, and
    /// it repeats after 2π/n.
    #[test]
    fn ripple_follows_the_joint_angle() {
        let f = curved();
        let n = 200.0;
        let phi = 30f64.to_radians();
        let peak = (std::f64::consts::FRAC_PI_2 - phi) / n;
        assert_relative_eq!(f.breakaway_at(peak), 15.0 * 1.1, max_relative = 1e-12);
        assert_relative_eq!(
            f.breakaway_at(peak + std::f64::consts::PI / n),
            15.0 * 0.9,
            max_relative = 1e-12
        );
        assert_relative_eq!(f.sliding_at(1.0, peak), 10.0 * 1.1, max_relative = 1e-12);
        let period = std::f64::consts::TAU / n;
        assert_relative_eq!(
            f.breakaway_at(0.7 + period),
            f.breakaway_at(0.7),
            max_relative = 1e-9
        );
        assert_relative_eq!(f.breakaway_at(-phi / n), 15.0, max_relative = 1e-12);
    }

    /// Without a curve the friction is exactly F_c at every speed and angle
    /// (the model the embedded robots had before curves existed).
    #[test]
    fn no_curve_is_plain_coulomb() {
        let f = JointFriction::new(7.05, 9.0, &FrictionCurveSpec::default());
        for (v, q) in [(0.0, 0.0), (1e-6, 1.0), (-3.0, -2.0)] {
            assert_eq!(f.sliding_at(v, q), 7.05);
        }
        assert_eq!(f.breakaway_at(1.3), 9.0);
    }

    /// A fraction of 1 or more, a negative velocity and too many cycles are
    /// refused, naming the key.
    #[test]
    fn impossible_curves_are_refused() {
        let bad = |c: FrictionCurveSpec| c.validate().unwrap_err().0;
        let base = FrictionCurveSpec::default();
        assert_eq!(
            bad(FrictionCurveSpec {
                ripple_fraction: 1.0,
                ..base
            }),
            "ripple_fraction"
        );
        assert_eq!(
            bad(FrictionCurveSpec {
                stribeck_velocity_rad_s: -1.0,
                ..base
            }),
            "stribeck_velocity_rad_s"
        );
        assert_eq!(
            bad(FrictionCurveSpec {
                ripple_cycles_per_revolution: 1e5,
                ..base
            }),
            "ripple_cycles_per_revolution"
        );
        assert!(base.validate().is_ok());
    }
}
