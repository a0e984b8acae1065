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

use super::{ArmEstimate, ArmObserver};
use crate::Measurement;
use crate::reference_statics::ReferenceStatics;
use flexarm_linear::LinearError;
use flexarm_linear::design::dlqe;
use flexarm_linear::discretize::c2d;
use flexarm_linear::{Complex, Mat};
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_linear::{ArmLinearModel, ArmLinearizeError};
use std::sync::Arc;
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
    /// With `Some(σ)`, the filter also estimates an input disturbance per
    /// joint (V at the amplifier, a random walk of σ volts per sample): the
    /// joint friction the model leaves out, or what a compensation of it
    /// misses, which would otherwise pass into the flexible coordinates.
    pub input_disturbance_v_per_sample: Option<f64>,
}

/// Disturbance on every velocity per sample assumed by default at 1 kHz
/// (the arm LQR's Bryson design; [`ArmKalmanConfig::for_arm`] scales it to its rate).
pub const DEFAULT_VELOCITY_NOISE_PER_SAMPLE: f64 = 1e-3;

/// The input disturbance's random walk per sample at 1 kHz (V) that
/// [`ArmKalmanConfig::for_arm`] assumes (scaled to its rate): of the three
/// decades tried on the thesis arm's observer study (0.0022, 0.022, 0.22 V
/// at 1 kHz), the one with the smallest vibration errors; it follows a
/// Coulomb friction of the thesis' size reversing within tens of milliseconds.
pub const DEFAULT_INPUT_DISTURBANCE_V_PER_SAMPLE: f64 = 2.2e-2;

