//! The modal map: how the dominant modes move over the workspace
//! (Figures 5.10-5.12) — the first and second mode in each plane at every
//! point of a shoulder × elbow grid, as CSV and as a figure of frequency
//! against the elbow angle, one curve per shoulder angle.

use crate::error::{PlotError, ReportError};
use crate::plots::{self, XyPanel, XySeries};
use flexarm_model::linearize::LinearizeOptions;
use flexarm_model::modal::{self, MapPoint, Plane};
use flexarm_model::model::Model;
use std::fmt::Write as _;
use thiserror::Error;

/// Most angles on one axis of a grid.
pub const MAX_GRID_ANGLES: usize = 2000;

/// The dominant four: first and second mode in each plane (§5.1.3).
pub const DOMINANT: [(Plane, usize, &str); 4] = [
    (Plane::InPlane, 0, "first in-plane (vertical)"),
    (Plane::InPlane, 1, "second in-plane (vertical)"),
    (Plane::OutOfPlane, 0, "first out-of-plane (horizontal)"),
    (Plane::OutOfPlane, 1, "second out-of-plane (horizontal)"),
];

/// Why a text is not an angle grid; the message quotes the text.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GridError {
    #[error("{text:?}: expected FROM:TO:STEP in degrees")]
    Syntax { text: String },
    #[error("{text:?}: need FROM <= TO and a positive STEP")]
    Order { text: String },
    #[error("{text:?}: {points} points is too many")]
    TooMany { text: String, points: usize },
}

/// `FROM:TO:STEP` in degrees, inclusive of TO when it falls on the grid,
/// at most [`MAX_GRID_ANGLES`] angles.
pub fn parse_grid(text: &str) -> Result<Vec<f64>, GridError> {
    let parts: Result<Vec<f64>, _> = text.split(':').map(|p| p.trim().parse::<f64>()).collect();
    let syntax = || GridError::Syntax { text: text.into() };
    let [from, to, step] = parts.map_err(|_| syntax())?[..] else {
        return Err(syntax());
    };
    if !(step > 0.0 && from <= to && [from, to, step].iter().all(|v| v.is_finite())) {
        return Err(GridError::Order { text: text.into() });
    }
    let points = (((to - from) / step + 1e-9).floor() as usize).saturating_add(1);
    if points > MAX_GRID_ANGLES {
        let text = text.into();
        return Err(GridError::TooMany { text, points });
    }
    Ok((0..points).map(|i| from + i as f64 * step).collect())
}

/// The modes at every point of a shoulder × elbow grid (degrees), shoulder-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalMap {
    pub shoulder_deg: Vec<f64>,
    pub elbow_deg: Vec<f64>,
    /// Whether the joints were held (the joint-locked modes).
    pub joints_locked: bool,
    /// `shoulder_deg.len() × elbow_deg.len()` points, shoulder-major.
    pub points: Vec<MapPoint>,
}

impl ModalMap {
    /// Linearises `model` under `options` at every grid point and takes its
    /// modes there ([`modal::modal_map`], on all cores), calling
    /// `progress(done, total)` as points finish.
    pub fn compute(
        model: &Model,
        shoulder_deg: Vec<f64>,
        elbow_deg: Vec<f64>,
        options: LinearizeOptions,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, ReportError> {
        let rad = |v: &[f64]| v.iter().map(|d| d.to_radians()).collect::<Vec<_>>();
        let points = modal::modal_map(model, &rad(&shoulder_deg), &rad(&elbow_deg), options, progress)?;
        Ok(ModalMap {
            shoulder_deg,
            elbow_deg,
            joints_locked: options.joints_locked,
            points,
        })
    }

    /// The CSV (`modal_map.csv`): per point its angles, then the
    /// frequencies (Hz) and damping ratios of [`DOMINANT`]; `NaN` where
    /// the point has no such mode.
    pub fn csv(&self) -> String {
        let mut csv = String::from(
            "shoulder_deg,elbow_deg,f_in1_hz,f_in2_hz,f_out1_hz,f_out2_hz,zeta_in1,zeta_in2,zeta_out1,zeta_out2\n",
        );
        for p in &self.points {
            let d = dominant(p);
            let f: Vec<String> = d
                .iter()
                .map(|(f, _)| format!("{f:.6}"))
                .chain(d.iter().map(|(_, z)| format!("{z:.6}")))
                .collect();
            let _ = writeln!(
                csv,
                "{:.4},{:.4},{}",
                p.shoulder_rad.to_degrees(),
                p.elbow_rad.to_degrees(),
                f.join(",")
            );
        }
        csv
    }

    /// The figure (`modal_map.svg`): a panel per dominant mode, its
    /// frequency against the elbow angle, a curve per shoulder angle
    /// (Figures 5.10-5.12); a point without the mode is left out.
    pub fn svg(&self) -> Result<String, PlotError> {
        let elbows = self.elbow_deg.len();
        let panels: Vec<XyPanel> = DOMINANT
            .iter()
            .enumerate()
            .map(|(k, (_, _, caption))| XyPanel {
                caption: caption.to_string(),
                x_desc: "elbow angle θ3 (deg)".into(),
                y_desc: "frequency (Hz)".into(),
                log_x: false,
                x_range: None,
                y_range: None,
                series: self
                    .shoulder_deg
                    .iter()
                    .enumerate()
                    .map(|(s, shoulder_deg)| XySeries {
                        name: format!("θ2 = {shoulder_deg}°"),
                        points: (0..elbows)
                            .map(|e| (self.elbow_deg[e], dominant(&self.points[s * elbows + e])[k].0))
                            .collect(),
                        dashed: false,
                        markers: false,
                    })
                    .collect(),
            })
            .collect();
        let kind = if self.joints_locked {
            "joint-locked"
        } else {
            "unlocked"
        };
        plots::xy_figure(&format!("Dominant {kind} modes over the workspace"), &panels)
    }
}

/// Frequency (Hz) and damping ratio of the dominant four at `point`, NaN
/// where it has no such mode.
fn dominant(point: &MapPoint) -> [(f64, f64); 4] {
    DOMINANT.map(|(plane, rank, _)| {
        point
            .modes
            .iter()
            .filter(|m| m.plane == plane)
            .nth(rank)
            .map_or((f64::NAN, f64::NAN), |m| (m.frequency_hz, m.damping_ratio))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_include_their_end_and_refuse_bad_text() {
        assert_eq!(parse_grid("-90:90:45").unwrap(), [-90.0, -45.0, 0.0, 45.0, 90.0]);
        assert_eq!(parse_grid("0:10:4").unwrap(), [0.0, 4.0, 8.0]);
        assert_eq!(parse_grid(" 5 : 5 : 1 ").unwrap(), [5.0]);
        for bad in ["0:10", "a:1:1", "0:1:1:1", ""] {
            assert!(matches!(parse_grid(bad), Err(GridError::Syntax { .. })), "{bad}");
        }
        for bad in ["10:0:1", "0:10:0", "0:10:-1", "0:inf:1", "nan:1:1"] {
            assert!(matches!(parse_grid(bad), Err(GridError::Order { .. })), "{bad}");
        }
        let Err(GridError::TooMany { points, .. }) = parse_grid("0:2000:1") else {
            panic!("2001 angles must be refused")
        };
        assert_eq!(points, 2001);
        assert_eq!(parse_grid("0:1999:1").unwrap().len(), MAX_GRID_ANGLES);
    }
}
