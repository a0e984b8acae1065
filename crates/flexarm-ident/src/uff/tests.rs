//! The UFF writer and reader against numbers derived by hand: the Fortran
//! fields, the precision of each form, the name mapping, and every refusal
//! located by file and line.

use super::read::read_datasets;
use super::*;

/// Half a unit in the `digits`-th significant digit of `x`: the most a
/// number written with `digits` significant digits can be off.
fn half_unit(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        0.0
    } else {
        0.5 * 10f64.powi(x.abs().log10().floor() as i32 - (digits - 1))
    }
}

/// `a` is `b` as written with `digits` significant digits (NaN where `b` is NaN).
fn assert_written(a: f64, b: f64, digits: i32) -> f64 {
    if b.is_nan() {
        assert!(a.is_nan(), "{a} for NaN");
        return 0.0;
    }
    let error = (a - b).abs();
    assert!(
        error <= half_unit(b, digits) + 1e-15 * b.abs(),
        "{a} against {b}: off by {error}, more than half a unit in digit {digits}"
    );
    error
}

/// H_j(f) = (j + 1) / (7 (3 − f²/50 + 0.1 i (j + 1) f)): values of many digits.
fn h(j: usize, f: f64) -> Complex64 {
    let scale = (j + 1) as f64;
    Complex64::new(scale / 7.0, 0.0) / Complex64::new(3.0 - f * f / 50.0, 0.1 * scale * f)
}

/// Responses `names` to `force_N` on `frequencies` by [`h`]; the first has
/// an undefined 0th line and coherence 1 − 1/(3 + k), the others no coherence.
fn sample(names: &[&str], frequencies: &[f64]) -> FrfSet {
    FrfSet {
        input: "force_N".into(),
        frequencies_hz: frequencies.to_vec(),
        responses: names
            .iter()
            .enumerate()
            .map(|(j, name)| {
                let mut values: Vec<Complex64> = frequencies.iter().map(|f| h(j, *f)).collect();
                let mut coherence = vec![f64::NAN; frequencies.len()];
                if j == 0 {
                    values[0] = Complex64::new(f64::NAN, f64::NAN);
                    for (k, c) in coherence.iter_mut().enumerate().skip(1) {
                        *c = 1.0 - 1.0 / (3.0 + k as f64);
                    }
                }
                (name.to_string(), values, coherence)
            })
            .collect(),
    }
}

fn even_lines() -> Vec<f64> {
    (0..10).map(|k| 0.25 * k as f64).collect()
}

fn read(file: &str, text: &str) -> Result<FrfSet, DataError> {
    FrfSet::from_uff_bytes(file, text.as_bytes())
}

/// The message of `text`'s refusal, which must name `file` and `line`.
fn refusal(text: &str, line: usize) -> String {
    let message = read("bad.uff", text).unwrap_err().to_string();
    let place = format!("bad.uff, line {line}: ");
    assert!(message.starts_with(&place), "{message}");
    message[place.len()..].to_string()
}

/// The Fortran E fields: 1/3 as E20.12-like and E13.5, exponents of two
/// digits or three, NaN and infinities spelled so that Fortran, NumPy and Rust read them.
#[test]
fn numbers_are_fortran_fields() {
    assert_eq!(fortran_e(1.0 / 3.0, 20, 11), "   3.33333333333E-01");
    assert_eq!(fortran_e(-1.0 / 3.0, 13, 5), " -3.33333E-01");
    assert_eq!(fortran_e(-2.5e-100, 20, 11), " -2.50000000000E-100");
    assert_eq!(fortran_e(12345.0, 20, 11), "   1.23450000000E+04");
    assert_eq!(fortran_e(f64::NAN, 20, 11), "                 NaN");
    assert_eq!(fortran_e(f64::NEG_INFINITY, 13, 5), "         -Inf");
    assert_eq!(abscissa_field(100.0 / 3.0), " 3.333333E+01");
    assert_eq!(abscissa_field(-0.5), " -5.00000E-01");
}

