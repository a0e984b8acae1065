//! Controllers and observers of flexarm-control in closed loop with the
//! simulated arm: what only a simulation with the plant and sensors can show.

use flexarm_control::mrac::{MracConfig, MracController};
use flexarm_control::observers::phase_compensation::{PhaseCompensation, PhaseCompensator};
use flexarm_model::robots;
use flexarm_model::trajectory::{STANDARD_END_DEG, STANDARD_START_DEG, standard_manoeuvre};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::{AccelerometerConfig, CHANNELS, TipAccelerometers};
use flexarm_sim::sim::RunConfig;
use std::f64::consts::TAU;
use std::sync::Arc;

/// The standard manoeuvre (0°, 90°, 0°) → (40°, 50°, −40°) in 1 s on the
/// simulated arm (payload as designed, accelerometers on, friction in the
/// plant): every joint ends within 0.2° of the target; the end point is
/// inside the settle band of eq 11.4 (±2.5 mm) from the thesis' MRAC
/// settling time on (Table 11.2: T_r = 1 s plus the larger of T_y 3.8 s and
/// T_z 4.5 s); and the motion stays bounded (vibration under 10 cm, finite
/// commands).
#[test]
fn standard_manoeuvre_reaches_the_target() {
    let model = robots::thesis();
    let mut controller = MracController::new(MracConfig::thesis(), &model).unwrap();
    let config = RunConfig {
        duration_s: 6.0,
        log_period_s: 1e-2,
        initial_state: PlantState::at_rest(&model, &STANDARD_START_DEG.map(f64::to_radians)),
        trajectory: standard_manoeuvre().into(),
        shaping: Default::default(),
        impulse: None,
        accelerometers: Some(AccelerometerConfig::default()),
    };
    let plant = Plant::new(Arc::new(model), Integrator::default(), PlantOptions::default());
    let log = flexarm_rt::simulation::run(plant, &mut controller, &config, &mut |_| {}).unwrap();
    let last = log.rows.last().unwrap();
    let errors_deg: [f64; 3] =
        std::array::from_fn(|j| last.joint_angles_rad[j].to_degrees() - STANDARD_END_DEG[j]);
    let peak_vibration = |from_s: f64| {
        log.rows
            .iter()
            .filter(|r| r.time_s >= from_s)
            .flat_map(|r| r.tip_vibration_m)
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    assert!(errors_deg.iter().all(|e| e.abs() < 0.2), "{errors_deg:?}");
    assert!(peak_vibration(1.0 + 4.5) < 2.5e-3, "{}", peak_vibration(5.5));
    assert!(peak_vibration(0.0) < 0.1, "{}", peak_vibration(0.0));
    assert!(
        log.rows
            .iter()
            .all(|r| r.voltages_v.iter().all(|v| v.is_finite()))
    );
}

/// Noise-free, bias-free sensors at 4 kHz, averaged over 1 ms, the arm
/// held still: a reading a0 cos(ωt) comes out of sensor and compensation
/// with the phase of HP_0.2Hz · LP_40Hz at 3 Hz (5.41° − 6.09°) less the
/// averaging's 1.5 samples (0.41°): −1.08°, against 21.44° uncompensated;
/// both to within 0.05° (the closed form is the analog filters', the
/// sensor and compensation are bilinear at 4 kHz and 1 kHz). A constant
/// reading offset switched on is still rejected.
#[test]
fn compensated_reading_has_the_slow_high_pass_phase() {
    let sensors = AccelerometerConfig {
        noise_std_m_s2: 0.0,
        bias_m_s2: [0.0; CHANNELS],
        ..AccelerometerConfig::default()
    };
    let theta = [0.0, 0.4, 0.3];
    let gravity = [9.81 * 0.4f64.cos(), 0.0, 9.81 * 0.7f64.cos(), 0.0];
    let run = |compensated: bool, offset: f64| {
        let mut accelerometers = TipAccelerometers::new(sensors, CHANNELS).unwrap();
        accelerometers.settle(&gravity);
        let mut c = PhaseCompensator::new(PhaseCompensation::thesis_sensors(), 9.81, 1e-3);
        c.reset(&theta);
        let omega = TAU * 3.0;
        let (mut in_phase, mut quadrature, mut last) = (0.0, 0.0, [0.0; CHANNELS]);
        for k in 0..30_000 {
            let mut sum = [0.0; CHANNELS];
            for i in 0..4 {
                let t = (4 * k + i) as f64 / 4000.0;
                let wave = if offset == 0.0 {
                    0.5 * (omega * t).cos()
                } else {
                    offset
                };
                let force = [gravity[0] + wave, wave, gravity[2] + wave, wave];
                let (mut raw, mut r) = ([0.0; CHANNELS], [0.0; CHANNELS]);
                accelerometers.sample_into(t, &force, &mut raw, &mut r);
                (0..CHANNELS).for_each(|ch| sum[ch] += 0.25 * r[ch]);
            }
            last = if compensated { c.update(&theta, &sum) } else { sum };
            // The output at the end of controller period k, 1 ms after its start.
            let t_end = (4 * k + 3) as f64 / 4000.0;
            if k >= 20_000 {
                in_phase += last[2] * (omega * t_end).cos();
                quadrature -= last[2] * (omega * t_end).sin();
            }
        }
        (quadrature.atan2(in_phase).to_degrees(), last)
    };
    let (after, _) = run(true, 0.0);
    let (before, _) = run(false, 0.0);
    approx::assert_abs_diff_eq!(after, 5.41 - 6.09 - 0.41, epsilon = 0.05);
    approx::assert_abs_diff_eq!(before, 27.94 - 6.09 - 0.41, epsilon = 0.05);
    // A 0.3 m/s² offset from t = 0 on, 30 s later: 27 decay times 1/(ζω_c) = 1.13 s of the 0.2 Hz poles.
    let (_, offset_left) = run(true, 0.3);
    assert!(offset_left.iter().all(|v| v.abs() < 1e-6), "{offset_left:?}");
}
