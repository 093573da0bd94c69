//! `gyrolat dwell`: the dwell-time trade-off at one location.

use std::path::PathBuf;

use super::Result;

use super::{
    EstimatorsArg, Files, LocationArgs, RunArgs, SensorArgs, ThreadsArg, apply_sensor_args, bad,
    load, lock_output, signals, write_and_print,
};
use crate::engine::Control;
use crate::io::study_file::StudyFile;
use crate::io::{self, manifest};
use crate::studies::dwell::{self as study, DwellRequest};

/// Arguments of `dwell`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where.
    #[command(flatten)]
    pub location: LocationArgs,
    /// Target σ, degrees (> 0).
    #[arg(long, allow_negative_numbers = true)]
    pub target_deg: Option<f64>,
    /// A study file: its `[sensor]`, `[scan]`, `[schedule]` (dwell factors, order,
    /// transition), estimators, seed and trials.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sensor options.
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// Which estimators (default: the config's, else eq7,eq9).
    #[command(flatten)]
    pub estimators: EstimatorsArg,
    /// Shortest dwell per position, s.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub min_dwell_s: f64,
    /// Longest dwell per position, s.
    #[arg(long, default_value_t = 100000.0, allow_negative_numbers = true)]
    pub max_dwell_s: f64,
    /// First-order points, log-spaced.
    #[arg(long, default_value_t = 121, allow_negative_numbers = true)]
    pub points: i64,
    /// Monte Carlo at every this-many points, and at each optimum (0: none).
    #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
    pub mc_every: i64,
    /// Monte Carlo trials per checked dwell and seed (default: 20000 trials).
    #[command(flatten)]
    pub run: RunArgs,
    /// Output folder.
    #[arg(long, default_value = "dwell")]
    pub out: PathBuf,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// The files of a `dwell` run of `req` (whose study came from `file`)
/// under `ctl`, its terminal summary and its report.
pub fn files(
    req: &DwellRequest,
    file: &StudyFile,
    ctl: &Control,
) -> Result<(Files, String, study::DwellReport)> {
    let t0 = std::time::Instant::now();
    let report = study::run(req, ctl).map_err(|e| {
        let mut e = crate::error::Error::from(e);
        if e.invalid_mut().is_some_and(|i| i.key == "sensor") {
            e = e.with_hint(
                "give the sensor's rate noise: --preset NAME (see `gyrolat presets`), --sensor FILE (e.g. from `gyrolat allan`) or [sensor] arw_deg_rt_h in --config",
            );
        }
        e
    })?;
    let wall = t0.elapsed().as_secs_f64();
    let summary = serde_json::json!({
        "lat_deg": report.lat_deg,
        "az_deg": report.az_deg,
        "preset": report.preset,
        "transition_s": report.transition_s,
        "trials": report.trials,
        "seed": report.seed,
        "first_order_test": report.first_order_test,
        "summary": report.summary,
    });
    let files = vec![
        ("dwell.csv".to_string(), io::csv::records(&report.rows)?),
        (
            "dwell.svg".to_string(),
            io::plot::dwell(&report)?.into_bytes(),
        ),
        ("dwell.json".to_string(), manifest::to_json(&summary)?),
        (
            "manifest.json".to_string(),
            manifest::SmallManifest::new(
                "dwell",
                file,
                serde_json::json!({
                    "lat_deg": req.lat_deg,
                    "az_deg": report.az_deg,
                    "target_deg": req.target_deg,
                    "min_dwell_s": req.range_s.0,
                    "max_dwell_s": req.range_s.1,
                    "points": req.points,
                    "mc_every": req.mc_every,
                }),
                req.study.seed(),
                wall,
            )
            .to_json()?,
        ),
    ];
    let text = io::text::dwell(&report);
    Ok((files, text, report))
}

/// A run's control with the stop flag and no progress bar.
pub fn stop_only() -> Control {
    Control {
        progress: None,
        stop: Some(super::stop_flag()),
    }
}

/// Runs `dwell`.
pub fn run(a: Args) -> Result<()> {
    // Validation binds the estimators, a ring's least squares too: stoppable.
    let (a, file, study) = signals::interruptible(move || {
        let mut file = load(&a.config)?;
        apply_sensor_args(&mut file, &a.sensor)?;
        a.estimators.apply(&mut file);
        let study = a.run.one_valued(&mut file, Some(20_000))?;
        Ok((a, file, study))
    })?;
    let points = usize::try_from(a.points)
        .map_err(|_| bad("--points", a.points, "must be in 2..=100000"))?;
    let mc_every =
        usize::try_from(a.mc_every).map_err(|_| bad("--mc-every", a.mc_every, "must be >= 0"))?;
    let req = DwellRequest {
        study,
        lat_deg: a.location.lat,
        az_deg: a.location.az,
        target_deg: a.target_deg,
        range_s: (a.min_dwell_s, a.max_dwell_s),
        points,
        mc_every,
    };
    let _lock = lock_output(&a.out)?;
    let (files, text, _) = signals::interruptible(move || files(&req, &file, &stop_only()))?;
    write_and_print((files, text), &a.out)
}
