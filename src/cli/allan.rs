//! `gyrolat allan`: the Allan analysis of a user's own static record.

use std::path::PathBuf;

use super::Result;

use super::{Files, ThreadsArg, bad, lock_output, progress, signals, write_and_print};
use crate::io::record::{Column, RecordError, parse_static};
use crate::io::study_file::sensor_toml;
use crate::io::{self, manifest};
use crate::model::earth::DEG_PER_H;
use crate::studies::allan::{self as study, AllanRequest, LEVEL};
use crate::studies::spec::Param;

/// Most samples one record may have (8 bytes each, plus the analysis' copies).
pub const MAX_SAMPLES: usize = 100_000_000;

/// Units of a record's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    /// Degrees per hour (angle increments: degrees).
    DegH,
    /// Degrees per second (angle increments: degrees).
    DegS,
    /// Radians per second (angle increments: radians).
    RadS,
    /// No conversion: the Allan deviation comes out in the record's units
    /// (e.g. a frequency in Hz, or fractional frequency).
    None,
}

impl Units {
    /// rad/s (or the record's unit, for `none`) per unit of the record.
    fn to_rad_s(self) -> f64 {
        match self {
            Units::DegH => DEG_PER_H,
            Units::DegS => std::f64::consts::PI / 180.0,
            Units::RadS | Units::None => 1.0,
        }
    }
    /// The unit the Allan deviation is reported in, and the factor from rad/s to it.
    fn output(self) -> (&'static str, f64) {
        match self {
            Units::None => ("record units", 1.0),
            _ => ("°/h", 1.0 / DEG_PER_H),
        }
    }
}

/// Arguments of `allan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The record: one value a line, or a CSV/whitespace table with a header (`#` comments allowed).
    #[arg(long)]
    pub input: PathBuf,
    /// Sampling rate, Hz.
    #[arg(long, allow_negative_numbers = true)]
    pub rate_hz: f64,
    /// Units of the values.
    #[arg(long, value_enum, default_value = "deg-h")]
    pub units: Units,
    /// The column holding the values: its header name, or its number from 1.
    #[arg(long)]
    pub column: Option<String>,
    /// The values are angle increments per sample (degrees, or radians for rad-s), not rates.
    #[arg(long)]
    pub increments: bool,
    /// Simulated records for the coefficients' uncertainty (0: none).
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

/// The peak memory of the analysis of a record of `text_bytes` bytes and
/// at most `samples` values with `bootstrap` simulated records: the text
/// and the values read from it (a vector that grows, up to 16 bytes a
/// value); then the values and their rates (the text dropped); then the
/// rates and the curve's running sum, and a simulated record and its sum
/// for each bootstrap worker (8 bytes a value each).
fn peak_bytes(text_bytes: u64, samples: u64, bootstrap: usize) -> u64 {
    let workers = if bootstrap >= 2 {
        rayon::current_num_threads() as u64
    } else {
        0
    };
    let parse = text_bytes.saturating_add(samples.saturating_mul(16));
    let convert = samples.saturating_mul(24);
    let analyse = samples.saturating_mul(16 + 16 * workers);
    parse.max(convert).max(analyse)
}

/// Refuses, before it is taken, memory `need` (for `what`) beyond what
/// this process may use: the run would otherwise abort mid-way.
fn check_memory(input: &std::path::Path, what: &str, need: u64) -> Result<()> {
    // One arena to come: the run's thread ([`signals::interruptible`]); the
    // workers' are mapped already, and counted in what is mapped.
    match super::memory::available(1) {
        Some(avail) if need > avail => Err(bad(
            "--input",
            crate::io::input::shown_path(input),
            format!(
                "{what} takes about {} of memory, more than the {} this process may use; analyse a part of it",
                super::memory::show_bytes(need),
                super::memory::show_bytes(avail)
            ),
        )),
        _ => Ok(()),
    }
}

/// Runs `allan`: the record's size and the analysis' memory checked before
/// it is read, the output folder locked while it runs.
pub fn run(a: Args) -> Result<()> {
    if !(a.rate_hz.is_finite() && a.rate_hz > 0.0 && a.rate_hz <= 1e9) {
        return Err(bad("--rate-hz", a.rate_hz, "must be in (0, 1e9]"));
    }
    let bootstrap = usize::try_from(a.bootstrap)
        .ok()
        .filter(|&b| b <= 1000)
        .ok_or_else(|| bad("--bootstrap", a.bootstrap, "must be in 0..=1000"))?;
    let column = a.column.as_deref().map(Column::parse);
    let origin = crate::io::input::shown_path(&a.input);
    let read_err = |e: crate::io::input::InputError| RecordError::Read {
        path: e.path,
        reason: e.reason,
    };
    // The text first, from its size; then the analysis of as many values as
    // it has lines.
    let size = crate::io::input::size_of(&a.input).map_err(read_err)?;
    check_memory(&a.input, &format!("reading its {size} bytes"), size)?;
    let text = crate::io::input::read_text(&a.input, size).map_err(read_err)?;
    let lines = text.bytes().filter(|&b| b == b'\n').count() as u64 + 1;
    let values = lines.min(MAX_SAMPLES as u64);
    check_memory(
        &a.input,
        &format!("analysing its {size} bytes and up to {values} values"),
        peak_bytes(size, values, bootstrap),
    )?;
    let rec = parse_static(&text, &origin, column.as_ref(), MAX_SAMPLES)?;
    drop(text);
    if rec.deltas.len() < 100 {
        return Err(bad(
            "--input",
            origin,
            format!(
                "{} values; an Allan analysis needs at least 100",
                rec.deltas.len()
            ),
        ));
    }
    // Increments per sample become rates: divide by the sampling interval.
    let per = if a.increments { a.rate_hz } else { 1.0 };
    let k = a.units.to_rad_s() * per;
    let req = AllanRequest {
        rates_rad_s: rec.deltas.iter().map(|d| d * k).collect(),
        rate_hz: a.rate_hz,
        bootstrap,
        seed: a.seed,
    };
    drop(rec);
    let _lock = lock_output(&a.out)?;
    let report = signals::interruptible(move || {
        let (ctl, _) = progress::control(0);
        Ok(study::analyse(&req, &ctl)?)
    })?;
    write_and_print(files(&a, &report)?, &a.out)
}

