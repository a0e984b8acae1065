//! cos x for the real-time loop: a table of cos and sin at multiples of
//! 1/64 rad and the angle-addition formula with the remainder's Taylor
//! series, cos(a + d) = cos a (1 − d²/2 + d⁴/24) − sin a (d − d³/6 + d⁵/120),
//! |d| ≤ 1/128. The truncation error is below d⁶/720 ≈ 4e-16, so the result
//! agrees with the system libm's cos to a few units in the last place, in a
//! quarter of its instructions and without its call (the gravity
//! compensation of every controller evaluates two cosines per sample).

use std::sync::LazyLock;

/// Table spacing: 1/64 rad (a power of two, so a + d splits x exactly).
const POINTS_PER_RAD: f64 = 64.0;
/// The table covers |x| ≤ 4 rad (joint angles and their sums); beyond, libm.
const HALF_RANGE_RAD: f64 = 4.0;
const CENTRE: usize = (HALF_RANGE_RAD * POINTS_PER_RAD) as usize;
/// 1.5·2⁵²: adding it to |y| < 2⁵¹ rounds y to the nearest integer, which
/// then sits in the low bits of the sum's representation.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// cos and sin at k/64 rad, k = −256…256.
#[derive(Debug, PartialEq)]
pub(crate) struct CosineTable {
    cos_sin: Vec<[f64; 2]>,
}

static SHARED: LazyLock<CosineTable> = LazyLock::new(|| CosineTable {
    cos_sin: (0..=2 * CENTRE)
        .map(|k| {
            let a = (k as f64 - CENTRE as f64) / POINTS_PER_RAD;
            [a.cos(), a.sin()]
        })
        .collect(),
});

impl CosineTable {
    /// The process-wide table (8 KB, built on first use).
    pub(crate) fn shared() -> &'static CosineTable {
        &SHARED
    }

    /// cos x (x in rad).
    #[inline(always)]
    pub(crate) fn cos(&self, x: f64) -> f64 {
        // NaN and |x| ≥ 4 go to libm.
        if x.abs().partial_cmp(&HALF_RANGE_RAD) != Some(std::cmp::Ordering::Less) {
            return x.cos();
        }
        // x = a + d, a = n/64 the nearest table point, |d| ≤ 1/128 (n ∈ [−256, 256]).
        let rounded = x * POINTS_PER_RAD + ROUNDER;
        let n = rounded - ROUNDER;
        let d = x - n / POINTS_PER_RAD;
        let k = (rounded.to_bits().wrapping_sub(ROUNDER.to_bits()) as i64 + CENTRE as i64) as usize;
        let d2 = d * d;
        let [cos_a, sin_a] = self.cos_sin[k];
        let cos_d = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0));
        let sin_d = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)));
        cos_a * cos_d - sin_a * sin_d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the system libm over the table's range, at the table's points
    /// and half-way between them, and beyond it.
    #[test]
    fn agrees_with_libm() {
        let table = CosineTable::shared();
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -4.2 + 8.4 * i as f64 / 200_000.0;
            worst = worst.max((table.cos(x) - x.cos()).abs());
        }
        for k in -256..256 {
            let midway = (k as f64 + 0.5) / POINTS_PER_RAD;
            worst = worst.max((table.cos(midway) - midway.cos()).abs());
            worst =
                worst.max((table.cos(k as f64 / POINTS_PER_RAD) - (k as f64 / POINTS_PER_RAD).cos()).abs());
        }
        // A few units in the last place of numbers up to 1 (ε = 2.2e-16).
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        assert_eq!(table.cos(10.0), 10f64.cos());
        assert!(table.cos(f64::NAN).is_nan());
    }
}
