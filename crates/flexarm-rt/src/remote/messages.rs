//! The payloads of the remote plant protocol's kinds (layouts in
//! docs/runtime.md). `RawOutputs` and `RawInputs` decode into buffers sized
//! at Hello, so a cycle allocates nothing; a size that differs from the
//! arm's is refused.

use super::protocol::{Kind, Put, Take, begin, finish};
use crate::hardware::{HardwareError, LifecycleState};
use crate::io::{Converter, HardwareInfo, RawInputs, RawOutputs};
use flexarm_sim::sensors::{AccelerometerConfig, CHANNELS, Disconnection};

/// What the controller tells the plant at Hello: its period, its sensors
/// and the boards it expects, and where the arm starts.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSettings {
    /// The controller's period (s): the plant integrates this per Write.
    pub period_s: f64,
    /// The tip accelerometers, if the controller uses them.
    pub accelerometers: Option<AccelerometerConfig>,
    /// The accelerometers' A/D.
    pub accelerometer_adc: Converter,
    /// The amplifiers' D/A.
    pub dac: Converter,
    /// The joint angles (rad) the arm starts at rest at; empty: all zero.
    pub initial_angles_rad: Vec<f64>,
}

fn put_converter(p: &mut Put, c: Converter) {
    match c {
        Converter::Ideal => {
            p.u8(0);
            p.u32(0);
            p.f64(0.0);
        }
        Converter::Bits { bits, full_scale } => {
            p.u8(1);
            p.u32(bits);
            p.f64(full_scale);
        }
    }
}

fn take_converter(t: &mut Take, what: &str) -> Result<Converter, HardwareError> {
    let tag = t.u8(what)?;
    let (bits, full_scale) = (t.u32(what)?, t.f64(what)?);
    match tag {
        0 => Ok(Converter::Ideal),
        1 => Ok(Converter::Bits { bits, full_scale }),
        other => Err(HardwareError::Protocol(format!(
            "{what}: converter tag {other}, known are 0 (ideal) and 1 (bits)"
        ))),
    }
}

/// A Hello message carrying `settings`.
pub fn encode_hello(buf: &mut Vec<u8>, sequence: u64, settings: &PlantSettings) -> Result<(), HardwareError> {
    begin(buf, Kind::Hello, sequence);
    let mut p = Put(buf);
    p.f64(settings.period_s);
    put_converter(&mut p, settings.accelerometer_adc);
    put_converter(&mut p, settings.dac);
    p.count("initial angles", settings.initial_angles_rad.len())?;
    for &a in &settings.initial_angles_rad {
        p.f64(a);
    }
    p.flag(settings.accelerometers.is_some());
    if let Some(c) = &settings.accelerometers {
        p.f64(c.sample_rate_hz);
        p.f64(c.noise_std_m_s2);
        for &b in &c.bias_m_s2 {
            p.f64(b);
        }
        p.f64(c.band_hz[0]);
        p.f64(c.band_hz[1]);
        p.u64(c.seed);
        p.flag(c.disconnection.is_some());
        if let Some(d) = c.disconnection {
            p.u32(u32::try_from(d.channel).unwrap_or(u32::MAX));
            p.f64(d.at_time_s);
        }
    }
    finish(buf)
}

pub fn decode_hello(payload: &[u8]) -> Result<PlantSettings, HardwareError> {
    let mut t = Take::new(Kind::Hello, payload);
    let period_s = t.f64("period_s")?;
    let accelerometer_adc = take_converter(&mut t, "accelerometer A/D")?;
    let dac = take_converter(&mut t, "D/A")?;
    let n = usize::from(t.u16("initial angle count")?);
    let initial_angles_rad = t.f64s("initial angles", n)?;
    let accelerometers = if t.flag("accelerometer flag")? {
        let sample_rate_hz = t.f64("sample_rate_hz")?;
        let noise_std_m_s2 = t.f64("noise_std_m_s2")?;
        let mut bias_m_s2 = [0.0; CHANNELS];
        for b in &mut bias_m_s2 {
            *b = t.f64("bias_m_s2")?;
        }
        let band_hz = [t.f64("band_hz")?, t.f64("band_hz")?];
        let seed = t.u64("seed")?;
        let disconnection = if t.flag("disconnection flag")? {
            Some(Disconnection {
                channel: t.u32("disconnected channel")? as usize,
                at_time_s: t.f64("disconnection time")?,
            })
        } else {
            None
        };
        Some(AccelerometerConfig {
            sample_rate_hz,
            noise_std_m_s2,
            bias_m_s2,
            band_hz,
            seed,
            disconnection,
        })
    } else {
        None
    };
    t.end()?;
    Ok(PlantSettings {
        period_s,
        accelerometers,
        accelerometer_adc,
        dac,
        initial_angles_rad,
    })
}

