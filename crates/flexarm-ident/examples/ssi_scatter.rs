//! The scatter of SSI-cov's estimates over seeds against record length on
//! the virtual test of the sample modal model (white force, 40 dB, 1 kHz):
//! per mode the mean and standard deviation of the relative frequency and
//! damping errors, beside the Cramér-Rao spread of an output-only estimate
//! of one mode, 1/√(ζωT) on damping and ζ/√(ζωT) on frequency.
//!
//!     cargo run --release -p flexarm-ident --example ssi_scatter -- [SECONDS…] [--seeds N]
//!
//! The settings (those of `flexarm identify modal --method ssi --band 2:40`
//! by default) from the environment: SSI_Q (decimation, 5), SSI_P (block
//! rows, 40), SSI_MAX_ORDER (40), SSI_SNR_DB (40), SSI_DUMP (set: print
//! each diagram, pole by pole as f/ζ% and its mark: s stable, f in
//! frequency only, . new); orders from 2, band 2-40 Hz, the poles
//! stable at the 8 even orders below the highest counted.

use flexarm_ident::modal::lscf::StabilityTolerances;
use flexarm_ident::modal::mac::{complex_shape, mac};
use flexarm_ident::modal::ssi::{SsiSettings, ssi_cov};
use flexarm_ident::modal::synthetic::{RandomTest, random_test, three_mode_example};
use std::f64::consts::TAU;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seeds: u64 = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|i| args.get(i + 1))
        .map_or(20, |s| s.parse().expect("--seeds N"));
    let durations: Vec<f64> = args
        .iter()
        .take_while(|a| *a != "--seeds")
        .map(|s| s.parse().expect("SECONDS"))
        .collect();
    let durations = if durations.is_empty() {
        vec![60.0, 240.0, 1200.0]
    } else {
        durations
    };
    let snr_db = std::env::var("SSI_SNR_DB").map_or(40.0, |v| v.parse().expect("SSI_SNR_DB"));
    let model = three_mode_example();
    let env = |name: &str, default: usize| std::env::var(name).map_or(default, |v| v.parse().expect(name));
    let settings = SsiSettings {
        decimation: env("SSI_Q", 5),
        block_rows: env("SSI_P", 40),
        orders: [2, env("SSI_MAX_ORDER", 40)],
        band_hz: [2.0, 40.0],
    };
    let tolerances = StabilityTolerances::default();
    println!(
        "{settings:?}, {snr_db} dB, the first lag {}",
        settings.skipped_lags() + 1
    );
    for duration_s in durations {
        let mut errors = vec![Vec::new(); model.modes.len()];
        let mut exactly_three = 0;
        for seed in 1..=seeds {
            let test = RandomTest {
                input_station: 0,
                sample_rate_hz: 1000.0,
                duration_s,
                force_rms_n: 1.0,
                snr_db: Some(snr_db),
                seed,
            };
            let measured = random_test(&model, &test);
            let responses: Vec<&[f64]> = measured.accelerations_m_s2.iter().map(Vec::as_slice).collect();
            let result = ssi_cov(test.sample_rate_hz, &responses, &settings, tolerances).expect("SSI-cov");
            if std::env::var("SSI_DUMP").is_ok() {
                for (order, poles) in &result.diagram.orders {
                    let row: Vec<String> = poles
                        .iter()
                        .map(|p| {
                            format!(
                                "{:.3}/{:.2}{}",
                                p.pole.frequency_hz,
                                100.0 * p.pole.damping_ratio,
                                if p.stable_damping {
                                    "s"
                                } else if p.stable_frequency {
                                    "f"
                                } else {
                                    "."
                                }
                            )
                        })
                        .collect();
                    println!("{order:3} {}", row.join(" "));
                }
            }
            let stable = result.stable_modes(8, tolerances);
            exactly_three += usize::from(stable.len() == 3);
            for (mode, errors) in model.modes.iter().zip(&mut errors) {
                // The stable pole of this mode: within the stability's
                // frequency tolerance of the true one.
                let found = stable
                    .iter()
                    .filter(|(pole, _)| {
                        (pole.frequency_hz / mode.frequency_hz - 1.0).abs() <= tolerances.frequency
                    })
                    .min_by(|a, b| {
                        (a.0.frequency_hz - mode.frequency_hz)
                            .abs()
                            .total_cmp(&(b.0.frequency_hz - mode.frequency_hz).abs())
                    });
                if let Some((pole, shape)) = found {
                    errors.push((
                        pole.frequency_hz / mode.frequency_hz - 1.0,
                        pole.damping_ratio / mode.damping_ratio - 1.0,
                        mac(shape, &complex_shape(&mode.shape)),
                    ));
                }
            }
        }
        println!("{duration_s} s, {seeds} seeds: exactly the three modes stable in {exactly_three}");
        for (mode, errors) in model.modes.iter().zip(&errors) {
            let n = errors.len() as f64;
            let stats = |v: &dyn Fn(&(f64, f64, f64)) -> f64| {
                let mean = errors.iter().map(v).sum::<f64>() / n;
                let sd = (errors.iter().map(|e| (v(e) - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
                let max = errors.iter().map(|e| v(e).abs()).fold(0.0, f64::max);
                (mean, sd, max)
            };
            let (fm, fs, fx) = stats(&|e| e.0);
            let (zm, zs, zx) = stats(&|e| e.1);
            let within = errors
                .iter()
                .filter(|e| e.0.abs() < 1e-3 && e.1.abs() < 0.03 && e.2 >= 0.99)
                .count();
            let worst_mac = errors.iter().map(|e| e.2).fold(1.0, f64::min);
            let bound = 1.0 / (mode.damping_ratio * TAU * mode.frequency_hz * duration_s).sqrt();
            println!(
                "  {:4.1} Hz  found {:2}, within the goals {:2};  f: mean {:+.3} % sd {:.3} % max {:.3} % (CR {:.3} %)   zeta: mean {:+.2} % sd {:.2} % max {:.2} % (CR {:.2} %)   MAC min {:.5}",
                mode.frequency_hz,
                errors.len(),
                within,
                100.0 * fm,
                100.0 * fs,
                100.0 * fx,
                100.0 * mode.damping_ratio * bound,
                100.0 * zm,
                100.0 * zs,
                100.0 * zx,
                100.0 * bound,
                worst_mac
            );
        }
    }
}
