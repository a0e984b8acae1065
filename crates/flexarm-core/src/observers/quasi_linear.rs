//! The quasi-linear observer of §8.9.1 (eqs 8.20-8.24): a full-order observer
//! on the arm linearised at θ2 = 0, θ3 = 90° (static equilibrium, gravity on),
//! corrected by the joint angles and the tip velocities, with the predicted
//! tip velocities computed by the nonlinear kinematics at the estimate.
//!
//! - Measurements y = [θ1, θ2, θ3, v2y, v2z, v3y, v3z] (eq 8.21): encoders and
//!   the integrated accelerometers ([`TipVelocitySensing`]).
//! - The accelerometers' velocities are only what passes their 1-40 Hz
//!   band-pass, integrated by a leaky integrator ([`super::tip_velocities`]):
//!   2 + 2 + 1 filter states per channel between the arm and the measurement,
//!   with phase lead below a few hertz and lag above. A gain designed for
//!   unfiltered velocities feeds that lag back inside the correction loop: on
//!   the Figure 8.29 trapezoid it left errors larger than the signals, and
//!   with a faster gain the loop goes unstable. So the design here carries
//!   the chain: the model is augmented with the 20 filter states, driven by
//!   the linearised specific force a_k = C_v (x_k − x_{k−1})/T + G x_k (the
//!   sensor-axis velocity's rate over the period plus gravity along the
//!   tilted axes, eq 8.14 at rest), and the Kalman gain corrects the arm's
//!   states and the model's filter states from the filtered innovation. At
//!   run time the model side of the chain is driven by the same quantity
//!   from the nonlinear kinematics at the estimate ([`ChainModel`]). This is
//!   a deviation from the thesis, whose design (eqs 8.21-8.24) names the
//!   velocities but not the filters; with [`TipVelocitySensing::Direct`]
//!   (velocity sensors, or a model's outputs) the design is eq 8.21 as written.
//! - The gain is the steady-state Kalman gain of the cost of eq 8.22 on the
//!   zero-order-hold model at the loop's period: `dlqe` with the sampled
//!   equivalents Q_xx·T and Q_yy/T of the continuous weights, so the design
//!   does not depend on the rate. Q_yy = 0.05·diag(1, 1, 1, 10, 10, 10, 10)
//!   (eq 8.24).
//! - Eq 8.23 (Q_xx) is lost in the OCR; the text says the weights were chosen
//!   so that the observer is "twice as fast as the linearised system under
//!   regulator control". Weights alone cannot do that here: with any
//!   full-rank Q_xx the slowest observer pole tends, as Q_xx grows, to a zero
//!   of (A, I, C) at −3.14 rad/s, while twice the decay rate of the slowest
//!   closed-loop pole of the §8.3 LQR at the same point is 3.27 rad/s. So the
//!   design takes Q_xx = 10·I ([`THESIS_PROCESS_WEIGHT`]) with a prescribed
//!   degree of stability (Anderson & Moore): the Riccati equation is solved
//!   for e^{αT}·Ad, which puts every pole of A − A M C inside |z| < e^{−αT},
//!   i.e. decaying faster than α, with α twice the LQR's slowest rate by
//!   default ([`QuasiLinearConfig::min_decay_rate_per_s`]; checked in a test).
//! - The discrete observer is the current-estimator form of `dlqe`:
//!   x̂⁻ = Φ x̂ + Γ (u − u0), x̂ = x̂⁻ + M (y − ŷ(x̂⁻)), error poles those of
//!   Φ − Φ M C (Φ = Ad, or the augmented model with the chain). The filter
//!   states carry no process noise of their own (the chain is known exactly);
//!   the prescribed degree of stability applies to all of them.
//!
//! The state is the deviation x = [q̇; q] − [0; q0] from the operating point,
//! q0 including the static sag there. The estimate reports the vibration: the
//! deflection beyond the linear model's own sag at the estimated angles,
//! δ − q0_δ − S (θ − θ0), S = ∂sag/∂θ at the operating point (what the model
//! holds quasi-statically, and what band-passed sensors cannot correct).

