//! SVG figures of geometry in a plane, where a unit on x must be a unit on
//! y — a circle fit in the Nyquist plane, a structure's mode shape: panels
//! with equal axes, in rows, each with its legend beside it.

use super::FONT;
use crate::error::PlotError;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Grey, for what a panel shows for reference (an undeformed structure).
pub const GREY: u32 = 0x9a9a9a;

/// How a [`PlaneSeries`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaneStyle {
    /// A line through the points.
    Line,
    /// A dashed line through the points.
    Dashed,
    /// A filled dot of this radius (px) at each point.
    Markers(u32),
    /// An open ring of this radius (px) at each point.
    Rings(u32),
}

/// One curve or set of markers of a [`PlanePanel`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneSeries {
    /// The legend's entry; empty: none (several series may share one look
    /// and one entry).
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: PlaneStyle,
    /// 0xRRGGBB: [`super::PALETTE`]'s or [`GREY`].
    pub colour: u32,
}

/// A panel with equal axes: caption, axis descriptions (with units), the
/// series, and the region it must show (`None`: the points').
#[derive(Debug, Clone, PartialEq)]
pub struct PlanePanel {
    pub caption: String,
    pub x_desc: String,
    pub y_desc: String,
    pub series: Vec<PlaneSeries>,
    /// [[x lo, x hi], [y lo, y hi]] to show at least: several panels that
    /// are compared can share it.
    pub bounds: Option<[[f64; 2]; 2]>,
}

/// A row of panels under an optional title (empty: none).
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneRow {
    pub title: String,
    pub panels: Vec<PlanePanel>,
}

/// Pixels: the label areas and margins around a plot, a legend's width
/// and line, and the tallest and flattest plot of a row.
const Y_LABELS: u32 = 70;
const X_LABELS: u32 = 40;
const MARGIN: u32 = 8;
const LEGEND_WIDTH: u32 = 200;
const LEGEND_LINE: i32 = 20;
const TITLE_HEIGHT: u32 = 30;
const CAPTION_HEIGHT: u32 = 28;
const NOTE_LINE: u32 = 20;
const PLOT_HEIGHT: [f64; 2] = [160.0, 460.0];

