//! One controller cycle (write the outputs, the arm runs 1 ms, read the
//! inputs) on the thesis arm with its accelerometers (4 samples a period):
//! in-process, and to a plant on another thread over loopback UDP (issue
//! 14's goal: ≤ 50 µs median for the remote round trip). The difference is
//! the protocol's cost.

use flexarm_model::ArmModel;
use flexarm_rt::hardware::ArmHardware;
use flexarm_rt::io::{Converter, HardwareInfo, RawInputs, RawOutputs};
use flexarm_rt::remote::{
    PlantServer, PlantSettings, RemoteConfig, RemoteHardware, RunningServer, ServerConfig,
};
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use std::sync::Arc;

fn main() {
    divan::main();
}

fn arm() -> Arc<dyn ArmModel> {
    Arc::new(flexarm_model::robots::thesis())
}

fn settings() -> PlantSettings {
    PlantSettings {
        period_s: 1e-3,
        accelerometers: Some(AccelerometerConfig::default()),
        accelerometer_adc: Converter::Ideal,
        dac: Converter::Ideal,
        initial_angles_rad: vec![0.0, 0.3, -0.4],
    }
}

/// Cycle `k`'s outputs: half a volt of sines, brakes off, heartbeat toggling.
fn outputs_of(info: &HardwareInfo, k: u64, outputs: &mut RawOutputs) {
    outputs.sequence = k + 1;
    outputs.heartbeat = k % 2;
    for j in 0..info.joints {
        outputs.dac_counts[j] = 0.5 * (7e-3 * k as f64 + j as f64).sin();
    }
    outputs.brakes_engaged.fill(false);
    outputs.amplifiers_enabled.fill(true);
}

/// Write, then read, `bencher`'s iterations on an active `hardware`.
fn cycles(bencher: divan::Bencher, hardware: &mut dyn ArmHardware) {
    hardware.configure().unwrap();
    hardware.activate().unwrap();
    let info = hardware.info().clone();
    let mut inputs = RawInputs::sized(&info);
    let mut outputs = RawOutputs::safe(&info);
    hardware.read(&mut inputs).unwrap();
    let mut k = 0;
    bencher.bench_local(|| {
        outputs_of(&info, k, &mut outputs);
        k += 1;
        hardware.write(&outputs).unwrap();
        hardware.read(&mut inputs).unwrap();
        inputs.encoder_counts[0]
    });
}

/// The same cycle on the arm in this thread.
#[divan::bench(sample_count = 200, sample_size = 20)]
fn in_process_cycle(bencher: divan::Bencher) {
    let s = settings();
    let plant = Plant::new(arm(), Integrator::Rk4 { step_s: 1e-4 }, PlantOptions::default());
    let initial = PlantState::at_rest(&*arm(), &s.initial_angles_rad);
    let boards = SimulatedBoards::default();
    let mut hardware = SimulatedHardware::new(plant, initial, s.accelerometers, s.period_s, boards).unwrap();
    cycles(bencher, &mut hardware);
}

/// One Write → Inputs round trip to the plant on another thread over
/// loopback UDP (the plant integrates the period in between).
#[divan::bench(sample_count = 200, sample_size = 20)]
fn remote_cycle(bencher: divan::Bencher) {
    let (server, mut remote) = connected();
    cycles(bencher, &mut remote);
    drop(remote);
    server.stop().unwrap();
}

/// The protocol's round trip alone: a Read → Inputs exchange (the plant
/// reads its boards without advancing), issue 14 §6's ≤ 50 µs median.
#[divan::bench(sample_count = 200, sample_size = 20)]
fn remote_read_round_trip(bencher: divan::Bencher) {
    let (server, mut remote) = connected();
    remote.configure().unwrap();
    let mut inputs = RawInputs::sized(remote.info());
    bencher.bench_local(|| remote.read(&mut inputs).unwrap());
    drop(remote);
    server.stop().unwrap();
}

/// A plant on its own thread and a patient client connected to it (divan
/// pauses between samples: no watchdog, a long timeout, no retransmission).
fn connected() -> (RunningServer, RemoteHardware) {
    let config = ServerConfig {
        watchdog_timeout_s: 3600.0,
        ..ServerConfig::default()
    };
    let server = PlantServer::bind("127.0.0.1:0", arm(), config)
        .unwrap()
        .spawn()
        .unwrap();
    let patient = RemoteConfig {
        timeout_s: 1.0,
        retries: 0,
    };
    let remote = RemoteHardware::connect(server.address(), &settings(), patient).unwrap();
    (server, remote)
}
