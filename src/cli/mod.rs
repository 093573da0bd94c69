//! The command line: argument parsing and the commands, over the library.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Result;
use clap::{Parser, Subcommand};
use thiserror::Error;

use crate::engine::Control;
use crate::studies::point;
use crate::studies::spec::{self as spec, ConfigError, SensorFile, Study, StudyFile, Values};

/// Bad input: exit status 2, one line naming the key or value.
#[derive(Debug, Error)]
#[error("{0}")]
pub struct BadInput(pub String);

impl From<ConfigError> for BadInput {
    fn from(e: ConfigError) -> Self {
        BadInput(e.to_string())
    }
}

/// Monte Carlo error analysis of scanning one-component analytical gyrocompasses.
#[derive(Debug, Parser)]
#[command(name = "gyrolat", version, about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Sensor options shared by commands; they override the config file.
#[derive(Debug, clap::Args, Default)]
pub struct SensorArgs {
    /// True zero offset U0, °/h.
    #[arg(long, allow_negative_numbers = true)]
    pub bias_deg_h: Option<f64>,
    /// True scale factor k (finite, non-zero).
    #[arg(long, allow_negative_numbers = true)]
    pub scale_factor: Option<f64>,
    /// Standard deviation of one reading, °/h.
    #[arg(long, allow_negative_numbers = true)]
    pub noise_deg_h: Option<f64>,
    /// A sensor grade's error budget (see `gyrolat presets`).
    #[arg(long)]
    pub preset: Option<String>,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// A trade study over any grid of latitude, azimuth and sensor, calibration and scan parameters.
    Sweep {
        /// The study file (see `gyrolat example-config`).
        #[arg(long)]
        config: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "sweep")]
        out: PathBuf,
        /// Run shard K of N (1 <= K <= N); default: the Slurm job array's task, else all cells.
        #[arg(long)]
        shard: Option<String>,
    },
    /// Merge shard outputs into what one unsharded run would have written.
    Merge {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// The shards' output folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
    /// Print a commented study file that `sweep` runs as it is.
    ExampleConfig,
    /// Regenerate Fig. 2: SVG figures, heatmaps, CSV, manifest and report.
    Fig2 {
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Trials per cell (default 1000000: σ known to ±0.14 % at 95 %).
        #[arg(long, allow_negative_numbers = true)]
        trials: Option<i64>,
        /// Master seed.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Only the paper's figure: skip the sensor studies (the dwell
        /// trade-off and the sample-level check of a tactical FOG).
        #[arg(long)]
        paper_only: bool,
    },
    /// The dwell-time trade-off at one location: σ against the dwell per
    /// position (first order, Monte Carlo at some dwells), its optimum, and
    /// the shortest dwell that meets a target.
    Dwell {
        /// True latitude, degrees in [-90, 90].
        #[arg(long, allow_negative_numbers = true)]
        lat: f64,
        /// True initial azimuth, degrees.
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        az: f64,
        /// Target σ, degrees (> 0).
        #[arg(long, allow_negative_numbers = true)]
        target_deg: Option<f64>,
        /// A study file: its `[sensor]`, `[scan]`, `[schedule]` (dwell factors, order,
        /// transition), estimators, seed and trials.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Sensor options.
        #[command(flatten)]
        sensor: SensorArgs,
        /// Estimators, comma-separated (default: the config's, else eq7,eq9).
        #[arg(long)]
        estimators: Option<String>,
        /// Shortest dwell per position, s.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        min_dwell_s: f64,
        /// Longest dwell per position, s.
        #[arg(long, default_value_t = 100000.0, allow_negative_numbers = true)]
        max_dwell_s: f64,
        /// First-order points, log-spaced.
        #[arg(long, default_value_t = 121, allow_negative_numbers = true)]
        points: i64,
        /// Monte Carlo at every this-many points, and at each optimum (0: none).
        #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
        mc_every: i64,
        /// Monte Carlo trials per checked dwell (default: the config's, else 20000).
        #[arg(long, allow_negative_numbers = true)]
        trials: Option<i64>,
        /// Master seed (default: the config's, else 42).
        #[arg(long)]
        seed: Option<u64>,
        /// Output folder.
        #[arg(long, default_value = "dwell")]
        out: PathBuf,
    },
    /// Sample-level mode for one sensor: a static record's Allan deviation
    /// and the noise coefficients recovered from it, and scans taken sample
    /// by sample against the per-reading model.
    Samples {
        /// A study file: its `[sensor]` and `[schedule]`.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Sensor options.
        #[command(flatten)]
        sensor: SensorArgs,
        /// Sampling rate, Hz.
        #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
        rate_hz: f64,
        /// Length of the static record, hours.
        #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
        hours: f64,
        /// Latitude of the scans, degrees.
        #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
        lat: f64,
        /// Initial azimuth of the scans, degrees.
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        az: f64,
        /// Scans in each mode (0: none).
        #[arg(long, default_value_t = 4000, allow_negative_numbers = true)]
        scans: i64,
        /// Master seed.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Output folder.
        #[arg(long, default_value = "samples")]
        out: PathBuf,
    },
    /// Print the sensor presets with the source of every value.
    Presets,
    /// One location: every estimator's estimate, error and statistics.
    Point {
        /// True latitude, degrees in [-90, 90].
        #[arg(long, allow_negative_numbers = true)]
        lat: f64,
        /// True initial azimuth, degrees.
        #[arg(long, allow_negative_numbers = true)]
        az: f64,
        /// A study file: its `[sensor]`, `[calibration]`, `[schedule]` tables, the gimbal errors of `[scan]`, `seed` and `trials` (the scan is the paper's six positions).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Sensor options.
        #[command(flatten)]
        sensor: SensorArgs,
        /// Monte Carlo trials (default: the config's, else 100000; 0 for none).
        #[arg(long, allow_negative_numbers = true)]
        trials: Option<i64>,
        /// Master seed (default: the config's, else 42).
        #[arg(long)]
        seed: Option<u64>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Which signal stopped the run, if one did: SIGINT or SIGTERM.
static SIGNALS: std::sync::OnceLock<(Arc<AtomicBool>, Arc<AtomicBool>, Arc<AtomicBool>)> =
    std::sync::OnceLock::new();

/// The stop flag raised by SIGINT or SIGTERM: workers finish their batch
/// and the run returns [`crate::engine::RunError::Interrupted`], writing nothing.
pub fn stop_flag() -> Arc<AtomicBool> {
    let (stop, _, _) = SIGNALS.get_or_init(|| {
        let stop = Arc::new(AtomicBool::new(false));
        let int = Arc::new(AtomicBool::new(false));
        let term = Arc::new(AtomicBool::new(false));
        use signal_hook::consts::{SIGINT, SIGTERM};
        for (sig, which) in [(SIGINT, &int), (SIGTERM, &term)] {
            // A second signal while the first is being honoured ends the process.
            let _ =
                signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&stop));
            let _ = signal_hook::flag::register(sig, Arc::clone(&stop));
            let _ = signal_hook::flag::register(sig, Arc::clone(which));
        }
        (stop, int, term)
    });
    Arc::clone(stop)
}

