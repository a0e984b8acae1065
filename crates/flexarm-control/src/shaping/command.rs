//! The command a run's joints follow: its reference ([`Reference`], a
//! fifth-order trajectory or a planned motion) seen through the shaping
//! chosen for it ([`Shaping`]): r_s(t) = Σ A_i r(t − t_i), the angles,
//! velocities and accelerations alike (the convolution commutes with d/dt),
//! so a controller that feeds forward the reference's derivatives gets the
//! shaped ones. The shaped reference reaches the same end (Σ A_i = 1).
//!
//! A shaper scheduled along a motion ([`Shaping::PerSegment`]) shapes each
//! segment apart: the motion is its start plus each segment's increment
//! (the segment alone minus its start angles, 0 before it and its whole
//! change after it, [`MotionPlan::sample_segment_into`]), and each increment
//! is convolved with the shaper designed for where that segment ends, the
//! posture the arm then rings in. The increments add up to the motion, and
//! every shaper's amplitudes sum to 1, so the shaped motion reaches the same
//! end; with one shaper for every segment it is that shaper applied to the
//! whole motion (the convolution is linear), to round-off.

use super::Shaper;
use super::tabulated::Tabulated;
use flexarm_model::motion::{MotionPlan, Reference};
use flexarm_model::trajectory::{JointReference, Trajectory};
use thiserror::Error;

/// How a run's reference is shaped.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Shaping {
    /// Not at all: the reference as it is.
    #[default]
    None,
    /// One shaper on the whole reference.
    Whole(Shaper),
    /// A shaper per segment of a motion, in segment order, each on that
    /// segment's increment: a shaper scheduled along the motion.
    PerSegment(Vec<Shaper>),
}

/// A shaping that does not fit its reference.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShapingError {
    #[error("a shaper per segment needs a motion of segments; the reference is a joint trajectory")]
    NotAMotion,
    #[error("{shapers} shapers for a motion of {segments} segments: give one per segment")]
    SegmentCount { shapers: usize, segments: usize },
}

impl Shaping {
    /// When the command `reference` shaped this way stops moving (s): the
    /// reference's last moving segment's end (a trajectory's end), later by
    /// the shaper's duration, or by each segment's own shaper, the latest.
    pub fn motion_end_s(&self, reference: &Reference) -> f64 {
        let unshaped = match reference {
            Reference::Motion(plan) => plan.manoeuvre_end_s(),
            Reference::Trajectory(t) => t.end_time_s(),
        };
        match (self, reference) {
            (Shaping::None, _) | (Shaping::PerSegment(_), Reference::Trajectory(_)) => unshaped,
            (Shaping::Whole(s), _) => unshaped + s.duration_s(),
            (Shaping::PerSegment(shapers), Reference::Motion(plan)) => plan
                .segments()
                .iter()
                .zip(shapers)
                .filter(|(seg, _)| seg.end_s() <= unshaped)
                .map(|(seg, s)| seg.end_s() + s.duration_s())
                .fold(unshaped, f64::max),
        }
    }

    /// How much later than the unshaped reference the command stops moving (s).
    pub fn added_time_s(&self, reference: &Reference) -> f64 {
        self.motion_end_s(reference) - Shaping::None.motion_end_s(reference)
    }
}

/// A reference shaped as [`Shaping`] says, sampled without allocating.
///
/// **Ports**: input: the time t (s); output: the shaped joint reference
/// (rad, rad/s, rad/s², one entry per joint, as the reference orders its
/// joints); state: the table's interval last used (the table is made once,
/// in [`ShapedCommand::new`]).
///
/// A shaped sample is a sum over the impulses, each a sample of the
/// reference (an inverse kinematics on a Cartesian segment), so the shaped
/// command is computed once at nodes and interpolated ([`Tabulated`]): a
/// node at every time one impulse's copy of the reference starts or ends a
/// segment (where the command's third derivative may jump), and between
/// them the shaped command is a sum of fifth-order steps (eq 7.8), which
/// one quintic interpolates exactly, or, while a Cartesian segment's copy
/// is under way, nodes [`NODE_SPACING_S`](super::tabulated::NODE_SPACING_S) apart. A sample then costs one
/// interpolation, whatever the number of impulses and segments.
#[derive(Debug, Clone)]
pub struct ShapedCommand<'a> {
    reference: &'a Reference,
    /// The shaped command tabulated; `None` unshaped (the reference itself).
    table: Option<Tabulated>,
    /// The table's interval the last sample fell in.
    interval: usize,
}

