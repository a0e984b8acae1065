//! The arm's I/O as its boards see it (App. C.1): per joint an encoder
//! count with the encoder board's cable-failure flag (the DS3001 detects
//! cable and encoder-supply failures), an amplifier D/A and enable, a
//! fail-safe brake and the watchdog it answers to; per accelerometer channel
//! the A/D samples of one controller period. And the converters between
//! counts and SI units.
//!
//! Counts are carried as `f64`: a real board's are whole numbers; an
//! **ideal** converter (no quantisation, no rails; what the Chapter 11
//! simulations assume for the A/D and D/A) passes the SI value through as
//! its "count", bit for bit.

use serde::{Deserialize, Serialize};

/// A converter between a signed quantity and its counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Converter {
    /// No quantisation and no rails: the count is the value (SI).
    Ideal,
    /// `bits` bits (two's complement) over ±`full_scale` (SI): counts from
    /// −2^(bits−1) to 2^(bits−1) − 1, one count = full_scale / 2^(bits−1).
    Bits { bits: u32, full_scale: f64 },
}

/// Most bits a converter may have (a 24-bit sigma-delta is the finest in use).
pub const MAX_CONVERTER_BITS: u32 = 24;

impl Converter {
    /// A 12-bit converter over ±`full_scale`, the thesis' A/D and D/A (App. C.1).
    pub fn twelve_bit(full_scale: f64) -> Self {
        Converter::Bits { bits: 12, full_scale }
    }

    /// `Some(reason)` when the converter cannot work: bits outside
    /// 2..=[`MAX_CONVERTER_BITS`], or a full scale not positive and finite.
    pub fn problem(&self) -> Option<String> {
        match *self {
            Converter::Ideal => None,
            Converter::Bits { bits, .. } if !(2..=MAX_CONVERTER_BITS).contains(&bits) => {
                Some(format!("{bits} bits: a converter has 2 to {MAX_CONVERTER_BITS}"))
            }
            Converter::Bits { full_scale, .. } if !(full_scale > 0.0 && full_scale.is_finite()) => {
                Some(format!("full scale {full_scale}: it must be positive and finite"))
            }
            Converter::Bits { .. } => None,
        }
    }

    /// One count in SI units (`None` for the ideal converter).
    pub fn lsb(&self) -> Option<f64> {
        match *self {
            Converter::Ideal => None,
            Converter::Bits { bits, full_scale } => Some(full_scale / f64::from(1u32 << (bits - 1))),
        }
    }

    /// The lowest and highest counts (`None` for the ideal converter).
    pub fn rails(&self) -> Option<(f64, f64)> {
        match *self {
            Converter::Ideal => None,
            Converter::Bits { bits, .. } => {
                let half = f64::from(1u32 << (bits - 1));
                Some((-half, half - 1.0))
            }
        }
    }

    /// The count `value` (SI) converts to: rounded to the nearest count and
    /// held at the rails. NaN stays NaN (a broken channel must show).
    pub fn to_counts(&self, value: f64) -> f64 {
        match (self.lsb(), self.rails()) {
            (Some(lsb), Some((low, high))) => (value / lsb).round().clamp(low, high),
            _ => value,
        }
    }

    /// The value (SI) a count stands for.
    pub fn to_value(&self, counts: f64) -> f64 {
        match self.lsb() {
            Some(lsb) => counts * lsb,
            None => counts,
        }
    }

    /// Whether `counts` sits on a rail (never for the ideal converter).
    pub fn at_rail(&self, counts: f64) -> bool {
        self.rails()
            .is_some_and(|(low, high)| counts <= low || counts >= high)
    }
}

/// What a backend is: its sizes and converters, fixed once configured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HardwareInfo {
    /// For messages and logs: the robot, or the lab's name for its rig.
    pub name: String,
    pub joints: usize,
    /// Accelerometer channels (y and z of each sensed link tip, in the
    /// order the controllers read them, docs/conventions.md).
    pub accelerometer_channels: usize,
    /// A/D samples per channel in one controller period (the thesis: 4 kHz
    /// under a 1 kHz controller, 4; 0 without accelerometers).
    pub accelerometer_samples_per_period: usize,
    /// Radians per encoder count, per joint (0: an ideal encoder, the
    /// count is the angle).
    pub encoder_rad_per_count: Vec<f64>,
    /// The accelerometer A/D, counts to m/s².
    pub accelerometer_adc: Converter,
    /// The amplifier D/A, volts to counts.
    pub dac: Converter,
    /// The exchange period the backend runs at (s).
    pub period_s: f64,
    /// What the accelerometers read at rest before the run (m/s², per
    /// channel; the conditioning filters start settled on it), where the
    /// backend knows it.
    pub accelerometer_rest_m_s2: Option<Vec<f64>>,
}

