//! The comparison of Chapter 11 as a report: the runs of a
//! [`ComparisonPlan`] ([`flexarm_study::comparison`]) with what is derived
//! from them — the step costs of Table 11.1, the thesis' claims of §11.3,
//! the tables of Tables 11.2-11.3 as text and CSV, every run's measures as
//! CSV, the representative runs' figures (Figures 11.1-11.10 analogues) —
//! and the HTML report over all of it. `flexarm compare` writes these
//! into its output folder; the operator page stores them in its history.

use crate::error::{PlotError, ReportError};
use crate::html::{self, Figure};
use crate::plots;
use crate::step_cost;
use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_model::ArmModel;
use flexarm_sim::sim::RunLog;
use flexarm_study::comparison::{self, CaseResult, Comparison, ComparisonPlan};
use flexarm_study::experiments::{self, StandardTest};
use flexarm_study::measures::{measure_rows, payload_key};
use flexarm_study::shaping_study::ShapingStudyResult;
use flexarm_study::summary::CostRow;
use flexarm_study::thesis_claims::{self, Claim};
use std::io::Write;
use std::time::Instant;

/// Each test's table and the name of its CSV: Tables 11.2 and 11.3.
pub const TABLES: [(StandardTest, &str); 2] = [
    (StandardTest::Tracking, "table_11_2.csv"),
    (StandardTest::Disturbance, "table_11_3.csv"),
];

/// Logged rows per plotted point in the report's figures.
const PLOT_EVERY: usize = 10;

/// A finished comparison and what the report derives from it.
#[derive(Debug, Clone)]
pub struct ComparisonReport {
    pub comparison: Comparison,
    /// Table 11.1's analogue, one row per controller of the plan.
    pub costs: Vec<CostRow>,
    /// The claims of §11.3 with verdicts; none when the tracking test ran
    /// a user's motion (the claims are about the thesis' manoeuvre).
    pub claims: Vec<Claim>,
    /// Wall time of the runs (s).
    pub wall_s: f64,
}

impl ComparisonReport {
    /// Runs `plan` with the controllers of `designs` on `plant` (the design
    /// model when `None`) on all cores, calling `progress(done, total)`
    /// after each run from the worker threads, then times each
    /// controller's step and judges the claims.
    pub fn run(
        designs: &Designs,
        plant: Option<&dyn ArmModel>,
        plan: &ComparisonPlan,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, ReportError> {
        let started = Instant::now();
        let comparison = comparison::run_on(designs, plant, plan, progress)?;
        let wall_s = started.elapsed().as_secs_f64();
        Self::of(comparison, designs, wall_s)
    }

    /// The report of `comparison`, which ran with the controllers of
    /// `designs` in `wall_s` seconds.
    pub fn of(comparison: Comparison, designs: &Designs, wall_s: f64) -> Result<Self, ReportError> {
        let costs = costs(designs, &comparison.plan.controllers)?;
        let claims = match comparison.plan.motion {
            None => thesis_claims::evaluate(&comparison),
            Some(_) => Vec::new(),
        };
        Ok(ComparisonReport {
            comparison,
            costs,
            claims,
            wall_s,
        })
    }

    /// The report's title: the robot (and the plant, when it is another
    /// arm), how many runs and how long they took.
    pub fn title(&self, robot: &str, plant: Option<&str>) -> String {
        let c = &self.comparison;
        format!(
            "Controller comparison on robot {robot:?}{}: {} runs ({} repeats) in {:.1} s",
            plant.map_or(String::new(), |p| format!(" on plant {p:?}")),
            c.results.len(),
            c.plan.repeats,
            self.wall_s
        )
    }

    /// The HTML report under `title` with `figures` inline and, after
    /// `compare --shapers`, the shaping table of what the tracking test followed.
    pub fn html(
        &self,
        title: &str,
        figures: &[RunFigures],
        shaping: Option<(String, &ShapingStudyResult)>,
    ) -> String {
        let figures: Vec<Figure> = figures.iter().map(RunFigures::figure).collect();
        html::html(&html::Report {
            title,
            comparison: &self.comparison,
            claims: &self.claims,
            costs: &self.costs,
            figures: &figures,
            shaping,
        })
    }
}

/// Each controller's step cost on this machine against the thesis' DSP
/// (Table 11.1): a measurement, so it differs a little between runs.
pub fn costs(designs: &Designs, controllers: &[ControllerChoice]) -> Result<Vec<CostRow>, ReportError> {
    controllers
        .iter()
        .map(|&c| {
            let (update_ns, period) = step_cost::median_update_ns(c, designs)?;
            Ok(CostRow {
                controller: c,
                sample_rate_hz: 1.0 / period,
                update_ns,
                thesis_max_rate_hz: experiments::thesis_table_11_1_max_rate_hz(c),
            })
        })
        .collect()
}

/// Mean ± std per controller and payload, one row per measure, with the
/// count of runs that settled where some did not: the console's Table 11.2
/// or 11.3.
pub fn console_table(c: &Comparison, test: StandardTest) -> String {
    let rows = measure_rows(test);
    let width = rows.iter().map(|m| m.label.chars().count()).max().unwrap_or(10) + 2;
    let heading = match test {
        StandardTest::Tracking => "Table 11.2 analogue: trajectory tracking (mean ± std)",
        StandardTest::Disturbance => "Table 11.3 analogue: disturbance rejection (mean ± std)",
    };
    let columns = c.plan.columns();
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|m| {
            columns
                .iter()
                .map(|&(k, p)| c.statistics(k, p, test, m.key).text())
                .collect()
        })
        .collect();
    let titles: Vec<String> = columns
        .iter()
        .map(|(k, p)| format!("{} {}", k.key(), payload_key(*p)))
        .collect();
    // Each column as wide as its widest cell.
    let widths: Vec<usize> = titles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            cells
                .iter()
                .map(|row| row[i].chars().count())
                .chain([t.chars().count()])
                .max()
                .unwrap_or(10)
                + 2
        })
        .collect();
    let mut out = format!("{heading}\n{:<width$}", "measure");
    for (t, w) in titles.iter().zip(&widths) {
        out += &format!("{t:>w$}");
    }
    out += "\n";
    for (m, row) in rows.iter().zip(&cells) {
        out += &format!("{}{}", m.label, " ".repeat(width - m.label.chars().count()));
        for (cell, w) in row.iter().zip(&widths) {
            out += &format!("{cell:>w$}");
        }
        out += "\n";
    }
    out
}

