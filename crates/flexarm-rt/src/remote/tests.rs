//! The wire format: every message decodes back to what was encoded, bit
//! for bit; every malformed byte string is a named `Protocol` error.

use super::messages::*;
use super::protocol::*;
use crate::hardware::{HardwareError, LifecycleState};
use crate::io::{Converter, HardwareInfo, RawInputs, RawOutputs};
use flexarm_sim::sensors::{AccelerometerConfig, Disconnection};

fn info() -> HardwareInfo {
    HardwareInfo {
        name: "thesis ü".into(),
        joints: 3,
        accelerometer_channels: 4,
        accelerometer_samples_per_period: 4,
        encoder_rad_per_count: vec![1e-4, 2e-4, 0.0],
        accelerometer_adc: Converter::twelve_bit(50.0),
        dac: Converter::Ideal,
        voltage_limit_v: vec![10.0, 10.0, 4.5],
        joint_range_rad: vec![(-2.4, 2.4), (-0.5, 1.6), (-1.6, 1.6)],
        period_s: 1e-3,
        accelerometer_rest_m_s2: Some(vec![9.81, -0.1, 0.2, f64::NAN]),
    }
}

fn settings() -> PlantSettings {
    PlantSettings {
        period_s: 1e-3,
        accelerometers: Some(AccelerometerConfig {
            disconnection: Some(Disconnection {
                channel: 2,
                at_time_s: 0.5,
            }),
            ..AccelerometerConfig::default()
        }),
        accelerometer_adc: Converter::twelve_bit(50.0),
        dac: Converter::twelve_bit(10.0),
        initial_angles_rad: vec![0.1, -0.2, 0.3],
    }
}

fn inputs() -> RawInputs {
    let mut i = RawInputs::sized(&info());
    i.time_s = 0.123;
    i.sequence = 77;
    i.encoder_counts = vec![1.0, -2.0, f64::from_bits(0x7ff8_0000_dead_beef)];
    i.encoder_cable_ok[1] = false;
    for (k, c) in i.accelerometer_counts.iter_mut().enumerate() {
        *c = k as f64 * -0.37;
    }
    i.watchdog_tripped[2] = true;
    i
}

fn outputs() -> RawOutputs {
    let mut o = RawOutputs::safe(&info());
    o.sequence = 78;
    o.heartbeat = 5;
    o.dac_counts = vec![1.5, -0.0, 2047.0];
    o.amplifiers_enabled = vec![true, false, true];
    o
}

fn f64_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Every kind's message, and its payload decoder (an `Err` for a payload
/// it does not accept).
fn every_message() -> Vec<Vec<u8>> {
    let mut all = Vec::new();
    let mut buf = Vec::new();
    encode_hello(&mut buf, 1, &settings()).unwrap();
    all.push(buf.clone());
    encode_info(&mut buf, 1, &info()).unwrap();
    all.push(buf.clone());
    encode_outputs(&mut buf, 2, &outputs()).unwrap();
    all.push(buf.clone());
    encode_inputs(&mut buf, 2, &inputs()).unwrap();
    all.push(buf.clone());
    for e in [
        HardwareError::WrongState {
            call: "write",
            state: LifecycleState::Inactive,
        },
        HardwareError::Plant("diverged".into()),
    ] {
        encode_error(&mut buf, 3, &e).unwrap();
        all.push(buf.clone());
    }
    for kind in [
        Kind::Configure,
        Kind::Activate,
        Kind::Deactivate,
        Kind::Read,
        Kind::Bye,
        Kind::Ack,
    ] {
        encode_empty(&mut buf, kind, 4).unwrap();
        all.push(buf.clone());
    }
    all
}

