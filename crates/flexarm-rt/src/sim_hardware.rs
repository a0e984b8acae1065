//! The in-process simulated arm behind [`ArmHardware`]: the plant and its
//! sensor models ([`SimulatedArm`]: encoder quantisation, Table 3.5;
//! accelerometer bias and noise, §8.4) seen through the boards' converters
//! (A/D, D/A, [`Converter`]), with the plant-side watchdog of App. C.2 and
//! sensor faults injected on schedule for the fault-injection tests.
//!
//! The clock is simulated: each `write` integrates one period, so a run
//! goes as fast as the machine allows and gives the same log every time.

use crate::hardware::{ArmHardware, HardwareError, Lifecycle, LifecycleState, check_output_sizes};
use crate::io::{Converter, HardwareInfo, RawInputs, RawOutputs};
use flexarm_sim::integrate::IntegrationError;
use flexarm_sim::plant::{Plant, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::{LogRow, TipImpulse, period_cut, signal_stride};
use flexarm_sim::simulated_arm::SimulatedArm;
use serde::{Deserialize, Serialize};

/// The thesis' watchdog: each joint's DSP board expects the heartbeat at
/// 100 Hz and disables the joint when it stops (App. C.2): 10 ms.
pub const WATCHDOG_TIMEOUT_S: f64 = 0.01;

/// What a saturated channel reads on an ideal A/D (m/s²): beyond any
/// accelerometer's range.
pub const SATURATED_IDEAL_M_S2: f64 = 1e3;

/// A fault the simulated boards develop at a given time (the fault-injection tests).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SensorFaultInjection {
    /// The channel reads zero volts from then on (a disconnected sensor, §12.2.4).
    AccelerometerDead { channel: usize },
    /// The channel repeats its last sample.
    AccelerometerStuck { channel: usize },
    /// The channel sits on its A/D's upper rail (or reads 1e3 m/s² on an ideal one).
    AccelerometerSaturated { channel: usize },
    /// White noise of `std_m_s2` added to the channel.
    AccelerometerNoisy { channel: usize, std_m_s2: f64 },
    /// The encoder's count jumps by `counts` (a missed or spurious edge train).
    EncoderJump { joint: usize, counts: f64 },
    /// The encoder cable breaks: the board flags it and the count freezes.
    EncoderCable { joint: usize },
    /// The channel reads NaN (a broken conversion or a corrupt packet).
    AccelerometerNan { channel: usize },
}

/// A fault and when it starts (s, the plant's clock).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScheduledFault {
    pub at_time_s: f64,
    pub fault: SensorFaultInjection,
}

/// How the simulated boards are built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulatedBoards {
    /// The accelerometers' A/D: ideal (the Chapter 11 simulations) or a
    /// 12-bit one over a range (m/s²).
    pub accelerometer_adc: Converter,
    /// The amplifiers' D/A: ideal, or 12-bit over ±10 V (App. C.1).
    pub dac: Converter,
    /// The plant-side watchdog's timeout (s).
    pub watchdog_timeout_s: f64,
    pub faults: Vec<ScheduledFault>,
}

impl Default for SimulatedBoards {
    fn default() -> Self {
        SimulatedBoards {
            accelerometer_adc: Converter::Ideal,
            dac: Converter::Ideal,
            watchdog_timeout_s: WATCHDOG_TIMEOUT_S,
            faults: Vec::new(),
        }
    }
}

/// One sample of the true arm for a simulation's measures (a real arm has
/// no such record): its time (s), the first joints' coordinates (rad), the
/// end-point vibration [y, z] (m).
#[derive(Debug, Clone, PartialEq)]
pub struct TrueSample {
    pub time_s: f64,
    pub q_rad: Vec<f64>,
    pub tip_vibration_m: [f64; 2],
}

