//! `flexarm plant` as its own process: a controller drives it over the
//! protocol, and when the process is killed the controller's next call is
//! a Timeout or Disconnected within its bound, not a hang or a panic.

mod common;

use common::flexarm;
use flexarm_rt::hardware::{ArmHardware, HardwareError};
use flexarm_rt::io::{Converter, RawInputs, RawOutputs};
use flexarm_rt::remote::{PlantSettings, RemoteConfig, RemoteHardware};
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::time::Instant;

/// `flexarm plant --listen 127.0.0.1:0` started, and the address it printed.
fn start_plant() -> (Child, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(["plant", "--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("{line:?}"))
        .parse()
        .unwrap();
    (child, address)
}

fn settings() -> PlantSettings {
    PlantSettings {
        period_s: 1e-3,
        accelerometers: None,
        accelerometer_adc: Converter::Ideal,
        dac: Converter::twelve_bit(10.0),
        initial_angles_rad: vec![0.0, 0.2, -0.3],
    }
}

#[test]
fn a_killed_plant_is_a_timeout_or_disconnected_within_the_bound() {
    let (mut child, address) = start_plant();
    let config = RemoteConfig {
        timeout_s: 0.2,
        retries: 2,
    };
    let mut remote = RemoteHardware::connect(address, &settings(), config).unwrap();
    assert_eq!(remote.info().joints, 3);
    assert_eq!(remote.info().name, "thesis");
    remote.configure().unwrap();
    remote.activate().unwrap();
    let info = remote.info().clone();
    let (mut inputs, mut outputs) = (RawInputs::sized(&info), RawOutputs::safe(&info));
    outputs.brakes_engaged.fill(false);
    outputs.amplifiers_enabled.fill(true);
    for k in 0..300u64 {
        remote.read(&mut inputs).unwrap();
        assert_eq!(inputs.sequence, k);
        outputs.sequence = k + 1;
        outputs.heartbeat = k % 2;
        outputs.dac_counts.fill(info.dac.to_counts(0.5));
        remote.write(&outputs).unwrap();
    }
    remote.read(&mut inputs).unwrap();
    // 300 periods of 1 ms on the plant's clock, the D/A's 12-bit counts applied.
    assert!((inputs.time_s - 0.3).abs() < 1e-9, "{}", inputs.time_s);
    child.kill().unwrap();
    child.wait().unwrap();
    outputs.sequence = 301;
    let start = Instant::now();
    let result = remote.write(&outputs);
    let elapsed_s = start.elapsed().as_secs_f64();
    assert!(
        matches!(
            result,
            Err(HardwareError::Timeout { .. } | HardwareError::Disconnected(_))
        ),
        "{result:?}"
    );
    assert!(elapsed_s <= config.bound_s() + 0.25, "{elapsed_s} s");
}

/// SIGTERM ends the plant cleanly: exit 0, its counts on stderr.
#[cfg(unix)]
#[test]
fn sigterm_stops_the_plant_cleanly() {
    let (child, address) = start_plant();
    let remote = RemoteHardware::connect(address, &settings(), RemoteConfig::default());
    assert!(remote.is_ok());
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(stderr.contains("plant stopped: 1 requests"), "{stderr}");
}

#[test]
fn a_non_loopback_address_needs_allow_remote() {
    let out = flexarm(&["plant", "--listen", "0.0.0.0:0"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("not a loopback address") && stderr.contains("--allow-remote"),
        "{stderr}"
    );
}
