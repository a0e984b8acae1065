//! Discrete filters shared by the controllers.

/// The filtered differentiator s/(τs + 1) of eq 7.2, discretised exactly for a
/// zero-order-held input: x⁺ = a x + (1 − a) e with a = exp(−T/τ) is the
/// first-order lag 1/(τs + 1), and the output (e − x)/τ equals s/(τs + 1) e.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredDerivative {
    time_constant_s: f64,
    pole: f64,
    lagged: f64,
}

impl FilteredDerivative {
    pub fn new(time_constant_s: f64, sample_period_s: f64) -> Self {
        FilteredDerivative {
            time_constant_s,
            pole: (-sample_period_s / time_constant_s).exp(),
            lagged: 0.0,
        }
    }

    /// Starts from a constant input (zero derivative, no kick).
    pub fn reset(&mut self, input: f64) {
        self.lagged = input;
    }

    /// Filtered derivative of the input at this sample (input units per second).
    pub fn update(&mut self, input: f64) -> f64 {
        let output = (input - self.lagged) / self.time_constant_s;
        self.lagged = self.pole * self.lagged + (1.0 - self.pole) * input;
        output
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a ramp of slope v the output settles at v (exact for the ZOH lag).
    #[test]
    fn ramp_gives_its_slope() {
        let (tau, dt, v) = (0.01, 2e-4, 0.37);
        let mut f = FilteredDerivative::new(tau, dt);
        f.reset(0.0);
        let mut out = 0.0;
        for k in 0..2000 {
            out = f.update(v * k as f64 * dt);
        }
        // The sampled lag trails the ramp by v·dt/(1 − a) in steady state, exactly.
        let a: f64 = (-dt / tau).exp();
        approx::assert_abs_diff_eq!(out, v * dt / ((1.0 - a) * tau), epsilon = 1e-12);
        approx::assert_abs_diff_eq!(out, v, epsilon = 0.02 * v);
    }

    /// A unit step gives 1/τ at once, decaying as e^(−t/τ) sample by sample.
    #[test]
    fn step_response_decays_with_the_time_constant() {
        let (tau, dt) = (0.01, 1e-3);
        let mut f = FilteredDerivative::new(tau, dt);
        f.reset(0.0);
        for k in 0..20 {
            let y = f.update(1.0);
            approx::assert_abs_diff_eq!(y, (-(k as f64) * dt / tau).exp() / tau, epsilon = 1e-10);
        }
    }
}
