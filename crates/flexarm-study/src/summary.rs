//! What the summary files hold, as serde types built from the study's
//! results: [`ComparisonSummary`] is `flexarm compare`'s summary.json,
//! [`SimulationSummary`] `flexarm simulate`'s. Any front end (the CLI, a web
//! server) builds them with `of` and serialises them; nothing here does I/O.
//!
//! Maps are keyed by the keys the outputs name things with
//! ([`ControllerChoice::key`], [`payload_key`], the measure keys of
//! [`crate::measures`]) in sorted order, the order summary.json has always
//! listed them in. Timings (`wall_time_s`, the step costs) are measured by
//! the caller and passed in.

use crate::comparison::{Comparison, RepeatSummary};
use crate::experiments::{self, Experiment, ExperimentResult, Measures, StandardTest};
use crate::measures::{measure_rows, payload_key};
use crate::thesis_claims::Claim;
use flexarm_control::controllers::ControllerChoice;
use flexarm_sim::plant::{Integrator, IntegratorUsed, PlantOptions};
use flexarm_sim::sim::RunLog;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Controller key → payload key → measure key → value.
pub type ByCase<T> = BTreeMap<String, BTreeMap<String, BTreeMap<String, T>>>;

/// How a run was sampled and integrated, as the run used them (not as asked).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// 1 / the controller's sample period (Hz).
    pub controller_rate_hz: f64,
    /// The interval between logged rows, whole controller samples (s).
    pub log_period_s: f64,
    pub integrator: IntegratorUsed,
}

impl RunSettings {
    /// The settings of the run that `integrator` advanced and that logged `log`.
    pub fn of(log: &RunLog, integrator: &Integrator) -> Self {
        RunSettings {
            controller_rate_hz: 1.0 / log.sample_period_s,
            log_period_s: log.log_period_s,
            integrator: integrator.as_used(log.chunk_s),
        }
    }
}

/// One measure over the repeats of a case: the statistics of the runs with a
/// value (`None` when none has one), the counts of those without, and the
/// reason of one of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasureStats {
    pub mean: Option<f64>,
    pub std: Option<f64>,
    /// Runs with a value.
    pub n: usize,
    /// Runs in the case.
    pub runs: usize,
    pub not_settled: usize,
    pub too_short: usize,
    /// Why a run has no value ([`crate::metrics::Measure::reason`]), when one has none.
    pub note: Option<String>,
}

impl From<RepeatSummary> for MeasureStats {
    fn from(s: RepeatSummary) -> Self {
        MeasureStats {
            mean: s.stats.map(|m| m.mean),
            std: s.stats.map(|m| m.std),
            n: s.stats.map_or(0, |m| m.n),
            runs: s.runs,
            not_settled: s.not_settled,
            too_short: s.too_short,
            note: s.first_missing.and_then(|m| m.reason()),
        }
    }
}

/// One controller's measured step cost (Table 11.1), as the caller measured it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostRow {
    pub controller: ControllerChoice,
    /// The rate the controller runs at in the tests (Hz).
    pub sample_rate_hz: f64,
    /// Median cost of one update on this machine, one core (ns).
    pub update_ns: f64,
    /// Table 11.1's maximum rate on the thesis' DSP (Hz).
    pub thesis_max_rate_hz: Option<f64>,
}

impl CostRow {
    /// The rate one core of this machine could run the controller at (Hz).
    pub fn max_rate_hz(&self) -> f64 {
        1e9 / self.update_ns
    }
}

/// A [`CostRow`] in summary.json, under its controller's key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepCost {
    pub sample_rate_hz: f64,
    pub update_ns: f64,
    /// [`CostRow::max_rate_hz`].
    pub max_rate_hz: f64,
    pub thesis_max_rate_hz: Option<f64>,
}

/// Simulated time of each test (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TestDurations {
    pub tracking: f64,
    pub disturbance: f64,
}

/// The settings as a comparison's runs used them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparisonSettings {
    pub duration_s: TestDurations,
    /// Per controller key, from the controller's first run with a log.
    pub controllers: BTreeMap<String, RunSettings>,
}

