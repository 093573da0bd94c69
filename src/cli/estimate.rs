//! `gyrolat estimate`: azimuth and latitude from a recorded scan.

use std::fmt::Write;
use std::path::PathBuf;

use super::Result;
use super::{ThreadsArg, bad, load, memory, progress};
use crate::io::record::{RATE_COLUMNS, read_scan};
use crate::model::earth::DEG_PER_H;
use crate::studies::estimate::{self as study, EstimateRequest, NoiseSource};

/// Most samples one recorded scan may have.
pub const MAX_SAMPLES: usize = 100_000_000;

/// Units of a scan's rate column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RateUnits {
    /// Degrees per hour.
    DegH,
    /// Degrees per second.
    DegS,
    /// Radians per second.
    RadS,
}

impl RateUnits {
    fn to_rad_s(self) -> f64 {
        match self {
            RateUnits::DegH => DEG_PER_H,
            RateUnits::DegS => std::f64::consts::PI / 180.0,
            RateUnits::RadS => 1.0,
        }
    }
}

/// The noise model behind the σ when no sensor is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum NoiseArg {
    /// The IEEE model fitted to the record's own dwells.
    Fit,
    /// Independent dwells, their own scatter.
    White,
}

/// Arguments of `estimate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recorded scan: CSV with a header naming `time_s,az_offset_deg,elev_deg`
    /// and `rate_deg_h` (or `rate_deg_s`, `rate_rad_s`), optionally
    /// `position`, one row per sample (gzip-compressed read as it is).
    #[arg(long)]
    pub readings: PathBuf,
    /// Units of the rate column, overriding its header's.
    #[arg(long, value_enum)]
    pub units: Option<RateUnits>,
    /// The sign of the sensor's scale factor (its known polarity): 1 or -1.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub polarity: f64,
    /// The sensor's noise model (a sensor file, e.g. from `gyrolat allan`): σ from its covariance.
    #[arg(long = "sensor", value_name = "FILE")]
    pub sensor_file: Option<PathBuf>,
    /// A study file whose `[sensor]` is the noise model.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Without a sensor: the model fitted to the record (fit) or independent dwells (white).
    #[arg(long, value_enum, default_value = "fit")]
    pub noise: NoiseArg,
    /// Dwells are told apart where the angles move more than this, degrees
    /// (default from the data's resolution).
    #[arg(long, allow_negative_numbers = true)]
    pub angle_tol_deg: Option<f64>,
    /// Seconds dropped at the start of each dwell (settling after a turn).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub settle_s: f64,
    /// The believed latitude, degrees (for two_pos_az).
    #[arg(long, allow_negative_numbers = true)]
    pub lat: Option<f64>,
    /// The believed scale factor (for two_pos_az).
    #[arg(long, allow_negative_numbers = true)]
    pub scale_factor: Option<f64>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Bytes a sample takes while it is read and grouped.
const BYTES_PER_SAMPLE: u64 = 96;

