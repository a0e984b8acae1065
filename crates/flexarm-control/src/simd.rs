//! One run-time switch to the CPU's wider vector units for a whole
//! controller sample, and the four-lane values its kernels compute with.
//!
//! `widest` compiles a sample with AVX2 where the CPU has it. The sample's
//! kernels (the gain blend and u = −K x, the deflection map, the rate
//! differentiators, the friction compensation) are written on [`Lanes`],
//! whose AVX variant is explicit 256-bit instructions: the compiler's own
//! vectoriser leaves them scalar, because their data arrive as scalars and
//! are gathered. Elsewhere they run on the portable variant. No FMA is
//! enabled, Rust never contracts a multiply and an add on its own, and
//! [`Lanes::sum`] adds in one fixed order, so every path gives the same bits.
//! Every lane a kernel loads must be defined (pad three-joint data with an
//! explicit zero): an undefined lane may hold a subnormal, whose microcode
//! assist costs more than the whole step.

use crate::{JointReference, ThesisMeasurement};

/// A controller's sample, for [`widest`]. Implementations mark `sample`
/// `#[inline(always)]`, so that its whole body is compiled inside the wide
/// variant (a closure or a function pointer would stay a separate baseline
/// function: the inliner sees it only after it has grown large). `V` is the
/// variant's four-lane type.
pub(crate) trait Sample {
    fn sample<V: Lanes>(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3];
}

/// `controller.sample(…)`, compiled with AVX2 when the CPU has it (checked
/// once per call: a cached flag, a load and a branch).
#[inline(always)]
pub(crate) fn widest<S: Sample>(
    controller: &mut S,
    measurement: &ThesisMeasurement,
    reference: &JointReference,
) -> [f64; 3] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { with_avx2(controller, measurement, reference) };
    }
    controller.sample::<Portable>(measurement, reference)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn with_avx2<S: Sample>(
    controller: &mut S,
    measurement: &ThesisMeasurement,
    reference: &JointReference,
) -> [f64; 3] {
    controller.sample::<avx::Avx>(measurement, reference)
}

/// Four f64 lanes in the registers of the variant being compiled (sealed:
/// the crate's two variants are the only ones).
pub trait Lanes: Copy + sealed::Sealed {
    fn splat(x: f64) -> Self;
    /// The lanes in order.
    fn new(lanes: [f64; 4]) -> Self;
    fn load(lanes: &[f64; 4]) -> Self;
    fn add(self, other: Self) -> Self;
    fn sub(self, other: Self) -> Self;
    fn mul(self, other: Self) -> Self;
    /// (l0 + l2) + (l1 + l3).
    fn sum(self) -> f64;
    fn to_array(self) -> [f64; 4];
    fn abs(self) -> Self;
    /// ±1 with each lane's sign bit (`1.0_f64.copysign(x)`).
    fn sign(self) -> Self;
    /// Lane by lane: `then` where `self ≥ bound`, `otherwise` elsewhere (and where NaN).
    fn select_ge(self, bound: Self, then: Self, otherwise: Self) -> Self;
    /// Lane by lane: `then` where `self ≠ 0`, zero elsewhere.
    fn where_nonzero(self, then: Self) -> Self;
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Portable {}
    #[cfg(target_arch = "x86_64")]
    impl Sealed for super::avx::Avx {}
}

/// [`Lanes`] as a plain array: the baseline variant, and the reference the
/// AVX one is tested against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Portable([f64; 4]);

impl Lanes for Portable {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Portable([x; 4])
    }
    #[inline(always)]
    fn new(lanes: [f64; 4]) -> Self {
        Portable(lanes)
    }
    #[inline(always)]
    fn load(lanes: &[f64; 4]) -> Self {
        Portable(*lanes)
    }
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        let (a, b) = (self.0, other.0);
        Portable([a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]])
    }
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        let (a, b) = (self.0, other.0);
        Portable([a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]])
    }
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        let (a, b) = (self.0, other.0);
        Portable([a[0] * b[0], a[1] * b[1], a[2] * b[2], a[3] * b[3]])
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        let [a, b, c, d] = self.0;
        (a + c) + (b + d)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Portable(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn sign(self) -> Self {
        Portable(self.0.map(|x| 1.0_f64.copysign(x)))
    }
    #[inline(always)]
    fn select_ge(self, bound: Self, then: Self, otherwise: Self) -> Self {
        let mut lanes = otherwise.0;
        for (l, lane) in lanes.iter_mut().enumerate() {
            if self.0[l] >= bound.0[l] {
                *lane = then.0[l];
            }
        }
        Portable(lanes)
    }
    #[inline(always)]
    fn where_nonzero(self, then: Self) -> Self {
        let mut lanes = [0.0; 4];
        for (l, lane) in lanes.iter_mut().enumerate() {
            if self.0[l] != 0.0 {
                *lane = then.0[l];
            }
        }
        Portable(lanes)
    }
}

