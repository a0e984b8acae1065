//! Non-collocated control damps what collocated PD cannot (Chapter 8, §11.3.2):
//! with the tip accelerometers and the linearised estimator in the loop, the
//! LQR controllers take the vibration energy out of the end point faster than
//! the PD of Table 7.1 after the same impulse.

use flexarm_core::controllers::{ControllerChoice, Designs};
use flexarm_core::experiments::{self, DISTURBANCE_TIME_S, Experiment, StandardTest};
use flexarm_core::{metrics, robots};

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
    use flexarm_core::sensors::AccelerometerConfig;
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