/// Runs every payload decoder on `payload`; a decoder may accept it, but
/// what it refuses must be a `Protocol` error.
fn decode_every_way(payload: &[u8]) {
    let info = info();
    let mut i = RawInputs::sized(&info);
    let mut o = RawOutputs::safe(&info);
    let results = [
        decode_hello(payload).err(),
        decode_info(payload).err(),
        decode_inputs_into(payload, &mut i).err(),
        decode_outputs_into(payload, &mut o).err(),
        decode_error(payload).err(),
    ];
    for e in results.into_iter().flatten() {
        assert!(matches!(e, HardwareError::Protocol(_)), "{e:?}");
    }
}

#[test]
fn every_message_decodes_to_what_was_encoded_bit_for_bit() {
    let mut buf = Vec::new();
    encode_hello(&mut buf, 9, &settings()).unwrap();
    let (header, payload) = decode_header(&buf).unwrap();
    assert_eq!(
        header,
        Header {
            kind: Kind::Hello,
            sequence: 9
        }
    );
    assert_eq!(decode_hello(payload).unwrap(), settings());

    encode_info(&mut buf, 10, &info()).unwrap();
    let back = decode_info(decode_header(&buf).unwrap().1).unwrap();
    assert_eq!(back.name, "thesis ü");
    assert_eq!(
        f64_bits(back.accelerometer_rest_m_s2.as_ref().unwrap()),
        f64_bits(info().accelerometer_rest_m_s2.as_ref().unwrap())
    );
    assert_eq!(
        HardwareInfo {
            accelerometer_rest_m_s2: None,
            ..back
        },
        HardwareInfo {
            accelerometer_rest_m_s2: None,
            ..info()
        }
    );

    encode_inputs(&mut buf, 11, &inputs()).unwrap();
    let mut i = RawInputs::sized(&info());
    decode_inputs_into(decode_header(&buf).unwrap().1, &mut i).unwrap();
    assert_eq!(f64_bits(&i.encoder_counts), f64_bits(&inputs().encoder_counts));
    assert_eq!(
        f64_bits(&i.accelerometer_counts),
        f64_bits(&inputs().accelerometer_counts)
    );
    assert_eq!((i.time_s, i.sequence), (0.123, 77));
    assert_eq!(
        (i.encoder_cable_ok.clone(), i.watchdog_tripped.clone()),
        (inputs().encoder_cable_ok, inputs().watchdog_tripped)
    );

    encode_outputs(&mut buf, 12, &outputs()).unwrap();
    let mut o = RawOutputs::safe(&info());
    decode_outputs_into(decode_header(&buf).unwrap().1, &mut o).unwrap();
    assert_eq!(o, outputs());
    assert!(o.dac_counts[1].is_sign_negative(), "−0 stays −0");

    let wrong = HardwareError::OutputSize {
        what: "brakes_engaged",
        given: 2,
        expected: 3,
    };
    encode_error(&mut buf, 13, &wrong).unwrap();
    assert_eq!(decode_error(decode_header(&buf).unwrap().1).unwrap(), wrong);
    encode_error(&mut buf, 13, &HardwareError::Plant("diverged".into())).unwrap();
    assert_eq!(
        decode_error(decode_header(&buf).unwrap().1).unwrap(),
        HardwareError::Plant("diverged".into())
    );
}

/// The layout of docs/runtime.md: magic, version, kind, reserved,
/// sequence, length at their offsets.
#[test]
fn the_header_has_the_documented_layout() {
    let mut buf = Vec::new();
    encode_empty(&mut buf, Kind::Read, 0x0102_0304_0506_0708).unwrap();
    assert_eq!(
        buf,
        [
            b'F', b'X', b'R', b'P', 1, 0, 5, 0, 8, 7, 6, 5, 4, 3, 2, 1, 0, 0, 0, 0
        ]
    );
    encode_outputs(&mut buf, 1, &outputs()).unwrap();
    // outputs sequence, heartbeat, joint count, 3 D/A, 3 brakes, 3 enables.
    assert_eq!(buf.len(), HEADER_BYTES + 8 + 8 + 2 + 3 * 8 + 3 + 3);
    assert_eq!(
        u32::from_le_bytes(buf[16..20].try_into().unwrap()) as usize,
        buf.len() - HEADER_BYTES
    );
}

