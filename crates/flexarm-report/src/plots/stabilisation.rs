//! The stabilisation diagram of a modal fit (LSCF's poles by model order
//! across the band, each marked by what stayed stable from the order
//! below): drawn by `flexarm identify modal`, `flexarm modal-test` and the
//! operator page's identifications alike.

use super::{XyPanel, XySeries, xy_figure};
use crate::error::PlotError;
use flexarm_ident::modal::lscf::{DiagramPole, StabilisationDiagram};

/// The stabilisation diagram of `name`'s fit by `method` as an SVG
/// document: the poles of each order at their frequency, stable in
/// frequency and damping, in frequency only, or new.
pub fn stabilisation_figure(
    diagram: &StabilisationDiagram,
    name: &str,
    method: &str,
) -> Result<String, PlotError> {
    let class = |stable: fn(&DiagramPole) -> bool, label: &str| XySeries {
        name: label.into(),
        points: diagram
            .orders
            .iter()
            .flat_map(|(order, poles)| {
                poles
                    .iter()
                    .filter(move |p| stable(p))
                    .map(move |p| (p.pole.frequency_hz, *order as f64))
            })
            .collect(),
        dashed: false,
        markers: true,
    };
    let series = vec![
        class(
            |p| p.stable_frequency && p.stable_damping,
            "stable: frequency and damping",
        ),
        class(|p| p.stable_frequency && !p.stable_damping, "stable: frequency"),
        class(|p| !p.stable_frequency, "new"),
    ]
    .into_iter()
    .filter(|s| !s.points.is_empty())
    .collect();
    let top_order = diagram.orders.iter().map(|(order, _)| *order).max().unwrap_or(1);
    xy_figure(
        &format!("Stabilisation diagram of {name}"),
        &[XyPanel {
            caption: format!("{method} poles, {}-{} Hz", diagram.band_hz[0], diagram.band_hz[1]),
            x_desc: "frequency (Hz)".into(),
            y_desc: "model order".into(),
            log_x: false,
            x_range: Some(diagram.band_hz),
            // Headroom above the highest order for the legend, which would
            // otherwise hide the top of the columns at the band's upper end.
            y_range: Some([0.0, 1.3 * top_order.max(1) as f64]),
            series,
        }],
    )
}
