//! `gyrolat estimate`: azimuth and latitude from a recorded scan.

use std::path::PathBuf;

use super::Result;

use super::allan::Units;
use std::fmt::Write;

use super::{ThreadsArg, bad};
use crate::io::record::parse_scan;
use crate::model::earth::DEG_PER_H;
use crate::studies::estimate::{self as study, dwells};

/// Most samples one recorded scan may have.
pub const MAX_SAMPLES: usize = 100_000_000;

/// Arguments of `estimate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recorded scan: CSV with the header `time_s,az_offset_deg,elev_deg,rate_deg_h`
    /// (or `rate_deg_s`, `rate_rad_s`), one row per sample.
    #[arg(long)]
    pub readings: PathBuf,
    /// Units of the rate column, overriding its header's.
    #[arg(long, value_enum)]
    pub units: Option<Units>,
    /// The sign of the sensor's scale factor (its known polarity): 1 or -1.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub polarity: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Runs `estimate`.
pub fn run(a: Args) -> Result<()> {
    if a.polarity != 1.0 && a.polarity != -1.0 {
        return Err(bad("--polarity", a.polarity, "must be 1 or -1"));
    }
    let origin = a.readings.display().to_string();
    let text = std::fs::read_to_string(&a.readings).map_err(|e| {
        bad(
            "--readings",
            origin.as_str(),
            format!("cannot read it: {e}"),
        )
    })?;
    let (rows, rate_column) = parse_scan(&text, &origin, MAX_SAMPLES)?;
    let units = a.units.unwrap_or(match rate_column.as_str() {
        "rate_deg_s" => Units::DegS,
        "rate_rad_s" => Units::RadS,
        _ => Units::DegH,
    });
    let k = match units {
        Units::DegH => DEG_PER_H,
        Units::DegS => std::f64::consts::PI / 180.0,
        Units::RadS => 1.0,
        Units::None => {
            return Err(bad("--units", "none", "a scan's rates need an angle unit"));
        }
    };
    // The sampling interval: the median step between consecutive samples.
    let mut steps: Vec<f64> = rows.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps.get(steps.len() / 2).copied().unwrap_or(0.0);
    if !(dt.is_finite() && dt > 0.0) {
        return Err(bad(
            "--readings",
            origin.as_str(),
            "time_s must increase from sample to sample",
        ));
    }
    let d = dwells(
        &rows
            .iter()
            .map(|r| (r.time_s, r.az_offset_deg, r.elev_deg, r.rate * k))
            .collect::<Vec<_>>(),
    );
    if let Some(w) = d.iter().find(|w| w.samples.len() < 10) {
        return Err(bad(
            "--readings",
            origin.as_str(),
            format!(
                "the dwell at [{}, {}] starting at {} s has {} samples; each needs at least 10",
                w.az_offset_deg,
                w.elev_deg,
                w.start_s,
                w.samples.len()
            ),
        ));
    }
    let report = study::estimate(&d, 1.0 / dt, a.polarity)?;
    if a.json {
        return super::print(&format!("{}\n", serde_json::to_string_pretty(&report)?));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} dwells at {:.6} Hz; reading σ from the record's own noise ({})",
        origin, report.dwells, report.rate_hz, report.noise_model
    );
    for (i, (w, (u, s))) in d.iter().zip(&report.readings_deg_h).enumerate() {
        let _ = writeln!(
            out,
            "  U{:<3} (az + {:>7.2}°, elev {:>6.2}°): {:>14.6} ± {:.2e} °/h  ({} samples)",
            i + 1,
            w.az_offset_deg,
            w.elev_deg,
            u,
            s,
            w.samples.len()
        );
    }
    let _ = writeln!(out, "\nestimator  quantity     estimate°        std°");
    for e in &report.estimators {
        let f = |x: Option<f64>| x.map_or("undefined".into(), |v| format!("{v:.6}"));
        let _ = writeln!(
            out,
            "{:<10} {:<10} {:>11} {:>11}",
            e.name.name(),
            e.quantity.to_string(),
            f(e.estimate_deg),
            e.std_deg.map_or("-".into(), |v| format!("{v:.3e}"))
        );
    }
    if let Some(c) = report.consistency {
        let _ = writeln!(
            out,
            "\nleast-squares residuals: chi2 = {:.2} on {} dof, p = {:.3}{}",
            c.chi2,
            c.dof,
            c.p_value,
            if c.p_value < 0.01 {
                " — the readings scatter more than their noise explains (drift, turn errors?)"
            } else {
                ""
            }
        );
    }
    super::print(&out)
}