/// Every run's every measure as CSV (`runs.csv`), long format: one row per
/// run and measure, a missing value empty with its status.
pub fn write_runs_csv(c: &Comparison, w: impl Write) -> Result<(), ReportError> {
    let mut csv = csv::Writer::from_writer(w);
    csv.write_record([
        "controller",
        "payload_delta_kg",
        "test",
        "repeat",
        "seed",
        "measure",
        "value",
        "status",
    ])?;
    for r in &c.results {
        for m in r.measures.named() {
            csv.write_record([
                r.case.controller.key().to_string(),
                payload_key(r.case.payload_delta_kg),
                r.case.test.key().into(),
                r.case.repeat.to_string(),
                r.seed.to_string(),
                m.key.into(),
                m.value.value().map_or(String::new(), |v| format!("{v:.9e}")),
                m.value.status().key().into(),
            ])?;
        }
    }
    csv.flush()?;
    Ok(())
}

/// One test's statistics as CSV (`table_11_2.csv`, `table_11_3.csv`, see
/// [`TABLES`]) with Table 11.2's published values; an undefined mean or
/// std is empty, and the counts say why.
pub fn write_table_csv(c: &Comparison, test: StandardTest, w: impl Write) -> Result<(), ReportError> {
    let mut csv = csv::Writer::from_writer(w);
    csv.write_record([
        "measure",
        "controller",
        "payload_delta_kg",
        "mean",
        "std",
        "n",
        "runs",
        "not_settled",
        "too_short",
        "thesis",
    ])?;
    for (i, m) in measure_rows(test).iter().enumerate() {
        for &k in &c.plan.controllers {
            for &p in &c.plan.payload_deltas_kg {
                let s = c.statistics(k, p, test, m.key);
                let thesis = c.thesis_value(test, k, p, i);
                let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
                csv.write_record([
                    m.key.to_string(),
                    k.key().into(),
                    payload_key(p),
                    num(s.stats.map(|s| s.mean)),
                    num(s.stats.map(|s| s.std)),
                    s.stats.map_or(0, |s| s.n).to_string(),
                    s.runs.to_string(),
                    s.not_settled.to_string(),
                    s.too_short.to_string(),
                    num(thesis),
                ])?;
            }
        }
    }
    csv.flush()?;
    Ok(())
}

/// [`write_table_csv`] into a string.
pub fn table_csv(c: &Comparison, test: StandardTest) -> Result<String, ReportError> {
    let mut bytes = Vec::new();
    write_table_csv(c, test, &mut bytes)?;
    // The csv writer writes the UTF-8 of the strings it is given.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The figures of one representative run (a case's first repeat).
#[derive(Debug, Clone)]
pub struct RunFigures<'a> {
    pub result: &'a CaseResult,
    /// The run's full log (the figures show every 10th row).
    pub log: &'a RunLog,
    /// `controller_payload_test`: the folder `flexarm compare` writes it in.
    pub name: String,
    /// (file name, SVG) of [`plots::run_plots`].
    pub svgs: Vec<(&'static str, String)>,
}

impl RunFigures<'_> {
    fn figure(&self) -> Figure {
        Figure {
            case: self.result.case,
            svgs: self.svgs.iter().map(|(_, svg)| svg.clone()).collect(),
        }
    }
}

/// The figures of each case's first repeat, in the comparison's order.
pub fn run_figures(c: &Comparison) -> Result<Vec<RunFigures<'_>>, PlotError> {
    let mut figures = Vec::new();
    for r in &c.results {
        let Some(log) = &r.log else { continue };
        let name = format!(
            "{}_{}_{}",
            r.case.controller.key(),
            payload_key(r.case.payload_delta_kg),
            r.case.test.key()
        );
        let label = format!(
            "{} {} (Δm = {} kg)",
            r.case.controller.key(),
            r.case.test.key(),
            r.case.payload_delta_kg
        );
        // Every 10th row is plenty for a figure and keeps the report light.
        let thinned = RunLog {
            controller: log.controller.clone(),
            rows: log.rows.iter().step_by(PLOT_EVERY).cloned().collect(),
            sensed_links: log.sensed_links.clone(),
            ..RunLog::default()
        };
        let svgs = plots::run_plots(&thinned, &label)?;
        figures.push(RunFigures {
            result: r,
            log,
            name,
            svgs,
        });
    }
    Ok(figures)
}