use super::tip_velocities::{
    CHAIN_OUTPUT, CHAIN_STATES, ChainModel, ChainVector, LeakyIntegrator, sensor_velocities,
};
use super::{Observer, StateEstimate};
use crate::arm_design::{DesignError, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS, diagonal, lqr_at};
use crate::control::Measurement;
use crate::dynamics;
use crate::kinematics::DOF;
use crate::linearize::{self, LinearModel, LinearizeError, LinearizeOptions, OperatingPoint, STATES};
use crate::model::Model;
use flexarm_linear::design::{Estimator, dlqe};
use flexarm_linear::discretize::c2d;
use flexarm_linear::{Complex, LinearError, Mat, analysis};
use nalgebra::{SMatrix, SVector};
use thiserror::Error;

/// Outputs of eq 8.21.
pub const OUTPUTS: usize = 7;
/// Filter states of the four accelerometer channels ([`ChainModel`]).
pub const CHAIN_TOTAL: usize = 4 * CHAIN_STATES;
/// The arm's states plus the filter states.
pub const AUGMENTED: usize = STATES + CHAIN_TOTAL;
/// Q_yy of eq 8.24.
pub const THESIS_OUTPUT_WEIGHTS: [f64; OUTPUTS] = [0.05, 0.05, 0.05, 0.5, 0.5, 0.5, 0.5];
/// q of Q_xx = q·I (eq 8.23 is lost; see the module docs).
pub const THESIS_PROCESS_WEIGHT: f64 = 10.0;

pub type StateVector = SVector<f64, STATES>;
/// The switching gain of the sliding observer, 14 × 3.
pub type SwitchingGain = SMatrix<f64, STATES, 3>;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObserverError {
    #[error(transparent)]
    Linearize(#[from] LinearizeError),
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error(transparent)]
    Design(#[from] DesignError),
    #[error("{what} must be positive and finite, got {value}")]
    BadSetting { what: &'static str, value: f64 },
}

/// How the tip velocities of eq 8.21 are measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TipVelocitySensing {
    /// Band-passed accelerometers (`band_hz`, §8.4) integrated by leaky
    /// integrators with the corner `leak_hz`; the design carries the chain.
    Accelerometers { band_hz: [f64; 2], leak_hz: f64 },
    /// The sensor-axis velocities themselves, unfiltered
    /// ([`QuasiLinearObserver::update_with_tip_velocities`]).
    Direct,
}

/// Everything that defines a quasi-linear observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuasiLinearConfig {
    /// Sample period of the loop it runs in (s).
    pub sample_period_s: f64,
    /// Joint angles of the linearisation (rad).
    pub operating_point_rad: [f64; 3],
    /// q of Q_xx = q·I.
    pub process_weight: f64,
    /// diag(Q_yy).
    pub output_weights: [f64; OUTPUTS],
    /// Where the tip velocities come from.
    pub sensing: TipVelocitySensing,
    /// Every observer pole decays faster than this (1/s); `None` for twice
    /// the slowest closed-loop rate of the §8.3 LQR (eqs 8.8-8.9 weights) at
    /// the operating point, the criterion of §8.9.1.
    pub min_decay_rate_per_s: Option<f64>,
}

impl QuasiLinearConfig {
    /// §8.9.1 at the given loop period: θ2 = 0, θ3 = 90°, eq 8.24 weights,
    /// the 1-40 Hz band, integrators leaking below 0.2 Hz.
    pub fn thesis(sample_period_s: f64) -> Self {
        QuasiLinearConfig {
            sample_period_s,
            operating_point_rad: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            process_weight: THESIS_PROCESS_WEIGHT,
            output_weights: THESIS_OUTPUT_WEIGHTS,
            sensing: TipVelocitySensing::Accelerometers {
                band_hz: [1.0, 40.0],
                leak_hz: 0.2,
            },
            min_decay_rate_per_s: None,
        }
    }
}

