//! Numbers for aligned text tables in fixed decimals, one number of decimals per
//! column, chosen from the column's values (`0.225°`, never `2.253e-1`,
//! and a zero as `0`, never `0.000e0` or `-6.361e-15`).

/// Decimals that show the smallest non-zero magnitude of `values` with
/// `sig` significant digits (at most 9): `0.2253` with 3 gives 3
/// (`0.225`), `17.78` gives 1 (`17.8`), `0.00123` gives 5.
///
/// ```
/// use gyrolat::num::table::decimals;
/// assert_eq!(decimals(&[Some(0.2253), Some(17.78)], 3), 3);
/// assert_eq!(decimals(&[Some(17.78), None], 3), 1);
/// assert_eq!(decimals(&[Some(0.0)], 3), 0);
/// assert_eq!(decimals(&[Some(-6.361e-15), Some(0.5541)], 3), 3);
/// ```
pub fn decimals(values: &[Option<f64>], sig: i32) -> usize {
    let finite = || {
        values
            .iter()
            .flatten()
            .map(|v| v.abs())
            .filter(|v| v.is_finite())
    };
    // A value below 10⁻⁹ of the column's largest is rounding (an exact
    // zero computed as -6e-15), not a magnitude to show.
    let floor = 1e-9 * finite().fold(0.0, f64::max);
    let small = finite()
        .filter(|&v| v > 0.0 && v >= floor)
        .fold(f64::INFINITY, f64::min);
    if !small.is_finite() {
        return 0;
    }
    let lead = small.log10().floor() as i32;
    (sig - 1 - lead).clamp(0, 9) as usize
}

/// `v` with `d` decimals, `-` for none; a value that rounds to zero is
/// `0` (no sign, no decimals).
///
/// ```
/// use gyrolat::num::table::fixed;
/// assert_eq!(fixed(Some(0.22534), 3), "0.225");
/// assert_eq!(fixed(Some(-6.361e-15), 3), "0");
/// assert_eq!(fixed(None, 3), "-");
/// ```
pub fn fixed(v: Option<f64>, d: usize) -> String {
    match v {
        None => "-".into(),
        Some(x) if !x.is_finite() => format!("{x}"),
        Some(x) => {
            let s = format!("{x:.d$}");
            if s.trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                "0".into()
            } else {
                s
            }
        }
    }
}
