//! Phase compensation of the linearised estimator's deflections (an option;
//! the thesis used the band-passed estimate as it is, §8.4, eqs 8.15, 8.16, 8.17, 8.18 and 8.19).
//!
//! The accelerometer readings arrive through the 1-40 Hz band-pass of §8.4,
//! and δ ≈ W(θ3) a inherits its phase. The 1 Hz second-order Butterworth
//! high-pass s²/(s² + √2ω_c s + ω_c²) leads by 180° − atan2(√2 r, 1 − r²)
//! at r = f/f_c: 43.3°, 27.9°, 16.4°, 9.0° at 2, 3, 5, 9 Hz (the arm's first
//! modes), while the 40 Hz low-pass lags by 4.1°, 6.1°, 10.2°, 18.5° and the
//! averaging of the 4 kHz samples over a 1 ms controller period by a further
//! 1.5 samples (0.3°, 0.4°, 0.7°, 1.2°). The estimate therefore leads the
//! deflection by 39.0°, 21.5°, 5.6°, −10.7° at 2, 3, 5, 9 Hz: a feedback on
//! it acts partly on the deflection's rate, in the wrong proportion.
//!
//! The compensation replaces the sensor's high-pass by one with a lower
//! corner, exactly: the section C = HP_fc/HP_1Hz
//! ([`Biquad::high_pass_corner_shift`]) cancels the high-pass' poles with its
//! zeros, so HP_1Hz · C = HP_fc at the controller's rate. At f_c = 0.2 Hz the
//! high-pass leads by 8.1°, 5.4°, 3.2°, 1.8° at 2, 3, 5, 9 Hz and the whole
//! chain by 3.8°, −1.1°, −7.6°, −17.9° (the low-pass' lag, not compensated:
//! undoing it would amplify the noise above 40 Hz); its gain is within 10⁻⁴ of
//! one above 2 Hz, where the 1 Hz high-pass has 0.970 at 2 Hz. The chain
//! keeps its double zero at DC, so a constant offset (the accelerometers'
//! bias, the static sag of a payload the model does not know) is still
//! rejected; a lower corner only makes its rejection slower.
//!
//! Slower is the catch: the readings also carry gravity, g·up along the
//! sensor axes, which changes as the arm moves. The 1 Hz high-pass shows 11 %
//! of a change made in 1 s (fifth-order, the standard manoeuvre of §11.3.1)
//! at its peak and 0.3 % half a second after; a 0.2 Hz one 52 % at the peak
//! and still 18 % and 15 % one and two seconds after, when the standard
//! manoeuvre (θ2 + θ3 from 90° to 10°) changes the forearm's gravity reading
//! by 0.98 g. That would be a phantom deflection of half the sag change. So
//! the compensation also removes gravity's part of the readings: that of the
//! undeformed arm, g [cos θ2, 0, cos(θ2 + θ3), 0] on [a2y, a2z, a3y, a3z]
//! (docs/conventions.md §1: gravity lies in the plane of the link-2 frame's
//! x and y axes), passed through a replica of the compensated band
//! HP_fc · LP_40Hz from the encoder angles. It depends on g and the joint
//! angles only, not on the masses, so a payload error does not enter it. What
//! it leaves out, the sensor axes' tilt by the deflection itself (the sag
//! slope, about 1 % of g), is what the 1 Hz estimate leaves too. The
//! quasi-static bending by the manoeuvre's accelerations is real deflection
//! and passes, more of it than through the 1 Hz high-pass.
//!
//! Per step: four sections C and two replica band-passes (eight biquads) and
//! two table cosines; nothing allocated.

use crate::cosine_table::CosineTable;
use crate::filters::{BandPass, Biquad};
use flexarm_model::accelerometers::CHANNELS;

/// Settings of the phase compensation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseCompensation {
    /// The band-pass the readings arrive through (Hz), [high-pass corner,
    /// low-pass corner]: the accelerometers' `band_hz` (§8.4: [1, 40]).
    pub sensor_band_hz: [f64; 2],
    /// The high-pass corner the compensated readings see instead (Hz),
    /// positive and below `sensor_band_hz[0]`.
    pub corner_hz: f64,
}

