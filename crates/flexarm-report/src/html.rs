//! The comparison report: one self-contained HTML document (tables, the
//! thesis' claims with verdicts, step costs, and the run figures inlined as
//! SVG) that opens offline, plus the claims and costs as console text.

use crate::shaping_table::{first_mode_cell, reduction_cell};
use flexarm_study::comparison::{Case, Comparison, values};
use flexarm_study::experiments::StandardTest;
use flexarm_study::measures::{measure_rows, payload_key};
use flexarm_study::shaping_study::ShapingStudyResult;
use flexarm_study::statistics::welch_t_test;
use flexarm_study::summary::CostRow;
use flexarm_study::thesis_claims::{Claim, Verdict};
use std::fmt::Write;

/// The SVG figures of one representative run (the first repeat of a case).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub case: Case,
    /// Each figure's SVG document, in the order the report shows them.
    pub svgs: Vec<String>,
}

/// What the report shows: the comparison and what was derived from it.
pub struct Report<'a> {
    pub title: &'a str,
    pub comparison: &'a Comparison,
    pub claims: &'a [Claim],
    pub costs: &'a [CostRow],
    pub figures: &'a [Figure],
    /// `compare --shapers`: what the tracking test followed, and the rows.
    pub shaping: Option<(String, &'a ShapingStudyResult)>,
}

/// CSS class of a verdict's cell.
fn verdict_class(v: Verdict) -> &'static str {
    match v {
        Verdict::Agrees => "agrees",
        Verdict::Disagrees => "disagrees",
        Verdict::Inconclusive => "inconclusive",
        Verdict::CannotJudge => "cannot-judge",
    }
}

/// The thesis' claims with their verdicts and evidence, as console text.
pub fn claims_text(claims: &[Claim]) -> String {
    let mut out = String::from("The thesis' ordering (§11.3) against the simulation\n");
    for c in claims {
        let _ = writeln!(
            out,
            "  [{}] {} ({})\n      {}",
            c.verdict.text(),
            c.statement,
            c.source,
            c.evidence
        );
    }
    out
}

fn rate_text(hz: f64) -> String {
    if hz >= 1e6 {
        format!("{:.1} MHz", hz / 1e6)
    } else if hz >= 1e3 {
        format!("{:.1} kHz", hz / 1e3)
    } else {
        format!("{hz:.0} Hz")
    }
}

