//! The operator's interface (issue 15): an HTTP/JSON server over the
//! library's own types (`api`), the runs the page asks for (`runs`: the
//! runtime's loop on the in-process simulated arm), and the run history in
//! SQLite (`store`). `flexarm serve` runs it on loopback.
//!
//! So far: starting a run (controller, test, duration, payload change, an
//! injected sensor fault), the history (list, open, frames as CSV), and a
//! static page served from the binary that starts runs, lists them and
//! plots one. Not yet: live streaming over a WebSocket, the motion
//! builder, overlays, statistics, E-stop from the page, browser tests.

pub mod api;
pub mod runs;
pub mod store;
