//! The figures of `flexarm-report` written into a command's output folder:
//! each SVG via a temporary file renamed once complete
//! ([`write_via_temporary`]), so that an interrupted command never leaves
//! a figure that looks whole; a figure that cannot be drawn is an error
//! naming its file, and then nothing is written.

use crate::output::write_via_temporary;
use anyhow::Context;
use flexarm_report::PlotError;
use flexarm_report::plots;
use flexarm_sim::sim::RunLog;
use std::path::{Path, PathBuf};

pub use flexarm_report::plots::{PALETTE, XyPanel, XySeries};

/// Equal-axes figures ([`flexarm_report::plots::plane`]) written to files.
pub mod plane {
    use std::path::{Path, PathBuf};

    pub use flexarm_report::plots::plane::{GREY, PlanePanel, PlaneRow, PlaneSeries, PlaneStyle};

    /// [`flexarm_report::plots::plane::plane_figure`] written to `path`; returns `path`.
    pub fn write_plane_figure(
        path: &Path,
        heading: &str,
        rows: &[PlaneRow],
        panel_width: u32,
        notes: &[String],
    ) -> anyhow::Result<PathBuf> {
        let svg = flexarm_report::plots::plane::plane_figure(heading, rows, panel_width, notes);
        super::write_svg(path, svg)
    }
}

/// [`plots::run_plots`] written into `dir` (`joints.svg`, `deflections.svg`,
/// `voltages.svg`); their paths in that order. An empty log is an error.
pub fn write_run_plots(log: &RunLog, dir: &Path, title: &str) -> anyhow::Result<Vec<PathBuf>> {
    let figures = plots::run_plots(log, title)?;
    figures
        .into_iter()
        .map(|(file, svg)| write_svg(&dir.join(file), Ok(svg)))
        .collect()
}

/// [`plots::xy_figure`] written to `path`; returns `path`.
pub fn write_xy_figure(path: &Path, heading: &str, panels: &[XyPanel]) -> anyhow::Result<PathBuf> {
    write_svg(path, plots::xy_figure(heading, panels))
}

/// [`plots::xy_above_plane_figure`] written to `path`; returns `path`.
pub fn write_xy_above_plane_figure(
    path: &Path,
    heading: &str,
    top: &XyPanel,
    row: &[plane::PlanePanel],
    panel_width: u32,
) -> anyhow::Result<PathBuf> {
    write_svg(path, plots::xy_above_plane_figure(heading, top, row, panel_width))
}

/// Writes the drawn `svg` to `path`, or names `path` in the drawing's error.
pub fn write_svg(path: &Path, svg: Result<String, PlotError>) -> anyhow::Result<PathBuf> {
    let svg = svg.with_context(|| format!("writing plot {}", path.display()))?;
    write_via_temporary(path, |tmp| Ok(std::fs::write(tmp, svg)?))?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    /// A fresh, empty directory for one test.
    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("flexarm-plots-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn line_panel(caption: &str, points: Vec<(f64, f64)>) -> XyPanel {
        XyPanel {
            caption: caption.into(),
            x_desc: "x (unit)".into(),
            y_desc: "y (unit)".into(),
            log_x: false,
            x_range: None,
            y_range: None,
            series: vec![XySeries {
                name: "a".into(),
                points,
                dashed: false,
                markers: false,
            }],
        }
    }

    /// The file holds the drawn figure, whole, and no temporary file is left.
    #[test]
    fn a_figure_is_written_whole() {
        let dir = temp_dir("ok");
        let panels = [line_panel("line", vec![(0.0, 1.0), (1.0, 2.0)])];
        let path = write_xy_figure(&dir.join("xy.svg"), "heading", &panels).unwrap();
        assert_eq!(path, dir.join("xy.svg"));
        let drawn = plots::xy_figure("heading", &panels).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), drawn);
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1, "no .tmp file");
        fs::remove_dir_all(&dir).unwrap();
    }

    /// An empty log, a bad panel or a missing folder: an error (naming the
    /// file where there is one) and nothing written.
    #[test]
    fn failures_name_the_file_and_leave_nothing() {
        let dir = temp_dir("fail");
        let err = write_run_plots(&RunLog::default(), &dir, "empty").unwrap_err();
        assert!(err.to_string().contains("no rows"), "{err:#}");
        let bad = [line_panel("nothing finite", vec![(f64::NAN, 1.0)])];
        let err = write_xy_figure(&dir.join("bad.svg"), "bad", &bad).unwrap_err();
        assert!(format!("{err:#}").contains("bad.svg"), "{err:#}");
        assert!(format!("{err:#}").contains("nothing finite"), "{err:#}");
        let fine = [line_panel("line", vec![(0.0, 1.0), (1.0, 2.0)])];
        let err = write_xy_figure(&dir.join("missing").join("xy.svg"), "x", &fine).unwrap_err();
        assert!(format!("{err:#}").contains("xy.svg"), "{err:#}");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        fs::remove_dir_all(&dir).unwrap();
    }
}