/// Table 11.1's analogue (each controller's step cost), as console text.
pub fn cost_text(costs: &[CostRow]) -> String {
    let mut out = String::from(
        "Table 11.1 analogue: controller step cost (one core of this machine vs the thesis' DSP)\n",
    );
    let _ = writeln!(
        out,
        "{:<10}{:>12}{:>14}{:>18}{:>16}",
        "controller", "runs at", "update (ns)", "max rate here", "thesis max"
    );
    for r in costs {
        let _ = writeln!(
            out,
            "{:<10}{:>12}{:>14.0}{:>18}{:>16}",
            r.controller.key(),
            rate_text(r.sample_rate_hz),
            r.update_ns,
            rate_text(r.max_rate_hz()),
            r.thesis_max_rate_hz.map_or("–".into(), rate_text)
        );
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The whole report as one HTML document, the figures' SVG inline.
pub fn html(r: &Report) -> String {
    let c = r.comparison;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>flexarm comparison</title>\
         <style>body{{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}\
         th:first-child,td:first-child{{text-align:left}}.thesis{{color:#888;font-size:85%}}\
         .agrees{{color:#060}}.disagrees{{color:#b00;font-weight:bold}}.inconclusive,.cannot-judge{{color:#a60}}svg{{max-width:100%;height:auto}}\
         details{{margin:.5em 0}}</style></head><body><h1>flexarm: controller comparison (Chapter 11)</h1><p>{}</p>\
         <p>Values are mean ± sample standard deviation over the repeats, which differ only by the \
         accelerometer noise seed (PD reads no noisy sensor, so its repeats coincide). Grey: the thesis' \
         experimental Table 11.2. Where some runs did not settle within the record (a settled signal stays in \
         its band for the last 0.5 s), the cell says how many did and the mean is of those; n/a: the runs \
         are too short for the measure's window. A claim is decided only by a difference larger than twice \
         the standard error of the repeats and 5 % of the larger mean; otherwise it is inconclusive.</p>",
        escape(r.title)
    );
    for test in StandardTest::ALL {
        h += &table_html(c, test);
    }
    if let Some((what, study)) = &r.shaping {
        h += &shaping_html(what, study);
    }
    h += "<h2>The thesis' ordering against the simulation (§11.3)</h2>";
    if c.plan.motion.is_some() {
        h += "<p>Not evaluated: the tracking test ran a user's motion, and the claims are about the thesis' manoeuvre.</p>";
    }
    h += "<table><tr><th>claim</th><th>source</th><th>verdict</th><th>simulated evidence</th></tr>";
    for claim in r.claims {
        let (v, class) = (claim.verdict.text(), verdict_class(claim.verdict));
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"{class}\">{v}</td><td>{}</td></tr>",
            escape(&claim.statement),
            claim.source,
            escape(&claim.evidence)
        );
    }
    h += "</table>";
    h += &payload_tests_html(c);
    h += "<h2>Table 11.1 analogue: computation cost</h2><table><tr><th>controller</th><th>runs at</th>\
          <th>update, median (ns)</th><th>max rate, one core here</th><th>thesis DSP max rate</th></tr>";
    for row in r.costs {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{:.0}</td><td>{}</td><td>{}</td></tr>",
            row.controller.key(),
            rate_text(row.sample_rate_hz),
            row.update_ns,
            rate_text(row.max_rate_hz()),
            row.thesis_max_rate_hz.map_or("–".into(), rate_text)
        );
    }
    h += "</table><h2>Figures (first repeat of each case; Figures 11.1-11.10 analogues)</h2>";
    for f in r.figures {
        let _ = write!(
            h,
            "<details><summary>{} — {} test, Δm = {} kg</summary>",
            f.case.controller.key(),
            f.case.test.key(),
            f.case.payload_delta_kg
        );
        for svg in &f.svgs {
            let start = svg.find("<svg").unwrap_or(0);
            h += &svg[start..];
        }
        h += "</details>";
    }
    h += "</body></html>\n";
    h
}

fn table_html(c: &Comparison, test: StandardTest) -> String {
    let heading = match test {
        StandardTest::Tracking => "Table 11.2 analogue: trajectory tracking",
        StandardTest::Disturbance => "Table 11.3 analogue: disturbance rejection",
    };
    let mut h = format!("<h2>{heading}</h2><table><tr><th>measure</th>");
    let columns = c.plan.columns();
    for (k, p) in &columns {
        let _ = write!(h, "<th>{}<br>Δm = {} kg</th>", k.key(), payload_key(*p));
    }
    h += "</tr>";
    for (i, m) in measure_rows(test).iter().enumerate() {
        let _ = write!(h, "<tr><td>{}</td>", escape(m.label));
        for &(k, p) in &columns {
            let thesis = c.thesis_value(test, k, p, i);
            let thesis = thesis.map_or(String::new(), |v| {
                format!("<br><span class=\"thesis\">{v:.1}</span>")
            });
            let _ = write!(h, "<td>{}{thesis}</td>", c.statistics(k, p, test, m.key).text());
        }
        h += "</tr>";
    }
    h + "</table>"
}

/// Welch's t-test of each controller's measures, nominal against the
/// heaviest payload: does the payload change them beyond the noise?
fn payload_tests_html(c: &Comparison) -> String {
    let (Some(&light), Some(&heavy)) = (
        c.plan.payload_deltas_kg.first(),
        c.plan.payload_deltas_kg.iter().max_by(|a, b| a.total_cmp(b)),
    ) else {
        return String::new();
    };
    if light == heavy || c.plan.repeats < 2 {
        return String::new();
    }
    let mut h = format!(
        "<h2>Payload effect: Welch's t-test, Δm = {} vs {} kg (two-sided p)</h2><table><tr><th>measure</th>",
        payload_key(light),
        payload_key(heavy)
    );
    for k in &c.plan.controllers {
        let _ = write!(h, "<th>{}</th>", k.key());
    }
    h += "</tr>";
    for test in StandardTest::ALL {
        for m in measure_rows(test) {
            let _ = write!(h, "<tr><td>{} ({})</td>", escape(m.label), test.key());
            for &k in &c.plan.controllers {
                let (a, b) = (c.samples(k, light, test, m.key), c.samples(k, heavy, test, m.key));
                let (va, vb) = (values(&a), values(&b));
                let mut cell = welch_t_test(&va, &vb).map_or("–".into(), |w| format!("{:.3}", w.p_value));
                if va.len() < a.len() || vb.len() < b.len() {
                    cell += &format!(" ({} + {} of {} runs)", va.len(), vb.len(), a.len() + b.len());
                }
                let _ = write!(h, "<td>{cell}</td>");
            }
            h += "</tr>";
        }
    }
    h + "</table><p>–: no spread on either side (deterministic runs) or fewer than two runs with a value on a \
         side. In brackets: how many runs entered, where some had no value (not settled, or too short).</p>"
}

/// `compare --shapers`' table: each shaper against the unshaped command.
fn shaping_html(what: &str, study: &ShapingStudyResult) -> String {
    let mut h = format!(
        "<h2>Input shaping (§12.2.4) on {}</h2><p>Residual vibration energy E = E_y + E_z over {} s after each run's command ends, \
         against the unshaped command of the same controller and payload; the shapers are designed on the nominal model.</p>\
         <table><tr><th>controller</th><th>Δm (kg)</th><th>plant f₁ (Hz)</th><th>shaper</th><th>E (mm²·s)</th><th>reduction</th>\
         <th>added (s)</th><th>δy max (mm)</th><th>δz max (mm)</th></tr>",
        escape(what),
        flexarm_study::motion_runs::RESIDUAL_WINDOW_S
    );
    for r in &study.rows {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td></tr>",
            r.controller,
            payload_key(r.payload_delta_kg),
            first_mode_cell(r),
            r.shaper.unwrap_or("none"),
            r.residual_energy_mm2_s.cell(3),
            reduction_cell(r),
            r.added_time_s,
            r.max_deflection_mm[0].cell(2),
            r.max_deflection_mm[1].cell(2),
        );
    }
    h += "</table>";
    for line in crate::shaping_table::not_designed_text(&study.not_designed).lines() {
        let _ = write!(h, "<p>{}</p>", escape(line));
    }
    h
}
