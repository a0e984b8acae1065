//! The run's record, written off the loop's thread from the rings:
//! `hardware.json` (the backend's [`HardwareInfo`]), `frames.csv` (one line
//! per cycle: the state, the reference, the encoder angles, the volts, the
//! conditioned accelerations and the boards' raw inputs, enough to replay
//! the run), `events.jsonl` (state changes and faults, one JSON object a
//! line, written at once) and, at the end, the `# end` line.
//!
//! Lines reach the file whole: each batch of complete lines is one write,
//! flushed at least every [`FLUSH_INTERVAL_FRAMES`] frames, so after a
//! crash or a kill the files hold every line up to the last batch and no
//! half line. A gap the loop had to leave (wall clock, ring full) is a
//! `# gap` line before the frame that follows it. Numbers are written in
//! Rust's shortest round-trip form, so a replay reads back the same bits.

use crate::io::HardwareInfo;
use crate::runtime::{Event, Frame, LoopOutcome, MAX_ESTIMATES};
use std::fmt::Write as _;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Frames between two writes to the file (at 1 kHz: 10 ms of run).
pub const FLUSH_INTERVAL_FRAMES: usize = 10;

#[derive(Debug, Error)]
#[error("{path}: {source}")]
pub struct RecorderError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

/// The files of one run, open for appending.
pub struct Recorder {
    dir: PathBuf,
    frames: File,
    events: File,
    buffer: String,
    pending: usize,
    written: u64,
    gaps: u64,
    layout: FramesCsv,
}

fn open(path: &Path) -> Result<File, RecorderError> {
    File::create(path).map_err(|source| RecorderError {
        path: path.to_path_buf(),
        source,
    })
}

impl Recorder {
    /// Creates the run's files in `dir` (an existing folder) for `info`'s
    /// arm, frames.csv with `estimate_columns` estimated coordinates
    /// ([`FramesCsv`]).
    pub fn create(dir: &Path, info: &HardwareInfo, estimate_columns: usize) -> Result<Self, RecorderError> {
        let layout = FramesCsv::new(info, estimate_columns);
        let hardware = dir.join("hardware.json");
        let text = serde_json::to_string_pretty(info).map_err(|e| RecorderError {
            path: hardware.clone(),
            source: e.into(),
        })?;
        std::fs::write(&hardware, text).map_err(|source| RecorderError {
            path: hardware,
            source,
        })?;
        let mut recorder = Recorder {
            dir: dir.to_path_buf(),
            frames: open(&dir.join("frames.csv"))?,
            events: open(&dir.join("events.jsonl"))?,
            buffer: layout.header(),
            pending: 1,
            written: 0,
            gaps: 0,
            layout,
        };
        recorder.flush()?;
        Ok(recorder)
    }

    /// Appends a frame (written with the next batch).
    pub fn frame(&mut self, frame: &Frame) -> Result<(), RecorderError> {
        if frame.lost_before > 0 {
            self.gaps += frame.lost_before;
            let _ = writeln!(
                self.buffer,
                "# gap: {} frames lost before cycle {}",
                frame.lost_before, frame.cycle
            );
        }
        self.layout.line(&mut self.buffer, frame);
        self.written += 1;
        self.pending += 1;
        if self.pending >= FLUSH_INTERVAL_FRAMES {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes an event at once (and the frames before it).
    pub fn event(&mut self, event: &Event) -> Result<(), RecorderError> {
        self.flush()?;
        let path = self.dir.join("events.jsonl");
        let mut text = serde_json::to_string(event).map_err(|e| RecorderError {
            path: path.clone(),
            source: e.into(),
        })?;
        text.push('\n');
        self.events
            .write_all(text.as_bytes())
            .map_err(|source| RecorderError { path, source })
    }

    /// The buffered lines to the file, in one write.
    pub fn flush(&mut self) -> Result<(), RecorderError> {
        if self.buffer.is_empty() {
            return Ok(());
        }
        self.frames
            .write_all(self.buffer.as_bytes())
            .map_err(|source| RecorderError {
                path: self.dir.join("frames.csv"),
                source,
            })?;
        self.buffer.clear();
        self.pending = 0;
        Ok(())
    }

    /// Frames written, and frames the loop reported lost.
    pub fn counts(&self) -> (u64, u64) {
        (self.written, self.gaps)
    }

    /// The end line and `outcome.json`; the files are complete.
    pub fn finish(mut self, outcome: &LoopOutcome) -> Result<(), RecorderError> {
        let _ = writeln!(
            self.buffer,
            "# end: {} cycles, {} frames written, {} lost, ending {:?}",
            outcome.cycles, self.written, self.gaps, outcome.ending
        );
        self.flush()?;
        let path = self.dir.join("outcome.json");
        let text = serde_json::to_string_pretty(outcome).map_err(|e| RecorderError {
            path: path.clone(),
            source: e.into(),
        })?;
        std::fs::write(&path, text).map_err(|source| RecorderError { path, source })
    }
}

/// The columns of a frames.csv: the arm's (from its [`HardwareInfo`]),
/// then `estimate_columns` estimated coordinates `estimated_q_0` … (the
/// controller's [`Frame::estimates`], rad and m in its design model's
/// order; a frame with fewer leaves the rest empty). A record written
/// before the estimates has none, and still replays ([`FramesCsv::of_header`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FramesCsv {
    joints: usize,
    channels: usize,
    samples_per_period: usize,
    estimate_columns: usize,
}

/// Columns before the per-joint ones.
const LEADING_COLUMNS: usize = 10;
/// Per joint: reference, angle, volts, encoder counts.
const JOINT_COLUMNS: usize = 4;
const ESTIMATE_PREFIX: &str = "estimated_q_";

impl FramesCsv {
    /// The columns for `info`'s arm and `estimate_columns` estimated
    /// coordinates (at most [`MAX_ESTIMATES`]; [`crate::runtime::Controllers::estimate_columns`]).
    pub fn new(info: &HardwareInfo, estimate_columns: usize) -> Self {
        FramesCsv {
            joints: info.joints,
            channels: info.accelerometer_channels,
            samples_per_period: info.accelerometer_samples_per_period,
            estimate_columns: estimate_columns.min(MAX_ESTIMATES),
        }
    }

