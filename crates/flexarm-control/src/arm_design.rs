//! Control design on the linearised arm: the LQR of §8.3 (continuous, and its
//! discrete equivalent with the cross term of Appendix B.2.1), and the closed
//! loop of the Chapter 7 PD with its derivative filters (the form of Table 7.2).

use crate::pd::PdGains;
use flexarm_linear::design::{Regulator, dlqr, lqr};
use flexarm_linear::discretize::{c2d, discrete_cost};
use flexarm_linear::{Complex, LinearError, Mat, analysis};
use flexarm_model::linearize::{
    self, LinearModel, LinearizeError, LinearizeOptions, OperatingPoint, STATES, degrees_text,
};
use flexarm_model::model::Model;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    #[error(transparent)]
    Linearize(#[from] LinearizeError),
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error("{what} must have {expected} entries, got {got}")]
    WeightCount {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("a gain schedule of {points} configurations exceeds the limit of {limit} (a larger grid step)")]
    TooManyGridPoints { points: usize, limit: usize },
    /// The design at one configuration failed: which one (a schedule has
    /// many). `cause` is in the message, not a `source`, so an error chain
    /// says it once.
    #[error("at θ = {} deg: {cause}", degrees_text(theta_rad))]
    AtPoint {
        theta_rad: [f64; 3],
        cause: Box<DesignError>,
    },
}

/// R_xx of eq 8.8 over x = [q̇; q] (the thesis' state order, eq 6.27).
pub const THESIS_STATE_WEIGHTS: [f64; STATES] = [
    90.0, 10.0, 10.0, 4.0, 0.5, 8.0, 0.5, 400.0, 600.0, 100.0, 60.0, 100.0, 100.0, 100.0,
];
/// R_uu of eq 8.9: 3 × diag(2, 1, 0.5), on volts.
pub const THESIS_INPUT_WEIGHTS: [f64; 3] = [6.0, 3.0, 1.5];

/// An LQR designed on the arm, u = −K x (volts from the deviation of x = [q̇; q]).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmRegulator {
    pub linear: LinearModel,
    pub regulator: Regulator,
    /// `Some` for the discrete equivalent (poles then in the z-plane).
    pub sample_time_s: Option<f64>,
}

/// Diagonal weights from a list, checking its length.
pub fn diagonal(what: &'static str, weights: &[f64], expected: usize) -> Result<Mat, DesignError> {
    if weights.len() != expected {
        return Err(DesignError::WeightCount {
            what,
            expected,
            got: weights.len(),
        });
    }
    Ok(Mat::from_diagonal(&nalgebra::DVector::from_column_slice(weights)))
}

/// The LQR at the static equilibrium at `theta` (rad) with weights `rxx`
/// (14) and `ruu` (3). With a sample time, the continuous cost is converted to
/// its exact discrete equivalent (Qd, Rd and the cross term Nd, eqs B.9, B.10, B.11 and B.12)
/// and the discrete LQR of the zero-order-hold model is returned.
pub fn lqr_at(
    model: &Model,
    theta: [f64; 3],
    options: LinearizeOptions,
    rxx: &[f64],
    ruu: &[f64],
    sample_time_s: Option<f64>,
) -> Result<ArmRegulator, DesignError> {
    let q = diagonal("state weights", rxx, STATES)?;
    let r = diagonal("input weights", ruu, 3)?;
    let design = || -> Result<ArmRegulator, DesignError> {
        let linear = linearize::linearize(model, OperatingPoint::StaticEquilibrium { theta }, options)?;
        let regulator = match sample_time_s {
            None => lqr(&linear.a, &linear.b, &q, &r, None)?,
            Some(ts) => {
                let cost = discrete_cost(&linear.a, &linear.b, &q, &r, ts)?;
                let (ad, bd) = c2d(&linear.a, &linear.b, ts)?;
                dlqr(&ad, &bd, &cost.q, &cost.r, Some(&cost.n))?
            }
        };
        Ok(ArmRegulator {
            linear,
            regulator,
            sample_time_s,
        })
    };
    design().map_err(|e| DesignError::AtPoint {
        theta_rad: theta,
        cause: Box::new(e),
    })
}

/// Closed-loop poles (rad/s) of the joint PD of eq 7.2 on the arm linearised
/// at `theta`, with the derivative filters' three states: u = −k_p θ +
/// k_d·s/(τs + 1)(−θ), gravity balanced by the compensation (its u0).
pub fn pd_closed_loop_poles(
    model: &Model,
    theta: [f64; 3],
    gains: &PdGains,
    options: LinearizeOptions,
) -> Result<Vec<Complex>, DesignError> {
    let lin = linearize::linearize(model, OperatingPoint::StaticEquilibrium { theta }, options)?;
    let tau = gains.derivative_filter_s;
    let n = STATES + 3;
    let mut a = Mat::zeros(n, n);
    a.view_mut((0, 0), (STATES, STATES)).copy_from(&lin.a);
    for j in 0..3 {
        let (kp, kd) = (gains.proportional_v_per_rad[j], gains.derivative_v_s_per_rad[j]);
        let (theta_col, filter) = (7 + j, STATES + j);
        // Filter state x_f: ẋ_f = (e − x_f)/τ with e = −θ; D term k_d (e − x_f)/τ.
        for row in 0..STATES {
            a[(row, theta_col)] += lin.b[(row, j)] * (-kp - kd / tau);
            a[(row, filter)] += lin.b[(row, j)] * (-kd / tau);
        }
        a[(filter, theta_col)] = -1.0 / tau;
        a[(filter, filter)] = -1.0 / tau;
    }
    Ok(analysis::try_eigenvalues(&a)?)
}

