//! Faults, typed, and the sensor monitor that detects them from the raw
//! inputs each cycle (§12.2.4: a disconnected accelerometer made the arm
//! "go dangerously unstable"; the encoder board flags a broken cable, App.
//! C.1).
//!
//! The monitor looks at the boards' samples, before any filter: a live
//! accelerometer always moves by its noise, so a channel that repeats the
//! same sample for [`MonitorSettings::stuck_samples`] samples is stuck (dead
//! when the value is zero volts); one on its rail for
//! [`MonitorSettings::saturated_samples`] is saturated; one whose white
//! noise, estimated from the second difference of its samples (which a
//! motion or vibration in the sensors' band hardly has), exceeds
//! [`MonitorSettings::noise_limit_m_s2`] is noisy beyond its band. An encoder whose count moves more in one
//! period than the joint can ([`MonitorSettings::max_joint_speed_rad_s`]) has
//! jumped. Any NaN is a fault.

use crate::io::{HardwareInfo, RawInputs};
use serde::{Deserialize, Serialize};

/// What went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum FaultCause {
    AccelerometerDead {
        channel: usize,
    },
    AccelerometerStuck {
        channel: usize,
    },
    AccelerometerSaturated {
        channel: usize,
    },
    AccelerometerNoisy {
        channel: usize,
        rms_m_s2: f64,
    },
    AccelerometerNan {
        channel: usize,
    },
    EncoderNan {
        joint: usize,
    },
    EncoderCable {
        joint: usize,
    },
    EncoderJump {
        joint: usize,
        jump_rad: f64,
    },
    /// The plant-side watchdog disabled the arm (the heartbeat stopped reaching it).
    PlantWatchdog,
    /// The plant did not answer, or is gone.
    PlantLost,
    /// A joint would pass its limit (Table 3.5) before the brakes could stop it.
    JointLimit {
        joint: usize,
        angle_rad: f64,
    },
    JointSpeed {
        joint: usize,
        speed_rad_s: f64,
    },
    /// A tip accelerometer (band-passed, its channel not itself faulty)
    /// reads more than the tip can take (Table 3.5's maximum tip acceleration).
    TipAcceleration {
        channel: usize,
        acceleration_m_s2: f64,
    },
    /// The operator pressed the E-stop.
    EmergencyStop,
    /// The controller's computation took longer than its period.
    Overrun {
        compute_s: f64,
    },
}

impl FaultCause {
    /// Whether the fault leaves the encoders good: then a controller that
    /// needs only them (PD with gravity and friction compensation) can go on.
    pub fn encoders_still_good(&self) -> bool {
        matches!(
            self,
            FaultCause::AccelerometerDead { .. }
                | FaultCause::AccelerometerStuck { .. }
                | FaultCause::AccelerometerSaturated { .. }
                | FaultCause::AccelerometerNoisy { .. }
                | FaultCause::AccelerometerNan { .. }
        )
    }

    /// The accelerometer channel a sensor fault is on, if it is on one.
    pub fn accelerometer_channel(&self) -> Option<usize> {
        match *self {
            FaultCause::AccelerometerDead { channel }
            | FaultCause::AccelerometerStuck { channel }
            | FaultCause::AccelerometerSaturated { channel }
            | FaultCause::AccelerometerNoisy { channel, .. }
            | FaultCause::AccelerometerNan { channel } => Some(channel),
            _ => None,
        }
    }

