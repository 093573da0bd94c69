//! `gyrolat allan`: the Allan analysis of a user's own static record.

use std::path::PathBuf;

use super::Result;

use super::{Files, ThreadsArg, bad, lock_output, memory, progress, signals, write_and_print};
use crate::io::input::one_line;
use crate::io::record::{Column, StaticOptions, read_static};
use crate::io::study_file::sensor_toml;
use crate::io::{self, manifest};
use crate::model::earth::{ARCSEC, DEG_PER_H};
use crate::model::imperfections::{DEG_H_PER_H, DEG_H_PER_RT_H, DEG_PER_RT_H, Term};
use crate::num::allan::{FitOptions, Noise};
use crate::num::gauss_markov::gm_adev_peak;
use crate::studies::allan::{self as study, AllanRequest, LEVEL, RecordKind, ieee_unit, name};

/// Most values one record may have (8 bytes each, plus the analysis' copies).
pub const MAX_SAMPLES: usize = 100_000_000;

/// Longest gap a record may have before it is refused: the share of the
/// record's span its gaps miss.
pub const MAX_GAP_SHARE: f64 = 0.01;

/// Units of a record's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Units {
    /// Rates in degrees per hour.
    DegH,
    /// Rates in degrees per second.
    DegS,
    /// Rates in radians per second.
    RadS,
    /// No conversion: the Allan deviation comes out in the record's units
    /// (e.g. a frequency in Hz, or fractional frequency).
    None,
    /// Angle increments in degrees (with `--increments`).
    Deg,
    /// Angle increments in radians (with `--increments`).
    Rad,
    /// Angle increments in arcseconds (with `--increments`).
    Arcsec,
}

impl Units {
    /// Whether these are angles (increments) rather than rates.
    fn is_angle(self) -> bool {
        matches!(self, Units::Deg | Units::Rad | Units::Arcsec)
    }

    /// rad/s (rad for angles; the record's unit for `none`) per unit of the record.
    fn to_si(self) -> f64 {
        match self {
            Units::DegH => DEG_PER_H,
            Units::DegS | Units::Deg => std::f64::consts::PI / 180.0,
            Units::RadS | Units::None | Units::Rad => 1.0,
            Units::Arcsec => ARCSEC,
        }
    }
}

/// Arguments of `allan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The record: one value a line, or a CSV/whitespace table with a
    /// header (`#` comments allowed; gzip-compressed read as it is).
    #[arg(long)]
    pub input: PathBuf,
    /// Sampling rate, Hz (or give --time-column).
    #[arg(long, allow_negative_numbers = true)]
    pub rate_hz: Option<f64>,
    /// The column holding each sample's time, s: gives the sampling rate
    /// (its median step) and finds gaps (reported; refused beyond 1 % of the record).
    #[arg(long)]
    pub time_column: Option<String>,
    /// Units of the values: deg-h, deg-s, rad-s or none for rates (default
    /// deg-h); deg, rad or arcsec for --increments (default deg).
    #[arg(long, value_enum)]
    pub units: Option<Units>,
    /// The column holding the values: its header name, or its number from 1.
    #[arg(long)]
    pub column: Option<String>,
    /// The values are angle increments per sample, not rates.
    #[arg(long)]
    pub increments: bool,
    /// Shortest τ fitted, s (e.g. above a sensor's filter).
    #[arg(long, allow_negative_numbers = true)]
    pub tau_min_s: Option<f64>,
    /// Longest τ fitted, s (default: the longest with two degrees of freedom).
    #[arg(long, allow_negative_numbers = true)]
    pub tau_max_s: Option<f64>,
    /// Also fit a Gauss–Markov bias (correlation time from the fit).
    #[arg(long)]
    pub gauss_markov: bool,
    /// Simulated records for the coefficients' uncertainty (0: the fit's covariance).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    pub bootstrap: i64,
    /// Seed of the simulated records.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "allan")]
    pub out: PathBuf,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Bytes per value the analysis holds at its peak: the values, the angle
/// and, per thread, a bootstrap record and its angle.
fn bytes_per_value(threads: usize) -> u64 {
    8 + 8 + 8 + 16 * threads as u64
}