/// The design of the observer (allocating, done once).
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiLinearDesign {
    pub linear: LinearModel,
    pub sample_period_s: f64,
    /// Zero-order-hold model of the arm (14 states).
    pub ad: Mat,
    pub bd: Mat,
    pub sensing: TipVelocitySensing,
    /// The accelerometer channels' chain, for [`TipVelocitySensing::Accelerometers`].
    pub chain: Option<ChainModel>,
    /// Φ, Γ: the observer's model, Ad and Bd or the arm augmented with the
    /// chain (states [w; x], w channel by channel: see [`Self::arm_states`]).
    pub transition: Mat,
    pub input: Mat,
    /// 7 × n output matrix at the operating point (eq 8.21; the chain's
    /// integrals for the accelerometers).
    pub c: Mat,
    /// M, from the Riccati equation of the shifted model e^{αT}·Φ.
    pub estimator: Estimator,
    /// α (1/s).
    pub min_decay_rate_per_s: f64,
    /// Poles of Φ − Φ M C (z-plane): the observer's error dynamics.
    pub poles: Vec<Complex>,
    /// ∂[δ2y, δ2z, δ3y, δ3z]/∂θ of the static sag at the operating point (m/rad).
    pub sag_slope: [[f64; 3]; 4],
}

impl QuasiLinearDesign {
    pub fn new(config: &QuasiLinearConfig, nominal: &Model) -> Result<Self, ObserverError> {
        let ts = config.sample_period_s;
        for (what, value) in [
            ("observer sample period", ts),
            ("process weight", config.process_weight),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(ObserverError::BadSetting { what, value });
            }
        }
        let chain = match config.sensing {
            TipVelocitySensing::Direct => None,
            TipVelocitySensing::Accelerometers { band_hz, leak_hz } => {
                let nyquist_hz = 0.5 / ts;
                for (what, value) in [
                    ("velocity leak corner", leak_hz),
                    ("band-pass lower corner", band_hz[0]),
                    ("band-pass width", band_hz[1] - band_hz[0]),
                    ("band-pass margin below Nyquist", nyquist_hz - band_hz[1]),
                ] {
                    if !(value > 0.0 && value.is_finite()) {
                        return Err(ObserverError::BadSetting { what, value });
                    }
                }
                Some(ChainModel::new(band_hz, leak_hz, ts))
            }
        };
        let theta = config.operating_point_rad;
        let point = OperatingPoint::StaticEquilibrium { theta };
        let linear = linearize::linearize(nominal, point, LinearizeOptions::default())?;
        let (ad, bd) = c2d(&linear.a, &linear.b, ts)?;
        // C_v: sensor-axis velocities e·J at q0, linear in q̇.
        let mut cv = Mat::zeros(4, STATES);
        for j in 0..DOF {
            let mut unit = [0.0; DOF];
            unit[j] = 1.0;
            let along = sensor_velocities(nominal, &linear.q0, &unit).along_axes_m_s;
            for ch in 0..4 {
                cv[(ch, j)] = along[ch];
            }
        }
        let (transition, input, c) = match &chain {
            None => {
                let mut c = Mat::zeros(OUTPUTS, STATES);
                for j in 0..3 {
                    c[(j, DOF + j)] = 1.0;
                }
                c.view_mut((3, 0), (4, STATES)).copy_from(&cv);
                (ad.clone(), bd.clone(), c)
            }
            Some(chain) => augment(&ad, &bd, &cv, &gravity_along_axes(nominal, &linear.q0), chain, ts),
        };
        let n = transition.nrows();
        let x0 = n - STATES;
        let mut qn = Mat::zeros(n, n);
        for i in x0..n {
            qn[(i, i)] = config.process_weight * ts;
        }
        let rn = diagonal("output weights", &config.output_weights, OUTPUTS)? / ts;
        let alpha = match config.min_decay_rate_per_s {
            Some(alpha) if alpha >= 0.0 && alpha.is_finite() => alpha,
            Some(value) => {
                return Err(ObserverError::BadSetting {
                    what: "observer decay rate",
                    value,
                });
            }
            None => 2.0 * slowest_decay_rate(&regulated_poles(nominal, theta)?),
        };
        let shifted = &transition * (alpha * ts).exp();
        let estimator = dlqe(&shifted, &Mat::identity(n, n), &c, &qn, &rn)?;
        let poles = analysis::eigenvalues(&(&transition - &transition * &estimator.gain * &c));
        let sag_slope = sag_slope(nominal, &theta)?;
        Ok(QuasiLinearDesign {
            linear,
            sample_period_s: ts,
            ad,
            bd,
            sensing: config.sensing,
            chain,
            transition,
            input,
            c,
            estimator,
            min_decay_rate_per_s: alpha,
            poles,
            sag_slope,
        })
    }

    /// Where the arm's 14 states start in the design's state (after the filter states).
    pub fn arm_states(&self) -> usize {
        self.transition.nrows() - STATES
    }

    /// The observer's error poles as continuous rates, s = ln(z)/T (rad/s).
    pub fn continuous_poles(&self) -> Vec<Complex> {
        self.poles.iter().map(|z| z.ln() / self.sample_period_s).collect()
    }
}

