//! The figures of `identify modal` a person looks at to judge the modes:
//! the circle fit of each band in the Nyquist plane (`circle-fit.svg`, the
//! thesis' Fig 5.7) and, with `--geometry`, the mode shapes as stick
//! figures of the structure (`shapes.svg`, Figs 5.8-5.9). The stabilisation
//! diagram of LSCF and SSI is in [`super::modes`].

use super::modes::{Figure, ModeSummary};
use crate::input::read_text_limited;
use crate::plots::PALETTE;
use crate::plots::plane::{GREY, PlanePanel, PlaneRow, PlaneSeries, PlaneStyle, write_plane_figure};
use flexarm_ident::Complex64;
use flexarm_ident::data::MAX_DATA_FILE_BYTES;
use flexarm_ident::geometry::Geometry;
use flexarm_ident::modal::sdof::CircleFitDetail;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// The largest displacement drawn in `shapes.svg`, as a fraction of the
/// structure's size (the diagonal of its stations' bounding box): large
/// enough to read the nodes, small enough that the stick stays a stick.
pub(super) const SHAPE_DISPLAY_FRACTION: f64 = 0.15;

/// The geometry file `path`, checked against the data's `responses`; with
/// the responses it has no channel for (left out of `shapes.svg`).
pub(super) fn read_geometry(path: &Path, responses: &[String]) -> anyhow::Result<(Geometry, Vec<String>)> {
    let name = path.display().to_string();
    let text = read_text_limited(path, MAX_DATA_FILE_BYTES, "geometry file")?;
    let geometry = Geometry::from_csv_str(&name, &text)?;
    let missing = geometry.match_responses(&name, responses)?;
    let missing = missing.into_iter().map(String::from).collect();
    Ok((geometry, missing))
}

/// One band's circle fit and what it was fitted to, for [`write_circle_plot`].
pub(super) struct BandCircle {
    pub(super) band_hz: [f64; 2],
    /// The response whose FRF it is (the band's strongest).
    pub(super) response: String,
    pub(super) detail: CircleFitDetail,
}

/// `circle-fit.svg` in `dir`: a panel per band with equal axes, the
/// strongest response's mobility in the band (the lines fitted and the
/// others), the fitted circle, the radii to the natural-frequency and the
/// half-power points and those points; the frequency and damping in the
/// caption.
pub(super) fn write_circle_plot(dir: &Path, name: &str, bands: &[BandCircle]) -> anyhow::Result<PathBuf> {
    let point = |y: &Complex64| (y.re, y.im);
    let series = |name: &str, points: Vec<(f64, f64)>, style, colour| PlaneSeries {
        name: name.into(),
        points,
        style,
        colour,
    };
    let panels: Vec<PlanePanel> = bands
        .iter()
        .map(|b| {
            let d = &b.detail;
            let centre = Complex64::new(d.circle.centre_re, d.circle.centre_im);
            let circle = (0..=360)
                .map(|k| point(&(centre + Complex64::from_polar(d.circle.radius, TAU * k as f64 / 360.0))))
                .collect();
            let (others, fitted): (Vec<_>, Vec<_>) = d
                .band_lines
                .iter()
                .enumerate()
                .partition(|(k, _)| !d.fitted.contains(k));
            let points =
                |lines: Vec<(usize, &(f64, Complex64))>| lines.iter().map(|(_, (_, y))| point(y)).collect();
            let [below, above] = d.half_power;
            let radii = [d.natural, below, above].map(|(_, p)| {
                series(
                    "radii to them",
                    vec![point(&centre), point(&p)],
                    PlaneStyle::Dashed,
                    GREY,
                )
            });
            let mut all = vec![
                series(
                    "other lines in the band",
                    points(others),
                    PlaneStyle::Rings(3),
                    GREY,
                ),
                series("lines fitted", points(fitted), PlaneStyle::Markers(3), PALETTE[0]),
                series("fitted circle", circle, PlaneStyle::Line, PALETTE[1]),
            ];
            all.extend(radii);
            all.push(series(
                &format!("ω_r {:.3} Hz", d.natural.0),
                vec![point(&d.natural.1)],
                PlaneStyle::Markers(6),
                PALETTE[2],
            ));
            all.push(series(
                &format!("half power {:.2}, {:.2} Hz", below.0, above.0),
                vec![point(&below.1), point(&above.1)],
                PlaneStyle::Markers(6),
                PALETTE[3],
            ));
            PlanePanel {
                caption: format!(
                    "{}-{} Hz, {}: {:.4} Hz, ζ = {:.3} %",
                    b.band_hz[0],
                    b.band_hz[1],
                    b.response,
                    d.estimate.frequency_hz,
                    100.0 * d.estimate.damping_ratio
                ),
                x_desc: "Re Y ((m/s)/N)".into(),
                y_desc: "Im Y ((m/s)/N)".into(),
                series: all,
                bounds: None,
            }
        })
        .collect();
    // Three bands to a row.
    let rows: Vec<PlaneRow> = panels
        .chunks(3)
        .map(|panels| PlaneRow {
            title: String::new(),
            panels: panels.to_vec(),
        })
        .collect();
    let notes = ["the mobility Y = jω α of the band's strongest response (an FRF of another kind converted); \
                  the circle fitted to the lines above half the peak (Kåsa), ω_r and ζ from their angles about its centre"
        .to_string()];
    write_plane_figure(
        &dir.join("circle-fit.svg"),
        &format!("Circle fit of {name}"),
        &rows,
        620,
        &notes,
    )
}

/// The projections of `shapes.svg`: name, axis indices (horizontal, vertical).
const PROJECTIONS: [(&str, [usize; 2]); 2] = [("side (x-z)", [0, 2]), ("top (x-y)", [0, 1])];

