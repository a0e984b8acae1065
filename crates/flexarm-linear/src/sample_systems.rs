//! Seeded random systems shaped like a flexible arm's linear model, for tests,
//! benches and examples (the solvers' test cases and the SciPy comparison's
//! construction).

use crate::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A stable `n_states`-state (even), `n_inputs`-input system like a flexible arm's modal
/// model: block-diagonal 2×2 modes with ζ ∈ [0.5 %, 2 %] and f = ω/2π ∈ [1, 50] Hz
/// (log-uniform), put through a random similarity transform I + 0.3·U(−1, 1); B has
/// U(−1, 1) entries (generically controllable).
///
/// With `physical == false` each mode is in normalised modal coordinates (ω q, q̇):
/// [[−ζω, ω_d], [−ω_d, −ζω]], ω_d = ω √(1 − ζ²), so ‖A‖ ≈ ω. With `physical == true` it
/// is in position/velocity coordinates (q, q̇): [[0, 1], [−ω², −2ζω]], ‖A‖ ≈ ω² ≈ 10⁵,
/// the badly scaled form a model straight from the equations of motion has.
pub fn flexible_arm_with(n_states: usize, n_inputs: usize, seed: u64, physical: bool) -> (Mat, Mat) {
    assert!(n_states.is_multiple_of(2));
    let mut rng = StdRng::seed_from_u64(seed);
    let mut modal = Mat::zeros(n_states, n_states);
    for mode in 0..n_states / 2 {
        let f_hz: f64 = (rng.random_range(0.0..1.0) * 50f64.ln()).exp();
        let zeta: f64 = rng.random_range(0.005..0.02);
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let i = 2 * mode;
        if physical {
            modal[(i, i + 1)] = 1.0;
            modal[(i + 1, i)] = -w * w;
            modal[(i + 1, i + 1)] = -2.0 * zeta * w;
        } else {
            let wd = w * (1.0 - zeta * zeta).sqrt();
            modal[(i, i)] = -zeta * w;
            modal[(i, i + 1)] = wd;
            modal[(i + 1, i)] = -wd;
            modal[(i + 1, i + 1)] = -zeta * w;
        }
    }
    let t = Mat::identity(n_states, n_states)
        + Mat::from_fn(n_states, n_states, |_, _| 0.3 * rng.random_range(-1.0..1.0));
    let t_inv = t.clone().try_inverse().expect("similarity transform invertible");
    let a = &t * modal * t_inv;
    let b = Mat::from_fn(n_states, n_inputs, |_, _| rng.random_range(-1.0..1.0));
    (a, b)
}

/// [`flexible_arm_with`] in normalised modal coordinates.
pub fn flexible_arm(n_states: usize, n_inputs: usize, seed: u64) -> (Mat, Mat) {
    flexible_arm_with(n_states, n_inputs, seed, false)
}
