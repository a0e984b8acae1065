//! Reading UFF dataset 58 (ASCII and binary) into an [`FrfSet`]: the parent module's layout.

use super::*;

impl FrfSet {
    /// Reads the FRFs of a UFF file (ASCII or binary dataset 58, the
    /// module's layout) of at most [`MAX_DATA_FILE_BYTES`].
    pub fn from_uff_bytes(file: &str, bytes: &[u8]) -> Result<Self, DataError> {
        frf_set_of_records(file, read_datasets(file, bytes, MAX_DATA_FILE_BYTES)?)
    }
}

/// A dataset 58 as read: where it is, what its records say, its lines and values.
#[derive(Debug)]
pub(super) struct Record {
    /// The line of its opening `-1`; ID line 1 is `start + 2`, record 6 `start + 7`.
    start: usize,
    function: i64,
    ids: Vec<String>,
    response: Dof,
    reference: Dof,
    ordinate_spec: i64,
    denominator_spec: i64,
    complex: bool,
    frequencies: Vec<f64>,
    values: Vec<Complex64>,
}

impl Record {
    fn marked(&self) -> bool {
        self.ids[3] == MARK_FRF || self.ids[3] == MARK_COHERENCE
    }

    /// The response and input names (the module's mapping).
    fn names(&self) -> (String, String) {
        if self.marked() {
            (self.ids[0].clone(), self.ids[1].clone())
        } else {
            (
                dof_name(self.response) + spec_suffix(self.ordinate_spec),
                dof_name(self.reference) + spec_suffix(self.denominator_spec),
            )
        }
    }
}

/// The lines of a file with their numbers, and its bytes for binary data.
struct Cursor<'a> {
    file: &'a str,
    bytes: &'a [u8],
    position: usize,
    /// The number of the line last taken.
    line: usize,
}

impl<'a> Cursor<'a> {
    fn error(&self, line: usize, reason: String) -> DataError {
        DataError::Line {
            file: self.file.to_string(),
            line,
            reason,
        }
    }

    /// The next line, without its end (`\n` or `\r\n`), as text.
    fn next_line(&mut self) -> Result<Option<&'a str>, DataError> {
        if self.position >= self.bytes.len() {
            return Ok(None);
        }
        let rest = &self.bytes[self.position..];
        let end = rest.iter().position(|b| *b == b'\n').unwrap_or(rest.len());
        self.position += (end + 1).min(rest.len());
        self.line += 1;
        let raw = rest[..end].strip_suffix(b"\r").unwrap_or(&rest[..end]);
        std::str::from_utf8(raw)
            .map(Some)
            .map_err(|_| self.error(self.line, "not UTF-8 text".into()))
    }

    /// The next line of the dataset opened at line `start`, which must not be its end.
    fn record_line(&mut self, start: usize, what: &str) -> Result<&'a str, DataError> {
        match self.next_line()? {
            Some(line) if line.trim() != "-1" => Ok(line),
            Some(_) => Err(self.error(
                self.line,
                format!("the dataset opened at line {start} ends here, before its {what}: a truncated record"),
            )),
            None => Err(self.error(
                self.line,
                format!("the file ends inside the dataset opened at line {start}, before its {what}: a truncated record"),
            )),
        }
    }

    /// The dataset's closing `-1`.
    fn closing(&mut self, start: usize, dataset: &str) -> Result<(), DataError> {
        match self.next_line()? {
            Some(line) if line.trim() == "-1" => Ok(()),
            Some(line) => Err(self.error(
                self.line,
                format!(
                    "expected the -1 that closes dataset {dataset} (opened at line {start}), found {line:?}"
                ),
            )),
            None => Err(self.error(
                self.line,
                format!(
                    "the file ends without the -1 that closes dataset {dataset} (opened at line {start})"
                ),
            )),
        }
    }
}

/// Columns `start`.. (from 1) of a line, `width` of them or up to its end.
fn columns(line: &str, start: usize, width: usize) -> &str {
    let from = (start - 1).min(line.len());
    let to = (start - 1 + width).min(line.len());
    line.get(from..to).unwrap_or("")
}

/// A Fortran integer field (blank is zero, as Fortran reads it).
fn int_field(cursor: &Cursor, line: &str, start: usize, width: usize, what: &str) -> Result<i64, DataError> {
    let text = columns(line, start, width).trim();
    if text.is_empty() {
        return Ok(0);
    }
    text.parse().map_err(|_| {
        cursor.error(
            cursor.line,
            format!(
                "columns {start}-{} ({what}): {text:?} is not a whole number",
                start + width - 1
            ),
        )
    })
}

