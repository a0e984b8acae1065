//! Files a run leaves behind: written under a temporary name unique to the
//! process and renamed into place, so an interrupted run never leaves a file
//! that looks complete and two runs never write into one temporary file; a
//! target that is not a regular file (a symbolic link, a folder, a device)
//! is never replaced.

use crate::interrupt;
use anyhow::Context;
use flexarm_sim::sim::RunLog;
use flexarm_study::metrics::NamedMeasure;
use std::fs::Metadata;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A suffix for a temporary or staging name, different at every call: the
/// process id, the time of the first call and a counter, so that no other
/// run, now or earlier, uses the same name.
pub fn unique_suffix() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    static STARTED: std::sync::OnceLock<u128> = std::sync::OnceLock::new();
    let started = STARTED.get_or_init(|| {
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
        now.map_or(0, |d| d.as_nanos())
    });
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{}-{started:x}-{n}", std::process::id())
}

/// What the entry of `meta` is when it is not a regular file ("symbolic
/// link", "directory", "fifo", ...); `None` for a regular file.
pub fn non_regular_kind(meta: &Metadata) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    Some(match () {
        _ if t.is_file() => return None,
        _ if t.is_symlink() => "symbolic link",
        _ if t.is_dir() => "directory",
        _ if t.is_fifo() => "fifo",
        _ if t.is_char_device() || t.is_block_device() => "device",
        _ if t.is_socket() => "socket",
        _ => "special file",
    })
}

/// Refuses a `path` that exists and is not a regular file: replacing it would
/// destroy a link, a folder or a device node instead of writing a file.
pub fn ensure_replaceable(path: &Path) -> anyhow::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) => match non_regular_kind(&meta) {
            Some(kind) => anyhow::bail!(
                "{} is a {kind}, not a regular file: refusing to replace it",
                path.display()
            ),
            None => Ok(()),
        },
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(err) => Err(err).with_context(|| format!("inspecting {}", path.display())),
    }
}

/// Writes `path` via a temporary sibling unique to this process: `fill`
/// writes the (new, empty) temporary file, which is then renamed onto `path`
/// unless `path` is not a regular file. The temporary file is removed on
/// failure and on Ctrl-C.
pub fn write_via_temporary(
    path: &Path,
    fill: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    ensure_replaceable(path)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("output");
    let tmp: PathBuf = path.with_file_name(format!(".{name}.{}.tmp", unique_suffix()));
    interrupt::register(&tmp)?;
    let written = (|| -> anyhow::Result<()> {
        std::fs::File::create_new(&tmp)?;
        fill(&tmp)
    })()
    .with_context(|| format!("writing {}", path.display()));
    let result = written.and_then(|()| {
        ensure_replaceable(path)?;
        std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    interrupt::unregister(&tmp);
    result
}

/// Writes `path` atomically: `write` fills a temporary sibling, then it is renamed.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    write_via_temporary(path, |tmp| {
        let file = std::fs::OpenOptions::new().write(true).open(tmp)?;
        let mut writer = std::io::BufWriter::new(file);
        write(&mut writer)?;
        writer.flush()?;
        writer.get_ref().sync_all()?;
        Ok(())
    })
}

/// Writes `value` as pretty JSON to `path`, atomically. It goes through a
/// `serde_json::Value`, whose objects keep their keys sorted: the summary
/// files list every object's keys in sorted order, whatever the field order
/// of the library types, as they always have.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    let json = serde_json::to_value(value)?;
    write_atomically(path, |w| Ok(serde_json::to_writer_pretty(&mut *w, &json)?))
}

/// `value` as pretty JSON text, keys sorted as in [`write_json`].
pub fn json_text(value: &impl serde::Serialize) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(&serde_json::to_value(value)?)?)
}

