//! Summary statistics over repeated runs and the test the thesis' operator
//! program offered for comparing two controllers on a measure (§11.2):
//! Welch's unequal-variance t-test.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Mean and sample standard deviation (n − 1) of the finite values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    pub mean: f64,
    pub std: f64,
    /// How many values entered (non-finite ones, e.g. "never settled", are left out).
    pub n: usize,
}

impl MeanStd {
    /// `None` when no value is finite.
    pub fn of(values: &[f64]) -> Option<Self> {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let n = finite.len();
        if n == 0 {
            return None;
        }
        let mean = finite.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(MeanStd { mean, std, n })
    }
}

/// Welch's t-test of equal means.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchTest {
    /// (mean_a − mean_b) / sqrt(s_a²/n_a + s_b²/n_b).
    pub t: f64,
    /// Welch-Satterthwaite degrees of freedom.
    pub degrees_of_freedom: f64,
    /// Two-sided p-value.
    pub p_value: f64,
}

/// `None` with fewer than two finite samples on a side, or when neither side
/// varies (the statistic is undefined; equal or unequal means are then exact).
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<WelchTest> {
    let (sa, sb) = (MeanStd::of(a)?, MeanStd::of(b)?);
    if sa.n < 2 || sb.n < 2 {
        return None;
    }
    let (va, vb) = (sa.std.powi(2) / sa.n as f64, sb.std.powi(2) / sb.n as f64);
    if va + vb == 0.0 {
        return None;
    }
    let t = (sa.mean - sb.mean) / (va + vb).sqrt();
    let dof = (va + vb).powi(2) / (va.powi(2) / (sa.n - 1) as f64 + vb.powi(2) / (sb.n - 1) as f64);
    let distribution = StudentsT::new(0.0, 1.0, dof).ok()?;
    Some(WelchTest {
        t,
        degrees_of_freedom: dof,
        p_value: 2.0 * distribution.cdf(-t.abs()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_standard_deviation() {
        let s = MeanStd::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0, f64::NAN]).unwrap();
        assert_eq!((s.mean, s.n), (5.0, 8));
        approx::assert_abs_diff_eq!(s.std, (32.0f64 / 7.0).sqrt(), epsilon = 1e-15);
        assert!(MeanStd::of(&[f64::INFINITY]).is_none());
    }

    /// Equal sizes and variances: Welch's t is Student's t with 2n − 2
    /// degrees of freedom; the classic table value t(0.975, 8) = 2.306 gives p = 0.05.
    #[test]
    fn welch_matches_the_t_table() {
        // a − b = d shifts the means; both samples have variance 2.5 (n = 5).
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let d = 2.306004 * (2.0 * 2.5 / 5.0f64).sqrt();
        let b: Vec<f64> = a.iter().map(|x| x - d).collect();
        let w = welch_t_test(&a, &b).unwrap();
        approx::assert_abs_diff_eq!(w.degrees_of_freedom, 8.0, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(w.t, 2.306004, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(w.p_value, 0.05, epsilon = 1e-6);
    }

    /// Unequal variances: the Welch-Satterthwaite degrees of freedom by hand.
    #[test]
    fn welch_degrees_of_freedom_follow_satterthwaite() {
        let a = [10.0, 12.0, 14.0];
        let b = [1.0, 1.5, 2.0, 2.5];
        let w = welch_t_test(&a, &b).unwrap();
        let (va, vb): (f64, f64) = (4.0 / 3.0, (5.0 / 12.0) / 4.0);
        approx::assert_abs_diff_eq!(w.t, (12.0 - 1.75) / (va + vb).sqrt(), epsilon = 1e-12);
        let dof = (va + vb).powi(2) / (va * va / 2.0 + vb * vb / 3.0);
        approx::assert_abs_diff_eq!(w.degrees_of_freedom, dof, epsilon = 1e-12);
        assert!(w.p_value > 0.0 && w.p_value < 0.01);
        assert!(welch_t_test(&[1.0, 1.0], &[2.0, 2.0]).is_none());
    }
}
