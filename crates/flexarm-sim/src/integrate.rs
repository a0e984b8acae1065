//! Explicit integrators for x' = f(t, x) on states sized at construction
//! (slices; the stages live in the integrator, nothing is allocated per step): classical RK4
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

/// The right-hand side x' = f(t, x), written into its third argument.
pub trait RightHandSide: FnMut(f64, &[f64], &mut [f64]) {}
impl<F: FnMut(f64, &[f64], &mut [f64])> RightHandSide for F {}

/// Classical Runge-Kutta at the step the caller gives, with its stages.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Rk4 {
    /// Stages for states of `n` components.
    pub fn new(n: usize) -> Self {
        Rk4 {
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            stage: vec![0.0; n],
        }
    }

    /// One step of size `h` from `x` into `out`, given k1 = f(t, x) (the
    /// caller has it already when it checked events at `t`).
    pub fn step(
        &mut self,
        f: &mut impl RightHandSide,
        t: f64,
        x: &[f64],
        k1: &[f64],
        h: f64,
        out: &mut [f64],
    ) {
        axpy(x, 0.5 * h, k1, &mut self.stage);
        f(t + 0.5 * h, &self.stage, &mut self.k2);
        axpy(x, 0.5 * h, &self.k2, &mut self.stage);
        f(t + 0.5 * h, &self.stage, &mut self.k3);
        axpy(x, h, &self.k3, &mut self.stage);
        f(t + h, &self.stage, &mut self.k4);
        for i in 0..x.len() {
            out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
    }
}

fn axpy(x: &[f64], a: f64, y: &[f64], out: &mut [f64]) {
    for i in 0..x.len() {
        out[i] = x[i] + a * y[i];
    }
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
    /// The seven stages and the stage argument, for states of one size.
    k: [Vec<f64>; 7],
    stage: Vec<f64>,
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
    /// A stepper for states of `n` components.
    pub fn new(tolerances: Tolerances, n: usize) -> Self {
        DormandPrince {
            tolerances,
            step_s: 1e-4,
            previous_error: 1e-4,
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
        }
    }

    /// Takes one accepted step from (t, x) towards `t_end` (never past it),
    /// writes the new state into `x_new` and returns the new time. `k1` is f(t, x).
    pub fn step(
        &mut self,
        f: &mut impl RightHandSide,
        t: f64,
        x: &[f64],
        k1: &[f64],
        t_end: f64,
        x_new: &mut [f64],
    ) -> Result<f64, IntegrationError> {
        let tol = self.tolerances;
        let n = x.len();
        loop {
            let remaining = t_end - t;
            let h = self.step_s.min(tol.max_step_s).min(remaining);
            let k = &mut self.k;
            k[0].copy_from_slice(k1);
            for s in 1..7 {
                for i in 0..n {
                    self.stage[i] = x[i] + h * (0..s).map(|j| A[s][j] * k[j][i]).sum::<f64>();
                }
                f(t + C[s] * h, &self.stage, &mut k[s]);
            }
            // The 7th stage is evaluated at the 5th-order solution itself.
            for i in 0..n {
                x_new[i] = x[i] + h * (0..6).map(|j| A[6][j] * k[j][i]).sum::<f64>();
            }
            let mut sum = 0.0;
            for i in 0..n {
                let err = h * (0..7).map(|j| E[j] * k[j][i]).sum::<f64>();
                let scale = tol.absolute + tol.relative * x[i].abs().max(x_new[i].abs());
                sum += (err / scale).powi(2);
            }
            let error = (sum / n as f64).sqrt();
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
                return Ok(if h == remaining { t_end } else { t + h });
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
    fn oscillator(omega: f64) -> impl FnMut(f64, &[f64], &mut [f64]) {
        move |_, x, dx| {
            dx[0] = x[1];
            dx[1] = -omega * omega * x[0];
        }
    }

    fn rk4_error(h: f64) -> f64 {
        // ωt = 5 rad at the end, away from a node of the phase error.
        let omega = 5.0;
        let mut f = oscillator(omega);
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let (mut k1, mut next) = ([0.0; 2], [0.0; 2]);
        let mut rk4 = Rk4::new(2);
        let n = (1.0 / h).round() as usize;
        for _ in 0..n {
            f(t, &x, &mut k1);
            rk4.step(&mut f, t, &x, &k1, h, &mut next);
            x = next;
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
        let tolerances = Tolerances {
            relative: 1e-10,
            absolute: 1e-12,
            ..Default::default()
        };
        let mut dp = DormandPrince::new(tolerances, 2);
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let (mut k1, mut next) = ([0.0; 2], [0.0; 2]);
        let mut steps = 0;
        while t < 2.0 {
            f(t, &x, &mut k1);
            t = dp.step(&mut f, t, &x, &k1, 2.0, &mut next).unwrap();
            x = next;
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
        let mut f = |_: f64, x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0];
        let mut dp = DormandPrince::new(Tolerances::default(), 1);
        let (mut t, mut x) = (0.0, [1.0]);
        let (mut k1, mut next) = ([0.0], [0.0]);
        // x' = x² from 1 blows up at t = 1.
        let result = loop {
            f(t, &x, &mut k1);
            match dp.step(&mut f, t, &x, &k1, 2.0, &mut next) {
                Ok(tn) => (t, x) = (tn, next),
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