impl<'a> ShapedCommand<'a> {
    /// `reference` shaped by `shaping`; `Err` where a per-segment shaping
    /// does not match the reference's segments.
    pub fn new(reference: &'a Reference, shaping: &'a Shaping) -> Result<Self, ShapingError> {
        let table = match (shaping, reference) {
            (Shaping::None, _) => None,
            (Shaping::PerSegment(_), Reference::Trajectory(_)) => return Err(ShapingError::NotAMotion),
            (Shaping::PerSegment(shapers), Reference::Motion(plan)) => {
                if shapers.len() != plan.segments().len() {
                    return Err(ShapingError::SegmentCount {
                        shapers: shapers.len(),
                        segments: plan.segments().len(),
                    });
                }
                Some(per_segment_table(plan, shapers))
            }
            // One shaper on every segment is that shaper on the whole
            // motion (the convolution is linear).
            (Shaping::Whole(shaper), Reference::Motion(plan)) => Some(per_segment_table(
                plan,
                &vec![shaper.clone(); plan.segments().len()],
            )),
            (Shaping::Whole(shaper), Reference::Trajectory(trajectory)) => {
                Some(trajectory_table(reference, trajectory, shaper))
            }
        };
        Ok(ShapedCommand {
            reference,
            table,
            interval: 0,
        })
    }

    /// A reference sized for the command.
    pub fn new_reference(&self) -> JointReference {
        self.reference.new_reference()
    }

    /// The shaped reference at `t_s` into `r`. Unshaped, the reference's own
    /// values bit for bit.
    pub fn sample_into(&mut self, t_s: f64, r: &mut JointReference) {
        match &self.table {
            None => self.reference.sample_into(t_s, r),
            Some(table) => table.sample_near(t_s, &mut self.interval, r),
        }
    }
}

/// Node times closer than this (s) are one node: an interval much shorter
/// would divide by its length in the interpolation.
const SAME_NODE_S: f64 = 1e-9;

/// `times_s` sorted, with times within [`SAME_NODE_S`] of the previous kept one dropped.
fn sorted_distinct(mut times_s: Vec<f64>) -> Vec<f64> {
    times_s.sort_by(f64::total_cmp);
    times_s.dedup_by(|later, kept| *later - *kept < SAME_NODE_S);
    times_s
}

/// A trajectory of fifth-order steps through `shaper`, tabulated at every
/// waypoint delayed by every impulse (exact: a sum of quintics between them).
fn trajectory_table(reference: &Reference, trajectory: &Trajectory, shaper: &Shaper) -> Tabulated {
    let kinks = trajectory
        .waypoints()
        .flat_map(|(time_s, _)| shaper.impulses.iter().map(move |i| time_s + i.time_s))
        .chain([0.0])
        .collect();
    let mut times_s = sorted_distinct(kinks);
    if times_s.len() < 2 {
        times_s.push(times_s[0] + 1.0);
    }
    let mut scratch = reference.new_reference();
    Tabulated::at_nodes(reference.joint_count(), times_s, |t, r| {
        shape_into(reference, shaper, t, r, &mut scratch)
    })
}

/// A motion with each segment's increment through its own shaper,
/// tabulated: nodes where any impulse's copy of a segment starts or ends,
/// and [`NODE_SPACING_S`](super::tabulated::NODE_SPACING_S) apart while a Cartesian segment's copy is under way.
fn per_segment_table(plan: &MotionPlan, shapers: &[Shaper]) -> Tabulated {
    let copies = || {
        plan.segments().iter().zip(shapers).flat_map(|(segment, shaper)| {
            shaper.impulses.iter().map(move |i| {
                (
                    segment.start_s + i.time_s,
                    segment.end_s() + i.time_s,
                    segment.path.is_some(),
                )
            })
        })
    };
    let kinks = copies()
        .flat_map(|(from_s, to_s, _)| [from_s, to_s])
        .chain([0.0])
        .collect();
    let kinks = sorted_distinct(kinks);
    let mut times_s = Vec::with_capacity(kinks.len());
    for pair in kinks.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let on_a_path = copies().any(|(from_s, to_s, cartesian)| cartesian && from_s < b && to_s > a);
        match on_a_path {
            true => {
                Tabulated::uniform_nodes(a, b, &mut times_s);
                times_s.pop();
            }
            false => times_s.push(a),
        }
    }
    times_s.extend(kinks.last());
    if times_s.len() < 2 {
        times_s.push(times_s[0] + 1.0);
    }
    // The Cartesian segments' own joint paths, tabulated first: every
    // node then costs an interpolation per impulse, not an inverse kinematics.
    let paths: Vec<Option<Tabulated>> = (0..plan.segments().len())
        .map(|k| {
            let segment = &plan.segments()[k];
            segment.path.is_some().then(|| {
                let mut nodes = Vec::new();
                Tabulated::uniform_nodes(segment.start_s, segment.end_s(), &mut nodes);
                Tabulated::at_nodes(plan.joint_count(), nodes, |t, r| {
                    plan.sample_segment_into(k, t, r)
                })
            })
        })
        .collect();
    let mut scratch = plan.new_reference();
    Tabulated::at_nodes(plan.joint_count(), times_s, |t, r| {
        per_segment(plan, shapers, &paths, t, r, &mut scratch)
    })
}

