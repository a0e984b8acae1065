//! A set of stored runs, or two, as a file a person keeps (issue 15 §2):
//! CSV (a row per run: its settings, then every measure, a missing one
//! written `n/a: reason`), JSON (the stored runs whole, and the comparison
//! when there are two sets), and a self-contained HTML report (the runs'
//! measures side by side and, for two sets, each measure's mean ± std with
//! the runs entered and excluded and Welch's t-test, §11.4).

use crate::compare::{MeasureComparison, compare, measure, measure_keys};
use crate::store::StoredRun;
use std::fmt::Write;

/// The settings of a run a table shows beside its measures: key, header.
const SETTINGS: [(&str, &str); 5] = [
    ("payload_delta_kg", "payload change (kg)"),
    ("seed", "seed"),
    ("plant", "plant"),
    ("shaper", "shaper"),
    ("duration_s", "duration (s)"),
];

/// A request's setting as text ("" where the request leaves it to its default).
fn setting(run: &StoredRun, key: &str) -> String {
    match &run.request[key] {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Object(o) if key == "shaper" => {
            let kind = o.get("kind").and_then(|k| k.as_str()).unwrap_or("?");
            let modes = o.get("modes").and_then(|m| m.as_u64()).unwrap_or(2);
            format!("{kind} ({modes} modes)")
        }
        other => other.to_string(),
    }
}

/// A missing value as a cell says it: `n/a: reason` (a reason that says n/a already is kept).
fn not_available(reason: &str) -> String {
    match reason.starts_with("n/a") {
        true => reason.to_string(),
        false => format!("n/a: {reason}"),
    }
}

/// A CSV field, quoted where it must be (RFC 4180).
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The sets as CSV: `set,id,created_unix_s,controller,test,ending,fault_count,`
/// the settings, then one column per measure (its key).
pub fn csv(sets: &[(&str, &[StoredRun])]) -> String {
    let keys = measure_keys(sets.iter().flat_map(|(_, runs)| runs.iter()));
    let mut out = String::from("set,id,created_unix_s,controller,test,ending,fault_count");
    for (key, _) in SETTINGS {
        out.push(',');
        out.push_str(key);
    }
    for (key, _) in &keys {
        out.push(',');
        out.push_str(&csv_field(key));
    }
    out.push('\n');
    for (set, runs) in sets {
        for run in runs.iter() {
            let faults = run.outcome["faults"].as_array().map_or(0, Vec::len);
            let _ = write!(
                out,
                "{},{},{},{},{},{},{faults}",
                csv_field(set),
                run.id,
                run.created_unix_s,
                csv_field(&run.controller),
                csv_field(&run.test),
                csv_field(&run.ending)
            );
            for (key, _) in SETTINGS {
                out.push(',');
                out.push_str(&csv_field(&setting(run, key)));
            }
            for (key, _) in &keys {
                out.push(',');
                match measure(run, key) {
                    Ok(v) => {
                        let _ = write!(out, "{v}");
                    }
                    Err(reason) => out.push_str(&csv_field(&not_available(&reason))),
                }
            }
            out.push('\n');
        }
    }
    out
}

/// The sets whole as JSON, with the comparison of two.
pub fn json(sets: &[(&str, &[StoredRun])]) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for (set, runs) in sets {
        out.insert((*set).to_string(), serde_json::json!(runs));
    }
    if let [(_, a), (_, b)] = sets {
        out.insert("comparison".into(), serde_json::json!(compare(a, b)));
    }
    serde_json::Value::Object(out)
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number as a table shows it: four significant digits.
fn shown(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{:.4}", v)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

/// The sets as one self-contained HTML page (no script, no network).
pub fn html(sets: &[(&str, &[StoredRun])]) -> String {
    let keys = measure_keys(sets.iter().flat_map(|(_, runs)| runs.iter()));
    let mut out = String::from(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>flexarm runs</title>\
         <style>body{font:14px system-ui,sans-serif;margin:1.5em}table{border-collapse:collapse;margin:1em 0}\
         td,th{border:1px solid #ccc;padding:.25em .5em;text-align:right}th{background:#eee}\
         td.l,th.l{text-align:left}.na{color:#a33}</style></head><body>",
    );
    let _ = write!(
        out,
        "<h1>Runs from the flexarm history</h1><p>flexarm {}; a measure without a value is \
         <span class=\"na\">n/a</span> with its reason, never 0.</p>",
        env!("CARGO_PKG_VERSION")
    );
    for (set, runs) in sets {
        let _ = write!(
            out,
            "<h2>Set {} ({} runs)</h2><table><tr><th class=\"l\">measure</th>",
            escape(set),
            runs.len()
        );
        for run in runs.iter() {
            let _ = write!(
                out,
                "<th>run {}<br>{}<br>{}{}</th>",
                run.id,
                escape(&run.controller),
                escape(&run.test),
                if run.ending == "finished" {
                    String::new()
                } else {
                    format!("<br>{}", escape(&run.ending))
                }
            );
        }
        out.push_str("</tr>");
        for (key, header) in SETTINGS {
            let _ = write!(out, "<tr><td class=\"l\">{header}</td>");
            for run in runs.iter() {
                let _ = write!(out, "<td>{}</td>", escape(&setting(run, key)));
            }
            out.push_str("</tr>");
        }
        for (key, label) in &keys {
            let _ = write!(out, "<tr><td class=\"l\">{}</td>", escape(label));
            for run in runs.iter() {
                match measure(run, key) {
                    Ok(v) => {
                        let _ = write!(out, "<td>{}</td>", shown(v));
                    }
                    Err(reason) => {
                        let _ = write!(out, "<td class=\"na\">{}</td>", escape(&not_available(&reason)));
                    }
                }
            }
            out.push_str("</tr>");
        }
        out.push_str("</table>");
    }
    if let [(_, a), (_, b)] = sets {
        out.push_str(&comparison_html(&compare(a, b)));
    }
    out.push_str("</body></html>\n");
    out
}

fn side_html(side: &crate::compare::Side) -> String {
    match side.stats {
        Some(s) => format!(
            "{} ± {} (n = {}{})",
            shown(s.mean),
            shown(s.std),
            side.entered,
            if side.excluded > 0 {
                format!(", {} excluded", side.excluded)
            } else {
                String::new()
            }
        ),
        None => format!(
            "<span class=\"na\">n/a: no run has a value ({} excluded)</span>",
            side.excluded
        ),
    }
}

fn comparison_html(rows: &[MeasureComparison]) -> String {
    let mut out = String::from(
        "<h2>A against B: Welch's t-test of equal means</h2><table><tr><th class=\"l\">measure</th>\
         <th>A: mean ± std</th><th>B: mean ± std</th><th>t</th><th>dof</th><th>p</th></tr>",
    );
    for row in rows {
        let _ = write!(
            out,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td>",
            escape(&row.label),
            side_html(&row.a),
            side_html(&row.b)
        );
        match (&row.welch, &row.note) {
            (Some(w), _) => {
                let _ = write!(
                    out,
                    "<td>{}</td><td>{}</td><td>{}</td></tr>",
                    shown(w.t),
                    shown(w.degrees_of_freedom),
                    shown(w.p_value)
                );
            }
            (None, note) => {
                let _ = write!(
                    out,
                    "<td class=\"na\" colspan=\"3\">{}</td></tr>",
                    escape(note.as_deref().unwrap_or("n/a"))
                );
            }
        }
    }
    out.push_str("</table>");
    out
}
