//! SVG plots of a simulation run: joint tracking, link deflections and
//! amplifier voltages against time, one file per figure.

use anyhow::{Context, bail};
use flexarm_core::sim::{LogRow, RunLog};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Size of every figure in pixels.
const SIZE: (u32, u32) = (900, 700);
const FONT: &str = "sans-serif";
const JOINTS: [&str; 3] = ["base", "shoulder", "elbow"];
const DEG: f64 = 180.0 / std::f64::consts::PI;
const DARK_BLUE: RGBColor = RGBColor(31, 119, 180);
const GREY: RGBColor = RGBColor(110, 110, 110);
const DARK_RED: RGBColor = RGBColor(214, 39, 40);
const DARK_GREEN: RGBColor = RGBColor(44, 140, 44);

/// One named curve of a panel; `value` extracts its y value (SI units) from a row.
struct Series {
    name: String,
    color: RGBColor,
    dashed: bool,
    value: Box<dyn Fn(&LogRow) -> f64>,
}

fn series(name: String, color: RGBColor, dashed: bool, value: impl Fn(&LogRow) -> f64 + 'static) -> Series {
    let value = Box::new(value);
    Series {
        name,
        color,
        dashed,
        value,
    }
}

/// One panel of a figure: caption, y-axis description with its unit, the
/// factor from SI to that unit, and the curves.
struct Panel {
    caption: String,
    y_desc: &'static str,
    scale: f64,
    series: Vec<Series>,
}

/// Writes `joints.svg`, `deflections.svg` and `voltages.svg` into `dir` and
/// returns their paths in that order. Each file is written under a temporary
/// name and renamed into place once complete. An empty log is an error.
pub fn write_run_plots(log: &RunLog, dir: &Path, title: &str) -> anyhow::Result<Vec<PathBuf>> {
    if log.rows.is_empty() {
        bail!("cannot plot run of {:?}: the log has no rows", log.controller);
    }
    let figures = [
        ("joints.svg", "Joint angles, desired vs actual", joint_panels()),
        (
            "deflections.svg",
            "Link deflections and vibration",
            deflection_panels(),
        ),
        ("voltages.svg", "Amplifier voltages", voltage_panels()),
    ];
    let figure = |(file, heading, panels): (&str, &str, Vec<Panel>)| {
        write_figure(log, &dir.join(file), &format!("{heading}: {title}"), &panels)
    };
    figures.into_iter().map(figure).collect()
}

/// `joints.svg`: for base θ1, shoulder θ2 and elbow θ3, the desired angle
/// (dashed grey) and the true angle (solid blue) in degrees against time.
fn joint_panels() -> Vec<Panel> {
    let panel = |j: usize| Panel {
        caption: format!("{} joint θ{}", JOINTS[j], j + 1),
        y_desc: "angle (deg)",
        scale: DEG,
        series: vec![
            series("desired".into(), GREY, true, move |r| r.reference_rad[j]),
            series("actual".into(), DARK_BLUE, false, move |r| r.joint_angles_rad[j]),
        ],
    };
    (0..3).map(panel).collect()
}

/// Link-tip deflections δ2y, δ2z, δ3y, δ3z, then end-point vibration y, z (m).
fn tip_values(r: &LogRow) -> [f64; 6] {
    let ([a, b, c, d], [y, z]) = (r.deflections_m, r.tip_vibration_m);
    [a, b, c, d, y, z]
}

/// `deflections.svg`: tip deflections of the upper arm (link 2) and of the
/// forearm (link 3) in their link frames, then the end-point vibration (tip
/// displacement minus its static value), all in mm against time; y lies in
/// the arm's vertical plane, z out of it.
fn deflection_panels() -> Vec<Panel> {
    let panels = [
        ("(a) upper-arm (link 2) tip deflection", "deflection (mm)", "δ2 "),
        ("(b) forearm (link 3) tip deflection", "deflection (mm)", "δ3 "),
        ("(c) end-point vibration", "vibration (mm)", ""),
    ];
    let axes = [("y (vertical plane)", DARK_BLUE), ("z (out of plane)", DARK_RED)];
    let panel = |(k, (caption, y_desc, prefix)): (usize, (&str, _, &str))| Panel {
        caption: caption.into(),
        y_desc,
        scale: 1e3,
        series: (0..2)
            .map(|a| {
                series(format!("{prefix}{}", axes[a].0), axes[a].1, false, move |r| {
                    tip_values(r)[2 * k + a]
                })
            })
            .collect(),
    };
    panels.into_iter().enumerate().map(panel).collect()
}

/// `voltages.svg`: the amplifier voltage (after saturation) of each joint in
/// V against time.
fn voltage_panels() -> Vec<Panel> {
    let panel = |j: usize| Panel {
        caption: format!("{} amplifier", JOINTS[j]),
        y_desc: "voltage (V)",
        scale: 1.0,
        series: vec![series(format!("u{}", j + 1), DARK_GREEN, false, move |r| {
            r.voltages_v[j]
        })],
    };
    (0..3).map(panel).collect()
}

/// Draws `panels` stacked under `heading` into `path`, through a temporary
/// file (`.name.tmp` beside it) that is renamed only after a complete write.
fn write_figure(log: &RunLog, path: &Path, heading: &str, panels: &[Panel]) -> anyhow::Result<PathBuf> {
    let name = path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let result = render(log, &tmp, heading, panels).and_then(|()| Ok(fs::rename(&tmp, path)?));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing plot {}", path.display()))?;
    Ok(path.to_path_buf())
}

