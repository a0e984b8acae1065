//! SVG figures of x–y curves in stacked panels, on linear or logarithmic x
//! axes, and on top of them the figures of a simulation run: joint tracking,
//! link deflections and amplifier voltages against time. Each figure is
//! rendered into a string (the SVG document); whoever shows or saves it
//! decides where it goes.

use crate::error::PlotError;
use flexarm_model::joint_limits::joint_name;
use flexarm_sim::sim::{LogRow, RunLog};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

pub mod plane;
pub mod stabilisation;

const FONT: &str = "sans-serif";
const DEG: f64 = 180.0 / std::f64::consts::PI;
/// What the thesis calls its sensed links 2 and 3 (`deflections.svg` captions).
const THESIS_LINK_NAMES: [(usize, &str); 2] = [(2, "upper-arm"), (3, "forearm")];
/// Series colours (0xRRGGBB) by index within a panel, repeating after eight.
pub const PALETTE: [u32; 8] = [
    0x1f77b4, 0xd62728, 0x2ca02c, 0xff7f0e, 0x9467bd, 0x8c564b, 0xe377c2, 0x6e6e6e,
];

/// One named curve of a panel, drawn solid or dashed, or as unjoined markers.
#[derive(Debug, Clone, PartialEq)]
pub struct XySeries {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
    /// A dot at each point instead of a line through them (a scatter).
    pub markers: bool,
}

/// One panel of a figure: caption, axis descriptions (with units), whether
/// the x axis is logarithmic, the x axis' span, and the curves.
#[derive(Debug, Clone, PartialEq)]
pub struct XyPanel {
    pub caption: String,
    pub x_desc: String,
    pub y_desc: String,
    pub log_x: bool,
    /// The x axis' span (LO < HI, finite), where it is set by the question
    /// rather than the data — a requested band; points outside are left
    /// out. `None`: the points' range.
    pub x_range: Option<[f64; 2]>,
    /// The y axis' span likewise, points outside left out; `None`: the
    /// points' range, padded.
    pub y_range: Option<[f64; 2]>,
    pub series: Vec<XySeries>,
}

