//! The controller comparison of Chapter 11: every controller, at the nominal
//! payload and heavier, through the tracking test (§11.3.1) and the
//! disturbance test (§11.3.2), each repeated with different sensor-noise
//! seeds, spread over all cores. Results stay per run; statistics are taken
//! on demand, so any two controllers can be tested against each other.

use crate::bounds::MAX_COMPARISON_RUNS;
use crate::controllers::{ControllerChoice, Designs};
use crate::experiments::{self, Experiment, ExperimentError, Measures, StandardTest};
use crate::sensors::AccelerometerConfig;
use crate::sim::{RunLog, SimError};
use crate::statistics::{MeanStd, WelchTest, welch_t_test};
use std::sync::atomic::{AtomicUsize, Ordering};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonPlan {
    pub controllers: Vec<ControllerChoice>,
    /// Added to the plant's tip mass (kg); Table 11.2 used 0 and 0.5.
    pub payload_deltas_kg: Vec<f64>,
    /// Runs per case, each with its own accelerometer noise seed.
    pub repeats: usize,
    /// Seed of the first repeat; repeat i uses `first_seed + i`.
    pub first_seed: u64,
    /// Log interval (s); the measures are computed on the log, so this sets
    /// their time resolution (the same 1 ms as `flexarm simulate`).
    pub log_period_s: f64,
    /// Simulated time per run (s); the tests' defaults when `None`.
    pub duration_s: Option<f64>,
    /// Tip sensors of the controllers that use them; each repeat replaces the seed.
    pub accelerometers: AccelerometerConfig,
}

impl ComparisonPlan {
    /// Chapter 11's comparison: five runs of every case.
    pub fn thesis() -> Self {
        ComparisonPlan {
            controllers: vec![
                ControllerChoice::Pd,
                ControllerChoice::PdHigh,
                ControllerChoice::GsLqr,
                ControllerChoice::Mrac,
                ControllerChoice::InvGs,
            ],
            payload_deltas_kg: vec![0.0, 0.5],
            repeats: 5,
            first_seed: 1,
            log_period_s: 1e-3,
            duration_s: None,
            accelerometers: AccelerometerConfig::default(),
        }
    }

    /// (controller, payload change) pairs in table order: the columns of Table 11.2.
    pub fn columns(&self) -> Vec<(ControllerChoice, f64)> {
        self.controllers
            .iter()
            .flat_map(|&k| self.payload_deltas_kg.iter().map(move |&p| (k, p)))
            .collect()
    }

    fn cases(&self) -> Vec<Case> {
        let mut cases = Vec::new();
        for &controller in &self.controllers {
            for &payload_delta_kg in &self.payload_deltas_kg {
                for test in [StandardTest::Tracking, StandardTest::Disturbance] {
                    for repeat in 0..self.repeats {
                        cases.push(Case {
                            controller,
                            payload_delta_kg,
                            test,
                            repeat,
                        });
                    }
                }
            }
        }
        cases
    }
}

/// One run of the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    pub controller: ControllerChoice,
    pub payload_delta_kg: f64,
    pub test: StandardTest,
    pub repeat: usize,
}

/// A finished run: its measures, and its log for the first repeat only
/// (the plots show one representative run).
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    pub case: Case,
    pub seed: u64,
    pub measures: Measures,
    pub log: Option<RunLog>,
}

/// All runs of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub plan: ComparisonPlan,
    pub results: Vec<CaseResult>,
}

/// Runs the whole plan on all cores with the controllers of `designs`.
/// `progress(done, total)` is called from the worker threads after each run.
pub fn run(
    designs: &Designs,
    plan: &ComparisonPlan,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Comparison, ExperimentError> {
    let runs = [
        plan.controllers.len(),
        plan.payload_deltas_kg.len(),
        2,
        plan.repeats,
    ]
    .iter()
    .fold(1usize, |n, &k| n.saturating_mul(k));
    if runs > MAX_COMPARISON_RUNS {
        return Err(SimError::TooMuchWork {
            what: "comparison runs",
            count: runs as f64,
            limit: MAX_COMPARISON_RUNS as f64,
            hint: "fewer repeats, controllers or payloads",
        }
        .into());
    }
    // Design what the controllers share before the workers start, once.
    for c in &plan.controllers {
        c.build(designs)?;
    }
    let cases = plan.cases();
    let done = AtomicUsize::new(0);
    let results = crate::parallel::try_map(&cases, |case| -> Result<CaseResult, ExperimentError> {
        let seed = plan.first_seed.wrapping_add(case.repeat as u64);
        let mut experiment = Experiment::new(case.test, case.controller);
        experiment.payload_delta_kg = case.payload_delta_kg;
        experiment.duration_s = plan.duration_s;
        experiment.log_period_s = plan.log_period_s;
        if let Some(a) = experiment.accelerometers.as_mut() {
            *a = AccelerometerConfig {
                seed,
                ..plan.accelerometers
            };
        }
        let result = experiments::run_with(designs, &experiment, &mut |_| {})?;
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, cases.len());
        Ok(CaseResult {
            case: *case,
            seed,
            measures: result.measures,
            log: (case.repeat == 0).then_some(result.log),
        })
    })?;
    Ok(Comparison {
        plan: plan.clone(),
        results,
    })
}