/// A Fortran real field (`1.5E+00`, `1.5D+00`, `NaN`; blank is zero, as
/// Fortran reads it: record 7's start and step of an uneven abscissa).
fn real_field(cursor: &Cursor, text: &str, what: &str) -> Result<f64, DataError> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(0.0);
    }
    text.replace(['D', 'd'], "E")
        .parse()
        .map_err(|_| cursor.error(cursor.line, format!("{text:?} ({what}) is not a number")))
}

/// The datasets 58 of `bytes` (at most `limit` of them), other datasets skipped.
pub(super) fn read_datasets(file: &str, bytes: &[u8], limit: u64) -> Result<Vec<Record>, DataError> {
    if bytes.len() as u64 > limit {
        return Err(DataError::Layout {
            file: file.to_string(),
            reason: format!("{} bytes, more than the limit of {limit}", bytes.len()),
        });
    }
    let mut cursor = Cursor {
        file,
        bytes,
        position: 0,
        line: 0,
    };
    let mut records = Vec::new();
    while let Some(line) = cursor.next_line()? {
        if line.trim().is_empty() {
            continue;
        }
        let start = cursor.line;
        if line.trim() != "-1" {
            return Err(cursor.error(
                start,
                format!("expected the -1 that opens a dataset, found {line:?}"),
            ));
        }
        let number_line = cursor.record_line(start, "dataset number")?;
        let number = int_field(&cursor, number_line, 1, 6, "dataset number")?;
        if number != 58 {
            skip_dataset(&mut cursor, start, number)?;
            continue;
        }
        let binary = match columns(number_line, 7, 1) {
            "b" | "B" => Some(binary_layout(&cursor, number_line)?),
            _ => None,
        };
        records.push(read_58(&mut cursor, start, binary)?);
    }
    Ok(records)
}

/// Past the closing `-1` of a dataset that is not 58.
fn skip_dataset(cursor: &mut Cursor, start: usize, number: i64) -> Result<(), DataError> {
    while let Some(line) = cursor.next_line()? {
        if line.trim() == "-1" {
            return Ok(());
        }
    }
    Err(cursor.error(
        cursor.line,
        format!("the file ends without the -1 that closes dataset {number} (opened at line {start})"),
    ))
}

/// Of a binary dataset (`58b`): whether its numbers are little-endian.
struct Binary {
    little_endian: bool,
}

/// Record 2 of a binary dataset: byte order, IEEE 754 floats, 11 ASCII lines
/// (its count of the data's bytes is not relied on: see [`binary_values`]).
fn binary_layout(cursor: &Cursor, line: &str) -> Result<Binary, DataError> {
    let order = int_field(cursor, line, 8, 6, "byte ordering")?;
    let format = int_field(cursor, line, 14, 6, "floating-point format")?;
    let ascii = int_field(cursor, line, 20, 12, "ASCII lines")?;
    let reason = if !(order == 1 || order == 2) {
        format!("byte ordering {order}: 1 (little-endian) or 2 (big-endian) is read")
    } else if format != 2 {
        format!("floating-point format {format}: only 2 (IEEE 754) is read")
    } else if ascii != 11 {
        format!("{ascii} ASCII lines: dataset 58b has 11")
    } else {
        return Ok(Binary {
            little_endian: order == 1,
        });
    };
    Err(cursor.error(cursor.line, reason))
}

