//! FRFs as Universal File Format dataset 58 (docs/data-formats.md, "FRFs as
//! UFF"), the exchange format of modal-test software, beside the CSV of
//! [`crate::data`].
//!
//! A dataset is `-1`, `58`, eleven header records, the data records and `-1`.
//! [`FrfSet::to_uff_string`] writes one dataset per response (function type 4,
//! the FRF) and one per response whose coherence is defined anywhere
//! (function type 9), in the standard's Fortran formats: complex double
//! precision (ordinate type 6, 4E20.12: 12 significant digits) or complex
//! single (type 5, 6E13.5: 6 digits), evenly spaced lines where the
//! frequencies are (else uneven, each line with its frequency). Frequencies
//! are written in their 13-column fields with 7 significant digits.
//!
//! Names: ID line 1 holds the response name, ID line 2 the input name and ID
//! line 4 the mark `flexarm FRF` (or `flexarm coherence`), so that a file
//! flexarm wrote reads back with the same names. The DOF fields carry the
//! number in each name as the node and the letter after it as the direction
//! (`a3y_m_s2`: node 3, +Y) for other software; where that leaves two
//! responses alike, the responses are nodes 1, 2, … in order, direction 0.
//! A file without the mark gets names from its DOF fields and the ordinate's
//! specific data type: `n3+y_m_s2` (acceleration), `_m_s` (velocity), `_m`
//! (displacement), the input `n1+z_N` (force), so that
//! [`crate::data::kind_of_response`] still tells the FRF kind.
//!
//! [`FrfSet::from_uff_bytes`] reads ASCII and binary (`58b`, IEEE 754) dataset
//! 58 with even or uneven abscissa, real or complex ordinate, single or double
//! precision; other datasets (151, 164, …) and other function types are
//! skipped. Coherence is paired with the FRF of the same response and
//! reference node and direction; an FRF without one has NaN coherence.

use crate::Complex64;
use crate::data::{DataError, FrfSet, MAX_DATA_FILE_BYTES, kind_of_response};
use crate::modal::FrfKind;

/// Function type (record 6) of a frequency response function.
const FUNCTION_FRF: i64 = 4;
/// Function type (record 6) of an ordinary coherence.
const FUNCTION_COHERENCE: i64 = 9;
/// ID line 4 of a dataset whose ID lines 1 and 2 are flexarm's response and input names.
const MARK_FRF: &str = "flexarm FRF";
/// ID line 4 of flexarm's coherence datasets.
const MARK_COHERENCE: &str = "flexarm coherence";
/// Columns of an ID line.
const ID_LINE_COLUMNS: usize = 80;
/// How far two records' frequency lines may differ and still be one set, as
/// a fraction of the highest frequency (a line of 100 Hz written with 7
/// significant digits in one record and computed from an even spacing in
/// another differ by about 1e-7 of it).
const SAME_LINE_TOLERANCE: f64 = 1e-6;

/// Specific data types (records 8-11, field 1) that flexarm writes and reads.
const SPEC_UNKNOWN: i64 = 0;
const SPEC_DISPLACEMENT: i64 = 8;
const SPEC_REACTION_FORCE: i64 = 9;
const SPEC_VELOCITY: i64 = 11;
const SPEC_ACCELERATION: i64 = 12;
const SPEC_EXCITATION_FORCE: i64 = 13;
const SPEC_FREQUENCY: i64 = 18;

/// The precision of the ordinates written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UffPrecision {
    /// Ordinate types 5 and 2, 6E13.5: 6 significant digits.
    Single,
    /// Ordinate types 6 and 4, 4E20.12: 12 significant digits.
    Double,
}

/// A node and direction of record 6 (direction 1-3 ±X, Y, Z; 4-6 rotations; 0 scalar).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Dof {
    node: i64,
    direction: i64,
}

/// Where the number in a name is its node and the letter after it its
/// direction: `a3y_m_s2` is node 3, +Y; `a1_m_s2` node 1, scalar.
fn dof_of_name(name: &str) -> Option<Dof> {
    let start = name.find(|c: char| c.is_ascii_digit())?;
    let digits: String = name[start..].chars().take_while(char::is_ascii_digit).collect();
    let node = digits.parse().ok().filter(|_| digits.len() <= 9)?;
    let direction = match name[start + digits.len()..].chars().next() {
        Some('x' | 'X') => 1,
        Some('y' | 'Y') => 2,
        Some('z' | 'Z') => 3,
        _ => 0,
    };
    Some(Dof { node, direction })
}

/// The DOFs written for `names`: from the names where every name has one and
/// no two are alike, else nodes 1, 2, … in order, direction 0.
fn response_dofs(names: &[&str]) -> Vec<Dof> {
    let parsed: Option<Vec<Dof>> = names.iter().map(|n| dof_of_name(n)).collect();
    match parsed {
        Some(dofs) if (1..dofs.len()).all(|i| !dofs[..i].contains(&dofs[i])) => dofs,
        _ => (1..=names.len() as i64)
            .map(|node| Dof { node, direction: 0 })
            .collect(),
    }
}