impl PhaseCompensation {
    /// The corner of the module doc's numbers: 0.2 Hz, a decade below the
    /// first modes (2-9 Hz), where the high-pass leads by 5.4° at 3 Hz.
    pub const CORNER_HZ: f64 = 0.2;

    /// For the thesis' 1-40 Hz sensors, with the 0.2 Hz corner.
    pub fn thesis_sensors() -> Self {
        PhaseCompensation {
            sensor_band_hz: [1.0, 40.0],
            corner_hz: Self::CORNER_HZ,
        }
    }
}

/// The compensation's filters (mutable state).
#[derive(Debug, Clone)]
pub struct PhaseCompensator {
    /// C = HP_fc/HP_sensor on each reading.
    shifts: [Biquad; CHANNELS],
    /// HP_fc · LP_sensor on gravity's part of the two y readings.
    gravity_filters: [BandPass; 2],
    gravity_m_s2: f64,
    cosines: &'static CosineTable,
}

impl PhaseCompensator {
    pub fn new(config: PhaseCompensation, gravity_m_s2: f64, sample_period_s: f64) -> Self {
        let rate_hz = 1.0 / sample_period_s;
        let [high_hz, low_hz] = config.sensor_band_hz;
        PhaseCompensator {
            shifts: [Biquad::high_pass_corner_shift(high_hz, config.corner_hz, rate_hz); CHANNELS],
            gravity_filters: [BandPass::new(config.corner_hz, low_hz, rate_hz); 2],
            gravity_m_s2,
            cosines: CosineTable::shared(),
        }
    }

    /// Gravity's part of the y readings [a2y, a3y] of the undeformed arm at
    /// the joint angles `theta_rad` (m/s²): g·up along the tips' y axes, up =
    /// [sin θ2, cos θ2, 0] in the link-2 frame.
    #[inline(always)]
    fn gravity_y(&self, theta_rad: &[f64; 3]) -> [f64; 2] {
        [
            self.gravity_m_s2 * self.cosines.cos(theta_rad[1]),
            self.gravity_m_s2 * self.cosines.cos(theta_rad[1] + theta_rad[2]),
        ]
    }

    /// The arm at rest at `theta_rad` with the sensors settled (band-passed
    /// readings zero): every filter in its steady state, outputs zero.
    pub fn reset(&mut self, theta_rad: &[f64; 3]) {
        for shift in &mut self.shifts {
            shift.settle(0.0);
        }
        let gravity = self.gravity_y(theta_rad);
        for (filter, g) in self.gravity_filters.iter_mut().zip(gravity) {
            filter.settle(g);
        }
    }

    /// The compensated readings [a2y, a2z, a3y, a3z] (m/s²) from the
    /// band-passed ones, gravity's part removed.
    #[inline(always)]
    pub fn update(&mut self, theta_rad: &[f64; 3], readings_m_s2: &[f64; CHANNELS]) -> [f64; CHANNELS] {
        let mut out: [f64; CHANNELS] = std::array::from_fn(|c| self.shifts[c].update(readings_m_s2[c]));
        let gravity = self.gravity_y(theta_rad);
        out[0] -= self.gravity_filters[0].update(gravity[0]);
        out[2] -= self.gravity_filters[1].update(gravity[1]);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::accelerometers::tip_specific_force;
    use flexarm_model::kinematics::DOF;
    use flexarm_model::robots;

    /// The gravity model is the accelerometers' reading of the undeformed arm
    /// at rest (flexarm_model::accelerometers, through the kinematics).
    #[test]
    fn gravity_part_is_the_reading_at_rest() {
        let model = robots::thesis();
        let c = PhaseCompensator::new(PhaseCompensation::thesis_sensors(), model.params.g, 1e-3);
        for theta in [[0.0, 1.4, 0.0], [0.7, 0.87, -0.7], [-0.3, 0.2, 1.1]] {
            let q = [theta[0], theta[1], theta[2], 0.0, 0.0, 0.0, 0.0];
            let a = tip_specific_force(&model, &q, &[0.0; DOF], &[0.0; DOF]);
            let [g2, g3] = c.gravity_y(&theta);
            for (reading, expected) in a.iter().zip([g2, 0.0, g3, 0.0]) {
                approx::assert_abs_diff_eq!(*reading, expected, epsilon = 1e-12);
            }
        }
    }
}
