//! The remote plant behind a relay that drops, delays, duplicates and
//! reorders datagrams: retransmission recovers, the reply cache keeps it
//! idempotent (the run equals the in-process one bit for bit), and when
//! nothing gets through the client fails with a Timeout within its bound.

mod common;

use common::plant::*;
use common::relay::{Relay, Schedule};
use flexarm_rt::hardware::{ArmHardware, HardwareError, LifecycleState};
use flexarm_rt::io::RawOutputs;
use flexarm_rt::remote::{RemoteConfig, RemoteHardware};
use std::sync::atomic::Ordering;
use std::time::Instant;

#[test]
fn retransmission_over_a_lossy_link_loses_nothing_and_a_dead_link_times_out() {
    let server = serve(5.0);
    let relay = Relay::new(
        server.address(),
        Schedule {
            drop: 0.05,
            duplicate: 0.1,
            delay: 0.1,
            max_delay_s: 0.008,
            seed: 14,
        },
    );
    let config = RemoteConfig {
        timeout_s: 0.005,
        retries: 8,
    };
    let mut remote = RemoteHardware::connect(relay.address, &settings(), config).unwrap();
    let cycles = 500;
    let over_the_relay = run(&mut remote, cycles);
    let in_process = run(&mut direct(&settings()), cycles);
    assert_eq!(bits(&over_the_relay), bits(&in_process));

    let c = remote.counters();
    let [to_server, to_client] = &relay.counts;
    let load = |a: &std::sync::atomic::AtomicU64| a.load(Ordering::Relaxed);
    eprintln!(
        "client {c:?}; relay to server dropped {} duplicated {} delayed {}, to client dropped {} duplicated {} delayed {}; server {:?}",
        load(&to_server.dropped),
        load(&to_server.duplicated),
        load(&to_server.delayed),
        load(&to_client.dropped),
        load(&to_client.duplicated),
        load(&to_client.delayed),
        server.stats()
    );
    assert!(load(&to_server.dropped) > 0 && load(&to_client.dropped) > 0);
    // Every loss was recovered by sending again, and the client saw the
    // relay's duplicates and the late replies and dropped them.
    assert!(c.retransmitted > 0 && c.dropped_replies > 0, "{c:?}");
    assert_eq!(c.timeouts, 0);
    // The server answered repeats from its cache and dropped stale copies.
    let stats = server.stats();
    assert!(load(&stats.duplicates) > 0);
    assert_eq!(load(&stats.requests), 4 + cycles);

    // Now nothing gets through: the next write fails within the bound, and
    // the client is in its error state.
    relay.blackout.store(true, Ordering::Relaxed);
    let info = remote.info().clone();
    let mut outputs = RawOutputs::safe(&info);
    outputs_of(&info, cycles, 3.0, &mut outputs);
    let start = Instant::now();
    let result = remote.write(&outputs);
    let elapsed_s = start.elapsed().as_secs_f64();
    assert!(matches!(result, Err(HardwareError::Timeout { .. })), "{result:?}");
    assert!(
        (config.bound_s()..config.bound_s() + 0.25).contains(&elapsed_s),
        "{elapsed_s} s"
    );
    assert_eq!(remote.counters().timeouts, 1);
    assert!(matches!(
        remote.write(&outputs),
        Err(HardwareError::WrongState {
            state: LifecycleState::Error,
            ..
        })
    ));
}
