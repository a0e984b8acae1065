//! Why a linear-algebra or design problem has no (trustworthy) answer.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinearError {
    #[error("dimension mismatch: {what}")]
    DimensionMismatch { what: String },
    #[error("invalid argument: {reason}")]
    InvalidArgument { reason: String },
    #[error("{what} must be symmetric positive definite")]
    NotPositiveDefinite { what: &'static str },
    #[error("(A, B) is not stabilisable: an unstable or marginal mode cannot be moved")]
    NotStabilizable,
    #[error("(A, C) is not detectable: an unstable or marginal mode cannot be observed")]
    NotDetectable,
    #[error("no stabilising solution: {reason}")]
    NoStabilizingSolution { reason: String },
    #[error("the equation is singular or ill-conditioned: {reason}")]
    IllConditioned { reason: String },
    #[error("no convergence after {iterations} iterations (relative change {change:e})")]
    NoConvergence { iterations: usize, change: f64 },
    #[error("{what}: no convergence in {iterations} iterations")]
    IterationLimit { what: &'static str, iterations: usize },
    #[error("solution rejected: relative residual {residual:e} exceeds {tolerance:e}")]
    Residual { residual: f64, tolerance: f64 },
}
