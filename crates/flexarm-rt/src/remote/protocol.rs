//! The wire format of the remote plant protocol (docs/runtime.md, "Remote
//! plant protocol"): a 20-byte header, then the kind's payload, all
//! little-endian, hand-encoded.
//!
//! ```text
//! offset size field
//!      0    4 magic "FXRP"
//!      4    2 protocol version (u16), [`VERSION`]
//!      6    1 kind (u8), [`Kind`]
//!      7    1 reserved, 0
//!      8    8 sequence (u64): the request's; a reply carries its request's
//!     16    4 payload length in bytes (u32)
//!     20    n payload
//! ```
//!
//! Decoding never panics: every malformed byte string is a
//! [`HardwareError::Protocol`] naming what was wrong. Encoding writes into a
//! caller's `Vec<u8>` that is cleared, not freed, so a loop that reuses it
//! allocates nothing once it has grown.

use crate::hardware::HardwareError;

/// The first four bytes of every message.
pub const MAGIC: [u8; 4] = *b"FXRP";
/// The protocol's version; a peer of another version is refused.
pub const VERSION: u16 = 1;
/// Bytes before the payload.
pub const HEADER_BYTES: usize = 20;
/// The largest UDP payload over IPv4: no message is longer.
pub const MAX_MESSAGE_BYTES: usize = 65_507;

/// What a message is. Requests go from the controller (client) to the
/// plant (server); each has one reply kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// The controller's settings; the plant builds its arm and answers [`Kind::Info`].
    Hello = 1,
    /// Unconfigured → inactive (the arm held); answered [`Kind::Ack`].
    Configure = 2,
    /// Inactive → active (clears a tripped watchdog); answered [`Kind::Ack`].
    Activate = 3,
    /// → inactive: zero volts, brakes engaged; answered [`Kind::Ack`].
    Deactivate = 4,
    /// The current inputs, the arm not advanced; answered [`Kind::Inputs`].
    Read = 5,
    /// The outputs for the next period: the plant runs one period and
    /// answers [`Kind::Inputs`] for the next cycle.
    Write = 6,
    /// The controller leaves: the arm is held safe, the session ends; answered [`Kind::Ack`].
    Bye = 7,
    /// Reply to Hello: the plant's `HardwareInfo`.
    Info = 0x81,
    /// Reply to a lifecycle request that succeeded (no payload).
    Ack = 0x82,
    /// Reply to Read and Write: `RawInputs`.
    Inputs = 0x83,
    /// Reply to any request that failed: a `HardwareError`.
    Error = 0x84,
}

impl Kind {
    /// The kind of byte `byte`, if it is one.
    pub fn from_byte(byte: u8) -> Option<Kind> {
        use Kind::*;
        Some(match byte {
            1 => Hello,
            2 => Configure,
            3 => Activate,
            4 => Deactivate,
            5 => Read,
            6 => Write,
            7 => Bye,
            0x81 => Info,
            0x82 => Ack,
            0x83 => Inputs,
            0x84 => Error,
            _ => return None,
        })
    }

    /// Whether the kind goes from the controller to the plant.
    pub fn is_request(self) -> bool {
        (self as u8) < 0x80
    }
}

/// A decoded header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub kind: Kind,
    pub sequence: u64,
}

fn bad(message: String) -> HardwareError {
    HardwareError::Protocol(message)
}

/// The header of `message` and its payload; `Err` on a wrong magic,
/// version, kind or reserved byte, or a length that is not the datagram's.
pub fn decode_header(message: &[u8]) -> Result<(Header, &[u8]), HardwareError> {
    if message.len() < HEADER_BYTES {
        return Err(bad(format!(
            "a message of {} bytes: the header alone has {HEADER_BYTES}",
            message.len()
        )));
    }
    if message[0..4] != MAGIC {
        return Err(bad(format!(
            "bad magic {:02x?}: a message starts with {MAGIC:02x?} (\"FXRP\")",
            &message[0..4]
        )));
    }
    let version = u16::from_le_bytes([message[4], message[5]]);
    if version != VERSION {
        return Err(bad(format!(
            "protocol version {version}: this side speaks version {VERSION}"
        )));
    }
    let kind = Kind::from_byte(message[6])
        .ok_or_else(|| bad(format!("unknown message kind 0x{:02x}", message[6])))?;
    if message[7] != 0 {
        return Err(bad(format!(
            "reserved byte 0x{:02x} at offset 7: it must be 0",
            message[7]
        )));
    }
    let mut sequence = [0u8; 8];
    sequence.copy_from_slice(&message[8..16]);
    let mut length = [0u8; 4];
    length.copy_from_slice(&message[16..20]);
    let length = u32::from_le_bytes(length) as usize;
    let payload = &message[HEADER_BYTES..];
    if payload.len() != length {
        return Err(bad(format!(
            "a {kind:?} message's header says {length} payload bytes, the message has {}",
            payload.len()
        )));
    }
    Ok((
        Header {
            kind,
            sequence: u64::from_le_bytes(sequence),
        },
        payload,
    ))
}