/// Natural frequency (rad/s) and damping ratio of a continuous pole.
pub fn frequency_and_damping(pole: Complex) -> (f64, f64) {
    let w = pole.norm();
    (w, if w > 0.0 { -pole.re / w } else { 1.0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_linear::riccati::care;
    use flexarm_model::robots;

    fn design_options() -> LinearizeOptions {
        LinearizeOptions {
            gravity: false,
            damping: true,
            joints_locked: false,
        }
    }

    /// The continuous LQR of §8.3 at θ2 = 0, θ3 = 90° with the thesis' weights.
    fn lqr_at_the_design_point() -> ArmRegulator {
        let theta = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
        let weights = (&THESIS_STATE_WEIGHTS, &THESIS_INPUT_WEIGHTS);
        lqr_at(
            &robots::thesis(),
            theta,
            design_options(),
            weights.0,
            weights.1,
            None,
        )
        .unwrap()
    }

    /// The regulator stabilises the arm and its Riccati solution satisfies
    /// eq 8.7 to round-off (residual recomputed here from the linear model).
    #[test]
    fn lqr_satisfies_eq_8_7_and_stabilises() {
        let d = lqr_at_the_design_point();
        let (a, b) = (&d.linear.a, &d.linear.b);
        let q = diagonal("q", &THESIS_STATE_WEIGHTS, STATES).unwrap();
        let r = diagonal("r", &THESIS_INPUT_WEIGHTS, 3).unwrap();
        let p = &d.regulator.riccati;
        let residual =
            p * a + a.transpose() * p - p * b * r.clone().try_inverse().unwrap() * b.transpose() * p + &q;
        assert!(
            residual.norm() / q.norm() < 1e-8,
            "{}",
            residual.norm() / q.norm()
        );
        assert!(d.regulator.closed_loop_poles.iter().all(|s| s.re < 0.0));
        // Same P from the Riccati solver called directly.
        let direct = care(a, b, &q, &r, None).unwrap();
        assert!((direct - p).norm() / p.norm() < 1e-9);
    }

    /// §8.3: at θ2 = 0, θ3 = 90° the vertical and horizontal motions decouple:
    /// the shoulder and elbow gains on the out-of-plane states (base, δ2z, δ3z)
    /// vanish, as do the base gains on the in-plane states.
    #[test]
    fn lqr_at_the_design_point_has_the_decoupled_zero_pattern() {
        let d = lqr_at_the_design_point();
        let k = &d.regulator.gain;
        let largest = k.amax();
        let out_of_plane = [0, 4, 6, 7, 11, 13];
        let in_plane = [1, 2, 3, 5, 8, 9, 10, 12];
        for &s in &out_of_plane {
            assert!(k[(1, s)].abs() < 1e-9 * largest && k[(2, s)].abs() < 1e-9 * largest);
        }
        for &s in &in_plane {
            assert!(k[(0, s)].abs() < 1e-9 * largest);
        }
        assert!(k[(0, 7)].abs() > 1e-3 && k[(1, 8)].abs() > 1e-3 && k[(2, 9)].abs() > 1e-3);
    }

    /// The exact discrete equivalent converges to the continuous design as the
    /// sample time shrinks, at first order in T (halving T halves the gap).
    #[test]
    fn discrete_lqr_converges_to_the_continuous_one() {
        let model = robots::thesis();
        let theta = [0.0, 0.3, 1.2];
        let opts = design_options();
        let w = (&THESIS_STATE_WEIGHTS, &THESIS_INPUT_WEIGHTS);
        let c = lqr_at(&model, theta, opts, w.0, w.1, None).unwrap();
        let gap = |ts: f64| {
            let d = lqr_at(&model, theta, opts, w.0, w.1, Some(ts)).unwrap();
            (&c.regulator.gain - &d.regulator.gain).norm() / c.regulator.gain.norm()
        };
        let (coarse, fine) = (gap(2e-4), gap(1e-4));
        assert!(fine < 0.05, "gap {fine}");
        approx::assert_relative_eq!(coarse / fine, 2.0, max_relative = 0.05);
    }

    /// A rigid joint under PD alone: I s² + b s + K_T (k_p + k_d s/(τs + 1)) = 0,
    /// a cubic whose roots the 17-state closed loop must contain when the
    /// base axis is vertical and the arm straight up (base decoupled).
    #[test]
    fn pd_closed_loop_contains_the_single_joint_cubic() {
        let model = robots::thesis();
        let gains = PdGains::thesis();
        let theta = [0.0, std::f64::consts::FRAC_PI_2, 0.0];
        let poles = pd_closed_loop_poles(&model, theta, &gains, design_options()).unwrap();
        let j = &model.joints[0];
        let (i, b, kt, tau) = (
            j.inertia_kg_m2,
            j.viscous_damping_n_m_s_per_rad,
            j.torque_constant_n_m_per_v,
            0.01,
        );
        let (kp, kd) = (
            gains.proportional_v_per_rad[0] * kt,
            gains.derivative_v_s_per_rad[0] * kt,
        );
        // (I s² + b s + kp)(τ s + 1) + kd s = 0.
        let cubic = |s: Complex| (s * s * i + s * b + kp) * (s * tau + 1.0) + s * kd;
        let on_cubic: Vec<_> = poles.iter().filter(|s| cubic(**s).norm() < 1e-6 * kp).collect();
        assert_eq!(on_cubic.len(), 3, "{poles:?}");
    }
}