/// Column names of the time-series CSV of `log`, SI units in the names:
/// per joint j (from 1) and per sensed link l (numbered by the joint that
/// moves it; the thesis arm: 2 and 3).
pub fn csv_header(log: &RunLog) -> Vec<String> {
    let joints = log.rows.first().map_or(0, |r| r.joint_angles_rad.len());
    let per_joint = |pattern: &'static str| (1..=joints).map(move |j| pattern.replace('#', &j.to_string()));
    let per_link = |pattern: &'static str| {
        log.sensed_links
            .iter()
            .flat_map(move |l| ["y", "z"].map(|a| pattern.replace('#', &format!("{l}{a}"))))
    };
    let mut header = vec!["time_s".to_string()];
    header.extend(per_joint("theta#_rad"));
    header.extend(per_joint("theta#_ref_rad"));
    header.extend(per_joint("theta#_dot_rad_s"));
    header.extend(per_link("delta#_m"));
    header.extend(["tip_vibration_y_m".into(), "tip_vibration_z_m".into()]);
    header.extend(per_joint("u#_v"));
    header.extend(per_link("acc#_m_s2"));
    header.extend(per_joint("theta#_error_deg"));
    header.push("tip_vibration_norm_mm".into());
    header
}

/// The logged run as CSV, one row per logged sample ([`csv_header`]).
pub fn write_run_csv(log: &RunLog, path: &Path) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(csv_header(log))?;
        let mut record: Vec<f64> = Vec::new();
        for r in &log.rows {
            let norm_mm = 1e3 * r.tip_vibration_m[0].hypot(r.tip_vibration_m[1]);
            record.clear();
            record.push(r.time_s);
            record.extend(&r.joint_angles_rad);
            record.extend(&r.reference_rad);
            record.extend(&r.joint_velocities_rad_s);
            record.extend(&r.deflections_m);
            record.extend(r.tip_vibration_m);
            record.extend(&r.voltages_v);
            record.extend(&r.tip_accelerations_m_s2);
            let errors = r.reference_rad.iter().zip(&r.joint_angles_rad);
            record.extend(errors.map(|(reference, angle)| (reference - angle).to_degrees()));
            record.push(norm_mm);
            csv.write_record(record.iter().map(|v| format!("{v:.9e}")))?;
        }
        csv.flush()?;
        Ok(())
    })
}

/// A plain-text table of measures, with an optional column of reference values.
pub fn measures_table(title: &str, measures: &[NamedMeasure], reference: Option<(&str, &[f64])>) -> String {
    let width = measures
        .iter()
        .map(|m| m.label.chars().count())
        .max()
        .unwrap_or(10)
        + 2;
    let mut out = format!("{title}\n");
    let ref_width = reference.map_or(0, |(name, _)| name.chars().count() + 3);
    let head_ref = reference.map_or(String::new(), |(name, _)| format!("{name:>ref_width$}"));
    out += &format!("{:<width$}{:>12}{head_ref}\n", "measure", "simulated");
    out += &format!("{}\n", "-".repeat(width + 12 + ref_width));
    for (i, m) in measures.iter().enumerate() {
        let value = m.value.cell(2);
        let pad = width - m.label.chars().count();
        let reference = reference
            .and_then(|(_, values)| values.get(i))
            .map_or(String::new(), |v| format!("{v:>ref_width$.1}"));
        out += &format!("{}{}{value:>12}{reference}\n", m.label, " ".repeat(pad));
    }
    for m in measures {
        if let Some(reason) = m.value.reason() {
            out += &format!("  {}: {reason}\n", m.label);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_study::metrics::Measure;

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("flexarm-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        let err = write_atomically(&path, |w| {
            w.write_all(b"partial")?;
            anyhow::bail!("disk full")
        })
        .unwrap_err();
        assert!(format!("{err:#}").contains("x.csv"));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn table_aligns_and_marks_unsettled() {
        let measures = [
            NamedMeasure {
                key: "a".into(),
                label: "θ1 error (deg)".into(),
                value: Measure::Value(1.234),
            },
            NamedMeasure {
                key: "b".into(),
                label: "T settling (s)".into(),
                value: Measure::NotSettled { observed_s: 9.0 },
            },
        ];
        let t = measures_table("T", &measures, Some(("thesis", &[2.0, 5.5])));
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[3].contains("1.23") && lines[3].ends_with("2.0"));
        assert!(lines[4].contains("not settled") && lines[4].ends_with("5.5"));
        assert_eq!(lines[3].chars().count(), lines[4].chars().count());
        assert!(lines[5].contains("T settling (s): not settled within the 9.00 s observed"));
    }
}
