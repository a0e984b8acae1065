//! `flexarm identify`: measured data to FRFs and FRFs to modes (§5.1.2),
//! over `flexarm_ident`; the file layouts are docs/data-formats.md.
//!
//! - `identify frf --data FILE.csv`: Welch spectra of the force and every
//!   response, the FRFs (H1, H2 or Hv) with coherence, as `frf.csv`, `frf.uff`
//!   (UFF dataset 58, for other modal software) and `frf.svg` (magnitude,
//!   phase, coherence); the analyser of §5.1.2 by default.
//! - `identify modal --frf FILE.csv|FILE.uff --band LO:HI …`: each band's mode by the
//!   circle fit or the peak amplitude, with its shape over the responses;
//!   `--method lscf` over one band with its stabilisation diagram; the
//!   circle fit's plot of each band and, with `--geometry`, the mode shapes
//!   as stick figures of the structure ([`plots`]).
//! - `identify modal --method ssi --data FILE.csv --band LO:HI`: the modes
//!   from the responses of a time series alone by SSI-cov ([`ssi`]).
//! - `identify synthetic`: a virtual random modal test of a known 3-mode
//!   model, written in the time-series layout, to try the two above on.

use crate::band_arg::{parse_band, parse_orders};
use crate::input::{read_limited, read_text_limited};
use crate::output::{json_text, write_atomically};
use crate::plots::{XyPanel, XySeries, write_xy_figure};
use crate::run_folder::RunFolder;
use anyhow::{Context, bail, ensure};
use clap::ValueEnum;
use flexarm_ident::data::{FrfSet, MAX_DATA_FILE_BYTES, TimeSeries, kind_of_response};
use flexarm_ident::frf::{Frf, FrfEstimator};
use flexarm_ident::modal::lscf::{StabilityTolerances, stabilisation_diagram};
use flexarm_ident::modal::lsfd::residues;
use flexarm_ident::modal::sdof::{SdofMethod, circle_fit_detail, mode_from_stations};
use flexarm_ident::modal::synthetic::{RandomTest, random_test, three_mode_example};
use flexarm_ident::spectra::{AnalyserPreset, cross_spectra};
use flexarm_ident::uff::{UffPrecision, looks_like_uff};
use flexarm_ident::window::Window;
use flexarm_model::joint_limits::joint_name;
use flexarm_study::joint_tests::{
    TABLE_5_6_TORQUE_CONSTANTS, TABLE_5_7_COULOMB, TABLE_5_7_VISCOUS, TABLE_5_8_INERTIA, joint_report,
};
use serde::Serialize;
use std::path::{Path, PathBuf};

pub mod modal_test;
mod modes;
mod plots;
mod ssi;

use modes::{Figure, ModeSummary, ModesOutput, print_modes, stabilisation_figure};
use plots::{BandCircle, read_geometry, shapes_figure, write_circle_plot};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: IdentifyCommand,
}

#[derive(clap::Subcommand)]
enum IdentifyCommand {
    /// FRFs and coherence of every response to the force, from a time-series CSV, as CSV and UFF 58.
    Frf(FrfArgs),
    /// Modes (frequency, damping, shape) from an FRF file (CSV or UFF 58), one per band, or by SSI from a time series.
    Modal(ModalArgs),
    /// Write a virtual random modal test of a known 3-mode model as a time-series CSV.
    Synthetic(SyntheticArgs),
    /// The joint tests of §5.2-5.4 on a simulated arm, beside Tables 5.6-5.8.
    Joint(JointArgs),
}