    /// The layout `header` (frames.csv's first line, without its newline)
    /// names for `info`'s arm: the arm's columns, then any estimate columns.
    /// `Err` says what does not match.
    pub fn of_header(info: &HardwareInfo, header: &str) -> Result<Self, String> {
        let arm = FramesCsv::new(info, 0).header();
        let arm = arm.trim_end();
        let rest = header.strip_prefix(arm).ok_or_else(|| {
            format!(
                "the header does not name the columns of hardware.json's arm ({} joints, {} channels, {} A/D samples a period)",
                info.joints, info.accelerometer_channels, info.accelerometer_samples_per_period
            )
        })?;
        let mut estimate_columns = 0;
        for name in rest.split(',').skip(1) {
            if name != format!("{ESTIMATE_PREFIX}{estimate_columns}") {
                return Err(format!(
                    "header column {:?} after the arm's: expected {ESTIMATE_PREFIX}{estimate_columns}",
                    name
                ));
            }
            estimate_columns += 1;
        }
        if (!rest.is_empty() && estimate_columns == 0) || estimate_columns > MAX_ESTIMATES {
            return Err(format!(
                "the header's columns after the arm's ({rest:?}) are not 1 to {MAX_ESTIMATES} estimates"
            ));
        }
        Ok(FramesCsv::new(info, estimate_columns))
    }

    /// Columns of a line.
    pub fn columns(&self) -> usize {
        self.estimate_start() + self.estimate_columns
    }

    /// The first A/D sample's column (from 0).
    pub fn raw_start(&self) -> usize {
        LEADING_COLUMNS + JOINT_COLUMNS * self.joints + self.channels
    }

    /// The first estimate column (from 0).
    pub fn estimate_start(&self) -> usize {
        self.raw_start() + self.samples_per_period * self.channels
    }

    /// The estimate columns.
    pub fn estimate_columns(&self) -> usize {
        self.estimate_columns
    }

    /// The header line, with its newline.
    pub fn header(&self) -> String {
        let mut h = String::from(
            "cycle,time_s,state,fallback,input_time_s,input_sequence,cable_ok_bits,watchdog_bits,wake_late_ns,compute_ns",
        );
        for j in 0..self.joints {
            let _ = write!(
                h,
                ",reference_rad_{j},angle_rad_{j},volts_v_{j},encoder_counts_{j}"
            );
        }
        for c in 0..self.channels {
            let _ = write!(h, ",acceleration_m_s2_{c}");
        }
        for k in 0..self.samples_per_period {
            for c in 0..self.channels {
                let _ = write!(h, ",adc_{k}_{c}");
            }
        }
        for i in 0..self.estimate_columns {
            let _ = write!(h, ",{ESTIMATE_PREFIX}{i}");
        }
        h.push('\n');
        h
    }

    /// Frame `f` as one line, appended to `out`.
    pub fn line(&self, out: &mut String, f: &Frame) {
        let _ = write!(
            out,
            "{},{},{},{},{},{},{},{},{},{}",
            f.cycle,
            f.time_s,
            f.state.key(),
            u8::from(f.fallback),
            f.input_time_s,
            f.input_sequence,
            f.cable_ok_bits,
            f.watchdog_bits,
            f.wake_late_ns,
            f.compute_ns
        );
        for j in 0..f.joints {
            let _ = write!(
                out,
                ",{},{},{},{}",
                f.reference_rad[j], f.angles_rad[j], f.volts_v[j], f.encoder_counts[j]
            );
        }
        for a in &f.accelerations_m_s2[..f.channels] {
            let _ = write!(out, ",{a}");
        }
        for a in &f.accelerometer_counts[..f.raw_samples] {
            let _ = write!(out, ",{a}");
        }
        let carried = f.estimated_coordinates();
        for i in 0..self.estimate_columns {
            match carried.get(i) {
                Some(q) => {
                    let _ = write!(out, ",{q}");
                }
                None => out.push(','),
            }
        }
        out.push('\n');
    }
}
