//! What a modal test found, beside the plant's own held modes at that
//! configuration (`flexarm_model::arm_modal::held_modes`, from the arm's
//! linearisation: another path than the simulation and the FRFs), as the
//! JSON stored and the self-contained HTML page shown.

use super::request::{DirectionChoice, ExcitationChoice, HoldChoice, ModalTestRequest};
use flexarm_model::arm_modal::ArmMode;
use flexarm_model::modal::Plane;
use flexarm_study::modal_test::FoundMode;
use serde::Serialize;
use std::fmt::Write;

/// A stored modal test's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalTestResult {
    /// The simulated arm (the design model).
    pub plant: String,
    pub theta_deg: [f64; 3],
    pub hold: HoldChoice,
    pub excitation: ExcitationChoice,
    pub duration_s: f64,
    /// The Welch segment (s); the FRFs' lines are 1/segment apart.
    pub segment_s: f64,
    /// The band LSCF fitted (Hz).
    pub band_hz: [f64; 2],
    pub direction: DirectionChoice,
    /// The modes LSCF found stable, by ascending frequency.
    pub found: Vec<FoundRow>,
    /// The plant's held modes in the band, by ascending frequency: held as
    /// the test held them, and for a PD test also by the brakes (the low
    /// gains' joints stick in friction under a small force, so the modes
    /// found are the locked ones: Fig 5.1, the library's tests).
    pub plant_modes: Vec<PlantRow>,
}

/// A found mode and the plant's mode nearest it in frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoundRow {
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    /// Index into `plant_modes` of the nearest; `null` when the band holds none.
    pub plant_mode: Option<usize>,
    /// found / plant − 1, of the frequency and the damping ratio; `null` without a plant mode.
    pub frequency_error: Option<f64>,
    pub damping_error: Option<f64>,
}

/// One of the plant's held modes in the band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlantRow {
    /// How its joints are held.
    pub hold: HoldChoice,
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    pub plane: Plane,
    /// The FRF lines inside the mode's half-power band, 2ζf × segment. For
    /// the shaker's Hann-windowed segments, a peak of fewer than a few is
    /// widened by the window and its damping found too high (the library's
    /// tests resolve 2 % at 3 Hz, 4.8 lines, to 3 %); the hammer's blows
    /// repeat every segment, so its response is periodic in the segment and
    /// unwindowed (measured: 0.18 % at 3.2 Hz, 0.5 lines, found within 1 %).
    pub half_power_lines: f64,
    /// Index into `found` of the found mode nearest it, if that mode's
    /// nearest plant mode is this one; `null`: not found (not excited, or
    /// too close to another).
    pub found: Option<usize>,
}

/// Index of the value of `among` nearest `to` in ratio (`None` if empty).
fn nearest(to: f64, among: impl Iterator<Item = f64>) -> Option<usize> {
    among
        .enumerate()
        .min_by(|(_, a), (_, b)| (a / to - 1.0).abs().total_cmp(&(b / to - 1.0).abs()))
        .map(|(i, _)| i)
}

impl ModalTestResult {
    /// The result of `request` on `plant`: `found` matched with the modes
    /// of `truth` (each set with its hold) inside `band_hz`.
    pub fn new(
        plant: &str,
        request: &ModalTestRequest,
        segment_s: f64,
        band_hz: [f64; 2],
        found: &[FoundMode],
        truth: &[(HoldChoice, Vec<ArmMode>)],
    ) -> Self {
        let mut in_band: Vec<(HoldChoice, &ArmMode)> = truth
            .iter()
            .flat_map(|(hold, modes)| modes.iter().map(move |m| (*hold, m)))
            .filter(|(_, m)| m.frequency_hz >= band_hz[0] && m.frequency_hz <= band_hz[1])
            .collect();
        in_band.sort_by(|a, b| a.1.frequency_hz.total_cmp(&b.1.frequency_hz));
        let found_rows: Vec<FoundRow> = found
            .iter()
            .map(|f| {
                let plant_mode = nearest(f.frequency_hz, in_band.iter().map(|(_, m)| m.frequency_hz));
                let mode = plant_mode.map(|i| in_band[i].1);
                FoundRow {
                    frequency_hz: f.frequency_hz,
                    damping_ratio: f.damping_ratio,
                    plant_mode,
                    frequency_error: mode.map(|m| f.frequency_hz / m.frequency_hz - 1.0),
                    damping_error: mode.map(|m| f.damping_ratio / m.damping_ratio - 1.0),
                }
            })
            .collect();
        let plant_modes = in_band
            .iter()
            .enumerate()
            .map(|(j, &(hold, m))| PlantRow {
                hold,
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                plane: m.plane,
                half_power_lines: 2.0 * m.damping_ratio * m.frequency_hz * segment_s,
                found: nearest(m.frequency_hz, found.iter().map(|f| f.frequency_hz))
                    .filter(|&i| found_rows[i].plant_mode == Some(j)),
            })
            .collect();
        ModalTestResult {
            plant: plant.to_string(),
            theta_deg: request.at_deg,
            hold: request.hold,
            excitation: request.excitation,
            direction: request.direction,
            duration_s: request.duration_s,
            segment_s,
            band_hz,
            found: found_rows,
            plant_modes,
        }
    }

