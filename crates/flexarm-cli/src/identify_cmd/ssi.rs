//! `identify modal --method ssi --data FILE.csv --band LO:HI`: SSI-cov
//! (`flexarm_ident::modal::ssi`) on the responses of a time series alone —
//! the channels named as displacements, velocities or accelerations (unit
//! suffix `_m`, `_m_s`, `_m_s2`, all of one kind). A force column, if the
//! file has one, is not used, and the output says so. The modes are the
//! poles stable over the `--consecutive` even orders below the highest,
//! their shapes from the highest order's output matrix.

use super::{
    ModalArgs, ModeSummary, ModesOutput, print_modes, read_geometry, shapes_figure, stabilisation_figure,
};
use crate::input::read_text_limited;
use crate::output::json_text;
use anyhow::{Context, bail, ensure};
use flexarm_ident::data::{MAX_DATA_FILE_BYTES, TimeSeries, kind_of_response};
use flexarm_ident::modal::lscf::StabilityTolerances;
use flexarm_ident::modal::ssi::{MAX_DECIMATION, SsiSettings, ssi_cov};

/// The default decimation: the largest q whose new rate fs/q is at least 5
/// times the band's top (the low-pass is flat, to 0.2 %, up to 0.3 fs/q).
fn default_decimation(sample_rate_hz: f64, top_hz: f64) -> usize {
    ((sample_rate_hz / (5.0 * top_hz)).floor() as usize).clamp(1, MAX_DECIMATION)
}

pub(super) fn run(args: &ModalArgs) -> anyhow::Result<()> {
    let data = args
        .data
        .as_ref()
        .context("--method ssi reads a time series: --data FILE.csv")?;
    let [band] = args.bands[..] else {
        bail!(
            "--method ssi fits one band, the analysis band; got {}",
            args.bands.len()
        );
    };
    let name = data.display().to_string();
    let text = read_text_limited(data, MAX_DATA_FILE_BYTES, "time-series file")?;
    let series = TimeSeries::from_csv_str(&name, &text)?;
    let (responses, ignored): (Vec<_>, Vec<_>) = series
        .channels
        .iter()
        .partition(|(n, _)| kind_of_response(n).is_some());
    let Some((first, _)) = responses.first() else {
        bail!("{name}: no response column (unit suffix _m, _m_s or _m_s2, docs/data-formats.md)");
    };
    if let Some((other, _)) = responses
        .iter()
        .find(|(n, _)| kind_of_response(n) != kind_of_response(first))
    {
        bail!("{name}: the responses must all be of one kind; {other:?} is not like {first:?}");
    }
    let names: Vec<String> = responses.iter().map(|(n, _)| n.clone()).collect();
    let geometry = args
        .geometry
        .as_deref()
        .map(|g| read_geometry(g, &names))
        .transpose()?;
    let fs = series.sample_rate_hz;
    let decimation = args.decimation.unwrap_or_else(|| default_decimation(fs, band[1]));
    ensure!(
        band[1] <= 0.3 * fs / decimation as f64,
        "--band's top {} Hz lies above 0.3 of the decimated rate {} Hz, where the decimating low-pass is no longer flat; use a smaller --decimation",
        band[1],
        fs / decimation as f64
    );
    let settings = SsiSettings {
        decimation,
        block_rows: args.block_rows,
        orders: args.orders,
        band_hz: band,
    };
    let tolerances = StabilityTolerances::default();
    let signals: Vec<&[f64]> = responses.iter().map(|(_, v)| v.as_slice()).collect();
    let result = ssi_cov(fs, &signals, &settings, tolerances).with_context(|| name.clone())?;
    let modes: Vec<ModeSummary> = result
        .stable_modes(args.consecutive, tolerances)
        .iter()
        .map(|(pole, shape)| ModeSummary::new(&names, band, pole.frequency_hz, pole.damping_ratio, shape))
        .collect();
    ensure!(
        !modes.is_empty(),
        "{name}: no pole in {}-{} Hz is stable over the {} even orders below the highest; \
         a longer record, higher --orders or a smaller --consecutive may find them",
        band[0],
        band[1],
        args.consecutive
    );
    let ignored: Vec<&str> = ignored.iter().map(|(n, _)| n.as_str()).collect();
    let mut notes: Vec<String> = Vec::new();
    if !ignored.is_empty() {
        notes.push(format!(
            "SSI-cov uses the responses only: {} ignored",
            ignored.join(", ")
        ));
    }
    let method = "SSI-cov (responses only)";
    let mut figures = vec![stabilisation_figure(&result.diagram, &name, "SSI-cov")];
    notes.extend(shapes_figure(&mut figures, geometry.as_ref(), &name, &modes));
    let written = ModesOutput {
        out: &args.out,
        responses: &names,
        figures,
    }
    .write(&modes)?;
    if args.json {
        // Standard output holds the JSON alone.
        for note in &notes {
            eprintln!("{note}");
        }
        outln!("{}", json_text(&modes)?);
        return Ok(());
    }
    for note in &notes {
        outln!("{note}");
    }
    outln!(
        "decimated {decimation} to {} Hz, {} block rows (lags {}-{}), even orders {}-{}, stable at the {} below the highest",
        fs / decimation as f64,
        settings.block_rows,
        settings.skipped_lags() + 1,
        settings.skipped_lags() + 2 * settings.block_rows - 1,
        settings.orders[0],
        settings.orders[1],
        args.consecutive
    );
    print_modes(&name, method, &modes, &written);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 kHz and a band to 40 Hz: q = 5 (200 Hz, the band's top at 0.2 of
    /// it); a band above fs/5 keeps every sample.
    #[test]
    fn the_default_decimation_keeps_the_band_flat() {
        assert_eq!(default_decimation(1000.0, 40.0), 5);
        assert_eq!(default_decimation(1000.0, 250.0), 1);
        assert_eq!(default_decimation(1e6, 0.01), MAX_DECIMATION);
    }
}
