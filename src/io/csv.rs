//! CSV exporters.

use crate::io::{ExportError, num};
use crate::studies::fig2::Fig2;

/// The columns of `fig2.csv`, in order.
pub const FIG2_COLUMNS: [&str; 15] = [
    "figure",
    "estimator",
    "lat_deg",
    "az_deg",
    "trials",
    "undefined",
    "mc_mean_norm",
    "mc_std_norm",
    "mc_std_lo_norm",
    "mc_std_hi_norm",
    "first_order_std_norm",
    "published_std_norm",
    "mc_mean_se_norm",
    "mc_kurtosis",
    "second_order_mean_norm",
];

/// `fig2.csv`: one row per panel, latitude and azimuth; σ values and means
/// normalised by `σ_U/(kU)` (the `_norm` columns). Empty cells are undefined values; `published_std_norm` is `inf` where
/// the published formula diverges (eq. 13 at φ = 0, A = ±90°).
pub fn fig2(f: &Fig2) -> Result<Vec<u8>, ExportError> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    w.write_record(FIG2_COLUMNS)?;
    for r in &f.rows {
        w.write_record([
            r.figure.name().to_string(),
            r.estimator.name().to_string(),
            num(Some(r.lat_deg)),
            num(Some(r.az_deg)),
            r.trials.to_string(),
            r.undefined.to_string(),
            num(r.mc_mean_norm),
            num(r.mc_std_norm),
            num(r.mc_std_lo_norm),
            num(r.mc_std_hi_norm),
            num(r.first_order_std_norm),
            num(Some(r.published_std_norm)),
            num(r.mc_mean_se_norm),
            num(r.mc_kurtosis),
            num(r.second_order_mean_norm),
        ])?;
    }
    finish(w)
}

/// `sweep.csv`: one row per cell and estimator, angles in degrees, a column
/// per swept parameter after `az_deg`, and after `first_order_systematic_deg`
/// one `first_order_systematic_deg[key]` per systematic sensor or scan error
/// the study sets, then `sensitivity_deg_per_unit[key]` for each, and last
/// `published_std_deg`, `first_order_in_ci`, `second_order_mean_deg`,
/// `expected_mean_deg`. Empty cells are undefined values; `published_std_deg` is
/// `inf` where the published formula diverges.
pub fn sweep(
    study: &crate::studies::spec::Study,
    rows: &[crate::studies::sweep::Row],
) -> Result<Vec<u8>, ExportError> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    let mut head: Vec<String> = ["estimator", "quantity", "lat_deg", "az_deg"]
        .map(String::from)
        .to_vec();
    head.extend(study.swept().map(|(p, _)| p.key().to_string()));
    head.extend(
        [
            "trials",
            "undefined",
            "mc_mean_deg",
            "mc_mean_se_deg",
            "mc_std_deg",
            "mc_std_lo_deg",
            "mc_std_hi_deg",
            "mc_rms_deg",
            "mc_max_abs_err_deg",
            "noise_free_err_deg",
            "first_order_std_deg",
            "first_order_systematic_deg",
        ]
        .map(String::from),
    );
    let keys = study.systematic_keys();
    head.extend(
        keys.iter()
            .map(|k| format!("first_order_systematic_deg[{k}]")),
    );
    head.extend(
        keys.iter()
            .map(|k| format!("sensitivity_deg_per_unit[{k}]")),
    );
    head.extend(
        [
            "published_std_deg",
            "first_order_in_ci",
            "second_order_mean_deg",
            "expected_mean_deg",
        ]
        .map(String::from),
    );
    w.write_record(&head)?;
    for r in rows {
        let mut rec = vec![
            r.estimator.name().to_string(),
            r.quantity.to_string(),
            num(Some(r.lat_deg)),
            num(Some(r.az_deg)),
        ];
        rec.extend(r.params.iter().map(|&v| num(Some(v))));
        rec.extend([
            r.trials.to_string(),
            r.undefined.to_string(),
            num(r.mc_mean_deg),
            num(r.mc_mean_se_deg),
            num(r.mc_std_deg),
            num(r.mc_std_lo_deg),
            num(r.mc_std_hi_deg),
            num(r.mc_rms_deg),
            num(r.mc_max_abs_err_deg),
            num(r.noise_free_err_deg),
            num(r.first_order_std_deg),
            num(r.first_order_systematic_deg),
        ]);
        rec.extend(r.first_order_systematic_by_deg.iter().map(|&v| num(v)));
        rec.extend(r.sensitivity_deg_per_unit.iter().map(|&v| num(v)));
        rec.extend([
            num(r.published_std_deg),
            r.first_order_in_ci.map_or(String::new(), |b| b.to_string()),
            num(r.second_order_mean_deg),
            num(r.expected_mean_deg),
        ]);
        w.write_record(&rec)?;
    }
    finish(w)
}

/// Any flat records as CSV, one column per field (headers from the field
/// names; `None` and NaN are empty cells, as in every CSV gyrolat writes).
pub fn records<T: serde::Serialize>(rows: &[T]) -> Result<Vec<u8>, ExportError> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    blank_nan(&finish(w)?)
}

/// The CSV `bytes` with every `NaN` field (what serde writes for an
/// undefined float) emptied.
fn blank_nan(bytes: &[u8]) -> Result<Vec<u8>, ExportError> {
    let mut r = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes);
    let mut w = ::csv::Writer::from_writer(Vec::new());
    for rec in r.byte_records() {
        let rec = rec?;
        w.write_record(rec.iter().map(|f| if f == b"NaN" { &b""[..] } else { f }))?;
    }
    finish(w)
}

/// The bytes a CSV writer holds, once flushed.
fn finish(w: ::csv::Writer<Vec<u8>>) -> Result<Vec<u8>, ExportError> {
    w.into_inner()
        .map_err(|e| ExportError::Csv(e.into_error().into()))
}
