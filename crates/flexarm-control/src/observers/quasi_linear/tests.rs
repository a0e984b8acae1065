//! Tests of the quasi-linear observer on the linear plant.

use super::*;
use crate::filters::BandPass;
use flexarm_model::robots;
use nalgebra::DVector;

/// The zero-order-hold linear model as the plant, x⁺ = Ad x + Bd (u − u0),
/// its joint angles and the sensor-axis tip velocities its state implies,
/// and the state it would report as a [`StateEstimate`].
pub(crate) struct LinearPlant<'a> {
    pub model: &'a Model,
    pub design: &'a QuasiLinearDesign,
    pub x: DVector<f64>,
}

impl LinearPlant<'_> {
    pub fn q(&self) -> ([f64; DOF], [f64; DOF]) {
        let q0 = self.design.linear.q0;
        (
            std::array::from_fn(|i| q0[i] + self.x[DOF + i]),
            std::array::from_fn(|i| self.x[i]),
        )
    }

    pub fn advance(&mut self, du: &[f64; 3]) {
        self.x = &self.design.ad * &self.x + &self.design.bd * DVector::from_column_slice(du);
    }

    pub fn tip_velocities(&self) -> [f64; 4] {
        let (q, qd) = self.q();
        sensor_velocities(self.model, &q, &qd).along_axes_m_s
    }

    /// What the accelerometers read at rest at the plant's angles and
    /// deflections: gravity along the axes (eq 8.14).
    pub fn rest_reading(&self) -> [f64; 4] {
        let (q, _) = self.q();
        sensor_velocities(self.model, &q, &[0.0; DOF]).transport_m_s2
    }

    /// The estimate's coordinates of a deviation x: angles, joint
    /// velocities, deflections and rates beyond the linear sag.
    pub fn as_estimate(&self, x: &DVector<f64>) -> [f64; 14] {
        let s = &self.design.sag_slope;
        let beyond = |i: usize, o: usize| x[o + 3 + i] - (0..3).map(|j| s[i][j] * x[o + j]).sum::<f64>();
        std::array::from_fn(|k| match k {
            0..3 => self.design.linear.q0[k] + x[DOF + k],
            3..6 => x[k - 3],
            6..10 => beyond(k - 6, DOF),
            _ => beyond(k - 10, 0),
        })
    }
}

pub(crate) fn estimate_vector(e: &StateEstimate) -> [f64; 14] {
    let mut v = [0.0; 14];
    v[..3].copy_from_slice(&e.joint_angles_rad);
    v[3..6].copy_from_slice(&e.joint_velocities_rad_s);
    v[6..10].copy_from_slice(&e.vibration_m);
    v[10..].copy_from_slice(&e.vibration_rates_m_s);
    v
}

/// The plant's start: off the operating point in the joints and vibrating.
pub(crate) fn wrong_start() -> DVector<f64> {
    let mut x = DVector::zeros(STATES);
    x[DOF] = 1e-3;
    x[DOF + 1] = -1e-3;
    x[DOF + 2] = 2e-3;
    x[DOF + 4] = -1e-4;
    x[DOF + 5] = 2e-4;
    x[5] = 2e-3;
    x
}

/// A known input wobble about u0 (V).
pub(crate) fn input(k: usize) -> [f64; 3] {
    let t = k as f64 * 1e-3;
    [
        0.03 * (3.0 * t).sin(),
        0.02 * (5.0 * t).cos(),
        -0.025 * (4.0 * t).sin(),
    ]
}

/// The quasi-linear design at `sample_period_s` with exact tip velocities (eq 8.21 as written).
pub(crate) fn direct(sample_period_s: f64) -> QuasiLinearConfig {
    QuasiLinearConfig {
        sensing: TipVelocitySensing::Direct,
        ..QuasiLinearConfig::thesis(sample_period_s)
    }
}

/// One sample of the linear plant as the observer sees it: the measurement
/// (encoder angles, band-passed accelerometer readings) and the exact
/// sensor-axis tip velocities.
pub(crate) struct Sample {
    pub measurement: ThesisMeasurement,
    pub tip_velocities_m_s: [f64; 4],
}

