//! Speed of the standard manoeuvre, plant and controller together.

use flexarm_control::controllers::Designs;
use flexarm_model::robots;
use flexarm_study::experiments::{self, ControllerChoice, Experiment, StandardTest};

fn main() {
    divan::main();
}

/// The 10 s standard manoeuvre under PD at 5 kHz, RK4 at 0.1 ms, 1 kHz log.
#[divan::bench(sample_count = 20)]
fn standard_manoeuvre_under_pd() {
    let model = robots::thesis();
    let experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
    divan::black_box(experiments::run(&model, &experiment, &mut |_| {}).unwrap());
}

/// The same manoeuvre with PD designed on `thesis` and run on the
/// `thesis-high-order` plant (12 coordinates; issue 11 §5: ≤ 1 s).
#[divan::bench(sample_count = 5)]
fn standard_manoeuvre_under_pd_on_the_high_order_plant(bencher: divan::Bencher) {
    let designs = Designs::new(&robots::thesis());
    let plant = robots::embedded_arm("thesis-high-order").unwrap().unwrap();
    let experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
    bencher.bench_local(|| experiments::run_on(&designs, Some(&*plant), &experiment, &mut |_| {}).unwrap());
}

/// The pick-and-place example (11 segments, Cartesian lines through the
/// inverse kinematics) under PD for 12 s, unshaped and with a two-mode ZVD
/// scheduled along it (PD-held modes at each segment's end): what shaping
/// costs a simulation (issue 13 §4), the design excluded.
#[divan::bench(args = ["none", "scheduled-zvd-2-modes"], sample_count = 10)]
fn pick_and_place_under_pd(bencher: divan::Bencher, shaping: &str) {
    use flexarm_control::shaping::command::Shaping;
    use flexarm_model::inverse_kinematics::ElbowArm;
    use flexarm_model::motion::{MotionPlan, Reference};
    let model = robots::thesis();
    let designs = Designs::new(&model);
    let text = include_str!("../../flexarm-model/motions/pick-and-place.toml");
    let plan = MotionPlan::from_toml_str("pick-and-place.toml", text, 3, Some(ElbowArm::of(&model))).unwrap();
    let reference = Reference::Motion(std::sync::Arc::new(plan));
    let shaping = match shaping {
        "none" => Shaping::None,
        _ => two_mode_zvd(&designs, &reference),
    };
    pd_runs(bencher, &designs, &reference, &shaping, 12.0);
}

/// The standard manoeuvre under PD, unshaped, through the identity shaper
/// (the shaped command's table, the same motion: its cost alone) and with a
/// ZVD on the first two PD-held modes at its end posture (a different
/// motion, whose stick-slip costs the integrator differently).
#[divan::bench(args = ["none", "identity", "zvd-2-modes"], sample_count = 10)]
fn standard_manoeuvre_shaped_under_pd(bencher: divan::Bencher, shaping: &str) {
    use flexarm_control::shaping::command::Shaping;
    use flexarm_model::motion::Reference;
    let designs = Designs::new(&robots::thesis());
    let reference = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    let shaping = match shaping {
        "none" => Shaping::None,
        "identity" => Shaping::Whole(flexarm_control::shaping::Shaper::identity()),
        _ => two_mode_zvd(&designs, &reference),
    };
    pd_runs(bencher, &designs, &reference, &shaping, 10.0);
}

/// A two-mode ZVD from the PD-held modes (scheduled along a motion).
fn two_mode_zvd(
    designs: &Designs,
    reference: &flexarm_model::motion::Reference,
) -> flexarm_control::shaping::command::Shaping {
    use flexarm_control::shaping::{ShaperKind, ShaperOptions};
    use flexarm_study::motion_runs::{ModeSource, ModelHold, ShaperRequest};
    let request = ShaperRequest {
        kind: ShaperKind::Zvd,
        modes: ModeSource::Model {
            count: 2,
            hold: ModelHold::Pd,
        },
        options: ShaperOptions::default(),
    };
    flexarm_study::motion_runs::design_shaping(designs, reference, &request).expect("the thesis arm's modes")
}

/// `reference` through `shaping` under PD for `duration_s`, as the bench's iterations.
fn pd_runs(
    bencher: divan::Bencher,
    designs: &Designs,
    reference: &flexarm_model::motion::Reference,
    shaping: &flexarm_control::shaping::command::Shaping,
    duration_s: f64,
) {
    let mut experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
    experiment.duration_s = Some(duration_s);
    bencher.bench_local(|| {
        flexarm_study::motion_runs::run_motion(
            designs,
            None,
            &experiment,
            reference.clone(),
            shaping.clone(),
            &mut |_| {},
        )
        .expect("the run")
    });
}
