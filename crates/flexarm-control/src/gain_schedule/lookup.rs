//! The schedule laid out for the real-time loop (§8.7-8.8: a gain lookup
//! every 1 ms sample on the arm's DSP).
//!
//! Gains are stored as runs of four numbers, so that their blend over a
//! cell's four corners and the product u = −K x run on whole registers (the
//! lanes of [`crate::simd::Lanes`], AVX inside [`crate::simd::widest`]):
//! rows padded to 16 entries in general, and only the 22 structurally
//! non-zero entries when the arm's in-plane and out-of-plane motions
//! decouple (§8.3), as they do at every static equilibrium of an arm
//! symmetric about its vertical plane (the thesis arm: the cross entries of
//! all 672 thesis gains are exactly zero).
//! A fixed gain ([`PackedGain`]) takes the same two layouts.
//! The grids' reciprocal steps are precomputed so that locating an angle
//! costs a multiply, a clamp and one float-to-integer conversion.

use super::{Gain, GainSchedule};
use crate::simd::{Lanes, Portable};
use flexarm_model::angle_grid::CellLocator;
use flexarm_model::linearize::STATES;

/// A padded row's runs of four lanes: the 14 states and two zeros.
const RUNS: usize = 4;

/// The states of the motion out of the arm's vertical plane (base angle,
/// δ2z, δ3z and their rates) and in it, in [`flexarm_model::linearize::STATE_NAMES`] order.
const OUT_OF_PLANE: [usize; 6] = [0, 4, 6, 7, 11, 13];
const IN_PLANE: [usize; 8] = [1, 2, 3, 5, 8, 9, 10, 12];
/// Cross entries up to this fraction of the gain's largest count as zero.
const DECOUPLED_TOLERANCE: f64 = 1e-12;

/// `values[indices[l]]` in lane l, zero in lanes past `indices`.
#[inline(always)]
fn gather(values: &[f64], indices: &[usize]) -> [f64; 4] {
    let mut lanes = [0.0; 4];
    for (lane, &i) in lanes.iter_mut().zip(indices) {
        *lane = values[i];
    }
    lanes
}

/// Σ_i a_i ⊙ b_i over runs of lanes, then the lanes' sum.
#[inline(always)]
fn dot<V: Lanes>(a: &[V], b: &[V]) -> f64 {
    let mut chains = a[0].mul(b[0]);
    for i in 1..a.len() {
        chains = chains.add(a[i].mul(b[i]));
    }
    chains.sum()
}

/// A gain by rows, each padded with zeros to four runs of four;
/// cache-line aligned, so that no four-wide load straddles two lines.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(64))]
struct DenseGain {
    runs: [[f64; 4]; 3 * RUNS],
}

impl DenseGain {
    fn new(gain: &Gain) -> Self {
        let mut runs = [[0.0; 4]; 3 * RUNS];
        for (row, gain_row) in gain.iter().enumerate() {
            for (c, &k) in gain_row.iter().enumerate() {
                runs[row * RUNS + c / 4][c % 4] = k;
            }
        }
        DenseGain { runs }
    }

    /// u = −K x with K's runs in lanes.
    #[inline(always)]
    fn apply<V: Lanes>(k: &[V; 3 * RUNS], x: &[f64; STATES]) -> [f64; 3] {
        let padded = [
            V::new(gather(x, &[0, 1, 2, 3])),
            V::new(gather(x, &[4, 5, 6, 7])),
            V::new(gather(x, &[8, 9, 10, 11])),
            V::new(gather(x, &[12, 13])),
        ];
        [
            -dot(&k[..RUNS], &padded),
            -dot(&k[RUNS..2 * RUNS], &padded),
            -dot(&k[2 * RUNS..], &padded),
        ]
    }
}

/// A decoupled gain's non-zero entries as runs of four: the base row on the
/// out-of-plane states (six, padded to eight), then the shoulder and elbow
/// rows on the in-plane ones (eight each).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(64))]
struct SplitGain {
    runs: [[f64; 4]; 6],
}

impl SplitGain {
    /// The split form of `gain`, if its cross entries vanish.
    fn new(gain: &Gain) -> Option<Self> {
        let largest = gain.iter().flatten().fold(0.0_f64, |m, k| m.max(k.abs()));
        let small = |k: f64| k.abs() <= DECOUPLED_TOLERANCE * largest;
        let decoupled = IN_PLANE.iter().all(|&c| small(gain[0][c]))
            && OUT_OF_PLANE
                .iter()
                .all(|&c| small(gain[1][c]) && small(gain[2][c]));
        decoupled.then(|| SplitGain {
            runs: [
                gather(&gain[0], &OUT_OF_PLANE[..4]),
                gather(&gain[0], &OUT_OF_PLANE[4..]),
                gather(&gain[1], &IN_PLANE[..4]),
                gather(&gain[1], &IN_PLANE[4..]),
                gather(&gain[2], &IN_PLANE[..4]),
                gather(&gain[2], &IN_PLANE[4..]),
            ],
        })
    }

