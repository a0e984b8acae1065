//! One step of each controller with its observer (Table 11.1's computation
//! cost): median time of `update` on a stream of measurements like the end
//! posture of the standard test with vibration. The maximum sampling rate on
//! one core is 1 / median.

use flexarm_core::control::{Controller, JointReference, Measurement};
use flexarm_core::controllers::{ControllerChoice, Designs};
use flexarm_core::robots;
use std::sync::OnceLock;

fn main() {
    divan::main();
}

/// Designs (gain schedules) shared by all benches, built once.
fn designs() -> &'static Designs {
    static DESIGNS: OnceLock<Designs> = OnceLock::new();
    DESIGNS.get_or_init(|| Designs::new(&robots::thesis()))
}

const STREAM: usize = 1000;

fn measurements(period_s: f64) -> Vec<Measurement> {
    (0..STREAM)
        .map(|k| {
            let t = k as f64 * period_s;
            let wobble = (2.0 * std::f64::consts::PI * 2.8 * t).sin();
            Measurement {
                time_s: t,
                joint_angles_rad: [0.70 + 1e-3 * wobble, 0.87 - 1e-3 * wobble, -0.70 + 5e-4 * wobble],
                tip_accelerations_m_s2: [0.3 * wobble, -0.2 * wobble, 0.5 * wobble, 0.4 * wobble],
            }
        })
        .collect()
}

/// `update` of the controller named by `key`, cycling through the stream.
#[divan::bench(args = ["pd", "pd-high", "lqr", "gs-lqr", "mrac", "inv-gs"], sample_count = 100, sample_size = 1000)]
fn controller_update(bencher: divan::Bencher, key: &str) {
    let choice = ControllerChoice::from_key(key).expect("a known controller");
    let mut controller: Box<dyn Controller + Send> = choice.build(designs()).expect("thesis designs");
    let stream = measurements(controller.sample_period_s());
    let reference = JointReference {
        angles_rad: [0.70, 0.87, -0.70],
        ..Default::default()
    };
    controller.reset(&stream[0], &reference);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % STREAM;
        controller.update(divan::black_box(&stream[k]), &reference)
    });
}
