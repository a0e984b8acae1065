//! Tip velocities from the tip accelerometers (eq 8.11), and the model side of
//! the same signal, for the estimators of §8.4 and §8.9 that compare them.
//!
//! The sensors give the specific force along the deformed tip axes e (eq 8.14),
//! band-passed 1-40 Hz (§8.4). Integrating it gives the "tip velocities" v of
//! eq 8.11 — but only their band-passed part: the sensor chain removes what is
//! slower than 1 Hz. A model that predicts v from (q, q̇) as e·J q̇ must
//! therefore see the same filters before the two are compared, or the rigid
//! motion (which passes the prediction unfiltered) corrupts the comparison.
//! [`TipVelocityFilters`] runs both sides through the same chain:
//!
//! - measured: y = I(a), a the band-passed reading;
//! - predicted: ŷ = I(BP(â)), â = d/dt(e·ṙ) − ė·ṙ + e·(ω × ṙ) + g e·up, which is
//!   exactly e·r̈ + g e·up, the specific force the sensor reads ([`SensorVelocities`]):
//!   ṙ's components in the rotating frame F2 change at r̈ − ω × ṙ, and the axes
//!   e at ė. d/dt(e·ṙ) is the difference over the sample period, so no q̈ is needed.
//!
//! I is a leaky integrator 1/(s + ε) (corner 0.2 Hz by default, five times
//! below the band): bias and noise that get through the band-pass cannot make
//! the integral drift, and in the pass band it integrates.
//!
//! [`ChainModel`] is the same chain (band-pass, then integrator) as a linear
//! state-space model, for an observer that must know the chain's lag inside
//! its correction loop ([`super::quasi_linear`]).

use crate::filters::BandPass;
use flexarm_model::accelerometers;
use flexarm_model::dynamics::Matrix4;
use flexarm_model::kinematics::{self, DOF, PointMass, V3, cross, dot};
use flexarm_model::model::Model;
use nalgebra::{SMatrix, SVector};
use num_dual::Dual64;

/// The leaky integrator 1/(s + ε), discretised exactly for a held input:
/// x⁺ = a x + (1 − a)/ε · u, a = exp(−εT).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeakyIntegrator {
    pole: f64,
    gain: f64,
    state: f64,
}

impl LeakyIntegrator {
    pub fn new(corner_hz: f64, sample_period_s: f64) -> Self {
        let leak = std::f64::consts::TAU * corner_hz;
        let pole = (-leak * sample_period_s).exp();
        LeakyIntegrator {
            pole,
            gain: (1.0 - pole) / leak,
            state: 0.0,
        }
    }

    pub fn reset(&mut self) {
        self.state = 0.0;
    }

    /// Integrates the input held over the period that just ended; returns the integral.
    pub fn update(&mut self, input: f64) -> f64 {
        self.state = self.pole * self.state + self.gain * input;
        self.state
    }

    pub fn value(&self) -> f64 {
        self.state
    }
}

/// The tip velocities along the sensor axes at one state, and the rest of
/// what the accelerometers read (channels [2y, 2z, 3y, 3z]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorVelocities {
    /// e·ṙ (m/s): the mass's inertial velocity along the channel's axis.
    pub along_axes_m_s: [f64; 4],
    /// −ė·ṙ + e·(ω × ṙ) + g e·up (m/s²): the reading minus d/dt(e·ṙ).
    pub transport_m_s2: [f64; 4],
    /// ψ of eq 8.12: ∂(e·ṙ)/∂δ̇, rows the channels, columns [δ2y, δ2z, δ3y, δ3z].
    pub psi: Matrix4,
}

