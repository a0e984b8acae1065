//! The remote plant on a thread over loopback: it loses nothing against
//! the in-process arm, its watchdog holds the arm when the Writes stop,
//! it serves one controller at a time, and a silent plant is a Timeout.

mod common;

use common::plant::*;
use flexarm_rt::hardware::{ArmHardware, HardwareError};
use flexarm_rt::io::{RawInputs, RawOutputs};
use flexarm_rt::remote::{RemoteConfig, RemoteHardware, ServerConfig};
use flexarm_sim::plant::PlantOptions;
use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Patient enough for a loaded test machine: nothing here is about timing.
const PATIENT: RemoteConfig = RemoteConfig {
    timeout_s: 0.5,
    retries: 3,
};

/// 2000 cycles (2 s of the arm, with 4 accelerometer samples a period):
/// every read over the protocol equals the in-process arm's, bit for bit.
#[test]
fn the_remote_arm_reads_bit_for_bit_what_the_in_process_arm_reads() {
    let server = serve(5.0);
    let mut remote = RemoteHardware::connect(server.address(), &settings(), PATIENT).unwrap();
    let mut local = direct(&settings());
    assert_eq!(remote.info(), local.info());
    let cycles = 2000;
    let over_the_wire = run(&mut remote, cycles);
    let in_process = run(&mut local, cycles);
    assert_eq!(over_the_wire.len(), cycles as usize + 1);
    assert_eq!(bits(&over_the_wire), bits(&in_process));
    // The arm moved, and the last read is the last write's reply.
    assert_ne!(
        over_the_wire[0].encoder_counts,
        over_the_wire[2000].encoder_counts
    );
    assert_eq!(over_the_wire[2000].sequence, cycles);
    assert!(
        over_the_wire
            .iter()
            .all(|r| r.watchdog_tripped.iter().all(|&t| !t))
    );
    let c = remote.counters();
    assert_eq!(c.timeouts, 0);
    // Hello, configure, activate, the first read, then one Write per cycle.
    assert_eq!(c.sent - c.retransmitted, 4 + cycles);
    assert_eq!(server.stats().requests.load(Ordering::Relaxed), 4 + cycles);
}

/// Writes stop for 30 ms (the watchdog's 20 ms passed): the next reply
/// says every joint tripped, and from then on the arm is braked whatever
/// the Writes command; a new Activate clears the trip. Without gravity,
/// so that the joints, which the sines keep moving, come to rest under
/// friction once the volts are cut, and the brakes then hold them (the
/// plant's brakes hold a joint that has stuck).
#[test]
fn the_watchdog_holds_the_arm_when_the_writes_stop() {
    let server = serve_with(ServerConfig {
        watchdog_timeout_s: 0.02,
        options: PlantOptions {
            gravity: false,
            ..PlantOptions::default()
        },
        ..ServerConfig::default()
    });
    let mut remote = RemoteHardware::connect(server.address(), &settings(), PATIENT).unwrap();
    remote.configure().unwrap();
    remote.activate().unwrap();
    let info = remote.info().clone();
    let (mut inputs, mut outputs) = (RawInputs::sized(&info), RawOutputs::safe(&info));
    let mut drive = |remote: &mut RemoteHardware, k: u64, inputs: &mut RawInputs| {
        outputs_of(&info, k, 0.5, &mut outputs);
        remote.write(&outputs).unwrap();
        remote.read(inputs).unwrap();
    };
    drive(&mut remote, 0, &mut inputs);
    let start = inputs.encoder_counts.clone();
    for k in 1..150 {
        drive(&mut remote, k, &mut inputs);
    }
    assert_ne!(inputs.encoder_counts, start, "the arm moves under the sines");
    std::thread::sleep(Duration::from_millis(30));
    drive(&mut remote, 150, &mut inputs);
    assert!(
        inputs.watchdog_tripped.iter().all(|&t| t),
        "{:?}",
        inputs.watchdog_tripped
    );
    assert!(server.stats().watchdog_trips.load(Ordering::Relaxed) >= 1);
    let mut held = Vec::new();
    for k in 151..450 {
        drive(&mut remote, k, &mut inputs);
        assert!(inputs.watchdog_tripped.iter().all(|&t| t));
        held.push(inputs.encoder_counts.clone());
    }
    // The brakes have stopped every joint: the last 100 periods read the same counts.
    assert!(
        held[199..].iter().all(|c| *c == held[199]),
        "{:?} .. {:?}",
        held[199],
        held[298]
    );
    // A new Activate clears the trip (tried again should the machine stall past the watchdog).
    let cleared = (0..3).any(|_| {
        remote.deactivate().unwrap();
        remote.activate().unwrap();
        drive(&mut remote, 450, &mut inputs);
        inputs.watchdog_tripped.iter().all(|&t| !t)
    });
    assert!(cleared);
}

/// While one controller drives the arm, another's Hello is refused; once
/// the first says Bye, the second gets the arm. Garbage is ignored.
#[test]
fn one_controller_at_a_time_and_garbage_is_ignored() {
    let server = serve(5.0);
    let mut first = RemoteHardware::connect(server.address(), &settings(), PATIENT).unwrap();
    first.configure().unwrap();
    first.activate().unwrap();
    let junk = UdpSocket::bind("127.0.0.1:0").unwrap();
    for n in [0, 3, 20, 200] {
        junk.send_to(&vec![0xA5; n], server.address()).unwrap();
    }
    let refused = RemoteHardware::connect(server.address(), &settings(), PATIENT);
    match refused {
        Err(HardwareError::Disconnected(why)) => assert!(why.contains("another controller"), "{why}"),
        Err(other) => panic!("{other}"),
        Ok(_) => panic!("a second controller got the arm"),
    }
    let mut inputs = RawInputs::sized(first.info());
    first.read(&mut inputs).unwrap();
    assert!(server.stats().malformed.load(Ordering::Relaxed) >= 4);
    drop(first);
    let deadline = Instant::now() + Duration::from_secs(2);
    let second = loop {
        match RemoteHardware::connect(server.address(), &settings(), PATIENT) {
            Ok(second) => break second,
            Err(e) if Instant::now() < deadline => eprintln!("retrying: {e}"),
            Err(e) => panic!("{e}"),
        }
    };
    assert_eq!(second.info().joints, 3);
}

/// A plant that never answers: Hello fails with Timeout after its
/// retransmissions, within the bound.
#[test]
fn a_silent_plant_is_a_timeout_within_the_bound() {
    let silent = UdpSocket::bind("127.0.0.1:0").unwrap();
    let config = RemoteConfig {
        timeout_s: 0.01,
        retries: 2,
    };
    let start = Instant::now();
    let result = RemoteHardware::connect(silent.local_addr().unwrap(), &settings(), config);
    let elapsed_s = start.elapsed().as_secs_f64();
    assert!(
        matches!(result, Err(HardwareError::Timeout { sequence: 1, timeout_s }) if timeout_s == 0.03),
        "{:?}",
        result.err()
    );
    assert!((0.03..0.03 + 0.25).contains(&elapsed_s), "{elapsed_s} s");
    let mut buf = [0u8; 128];
    silent.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    let (n, _) = silent.recv_from(&mut buf).unwrap();
    assert_eq!(&buf[..4], b"FXRP", "a Hello of {n} bytes");
}
