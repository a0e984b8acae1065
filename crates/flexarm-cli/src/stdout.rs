//! Writing to standard output without panicking on a closed pipe.

use std::io::Write;

/// Writes to stdout; a closed pipe ends the program with success, as Unix tools
/// do on SIGPIPE, and any other error ends it with a message.
pub fn write(args: std::fmt::Arguments) {
    let mut stdout = std::io::stdout().lock();
    if let Err(err) = stdout.write_fmt(args) {
        if err.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to standard output: {err}");
        std::process::exit(1);
    }
}