/// Double precision, even lines: record 7 says complex double (6), 10
/// points, even from 0 in steps of 0.25 Hz; the FRFs come back to 12
/// significant digits (and not exactly, so the text was read), the lines
/// exactly, the NaN line as NaN, the coherence where written and NaN where not.
#[test]
fn double_precision_round_trips_to_twelve_digits() {
    let set = sample(&["a3y_m_s2", "a5z_m_s2"], &even_lines());
    let text = set.to_uff_string("out.uff", UffPrecision::Double).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[2], "a3y_m_s2");
    assert_eq!(lines[3], "force_N");
    assert_eq!(lines[5], MARK_FRF);
    assert_eq!(
        lines[7],
        "    4         0    1         0 NONE               3   2 NONE               0   0"
    );
    assert_eq!(
        lines[8],
        "         6        10         1 0.000000E+00 2.500000E-01 0.000000E+00"
    );
    assert_eq!(
        lines[10],
        "        12    1    0    0 Acceleration         m/s^2               "
    );
    assert_eq!(
        lines[11],
        "        13    0    1    0 Force                N                   "
    );
    // 20 values, 4 a line; the first line's NaN pair, then H_0(0.25).
    let first = h(0, 0.25);
    assert_eq!(
        lines[13],
        format!(
            "{:>20}{:>20}{}{}",
            "NaN",
            "NaN",
            fortran_e(first.re, 20, 11),
            fortran_e(first.im, 20, 11)
        )
    );
    assert_eq!(lines[18], "    -1");
    // Two FRFs and one coherence (the second response has none to write).
    assert_eq!(lines.iter().filter(|l| **l == "    58").count(), 3);
    let back = read("out.uff", &text).unwrap();
    assert_eq!(back.input, "force_N");
    assert_eq!(back.frequencies_hz, set.frequencies_hz);
    let mut largest = 0.0_f64;
    for ((name, h, coherence), (expected_name, expected_h, expected_coherence)) in
        back.responses.iter().zip(&set.responses)
    {
        assert_eq!(name, expected_name);
        for (a, b) in h.iter().zip(expected_h) {
            largest = largest.max(assert_written(a.re, b.re, 12));
            largest = largest.max(assert_written(a.im, b.im, 12));
        }
        for (a, b) in coherence.iter().zip(expected_coherence) {
            assert_written(*a, *b, 12);
        }
    }
    assert!(
        largest > 0.0,
        "every value read back bit for bit: the text was not read"
    );
    assert!(back.responses[1].2.iter().all(|c| c.is_nan()));
}

/// Single precision, uneven lines (one of 10/3 Hz): record 7 says complex
/// single (5), uneven (0); the lines come back to 7 significant digits, the
/// values to 6.
#[test]
fn single_precision_uneven_round_trips_to_six_digits() {
    let lines_hz = [0.5, 1.0, 2.0, 10.0 / 3.0, 7.25];
    let set = sample(&["v2_m_s"], &lines_hz);
    let text = set.to_uff_string("out.uff", UffPrecision::Single).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[8],
        "         5         5         0 0.000000E+00 0.000000E+00 0.000000E+00"
    );
    // (f, re, im) triples, 6 fields of 13 columns a line.
    assert!(lines[14].starts_with(" 2.000000E+00"), "{}", lines[14]);
    assert_eq!(lines[14].len(), 78);
    let back = read("out.uff", &text).unwrap();
    for (a, b) in back.frequencies_hz.iter().zip(&lines_hz) {
        assert_written(*a, *b, 7);
    }
    assert_ne!(back.frequencies_hz[3], lines_hz[3]);
    for (a, b) in back.responses[0].1.iter().zip(&set.responses[0].1) {
        assert_written(a.re, b.re, 6);
        assert_written(a.im, b.im, 6);
    }
    for (a, b) in back.responses[0].2.iter().zip(&set.responses[0].2) {
        assert_written(*a, *b, 6);
    }
}

