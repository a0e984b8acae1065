//! Explicit integrators for x' = f(t, x) on fixed-size states: classical RK4
//! at a fixed step and Dormand-Prince 5(4) with PI step-size control
//! (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4-5). Both are restarted
//! by the caller at every discontinuity (a new held input, a friction event),
//! which is why they keep no history beyond the step size.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegrationError {
    #[error("step size fell below {min_step_s:e} s at t = {} s (stiff or diverging system)", time_text(*time_s))]
    StepTooSmall { time_s: f64, min_step_s: f64 },
    #[error("the state became non-finite at t = {} s", time_text(*time_s))]
    NonFinite { time_s: f64 },
    #[error(
        "more than {limit:e} integrator steps by t = {time_s} s (the limit of one run; \
         a looser tolerance or a shorter run stays under it)"
    )]
    TooManySteps { time_s: f64, limit: f64 },
    #[error(
        "the time step no longer advances the clock at t = {time_s} s (a step too small for the run's length)"
    )]
    NoProgress { time_s: f64 },
}

/// A simulated time as a reader wants it: rounded to the nanosecond (time
/// accumulated in steps of 0.1 s reads 0.3, not 0.30000000000000004).
fn time_text(t: f64) -> String {
    if t.abs() < 1e6 {
        format!("{}", (t * 1e9).round() / 1e9)
    } else {
        format!("{t:e}")
    }
}

/// One classical Runge-Kutta step of size `h` from `x`, given k1 = f(t, x)
/// (the caller has it already when it checked events at `t`).
pub fn rk4_step<const N: usize>(
    f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
    t: f64,
    x: &[f64; N],
    k1: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k2 = f(t + 0.5 * h, &axpy(x, 0.5 * h, k1));
    let k3 = f(t + 0.5 * h, &axpy(x, 0.5 * h, &k2));
    let k4 = f(t + h, &axpy(x, h, &k3));
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

fn axpy<const N: usize>(x: &[f64; N], a: f64, y: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| x[i] + a * y[i])
}

/// Tolerances and limits of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tolerances {
    pub relative: f64,
    pub absolute: f64,
    pub max_step_s: f64,
    pub min_step_s: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            relative: 1e-8,
            absolute: 1e-10,
            max_step_s: 1e-2,
            min_step_s: 1e-12,
        }
    }
}

/// Dormand-Prince 5(4) stepper; keeps the step size between calls.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    pub tolerances: Tolerances,
    step_s: f64,
    previous_error: f64,
}

