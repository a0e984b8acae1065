//! Linear time-invariant systems in state-space form,
//! ẋ = A x + B u, y = C x + D u (continuous) or x\[k+1\] = A x\[k\] + B u\[k\],
//! y\[k\] = C x\[k\] + D u\[k\] (discrete, sample time T): poles, stability, frequency,
//! step and impulse responses, zero-order-hold discretisation.
//!
//! flexarm-model linearises the arm into this type; the thesis' analysis of §4.5 (the
//! poles are the eigenvalues of the state matrix) and its frequency responses
//! (eq 7.3) are methods here.

use nalgebra::DMatrix;

use crate::analysis::eigenvalues;
use crate::discretize::{self, check_finite, check_sample_time};
use crate::{Complex, LinearError, Mat};

/// A continuous or discrete LTI system (A, B, C, D).
///
/// Fields are private so that the shapes (A n×n, B n×m, C p×n, D p×m) and the
/// finiteness checked by the constructors always hold.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    a: Mat,
    b: Mat,
    c: Mat,
    d: Mat,
    sample_time_s: Option<f64>,
}

/// Sampled time response: `outputs[j]` is the response to input channel j, a
/// p × points matrix whose column k is y(time_s\[k\]).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeResponse {
    /// Sample instants, from 0 to the duration, in seconds.
    pub time_s: Vec<f64>,
    /// One outputs × points matrix per input channel.
    pub outputs: Vec<Mat>,
}

impl StateSpace {
    /// A continuous system ẋ = A x + B u, y = C x + D u.
    ///
    /// # Errors
    /// [`LinearError::DimensionMismatch`] unless A is n×n, B n×m, C p×n and D p×m;
    /// [`LinearError::InvalidArgument`] if an entry is not finite.
    pub fn new(a: Mat, b: Mat, c: Mat, d: Mat) -> Result<Self, LinearError> {
        Self::build(a, b, c, d, None)
    }

    /// A discrete system x\[k+1\] = A x\[k\] + B u\[k\], y\[k\] = C x\[k\] + D u\[k\] sampled
    /// every `sample_time_s` seconds.
    ///
    /// # Errors
    /// As [`StateSpace::new`], and [`LinearError::InvalidArgument`] if the sample time is
    /// not positive and finite.
    pub fn discrete(a: Mat, b: Mat, c: Mat, d: Mat, sample_time_s: f64) -> Result<Self, LinearError> {
        check_sample_time(sample_time_s)?;
        Self::build(a, b, c, d, Some(sample_time_s))
    }

    fn build(a: Mat, b: Mat, c: Mat, d: Mat, sample_time_s: Option<f64>) -> Result<Self, LinearError> {
        discretize::check_state_input(&a, &b)?;
        let (n, m) = (a.nrows(), b.ncols());
        let p = c.nrows();
        if c.ncols() != n {
            return Err(LinearError::DimensionMismatch {
                what: format!("C has {} columns but A is {n}×{n}", c.ncols()),
            });
        }
        if d.shape() != (p, m) {
            return Err(LinearError::DimensionMismatch {
                what: format!(
                    "D is {}×{} but C has {p} rows and B {m} columns",
                    d.nrows(),
                    d.ncols()
                ),
            });
        }
        for (matrix, name) in [(&a, "A"), (&b, "B"), (&c, "C"), (&d, "D")] {
            check_finite(matrix, name)?;
        }
        Ok(Self {
            a,
            b,
            c,
            d,
            sample_time_s,
        })
    }

    /// State matrix A (n×n).
    #[must_use]
    pub fn a(&self) -> &Mat {
        &self.a
    }

    /// Input matrix B (n×m).
    #[must_use]
    pub fn b(&self) -> &Mat {
        &self.b
    }

    /// Output matrix C (p×n).
    #[must_use]
    pub fn c(&self) -> &Mat {
        &self.c
    }

    /// Feed-through matrix D (p×m).
    #[must_use]
    pub fn d(&self) -> &Mat {
        &self.d
    }

    /// `None` for a continuous system, `Some(T)` in seconds for a discrete one.
    #[must_use]
    pub fn sample_time_s(&self) -> Option<f64> {
        self.sample_time_s
    }