impl Comparison {
    /// The runs of one case group, in repeat order.
    pub fn runs(
        &self,
        controller: ControllerChoice,
        payload_delta_kg: f64,
        test: StandardTest,
    ) -> impl Iterator<Item = &CaseResult> {
        self.results.iter().filter(move |r| {
            r.case.controller == controller
                && r.case.payload_delta_kg == payload_delta_kg
                && r.case.test == test
        })
    }

    /// Values of the measure `key` (see `metrics::*::named`) over the repeats;
    /// a settling time that never came is NaN.
    pub fn samples(
        &self,
        controller: ControllerChoice,
        payload_delta_kg: f64,
        test: StandardTest,
        key: &str,
    ) -> Vec<f64> {
        self.runs(controller, payload_delta_kg, test)
            .map(|r| {
                r.measures
                    .named()
                    .iter()
                    .find(|m| m.key == key)
                    .and_then(|m| m.value)
                    .unwrap_or(f64::NAN)
            })
            .collect()
    }

    pub fn statistics(
        &self,
        controller: ControllerChoice,
        payload_delta_kg: f64,
        test: StandardTest,
        key: &str,
    ) -> Option<MeanStd> {
        MeanStd::of(&self.samples(controller, payload_delta_kg, test, key))
    }

    /// Welch's t-test between two controllers on one measure.
    pub fn welch(
        &self,
        a: ControllerChoice,
        b: ControllerChoice,
        payload_delta_kg: f64,
        test: StandardTest,
        key: &str,
    ) -> Option<WelchTest> {
        welch_t_test(
            &self.samples(a, payload_delta_kg, test, key),
            &self.samples(b, payload_delta_kg, test, key),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;

    /// Repeats of a controller that reads the accelerometers differ only by
    /// their noise seed: distinct seeds give distinct measures, the same seed
    /// the same run, and the statistics summarise exactly the per-run values.
    #[test]
    fn repeats_use_their_own_seeds_and_statistics_summarise_them() {
        let plan = ComparisonPlan {
            controllers: vec![ControllerChoice::Lqr],
            payload_deltas_kg: vec![0.0],
            repeats: 2,
            duration_s: Some(1.0),
            ..ComparisonPlan::thesis()
        };
        let designs = Designs::new(&robots::thesis());
        let calls = AtomicUsize::new(0);
        let c = run(&designs, &plan, &|_, total| {
            assert_eq!(total, 4);
            calls.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(calls.into_inner(), 4);
        assert_eq!(c.results.len(), 4);
        let key = "energy_z_mm2";
        let v = c.samples(ControllerChoice::Lqr, 0.0, StandardTest::Disturbance, key);
        assert_eq!(v.len(), 2);
        assert_ne!(v[0], v[1], "different seeds, different noise");
        let again = run(&designs, &plan, &|_, _| {}).unwrap();
        assert_eq!(
            again.samples(ControllerChoice::Lqr, 0.0, StandardTest::Disturbance, key),
            v
        );
        let s = c
            .statistics(ControllerChoice::Lqr, 0.0, StandardTest::Disturbance, key)
            .unwrap();
        approx::assert_abs_diff_eq!(s.mean, 0.5 * (v[0] + v[1]), epsilon = 1e-12);
        approx::assert_abs_diff_eq!(s.std, (v[0] - v[1]).abs() / 2f64.sqrt(), epsilon = 1e-12);
        let logs = c.results.iter().filter(|r| r.log.is_some()).count();
        assert_eq!(logs, 2, "one kept log per test");
    }
}
