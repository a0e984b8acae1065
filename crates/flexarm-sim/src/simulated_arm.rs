//! The simulated arm as one piece: the plant, its integrator and the sensor
//! models (encoder quantisation, Table 3.5; tip accelerometers sampled several
//! times per controller period and averaged, §8.4) behind the read/write
//! surface a real arm's hardware interface has. The runtime's in-process
//! backend (`flexarm_rt::sim_hardware`) puts the boards' converters, the
//! watchdog and the faults around it; nothing reaches into the arm's
//! kinematics through it.

use crate::integrate::IntegrationError;
use crate::plant::{Plant, PlantState};
use crate::sensors::{AccelerometerConfig, TipAccelerometers};
use crate::sim::SimError;
use flexarm_control::{Controller, Measurement};
use flexarm_model::arm::{ArmModel, Dims};
use thiserror::Error;

/// A controller whose signals do not fit the arm it is asked to drive.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalSizeMismatch {
    #[error("controller {controller} drives {controller_joints} joints; the arm \"{arm}\" has {arm_joints}")]
    Joints {
        controller: String,
        controller_joints: usize,
        arm: String,
        arm_joints: usize,
    },
    #[error(
        "controller {controller} reads {controller_channels} tip accelerometer channels; the arm \"{arm}\" has {arm_channels}"
    )]
    TipChannels {
        controller: String,
        controller_channels: usize,
        arm: String,
        arm_channels: usize,
    },
}

impl SignalSizeMismatch {
    /// `Ok` when `controller` reads and writes signals of `arm`'s sizes
    /// (a controller that reads no accelerometer fits any number of channels).
    pub fn check(controller: &dyn Controller, arm: &dyn ArmModel) -> Result<(), Self> {
        let dims = arm.dims();
        if controller.joint_count() != dims.joints {
            return Err(SignalSizeMismatch::Joints {
                controller: controller.name().to_string(),
                controller_joints: controller.joint_count(),
                arm: arm.name().to_string(),
                arm_joints: dims.joints,
            });
        }
        let channels = controller.tip_channel_count();
        if channels != 0 && channels != dims.tip_channels {
            return Err(SignalSizeMismatch::TipChannels {
                controller: controller.name().to_string(),
                controller_channels: channels,
                arm: arm.name().to_string(),
                arm_channels: dims.tip_channels,
            });
        }
        Ok(())
    }
}

/// How one controller period is cut: accelerometer samples per period and
/// plant advances per accelerometer sample (each `chunk_s` long).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodCut {
    pub sub_steps: usize,
    pub chunks: usize,
    pub chunk_s: f64,
}

impl PeriodCut {
    /// Plant advances in one controller period.
    pub fn pieces(&self) -> usize {
        self.sub_steps * self.chunks
    }
}

/// The plant and its sensors, with the state they share; every signal sized
/// by the arm's [`Dims`].
#[derive(Debug, Clone)]
pub struct SimulatedArm {
    plant: Plant,
    state: PlantState,
    accelerometers: Option<TipAccelerometers>,
    /// What [`SimulatedArm::read`] last reported: the encoders and the latest
    /// averaged accelerometer readings (m/s², zero without sensors).
    measurement: Measurement,
    /// The voltages held by the zero-order hold (V), saturated, one per joint.
    held_v: Vec<f64>,
    cut: PeriodCut,
    /// The period's raw accelerometer samples (m/s², before the band-pass),
    /// sample-major: sample k of channel c at `k * channels + c`.
    raw_samples: Vec<f64>,
    /// What the accelerometers read at rest before the run (m/s²).
    rest_reading: Vec<f64>,
    /// Scratch: q̈, the specific force at the sensors, one sample's readings
    /// and their sum over the period.
    qdd: Vec<f64>,
    specific_force: Vec<f64>,
    reading: Vec<f64>,
    reading_sum: Vec<f64>,
}

impl SimulatedArm {
    /// The plant at `initial` with accelerometers sampled `cut.sub_steps`
    /// times per period, if any, one per tip channel of the arm; `Err` when
    /// the accelerometer settings are invalid.
    pub fn new(
        plant: Plant,
        initial: PlantState,
        accelerometers: Option<AccelerometerConfig>,
        cut: PeriodCut,
        period_s: f64,
    ) -> Result<Self, SimError> {
        let dims: Dims = plant.arm().dims();
        let accelerometers = match accelerometers {
            Some(c) => {
                let effective = AccelerometerConfig {
                    sample_rate_hz: cut.sub_steps as f64 / period_s,
                    ..c
                };
                let sensors = TipAccelerometers::new(effective, dims.tip_channels);
                Some(sensors.ok_or(SimError::BadAccelerometers)?)
            }
            None => None,
        };
        let samples = accelerometers.as_ref().map_or(0, |_| cut.sub_steps);
        let mut arm = SimulatedArm {
            raw_samples: vec![0.0; samples * dims.tip_channels],
            rest_reading: vec![0.0; dims.tip_channels],
            qdd: vec![0.0; dims.coordinates],
            plant,
            state: initial,
            accelerometers,
            measurement: Measurement::zeros(dims.joints, dims.tip_channels),
            held_v: vec![0.0; dims.joints],
            cut,
            specific_force: vec![0.0; dims.tip_channels],
            reading: vec![0.0; dims.tip_channels],
            reading_sum: vec![0.0; dims.tip_channels],
        };
        if let Some(sensors) = arm.accelerometers.as_mut() {
            // Held at rest before the run (q̈ = 0): the reading the filters settled on.
            let zero = vec![0.0; dims.coordinates];
            let s = &arm.state;
            arm.plant
                .arm()
                .tip_specific_force(&s.q, &s.qd, &zero, &mut arm.specific_force);
            sensors.settle(&arm.specific_force);
            sensors.rest_reading_into(&arm.specific_force, &mut arm.rest_reading);
        }
        Ok(arm)
    }

