//! What one controller step costs on this machine (Table 11.1's "maximum
//! allowable sampling rate"): a measurement taken when asked, not a test.

use flexarm_core::control::{JointReference, Measurement};
use flexarm_core::controllers::{ControllerChoice, Designs};
use std::time::Instant;

/// Median wall time of one `update` (ns) over several batches, on a
/// measurement stream like the standard test's end posture with vibration.
pub fn median_update_ns(controller: ControllerChoice, designs: &Designs) -> anyhow::Result<f64> {
    let mut c = controller.build(designs)?;
    let period = c.sample_period_s();
    let reference = JointReference {
        angles_rad: [0.70, 0.87, -0.70],
        ..Default::default()
    };
    let measurement = |k: usize| {
        let t = k as f64 * period;
        let wobble = (2.0 * std::f64::consts::PI * 2.8 * t).sin();
        Measurement {
            time_s: t,
            joint_angles_rad: [0.70 + 1e-3 * wobble, 0.87 - 1e-3 * wobble, -0.70 + 5e-4 * wobble],
            tip_accelerations_m_s2: [0.3 * wobble, -0.2 * wobble, 0.5 * wobble, 0.4 * wobble],
        }
    };
    const BATCH: usize = 20_000;
    let stream: Vec<Measurement> = (0..BATCH).map(measurement).collect();
    c.reset(&stream[0], &reference);
    let mut batches = Vec::new();
    let mut sink = 0.0;
    for _ in 0..7 {
        let started = Instant::now();
        for m in &stream {
            sink += c.update(m, &reference)[1];
        }
        batches.push(started.elapsed().as_secs_f64() * 1e9 / BATCH as f64);
    }
    std::hint::black_box(sink);
    batches.sort_by(f64::total_cmp);
    Ok(batches[batches.len() / 2])
}