#[derive(clap::Args)]
struct JointArgs {
    /// The simulated arm: an embedded robot or a robot file of either kind (three joints).
    #[arg(long, default_value = "thesis")]
    plant: String,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct FrfArgs {
    /// The time series (docs/data-formats.md): time_s, then channels named with their units.
    #[arg(long)]
    data: PathBuf,
    /// The input (force) column; default: the first channel.
    #[arg(long)]
    input: Option<String>,
    #[arg(long, value_enum, default_value_t = EstimatorArg::H1)]
    estimator: EstimatorArg,
    /// Segment length (s); default: the §5.1.2 analyser's 4 s records (0.25 Hz).
    #[arg(long)]
    segment_s: Option<f64>,
    /// Overlap of the segments, a fraction in [0, 0.95]; the analyser's 0 by default.
    #[arg(long, default_value_t = 0.0)]
    overlap: f64,
    #[arg(long, value_enum, default_value_t = WindowArg::Hann)]
    window: WindowArg,
    /// `exponential` only: the window's value at the record's end, in (0, 1].
    #[arg(long, default_value_t = 0.01)]
    exponential_end: f64,
    /// `force` only: the fraction of the record the force window keeps, in (0, 1].
    #[arg(long, default_value_t = 0.05)]
    force_width: f64,
    /// Highest frequency kept (Hz); default: the analyser's 100 Hz, or Nyquist if lower.
    #[arg(long)]
    span_hz: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out/identify-frf")]
    out: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum EstimatorArg {
    /// G_xy / G_xx: unbiased by noise on the responses (the analyser's).
    H1,
    /// G_yy / G_yx: unbiased by noise on the force.
    H2,
    /// Total least squares, between H1 and H2.
    Hv,
}

#[derive(Clone, Copy, ValueEnum)]
enum WindowArg {
    /// For random excitation.
    Hann,
    /// For amplitudes of tones.
    FlatTop,
    /// No window: transients that fit the record, periodic signals.
    Rectangular,
    /// On every channel: impact responses that outlast the record (adds damping).
    Exponential,
    /// On every channel: keeps the start of the record (the hammer's pulse).
    Force,
}

#[derive(clap::Args)]
struct ModalArgs {
    /// The FRF file (docs/data-formats.md): CSV as `identify frf` writes it, or UFF
    /// dataset 58 (`.uff`/`.unv`, or any file whose first non-blank line is -1).
    #[arg(long, required_unless_present = "data", conflicts_with = "data")]
    frf: Option<PathBuf>,
    /// `ssi` only: the time series (docs/data-formats.md); its responses are
    /// used, a force column is ignored.
    #[arg(long)]
    data: Option<PathBuf>,
    /// A band holding one resonance, LO:HI in Hz; repeat for each mode
    /// (`lscf` and `ssi`: one band, the analysis band).
    #[arg(long = "band", value_parser = parse_band, required = true)]
    bands: Vec<[f64; 2]>,
    #[arg(long, value_enum, default_value_t = MethodArg::CircleFit)]
    method: MethodArg,
    /// `lscf` and `ssi`: the model orders of the stabilisation diagram, LO:HI
    /// (`ssi` uses the even ones).
    #[arg(long, value_parser = parse_orders, default_value = "2:40")]
    orders: [usize; 2],
    /// `lscf` and `ssi`: the orders (`ssi`: even orders) below the highest at which a pole must be stable.
    #[arg(long, default_value_t = 8)]
    consecutive: usize,
    /// `ssi` only: keep every q-th sample after the low-pass; default: the
    /// largest q whose new sample rate is at least 5 times the band's top.
    #[arg(long)]
    decimation: Option<usize>,
    /// `ssi` only: block rows of the Toeplitz matrix of output correlations.
    #[arg(long, default_value_t = 40)]
    block_rows: usize,
    /// The test geometry (docs/data-formats.md): each response's station
    /// position and measurement direction; writes shapes.svg, the modes as
    /// stick figures. Responses it leaves out are not drawn.
    #[arg(long)]
    geometry: Option<PathBuf>,
    /// Output directory: modes.json, modes.csv, circle-fit.svg (`circle-fit`),
    /// stabilisation.svg (`lscf` and `ssi`), shapes.svg (`--geometry`).
    #[arg(long, default_value = "out/identify-modal")]
    out: PathBuf,
    /// Print the modes as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Kennedy-Pancu circle fit (§5.1.2), which allows for the other modes nearby.
    CircleFit,
    /// Peak amplitude with half-power damping.
    PeakAmplitude,
    /// LSCF (PolyMAX's base) over one band, the poles stable over the orders, LSFD shapes.
    Lscf,
    /// SSI-cov from the responses of a time series alone (`--data`), the poles stable over the orders.
    Ssi,
}

#[derive(clap::Args)]
struct SyntheticArgs {
    /// The CSV to write.
    #[arg(long, default_value = "out/synthetic-test.csv")]
    out: PathBuf,
    /// Length of the record (s), at 1 kHz.
    #[arg(long, default_value_t = 240.0)]
    duration_s: f64,
    /// Signal-to-noise ratio of every response (dB).
    #[arg(long, default_value_t = 40.0)]
    snr_db: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Longest synthetic record (s): an hour at 1 kHz.
const MAX_SYNTHETIC_S: f64 = 3600.0;

pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.command {
        IdentifyCommand::Frf(a) => run_frf(a),
        IdentifyCommand::Modal(a) => run_modal(a),
        IdentifyCommand::Synthetic(a) => run_synthetic(a),
        IdentifyCommand::Joint(a) => run_joint(a),
    }
}

/// What `identify frf --json` prints.
#[derive(Serialize)]
struct FrfSummary {
    data: String,
    input: String,
    responses: Vec<String>,
    sample_rate_hz: f64,
    segment_samples: usize,
    overlap_samples: usize,
    window: Window,
    estimator: &'static str,
    averages: usize,
    resolution_hz: f64,
    lines: usize,
    /// Mean coherence of each response over its defined lines (the 0 Hz
    /// line excluded); `null` where no line is defined.
    mean_coherence: Vec<Option<f64>>,
}

fn run_frf(args: &FrfArgs) -> anyhow::Result<()> {
    let name = args.data.display().to_string();
    let text = read_text_limited(&args.data, MAX_DATA_FILE_BYTES, "time-series file")?;
    let series = TimeSeries::from_csv_str(&name, &text)?;
    let fs = series.sample_rate_hz;
    let input = args.input.clone().unwrap_or_else(|| series.channels[0].0.clone());
    let force = series
        .channel(&input)
        .with_context(|| format!("{name}: no column {input:?} for --input"))?;
    let responses: Vec<(&String, &[f64])> = series
        .channels
        .iter()
        .filter(|(n, _)| *n != input)
        .map(|(n, v)| (n, v.as_slice()))
        .collect();
    let preset = AnalyserPreset::thesis();
    ensure!(
        (0.0..=0.95).contains(&args.overlap),
        "--overlap must lie in [0, 0.95], got {}",
        args.overlap
    );
    let segment_samples = match args.segment_s {
        Some(s) => {
            let record_s = force.len() as f64 / fs;
            ensure!(
                s > 0.0 && s <= record_s,
                "--segment-s must lie in (0, {record_s}] s, the record's length, got {s}"
            );
            (s * fs).round() as usize
        }
        None => (preset.record_s() * fs).round() as usize,
    };
    let window = match args.window {
        WindowArg::Hann => Window::Hann,
        WindowArg::FlatTop => Window::FlatTop,
        WindowArg::Rectangular => Window::Rectangular,
        WindowArg::Exponential => Window::Exponential {
            end_fraction: args.exponential_end,
        },
        WindowArg::Force => Window::Force {
            width_fraction: args.force_width,
        },
    };
    let settings = flexarm_ident::spectra::WelchSettings {
        segment_samples,
        overlap_samples: (args.overlap * segment_samples as f64).round() as usize,
        window,
        detrend: flexarm_ident::spectra::Detrend::Mean,
    };
    let span = args.span_hz.unwrap_or(preset.span_hz).min(fs / 2.0);
    ensure!(span > 0.0, "--span-hz must be positive, got {span}");
    let signals: Vec<&[f64]> = responses.iter().map(|(_, v)| *v).collect();
    let spectra = cross_spectra(fs, force, &signals, &settings).with_context(|| name.clone())?;
    let estimator = match args.estimator {
        EstimatorArg::H1 => FrfEstimator::H1,
        EstimatorArg::H2 => FrfEstimator::H2,
        EstimatorArg::Hv => FrfEstimator::Hv,
    };
    let frfs: Vec<Frf> = (0..signals.len())
        .map(|c| Frf::from_spectra(&spectra, c, estimator).up_to(span))
        .collect();
    let names: Vec<String> = responses.iter().map(|(n, _)| (*n).clone()).collect();
    let defined = |f: &Frf| f.values.iter().any(|h| h.re.is_finite() && h.im.is_finite());
    ensure!(
        frfs.iter().any(defined),
        "{name}: no FRF line is defined: the input {input:?} (or every response) has no power up to {span} Hz"
    );
    let mean_coherence = frfs
        .iter()
        .map(|f| {
            let defined: Vec<f64> = f.coherence.iter().copied().filter(|c| c.is_finite()).collect();
            (!defined.is_empty()).then(|| defined.iter().sum::<f64>() / defined.len() as f64)
        })
        .collect();
    let summary = FrfSummary {
        data: name.clone(),
        input: input.clone(),
        responses: names.clone(),
        sample_rate_hz: fs,
        segment_samples,
        overlap_samples: settings.overlap_samples,
        window,
        estimator: estimator.key(),
        averages: spectra.averages,
        resolution_hz: fs / segment_samples as f64,
        lines: frfs.first().map_or(0, |f| f.frequencies_hz.len()),
        mean_coherence,
    };
    let folder = RunFolder::begin(&args.out, "identify-frf")?;
    let csv_path = folder.dir().join("frf.csv");
    let set = FrfSet::new(&input, &names, &frfs);
    write_atomically(&csv_path, |w| {
        Ok(std::io::Write::write_all(w, set.to_csv_string().as_bytes())?)
    })?;
    let uff_path = folder.dir().join("frf.uff");
    let uff = set.to_uff_string(
        &folder.final_path(&uff_path).display().to_string(),
        UffPrecision::Double,
    )?;
    write_atomically(&uff_path, |w| Ok(std::io::Write::write_all(w, uff.as_bytes())?))?;
    let svg = write_frf_plot(
        &set,
        &folder.dir().join("frf.svg"),
        &format!("{} of {name}", estimator.key()),
    )?;
    let written = [
        folder.final_path(&csv_path),
        folder.final_path(&uff_path),
        folder.final_path(&svg),
    ];
    folder.commit()?;
    if args.json {
        outln!("{}", json_text(&summary)?);
        return Ok(());
    }
    outln!(
        "{} FRFs of {} to {input} from {name}: {} Hz, {} segments of {} samples ({} window, {} overlap), {:.4} Hz lines to {span} Hz",
        estimator.key(),
        names.len(),
        fs,
        spectra.averages,
        segment_samples,
        window.name(),
        settings.overlap_samples,
        summary.resolution_hz
    );
    for (n, c) in names.iter().zip(&summary.mean_coherence) {
        match c {
            Some(c) => outln!("  {n:<24} mean coherence {c:.3}"),
            None => {
                outln!("  {n:<24} mean coherence n/a (no line with power in both the force and the response)")
            }
        }
    }
    for p in written {
        outln!("wrote {}", p.display());
    }
    Ok(())
}

/// Magnitude (dB re 1 unit), phase (°) and coherence of every FRF.
fn write_frf_plot(set: &FrfSet, path: &Path, title: &str) -> anyhow::Result<PathBuf> {
    let panel = |caption: &str, y_desc: &str, value: &dyn Fn(usize, usize) -> f64| XyPanel {
        caption: caption.into(),
        x_desc: "frequency (Hz)".into(),
        y_desc: y_desc.into(),
        log_x: false,
        x_range: None,
        y_range: None,
        series: set
            .responses
            .iter()
            .enumerate()
            .map(|(r, (name, ..))| XySeries {
                name: name.clone(),
                points: (0..set.frequencies_hz.len())
                    .map(|k| (set.frequencies_hz[k], value(r, k)))
                    .collect(),
                dashed: false,
                markers: false,
            })
            .collect(),
    };
    let magnitude = |r: usize, k: usize| 20.0 * set.responses[r].1[k].norm().log10();
    let phase = |r: usize, k: usize| set.responses[r].1[k].arg().to_degrees();
    let coherence = |r: usize, k: usize| set.responses[r].2[k];
    write_xy_figure(
        path,
        &format!("Frequency response to {}: {title}", set.input),
        &[
            panel("magnitude", "dB re 1 (response unit / input unit)", &magnitude),
            panel("phase", "degrees", &phase),
            panel("coherence", "γ²", &coherence),
        ],
    )
}

/// The FRFs of `path`: UFF dataset 58 where its extension is `.uff` or `.unv`
/// or its first non-blank line is `-1` (as a UFF file's is), else CSV.
fn read_frf_file(path: &Path) -> anyhow::Result<FrfSet> {
    let name = path.display().to_string();
    let bytes = read_limited(path, MAX_DATA_FILE_BYTES, "FRF file")?;
    let uff_extension = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("uff") || e.eq_ignore_ascii_case("unv"));
    if uff_extension || looks_like_uff(&bytes) {
        return Ok(FrfSet::from_uff_bytes(&name, &bytes)?);
    }
    let text =
        String::from_utf8(bytes).with_context(|| format!("reading FRF file {name}: not UTF-8 text"))?;
    Ok(FrfSet::from_csv_str(&name, &text)?)
}

fn run_modal(args: &ModalArgs) -> anyhow::Result<()> {
    let frf = match (&args.frf, args.method) {
        (None, MethodArg::Ssi) => return ssi::run(args),
        (Some(_), MethodArg::Ssi) => bail!("--method ssi reads a time series (--data), not FRFs (--frf)"),
        (Some(frf), _) => frf,
        (None, _) => bail!("--data is for --method ssi; the other methods read FRFs (--frf)"),
    };
    let name = frf.display().to_string();
    let set = read_frf_file(frf)?;
    let kind = kind_of_response(&set.responses[0].0).with_context(|| {
        format!(
            "{name}: the response {:?} has no unit suffix _m, _m_s or _m_s2 (docs/data-formats.md)",
            set.responses[0].0
        )
    })?;
    if let Some((other, ..)) = set
        .responses
        .iter()
        .find(|(n, ..)| kind_of_response(n) != Some(kind))
    {
        bail!(
            "{name}: the responses must all be of one kind; {other:?} is not like {:?}",
            set.responses[0].0
        );
    }
    let stations: Vec<(&[f64], &[flexarm_ident::Complex64])> = set
        .responses
        .iter()
        .map(|(_, h, _)| (set.frequencies_hz.as_slice(), h.as_slice()))
        .collect();
    let names: Vec<String> = set.responses.iter().map(|(n, ..)| n.clone()).collect();
    let geometry = args
        .geometry
        .as_deref()
        .map(|g| read_geometry(g, &names))
        .transpose()?;
    let mode = |band: [f64; 2], frequency_hz: f64, damping_ratio: f64, shape: &[flexarm_ident::Complex64]| {
        ModeSummary::new(&names, band, frequency_hz, damping_ratio, shape)
    };
    let method = match args.method {
        MethodArg::CircleFit => Some(SdofMethod::CircleFit),
        MethodArg::PeakAmplitude => Some(SdofMethod::PeakAmplitude),
        MethodArg::Lscf | MethodArg::Ssi => None,
    };
    let mut modes = Vec::new();
    let mut diagram = None;
    let mut circles = Vec::new();
    match method {
        Some(method) => {
            for band in &args.bands {
                let m = mode_from_stations(&stations, kind, *band, method)
                    .map_err(|(i, e)| anyhow::anyhow!("{name}, response {:?}: {e}", set.responses[i].0))?;
                modes.push(mode(*band, m.frequency_hz, m.damping_ratio, &m.shape));
                if method == SdofMethod::CircleFit {
                    let (response, h, _) = &set.responses[m.strongest_station];
                    let detail = circle_fit_detail(&set.frequencies_hz, h, kind, *band)
                        .with_context(|| format!("{name}, response {response:?}"))?;
                    circles.push(BandCircle {
                        band_hz: *band,
                        response: response.clone(),
                        detail,
                    });
                }
            }
        }
        None => {
            let [band] = args.bands[..] else {
                bail!(
                    "--method lscf fits one band, the analysis band; got {}",
                    args.bands.len()
                );
            };
            let values: Vec<&[flexarm_ident::Complex64]> =
                set.responses.iter().map(|(_, h, _)| h.as_slice()).collect();
            let tolerances = StabilityTolerances::default();
            let fitted_diagram =
                stabilisation_diagram(&set.frequencies_hz, &values, band, args.orders, tolerances)
                    .with_context(|| name.clone())?;
            let poles = fitted_diagram.stable_poles(args.consecutive, tolerances);
            let fitted =
                residues(&set.frequencies_hz, &values, kind, band, &poles).with_context(|| name.clone())?;
            for (pole, shape) in poles.iter().zip(&fitted.residues) {
                modes.push(mode(band, pole.frequency_hz, pole.damping_ratio, shape));
            }
            diagram = Some(fitted_diagram);
        }
    }
    let method_name = match args.method {
        MethodArg::CircleFit => "circle fit",
        MethodArg::PeakAmplitude => "peak amplitude",
        MethodArg::Lscf | MethodArg::Ssi => "LSCF (LSFD shapes)",
    };
    let mut figures: Vec<Figure> = Vec::new();
    if let Some(d) = &diagram {
        figures.push(stabilisation_figure(d, &name, "LSCF"));
    }
    if !circles.is_empty() {
        figures.push(Box::new(|dir: &Path| write_circle_plot(dir, &name, &circles)));
    }
    let note = shapes_figure(&mut figures, geometry.as_ref(), &name, &modes);
    let written = ModesOutput {
        out: &args.out,
        responses: &names,
        figures,
    }
    .write(&modes)?;
    if args.json {
        // Standard output holds the JSON alone.
        if let Some(note) = note {
            eprintln!("{note}");
        }
        outln!("{}", json_text(&modes)?);
        return Ok(());
    }
    if let Some(note) = note {
        outln!("{note}");
    }
    print_modes(&name, method_name, &modes, &written);
    Ok(())
}

fn run_synthetic(args: &SyntheticArgs) -> anyhow::Result<()> {
    ensure!(
        args.duration_s >= 1.0 && args.duration_s <= MAX_SYNTHETIC_S,
        "--duration-s must lie in [1, {MAX_SYNTHETIC_S}] s, got {}",
        args.duration_s
    );
    ensure!(args.snr_db.is_finite(), "--snr-db must be a finite number of dB");
    let model = three_mode_example();
    let test = RandomTest {
        input_station: 0,
        sample_rate_hz: 1000.0,
        duration_s: args.duration_s,
        force_rms_n: 1.0,
        snr_db: Some(args.snr_db),
        seed: args.seed,
    };
    let measured = random_test(&model, &test);
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    }
    write_atomically(&args.out, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(["time_s", "force_N", "a1_m_s2", "a2_m_s2", "a3_m_s2"])?;
        for k in 0..measured.force_n.len() {
            let mut row = vec![
                format!("{:.6}", k as f64 / test.sample_rate_hz),
                format!("{:.9e}", measured.force_n[k]),
            ];
            row.extend(
                measured
                    .accelerations_m_s2
                    .iter()
                    .map(|a| format!("{:.9e}", a[k])),
            );
            csv.write_record(&row)?;
        }
        csv.flush()?;
        Ok(())
    })?;
    outln!(
        "a random modal test of {} s at 1 kHz ({} dB, seed {}): the force at station 1, accelerations at stations 1-3",
        args.duration_s,
        args.snr_db,
        args.seed
    );
    for m in &model.modes {
        outln!(
            "  true mode {:6.2} Hz, damping {:.2} %, shape {:?}",
            m.frequency_hz,
            100.0 * m.damping_ratio,
            m.shape
        );
    }
    outln!("wrote {}", args.out.display());
    Ok(())
}