/// The motion's start plus each segment's increment shaped by its shaper.
fn per_segment(
    plan: &MotionPlan,
    shapers: &[Shaper],
    paths: &[Option<Tabulated>],
    t_s: f64,
    r: &mut JointReference,
    scratch: &mut JointReference,
) {
    r.set_at_rest(plan.initial_angles_rad());
    for (index, (segment, shaper)) in plan.segments().iter().zip(shapers).enumerate() {
        if t_s <= segment.start_s {
            continue;
        }
        if t_s >= segment.end_s() + shaper.duration_s() {
            for (a, (to, from)) in r
                .angles_rad
                .iter_mut()
                .zip(segment.to_rad.iter().zip(&segment.from_rad))
            {
                *a += to - from;
            }
            continue;
        }
        for impulse in &shaper.impulses {
            let at_s = t_s - impulse.time_s;
            match &paths[index] {
                Some(path) if at_s > segment.start_s && at_s < segment.end_s() => {
                    path.sample_into(at_s, scratch)
                }
                _ => plan.sample_segment_into(index, at_s, scratch),
            }
            for (a, from) in scratch.angles_rad.iter_mut().zip(&segment.from_rad) {
                *a -= from;
            }
            add_scaled(r, scratch, impulse.amplitude);
        }
    }
}

/// `source` through `shaper` at `t_s` into `r` (`scratch` sized as `r`):
/// the first impulse's term written, the others added.
fn shape_into(
    source: &Reference,
    shaper: &Shaper,
    t_s: f64,
    r: &mut JointReference,
    scratch: &mut JointReference,
) {
    let mut impulses = shaper.impulses.iter();
    if let Some(first) = impulses.next() {
        source.sample_into(t_s - first.time_s, r);
        scale(r, first.amplitude);
    }
    for impulse in impulses {
        source.sample_into(t_s - impulse.time_s, scratch);
        add_scaled(r, scratch, impulse.amplitude);
    }
}

fn scale(r: &mut JointReference, by: f64) {
    for v in [
        &mut r.angles_rad,
        &mut r.velocities_rad_s,
        &mut r.accelerations_rad_s2,
    ] {
        v.iter_mut().for_each(|x| *x *= by);
    }
}

