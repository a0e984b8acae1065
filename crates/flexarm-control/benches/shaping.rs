//! Input shaping's cost (issue 13 §4): preparing a motion of 11 segments
//! (the pick-and-place example: steps, holds and Cartesian lines through the
//! inverse kinematics of App. C.3) with a two-mode ZVD shaper scheduled
//! along it (the PD-held modes where each segment ends), goal ≤ 1 ms; and
//! sampling the command once, shaped against unshaped, which is what a
//! simulation pays per controller sample.

use flexarm_control::controllers::ControllerSettings;
use flexarm_control::shaping::command::{ShapedCommand, Shaping};
use flexarm_control::shaping::modes::design_along_motion;
use flexarm_control::shaping::{Shaper, ShaperKind, ShaperOptions, VibrationMode};
use flexarm_model::arm_modal::Hold;
use flexarm_model::inverse_kinematics::ElbowArm;
use flexarm_model::motion::{MotionPlan, Reference};
use flexarm_model::robots;
use std::sync::Arc;

const MOTION: &str = include_str!("../../flexarm-model/motions/pick-and-place.toml");

fn main() {
    divan::main();
}

fn pd_hold() -> Hold {
    let gains = ControllerSettings::thesis().pd.gains;
    Hold::Pd {
        kp_v_per_rad: gains.proportional_v_per_rad,
        kd_v_s_per_rad: gains.derivative_v_s_per_rad,
    }
}

fn scheduled(plan: &MotionPlan) -> Shaping {
    let model = robots::thesis();
    let shapers = design_along_motion(
        ShaperKind::Zvd,
        &model,
        plan,
        &pd_hold(),
        2,
        &ShaperOptions::default(),
    )
    .expect("the thesis arm's modes");
    Shaping::PerSegment(shapers)
}

/// Parse, plan (inverse kinematics of every Cartesian segment's end),
/// design a two-mode ZVD per moving segment, and make the shaped command
/// (which tabulates each Cartesian segment's joint path).
#[divan::bench(sample_count = 50)]
fn prepare_motion_and_scheduled_shaper(bencher: divan::Bencher) {
    let model = robots::thesis();
    let kinematics = ElbowArm::of(&model);
    let hold = pd_hold();
    bencher.bench_local(|| {
        let plan =
            MotionPlan::from_toml_str("pick-and-place.toml", MOTION, 3, Some(kinematics)).expect("plans");
        let shapers = design_along_motion(
            ShaperKind::Zvd,
            &model,
            &plan,
            &hold,
            2,
            &ShaperOptions::default(),
        )
        .expect("designs");
        let (reference, shaping) = (Reference::Motion(Arc::new(plan)), Shaping::PerSegment(shapers));
        // The command tabulates the Cartesian segments' joint paths.
        let command = ShapedCommand::new(&reference, &shaping).expect("fits");
        divan::black_box(command.new_reference())
    });
}

/// One sample of the command, mid-motion (a Cartesian segment), by shaping.
#[divan::bench(args = ["none", "scheduled-zvd-2-modes"], sample_count = 100, sample_size = 1000)]
fn sample_command(bencher: divan::Bencher, shaping: &str) {
    let model = robots::thesis();
    let plan = MotionPlan::from_toml_str("pick-and-place.toml", MOTION, 3, Some(ElbowArm::of(&model)))
        .expect("plans");
    let shaping = match shaping {
        "none" => Shaping::None,
        _ => scheduled(&plan),
    };
    sample_forward(bencher, &Reference::Motion(Arc::new(plan)), &shaping, 2.0, 4.0);
}

/// One sample of the standard manoeuvre (fifth-order steps, eq 7.8),
/// unshaped and through a two-mode ZVD (3.9 and 9.6 Hz, ζ = 0.2 and 0.05).
#[divan::bench(args = ["none", "zvd-2-modes"], sample_count = 100, sample_size = 1000)]
fn sample_standard_manoeuvre(bencher: divan::Bencher, shaping: &str) {
    let modes = [(3.9, 0.2), (9.6, 0.05)].map(|(frequency_hz, damping_ratio)| VibrationMode {
        frequency_hz,
        damping_ratio,
    });
    let shaping = match shaping {
        "none" => Shaping::None,
        _ => Shaping::Whole(
            Shaper::design_for_modes(ShaperKind::Zvd, &modes, &ShaperOptions::default()).expect("designs"),
        ),
    };
    let reference = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    sample_forward(bencher, &reference, &shaping, 0.0, 2.0);
}

/// Samples `reference` through `shaping` forward in 0.1 ms steps from
/// `from_s` to `to_s` and round again, as a run does.
fn sample_forward(bencher: divan::Bencher, reference: &Reference, shaping: &Shaping, from_s: f64, to_s: f64) {
    let mut command = ShapedCommand::new(reference, shaping).expect("fits");
    let mut r = command.new_reference();
    let mut t = from_s;
    bencher.bench_local(|| {
        t = if t > to_s { from_s } else { t + 1e-4 };
        command.sample_into(divan::black_box(t), &mut r);
    });
}