/// Starts a message of `kind` and `sequence` in `buf` (cleared); the
/// payload is appended, then [`finish`] writes its length.
pub fn begin(buf: &mut Vec<u8>, kind: Kind, sequence: u64) {
    buf.clear();
    buf.extend_from_slice(&MAGIC);
    buf.extend_from_slice(&VERSION.to_le_bytes());
    buf.push(kind as u8);
    buf.push(0);
    buf.extend_from_slice(&sequence.to_le_bytes());
    buf.extend_from_slice(&0u32.to_le_bytes());
}

/// Writes the payload's length into the header `begin` wrote; `Err` when
/// the message outgrew a datagram.
pub fn finish(buf: &mut [u8]) -> Result<(), HardwareError> {
    if buf.len() > MAX_MESSAGE_BYTES {
        return Err(bad(format!(
            "a message of {} bytes: a datagram holds {MAX_MESSAGE_BYTES}",
            buf.len()
        )));
    }
    let length = (buf.len() - HEADER_BYTES) as u32;
    buf[16..20].copy_from_slice(&length.to_le_bytes());
    Ok(())
}

/// A message with no payload (Configure, Activate, Deactivate, Read, Bye, Ack).
pub fn encode_empty(buf: &mut Vec<u8>, kind: Kind, sequence: u64) -> Result<(), HardwareError> {
    begin(buf, kind, sequence);
    finish(buf)
}

/// Appends little-endian fields to a payload.
pub struct Put<'a>(pub &'a mut Vec<u8>);

impl Put<'_> {
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// The value's IEEE-754 bits: NaN payloads and −0 go through unchanged.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub fn flag(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
    /// A count (u16) that must fit: sizes beyond 65 535 are refused.
    pub fn count(&mut self, what: &'static str, n: usize) -> Result<(), HardwareError> {
        let n = u16::try_from(n)
            .map_err(|_| bad(format!("{what}: {n} entries, a message carries at most 65535")))?;
        self.u16(n);
        Ok(())
    }
    /// A UTF-8 string after its length (u16), cut at 1024 bytes on a character boundary.
    pub fn text(&mut self, s: &str) {
        let mut end = s.len().min(1024);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        self.u16(end as u16);
        self.0.extend_from_slice(&s.as_bytes()[..end]);
    }
}

/// Reads little-endian fields from a payload, naming the field and the
/// offset of whatever is missing or malformed.
pub struct Take<'a> {
    bytes: &'a [u8],
    at: usize,
    kind: Kind,
}

impl<'a> Take<'a> {
    pub fn new(kind: Kind, payload: &'a [u8]) -> Self {
        Take {
            bytes: payload,
            at: 0,
            kind,
        }
    }

    fn bytes(&mut self, what: &str, n: usize) -> Result<&'a [u8], HardwareError> {
        let left = self.bytes.len() - self.at;
        if n > left {
            return Err(bad(format!(
                "the {:?} payload is truncated: {what} needs {n} bytes at offset {}, {left} are left",
                self.kind, self.at
            )));
        }
        let out = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], HardwareError> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.bytes(what, N)?);
        Ok(out)
    }

    pub fn u8(&mut self, what: &str) -> Result<u8, HardwareError> {
        Ok(self.array::<1>(what)?[0])
    }
    pub fn u16(&mut self, what: &str) -> Result<u16, HardwareError> {
        Ok(u16::from_le_bytes(self.array(what)?))
    }
    pub fn u32(&mut self, what: &str) -> Result<u32, HardwareError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    pub fn u64(&mut self, what: &str) -> Result<u64, HardwareError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    pub fn f64(&mut self, what: &str) -> Result<f64, HardwareError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    /// A flag byte: 0 or 1, anything else refused.
    pub fn flag(&mut self, what: &str) -> Result<bool, HardwareError> {
        let at = self.at;
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(bad(format!(
                "the {:?} payload's {what} at offset {at} is {other}: a flag is 0 or 1",
                self.kind
            ))),
        }
    }
    /// A count (u16) that must equal `expected` (the sizes fixed at Hello).
    pub fn count_of(&mut self, what: &str, expected: usize) -> Result<(), HardwareError> {
        let n = usize::from(self.u16(what)?);
        if n != expected {
            return Err(bad(format!(
                "the {:?} payload has {n} {what}, the arm {expected}",
                self.kind
            )));
        }
        Ok(())
    }
    /// `n` f64 values, refused before allocating when the payload is shorter.
    pub fn f64s(&mut self, what: &str, n: usize) -> Result<Vec<f64>, HardwareError> {
        let raw = self.bytes(what, n * 8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| {
                f64::from_bits(u64::from_le_bytes([
                    c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7],
                ]))
            })
            .collect())
    }
    pub fn text(&mut self, what: &str) -> Result<String, HardwareError> {
        let n = usize::from(self.u16(what)?);
        let at = self.at;
        let raw = self.bytes(what, n)?;
        std::str::from_utf8(raw).map(str::to_string).map_err(|e| {
            bad(format!(
                "the {:?} payload's {what} at offset {at} is not UTF-8: {e}",
                self.kind
            ))
        })
    }
    /// `Ok` when the payload has been read to its end.
    pub fn end(&self) -> Result<(), HardwareError> {
        match self.bytes.len() - self.at {
            0 => Ok(()),
            extra => Err(bad(format!(
                "the {:?} payload has {extra} bytes beyond its fields (from offset {})",
                self.kind, self.at
            ))),
        }
    }
}
