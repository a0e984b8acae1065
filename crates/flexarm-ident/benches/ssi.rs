//! SSI-cov at the size of issue 12's goal (§7: "SSI-cov on 60 s × 8
//! channels ≤ 0.5 s"): 60 s of eight accelerations at 1 kHz from a virtual
//! random test (three modes at 5, 12 and 31 Hz seen at eight stations,
//! 40 dB), the settings of `flexarm identify modal --method ssi --band 2:40`:
//! decimation 5 to 200 Hz, 40 block rows (a 320-square Toeplitz matrix),
//! even orders 2-40. `benches/compare_ssi.py` times a textbook NumPy
//! SSI-cov on the same sizes beside it. Here (2 cores shared with other
//! builds): median 40 ms (37-41 ms over 20 samples); NumPy 1.2-2.4 s.

use flexarm_ident::modal::lscf::StabilityTolerances;
use flexarm_ident::modal::ssi::{SsiSettings, ssi_cov};
use flexarm_ident::modal::synthetic::{RandomTest, random_test, three_mode_example};
use flexarm_ident::modal::{ModalModel, Mode};

fn main() {
    divan::main();
}

const CHANNELS: usize = 8;

/// The sample model's three modes with shapes sin((i + 1) r π / 9) at eight stations.
fn eight_station_model() -> ModalModel {
    let modes = three_mode_example()
        .modes
        .into_iter()
        .enumerate()
        .map(|(r, m)| Mode {
            shape: (0..CHANNELS)
                .map(|i| ((i + 1) as f64 * (r + 1) as f64 * std::f64::consts::PI / 9.0).sin())
                .collect(),
            ..m
        })
        .collect();
    ModalModel { modes }
}

#[divan::bench(sample_count = 20)]
fn ssi_cov_60s_8_channels_1khz(bencher: divan::Bencher) {
    let test = RandomTest {
        input_station: 0,
        sample_rate_hz: 1000.0,
        duration_s: 60.0,
        force_rms_n: 1.0,
        snr_db: Some(40.0),
        seed: 1,
    };
    let measured = random_test(&eight_station_model(), &test);
    let responses: Vec<&[f64]> = measured.accelerations_m_s2.iter().map(Vec::as_slice).collect();
    let settings = SsiSettings {
        decimation: 5,
        block_rows: 40,
        orders: [2, 40],
        band_hz: [2.0, 40.0],
    };
    bencher.bench(|| {
        ssi_cov(
            test.sample_rate_hz,
            divan::black_box(&responses),
            &settings,
            StabilityTolerances::default(),
        )
        .expect("valid settings")
    });
}
