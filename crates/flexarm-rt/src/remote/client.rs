//! The controller side of the remote protocol: [`RemoteHardware`], an
//! [`ArmHardware`] whose arm is a plant in another process (or on another
//! computer, the thesis' DSP/PC split).
//!
//! Each request waits for the reply with its sequence for at most
//! [`RemoteConfig::timeout_s`], and is sent again up to
//! [`RemoteConfig::retries`] times; the plant answers a repeat from its
//! cache, so a Write is never integrated twice. Replies with another
//! sequence (duplicates, late ones) are dropped and counted.

use super::messages::{
    PlantSettings, decode_error, decode_info, decode_inputs_into, encode_hello, encode_outputs,
};
use super::protocol::{HEADER_BYTES, Kind, MAX_MESSAGE_BYTES, decode_header, encode_empty};
use crate::hardware::{ArmHardware, HardwareError, Lifecycle, check_output_sizes};
use crate::io::{HardwareInfo, RawInputs, RawOutputs};
use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::ops::Range;
use std::time::{Duration, Instant};

/// The longest a single attempt may wait (s), and the most retransmissions:
/// a request gives up within `MAX_TIMEOUT_S × (MAX_RETRIES + 1)`.
pub const MAX_TIMEOUT_S: f64 = 5.0;
pub const MAX_RETRIES: u32 = 10;

/// How patient the client is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RemoteConfig {
    /// How long one attempt waits for its reply (s).
    pub timeout_s: f64,
    /// How many times a request is sent again before `Timeout`.
    pub retries: u32,
}

impl Default for RemoteConfig {
    /// 20 ms per attempt (twice the 100 Hz watchdog period of App. C.2), 3 retries.
    fn default() -> Self {
        RemoteConfig {
            timeout_s: 0.02,
            retries: 3,
        }
    }
}

impl RemoteConfig {
    /// The longest a request can take before it fails (s).
    pub fn bound_s(&self) -> f64 {
        self.timeout_s * f64::from(self.retries + 1)
    }
}

/// What the client has counted since it connected.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientCounters {
    /// Datagrams sent, retransmissions included.
    pub sent: u64,
    /// Requests sent again after a timeout.
    pub retransmitted: u64,
    /// Replies dropped: another sequence (duplicate, late) or unreadable.
    pub dropped_replies: u64,
    /// Requests that got no reply after every retransmission.
    pub timeouts: u64,
}

/// A remote plant behind [`ArmHardware`].
pub struct RemoteHardware {
    socket: UdpSocket,
    plant: SocketAddr,
    info: HardwareInfo,
    config: RemoteConfig,
    lifecycle: Lifecycle,
    /// The sequence of the request in flight (the last one sent).
    sequence: u64,
    send: Vec<u8>,
    receive: Vec<u8>,
    /// The inputs the last Write's reply brought, for the next `read`.
    inputs: RawInputs,
    fresh: bool,
    counters: ClientCounters,
}

fn gone(e: &io::Error) -> HardwareError {
    HardwareError::Disconnected(format!("the plant's socket: {e}"))
}