/// G = ∂(g e·up)/∂q at rest at q0 (4 × 14, on the position states): how
/// gravity's component along the sensor axes changes as they tilt (eq 8.14;
/// the velocity terms of the reading are second order at rest).
fn gravity_along_axes(model: &Model, q0: &[f64; DOF]) -> Mat {
    let h = 1e-6;
    let mut g = Mat::zeros(4, STATES);
    for j in 0..DOF {
        let at = |s: f64| {
            let mut q = *q0;
            q[j] += s;
            sensor_velocities(model, &q, &[0.0; DOF]).transport_m_s2
        };
        let (plus, minus) = (at(h), at(-h));
        for ch in 0..4 {
            g[(ch, DOF + j)] = (plus[ch] - minus[ch]) / (2.0 * h);
        }
    }
    g
}

/// The arm with the accelerometer chains (module docs): with
/// a_k = C_v (x_k − x_{k−1})/T + G x_k and x_k = Ad x_{k−1} + Bd du,
/// a_k = H x_{k−1} + E du, H = C_v (Ad − I)/T + G Ad, E = (C_v/T + G) Bd, and
/// per channel w_k = F w_{k−1} + L a_k. Returns (Φ, Γ, C) on the state
/// [w; x], filter states first (block upper triangular).
fn augment(ad: &Mat, bd: &Mat, cv: &Mat, g: &Mat, chain: &ChainModel, ts: f64) -> (Mat, Mat, Mat) {
    let h = cv * (ad - Mat::identity(STATES, STATES)) / ts + g * ad;
    let e = (cv / ts + g) * bd;
    let x0 = CHAIN_TOTAL;
    let mut phi = Mat::zeros(AUGMENTED, AUGMENTED);
    let mut gamma = Mat::zeros(AUGMENTED, 3);
    let mut c = Mat::zeros(OUTPUTS, AUGMENTED);
    phi.view_mut((x0, x0), (STATES, STATES)).copy_from(ad);
    gamma.view_mut((x0, 0), (STATES, 3)).copy_from(bd);
    for j in 0..3 {
        c[(j, x0 + DOF + j)] = 1.0;
    }
    for ch in 0..4 {
        let base = ch * CHAIN_STATES;
        for r in 0..CHAIN_STATES {
            for k in 0..CHAIN_STATES {
                phi[(base + r, base + k)] = chain.transition[(r, k)];
            }
            for k in 0..STATES {
                phi[(base + r, x0 + k)] = chain.input[r] * h[(ch, k)];
            }
            for k in 0..3 {
                gamma[(base + r, k)] = chain.input[r] * e[(ch, k)];
            }
        }
        c[(3 + ch, base + CHAIN_OUTPUT)] = 1.0;
    }
    (phi, gamma, c)
}

