//! `gyrolat samples`: the sample-level mode for one sensor.

use std::path::PathBuf;

use anyhow::Result;

use super::{
    BadInput, Files, SensorArgs, ThreadsArg, apply_sensor_args, load, lock_output, one_valued,
    progress, write_and_print,
};
use crate::io::study_file::StudyFile;
use crate::io::{self, manifest};
use crate::num::show::Short;
use crate::studies::samples::{self as study, SamplesRequest};
use crate::studies::spec::{self, Param};

/// Most samples the sample-level scans may draw: about three hours of one
/// core at the ~10⁷ samples per second they run at with a full error model
/// (measured: 3.6·10⁸ samples of the tactical FOG preset in 44 s).
const MAX_SCAN_SAMPLES: f64 = 1e11;

/// Arguments of `samples`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A study file: its `[sensor]` and `[schedule]`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sensor options.
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// Sampling rate, Hz.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub rate_hz: f64,
    /// Length of the static record, hours.
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub hours: f64,
    /// Latitude of the scans, degrees.
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
    pub lat: f64,
    /// Initial azimuth of the scans, degrees.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub az: f64,
    /// Scans in each mode (0: none).
    #[arg(long, default_value_t = 4000, allow_negative_numbers = true)]
    pub scans: i64,
    /// Master seed.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "samples")]
    pub out: PathBuf,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// The files of a `samples` run of `req` (whose study came from `file`)
/// and its terminal summary.
pub fn files(req: &SamplesRequest, file: &StudyFile) -> Result<(Files, String)> {
    let (ctl, _) = progress::control(0);
    let t0 = std::time::Instant::now();
    let report = study::run(req, &ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    let summary = serde_json::json!({
        "configured": report.configured,
        "recovered": report.recovered,
        "relative_error": report.relative_error,
        "rate_hz": req.rate_hz,
        "samples": req.samples,
        "modes": report.modes,
    });
    let files = vec![
        ("allan.csv".to_string(), io::csv::records(&report.curve)?),
        (
            "allan.svg".to_string(),
            io::plot::allan(&report)?.into_bytes(),
        ),
        ("samples.json".to_string(), manifest::to_json(&summary)?),
        (
            "manifest.json".to_string(),
            manifest::SmallManifest {
                program: manifest::PROGRAM,
                version: manifest::VERSION,
                command: "samples",
                config: file,
                seed: req.seed,
                threads: rayon::current_num_threads(),
                wall_s: wall,
            }
            .to_json()?,
        ),
    ];
    Ok((files, report.to_text()))
}

/// Runs `samples`.
pub fn run(a: Args) -> Result<()> {
    let mut file = load(&a.config)?;
    file.sensor = apply_sensor_args(file.sensor, &a.sensor);
    let study = one_valued(&file)?;
    if !(a.rate_hz.is_finite() && a.rate_hz > 0.0 && a.rate_hz <= 1e5) {
        return Err(BadInput(format!(
            "--rate-hz = {}: must be in (0, 100000]",
            Short(a.rate_hz)
        ))
        .into());
    }
    let n = a.hours * 3600.0 * a.rate_hz;
    if !(n.is_finite() && (100.0..=5e7).contains(&n)) {
        return Err(BadInput(format!(
            "--hours = {}: the record must have 100 to 5e7 samples at --rate-hz (16 bytes of memory each)",
            Short(a.hours)
        ))
        .into());
    }
    let lat = study.location("--lat", a.lat)?;
    let az_deg = spec::azimuth("--az", a.az)?;
    let scans = u64::try_from(a.scans)
        .map_err(|_| BadInput(format!("--scans = {}: must be >= 0", a.scans)))?;
    // Each scan is taken sample by sample: bound the samples, not the scans.
    let c = study.cell(0);
    let scan = study.scan(c[Param::RingPositions])?;
    let per_scan = (study
        .schedule(&c, scan.len())?
        .dwell_s()
        .iter()
        .sum::<f64>()
        * a.rate_hz)
        .max(1.0);
    if scans as f64 * per_scan > MAX_SCAN_SAMPLES {
        return Err(BadInput(format!(
            "--scans = {scans}: {scans} scans of {} samples each is {} samples, more than the {} this command draws (hours of one core); give fewer scans or a lower --rate-hz",
            Short(per_scan),
            Short(scans as f64 * per_scan),
            Short(MAX_SCAN_SAMPLES)
        ))
        .into());
    }
    let req = SamplesRequest {
        study,
        rate_hz: a.rate_hz,
        samples: n as usize,
        lat,
        az_deg,
        scans,
        seed: a.seed,
    };
    let _lock = lock_output(&a.out)?;
    write_and_print(files(&req, &file)?, &a.out)
}
