//! `gyrolat samples`: the sample-level mode for one sensor.

use std::path::PathBuf;

use super::Result;

use super::{
    Files, SensorArgs, ThreadsArg, apply_sensor_args, bad, load, lock_output, one_valued, progress,
    write_and_print,
};
use crate::io::study_file::StudyFile;
use crate::io::{self, manifest};
use crate::studies::samples::{self as study, SamplesRequest};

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
    /// Also write the static record to FILE (one rate a line in °/h, `#`
    /// comments), the form `gyrolat allan --input FILE` reads.
    #[arg(long, value_name = "FILE")]
    pub write_record: Option<PathBuf>,
    /// Also write one scan at --lat, --az taken sample by sample to FILE
    /// (CSV `time_s,az_offset_deg,elev_deg,rate_deg_h`), the form `gyrolat
    /// estimate --readings FILE` reads.
    #[arg(long, value_name = "FILE")]
    pub write_scan: Option<PathBuf>,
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
        "coefficients": report.coefficients,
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
            manifest::SmallManifest::new(
                "samples",
                file,
                serde_json::json!({
                    "rate_hz": req.rate_hz,
                    "samples": req.samples,
                    "hours": req.samples as f64 / req.rate_hz / 3600.0,
                    "lat_deg": req.lat.deg(),
                    "az_deg": req.az_deg,
                    "scans": req.scans,
                }),
                req.seed,
                wall,
            )
            .to_json()?,
        ),
    ];
    let mut files = files;
    if req.keep_record {
        let deg_h: Vec<f64> = report
            .record
            .iter()
            .map(|r| r / crate::model::earth::DEG_PER_H)
            .collect();
        files.push((
            "record".into(),
            io::record::write_static(
                &[
                    format!(
                        "gyrolat samples: static record of the sensor, {} samples at {} Hz, seed {}",
                        req.samples, req.rate_hz, req.seed
                    ),
                    "rate in deg/h, one sample a line: gyrolat allan --input FILE --rate-hz RATE".into(),
                ],
                &deg_h,
            ),
        ));
    }
    Ok((files, report.to_text()))
}

/// Runs `samples`.
pub fn run(a: Args) -> Result<()> {
    let mut file = load(&a.config)?;
    apply_sensor_args(&mut file, &a.sensor)?;
    let study = one_valued(&file)?;
    let scans = u64::try_from(a.scans).map_err(|_| bad("--scans", a.scans, "must be >= 0"))?;
    let req = SamplesRequest::new(
        study,
        a.rate_hz,
        a.hours,
        a.lat,
        a.az,
        scans,
        a.seed,
        a.write_record.is_some(),
    )?;
    let (lat, az_deg) = (req.lat, req.az_deg);
    let scan = match &a.write_scan {
        Some(path) => {
            let rows = crate::studies::samples::recorded_scan(
                &req.study, lat, az_deg, a.rate_hz, a.seed, 0,
            )?;
            let mut s = format!(
                "# gyrolat samples: one scan sample by sample at lat {} deg, az {} deg, {} Hz, seed {}, every error of the sensor and gimbal\ntime_s,az_offset_deg,elev_deg,position,rate_deg_h\n",
                a.lat, a.az, a.rate_hz, a.seed,
            );
            for (t, az, el, pos, y) in rows {
                s.push_str(&format!(
                    "{t:?},{az:?},{el:?},{pos},{:e}\n",
                    y / crate::model::earth::DEG_PER_H
                ));
            }
            Some((path.clone(), s.into_bytes()))
        }
        None => None,
    };
    let _lock = lock_output(&a.out)?;
    let (mut files, text) = files(&req, &file)?;
    if let Some((path, bytes)) = scan {
        write_beside(&path, bytes)?;
    }
    if let Some(path) = &a.write_record {
        // Written with the other files (atomically), under its own path.
        let record = files.pop().expect("the record is the last file");
        write_beside(path, record.1)?;
    }
    write_and_print((files, text), &a.out)
}

/// Writes one file at `path`, atomically.
fn write_beside(path: &std::path::Path, bytes: Vec<u8>) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| bad(&path.display().to_string(), "", "not a file name"))?
        .to_string_lossy()
        .into_owned();
    super::signals::stop_check()?;
    io::write_all(dir, &[(name, bytes)], |_| false)?;
    Ok(())
}
