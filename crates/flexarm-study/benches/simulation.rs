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
