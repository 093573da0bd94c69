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
    /// The total time of a scan, s: dwells plus transitions, or a
    /// carousel's spin-up and turning (not with `--target-deg`).
    #[arg(
        long,
        allow_negative_numbers = true,
        required_unless_present = "target_deg",
        conflicts_with = "target_deg"
    )]
    pub budget_s: Option<f64>,
    /// Instead of a budget: the RMS error to reach, degrees; each scheme
    /// gets the shortest total time whose expected RMS (median over
    /// azimuth, or `--worst-azimuth`) meets it, ranked by that time.
    #[arg(long, allow_negative_numbers = true)]
    pub target_deg: Option<f64>,
    /// With `--target-deg`: only this quantity (default both).
    #[arg(long, value_enum, requires = "target_deg", conflicts_with = "budget_s")]
    pub quantity: Option<QuantityArg>,
    /// With `--target-deg`: the longest total time searched, s (default
    /// one day).
    #[arg(
        long,
        allow_negative_numbers = true,
        requires = "target_deg",
        conflicts_with = "budget_s"
    )]
    pub max_budget_s: Option<f64>,
    /// Choose each scheme's set-up by its worst azimuth of the twelve
    /// rather than the median.
    #[arg(long)]
    pub worst_azimuth: bool,
    /// The table's fastest turn, °/s (`[table] max_rate_deg_s`): no
    /// carousel turns faster, and with no `[schedule] transition_s` the
    /// transitions follow from it.
    #[arg(long, allow_negative_numbers = true)]
    pub max_rate_deg_s: Option<f64>,
    /// The table's largest angular acceleration, °/s² (`[table] max_accel_deg_s2`).
    #[arg(long, allow_negative_numbers = true)]
    pub max_accel_deg_s2: Option<f64>,
    /// Settling after each stop, s (`[table] settle_s`), added to every transition.
    #[arg(long, allow_negative_numbers = true)]
    pub settle_s: Option<f64>,
    /// A table without slip rings that turns at most this far either way
    /// from its zero, degrees (`[table] continuous = false`, `max_angle_deg`).
    #[arg(long, allow_negative_numbers = true)]
    pub max_angle_deg: Option<f64>,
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
    let mut files = vec![
        ("schemes.csv".to_string(), io::csv::records(&report.rows)?),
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
                    "budget_s": req.target.is_none().then_some(req.budget_s),
                    "target_deg": req.target.map(|t| t.deg),
                    "max_budget_s": req.target.map(|t| t.max_budget_s),
                    "worst_azimuth": req.worst_azimuth,
                    "table": req.table,
                    "sample_rate_hz": req.sample_rate_hz,
                }),
                req.study.seed(),
                wall,
            )
            .to_json()?,
        ),
    ];
    for q in [
        crate::estimators::Quantity::Azimuth,
        crate::estimators::Quantity::Latitude,
    ] {
        if let Some(svg) = io::plot::time_to_accuracy(&report, q) {
            files.push((format!("schemes_time_{q}.svg"), svg?.into_bytes()));
        }
    }
    // The ranking at a budget; a target search's plots are its times.
    if report.target_deg.is_none() {
        files.push((
            "schemes.svg".to_string(),
            io::plot::schemes(&report)?.into_bytes(),
        ));
    }
    if let Some(svg) = io::plot::schemes_budget(&report) {
        files.push(("schemes_budget.svg".to_string(), svg?.into_bytes()));
    }
    if !report.budget.is_empty() {
        files.push((
            "schemes_budget.csv".to_string(),
            io::csv::records(&report.budget)?,
        ));
    }
    if !report.search.is_empty() {
        files.push((
            "schemes_search.csv".to_string(),
            io::csv::records(&report.search)?,
        ));
    }
    if !report.time_curve.is_empty() {
        files.push((
            "schemes_time.csv".to_string(),
            io::csv::records(&report.time_curve)?,
        ));
    }
    Ok((files, text, report))
}

/// A quantity on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum QuantityArg {
    /// Azimuth.
    Azimuth,
    /// Latitude.
    Latitude,
}