    /// The self-contained page: the settings, the found modes beside the
    /// plant's, the plant's modes not found, and `figure` (an SVG document) inline.
    pub fn html(&self, title: &str, figure: &str) -> String {
        let mut h = String::new();
        let _ = write!(
            h,
            "<!doctype html><html><head><meta charset=\"utf-8\"><title>{t}</title><style>\
             body{{font-family:sans-serif;margin:1.5em}}table{{border-collapse:collapse}}\
             td,th{{border:1px solid #bbb;padding:.2em .5em;text-align:right}}svg{{max-width:100%;height:auto}}</style></head><body>\
             <h1>{t}</h1><p>Joints held by {hold}, {excitation} at the forearm's tip along {direction}, \
             {d} s at 200 Hz, H1 of {s} s segments ({lines:.3} Hz lines), LSCF over {lo}-{hi} Hz, \
             beside the plant's own held modes (<code>held_modes</code>, from its linearisation).</p>",
            t = escape(title),
            hold = hold_name(self.hold),
            excitation = match self.excitation {
                ExcitationChoice::Random => "a random shaker",
                ExcitationChoice::Hammer => "hammer blows",
            },
            direction = match self.direction {
                DirectionChoice::Y => "y (in the arm's plane)",
                DirectionChoice::Z => "z (out of the arm's plane)",
                DirectionChoice::Yz => "y and z",
            },
            d = self.duration_s,
            s = self.segment_s,
            lines = 1.0 / self.segment_s,
            lo = self.band_hz[0],
            hi = self.band_hz[1],
        );
        h.push_str(
            "<h2>Found modes</h2><table><tr><th>found Hz</th><th>ζ %</th><th>plant Hz</th>\
             <th>ζ %</th><th>held by</th><th>plane</th><th>Δf %</th><th>Δζ %</th><th>half-power lines</th></tr>",
        );
        for f in &self.found {
            let _ = write!(
                h,
                "<tr><td>{:.4}</td><td>{:.3}</td>",
                f.frequency_hz,
                100.0 * f.damping_ratio
            );
            match (
                f.plant_mode.map(|i| &self.plant_modes[i]),
                f.frequency_error,
                f.damping_error,
            ) {
                (Some(p), Some(df), Some(dz)) => {
                    let _ = write!(
                        h,
                        "<td>{:.4}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.1}</td><td>{:.1}</td></tr>",
                        p.frequency_hz,
                        100.0 * p.damping_ratio,
                        hold_name(p.hold),
                        plane_name(p.plane),
                        100.0 * df,
                        100.0 * dz,
                        p.half_power_lines
                    );
                }
                _ => h.push_str("<td colspan=\"7\">n/a: the plant has no held mode in the band</td></tr>"),
            }
        }
        h.push_str("</table>");
        let missed: Vec<&PlantRow> = self.plant_modes.iter().filter(|p| p.found.is_none()).collect();
        if !missed.is_empty() {
            h.push_str(
                "<h2>The plant's modes not found</h2><p>Not excited, or too close to another.</p>\
                 <table><tr><th>plant Hz</th><th>ζ %</th><th>held by</th><th>plane</th></tr>",
            );
            for p in missed {
                let _ = write!(
                    h,
                    "<tr><td>{:.4}</td><td>{:.3}</td><td>{}</td><td>{}</td></tr>",
                    p.frequency_hz,
                    100.0 * p.damping_ratio,
                    hold_name(p.hold),
                    plane_name(p.plane)
                );
            }
            h.push_str("</table>");
        }
        h.push_str(
            "<p>Half-power lines: 2ζf × the segment, the FRF lines inside the plant mode's \
             half-power band. The shaker's segments are Hann-windowed: with fewer than about 5 lines \
             the window widens the peak and the damping found is too high. The hammer's blows repeat \
             every segment, so its segments need no window and resolve fewer.</p>\
             <h2>Stabilisation diagram</h2>",
        );
        // The document's <svg> element inline, as the comparison's report does.
        h.push_str(&figure[figure.find("<svg").unwrap_or(0)..]);
        h.push_str("</body></html>\n");
        h
    }
}

fn hold_name(hold: HoldChoice) -> &'static str {
    match hold {
        HoldChoice::Brakes => "the brakes",
        HoldChoice::Pd => "the low-gain PD (Fig 5.1)",
    }
}

fn plane_name(plane: Plane) -> &'static str {
    match plane {
        Plane::InPlane => "in-plane (vertical)",
        Plane::OutOfPlane => "out-of-plane (horizontal)",
    }
}

/// `text` safe inside HTML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