    /// How a controller period is cut.
    pub fn cut(&self) -> PeriodCut {
        self.cut
    }

    /// The arm being simulated.
    pub fn arm(&self) -> &dyn ArmModel {
        self.plant.arm()
    }

    /// The true state (for logs and measures; a controller sees [`Self::read`]).
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Sets the clock (the controller's sample instant).
    pub fn set_time(&mut self, time_s: f64) {
        self.state.time_s = time_s;
    }

    /// What the sensors report now: the encoders (true angles quantised to
    /// whole counts) and the latest averaged accelerometer readings.
    pub fn read(&mut self) -> &Measurement {
        let arm = self.plant.arm();
        let m = &mut self.measurement;
        m.time_s = self.state.time_s;
        for (j, reading) in m.joint_angles_rad.iter_mut().enumerate() {
            let angle = self.state.q[arm.drive_coordinate(j)];
            let count = arm.joints()[j].encoder_resolution_rad;
            *reading = if count > 0.0 {
                (angle / count).round() * count
            } else {
                angle
            };
        }
        &self.measurement
    }

    /// Holds `command` (V, one per joint), saturated at the amplifiers'
    /// limits, until the next write; returns what is applied.
    pub fn write(&mut self, command: &[f64]) -> &[f64] {
        let joints = self.plant.arm().joints();
        for ((held, &volts), joint) in self.held_v.iter_mut().zip(command).zip(joints) {
            *held = volts.clamp(-joint.voltage_limit_v, joint.voltage_limit_v);
        }
        &self.held_v
    }

    /// The voltages the zero-order hold applies (V), one per joint.
    pub fn held_voltages_v(&self) -> &[f64] {
        &self.held_v
    }

    /// The latest averaged accelerometer readings (m/s²), one per tip channel.
    pub fn readings(&self) -> &[f64] {
        &self.measurement.tip_accelerations_m_s2
    }

    /// The last period's raw accelerometer samples (m/s², bias and noise in,
    /// before the band-pass), sample-major (sample k of channel c at
    /// `k * channels + c`); empty without accelerometers.
    pub fn raw_accelerometer_samples(&self) -> &[f64] {
        &self.raw_samples
    }

    /// What the accelerometers read at rest before the run (m/s², per
    /// channel): the value their band-pass filters start settled on.
    pub fn accelerometer_rest_reading(&self) -> Option<&[f64]> {
        self.accelerometers.as_ref().map(|_| &self.rest_reading[..])
    }

    /// Engages (true) or releases each joint's fail-safe brake ([`Plant::set_brakes`]).
    pub fn set_brakes(&mut self, engaged: &[bool]) {
        self.plant.set_brakes(engaged);
    }

    /// Applies an impulse at the end point (N·s, [y, z] of the undeformed last link).
    pub fn apply_tip_impulse(&mut self, impulse_n_s: [f64; 2]) {
        self.plant.apply_tip_impulse(&mut self.state, impulse_n_s);
    }

    /// Advances one controller period under the held voltages, sampling the
    /// accelerometers; `after_piece(piece, state, arm)` is called after each
    /// plant advance (pieces numbered from 1 to [`PeriodCut::pieces`]).
    pub fn advance_period(
        &mut self,
        after_piece: &mut dyn FnMut(usize, &PlantState, &dyn ArmModel),
    ) -> Result<(), IntegrationError> {
        let PeriodCut {
            sub_steps,
            chunks,
            chunk_s,
        } = self.cut;
        self.reading_sum.fill(0.0);
        for s in 0..sub_steps {
            for c in 1..=chunks {
                self.plant.advance(&mut self.state, &self.held_v, chunk_s)?;
                after_piece(s * chunks + c, &self.state, self.plant.arm());
            }
            if let Some(sensors) = self.accelerometers.as_mut() {
                self.plant.accelerations(&self.state, &self.held_v, &mut self.qdd);
                let st = &self.state;
                self.plant
                    .arm()
                    .tip_specific_force(&st.q, &st.qd, &self.qdd, &mut self.specific_force);
                let channels = self.reading.len();
                let raw = &mut self.raw_samples[s * channels..(s + 1) * channels];
                sensors.sample_into(st.time_s, &self.specific_force, raw, &mut self.reading);
                for (sum, reading) in self.reading_sum.iter_mut().zip(&self.reading) {
                    *sum += reading;
                }
            }
        }
        if self.accelerometers.is_some() {
            let readings = self.measurement.tip_accelerations_m_s2.iter_mut();
            for (reading, sum) in readings.zip(&self.reading_sum) {
                *reading = sum / sub_steps as f64;
            }
        }
        Ok(())
    }
}
