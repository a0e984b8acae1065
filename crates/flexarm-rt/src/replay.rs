//! A recorded run as a backend: each read gives back the boards' inputs of
//! the recorded cycle (`frames.csv`, [`crate::recorder`]), each write is
//! checked against the volts the recording wrote. The same controller on
//! the replay writes the same volts bit for bit (the loop is deterministic);
//! another controller, or changed settings, shows where it departs.

use crate::hardware::{ArmHardware, HardwareError, Lifecycle, check_output_sizes};
use crate::io::{HardwareInfo, RawInputs, RawOutputs};
use crate::recorder::FramesCsv;
use std::path::Path;

/// One recorded cycle: what was read, and the volts written after it.
#[derive(Debug, Clone, PartialEq)]
struct RecordedCycle {
    inputs: RawInputs,
    volts_v: Vec<f64>,
}

/// The replay backend.
#[derive(Debug, Clone)]
pub struct ReplayHardware {
    info: HardwareInfo,
    cycles: Vec<RecordedCycle>,
    lifecycle: Lifecycle,
    next_read: usize,
    /// Writes whose volts differ from the recording's, and the first such cycle.
    mismatches: usize,
    first_mismatch: Option<usize>,
    /// Whether the recording ends with its `# end` line (a complete run).
    complete: bool,
}

/// `path` (at `line`, from 1; 0 for the whole file) and why it cannot replay.
fn bad(path: &Path, line: usize, reason: impl std::fmt::Display) -> HardwareError {
    match line {
        0 => HardwareError::Replay(format!("{}: {reason}", path.display())),
        _ => HardwareError::Replay(format!("{}:{line}: {reason}", path.display())),
    }
}

impl ReplayHardware {
    /// The run recorded in `dir` (`hardware.json` and `frames.csv`). A last
    /// line cut short (a killed run) is left out.
    pub fn open(dir: &Path) -> Result<Self, HardwareError> {
        let info_path = dir.join("hardware.json");
        let text = std::fs::read_to_string(&info_path).map_err(|e| bad(&info_path, 0, e))?;
        let info: HardwareInfo = serde_json::from_str(&text).map_err(|e| bad(&info_path, e.line(), e))?;
        let frames_path = dir.join("frames.csv");
        let text = std::fs::read_to_string(&frames_path).map_err(|e| bad(&frames_path, 0, e))?;
        let whole = match text.rfind('\n') {
            Some(end) => &text[..=end],
            None => "",
        };
        let joints = info.joints;
        // The header says whether the record has estimate columns (records
        // written before them have none); they are not read back.
        let layout = FramesCsv::of_header(&info, whole.lines().next().unwrap_or(""))
            .map_err(|reason| bad(&frames_path, 1, reason))?;
        let columns = layout.columns();
        let mut cycles = Vec::new();
        let mut complete = false;
        for (n, line) in whole.lines().enumerate().skip(1) {
            if line.starts_with("# end") {
                complete = true;
                continue;
            }
            if line.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != columns {
                return Err(bad(
                    &frames_path,
                    n + 1,
                    format!("{} columns, the header's arm needs {columns}", cells.len()),
                ));
            }
            let number = |i: usize| -> Result<f64, HardwareError> {
                cells[i].parse::<f64>().map_err(|_| {
                    bad(
                        &frames_path,
                        n + 1,
                        format!("column {}: {:?} is not a number", i + 1, cells[i]),
                    )
                })
            };
            let flags = |i: usize| -> Result<Vec<bool>, HardwareError> {
                let b = cells[i].parse::<u32>().map_err(|_| {
                    bad(
                        &frames_path,
                        n + 1,
                        format!("column {}: {:?} is not a bit set", i + 1, cells[i]),
                    )
                })?;
                Ok((0..joints).map(|j| b & (1 << j) != 0).collect())
            };
            let mut inputs = RawInputs::sized(&info);
            inputs.time_s = number(4)?;
            inputs.sequence = number(5)? as u64;
            inputs.encoder_cable_ok = flags(6)?;
            inputs.watchdog_tripped = flags(7)?;
            let mut volts_v = Vec::with_capacity(joints);
            for j in 0..joints {
                volts_v.push(number(10 + 4 * j + 2)?);
                inputs.encoder_counts[j] = number(10 + 4 * j + 3)?;
            }
            let raw_start = layout.raw_start();
            for (k, counts) in inputs.accelerometer_counts.iter_mut().enumerate() {
                *counts = number(raw_start + k)?;
            }
            cycles.push(RecordedCycle { inputs, volts_v });
        }
        if cycles.is_empty() {
            return Err(bad(&frames_path, 1, "no recorded cycle"));
        }
        Ok(ReplayHardware {
            info,
            cycles,
            lifecycle: Lifecycle::default(),
            next_read: 0,
            mismatches: 0,
            first_mismatch: None,
            complete,
        })
    }

    /// Cycles recorded.
    pub fn len(&self) -> usize {
        self.cycles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cycles.is_empty()
    }

    /// Whether the recording was complete (its `# end` line is there).
    pub fn complete(&self) -> bool {
        self.complete
    }

    /// Writes that differed from the recording, and the first such cycle.
    pub fn mismatches(&self) -> (usize, Option<usize>) {
        (self.mismatches, self.first_mismatch)
    }
}

impl ArmHardware for ReplayHardware {
    fn info(&self) -> &HardwareInfo {
        &self.info
    }

    fn configure(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("configure")
    }

    fn activate(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("activate")
    }

    fn deactivate(&mut self) -> Result<(), HardwareError> {
        self.lifecycle.transition("deactivate")
    }

    fn read(&mut self, inputs: &mut RawInputs) -> Result<(), HardwareError> {
        self.lifecycle.allow("read")?;
        let Some(recorded) = self.cycles.get(self.next_read) else {
            return Err(HardwareError::Replay(format!(
                "the recording ends after {} cycles",
                self.cycles.len()
            )));
        };
        inputs.clone_from(&recorded.inputs);
        self.next_read += 1;
        Ok(())
    }

    fn write(&mut self, outputs: &RawOutputs) -> Result<(), HardwareError> {
        self.lifecycle.allow("write")?;
        check_output_sizes(outputs, &self.info)?;
        let cycle = self.next_read.saturating_sub(1);
        let recorded = &self.cycles[cycle].volts_v;
        let differs = (0..self.info.joints).any(|j| {
            let volts = match outputs.amplifiers_enabled[j] {
                true => self.info.dac.to_value(outputs.dac_counts[j]),
                false => 0.0,
            };
            volts.to_bits() != recorded[j].to_bits()
        });
        if differs {
            self.mismatches += 1;
            self.first_mismatch.get_or_insert(cycle);
        }
        Ok(())
    }
}
