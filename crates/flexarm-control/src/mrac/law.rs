//! The adaptation law of §9.4 on fixed-size vectors, free of the arm.
//!
//! **Signs.** With A_m − A + B k = −B Δ (a matched mismatch), the error obeys
//! ẋ_e = A_m x_e + B (δk − Δ) x − B δk_r r (eq 9.27 with B_m = B k_r), and
//! V = x_eᵀ P x_e + tr(k̃ᵀ k̃)/α + tr(k̃_rᵀ k̃_r)/α, k̃ = δk − Δ, k̃_r = δk_r
//! (eq 9.28 with Φ = Ψ = I/α, the "constant terms" of §9.4), has
//! V̇ = −x_eᵀ Q x_e + 2 tr(k̃ᵀ (y_e xᵀ + δk̇/α)) + 2 tr(k̃_rᵀ (δk̇_r/α − y_e rᵀ)).
//! So δk̇ = −α y_e xᵀ and δk̇_r = +α y_e rᵀ: the signs of eqs 9.36 and 9.37. The
//! integral forms 9.39 and 9.41 drop the minus on δk (with u = −(k + δk) x
//! that would *raise* V); this law keeps the signs of eqs 9.36 and 9.37 for
//! both the integral and the proportional (β) parts, so that every term of the
//! adaptation pushes the plant towards the model.

use super::{InputVector, MracDesign, ReferenceGain, ReferenceVector, StateGain, StateVector};

/// The adaptation law of eqs 9.38, 9.39, 9.40, 9.41 and 9.42 and the control law 9.20 on fixed-size
/// vectors, with the signs derived in the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct MracLaw {
    k: StateGain,
    k_r: ReferenceGain,
    c_e: StateGain,
    /// α.
    pub integral_gain: f64,
    /// β.
    pub proportional_gain: f64,
    /// ∫ α (−y_e xᵀ) dt, the integral part of δk.
    state_integral: StateGain,
    /// ∫ α y_e rᵀ dt, the integral part of δk_r.
    reference_integral: ReferenceGain,
}

impl MracLaw {
    pub fn new(design: &MracDesign, integral_gain: f64, proportional_gain: f64) -> Self {
        MracLaw {
            k: design.k,
            k_r: design.k_r,
            c_e: design.c_e,
            integral_gain,
            proportional_gain,
            state_integral: StateGain::zeros(),
            reference_integral: ReferenceGain::zeros(),
        }
    }

    /// Zeroes the integral parts of δk and δk_r.
    pub fn reset(&mut self) {
        self.state_integral = StateGain::zeros();
        self.reference_integral = ReferenceGain::zeros();
    }

    /// y_e = C_e (x_m − x) (eqs 9.6, 9.38).
    pub fn output_error(&self, x: &StateVector, x_m: &StateVector) -> InputVector {
        self.c_e * (x_m - x)
    }

    /// The directions of adaptation per unit gain, (−y_e xᵀ, y_e rᵀ): δk̇ and
    /// δk̇_r of eqs 9.36 and 9.37 are α times them.
    pub fn directions(
        &self,
        x: &StateVector,
        x_m: &StateVector,
        r: &ReferenceVector,
    ) -> (StateGain, ReferenceGain) {
        let y_e = self.output_error(x, x_m);
        (-(y_e * x.transpose()), y_e * r.transpose())
    }

    /// u = −(k + δk) x + (k_r + δk_r) r (eq 9.20), volts about the design
    /// point, with δk = δk_I + β(−y_e xᵀ) and δk_r = δk_r,I + β y_e rᵀ
    /// (eqs 9.41 and 9.42) for the given integral parts δk_I, δk_r,I.
    pub fn control(
        &self,
        x: &StateVector,
        x_m: &StateVector,
        r: &ReferenceVector,
        integral_k: &StateGain,
        integral_k_r: &ReferenceGain,
    ) -> InputVector {
        let (dk, dkr) = self.directions(x, x_m, r);
        self.control_along(x, r, (integral_k, integral_k_r), (&dk, &dkr))
    }

