//! A progress bar that appears only when a run takes longer than a second.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::{Duration, Instant};

pub struct DelayedProgress {
    bar: ProgressBar,
    started: Instant,
    shown: bool,
}

impl DelayedProgress {
    pub fn new(message: &str) -> Self {
        let bar = ProgressBar::hidden().with_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% ({elapsed})")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_length(1000);
        bar.set_message(message.to_string());
        DelayedProgress {
            bar,
            started: Instant::now(),
            shown: false,
        }
    }

    /// Reports the fraction done (0-1).
    pub fn update(&mut self, fraction: f64) {
        if !self.shown && self.started.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
