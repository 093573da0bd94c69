//! `gyrolat reproduce`: the main job, everything in `results/`, written
//! all or nothing.

use super::Result;

use super::{Files, dwell, fig2, lock_output, samples, schemes, signals};
use crate::io::study_file::{StudyFile, Values};
use crate::io::{self, report};
use crate::studies::fig2::Fig2Config;
use crate::studies::reproduce::{self as job, SCHEME_PRESETS, SENSOR_STUDIES};

/// Arguments of `reproduce`: those of `fig2`, whose defaults are the main
/// job's (`results/`, 10⁶ trials, seed 42).
pub type Args = fig2::Args;

/// The study file of the sensor studies: the preset, the seed, the trials.
fn sensor_file(seed: u64) -> StudyFile {
    preset_file(job::PRESET, seed)
}

/// The study file of preset `name` with the seed and the sensor studies' trials.
fn preset_file(name: &str, seed: u64) -> StudyFile {
    let mut file = StudyFile {
        seed: Some(seed),
        trials: Some(job::TRIALS as i64),
        ..StudyFile::default()
    };
    file.sensor.preset = Some(name.into());
    file
}

/// Runs `reproduce`: Fig. 2, then the sensor studies; nothing is written
/// until all of it is computed, and then all files are staged before any
/// replaces its previous version.
pub fn run(a: Args) -> Result<()> {
    let cfg = fig2::config(a.trials, a.seed)?;
    if a.dry_run {
        let extra = format!(
            ", plus the sensor studies {} (dwell: first order at 121 dwells, Monte Carlo of {} trials at 15 of them; samples: 3.6e6 samples and 2 x 4000 scans) and the scheme comparisons for {} (7 schemes, {} trials each), not timed",
            SENSOR_STUDIES.join(" and "),
            job::TRIALS,
            SCHEME_PRESETS.join(" and "),
            job::TRIALS
        );
        super::print(&format!("reproduce {}\n", fig2::dry_run(&cfg, &extra)?))?;
        return Ok(());
    }
    let _lock = lock_output(&a.out)?;
    let seed = a.seed;
    let (files, summary) = signals::interruptible(move || compute(&cfg, seed))?;
    signals::stop_check()?;
    io::write_all(&a.out, &files, |_| false)?;
    eprintln!(
        "reproduce: Fig. 2 {summary}, and {}, schemes_{} -> {}",
        SENSOR_STUDIES.join(", "),
        SCHEME_PRESETS.join(", schemes_"),
        a.out.display()
    );
    Ok(())
}

/// Everything `reproduce` writes, computed: Fig. 2 at the top level, the
/// sensor studies and scheme comparisons in their folders, the report's
/// sections on them; and Fig. 2's summary line.
fn compute(cfg: &Fig2Config, seed: u64) -> Result<(Files, String)> {
    let (mut files, _, summary) = fig2::files(cfg)?;

    let dwell_file = sensor_file(seed);
    let (dwell_files, dwell_text) =
        dwell::files(&job::dwell(dwell_file.study(false)?), &dwell_file)?;
    let mut samples_file = sensor_file(seed);
    for (p, v) in job::SAMPLES_OVERRIDES {
        samples_file.set(p, Values::One(v));
    }
    let (samples_files, samples_text) =
        samples::files(&job::samples(samples_file.study(false)?)?, &samples_file)?;

    let mut scheme_texts = Vec::new();
    let mut scheme_files = Vec::new();
    for name in SCHEME_PRESETS {
        let file = preset_file(name, seed);
        let (f, text) = schemes::files(&job::schemes(file.study(false)?), &file)?;
        scheme_files.push((format!("schemes_{name}"), f));
        scheme_texts.push((format!("schemes_{name}"), text));
    }

    let report_at = files
        .iter()
        .position(|(n, _)| n == "report.md")
        .expect("fig2 writes a report");
    files[report_at]
        .1
        .extend(report::sensor_studies(SENSOR_STUDIES, &dwell_text, &samples_text).into_bytes());
    files[report_at].1.extend(
        report::schemes(
            job::SCHEME_BUDGET_S,
            job::SCHEME_LAT_DEG,
            job::SCHEME_AZ_DEG,
            &scheme_texts,
        )
        .into_bytes(),
    );
    let sensor_dirs = SENSOR_STUDIES.iter().map(|d| d.to_string());
    for (dir, sub) in sensor_dirs
        .zip([dwell_files, samples_files])
        .chain(scheme_files)
    {
        files.extend(sub.into_iter().map(|(n, b)| (format!("{dir}/{n}"), b)));
    }
    Ok((files, summary))
}