/// `n3+y` for node 3, direction 2: the start of a name read from a file without flexarm's mark.
fn dof_name(dof: Dof) -> String {
    let axis = match dof.direction.abs() {
        0 => return format!("n{}", dof.node),
        1 => "x",
        2 => "y",
        3 => "z",
        4 => "rx",
        5 => "ry",
        6 => "rz",
        _ => return format!("n{}d{}", dof.node, dof.direction),
    };
    let sign = if dof.direction < 0 { '-' } else { '+' };
    format!("n{}{sign}{axis}", dof.node)
}

/// One of records 8-11: specific data type, unit exponents (length, force,
/// temperature), axis label and units label.
#[derive(Clone, Copy)]
struct Axis {
    spec: i64,
    length_exponent: i64,
    force_exponent: i64,
    label: &'static str,
    units: &'static str,
}

const NO_AXIS: Axis = Axis {
    spec: SPEC_UNKNOWN,
    length_exponent: 0,
    force_exponent: 0,
    label: "NONE",
    units: "NONE",
};

/// The ordinate (numerator) axis of an FRF of a response with this name.
fn response_axis(name: &str) -> Axis {
    let (spec, label, units) = match kind_of_response(name) {
        Some(FrfKind::Receptance) => (SPEC_DISPLACEMENT, "Displacement", "m"),
        Some(FrfKind::Mobility) => (SPEC_VELOCITY, "Velocity", "m/s"),
        Some(FrfKind::Accelerance) => (SPEC_ACCELERATION, "Acceleration", "m/s^2"),
        None => return NO_AXIS,
    };
    Axis {
        spec,
        length_exponent: 1,
        force_exponent: 0,
        label,
        units,
    }
}

/// The unit suffix of a name read from a file without flexarm's mark, from a
/// specific data type: `_m`, `_m_s`, `_m_s2`, `_N`, or none.
fn spec_suffix(spec: i64) -> &'static str {
    match spec {
        SPEC_DISPLACEMENT => "_m",
        SPEC_VELOCITY => "_m_s",
        SPEC_ACCELERATION => "_m_s2",
        SPEC_EXCITATION_FORCE | SPEC_REACTION_FORCE => "_N",
        _ => "",
    }
}

/// `x` as a Fortran E field of `width` columns with `decimals` digits after
/// the point (`1.23456789012E+00`, right-justified); NaN and infinities as
/// `NaN`, `Inf` and `-Inf`, which Fortran 2003, NumPy and Rust read.
fn fortran_e(x: f64, width: usize, decimals: usize) -> String {
    let text = if x.is_nan() {
        "NaN".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "Inf" } else { "-Inf" }.to_string()
    } else {
        let rust = format!("{x:.decimals$e}");
        let (mantissa, exponent) = rust.split_once('e').unwrap_or((&rust, "0"));
        let exponent: i32 = exponent.parse().unwrap_or(0);
        let sign = if exponent < 0 { '-' } else { '+' };
        format!("{mantissa}E{sign}{:02}", exponent.abs())
    };
    format!("{text:>width$}")
}

/// An abscissa (frequency) in a 13-column field: 7 significant digits, one
/// more than E13.5, while the field keeps a blank before the number.
fn abscissa_field(x: f64) -> String {
    fortran_e(x, 13, if x < 0.0 { 5 } else { 6 })
}

/// The Fortran format of a dataset's data records: the field widths of one
/// record, repeated over the values (abscissa, real, imaginary as the case has them).
fn data_widths(double: bool, even: bool, complex: bool) -> &'static [usize] {
    match (double, even, complex) {
        (false, ..) => &[13; 6],
        (true, true, _) => &[20; 4],
        (true, false, false) => &[13, 20, 13, 20],
        (true, false, true) => &[13, 20, 20],
    }
}

/// The start and step of `frequencies` if they are evenly spaced (to 1e-9
/// of the highest), for the even-abscissa form.
fn even_spacing(frequencies: &[f64]) -> Option<(f64, f64)> {
    let (first, last) = (*frequencies.first()?, *frequencies.last()?);
    if frequencies.len() < 2 {
        return None;
    }
    let step = (last - first) / (frequencies.len() - 1) as f64;
    let tolerance = 1e-9 * first.abs().max(last.abs());
    let even = step > 0.0
        && frequencies
            .iter()
            .enumerate()
            .all(|(k, f)| (f - (first + k as f64 * step)).abs() <= tolerance);
    even.then_some((first, step))
}
/// Whether `bytes` look like a UFF file: the first non-blank line is `-1`.
pub fn looks_like_uff(bytes: &[u8]) -> bool {
    bytes
        .split(|b| *b == b'\n')
        .map(|line| line.trim_ascii())
        .find(|line| !line.is_empty())
        == Some(b"-1")
}

mod read;
mod write;

#[cfg(test)]
mod tests;
