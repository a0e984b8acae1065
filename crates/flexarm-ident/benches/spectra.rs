//! FRF estimation at the size of issue 12's goal: 60 s of a force and 8
//! responses at 1 kHz, the analyser preset of §5.1.2 (4 s Hann records, no
//! overlap: 15 averages of 4000 samples), H1 with coherence for every
//! response. `benches/compare_scipy.py` times SciPy's csd/welch/coherence on
//! the same sizes beside it.

use flexarm_ident::frf::{Frf, FrfEstimator};
use flexarm_ident::spectra::{AnalyserPreset, WelchSettings, cross_spectra};

fn main() {
    divan::main();
}

const FS_HZ: f64 = 1000.0;
const SECONDS: f64 = 60.0;
const RESPONSES: usize = 8;

/// A deterministic broadband force and eight responses (a phase-shifted,
/// scaled copy plus a tone each): the cost does not depend on the values.
fn signals() -> (Vec<f64>, Vec<Vec<f64>>) {
    let samples = (FS_HZ * SECONDS) as usize;
    let mut state = 1u64;
    let force: Vec<f64> = (0..samples)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / 9007199254740992.0 - 0.5
        })
        .collect();
    let responses = (0..RESPONSES)
        .map(|c| {
            (0..samples)
                .map(|k| 0.5 * force[(k + c) % samples] + (0.01 * (k * (c + 1)) as f64).sin())
                .collect()
        })
        .collect();
    (force, responses)
}

fn preset_settings() -> WelchSettings {
    AnalyserPreset::thesis()
        .settings(FS_HZ)
        .expect("100 Hz span under the 500 Hz Nyquist")
}

#[divan::bench(sample_count = 30)]
fn frf_60s_8_channels_1khz(bencher: divan::Bencher) {
    let (force, responses) = signals();
    let refs: Vec<&[f64]> = responses.iter().map(Vec::as_slice).collect();
    let settings = preset_settings();
    bencher.bench(|| {
        let spectra =
            cross_spectra(FS_HZ, divan::black_box(&force), &refs, &settings).expect("valid settings");
        (0..RESPONSES)
            .map(|c| Frf::from_spectra(&spectra, c, FrfEstimator::H1))
            .collect::<Vec<_>>()
    });
}

/// LSCF with its stabilisation diagram up to order 60 on 8 FRFs × 400
/// lines (issue 12's goal: ≤ 0.2 s): the sample model's FRFs, exact, at
/// 8 stations (the three modes' shapes repeated with signs).
#[divan::bench(sample_count = 10)]
fn lscf_order_60_8_frfs_400_lines(bencher: divan::Bencher) {
    use flexarm_ident::modal::FrfKind;
    use flexarm_ident::modal::lscf::{StabilityTolerances, stabilisation_diagram};
    use flexarm_ident::modal::synthetic::three_mode_example;
    let mut model = three_mode_example();
    for mode in &mut model.modes {
        let base = mode.shape.clone();
        mode.shape = (0..8)
            .map(|i| base[i % 3] * if i < 3 { 1.0 } else { -0.7 })
            .collect();
    }
    let frequencies: Vec<f64> = (1..=400).map(|k| k as f64 * 0.1).collect();
    let frfs: Vec<Vec<flexarm_ident::Complex64>> = (0..8)
        .map(|o| {
            frequencies
                .iter()
                .map(|&f| model.frf(o, 0, FrfKind::Accelerance, f))
                .collect()
        })
        .collect();
    let refs: Vec<&[flexarm_ident::Complex64]> = frfs.iter().map(Vec::as_slice).collect();
    bencher.bench(|| {
        stabilisation_diagram(
            &frequencies,
            divan::black_box(&refs),
            [0.1, 40.0],
            [2, 60],
            StabilityTolerances::default(),
        )
        .expect("a well-posed fit")
    });
}