    /// u = −K x with K's runs in lanes.
    #[inline(always)]
    fn apply<V: Lanes>(k: &[V; 6], x: &[f64; STATES]) -> [f64; 3] {
        let out_of_plane = [
            V::new(gather(x, &OUT_OF_PLANE[..4])),
            V::new(gather(x, &OUT_OF_PLANE[4..])),
        ];
        let in_plane = [
            V::new(gather(x, &IN_PLANE[..4])),
            V::new(gather(x, &IN_PLANE[4..])),
        ];
        [
            -dot(&k[..2], &out_of_plane),
            -dot(&k[2..4], &in_plane),
            -dot(&k[4..], &in_plane),
        ]
    }
}

/// A gain's runs loaded into lanes.
#[inline(always)]
fn load<V: Lanes, const N: usize>(runs: &[[f64; 4]; N]) -> [V; N] {
    let mut lanes = [V::splat(0.0); N];
    for (lane, run) in lanes.iter_mut().zip(runs) {
        *lane = V::load(run);
    }
    lanes
}

/// Σ w_i k_i over a cell's four corners, run by run, in lanes.
#[inline(always)]
fn blend<V: Lanes, const N: usize>(corners: [&[[f64; 4]; N]; 4], weights: [f64; 4]) -> [V; N] {
    let [k00, k01, k10, k11] = corners;
    let [w00, w01, w10, w11] = [
        V::splat(weights[0]),
        V::splat(weights[1]),
        V::splat(weights[2]),
        V::splat(weights[3]),
    ];
    let mut blended = [V::splat(0.0); N];
    for (i, k) in blended.iter_mut().enumerate() {
        *k = w00
            .mul(V::load(&k00[i]))
            .add(w01.mul(V::load(&k01[i])))
            .add(w10.mul(V::load(&k10[i])))
            .add(w11.mul(V::load(&k11[i])));
    }
    blended
}

/// A gain K (u = −K x, volts) laid out for the loop: only its structurally
/// non-zero entries when it decouples, all of them otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackedGain(Layout);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    Split(SplitGain),
    Dense(DenseGain),
}

impl From<&Gain> for PackedGain {
    fn from(gain: &Gain) -> Self {
        PackedGain(match SplitGain::new(gain) {
            Some(split) => Layout::Split(split),
            None => Layout::Dense(DenseGain::new(gain)),
        })
    }
}

impl PackedGain {
    /// u = −K x (volts), x in the order of [`flexarm_model::linearize::STATE_NAMES`].
    pub fn feedback(&self, x: &[f64; STATES]) -> [f64; 3] {
        self.feedback_in::<Portable>(x)
    }

    /// [`PackedGain::feedback`] computed in the lanes `V` of the running variant.
    #[inline(always)]
    pub(crate) fn feedback_in<V: Lanes>(&self, x: &[f64; STATES]) -> [f64; 3] {
        match &self.0 {
            Layout::Split(gain) => SplitGain::apply(&load::<V, 6>(&gain.runs), x),
            Layout::Dense(gain) => DenseGain::apply(&load::<V, { 3 * RUNS }>(&gain.runs), x),
        }
    }

    /// Whether K decouples the in-plane and out-of-plane motions (and
    /// [`PackedGain::feedback`] reads only their non-zero entries).
    pub fn is_decoupled(&self) -> bool {
        matches!(self.0, Layout::Split(_))
    }
}

/// The schedule's gains in the layout the loop reads.
#[derive(Debug, Clone, PartialEq)]
enum Gains {
    Dense(Vec<DenseGain>),
    Split(Vec<SplitGain>),
}

/// A [`GainSchedule`] ready for the loop: bilinear interpolation between grid
/// points, clamped at the grid's edges; nothing allocated per lookup.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleLookup {
    sample_time_s: f64,
    shoulder: CellLocator,
    elbow: CellLocator,
    elbow_points: usize,
    /// Row-major like [`GainSchedule::gains`]: shoulder outer, elbow inner.
    gains: Gains,
}

impl From<&GainSchedule> for ScheduleLookup {
    fn from(schedule: &GainSchedule) -> Self {
        let split: Option<Vec<SplitGain>> = schedule.gains.iter().map(SplitGain::new).collect();
        ScheduleLookup {
            sample_time_s: schedule.sample_time_s,
            shoulder: schedule.shoulder.locator(),
            elbow: schedule.elbow.locator(),
            elbow_points: schedule.elbow.points,
            gains: match split {
                Some(split) => Gains::Split(split),
                None => Gains::Dense(schedule.gains.iter().map(DenseGain::new).collect()),
            },
        }
    }
}