/// `flexarm compare`'s summary.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparisonSummary {
    /// The robot's name: the design model of the controllers.
    pub robot: String,
    /// The simulated arm's robot when it is not the design model (`--plant`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<String>,
    pub settings: ComparisonSettings,
    pub repeats: usize,
    pub first_seed: u64,
    /// How long the comparison took (s), as the caller timed it.
    pub wall_time_s: f64,
    /// Table 11.2's measures over the repeats.
    pub tracking: ByCase<MeasureStats>,
    /// Table 11.3's measures over the repeats.
    pub disturbance: ByCase<MeasureStats>,
    /// The thesis' published Table 11.2 for the controllers and payloads run that it has.
    pub thesis_table_11_2: ByCase<f64>,
    pub claims: Vec<Claim>,
    /// Per controller key.
    pub step_cost: BTreeMap<String, StepCost>,
    /// What makes the numbers doubtful, one sentence each.
    pub warnings: Vec<String>,
}

impl ComparisonSummary {
    /// The summary of `c` on the robot named `robot`, with the claims
    /// evaluated on it ([`crate::thesis_claims::evaluate`]), the step costs
    /// and wall time the caller measured, and the warnings it collected.
    pub fn of(
        c: &Comparison,
        robot: &str,
        claims: &[Claim],
        costs: &[CostRow],
        wall_time_s: f64,
        warnings: Vec<String>,
    ) -> Self {
        let by_test = |test: StandardTest| -> ByCase<MeasureStats> {
            by_case(c, |k, p| {
                let measures = measure_rows(test)
                    .iter()
                    .map(|m| (m.key.to_string(), c.statistics(k, p, test, m.key).into()))
                    .collect();
                Some(measures)
            })
        };
        let mut thesis = by_case(c, |k, p| {
            // The thesis ran §11.3.1's manoeuvre, not a user's motion.
            let column = experiments::thesis_table_11_2(k, p).filter(|_| c.plan.motion.is_none())?;
            let measures = measure_rows(StandardTest::Tracking)
                .iter()
                .zip(column)
                .map(|(m, v)| (m.key.to_string(), v))
                .collect();
            Some(measures)
        });
        // A controller the thesis has no column of (LQR, or no payload it ran) is left out.
        thesis.retain(|_, payloads| !payloads.is_empty());
        let step_cost = costs
            .iter()
            .map(|r| {
                let cost = StepCost {
                    sample_rate_hz: r.sample_rate_hz,
                    update_ns: r.update_ns,
                    max_rate_hz: r.max_rate_hz(),
                    thesis_max_rate_hz: r.thesis_max_rate_hz,
                };
                (r.controller.key().to_string(), cost)
            })
            .collect();
        ComparisonSummary {
            robot: robot.into(),
            plant: None,
            settings: comparison_settings(c),
            repeats: c.plan.repeats,
            first_seed: c.plan.first_seed,
            wall_time_s,
            tracking: by_test(StandardTest::Tracking),
            disturbance: by_test(StandardTest::Disturbance),
            thesis_table_11_2: thesis,
            claims: claims.to_vec(),
            step_cost,
            warnings,
        }
    }
}

/// `cell(controller, payload)` for every case of `c`'s plan that has one.
fn by_case<T>(
    c: &Comparison,
    cell: impl Fn(ControllerChoice, f64) -> Option<BTreeMap<String, T>>,
) -> ByCase<T> {
    let mut controllers = BTreeMap::new();
    for &k in &c.plan.controllers {
        let payloads: BTreeMap<_, _> = c
            .plan
            .payload_deltas_kg
            .iter()
            .filter_map(|&p| Some((payload_key(p), cell(k, p)?)))
            .collect();
        controllers.insert(k.key().to_string(), payloads);
    }
    controllers
}

/// Durations per test, and per controller its rate, log interval and
/// integrator (from the controller's first run with a log).
fn comparison_settings(c: &Comparison) -> ComparisonSettings {
    let duration = |test| {
        let mut e = Experiment::new(test, ControllerChoice::Pd);
        e.duration_s = c.plan.duration_s;
        e.duration()
    };
    let controllers = c
        .plan
        .controllers
        .iter()
        .filter_map(|&k| {
            let r = c
                .results
                .iter()
                .find(|r| r.case.controller == k && r.log.is_some())?;
            let log = r.log.as_ref()?;
            let integrator = Experiment::new(r.case.test, k).integrator;
            Some((k.key().to_string(), RunSettings::of(log, &integrator)))
        })
        .collect();
    ComparisonSettings {
        duration_s: TestDurations {
            tracking: duration(StandardTest::Tracking),
            disturbance: duration(StandardTest::Disturbance),
        },
        controllers,
    }
}

