//! The steady-state Kalman filter of any arm from its encoders alone: the
//! estimator of [`crate::arm_lqr`], and on its own an observer of every
//! coordinate of an arm of any shape ([`ArmKalmanObserver`]).
//!
//! The thesis' observers (§8.4, §8.9) read the tip accelerometers through the
//! reduced model's kinematics; this one needs no model of the sensors beyond
//! the encoders, so it runs on any arm whose flexible modes the joint angles
//! observe (the flexible coordinates move the joints through the coupling of
//! the mass matrix, eq 4.43).
//!
//! The design: the arm linearised at a design configuration
//! ([`ArmModel::linear_model`], x = [q̇; q − q0], volts in), held over the
//! sample period (A_d, B_d), a disturbance of equal strength on every
//! coordinate's velocity (G = [I; 0]: forces anywhere on the arm, not only
//! through the amplifiers) and white encoder noise; `dlqe` gives the
//! measurement-update gain M. The estimate is kept in absolute coordinates
//! z = [q̇; q] ([`ArmKalmanFilter`]): a correction ẑ ← ẑ + M (y − C ẑ) with
//! y the encoder angles, and a prediction about an equilibrium z_e held by
//! u_e, ẑ ← z_e + A_d (ẑ − z_e) + B_d (u − u_e), which the caller chooses
//! (the LQR: the reference's static configuration; the observer: the static
//! configuration at the estimated joint angles).

use flexarm_linear::LinearError;
use flexarm_linear::design::dlqe;
use flexarm_linear::discretize::c2d;
use flexarm_linear::{Complex, Mat};
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_linear::{ArmLinearModel, ArmLinearizeError};
use thiserror::Error;

/// The filter's noise model, what [`ArmKalmanDesign::new`] needs beyond the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmKalmanConfig {
    /// The sample period of the loop it runs in (s).
    pub sample_period_s: f64,
    /// Joint angles of the design configuration (rad, model convention, one per joint).
    pub design_angles_rad: Vec<f64>,
    /// Standard deviation of the disturbance assumed on every coordinate's
    /// velocity, per sample (rad/s or m/s), so that no mode is taken to move
    /// by the model alone.
    pub velocity_noise_per_sample: f64,
    /// Standard deviation of the encoder noise (rad); a quantised encoder's
    /// is one count over √12.
    pub encoder_noise_rad: f64,
}

/// Disturbance on every velocity per sample assumed by default
/// ([`ArmKalmanConfig::for_arm`], and the arm LQR's Bryson design).
pub const DEFAULT_VELOCITY_NOISE_PER_SAMPLE: f64 = 1e-3;

impl ArmKalmanConfig {
    /// For `arm` at `design_angles_rad` and `sample_period_s`: the default
    /// disturbance and the encoder noise of one count of the coarsest encoder.
    pub fn for_arm(arm: &dyn ArmModel, design_angles_rad: Vec<f64>, sample_period_s: f64) -> Self {
        ArmKalmanConfig {
            sample_period_s,
            design_angles_rad,
            velocity_noise_per_sample: DEFAULT_VELOCITY_NOISE_PER_SAMPLE,
            encoder_noise_rad: one_count_noise_rad(arm),
        }
    }
}

/// One count of the arm's coarsest encoder over √12, the standard deviation
/// of its quantisation (1e-6 rad at least, for an arm without encoder counts).
pub fn one_count_noise_rad(arm: &dyn ArmModel) -> f64 {
    let count = arm
        .joints()
        .iter()
        .map(|j| j.encoder_resolution_rad)
        .fold(0.0, f64::max);
    (count / 12f64.sqrt()).max(1e-6)
}

/// A filter that cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmKalmanError {
    #[error("design_angles_rad has {given} entries; the arm \"{arm}\" has {expected} joints")]
    WrongLength {
        given: usize,
        expected: usize,
        arm: String,
    },
    #[error("{what} must be positive and finite, got {value}")]
    NotPositive { what: &'static str, value: f64 },
    #[error(transparent)]
    Linearize(#[from] ArmLinearizeError),
    #[error("the estimator (encoders only): {0}")]
    Estimator(LinearError),
    #[error("the static equations are singular at the design point (a coordinate without stiffness)")]
    SingularStatics,
}

/// The design: the linear model, its zero-order-hold discretisation and the gain.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmKalmanDesign {
    pub linear: ArmLinearModel,
    /// M (2n × joints): the measurement-update gain.
    pub gain: Mat,
    /// Discrete poles of the estimation error, eig(A_d − A_d M C) (z-plane).
    pub poles: Vec<Complex>,
    /// A_d, B_d of the zero-order-hold model at the sample period.
    pub ad: Mat,
    pub bd: Mat,
}

