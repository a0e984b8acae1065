//! The quasi-linear observer of §8.9.1 (eqs 8.20, 8.21, 8.22, 8.23 and 8.24): a full-order observer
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
//!   a deviation from the thesis, whose design (eqs 8.21, 8.22, 8.23 and 8.24) names the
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
//!   for e^{αT}·Φ, which puts every pole of Φ − Φ M C inside |z| < e^{−αT},
//!   i.e. decaying faster than α ([`QuasiLinearConfig::min_decay_rate_per_s`];
//!   checked in a test).
//! - α = 40 rad/s by default ([`DEFAULT_MIN_DECAY_RATE_PER_S`]), not the
//!   3.27 rad/s of "twice as fast" read as twice the LQR's slowest rate
//!   (still available as `None`; the default is 12 times faster than that,
//!   so it meets the criterion). On the Figure 8.29 run (`flexarm observe
//!   --observer quasi-linear`, high-gain PD, 5 kHz) the slow reading leaves
//!   joint-velocity RMS errors of 0.095/0.154/0.305 rad/s against signals
//!   of 0.36 rad/s — the "poor" joint velocities the thesis itself reports —
//!   because the model's errors (joint friction, gravity away from the
//!   operating point) are corrected only at α. With α = 10, 20, 40 rad/s
//!   they are 0.045/0.061/0.143, 0.027/0.034/0.080 and 0.014/0.018/0.036,
//!   with the vibration-rate errors falling too (δ̇3y 157 → 16 mm/s); at
//!   60 rad/s the δ̇3z estimate starts to ring (37 mm/s against 11 at 40),
//!   and with Q_xx = 1000·I the observer diverges there. 40 rad/s keeps a
//!   factor 1.5 to that edge.
//! - The chain's filters are carried in real modal coordinates
//!   ([`crate::filters::Biquad::state_space`]): in the direct form's
//!   companion coordinates the 1 Hz high-pass's two eigenvectors are nearly
//!   parallel (condition ≈ 2·10³ at 5 kHz), and at 5 kHz the 34-state
//!   Riccati equation lost its residual (10⁻⁸ to 10⁻⁶ against the 10⁻⁹
//!   accepted) or its Newton–Hewer fallback did not converge at α = 40 rad/s,
//!   at Q_xx = 10³·I with α = 20 rad/s, and at Q_xx = 10⁵·I for any α. In
//!   modal coordinates it solves at every setting tried (Q_xx = 10·I to
//!   10⁵·I, α = 3.27 to 40 rad/s, 1 and 5 kHz; a test covers the hardest).
//!   A design that weights the velocity channels out (Q_yy → ∞ there) still
//!   fails, with a typed error: the filters' modes, unstable in the shifted
//!   model, are then all but undetectable. Use [`TipVelocitySensing::Direct`]
//!   with no velocities for an angles-only observer.
//! - The discrete observer is the current-estimator form of `dlqe`:
//!   x̂⁻ = Φ x̂ + Γ (u − u0), x̂ = x̂⁻ + M (y − ŷ(x̂⁻)), error poles those of
//!   Φ − Φ M C (Φ = Ad, or the augmented model with the chain). The filter
//!   states carry no process noise of their own (the chain is known exactly;
//!   the arm's noise reaches them through the specific force), and the
//!   prescribed degree of stability applies to them too: the model's chain
//!   is corrected, so an error in it dies out faster than α instead of at
//!   the filters' own 0.2 Hz and 1 Hz. (Left uncorrected, with only the
//!   arm's states corrected, the same gain makes the observer diverge.)
//! - At a reset the model's chain is put in the steady state of the reading
//!   at rest there (gravity along the axes), as the sensors have been on long
//!   before the run (a simulation settles them likewise): no start-up transient.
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
use crate::ThesisMeasurement;
use crate::arm_design::{DesignError, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS, diagonal, lqr_at};
use flexarm_linear::design::{Estimator, dlqe};
use flexarm_linear::discretize::c2d;
use flexarm_linear::{Complex, LinearError, Mat};
use flexarm_model::kinematics::DOF;
use flexarm_model::linearize::{self, LinearModel, LinearizeError, LinearizeOptions, OperatingPoint, STATES};
use flexarm_model::model::Model;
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
/// α of the default design (1/s): every observer pole decays faster (module docs).
pub const DEFAULT_MIN_DECAY_RATE_PER_S: f64 = 40.0;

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
    /// the slowest closed-loop rate of the §8.3 LQR (eqs 8.8 and 8.9 weights) at
    /// the operating point, the literal reading of §8.9.1's criterion.
    pub min_decay_rate_per_s: Option<f64>,
}

impl QuasiLinearConfig {
    /// §8.9.1 at the given loop period: θ2 = 0, θ3 = 90°, eq 8.24 weights,
    /// the 1-40 Hz band, integrators leaking below 0.2 Hz, and the poles
    /// faster than [`DEFAULT_MIN_DECAY_RATE_PER_S`] (module docs).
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
            min_decay_rate_per_s: Some(DEFAULT_MIN_DECAY_RATE_PER_S),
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
        // The Riccati solver's closed-loop poles are those of the shifted
        // model, e^{αT}(Φ − Φ M C).
        let unshift = (-alpha * ts).exp();
        let poles = estimator.poles.iter().map(|z| z * unshift).collect();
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
            linearize::static_deflection(model, &t)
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
    /// At rest under the specific force `rest_m_s2`: the model's filters in its
    /// steady state, the integrals at zero (what settled band-passes put out).
    fn reset(&mut self, rest_m_s2: &[f64; 4]) {
        self.w = rest_m_s2.map(|a| self.model.settled(a));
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
        let (q, _) = self.state();
        if let Some(ch) = self.chains.as_mut() {
            ch.reset(&sensor_velocities(&self.model, &q, &[0.0; DOF]).transport_m_s2);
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

    fn reset(&mut self, measurement: &ThesisMeasurement) {
        self.reset_at(measurement.time_s, &measurement.joint_angles_rad);
    }

    fn update(&mut self, measurement: &ThesisMeasurement, applied_volts: &[f64; 3]) -> StateEstimate {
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
pub(crate) mod tests;