    /// Number of states n.
    #[must_use]
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    #[must_use]
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs p.
    #[must_use]
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// The poles: the eigenvalues of A (thesis §4.5), sorted by real part, then
    /// imaginary part. In s for a continuous system, in z for a discrete one.
    #[must_use]
    pub fn poles(&self) -> Vec<Complex> {
        eigenvalues(&self.a)
    }

    /// Asymptotic stability: every pole has Re s < 0 (continuous) or |z| < 1
    /// (discrete). Marginal poles — the rigid-body modes of an unregulated arm — are
    /// not stable.
    #[must_use]
    pub fn is_stable(&self) -> bool {
        let poles = self.poles();
        match self.sample_time_s {
            None => poles.iter().all(|p| p.re < 0.0),
            Some(_) => poles.iter().all(|p| p.norm() < 1.0),
        }
    }

    /// Frequency response G = C (sI − A)⁻¹ B + D at s = jω (continuous) or at
    /// z = e^{jωT} (discrete), one p×m complex matrix per angular frequency, in rad/s.
    ///
    /// Each frequency costs one complex LU factorisation of sI − A and a solve for B,
    /// never an explicit inverse. At an exact pole (sI − A singular, e.g. ω = 0 with
    /// a rigid-body mode) the gain is infinite and every entry is returned as
    /// +∞ + 0j.
    #[must_use]
    pub fn frequency_response(&self, omegas_rad_s: &[f64]) -> Vec<DMatrix<Complex>> {
        let n = self.states();
        let to_complex = |m: &Mat| m.map(|v| Complex::new(v, 0.0));
        let (a, b, c, d) = (
            to_complex(&self.a),
            to_complex(&self.b),
            to_complex(&self.c),
            to_complex(&self.d),
        );
        omegas_rad_s
            .iter()
            .map(|&omega| {
                let s = match self.sample_time_s {
                    None => Complex::new(0.0, omega),
                    Some(t) => Complex::new(0.0, omega * t).exp(),
                };
                if n == 0 {
                    return d.clone();
                }
                let si_minus_a = DMatrix::<Complex>::from_diagonal_element(n, n, s) - &a;
                match si_minus_a.lu().solve(&b) {
                    Some(x) => &c * x + &d,
                    None => DMatrix::from_element(d.nrows(), d.ncols(), Complex::new(f64::INFINITY, 0.0)),
                }
            })
            .collect()
    }

    /// Zero-order-hold discretisation at `sample_time_s` ([`discretize::c2d`]):
    /// A, B become Ad, Bd; C and D are unchanged.
    ///
    /// # Errors
    /// [`LinearError::InvalidArgument`] if the system is already discrete or the sample
    /// time is not positive and finite.
    pub fn c2d(&self, sample_time_s: f64) -> Result<StateSpace, LinearError> {
        if let Some(t) = self.sample_time_s {
            return Err(LinearError::InvalidArgument {
                reason: format!("c2d needs a continuous system; this one is already discrete (T = {t} s)"),
            });
        }
        let (ad, bd) = discretize::c2d(&self.a, &self.b, sample_time_s)?;
        StateSpace::discrete(ad, bd, self.c.clone(), self.d.clone(), sample_time_s)
    }

    /// Response to a unit step on each input in turn, from rest, at `points` equally
    /// spaced instants 0, h, …, `duration_s` (h = duration/(points − 1)).
    ///
    /// Exact at the sample instants, not an ODE integration: a continuous system is
    /// discretised with [`discretize::c2d`] at the grid step (a step is held
    /// constant, so the zero-order hold is exact) and iterated. y(0) = D.
    ///
    /// A discrete system is only defined at its sample instants, so the grid step
    /// must be a whole number r of sample periods (A is then advanced by A^r per
    /// step, with the held input); choose points = duration/T + 1 for every sample.
    ///
    /// # Errors
    /// [`LinearError::InvalidArgument`] if the duration is not positive and finite,
    /// `points` < 2, or (discrete) the grid step is not a multiple of T.
    pub fn step_response(&self, duration_s: f64, points: usize) -> Result<TimeResponse, LinearError> {
        let (time_s, h) = time_grid(duration_s, points)?;
        let (n, m, p) = (self.states(), self.inputs(), self.outputs());
        // One grid step: x ← Φ x + Γ u.
        let (phi, gamma) = match self.sample_time_s {
            None => discretize::c2d(&self.a, &self.b, h)?,
            Some(t) => {
                let r = samples_per_step(h, t)?;
                // x[k+r] = A^r x[k] + (A^{r−1} + … + I) B u.
                let mut power = Mat::identity(n, n);
                let mut sum = Mat::zeros(n, n);
                for _ in 0..r {
                    sum += &power;
                    power = &self.a * power;
                }
                (power, sum * &self.b)
            }
        };
        let outputs = (0..m)
            .map(|j| {
                let mut y = Mat::zeros(p, points);
                let mut x = nalgebra::DVector::zeros(n);
                let g = gamma.column(j).into_owned();
                for k in 0..points {
                    y.set_column(k, &(&self.c * &x + self.d.column(j)));
                    x = &phi * x + &g;
                }
                y
            })
            .collect();
        Ok(TimeResponse { time_s, outputs })
    }

