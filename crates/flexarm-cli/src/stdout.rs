//! Writing to standard output without panicking on a closed pipe.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once standard output is found closed: nothing more is printed.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes to stdout. On a closed pipe (output piped into `head`) printing
/// stops quietly while the command goes on, so that its output files are
/// still written; any other error ends the program with a message.
pub fn write(args: std::fmt::Arguments) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut stdout = std::io::stdout().lock();
    if let Err(err) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if err.kind() == std::io::ErrorKind::BrokenPipe {
            CLOSED.store(true, Ordering::Relaxed);
            return;
        }
        eprintln!("error: writing to standard output: {err}");
        std::process::exit(1);
    }
}
