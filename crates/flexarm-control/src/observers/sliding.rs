//! The sliding observer of §8.9.2 (eqs 8.25, 8.26 and 8.27): the quasi-linear observer
//! plus a switching term K_s·sign(θ − θ̂) on the joint-angle errors only.
//!
//! The thesis took the error vector of the switching term as the joint-angle
//! error ("since the quasi-linear observer gave acceptable results in
//! estimating the flexible states") and K_s = (10-100)·B (eq 8.27), 25·B in its
//! runs. Held over a sample, the continuous term K_s·sign integrates to
//! ∫₀ᵀ e^{As} ds · K_s · sign = 25·Bd·sign, so the discrete gain is 25·Bd.

use super::quasi_linear::{
    ObserverError, QuasiLinearConfig, QuasiLinearObserver, SwitchingGain, TipVelocitySource,
};
use super::{Observer, StateEstimate};
use crate::ThesisMeasurement;
use flexarm_model::model::Model;

/// K_s / B of eq 8.27 in the thesis' runs (Figures 8.35-8.40).
pub const THESIS_SWITCHING_GAIN: f64 = 25.0;

/// Eq 8.25 at run time: the quasi-linear observer and the switching gain.
#[derive(Debug, Clone)]
pub struct SlidingObserver {
    observer: QuasiLinearObserver,
    switching: SwitchingGain,
}

impl SlidingObserver {
    /// The quasi-linear observer of `config` with K_s = `gain_over_b`·B.
    pub fn new(config: &QuasiLinearConfig, gain_over_b: f64, nominal: &Model) -> Result<Self, ObserverError> {
        if !gain_over_b.is_finite() {
            return Err(ObserverError::BadSetting {
                what: "switching gain",
                value: gain_over_b,
            });
        }
        let observer = QuasiLinearObserver::new(config, nominal)?;
        Ok(SlidingObserver {
            switching: observer.input_matrix() * gain_over_b,
            observer,
        })
    }

    /// As [`QuasiLinearObserver::update_with_tip_velocities`], with the switching term.
    pub fn update_with_tip_velocities(
        &mut self,
        time_s: f64,
        joint_angles_rad: &[f64; 3],
        tip_velocities_m_s: &[f64; 4],
        applied_volts: &[f64; 3],
    ) -> StateEstimate {
        let source = TipVelocitySource::Direct(tip_velocities_m_s);
        self.observer.step(
            time_s,
            joint_angles_rad,
            source,
            applied_volts,
            Some(&self.switching),
        )
    }
}

impl Observer for SlidingObserver {
    fn name(&self) -> &str {
        "sliding"
    }

    fn reset(&mut self, measurement: &ThesisMeasurement) {
        self.observer.reset(measurement);
    }

    fn update(&mut self, measurement: &ThesisMeasurement, applied_volts: &[f64; 3]) -> StateEstimate {
        let source = TipVelocitySource::Readings(&measurement.tip_accelerations_m_s2);
        let angles = &measurement.joint_angles_rad;
        self.observer.step(
            measurement.time_s,
            angles,
            source,
            applied_volts,
            Some(&self.switching),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observers::quasi_linear::QuasiLinearDesign;
    use crate::observers::quasi_linear::tests::{direct, track};
    use flexarm_model::robots;

    /// With K_s = 0 the sliding observer is the quasi-linear one, bit for bit,
    /// on accelerometer readings through the whole chain.
    #[test]
    fn zero_switching_gain_is_the_quasi_linear_observer() {
        let model = robots::thesis();
        let config = QuasiLinearConfig::thesis(1e-3);
        let mut sliding = SlidingObserver::new(&config, 0.0, &model).unwrap();
        let mut quasi = QuasiLinearObserver::new(&config, &model).unwrap();
        let at = |k: usize| {
            let t = k as f64 * 1e-3;
            ThesisMeasurement {
                time_s: t,
                joint_angles_rad: [0.2 * t, -0.1 * t, 1.5 + 0.3 * (2.0 * t).sin()],
                tip_accelerations_m_s2: [(20.0 * t).sin(), 0.3, -(15.0 * t).cos(), 0.1 * t],
            }
        };
        sliding.reset(&at(0));
        quasi.reset(&at(0));
        for k in 0..500 {
            let volts = [0.5, 1.0 + 0.01 * k as f64, -0.3];
            assert_eq!(sliding.update(&at(k), &volts), quasi.update(&at(k), &volts));
        }
    }

    /// On the linear plant with exact tip velocities (as the quasi-linear
    /// test), with K_s = 25·B: the error is e⁺ = E e − Ks_d·s, E = (I − M C) Ad
    /// the quasi-linear error dynamics and s a vector of signs, so it is
    /// ultimately bounded by √3·Σᵢ ‖T Eⁱ Ks_d‖ (T maps x to the estimate's
    /// coordinates) plus the decaying ‖T Eᴺ e0‖; the error stays within that
    /// band over the second second, and the switching really acts (the error
    /// differs from the quasi-linear observer's).
    #[test]
    fn error_converges_to_the_switching_band_on_the_linear_plant() {
        use flexarm_linear::Mat;
        use flexarm_model::linearize::STATES;
        let model = robots::thesis();
        let config = direct(1e-3);
        let design = QuasiLinearDesign::new(&config, &model).unwrap();
        let mut sliding = SlidingObserver::new(&config, THESIS_SWITCHING_GAIN, &model).unwrap();
        let q0 = design.linear.q0;
        sliding.reset(&ThesisMeasurement {
            joint_angles_rad: [q0[0], q0[1], q0[2]],
            ..Default::default()
        });
        let steps = 2000;
        let errors = track(&model, &design, 1.0, steps, |s, u| {
            let m = &s.measurement;
            sliding.update_with_tip_velocities(m.time_s, &m.joint_angles_rad, &s.tip_velocities_m_s, u)
        });
        // T: estimate coordinates of a deviation (linear part).
        let s = &design.sag_slope;
        let mut t = Mat::zeros(STATES, STATES);
        for j in 0..3 {
            t[(j, 7 + j)] = 1.0;
            t[(3 + j, j)] = 1.0;
        }
        for i in 0..4 {
            t[(6 + i, 10 + i)] = 1.0;
            t[(10 + i, 3 + i)] = 1.0;
            for j in 0..3 {
                t[(6 + i, 7 + j)] = -s[i][j];
                t[(10 + i, j)] = -s[i][j];
            }
        }
        let e = (Mat::identity(STATES, STATES) - &design.estimator.gain * &design.c) * &design.ad;
        let ks = &design.bd * THESIS_SWITCHING_GAIN;
        let (mut power, mut band) = (Mat::identity(STATES, STATES), 0.0);
        for _ in 0..steps {
            band += 3f64.sqrt() * (&t * &power * &ks).norm();
            power = &e * power;
        }
        let x0 = crate::observers::quasi_linear::tests::wrong_start();
        let bound = band + (&t * &power * x0).norm();
        let worst = errors[steps / 2..].iter().cloned().fold(0.0, f64::max);
        assert!(worst < bound, "{worst} vs {bound}");
        // The quasi-linear error is down to ~1e-7 by then: the switching is felt.
        assert!(worst > 1e-4, "{worst}");
    }
}