impl ArmKalmanConfig {
    /// For `arm` at `design_angles_rad` and `sample_period_s`: the default
    /// disturbances on the velocities and at the inputs (estimated), of the
    /// same intensity at any rate (a random walk's standard deviation per
    /// sample grows as √T), and the encoder noise of one count of the
    /// coarsest encoder.
    pub fn for_arm(arm: &dyn ArmModel, design_angles_rad: Vec<f64>, sample_period_s: f64) -> Self {
        let per_sample = (sample_period_s / 1e-3).sqrt();
        ArmKalmanConfig {
            sample_period_s,
            design_angles_rad,
            velocity_noise_per_sample: DEFAULT_VELOCITY_NOISE_PER_SAMPLE * per_sample,
            encoder_noise_rad: one_count_noise_rad(arm),
            input_disturbance_v_per_sample: Some(DEFAULT_INPUT_DISTURBANCE_V_PER_SAMPLE * per_sample),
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

/// Settings that do not fit the arm they are designed on (the Kalman
/// filter's here, the arm LQR's too).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmDesignInputError {
    #[error("{what} has {given} entries; the arm \"{arm}\" needs {expected}")]
    WrongLength {
        what: &'static str,
        given: usize,
        expected: usize,
        arm: String,
    },
    #[error("{what} must be positive and finite, got {value}")]
    NotPositive { what: &'static str, value: f64 },
    #[error(transparent)]
    Linearize(#[from] ArmLinearizeError),
}

impl ArmDesignInputError {
    /// `Err` for the first `(key, given, expected)` whose lengths differ.
    pub fn check_lengths(arm: &dyn ArmModel, lengths: &[(&'static str, usize, usize)]) -> Result<(), Self> {
        match lengths.iter().find(|(_, given, expected)| given != expected) {
            Some(&(what, given, expected)) => Err(ArmDesignInputError::WrongLength {
                what,
                given,
                expected,
                arm: arm.name().to_string(),
            }),
            None => Ok(()),
        }
    }

    /// `Err` for the first `(key, value)` that is not positive and finite.
    pub fn check_positive(values: &[(&'static str, f64)]) -> Result<(), Self> {
        match values
            .iter()
            .find(|(_, value)| !(*value > 0.0 && value.is_finite()))
        {
            Some(&(what, value)) => Err(ArmDesignInputError::NotPositive { what, value }),
            None => Ok(()),
        }
    }
}

/// A filter that cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmKalmanError {
    #[error(transparent)]
    Input(#[from] ArmDesignInputError),
    #[error("the estimator (encoders only): {0}")]
    Estimator(LinearError),
    #[error("the static equations are singular at the design point (a coordinate without stiffness)")]
    SingularStatics,
}

impl ArmKalmanConfig {
    /// `Err` unless the design angles fit `arm` and every noise and the period are positive.
    pub fn check(&self, arm: &dyn ArmModel) -> Result<(), ArmDesignInputError> {
        let joints = arm.dims().joints;
        ArmDesignInputError::check_lengths(
            arm,
            &[("design_angles_rad", self.design_angles_rad.len(), joints)],
        )?;
        ArmDesignInputError::check_positive(&[
            ("sample_period_s", self.sample_period_s),
            ("velocity_noise_per_sample", self.velocity_noise_per_sample),
            ("encoder_noise_rad", self.encoder_noise_rad),
            (
                "input_disturbance_v_per_sample",
                self.input_disturbance_v_per_sample.unwrap_or(1.0),
            ),
        ])
    }
}

/// The design: the linear model, its zero-order-hold discretisation and the gain.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmKalmanDesign {
    pub linear: ArmLinearModel,
    /// M ((2n + d) × joints, d the input disturbances: 0 or one per joint):
    /// the measurement-update gain.
    pub gain: Mat,
    /// Discrete poles of the estimation error, eig(A_d − A_d M C) (z-plane).
    pub poles: Vec<Complex>,
    /// The steady-state a-priori error covariance P of x = [q̇; q − q0] and
    /// the disturbances under the noise model ((2n + d) × (2n + d)).
    pub covariance: Mat,
    /// A_d, B_d of the zero-order-hold model at the sample period.
    pub ad: Mat,
    pub bd: Mat,
}

impl ArmKalmanDesign {
    /// The filter for `arm` under `config`.
    pub fn new(config: &ArmKalmanConfig, arm: &dyn ArmModel) -> Result<Self, ArmKalmanError> {
        config.check(arm)?;
        let linear = arm
            .linear_model(&config.design_angles_rad)
            .map_err(ArmDesignInputError::from)?;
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
        // The states: x = [q̇; q − q0], then the input disturbances d (if any):
        // x ← A_d x + B_d (u + d), d ← d + w_d.
        let disturbances = if config.input_disturbance_v_per_sample.is_some() {
            m
        } else {
            0
        };
        let states = 2 * n + disturbances;
        let mut a = Mat::identity(states, states);
        a.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&ad);
        if disturbances > 0 {
            a.view_mut((0, 2 * n), (2 * n, m)).copy_from(&bd);
        }
        let mut c = Mat::zeros(m, states);
        for j in 0..m {
            c[(j, n + arm.drive_coordinate(j))] = 1.0;
        }
        let mut g = Mat::zeros(states, n + disturbances);
        let mut qn = Mat::zeros(n + disturbances, n + disturbances);
        for i in 0..n {
            g[(i, i)] = 1.0;
            qn[(i, i)] = config.velocity_noise_per_sample.powi(2);
        }
        for j in 0..disturbances {
            g[(2 * n + j, n + j)] = 1.0;
            qn[(n + j, n + j)] = config.input_disturbance_v_per_sample.unwrap_or(0.0).powi(2);
        }
        let rn = Mat::identity(m, m) * config.encoder_noise_rad.powi(2);
        let estimator = dlqe(&a, &g, &c, &qn, &rn)?;
        Ok(ArmKalmanDesign {
            linear,
            gain: estimator.gain,
            poles: estimator.poles,
            covariance: estimator.covariance,
            ad,
            bd,
        })
    }
}

/// The filter's state: ẑ, the estimate of z = [q̇; q] (and of the input
/// disturbances when the design has them), and its scratch. Every method
/// takes the design to use, so that a schedule may switch it between samples
/// without moving the state. No allocation after [`ArmKalmanFilter::new`].
#[derive(Debug, Clone)]
pub struct ArmKalmanFilter {
    /// Per joint: its coordinate and its drive coordinate (what the encoder reads).
    joints: Vec<(usize, usize)>,
    /// [ẑ; d̂]: 2n + d entries.
    estimate: Vec<f64>,
    innovation: Vec<f64>,
    deviation: Vec<f64>,
    next: Vec<f64>,
    input: Vec<f64>,
}

impl ArmKalmanFilter {
    /// A filter for `arm` sized for `design` (and every design of its
    /// schedule), its estimate zero until [`ArmKalmanFilter::reset`].
    pub fn new(arm: &dyn ArmModel, design: &ArmKalmanDesign) -> Self {
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let states = design.gain.nrows();
        ArmKalmanFilter {
            joints: (0..m).map(|j| (j, arm.drive_coordinate(j))).collect(),
            estimate: vec![0.0; states],
            innovation: vec![0.0; m],
            deviation: vec![0.0; 2 * n],
            next: vec![0.0; states],
            input: vec![0.0; m],
        }
    }

    /// At rest at the encoder angles, the flexible coordinates at the
    /// design's deflection, no disturbance: a flexible drive's link angle is
    /// taken to have moved from the design point as much as its motor.
    pub fn reset(&mut self, design: &ArmKalmanDesign, encoder_rad: &[f64]) {
        let n = self.deviation.len() / 2;
        let q0 = &design.linear.q0;
        self.estimate.fill(0.0);
        self.estimate[n..2 * n].copy_from_slice(q0);
        for &(j, drive) in &self.joints {
            let moved = encoder_rad[j] - q0[drive];
            self.estimate[n + j] = q0[j] + moved;
            self.estimate[n + drive] = q0[drive] + moved;
        }
    }

    /// The measurement update ẑ ← ẑ + M (y − C ẑ), y the encoder angles.
    pub fn correct(&mut self, design: &ArmKalmanDesign, encoder_rad: &[f64]) {
        let n = self.deviation.len() / 2;
        for &(j, drive) in &self.joints {
            self.innovation[j] = encoder_rad[j] - self.estimate[n + drive];
        }
        multiply(&design.gain, &self.innovation, &mut self.next);
        for (z, dz) in self.estimate.iter_mut().zip(&self.next) {
            *z += dz;
        }
    }

    /// The prediction over one sample about the equilibrium configuration
    /// `equilibrium` (n coordinates, at rest): ẑ ← z_e + A_d (ẑ − z_e) +
    /// B_d (u + d̂), `input_v` the applied voltages less those that hold z_e;
    /// the disturbances d̂ are held.
    pub fn predict(&mut self, design: &ArmKalmanDesign, equilibrium: &[f64], input_v: &[f64]) {
        let n = self.deviation.len() / 2;
        for i in 0..n {
            self.deviation[i] = self.estimate[i];
            self.deviation[n + i] = self.estimate[n + i] - equilibrium[i];
        }
        let next = &mut self.next[..2 * n];
        multiply(&design.ad, &self.deviation, next);
        let disturbance = &self.estimate[2 * n..];
        for (j, u) in self.input.iter_mut().enumerate() {
            *u = input_v[j] + disturbance.get(j).copied().unwrap_or(0.0);
        }
        for (c, &u) in self.input.iter().enumerate() {
            for (p, b) in next.iter_mut().zip(design.bd.column(c).iter()) {
                *p += b * u;
            }
        }
        for i in 0..n {
            next[n + i] += equilibrium[i];
        }
        self.estimate[..2 * n].copy_from_slice(next);
    }

    /// ẑ = [q̇; q] (2n).
    pub fn estimate(&self) -> &[f64] {
        &self.estimate[..self.deviation.len()]
    }

    /// d̂, the estimated input disturbance per joint (V); empty without.
    pub fn disturbance_v(&self) -> &[f64] {
        &self.estimate[self.deviation.len()..]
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

/// The encoder-only Kalman filter as an observer of any arm
/// ([`ArmObserver`]): its estimate of every joint's velocity and of each
/// sensed link's tip vibration, from the encoders and the voltages applied.
///
/// Each prediction is about the static configuration at the estimated joint
/// angles (the links' sag and the drives' wind-up there, tracked by
/// [`ReferenceStatics`]), held by the torques that hold it, so that a
/// filter designed at one posture predicts no drift where the arm rests at
/// another. The vibration is the tip deflection of the estimate less that
/// of the static configuration; its rate, the deflection of the estimated
/// velocities less the change of the static deflection over the sample.
#[derive(Debug, Clone)]
pub struct ArmKalmanObserver {
    design: ArmKalmanDesign,
    filter: ArmKalmanFilter,
    statics: ReferenceStatics,
    arm: Arc<dyn ArmModel>,
    sample_period_s: f64,
    /// Per joint: K_T (N·m/V).
    torque_constants: Vec<f64>,
    /// The static configuration at the last estimate's joint angles, and the
    /// drive torques that hold it (N·m).
    equilibrium: Vec<f64>,
    holding_n_m: Vec<f64>,
    /// Scratch: the voltages less the holding ones, the tip deflections of
    /// the estimate, of its rates, and the static tip deflection now and one sample ago.
    input_v: Vec<f64>,
    deflection_m: Vec<f64>,
    deflection_rate_m_s: Vec<f64>,
    sag_m: Vec<f64>,
    previous_sag_m: Vec<f64>,
    /// Whether a sample has been taken since the reset (the first has no prediction before it).
    started: bool,
}

/// Most static solves [`ArmKalmanObserver::reset`] makes to settle the
/// static configuration at the starting angles (each [`crate::reference_statics::CHORD_STEPS`] chord steps).
pub const RESET_STATIC_SOLVES: usize = 20;

impl ArmKalmanObserver {
    /// The observer of `arm` designed under `config`.
    pub fn new(config: &ArmKalmanConfig, arm: Arc<dyn ArmModel>) -> Result<Self, ArmKalmanError> {
        let design = ArmKalmanDesign::new(config, &*arm)?;
        let statics =
            ReferenceStatics::new(arm.clone(), &design.linear).ok_or(ArmKalmanError::SingularStatics)?;
        let dims = arm.dims();
        let (m, channels) = (dims.joints, dims.tip_channels);
        Ok(ArmKalmanObserver {
            filter: ArmKalmanFilter::new(&*arm, &design),
            torque_constants: arm.joints().iter().map(|j| j.torque_constant_n_m_per_v).collect(),
            equilibrium: design.linear.q0.clone(),
            holding_n_m: vec![0.0; m],
            input_v: vec![0.0; m],
            deflection_m: vec![0.0; channels],
            deflection_rate_m_s: vec![0.0; channels],
            sag_m: vec![0.0; channels],
            previous_sag_m: vec![0.0; channels],
            sample_period_s: config.sample_period_s,
            started: false,
            design,
            statics,
            arm,
        })
    }

    /// The design the observer runs on.
    pub fn design(&self) -> &ArmKalmanDesign {
        &self.design
    }

    /// The estimate of z = [q̇; q] after the last update (a posteriori).
    pub fn state(&self) -> &[f64] {
        self.filter.estimate()
    }

    /// The static configuration at the estimate's joint angles, its holding
    /// torques, and its tip deflection.
    fn settle_statics(&mut self) {
        let n = self.equilibrium.len();
        let m = self.holding_n_m.len();
        let theta = &self.filter.estimate()[n..n + m];
        let rest = self.statics.solve(theta, &mut self.holding_n_m);
        self.equilibrium.copy_from_slice(rest);
        self.arm
            .link_tip_deflections_m(&self.equilibrium, &mut self.sag_m);
    }
}

impl ArmObserver for ArmKalmanObserver {
    fn name(&self) -> &str {
        "kalman"
    }

    fn joint_count(&self) -> usize {
        self.holding_n_m.len()
    }

    fn tip_channel_count(&self) -> usize {
        0
    }

    fn new_estimate(&self) -> ArmEstimate {
        ArmEstimate::zeros(self.holding_n_m.len(), self.sag_m.len() / 2)
    }

    fn reset(&mut self, measurement: &Measurement) {
        self.filter.reset(&self.design, &measurement.joint_angles_rad);
        for _ in 0..RESET_STATIC_SOLVES {
            self.settle_statics();
        }
        self.previous_sag_m.copy_from_slice(&self.sag_m);
        self.started = false;
    }

    fn update(&mut self, measurement: &Measurement, applied_volts: &[f64], estimate: &mut ArmEstimate) {
        if self.started {
            for (j, input) in self.input_v.iter_mut().enumerate() {
                *input = applied_volts[j] - self.holding_n_m[j] / self.torque_constants[j];
            }
            self.filter
                .predict(&self.design, &self.equilibrium, &self.input_v);
        }
        self.started = true;
        self.filter.correct(&self.design, &measurement.joint_angles_rad);
        self.previous_sag_m.copy_from_slice(&self.sag_m);
        self.settle_statics();
        let z = self.filter.estimate();
        let (n, m) = (self.equilibrium.len(), self.holding_n_m.len());
        estimate.joint_angles_rad.copy_from_slice(&z[n..n + m]);
        estimate.joint_velocities_rad_s.copy_from_slice(&z[..m]);
        // The tip deflection is linear in q (ArmModel::link_tip_deflections_m),
        // so the map applied to q̇ gives its rate.
        self.arm.link_tip_deflections_m(&z[n..], &mut self.deflection_m);
        self.arm
            .link_tip_deflections_m(&z[..n], &mut self.deflection_rate_m_s);
        for c in 0..self.sag_m.len() {
            estimate.vibration_m[c] = self.deflection_m[c] - self.sag_m[c];
            let sag_rate = (self.sag_m[c] - self.previous_sag_m[c]) / self.sample_period_s;
            estimate.vibration_rates_m_s[c] = self.deflection_rate_m_s[c] - sag_rate;
        }
    }

    fn estimated_coordinate_count(&self) -> usize {
        self.equilibrium.len()
    }

    /// q of the filter's ẑ = [q̇; q] after the last correction (absolute).
    fn estimated_coordinates(&self, q: &mut [f64]) {
        let n = self.equilibrium.len();
        for (out, v) in q.iter_mut().zip(&self.filter.estimate()[n..2 * n]) {
            *out = *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn normal(rng: &mut StdRng) -> f64 {
        // Box-Muller.
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// On the very model it was designed on, driven by the noise it assumes
    /// (a random force on every velocity, white encoder noise, and with
    /// input disturbances a random walk at each amplifier), the filter's
    /// a-priori error has the covariance P of the Riccati equation (dlqe):
    /// the sample variance of every state's error over a long run is P's
    /// diagonal, within the statistical error of the sample.
    #[test]
    fn on_its_own_model_the_error_has_the_riccati_covariance() {
        for disturbance in [None, Some(1e-3)] {
            error_variances_match_the_riccati_covariance(disturbance);
        }
    }

    fn error_variances_match_the_riccati_covariance(input_disturbance_v_per_sample: Option<f64>) {
        let arm = robots::embedded_arm("planar-two-link").unwrap().unwrap();
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let config = ArmKalmanConfig {
            sample_period_s: 1e-3,
            design_angles_rad: vec![0.3; m],
            velocity_noise_per_sample: 1e-2,
            encoder_noise_rad: 1e-4,
            input_disturbance_v_per_sample,
        };
        let design = ArmKalmanDesign::new(&config, &*arm).unwrap();
        let q0 = design.linear.q0.clone();
        // The true state z = [q̇; q] about the design's equilibrium, and d.
        let mut truth: Vec<f64> = vec![0.0; n].into_iter().chain(q0.iter().copied()).collect();
        let disturbances = design.gain.nrows() - 2 * n;
        let mut disturbance = vec![0.0; disturbances];
        let mut filter = ArmKalmanFilter::new(&*arm, &design);
        let drives: Vec<usize> = (0..m).map(|j| arm.drive_coordinate(j)).collect();
        let encoders = |z: &[f64]| -> Vec<f64> { drives.iter().map(|&d| z[n + d]).collect() };
        filter.reset(&design, &encoders(&truth));
        let mut rng = StdRng::seed_from_u64(11);
        let (warm_up, samples) = (5_000, 200_000);
        let mut sum_square = vec![0.0; 2 * n + disturbances];
        let zero_input = vec![0.0; m];
        let mut deviation = vec![0.0; 2 * n];
        let mut next = vec![0.0; 2 * n];
        for k in 0..warm_up + samples {
            if k >= warm_up {
                let estimated = filter.estimate().iter().chain(filter.disturbance_v());
                for (s, (z, e)) in sum_square
                    .iter_mut()
                    .zip(truth.iter().chain(&disturbance).zip(estimated))
                {
                    *s += (z - e).powi(2);
                }
            }
            let y: Vec<f64> = encoders(&truth)
                .iter()
                .map(|v| v + config.encoder_noise_rad * normal(&mut rng))
                .collect();
            filter.correct(&design, &y);
            filter.predict(&design, &q0, &zero_input);
            for i in 0..2 * n {
                deviation[i] = truth[i] - if i < n { 0.0 } else { q0[i - n] };
            }
            multiply(&design.ad, &deviation, &mut next);
            for (c, d) in disturbance.iter().enumerate() {
                for (p, b) in next.iter_mut().zip(design.bd.column(c).iter()) {
                    *p += b * d;
                }
            }
            for i in 0..2 * n {
                let noise = if i < n {
                    config.velocity_noise_per_sample * normal(&mut rng)
                } else {
                    0.0
                };
                truth[i] = next[i] + noise + if i < n { 0.0 } else { q0[i - n] };
            }
            for d in &mut disturbance {
                *d += input_disturbance_v_per_sample.unwrap_or(0.0) * normal(&mut rng);
            }
        }
        // The errors are correlated over about 1 / (1 − |p|) samples for the
        // slowest pole p: the variance's relative standard error is about
        // √(2 τ / N); the bound is four of them.
        let slowest = design.poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let tolerance = 4.0 * (2.0 / ((1.0 - slowest) * samples as f64)).sqrt();
        for (i, sum) in sum_square.iter().enumerate() {
            let variance = sum / samples as f64;
            let expected = design.covariance[(i, i)];
            assert!(
                (variance / expected - 1.0).abs() < tolerance,
                "state {i} of {}: sample variance {variance:e}, P {expected:e}, tolerance {tolerance}",
                sum_square.len()
            );
        }
    }

    /// Resting away from its design point (the links sagging differently,
    /// the drives wound up differently), held by the voltages that hold it
    /// there: the estimate settles on the arm's own static configuration
    /// (ArmModel::rest_configuration, a Newton solve of its own), with no
    /// velocity and no vibration, and the joint angles of that configuration.
    #[test]
    fn at_rest_away_from_the_design_point_it_sees_no_vibration() {
        let arm = robots::embedded_arm("thesis-high-order").unwrap().unwrap();
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let config = ArmKalmanConfig::for_arm(&*arm, vec![0.0, 0.0, 90f64.to_radians()], 2e-4);
        let mut observer = ArmKalmanObserver::new(&config, arm.clone()).unwrap();
        let theta = [0.3, 0.4, 1.2];
        let mut rest = vec![0.0; n];
        arm.rest_configuration(&theta, &mut rest);
        let holding_v = arm.linear_model(&theta).unwrap().u0_v;
        let measurement = Measurement {
            time_s: 0.0,
            joint_angles_rad: (0..m).map(|j| rest[arm.drive_coordinate(j)]).collect(),
            tip_accelerations_m_s2: Vec::new(),
        };
        let mut estimate = observer.new_estimate();
        observer.reset(&measurement);
        // Long enough for the slowest error mode (|p| = 0.9997 at 5 kHz: the
        // input disturbances' integrators) to shrink a starting error of
        // 1e-2 (rad or m, the design point's sag and wind-up) below 1e-9.
        let slowest = observer
            .design()
            .poles
            .iter()
            .map(|p| p.norm())
            .fold(0.0, f64::max);
        let samples = (1e-7f64.ln() / slowest.ln()).ceil() as usize;
        for _ in 0..samples {
            observer.update(&measurement, &holding_v, &mut estimate);
        }
        let z = observer.state();
        for i in 0..n {
            approx::assert_abs_diff_eq!(z[n + i], rest[i], epsilon = 1e-9);
            approx::assert_abs_diff_eq!(z[i], 0.0, epsilon = 1e-9);
        }
        for j in 0..m {
            approx::assert_abs_diff_eq!(estimate.joint_angles_rad[j], theta[j], epsilon = 1e-9);
        }
        assert_eq!(estimate.vibration_m.len(), 4);
        for c in 0..4 {
            approx::assert_abs_diff_eq!(estimate.vibration_m[c], 0.0, epsilon = 1e-9);
            approx::assert_abs_diff_eq!(estimate.vibration_rates_m_s[c], 0.0, epsilon = 1e-9);
        }
    }
}
