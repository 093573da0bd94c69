//! `gyrolat allan`: the Allan analysis of a user's own static record.

use std::path::PathBuf;

use super::Result;

use super::{Files, ThreadsArg, bad, lock_output, memory, progress, signals, write_and_print};
use crate::io::input::one_line;
use crate::io::record::{Column, StaticOptions, read_static};
use crate::io::{self, manifest};
use crate::num::allan::FitOptions;
use crate::studies::allan::{self as study, AllanRequest, RecordKind, Units, ieee_unit, name};

/// Most values one record may have (8 bytes each, plus the analysis' copies).
pub const MAX_SAMPLES: usize = 100_000_000;

/// Longest gap a record may have before it is refused: the share of the
/// record's span its gaps miss.
pub const MAX_GAP_SHARE: f64 = 0.01;

/// `--units` takes the library's [`Units`] by name, each with its description.
impl clap::ValueEnum for Units {
    fn value_variants<'a>() -> &'a [Self] {
        &Units::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(self.description()))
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
    let units = Units::resolve(a.units, a.increments)?;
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
    let req = AllanRequest::of_record(
        rec.deltas,
        units,
        a.increments,
        rate_hz,
        bootstrap,
        a.seed,
        FitOptions {
            tau_min_s: a.tau_min_s,
            tau_max_s: a.tau_max_s,
            gauss_markov: a.gauss_markov,
            ..FitOptions::default()
        },
    )?;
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

fn files(
    a: &Args,
    units: Units,
    rate_hz: f64,
    gaps: usize,
    r: &study::AllanReport,
) -> Result<(Files, String)> {
    let (unit, _, scale) = study::adev_unit(r.kind);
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
    let json = io::allan::json(r, &input, rate_hz, units, a.increments, gaps);
    let mut files = vec![
        ("allan.csv".to_string(), io::allan::csv(r)?),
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
    }
    if let Some(toml) = io::allan::sensor_toml(r, &input, rate_hz) {
        files.push(("sensor.toml".into(), toml.into_bytes()));
    }
    for w in &r.warnings {
        text.push_str(&format!("warning: {w}\n"));
    }
    Ok((files, text))
}