/// An Info reply carrying the plant's `info`.
pub fn encode_info(buf: &mut Vec<u8>, sequence: u64, info: &HardwareInfo) -> Result<(), HardwareError> {
    begin(buf, Kind::Info, sequence);
    let mut p = Put(buf);
    p.text(&info.name);
    p.count("joints", info.joints)?;
    p.count("accelerometer channels", info.accelerometer_channels)?;
    p.count("accelerometer samples", info.accelerometer_samples_per_period)?;
    for &r in &info.encoder_rad_per_count {
        p.f64(r);
    }
    for &v in &info.voltage_limit_v {
        p.f64(v);
    }
    for &(low, high) in &info.joint_range_rad {
        p.f64(low);
        p.f64(high);
    }
    put_converter(&mut p, info.accelerometer_adc);
    put_converter(&mut p, info.dac);
    p.f64(info.period_s);
    p.flag(info.accelerometer_rest_m_s2.is_some());
    if let Some(rest) = &info.accelerometer_rest_m_s2 {
        p.count("rest readings", rest.len())?;
        for &r in rest {
            p.f64(r);
        }
    }
    finish(buf)
}

pub fn decode_info(payload: &[u8]) -> Result<HardwareInfo, HardwareError> {
    let mut t = Take::new(Kind::Info, payload);
    let name = t.text("name")?;
    let joints = usize::from(t.u16("joints")?);
    let accelerometer_channels = usize::from(t.u16("accelerometer channels")?);
    let accelerometer_samples_per_period = usize::from(t.u16("accelerometer samples")?);
    let encoder_rad_per_count = t.f64s("encoder resolutions", joints)?;
    let voltage_limit_v = t.f64s("voltage limits", joints)?;
    let range = t.f64s("joint ranges", 2 * joints)?;
    let joint_range_rad = range.chunks_exact(2).map(|r| (r[0], r[1])).collect();
    let accelerometer_adc = take_converter(&mut t, "accelerometer A/D")?;
    let dac = take_converter(&mut t, "D/A")?;
    let period_s = t.f64("period_s")?;
    let accelerometer_rest_m_s2 = if t.flag("rest reading flag")? {
        let n = usize::from(t.u16("rest reading count")?);
        Some(t.f64s("rest readings", n)?)
    } else {
        None
    };
    t.end()?;
    Ok(HardwareInfo {
        name,
        joints,
        accelerometer_channels,
        accelerometer_samples_per_period,
        encoder_rad_per_count,
        accelerometer_adc,
        dac,
        voltage_limit_v,
        joint_range_rad,
        period_s,
        accelerometer_rest_m_s2,
    })
}

/// A Write request carrying `outputs`.
pub fn encode_outputs(buf: &mut Vec<u8>, sequence: u64, outputs: &RawOutputs) -> Result<(), HardwareError> {
    begin(buf, Kind::Write, sequence);
    let mut p = Put(buf);
    p.u64(outputs.sequence);
    p.u64(outputs.heartbeat);
    p.count("joints", outputs.dac_counts.len())?;
    for &c in &outputs.dac_counts {
        p.f64(c);
    }
    for &b in &outputs.brakes_engaged {
        p.flag(b);
    }
    for &e in &outputs.amplifiers_enabled {
        p.flag(e);
    }
    finish(buf)
}

/// A Write's payload into `outputs`, whose vectors have the arm's joints.
pub fn decode_outputs_into(payload: &[u8], outputs: &mut RawOutputs) -> Result<(), HardwareError> {
    let mut t = Take::new(Kind::Write, payload);
    outputs.sequence = t.u64("outputs sequence")?;
    outputs.heartbeat = t.u64("heartbeat")?;
    t.count_of("joints", outputs.dac_counts.len())?;
    for c in &mut outputs.dac_counts {
        *c = t.f64("dac_counts")?;
    }
    for b in &mut outputs.brakes_engaged {
        *b = t.flag("brakes_engaged")?;
    }
    for e in &mut outputs.amplifiers_enabled {
        *e = t.flag("amplifiers_enabled")?;
    }
    t.end()
}

/// An Inputs reply carrying `inputs`.
pub fn encode_inputs(buf: &mut Vec<u8>, sequence: u64, inputs: &RawInputs) -> Result<(), HardwareError> {
    begin(buf, Kind::Inputs, sequence);
    let mut p = Put(buf);
    p.f64(inputs.time_s);
    p.u64(inputs.sequence);
    p.count("joints", inputs.encoder_counts.len())?;
    p.count("accelerometer values", inputs.accelerometer_counts.len())?;
    for &c in &inputs.encoder_counts {
        p.f64(c);
    }
    for &ok in &inputs.encoder_cable_ok {
        p.flag(ok);
    }
    for &c in &inputs.accelerometer_counts {
        p.f64(c);
    }
    for &w in &inputs.watchdog_tripped {
        p.flag(w);
    }
    finish(buf)
}