/// The figures of a run: `joints.svg`, `deflections.svg` and `voltages.svg`
/// as (file name, SVG) in that order; an empty log is an error. They show
/// the true (solid) and desired (dashed) joint angles; the tip deflections of
/// links 2 and 3 in their frames and the end-point vibration (tip displacement
/// minus its static value), y in the arm's vertical plane and z out of it;
/// and the amplifier voltages (after saturation), all against time.
pub fn run_plots(log: &RunLog, title: &str) -> Result<Vec<(&'static str, String)>, PlotError> {
    if log.rows.is_empty() {
        return Err(PlotError::EmptyLog {
            controller: log.controller.clone(),
        });
    }
    let tracking = [("actual".to_string(), false), ("desired".to_string(), true)];
    let joint_count = log.rows[0].joint_angles_rad.len();
    let joint = |j: usize| joint_name(j, joint_count);
    let joints = (0..joint_count).map(|j| {
        let caption = format!("{} joint θ{}", joint(j), j + 1);
        let angle = |r: &LogRow, s: usize| DEG * [&r.joint_angles_rad, &r.reference_rad][s][j];
        time_panel(log, caption, "angle (deg)", &tracking, angle)
    });
    let axes = ["y (vertical plane)", "z (out of plane)"];
    let links = log.sensed_links.iter().enumerate().map(|(k, &link)| {
        let name = THESIS_LINK_NAMES
            .iter()
            .find(|(number, _)| *number == link)
            .map_or(String::new(), |(_, name)| format!("{name} "));
        let caption = format!("({}) {name}(link {link}) tip deflection", panel_letter(k));
        let names = axes.map(|a| (format!("δ{link} {a}"), false));
        let tip = move |r: &LogRow, s: usize| 1e3 * r.deflections_m[2 * k + s];
        time_panel(log, caption, "deflection (mm)", &names, tip)
    });
    let vibration_caption = format!("({}) end-point vibration", panel_letter(log.sensed_links.len()));
    let vibration = time_panel(
        log,
        vibration_caption,
        "vibration (mm)",
        &axes.map(|a| (a.to_string(), false)),
        |r, s| 1e3 * r.tip_vibration_m[s],
    );
    let deflections = links.chain(std::iter::once(vibration));
    let voltages = (0..joint_count).map(|j| {
        let names = [(format!("u{}", j + 1), false)];
        let caption = format!("{} amplifier", joint(j));
        time_panel(log, caption, "voltage (V)", &names, |r, _| r.voltages_v[j])
    });
    let panels: [Vec<_>; 3] = [joints.collect(), deflections.collect(), voltages.collect()];
    let headings = [
        ("joints.svg", "Joint angles, desired vs actual"),
        ("deflections.svg", "Link deflections and vibration"),
        ("voltages.svg", "Amplifier voltages"),
    ];
    let draw = |((file, heading), panels): ((&'static str, &str), Vec<XyPanel>)| {
        Ok((file, xy_figure(&format!("{heading}: {title}"), &panels)?))
    };
    headings.into_iter().zip(panels).map(draw).collect()
}

/// The letter of panel `k` (from 0): a, b, c, …
fn panel_letter(k: usize) -> char {
    char::from(b'a' + (k % 26) as u8)
}

/// A panel of `log` against time whose series `s` is named `names[s].0`,
/// dashed if `names[s].1`, and has the value `y(row, s)` in display units.
fn time_panel(
    log: &RunLog,
    caption: String,
    y_desc: &str,
    names: &[(String, bool)],
    y: impl Fn(&LogRow, usize) -> f64,
) -> XyPanel {
    let series = names.iter().cloned().enumerate().map(|(s, (name, dashed))| {
        let points = log.rows.iter().map(|r| (r.time_s, y(r, s))).collect();
        XySeries {
            name,
            points,
            dashed,
            markers: false,
        }
    });
    let (x_desc, y_desc, series) = ("time (s)".into(), y_desc.into(), series.collect());
    XyPanel {
        caption,
        x_desc,
        y_desc,
        log_x: false,
        x_range: None,
        y_range: None,
        series,
    }
}

/// A figure of panels stacked vertically under `heading` (SVG, 900 px
/// wide, 230 px per panel and at least 500 high). Series take colours by
/// their index within the panel; panels of several series get a legend.
/// Non-finite points are skipped. A panel without series or finite points,
/// or with x ≤ 0 on a logarithmic axis, is an error naming it.
pub fn xy_figure(heading: &str, panels: &[XyPanel]) -> Result<String, PlotError> {
    let panels = panels.iter().map(finite).collect::<Result<Vec<_>, _>>()?;
    let mut svg = String::new();
    render(&mut svg, heading, &panels)?;
    Ok(svg)
}

/// A figure of one x–y panel (curves against time, say) above a row of
/// equal-axes panels (geometry: a path in several projections) under
/// `heading` (SVG, `panel_width` px per plane panel, 300 px for the top
/// panel). The panels are checked as [`xy_figure`] and
/// [`plane::plane_figure`] check theirs.
pub fn xy_above_plane_figure(
    heading: &str,
    top: &XyPanel,
    row: &[plane::PlanePanel],
    panel_width: u32,
) -> Result<String, PlotError> {
    let regions = row.iter().map(plane::region).collect::<Result<Vec<_>, _>>()?;
    let top = finite(top)?;
    const TOP_HEIGHT: u32 = 300;
    let width = (panel_width * row.len() as u32).max(900);
    let height = 40 + TOP_HEIGHT + if row.is_empty() { 0 } else { panel_width };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let body = root.titled(heading, (FONT, 24))?;
        let (upper, lower) = body.split_vertically(TOP_HEIGHT);
        let (lo, hi) = top
            .x_range
            .map_or_else(|| bounds(&top, |p| p.0), |[lo, hi]| (lo, hi));
        let pad = if hi > lo { 0.0 } else { 1.0 };
        draw_panel(&upper, &top, lo - pad..hi + pad)?;
        let breaks: Vec<i32> = (1..row.len()).map(|c| (c as u32 * panel_width) as i32).collect();
        let areas = lower.split_by_breakpoints::<i32, i32, _, _>(breaks, []);
        for ((area, panel), region) in areas.iter().zip(row).zip(&regions) {
            plane::draw_plane_panel(area, panel, *region, panel_width)?;
        }
        root.present()?;
    }
    Ok(svg)
}