/// Runs `allan`.
pub fn run(a: Args) -> Result<()> {
    let units = a.units.unwrap_or(if a.increments {
        Units::Deg
    } else {
        Units::DegH
    });
    if a.increments && !units.is_angle() {
        return Err(bad(
            "--units",
            format!("{units:?}").to_lowercase(),
            "--increments reads angles per sample: give deg, rad or arcsec (deg-h, deg-s, rad-s and none are rates)",
        ));
    }
    if !a.increments && units.is_angle() {
        return Err(bad(
            "--units",
            format!("{units:?}").to_lowercase(),
            "an angle unit: give --increments for angle increments, or a rate unit (deg-h, deg-s, rad-s, none)",
        ));
    }
    let bootstrap = usize::try_from(a.bootstrap)
        .map_err(|_| bad("--bootstrap", a.bootstrap, "must be in 0..=1000"))?;
    // Memory before reading: the record's size bounds its values.
    let threads = rayon::current_num_threads();
    if let (Ok(meta), Some(avail)) = (std::fs::metadata(&a.input), memory::available(threads)) {
        // At least two bytes a value (a digit and a newline); gzip unknown.
        let values = (meta.len() / 2).min(MAX_SAMPLES as u64);
        let need = values * bytes_per_value(threads);
        if need > avail && !is_gzip(&a.input) {
            return Err(bad(
                "--input",
                a.input.display().to_string(),
                format!(
                    "up to {values} values would need about {} of memory, more than the {} this process may use",
                    memory::show_bytes(need),
                    memory::show_bytes(avail)
                ),
            ));
        }
    }
    let opts = StaticOptions {
        column: a.column.as_deref().map(Column::parse),
        time_column: a.time_column.as_deref().map(Column::parse),
        max: MAX_SAMPLES,
    };
    let rec = read_static(&a.input, &opts, super::signals::stopped)?;
    let origin = a.input.display().to_string();
    let rate_hz = match (&rec.times, a.rate_hz) {
        (Some(t), None) => {
            let missing = t.missing_s();
            if missing > MAX_GAP_SHARE * t.span_s {
                let (line, at, len) = t.gaps[0];
                return Err(bad(
                    "--input",
                    origin.as_str(),
                    format!(
                        "{} gaps miss {:.3} s of {:.3} s (more than {} %), the first {len} s long before line {line} (t = {at} s): an Allan variance needs evenly spaced samples; split the record at its gaps",
                        t.gaps.len(),
                        missing,
                        t.span_s,
                        100.0 * MAX_GAP_SHARE
                    ),
                ));
            }
            1.0 / t.step_s
        }
        (None, Some(r)) => r,
        (Some(_), Some(_)) => {
            return Err(bad(
                "--rate-hz",
                a.rate_hz.unwrap_or(0.0),
                "given with --time-column, which gives the rate: give one",
            ));
        }
        (None, None) => {
            return Err(bad(
                "--rate-hz",
                "missing",
                "give the sampling rate, or --time-column naming the samples' times",
            ));
        }
    };
    // Increments per sample become rates: divide by the sampling interval.
    let k = units.to_si() * if a.increments { rate_hz } else { 1.0 };
    let kind = if units == Units::None {
        RecordKind::Raw
    } else {
        RecordKind::RateRadS
    };
    let req = AllanRequest::new(
        rec.deltas.iter().map(|d| d * k).collect(),
        rate_hz,
        kind,
        bootstrap,
        a.seed,
        FitOptions {
            tau_min_s: a.tau_min_s,
            tau_max_s: a.tau_max_s,
            gauss_markov: a.gauss_markov,
            ..FitOptions::default()
        },
    )?;
    drop(rec.deltas);
    let _lock = lock_output(&a.out)?;
    let (ctl, bar) = progress::control(bootstrap as u64);
    // On a thread of its own: a signal ends the run within a second.
    let report = signals::interruptible(move || Ok(study::analyse(&req, &ctl)?))?;
    progress::finish(bar);
    let gaps = rec.times.as_ref().map_or(0, |t| t.gaps.len());
    write_and_print(files(&a, units, rate_hz, gaps, &report)?, &a.out)
}

