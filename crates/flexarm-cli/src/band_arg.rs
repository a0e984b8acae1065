//! Argument parsers shared by commands: the frequency band and LSCF orders
//! (`identify modal`, `modal-test`) and the angle grids (`modal-map`, `modal-test --map`).

use flexarm_ident::modal::lscf::MAX_ORDER;

/// `--orders LO:HI`: LSCF model orders, 1 ≤ LO ≤ HI ≤ [`MAX_ORDER`].
pub fn parse_orders(text: &str) -> Result<[usize; 2], String> {
    let (low, high) = text.split_once(':').ok_or("orders are LO:HI")?;
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("{v:?} is not a whole number"))
    };
    let (low, high) = (parse(low)?, parse(high)?);
    if !(1 <= low && low <= high && high <= MAX_ORDER) {
        return Err(format!(
            "the orders {low}:{high} must satisfy 1 <= LO <= HI <= {MAX_ORDER}"
        ));
    }
    Ok([low, high])
}

/// `--band LO:HI` in Hz, 0 ≤ LO < HI.
pub fn parse_band(text: &str) -> Result<[f64; 2], String> {
    let (low, high) = text.split_once(':').ok_or("a band is LO:HI in Hz")?;
    let parse = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| format!("{v:?} is not a number"))
    };
    let (low, high) = (parse(low)?, parse(high)?);
    if !(low >= 0.0 && high > low && high.is_finite()) {
        return Err(format!("the band {low}:{high} Hz must have 0 <= LO < HI"));
    }
    Ok([low, high])
}

/// `FROM:TO:STEP` in degrees, inclusive of TO when it falls on the grid
/// ([`flexarm_report::modal_map::parse_grid`]); the error names `flag`.
pub fn grid(flag: &str, text: &str) -> anyhow::Result<Vec<f64>> {
    flexarm_report::modal_map::parse_grid(text).map_err(|e| anyhow::anyhow!("{flag} {e}"))
}