/// Records 3-13 (after record 2) of the dataset 58 opened at line `start`, and its closing `-1`.
fn read_58(cursor: &mut Cursor, start: usize, binary: Option<Binary>) -> Result<Record, DataError> {
    let mut ids = Vec::new();
    for k in 1..=5 {
        ids.push(
            cursor
                .record_line(start, &format!("ID line {k}"))?
                .trim()
                .to_string(),
        );
    }
    let dof = cursor.record_line(start, "DOF identification (record 6)")?;
    let function = int_field(cursor, dof, 1, 5, "function type")?;
    let response = Dof {
        node: int_field(cursor, dof, 42, 10, "response node")?,
        direction: int_field(cursor, dof, 52, 4, "response direction")?,
    };
    let reference = Dof {
        node: int_field(cursor, dof, 67, 10, "reference node")?,
        direction: int_field(cursor, dof, 77, 4, "reference direction")?,
    };
    let data = cursor.record_line(start, "data characteristics (record 7)")?;
    let ordinate_type = int_field(cursor, data, 1, 10, "ordinate data type")?;
    let points = int_field(cursor, data, 11, 10, "number of points")?;
    let spacing = int_field(cursor, data, 21, 10, "abscissa spacing")?;
    let first = real_field(cursor, columns(data, 31, 13), "abscissa minimum")?;
    let step = real_field(cursor, columns(data, 44, 13), "abscissa increment")?;
    let reason = if ![2, 4, 5, 6].contains(&ordinate_type) {
        Some(format!(
            "ordinate data type {ordinate_type}: 2, 4 (real) or 5, 6 (complex, single or double) is read"
        ))
    } else if points < 1 {
        Some(format!("{points} points: one at least"))
    } else if !(spacing == 0 || spacing == 1) {
        Some(format!("abscissa spacing {spacing}: 0 (uneven) or 1 (even)"))
    } else if spacing == 1 && !(first.is_finite() && step.is_finite() && (step > 0.0 || points == 1)) {
        Some(format!(
            "an even abscissa from {first} in steps of {step}: finite, the steps positive"
        ))
    } else {
        None
    };
    if let Some(reason) = reason {
        return Err(cursor.error(cursor.line, reason));
    }
    let mut specs = [0; 2];
    for (k, what) in ["abscissa", "ordinate", "ordinate denominator", "z-axis"]
        .iter()
        .enumerate()
    {
        let line = cursor.record_line(start, &format!("{what} data characteristics"))?;
        let spec = int_field(cursor, line, 1, 10, "specific data type")?;
        if k == 1 || k == 2 {
            specs[k - 1] = spec;
        }
    }
    let (complex, double, even) = (ordinate_type >= 5, matches!(ordinate_type, 4 | 6), spacing == 1);
    let per_line = usize::from(!even) + if complex { 2 } else { 1 };
    let count = (points as usize).saturating_mul(per_line);
    let values = match binary {
        Some(binary) => binary_values(cursor, start, &binary, count, double)?,
        None => ascii_values(cursor, start, data_widths(double, even, complex), count)?,
    };
    cursor.closing(start, "58")?;
    let (frequencies, values) = if even {
        let frequencies = (0..points as usize).map(|k| first + k as f64 * step).collect();
        (frequencies, ordinates(&values, complex))
    } else {
        let frequencies = values.iter().step_by(per_line).copied().collect();
        let ordinates_only: Vec<f64> = values
            .chunks(per_line)
            .flat_map(|tuple| tuple[1..].iter().copied())
            .collect();
        (frequencies, ordinates(&ordinates_only, complex))
    };
    Ok(Record {
        start,
        function,
        ids,
        response,
        reference,
        ordinate_spec: specs[0],
        denominator_spec: specs[1],
        complex,
        frequencies,
        values,
    })
}

/// Real values, or (re, im) pairs, as complex numbers.
fn ordinates(values: &[f64], complex: bool) -> Vec<Complex64> {
    if complex {
        values.chunks(2).map(|p| Complex64::new(p[0], p[1])).collect()
    } else {
        values.iter().map(|v| Complex64::new(*v, 0.0)).collect()
    }
}

/// `count` numbers from the data records in fields of `widths` (repeated).
fn ascii_values(
    cursor: &mut Cursor,
    start: usize,
    widths: &[usize],
    count: usize,
) -> Result<Vec<f64>, DataError> {
    let mut values = Vec::new();
    while values.len() < count {
        let what = format!("values {} to {count}", values.len() + 1);
        let line = cursor.record_line(start, &what)?;
        let mut column = 1;
        for width in widths.iter().cycle() {
            if column > line.len() || values.len() == count {
                break;
            }
            let text = columns(line, column, *width);
            if text.trim().is_empty() {
                break;
            }
            values.push(real_field(cursor, text, &format!("value {}", values.len() + 1))?);
            column += width;
        }
        let rest = line.get(column.saturating_sub(1).min(line.len())..).unwrap_or("");
        if !rest.trim().is_empty() {
            return Err(cursor.error(
                cursor.line,
                format!(
                    "{:?} beyond the {count} values that record 7 declares, or a blank field inside a record",
                    rest.trim()
                ),
            ));
        }
    }
    Ok(values)
}