fn run_joint(args: &JointArgs) -> anyhow::Result<()> {
    let plant = crate::robot_arg::load_plant(Some(&args.plant))?.context("a plant was named")?;
    let truth: Vec<_> = plant.joints().to_vec();
    let report = joint_report(plant)?;
    if args.json {
        outln!("{}", json_text(&report)?);
        return Ok(());
    }
    outln!(
        "joint tests of Chapter 5 on the simulated arm \"{}\"",
        report.plant
    );
    outln!("\ntorque constant (§5.2: 0-1.5 kg at the tip of the straight, horizontal arm), N·m/V:");
    outln!(
        "{:<10}{:>10}{:>10}{:>12}{:>16}",
        "joint",
        "test",
        "plant",
        "Table 5.6",
        "bias test (N·m)"
    );
    for (joint, e) in &report.torque_constants {
        outln!(
            "{:<10}{:>10.3}{:>10.3}{:>12.2}{:>16.2}",
            joint_name(*joint, 3),
            e.torque_constant_n_m_per_v,
            truth[*joint].torque_constant_n_m_per_v,
            TABLE_5_6_TORQUE_CONSTANTS[*joint],
            e.bias_n_m
        );
    }
    let f = &report.base_friction;
    outln!(
        "\nbase friction (§5.3.2: {} constant voltages, elbow at 90°):",
        f.points.len()
    );
    outln!("{:<28}{:>10}{:>10}{:>12}", "", "test", "plant", "Table 5.7");
    outln!(
        "{:<28}{:>10.3}{:>10.3}{:>12.2}",
        "viscous damping (N·m·s/rad)",
        f.viscous_n_m_s_per_rad,
        truth[0].viscous_damping_n_m_s_per_rad,
        TABLE_5_7_VISCOUS[0]
    );
    outln!(
        "{:<28}{:>10.3}{:>10.3}{:>12.2}",
        "Coulomb friction (N·m)",
        f.coulomb_n_m,
        truth[0].friction.coulomb_n_m,
        TABLE_5_7_COULOMB[0]
    );
    let i = &report.base_inertia;
    outln!(
        "\nbase inertia (§5.4: a step, τ′ = {:.3} s, I = b τ′): {:.3} kg·m², the arm's about the base axis {:.3}; \
         Table 5.8's {:.2} is the drive's alone (the plant's drive: {:.3})",
        i.time_constant_s,
        i.inertia_kg_m2,
        report.base_inertia_of_the_plant_kg_m2,
        TABLE_5_8_INERTIA[0],
        truth[0].inertia_kg_m2
    );
    Ok(())
}
