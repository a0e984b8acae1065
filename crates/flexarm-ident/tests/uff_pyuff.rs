//! Parity with pyuff, an established UFF library, both ways.
//!
//! pyuff → flexarm: tests/fixtures/make_uff_fixtures.py wrote `pyuff_*.uff`
//! with pyuff from the closed-form accelerance of one mode (below); flexarm
//! reads them and every value agrees with the closed form to the written
//! precision — half a unit in the 12th significant digit (E20.12, double),
//! the 6th (E13.5, single), or 1e-14 of |H| for the binary doubles — with
//! the names built from the nodes, directions and specific data types.
//!
//! flexarm → pyuff: `flexarm_written*.uff` (double even, single uneven,
//! double uneven) are what flexarm writes for the
//! same closed form (checked here byte for byte; `FLEXARM_BLESS_UFF=1`
//! rewrites them); tests/fixtures/check_pyuff_reads_flexarm.py reads them
//! with pyuff and compares with the closed form (not in CI: it needs pyuff).

use flexarm_ident::Complex64;
use flexarm_ident::data::{FrfSet, kind_of_response};
use flexarm_ident::modal::FrfKind;
use flexarm_ident::uff::UffPrecision;
use std::f64::consts::PI;
use std::path::PathBuf;

const F_N_HZ: f64 = 5.0;
const ZETA: f64 = 0.02;
/// (amplitude) of the two responses, as in make_uff_fixtures.py.
const AMPLITUDES: [f64; 2] = [1.0, -0.5];
const UNEVEN_HZ: [f64; 7] = [1.0, 1.5, 2.5, 4.0, 6.0, 9.0, 13.5];

/// The fixtures' lines: 2 Hz in steps of 0.5 Hz, 10 of them.
fn even_hz() -> Vec<f64> {
    (0..10).map(|k| 2.0 + 0.5 * k as f64).collect()
}

/// A (−ω²) / (ωn² − ω² + 2iζωnω).
fn accelerance(f_hz: f64, amplitude: f64) -> Complex64 {
    let (w, wn) = (2.0 * PI * f_hz, 2.0 * PI * F_N_HZ);
    Complex64::new(-amplitude * w * w, 0.0) / Complex64::new(wn * wn - w * w, 2.0 * ZETA * wn * w)
}

/// The coherence 0.5 + 0.05 k of the first response.
fn coherence(k: usize) -> f64 {
    0.5 + 0.05 * k as f64
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn read_fixture(name: &str) -> FrfSet {
    let bytes = std::fs::read(fixture(name)).unwrap();
    FrfSet::from_uff_bytes(name, &bytes).unwrap()
}

/// Half a unit in the `digits`-th significant digit of `x`.
fn half_unit(x: f64, digits: i32) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        0.5 * 10f64.powi(x.abs().log10().floor() as i32 - (digits - 1))
    }
}

/// Every FRF of `set` is the closed form on `lines` to `digits` significant
/// digits (0: to 1e-14 of |H|, for binary doubles), with 1e-14 of |H| for
/// the two sides' rounding of the closed form; the largest relative error.
fn assert_closed_form(set: &FrfSet, lines: &[f64], digits: i32) -> f64 {
    assert_eq!(set.frequencies_hz, lines);
    assert_eq!(set.responses.len(), AMPLITUDES.len());
    let mut largest = 0.0_f64;
    for ((_, h, _), amplitude) in set.responses.iter().zip(AMPLITUDES) {
        for (value, f) in h.iter().zip(lines) {
            let truth = accelerance(*f, amplitude);
            for (a, b) in [(value.re, truth.re), (value.im, truth.im)] {
                let bound = if digits > 0 { half_unit(b, digits) } else { 0.0 } + 1e-14 * truth.norm();
                assert!((a - b).abs() <= bound, "{a} against {b} at {f} Hz");
            }
            largest = largest.max((value - truth).norm() / truth.norm());
        }
    }
    largest
}

/// pyuff's double-precision file, among a header (151) and units (164)
/// dataset: the names from nodes 3 +Y and 5 −Z to node 1 +Z with
/// acceleration over force, the values to 12 digits, the first FRF's
/// coherence from its function-type-9 dataset, NaN for the second.
#[test]
fn pyuff_double_even_file_reads_as_the_closed_form() {
    let set = read_fixture("pyuff_even_double.uff");
    let names: Vec<&str> = set.responses.iter().map(|(n, ..)| n.as_str()).collect();
    assert_eq!(names, ["n3+y_m_s2", "n5-z_m_s2"]);
    assert_eq!(set.input, "n1+z_N");
    assert_eq!(kind_of_response(names[0]), Some(FrfKind::Accelerance));
    let largest = assert_closed_form(&set, &even_hz(), 12);
    assert!(
        largest > 1e-14,
        "{largest}: the values were not rounded to 12 digits"
    );
    for (k, c) in set.responses[0].2.iter().enumerate() {
        assert!((c - coherence(k)).abs() <= half_unit(coherence(k), 12), "{c}");
    }
    assert!(set.responses[1].2.iter().all(|c| c.is_nan()));
    println!("pyuff double, even: largest relative error {largest:.2e}");
}

