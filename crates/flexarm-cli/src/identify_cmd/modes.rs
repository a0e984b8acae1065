//! What `identify modal` writes and prints, whatever the method: the modes
//! (modes.json, modes.csv, a table), the figures beside them (the
//! method's and [`super::plots`]'), and the stabilisation diagram of LSCF
//! and SSI (stabilisation.svg).

use crate::output::{write_atomically, write_json};
use crate::plots::write_svg;
use crate::run_folder::RunFolder;
use flexarm_ident::modal::lscf::StabilisationDiagram;
use flexarm_report::plots::stabilisation::stabilisation_figure as stabilisation_svg;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One mode as `identify modal --json` prints it.
#[derive(Serialize)]
pub(super) struct ModeSummary {
    band_hz: [f64; 2],
    pub(super) frequency_hz: f64,
    pub(super) damping_ratio: f64,
    pub(super) strongest_response: String,
    /// The modal constants (or residues) over the responses, divided by the
    /// strongest response's, which becomes +1 (re, im).
    shape: Vec<(String, [f64; 2])>,
}

impl ModeSummary {
    /// A mode with its `shape` over the `responses` divided by its strongest entry.
    pub(super) fn new(
        responses: &[String],
        band_hz: [f64; 2],
        frequency_hz: f64,
        damping_ratio: f64,
        shape: &[flexarm_ident::Complex64],
    ) -> Self {
        let strongest = (0..shape.len())
            .max_by(|&a, &b| shape[a].norm().total_cmp(&shape[b].norm()))
            .unwrap_or(0);
        ModeSummary {
            band_hz,
            frequency_hz,
            damping_ratio,
            strongest_response: responses[strongest].clone(),
            shape: responses
                .iter()
                .zip(shape)
                .map(|(n, a)| {
                    let v = a / shape[strongest];
                    (n.clone(), [v.re, v.im])
                })
                .collect(),
        }
    }

    /// The shape's entry (over the strongest) at `response`, if it has one.
    pub(super) fn shape_of(&self, response: &str) -> Option<flexarm_ident::Complex64> {
        let (_, [re, im]) = self.shape.iter().find(|(n, _)| n == response)?;
        Some(flexarm_ident::Complex64::new(*re, *im))
    }
}

/// A figure written beside the modes: given the run folder, it writes
/// itself there and returns its path.
pub(super) type Figure<'a> = Box<dyn FnOnce(&Path) -> anyhow::Result<PathBuf> + 'a>;

/// Where and how `identify modal` writes its modes.
pub(super) struct ModesOutput<'a> {
    pub(super) out: &'a Path,
    pub(super) responses: &'a [String],
    /// The figures to write beside the modes, in order.
    pub(super) figures: Vec<Figure<'a>>,
}

/// The figure of `diagram` (stabilisation.svg) of the modes from the file
/// `name` by `method` (its short name for the caption).
pub(super) fn stabilisation_figure<'a>(
    diagram: &'a StabilisationDiagram,
    name: &'a str,
    method: &'a str,
) -> Figure<'a> {
    Box::new(move |dir| write_stabilisation_plot(diagram, &dir.join("stabilisation.svg"), name, method))
}

impl ModesOutput<'_> {
    /// modes.json, modes.csv and the figures into a fresh run folder; the
    /// files' final paths.
    pub(super) fn write(self, modes: &[ModeSummary]) -> anyhow::Result<Vec<PathBuf>> {
        // Written only once every mode is found: a refused run leaves no folder behind.
        let folder = RunFolder::begin(self.out, "identify-modal")?;
        let mut files = Vec::new();
        for figure in self.figures {
            files.push(figure(folder.dir())?);
        }
        let json_path = folder.dir().join("modes.json");
        write_json(&json_path, &modes)?;
        let csv_path = folder.dir().join("modes.csv");
        write_atomically(&csv_path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            let mut header: Vec<String> = ["mode", "frequency_hz", "damping_ratio", "strongest_response"]
                .map(String::from)
                .to_vec();
            for name in self.responses {
                header.extend([format!("{name}_shape_re"), format!("{name}_shape_im")]);
            }
            csv.write_record(&header)?;
            for (i, m) in modes.iter().enumerate() {
                let mut row = vec![
                    (i + 1).to_string(),
                    format!("{:.9e}", m.frequency_hz),
                    format!("{:.9e}", m.damping_ratio),
                    m.strongest_response.clone(),
                ];
                row.extend(m.shape.iter().flat_map(|(_, v)| v.map(|x| format!("{x:.9e}"))));
                csv.write_record(&row)?;
            }
            csv.flush()?;
            Ok(())
        })?;
        files.extend([json_path, csv_path]);
        let written = files.iter().map(|f| folder.final_path(f)).collect();
        folder.commit()?;
        Ok(written)
    }
}

/// The table of modes and the files written.
pub(super) fn print_modes(name: &str, method: &str, modes: &[ModeSummary], written: &[PathBuf]) {
    outln!("modes of {name} by the {method}:");
    outln!(
        "{:<6}{:>14}{:>12}  {:<20}shape (real part, over the strongest)",
        "mode",
        "frequency Hz",
        "damping %",
        "strongest"
    );
    for (i, m) in modes.iter().enumerate() {
        let shape: Vec<String> = m.shape.iter().map(|(_, v)| format!("{:+.3}", v[0])).collect();
        outln!(
            "{:<6}{:>14.4}{:>12.3}  {:<20}{}",
            i + 1,
            m.frequency_hz,
            100.0 * m.damping_ratio,
            m.strongest_response,
            shape.join(" ")
        );
    }
    for path in written {
        outln!("wrote {}", path.display());
    }
}

/// Frequency against model order for every pole of the diagram: stable in
/// frequency and damping, in frequency only, and not stable; the frequency
/// axis spans the diagram's band, so that a pole at its edge is not drawn
/// on the axis line, and the order axis runs from 0 with room at the top
/// for the legend.
fn write_stabilisation_plot(
    diagram: &StabilisationDiagram,
    path: &Path,
    name: &str,
    method: &str,
) -> anyhow::Result<PathBuf> {
    write_svg(path, stabilisation_svg(diagram, name, method))
}
