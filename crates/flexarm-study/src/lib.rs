//! flexarm-study: the study of Chapter 11 — the standard tests, their
//! measures, the comparison of controllers over repeats and payloads, the
//! statistics, and the thesis' claims and published numbers. No I/O.
//!
//! - [`experiments`], [`experiment_file`]: the standard tests and the settings file.
//! - [`metrics`]: the measures of Tables 11.2-11.3; [`measures`]: their rows,
//!   keys and statuses as every output names them.
//! - [`comparison`], [`statistics`]: the repeated comparison and Welch's test.
//! - [`thesis_claims`]: the thesis' ordering of the controllers, judged.
//! - [`observer_study`]: the observers of Chapter 8 watching the high-gain PD.
//! - [`scenarios`]: the thesis' other experiments (§7.4, §8.5, §9.6, §11.3.3) by name.
//! - [`summary`]: what the summary files hold, built from the results.

pub mod comparison;
pub mod experiment_file;
pub mod experiments;
pub mod in_process;
pub mod joint_tests;
pub mod measures;
pub mod metrics;
pub mod modal_test;
pub mod motion_runs;
pub mod observer_study;
pub mod scenarios;
pub mod shaping_study;
pub mod statistics;
pub mod summary;
pub mod thesis_claims;