/// pyuff's single-precision file with uneven lines (E13.5 abscissas): the
/// lines exactly, the values to 6 digits.
#[test]
fn pyuff_single_uneven_file_reads_as_the_closed_form() {
    let set = read_fixture("pyuff_uneven_single.uff");
    let largest = assert_closed_form(&set, &UNEVEN_HZ, 6);
    assert!(
        largest > 1e-9,
        "{largest}: the values were not rounded to 6 digits"
    );
    assert!(set.responses.iter().all(|(_, _, c)| c.iter().all(|c| c.is_nan())));
    println!("pyuff single, uneven: largest relative error {largest:.2e}");
}

/// pyuff's double-precision file with uneven lines (E13.5, 2E20.12 for the
/// FRFs; 2(E13.5, E20.12) for the real coherence): the lines exactly, the
/// values and the coherence to 12 digits.
#[test]
fn pyuff_double_uneven_file_reads_as_the_closed_form() {
    let set = read_fixture("pyuff_uneven_double.uff");
    let largest = assert_closed_form(&set, &UNEVEN_HZ, 12);
    assert!(
        largest > 1e-14,
        "{largest}: the values were not rounded to 12 digits"
    );
    for (k, c) in set.responses[0].2.iter().enumerate() {
        assert!((c - coherence(k)).abs() <= half_unit(coherence(k), 12), "{c}");
    }
    println!("pyuff double, uneven: largest relative error {largest:.2e}");
}

/// pyuff's binary (58b) file: little-endian doubles, the closed form to 1e-14.
#[test]
fn pyuff_binary_file_reads_as_the_closed_form() {
    let set = read_fixture("pyuff_even_double_binary.uff");
    assert_eq!(set.responses[1].0, "n5-z_m_s2");
    let largest = assert_closed_form(&set, &even_hz(), 0);
    println!("pyuff binary: largest relative error {largest:.2e}");
}

/// The closed form as flexarm names it: `a3y_m_s2` and `a5z_m_s2` to `force_N`, on `lines`.
fn closed_form_set(lines: &[f64]) -> FrfSet {
    FrfSet {
        input: "force_N".into(),
        frequencies_hz: lines.to_vec(),
        responses: ["a3y_m_s2", "a5z_m_s2"]
            .iter()
            .zip(AMPLITUDES)
            .enumerate()
            .map(|(j, (name, amplitude))| {
                let h = lines.iter().map(|f| accelerance(*f, amplitude)).collect();
                let c = (0..lines.len())
                    .map(|k| if j == 0 { coherence(k) } else { f64::NAN })
                    .collect();
                (name.to_string(), h, c)
            })
            .collect(),
    }
}

/// flexarm writes the closed form as the committed files say (so that the
/// pyuff check of those files holds for this writer), and reads them back.
#[test]
fn flexarm_writes_the_files_pyuff_is_checked_on() {
    for (name, lines, precision, digits) in [
        ("flexarm_written.uff", even_hz(), UffPrecision::Double, 12),
        (
            "flexarm_written_single.uff",
            UNEVEN_HZ.to_vec(),
            UffPrecision::Single,
            6,
        ),
        (
            "flexarm_written_uneven.uff",
            UNEVEN_HZ.to_vec(),
            UffPrecision::Double,
            12,
        ),
    ] {
        let set = closed_form_set(&lines);
        let text = set.to_uff_string(name, precision).unwrap();
        let path = fixture(name);
        if std::env::var_os("FLEXARM_BLESS_UFF").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let committed = std::fs::read_to_string(&path).unwrap();
        assert!(
            committed == text,
            "{name} is not what flexarm writes (FLEXARM_BLESS_UFF=1 rewrites it)"
        );
        let back = FrfSet::from_uff_bytes(name, committed.as_bytes()).unwrap();
        assert_eq!(back.input, "force_N");
        assert_eq!(back.responses[0].0, "a3y_m_s2");
        assert_closed_form(&back, &lines, digits);
    }
}