/// An Inputs payload into `inputs`, sized by [`RawInputs::sized`] for the arm.
pub fn decode_inputs_into(payload: &[u8], inputs: &mut RawInputs) -> Result<(), HardwareError> {
    let mut t = Take::new(Kind::Inputs, payload);
    inputs.time_s = t.f64("time_s")?;
    inputs.sequence = t.u64("inputs sequence")?;
    t.count_of("joints", inputs.encoder_counts.len())?;
    t.count_of("accelerometer values", inputs.accelerometer_counts.len())?;
    for c in &mut inputs.encoder_counts {
        *c = t.f64("encoder_counts")?;
    }
    for ok in &mut inputs.encoder_cable_ok {
        *ok = t.flag("encoder_cable_ok")?;
    }
    for c in &mut inputs.accelerometer_counts {
        *c = t.f64("accelerometer_counts")?;
    }
    for w in &mut inputs.watchdog_tripped {
        *w = t.flag("watchdog_tripped")?;
    }
    t.end()
}

/// The lifecycle calls a `WrongState` error can name, by their wire code.
const CALLS: [&str; 5] = ["configure", "activate", "deactivate", "read", "write"];
const STATES: [LifecycleState; 4] = [
    LifecycleState::Unconfigured,
    LifecycleState::Inactive,
    LifecycleState::Active,
    LifecycleState::Error,
];
/// The output vectors an `OutputSize` error can name, by their wire code.
const OUTPUTS: [&str; 3] = ["dac_counts", "brakes_engaged", "amplifiers_enabled"];

fn code_of(table: &[&str], name: &str) -> Option<u8> {
    table.iter().position(|n| *n == name).map(|i| i as u8)
}

/// An Error reply carrying `error`: code 1 WrongState (call, state), 2
/// OutputSize (vector, given, expected), 3 Timeout (sequence, timeout_s),
/// 4 Disconnected, 5 Protocol, 6 Plant, 7 Replay (text).
pub fn encode_error(buf: &mut Vec<u8>, sequence: u64, error: &HardwareError) -> Result<(), HardwareError> {
    begin(buf, Kind::Error, sequence);
    let mut p = Put(buf);
    match error {
        HardwareError::WrongState { call, state } if code_of(&CALLS, call).is_some() => {
            p.u8(1);
            p.u8(code_of(&CALLS, call).unwrap_or(0));
            p.u8(STATES.iter().position(|s| s == state).unwrap_or(0) as u8);
        }
        HardwareError::OutputSize {
            what,
            given,
            expected,
        } if code_of(&OUTPUTS, what).is_some() => {
            p.u8(2);
            p.u8(code_of(&OUTPUTS, what).unwrap_or(0));
            p.u32(u32::try_from(*given).unwrap_or(u32::MAX));
            p.u32(u32::try_from(*expected).unwrap_or(u32::MAX));
        }
        HardwareError::Timeout { sequence, timeout_s } => {
            p.u8(3);
            p.u64(*sequence);
            p.f64(*timeout_s);
        }
        HardwareError::Disconnected(text) => {
            p.u8(4);
            p.text(text);
        }
        HardwareError::Protocol(text) => {
            p.u8(5);
            p.text(text);
        }
        HardwareError::Plant(text) => {
            p.u8(6);
            p.text(text);
        }
        HardwareError::Replay(text) => {
            p.u8(7);
            p.text(text);
        }
        other => {
            p.u8(6);
            p.text(&other.to_string());
        }
    }
    finish(buf)
}

/// The plant's error an Error payload carries.
pub fn decode_error(payload: &[u8]) -> Result<HardwareError, HardwareError> {
    let mut t = Take::new(Kind::Error, payload);
    let unknown = |what: &str, code: u8| {
        HardwareError::Protocol(format!("an Error payload's {what} code {code} is unknown"))
    };
    let error = match t.u8("error code")? {
        1 => {
            let call = t.u8("call")?;
            let state = t.u8("state")?;
            HardwareError::WrongState {
                call: CALLS
                    .get(usize::from(call))
                    .ok_or_else(|| unknown("call", call))?,
                state: *STATES
                    .get(usize::from(state))
                    .ok_or_else(|| unknown("state", state))?,
            }
        }
        2 => {
            let what = t.u8("output vector")?;
            HardwareError::OutputSize {
                what: OUTPUTS
                    .get(usize::from(what))
                    .ok_or_else(|| unknown("output vector", what))?,
                given: t.u32("given")? as usize,
                expected: t.u32("expected")? as usize,
            }
        }
        3 => HardwareError::Timeout {
            sequence: t.u64("sequence")?,
            timeout_s: t.f64("timeout_s")?,
        },
        4 => HardwareError::Disconnected(t.text("message")?),
        5 => HardwareError::Protocol(format!("the plant refused a message: {}", t.text("message")?)),
        6 => HardwareError::Plant(t.text("message")?),
        7 => HardwareError::Replay(t.text("message")?),
        code => return Err(unknown("error", code)),
    };
    t.end()?;
    Ok(error)
}
