//! The operator's interface (issue 15, docs/operator-page.md): an HTTP/JSON
//! server over the library's own types (`api`), the arm and the plants a
//! run may use (`lab`), the runs the page asks for (`runs`: the runtime's
//! loop on the in-process simulated arm or a remote plant), the motion
//! builder's check and preview (`motions`), the runs it watches as they go
//! (`live`: the wall clock, every sample over a WebSocket in batches at the
//! display rate, the safety chain's events, the E-stop), the run history in
//! SQLite (`store`), two sets of runs compared (`compare`) and exported
//! (`export`), the comparison of Chapter 11 as a polled job with its report
//! kept and the modal maps as pictures (`reports`), the modal test of §5.1
//! as a polled job with the modes it finds kept (`identify`), and the page's files
//! served from the binary (`assets`). `flexarm serve` runs it on loopback.

pub mod api;
pub mod assets;
pub mod compare;
pub mod comparisons;
pub mod export;
pub mod identify;
pub mod lab;
pub mod live;
pub mod motions;
mod refusal;
pub mod reports;
pub mod runs;
pub mod store;
