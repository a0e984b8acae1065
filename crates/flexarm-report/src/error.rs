//! Why a figure, a table or a report was not made: typed, so that the CLI
//! can add the file it was writing and the web server the field it names.

use flexarm_control::controllers::BuildError;
use flexarm_model::modal::ModalMapError;
use flexarm_study::experiments::ExperimentError;
use plotters::drawing::DrawingAreaErrorKind;
use thiserror::Error;

/// Why a figure was not drawn. A bad panel is named by its caption; no
/// part of the figure is returned then.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlotError {
    #[error("cannot plot run of {controller:?}: the log has no rows")]
    EmptyLog { controller: String },
    #[error("panel {caption:?} has the {axis} range {lo}..{hi}: finite and increasing")]
    BadRange {
        caption: String,
        axis: &'static str,
        lo: f64,
        hi: f64,
    },
    #[error("panel {caption:?} has no series with finite points")]
    NoFiniteSeries { caption: String },
    #[error("panel {caption:?} has a logarithmic x axis but a point at x = {x}")]
    LogAxisAtOrBelowZero { caption: String, x: f64 },
    /// An equal-axes panel ([`crate::plots::plane`]) with nothing to show.
    #[error("panel {caption:?} has no finite points")]
    NoFinitePoints { caption: String },
    #[error("row {title:?} has no panels")]
    EmptyRow { title: String },
    /// The drawing library's own failure (text layout, a coordinate it cannot map).
    #[error("{0}")]
    Drawing(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(e.to_string())
    }
}

/// Why a comparison report or a modal map was not made.
#[derive(Debug, Error)]
pub enum ReportError {
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A run of the comparison failed (its design, its limits, the simulation).
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// A controller could not be built to time its step ([`crate::step_cost`]).
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error(transparent)]
    ModalMap(#[from] ModalMapError),
    #[error("writing CSV: {0}")]
    Csv(#[from] csv::Error),
    /// Writing into the caller's writer (a file, a buffer).
    #[error(transparent)]
    Io(#[from] std::io::Error),
}