/// `count` IEEE 754 numbers of 4 or 8 bytes from a binary dataset's data.
fn binary_values(
    cursor: &mut Cursor,
    start: usize,
    binary: &Binary,
    count: usize,
    double: bool,
) -> Result<Vec<f64>, DataError> {
    // The data's length is record 7's: pyuff's record 2 counts a complex
    // dataset's bytes as if it were real, so that count is not relied on.
    let size = if double { 8 } else { 4 };
    let length = count.saturating_mul(size);
    let data = cursor
        .bytes
        .get(cursor.position..cursor.position.saturating_add(length))
        .ok_or_else(|| {
            cursor.error(
                cursor.line + 1,
                format!(
                    "the file ends inside the {length} bytes of data of the dataset opened at line {start}: a truncated record"
                ),
            )
        })?;
    cursor.position += length;
    cursor.line += data.iter().filter(|b| **b == b'\n').count();
    // pyuff puts the closing -1 right after the data; others end the data's line first.
    for end in [&b"\r\n"[..], b"\n"] {
        if cursor.bytes[cursor.position..].starts_with(end) {
            cursor.position += end.len();
            cursor.line += 1;
            break;
        }
    }
    let number = |chunk: &[u8]| -> f64 {
        match (double, binary.little_endian) {
            (true, true) => f64::from_le_bytes(chunk.try_into().unwrap_or([0; 8])),
            (true, false) => f64::from_be_bytes(chunk.try_into().unwrap_or([0; 8])),
            (false, true) => f32::from_le_bytes(chunk.try_into().unwrap_or([0; 4])).into(),
            (false, false) => f32::from_be_bytes(chunk.try_into().unwrap_or([0; 4])).into(),
        }
    };
    Ok(data.chunks_exact(size).map(number).collect())
}

/// The FRF set of the datasets read: the FRFs (function type 4) in file
/// order, each with the coherence (type 9) of its response and reference.
fn frf_set_of_records(file: &str, records: Vec<Record>) -> Result<FrfSet, DataError> {
    let error = |line: usize, reason: String| DataError::Line {
        file: file.to_string(),
        line,
        reason,
    };
    let (frfs, coherences): (Vec<&Record>, Vec<&Record>) = records
        .iter()
        .filter(|r| r.function == FUNCTION_FRF || r.function == FUNCTION_COHERENCE)
        .partition(|r| r.function == FUNCTION_FRF);
    let Some(first) = frfs.first() else {
        return Err(DataError::Layout {
            file: file.to_string(),
            reason: "no FRF (a dataset 58 of function type 4) in the file".into(),
        });
    };
    let (_, input) = first.names();
    let highest = first.frequencies.iter().fold(0.0_f64, |m, f| m.max(f.abs()));
    let same_lines = |r: &Record| {
        r.frequencies.len() == first.frequencies.len()
            && r.frequencies
                .iter()
                .zip(&first.frequencies)
                .all(|(a, b)| (a - b).abs() <= SAME_LINE_TOLERANCE * highest)
    };
    let lines_error = |r: &Record| {
        error(
            r.start + 8,
            format!(
                "{} lines from {} Hz, not the {} lines from {} Hz of the FRF at line {}: every FRF must be on the same lines",
                r.frequencies.len(),
                r.frequencies.first().copied().unwrap_or(f64::NAN),
                first.frequencies.len(),
                first.frequencies.first().copied().unwrap_or(f64::NAN),
                first.start
            ),
        )
    };
    let mut responses: Vec<(String, Vec<Complex64>, Vec<f64>)> = Vec::new();
    for (i, r) in frfs.iter().enumerate() {
        let (name, this_input) = r.names();
        if this_input != input || r.reference != first.reference {
            return Err(error(
                r.start + 7,
                format!(
                    "the reference {this_input:?} (node {}, direction {}) is not the first FRF's {input:?} (node {}, direction {}): FRFs of more than one reference (input) are not read",
                    r.reference.node, r.reference.direction, first.reference.node, first.reference.direction
                ),
            ));
        }
        if !same_lines(r) {
            return Err(lines_error(r));
        }
        if let Some(j) = (0..i).find(|&j| responses[j].0 == name || frfs[j].response == r.response) {
            return Err(error(
                r.start + 7,
                format!(
                    "a second FRF of the response {name:?}, node {} direction {} (the first at line {})",
                    r.response.node, r.response.direction, frfs[j].start
                ),
            ));
        }
        responses.push((name, r.values.clone(), vec![f64::NAN; r.values.len()]));
    }
    let mut paired = vec![None; frfs.len()];
    for c in &coherences {
        let Some(i) = frfs
            .iter()
            .position(|r| r.response == c.response && r.reference == c.reference)
        else {
            continue;
        };
        if let Some(earlier) = paired[i] {
            return Err(error(
                c.start + 7,
                format!(
                    "a second coherence of the FRF at line {} (the first at line {earlier})",
                    frfs[i].start
                ),
            ));
        }
        if c.complex {
            return Err(error(
                c.start + 8,
                "a coherence with a complex ordinate: it is real".into(),
            ));
        }
        if !same_lines(c) {
            return Err(lines_error(c));
        }
        responses[i].2 = c.values.iter().map(|v| v.re).collect();
        paired[i] = Some(c.start);
    }
    Ok(FrfSet {
        input,
        frequencies_hz: first.frequencies.clone(),
        responses,
    })
}