/// `panel` with its finite points only (and within its `x_range` and
/// `y_range`), which must exist and, on a log x axis, lie at positive x;
/// the ranges must be finite and increasing.
fn finite(panel: &XyPanel) -> Result<XyPanel, PlotError> {
    let mut panel = panel.clone();
    let caption = &panel.caption;
    for (axis, range) in [("x", panel.x_range), ("y", panel.y_range)] {
        if let Some([lo, hi]) = range.filter(|[lo, hi]| !(lo < hi && lo.is_finite() && hi.is_finite())) {
            let caption = caption.clone();
            return Err(PlotError::BadRange {
                caption,
                axis,
                lo,
                hi,
            });
        }
    }
    let all = [f64::NEG_INFINITY, f64::INFINITY];
    let [x_lo, x_hi] = panel.x_range.unwrap_or(all);
    let [y_lo, y_hi] = panel.y_range.unwrap_or(all);
    for s in &mut panel.series {
        s.points.retain(|(x, y)| {
            x.is_finite() && y.is_finite() && (x_lo..=x_hi).contains(x) && (y_lo..=y_hi).contains(y)
        });
    }
    let mut xs = panel.series.iter().flat_map(|s| &s.points).map(|p| p.0);
    if xs.clone().next().is_none() {
        let caption = caption.clone();
        return Err(PlotError::NoFiniteSeries { caption });
    }
    if let Some(x) = xs.find(|&x| panel.log_x && x <= 0.0) {
        let caption = caption.clone();
        return Err(PlotError::LogAxisAtOrBelowZero { caption, x });
    }
    Ok(panel)
}

/// Renders the figure into `svg`, complete once `present()` returns.
fn render(svg: &mut String, heading: &str, panels: &[XyPanel]) -> Result<(), PlotError> {
    let height = (230 * panels.len() as u32).max(500);
    let root = SVGBackend::with_string(svg, (900, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.titled(heading, (FONT, 26))?.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let (lo, hi) = match panel.x_range {
            Some([lo, hi]) => (lo, hi),
            None => bounds(panel, |p| p.0),
        };
        if panel.log_x {
            // Widened a hair so that decades at the ends get their ticks.
            let pad = if hi > lo { 1.0 + 1e-9 } else { 2.0 };
            draw_panel(area, panel, (lo / pad..hi * pad).log_scale())?;
        } else {
            let pad = if hi > lo { 0.0 } else { 1.0 };
            draw_panel(area, panel, lo - pad..hi + pad)?;
        }
    }
    root.present()?;
    Ok(())
}

/// Draws one panel over the x range `x`: grid, axis descriptions, each
/// series and, for several series, a legend.
fn draw_panel<X>(area: &DrawingArea<SVGBackend, Shift>, panel: &XyPanel, x: X) -> Result<(), PlotError>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    let (lo, hi) = match panel.y_range {
        Some([lo, hi]) => (lo, hi),
        None => {
            let (lo, hi) = bounds(panel, |p| p.1);
            let pad = if hi > lo { 0.08 * (hi - lo) } else { 1.0 };
            (lo - pad, hi + pad)
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.caption, (FONT, 19))
        .margin(6)
        .margin_right(20)
        .x_label_area_size(34)
        .y_label_area_size(64)
        .build_cartesian_2d(x, lo..hi)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_desc(&panel.x_desc)
        .y_desc(&panel.y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16));
    if panel.log_x {
        mesh.x_label_formatter(&log_tick);
    }
    mesh.draw()?;
    for (i, s) in panel.series.iter().enumerate() {
        let [_, r, g, b] = PALETTE[i % PALETTE.len()].to_be_bytes();
        let style = RGBColor(r, g, b).stroke_width(2);
        let anno = if s.markers {
            let dot = style.filled();
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, dot)))?
                .legend(move |(x, y)| Circle::new((x + 11, y), 3, dot))
        } else if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 7, 4, style))?
                .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 22, y)], 7, 4, style))
        } else {
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))?
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style))
        };
        anno.label(&s.name);
    }
    if panel.series.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, 15))
            .draw()?;
    }
    Ok(())
}

