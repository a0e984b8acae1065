//! Speed of the standard manoeuvre, plant and controller together.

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