    fn control_along(
        &self,
        x: &StateVector,
        r: &ReferenceVector,
        (integral_k, integral_k_r): (&StateGain, &ReferenceGain),
        (dk, dkr): (&StateGain, &ReferenceGain),
    ) -> InputVector {
        let beta = self.proportional_gain;
        -(self.k + integral_k + dk * beta) * x + (self.k_r + integral_k_r + dkr * beta) * r
    }

    /// One sample of length `dt_s`: the integrals advance by α dt times the
    /// directions (rectangle rule), then the control of eq 9.20 with
    /// eqs 9.41 and 9.42 is returned.
    pub fn step(
        &mut self,
        x: &StateVector,
        x_m: &StateVector,
        r: &ReferenceVector,
        dt_s: f64,
    ) -> InputVector {
        let (dk, dkr) = self.directions(x, x_m, r);
        self.state_integral += dk * (self.integral_gain * dt_s);
        self.reference_integral += dkr * (self.integral_gain * dt_s);
        self.control_along(
            x,
            r,
            (&self.state_integral, &self.reference_integral),
            (&dk, &dkr),
        )
    }

    /// The integral parts of (δk, δk_r).
    pub fn integrals(&self) -> (&StateGain, &ReferenceGain) {
        (&self.state_integral, &self.reference_integral)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mrac::{INPUTS, MracConfig, REFERENCES, StateMatrix, THESIS_LYAPUNOV_WEIGHTS};
    use flexarm_model::linearize::STATES;
    use flexarm_model::robots;
    use nalgebra::{SMatrix, SVector};

    /// §9.4: on a linear arm with a matched mismatch A = A_l + B_l Δ, the law
    /// makes V = x_eᵀ P x_e + tr(k̃ᵀ k̃)/α + tr(k̃_rᵀ k̃_r)/α a Lyapunov function,
    /// with k̃ = δk_I − Δ, k̃_r = δk_r,I the integral parts against the ideal
    /// adjustments δk* = Δ, δk_r* = 0:
    /// V̇ = −x_eᵀ Q x_e − 2β |y_e|² (|x|² + |r|²) (the β terms of eqs 9.41 and 9.42
    /// only add dissipation). Integrated with RK4 (plant, model, integrals and
    /// the dissipated energy together), V never rises, V + dissipated stays
    /// V(0), and the model-following error decays.
    fn check_lyapunov_decrease(alpha: f64, beta: f64) {
        const N: usize = 2 * STATES + INPUTS * (STATES + REFERENCES) + 1;
        let d = MracDesign::new(&MracConfig::thesis(), &robots::thesis()).unwrap();
        let law = MracLaw::new(&d, alpha, beta);
        let b = SMatrix::<f64, STATES, INPUTS>::from_fn(|r, c| d.linear.b[(r, c)]);
        let a_l = StateMatrix::from_fn(|r, c| d.linear.a[(r, c)]);
        // The arm is 40 % weaker in feedback than designed and has a spring on the angles.
        let mut mismatch = d.k * 0.4;
        for j in 0..INPUTS {
            mismatch[(j, 7 + j)] += 3.0;
        }
        let a = a_l + b * mismatch;
        let q = StateMatrix::from_diagonal(&StateVector::from_column_slice(&THESIS_LYAPUNOV_WEIGHTS));
        let reference = |t: f64| {
            let (amplitude, omega) = ([0.3, 0.2, 0.25], [1.3, 2.1, 0.7]);
            ReferenceVector::from_fn(|i, _| {
                let j = i % 3;
                if i < 3 {
                    amplitude[j] * omega[j] * (omega[j] * t).cos()
                } else {
                    amplitude[j] * (omega[j] * t).sin()
                }
            })
        };
        let unpack = |z: &SVector<f64, N>| {
            let x = StateVector::from_fn(|i, _| z[i]);
            let x_m = StateVector::from_fn(|i, _| z[STATES + i]);
            let dk = StateGain::from_column_slice(&z.as_slice()[2 * STATES..2 * STATES + INPUTS * STATES]);
            let start = 2 * STATES + INPUTS * STATES;
            let dkr = ReferenceGain::from_column_slice(&z.as_slice()[start..start + INPUTS * REFERENCES]);
            (x, x_m, dk, dkr)
        };
        let rate = |t: f64, z: &SVector<f64, N>| {
            let (x, x_m, dk, dkr) = unpack(z);
            let r = reference(t);
            let (gx, gr) = law.directions(&x, &x_m, &r);
            let u = law.control(&x, &x_m, &r, &dk, &dkr);
            let x_e = x_m - x;
            let y_e = law.output_error(&x, &x_m);
            let mut dz = SVector::<f64, N>::zeros();
            let gains = 2 * STATES;
            let reference_gains = gains + INPUTS * STATES;
            dz.fixed_rows_mut::<STATES>(0).copy_from(&(a * x + b * u));
            dz.fixed_rows_mut::<STATES>(STATES)
                .copy_from(&(d.a_m * x_m + d.b_m * r));
            dz.as_mut_slice()[gains..reference_gains].copy_from_slice((gx * alpha).as_slice());
            dz.as_mut_slice()[reference_gains..N - 1].copy_from_slice((gr * alpha).as_slice());
            dz[N - 1] =
                x_e.dot(&(q * x_e)) + 2.0 * beta * y_e.norm_squared() * (x.norm_squared() + r.norm_squared());
            dz
        };
        let lyapunov = |z: &SVector<f64, N>| {
            let (x, x_m, dk, dkr) = unpack(z);
            let x_e = x_m - x;
            let k_tilde = dk - mismatch;
            (x_e.transpose() * d.p * x_e)[(0, 0)] + (k_tilde.norm_squared() + dkr.norm_squared()) / alpha
        };
        // Start on the model with unadapted gains.
        let mut z = SVector::<f64, N>::zeros();
        let (h, steps) = (1e-3, 40_000);
        let v0 = lyapunov(&z);
        let mut v = v0;
        let mut peak_error: f64 = 0.0;
        let mut late_error: f64 = 0.0;
        for n in 0..steps {
            let t = n as f64 * h;
            let k1 = rate(t, &z);
            let k2 = rate(t + h / 2.0, &(z + k1 * (h / 2.0)));
            let k3 = rate(t + h / 2.0, &(z + k2 * (h / 2.0)));
            let k4 = rate(t + h, &(z + k3 * h));
            z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            let next = lyapunov(&z);
            assert!(next <= v + 1e-12 * v0, "V rose at t = {t}: {v} → {next}");
            v = next;
            let (x, x_m, _, _) = unpack(&z);
            let error = (x_m - x).norm();
            peak_error = peak_error.max(error);
            if n >= steps - 5000 {
                late_error = late_error.max(error);
            }
        }
        // Dissipation identity: V(T) + ∫ (x_eᵀ Q x_e + 2β |y_e|² (|x|² + |r|²)) dt = V(0).
        let dissipated = z[N - 1];
        approx::assert_relative_eq!(v + dissipated, v0, max_relative = 1e-8);
        assert!(dissipated > 0.01 * v0, "{dissipated} of {v0}");
        assert!(
            late_error < 0.05 * peak_error,
            "late {late_error}, peak {peak_error}"
        );
    }

    /// The pure-integral law of eqs 9.39 and 9.40 (β = 0).
    #[test]
    fn integral_adaptation_makes_the_lyapunov_function_decrease() {
        check_lyapunov_decrease(200.0, 0.0);
    }

    /// With the proportional terms of eqs 9.41 and 9.42 at the thesis' ratio β = α/10.
    #[test]
    fn proportional_terms_only_add_dissipation() {
        check_lyapunov_decrease(200.0, 20.0);
    }
}
