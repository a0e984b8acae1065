//! What flexarm shows a person: the SVG figures (`plots`: x–y panels,
//! equal-axes panels, a run's joints, deflections and voltages), the
//! comparison of Chapter 11 as a report (`compare`: the step costs, the
//! thesis' claims, Tables 11.2-11.3 as text and CSV, the representative
//! runs' figures; `html`: the self-contained HTML report), the input-shaping
//! table (`shaping_table`) and the modal map of Figures 5.10-5.12
//! (`modal_map`).
//!
//! Everything is returned as text (SVG, HTML, CSV) or written into a
//! writer the caller gives: `flexarm compare` and `flexarm modal-map` put
//! it in their output folders, the operator page (`flexarm-web`) in its
//! history or its responses. Errors are typed ([`error`]).

pub mod compare;
pub mod error;
pub mod html;
pub mod modal_map;
pub mod plots;
pub mod shaping_table;
pub mod step_cost;

pub use error::{PlotError, ReportError};
