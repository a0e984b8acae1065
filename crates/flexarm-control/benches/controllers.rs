//! One step of each controller with its observer (Table 11.1's computation
//! cost): median time of `update` on `controllers::cost_probe`'s measurements
//! (the standard test's end posture with vibration). The maximum sampling
//! rate on one core is 1 / median.
//!
//! Timings on a shared machine drift by up to 1.7x between runs; the
//! instruction count of a step does not. It is read with callgrind from the
//! built bench (the count of the `update` calls over `--sample-count 2
//! --sample-size 1000`, i.e. divided by 2000):
//! `valgrind --tool=callgrind --toggle-collect='*LqrController*Controller*update*'
//! target/release/deps/controllers-<hash> --bench --sample-count 2 --sample-size 1000
//! --exact controllers::controller_update::gs-lqr`.

use flexarm_control::Controller;
use flexarm_control::ThesisMeasurement;
use flexarm_control::controllers::{ControllerChoice, Designs, cost_probe};
use flexarm_model::robots;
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

/// `update` of the controller named by `key`, cycling through the stream.
#[divan::bench(args = ["pd", "pd-high", "lqr", "gs-lqr", "mrac", "inv-gs"], sample_count = 100, sample_size = 1000)]
fn controller_update(bencher: divan::Bencher, key: &str) {
    let choice = ControllerChoice::from_key(key).expect("a known controller");
    let mut controller: Box<dyn Controller + Send> = choice.build(designs()).expect("thesis designs");
    let (reference, stream) = cost_probe(controller.sample_period_s(), STREAM);
    controller.reset(&stream[0], &reference);
    let (mut k, mut volts) = (0, [0.0; 3]);
    bencher.bench_local(|| {
        k = (k + 1) % STREAM;
        controller.update(divan::black_box(&stream[k]), &reference, &mut volts);
        volts
    });
}

/// `update` of the observer named by `key` (`flexarm observe`'s names) at
/// 1 kHz on the same stream, the previous voltages held at zero: the cost an
/// observer adds to a controller step.
#[divan::bench(args = ["linear", "ls", "quasi-linear", "sliding"], sample_count = 100, sample_size = 1000)]
fn observer_update(bencher: divan::Bencher, key: &str) {
    use flexarm_control::observers::Observer;
    use flexarm_control::observers::least_squares::{LeastSquaresConfig, LeastSquaresEstimator};
    use flexarm_control::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
    use flexarm_control::observers::quasi_linear::{QuasiLinearConfig, QuasiLinearObserver};
    use flexarm_control::observers::sliding::{SlidingObserver, THESIS_SWITCHING_GAIN};
    let nominal = designs().nominal().expect("the thesis model");
    let period = 1e-3;
    let mut observer: Box<dyn Observer> = match key {
        "linear" => Box::new(LinearizedEstimator::new(
            LinearizedEstimatorConfig::thesis(),
            nominal,
        )),
        "ls" => Box::new(LeastSquaresEstimator::new(LeastSquaresConfig::thesis(), nominal)),
        "quasi-linear" => Box::new(
            QuasiLinearObserver::new(&QuasiLinearConfig::thesis(period), nominal).expect("thesis design"),
        ),
        _ => Box::new(
            SlidingObserver::new(&QuasiLinearConfig::thesis(period), THESIS_SWITCHING_GAIN, nominal)
                .expect("thesis design"),
        ),
    };
    let (_, stream) = cost_probe(period, STREAM);
    let stream: Vec<_> = stream.iter().map(ThesisMeasurement::from_sized).collect();
    observer.reset(&stream[0]);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % STREAM;
        observer
            .update(divan::black_box(&stream[k]), &[0.0; 3])
            .joint_velocities_rad_s
    });
}

/// `update` of the encoder-only Kalman observer of any arm
/// (`observers::arm_kalman`, with its input-disturbance states) at 5 kHz,
/// the rate of the PD it watches in `flexarm observe`, on the same stream:
/// on the reduced model (14 + 3 states) and on `thesis-high-order` (24 + 3).
#[divan::bench(args = ["thesis", "thesis-high-order"], sample_count = 100, sample_size = 1000)]
fn arm_kalman_update(bencher: divan::Bencher, robot: &str) {
    use flexarm_control::observers::ArmObserver;
    use flexarm_control::observers::arm_kalman::{ArmKalmanConfig, ArmKalmanObserver};
    let arm = robots::embedded_arm(robot)
        .expect("an embedded robot")
        .expect("it builds");
    let period = 2e-4;
    let config = ArmKalmanConfig::for_arm(&*arm, vec![0.0, 0.0, std::f64::consts::FRAC_PI_2], period);
    let mut observer = ArmKalmanObserver::new(&config, arm).expect("a detectable design");
    let (_, stream) = cost_probe(period, STREAM);
    let mut estimate = observer.new_estimate();
    observer.reset(&stream[0]);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % STREAM;
        observer.update(divan::black_box(&stream[k]), &[0.0; 3], &mut estimate);
        estimate.vibration_m[0]
    });
}

/// The gain kernel alone, u = −K x with K fixed or looked up in the schedule
/// at the probe's posture: the part the C peers time (24 and 40 ns). Called
/// from outside a controller sample, so this is the portable (baseline SSE2)
/// variant; the controller steps above run the AVX one.
#[divan::bench(args = ["fixed", "scheduled"], sample_count = 100, sample_size = 1000)]
fn gain_feedback(bencher: divan::Bencher, key: &str) {
    let (reference, stream) = cost_probe(1e-3, STREAM);
    let stream: Vec<_> = stream.iter().map(ThesisMeasurement::from_sized).collect();
    let states: Vec<[f64; 14]> = stream
        .iter()
        .map(|m| {
            let mut x = [0.0; 14];
            for j in 0..3 {
                x[7 + j] = m.joint_angles_rad[j] - reference.angles_rad[j];
            }
            x[10..14].copy_from_slice(&m.tip_accelerations_m_s2.map(|a| 1e-4 * a));
            x
        })
        .collect();
    let fixed = designs().fixed_lqr().expect("thesis design");
    let schedule = designs().schedule(1e-3).expect("thesis schedule");
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % STREAM;
        let x = divan::black_box(&states[k]);
        if key == "fixed" {
            fixed.feedback(x)
        } else {
            schedule.feedback(stream[k].joint_angles_rad[1], stream[k].joint_angles_rad[2], x)
        }
    });
}

/// The whole gain schedule of §8.7: discrete LQR (1 kHz, eqs 8.8 and 8.9) at
/// 21 × 32 configurations over the joint limits, on all cores.
#[divan::bench(sample_count = 5)]
fn gain_schedule_thesis_grid() {
    let model = robots::thesis();
    let design = flexarm_control::gain_schedule::ScheduleDesign::thesis(&model);
    divan::black_box(flexarm_control::gain_schedule::GainSchedule::build(&model, &design).unwrap());
}