    /// Response to a unit impulse on each input in turn, from rest, at `points`
    /// equally spaced instants 0, h, …, `duration_s`.
    ///
    /// Continuous: x(t) = e^{At} B, so y(t) = C e^{At} B, evaluated exactly at the
    /// instants by iterating e^{Ah}. The feed-through D δ(t) is a Dirac impulse at
    /// t = 0 with no finite value and is left out (as MATLAB's `impulse` and
    /// python-control's `impulse_response` do).
    ///
    /// Discrete: as MATLAB and python-control, the impulse is the unit-area pulse
    /// u\[0\] = 1/T, so the response approximates the continuous one:
    /// y\[0\] = D/T and y\[k\] = C A^{k−1} B / T. The grid step must be a whole number
    /// of sample periods, as for [`StateSpace::step_response`].
    ///
    /// # Errors
    /// As [`StateSpace::step_response`].
    pub fn impulse_response(&self, duration_s: f64, points: usize) -> Result<TimeResponse, LinearError> {
        let (time_s, h) = time_grid(duration_s, points)?;
        let (n, m, p) = (self.states(), self.inputs(), self.outputs());
        let outputs = match self.sample_time_s {
            None => {
                let phi = discretize::expm(&(&self.a * h));
                (0..m)
                    .map(|j| {
                        let mut y = Mat::zeros(p, points);
                        let mut x = self.b.column(j).into_owned();
                        for k in 0..points {
                            y.set_column(k, &(&self.c * &x));
                            x = &phi * x;
                        }
                        y
                    })
                    .collect()
            }
            Some(t) => {
                let r = samples_per_step(h, t)?;
                let mut a_r = Mat::identity(n, n);
                for _ in 0..r {
                    a_r = &self.a * a_r;
                }
                // A^{r−1}: x[kr] = A^{kr−1} B/T for k ≥ 1.
                let mut a_r1 = Mat::identity(n, n);
                for _ in 1..r {
                    a_r1 = &self.a * a_r1;
                }
                (0..m)
                    .map(|j| {
                        let mut y = Mat::zeros(p, points);
                        y.set_column(0, &(self.d.column(j) / t));
                        let mut x = &a_r1 * self.b.column(j) / t;
                        for k in 1..points {
                            y.set_column(k, &(&self.c * &x));
                            x = &a_r * x;
                        }
                        y
                    })
                    .collect()
            }
        };
        Ok(TimeResponse { time_s, outputs })
    }
}

/// `points` values from `from` to `to` (both included) spaced evenly on a logarithmic
/// scale, for Bode plots: numpy.logspace(log10(from), log10(to), points), but given
/// the end values themselves. The end points are returned exactly.
///
/// # Panics
/// If `from` or `to` is not positive and finite.
#[must_use]
pub fn log_space(from: f64, to: f64, points: usize) -> Vec<f64> {
    assert!(
        from.is_finite() && from > 0.0 && to.is_finite() && to > 0.0,
        "log_space: the end values must be positive and finite, got {from} and {to}"
    );
    match points {
        0 => Vec::new(),
        1 => vec![from],
        _ => {
            let (start, end) = (from.log10(), to.log10());
            let last = points - 1;
            (0..points)
                .map(|i| match i {
                    0 => from,
                    i if i == last => to,
                    i => 10f64.powf(start + (end - start) * i as f64 / last as f64),
                })
                .collect()
        }
    }
}