/// Fails with [`crate::engine::RunError::Interrupted`] if a signal arrived, so
/// that a run stopped after its Monte Carlo still writes nothing.
fn stop_check() -> Result<()> {
    if stop_flag().load(Ordering::Relaxed) {
        return Err(crate::engine::RunError::Interrupted.into());
    }
    Ok(())
}

/// The exit status for an interrupted run: 143 after SIGTERM, else 130.
pub fn interrupted_status() -> u8 {
    match SIGNALS.get() {
        Some((_, _, term)) if term.load(Ordering::Relaxed) => 143,
        _ => 130,
    }
}

/// A progress bar on stderr when it is a terminal, none otherwise.
pub fn progress(total: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new(total);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {percent:>3}% {human_pos}/{human_len} trials, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(pb)
}

fn load(config: &Option<PathBuf>) -> Result<StudyFile, BadInput> {
    Ok(match config {
        Some(p) => StudyFile::load(p)?,
        None => StudyFile::default(),
    })
}

fn apply_sensor_args(mut f: SensorFile, a: &SensorArgs) -> SensorFile {
    if let Some(v) = a.bias_deg_h {
        f.bias_deg_h = Values::One(v);
    }
    if let Some(v) = a.scale_factor {
        f.scale_factor = Values::One(v);
    }
    if let Some(v) = a.noise_deg_h {
        f.noise_deg_h = Values::One(v);
    }
    if let Some(p) = &a.preset {
        f.preset = Some(p.clone());
    }
    f
}

