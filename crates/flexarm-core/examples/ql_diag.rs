use flexarm_core::accelerometers::tip_specific_force;
use flexarm_core::control::pd::{PdConfig, PdController};
use flexarm_core::control::{Controller, Measurement};
use flexarm_core::dynamics;
use flexarm_core::observers::quasi_linear::{QuasiLinearConfig, QuasiLinearObserver};
use flexarm_core::observers::sliding::{SlidingObserver, THESIS_SWITCHING_GAIN};
use flexarm_core::observers::tip_velocities::sensor_velocities;
use flexarm_core::observers::{Observer, StateEstimate};
use flexarm_core::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_core::robots;
use flexarm_core::sensors::{AccelerometerConfig, TipAccelerometers};
use flexarm_core::trajectory::Trajectory;

fn main() {
    let model = robots::thesis();
    let pd_cfg = PdConfig::thesis_high();
    let t = pd_cfg.sample_period_s;
    let start = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
    let traj = Trajectory::hold(start)
        .then_hold(1.5)
        .unwrap()
        .then_step(start.map(|a| a + 0.5), 1.0)
        .unwrap()
        .then_hold(2.0)
        .unwrap()
        .then_step(start, 1.0)
        .unwrap()
        .then_hold(1.5)
        .unwrap();
    let mut pd = PdController::new(pd_cfg, &model);
    let alpha: Option<f64> = std::env::var("ALPHA").ok().map(|v| v.parse().unwrap());
    let qw: f64 = std::env::var("QW").ok().map_or(10.0, |v| v.parse().unwrap());
    let cfg = QuasiLinearConfig {
        min_decay_rate_per_s: alpha,
        process_weight: qw,
        ..QuasiLinearConfig::thesis(t)
    };
    let mut a = QuasiLinearObserver::new(&cfg, &model).unwrap();
    let mut b = QuasiLinearObserver::new(
        &QuasiLinearConfig {
            sensing: flexarm_core::observers::quasi_linear::TipVelocitySensing::Direct,
            ..cfg
        },
        &model,
    )
    .unwrap();
    let angles_only = QuasiLinearConfig {
        output_weights: [0.05, 0.05, 0.05, 1e9, 1e9, 1e9, 1e9],
        ..cfg
    };
    let mut c = QuasiLinearObserver::new(&angles_only, &model).unwrap();
    let mut s = SlidingObserver::new(&cfg, THESIS_SWITCHING_GAIN, &model).unwrap();
    let mut plant = Plant::new(
        model.clone(),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions {
            joint_friction: std::env::var("NOFRIC").is_err(),
            ..PlantOptions::default()
        },
    );
    let mut state = PlantState::at_rest(&model, start);
    let mut sensors = TipAccelerometers::new(AccelerometerConfig {
        sample_rate_hz: 1.0 / t,
        ..Default::default()
    })
    .unwrap();
    let mut readings = [0.0; 4];
    let meas = |state: &PlantState, r: [f64; 4]| Measurement {
        time_s: state.time_s,
        tip_accelerations_m_s2: r,
        joint_angles_rad: std::array::from_fn(|j| {
            let cnt = model.joints[j].encoder_resolution_rad;
            (state.q[j] / cnt).round() * cnt
        }),
    };
    let m0 = meas(&state, readings);
    pd.reset(&m0, &traj.sample(0.0));
    for o in [&mut a as &mut dyn Observer, &mut b, &mut c, &mut s] {
        o.reset(&m0);
    }
    let n = (traj.end_time_s() / t).round() as usize;
    let mut volts = [0.0; 3];
    let mut se = [[0.0f64; 8]; 4];
    let mut st = [0.0f64; 8];
    let mut cnt = 0.0;
    let mut prev_vib = [0.0; 4];
    for k in 0..n {
        let time = k as f64 * t;
        state.time_s = time;
        let m = meas(&state, readings);
        let sv = sensor_velocities(&model, &state.q, &state.qd).along_axes_m_s;
        let ests: [StateEstimate; 4] = [
            a.update(&m, &volts),
            b.update_with_tip_velocities(time, &m.joint_angles_rad, &sv, &volts),
            c.update(&m, &volts),
            s.update(&m, &volts),
        ];
        let cmd = pd.update(&m, &traj.sample(time));
        volts = std::array::from_fn(|j| {
            cmd[j].clamp(-model.joints[j].voltage_limit_v, model.joints[j].voltage_limit_v)
        });
        let theta = [state.q[0], state.q[1], state.q[2]];
        let sag = dynamics::static_deflection(&model, &theta).unwrap();
        let vib: [f64; 4] = std::array::from_fn(|i| state.q[3 + i] - sag[i]);
        let vib_rate: [f64; 4] = std::array::from_fn(|i| (vib[i] - prev_vib[i]) / t);
        prev_vib = vib;
        if time >= 1.5 {
            cnt += 1.0;
            for j in 0..3 {
                st[j] += state.qd[j].powi(2);
            }
            for i in 0..4 {
                st[3 + i] += vib_rate[i].powi(2);
            }
            for (o, e) in ests.iter().enumerate() {
                for j in 0..3 {
                    se[o][j] += (e.joint_velocities_rad_s[j] - state.qd[j]).powi(2);
                }
                for i in 0..4 {
                    se[o][3 + i] += (e.vibration_rates_m_s[i] - vib_rate[i]).powi(2);
                }
                se[o][7] += (0..4).map(|i| (e.vibration_m[i] - vib[i]).powi(2)).sum::<f64>();
            }
        }
        let qdd0 = plant.accelerations(&state, &volts);
        let _ = qdd0;
        plant.advance(&mut state, &volts, t).unwrap();
        let qdd = plant.accelerations(&state, &volts);
        readings = sensors.sample(&tip_specific_force(&model, &state.q, &state.qd, &qdd));
    }
    let names = ["ql readings", "ql exact v", "ql angles-only", "sliding"];
    println!(
        "{:<16} thd1 thd2 thd3 (rad/s) | vib rates (mm/s) | vib norm (mm)",
        ""
    );
    for o in 0..4 {
        let r: Vec<f64> = se[o].iter().map(|x| (x / cnt).sqrt()).collect();
        println!(
            "{:<16} {:.3} {:.3} {:.3} | {:.1} {:.1} {:.1} {:.1} | {:.2}",
            names[o],
            r[0],
            r[1],
            r[2],
            1e3 * r[3],
            1e3 * r[4],
            1e3 * r[5],
            1e3 * r[6],
            1e3 * r[7]
        );
    }
    let r: Vec<f64> = st.iter().map(|x| (x / cnt).sqrt()).collect();
    println!(
        "{:<16} {:.3} {:.3} {:.3} | {:.1} {:.1} {:.1} {:.1}",
        "true",
        r[0],
        r[1],
        r[2],
        1e3 * r[3],
        1e3 * r[4],
        1e3 * r[5],
        1e3 * r[6]
    );
}