/// Runs `step` against the linear plant at 1 kHz for `steps` samples after a
/// reset at the operating point, the plant started at `scale`·[`wrong_start`]
/// and driven by `scale`·[`input`]; returns the norms of the estimate error at
/// every sample. The plant's accelerometers read e·r̈ + g e·up as the
/// rate of e·ṙ over the period plus the transport terms (eq 8.14, checked
/// in `tip_velocities`), through the 1-40 Hz band-pass settled at the
/// plant's start (as a simulation settles the sensors).
pub(crate) fn track<'a>(
    model: &'a Model,
    design: &'a QuasiLinearDesign,
    scale: f64,
    steps: usize,
    mut step: impl FnMut(&Sample, &[f64; 3]) -> StateEstimate,
) -> Vec<f64> {
    let mut plant = LinearPlant {
        model,
        design,
        x: wrong_start() * scale,
    };
    let mut band = [BandPass::new(1.0, 40.0, 1e3); 4];
    for (filter, a) in band.iter_mut().zip(plant.rest_reading()) {
        filter.settle(a);
    }
    let u0 = design.linear.u0;
    let mut errors = Vec::with_capacity(steps);
    for k in 1..=steps {
        let (before, du) = (plant.tip_velocities(), input(k - 1).map(|v| v * scale));
        plant.advance(&du);
        let (q, qd) = plant.q();
        let now = sensor_velocities(model, &q, &qd);
        let readings = std::array::from_fn(|c| {
            band[c].update((now.along_axes_m_s[c] - before[c]) / 1e-3 + now.transport_m_s2[c])
        });
        let sample = Sample {
            measurement: ThesisMeasurement {
                time_s: k as f64 * 1e-3,
                joint_angles_rad: [q[0], q[1], q[2]],
                tip_accelerations_m_s2: readings,
            },
            tip_velocities_m_s: now.along_axes_m_s,
        };
        let volts = std::array::from_fn(|j| u0[j] + du[j]);
        let estimate = step(&sample, &volts);
        let (truth, est) = (plant.as_estimate(&plant.x), estimate_vector(&estimate));
        errors.push((0..14).map(|i| (truth[i] - est[i]).powi(2)).sum::<f64>().sqrt());
    }
    errors
}

/// The scale of [`track`]'s start and input for the decay tests: motions
/// small enough that the sensors' nonlinearity in the state (the Jacobians
/// moving with the arm, products of the error and the motion) stays below
/// 10⁻³ of the linear error dynamics. (At full scale, 10⁻³ rad and 0.03 V,
/// those second-order terms reach 4 % of the filtered error by 0.15 s.)
const SMALL: f64 = 0.01;

/// Checks `errors` (from [`track`] at the scale [`SMALL`], after a reset at
/// the operating point) against the design's error dynamics
/// e⁺ = (I − M C) Φ e — whose eigenvalues are the design's poles — from the
/// reset's error `e0` (design order, filter states first): at the sample n
/// where ρⁿ = 10⁻⁴, ρ the largest pole modulus, and at 2n the error is the
/// prediction within 1 %.
fn assert_decays_as_designed(model: &Model, design: &QuasiLinearDesign, errors: &[f64], e0: DVector<f64>) {
    let plant = LinearPlant {
        model,
        design,
        x: DVector::zeros(STATES),
    };
    let x0 = design.arm_states();
    let zero = plant.as_estimate(&DVector::zeros(STATES));
    let norm = |e: &DVector<f64>| {
        let v = plant.as_estimate(&e.rows(x0, STATES).into_owned());
        (0..14).map(|i| (v[i] - zero[i]).powi(2)).sum::<f64>().sqrt()
    };
    let n_all = design.transition.nrows();
    let e_matrix = (Mat::identity(n_all, n_all) - &design.estimator.gain * &design.c) * &design.transition;
    let rho = design.poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let n = (1e-4f64.ln() / rho.ln()).ceil() as usize;
    assert!(2 * n <= errors.len(), "{n} samples to decay 10⁴ times");
    let mut e = e0;
    for k in 1..=2 * n {
        e = &e_matrix * e;
        if k % n == 0 {
            approx::assert_relative_eq!(errors[k - 1], norm(&e), max_relative = 0.01);
        }
    }
}

/// On the linear plant with exact tip velocities (eq 8.21 as written) the
/// error follows the observer's error dynamics e⁺ = (I − M C) Ad e: the reset
/// at the operating point's angles estimates x = 0, so e0 is the plant's start.
#[test]
fn error_decays_at_the_observer_poles_on_the_linear_plant() {
    let model = robots::thesis();
    let design = QuasiLinearDesign::new(&direct(1e-3), &model).unwrap();
    let mut observer = QuasiLinearObserver::from_design(&design, &model);
    let start = design.linear.q0;
    observer.reset_at(0.0, &[start[0], start[1], start[2]]);
    let errors = track(&model, &design, SMALL, 500, |s, u| {
        let m = &s.measurement;
        observer.update_with_tip_velocities(m.time_s, &m.joint_angles_rad, &s.tip_velocities_m_s, u)
    });
    assert_decays_as_designed(&model, &design, &errors, wrong_start() * SMALL);
}

