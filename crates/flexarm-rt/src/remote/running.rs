//! A plant server on its own thread, for tests, benches and programs that
//! host the plant beside the controller.

use super::server::{PlantServer, ServerStats};
use std::io;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A [`PlantServer`] serving on its own thread until stopped or dropped.
pub struct RunningServer {
    address: SocketAddr,
    stats: Arc<ServerStats>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<io::Result<()>>>,
}

impl PlantServer {
    /// Serves on a new thread.
    pub fn spawn(mut self) -> io::Result<RunningServer> {
        let address = self.local_addr()?;
        let stats = self.stats();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("plant-server".into())
            .spawn(move || self.serve(&flag))?;
        Ok(RunningServer {
            address,
            stats,
            stop,
            thread: Some(thread),
        })
    }
}

impl RunningServer {
    /// Where the server listens.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    pub fn stats(&self) -> &ServerStats {
        &self.stats
    }

    /// Stops the server (within [`POLL_S`](super::server::POLL_S)) and reports how its loop ended.
    pub fn stop(mut self) -> io::Result<()> {
        self.finish()
    }

    fn finish(&mut self) -> io::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take().map(std::thread::JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(io::Error::other("the plant server's thread panicked")),
            None => Ok(()),
        }
    }
}

impl Drop for RunningServer {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