/// The run's record: version, configuration, seed, trials, threads, timing.
#[derive(Debug, serde::Serialize)]
pub struct Manifest<'a, C: serde::Serialize> {
    /// `gyrolat`.
    pub program: &'static str,
    /// Crate version.
    pub version: &'static str,
    /// The command.
    pub command: &'static str,
    /// The full configuration.
    pub config: &'a C,
    /// Master seed.
    pub seed: u64,
    /// Trials per cell.
    pub trials_per_cell: u64,
    /// Cells.
    pub cells: u64,
    /// Monte Carlo trials in all (cells × trials).
    pub total_trials: u64,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the computation, seconds.
    pub wall_s: f64,
    /// Trials per second over the wall time.
    pub trials_per_s: f64,
}

/// Folders of the sensor studies `fig2` writes beside the figure.
pub const SENSOR_STUDIES: [&str; 2] = ["dwell_tactical_fog", "samples_tactical_fog"];

/// The sensor studies of the main job: the dwell trade-off of the
/// tactical-FOG preset at φ = 50°, and its sample-level check (with a
/// five-fold rate random walk and no drift, so every Allan term has a range
/// of τ of its own). Files per folder of [`SENSOR_STUDIES`], and a report section.
fn sensor_studies(seed: u64) -> Result<(Vec<Files>, String)> {
    use crate::studies::spec::SensorFile;
    let preset = |extra: fn(&mut SensorFile)| {
        let mut file = StudyFile {
            seed: Some(seed),
            trials: Some(20_000),
            ..StudyFile::default()
        };
        file.sensor.preset = Some("tactical_fog".into());
        extra(&mut file.sensor);
        Study::new(file, false).map_err(BadInput::from)
    };
    let (dwell_files, dwell_text) = dwell(crate::studies::dwell::DwellRequest {
        study: preset(|_| {})?,
        lat_deg: 50.0,
        az_deg: 30.0,
        target_deg: Some(0.1),
        range_s: (1.0, 1e5),
        points: 121,
        mc_every: 10,
    })?;
    let allan_sensor = preset(|s| {
        s.drift_deg_h_per_h = Some(Values::One(0.0));
        s.rrw_deg_h_rt_h = Some(Values::One(0.05));
    })?;
    let lat = crate::model::earth::Latitude::from_deg(50.0).map_err(|e| BadInput(e.to_string()))?;
    let (samples_files, samples_text) =
        samples(&allan_sensor, 1.0, 3_600_000, lat, 30.0, 4000, seed)?;
    let section = format!(
        "\n## Beyond the paper: a tactical fibre-optic gyro\n\n\
         Written by the same run (`--paper-only` skips it); the model is described in `docs/errors.md`.\n\n\
         ### Dwell trade-off, preset `tactical_fog`, φ = 50°, A = 30°, paper scan, 10 s transitions\n\n\
         ![dwell]({}/dwell.svg)\n\n```text\n{dwell_text}```\n\n\
         ### Sample-level mode: tactical FOG with RRW 0.05 °/h/√h and no drift, 1000 h at 1 Hz\n\n\
         ![allan]({}/allan.svg)\n\n```text\n{samples_text}```\n",
        SENSOR_STUDIES[0], SENSOR_STUDIES[1]
    );
    Ok((vec![dwell_files, samples_files], section))
}

