//! `flexarm identify` as a user meets it: a time-series file to FRFs, FRFs
//! to modes, and bad files refused with the file, row and column.

mod common;

use common::{flexarm, scratch_dir};
use flexarm_ident::Complex64;
use flexarm_ident::modal::mac::{complex_shape, mac};
use flexarm_ident::modal::synthetic::three_mode_example;
use serde_json::Value;

/// From the synthetic random test of the sample model (240 s at 1 kHz, 40 dB) through
/// `identify frf` (40 s Hann segments, half overlap) and `identify modal`
/// (the circle fit, one band per mode): every mode's frequency within 0.1 %,
/// damping within 10 %, and its shape over the three responses with a MAC
/// of at least 0.99 against the truth; the FRF file and plot are written.
/// By LSCF over 2-40 Hz: the three modes, and no other, to 0.1 % and 3 %,
/// and its stabilisation diagram.
#[test]
fn a_random_test_file_gives_back_its_modes() {
    let dir = scratch_dir("identify");
    let data = dir.join("test.csv");
    let out = flexarm(&[
        "identify",
        "synthetic",
        "--out",
        data.to_str().unwrap(),
        "--seed",
        "2",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let frf_dir = dir.join("frf");
    let out = flexarm(&[
        "identify",
        "frf",
        "--data",
        data.to_str().unwrap(),
        "--segment-s",
        "40",
        "--overlap",
        "0.5",
        "--out",
        frf_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["averages"], 11);
    assert_eq!(summary["input"], "force_N");
    assert!(frf_dir.join("frf.svg").exists());
    let frf = frf_dir.join("frf.csv");
    let out = flexarm(&[
        "identify",
        "modal",
        "--frf",
        frf.to_str().unwrap(),
        "--band",
        "3.5:7",
        "--band",
        "10:15",
        "--band",
        "26:36",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let modes: Value = serde_json::from_slice(&out.stdout).unwrap();
    let truth = three_mode_example();
    for (mode, true_mode) in modes.as_array().unwrap().iter().zip(&truth.modes) {
        let f = mode["frequency_hz"].as_f64().unwrap();
        let zeta = mode["damping_ratio"].as_f64().unwrap();
        assert!((f / true_mode.frequency_hz - 1.0).abs() < 1e-3, "{mode}");
        assert!((zeta / true_mode.damping_ratio - 1.0).abs() < 0.1, "{mode}");
        let estimated: Vec<Complex64> = mode["shape"]
            .as_array()
            .unwrap()
            .iter()
            .map(|entry| Complex64::new(entry[1][0].as_f64().unwrap(), entry[1][1].as_f64().unwrap()))
            .collect();
        assert!(
            mac(&estimated, &complex_shape(&true_mode.shape)) >= 0.99,
            "{mode}"
        );
    }
    // LSCF over the whole band: the three modes and no other, damping within 3 %.
    let modal_dir = dir.join("modal");
    let out = flexarm(&[
        "identify",
        "modal",
        "--frf",
        frf.to_str().unwrap(),
        "--band",
        "2:40",
        "--method",
        "lscf",
        "--out",
        modal_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let modes: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(modes.as_array().unwrap().len(), 3, "{modes}");
    for (mode, true_mode) in modes.as_array().unwrap().iter().zip(&truth.modes) {
        let f = mode["frequency_hz"].as_f64().unwrap();
        let zeta = mode["damping_ratio"].as_f64().unwrap();
        assert!((f / true_mode.frequency_hz - 1.0).abs() < 1e-3, "{mode}");
        assert!((zeta / true_mode.damping_ratio - 1.0).abs() < 0.03, "{mode}");
    }
    assert!(modal_dir.join("stabilisation.svg").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A time series with a sample off the time grid, one without the named
/// input column, and a band without a resonance are refused, each naming
/// the file and where.
#[test]
fn bad_files_and_bands_are_refused_with_their_place() {
    let dir = scratch_dir("identify-bad");
    let gap = dir.join("gap.csv");
    std::fs::write(
        &gap,
        "time_s,force_N,a_m_s2\n0,1,1\n0.001,1,2\n0.0025,1,1\n0.003,2,1\n",
    )
    .unwrap();
    let out = flexarm(&[
        "identify",
        "frf",
        "--data",
        gap.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("gap.csv, row 4, column \"time_s\""),
        "{stderr}"
    );
    let data = dir.join("test.csv");
    assert!(
        flexarm(&[
            "identify",
            "synthetic",
            "--out",
            data.to_str().unwrap(),
            "--duration-s",
            "20"
        ])
        .status
        .success()
    );
    let out = flexarm(&[
        "identify",
        "frf",
        "--data",
        data.to_str().unwrap(),
        "--input",
        "hammer_N",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("no column \"hammer_N\""),
        "{stderr}"
    );
    let frf_dir = dir.join("frf");
    let out = flexarm(&[
        "identify",
        "frf",
        "--data",
        data.to_str().unwrap(),
        "--segment-s",
        "10",
        "--out",
        frf_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let frf = frf_dir.join("frf.csv");
    let out = flexarm(&[
        "identify",
        "modal",
        "--frf",
        frf.to_str().unwrap(),
        "--band",
        "7:9",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("no resonance inside the band"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