/// The sensor-axis velocities at (q, q̇) (eq 8.12: e·ṙ = ψ δ̇ + η, η the
/// joint-rate part). Axes deformed as the sensors are (`accelerometers::sensor_axes`).
pub fn sensor_velocities(model: &Model, q: &[f64; DOF], qd: &[f64; DOF]) -> SensorVelocities {
    let k = kinematics::evaluate(model, q, qd);
    // Axes along q + q̇ t: value and rate of change in one pass.
    let moving: [Dual64; DOF] = std::array::from_fn(|i| Dual64::new(q[i], qd[i]));
    let axes = accelerometers::sensor_axes(model, &moving);
    let velocity = |mass: &PointMass<f64>| -> V3<f64> {
        std::array::from_fn(|a| (0..DOF).map(|j| mass.jacobian[j][a] * qd[j]).sum())
    };
    let (elbow, tip) = (velocity(&k.elbow), velocity(&k.tip));
    let mut along = [0.0; 4];
    let mut transport = [0.0; 4];
    let mut psi = Matrix4::zeros();
    for c in 0..4 {
        let (mass, v) = if c < 2 { (&k.elbow, elbow) } else { (&k.tip, tip) };
        let e = axes[c].map(|x| x.re);
        let e_rate = axes[c].map(|x| x.eps);
        along[c] = dot(e, v);
        transport[c] = dot(e, cross(k.omega, v)) - dot(e_rate, v) + model.params.g * dot(e, k.up);
        for i in 0..4 {
            psi[(c, i)] = dot(e, mass.jacobian[3 + i]);
        }
    }
    SensorVelocities {
        along_axes_m_s: along,
        transport_m_s2: transport,
        psi,
    }
}

/// Measured and predicted tip velocities through the same chain (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipVelocityFilters {
    band_hz: [f64; 2],
    leak_hz: f64,
    sample_period_s: f64,
    measured: [LeakyIntegrator; 4],
    band: [BandPass; 4],
    predicted: [LeakyIntegrator; 4],
    previous_along_m_s: [f64; 4],
}

/// One sample of both sides (m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FilteredVelocities {
    pub measured_m_s: [f64; 4],
    pub predicted_m_s: [f64; 4],
}

impl TipVelocityFilters {
    /// `band_hz` the sensors' band-pass (§8.4: 1-40 Hz), `leak_hz` the
    /// integrators' corner, at the observer's sample period.
    pub fn new(band_hz: [f64; 2], leak_hz: f64, sample_period_s: f64) -> Self {
        let integrator = LeakyIntegrator::new(leak_hz, sample_period_s);
        TipVelocityFilters {
            band_hz,
            leak_hz,
            sample_period_s,
            measured: [integrator; 4],
            band: [BandPass::new(band_hz[0], band_hz[1], 1.0 / sample_period_s); 4],
            predicted: [integrator; 4],
            previous_along_m_s: [0.0; 4],
        }
    }

    /// Starts with the filters at zero, as the sensors' own filters start,
    /// and `along_axes_m_s` the model's present sensor-axis velocities.
    pub fn reset(&mut self, along_axes_m_s: &[f64; 4]) {
        *self = TipVelocityFilters::new(self.band_hz, self.leak_hz, self.sample_period_s);
        self.previous_along_m_s = *along_axes_m_s;
    }

    /// Advances one period: `readings` the band-passed accelerometer readings
    /// over the period that just ended, `model` the sensor velocities the
    /// model predicts now.
    pub fn update(&mut self, readings_m_s2: &[f64; 4], model: &SensorVelocities) -> FilteredVelocities {
        let mut out = FilteredVelocities::default();
        for c in 0..4 {
            out.measured_m_s[c] = self.measured[c].update(readings_m_s2[c]);
            let rate = (model.along_axes_m_s[c] - self.previous_along_m_s[c]) / self.sample_period_s;
            let reading = self.band[c].update(rate + model.transport_m_s2[c]);
            out.predicted_m_s[c] = self.predicted[c].update(reading);
        }
        self.previous_along_m_s = model.along_axes_m_s;
        out
    }

    /// The outputs without advancing (no period has elapsed).
    pub fn current(&self) -> FilteredVelocities {
        FilteredVelocities {
            measured_m_s: self.measured.map(|i| i.value()),
            predicted_m_s: self.predicted.map(|i| i.value()),
        }
    }
}

/// States of [`ChainModel`] per channel: high-pass [s0, s1], low-pass [s0, s1], integral.
pub const CHAIN_STATES: usize = 5;
pub type ChainMatrix = SMatrix<f64, CHAIN_STATES, CHAIN_STATES>;
pub type ChainVector = SVector<f64, CHAIN_STATES>;

