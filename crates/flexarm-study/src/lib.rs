//! flexarm-study: the study of Chapter 11 — the standard tests, their
//! measures, the comparison of controllers over repeats and payloads, the
//! statistics, and the thesis' claims and published numbers. No I/O.
//!
//! - [`experiments`], [`experiment_file`]: the standard tests and the settings file.
//! - [`metrics`]: the measures of Tables 11.2-11.3.
//! - [`comparison`], [`statistics`]: the repeated comparison and Welch's test.
//! - [`thesis_claims`]: the thesis' ordering of the controllers, judged.

pub mod comparison;
pub mod experiment_file;
pub mod experiments;
pub mod metrics;
pub mod statistics;
pub mod thesis_claims;
