//! From the boards' counts to what a controller reads ([`Measurement`]):
//! encoder counts to angles (Table 3.5's resolution), and each
//! accelerometer channel's A/D samples to m/s², through the 1-40 Hz
//! band-pass of §8.4 at the A/D's rate and averaged over the controller
//! period, the arithmetic of the simulator's sensor model in the same order,
//! so an ideal-converter run reads what a simulation reads, bit for bit.

use crate::io::{HardwareInfo, RawInputs};
use flexarm_control::Measurement;
use flexarm_control::filters::BandPass;

/// The signal conditioning of one run (mutable filter state).
#[derive(Debug, Clone)]
pub struct Conditioning {
    filters: Vec<BandPass>,
    /// Whether the filters have been settled (on the backend's rest
    /// reading, or on the first samples seen).
    settled: bool,
    sum: Vec<f64>,
}

impl Conditioning {
    /// Filters for `info`'s channels with the pass band `band_hz` (Hz) at
    /// the A/D's rate (samples per period / period); settled at once where
    /// the backend knows its rest reading.
    pub fn new(info: &HardwareInfo, band_hz: [f64; 2]) -> Self {
        let rate_hz = info.accelerometer_samples_per_period as f64 / info.period_s;
        let channels = if info.accelerometer_samples_per_period == 0 {
            0
        } else {
            info.accelerometer_channels
        };
        let mut filters = vec![BandPass::new(band_hz[0], band_hz[1], rate_hz); channels];
        let settled = match &info.accelerometer_rest_m_s2 {
            Some(rest) => {
                for (filter, rest) in filters.iter_mut().zip(rest) {
                    filter.settle(*rest);
                }
                true
            }
            None => false,
        };
        Conditioning {
            filters,
            settled,
            sum: vec![0.0; channels],
        }
    }

    /// `inputs` as a controller reads them into `measurement` (sized for
    /// the arm); no allocation.
    pub fn measure(&mut self, info: &HardwareInfo, inputs: &RawInputs, measurement: &mut Measurement) {
        measurement.time_s = inputs.time_s;
        for (j, angle) in measurement.joint_angles_rad.iter_mut().enumerate() {
            *angle = info.encoder_angle_rad(j, inputs.encoder_counts[j]);
        }
        let channels = self.filters.len();
        // Before the first period (sequence 0) there are no samples yet:
        // the readings stay as they are (zero at the start, as in a simulation).
        if channels == 0 || inputs.sequence == 0 {
            return;
        }
        let samples = info.accelerometer_samples_per_period;
        if !self.settled {
            for (c, filter) in self.filters.iter_mut().enumerate() {
                filter.settle(info.accelerometer_adc.to_value(inputs.accelerometer_counts[c]));
            }
            self.settled = true;
        }
        self.sum.fill(0.0);
        for k in 0..samples {
            for (c, filter) in self.filters.iter_mut().enumerate() {
                let value = info
                    .accelerometer_adc
                    .to_value(inputs.accelerometer_counts[k * channels + c]);
                self.sum[c] += filter.update(value);
            }
        }
        for (reading, sum) in measurement.tip_accelerations_m_s2.iter_mut().zip(&self.sum) {
            *reading = sum / samples as f64;
        }
    }
}