impl ScheduleLookup {
    /// The sample time the gains were discretised for (s).
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// Whether every gain decouples the in-plane and out-of-plane motions
    /// (and the lookup reads only their non-zero entries).
    pub fn is_decoupled(&self) -> bool {
        matches!(self.gains, Gains::Split(_))
    }

    /// u = −K(shoulder, elbow) x (volts; angles in rad, x in the order of
    /// [`flexarm_model::linearize::STATE_NAMES`]), K blended from the cell's four
    /// corners.
    pub fn feedback(&self, shoulder_rad: f64, elbow_rad: f64, x: &[f64; STATES]) -> [f64; 3] {
        self.feedback_in::<Portable>(shoulder_rad, elbow_rad, x)
    }

    /// [`ScheduleLookup::feedback`] computed in the lanes `V` of the running variant.
    #[inline(always)]
    pub(crate) fn feedback_in<V: Lanes>(
        &self,
        shoulder_rad: f64,
        elbow_rad: f64,
        x: &[f64; STATES],
    ) -> [f64; 3] {
        let (s0, s1, fs) = self.shoulder.locate(shoulder_rad);
        let (e0, e1, fe) = self.elbow.locate(elbow_rad);
        let (row0, row1) = (s0 * self.elbow_points, s1 * self.elbow_points);
        let corners = [row0 + e0, row0 + e1, row1 + e0, row1 + e1];
        let weights = [(1.0 - fs) * (1.0 - fe), (1.0 - fs) * fe, fs * (1.0 - fe), fs * fe];
        match &self.gains {
            Gains::Split(gains) => {
                SplitGain::apply(&blend::<V, 6>(runs_at(gains, corners, |g| &g.runs), weights), x)
            }
            Gains::Dense(gains) => DenseGain::apply(
                &blend::<V, { 3 * RUNS }>(runs_at(gains, corners, |g| &g.runs), weights),
                x,
            ),
        }
    }
}

