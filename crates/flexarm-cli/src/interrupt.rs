//! Cleaning up after Ctrl-C, SIGTERM and SIGHUP: the paths registered here
//! (staging folders, temporary files) are removed before the process exits
//! with 128 + the signal number (130 for Ctrl-C), so an interrupted run
//! leaves nothing half-written behind. Until something is registered the
//! signals keep their default action.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// Files and folders to remove on a signal.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A flag the first signal sets instead of ending the process.
static FIRST_SIGNAL: Mutex<Option<Arc<AtomicBool>>> = Mutex::new(None);

/// The pending paths, locked: while the guard lives, a signal waits, so a
/// step that must not be cut in the middle (moving a run into place) holds it.
pub fn defer() -> MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes `path` (a file or a folder) if the process is interrupted before
/// [`unregister`] is called for it.
pub fn register(path: &Path) -> anyhow::Result<()> {
    installed()?;
    defer().push(path.to_path_buf());
    Ok(())
}

/// The first signal from now on sets `flag` and the process goes on (a run
/// that must stop its arm and keep its log: `flexarm run`'s E-stop); a
/// second one removes the pending paths and ends it as usual.
pub fn first_signal_sets(flag: Arc<AtomicBool>) -> anyhow::Result<()> {
    installed()?;
    *FIRST_SIGNAL
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(flag);
    Ok(())
}

fn installed() -> anyhow::Result<()> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    INSTALLED
        .get_or_init(|| install().map_err(|e| e.to_string()))
        .as_ref()
        .map(|_| ())
        .map_err(|e| anyhow::anyhow!("installing the Ctrl-C handler: {e}"))
}

/// Forgets `path`: it was moved into place or removed.
pub fn unregister(path: &Path) {
    defer().retain(|p| p != path);
}

/// Starts the thread that waits for a signal, removes the pending paths and exits.
fn install() -> std::io::Result<()> {
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("interrupt".into())
        .spawn(move || {
            for signal in signals.forever() {
                let first = FIRST_SIGNAL
                    .lock()
                    .unwrap_or_else(|poisoned| poisoned.into_inner())
                    .take();
                if let Some(flag) = first {
                    flag.store(true, Ordering::SeqCst);
                    continue;
                }
                // Held until the exit: nothing is registered or moved after this.
                let pending = defer();
                for path in pending.iter() {
                    remove(path);
                }
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}

/// Removes the file or folder `path`, retrying a folder that a still-running
/// writer filled again meanwhile.
fn remove(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.is_dir() => {
            for _ in 0..5 {
                if std::fs::remove_dir_all(path).is_ok() || !path.exists() {
                    return;
                }
            }
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}