impl ArmKalmanDesign {
    /// The filter for `arm` under `config`.
    pub fn new(config: &ArmKalmanConfig, arm: &dyn ArmModel) -> Result<Self, ArmKalmanError> {
        let joints = arm.dims().joints;
        if config.design_angles_rad.len() != joints {
            return Err(ArmKalmanError::WrongLength {
                given: config.design_angles_rad.len(),
                expected: joints,
                arm: arm.name().to_string(),
            });
        }
        for (what, value) in [
            ("sample_period_s", config.sample_period_s),
            ("velocity_noise_per_sample", config.velocity_noise_per_sample),
            ("encoder_noise_rad", config.encoder_noise_rad),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(ArmKalmanError::NotPositive { what, value });
            }
        }
        let linear = arm.linear_model(&config.design_angles_rad)?;
        let (ad, bd) =
            c2d(&linear.a, &linear.b, config.sample_period_s).map_err(ArmKalmanError::Estimator)?;
        Self::from_discrete(arm, linear, ad, bd, config).map_err(ArmKalmanError::Estimator)
    }

    /// The filter on a discretisation made beforehand (the LQR's), with the
    /// noise model of `config` (its design angles and period already used).
    pub fn from_discrete(
        arm: &dyn ArmModel,
        linear: ArmLinearModel,
        ad: Mat,
        bd: Mat,
        config: &ArmKalmanConfig,
    ) -> Result<Self, LinearError> {
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let mut c = Mat::zeros(m, 2 * n);
        for j in 0..m {
            c[(j, n + arm.drive_coordinate(j))] = 1.0;
        }
        let g = Mat::identity(2 * n, n);
        let qn = Mat::identity(n, n) * config.velocity_noise_per_sample.powi(2);
        let rn = Mat::identity(m, m) * config.encoder_noise_rad.powi(2);
        let estimator = dlqe(&ad, &g, &c, &qn, &rn)?;
        Ok(ArmKalmanDesign {
            linear,
            gain: estimator.gain,
            poles: estimator.poles,
            ad,
            bd,
        })
    }
}

/// The filter's state: ẑ, the estimate of z = [q̇; q], and its scratch.
/// Every method takes the design to use, so that a schedule may switch it
/// between samples without moving the state. No allocation after [`ArmKalmanFilter::new`].
#[derive(Debug, Clone)]
pub struct ArmKalmanFilter {
    /// Per joint: its coordinate and its drive coordinate (what the encoder reads).
    joints: Vec<(usize, usize)>,
    estimate: Vec<f64>,
    innovation: Vec<f64>,
    deviation: Vec<f64>,
    next: Vec<f64>,
}

impl ArmKalmanFilter {
    /// A filter sized for `arm`, its estimate zero until [`ArmKalmanFilter::reset`].
    pub fn new(arm: &dyn ArmModel) -> Self {
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        ArmKalmanFilter {
            joints: (0..m).map(|j| (j, arm.drive_coordinate(j))).collect(),
            estimate: vec![0.0; 2 * n],
            innovation: vec![0.0; m],
            deviation: vec![0.0; 2 * n],
            next: vec![0.0; 2 * n],
        }
    }

    /// At rest at the encoder angles, the flexible coordinates at the
    /// design's deflection: a flexible drive's link angle is taken to have
    /// moved from the design point as much as its motor.
    pub fn reset(&mut self, design: &ArmKalmanDesign, encoder_rad: &[f64]) {
        let n = self.estimate.len() / 2;
        let q0 = &design.linear.q0;
        self.estimate.fill(0.0);
        self.estimate[n..].copy_from_slice(q0);
        for &(j, drive) in &self.joints {
            let moved = encoder_rad[j] - q0[drive];
            self.estimate[n + j] = q0[j] + moved;
            self.estimate[n + drive] = q0[drive] + moved;
        }
    }

    /// The measurement update ẑ ← ẑ + M (y − C ẑ), y the encoder angles.
    pub fn correct(&mut self, design: &ArmKalmanDesign, encoder_rad: &[f64]) {
        let n = self.estimate.len() / 2;
        for &(j, drive) in &self.joints {
            self.innovation[j] = encoder_rad[j] - self.estimate[n + drive];
        }
        multiply(&design.gain, &self.innovation, &mut self.next);
        for (z, dz) in self.estimate.iter_mut().zip(&self.next) {
            *z += dz;
        }
    }

    /// The prediction over one sample about the equilibrium configuration
    /// `equilibrium` (n coordinates, at rest): ẑ ← z_e + A_d (ẑ − z_e) + B_d u,
    /// `input_v` the applied voltages less those that hold z_e.
    pub fn predict(&mut self, design: &ArmKalmanDesign, equilibrium: &[f64], input_v: &[f64]) {
        let n = self.estimate.len() / 2;
        for i in 0..n {
            self.deviation[i] = self.estimate[i];
            self.deviation[n + i] = self.estimate[n + i] - equilibrium[i];
        }
        multiply(&design.ad, &self.deviation, &mut self.next);
        for (c, &u) in input_v.iter().enumerate() {
            for (p, b) in self.next.iter_mut().zip(design.bd.column(c).iter()) {
                *p += b * u;
            }
        }
        for i in 0..n {
            self.next[n + i] += equilibrium[i];
        }
        self.estimate.copy_from_slice(&self.next);
    }

    /// ẑ = [q̇; q] (2n).
    pub fn estimate(&self) -> &[f64] {
        &self.estimate
    }
}

/// `out = m · v` for a dense matrix and slices (column-major storage).
pub(crate) fn multiply(m: &Mat, v: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (c, &x) in v.iter().enumerate() {
        if x != 0.0 {
            for (o, a) in out.iter_mut().zip(m.column(c).iter()) {
                *o += a * x;
            }
        }
    }
}