fn fig2(out: PathBuf, trials: Option<i64>, seed: u64, paper_only: bool) -> Result<()> {
    use crate::io;
    use crate::studies::fig2::{Fig2Config, Panel, compute};
    let mut cfg = Fig2Config {
        seed,
        ..Fig2Config::default()
    };
    if let Some(n) = trials {
        cfg.trials = spec::trials("--trials", n).map_err(BadInput::from)?;
    }
    let cells = (cfg.lat_deg.len() * cfg.az_deg.len()) as u64;
    let ctl = Control {
        progress: progress(cells * cfg.trials),
        stop: Some(stop_flag()),
    };
    let t0 = std::time::Instant::now();
    let f = compute(&cfg, &ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    if let Some(p) = &ctl.progress {
        p.finish_and_clear();
    }
    let manifest = Manifest {
        program: "gyrolat",
        version: env!("CARGO_PKG_VERSION"),
        command: "fig2",
        config: &cfg,
        seed,
        trials_per_cell: cfg.trials,
        cells,
        total_trials: cells * cfg.trials,
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (cells * cfg.trials) as f64 / wall,
    };
    let mut files = vec![("fig2.csv".to_string(), io::csv::fig2(&f))];
    for p in Panel::BOTH {
        files.push((
            format!("fig{}.svg", p.name()),
            io::plot::fig2_panel(&f, p).into_bytes(),
        ));
        files.push((
            format!("fig{}_ratios.svg", p.name()),
            io::plot::ratio_heatmaps(&f, p).into_bytes(),
        ));
    }
    let (studies, section) = if paper_only {
        (Vec::new(), String::new())
    } else {
        sensor_studies(seed)?
    };
    files.push((
        "report.md".into(),
        (io::report::fig2(&f) + &section).into_bytes(),
    ));
    files.push((
        "manifest.json".into(),
        (serde_json::to_string_pretty(&manifest)? + "\n").into_bytes(),
    ));
    stop_check()?;
    io::write_all(&out, &files, |_| false)?;
    for (dir, files) in SENSOR_STUDIES.iter().zip(&studies) {
        io::write_all(&out.join(dir), files, |_| false)?;
    }
    eprintln!(
        "fig2: {} cells x {} trials in {:.2} s ({:.3e} trials/s on {} threads) -> {}",
        cells,
        cfg.trials,
        wall,
        manifest.trials_per_s,
        manifest.threads,
        out.display()
    );
    Ok(())
}

/// The manifest of a one-location command: program, version, config, seed, threads, time.
fn small_manifest(command: &str, config: &StudyFile, seed: u64, wall: f64) -> Result<Vec<u8>> {
    Ok((serde_json::to_string_pretty(&serde_json::json!({
        "program": "gyrolat",
        "version": env!("CARGO_PKG_VERSION"),
        "command": command,
        "config": config,
        "seed": seed,
        "threads": rayon::current_num_threads(),
        "wall_s": wall,
    }))? + "\n")
        .into_bytes())
}

/// A study whose parameters have one value each (point, dwell, samples).
fn one_valued(study: Study) -> Result<Study, BadInput> {
    match study.params.iter().find(|p| p.values.len() > 1) {
        Some(p) => Err(BadInput(format!(
            "{} has {} values: this command takes one value per parameter (use sweep)",
            p.key,
            p.values.len()
        ))),
        None => Ok(study),
    }
}

type Files = Vec<(String, Vec<u8>)>;

/// The files of a `dwell` run and its terminal summary.
fn dwell(req: crate::studies::dwell::DwellRequest) -> Result<(Files, String)> {
    use crate::io;
    let ctl = Control {
        progress: None,
        stop: Some(stop_flag()),
    };
    let t0 = std::time::Instant::now();
    let report = crate::studies::dwell::run(&req, &ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    let files = vec![
        ("dwell.csv".to_string(), io::csv::records(&report.rows)),
        (
            "dwell.svg".to_string(),
            io::plot::dwell(&report).into_bytes(),
        ),
        (
            "dwell.json".to_string(),
            (serde_json::to_string_pretty(&serde_json::json!({
                "lat_deg": report.lat_deg,
                "az_deg": report.az_deg,
                "preset": report.preset,
                "transition_s": report.transition_s,
                "trials": report.trials,
                "seed": report.seed,
                "summary": report.summary,
            }))? + "\n")
                .into_bytes(),
        ),
        (
            "manifest.json".to_string(),
            small_manifest("dwell", &req.study.file, req.study.seed, wall)?,
        ),
    ];
    Ok((files, crate::studies::dwell::to_text(&report)))
}

/// The files of a `samples` run and its terminal summary.
fn samples(
    study: &Study,
    rate_hz: f64,
    n: usize,
    lat: crate::model::earth::Latitude,
    az: f64,
    scans: u64,
    seed: u64,
) -> Result<(Files, String)> {
    use crate::io;
    use crate::studies::samples as smp;
    let t0 = std::time::Instant::now();
    let c = study.cell(0);
    let errors = study.sensor_errors(&c);
    let p = smp::BiasProcess::new(&errors);
    let rec = smp::record(p, rate_hz, n, seed, u64::MAX);
    let curve = smp::allan(&rec, rate_hz);
    let fit = smp::fit_allan(&curve);
    stop_check()?;
    let comparison = if scans > 0 {
        let (_, ins, cal, _) = study.model(&c).map_err(BadInput::from)?;
        let schedule = study
            .schedule(&c, ins.scan().len())
            .map_err(BadInput::from)?;
        let bias_only = smp::bias_terms(&errors);
        let model = crate::model::imperfections::reading_model(
            &ins,
            lat,
            az,
            &crate::model::imperfections::ErrorSpec {
                noise_rad_s: 0.0,
                sensor: &bias_only,
                scan: &crate::model::imperfections::ScanErrors::default(),
                schedule: &schedule,
            },
        )
        .map_err(|e| BadInput(e.to_string()))?;
        let cal = crate::model::sensor::Calibration {
            lat_rad: lat.rad(),
            az_rad: az.to_radians(),
            ..cal
        };
        let cell = crate::engine::Cell::new(0, &ins, lat, az, model, cal, &study.estimators)
            .map_err(|e| BadInput(e.to_string()))?;
        let nominal = ins.readings(lat, az);
        let k = ins.sensors()[0].sensor.scale_factor();
        smp::compare_modes(
            &cell,
            p.scaled(k),
            &schedule,
            &nominal,
            rate_hz,
            scans,
            seed,
        )
        .map_err(BadInput)?
    } else {
        Vec::new()
    };
    let wall = t0.elapsed().as_secs_f64();
    let report = smp::SamplesReport::new(&errors, rate_hz, n, &curve, fit, comparison);
    let files = vec![
        ("allan.csv".to_string(), io::csv::records(&report.curve)),
        (
            "allan.svg".to_string(),
            io::plot::allan(&report).into_bytes(),
        ),
        (
            "samples.json".to_string(),
            (serde_json::to_string_pretty(&serde_json::json!({
                "configured": report.configured,
                "recovered": report.recovered,
                "relative_error": report.relative_error,
                "rate_hz": rate_hz,
                "samples": n,
                "modes": report.modes,
            }))? + "\n")
                .into_bytes(),
        ),
        (
            "manifest.json".to_string(),
            small_manifest("samples", &study.file, seed, wall)?,
        ),
    ];
    Ok((files, report.to_text()))
}

/// Writes a command's files and prints its summary.
fn write_and_print((files, text): (Files, String), out: &std::path::Path) -> Result<()> {
    stop_check()?;
    crate::io::write_all(out, &files, |_| false)?;
    print!("{text}");
    Ok(())
}

/// The example study printed by `example-config`.
pub const EXAMPLE_CONFIG: &str = include_str!("example.toml");

/// What a sweep's `manifest.json` records.
#[derive(Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct SweepManifest {
    /// `gyrolat`.
    pub program: String,
    /// Crate version.
    pub version: String,
    /// `sweep`.
    pub command: String,
    /// The study as parsed.
    pub config: StudyFile,
    /// Hash of `config`.
    pub config_hash: String,
    /// Master seed.
    pub seed: u64,
    /// Trials per cell.
    pub trials_per_cell: u64,
    /// Cells in the study.
    pub cells_total: u64,
    /// Cells in this output.
    pub cells: u64,
    /// The shard this output is, if one.
    pub shard: Option<crate::studies::sweep::Shard>,
    /// How it ran: not part of the results, so it differs between runs.
    pub run: RunInfo,
}

/// Timing and threads of a run.
#[derive(Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct RunInfo {
    /// Worker threads (of the merge, for merged outputs).
    pub threads: usize,
    /// Wall time, seconds (summed over shards for merged outputs).
    pub wall_s: f64,
    /// Trials per second over that time.
    pub trials_per_s: f64,
    /// Number of shards merged, for merged outputs.
    pub merged_shards: Option<u64>,
}