impl RemoteHardware {
    /// Connects to the plant at `plant` and says Hello with `settings`;
    /// the plant's [`HardwareInfo`] comes back. `Err` when no plant
    /// answers, it refuses the settings, or `config` is out of bounds.
    pub fn connect(
        plant: impl ToSocketAddrs,
        settings: &PlantSettings,
        config: RemoteConfig,
    ) -> Result<Self, HardwareError> {
        if !(config.timeout_s > 0.0 && config.timeout_s <= MAX_TIMEOUT_S) || config.retries > MAX_RETRIES {
            return Err(HardwareError::Disconnected(format!(
                "a timeout of {} s and {} retries: at most {MAX_TIMEOUT_S} s and {MAX_RETRIES}",
                config.timeout_s, config.retries
            )));
        }
        let plant = plant
            .to_socket_addrs()
            .map_err(|e| gone(&e))?
            .next()
            .ok_or_else(|| HardwareError::Disconnected("the plant's address resolves to nothing".into()))?;
        let local: SocketAddr = if plant.is_ipv4() {
            ([0, 0, 0, 0], 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(local).map_err(|e| gone(&e))?;
        socket.connect(plant).map_err(|e| gone(&e))?;
        let placeholder = HardwareInfo {
            name: String::new(),
            joints: 0,
            accelerometer_channels: 0,
            accelerometer_samples_per_period: 0,
            encoder_rad_per_count: Vec::new(),
            voltage_limit_v: Vec::new(),
            joint_range_rad: Vec::new(),
            accelerometer_adc: settings.accelerometer_adc,
            dac: settings.dac,
            period_s: settings.period_s,
            accelerometer_rest_m_s2: None,
        };
        let mut remote = RemoteHardware {
            socket,
            plant,
            inputs: RawInputs::sized(&placeholder),
            info: placeholder,
            config,
            lifecycle: Lifecycle::default(),
            sequence: 0,
            send: Vec::with_capacity(1024),
            receive: vec![0; MAX_MESSAGE_BYTES + 1],
            fresh: false,
            counters: ClientCounters::default(),
        };
        remote.sequence += 1;
        encode_hello(&mut remote.send, remote.sequence, settings)?;
        let payload = remote.exchange(Kind::Info)?;
        remote.info = decode_info(&remote.receive[payload])?;
        remote.inputs = RawInputs::sized(&remote.info);
        Ok(remote)
    }

    /// The plant's address.
    pub fn plant_address(&self) -> SocketAddr {
        self.plant
    }

    pub fn counters(&self) -> ClientCounters {
        self.counters
    }

    /// Sends the request in `self.send` and waits for its reply of kind
    /// `expected`, retransmitting on timeout; where the reply's payload
    /// lies in the receive buffer, or the plant's error.
    fn exchange(&mut self, expected: Kind) -> Result<Range<usize>, HardwareError> {
        let per_try = Duration::from_secs_f64(self.config.timeout_s);
        // An unreadable datagram is dropped, but named if nothing better comes.
        let mut unreadable = None;
        for attempt in 0..=self.config.retries {
            if attempt > 0 {
                self.counters.retransmitted += 1;
            }
            self.counters.sent += 1;
            match self.socket.send(&self.send) {
                Ok(_) => {}
                // Interrupted by a signal: the attempt times out and is sent again.
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(gone(&e)),
            }
            let deadline = Instant::now() + per_try;
            while let Some(left) = deadline
                .checked_duration_since(Instant::now())
                .filter(|d| !d.is_zero())
            {
                self.socket.set_read_timeout(Some(left)).map_err(|e| gone(&e))?;
                let n = match self.socket.recv(&mut self.receive) {
                    Ok(n) => n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                        break;
                    }
                    Err(e) => return Err(gone(&e)),
                };
                match decode_header(&self.receive[..n]) {
                    Ok((header, _)) if header.sequence == self.sequence && !header.kind.is_request() => {
                        return self.reply(expected, n);
                    }
                    Ok(_) => self.counters.dropped_replies += 1,
                    Err(e) => {
                        self.counters.dropped_replies += 1;
                        unreadable = Some(e);
                    }
                }
            }
        }
        self.counters.timeouts += 1;
        Err(unreadable.unwrap_or(HardwareError::Timeout {
            sequence: self.sequence,
            timeout_s: self.config.bound_s(),
        }))
    }

    /// The payload of the `n`-byte reply in the receive buffer when it is
    /// of kind `expected`; the plant's error when it is an Error.
    fn reply(&self, expected: Kind, n: usize) -> Result<Range<usize>, HardwareError> {
        let (header, payload) = decode_header(&self.receive[..n])?;
        match header.kind {
            kind if kind == expected => Ok(HEADER_BYTES..n),
            Kind::Error => Err(decode_error(payload)?),
            kind => Err(HardwareError::Protocol(format!(
                "a {kind:?} reply where {expected:?} was due"
            ))),
        }
    }

    /// A lifecycle request (no payload) answered by an Ack.
    fn lifecycle_request(&mut self, kind: Kind) -> Result<(), HardwareError> {
        self.sequence += 1;
        encode_empty(&mut self.send, kind, self.sequence)?;
        let payload = self.exchange(Kind::Ack)?;
        match payload.len() {
            0 => Ok(()),
            n => Err(HardwareError::Protocol(format!(
                "an Ack with {n} payload bytes (it has none)"
            ))),
        }
    }

    /// Runs `call` and moves the lifecycle into error when it fails.
    fn guarded<T>(
        &mut self,
        call: impl FnOnce(&mut Self) -> Result<T, HardwareError>,
    ) -> Result<T, HardwareError> {
        call(self).inspect_err(|_| self.lifecycle.fail())
    }
}

/// Copies `from` into `to` reusing `to`'s buffers (no allocation when sized alike).
fn copy_inputs(from: &RawInputs, to: &mut RawInputs) {
    to.time_s = from.time_s;
    to.sequence = from.sequence;
    to.encoder_counts.clone_from(&from.encoder_counts);
    to.encoder_cable_ok.clone_from(&from.encoder_cable_ok);
    to.accelerometer_counts.clone_from(&from.accelerometer_counts);
    to.watchdog_tripped.clone_from(&from.watchdog_tripped);
}

impl ArmHardware for RemoteHardware {
    fn info(&self) -> &HardwareInfo {
        &self.info
    }