/// A file without flexarm's mark (ID line 4) gets names from the DOF fields
/// and the ordinate's specific data type, so that the FRF kind still
/// follows; its coherence is still paired by node and direction.
#[test]
fn names_map_to_nodes_and_back() {
    let names = ["a3y_m_s2", "v4_m_s", "d2x_m", "strain7"];
    assert_eq!(
        response_dofs(&names),
        [(3, 2), (4, 0), (2, 1), (7, 0)].map(|(node, direction)| Dof { node, direction })
    );
    // Two alike, or one without a number: every response by its position.
    for names in [["a1_m_s2", "b1_m_s2"], ["a1_m_s2", "tip_m_s2"]] {
        assert_eq!(
            response_dofs(&names),
            [(1, 0), (2, 0)].map(|(node, direction)| Dof { node, direction })
        );
    }
    let set = sample(&names, &even_lines());
    let text = set
        .to_uff_string("out.uff", UffPrecision::Double)
        .unwrap()
        .replace(MARK_FRF, "NONE")
        .replace(MARK_COHERENCE, "NONE");
    let back = read("foreign.uff", &text).unwrap();
    let back_names: Vec<&str> = back.responses.iter().map(|(n, ..)| n.as_str()).collect();
    assert_eq!(back_names, ["n3+y_m_s2", "n4_m_s", "n2+x_m", "n7"]);
    assert_eq!(back.input, "n0_N");
    assert_eq!(kind_of_response(back_names[0]), Some(FrfKind::Accelerance));
    assert_written(back.responses[0].2[4], set.responses[0].2[4], 12);
    assert_eq!(
        dof_name(Dof {
            node: 12,
            direction: -6
        }),
        "n12-rz"
    );
}

/// A dataset 58 FRF with a real ordinate (type 4) reads with zero imaginary
/// parts: flexarm's coherence dataset of 1 − 1/(3 + k), relabelled as an FRF.
#[test]
fn real_frfs_read_with_zero_imaginary_parts() {
    let set = sample(&["a3y_m_s2"], &even_lines());
    let text = set.to_uff_string("x", UffPrecision::Double).unwrap();
    let coherence_record: String = text.lines().skip(19).map(|l| format!("{l}\n")).collect();
    assert!(coherence_record.contains(MARK_COHERENCE));
    let as_frf = coherence_record.replacen("    9         0", "    4         0", 1);
    let back = read("real.uff", &as_frf).unwrap();
    for (k, value) in back.responses[0].1.iter().enumerate().skip(1) {
        assert_written(value.re, 1.0 - 1.0 / (3.0 + k as f64), 12);
        assert_eq!(value.im, 0.0);
    }
    assert!(back.responses[0].2.iter().all(|c| c.is_nan()));
}

/// Binary datasets (58b) of either byte order, double or single precision:
/// one response's values as IEEE 754 bytes after flexarm's ASCII header with
/// record 2 saying so (and record 7 the precision) read back bit for bit
/// (as f32 for single precision), NaN included.
#[test]
fn binary_datasets_of_either_byte_order_and_precision_are_read() {
    let set = sample(&["a3y_m_s2"], &even_lines());
    let header: Vec<String> = one_record().lines().take(13).map(str::to_string).collect();
    for (big_endian, double) in [(true, true), (false, false), (true, false)] {
        let mut bytes = Vec::new();
        let record2 = format!(
            "    58b{:6}{:6}{:12}{:12}",
            if big_endian { 2 } else { 1 },
            2,
            11,
            0
        );
        let record7 = header[8].replacen("         6", if double { "         6" } else { "         5" }, 1);
        for (k, line) in header.iter().enumerate() {
            let line = match k {
                1 => &record2,
                8 => &record7,
                _ => line,
            };
            bytes.extend_from_slice(line.as_bytes());
            bytes.push(b'\n');
        }
        for h in &set.responses[0].1 {
            for x in [h.re, h.im] {
                match (double, big_endian) {
                    (true, true) => bytes.extend_from_slice(&x.to_be_bytes()),
                    (true, false) => bytes.extend_from_slice(&x.to_le_bytes()),
                    (false, true) => bytes.extend_from_slice(&(x as f32).to_be_bytes()),
                    (false, false) => bytes.extend_from_slice(&(x as f32).to_le_bytes()),
                }
            }
        }
        bytes.extend_from_slice(b"\n    -1\n");
        let back = FrfSet::from_uff_bytes("binary.uff", &bytes).unwrap();
        assert_eq!(back.frequencies_hz, set.frequencies_hz);
        for (a, b) in back.responses[0].1.iter().zip(&set.responses[0].1) {
            let expected = if double {
                *b
            } else {
                Complex64::new(f64::from(b.re as f32), f64::from(b.im as f32))
            };
            assert!(
                a == &expected || (a.re.is_nan() && expected.re.is_nan()),
                "{a} against {expected}"
            );
        }
    }
    // A binary dataset of VAX floats is refused on its record 2.
    let mut text = one_record();
    text = text.replacen("    58\n", "    58b     1     1          11         160\n", 1);
    assert_eq!(
        refusal(&text, 2),
        "floating-point format 1: only 2 (IEEE 754) is read"
    );
}

