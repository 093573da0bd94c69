//! CSV exporters.

use crate::fig2::Fig2;
use crate::output::num;

/// The columns of `fig2.csv`, in order.
pub const FIG2_COLUMNS: [&str; 14] = [
    "figure",
    "estimator",
    "lat_deg",
    "az_deg",
    "trials",
    "undefined",
    "mc_mean",
    "mc_std",
    "mc_std_lo",
    "mc_std_hi",
    "linear_std",
    "paper_std",
    "mc_mean_se",
    "mc_kurtosis",
];

/// `fig2.csv`: one row per panel, latitude and azimuth; σ values normalised by
/// `σ_U/(kU)`. Empty cells are undefined values; `paper_std` is `inf` where
/// the published formula diverges (eq. 13 at φ = 0, A = ±90°).
pub fn fig2(f: &Fig2) -> Vec<u8> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(FIG2_COLUMNS);
    for r in &f.rows {
        let _ = w.write_record([
            r.figure.name().to_string(),
            r.estimator.name().to_string(),
            num(Some(r.lat_deg)),
            num(Some(r.az_deg)),
            r.trials.to_string(),
            r.undefined.to_string(),
            num(r.mc_mean),
            num(r.mc_std),
            num(r.mc_std_lo),
            num(r.mc_std_hi),
            num(r.linear_std),
            num(Some(r.paper_std)),
            num(r.mc_mean_se),
            num(r.mc_kurtosis),
        ]);
    }
    w.into_inner().unwrap_or_default()
}
