//! Non-collocated control damps what collocated PD cannot (Chapter 8, §11.3.2):
//! with the tip accelerometers and the linearised estimator in the loop, the
//! LQR controllers take the vibration energy out of the end point faster than
//! the PD of Table 7.1 after the same impulse.

use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_model::robots;
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::RunLog;
use flexarm_study::experiments::{self, DISTURBANCE_TIME_S, Experiment, StandardTest};
use flexarm_study::metrics;

/// ∫ δ² dt (mm²·s) over the 4 s after the impulse, [y, z]: a shorter window
/// than Table 11.3's 10 s (whose measure is then n/a), to keep the test quick.
fn energies(designs: &Designs, controller: ControllerChoice) -> [f64; 2] {
    let mut e = Experiment::new(StandardTest::Disturbance, controller);
    e.duration_s = Some(DISTURBANCE_TIME_S + 4.0);
    let result = experiments::run_with(designs, &e, &mut |_| {}).unwrap();
    let signals = &result.log.signals;
    let t: Vec<f64> = signals.iter().map(|s| s.time_s).collect();
    std::array::from_fn(|a| {
        let x: Vec<f64> = signals.iter().map(|s| 1e3 * s.tip_vibration_m[a]).collect();
        metrics::energy(&t, &x, DISTURBANCE_TIME_S, DISTURBANCE_TIME_S + 4.0)
    })
}

#[test]
fn lqr_and_gs_lqr_remove_more_vibration_energy_than_pd() {
    let designs = Designs::new(&robots::thesis());
    let pd = energies(&designs, ControllerChoice::Pd);
    for controller in [ControllerChoice::Lqr, ControllerChoice::GsLqr] {
        let lqr = energies(&designs, controller);
        for axis in 0..2 {
            assert!(
                lqr[axis] < 0.6 * pd[axis],
                "{controller:?} axis {axis}: {} vs PD {}",
                lqr[axis],
                pd[axis]
            );
        }
    }
}

/// The accelerometers have been on before the run: holding the end posture
/// without noise or impulse, GS-LQR keeps the tip still from the first sample
/// (the band-pass starts settled; unsettled, its step response to gravity
/// shook the tip by about 5 mm in the first half second).
#[test]
fn gs_lqr_holds_still_from_the_start() {
    use flexarm_sim::sensors::AccelerometerConfig;
    let designs = Designs::new(&robots::thesis());
    let mut e = Experiment::new(StandardTest::Disturbance, ControllerChoice::GsLqr);
    e.duration_s = Some(0.45);
    e.impulse_n_s = [0.0, 0.0];
    e.accelerometers = Some(AccelerometerConfig {
        noise_std_m_s2: 0.0,
        ..AccelerometerConfig::default()
    });
    let run = experiments::run_with(&designs, &e, &mut |_| {}).unwrap();
    let peak = run
        .log
        .rows
        .iter()
        .flat_map(|r| r.tip_vibration_m)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    // The dither's 100 Hz torque ripple shakes the tip a little; the bias is
    // settled too, so what remains is well under a millimetre.
    assert!(peak < 0.5e-3, "peak vibration {} mm", 1e3 * peak);
}

/// A run with accelerometers is reproducible from its seed, and the
/// readings the controller gets jump when the impulse hits the tip.
#[test]
fn accelerometer_readings_are_reproducible_and_see_the_impulse() {
    let model = robots::thesis();
    let mut e = Experiment::new(StandardTest::Disturbance, ControllerChoice::Pd);
    e.duration_s = Some(1.5);
    e.accelerometers = Some(AccelerometerConfig::default());
    let a = experiments::run(&model, &e, &mut |_| {}).unwrap();
    let b = experiments::run(&model, &e, &mut |_| {}).unwrap();
    assert_eq!(a.log, b.log);
    let mut quiet = e.clone();
    quiet.impulse_n_s = [0.0, 0.0];
    let q = experiments::run(&model, &quiet, &mut |_| {}).unwrap();
    let rms = |log: &RunLog, channel: usize| {
        let v: Vec<f64> = log
            .rows
            .iter()
            .filter(|r| r.time_s >= 0.6)
            .map(|r| r.tip_accelerations_m_s2[channel])
            .collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    };
    // Against the same run without the impulse (noise, dither tremor, the
    // filters' start-up transient), the forearm's readings stand out clearly.
    for channel in [2, 3] {
        let (hit, calm) = (rms(&a.log, channel), rms(&q.log, channel));
        assert!(hit > 3.0 * calm, "channel {channel}: {hit} vs {calm}");
    }
}
