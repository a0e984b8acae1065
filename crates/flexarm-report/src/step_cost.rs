//! What one controller step costs on this machine (Table 11.1's "maximum
//! allowable sampling rate"): a measurement taken when asked, not a test.

use flexarm_control::controllers::{BuildError, ControllerChoice, Designs, cost_probe};
use std::time::Instant;

/// Median wall time of one `update` (ns) over several batches of
/// [`cost_probe`]'s measurements, and the controller's sample period (s).
pub fn median_update_ns(controller: ControllerChoice, designs: &Designs) -> Result<(f64, f64), BuildError> {
    let mut c = controller.build(designs)?;
    const BATCH: usize = 20_000;
    let (reference, stream) = cost_probe(c.sample_period_s(), BATCH);
    c.reset(&stream[0], &reference);
    let mut batches = Vec::new();
    let (mut sink, mut volts) = (0.0, [0.0; 3]);
    for _ in 0..7 {
        let started = Instant::now();
        for m in &stream {
            c.update(m, &reference, &mut volts);
            sink += volts[1];
        }
        batches.push(started.elapsed().as_secs_f64() * 1e9 / BATCH as f64);
    }
    std::hint::black_box(sink);
    batches.sort_by(f64::total_cmp);
    Ok((batches[batches.len() / 2], c.sample_period_s()))
}
