//! `gyrolat point`: every estimator at one location.

use std::path::PathBuf;

use super::Result;

use super::{
    EstimatorsArg, LocationArgs, RunArgs, SensorArgs, ThreadsArg, apply_sensor_args, load,
    lock_output, progress, signals,
};
use crate::io::manifest;
use crate::studies::point::{self, PointRequest};

/// Arguments of `point`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where.
    #[command(flatten)]
    pub location: LocationArgs,
    /// A study file: its `[sensor]`, `[calibration]`, `[scan]` and `[schedule]` tables, `seed` and `trials` (every estimator the scan serves is evaluated).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sensor options.
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// Trials and seed (default: 100000 trials).
    #[command(flatten)]
    pub run: RunArgs,
    /// Which estimators (default: every one the scan serves).
    #[command(flatten)]
    pub estimators: EstimatorsArg,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write `point.json` (what `--json` prints), `point.txt` (the
    /// table) and `manifest.json` into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Runs `point`.
pub fn run(a: Args) -> Result<()> {
    // Validation binds the estimators, a ring's least squares too: stoppable.
    let (a, file, study, req) = signals::interruptible(move || {
        let mut file = load(&a.config)?;
        apply_sensor_args(&mut file, &a.sensor)?;
        let chosen = a.estimators.apply(&mut file);
        let study = a.run.one_valued(&mut file, None)?;
        let req = PointRequest::from_study(&study, a.location.lat, a.location.az, chosen)?;
        super::sweep::plan(&study, 1)?;
        Ok((a, file, study, req))
    })?;
    let (lat, az, trials) = (req.lat, req.az_deg, req.trials);
    let _lock = a.out.as_deref().map(lock_output).transpose()?;
    let (ctl, bar) = progress::control(trials);
    let t0 = std::time::Instant::now();
    let report = signals::interruptible(move || Ok(point::run(&req, &ctl)?))?;
    let wall = t0.elapsed().as_secs_f64();
    progress::finish(bar);
    // σ = 0 wherever it is defined (an estimator undefined in every trial,
    // as the azimuth at a pole, says nothing about the noise).
    let sigmas: Vec<f64> = report
        .estimators
        .iter()
        .filter_map(|e| e.mc_std_deg)
        .collect();
    if trials > 0 && !sigmas.is_empty() && sigmas.iter().all(|&s| s == 0.0) {
        eprintln!(
            "warning: no random error is set, so every trial is the noise-free one and σ = 0: give --noise-deg-h, --preset, --sensor or a [sensor] in --config"
        );
    }
    let json = serde_json::to_string_pretty(&report)?;
    let text = crate::io::text::point(&report);
    if let Some(out) = &a.out {
        let manifest = manifest::SmallManifest::new(
            "point",
            &file,
            serde_json::json!({
                "lat_deg": lat.deg(),
                "az_deg": az,
                "trials": trials,
            }),
            study.seed(),
            wall,
        );
        let files = vec![
            ("point.json".to_string(), format!("{json}\n").into_bytes()),
            ("point.txt".to_string(), text.clone().into_bytes()),
            ("manifest.json".to_string(), manifest.to_json()?),
        ];
        signals::stop_check()?;
        crate::io::write_all(out, &files, |_| false)?;
    }
    if a.json {
        super::print(&format!("{json}\n"))
    } else {
        super::print(&text)
    }
}