fn add_scaled(r: &mut JointReference, term: &JointReference, by: f64) {
    for (v, t) in [
        (&mut r.angles_rad, &term.angles_rad),
        (&mut r.velocities_rad_s, &term.velocities_rad_s),
        (&mut r.accelerations_rad_s2, &term.accelerations_rad_s2),
    ] {
        v.iter_mut().zip(t).for_each(|(x, t)| *x += by * t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaping::{ShaperKind, ShaperOptions, VibrationMode};
    use flexarm_model::motion::MotionPlan;
    use std::sync::Arc;

    /// Two joint steps with a 1 s hold between, for a two-joint arm (no kinematics needed).
    fn two_steps() -> Reference {
        let text = r#"
angles = "model"
start_deg = [0, 0]
[[segment]]
kind = "step"
duration_s = 1.0
to_deg = [30, -10]
[[segment]]
kind = "hold"
duration_s = 1.0
[[segment]]
kind = "step"
duration_s = 0.8
to_deg = [10, 20]
"#;
        Reference::Motion(Arc::new(
            MotionPlan::from_toml_str("two.toml", text, 2, None).unwrap(),
        ))
    }

    fn zvd(hz: f64) -> Shaper {
        let mode = VibrationMode {
            frequency_hz: hz,
            damping_ratio: 0.02,
        };
        Shaper::design(ShaperKind::Zvd, &mode, &ShaperOptions::default()).unwrap()
    }

    /// The definition, sample by sample: the motion's start plus Σ_k Σ_i
    /// A_ki (segment k at t − t_ki, less its start angles), each segment
    /// through the exact inverse kinematics.
    fn by_definition(plan: &MotionPlan, shapers: &[Shaper], t_s: f64) -> JointReference {
        let mut sum = JointReference::at_rest(plan.initial_angles_rad());
        let mut term = plan.new_reference();
        for (k, (segment, shaper)) in plan.segments().iter().zip(shapers).enumerate() {
            for impulse in &shaper.impulses {
                plan.sample_segment_into(k, t_s - impulse.time_s, &mut term);
                for j in 0..plan.joint_count() {
                    sum.angles_rad[j] += impulse.amplitude * (term.angles_rad[j] - segment.from_rad[j]);
                    sum.velocities_rad_s[j] += impulse.amplitude * term.velocities_rad_s[j];
                    sum.accelerations_rad_s2[j] += impulse.amplitude * term.accelerations_rad_s2[j];
                }
            }
        }
        sum
    }

    /// The largest differences in angle, rate and acceleration between the
    /// command and the definition over the motion and 1 s after it, at
    /// times that fall between nodes and on them.
    fn largest_error(reference: &Reference, shaping: &Shaping, shapers: &[Shaper]) -> [f64; 3] {
        let Reference::Motion(plan) = reference else {
            unreachable!()
        };
        let mut command = ShapedCommand::new(reference, shaping).unwrap();
        let mut r = command.new_reference();
        let end = shaping.motion_end_s(reference) + 1.0;
        let mut worst = [0.0f64; 3];
        for k in 0..=20_000 {
            let t = end * k as f64 / 20_000.0 + if k % 2 == 0 { 0.0 } else { 1.3e-4 };
            command.sample_into(t, &mut r);
            let want = by_definition(plan, shapers, t);
            for (w, (x, y)) in worst.iter_mut().zip([
                (&r.angles_rad, &want.angles_rad),
                (&r.velocities_rad_s, &want.velocities_rad_s),
                (&r.accelerations_rad_s2, &want.accelerations_rad_s2),
            ]) {
                for (x, y) in x.iter().zip(y) {
                    *w = w.max((x - y).abs());
                }
            }
        }
        worst
    }

    /// Joint steps and holds: between nodes the shaped command is a sum of
    /// quintics, which the table reproduces to round-off; one shaper on
    /// the whole motion is that shaper on every segment.
    #[test]
    fn a_shaped_motion_of_joint_steps_is_its_definition_to_round_off() {
        let reference = two_steps();
        let Reference::Motion(plan) = &reference else {
            unreachable!()
        };
        let scheduled = vec![zvd(3.0), Shaper::identity(), zvd(5.5)];
        let whole = vec![zvd(3.0); 3];
        for (shaping, shapers) in [
            (Shaping::PerSegment(scheduled.clone()), &scheduled),
            (Shaping::Whole(zvd(3.0)), &whole),
        ] {
            let [angle, rate, acceleration] = largest_error(&reference, &shaping, shapers);
            assert!(
                angle < 1e-14 && rate < 1e-13 && acceleration < 1e-11,
                "{angle} {rate} {acceleration}"
            );
        }
        assert_eq!(plan.segments().len(), 3);
    }

    /// Cartesian lines through the inverse kinematics: the table follows
    /// the definition to the accuracy asked of a tabulated path
    /// ([`tabulated::ACCURACY`](super::super::tabulated::ACCURACY)).
    #[test]
    fn a_scheduled_shaped_cartesian_motion_is_its_definition() {
        let model = flexarm_model::robots::thesis();
        let text = include_str!("../../../flexarm-model/motions/pick-and-place.toml");
        let kinematics = flexarm_model::inverse_kinematics::ElbowArm::of(&model);
        let plan = MotionPlan::from_toml_str("pick-and-place.toml", text, 3, Some(kinematics)).unwrap();
        let shapers: Vec<Shaper> = (0..plan.segments().len())
            .map(|k| zvd(2.5 + 0.3 * k as f64).convolve(&zvd(7.0)).unwrap())
            .collect();
        let reference = Reference::Motion(Arc::new(plan));
        let shaping = Shaping::PerSegment(shapers.clone());
        let [angle, rate, acceleration] = largest_error(&reference, &shaping, &shapers);
        let [a, v, dv] = crate::shaping::tabulated::ACCURACY;
        assert!(
            angle < a && rate < v && acceleration < dv,
            "{angle} {rate} {acceleration}"
        );
    }

    /// A trajectory of fifth-order steps (the standard manoeuvre) through a
    /// two-mode shaper is Σ A_i r(t − t_i) to round-off, at every time.
    #[test]
    fn a_shaped_trajectory_is_its_definition_to_round_off() {
        let trajectory = flexarm_model::trajectory::standard_manoeuvre();
        let reference = Reference::Trajectory(trajectory.clone());
        let shaper = zvd(3.1).convolve(&zvd(8.4)).unwrap();
        let shaping = Shaping::Whole(shaper.clone());
        let mut command = ShapedCommand::new(&reference, &shaping).unwrap();
        let (mut r, mut term) = (command.new_reference(), command.new_reference());
        for k in 0..=20_000 {
            let t = -0.5 + 12.0 * k as f64 / 20_000.0;
            command.sample_into(t, &mut r);
            let mut want = [[0.0; 3]; 3];
            for impulse in &shaper.impulses {
                trajectory.sample_into(t - impulse.time_s, &mut term);
                for j in 0..3 {
                    want[0][j] += impulse.amplitude * term.angles_rad[j];
                    want[1][j] += impulse.amplitude * term.velocities_rad_s[j];
                    want[2][j] += impulse.amplitude * term.accelerations_rad_s2[j];
                }
            }
            for (got, (want, tolerance)) in [&r.angles_rad, &r.velocities_rad_s, &r.accelerations_rad_s2]
                .iter()
                .zip(want.iter().zip([1e-14, 1e-13, 1e-11]))
            {
                for (x, y) in got.iter().zip(want) {
                    assert!((x - y).abs() < tolerance, "t = {t}: {x} against {y}");
                }
            }
        }
    }

    /// Each segment's shaper delays that segment alone: by the first
    /// segment's end (1 s) plus its shaper's duration (a damped period of
    /// 1.5 Hz, 0.67 s) the first step's change is complete while the second
    /// step (from 2 s) has not begun, and the
    /// motion ends at the final angles once the last shaper has played out.
    #[test]
    fn a_scheduled_shaper_delays_each_segment_by_its_own_shaper() {
        let reference = two_steps();
        let (slow, fast) = (zvd(1.5), zvd(6.0));
        let scheduled = Shaping::PerSegment(vec![slow.clone(), Shaper::identity(), fast.clone()]);
        let mut command = ShapedCommand::new(&reference, &scheduled).unwrap();
        let mut r = command.new_reference();
        // Before the first segment's shaped end the first step is unfinished.
        command.sample_into(1.0 + 0.5 * slow.duration_s(), &mut r);
        assert!(r.angles_rad[0] < 30f64.to_radians() - 1e-3, "{:?}", r.angles_rad);
        command.sample_into(1.0 + slow.duration_s(), &mut r);
        assert!((r.angles_rad[0] - 30f64.to_radians()).abs() < 1e-12);
        assert!(r.velocities_rad_s.iter().all(|v| v.abs() < 1e-12));
        let end = 2.8 + fast.duration_s();
        assert!((scheduled.added_time_s(&reference) - fast.duration_s()).abs() < 1e-12);
        assert!((scheduled.motion_end_s(&reference) - end).abs() < 1e-12);
        command.sample_into(end, &mut r);
        for (a, want) in r.angles_rad.iter().zip([10f64, 20.0]) {
            assert!((a - want.to_radians()).abs() < 1e-12, "{a}");
        }
    }

    #[test]
    fn a_shaping_that_does_not_fit_its_reference_is_refused() {
        let reference = two_steps();
        let short = Shaping::PerSegment(vec![Shaper::identity()]);
        assert_eq!(
            ShapedCommand::new(&reference, &short).unwrap_err(),
            ShapingError::SegmentCount {
                shapers: 1,
                segments: 3
            }
        );
        let trajectory = Reference::Trajectory(flexarm_model::trajectory::Trajectory::hold([0.0, 0.0]));
        assert_eq!(
            ShapedCommand::new(&trajectory, &Shaping::PerSegment(vec![])).unwrap_err(),
            ShapingError::NotAMotion
        );
    }
}