/// What a simulation records of the true arm, as the simulator always has:
/// a [`LogRow`] every `log_every` cycles (its `reference_rad` left for the
/// caller, who knows the reference), [`TrueSample`]s at every plant advance
/// that ends a signal interval, and the state after the last period.
#[derive(Debug, Clone, Default)]
pub struct TruthRecord {
    pub log_every: u64,
    pub rows: Vec<LogRow>,
    pub samples: Vec<TrueSample>,
    /// The state after the last write: its own clock (s), q and q̇.
    pub end: Option<PlantState>,
    stride: usize,
}

/// The simulated arm as a backend.
#[derive(Debug, Clone)]
pub struct SimulatedHardware {
    arm: SimulatedArm,
    info: HardwareInfo,
    boards: SimulatedBoards,
    accelerometers: Option<AccelerometerConfig>,
    lifecycle: Lifecycle,
    start_s: f64,
    /// Cycles written so far: the clock is `start_s + cycles × period`.
    cycles: u64,
    last_sequence: u64,
    /// The last heartbeat seen, and when it last changed (s).
    heartbeat: (u64, f64),
    watchdog_tripped: bool,
    /// Per channel, the value a stuck channel repeats.
    stuck: Vec<Option<f64>>,
    /// Per joint, the count a broken cable froze at.
    frozen: Vec<Option<f64>>,
    /// Scratch: the volts applied and the brakes held.
    volts: Vec<f64>,
    brakes: Vec<bool>,
    /// A noise source for injected noise (seeded, reproducible).
    noise_state: u64,
    /// An impulse at the tip, applied at the first read at or after its time.
    impulse: Option<TipImpulse>,
    truth: Option<TruthRecord>,
    /// Why the plant could not be advanced, if it could not.
    failure: Option<IntegrationError>,
}

impl SimulatedHardware {
    /// `plant` from `initial`, exchanging every `period_s` (the
    /// controller's period), with `accelerometers` if any, behind `boards`.
    /// `Err` where the boards or the accelerometers cannot work.
    pub fn new(
        plant: Plant,
        initial: PlantState,
        accelerometers: Option<AccelerometerConfig>,
        period_s: f64,
        boards: SimulatedBoards,
    ) -> Result<Self, HardwareError> {
        for (what, converter) in [
            ("accelerometer A/D", boards.accelerometer_adc),
            ("D/A", boards.dac),
        ] {
            if let Some(problem) = converter.problem() {
                return Err(HardwareError::Plant(format!("the {what}: {problem}")));
            }
        }
        if !(boards.watchdog_timeout_s > 0.0 && boards.watchdog_timeout_s.is_finite()) {
            return Err(HardwareError::Plant(format!(
                "the watchdog timeout {} s must be positive and finite",
                boards.watchdog_timeout_s
            )));
        }
        let cut = period_cut(period_s, accelerometers);
        let start_s = initial.time_s;
        let arm = SimulatedArm::new(plant, initial, accelerometers, cut, period_s)
            .map_err(|e| HardwareError::Plant(e.to_string()))?;
        let model = arm.arm();
        let dims = model.dims();
        for fault in &boards.faults {
            let (what, index, count) = match fault.fault {
                SensorFaultInjection::EncoderJump { joint, .. }
                | SensorFaultInjection::EncoderCable { joint } => ("joint", joint, dims.joints),
                SensorFaultInjection::AccelerometerDead { channel }
                | SensorFaultInjection::AccelerometerStuck { channel }
                | SensorFaultInjection::AccelerometerSaturated { channel }
                | SensorFaultInjection::AccelerometerNoisy { channel, .. }
                | SensorFaultInjection::AccelerometerNan { channel } => {
                    ("accelerometer channel", channel, dims.tip_channels)
                }
            };
            if index >= count {
                return Err(HardwareError::Plant(format!(
                    "an injected fault on {what} {index}: the arm has {count}"
                )));
            }
            let size = match fault.fault {
                SensorFaultInjection::AccelerometerNoisy { std_m_s2, .. } => Some(("noise", std_m_s2)),
                SensorFaultInjection::EncoderJump { counts, .. } => Some(("jump", counts.abs())),
                _ => None,
            };
            if let Some((what, value)) = size.filter(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
                return Err(HardwareError::Plant(format!(
                    "an injected fault's {what} of {value}: it must be finite and not negative"
                )));
            }
            if !(fault.at_time_s.is_finite() && fault.at_time_s >= 0.0) {
                return Err(HardwareError::Plant(format!(
                    "an injected fault at {} s: its time must be finite and not negative",
                    fault.at_time_s
                )));
            }
        }
        let info = HardwareInfo {
            name: model.name().to_string(),
            joints: dims.joints,
            accelerometer_channels: dims.tip_channels,
            accelerometer_samples_per_period: accelerometers.map_or(0, |_| cut.sub_steps),
            encoder_rad_per_count: model.joints().iter().map(|j| j.encoder_resolution_rad).collect(),
            accelerometer_adc: boards.accelerometer_adc,
            dac: boards.dac,
            voltage_limit_v: model.joints().iter().map(|j| j.voltage_limit_v).collect(),
            joint_range_rad: model
                .joints()
                .iter()
                .map(|j| (j.lower_limit_rad, j.upper_limit_rad))
                .collect(),
            period_s,
            accelerometer_rest_m_s2: arm.accelerometer_rest_reading().map(<[f64]>::to_vec),
        };
        Ok(SimulatedHardware {
            stuck: vec![None; dims.tip_channels],
            frozen: vec![None; dims.joints],
            volts: vec![0.0; dims.joints],
            brakes: vec![true; dims.joints],
            arm,
            info,
            boards,
            accelerometers,
            lifecycle: Lifecycle::default(),
            start_s,
            cycles: 0,
            last_sequence: 0,
            heartbeat: (0, start_s),
            watchdog_tripped: false,
            noise_state: 0x9E37_79B9_7F4A_7C15,
            impulse: None,
            truth: None,
            failure: None,
        })
    }