/// The `[table]` keys the flags of `a` set, with their flags.
fn table_flags(a: &Args) -> Vec<(&'static str, &'static str)> {
    [
        (
            "table.max_rate_deg_s",
            "--max-rate-deg-s",
            a.max_rate_deg_s.is_some(),
        ),
        (
            "table.max_accel_deg_s2",
            "--max-accel-deg-s2",
            a.max_accel_deg_s2.is_some(),
        ),
        ("table.settle_s", "--settle-s", a.settle_s.is_some()),
        (
            "table.max_angle_deg",
            "--max-angle-deg",
            a.max_angle_deg.is_some(),
        ),
    ]
    .into_iter()
    .filter(|f| f.2)
    .map(|(k, f, _)| (k, f))
    .collect()
}

/// The table of `file` (taken out of it) with the flags over it.
fn table_of(a: &Args, file: &mut StudyFile) -> Result<study::Table> {
    let t = file.take_table()?.with_limits(
        a.max_rate_deg_s,
        a.max_accel_deg_s2,
        a.settle_s,
        a.max_angle_deg,
    );
    // A refused limit is named by its flag where the flag set it.
    t.check()
        .map_err(|e| super::flagged(e.into(), &table_flags(a)))?;
    Ok(t)
}

/// Runs `schemes`.
pub fn run(a: Args) -> Result<()> {
    let (a, file, study, table) = super::signals::interruptible(move || {
        let mut file = load(&a.config)?;
        apply_sensor_args(&mut file, &a.sensor)?;
        let table = table_of(&a, &mut file)?;
        let study = a.run.one_valued(&mut file, Some(20_000))?;
        Ok((a, file, study, table))
    })?;
    let az_deg = spec::azimuth("--az", a.location.az)?;
    let threads = rayon::current_num_threads();
    let avail = super::memory::available(threads);
    let target = a.target_deg.map(|deg| study::Target {
        deg,
        quantity: a.quantity.map(|q| match q {
            QuantityArg::Azimuth => crate::estimators::Quantity::Azimuth,
            QuantityArg::Latitude => crate::estimators::Quantity::Latitude,
        }),
        max_budget_s: a.max_budget_s.unwrap_or(study::DEFAULT_MAX_BUDGET_S),
    });
    let req = SchemesRequest {
        sample_rate_hz: a
            .sample_rate_hz
            .unwrap_or_else(|| study::default_sample_rate_hz(&study)),
        study,
        lat_deg: a.location.lat,
        az_deg,
        budget_s: a.budget_s.unwrap_or(f64::NAN),
        table,
        target,
        worst_azimuth: a.worst_azimuth,
        memory_bytes: avail,
    };
    // A budget's carousel is set up at the sensor's rate; a target
    // search's candidates are sampled coarsely and its answers checked
    // against the memory as they are set up.
    if req.target.is_none() {
        let need = study::cell_bytes(&req, req.budget_s, threads);
        if let Some(avail) = avail
            && need > avail
            && req.budget_s.is_finite()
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
    }
    if a.dry_run {
        // A target search's candidates stay within the memory left.
        let cells = study::cell_bytes(
            &req,
            req.target.map_or(req.budget_s, |t| t.max_budget_s),
            threads,
        )
        .min(avail.filter(|_| req.target.is_some()).unwrap_or(u64::MAX));
        let at_most = if req.target.is_some() { "at most " } else { "" };
        let e = super::signals::interruptible(move || {
            Ok(study::estimate(&req, &super::dwell::stop_only())?)
        })?;
        return super::print(&format!(
            "schemes --dry-run: {}; about {:.1} s of work ({:.1} s on {threads} threads, the azimuths of each set-up side by side), cells of {at_most}about {} at once; nothing written\n",
            e.what,
            e.seconds,
            e.seconds / threads.clamp(1, study::AZIMUTHS_DEG.len()) as f64,
            super::memory::show_bytes(cells)
        ));
    }
    let _lock = lock_output(&a.out)?;
    // A bar on a terminal: what the search is doing, then the Monte
    // Carlo of each answer (a target search plans one per scheme and
    // quantity; those that do not reach it run none).
    let answers = study::planned_answers(&req) as u64;
    let (ctl, bar) = super::progress::searching(answers * req.study.trials());
    let flags = table_flags(&a);
    let out = super::signals::interruptible(move || files(&req, &file, &ctl))
        .map_err(|e| super::flagged(e, &flags));
    super::progress::finish(bar);
    let (files, text, _) = out?;
    write_and_print((files, text), &a.out)
}
