//! `gyrolat reproduce`: the main job, everything in `results/`, written
//! all or nothing.

use std::path::PathBuf;

use anyhow::Result;

use super::{ThreadsArg, dwell, fig2, lock_output, samples, signals};
use crate::io::study_file::{StudyFile, Values};
use crate::io::{self, report};
use crate::studies::reproduce::{self as job, SENSOR_STUDIES};

/// Arguments of `reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Trials per cell of Fig. 2 (default 1000000).
    #[arg(long, allow_negative_numbers = true)]
    pub trials: Option<i64>,
    /// Master seed.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// The study file of the sensor studies: the preset, the seed, the trials.
fn sensor_file(seed: u64) -> StudyFile {
    let mut file = StudyFile {
        seed: Some(seed),
        trials: Some(job::TRIALS as i64),
        ..StudyFile::default()
    };
    file.sensor.preset = Some(job::PRESET.into());
    file
}

/// Runs `reproduce`: Fig. 2, then the sensor studies; nothing is written
/// until all of it is computed, and then all files are staged before any
/// replaces its previous version.
pub fn run(a: Args) -> Result<()> {
    let cfg = fig2::config(a.trials, a.seed)?;
    let _lock = lock_output(&a.out)?;
    let (mut files, _, summary) = fig2::files(&cfg)?;

    let dwell_file = sensor_file(a.seed);
    let (dwell_files, dwell_text) =
        dwell::files(&job::dwell(dwell_file.study(false)?), &dwell_file)?;
    let mut samples_file = sensor_file(a.seed);
    for (p, v) in job::SAMPLES_OVERRIDES {
        samples_file.set(p, Values::One(v));
    }
    let (samples_files, samples_text) =
        samples::files(&job::samples(samples_file.study(false)?)?, &samples_file)?;

    let report_at = files
        .iter()
        .position(|(n, _)| n == "report.md")
        .expect("fig2 writes a report");
    files[report_at]
        .1
        .extend(report::sensor_studies(SENSOR_STUDIES, &dwell_text, &samples_text).into_bytes());
    for (dir, sub) in SENSOR_STUDIES.iter().zip([dwell_files, samples_files]) {
        files.extend(sub.into_iter().map(|(n, b)| (format!("{dir}/{n}"), b)));
    }
    signals::stop_check()?;
    io::write_all(&a.out, &files, |_| false)?;
    eprintln!(
        "reproduce: Fig. 2 {summary}, and {} -> {}",
        SENSOR_STUDIES.join(", "),
        a.out.display()
    );
    Ok(())
}