    /// An impulse at the end point (N·s) at `impulse.time_s`, applied to the
    /// plant at the first cycle at or after it (§11.3.2's disturbance).
    pub fn with_tip_impulse(mut self, impulse: Option<TipImpulse>) -> Self {
        self.impulse = impulse;
        self
    }

    /// Records the true arm as the simulator does ([`TruthRecord`]): a row
    /// every `log_every` cycles, capacity for `cycles` cycles.
    pub fn with_truth(mut self, log_every: u64, cycles: usize) -> Self {
        let stride = signal_stride(self.info.period_s, self.accelerometers);
        let pieces = self.arm.cut().pieces();
        let mut truth = TruthRecord {
            log_every: log_every.max(1),
            rows: Vec::with_capacity(cycles / log_every.max(1) as usize + 2),
            samples: Vec::with_capacity(cycles * pieces.div_ceil(stride) + 1),
            end: None,
            stride,
        };
        truth
            .samples
            .push(true_sample(&self.arm, self.arm.state(), self.start_s));
        self.truth = Some(truth);
        self
    }

    /// The truth recorded so far ([`SimulatedHardware::with_truth`]).
    pub fn take_truth(&mut self) -> Option<TruthRecord> {
        self.truth.take()
    }

    /// Why the plant could not be advanced, if a write failed so.
    pub fn failure(&self) -> Option<&IntegrationError> {
        self.failure.as_ref()
    }

    /// The simulated arm (its true state, for logs and measures).
    pub fn arm(&self) -> &SimulatedArm {
        &self.arm
    }

    /// The lifecycle state.
    pub fn state(&self) -> LifecycleState {
        self.lifecycle.state()
    }

    /// The plant's clock (s).
    pub fn time_s(&self) -> f64 {
        self.start_s + self.cycles as f64 * self.info.period_s
    }

    /// The exchange period (s).
    pub fn info_period_s(&self) -> f64 {
        self.info.period_s
    }

    /// Whether the watchdog has disabled the arm.
    pub fn watchdog_tripped(&self) -> bool {
        self.watchdog_tripped
    }