    /// In words, for the operator.
    pub fn describe(&self) -> String {
        match *self {
            FaultCause::AccelerometerDead { channel } => {
                format!("accelerometer channel {channel} is dead (reads zero volts)")
            }
            FaultCause::AccelerometerStuck { channel } => {
                format!("accelerometer channel {channel} is stuck (repeats one sample)")
            }
            FaultCause::AccelerometerSaturated { channel } => {
                format!("accelerometer channel {channel} is saturated")
            }
            FaultCause::AccelerometerNoisy { channel, rms_m_s2 } => {
                format!("accelerometer channel {channel} is noisy beyond its band ({rms_m_s2:.3} m/s² rms)")
            }
            FaultCause::AccelerometerNan { channel } => format!("accelerometer channel {channel} reads NaN"),
            FaultCause::EncoderNan { joint } => format!("encoder {} reads NaN", joint + 1),
            FaultCause::EncoderCable { joint } => format!("encoder {} cable failure", joint + 1),
            FaultCause::EncoderJump { joint, jump_rad } => {
                format!(
                    "encoder {} jumped by {:.4}° in one period",
                    joint + 1,
                    jump_rad.to_degrees()
                )
            }
            FaultCause::PlantWatchdog => "the plant's watchdog disabled the arm (heartbeat lost)".into(),
            FaultCause::PlantLost => "the plant does not answer".into(),
            FaultCause::JointLimit { joint, angle_rad } => format!(
                "joint {} at {:.2}° would pass its limit before stopping",
                joint + 1,
                angle_rad.to_degrees()
            ),
            FaultCause::JointSpeed { joint, speed_rad_s } => {
                format!(
                    "joint {} at {:.3} rad/s, beyond its speed limit",
                    joint + 1,
                    speed_rad_s
                )
            }
            FaultCause::TipAcceleration {
                channel,
                acceleration_m_s2,
            } => format!(
                "tip accelerometer channel {channel} reads {acceleration_m_s2:.1} m/s², beyond the tip's limit"
            ),
            FaultCause::EmergencyStop => "emergency stop".into(),
            FaultCause::Overrun { compute_s } => {
                format!(
                    "the controller took {:.3} ms, longer than its period",
                    compute_s * 1e3
                )
            }
        }
    }
}

/// A fault as logged: when (s, the loop's clock), which cycle, what.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    pub time_s: f64,
    pub cycle: u64,
    pub cause: FaultCause,
}

/// The sensor monitor's thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MonitorSettings {
    /// Samples of one unchanged value that make a channel stuck: 40 (10 ms
    /// at 4 kHz). A live channel's noise (0.02 m/s², §8.4, about one count
    /// of a ±5 g 12-bit A/D) repeats a count with probability below 1/2,
    /// so 40 in a row happen once in 10¹² windows.
    pub stuck_samples: usize,
    /// Samples on a rail that make a channel saturated: 4 (1 ms at 4 kHz).
    pub saturated_samples: usize,
    /// On an ideal A/D (no rails), the reading that counts as saturated (m/s²).
    pub saturation_m_s2: f64,
    /// The white noise, rms (m/s²), beyond which a channel is noisy: 1 m/s²,
    /// 50 times the sensors' (§8.4). It is estimated as the rms of the
    /// second difference x[k] − 2x[k−1] + x[k−2] over √6 (exact for white
    /// noise); a vibration of amplitude A at f adds A(2πf/f_s)², at 4 kHz
    /// 2.5e-4 A at 10 Hz and 0.025 A at 100 Hz: a tip struck to 30 g at the
    /// first modes stays far below.
    pub noise_limit_m_s2: f64,
    /// Samples the noise estimate averages over (its time constant), and
    /// how long it must stay beyond the limit.
    pub noise_window_samples: usize,
    /// Above this a joint's encoder cannot move in one period (rad/s).
    pub max_joint_speed_rad_s: f64,
}

impl Default for MonitorSettings {
    fn default() -> Self {
        MonitorSettings {
            stuck_samples: 40,
            saturated_samples: 4,
            saturation_m_s2: 500.0,
            noise_limit_m_s2: 1.0,
            noise_window_samples: 64,
            max_joint_speed_rad_s: 20.0,
        }
    }
}

/// Per channel: the last two samples, how long the last has repeated, how
/// long on a rail, the running mean square of the second difference and
/// samples seen.
#[derive(Debug, Clone, Copy, Default)]
struct ChannelWatch {
    last: f64,
    before_last: f64,
    repeats: usize,
    on_rail: usize,
    change_ms: f64,
    /// Samples in a row the noise estimate has been beyond the limit.
    noisy_for: usize,
    seen: usize,
}