/// Runs `estimate`.
pub fn run(a: Args) -> Result<()> {
    if let (Ok(meta), Some(avail)) = (std::fs::metadata(&a.readings), memory::available(1)) {
        // A row is at least 8 bytes ("0,0,0,0\n").
        let rows = (meta.len() / 8).min(MAX_SAMPLES as u64);
        if rows * BYTES_PER_SAMPLE > avail {
            return Err(bad(
                "--readings",
                a.readings.display().to_string(),
                format!(
                    "up to {rows} samples would need about {} of memory, more than the {} this process may use",
                    memory::show_bytes(rows * BYTES_PER_SAMPLE),
                    memory::show_bytes(avail)
                ),
            ));
        }
    }
    let noise = match (&a.sensor_file, &a.config) {
        (Some(p), None) => NoiseSource::Sensor(
            crate::io::study_file::load_sensor_file(p)?.errors()?,
            p.display().to_string(),
        ),
        (None, Some(_)) => {
            let file = load(&a.config)?;
            let study = super::one_valued(&file)?;
            NoiseSource::Sensor(
                study.sensor_errors(&study.cell(0)),
                format!(
                    "[sensor] of {}",
                    a.config
                        .as_ref()
                        .map_or(String::new(), |p| p.display().to_string())
                ),
            )
        }
        (Some(_), Some(_)) => {
            return Err(bad(
                "--sensor",
                "given",
                "give the noise model once: --sensor or --config",
            ));
        }
        (None, None) => match a.noise {
            NoiseArg::Fit => NoiseSource::Fitted,
            NoiseArg::White => NoiseSource::White,
        },
    };
    let scan = read_scan(&a.readings, MAX_SAMPLES, super::signals::stopped)?;
    let units = a.units.unwrap_or(match scan.rate_column.as_str() {
        "rate_deg_s" => RateUnits::DegS,
        "rate_rad_s" => RateUnits::RadS,
        _ => RateUnits::DegH,
    });
    debug_assert!(RATE_COLUMNS.contains(&scan.rate_column.as_str()));
    let k = units.to_rad_s();
    let samples = scan.estimate_samples(k);
    drop(scan);
    let req = EstimateRequest::new(
        samples,
        a.polarity,
        a.angle_tol_deg,
        a.settle_s,
        noise,
        a.lat,
        a.scale_factor,
    )?;
    // On a thread of its own: a signal ends the run within a second,
    // however long the noise model's set-up takes.
    let (ctl, _) = progress::control(0);
    let report = super::signals::interruptible(move || Ok(study::estimate(&req, &ctl)?))?;
    if a.json {
        return super::print(&format!("{}\n", serde_json::to_string_pretty(&report)?));
    }
    super::print(&to_text(&a.readings.display().to_string(), &report))
}

/// The terminal table.
fn to_text(origin: &str, report: &study::EstimateReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} dwells ({}) at {:.6} Hz, {} samples dropped (settling, transitions)\nσ from {}",
        crate::io::input::one_line(origin),
        report.dwells.len(),
        report.grouping,
        report.rate_hz,
        report.dropped_samples,
        report.noise_model
    );
    for (i, w) in report.dwells.iter().enumerate().take(40) {
        let _ = writeln!(
            out,
            "  U{:<4} (az + {:>8.3}°, elev {:>7.3}°{}): {:>14.6} ± {:.2e} °/h  ({} samples)",
            i + 1,
            w.az_offset_deg,
            w.elev_deg,
            if w.sweep_deg != 0.0 {
                format!(", sweeping {:.3}°", w.sweep_deg)
            } else {
                String::new()
            },
            w.value_deg_h,
            w.std_deg_h,
            w.samples
        );
    }
    if report.dwells.len() > 40 {
        let _ = writeln!(
            out,
            "  ... {} more (--json lists them all)",
            report.dwells.len() - 40
        );
    }
    let _ = writeln!(
        out,
        "\nestimator   quantity   estimate (°)   first-order σ (°)"
    );
    for e in &report.estimators {
        let f = |x: Option<f64>, d: usize| x.map_or("undefined".into(), |v| format!("{v:.d$}"));
        let _ = writeln!(
            out,
            "{:<11} {:<10} {:>12} {:>18}",
            e.estimator.name(),
            e.quantity.to_string(),
            f(e.estimate_deg, 4),
            f(e.first_order_std_deg, 4)
        );
    }
    for (id, why) in &report.unavailable {
        let _ = writeln!(out, "{:<11} not available: {why}", id.name());
    }
    if let Some(c) = report.consistency {
        let _ = writeln!(
            out,
            "\ngeneralised least-squares residuals: chi2 = {:.2} on {} dof, p = {:.3}{}",
            c.chi2,
            c.dof,
            c.p_value,
            if c.p_value < 0.01 {
                " — the readings scatter more than the noise model explains (drift, turn errors, another noise?)"
            } else {
                ""
            }
        );
    }
    out
}
