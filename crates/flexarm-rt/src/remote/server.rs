//! The plant side of the remote protocol: a [`SimulatedHardware`] behind a
//! UDP socket, standing in for the thesis' DSP boards (App. C.1), with the
//! plant-side watchdog on the wall clock (App. C.2).
//!
//! One controller at a time: the session belongs to the address whose
//! Hello opened it; another address's Hello takes over only once the arm
//! is not active (never configured, deactivated, said Bye, or its watchdog
//! tripped).

use super::messages::{PlantSettings, decode_hello, encode_error, encode_info};
use super::protocol::{Kind, MAX_MESSAGE_BYTES, decode_header};
use super::session::{Session, answer};
use crate::hardware::{ArmHardware, HardwareError};
use crate::io::{RawInputs, RawOutputs};
use crate::sim_hardware::{SimulatedBoards, SimulatedHardware, WATCHDOG_TIMEOUT_S};
use flexarm_model::ArmModel;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How long the server waits for a message before it looks at its stop
/// flag again (s).
pub const POLL_S: f64 = 0.05;

/// Most accelerometer samples per period a Hello may ask for.
pub const MAX_SAMPLES_PER_PERIOD: f64 = 1024.0;

/// How the server simulates the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerConfig {
    pub integrator: Integrator,
    pub options: PlantOptions,
    /// The wall-clock watchdog (s): an active arm with no Write for this
    /// long is held safe. Twice the boards' 100 Hz heartbeat period.
    pub watchdog_timeout_s: f64,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            integrator: Integrator::Rk4 { step_s: 1e-4 },
            options: PlantOptions::default(),
            watchdog_timeout_s: 2.0 * WATCHDOG_TIMEOUT_S,
        }
    }
}

/// What the server has seen, readable from another thread while it serves.
#[derive(Debug, Default)]
pub struct ServerStats {
    /// Requests handled (the first copy of each sequence).
    pub requests: AtomicU64,
    /// Repeats of the last request, answered from the reply cache.
    pub duplicates: AtomicU64,
    /// Requests older than the last one, dropped.
    pub stale: AtomicU64,
    /// Datagrams that are not the protocol's, dropped.
    pub malformed: AtomicU64,
    /// Requests refused: from another controller, or before Hello.
    pub refused: AtomicU64,
    /// Times the wall-clock watchdog held the arm safe.
    pub watchdog_trips: AtomicU64,
}

impl ServerStats {
    fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }
}

/// The simulated arm served over UDP.
pub struct PlantServer {
    socket: UdpSocket,
    arm: Arc<dyn ArmModel>,
    config: ServerConfig,
    stats: Arc<ServerStats>,
    session: Option<Session>,
    receive: Vec<u8>,
    /// Scratch for replies refused outside a session.
    scratch: Vec<u8>,
}

