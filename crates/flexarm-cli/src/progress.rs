//! Progress of long work on standard error: on a terminal, a bar that
//! appears once a run takes longer than a second; elsewhere (a pipe, a log
//! file), a plain line every few seconds, such as
//! `comparison: 37 % (42 of 114 runs), 12 s`, so that a user can tell slow
//! from stuck. The hidden variable `FLEXARM_PROGRESS_INTERVAL_S` sets the
//! interval of the plain lines (default 5 s; the tests shorten it).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between plain progress lines unless `FLEXARM_PROGRESS_INTERVAL_S` says otherwise.
const DEFAULT_INTERVAL_S: f64 = 5.0;

pub struct DelayedProgress {
    bar: ProgressBar,
    message: String,
    started: Instant,
    shown: bool,
    /// Interval and time of the last plain line, when stderr is not a terminal.
    plain: Option<(Duration, Instant)>,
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
        let started = Instant::now();
        let plain = (!std::io::stderr().is_terminal()).then(|| (plain_interval(), started));
        DelayedProgress {
            bar,
            message: message.to_string(),
            started,
            shown: false,
            plain,
        }
    }

    /// Reports the fraction done (0-1).
    pub fn update(&mut self, fraction: f64) {
        self.report(fraction, String::new);
    }

    /// Reports `done` of `total` `items` (e.g. runs) done.
    pub fn update_count(&mut self, done: usize, total: usize, items: &str) {
        let fraction = if total == 0 {
            1.0
        } else {
            done as f64 / total as f64
        };
        self.report(fraction, || format!(" ({done} of {total} {items})"));
    }

    fn report(&mut self, fraction: f64, detail: impl FnOnce() -> String) {
        let fraction = fraction.clamp(0.0, 1.0);
        if let Some((interval, last)) = &mut self.plain {
            if last.elapsed() >= *interval {
                *last = Instant::now();
                eprintln!(
                    "{}: {:.0} %{}, {:.0} s",
                    self.message,
                    100.0 * fraction,
                    detail(),
                    self.started.elapsed().as_secs_f64()
                );
            }
            return;
        }
        if !self.shown && self.started.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_position((fraction * 1000.0) as u64);
    }

    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

/// Runs `work` under a progress display of `message`, handing it a
/// `progress(done, total)` callback, callable from any thread, that reports
/// `done` of `total` `items` (e.g. "configurations").
pub fn counting<T>(message: &str, items: &str, work: impl FnOnce(&(dyn Fn(usize, usize) + Sync)) -> T) -> T {
    let progress = Mutex::new(DelayedProgress::new(message));
    let result = work(&|done, total| {
        if let Ok(mut p) = progress.lock() {
            p.update_count(done, total, items);
        }
    });
    progress.into_inner().map(DelayedProgress::finish).ok();
    result
}

/// The interval of plain lines: `FLEXARM_PROGRESS_INTERVAL_S` if it is a
/// positive number of seconds, else [`DEFAULT_INTERVAL_S`].
fn plain_interval() -> Duration {
    std::env::var("FLEXARM_PROGRESS_INTERVAL_S")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0 && *s < 1e6)
        .map_or(
            Duration::from_secs_f64(DEFAULT_INTERVAL_S),
            Duration::from_secs_f64,
        )
}