fn files(a: &Args, r: &study::AllanReport) -> Result<(Files, String)> {
    let (unit, scale) = a.units.output();
    let mut csv = ::csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "tau_s", "terms", "edf", "adev", "adev_lo", "adev_hi", "fit_adev",
    ])?;
    for q in &r.curve {
        csv.write_record([
            io::num(Some(q.tau_s)),
            q.terms.to_string(),
            io::num(Some(q.edf)),
            io::num(Some(q.adev * scale)),
            io::num(Some(q.adev_lo * scale).filter(|x| x.is_finite())),
            io::num(Some(q.adev_hi * scale).filter(|x| x.is_finite())),
            io::num(q.fit_adev.map(|f| f * scale)),
        ])?;
    }
    let csv = csv
        .into_inner()
        .map_err(|e| crate::error::Error::Failed(format!("cannot write CSV: {}", e.error())))?;
    let title = format!(
        "Allan deviation of {} ({} samples at {} Hz)",
        a.input
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
        r.samples,
        a.rate_hz
    );
    let svg = io::plot::record_allan(r, unit, scale, &title)?;
    let json = serde_json::json!({
        "input": a.input.display().to_string(),
        "rate_hz": a.rate_hz,
        "units": format!("{:?}", a.units),
        "increments": a.increments,
        "samples": r.samples,
        "adev_unit": unit,
        "confidence": LEVEL,
        "interval_method": "chi-square with N/m - 1 degrees of freedom (IEEE Std 952-1997, Annex C)",
        "uncertainty_method": format!("parametric bootstrap: {} records simulated from the fit, 1 sigma", r.bootstrap),
        "fit": r.fit,
        "fit_std": r.fit_std,
        "dominates": {
            "arw": r.dominates[0],
            "bias_instability": r.dominates[1],
            "rrw": r.dominates[2],
            "drift": r.dominates[3],
        },
        "warnings": r.warnings,
    });
    let mut files = vec![
        ("allan.csv".to_string(), csv),
        ("allan.svg".to_string(), svg.into_bytes()),
        ("allan.json".to_string(), manifest::to_json(&json)?),
    ];
    let mut text = format!(
        "{}: {} samples at {} Hz; Allan deviation at {} τ from {} s to {} s\n",
        a.input.display(),
        r.samples,
        a.rate_hz,
        r.curve.len(),
        r.curve.first().map_or(0.0, |q| q.tau_s),
        r.curve.last().map_or(0.0, |q| q.tau_s),
    );
    if let Some(fit) = r.fit.filter(|_| a.units != Units::None) {
        let std = r.fit_std.map(|s| s.values());
        let labels = crate::studies::samples::Coefficients::LABELS;
        for (i, v) in fit.values().iter().enumerate() {
            let pm = std.map_or(String::new(), |s| format!(" ± {:.3e}", s[i]));
            text.push_str(&format!("  {:<28} {v:.6e}{pm}\n", labels[i]));
        }
        let mut comments = vec![
            format!(
                "gyrolat allan: noise coefficients fitted to {} ({} samples at {} Hz)",
                a.input.display(),
                r.samples,
                a.rate_hz
            ),
            "use it as [sensor] file = \"sensor.toml\" in a study, or --sensor sensor.toml".into(),
        ];
        if let Some(s) = std {
            comments.push(format!(
                "1-sigma uncertainty (parametric bootstrap, {} records): arw {:.3e}, bias instability {:.3e}, correlation time {:.3e}, rrw {:.3e}, drift {:.3e}",
                r.bootstrap, s[0], s[1], s[2], s[3], s[4]
            ));
        }
        comments.extend(r.warnings.iter().map(|w| format!("warning: {w}")));
        let fitted = [
            Param::Arw,
            Param::BiasInstability,
            Param::CorrelationTime,
            Param::Rrw,
            Param::Drift,
        ];
        files.push((
            "sensor.toml".into(),
            sensor_toml(&fit.errors(), &fitted, &comments).into_bytes(),
        ));
    }
    for w in &r.warnings {
        text.push_str(&format!("warning: {w}\n"));
    }
    Ok((files, text))
}
