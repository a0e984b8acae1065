//! The simulated arm as one piece: the plant, its integrator and the sensor
//! models (encoder quantisation, Table 3.5; tip accelerometers sampled several
//! times per controller period and averaged, §8.4) behind the read/write
//! surface a real arm's hardware interface has. The sampled-data loop
//! ([`crate::sim::run`]) reads measurements from it and writes voltages to it;
//! it never reaches into the arm's kinematics.

use crate::integrate::IntegrationError;
use crate::plant::{Plant, PlantState};
use crate::sensors::{AccelerometerConfig, CHANNELS, TipAccelerometers};
use crate::sim::SimError;
use flexarm_control::{Measurement, saturate};
use flexarm_model::arm::{ArmModel, Dims};
use thiserror::Error;

/// The controllers' signals have a fixed size today (3 joints, 4
/// accelerometer channels: [`Measurement`]); an arm of other dimensions
/// cannot be driven by them yet.
pub const CONTROLLER_DIMS: (usize, usize) = (3, CHANNELS);

/// An arm whose sensors and joints do not fit the controllers' signals.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "the arm \"{arm}\" has {} joints and {} accelerometer channels; the controllers read {} joints and {} channels",
    dims.joints, dims.tip_channels, CONTROLLER_DIMS.0, CONTROLLER_DIMS.1
)]
pub struct SignalSizeMismatch {
    pub arm: String,
    pub dims: Dims,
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

/// The plant and its sensors, with the state they share.
#[derive(Debug, Clone)]
pub struct SimulatedArm {
    plant: Plant,
    state: PlantState,
    accelerometers: Option<TipAccelerometers>,
    /// The latest averaged accelerometer readings (m/s²), zero without sensors.
    readings: [f64; CHANNELS],
    /// The voltages held by the zero-order hold (V), saturated.
    held_v: [f64; 3],
    cut: PeriodCut,
    /// Scratch: q̈ and the specific force at the sensors.
    qdd: Vec<f64>,
    specific_force: [f64; CHANNELS],
}

impl SimulatedArm {
    /// The plant at `initial` with accelerometers sampled `cut.sub_steps`
    /// times per period, if any; `Err` when the arm's signals do not fit the
    /// controllers' or the accelerometer settings are invalid.
    pub fn new(
        plant: Plant,
        initial: PlantState,
        accelerometers: Option<AccelerometerConfig>,
        cut: PeriodCut,
        period_s: f64,
    ) -> Result<Self, SimError> {
        let dims = plant.arm().dims();
        if (dims.joints, dims.tip_channels) != CONTROLLER_DIMS {
            return Err(SimError::SignalSizes(SignalSizeMismatch {
                arm: plant.arm().name().to_string(),
                dims,
            }));
        }
        let accelerometers = match accelerometers {
            Some(c) => {
                let effective = AccelerometerConfig {
                    sample_rate_hz: cut.sub_steps as f64 / period_s,
                    ..c
                };
                Some(TipAccelerometers::new(effective).ok_or(SimError::BadAccelerometers)?)
            }
            None => None,
        };
        let mut arm = SimulatedArm {
            qdd: vec![0.0; dims.coordinates],
            plant,
            state: initial,
            accelerometers,
            readings: [0.0; CHANNELS],
            held_v: [0.0; 3],
            cut,
            specific_force: [0.0; CHANNELS],
        };
        if let Some(sensors) = arm.accelerometers.as_mut() {
            // Held at rest before the run (q̈ = 0): the reading the filters settled on.
            let zero = vec![0.0; dims.coordinates];
            let s = &arm.state;
            arm.plant
                .arm()
                .tip_specific_force(&s.q, &s.qd, &zero, &mut arm.specific_force);
            sensors.settle(&arm.specific_force);
        }
        Ok(arm)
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
    pub fn read(&self) -> Measurement {
        let arm = self.plant.arm();
        Measurement {
            time_s: self.state.time_s,
            tip_accelerations_m_s2: self.readings,
            joint_angles_rad: std::array::from_fn(|j| {
                let angle = self.state.q[arm.drive_coordinate(j)];
                let count = arm.joints()[j].encoder_resolution_rad;
                if count > 0.0 {
                    (angle / count).round() * count
                } else {
                    angle
                }
            }),
        }
    }

    /// Holds `command` (V), saturated at the amplifiers' limits, until the
    /// next write; returns what is applied.
    pub fn write(&mut self, command: &[f64; 3]) -> [f64; 3] {
        let joints = self.plant.arm().joints();
        self.held_v = saturate(command, &std::array::from_fn(|j| joints[j].voltage_limit_v));
        self.held_v
    }

    /// The latest averaged accelerometer readings (m/s²).
    pub fn readings(&self) -> [f64; CHANNELS] {
        self.readings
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
        let mut sum = [0.0; CHANNELS];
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
                let reading = sensors.sample(st.time_s, &self.specific_force);
                for c in 0..CHANNELS {
                    sum[c] += reading[c];
                }
            }
        }
        if self.accelerometers.is_some() {
            self.readings = sum.map(|s| s / sub_steps as f64);
        }
        Ok(())
    }
}