/// The sensor monitor (mutable state sized once).
#[derive(Debug, Clone)]
pub struct SensorMonitor {
    settings: MonitorSettings,
    channels: Vec<ChannelWatch>,
    last_counts: Vec<Option<f64>>,
}

impl SensorMonitor {
    pub fn new(info: &HardwareInfo, settings: MonitorSettings) -> Self {
        SensorMonitor {
            settings,
            channels: vec![ChannelWatch::default(); info.accelerometer_channels],
            last_counts: vec![None; info.joints],
        }
    }

    /// Checks one cycle's inputs; the first fault found, if any (the
    /// encoders first: they are what the fallback needs). No allocation.
    pub fn check(&mut self, info: &HardwareInfo, inputs: &RawInputs) -> Option<FaultCause> {
        let period_s = info.period_s;
        for j in 0..info.joints {
            let counts = inputs.encoder_counts[j];
            if !counts.is_finite() {
                return Some(FaultCause::EncoderNan { joint: j });
            }
            if !inputs.encoder_cable_ok[j] {
                return Some(FaultCause::EncoderCable { joint: j });
            }
            if let Some(last) = self.last_counts[j].replace(counts) {
                let jump_rad = info.encoder_angle_rad(j, counts) - info.encoder_angle_rad(j, last);
                // One count of slack: quantisation moves a still joint by one.
                let slack = info.encoder_rad_per_count[j].max(0.0);
                if jump_rad.abs() > self.settings.max_joint_speed_rad_s * period_s + slack {
                    return Some(FaultCause::EncoderJump { joint: j, jump_rad });
                }
            }
        }
        if inputs.watchdog_tripped.iter().any(|&t| t) {
            return Some(FaultCause::PlantWatchdog);
        }
        if inputs.sequence == 0 {
            return None;
        }
        let channels = self.channels.len();
        let samples = info.accelerometer_samples_per_period;
        let adc = info.accelerometer_adc;
        let zero = adc.to_counts(0.0);
        for k in 0..samples {
            for c in 0..channels {
                let counts = inputs.accelerometer_counts[k * channels + c];
                if !counts.is_finite() {
                    return Some(FaultCause::AccelerometerNan { channel: c });
                }
                let s = self.settings;
                let w = &mut self.channels[c];
                let saturated = adc.at_rail(counts)
                    || (adc.rails().is_none() && adc.to_value(counts).abs() >= s.saturation_m_s2);
                w.on_rail = if saturated { w.on_rail + 1 } else { 0 };
                if w.seen > 0 {
                    w.repeats = if counts == w.last { w.repeats + 1 } else { 0 };
                }
                if w.seen > 1 {
                    let curvature =
                        adc.to_value(counts) - 2.0 * adc.to_value(w.last) + adc.to_value(w.before_last);
                    w.change_ms += (curvature * curvature - w.change_ms) / s.noise_window_samples as f64;
                }
                (w.before_last, w.last) = (w.last, counts);
                w.seen += 1;
                if w.on_rail >= s.saturated_samples {
                    return Some(FaultCause::AccelerometerSaturated { channel: c });
                }
                if w.repeats + 1 >= s.stuck_samples {
                    return Some(match counts == zero {
                        true => FaultCause::AccelerometerDead { channel: c },
                        false => FaultCause::AccelerometerStuck { channel: c },
                    });
                }
                // Beyond the limit for a whole window: noise, not one spike
                // (a blow at the tip, a quantisation step).
                let rms_m_s2 = (w.change_ms / 6.0).sqrt();
                w.noisy_for = if rms_m_s2 > s.noise_limit_m_s2 {
                    w.noisy_for + 1
                } else {
                    0
                };
                if w.seen > 2 * s.noise_window_samples && w.noisy_for >= s.noise_window_samples {
                    return Some(FaultCause::AccelerometerNoisy { channel: c, rms_m_s2 });
                }
            }
        }
        None
    }
}
