//! One run-time switch to the CPU's wider vector units for a whole
//! controller sample, so that its small fixed-size loops (the gain blend,
//! u = −K x, the deflection map) are compiled four-wide where the CPU has
//! AVX2 and two-wide (SSE2, the x86-64 baseline) elsewhere. No FMA is
//! enabled and Rust never contracts a multiply and an add on its own, so both
//! paths give the same bits.

use crate::control::{JointReference, Measurement};

/// A controller's sample, for [`widest`]. Implementations mark `sample`
/// `#[inline(always)]`, so that its whole body is compiled inside the wide
/// variant (a closure or a function pointer would stay a separate baseline
/// function: the inliner sees it only after it has grown large).
pub(crate) trait Sample {
    fn sample(&mut self, measurement: &Measurement, reference: &JointReference) -> [f64; 3];
}

/// `controller.sample(…)`, compiled with AVX2 when the CPU has it (checked
/// once per call: a cached flag, a load and a branch).
#[inline(always)]
pub(crate) fn widest<S: Sample>(
    controller: &mut S,
    measurement: &Measurement,
    reference: &JointReference,
) -> [f64; 3] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { with_avx2(controller, measurement, reference) };
    }
    controller.sample(measurement, reference)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn with_avx2<S: Sample>(
    controller: &mut S,
    measurement: &Measurement,
    reference: &JointReference,
) -> [f64; 3] {
    controller.sample(measurement, reference)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Weighted sums of the measurement, the kind of loop the controllers run.
    struct Sums {
        weights: [[f64; 7]; 3],
    }

    impl Sample for Sums {
        #[inline(always)]
        fn sample(&mut self, m: &Measurement, r: &JointReference) -> [f64; 3] {
            let x = [
                m.joint_angles_rad[0],
                m.joint_angles_rad[1],
                m.joint_angles_rad[2] - r.angles_rad[2],
                m.tip_accelerations_m_s2[0],
                m.tip_accelerations_m_s2[1],
                m.tip_accelerations_m_s2[2],
                m.tip_accelerations_m_s2[3],
            ];
            std::array::from_fn(|j| (0..7).fold(0.0, |acc, c| acc + self.weights[j][c] * x[c]))
        }
    }

    /// Whichever path runs, the result is the portable one, bit for bit.
    #[test]
    fn wide_path_gives_the_portable_bits() {
        let mut sums = Sums {
            weights: std::array::from_fn(|j| std::array::from_fn(|c| ((j * 7 + c) as f64 * 0.37).sin())),
        };
        let m = Measurement {
            time_s: 0.0,
            joint_angles_rad: [0.1, -0.7, 1.3],
            tip_accelerations_m_s2: [0.31, -2.2, 9.81, 1.0 / 3.0],
        };
        let r = JointReference {
            angles_rad: [0.0, 0.0, 0.2],
            ..Default::default()
        };
        let portable = sums.sample(&m, &r);
        assert_eq!(
            widest(&mut sums, &m, &r).map(f64::to_bits),
            portable.map(f64::to_bits)
        );
    }
}