/// The lines of the 10-line, one-response, coherence-free dataset: 1 `-1`,
/// 2 `58`, 3-7 the ID lines, 8 record 6, 9 record 7, 10-13 the axes, 14-18
/// the data, 19 `-1`.
fn one_record() -> String {
    sample(&["a3y_m_s2"], &even_lines())
        .to_uff_string("x", UffPrecision::Double)
        .unwrap()
        .lines()
        .take(19)
        .map(|l| format!("{l}\n"))
        .collect()
}

/// `text` with line `n` (from 1) replaced by `by` (or removed when `None`).
fn with_line(text: &str, n: usize, by: Option<&str>) -> String {
    text.lines()
        .enumerate()
        .filter_map(|(k, l)| if k + 1 == n { by } else { Some(l) })
        .map(|l| format!("{l}\n"))
        .collect()
}

#[test]
fn truncated_records_are_refused_with_their_line() {
    let text = one_record();
    assert_eq!(text.lines().count(), 19);
    // A data line lost: the closing -1 comes 4 values short.
    let reason = refusal(&with_line(&text, 18, None), 18);
    assert!(
        reason.contains("ends here, before its values 17 to 20") && reason.contains("truncated"),
        "{reason}"
    );
    // The file cut inside the data, and inside the header.
    let cut: String = text.lines().take(15).map(|l| format!("{l}\n")).collect();
    let reason = refusal(&cut, 15);
    assert!(
        reason.starts_with("the file ends inside the dataset opened at line 1"),
        "{reason}"
    );
    let reason = refusal(&with_line(&text, 9, Some("    -1")), 9);
    assert!(
        reason.contains("before its data characteristics (record 7)"),
        "{reason}"
    );
    // A binary dataset cut inside its bytes.
    let binary = include_bytes!("../../tests/fixtures/pyuff_even_double_binary.uff");
    let header_end = binary
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(12)
        .unwrap()
        .0;
    let message = FrfSet::from_uff_bytes("bad.uff", &binary[..header_end + 50])
        .unwrap_err()
        .to_string();
    assert!(
        message.starts_with("bad.uff, line 14: the file ends inside the 160 bytes of data"),
        "{message}"
    );
}

#[test]
fn wrong_delimiters_are_refused_with_their_line() {
    let text = one_record();
    assert_eq!(
        refusal(&with_line(&text, 1, Some("    -2")), 1),
        "expected the -1 that opens a dataset, found \"    -2\""
    );
    assert_eq!(
        refusal(&with_line(&text, 19, Some("   -11")), 19),
        "expected the -1 that closes dataset 58 (opened at line 1), found \"   -11\""
    );
    // One more data line than record 7 declares.
    let extra = with_line(&text, 19, Some(&format!("{}\n    -1", fortran_e(1.0, 20, 11))));
    assert!(refusal(&extra, 19).starts_with("expected the -1 that closes dataset 58"));
    // A dataset 151 that never closes.
    let reason = refusal(&format!("{text}    -1\n   151\nmodel\n"), 22);
    assert!(
        reason.contains("without the -1 that closes dataset 151 (opened at line 20)"),
        "{reason}"
    );
}