// Butcher tableau of DOPRI5.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Difference of the 5th- and 4th-order weights: the local error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl DormandPrince {
    pub fn new(tolerances: Tolerances) -> Self {
        DormandPrince {
            tolerances,
            step_s: 1e-4,
            previous_error: 1e-4,
        }
    }

    /// Takes one accepted step from (t, x) towards `t_end` (never past it) and
    /// returns the new time and state. `k1` is f(t, x).
    pub fn step<const N: usize>(
        &mut self,
        f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
        t: f64,
        x: &[f64; N],
        k1: &[f64; N],
        t_end: f64,
    ) -> Result<(f64, [f64; N]), IntegrationError> {
        let tol = self.tolerances;
        loop {
            let remaining = t_end - t;
            let h = self.step_s.min(tol.max_step_s).min(remaining);
            let mut k = [[0.0; N]; 7];
            k[0] = *k1;
            for s in 1..7 {
                let stage: [f64; N] =
                    std::array::from_fn(|i| x[i] + h * (0..s).map(|j| A[s][j] * k[j][i]).sum::<f64>());
                k[s] = f(t + C[s] * h, &stage);
            }
            // The 7th stage is evaluated at the 5th-order solution itself.
            let x_new: [f64; N] =
                std::array::from_fn(|i| x[i] + h * (0..6).map(|j| A[6][j] * k[j][i]).sum::<f64>());
            let mut sum = 0.0;
            for i in 0..N {
                let err = h * (0..7).map(|j| E[j] * k[j][i]).sum::<f64>();
                let scale = tol.absolute + tol.relative * x[i].abs().max(x_new[i].abs());
                sum += (err / scale).powi(2);
            }
            let error = (sum / N as f64).sqrt();
            if !error.is_finite() {
                return Err(IntegrationError::NonFinite { time_s: t });
            }
            // PI controller (Hairer's DOPRI5: α = 0.17, β = 0.04, safety 0.9).
            let factor = if error == 0.0 {
                5.0
            } else {
                (0.9 * error.powf(-0.17) * self.previous_error.powf(0.04)).clamp(0.2, 5.0)
            };
            if error <= 1.0 {
                self.previous_error = error.max(1e-4);
                // Do not let a short final step (to reach t_end) shrink the next one.
                if h < remaining || h >= self.step_s {
                    self.step_s = h * factor;
                }
                let t_new = if h == remaining { t_end } else { t + h };
                return Ok((t_new, x_new));
            }
            self.step_s = h * factor.min(1.0);
            if self.step_s < tol.min_step_s {
                return Err(IntegrationError::StepTooSmall {
                    time_s: t,
                    min_step_s: tol.min_step_s,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Times in errors are rounded: no `0.30000000000000004 s`.
    #[test]
    fn error_times_are_rounded() {
        let err = IntegrationError::NonFinite { time_s: 0.1 + 0.2 };
        assert_eq!(err.to_string(), "the state became non-finite at t = 0.3 s");
        let err = IntegrationError::StepTooSmall {
            time_s: 3.0 * 0.1,
            min_step_s: 1e-12,
        };
        assert!(err.to_string().contains(" at t = 0.3 s "), "{err}");
    }

    /// Harmonic oscillator x'' = −ω² x, exact solution cos(ωt).
    fn oscillator(omega: f64) -> impl FnMut(f64, &[f64; 2]) -> [f64; 2] {
        move |_, x| [x[1], -omega * omega * x[0]]
    }

    fn rk4_error(h: f64) -> f64 {
        // ωt = 5 rad at the end, away from a node of the phase error.
        let omega = 5.0;
        let mut f = oscillator(omega);
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let n = (1.0 / h).round() as usize;
        for _ in 0..n {
            let k1 = f(t, &x);
            x = rk4_step(&mut f, t, &x, &k1, h);
            t += h;
        }
        (x[0] - (omega * t).cos()).abs()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let ratio = rk4_error(1e-2) / rk4_error(5e-3);
        assert!((ratio - 16.0).abs() < 0.5, "error ratio {ratio}");
    }

    #[test]
    fn dormand_prince_meets_its_tolerance_on_the_oscillator() {
        let omega = 2.0 * std::f64::consts::PI * 3.0;
        let mut f = oscillator(omega);
        let mut dp = DormandPrince::new(Tolerances {
            relative: 1e-10,
            absolute: 1e-12,
            ..Default::default()
        });
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let mut steps = 0;
        while t < 2.0 {
            let k1 = f(t, &x);
            (t, x) = dp.step(&mut f, t, &x, &k1, 2.0).unwrap();
            steps += 1;
        }
        assert_eq!(t, 2.0);
        assert!(
            (x[0] - (omega * 2.0).cos()).abs() < 1e-8,
            "{}",
            x[0] - (omega * 2.0).cos()
        );
        assert!((x[1] + omega * (omega * 2.0).sin()).abs() < 1e-8 * omega);
        assert!(steps < 3000, "{steps} steps");
    }

    #[test]
    fn dormand_prince_reports_a_blow_up() {
        let mut f = |_: f64, x: &[f64; 1]| [x[0] * x[0]];
        let mut dp = DormandPrince::new(Tolerances::default());
        let (mut t, mut x) = (0.0, [1.0]);
        // x' = x² from 1 blows up at t = 1.
        let result = loop {
            let k1 = f(t, &x);
            match dp.step(&mut f, t, &x, &k1, 2.0) {
                Ok((tn, xn)) => (t, x) = (tn, xn),
                Err(e) => break e,
            }
            if t >= 2.0 {
                panic!("integrated through a singularity");
            }
        };
        assert!(matches!(
            result,
            IntegrationError::StepTooSmall { .. } | IntegrationError::NonFinite { .. }
        ));
        assert!((t - 1.0).abs() < 1e-6, "stopped at t = {t}, {result:?}");
    }
}