/// The runs of the gains at the cell's four corners.
#[inline(always)]
fn runs_at<'a, G, const N: usize>(
    gains: &'a [G],
    [c00, c01, c10, c11]: [usize; 4],
    runs: impl Fn(&'a G) -> &'a [[f64; 4]; N],
) -> [&'a [[f64; 4]; N]; 4] {
    [
        runs(&gains[c00]),
        runs(&gains[c01]),
        runs(&gains[c10]),
        runs(&gains[c11]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm_design;
    use crate::gain_schedule::{AngleGrid, ScheduleDesign};
    use flexarm_model::model::Model;
    use flexarm_model::robots;

    /// K at (shoulder, elbow) read off the lookup column by column: the
    /// feedback on a unit state is minus that column.
    fn gain_at(lookup: &ScheduleLookup, shoulder_rad: f64, elbow_rad: f64) -> Gain {
        let mut gain = [[0.0; STATES]; 3];
        for c in 0..STATES {
            let mut unit = [0.0; STATES];
            unit[c] = 1.0;
            let u = lookup.feedback(shoulder_rad, elbow_rad, &unit);
            for r in 0..3 {
                gain[r][c] = -u[r];
            }
        }
        gain
    }

    fn small(model: &Model) -> ScheduleDesign {
        ScheduleDesign {
            shoulder: AngleGrid {
                start_rad: 0.2,
                step_rad: 0.1,
                points: 3,
            },
            elbow: AngleGrid {
                start_rad: -0.5,
                step_rad: 0.1,
                points: 4,
            },
            ..ScheduleDesign::thesis(model)
        }
    }

    /// At grid points the lookup is a fresh discrete LQR solve there.
    #[test]
    fn lookup_at_grid_points_equals_a_fresh_design() {
        let model = robots::thesis();
        let design = small(&model);
        let lookup = ScheduleLookup::from(&GainSchedule::build(&model, &design).unwrap());
        for (s, e) in [(0, 0), (1, 2), (2, 3)] {
            let (shoulder, elbow) = (design.shoulder.angle(s), design.elbow.angle(e));
            let k = gain_at(&lookup, shoulder, elbow);
            let fresh = arm_design::lqr_at(
                &model,
                [0.0, shoulder, elbow],
                design.options,
                &design.state_weights,
                &design.input_weights,
                Some(design.sample_time_s),
            )
            .unwrap();
            for r in 0..3 {
                for c in 0..STATES {
                    approx::assert_abs_diff_eq!(k[r][c], fresh.regulator.gain[(r, c)], epsilon = 1e-12);
                }
            }
        }
    }

    /// Inside a cell the gain is the bilinear blend of its corners; outside
    /// the grid it is the edge value; blending and applying at once equals
    /// applying the blended gain.
    fn assert_bilinear(schedule: &GainSchedule, design: &ScheduleDesign) {
        let lookup = ScheduleLookup::from(schedule);
        let corner = |s: usize, e: usize| schedule.gains[s * design.elbow.points + e];
        let (fs, fe) = (0.25, 0.6);
        let blended = gain_at(
            &lookup,
            design.shoulder.angle(1) + fs * 0.1,
            design.elbow.angle(2) + fe * 0.1,
        );
        for r in 0..3 {
            for c in 0..STATES {
                let expected = (1.0 - fs) * ((1.0 - fe) * corner(1, 2)[r][c] + fe * corner(1, 3)[r][c])
                    + fs * ((1.0 - fe) * corner(2, 2)[r][c] + fe * corner(2, 3)[r][c]);
                approx::assert_abs_diff_eq!(
                    blended[r][c],
                    expected,
                    epsilon = 1e-12 * expected.abs().max(1.0)
                );
            }
        }
        assert_eq!(gain_at(&lookup, 5.0, -5.0), corner(2, 0));
        // The fused blend and product is the product with the blended gain.
        let x: [f64; STATES] = std::array::from_fn(|c| (c as f64 * 0.61).sin());
        let (shoulder, elbow) = (design.shoulder.angle(1) + 0.031, design.elbow.angle(0) + 0.077);
        let fused = lookup.feedback(shoulder, elbow, &x);
        let separate = PackedGain::from(&gain_at(&lookup, shoulder, elbow)).feedback(&x);
        for r in 0..3 {
            approx::assert_abs_diff_eq!(
                fused[r],
                separate[r],
                epsilon = 1e-12 * separate[r].abs().max(1.0)
            );
        }
    }

    /// The thesis arm is symmetric about its vertical plane, so every gain
    /// decouples (the split layout); the blend is bilinear.
    #[test]
    fn thesis_schedule_decouples_and_interpolates_bilinearly() {
        let model = robots::thesis();
        let design = small(&model);
        let schedule = GainSchedule::build(&model, &design).unwrap();
        assert!(ScheduleLookup::from(&schedule).is_decoupled());
        assert_bilinear(&schedule, &design);
    }

    /// A schedule with cross couplings (here added by hand) takes the dense
    /// layout, with the same interpolation.
    #[test]
    fn coupled_schedule_interpolates_bilinearly() {
        let model = robots::thesis();
        let design = small(&model);
        let mut schedule = GainSchedule::build(&model, &design).unwrap();
        for (i, gain) in schedule.gains.iter_mut().enumerate() {
            gain[0][IN_PLANE[i % 8]] = 0.1 * (i as f64 + 1.0);
            gain[2][OUT_OF_PLANE[i % 6]] = -0.2;
        }
        assert!(!ScheduleLookup::from(&schedule).is_decoupled());
        assert_bilinear(&schedule, &design);
    }

    /// Both layouts' products are the matrix-vector product −K x.
    #[test]
    fn feedback_is_minus_k_x() {
        let gain: Gain =
            std::array::from_fn(|r| std::array::from_fn(|c| (r as f64 + 1.0) * (c as f64 - 6.5)));
        let x: [f64; STATES] = std::array::from_fn(|c| ((c * 7) % 5) as f64 - 2.0);
        let k = nalgebra::SMatrix::<f64, 3, STATES>::from_fn(|r, c| gain[r][c]);
        let expected = -(k * nalgebra::SVector::<f64, STATES>::from_column_slice(&x));
        let u = PackedGain::from(&gain).feedback(&x);
        for r in 0..3 {
            approx::assert_abs_diff_eq!(u[r], expected[r], epsilon = 1e-12);
        }
        assert!(SplitGain::new(&gain).is_none());
        // The same with the cross entries zeroed, in the split layout.
        let mut decoupled = gain;
        for c in IN_PLANE {
            decoupled[0][c] = 0.0;
        }
        for c in OUT_OF_PLANE {
            decoupled[1][c] = 0.0;
            decoupled[2][c] = 0.0;
        }
        let k = nalgebra::SMatrix::<f64, 3, STATES>::from_fn(|r, c| decoupled[r][c]);
        let expected = -(k * nalgebra::SVector::<f64, STATES>::from_column_slice(&x));
        let packed = PackedGain::from(&decoupled);
        assert!(packed.is_decoupled() && !PackedGain::from(&gain).is_decoupled());
        let u = packed.feedback(&x);
        for r in 0..3 {
            approx::assert_abs_diff_eq!(u[r], expected[r], epsilon = 1e-12);
        }
    }
}