/// The instants 0, h, …, duration and the step h.
fn time_grid(duration_s: f64, points: usize) -> Result<(Vec<f64>, f64), LinearError> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(LinearError::InvalidArgument {
            reason: format!("the duration must be positive and finite, got {duration_s} s"),
        });
    }
    if points < 2 {
        return Err(LinearError::InvalidArgument {
            reason: format!("a time response needs at least 2 points, got {points}"),
        });
    }
    let last = (points - 1) as f64;
    let h = duration_s / last;
    let time = (0..points)
        .map(|k| if k == points - 1 { duration_s } else { k as f64 * h })
        .collect();
    Ok((time, h))
}

/// The whole number of sample periods `t` in the grid step `h`.
fn samples_per_step(h: f64, t: f64) -> Result<usize, LinearError> {
    let ratio = h / t;
    let r = ratio.round();
    if r >= 1.0 && (ratio - r).abs() <= 1e-9 * r {
        Ok(r as usize)
    } else {
        Err(LinearError::InvalidArgument {
            reason: format!(
                "the grid step {h} s of a discrete system must be a whole number of sample periods ({t} s)"
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn scalar(v: f64) -> Mat {
        Mat::from_element(1, 1, v)
    }

    fn close(x: Complex, y: Complex, tol: f64) -> bool {
        (x - y).norm() <= tol * y.norm().max(1e-300)
    }

    /// m ẍ + c ẋ + k x = f, y = x.
    fn mass_spring_damper(m: f64, c: f64, k: f64) -> StateSpace {
        StateSpace::new(
            Mat::from_row_slice(2, 2, &[0.0, 1.0, -k / m, -c / m]),
            Mat::from_column_slice(2, 1, &[0.0, 1.0 / m]),
            Mat::from_row_slice(1, 2, &[1.0, 0.0]),
            Mat::zeros(1, 1),
        )
        .unwrap()
    }

    /// First-order lag τ ẏ + y = u.
    fn first_order(tau: f64) -> StateSpace {
        StateSpace::new(scalar(-1.0 / tau), scalar(1.0 / tau), scalar(1.0), scalar(0.0)).unwrap()
    }

    #[test]
    fn constructors_validate_shapes_and_values() {
        let sys = mass_spring_damper(1.0, 0.1, 4.0);
        assert_eq!((sys.states(), sys.inputs(), sys.outputs()), (2, 1, 1));
        assert_eq!(sys.sample_time_s(), None);
        let (a, b, c, d) = (sys.a().clone(), sys.b().clone(), sys.c().clone(), sys.d().clone());
        let mismatch =
            |r: Result<StateSpace, LinearError>| matches!(r, Err(LinearError::DimensionMismatch { .. }));
        assert!(mismatch(StateSpace::new(
            Mat::zeros(2, 3),
            b.clone(),
            c.clone(),
            d.clone()
        )));
        assert!(mismatch(StateSpace::new(
            a.clone(),
            Mat::zeros(3, 1),
            c.clone(),
            d.clone()
        )));
        assert!(mismatch(StateSpace::new(
            a.clone(),
            b.clone(),
            Mat::zeros(1, 3),
            d.clone()
        )));
        assert!(mismatch(StateSpace::new(
            a.clone(),
            b.clone(),
            c.clone(),
            Mat::zeros(2, 1)
        )));
        let mut bad = a.clone();
        bad[(1, 1)] = f64::INFINITY;
        assert!(matches!(
            StateSpace::new(bad, b.clone(), c.clone(), d.clone()),
            Err(LinearError::InvalidArgument { .. })
        ));
        assert!(matches!(
            StateSpace::discrete(a.clone(), b.clone(), c.clone(), d.clone(), 0.0),
            Err(LinearError::InvalidArgument { .. })
        ));
        let discrete = StateSpace::discrete(a, b, c, d, 0.01).unwrap();
        assert_eq!(discrete.sample_time_s(), Some(0.01));
        assert!(matches!(
            discrete.c2d(0.01),
            Err(LinearError::InvalidArgument { .. })
        ));
        // A static gain (no states) is a valid system.
        let gain = StateSpace::new(
            Mat::zeros(0, 0),
            Mat::zeros(0, 1),
            Mat::zeros(2, 0),
            Mat::from_element(2, 1, 3.0),
        )
        .unwrap();
        assert!(gain.poles().is_empty() && gain.is_stable());
        assert_eq!(gain.frequency_response(&[1.0])[0][(1, 0)], Complex::new(3.0, 0.0));
        assert_eq!(
            gain.step_response(1.0, 3).unwrap().outputs[0],
            Mat::from_element(2, 3, 3.0)
        );
    }

    #[test]
    fn poles_of_a_companion_matrix_are_the_polynomial_roots() {
        // (s + 3)(s − 0.5)(s² + 0.4s + 16) = s⁴ + 2.9s³ + 15.5s² + 39.4s − 24:
        // roots −3, 0.5, −0.2 ± j√15.96.
        let a = Mat::from_row_slice(
            4,
            4,
            &[
                -2.9, -15.5, -39.4, 24.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
        );
        let sys = StateSpace::new(a, Mat::zeros(4, 1), Mat::zeros(1, 4), Mat::zeros(1, 1)).unwrap();
        let wd = 15.96_f64.sqrt();
        // Distinct real parts, so the sorted order is certain.
        let expected = [
            Complex::new(-3.0, 0.0),
            Complex::new(-0.2, -wd),
            Complex::new(-0.2, wd),
            Complex::new(0.5, 0.0),
        ];
        let poles = sys.poles();
        assert_eq!(poles.len(), 4);
        for (p, e) in poles.iter().zip(&expected) {
            assert!(close(*p, *e, 1e-12), "{p} vs {e}");
        }
        assert!(!sys.is_stable());
    }

    #[test]
    fn stability_continuous_and_discrete() {
        assert!(mass_spring_damper(1.0, 0.1, 4.0).is_stable());
        assert!(!mass_spring_damper(1.0, 0.0, 4.0).is_stable()); // undamped: Re = 0
        let z = |p: f64| StateSpace::discrete(scalar(p), scalar(1.0), scalar(1.0), scalar(0.0), 0.1).unwrap();
        assert!(z(0.99).is_stable() && z(-0.5).is_stable());
        assert!(!z(1.0).is_stable() && !z(-1.01).is_stable());
        // The same stable continuous system stays stable once discretised.
        assert!(mass_spring_damper(2.0, 0.3, 50.0).c2d(0.01).unwrap().is_stable());
    }

    #[test]
    fn frequency_response_of_a_mass_spring_damper() {
        let (m, c, k) = (2.0, 0.3, 50.0);
        let sys = mass_spring_damper(m, c, k);
        let omegas = [0.0, 0.5, 4.9, 5.0, 5.1, 30.0, 1e3];
        let response = sys.frequency_response(&omegas);
        assert_eq!(response.len(), omegas.len());
        for (g, &w) in response.iter().zip(&omegas) {
            assert_eq!(g.shape(), (1, 1));
            let expected = Complex::new(1.0, 0.0) / Complex::new(k - m * w * w, c * w);
            assert!(
                close(g[(0, 0)], expected, 1e-12),
                "ω = {w}: {} vs {expected}",
                g[(0, 0)]
            );
        }
    }

    #[test]
    fn frequency_response_at_a_pole_is_infinite() {
        let integrator = StateSpace::new(scalar(0.0), scalar(1.0), scalar(1.0), scalar(0.0)).unwrap();
        let g = integrator.frequency_response(&[0.0, 2.0]);
        assert!(g[0][(0, 0)].re.is_infinite());
        assert!(close(g[1][(0, 0)], Complex::new(0.0, -0.5), 1e-15));
    }

    #[test]
    fn flexible_arm_transfer_function_of_eq_7_3() {
        // θ/τ = K (s² + Ω²) / (s² (s² + ωn²)) = (K Ω²/ωn²)/s² + K (1 − Ω²/ωn²)/(s² + ωn²):
        // a rigid-body mode and one undamped flexible mode, states [θr, θ̇r, q, q̇],
        // θ = θr + q.
        let (gain, zero, pole) = (3.0, 2.0 * PI * 4.0, 2.0 * PI * 6.5);
        let a = Mat::from_row_slice(
            4,
            4,
            &[
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                -pole * pole,
                0.0,
            ],
        );
        let b = Mat::from_column_slice(
            4,
            1,
            &[
                0.0,
                gain * zero * zero / (pole * pole),
                0.0,
                gain * (1.0 - (zero / pole).powi(2)),
            ],
        );
        let c = Mat::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0]);
        let arm = StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap();

        let formula = |w: f64| {
            let s = Complex::new(0.0, w);
            gain * (s * s + zero * zero) / (s * s * (s * s + pole * pole))
        };
        let omegas = [0.3, 5.0, 20.0, 30.0, 60.0, 200.0];
        for (g, &w) in arm.frequency_response(&omegas).iter().zip(&omegas) {
            assert_relative_eq!(g[(0, 0)].norm(), formula(w).norm(), max_relative = 1e-10);
            assert!(close(g[(0, 0)], formula(w), 1e-10));
        }

        // The anti-resonance: |G| on a fine grid around the zero is smallest at Ω.
        let grid = log_space(zero / 1.5, zero * 1.2, 2001);
        let response = arm.frequency_response(&grid);
        let (i_min, _) = response
            .iter()
            .enumerate()
            .min_by(|x, y| x.1[(0, 0)].norm().total_cmp(&y.1[(0, 0)].norm()))
            .unwrap();
        assert_relative_eq!(grid[i_min], zero, max_relative = 2e-4);
        assert!(arm.frequency_response(&[zero])[0][(0, 0)].norm() < 1e-12);
        // The poles: a double one at 0 and ±jωn.
        let poles = arm.poles();
        assert!(poles.iter().filter(|p| p.norm() < 1e-12).count() == 2);
        assert!(poles.iter().any(|p| close(*p, Complex::new(0.0, pole), 1e-12)));
    }

    #[test]
    fn discrete_frequency_response_of_a_sampled_lag() {
        // ZOH of τẏ + y = u: y/u = (1 − p)/(z − p), p = e^{−T/τ}, at z = e^{jωT}.
        let (tau, t) = (0.05, 0.01);
        let sys = first_order(tau).c2d(t).unwrap();
        let p = (-t / tau).exp();
        for w in [0.0, 1.0, 50.0, 300.0] {
            let z = Complex::new(0.0, w * t).exp();
            let expected = Complex::new(1.0 - p, 0.0) / (z - p);
            assert!(close(sys.frequency_response(&[w])[0][(0, 0)], expected, 1e-12));
        }
    }

    #[test]
    fn log_space_spans_the_decades() {
        let grid = log_space(0.1, 1000.0, 5);
        assert_eq!(grid.len(), 5);
        for (g, e) in grid.iter().zip([0.1, 1.0, 10.0, 100.0, 1000.0]) {
            assert_relative_eq!(*g, e, max_relative = 1e-14);
        }
        assert_eq!((grid[0], grid[4]), (0.1, 1000.0));
        assert_eq!(log_space(2.0, 3.0, 1), vec![2.0]);
        assert!(log_space(2.0, 3.0, 0).is_empty());
        let down = log_space(100.0, 1.0, 3);
        assert_relative_eq!(down[1], 10.0, max_relative = 1e-14);
    }

    #[test]
    fn step_response_of_a_first_order_system() {
        let tau = 0.2;
        let response = first_order(tau).step_response(1.0, 101).unwrap();
        assert_eq!(response.time_s.len(), 101);
        assert_eq!(response.outputs.len(), 1);
        assert_eq!(response.outputs[0].shape(), (1, 101));
        assert_eq!(*response.time_s.last().unwrap(), 1.0);
        for (k, &t) in response.time_s.iter().enumerate() {
            assert_relative_eq!(
                response.outputs[0][(0, k)],
                1.0 - (-t / tau).exp(),
                epsilon = 1e-14
            );
        }
    }

    #[test]
    fn step_response_of_a_two_input_system_with_feedthrough() {
        // y = x + [0, 2] u, ẋ = −x + [1, 3] u: y1 = 1 − e^{−t}, y2 = 3 (1 − e^{−t}) + 2.
        let sys = StateSpace::new(
            scalar(-1.0),
            Mat::from_row_slice(1, 2, &[1.0, 3.0]),
            scalar(1.0),
            Mat::from_row_slice(1, 2, &[0.0, 2.0]),
        )
        .unwrap();
        let response = sys.step_response(2.0, 41).unwrap();
        assert_eq!(response.outputs.len(), 2);
        for (k, &t) in response.time_s.iter().enumerate() {
            let rise = 1.0 - (-t).exp();
            assert_relative_eq!(response.outputs[0][(0, k)], rise, epsilon = 1e-14);
            assert_relative_eq!(response.outputs[1][(0, k)], 3.0 * rise + 2.0, epsilon = 1e-13);
        }
    }

    #[test]
    fn discrete_step_response_sums_the_geometric_series() {
        // x[k+1] = p x[k] + u: y[k] = (1 − p^k)/(1 − p); grid step 2T.
        let p: f64 = 0.8;
        let sys = StateSpace::discrete(scalar(p), scalar(1.0), scalar(1.0), scalar(0.0), 0.1).unwrap();
        let response = sys.step_response(1.0, 6).unwrap();
        for (k, y) in response.outputs[0].iter().enumerate() {
            assert_relative_eq!(*y, (1.0 - p.powi(2 * k as i32)) / (1.0 - p), epsilon = 1e-14);
        }
        assert!(matches!(
            sys.step_response(1.0, 8),
            Err(LinearError::InvalidArgument { .. })
        ));
        assert!(matches!(
            sys.step_response(-1.0, 8),
            Err(LinearError::InvalidArgument { .. })
        ));
        assert!(matches!(
            sys.step_response(1.0, 1),
            Err(LinearError::InvalidArgument { .. })
        ));
    }

    #[test]
    fn impulse_response_of_a_mass_spring_damper() {
        // y(t) = e^{−ζωn t} sin(ωd t) / (m ωd).
        let (m, c, k) = (2.0_f64, 0.3, 50.0);
        let wn = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let response = mass_spring_damper(m, c, k).impulse_response(3.0, 301).unwrap();
        for (k, &t) in response.time_s.iter().enumerate() {
            let expected = (-zeta * wn * t).exp() * (wd * t).sin() / (m * wd);
            assert_relative_eq!(response.outputs[0][(0, k)], expected, epsilon = 1e-13);
        }
    }

    #[test]
    fn discrete_impulse_response_is_a_unit_area_pulse() {
        // x[k+1] = p x[k] + b u, y = c x + d u, u[0] = 1/T: y[0] = d/T, y[k] = c p^{k−1} b/T.
        let (p, b, c, d, t) = (0.5_f64, 2.0, 3.0, 0.25, 0.1);
        let sys = StateSpace::discrete(scalar(p), scalar(b), scalar(c), scalar(d), t).unwrap();
        let every = sys.impulse_response(0.5, 6).unwrap();
        assert_relative_eq!(every.outputs[0][(0, 0)], d / t, max_relative = 1e-15);
        for k in 1..6 {
            assert_relative_eq!(
                every.outputs[0][(0, k)],
                c * p.powi(k as i32 - 1) * b / t,
                max_relative = 1e-14
            );
        }
        let every_other = sys.impulse_response(0.4, 3).unwrap();
        for (k, y) in every_other.outputs[0].iter().enumerate().skip(1) {
            assert_relative_eq!(*y, c * p.powi(2 * k as i32 - 1) * b / t, max_relative = 1e-14);
        }
    }

    #[test]
    fn c2d_keeps_c_and_d_and_matches_the_scalar_formula() {
        let sys = StateSpace::new(scalar(-2.0), scalar(4.0), scalar(0.5), scalar(0.1)).unwrap();
        let d = sys.c2d(0.05).unwrap();
        assert_eq!(d.sample_time_s(), Some(0.05));
        assert_relative_eq!(d.a()[(0, 0)], (-0.1_f64).exp(), max_relative = 1e-15);
        assert_relative_eq!(
            d.b()[(0, 0)],
            -(-0.1_f64).exp_m1() * 4.0 / 2.0,
            max_relative = 1e-14
        );
        assert_eq!((d.c(), d.d()), (sys.c(), sys.d()));
    }
}
