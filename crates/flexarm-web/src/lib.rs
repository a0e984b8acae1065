//! The operator's interface (issue 15): an HTTP/JSON server over the
//! library's own types (`api`), the runs the page asks for (`runs`: the
//! runtime's loop on the in-process simulated arm), the runs it watches as
//! they go (`live`: the wall clock, samples over a WebSocket at the display
//! rate, the E-stop), and the run history in SQLite (`store`). `flexarm
//! serve` runs it on loopback.
//!
//! So far: starting a run (controller, test, duration, payload change, an
//! injected sensor fault) at once or live, the E-stop, the history (list,
//! open, frames as CSV), and a static page served from the binary that does
//! all that and plots a run, tested in a real headless Chromium. Not yet:
//! the motion builder, overlays of several runs, the measures side by side
//! and Welch's t-test, the comparison report and modal maps, a 3D view,
//! the remote plant as a backend.

pub mod api;
pub mod assets;
pub mod compare;
pub mod export;
pub mod lab;
pub mod live;
pub mod motions;
pub mod runs;
pub mod store;