    fn configure(&mut self) -> Result<(), HardwareError> {
        let mut probe = self.lifecycle;
        probe.transition("configure")?;
        self.lifecycle_request(Kind::Configure)?;
        self.lifecycle = probe;
        Ok(())
    }

    fn activate(&mut self) -> Result<(), HardwareError> {
        let mut probe = self.lifecycle;
        probe.transition("activate")?;
        self.lifecycle_request(Kind::Activate)?;
        self.fresh = false;
        self.lifecycle = probe;
        Ok(())
    }

    /// Inactive afterwards even when the plant does not answer: with no
    /// Writes coming, its watchdog holds the arm.
    fn deactivate(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("deactivate")?;
        self.fresh = false;
        self.lifecycle_request(Kind::Deactivate)
    }

    fn read(&mut self, inputs: &mut RawInputs) -> Result<(), HardwareError> {
        self.lifecycle.allow("read")?;
        if self.fresh {
            self.fresh = false;
            copy_inputs(&self.inputs, inputs);
            return Ok(());
        }
        self.guarded(|remote| {
            remote.sequence += 1;
            encode_empty(&mut remote.send, Kind::Read, remote.sequence)?;
            let payload = remote.exchange(Kind::Inputs)?;
            decode_inputs_into(&remote.receive[payload], &mut remote.inputs)?;
            copy_inputs(&remote.inputs, inputs);
            Ok(())
        })
    }

    fn write(&mut self, outputs: &RawOutputs) -> Result<(), HardwareError> {
        self.lifecycle.allow("write")?;
        check_output_sizes(outputs, &self.info)?;
        self.guarded(|remote| {
            remote.sequence += 1;
            encode_outputs(&mut remote.send, remote.sequence, outputs)?;
            let payload = remote.exchange(Kind::Inputs)?;
            decode_inputs_into(&remote.receive[payload], &mut remote.inputs)?;
            remote.fresh = true;
            Ok(())
        })
    }
}

impl Drop for RemoteHardware {
    /// Says Bye once, without waiting: the plant ends the session and holds
    /// the arm (its watchdog would, were the Bye lost).
    fn drop(&mut self) {
        self.sequence += 1;
        if encode_empty(&mut self.send, Kind::Bye, self.sequence).is_ok() {
            let _ = self.socket.send(&self.send);
        }
    }
}
