//! The table of an input-shaping study (`flexarm_study::shaping_study`)
//! as `shaper study` and `compare --shapers` print it, and its CSV.

use flexarm_study::metrics::Measure;
use flexarm_study::shaping_study::{NotDesigned, ShapingRow, ShapingStudyResult};
use std::fmt::Write as _;
use std::io::Write;

/// The rows as a console table, with a heading naming `what` was shaped,
/// and the shapers that could not be designed, with why.
pub fn text(study: &ShapingStudyResult, what: &str) -> String {
    let rows = &study.rows;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "input shaping on {what}: residual vibration energy E = E_y + E_z over {} s after each run's command ends",
        flexarm_study::motion_runs::RESIDUAL_WINDOW_S
    );
    let _ = writeln!(
        t,
        "{:<8} {:>7} {:>7}  {:<10} {:>12} {:>10} {:>9}  {:>10} {:>10}  {:>9} {:>9}",
        "control",
        "Δm kg",
        "f1 Hz",
        "shaper",
        "E mm²·s",
        "reduction",
        "added s",
        "δy max mm",
        "δz max mm",
        "T_y s",
        "T_z s"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "{:<8} {:>7} {:>7} {:<10} {:>12} {:>10} {:>9.3}  {:>10} {:>10}  {:>9} {:>9}",
            r.controller,
            r.payload_delta_kg,
            first_mode_cell(r),
            format!(" {}", r.shaper.unwrap_or("none")),
            r.residual_energy_mm2_s.cell(3),
            reduction_cell(r),
            r.added_time_s,
            r.max_deflection_mm[0].cell(2),
            r.max_deflection_mm[1].cell(2),
            r.settling_time_s[0].cell(2),
            r.settling_time_s[1].cell(2),
        );
    }
    let unexplained: Vec<String> = rows
        .iter()
        .flat_map(|r| {
            std::iter::once(&r.residual_energy_mm2_s)
                .chain(&r.max_deflection_mm)
                .chain(&r.settling_time_s)
        })
        .filter_map(|m: &Measure| m.reason())
        .collect();
    if let Some(reason) = unexplained.first() {
        let _ = writeln!(t, "{reason}");
    }
    let _ = writeln!(
        t,
        "f1: the plant's first lightly damped mode where the reference ends, held as the shapers' modes (the shapers keep the nominal model's)"
    );
    t += &not_designed_text(&study.not_designed);
    t
}

/// One line per shaper left out of a study, or nothing.
pub fn not_designed_text(left_out: &[NotDesigned]) -> String {
    left_out
        .iter()
        .map(|n| {
            format!(
                "{}: n/a, not designed for this reference ({})\n",
                n.shaper, n.reason
            )
        })
        .collect()
}

/// A row's plant first mode (Hz), or `given` where the modes were the user's.
pub fn first_mode_cell(r: &ShapingRow) -> String {
    r.plant_first_mode_hz
        .map_or("given".into(), |f| format!("{f:.3}"))
}

/// A row's reduction (%): `-` on the unshaped row, `n/a` without both energies.
pub fn reduction_cell(r: &ShapingRow) -> String {
    match (r.reduction, r.shaper) {
        (Some(f), _) => format!("{:.1} %", 100.0 * f),
        (None, None) => "-".into(),
        (None, Some(_)) => "n/a".into(),
    }
}

/// The rows as CSV: a measure without a value is `n/a`.
pub fn write_csv(w: &mut dyn Write, rows: &[ShapingRow]) -> std::io::Result<()> {
    writeln!(
        w,
        "controller,payload_delta_kg,plant_first_mode_hz,shaper,residual_energy_mm2_s,reduction,added_time_s,max_deflection_y_mm,max_deflection_z_mm,settling_y_s,settling_z_s"
    )?;
    let cell = |m: &Measure| m.value().map_or("n/a".to_string(), |v| format!("{v:.6}"));
    for r in rows {
        writeln!(
            w,
            "{},{},{},{},{},{},{:.6},{},{},{},{}",
            r.controller,
            r.payload_delta_kg,
            r.plant_first_mode_hz
                .map_or("n/a".to_string(), |f| format!("{f:.6}")),
            r.shaper.unwrap_or("none"),
            cell(&r.residual_energy_mm2_s),
            r.reduction.map_or("n/a".to_string(), |f| format!("{f:.6}")),
            r.added_time_s,
            cell(&r.max_deflection_mm[0]),
            cell(&r.max_deflection_mm[1]),
            cell(&r.settling_time_s[0]),
            cell(&r.settling_time_s[1]),
        )?;
    }
    Ok(())
}
