//! `flexarm plant`: the simulated arm served over the remote plant protocol
//! (docs/runtime.md), the thesis' DSP side in its own process, so that a
//! controller (`RemoteHardware`) can run against it as against a lab's I/O
//! computer. Prints `listening on ADDRESS` once bound; Ctrl-C or SIGTERM
//! holds the arm safe and ends it.

use crate::robot_arg;
use anyhow::Context;
use flexarm_rt::remote::{PlantServer, ServerConfig};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file (reduced-model or assumed-modes) to simulate.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// UDP address to listen on; port 0 takes a free one (the bound address is printed).
    #[arg(long, default_value = "127.0.0.1:0")]
    listen: SocketAddr,
    /// Accept a --listen address that is not loopback. The protocol has no
    /// authentication: anyone who reaches the port can drive the simulated arm.
    #[arg(long)]
    allow_remote: bool,
    /// The plant-side watchdog (ms): an active arm that gets no Write for this
    /// long is held (zero volts, brakes engaged) until it is activated again.
    #[arg(long, default_value_t = 20.0)]
    watchdog_ms: f64,
    /// Serve at real-time priority (SCHED_FIFO) pinned to one core (--cpu, default the first), where permitted.
    #[arg(long)]
    rt: bool,
    /// The core to pin the plant to with --rt.
    #[arg(long, requires = "rt")]
    cpu: Option<usize>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    if !args.listen.ip().is_loopback() {
        anyhow::ensure!(
            args.allow_remote,
            "--listen {}: not a loopback address; the protocol has no authentication, so \
             pass --allow-remote to let other computers drive the simulated arm",
            args.listen
        );
        eprintln!(
            "warning: listening on {}, not loopback: anyone who can reach this port can drive the simulated arm",
            args.listen
        );
    }
    anyhow::ensure!(
        args.watchdog_ms > 0.0 && args.watchdog_ms <= 60_000.0,
        "--watchdog-ms {}: it must be in (0, 60000] ms",
        args.watchdog_ms
    );
    let arm = robot_arg::load_plant(Some(&args.robot))?.context("a robot was named")?;
    let config = ServerConfig {
        watchdog_timeout_s: args.watchdog_ms * 1e-3,
        ..ServerConfig::default()
    };
    let mut server = PlantServer::bind(args.listen, arm, config)
        .with_context(|| format!("listening on {}", args.listen))?;
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
    ] {
        signal_hook::flag::register(signal, Arc::clone(&stop)).context("installing the signal handlers")?;
    }
    if args.rt {
        let promotion = flexarm_rt::realtime::promote_current_thread(Some(args.cpu.unwrap_or(0)));
        for why in [promotion.realtime.err(), promotion.pinned_to.err()]
            .into_iter()
            .flatten()
        {
            eprintln!("warning: {why}");
        }
    }
    outln!("listening on {}", server.local_addr()?);
    server.serve(&stop).context("serving the plant")?;
    let stats = server.stats();
    eprintln!(
        "plant stopped: {} requests, {} repeats answered from the cache, {} stale dropped, {} malformed, {} refused, {} watchdog trips",
        stats.requests.load(Ordering::Relaxed),
        stats.duplicates.load(Ordering::Relaxed),
        stats.stale.load(Ordering::Relaxed),
        stats.malformed.load(Ordering::Relaxed),
        stats.refused.load(Ordering::Relaxed),
        stats.watchdog_trips.load(Ordering::Relaxed),
    );
    Ok(())
}