fn sweep_files(
    study: &Study,
    results: &[crate::engine::CellResult],
    shard: Option<crate::studies::sweep::Shard>,
    run: RunInfo,
) -> Result<Vec<(String, Vec<u8>)>> {
    use crate::io;
    let rows = crate::studies::sweep::rows(study, results).map_err(BadInput::from)?;
    let mut files = vec![
        ("sweep.csv".to_string(), io::csv::sweep(study, &rows)),
        ("cells.json".to_string(), serde_json::to_vec(results)?),
    ];
    if study.plots && shard.is_none() {
        for (name, svg) in io::plot::sweep_plots(study, &rows) {
            files.push((name, svg.into_bytes()));
        }
    }
    let m = SweepManifest {
        program: "gyrolat".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        command: "sweep".into(),
        config: study.file.clone(),
        config_hash: study.file.hash(),
        seed: study.seed,
        trials_per_cell: study.trials,
        cells_total: study.n_cells(),
        cells: results.len() as u64,
        shard,
        run,
    };
    files.push((
        "manifest.json".into(),
        (serde_json::to_string_pretty(&m)? + "\n").into_bytes(),
    ));
    Ok(files)
}

fn sweep(config: PathBuf, out: PathBuf, shard: Option<String>) -> Result<()> {
    use crate::studies::sweep::Shard;
    let study = Study::new(StudyFile::load(&config)?, true).map_err(BadInput::from)?;
    let shard = match shard {
        Some(s) => Some(Shard::parse(&s).map_err(BadInput::from)?),
        None => Shard::from_slurm(|k| std::env::var(k).ok()).map_err(BadInput::from)?,
    };
    let n_run = (0..study.n_cells())
        .filter(|&i| shard.is_none_or(|s| s.owns(i)))
        .count() as u64;
    let ctl = Control {
        progress: progress(n_run * study.trials),
        stop: Some(stop_flag()),
    };
    let t0 = std::time::Instant::now();
    let results = crate::studies::sweep::run(&study, shard, &ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    if let Some(p) = &ctl.progress {
        p.finish_and_clear();
    }
    let run = RunInfo {
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (n_run * study.trials) as f64 / wall,
        merged_shards: None,
    };
    let files = sweep_files(&study, &results, shard, run)?;
    stop_check()?;
    crate::io::write_all(&out, &files, is_sweep_plot)?;
    eprintln!(
        "sweep: {} of {} cells x {} trials in {:.2} s{} -> {}",
        n_run,
        study.n_cells(),
        study.trials,
        wall,
        shard.map_or(String::new(), |s| format!(" (shard {}/{})", s.k, s.n)),
        out.display()
    );
    Ok(())
}

/// The plots a sweep owns in its output folder (removed when a rerun makes others).
fn is_sweep_plot(name: &str) -> bool {
    name.starts_with("sweep_") && name.ends_with(".svg")
}

fn merge(out: PathBuf, dirs: Vec<PathBuf>) -> Result<()> {
    let mut shards = Vec::new();
    let mut first: Option<SweepManifest> = None;
    let mut wall = 0.0;
    for d in &dirs {
        let read = |name: &str| {
            let p = d.join(name);
            std::fs::read(&p)
                .map_err(|e| BadInput(format!("merge: cannot read {}: {e}", p.display())))
        };
        let m: SweepManifest = serde_json::from_slice(&read("manifest.json")?).map_err(|e| {
            BadInput(format!(
                "merge: {} is not a sweep manifest: {e}",
                d.join("manifest.json").display()
            ))
        })?;
        let Some(shard) = m.shard else {
            return Err(BadInput(format!(
                "merge: {} is not a shard (it has no \"shard\")",
                d.display()
            ))
            .into());
        };
        if shard.k == 0 || shard.k > shard.n || shard.n > m.cells_total.max(1) {
            return Err(BadInput(format!(
                "merge: {} has an invalid shard {}/{} (need 1 <= K <= N <= {} cells)",
                d.display(),
                shard.k,
                shard.n,
                m.cells_total
            ))
            .into());
        }
        if m.version != env!("CARGO_PKG_VERSION") {
            return Err(BadInput(format!(
                "merge: {} was written by gyrolat {}, this is {}",
                d.display(),
                m.version,
                env!("CARGO_PKG_VERSION")
            ))
            .into());
        }
        if let Some(f) = &first
            && (f.config_hash != m.config_hash || f.seed != m.seed || f.config != m.config)
        {
            return Err(BadInput(format!(
                "merge: {} comes from another study (config hash {}, seed {}) than {} (config hash {}, seed {})",
                d.display(),
                m.config_hash,
                m.seed,
                dirs[0].display(),
                f.config_hash,
                f.seed
            ))
            .into());
        }
        let cells: Vec<crate::engine::CellResult> = serde_json::from_slice(&read("cells.json")?)
            .map_err(|e| BadInput(format!("merge: {}: {e}", d.join("cells.json").display())))?;
        if cells.iter().any(|c| !shard.owns(c.index)) || cells.len() as u64 != m.cells {
            return Err(BadInput(format!(
                "merge: {} does not hold exactly the cells of shard {}/{}",
                d.display(),
                shard.k,
                shard.n
            ))
            .into());
        }
        wall += m.run.wall_s;
        shards.push((shard, cells));
        first.get_or_insert(m);
    }
    let m = first.ok_or_else(|| BadInput("merge: no shards given".into()))?;
    let study = Study::new(m.config, true).map_err(BadInput::from)?;
    let n_shards = shards.len() as u64;
    let results = crate::studies::sweep::merge(&study, shards).map_err(BadInput::from)?;
    let run = RunInfo {
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (study.n_cells() * study.trials) as f64 / wall.max(1e-9),
        merged_shards: Some(n_shards),
    };
    crate::io::write_all(
        &out,
        &sweep_files(&study, &results, None, run)?,
        is_sweep_plot,
    )?;
    eprintln!(
        "merge: {} shards, {} cells -> {}",
        n_shards,
        study.n_cells(),
        out.display()
    );
    Ok(())
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Sweep { config, out, shard } => sweep(config, out, shard),
        Command::Merge { out, shards } => merge(out, shards),
        Command::ExampleConfig => {
            print!("{EXAMPLE_CONFIG}");
            Ok(())
        }
        Command::Fig2 {
            out,
            trials,
            seed,
            paper_only,
        } => fig2(out, trials, seed, paper_only),
        Command::Presets => {
            print!("{}", crate::model::imperfections::presets::to_toml());
            Ok(())
        }
        Command::Dwell {
            lat,
            az,
            target_deg,
            config,
            sensor,
            estimators,
            min_dwell_s,
            max_dwell_s,
            points,
            mc_every,
            trials,
            seed,
            out,
        } => {
            let mut file = load(&config)?;
            file.sensor = apply_sensor_args(file.sensor, &sensor);
            if let Some(e) = estimators {
                file.estimators = Some(e.split(',').map(|s| s.trim().to_string()).collect());
            }
            file.trials = Some(trials.or(file.trials).unwrap_or(20_000));
            if let Some(s) = seed {
                file.seed = Some(s);
            }
            let study = one_valued(Study::new(file, false).map_err(BadInput::from)?)?;
            spec::latitude("--lat", lat).map_err(BadInput::from)?;
            spec::azimuth("--az", az).map_err(BadInput::from)?;
            if let Some(t) = target_deg.filter(|t| !(t.is_finite() && *t > 0.0)) {
                return Err(BadInput(format!("--target-deg = {t}: must be finite and > 0")).into());
            }
            if !(min_dwell_s.is_finite() && min_dwell_s > 0.0) {
                return Err(BadInput(format!(
                    "--min-dwell-s = {min_dwell_s}: must be finite and > 0"
                ))
                .into());
            }
            if !(max_dwell_s.is_finite() && max_dwell_s > min_dwell_s) {
                return Err(BadInput(format!(
                    "--max-dwell-s = {max_dwell_s}: must be finite and > --min-dwell-s"
                ))
                .into());
            }
            if !(2..=100_000).contains(&points) {
                return Err(BadInput(format!("--points = {points}: must be in 2..=100000")).into());
            }
            if mc_every < 0 {
                return Err(BadInput(format!("--mc-every = {mc_every}: must be >= 0")).into());
            }
            let run = dwell(crate::studies::dwell::DwellRequest {
                study,
                lat_deg: lat,
                az_deg: az,
                target_deg,
                range_s: (min_dwell_s, max_dwell_s),
                points: points as usize,
                mc_every: mc_every as usize,
            })?;
            write_and_print(run, &out)
        }
        Command::Samples {
            config,
            sensor,
            rate_hz,
            hours,
            lat,
            az,
            scans,
            seed,
            out,
        } => {
            let mut file = load(&config)?;
            file.sensor = apply_sensor_args(file.sensor, &sensor);
            let study = one_valued(Study::new(file, false).map_err(BadInput::from)?)?;
            if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1e5) {
                return Err(
                    BadInput(format!("--rate-hz = {rate_hz}: must be in (0, 100000]")).into(),
                );
            }
            let n = hours * 3600.0 * rate_hz;
            if !(n.is_finite() && (100.0..=5e7).contains(&n)) {
                return Err(BadInput(format!(
                    "--hours = {hours}: the record must have 100 to 5e7 samples at --rate-hz (16 bytes of memory each)"
                ))
                .into());
            }
            let lat = spec::latitude("--lat", lat).map_err(BadInput::from)?;
            spec::azimuth("--az", az).map_err(BadInput::from)?;
            let scans = u64::try_from(scans)
                .map_err(|_| BadInput(format!("--scans = {scans}: must be >= 0")))?;
            let run = samples(&study, rate_hz, n as usize, lat, az, scans, seed)?;
            write_and_print(run, &out)
        }
        Command::Point {
            lat,
            az,
            config,
            sensor,
            trials,
            seed,
            json,
        } => {
            let mut file = load(&config)?;
            file.sensor = apply_sensor_args(file.sensor, &sensor);
            if let Some(t) = trials {
                file.trials = Some(if t == 0 { 1 } else { t });
            }
            if let Some(s) = seed {
                file.seed = Some(s);
            }
            let study = one_valued(Study::new(file, false).map_err(BadInput::from)?)?;
            let lat = spec::latitude("--lat", lat).map_err(BadInput::from)?;
            let az = spec::azimuth("--az", az).map_err(BadInput::from)?;
            let c = study.cell(0);
            let (spec, _, _, _) = study.model(&c).map_err(BadInput::from)?;
            let trials = if trials == Some(0) { 0 } else { study.trials };
            let req = point::PointRequest {
                lat,
                az_deg: az,
                sensor: spec,
                trials,
                seed: study.seed,
                cal_errors: study.calibration_errors(&c),
                scan_errors: study.scan_errors(&c),
                schedule: study.schedule(&c, 6).map_err(BadInput::from)?,
            };
            let ctl = Control {
                progress: progress(trials),
                stop: Some(stop_flag()),
            };
            let report = point::run(&req, &ctl)?;
            if let Some(p) = &ctl.progress {
                p.finish_and_clear();
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", point::to_text(&report));
            }
            Ok(())
        }
    }
}