/// The AVX variant. Its values exist only inside [`with_avx2`] (the type is
/// private to this module and [`widest`] instantiates samples with it only
/// there), so every intrinsic below runs on a CPU that has AVX2.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Lanes;
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub struct Avx(__m256d);

    // SAFETY (every block): AVX is available, see the module's comment; the
    // loads and the store touch exactly the four f64 of a `[f64; 4]`.
    impl Lanes for Avx {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Avx(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn new([a, b, c, d]: [f64; 4]) -> Self {
            Avx(unsafe { _mm256_setr_pd(a, b, c, d) })
        }
        #[inline(always)]
        fn load(lanes: &[f64; 4]) -> Self {
            Avx(unsafe { _mm256_loadu_pd(lanes.as_ptr()) })
        }
        #[inline(always)]
        fn add(self, other: Self) -> Self {
            Avx(unsafe { _mm256_add_pd(self.0, other.0) })
        }
        #[inline(always)]
        fn sub(self, other: Self) -> Self {
            Avx(unsafe { _mm256_sub_pd(self.0, other.0) })
        }
        #[inline(always)]
        fn mul(self, other: Self) -> Self {
            Avx(unsafe { _mm256_mul_pd(self.0, other.0) })
        }
        #[inline(always)]
        fn sum(self) -> f64 {
            unsafe {
                let halves = _mm_add_pd(_mm256_castpd256_pd128(self.0), _mm256_extractf128_pd::<1>(self.0));
                _mm_cvtsd_f64(_mm_add_sd(halves, _mm_unpackhi_pd(halves, halves)))
            }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut lanes = [0.0; 4];
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), self.0) };
            lanes
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Avx(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn sign(self) -> Self {
            unsafe {
                let sign_bits = _mm256_and_pd(_mm256_set1_pd(-0.0), self.0);
                Avx(_mm256_or_pd(sign_bits, _mm256_set1_pd(1.0)))
            }
        }
        #[inline(always)]
        fn select_ge(self, bound: Self, then: Self, otherwise: Self) -> Self {
            unsafe {
                let at_least = _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, bound.0);
                Avx(_mm256_blendv_pd(otherwise.0, then.0, at_least))
            }
        }
        #[inline(always)]
        fn where_nonzero(self, then: Self) -> Self {
            unsafe {
                let nonzero = _mm256_cmp_pd::<_CMP_NEQ_UQ>(self.0, _mm256_setzero_pd());
                Avx(_mm256_and_pd(nonzero, then.0))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Weighted sums of the measurement, the kind of kernel the controllers
    /// run: a scalar loop, and the same sums on lanes.
    struct Sums {
        weights: [[f64; 8]; 3],
    }

    impl Sample for Sums {
        #[inline(always)]
        fn sample<V: Lanes>(&mut self, m: &ThesisMeasurement, r: &JointReference) -> [f64; 3] {
            let [a0, a1, a2, a3] = m.tip_accelerations_m_s2;
            let x = [
                m.joint_angles_rad[0],
                m.joint_angles_rad[1],
                m.joint_angles_rad[2] - r.angles_rad[2],
                a0,
                a1,
                a2,
                a3,
                0.0,
            ];
            let lanes = [V::new([x[0], x[1], x[2], x[3]]), V::new([a1, a2, a3, 0.0])];
            std::array::from_fn(|j| {
                let w = &self.weights[j];
                let scalar = (0..7).fold(0.0, |acc, c| acc + w[c] * x[c]);
                let (low, high) = w.split_at(4);
                let on_lanes = V::load(low.try_into().unwrap())
                    .mul(lanes[0])
                    .add(V::load(high.try_into().unwrap()).mul(lanes[1]))
                    .sum();
                scalar + on_lanes
            })
        }
    }

    /// Whichever path runs, the result is the portable one, bit for bit.
    #[test]
    fn wide_path_gives_the_portable_bits() {
        let mut sums = Sums {
            weights: std::array::from_fn(|j| std::array::from_fn(|c| ((j * 7 + c) as f64 * 0.37).sin())),
        };
        let m = ThesisMeasurement {
            time_s: 0.0,
            joint_angles_rad: [0.1, -0.7, 1.3],
            tip_accelerations_m_s2: [0.31, -2.2, 9.81, 1.0 / 3.0],
        };
        let r = JointReference::at_rest(&[0.0, 0.0, 0.2]);
        let portable = sums.sample::<Portable>(&m, &r);
        assert_eq!(
            widest(&mut sums, &m, &r).map(f64::to_bits),
            portable.map(f64::to_bits)
        );
    }

    /// The portable lanes are plain IEEE arithmetic, summed in their documented order.
    #[test]
    fn portable_lanes_are_lanewise_arithmetic() {
        let a = Portable::new([1.0, -2.0, 3.5, 0.25]);
        let b = Portable::load(&[4.0, 0.5, -1.0, 8.0]);
        assert_eq!(a.add(b), Portable([5.0, -1.5, 2.5, 8.25]));
        assert_eq!(a.sub(b), Portable([-3.0, -2.5, 4.5, -7.75]));
        assert_eq!(a.mul(b), Portable([4.0, -1.0, -3.5, 2.0]));
        assert_eq!(a.mul(Portable::splat(2.0)), Portable([2.0, -4.0, 7.0, 0.5]));
        // (1e16 + (−1e16)) + (1 + 1) = 2, where (1e16 + 1) + (−1e16 + 1) = 0 in floats.
        assert_eq!(Portable::new([1e16, 1.0, -1e16, 1.0]).sum(), 2.0);
        let x = Portable::new([-2.0, 0.0, -0.0, f64::NAN]);
        assert_eq!(x.abs().to_array()[..3], [2.0, 0.0, 0.0]);
        assert_eq!(x.sign().to_array()[..3], [-1.0, 1.0, -1.0]);
        let (ones, twos) = (Portable::splat(1.0), Portable::splat(2.0));
        assert_eq!(
            x.select_ge(Portable::splat(0.0), ones, twos),
            Portable([2.0, 1.0, 1.0, 2.0])
        );
        assert_eq!(x.where_nonzero(ones), Portable([1.0, 0.0, 0.0, 1.0]));
    }
}