fn is_gzip(path: &std::path::Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 2];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && head == [0x1f, 0x8b]
}

/// The unit the Allan deviation is reported in, its column suffix, and
/// the factor from the analysis' unit (rad/s, or the record's) to it.
fn adev_unit(kind: RecordKind) -> (&'static str, &'static str, f64) {
    match kind {
        RecordKind::RateRadS => ("°/h", "deg_h", 1.0 / DEG_PER_H),
        RecordKind::Raw => ("record units", "record", 1.0),
    }
}

/// A sensor term's value for an IEEE coefficient `v` (SI) of `noise`.
fn sensor_value(noise: Noise, v: f64) -> (Term, f64) {
    match noise {
        Noise::Quantization => (Term::Quantization, v * 12f64.sqrt() / ARCSEC),
        Noise::AngleRandomWalk => (Term::Arw, v / DEG_PER_RT_H),
        Noise::BiasInstability => (Term::Flicker, v / DEG_PER_H),
        Noise::RateRandomWalk => (Term::Rrw, v / DEG_H_PER_RT_H),
        Noise::RateRamp => (Term::Drift, v / DEG_H_PER_H),
        Noise::GaussMarkov => (Term::BiasInstability, v * gm_adev_peak().1 / DEG_PER_H),
    }
}

fn files(
    a: &Args,
    units: Units,
    rate_hz: f64,
    gaps: usize,
    r: &study::AllanReport,
) -> Result<(Files, String)> {
    let (unit, suffix, scale) = adev_unit(r.kind);
    let mut csv = ::csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "tau_s".to_string(),
        "terms".into(),
        "edf".into(),
        "noise".into(),
        "in_fit".into(),
        format!("adev_{suffix}"),
        format!("adev_lo_{suffix}"),
        format!("adev_hi_{suffix}"),
        format!("fit_adev_{suffix}"),
    ])?;
    for q in &r.curve {
        csv.write_record([
            io::num(Some(q.tau_s)),
            q.terms.to_string(),
            io::num(Some(q.edf)),
            q.noise.symbol().to_string(),
            q.in_fit.to_string(),
            io::num(Some(q.adev * scale)),
            io::num(Some(q.adev_lo * scale).filter(|x| x.is_finite())),
            io::num(Some(q.adev_hi * scale).filter(|x| x.is_finite())),
            io::num(q.fit_adev.map(|f| f * scale)),
        ])?;
    }
    let csv = csv
        .into_inner()
        .map_err(|e| crate::error::Error::Failed(format!("cannot write CSV: {}", e.error())))?;
    let input = one_line(&a.input.display().to_string());
    let title = format!(
        "Allan deviation of {} ({} samples at {} Hz)",
        one_line(
            &a.input
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned())
        ),
        r.samples,
        rate_hz
    );
    let svg = io::plot::record_allan(r, unit, scale, &title)?;
    let rate_record = r.kind == RecordKind::RateRadS;
    let coefficients: Vec<serde_json::Value> = r
        .fit
        .iter()
        .flat_map(|f| f.coefficients.iter())
        .map(|c| {
            let (u, k) = if rate_record {
                ieee_unit(c.noise)
            } else {
                ("record units", 1.0)
            };
            serde_json::json!({
                "symbol": c.noise.symbol(),
                "name": name(c.noise),
                "unit": u,
                "value": c.value * k,
                "std": c.std.map(|s| s * k),
                "determined": c.determined,
                "dominates": c.dominates,
                "upper_bound": c.upper_bound.map(|b| b * k),
                "slope": c.noise.slope(),
            })
        })
        .collect();
    let terms = r.sensor_terms();
    let simulator: serde_json::Map<String, serde_json::Value> = terms
        .iter()
        .map(|&(t, v)| (t.key().to_string(), serde_json::json!(v)))
        .collect();
    let json = serde_json::json!({
        "input": input,
        "rate_hz": rate_hz,
        "units": units,
        "increments": a.increments,
        "samples": r.samples,
        "gaps": gaps,
        "adev_unit": unit,
        "confidence": LEVEL,
        "interval_method": "chi-square with the equivalent degrees of freedom of the noise ruling each tau (NIST SP 1065, Table 5)",
        "fit_method": "IEEE Std 952 model Q, N, B, K, R (and a Gauss-Markov term with --gauss-markov), least squares on relative residuals weighted by 1/(2/edf + model_error^2), non-negative",
        "uncertainty_method": r.fit.as_ref().map(|f| if f.uncertainty == "bootstrap" {
            format!("parametric bootstrap: {} records simulated from the fit, 1 sigma", f.bootstrap)
        } else {
            "the weighted least squares' covariance, taking the overlapping estimates as independent (optimistic): 1 sigma".to_string()
        }),
        "tau_range_s": r.fit.as_ref().map(|f| [f.tau_range_s.0, f.tau_range_s.1]),
        "model_error": r.fit.as_ref().map(|f| f.model_error),
        "coefficients": coefficients,
        "gm_correlation_time_s": r.fit.as_ref().and_then(|f| f.gm_correlation_time_s),
        "simulator": simulator,
        "warnings": r.warnings,
    });
    let mut files = vec![
        ("allan.csv".to_string(), csv),
        ("allan.svg".to_string(), svg.into_bytes()),
        ("allan.json".to_string(), manifest::to_json(&json)?),
    ];
    let mut text = format!(
        "{input}: {} samples at {rate_hz} Hz; Allan deviation at {} τ from {} s to {} s\n",
        r.samples,
        r.curve.len(),
        r.curve.first().map_or(0.0, |q| q.tau_s),
        r.curve.last().map_or(0.0, |q| q.tau_s),
    );
    if let Some(f) = &r.fit {
        text.push_str(&format!(
            "fitted over τ = {} s to {} s (model error {:.1} %), 1σ by {}:\n",
            f.tau_range_s.0,
            f.tau_range_s.1,
            100.0 * f.model_error,
            f.uncertainty
        ));
        for c in &f.coefficients {
            let (u, k) = if rate_record {
                ieee_unit(c.noise)
            } else {
                ("", 1.0)
            };
            let pm = c.std.map_or(String::new(), |s| format!(" ± {:.3e}", s * k));
            let what = if c.determined {
                String::new()
            } else {
                format!(
                    "   not determined{}",
                    c.upper_bound
                        .map_or(String::new(), |b| format!(": at most {:.3e}", b * k))
                )
            };
            text.push_str(&format!(
                "  {:<3} {:<28} {:.6e}{pm} {u}{what}\n",
                c.noise.symbol(),
                name(c.noise),
                c.value * k
            ));
        }
        if rate_record {
            let mut comments = vec![
                format!(
                    "gyrolat allan: the noise terms {input} determines ({} samples at {rate_hz} Hz, τ = {} s to {} s)",
                    r.samples, f.tau_range_s.0, f.tau_range_s.1
                ),
                "use it as [sensor] file = \"sensor.toml\" in a study, or --sensor sensor.toml"
                    .into(),
            ];
            if terms.iter().any(|t| t.0 == Term::Flicker) {
                comments.push(
                    "flicker_deg_h is IEEE's B (floor 0.664 B), simulated as Gauss-Markov terms over ten times its τ range each way"
                        .into(),
                );
            }
            for c in f.coefficients.iter().filter(|c| !c.determined) {
                if let Some(b) = c.upper_bound {
                    let (t, v) = sensor_value(c.noise, b);
                    comments.push(format!(
                        "not determined by the record, left out: {} <= {v:.3e} ({}: its term alone stays under the curve's 95 % upper limit)",
                        t.field(),
                        name(c.noise)
                    ));
                }
            }
            comments.extend(
                r.warnings
                    .iter()
                    .filter(|w| !w.contains("is not determined by this record"))
                    .map(|w| format!("warning: {w}")),
            );
            files.push((
                "sensor.toml".into(),
                sensor_toml(&terms, &comments).into_bytes(),
            ));
        }
    }
    for w in &r.warnings {
        text.push_str(&format!("warning: {w}\n"));
    }
    Ok((files, text))
}