/// One channel's band-pass followed by the leaky integrator, w⁺ = F w + L a,
/// with w the states after the sample: the two sections' in their real modal
/// coordinates ([`crate::filters::Biquad::state_space`], well
/// conditioned with the poles near z = 1, unlike the direct form that
/// [`BandPass::update`] runs), then the integral of
/// [`LeakyIntegrator::update`], the output (the velocity, m/s),
/// `w[CHAIN_OUTPUT]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainModel {
    pub transition: ChainMatrix,
    pub input: ChainVector,
    /// (I − F)⁻¹ L: the steady state per unit of a constant input.
    steady_per_input: ChainVector,
}

/// Index of the integral (the chain's output) in a [`ChainVector`].
pub const CHAIN_OUTPUT: usize = 4;

impl ChainModel {
    /// The chain of [`TipVelocityFilters`] with the same settings.
    pub fn new(band_hz: [f64; 2], leak_hz: f64, sample_period_s: f64) -> Self {
        let band = BandPass::new(band_hz[0], band_hz[1], 1.0 / sample_period_s);
        let [high, low] = band.sections();
        let (ah, bh, ch, dh) = high.state_space();
        let (al, bl, cl, dl) = low.state_space();
        let integrator = LeakyIntegrator::new(leak_hz, sample_period_s);
        let (p, g) = (integrator.pole, integrator.gain);
        let mut f = ChainMatrix::zeros();
        let mut l = ChainVector::zeros();
        for r in 0..2 {
            // High-pass on the input a.
            l[r] = bh[r];
            // Low-pass on y_h = ch·s_h + dh·a.
            l[2 + r] = bl[r] * dh;
            for c in 0..2 {
                f[(r, c)] = ah[r][c];
                f[(2 + r, 2 + c)] = al[r][c];
                f[(2 + r, c)] = bl[r] * ch[c];
            }
            // Integral of y_l = cl·s_l + dl·y_h.
            f[(CHAIN_OUTPUT, 2 + r)] = g * cl[r];
            f[(CHAIN_OUTPUT, r)] = g * dl * ch[r];
        }
        f[(CHAIN_OUTPUT, CHAIN_OUTPUT)] = p;
        l[CHAIN_OUTPUT] = g * dl * dh;
        // Every pole of F is inside the unit circle (the sections' and e^{−εT}),
        // so I − F is invertible for any valid band and leak.
        let steady_per_input = (ChainMatrix::identity() - f)
            .try_inverse()
            .map_or(ChainVector::zeros(), |inverse| inverse * l);
        ChainModel {
            transition: f,
            input: l,
            steady_per_input,
        }
    }

    /// The states after a constant input `a` held forever ([`BandPass::settle`]
    /// for the filters; the band-pass blocks the constant, so the integral is 0).
    pub fn settled(&self, a: f64) -> ChainVector {
        self.steady_per_input * a
    }

