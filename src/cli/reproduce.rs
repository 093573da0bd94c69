//! `gyrolat reproduce`: the main job, everything in `results/`, written
//! all or nothing.

use super::Result;

use super::{Files, dwell, fig2, lock_output, progress, samples, schemes, signals};
use crate::io::study_file::{StudyFile, Values};
use crate::io::{self, report};
use crate::studies::cost::Estimate;
use crate::studies::dwell::DwellRequest;
use crate::studies::fig2::Fig2Config;
use crate::studies::findings::Findings;
use crate::studies::reproduce::{self as job, SCHEME_PRESETS, SENSOR_STUDIES};
use crate::studies::samples::SamplesRequest;
use crate::studies::schemes::SchemesRequest;

/// Arguments of `reproduce`: those of `fig2`, whose defaults are the main
/// job's (`results/`, 10⁶ trials, seed 42).
pub type Args = fig2::Args;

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

/// The main job's studies beyond Fig. 2, each with the study file it
/// records in its manifest.
struct Jobs {
    dwell: (StudyFile, DwellRequest),
    samples: (StudyFile, SamplesRequest),
    schemes: Vec<(String, StudyFile, SchemesRequest)>,
}

fn jobs(seed: u64) -> Result<Jobs> {
    let dwell_file = preset_file(job::PRESET, seed);
    let dwell = job::dwell(dwell_file.study(false)?);
    let mut samples_file = preset_file(job::PRESET, seed);
    for (p, v) in job::SAMPLES_OVERRIDES {
        samples_file.set(p, Values::One(v));
    }
    let samples = job::samples(samples_file.study(false)?)?;
    let mut schemes = Vec::new();
    for name in SCHEME_PRESETS {
        let file = preset_file(name, seed);
        let req = job::schemes(file.study(false)?);
        schemes.push((format!("schemes_{name}"), file, req));
    }
    let file = preset_file(job::PRESET, seed);
    let req = job::scheme_target(file.study(false)?);
    schemes.push((job::SCHEME_TARGET_FOLDER.to_string(), file, req));
    Ok(Jobs {
        dwell: (dwell_file, dwell),
        samples: (samples_file, samples),
        schemes,
    })
}

/// The stages of the run, for its progress: Fig. 2, the two sensor
/// studies, a scheme comparison per preset, and the design to a target.
const STAGES: usize = 3 + SCHEME_PRESETS.len() + 1;

/// What `--dry-run` prints: each stage's time, timed on this machine, and
/// the total.
fn dry_run(cfg: &Fig2Config, seed: u64) -> Result<String> {
    let (figure, figure_s) = fig2::dry_run(cfg)?;
    let j = jobs(seed)?;
    let ctl = dwell::stop_only();
    let mut parts: Vec<(String, Estimate)> = vec![
        (
            SENSOR_STUDIES[0].to_string(),
            crate::studies::dwell::estimate(&j.dwell.1, &ctl)?,
        ),
        (
            SENSOR_STUDIES[1].to_string(),
            crate::studies::samples::estimate(&j.samples.1, &ctl)?,
        ),
    ];
    for (name, _, req) in &j.schemes {
        parts.push((name.clone(), crate::studies::schemes::estimate(req, &ctl)?));
    }
    let rest: f64 = parts.iter().map(|p| p.1.seconds).sum();
    let list: Vec<String> = parts
        .iter()
        .map(|(name, e)| format!("{name} about {:.2} s ({})", e.seconds, e.what))
        .collect();
    Ok(format!(
        "reproduce --dry-run: {figure}; then the sensor studies and scheme comparisons, each timed on this machine: {}; in all about {:.1} s; nothing written\n",
        list.join("; "),
        figure_s + rest
    ))
}

/// Runs `reproduce`: Fig. 2, then the sensor studies; nothing is written
/// until all of it is computed, and then all files are staged before any
/// replaces its previous version.
pub fn run(a: Args) -> Result<()> {
    let cfg = fig2::config(a.trials, a.seed)?;
    let seed = a.seed;
    if a.dry_run {
        let text = signals::interruptible(move || dry_run(&cfg, seed))?;
        return super::print(&text);
    }
    let _lock = lock_output(&a.out)?;
    let (files, summary) = signals::interruptible(move || compute(&cfg, seed))?;
    signals::stop_check()?;
    io::write_all(&a.out, &files, |_| false)?;
    eprintln!(
        "reproduce: Fig. 2 {summary}, and {}, schemes_{}, {} -> {}",
        SENSOR_STUDIES.join(", "),
        SCHEME_PRESETS.join(", schemes_"),
        job::SCHEME_TARGET_FOLDER,
        a.out.display()
    );
    Ok(())
}

/// Everything `reproduce` writes, computed: Fig. 2 at the top level, the
/// sensor studies and scheme comparisons in their folders, and the report
/// over all of them; and Fig. 2's summary line. One progress bar covers
/// every stage (or a line per stage on a stderr that is no terminal).
fn compute(cfg: &Fig2Config, seed: u64) -> Result<(Files, String)> {
    let j = jobs(seed)?;
    let mut stages = progress::Stages::new("reproduce", STAGES, fig2::planned(cfg));
    stages.start("Fig. 2", 0);
    let (mut files, figure, summary) = fig2::files(cfg, stages.control())?;
    stages.end();

    let dwell_trials = (j.dwell.1.points.div_ceil(j.dwell.1.mc_every.max(1)) + 2) as u64;
    stages.start(
        SENSOR_STUDIES[0],
        dwell_trials * j.dwell.0.trials.unwrap_or(0) as u64,
    );
    let (dwell_files, _, dwell_report) = dwell::files(&j.dwell.1, &j.dwell.0, stages.control())?;
    stages.end();

    stages.start(SENSOR_STUDIES[1], 0);
    let (samples_files, _, samples_report) =
        samples::files(&j.samples.1, &j.samples.0, stages.control())?;
    stages.end();

    let mut scheme_reports = Vec::new();
    let mut scheme_files = Vec::new();
    for (name, file, req) in &j.schemes {
        let planned = crate::studies::schemes::SCHEMES.len() as u64 * req.study.trials();
        stages.start(name, planned);
        let (f, _, r) = schemes::files(req, file, stages.control())?;
        stages.end();
        scheme_files.push((name.clone(), f));
        scheme_reports.push((name.clone(), r));
    }
    stages.finish();

    let findings = Findings::of(&figure);
    let beyond = report::Beyond {
        dwell: (SENSOR_STUDIES[0], &dwell_report),
        samples: (SENSOR_STUDIES[1], &samples_report, job::SAMPLES_CHANGE),
        schemes: scheme_reports.iter().map(|(d, r)| (d.clone(), r)).collect(),
    };
    let text = report::report(&figure, &findings, Some(&beyond));
    let report_at = files
        .iter()
        .position(|(n, _)| n == "report.md")
        .expect("fig2 writes a report");
    files[report_at].1 = text.into_bytes();
    let sensor_dirs = SENSOR_STUDIES.iter().map(|d| d.to_string());
    for (dir, sub) in sensor_dirs
        .zip([dwell_files, samples_files])
        .chain(scheme_files)
    {
        files.extend(sub.into_iter().map(|(n, b)| (format!("{dir}/{n}"), b)));
    }
    Ok((files, summary))
}
