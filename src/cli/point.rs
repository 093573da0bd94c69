//! `gyrolat point`: every estimator at one location.

use std::path::PathBuf;

use super::Result;

use super::{SensorArgs, ThreadsArg, apply_sensor_args, load, lock_output, one_valued, progress};
use crate::io::manifest;
use crate::studies::point::{self as study, PointRequest};
use crate::studies::spec;

/// Arguments of `point`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// True latitude, degrees in [-90, 90].
    #[arg(long, allow_negative_numbers = true)]
    pub lat: f64,
    /// True initial azimuth, degrees (30°, as in `dwell` and `samples`, unless given).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub az: f64,
    /// A study file: its `[sensor]`, `[calibration]`, `[scan]` and `[schedule]` tables, `seed` and `trials` (every estimator the scan serves is evaluated).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sensor options.
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// Monte Carlo trials (default: the config's, else 100000; 0 for none).
    #[arg(long, allow_negative_numbers = true)]
    pub trials: Option<i64>,
    /// Master seed (default: the config's, else 42).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Estimators, comma-separated (default: the config's `estimators`, else every one the scan serves).
    #[arg(long)]
    pub estimators: Option<String>,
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
    let mut file = load(&a.config)?;
    apply_sensor_args(&mut file, &a.sensor)?;
    if let Some(t) = a.trials {
        file.trials = Some(if t == 0 { 1 } else { t });
    }
    if let Some(s) = a.seed {
        file.seed = Some(s);
    }
    if let Some(e) = &a.estimators {
        file.estimators = Some(e.split(',').map(|s| s.trim().to_string()).collect());
    }
    let chosen = file.estimators.is_some();
    let study = one_valued(&file)?;
    let lat = study.location("--lat", a.lat)?;
    let az = spec::azimuth("--az", a.az)?;
    let mut c = study.cell(0);
    (c.lat_deg, c.az_deg) = (lat.deg(), az);
    let (sensor, ins, _, _) = study.model(&c)?;
    let scan = ins.scan().clone();
    let trials = if a.trials == Some(0) {
        0
    } else {
        study.trials()
    };
    let req = PointRequest {
        lat,
        az_deg: az,
        sensor,
        trials,
        seed: study.seed(),
        cal_errors: study.calibration_errors(&c),
        scan_errors: study.scan_errors(&c),
        schedule: study.schedule(&c, scan.len())?,
        scan,
        others: study.others().to_vec(),
        estimators: chosen.then(|| study.estimators().to_vec()),
    };
    let _lock = a.out.as_deref().map(lock_output).transpose()?;
    let (ctl, bar) = progress::control(trials);
    let t0 = std::time::Instant::now();
    let report = study::run(&req, &ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    progress::finish(bar);
    if trials > 0
        && report
            .estimators
            .iter()
            .all(|e| e.std_deg.is_none_or(|s| s == 0.0))
    {
        eprintln!(
            "warning: no random error is set, so every trial is the noise-free one and σ = 0: give --noise-deg-h, --preset, --sensor or a [sensor] in --config"
        );
    }
    let json = serde_json::to_string_pretty(&report)?;
    let text = study::to_text(&report);
    if let Some(out) = &a.out {
        let manifest = manifest::SmallManifest {
            program: manifest::PROGRAM,
            version: manifest::VERSION,
            command: "point",
            config: &file,
            arguments: serde_json::json!({
                "lat_deg": lat.deg(),
                "az_deg": az,
                "trials": trials,
            }),
            seed: study.seed(),
            threads: rayon::current_num_threads(),
            wall_s: wall,
        };
        let files = vec![
            ("point.json".to_string(), format!("{json}\n").into_bytes()),
            ("point.txt".to_string(), text.clone().into_bytes()),
            ("manifest.json".to_string(), manifest.to_json()?),
        ];
        crate::io::write_all(out, &files, |_| false)?;
    }
    if a.json {
        super::print(&format!("{json}\n"))
    } else {
        super::print(&text)
    }
}
