//! `gyrolat samples`: the sample-level mode for one sensor.

use std::path::{Path, PathBuf};

use super::Result;

use super::{
    Files, SensorArgs, ThreadsArg, apply_sensor_args, bad, check_extra_outputs, load, lock_output,
    one_valued, progress, signals, write_and_print_with,
};
use crate::engine::Control;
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

/// The files `samples` writes into its `--out` folder.
const OUT_FILES: [&str; 4] = ["allan.csv", "allan.svg", "samples.json", "manifest.json"];

/// The files of a `samples` run of `req` (whose study came from `file`)
/// under `ctl`, its terminal summary and its report.
pub fn files(
    req: &SamplesRequest,
    file: &StudyFile,
    ctl: &Control,
) -> Result<(Files, String, study::SamplesReport)> {
    let (files, _, text, report) = compute(req, file, ctl)?;
    Ok((files, text, report))
}

/// [`files`], and the static record's file if `req` keeps the record.
fn compute(
    req: &SamplesRequest,
    file: &StudyFile,
    ctl: &Control,
) -> Result<(Files, Option<Vec<u8>>, String, study::SamplesReport)> {
    let t0 = std::time::Instant::now();
    let report = study::run(req, ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    let summary = serde_json::json!({
        "coefficients": report.coefficients,
        "rate_hz": req.rate_hz,
        "samples": req.samples,
        "modes": report.modes,
    });
    let [allan_csv, allan_svg, samples_json, manifest_json] = OUT_FILES.map(String::from);
    let files = vec![
        (allan_csv, io::csv::records(&report.curve)?),
        (allan_svg, io::plot::allan(&report)?.into_bytes()),
        (samples_json, manifest::to_json(&summary)?),
        (
            manifest_json,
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
    let record = req.keep_record.then(|| {
        let deg_h: Vec<f64> = report
            .record
            .iter()
            .map(|r| r / crate::model::earth::DEG_PER_H)
            .collect();
        io::record::write_static(
            &[
                format!(
                    "gyrolat samples: static record of the sensor, {} samples at {} Hz, seed {}",
                    req.samples, req.rate_hz, req.seed
                ),
                "rate in deg/h, one sample a line: gyrolat allan --input FILE --rate-hz RATE"
                    .into(),
            ],
            &deg_h,
        )
    });
    let text = io::text::samples(&report);
    Ok((files, record, text, report))
}

/// One scan of `req` taken sample by sample, as the CSV `estimate --readings` reads.
fn scan_file(req: &SamplesRequest, a: (f64, f64, f64, u64)) -> Result<Vec<u8>> {
    let (lat_deg, az_deg, rate_hz, seed) = a;
    let rows =
        crate::studies::samples::recorded_scan(&req.study, req.lat, req.az_deg, rate_hz, seed, 0)?;
    let mut s = format!(
        "# gyrolat samples: one scan sample by sample at lat {lat_deg} deg, az {az_deg} deg, {rate_hz} Hz, seed {seed}, every error of the sensor and gimbal\ntime_s,az_offset_deg,elev_deg,position,rate_deg_h\n"
    );
    for (t, az, el, pos, y) in rows {
        s.push_str(&format!(
            "{t:?},{az:?},{el:?},{pos},{:e}\n",
            y / crate::model::earth::DEG_PER_H
        ));
    }
    Ok(s.into_bytes())
}

/// Runs `samples`: its `--out` files, `--write-record` and `--write-scan`
/// in one staged set, their paths checked before anything is computed.
pub fn run(a: Args) -> Result<()> {
    let (a, file, study) = signals::interruptible(move || {
        let mut file = load(&a.config)?;
        apply_sensor_args(&mut file, &a.sensor)?;
        let study = one_valued(&file)?;
        Ok((a, file, study))
    })?;
    if !study.others().is_empty() {
        return Err(bad(
            "sensors",
            format!("{} [[sensors]] tables", study.others().len()),
            "samples simulates one sensor's samples: remove [[sensors]] (point, dwell, schemes and sweep take them)",
        ));
    }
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
    let extra: Vec<(&str, &Path)> = [
        ("--write-record", a.write_record.as_deref()),
        ("--write-scan", a.write_scan.as_deref()),
    ]
    .into_iter()
    .filter_map(|(f, p)| Some((f, p?)))
    .collect();
    check_extra_outputs(&a.out, &OUT_FILES, &extra)?;
    let _lock = lock_output(&a.out)?;
    let scan_args = (a.lat, a.az, a.rate_hz, a.seed);
    let want_scan = a.write_scan.is_some();
    let (files, record, scan, text) = signals::interruptible(move || {
        let scan = want_scan.then(|| scan_file(&req, scan_args)).transpose()?;
        let (files, record, text, _) = compute(&req, &file, &progress::control(0).0)?;
        Ok((files, record, scan, text))
    })?;
    let extra = [(a.write_record, record), (a.write_scan, scan)]
        .into_iter()
        .filter_map(|(p, b)| Some((p?, b?)))
        .collect();
    write_and_print_with((files, text), &a.out, extra)
}
