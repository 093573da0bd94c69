//! `gyrolat schemes`: every scan scheme for one sensor and a time budget.

use std::path::PathBuf;

use super::Result;

use super::{
    Files, LocationArgs, RunArgs, SensorArgs, ThreadsArg, apply_sensor_args, load, lock_output,
    write_and_print,
};
use crate::engine::Control;
use crate::io::study_file::StudyFile;
use crate::io::{self, manifest};
use crate::studies::schemes::{self as study, SchemesRequest};
use crate::studies::spec;

/// Arguments of `schemes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where (`--az`: of the Monte Carlo check; the first-order ranking
    /// takes the median over azimuth).
    #[command(flatten)]
    pub location: LocationArgs,
    /// The total time of a scan, s: dwells plus transitions, or a carousel's turning.
    #[arg(long, allow_negative_numbers = true)]
    pub budget_s: f64,
    /// A study file: its `[sensor]`, `[calibration]`, the gimbal errors of
    /// `[scan]`, `[schedule] transition_s`, seed and trials (each scheme
    /// brings its own scan, dwells and estimators).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sensor options.
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// A carousel's samples per second (fewer where the budget would give
    /// more than 10⁷); default: the sensor's rate (its preset's, sensor
    /// file's or `[sensor] sample_rate_hz`), else 0.5.
    #[arg(long, allow_negative_numbers = true)]
    pub sample_rate_hz: Option<f64>,
    /// Monte Carlo trials per scheme and seed (default: 20000 trials).
    #[command(flatten)]
    pub run: RunArgs,
    /// Output folder.
    #[arg(long, default_value = "schemes")]
    pub out: PathBuf,
    /// Print what the run would take (its set-ups and Monte Carlo, timed on
    /// this machine, and the memory of its cells) and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// The files of a `schemes` run of `req` (whose study came from `file`)
/// under `ctl`, its terminal summary and its report.
pub fn files(
    req: &SchemesRequest,
    file: &StudyFile,
    ctl: &Control,
) -> Result<(Files, String, study::SchemesReport)> {
    let t0 = std::time::Instant::now();
    let report = study::run(req, ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    let text = io::text::schemes(&report);
    let files = vec![
        ("schemes.csv".to_string(), io::csv::records(&report.rows)?),
        (
            "schemes_search.csv".to_string(),
            io::csv::records(&report.search)?,
        ),
        (
            "schemes.svg".to_string(),
            io::plot::schemes(&report)?.into_bytes(),
        ),
        ("schemes.json".to_string(), manifest::to_json(&report)?),
        ("schemes.txt".to_string(), text.clone().into_bytes()),
        (
            "manifest.json".to_string(),
            manifest::SmallManifest::new(
                "schemes",
                file,
                serde_json::json!({
                    "lat_deg": req.lat_deg,
                    "az_deg": req.az_deg,
                    "budget_s": req.budget_s,
                    "sample_rate_hz": req.sample_rate_hz,
                }),
                req.study.seed(),
                wall,
            )
            .to_json()?,
        ),
    ];
    Ok((files, text, report))
}

/// Runs `schemes`.
pub fn run(a: Args) -> Result<()> {
    let (a, file, study) = super::signals::interruptible(move || {
        let mut file = load(&a.config)?;
        apply_sensor_args(&mut file, &a.sensor)?;
        let study = a.run.one_valued(&mut file, Some(20_000))?;
        Ok((a, file, study))
    })?;
    let az_deg = spec::azimuth("--az", a.location.az)?;
    let req = SchemesRequest {
        sample_rate_hz: a
            .sample_rate_hz
            .unwrap_or_else(|| study::default_sample_rate_hz(&study)),
        study,
        lat_deg: a.location.lat,
        az_deg,
        budget_s: a.budget_s,
    };
    let threads = rayon::current_num_threads();
    let need = study::cell_bytes(&req, threads);
    if let Some(avail) = super::memory::available(threads)
        && need > avail
    {
        return Err(super::bad(
            "--sample-rate-hz",
            req.sample_rate_hz,
            format!(
                "a carousel of {} samples over --budget-s {} takes about {} in its cells at once, more than the {} this process may use: ask for a lower rate or a shorter budget",
                (req.sample_rate_hz * req.budget_s).floor(),
                req.budget_s,
                super::memory::show_bytes(need),
                super::memory::show_bytes(avail)
            ),
        ));
    }
    if a.dry_run {
        let e = super::signals::interruptible(move || {
            Ok(study::estimate(&req, &super::dwell::stop_only())?)
        })?;
        return super::print(&format!(
            "schemes --dry-run: {}; about {:.1} s of work ({:.1} s on {threads} threads, the azimuths of each set-up side by side), cells of about {} at once; nothing written\n",
            e.what,
            e.seconds,
            e.seconds / threads.clamp(1, study::AZIMUTHS_DEG.len()) as f64,
            super::memory::show_bytes(need)
        ));
    }
    let _lock = lock_output(&a.out)?;
    let (files, text, _) =
        super::signals::interruptible(move || files(&req, &file, &super::dwell::stop_only()))?;
    write_and_print((files, text), &a.out)
}