/// `flexarm simulate`'s summary.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationSummary {
    /// The robot's name: the design model of the controllers.
    pub robot: String,
    /// The simulated arm's robot when it is not the design model (`--plant`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<String>,
    pub controller: ControllerChoice,
    /// The standard test that ran; `None` for a motion or a shaped run
    /// ([`crate::motion_runs`]), which `motion` and `shaper` describe.
    pub test: Option<StandardTest>,
    /// The motion file that ran (`simulate --motion`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<String>,
    /// The shaper the reference went through (`simulate --shaper`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaper: Option<String>,
    pub payload_delta_kg: f64,
    /// The plant's switches: gravity, joint friction, damping (all on unless
    /// `--no-gravity`, `--no-friction` or a scenario turned them off).
    #[serde(default)]
    pub plant_options: PlantOptions,
    /// The controller rate, log interval and integrator, at the top level.
    #[serde(flatten)]
    pub run: RunSettings,
    /// Simulated time (s).
    pub duration_s: f64,
    /// How long the run took (s), as the caller timed it.
    pub wall_time_s: f64,
    /// Every measure by key: its value, or `None` ([`SimulationSummary::measure_notes`] says why).
    pub measures: BTreeMap<String, Option<f64>>,
    /// Why a measure has no value, for those that have none.
    pub measure_notes: BTreeMap<String, String>,
    pub warnings: Vec<String>,
    /// The thesis' Table 11.2 column of the controller and payload, for a
    /// tracking run that it has.
    pub thesis_table_11_2: Option<BTreeMap<String, f64>>,
}

