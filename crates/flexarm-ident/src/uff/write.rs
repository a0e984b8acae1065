//! Writing an [`FrfSet`] as UFF dataset 58: the parent module's layout.

use super::*;

/// The ordinates of a dataset: an FRF's complex values or a coherence's real ones.
enum Ordinates<'a> {
    Complex(&'a [Complex64]),
    Real(&'a [f64]),
}

/// One dataset as written: what records 1-11 say and the ordinates.
struct OutRecord<'a> {
    function: i64,
    ids: [&'a str; 5],
    response: Dof,
    reference: Dof,
    ordinate: Axis,
    denominator: Axis,
    ordinates: Ordinates<'a>,
}

/// Appends `record` on the lines `frequencies` (evenly spaced as `spacing` says).
fn write_record(
    out: &mut String,
    record: &OutRecord,
    frequencies: &[f64],
    spacing: Option<(f64, f64)>,
    precision: UffPrecision,
) {
    let double = precision == UffPrecision::Double;
    let complex = matches!(record.ordinates, Ordinates::Complex(_));
    let ordinate_type = match (complex, double) {
        (false, false) => 2,
        (false, true) => 4,
        (true, false) => 5,
        (true, true) => 6,
    };
    out.push_str("    -1\n    58\n");
    for id in record.ids {
        out.push_str(id);
        out.push('\n');
    }
    let (r, f) = (record.response, record.reference);
    out.push_str(&format!(
        "{:5}{:10}{:5}{:10} {:<10}{:10}{:4} {:<10}{:10}{:4}\n",
        record.function, 0, 1, 0, "NONE", r.node, r.direction, "NONE", f.node, f.direction
    ));
    let (start, step) = spacing.unwrap_or((0.0, 0.0));
    out.push_str(&format!(
        "{:10}{:10}{:10}{}{}{}\n",
        ordinate_type,
        frequencies.len(),
        i32::from(spacing.is_some()),
        abscissa_field(start),
        abscissa_field(step),
        abscissa_field(0.0)
    ));
    let frequency = Axis {
        spec: SPEC_FREQUENCY,
        length_exponent: 0,
        force_exponent: 0,
        label: "Frequency",
        units: "Hz",
    };
    for axis in [&frequency, &record.ordinate, &record.denominator, &NO_AXIS] {
        out.push_str(&format!(
            "{:10}{:5}{:5}{:5} {:<20} {:<20}\n",
            axis.spec, axis.length_exponent, axis.force_exponent, 0, axis.label, axis.units
        ));
    }
    let widths = data_widths(double, spacing.is_some(), complex);
    let decimals = if double { 11 } else { 5 };
    // Per line: its frequency (uneven only), then the real part, then the imaginary part (complex only).
    let mut values: Vec<(f64, bool)> = Vec::new();
    for (k, f) in frequencies.iter().enumerate() {
        if spacing.is_none() {
            values.push((*f, true));
        }
        match record.ordinates {
            Ordinates::Complex(h) => values.extend([(h[k].re, false), (h[k].im, false)]),
            Ordinates::Real(v) => values.push((v[k], false)),
        }
    }
    let fields: Vec<String> = values
        .iter()
        .enumerate()
        .map(|(i, (x, abscissa))| {
            if *abscissa {
                abscissa_field(*x)
            } else {
                fortran_e(*x, widths[i % widths.len()], decimals)
            }
        })
        .collect();
    for line in fields.chunks(widths.len()) {
        out.push_str(&line.concat());
        out.push('\n');
    }
    out.push_str("    -1\n");
}

/// Why `name` cannot be an ID line that reads back as itself, if it cannot.
fn id_line_problem(name: &str) -> Option<String> {
    if name.is_empty() || name.trim() != name || name.chars().any(char::is_control) {
        Some(format!(
            "the name {name:?} must be non-empty, without control characters or surrounding blanks"
        ))
    } else if name.len() > ID_LINE_COLUMNS {
        Some(format!(
            "the name {name:?} is longer than the {ID_LINE_COLUMNS} columns of an ID line"
        ))
    } else {
        None
    }
}

impl FrfSet {
    /// The set as UFF dataset 58 text (the module's layout), or why it
    /// cannot be (a name that does not fit an ID line, FRFs not on the
    /// frequency lines); `file` is the destination named in the error.
    pub fn to_uff_string(&self, file: &str, precision: UffPrecision) -> Result<String, DataError> {
        let layout = |reason: String| DataError::Layout {
            file: file.to_string(),
            reason,
        };
        let n = self.frequencies_hz.len();
        for name in std::iter::once(&self.input).chain(self.responses.iter().map(|(n, ..)| n)) {
            if let Some(problem) = id_line_problem(name) {
                return Err(layout(problem));
            }
        }
        if let Some((name, ..)) = self
            .responses
            .iter()
            .find(|(_, h, coherence)| h.len() != n || coherence.len() != n)
        {
            return Err(layout(format!(
                "the response {name:?} does not have one value and one coherence on each of the {n} lines"
            )));
        }
        if n == 0 {
            return Err(layout("no frequency line to write".into()));
        }
        let names: Vec<&str> = self.responses.iter().map(|(n, ..)| n.as_str()).collect();
        let dofs = response_dofs(&names);
        let reference = dof_of_name(&self.input).unwrap_or(Dof {
            node: 0,
            direction: 0,
        });
        let denominator = if self.input.ends_with("_N") {
            Axis {
                spec: SPEC_EXCITATION_FORCE,
                length_exponent: 0,
                force_exponent: 1,
                label: "Force",
                units: "N",
            }
        } else {
            NO_AXIS
        };
        let spacing = even_spacing(&self.frequencies_hz);
        let mut out = String::new();
        for ((name, h, _), dof) in self.responses.iter().zip(&dofs) {
            let record = OutRecord {
                function: FUNCTION_FRF,
                ids: [name.as_str(), &self.input, "NONE", MARK_FRF, "NONE"],
                response: *dof,
                reference,
                ordinate: response_axis(name),
                denominator,
                ordinates: Ordinates::Complex(h),
            };
            write_record(&mut out, &record, &self.frequencies_hz, spacing, precision);
        }
        for ((name, _, coherence), dof) in self.responses.iter().zip(&dofs) {
            if coherence.iter().all(|c| c.is_nan()) {
                continue;
            }
            let record = OutRecord {
                function: FUNCTION_COHERENCE,
                ids: [name.as_str(), &self.input, "NONE", MARK_COHERENCE, "NONE"],
                response: *dof,
                reference,
                ordinate: Axis {
                    label: "Coherence",
                    ..NO_AXIS
                },
                denominator: NO_AXIS,
                ordinates: Ordinates::Real(coherence),
            };
            write_record(&mut out, &record, &self.frequencies_hz, spacing, precision);
        }
        Ok(out)
    }
}