impl HardwareInfo {
    /// The encoder angle (rad) of `counts` on joint `joint`.
    pub fn encoder_angle_rad(&self, joint: usize, counts: f64) -> f64 {
        match self.encoder_rad_per_count[joint] {
            r if r > 0.0 => counts * r,
            _ => counts,
        }
    }

    /// The count an angle (rad) reads on joint `joint`.
    pub fn encoder_counts(&self, joint: usize, angle_rad: f64) -> f64 {
        match self.encoder_rad_per_count[joint] {
            r if r > 0.0 => (angle_rad / r).round(),
            _ => angle_rad,
        }
    }
}

/// One read of the boards: what the arm reports at the start of a cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RawInputs {
    /// The backend's clock (s): simulated time, or the plant's own.
    pub time_s: f64,
    /// Which cycle's reply this is: the sequence of the outputs it follows
    /// (0 before the first write).
    pub sequence: u64,
    pub encoder_counts: Vec<f64>,
    /// false where the encoder board reports a cable or supply failure.
    pub encoder_cable_ok: Vec<bool>,
    /// The period's A/D samples, sample-major: sample k of channel c at
    /// `k * channels + c`.
    pub accelerometer_counts: Vec<f64>,
    /// Per joint, true once the plant-side watchdog has disabled the joint
    /// and engaged its brake (the heartbeat stopped).
    pub watchdog_tripped: Vec<bool>,
}

impl RawInputs {
    /// Inputs sized for `info`, all zero, cables good.
    pub fn sized(info: &HardwareInfo) -> Self {
        RawInputs {
            time_s: 0.0,
            sequence: 0,
            encoder_counts: vec![0.0; info.joints],
            encoder_cable_ok: vec![true; info.joints],
            accelerometer_counts: vec![
                0.0;
                info.accelerometer_channels * info.accelerometer_samples_per_period
            ],
            watchdog_tripped: vec![false; info.joints],
        }
    }
}

/// One write to the boards: what the controller commands for the next period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RawOutputs {
    /// Increases by one per cycle; the reply carries it back.
    pub sequence: u64,
    /// Amplifier D/A counts, per joint.
    pub dac_counts: Vec<f64>,
    /// true: the joint's fail-safe brake is engaged (it holds the joint).
    pub brakes_engaged: Vec<bool>,
    /// false: the joint's amplifier is disabled (no torque whatever the D/A).
    pub amplifiers_enabled: Vec<bool>,
    /// Toggled by a live controller every cycle; the plant-side watchdog
    /// trips when it stops changing (App. C.2).
    pub heartbeat: u64,
}

impl RawOutputs {
    /// The safe outputs for `info`: zero volts, brakes engaged, amplifiers off.
    pub fn safe(info: &HardwareInfo) -> Self {
        RawOutputs {
            sequence: 0,
            dac_counts: vec![info.dac.to_counts(0.0); info.joints],
            brakes_engaged: vec![true; info.joints],
            amplifiers_enabled: vec![false; info.joints],
            heartbeat: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 12-bit ±10 V D/A: 4096 counts, one count 10/2048 V = 4.88 mV; the
    /// rails are −2048 and 2047; values beyond are held there.
    #[test]
    fn a_twelve_bit_converter_has_4096_counts_over_its_range() {
        let dac = Converter::twelve_bit(10.0);
        assert_eq!(dac.lsb(), Some(10.0 / 2048.0));
        assert_eq!(dac.rails(), Some((-2048.0, 2047.0)));
        assert_eq!(dac.to_counts(1.0), (2048.0f64 / 10.0).round());
        assert_eq!(dac.to_counts(25.0), 2047.0);
        assert_eq!(dac.to_counts(-25.0), -2048.0);
        assert!(dac.at_rail(dac.to_counts(-25.0)) && !dac.at_rail(0.0));
        // Half a count either side of a value rounds back to it.
        let v = 3.21;
        let back = dac.to_value(dac.to_counts(v));
        assert!((back - v).abs() <= 0.5 * dac.lsb().unwrap());
        assert!(dac.to_counts(f64::NAN).is_nan());
    }

    #[test]
    fn an_ideal_converter_passes_values_bit_for_bit() {
        for v in [0.1, -7.3e-5, 1e9, f64::NAN] {
            let c = Converter::Ideal.to_counts(v);
            assert!(c.to_bits() == v.to_bits() || (c.is_nan() && v.is_nan()));
            assert_eq!(Converter::Ideal.to_value(c).to_bits(), c.to_bits());
        }
        assert!(!Converter::Ideal.at_rail(1e300));
    }

    #[test]
    fn converters_that_cannot_work_are_named() {
        assert!(
            Converter::Bits {
                bits: 1,
                full_scale: 1.0
            }
            .problem()
            .unwrap()
            .contains("1 bits")
        );
        assert!(
            Converter::Bits {
                bits: 12,
                full_scale: -1.0
            }
            .problem()
            .unwrap()
            .contains("full scale")
        );
        assert!(Converter::twelve_bit(10.0).problem().is_none());
    }
}