/// The same with the band-passed accelerometers, the observer run as it is in
/// a loop ([`Observer::update`]): the error of the arm and of the model's
/// filter states follows e⁺ = (I − M C) Φ e on the augmented model. The
/// filters' initial error is that of their steady states at rest under the
/// plant's and the estimate's gravity readings (both settled at the start).
#[test]
fn filtered_error_decays_at_the_augmented_observer_poles() {
    let model = robots::thesis();
    let design = QuasiLinearDesign::new(&QuasiLinearConfig::thesis(1e-3), &model).unwrap();
    let chain = design.chain.unwrap();
    let mut observer = QuasiLinearObserver::from_design(&design, &model);
    let start = design.linear.q0;
    observer.reset(&ThesisMeasurement {
        joint_angles_rad: [start[0], start[1], start[2]],
        ..Default::default()
    });
    let errors = track(&model, &design, SMALL, 500, |s, u| {
        observer.update(&s.measurement, u)
    });
    let plant = LinearPlant {
        model: &model,
        design: &design,
        x: wrong_start() * SMALL,
    };
    let estimate = LinearPlant {
        x: DVector::zeros(STATES),
        ..plant
    };
    let (truth, model_side) = (plant.rest_reading(), estimate.rest_reading());
    let mut e0 = DVector::zeros(AUGMENTED);
    for c in 0..4 {
        let w = chain.settled(truth[c] - model_side[c]);
        e0.rows_mut(c * CHAIN_STATES, CHAIN_STATES).copy_from(&w);
    }
    e0.rows_mut(CHAIN_TOTAL, STATES).copy_from(&plant.x);
    assert_decays_as_designed(&model, &design, &errors, e0);
}

/// The prescribed degree of stability: every pole of Φ − Φ M C lies inside
/// |z| < e^{−αT}, for both sensings at 1 and 5 kHz, and for the augmented
/// design at 5 kHz with Q_xx = 10⁵·I (where the Riccati equation failed with
/// the filters in direct-form coordinates: module docs); the eigenvalues
/// computed here from Φ, M and C, one per state.
#[test]
fn every_pole_decays_faster_than_the_prescribed_rate() {
    let model = robots::thesis();
    let mut configs = Vec::new();
    for ts in [1e-3, 2e-4] {
        configs.push(direct(ts));
        configs.push(QuasiLinearConfig::thesis(ts));
    }
    configs.push(QuasiLinearConfig {
        process_weight: 1e4 * THESIS_PROCESS_WEIGHT,
        ..QuasiLinearConfig::thesis(2e-4)
    });
    for config in configs {
        let design = QuasiLinearDesign::new(&config, &model).unwrap();
        let radius = (-design.min_decay_rate_per_s * config.sample_period_s).exp();
        let phi = &design.transition;
        let poles = flexarm_linear::analysis::eigenvalues(&(phi - phi * &design.estimator.gain * &design.c));
        assert_eq!(poles.len(), phi.nrows());
        let largest = poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!(largest < radius, "{largest} vs {radius} for {config:?}");
        // The design reports the same poles (from the Riccati solver's closed
        // loop, unshifted). The four identical channels leave clusters of up to
        // four nearly equal poles, which two computations agree on only to
        // about ε^{1/4} ≈ 10⁻⁴ (5·10⁻⁶ seen); a missing unshift would be off by
        // e^{αT} − 1 = 0.8 % at 5 kHz.
        let reported = design.poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
        approx::assert_relative_eq!(reported, largest, max_relative = 1e-4);
    }
}

/// §8.9.1: "twice as fast as the linearised system under regulator
/// control", read literally (`min_decay_rate_per_s: None`): the slowest
/// observer pole decays more than twice as fast as the slowest pole of the
/// §8.3 LQR (eqs 8.8 and 8.9 weights) at θ2 = 0, θ3 = 90°, with either sensing;
/// and without the prescribed degree of stability even 1000 times the
/// weight does not get there (the zero of the module docs).
#[test]
fn observer_is_twice_as_fast_as_the_regulated_arm() {
    let model = robots::thesis();
    let literal = QuasiLinearConfig {
        min_decay_rate_per_s: None,
        ..direct(1e-3)
    };
    let regulator = slowest_decay_rate(&regulated_poles(&model, literal.operating_point_rad).unwrap());
    for sensing in [literal.sensing, QuasiLinearConfig::thesis(1e-3).sensing] {
        let design = QuasiLinearDesign::new(&QuasiLinearConfig { sensing, ..literal }, &model).unwrap();
        let observer = slowest_decay_rate(&design.continuous_poles());
        assert!(observer > 2.0 * regulator, "{observer} vs {regulator}");
    }
    let unshifted = QuasiLinearConfig {
        process_weight: 1000.0 * THESIS_PROCESS_WEIGHT,
        min_decay_rate_per_s: Some(0.0),
        ..literal
    };
    let unshifted = QuasiLinearDesign::new(&unshifted, &model).unwrap();
    let rate = slowest_decay_rate(&unshifted.continuous_poles());
    assert!(
        rate < 2.0 * regulator && rate > regulator,
        "{rate} vs {regulator}"
    );
}