    /// A standard normal sample from a SplitMix64 stream (Box-Muller).
    fn gaussian(&mut self) -> f64 {
        let mut next = || {
            self.noise_state = self.noise_state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.noise_state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (u1, u2) = (next().max(f64::MIN_POSITIVE), next());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// The faults active at `time_s` applied to `inputs` as the boards
    /// would deliver them.
    fn apply_faults(&mut self, time_s: f64, inputs: &mut RawInputs) {
        let channels = self.info.accelerometer_channels;
        let samples = self.info.accelerometer_samples_per_period;
        let adc = self.info.accelerometer_adc;
        for i in 0..self.boards.faults.len() {
            let ScheduledFault { at_time_s, fault } = self.boards.faults[i];
            if time_s < at_time_s {
                continue;
            }
            match fault {
                SensorFaultInjection::AccelerometerDead { channel } => {
                    for k in 0..samples {
                        inputs.accelerometer_counts[k * channels + channel] = adc.to_counts(0.0);
                    }
                }
                SensorFaultInjection::AccelerometerStuck { channel } => {
                    let held = *self.stuck[channel].get_or_insert(inputs.accelerometer_counts[channel]);
                    for k in 0..samples {
                        inputs.accelerometer_counts[k * channels + channel] = held;
                    }
                }
                SensorFaultInjection::AccelerometerSaturated { channel } => {
                    let rail = adc.rails().map_or(SATURATED_IDEAL_M_S2, |(_, high)| high);
                    for k in 0..samples {
                        inputs.accelerometer_counts[k * channels + channel] = rail;
                    }
                }
                SensorFaultInjection::AccelerometerNoisy { channel, std_m_s2 } => {
                    for k in 0..samples {
                        let c = &mut inputs.accelerometer_counts[k * channels + channel];
                        let noisy = adc.to_value(*c) + std_m_s2 * self.gaussian();
                        *c = adc.to_counts(noisy);
                    }
                }
                SensorFaultInjection::AccelerometerNan { channel } => {
                    for k in 0..samples {
                        inputs.accelerometer_counts[k * channels + channel] = f64::NAN;
                    }
                }
                SensorFaultInjection::EncoderJump { joint, counts } => inputs.encoder_counts[joint] += counts,
                SensorFaultInjection::EncoderCable { joint } => {
                    inputs.encoder_counts[joint] =
                        *self.frozen[joint].get_or_insert(inputs.encoder_counts[joint]);
                    inputs.encoder_cable_ok[joint] = false;
                }
            }
        }
    }

    fn hold_safe(&mut self) {
        self.volts.fill(0.0);
        self.brakes.fill(true);
        self.arm.write(&self.volts);
        self.arm.set_brakes(&self.brakes);
    }
}

impl ArmHardware for SimulatedHardware {
    fn info(&self) -> &HardwareInfo {
        &self.info
    }

    fn configure(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("configure")?;
        self.hold_safe();
        Ok(())
    }

    fn activate(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("activate")?;
        self.heartbeat.1 = self.time_s();
        Ok(())
    }

    fn deactivate(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("deactivate")?;
        self.hold_safe();
        Ok(())
    }

    fn read(&mut self, inputs: &mut RawInputs) -> Result<(), HardwareError> {
        self.lifecycle.allow("read")?;
        let time_s = self.time_s();
        self.arm.set_time(time_s);
        if let Some(impulse) = self.impulse.filter(|i| i.time_s <= time_s) {
            self.arm.apply_tip_impulse(impulse.impulse_n_s);
            self.impulse = None;
        }
        inputs.time_s = time_s;
        inputs.sequence = self.last_sequence;
        let model = self.arm.arm();
        for j in 0..self.info.joints {
            let angle_rad = self.arm.state().q[model.drive_coordinate(j)];
            inputs.encoder_counts[j] = self.info.encoder_counts(j, angle_rad);
            inputs.encoder_cable_ok[j] = true;
        }
        let raw = self.arm.raw_accelerometer_samples();
        for (counts, value) in inputs.accelerometer_counts.iter_mut().zip(raw) {
            *counts = self.info.accelerometer_adc.to_counts(*value);
        }
        inputs.watchdog_tripped.fill(self.watchdog_tripped);
        self.apply_faults(time_s, inputs);
        Ok(())
    }

    fn write(&mut self, outputs: &RawOutputs) -> Result<(), HardwareError> {
        self.lifecycle.allow("write")?;
        check_output_sizes(outputs, &self.info)?;
        let now_s = self.time_s();
        if outputs.heartbeat != self.heartbeat.0 {
            self.heartbeat = (outputs.heartbeat, now_s);
        } else if now_s - self.heartbeat.1 >= self.boards.watchdog_timeout_s - 1e-12 {
            self.watchdog_tripped = true;
        }
        for j in 0..self.info.joints {
            let commanded = self.info.dac.to_value(outputs.dac_counts[j]);
            let live = outputs.amplifiers_enabled[j] && !self.watchdog_tripped;
            self.volts[j] = if live { commanded } else { 0.0 };
            self.brakes[j] = outputs.brakes_engaged[j] || self.watchdog_tripped;
        }
        self.arm.write(&self.volts);
        self.arm.set_brakes(&self.brakes);
        self.last_sequence = outputs.sequence;
        let (arm, truth, k) = (&mut self.arm, &mut self.truth, self.cycles);
        let period_start_s = self.start_s + k as f64 * self.info.period_s;
        if let Some(truth) = truth.as_mut().filter(|t| k % t.log_every == 0) {
            truth.rows.push(true_row(arm));
        }
        let cut = arm.cut();
        let pieces = cut.pieces();
        let next_start_s = self.start_s + (k + 1) as f64 * self.info.period_s;
        let advanced = arm.advance_period(&mut |piece, state, model| {
            if let Some(truth) = truth
                .as_mut()
                .filter(|t| piece.is_multiple_of(t.stride) || piece == pieces)
            {
                // At the period's end, the controller's clock (the plant's
                // sums chunks and drifts by round-off).
                let time_s = match piece == pieces {
                    true => next_start_s,
                    false => period_start_s + piece as f64 * cut.chunk_s,
                };
                truth.samples.push(TrueSample {
                    time_s,
                    q_rad: state.q[..model.dims().joints].to_vec(),
                    tip_vibration_m: model.end_point_vibration_m(&state.q),
                });
            }
        });
        if let Err(e) = advanced {
            self.lifecycle.fail();
            self.failure = Some(e.clone());
            return Err(HardwareError::Plant(e.to_string()));
        }
        if let Some(truth) = self.truth.as_mut() {
            match truth.end.as_mut() {
                Some(end) => end.clone_from(self.arm.state()),
                None => truth.end = Some(self.arm.state().clone()),
            }
        }
        self.cycles += 1;
        Ok(())
    }
}

/// The true arm now, as the simulator logs it (the reference left empty).
fn true_row(arm: &SimulatedArm) -> LogRow {
    let (model, state) = (arm.arm(), arm.state());
    let dims = model.dims();
    let mut deflections_m = vec![0.0; dims.tip_channels];
    model.link_tip_deflections_m(&state.q, &mut deflections_m);
    LogRow {
        time_s: state.time_s,
        joint_angles_rad: state.q[..dims.joints].to_vec(),
        reference_rad: Vec::new(),
        joint_velocities_rad_s: state.qd[..dims.joints].to_vec(),
        deflections_m,
        tip_vibration_m: model.end_point_vibration_m(&state.q),
        voltages_v: arm.held_voltages_v().to_vec(),
        tip_accelerations_m_s2: arm.readings().to_vec(),
    }
}

fn true_sample(arm: &SimulatedArm, state: &PlantState, time_s: f64) -> TrueSample {
    let model = arm.arm();
    TrueSample {
        time_s,
        q_rad: state.q[..model.dims().joints].to_vec(),
        tip_vibration_m: model.end_point_vibration_m(&state.q),
    }
}