impl PlantServer {
    /// A server for `arm` on `address` (port 0: one the system picks, see
    /// [`PlantServer::local_addr`]).
    pub fn bind(
        address: impl ToSocketAddrs,
        arm: Arc<dyn ArmModel>,
        config: ServerConfig,
    ) -> io::Result<Self> {
        if !(config.watchdog_timeout_s > 0.0 && config.watchdog_timeout_s.is_finite()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "the watchdog timeout {} s must be positive and finite",
                    config.watchdog_timeout_s
                ),
            ));
        }
        Ok(PlantServer {
            socket: UdpSocket::bind(address)?,
            arm,
            config,
            stats: Arc::default(),
            session: None,
            receive: vec![0; MAX_MESSAGE_BYTES + 1],
            scratch: Vec::with_capacity(256),
        })
    }

    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The counters, shared: they keep counting while the server runs.
    pub fn stats(&self) -> Arc<ServerStats> {
        Arc::clone(&self.stats)
    }

    /// Serves until `stop` is set (looked at every [`POLL_S`] at most);
    /// `Err` only when the socket fails.
    pub fn serve(&mut self, stop: &AtomicBool) -> io::Result<()> {
        while !stop.load(Ordering::Relaxed) {
            self.serve_once(Duration::from_secs_f64(POLL_S))?;
        }
        if let Some(session) = self.session.as_mut() {
            let _ = session.hardware.deactivate();
        }
        Ok(())
    }

    /// Waits at most `max_wait` for one message and answers it, tripping
    /// the watchdog when its deadline passes meanwhile.
    pub fn serve_once(&mut self, max_wait: Duration) -> io::Result<()> {
        let wait = match self.session.as_ref().and_then(|s| s.deadline) {
            Some(deadline) => deadline.saturating_duration_since(Instant::now()).min(max_wait),
            None => max_wait,
        };
        self.check_watchdog();
        self.socket
            .set_read_timeout(Some(wait.max(Duration::from_micros(1))))?;
        match self.socket.recv_from(&mut self.receive) {
            Ok((n, from)) => {
                self.check_watchdog();
                self.handle(n, from)
            }
            // A signal (the stop flag may just have been set): looked at by the caller.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                self.check_watchdog();
                Ok(())
            }
            // An ICMP "port unreachable" for an earlier reply: the client left.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::ConnectionRefused | io::ErrorKind::ConnectionReset
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(e),
        }
    }

    /// Holds the arm safe once an active session's deadline has passed:
    /// from then on every period is integrated with zero volts, brakes
    /// engaged and amplifiers off, whatever the Writes say (the simulated
    /// arm does not move between Writes, so this is the boards' cut-off).
    fn check_watchdog(&mut self) {
        if let Some(session) = self.session.as_mut()
            && session.deadline.is_some_and(|d| Instant::now() >= d)
        {
            session.deadline = None;
            session.tripped = true;
            ServerStats::bump(&self.stats.watchdog_trips);
        }
    }

    fn handle(&mut self, n: usize, from: SocketAddr) -> io::Result<()> {
        let message = &self.receive[..n];
        let (header, payload) = match decode_header(message) {
            Ok(decoded) if decoded.0.kind.is_request() => decoded,
            _ => {
                ServerStats::bump(&self.stats.malformed);
                return Ok(());
            }
        };
        let ours = self.session.as_ref().is_some_and(|s| s.client == from);
        if let Some(session) = self.session.as_mut().filter(|s| s.client == from) {
            if header.sequence == session.last_sequence {
                ServerStats::bump(&self.stats.duplicates);
                return send(&self.socket, &session.reply, from);
            }
            if header.sequence < session.last_sequence {
                ServerStats::bump(&self.stats.stale);
                return Ok(());
            }
        }
        let free = self.session.as_ref().is_none_or(Session::replaceable);
        if header.kind == Kind::Hello && (ours || free) {
            ServerStats::bump(&self.stats.requests);
            let settings = decode_hello(payload);
            let built = settings.and_then(|s| self.build(&s));
            return match built {
                Ok(mut session) => {
                    session.client = from;
                    session.last_sequence = header.sequence;
                    encode_info(&mut session.reply, header.sequence, session.hardware.info())
                        .map_err(to_io)?;
                    let sent = send(&self.socket, &session.reply, from);
                    self.session = Some(session);
                    sent
                }
                Err(e) => self.refuse(header.sequence, from, &e),
            };
        }
        let watchdog = Duration::from_secs_f64(self.config.watchdog_timeout_s);
        match self.session.as_mut().filter(|s| s.client == from) {
            Some(session) => {
                ServerStats::bump(&self.stats.requests);
                session.last_sequence = header.sequence;
                if let Err(e) = answer(session, header.kind, header.sequence, payload, watchdog) {
                    encode_error(&mut session.reply, header.sequence, &e).map_err(to_io)?;
                }
                send(&self.socket, &session.reply, from)
            }
            None => {
                ServerStats::bump(&self.stats.refused);
                let why = match &self.session {
                    Some(s) if !free => HardwareError::Disconnected(format!(
                        "the plant is serving another controller ({})",
                        s.client
                    )),
                    _ => HardwareError::Protocol(format!("a {:?} before Hello: no session", header.kind)),
                };
                self.refuse(header.sequence, from, &why)
            }
        }
    }

    /// An Error reply outside the session (its cache untouched).
    fn refuse(&mut self, sequence: u64, to: SocketAddr, why: &HardwareError) -> io::Result<()> {
        encode_error(&mut self.scratch, sequence, why).map_err(to_io)?;
        send(&self.socket, &self.scratch, to)
    }

    /// The session a Hello asks for: the server's arm at rest at the
    /// initial angles, behind the client's converters.
    fn build(&self, settings: &PlantSettings) -> Result<Session, HardwareError> {
        let joints = self.arm.dims().joints;
        let refuse = |why: String| Err(HardwareError::Plant(why));
        if !(settings.period_s > 0.0 && settings.period_s <= 1.0) {
            return refuse(format!(
                "the period {} s: it must be in (0, 1] s",
                settings.period_s
            ));
        }
        if let Some(a) = &settings.accelerometers {
            let samples = a.sample_rate_hz * settings.period_s;
            if !(samples > 0.0 && samples <= MAX_SAMPLES_PER_PERIOD) {
                return refuse(format!(
                    "accelerometers at {} Hz: 1 to {MAX_SAMPLES_PER_PERIOD} samples per period of {} s",
                    a.sample_rate_hz, settings.period_s
                ));
            }
        }
        let angles = match settings.initial_angles_rad.len() {
            0 => vec![0.0; joints],
            n if n == joints && settings.initial_angles_rad.iter().all(|a| a.is_finite()) => {
                settings.initial_angles_rad.clone()
            }
            n => {
                return refuse(format!(
                    "{n} initial angles for an arm of {joints} joints (all finite)"
                ));
            }
        };
        let plant = Plant::new(Arc::clone(&self.arm), self.config.integrator, self.config.options);
        let initial = PlantState::at_rest(&*self.arm, &angles);
        let boards = SimulatedBoards {
            accelerometer_adc: settings.accelerometer_adc,
            dac: settings.dac,
            ..SimulatedBoards::default()
        };
        let hardware =
            SimulatedHardware::new(plant, initial, settings.accelerometers, settings.period_s, boards)?;
        let info = hardware.info();
        Ok(Session {
            client: SocketAddr::from(([127, 0, 0, 1], 0)),
            last_sequence: 0,
            reply: Vec::with_capacity(1024),
            outputs: RawOutputs::safe(info),
            inputs: RawInputs::sized(info),
            hardware,
            deadline: None,
            tripped: false,
            ended: false,
        })
    }
}

fn send(socket: &UdpSocket, message: &[u8], to: SocketAddr) -> io::Result<()> {
    match socket.send_to(message, to) {
        Ok(_) => Ok(()),
        // The client's port is closed or the datagram was refused: it is gone or will retry.
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::ConnectionRefused | io::ErrorKind::ConnectionReset
            ) =>
        {
            Ok(())
        }
        Err(e) => Err(e),
    }
}

fn to_io(e: HardwareError) -> io::Error {
    io::Error::other(e.to_string())
}