fn protocol_message(r: Result<(Header, &[u8]), HardwareError>) -> String {
    match r {
        Err(HardwareError::Protocol(m)) => m,
        other => panic!("not a protocol error: {other:?}"),
    }
}

#[test]
fn a_bad_header_names_what_is_wrong() {
    let mut good = Vec::new();
    encode_empty(&mut good, Kind::Read, 1).unwrap();
    let mut m = good.clone();
    m[0] = b'G';
    assert!(protocol_message(decode_header(&m)).contains("magic"));
    let mut m = good.clone();
    m[4] = 2;
    assert!(protocol_message(decode_header(&m)).contains("version 2"));
    let mut m = good.clone();
    m[6] = 0x42;
    assert!(protocol_message(decode_header(&m)).contains("kind 0x42"));
    let mut m = good.clone();
    m[7] = 1;
    assert!(protocol_message(decode_header(&m)).contains("reserved"));
    let mut m = good.clone();
    m.push(0);
    assert!(protocol_message(decode_header(&m)).contains("says 0 payload bytes, the message has 1"));
    assert!(protocol_message(decode_header(&good[..7])).contains("header alone"));
}

#[test]
fn a_payload_of_the_wrong_size_or_content_is_named() {
    let mut buf = Vec::new();
    encode_inputs(&mut buf, 1, &inputs()).unwrap();
    let payload = decode_header(&buf).unwrap().1;
    let mut two_joints = RawInputs::sized(&HardwareInfo { joints: 2, ..info() });
    let e = decode_inputs_into(payload, &mut two_joints).unwrap_err();
    assert_eq!(
        e,
        HardwareError::Protocol("the Inputs payload has 3 joints, the arm 2".into())
    );
    let mut i = RawInputs::sized(&info());
    let e = decode_inputs_into(&payload[..payload.len() - 1], &mut i).unwrap_err();
    assert!(e.to_string().contains("truncated: watchdog_tripped"), "{e}");
    let mut flag = payload.to_vec();
    *flag.last_mut().unwrap() = 2;
    let e = decode_inputs_into(&flag, &mut i).unwrap_err();
    assert!(e.to_string().contains("a flag is 0 or 1"), "{e}");
    let mut long = payload.to_vec();
    long.push(0);
    assert!(
        decode_inputs_into(&long, &mut i)
            .unwrap_err()
            .to_string()
            .contains("1 bytes beyond")
    );
}

/// SplitMix64: reproducible bytes without a dependency.
struct Bytes(u64);

impl Bytes {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn fill(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

/// Random strings, random payloads behind a valid header, every
/// truncation and every single-byte corruption of every message: each is
/// accepted or a `Protocol` error, never a panic.
#[test]
fn random_truncated_and_corrupted_bytes_are_protocol_errors() {
    let mut rng = Bytes(7);
    for _ in 0..20_000 {
        let n = (rng.next() % 300) as usize;
        let bytes = rng.fill(n);
        let _ = protocol_message(decode_header(&bytes));
        decode_every_way(&bytes);
    }
    for message in every_message() {
        for cut in 0..message.len() {
            let e = protocol_message(decode_header(&message[..cut]));
            assert!(e.contains("header") || e.contains("payload bytes"), "{e}");
            if cut >= HEADER_BYTES {
                decode_every_way(&message[HEADER_BYTES..cut]);
            }
        }
        for at in 0..message.len() {
            for _ in 0..8 {
                let mut corrupt = message.clone();
                corrupt[at] ^= 1 << (rng.next() % 8);
                if let Ok((_, payload)) = decode_header(&corrupt) {
                    decode_every_way(payload);
                }
            }
        }
    }
}