    /// One sample: the states after the input `a` held over the period.
    pub fn step(&self, w: &ChainVector, a: f64) -> ChainVector {
        self.transition * w + self.input * a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::accelerometers::tip_specific_force;
    use flexarm_model::dynamics::{self, Damping};
    use flexarm_model::robots;

    /// d/dt(e·ṙ) plus the transport term is the specific force the sensors
    /// read (eq 8.14), at a moving, deflected state: the time derivative taken
    /// with dual numbers along q + q̇ t + ½ q̈ t², q̈ from the dynamics.
    #[test]
    fn velocities_and_transport_rebuild_the_reading() {
        let model = robots::thesis();
        let q = [0.3, 0.4, 1.2, 0.01, -0.004, 0.02, 0.006];
        let qd = [0.7, -0.5, 0.9, 0.06, -0.03, 0.1, 0.04];
        let damping = Damping {
            viscous: true,
            structural: true,
        };
        let qdd = dynamics::forward_dynamics(&model, &q, &qd, &[20.0, -15.0, 8.0], damping).unwrap();
        let reading = tip_specific_force(&model, &q, &qd, &qdd);
        let sv = sensor_velocities(&model, &q, &qd);
        // e·ṙ along the path, differentiated numerically (central, h² error).
        let h = 1e-5;
        let along_at = |t: f64| {
            let qt: [f64; DOF] = std::array::from_fn(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t);
            let qdt: [f64; DOF] = std::array::from_fn(|i| qd[i] + qdd[i] * t);
            sensor_velocities(&model, &qt, &qdt).along_axes_m_s
        };
        let (plus, minus) = (along_at(h), along_at(-h));
        for c in 0..4 {
            let rebuilt = (plus[c] - minus[c]) / (2.0 * h) + sv.transport_m_s2[c];
            approx::assert_relative_eq!(rebuilt, reading[c], max_relative = 1e-6, epsilon = 1e-6);
        }
    }

    /// On a constant input the leaky integrator settles at u/ε; on a short
    /// run it integrates (u t, to first order in εt).
    #[test]
    fn leaky_integrator_integrates_in_band_and_settles() {
        let (corner, dt, u) = (0.2, 1e-3, 0.3);
        let leak = std::f64::consts::TAU * corner;
        let mut i = LeakyIntegrator::new(corner, dt);
        let mut y = 0.0;
        for _ in 0..100 {
            y = i.update(u);
        }
        // Exact: (u/ε)(1 − e^(−εt)) at t = 0.1 s.
        approx::assert_relative_eq!(y, u / leak * (1.0 - (-leak * 0.1f64).exp()), max_relative = 1e-12);
        approx::assert_relative_eq!(y, u * 0.1, max_relative = leak * 0.1);
        for _ in 0..100_000 {
            y = i.update(u);
        }
        approx::assert_relative_eq!(y, u / leak, max_relative = 1e-9);
    }

    /// The state-space chain is the filters themselves: on an arbitrary input
    /// (gravity's step plus two tones in and out of the band) its output is the
    /// band-pass then leaky integrator sample for sample, to rounding. (The
    /// two forms round differently, e.g. b1 − a1·b0 of the high-pass cancels to
    /// 1e-16 relative, and the poles at 1 − 1e-3 amplify such errors about 1e6
    /// times: 1e-9 of the output's scale.)
    #[test]
    fn chain_model_is_the_band_pass_and_integrator() {
        let (band, leak, dt) = ([1.0, 40.0], 0.2, 2e-4);
        let model = ChainModel::new(band, leak, dt);
        let mut bp = BandPass::new(band[0], band[1], 1.0 / dt);
        let mut integrator = LeakyIntegrator::new(leak, dt);
        let mut w = ChainVector::zeros();
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let a = 9.81 + (2.0 * 6.0 * t).sin() + 0.3 * (700.0 * t).cos();
            w = model.step(&w, a);
            let y = integrator.update(bp.update(a));
            worst = worst.max((w[CHAIN_OUTPUT] - y).abs());
            scale = scale.max(y.abs());
        }
        assert!(scale > 0.1, "{scale}");
        assert!(worst < 1e-9 * scale, "{worst} of {scale}");
    }

    /// The settled chain is the settled band-pass and integrator: on the same
    /// constant input (gravity along an axis) it stays where it is, and its
    /// output, like that of [`BandPass::settle`]'s filters, stays at zero (the
    /// high-pass blocks the constant) — to rounding, i.e. 10⁻⁹ of the start-up
    /// transient (0.62 m/s) that the same step gives the chain started at zero.
    #[test]
    fn settled_chain_is_a_fixed_point_with_zero_output() {
        let (band, leak, dt, a) = ([1.0, 40.0], 0.2, 2e-4, 9.81);
        let model = ChainModel::new(band, leak, dt);
        let mut bp = BandPass::new(band[0], band[1], 1.0 / dt);
        bp.settle(a);
        let mut integrator = LeakyIntegrator::new(leak, dt);
        let (mut settled, mut cold) = (model.settled(a), ChainVector::zeros());
        let (mut transient, mut worst) = (0.0f64, 0.0f64);
        for _ in 0..20_000 {
            settled = model.step(&settled, a);
            cold = model.step(&cold, a);
            let y = integrator.update(bp.update(a));
            transient = transient.max(cold[CHAIN_OUTPUT].abs());
            worst = worst.max(settled[CHAIN_OUTPUT].abs()).max(y.abs());
        }
        assert!(transient > 0.5, "{transient}");
        assert!(worst < 1e-9 * transient, "{worst} of {transient}");
        let drift = (settled - model.settled(a)).norm();
        assert!(drift < 1e-9 * model.settled(a).norm(), "{drift}");
    }
}