/// Smallest and largest `coord` of the points of `panel`.
fn bounds(panel: &XyPanel, coord: fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let values = panel.series.iter().flat_map(|s| &s.points).map(coord);
    values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// A tick label of the positive `v` on a log axis: four significant digits
/// at most, without binary noise such as 0.30000000000000004.
fn log_tick(v: &f64) -> String {
    let scale = 10f64.powi(3 - v.log10().floor() as i32);
    format!("{}", (v * scale).round() / scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` rows 10 ms apart of sinusoids of a few degrees, mm and V.
    fn synthetic_log(n: usize) -> RunLog {
        let row = |i: usize| {
            let t = i as f64 * 0.01;
            let s = |a: f64, w: f64| a * (w * t).sin();
            LogRow {
                time_s: t,
                joint_angles_rad: vec![s(0.5, 1.0), s(0.3, 2.0), s(-0.4, 3.0)],
                reference_rad: vec![s(0.5, 1.1), s(0.3, 2.1), s(-0.4, 3.1)],
                joint_velocities_rad_s: vec![0.0; 3],
                deflections_m: vec![s(2e-3, 20.0), s(1e-3, 25.0), s(3e-3, 30.0), s(5e-4, 35.0)],
                tip_vibration_m: [s(4e-3, 20.0), s(1e-3, 30.0)],
                voltages_v: vec![s(5.0, 4.0), s(-3.0, 5.0), s(2.0, 6.0)],
                tip_accelerations_m_s2: vec![0.0; 4],
            }
        };
        RunLog {
            controller: "pd".into(),
            rows: (0..n).map(row).collect(),
            sensed_links: vec![2, 3],
            ..RunLog::default()
        }
    }

    #[test]
    fn plots_drawn_and_labelled() {
        let figures = run_plots(&synthetic_log(500), "PD & co <test>").unwrap();
        let names: Vec<&str> = figures.iter().map(|(name, _)| *name).collect();
        assert_eq!(names, ["joints.svg", "deflections.svg", "voltages.svg"]);
        let labels = [
            "deg|time (s)|base joint θ1|shoulder|elbow joint θ3|desired|actual",
            "mm|link 2|link 3|δ2 y (vertical plane)|δ3 z (out of plane)|vibration",
            "voltage (V)|base|shoulder|elbow amplifier",
        ];
        // Curves per file, and how many of them are solid: one polyline of
        // all 500 points each, where dashed curves and legend samples are short.
        let curves = [(6, 3), (6, 6), (3, 3)];
        for (((name, svg), labels), (curves, solid)) in figures.iter().zip(labels).zip(curves) {
            let check = |ok: bool, what: &str| assert!(ok, "{name}: {what}");
            check(svg.starts_with("<svg") || svg.starts_with("<?xml"), "start");
            check(svg.trim_end().ends_with("</svg>"), "end");
            check(svg.contains("PD &amp; co &lt;test&gt;"), "title");
            labels
                .split('|')
                .for_each(|label| check(svg.contains(label), label));
            let lines = polylines(svg);
            check(lines.len() >= curves, "polylines");
            check(
                lines.iter().filter(|p| p.matches(',').count() >= 500).count() >= solid,
                "solid curves",
            );
        }
    }

    #[test]
    fn empty_log_is_an_error() {
        let err = run_plots(&RunLog::default(), "empty").unwrap_err();
        assert!(err.to_string().contains("no rows"), "{err}");
    }

    /// A panel of `curves` named a, b, c, … against "x (unit)", the second dashed.
    fn panel(caption: &str, log_x: bool, curves: Vec<Vec<(f64, f64)>>) -> XyPanel {
        let series = curves.into_iter().zip(["a", "b", "c"]).enumerate();
        let series = series.map(|(i, (points, name))| (name.into(), points, i == 1));
        let series = series.map(|(name, points, dashed)| XySeries {
            name,
            points,
            dashed,
            markers: false,
        });
        let (caption, x_desc, y_desc) = (caption.into(), "x (unit)".into(), "y (unit)".into());
        XyPanel {
            caption,
            x_desc,
            y_desc,
            log_x,
            x_range: None,
            y_range: None,
            series: series.collect(),
        }
    }

    /// Polylines of `svg`, each as its text up to the closing `/>`.
    fn polylines(svg: &str) -> Vec<&str> {
        svg.split("<polyline")
            .skip(1)
            .map(|p| p.split("/>").next().unwrap())
            .collect()
    }

    #[test]
    fn xy_figure_with_log_and_linear_panels() {
        // |H| in dB of a 5 Hz second-order system with damping ζ, over 0.1–100 Hz.
        let point = |i: i32, zeta: f64| {
            let r = 10f64.powf(i as f64 / 100.0 - 1.0) / 5.0;
            (
                5.0 * r,
                -10.0 * ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).log10(),
            )
        };
        let bode = |zeta| (0..=300).map(|i| point(i, zeta)).collect();
        let line = |a: f64| (0..50).map(|i| (i as f64, a * i as f64)).collect::<Vec<_>>();
        let mut gap = line(3.0);
        gap[7].1 = f64::NAN;
        let panels = [
            panel("Bode magnitude", true, vec![bode(0.1), bode(0.5)]),
            panel("three lines", false, vec![line(1.0), line(2.0), gap]),
        ];
        let svg = xy_figure("Bode & lines", &panels).unwrap();
        assert!(svg.trim_end().ends_with("</svg>"));
        let labels = "Bode &amp; lines|Bode magnitude|three lines|\na\n|\nb\n|\nc\n|x (unit)|>\n0.1\n<";
        labels.split('|').for_each(|l| assert!(svg.contains(l), "{l}"));
        assert!(!svg.contains("NaN"), "non-finite points skipped");
        assert!(!svg.contains("0000000"), "clean tick labels");
        // One polyline per solid curve, short ones for the dashed and legend samples.
        let lines = polylines(&svg);
        let long = |n: usize| lines.iter().filter(|p| p.matches(',').count() >= n).count();
        assert_eq!((long(301), long(48)), (1, 3));
    }

    /// Set ranges are the axes' spans whatever the points': the ticks reach
    /// their ends (-40 and 140 for points in 0-100, 0 and 300 for points
    /// in 10-20), and points outside are left out.
    #[test]
    fn set_ranges_span_the_axes() {
        let line: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64, 10.0 + i as f64 / 10.0)).collect();
        let mut outside = line.clone();
        outside.push((500.0, 15.0));
        outside.push((50.0, 1000.0));
        let ranged = XyPanel {
            x_range: Some([-40.0, 140.0]),
            y_range: Some([0.0, 300.0]),
            ..panel("ranged", false, vec![outside])
        };
        let svg = xy_figure("ranges", &[ranged]).unwrap();
        let numbers: Vec<f64> = svg
            .split("<text")
            .filter_map(|t| t.split('>').nth(1)?.split('<').next()?.trim().parse().ok())
            .collect();
        for tick in [-40.0, 140.0, 0.0, 300.0] {
            assert!(numbers.contains(&tick), "{tick} in {numbers:?}");
        }
        assert!(numbers.iter().all(|v| (-40.0..=300.0).contains(v)), "{numbers:?}");
        let lines = polylines(&svg);
        assert_eq!(lines.iter().filter(|p| p.matches(',').count() == 101).count(), 1);
    }

    #[test]
    fn bad_panels_are_errors_naming_them() {
        let points = vec![(0.0, 1.0), (1.0, 2.0)];
        let fine = || panel("fine", false, vec![points.clone(), vec![]]);
        xy_figure("fine", &[fine()]).unwrap();
        let bad = [
            panel("log axis at zero", true, vec![points.clone()]),
            panel("no finite points", false, vec![vec![(f64::NAN, 1.0)]]),
            panel("no series", false, vec![]),
            XyPanel {
                x_range: Some([1.0, 1.0]),
                ..panel("empty x range", false, vec![points.clone()])
            },
            XyPanel {
                y_range: Some([0.0, f64::NAN]),
                ..panel("y range not finite", false, vec![points.clone()])
            },
            XyPanel {
                x_range: Some([5.0, 6.0]),
                ..panel("no point in the x range", false, vec![points.clone()])
            },
        ];
        for bad in bad {
            let err = xy_figure("bad", &[fine(), bad.clone()]).unwrap_err();
            assert!(err.to_string().contains(&bad.caption), "{err}");
        }
    }
}