/// Closed-loop poles (continuous) of the §8.3 LQR at the static equilibrium at `theta`.
pub fn regulated_poles(model: &Model, theta: [f64; 3]) -> Result<Vec<Complex>, ObserverError> {
    let lqr = lqr_at(
        model,
        theta,
        LinearizeOptions::default(),
        &THESIS_STATE_WEIGHTS,
        &THESIS_INPUT_WEIGHTS,
        None,
    )?;
    Ok(lqr.regulator.closed_loop_poles)
}

/// The decay rate of the slowest of continuous `poles` (1/s).
pub fn slowest_decay_rate(poles: &[Complex]) -> f64 {
    poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min)
}

/// Central differences of the static sag over the joint angles.
fn sag_slope(model: &Model, theta: &[f64; 3]) -> Result<[[f64; 3]; 4], ObserverError> {
    let h = 1e-6;
    let mut slope = [[0.0; 3]; 4];
    for j in 0..3 {
        let at = |s: f64| {
            let mut t = *theta;
            t[j] += s;
            dynamics::static_deflection(model, &t).ok_or(LinearizeError::NoEquilibrium)
        };
        let (plus, minus) = (at(h)?, at(-h)?);
        for i in 0..4 {
            slope[i][j] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    Ok(slope)
}

/// Where the tip velocities of one sample come from.
#[derive(Debug, Clone, Copy)]
pub(crate) enum TipVelocitySource<'a> {
    /// Band-passed accelerometer readings (m/s²), integrated here.
    Readings(&'a [f64; 4]),
    /// The sensor-axis velocities themselves (m/s), unfiltered.
    Direct(&'a [f64; 4]),
}

/// The observer of eq 8.20 at run time: fixed-size matrices, no allocation.
#[derive(Debug, Clone)]
pub struct QuasiLinearObserver {
    model: Model,
    sample_period_s: f64,
    ad: SMatrix<f64, STATES, STATES>,
    bd: SMatrix<f64, STATES, 3>,
    /// The accelerometer chains; `None` for direct velocities.
    chains: Option<Chains>,
    /// M in the order [x; w]; the rows of the filter states are zero for direct velocities.
    gain: SMatrix<f64, AUGMENTED, OUTPUTS>,
    q0: [f64; DOF],
    u0: [f64; 3],
    sag_slope: [[f64; 3]; 4],
    x: StateVector,
    last_time_s: f64,
}

/// Both sides of the four accelerometer channels at run time.
#[derive(Debug, Clone)]
struct Chains {
    model: ChainModel,
    /// The model side's filter states, channel by channel (part of the estimate).
    w: [ChainVector; 4],
    /// The integrals of the readings (the measured side).
    measured: [LeakyIntegrator; 4],
    /// Sensor-axis velocities at the previous corrected estimate (m/s).
    previous_along_m_s: [f64; 4],
}

impl Chains {
    /// At rest, the filters at zero as the sensors' own start.
    fn reset(&mut self) {
        self.w = [ChainVector::zeros(); 4];
        self.measured.iter_mut().for_each(LeakyIntegrator::reset);
        self.previous_along_m_s = [0.0; 4];
    }
}

impl QuasiLinearObserver {
    /// Designs the observer on the `nominal` model (the controller's).
    pub fn new(config: &QuasiLinearConfig, nominal: &Model) -> Result<Self, ObserverError> {
        Ok(Self::from_design(
            &QuasiLinearDesign::new(config, nominal)?,
            nominal,
        ))
    }

    pub fn from_design(design: &QuasiLinearDesign, nominal: &Model) -> Self {
        let ts = design.sample_period_s;
        let chains = match (design.sensing, design.chain) {
            (TipVelocitySensing::Accelerometers { leak_hz, .. }, Some(model)) => Some(Chains {
                model,
                w: [ChainVector::zeros(); 4],
                measured: [LeakyIntegrator::new(leak_hz, ts); 4],
                previous_along_m_s: [0.0; 4],
            }),
            _ => None,
        };
        // Run-time order [x; w].
        let (gain, x0) = (&design.estimator.gain, design.arm_states());
        let design_row = |r: usize| if r < STATES { x0 + r } else { r - STATES };
        QuasiLinearObserver {
            model: nominal.clone(),
            sample_period_s: ts,
            ad: SMatrix::from_fn(|r, c| design.ad[(r, c)]),
            bd: SMatrix::from_fn(|r, c| design.bd[(r, c)]),
            chains,
            gain: SMatrix::from_fn(|r, c| {
                if r < STATES || x0 > 0 {
                    gain[(design_row(r), c)]
                } else {
                    0.0
                }
            }),
            q0: design.linear.q0,
            u0: design.linear.u0,
            sag_slope: design.sag_slope,
            x: StateVector::zeros(),
            last_time_s: f64::NEG_INFINITY,
        }
    }

    /// Bd of the zero-order-hold model (the sliding gain is a multiple of it).
    pub fn input_matrix(&self) -> &SMatrix<f64, STATES, 3> {
        &self.bd
    }

    /// One sample with the sensor-axis tip velocities known directly (velocity
    /// sensors, or a model's outputs) instead of integrated accelerometers,
    /// for a design with [`TipVelocitySensing::Direct`]. (An accelerometer
    /// design has no use for them: it corrects from the joint angles only.)
    pub fn update_with_tip_velocities(
        &mut self,
        time_s: f64,
        joint_angles_rad: &[f64; 3],
        tip_velocities_m_s: &[f64; 4],
        applied_volts: &[f64; 3],
    ) -> StateEstimate {
        let source = TipVelocitySource::Direct(tip_velocities_m_s);
        self.step(time_s, joint_angles_rad, source, applied_volts, None)
    }

    /// The estimated state as absolute (q, q̇).
    fn state(&self) -> ([f64; DOF], [f64; DOF]) {
        let q = std::array::from_fn(|i| self.q0[i] + self.x[DOF + i]);
        let qd = std::array::from_fn(|i| self.x[i]);
        (q, qd)
    }

    /// Predict with the held input, correct with y − ŷ (eq 8.20) and, for the
    /// sliding observer, `switching` · sign(θ − θ̂) (eq 8.25). Readings that
    /// do not match the design (accelerometer readings for a direct design,
    /// or the reverse) leave the velocity innovation at zero.
    pub(crate) fn step(
        &mut self,
        time_s: f64,
        joint_angles_rad: &[f64; 3],
        source: TipVelocitySource,
        applied_volts: &[f64; 3],
        switching: Option<&SwitchingGain>,
    ) -> StateEstimate {
        // An update at the reset's instant covers no period: nothing to predict.
        let advanced = time_s > self.last_time_s;
        if advanced {
            let du = SVector::<f64, 3>::from_fn(|j, _| applied_volts[j] - self.u0[j]);
            self.x = self.ad * self.x + self.bd * du;
        }
        let (q, qd) = self.state();
        let model_side = sensor_velocities(&self.model, &q, &qd);
        let velocity_error: [f64; 4] = match (source, self.chains.as_mut()) {
            (TipVelocitySource::Direct(v), None) => {
                std::array::from_fn(|c| v[c] - model_side.along_axes_m_s[c])
            }
            (TipVelocitySource::Readings(readings), Some(ch)) => {
                if advanced {
                    for c in 0..4 {
                        ch.measured[c].update(readings[c]);
                        // The model's reading over the period: eq 8.14 as the
                        // rate of e·ṙ plus the transport terms.
                        let rate =
                            (model_side.along_axes_m_s[c] - ch.previous_along_m_s[c]) / self.sample_period_s;
                        ch.w[c] = ch.model.step(&ch.w[c], rate + model_side.transport_m_s2[c]);
                    }
                }
                std::array::from_fn(|c| ch.measured[c].value() - ch.w[c][CHAIN_OUTPUT])
            }
            _ => [0.0; 4],
        };
        let angle_error: [f64; 3] = std::array::from_fn(|j| joint_angles_rad[j] - q[j]);
        let innovation = SVector::<f64, OUTPUTS>::from_fn(|i, _| {
            if i < 3 {
                angle_error[i]
            } else {
                velocity_error[i - 3]
            }
        });
        let correction = self.gain * innovation;
        self.x += correction.fixed_rows::<STATES>(0);
        if let Some(ks) = switching {
            self.x += ks * SVector::<f64, 3>::from_fn(|j, _| sign(angle_error[j]));
        }
        let (q, qd) = self.state();
        if let Some(ch) = self.chains.as_mut() {
            for c in 0..4 {
                ch.w[c] += correction.fixed_rows::<CHAIN_STATES>(STATES + c * CHAIN_STATES);
            }
            ch.previous_along_m_s = sensor_velocities(&self.model, &q, &qd).along_axes_m_s;
        }
        self.last_time_s = time_s;
        self.estimate()
    }

    fn estimate(&self) -> StateEstimate {
        let beyond_sag = |i: usize, offset: usize| {
            self.x[offset + 3 + i]
                - (0..3)
                    .map(|j| self.sag_slope[i][j] * self.x[offset + j])
                    .sum::<f64>()
        };
        StateEstimate {
            joint_angles_rad: std::array::from_fn(|j| self.q0[j] + self.x[DOF + j]),
            joint_velocities_rad_s: std::array::from_fn(|j| self.x[j]),
            vibration_m: std::array::from_fn(|i| beyond_sag(i, DOF)),
            vibration_rates_m_s: std::array::from_fn(|i| beyond_sag(i, 0)),
        }
    }

    /// At rest at `joint_angles_rad`, the links at the model's sag there.
    pub(crate) fn reset_at(&mut self, time_s: f64, joint_angles_rad: &[f64; 3]) {
        self.x = StateVector::zeros();
        for j in 0..3 {
            self.x[DOF + j] = joint_angles_rad[j] - self.q0[j];
        }
        for i in 0..4 {
            self.x[DOF + 3 + i] = (0..3).map(|j| self.sag_slope[i][j] * self.x[DOF + j]).sum();
        }
        if let Some(ch) = self.chains.as_mut() {
            ch.reset();
        }
        self.last_time_s = time_s;
    }
}

/// sign(e) = e/|e|, zero at zero (eq 8.26).
fn sign(e: f64) -> f64 {
    if e > 0.0 {
        1.0
    } else if e < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Observer for QuasiLinearObserver {
    fn name(&self) -> &str {
        "quasi-linear"
    }

    fn reset(&mut self, measurement: &Measurement) {
        self.reset_at(measurement.time_s, &measurement.joint_angles_rad);
    }

    fn update(&mut self, measurement: &Measurement, applied_volts: &[f64; 3]) -> StateEstimate {
        let source = TipVelocitySource::Readings(&measurement.tip_accelerations_m_s2);
        self.step(
            measurement.time_s,
            &measurement.joint_angles_rad,
            source,
            applied_volts,
            None,
        )
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::robots;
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

    /// Runs `step` (time, angles, tip velocities, applied volts) against the
    /// linear plant for `steps` samples after a reset at the operating point;
    /// returns the norms of the estimate error at every sample and the plant.
    pub(crate) fn track<'a>(
        model: &'a Model,
        design: &'a QuasiLinearDesign,
        steps: usize,
        mut step: impl FnMut(f64, &[f64; 3], &[f64; 4], &[f64; 3]) -> StateEstimate,
    ) -> Vec<f64> {
        let mut plant = LinearPlant {
            model,
            design,
            x: wrong_start(),
        };
        let u0 = design.linear.u0;
        let mut errors = Vec::with_capacity(steps);
        for k in 1..=steps {
            let du = input(k - 1);
            plant.advance(&du);
            let (q, _) = plant.q();
            let volts = std::array::from_fn(|j| u0[j] + du[j]);
            let estimate = step(
                k as f64 * 1e-3,
                &[q[0], q[1], q[2]],
                &plant.tip_velocities(),
                &volts,
            );
            let (truth, est) = (plant.as_estimate(&plant.x), estimate_vector(&estimate));
            errors.push((0..14).map(|i| (truth[i] - est[i]).powi(2)).sum::<f64>().sqrt());
        }
        errors
    }

    /// On the linear plant with exact tip velocities, the error follows the
    /// observer's error dynamics e⁺ = (I − M C) Ad e (its poles those of
    /// A − A M C): after N = 1000 samples (1 s) it matches that prediction
    /// within 5 % and is below κ·ρᴺ of its start, ρ the largest pole modulus
    /// and κ the transient growth of the prediction's norm. By 2 s it is down
    /// more than 1000 times. (The plant's tip velocities are nonlinear in its
    /// state, so the comparison holds to the second-order terms: small motions.)
    #[test]
    fn error_decays_at_the_observer_poles_on_the_linear_plant() {
        let model = robots::thesis();
        let config = QuasiLinearConfig::thesis(1e-3);
        let design = QuasiLinearDesign::new(&config, &model).unwrap();
        let mut observer = QuasiLinearObserver::from_design(&design, &model);
        let start = design.linear.q0;
        observer.reset_at(0.0, &[start[0], start[1], start[2]]);
        let (steps, n) = (2000, 1000);
        let errors = track(&model, &design, steps, |t, angles, v, u| {
            observer.update_with_tip_velocities(t, angles, v, u)
        });
        // The linear prediction of the error, from the reset's error.
        let plant = LinearPlant {
            model: &model,
            design: &design,
            x: wrong_start(),
        };
        let e_matrix = (Mat::identity(STATES, STATES) - &design.estimator.gain * &design.c) * &design.ad;
        // The reset at the operating point's angles estimates x = 0.
        let mut e = plant.x.clone();
        let zero = plant.as_estimate(&DVector::zeros(STATES));
        let norm = |e: &DVector<f64>| {
            let v = plant.as_estimate(e);
            (0..14).map(|i| (v[i] - zero[i]).powi(2)).sum::<f64>().sqrt()
        };
        let initial = norm(&e);
        let mut growth: f64 = 1.0;
        for _ in 0..n {
            e = &e_matrix * e;
            growth = growth.max(norm(&e) / initial);
        }
        let rho = design.poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let (predicted, at_n) = (norm(&e), errors[n - 1]);
        approx::assert_relative_eq!(at_n, predicted, max_relative = 0.05);
        assert!(
            at_n < growth * rho.powi(n as i32) * initial,
            "{at_n} of {initial}"
        );
        assert!(
            errors[steps - 1] < 1e-3 * initial,
            "{} of {initial}",
            errors[steps - 1]
        );
    }

    /// §8.9.1: "twice as fast as the linearised system under regulator
    /// control": the slowest observer pole decays more than twice as fast as
    /// the slowest pole of the §8.3 LQR (eqs 8.8-8.9 weights) at θ2 = 0, θ3 = 90°;
    /// and without the prescribed degree of stability even 1000 times the
    /// weight does not get there (the zero of the module docs).
    #[test]
    fn observer_is_twice_as_fast_as_the_regulated_arm() {
        let model = robots::thesis();
        let config = QuasiLinearConfig::thesis(1e-3);
        let design = QuasiLinearDesign::new(&config, &model).unwrap();
        let regulator = slowest_decay_rate(&regulated_poles(&model, config.operating_point_rad).unwrap());
        let observer = slowest_decay_rate(&design.continuous_poles());
        assert!(observer > 2.0 * regulator, "{observer} vs {regulator}");
        let unshifted = QuasiLinearConfig {
            process_weight: 1000.0 * THESIS_PROCESS_WEIGHT,
            min_decay_rate_per_s: Some(0.0),
            ..config
        };
        let unshifted = QuasiLinearDesign::new(&unshifted, &model).unwrap();
        let rate = slowest_decay_rate(&unshifted.continuous_poles());
        assert!(
            rate < 2.0 * regulator && rate > regulator,
            "{rate} vs {regulator}"
        );
    }
}