#[test]
fn words_for_numbers_are_refused_with_their_line() {
    let text = one_record();
    let line15 = text.lines().nth(14).unwrap().to_string();
    let bad = line15.replacen('E', "X", 1);
    let reason = refusal(&with_line(&text, 15, Some(&bad)), 15);
    assert!(reason.ends_with("(value 5) is not a number"), "{reason}");
    let record7 = "         6       ten         1 0.000000E+00 2.500000E-01 0.000000E+00";
    assert_eq!(
        refusal(&with_line(&text, 9, Some(record7)), 9),
        "columns 11-20 (number of points): \"ten\" is not a whole number"
    );
    let record7 = "         3        10         1 0.000000E+00 2.500000E-01 0.000000E+00";
    assert!(refusal(&with_line(&text, 9, Some(record7)), 9).starts_with("ordinate data type 3"));
}

/// Datasets other than 58, and 58s other than FRFs and coherences, are
/// skipped; a file with no FRF is refused.
#[test]
fn other_datasets_are_skipped_and_a_file_without_frfs_refused() {
    let text = one_record();
    let header = "    -1\n   151\nmodel\n    -1\n";
    let time_response = with_line(
        &text,
        8,
        Some(&format!("    1{}", &text.lines().nth(7).unwrap()[5..])),
    );
    let mixed = format!("\n{header}{time_response}{text}");
    let set = read("mixed.uff", &mixed).unwrap();
    assert_eq!(set.responses.len(), 1);
    assert_eq!(set.responses[0].0, "a3y_m_s2");
    assert_eq!(
        read("none.uff", &format!("{header}{time_response}"))
            .unwrap_err()
            .to_string(),
        "none.uff: no FRF (a dataset 58 of function type 4) in the file"
    );
}

#[test]
fn frfs_of_two_references_or_on_other_lines_are_refused_with_their_line() {
    let text = one_record();
    let mut other_input = sample(&["a4y_m_s2"], &even_lines());
    other_input.input = "hammer2z_N".into();
    let other_input = other_input.to_uff_string("x", UffPrecision::Double).unwrap();
    let reason = refusal(&format!("{text}{other_input}"), 27);
    assert!(
        reason.starts_with("the reference \"hammer2z_N\" (node 2, direction 3) is not the first FRF's \"force_N\" (node 0, direction 0)"),
        "{reason}"
    );
    let other_lines = sample(&["a4y_m_s2"], &[1.0, 2.0, 3.0])
        .to_uff_string("x", UffPrecision::Double)
        .unwrap();
    let reason = refusal(&format!("{text}{other_lines}"), 28);
    assert!(
        reason.starts_with("3 lines from 1 Hz, not the 10 lines from 0 Hz of the FRF at line 1"),
        "{reason}"
    );
    let reason = refusal(&format!("{text}{text}"), 27);
    assert!(
        reason.starts_with("a second FRF of the response \"a3y_m_s2\""),
        "{reason}"
    );
}

#[test]
fn too_large_files_and_unwritable_names_are_refused() {
    let text = one_record();
    let error = read_datasets("big.uff", text.as_bytes(), 100).unwrap_err();
    assert_eq!(
        error.to_string(),
        format!("big.uff: {} bytes, more than the limit of 100", text.len())
    );
    let long = "a".repeat(81) + "_m";
    let error = sample(&[&long], &even_lines())
        .to_uff_string("out.uff", UffPrecision::Double)
        .unwrap_err();
    assert!(error.to_string().starts_with("out.uff: the name"), "{error}");
    assert!(
        error
            .to_string()
            .ends_with("longer than the 80 columns of an ID line")
    );
}

#[test]
fn uff_files_are_told_from_csv() {
    assert!(looks_like_uff(b"\n  \n    -1\n    58\n"));
    assert!(!looks_like_uff(b"frequency_hz,a_m_s2_per_force_N_re\n"));
    assert!(!looks_like_uff(b""));
}