/// Each line's stations displaced by `scale` × the real part of `mode`'s
/// shape ([`Geometry::displaced`]).
fn displaced(geometry: &Geometry, mode: &ModeSummary, scale: f64) -> Vec<Vec<[f64; 3]>> {
    geometry.displaced(scale, |response| mode.shape_of(response).map(|v| v.re))
}

/// The scale that draws `mode`'s largest station displacement at
/// [`SHAPE_DISPLAY_FRACTION`] of the structure's size (1 m for a structure
/// of one point); 0 where the mode moves no station.
fn shape_scale(geometry: &Geometry, mode: &ModeSummary) -> f64 {
    let size = Some(geometry.size_m()).filter(|s| *s > 0.0).unwrap_or(1.0);
    let largest = displaced(geometry, mode, 1.0)
        .iter()
        .zip(&geometry.lines)
        .flat_map(|(moved, line)| moved.iter().zip(&line.stations))
        .map(|(m, s)| {
            (0..3)
                .map(|i| (m[i] - s.position_m[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    if largest > 0.0 {
        SHAPE_DISPLAY_FRACTION * size / largest
    } else {
        0.0
    }
}

/// `shapes.svg` in `dir`: a row per mode (frequency, damping and the
/// scale in its title), with the side (x-z) and top (x-y) projections of
/// the undeformed structure (grey, dashed) and the displaced one with its
/// stations; every mode's projection over the same region. `left_out`: the
/// responses without geometry, said in a note.
pub(super) fn write_shapes_plot(
    dir: &Path,
    name: &str,
    geometry: &Geometry,
    modes: &[ModeSummary],
    left_out: &[String],
) -> anyhow::Result<PathBuf> {
    let undeformed: Vec<Vec<[f64; 3]>> = geometry
        .lines
        .iter()
        .map(|l| l.stations.iter().map(|s| s.position_m).collect())
        .collect();
    let moved: Vec<(f64, Vec<Vec<[f64; 3]>>)> = modes
        .iter()
        .map(|m| {
            let scale = shape_scale(geometry, m);
            (scale, displaced(geometry, m, scale))
        })
        .collect();
    // Each projection's region over every mode, so that the rows compare.
    let bounds = PROJECTIONS.map(|(_, [h, v])| {
        let all = moved
            .iter()
            .flat_map(|(_, lines)| lines)
            .chain(&undeformed)
            .flatten();
        all.fold([[f64::INFINITY, f64::NEG_INFINITY]; 2], |[x, y], p| {
            [[x[0].min(p[h]), x[1].max(p[h])], [y[0].min(p[v]), y[1].max(p[v])]]
        })
    });
    let project =
        |points: &[[f64; 3]], [h, v]: [usize; 2]| points.iter().map(|p| (p[h], p[v])).collect::<Vec<_>>();
    let rows = modes
        .iter()
        .zip(&moved)
        .enumerate()
        .map(|(i, (mode, (scale, lines)))| {
            let panels = PROJECTIONS
                .iter()
                .zip(bounds)
                .map(|((projection, axes), bounds)| {
                    let mut series = Vec::new();
                    for (before, after) in undeformed.iter().zip(lines) {
                        let style = |name: &str, points, style, colour| PlaneSeries {
                            name: name.into(),
                            points,
                            style,
                            colour,
                        };
                        series.extend([
                            style("undeformed", project(before, *axes), PlaneStyle::Dashed, GREY),
                            style("", project(before, *axes), PlaneStyle::Markers(3), GREY),
                            style("mode shape", project(after, *axes), PlaneStyle::Line, PALETTE[0]),
                            style(
                                "stations",
                                project(after, *axes),
                                PlaneStyle::Markers(4),
                                PALETTE[0],
                            ),
                        ]);
                    }
                    let axis = |a: usize| ["x (m)", "y (m)", "z (m)"][a].to_string();
                    PlanePanel {
                        caption: (*projection).into(),
                        x_desc: axis(axes[0]),
                        y_desc: axis(axes[1]),
                        series,
                        bounds: Some(bounds),
                    }
                })
                .collect();
            PlaneRow {
                title: format!(
                    "mode {}: {:.4} Hz, ζ = {:.3} % (displacement = {:.4} m × shape)",
                    i + 1,
                    mode.frequency_hz,
                    100.0 * mode.damping_ratio,
                    scale
                ),
                panels,
            }
        })
        .collect::<Vec<_>>();
    let mut notes = vec![format!(
        "the real part of each shape over its strongest response (+1), signs kept, along each channel's direction; \
         the largest displacement drawn at {:.0} % of the structure's {:.3} m",
        100.0 * SHAPE_DISPLAY_FRACTION,
        geometry.size_m()
    )];
    if !left_out.is_empty() {
        notes.push(format!("not drawn (no geometry): {}", left_out.join(", ")));
    }
    write_plane_figure(
        &dir.join("shapes.svg"),
        &format!("Mode shapes of {name}"),
        &rows,
        720,
        &notes,
    )
}

/// With a `geometry` (and the responses it leaves out), adds shapes.svg
/// to the `figures` of the `modes` from the file `name`; the note to print
/// of the responses left out, if any.
pub(super) fn shapes_figure<'a>(
    figures: &mut Vec<Figure<'a>>,
    geometry: Option<&'a (Geometry, Vec<String>)>,
    name: &'a str,
    modes: &'a [ModeSummary],
) -> Option<String> {
    let (geometry, left_out) = geometry?;
    figures.push(Box::new(move |dir: &Path| {
        write_shapes_plot(dir, name, geometry, modes, left_out)
    }));
    (!left_out.is_empty()).then(|| {
        format!(
            "shapes.svg leaves out the responses without geometry: {}",
            left_out.join(", ")
        )
    })
}