impl SimulationSummary {
    /// The summary of `result`, the run of `experiment` on the robot named
    /// `robot`, with the wall time the caller measured and its warnings.
    pub fn of(
        robot: &str,
        experiment: &Experiment,
        result: &ExperimentResult,
        wall_time_s: f64,
        warnings: Vec<String>,
    ) -> Self {
        let measures = result.measures.named();
        let reference = experiments::thesis_reference(experiment, &result.measures);
        let motion = matches!(result.measures, Measures::Motion(_));
        SimulationSummary {
            robot: robot.into(),
            plant: None,
            controller: experiment.controller,
            test: (!motion).then_some(experiment.test),
            motion: None,
            shaper: None,
            payload_delta_kg: experiment.payload_delta_kg,
            plant_options: experiment.plant_options,
            run: RunSettings::of(&result.log, &experiment.integrator),
            duration_s: match (motion, result.log.rows.first(), result.log.rows.last()) {
                (true, Some(first), Some(last)) => last.time_s - first.time_s,
                _ => experiment.duration(),
            },
            wall_time_s,
            measures: measures
                .iter()
                .map(|m| (m.key.to_string(), m.value.value()))
                .collect(),
            measure_notes: measures
                .iter()
                .filter_map(|m| Some((m.key.to_string(), m.value.reason()?)))
                .collect(),
            warnings,
            thesis_table_11_2: reference.map(|r| {
                measures
                    .iter()
                    .zip(r)
                    .map(|(m, v)| (m.key.to_string(), v))
                    .collect()
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comparison::{self, ComparisonPlan};
    use crate::experiments::Measures;
    use crate::metrics::{Measure, TrackingMeasures};
    use flexarm_control::controllers::Designs;
    use flexarm_model::robots;

    /// A measure without a value is `null` in the summary, never a 0, with
    /// its reason beside it; a measured one has no note.
    #[test]
    fn a_missing_measure_is_null_with_its_reason() {
        let value = Measure::Value(1.234);
        let not_settled = Measure::NotSettled { observed_s: 9.0 };
        let result = ExperimentResult {
            log: RunLog {
                sample_period_s: 2e-4,
                log_period_s: 1e-3,
                chunk_s: 2e-4,
                ..RunLog::default()
            },
            faults: Vec::new(),
            measures: Measures::Tracking(TrackingMeasures {
                steady_state_error_deg: vec![value; 3],
                max_tracking_error_deg: vec![value; 3],
                max_deflection_mm: [value; 2],
                settling_time_s: [value, not_settled],
            }),
            warnings: Vec::new(),
        };
        let experiment = Experiment::new(StandardTest::Tracking, ControllerChoice::Pd);
        let s = SimulationSummary::of("thesis", &experiment, &result, 0.1, vec!["w".into()]);
        assert_eq!(s.measures["theta1_ss_deg"], Some(1.234));
        assert_eq!(s.measures["settle_z_s"], None);
        assert!(s.measure_notes["settle_z_s"].starts_with("not settled"));
        assert_eq!(s.measure_notes.len(), 1);
        assert_eq!(s.thesis_table_11_2.as_ref().unwrap()["theta1_ss_deg"], 2.4);
        approx::assert_abs_diff_eq!(s.run.controller_rate_hz, 5000.0, epsilon = 1e-9);
        let json = serde_json::to_value(&s).unwrap();
        assert_eq!(json["measures"]["settle_z_s"], serde_json::Value::Null);
        assert_eq!(json["integrator"]["method"], "rk4");
        assert_eq!(json["controller"], "pd");
        let back: SimulationSummary = serde_json::from_value(json).unwrap();
        assert_eq!(back, s);
    }

    /// The comparison's summary has a cell per controller, payload and
    /// measure, the thesis' column where it has one, and reads back as written.
    #[test]
    fn the_comparison_summary_covers_every_case_and_reads_back() {
        let plan = ComparisonPlan {
            controllers: vec![ControllerChoice::Pd, ControllerChoice::Lqr],
            payload_deltas_kg: vec![0.0],
            repeats: 1,
            duration_s: Some(1.0),
            ..ComparisonPlan::thesis()
        };
        let designs = Designs::new(&robots::thesis());
        let c = comparison::run(&designs, &plan, &|_, _| {}).unwrap();
        let costs = [CostRow {
            controller: ControllerChoice::Pd,
            sample_rate_hz: 5000.0,
            update_ns: 50.0,
            thesis_max_rate_hz: Some(2e4),
        }];
        let s = ComparisonSummary::of(&c, "thesis", &[], &costs, 1.5, Vec::new());
        for (test, cells) in [
            (StandardTest::Tracking, &s.tracking),
            (StandardTest::Disturbance, &s.disturbance),
        ] {
            for k in ["pd", "lqr"] {
                let keys: Vec<_> = cells[k]["0.0"].keys().map(String::as_str).collect();
                let mut expected: Vec<_> = measure_rows(test).iter().map(|m| m.key).collect();
                expected.sort_unstable();
                assert_eq!(keys, expected, "{test:?} {k}");
            }
        }
        let settle = &s.tracking["pd"]["0.0"]["settle_y_s"];
        assert_eq!(
            (settle.runs, settle.n, settle.mean),
            (1, 0, None),
            "1 s is too short"
        );
        assert!(settle.note.as_deref().unwrap().starts_with("n/a"));
        assert!(s.thesis_table_11_2.contains_key("pd"));
        assert!(!s.thesis_table_11_2.contains_key("lqr"), "not in Table 11.2");
        assert_eq!(s.step_cost["pd"].max_rate_hz, 2e7);
        assert_eq!(s.settings.duration_s.disturbance, 1.0);
        approx::assert_abs_diff_eq!(
            s.settings.controllers["lqr"].controller_rate_hz,
            1000.0,
            epsilon = 1e-9
        );
        let text = serde_json::to_string(&s).unwrap();
        let back: ComparisonSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(back.tracking.keys().collect::<Vec<_>>(), ["lqr", "pd"]);
        // serde_json's default parser may miss a float by one ulp.
        same_to_round_off(
            &serde_json::to_value(&back).unwrap(),
            &serde_json::to_value(&s).unwrap(),
        );
    }

    /// Equal JSON values, numbers to a relative 1e-15.
    fn same_to_round_off(a: &serde_json::Value, b: &serde_json::Value) {
        use serde_json::Value;
        match (a, b) {
            (Value::Number(x), Value::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!((x - y).abs() <= 1e-15 * x.abs().max(y.abs()), "{x} vs {y}");
            }
            (Value::Array(x), Value::Array(y)) => {
                assert_eq!(x.len(), y.len());
                x.iter().zip(y).for_each(|(x, y)| same_to_round_off(x, y));
            }
            (Value::Object(x), Value::Object(y)) => {
                assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>());
                x.values()
                    .zip(y.values())
                    .for_each(|(x, y)| same_to_round_off(x, y));
            }
            _ => assert_eq!(a, b),
        }
    }
}