/// A figure of `rows` under `heading`, `notes` as lines of text at its
/// foot (SVG; a panel of each row is `panel_width` px wide, with the
/// legend of its named series on its right). Each panel's axes are equal:
/// the region it shows is its points' (or its `bounds`), padded by 6 %,
/// widened along one axis to the plot's aspect; a row's plot height follows
/// its tallest panel's region, within 160-460 px. Non-finite points are
/// left out; a panel without finite points (and no bounds), or a row
/// without panels, is an error naming it.
pub fn plane_figure(
    heading: &str,
    rows: &[PlaneRow],
    panel_width: u32,
    notes: &[String],
) -> Result<String, PlotError> {
    let regions = rows
        .iter()
        .map(|row| {
            if row.panels.is_empty() {
                let title = row.title.clone();
                return Err(PlotError::EmptyRow { title });
            }
            row.panels.iter().map(region).collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut svg = String::new();
    render(&mut svg, heading, rows, &regions, panel_width, notes)?;
    Ok(svg)
}

/// The region [[x lo, x hi], [y lo, y hi]] a panel shows before it is
/// widened to its plot's aspect: its bounds and finite points, padded.
pub(super) fn region(panel: &PlanePanel) -> Result<[[f64; 2]; 2], PlotError> {
    let mut r = panel.bounds.unwrap_or([[f64::INFINITY, f64::NEG_INFINITY]; 2]);
    for (x, y) in panel.series.iter().flat_map(|s| &s.points) {
        if x.is_finite() && y.is_finite() {
            r = [
                [r[0][0].min(*x), r[0][1].max(*x)],
                [r[1][0].min(*y), r[1][1].max(*y)],
            ];
        }
    }
    if !r.iter().flatten().all(|v| v.is_finite()) {
        let caption = panel.caption.clone();
        return Err(PlotError::NoFinitePoints { caption });
    }
    let size = (r[0][1] - r[0][0]).max(r[1][1] - r[1][0]);
    let pad = if size > 0.0 { 0.06 * size } else { 1.0 };
    Ok(r.map(|[lo, hi]| [lo - pad, hi + pad]))
}

/// The plot's width in px of a panel `panel_width` wide.
fn plot_width(panel: &PlanePanel, panel_width: u32) -> u32 {
    let legend = if panel.series.iter().any(|s| !s.name.is_empty()) {
        LEGEND_WIDTH
    } else {
        0
    };
    panel_width.saturating_sub(Y_LABELS + 3 * MARGIN + legend).max(50)
}

/// Renders the figure into `svg`, complete once `present()` returns.
fn render(
    svg: &mut String,
    heading: &str,
    rows: &[PlaneRow],
    regions: &[Vec<[[f64; 2]; 2]>],
    panel_width: u32,
    notes: &[String],
) -> Result<(), PlotError> {
    let columns = rows.iter().map(|r| r.panels.len()).max().unwrap_or(1) as u32;
    let width = panel_width * columns;
    let heights: Vec<u32> = rows
        .iter()
        .zip(regions)
        .map(|(row, regions)| {
            let aspect = row
                .panels
                .iter()
                .zip(regions)
                .map(|(p, [x, y])| plot_width(p, panel_width) as f64 * (y[1] - y[0]) / (x[1] - x[0]))
                .fold(0.0, f64::max);
            let title = if row.title.is_empty() { 0 } else { TITLE_HEIGHT };
            aspect.clamp(PLOT_HEIGHT[0], PLOT_HEIGHT[1]) as u32
                + X_LABELS
                + 2 * MARGIN
                + CAPTION_HEIGHT
                + title
        })
        .collect();
    let foot = NOTE_LINE * notes.len() as u32 + if notes.is_empty() { 0 } else { MARGIN };
    let height = heights.iter().sum::<u32>() + 40 + foot;
    let root = SVGBackend::with_string(svg, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(heading, (FONT, 24))?;
    let (_, body_height) = body.dim_in_pixel();
    let (body, foot_area) = body.split_vertically(body_height.saturating_sub(foot));
    for (k, note) in notes.iter().enumerate() {
        let y = (NOTE_LINE * k as u32) as i32 + 2;
        foot_area.draw(&Text::new(note.as_str(), (12, y), (FONT, 15)))?;
    }
    let mut breaks = Vec::new();
    let mut top = 0;
    for h in &heights[..heights.len().saturating_sub(1)] {
        top += *h as i32;
        breaks.push(top);
    }
    let row_areas = body.split_by_breakpoints::<i32, i32, _, _>([], breaks);
    for ((area, row), regions) in row_areas.iter().zip(rows).zip(regions) {
        let area = if row.title.is_empty() {
            area.clone()
        } else {
            area.titled(&row.title, (FONT, 19))?
        };
        let x_breaks: Vec<i32> = (1..columns).map(|c| (c * panel_width) as i32).collect();
        let panel_areas = area.split_by_breakpoints::<i32, i32, _, _>(x_breaks, []);
        for ((panel_area, panel), region) in panel_areas.iter().zip(&row.panels).zip(regions) {
            draw_plane_panel(panel_area, panel, *region, panel_width)?;
        }
    }
    root.present()?;
    Ok(())
}

/// `region` widened along x or y so that its aspect is that of a plot
/// `width` × `height` px: equal axes.
fn equal_axes(region: [[f64; 2]; 2], width: u32, height: u32) -> [[f64; 2]; 2] {
    let [x, y] = region;
    let scale = (width as f64 / (x[1] - x[0])).min(height as f64 / (y[1] - y[0]));
    let widen = |[lo, hi]: [f64; 2], pixels: u32| {
        let (middle, half) = ((lo + hi) / 2.0, pixels as f64 / scale / 2.0);
        [middle - half, middle + half]
    };
    [widen(x, width), widen(y, height)]
}

/// Draws one panel into `area`: caption, equal axes over `region`, the
/// series and, beside them, the legend of the named ones.
pub(super) fn draw_plane_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    panel: &PlanePanel,
    region: [[f64; 2]; 2],
    panel_width: u32,
) -> Result<(), PlotError> {
    let area = area.titled(&panel.caption, (FONT, 16))?;
    let (area_width, area_height) = area.dim_in_pixel();
    let plot_w = plot_width(panel, panel_width).min(area_width.saturating_sub(Y_LABELS + 3 * MARGIN));
    let (chart_area, legend_area) = area.split_horizontally(plot_w + Y_LABELS + 3 * MARGIN);
    let plot_h = area_height.saturating_sub(X_LABELS + 2 * MARGIN).max(20);
    let [x, y] = equal_axes(region, plot_w, plot_h);
    let x_label = |v: &f64| tick_label(*v, x[1] - x[0]);
    let y_label = |v: &f64| tick_label(*v, y[1] - y[0]);
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(MARGIN)
        .margin_right(2 * MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x[0]..x[1], y[0]..y[1])?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_desc(&panel.x_desc)
        .y_desc(&panel.y_desc)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .draw()?;
    let mut legend: Vec<(&str, PlaneStyle, RGBColor)> = Vec::new();
    for s in &panel.series {
        let [_, r, g, b] = s.colour.to_be_bytes();
        let colour = RGBColor(r, g, b);
        let points = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        draw_series(&mut chart, points, s.style, colour)?;
        if !s.name.is_empty() && !legend.iter().any(|(n, ..)| *n == s.name) {
            legend.push((&s.name, s.style, colour));
        }
    }
    for (k, (name, style, colour)) in legend.into_iter().enumerate() {
        let y = 40 + LEGEND_LINE * k as i32;
        let sample: Vec<(i32, i32)> = vec![(4, y), (30, y)];
        match style {
            PlaneStyle::Line => legend_area.draw(&PathElement::new(sample, colour.stroke_width(2)))?,
            PlaneStyle::Dashed => {
                legend_area.draw(&DashedPathElement::new(sample, 6, 4, colour.stroke_width(2)))?
            }
            PlaneStyle::Markers(r) => legend_area.draw(&Circle::new((17, y), r, colour.filled()))?,
            PlaneStyle::Rings(r) => legend_area.draw(&Circle::new((17, y), r, colour.stroke_width(2)))?,
        }
        legend_area.draw(&Text::new(name, (36, y - 8), (FONT, 14)))?;
    }
    Ok(())
}

/// A tick label of `v` on an axis spanning `span`: to a ten-thousandth of
/// the span, without trailing zeros, and 0 rather than -0 (the ticks of a
/// region centred on 0 come out a hair below it).
fn tick_label(v: f64, span: f64) -> String {
    let decimals = (4 - span.log10().floor() as i32).clamp(0, 15) as usize;
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        &text
    };
    if text == "-0" { "0".into() } else { text.into() }
}

/// One series' points in its style and colour.
fn draw_series<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    points: impl Iterator<Item = (f64, f64)> + Clone,
    style: PlaneStyle,
    colour: RGBColor,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let stroke = colour.stroke_width(2);
    match style {
        PlaneStyle::Line => {
            chart.draw_series(LineSeries::new(points, stroke))?;
        }
        PlaneStyle::Dashed => {
            chart.draw_series(DashedLineSeries::new(points, 6, 4, stroke))?;
        }
        PlaneStyle::Markers(r) => {
            chart.draw_series(points.map(|p| Circle::new(p, r, colour.filled())))?;
        }
        PlaneStyle::Rings(r) => {
            chart.draw_series(points.map(|p| Circle::new(p, r, stroke)))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::PALETTE;

    #[test]
    fn tick_labels_are_short_and_never_minus_zero() {
        assert_eq!(tick_label(-1e-17, 0.6), "0");
        assert_eq!(tick_label(0.1, 0.27), "0.1");
        assert_eq!(tick_label(-0.25, 0.6), "-0.25");
        assert_eq!(tick_label(1500.0, 4000.0), "1500");
        assert_eq!(tick_label(2.5e-6, 1e-5), "0.0000025");
    }

    /// The x and y extents, in px, of the points of an SVG polyline.
    fn extents(polyline: &str) -> [f64; 2] {
        let points = polyline
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let xy: Vec<(f64, f64)> = points
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        let span = |c: fn(&(f64, f64)) -> f64| {
            let v = xy.iter().map(c);
            v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
        };
        [span(|p| p.0), span(|p| p.1)]
    }

    /// A unit circle and 4 × 1 and 1 × 3 ellipses in panels of different
    /// shapes come out with equal axes: the circle as wide as tall, the
    /// ellipses four times as wide and three times as tall, to 2 px; a legend entry per name; bad panels are
    /// errors naming them.
    #[test]
    fn plane_panels_have_equal_axes() {
        let ring = |a: f64, b: f64| -> Vec<(f64, f64)> {
            (0..=360)
                .map(|k| (k as f64).to_radians())
                .map(|t| (a * t.cos(), b * t.sin()))
                .collect()
        };
        let panel = |caption: &str, a: f64, b: f64, name: &str| PlanePanel {
            caption: caption.into(),
            x_desc: "re".into(),
            y_desc: "im".into(),
            series: vec![
                PlaneSeries {
                    name: name.into(),
                    points: ring(a, b),
                    style: PlaneStyle::Line,
                    colour: PALETTE[0],
                },
                PlaneSeries {
                    name: "centre".into(),
                    points: vec![(0.0, 0.0), (f64::NAN, 1.0)],
                    style: PlaneStyle::Markers(4),
                    colour: GREY,
                },
            ],
            bounds: None,
        };
        let rows = [
            PlaneRow {
                title: "row one".into(),
                panels: vec![
                    panel("circle", 1.0, 1.0, "circle"),
                    panel("ellipse", 4.0, 1.0, "ellipse"),
                ],
            },
            PlaneRow {
                title: String::new(),
                panels: vec![panel("tall ellipse", 1.0, 3.0, "")],
            },
        ];
        let svg = plane_figure("Equal <axes>", &rows, 500, &["a note".into()]).unwrap();
        for label in [
            "Equal &lt;axes&gt;",
            "row one",
            "circle",
            "ellipse",
            "tall ellipse",
            "a note",
            ">\ncentre\n<",
        ] {
            assert!(svg.contains(label), "{label}");
        }
        let curves: Vec<[f64; 2]> = svg
            .split("<polyline")
            .skip(1)
            .filter(|p| p.matches(',').count() > 300)
            .map(extents)
            .collect();
        assert_eq!(curves.len(), 3);
        // To the pixel rounding of the coordinates (±1 px each end).
        assert!((curves[0][0] - curves[0][1]).abs() <= 2.0, "{curves:?}");
        assert!((curves[1][0] / 4.0 - curves[1][1]).abs() <= 2.0, "{curves:?}");
        assert!((curves[2][1] / 3.0 - curves[2][0]).abs() <= 2.0, "{curves:?}");
        assert!(!svg.contains("NaN"));
        let mut empty = panel("nothing finite", 1.0, 1.0, "");
        empty.series.truncate(0);
        let bad = [PlaneRow {
            title: "bad".into(),
            panels: vec![empty],
        }];
        let err = plane_figure("bad", &bad, 500, &[]).unwrap_err();
        assert!(err.to_string().contains("nothing finite"), "{err}");
    }
}