/// Renders the figure into `file`, complete once `present()` returns.
fn render(log: &RunLog, file: &Path, heading: &str, panels: &[Panel]) -> anyhow::Result<()> {
    let root = SVGBackend::new(file, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(heading, (FONT, 26))?;
    for (area, panel) in body.split_evenly((panels.len(), 1)).iter().zip(panels) {
        draw_panel(area, log, panel)?;
    }
    root.present()?;
    Ok(())
}

/// Draws one panel: every series of `panel` against time, with grid, axis
/// descriptions and a legend.
fn draw_panel(area: &DrawingArea<SVGBackend, Shift>, log: &RunLog, panel: &Panel) -> anyhow::Result<()> {
    let t: Vec<f64> = log.rows.iter().map(|r| r.time_s).collect();
    let ys: Vec<Vec<f64>> = panel
        .series
        .iter()
        .map(|s| log.rows.iter().map(|r| panel.scale * (s.value)(r)).collect())
        .collect();
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.caption, (FONT, 19))
        .margin(6)
        .x_label_area_size(34)
        .y_label_area_size(64)
        .build_cartesian_2d(span(&t, 0.0), span(ys.iter().flatten(), 0.08))?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_desc("time (s)")
        .y_desc(panel.y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()?;
    for (s, y) in panel.series.iter().zip(&ys) {
        let points = t.iter().copied().zip(y.iter().copied());
        let style = s.color.stroke_width(2);
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 7, 4, style))?
                .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 22, y)], 7, 4, style))
        } else {
            chart
                .draw_series(LineSeries::new(points, style))?
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style))
        };
        anno.label(&s.name);
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 15))
        .draw()?;
    Ok(())
}

/// Range covering the finite `values`, widened by `frac` of its width on each
/// side; a single value gets ±1 around it, no finite value -1..1.
fn span<'a>(values: impl IntoIterator<Item = &'a f64>, frac: f64) -> Range<f64> {
    let finite = values.into_iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = if hi > lo { frac * (hi - lo) } else { 1.0 };
    lo - pad..hi + pad
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory for one test.
    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("flexarm-plots-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// `n` rows 10 ms apart of sinusoids of a few degrees, mm and V.
    fn synthetic_log(n: usize) -> RunLog {
        let row = |i: usize| {
            let t = i as f64 * 0.01;
            let s = |a: f64, w: f64| a * (w * t).sin();
            LogRow {
                time_s: t,
                joint_angles_rad: [s(0.5, 1.0), s(0.3, 2.0), s(-0.4, 3.0)],
                reference_rad: [s(0.5, 1.1), s(0.3, 2.1), s(-0.4, 3.1)],
                joint_velocities_rad_s: [0.0; 3],
                deflections_m: [s(2e-3, 20.0), s(1e-3, 25.0), s(3e-3, 30.0), s(5e-4, 35.0)],
                tip_vibration_m: [s(4e-3, 20.0), s(1e-3, 30.0)],
                voltages_v: [s(5.0, 4.0), s(-3.0, 5.0), s(2.0, 6.0)],
            }
        };
        RunLog {
            controller: "pd".into(),
            rows: (0..n).map(row).collect(),
        }
    }

    #[test]
    fn plots_written_and_labelled() {
        let dir = temp_dir("ok");
        let paths = write_run_plots(&synthetic_log(500), &dir, "PD & co <test>").unwrap();
        assert_eq!(
            paths,
            ["joints.svg", "deflections.svg", "voltages.svg"].map(|f| dir.join(f))
        );
        let labels = [
            "deg|time (s)|base joint θ1|shoulder|elbow joint θ3|desired|actual",
            "mm|link 2|link 3|δ2 y (vertical plane)|δ3 z (out of plane)|vibration",
            "voltage (V)|base|shoulder|elbow amplifier",
        ];
        // Curves per file, and how many of them are solid: one polyline of
        // all 500 points each, where dashed curves and legend samples are short.
        let curves = [(6, 3), (6, 6), (3, 3)];
        for ((path, labels), (curves, solid)) in paths.iter().zip(labels).zip(curves) {
            let svg = fs::read_to_string(path).unwrap();
            let check = |ok: bool, what: &str| assert!(ok, "{}: {what}", path.display());
            check(svg.starts_with("<svg") || svg.starts_with("<?xml"), "start");
            check(svg.trim_end().ends_with("</svg>"), "end");
            check(svg.contains("PD &amp; co &lt;test&gt;"), "title");
            labels
                .split('|')
                .for_each(|label| check(svg.contains(label), label));
            let lines: Vec<_> = svg
                .split("<polyline")
                .skip(1)
                .map(|p| p.split("/>").next().unwrap())
                .collect();
            check(lines.len() >= curves, "polylines");
            check(
                lines.iter().filter(|p| p.matches(',').count() >= 500).count() >= solid,
                "solid curves",
            );
        }
        let files = fs::read_dir(&dir).unwrap().count();
        assert_eq!(files, 3, "the three plots and no .tmp file");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_log_is_an_error_and_writes_nothing() {
        let dir = temp_dir("empty");
        let err = write_run_plots(&RunLog::default(), &dir, "empty").unwrap_err();
        assert!(err.to_string().contains("no rows"), "{err:#}");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_write_names_the_file_and_leaves_nothing() {
        let dir = temp_dir("fail");
        let err = write_run_plots(&synthetic_log(10), &dir.join("missing"), "x").unwrap_err();
        assert!(format!("{err:#}").contains("joints.svg"), "{err:#}");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        fs::remove_dir_all(&dir).unwrap();
    }
}
