//! The command line: argument parsing and the commands, over the library.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};
use thiserror::Error;

use crate::config::{self, ConfigError, SensorFile, StudyFile};
use crate::mc::Control;
use crate::point;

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
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Regenerate Fig. 2: SVG figures, heatmaps, CSV, manifest and report.
    Fig2 {
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Trials per cell (default 1000000: σ known to ±0.14 % at 95 %).
        #[arg(long)]
        trials: Option<i64>,
        /// Master seed.
        #[arg(long, default_value_t = 42)]
        seed: u64,
    },
    /// One location: every estimator's estimate, error and statistics.
    Point {
        /// True latitude, degrees in [-90, 90].
        #[arg(long, allow_negative_numbers = true)]
        lat: f64,
        /// True initial azimuth, degrees.
        #[arg(long, allow_negative_numbers = true)]
        az: f64,
        /// A study file; its `[sensor]` table, `seed` and `trials` are used.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Sensor options.
        #[command(flatten)]
        sensor: SensorArgs,
        /// Monte Carlo trials (default: the config's, else 100000; 0 for none).
        #[arg(long)]
        trials: Option<i64>,
        /// Master seed (default: the config's, else 42).
        #[arg(long)]
        seed: Option<u64>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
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
        f.bias_deg_h = v;
    }
    if let Some(v) = a.scale_factor {
        f.scale_factor = v;
    }
    if let Some(v) = a.noise_deg_h {
        f.noise_deg_h = v;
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

fn fig2(out: PathBuf, trials: Option<i64>, seed: u64) -> Result<()> {
    use crate::fig2::{Fig2Config, Panel, compute};
    use crate::output;
    let mut cfg = Fig2Config {
        seed,
        ..Fig2Config::default()
    };
    if let Some(n) = trials {
        cfg.trials = config::trials("--trials", n).map_err(BadInput::from)?;
    }
    let cells = (cfg.lat_deg.len() * cfg.az_deg.len()) as u64;
    let ctl = Control {
        progress: progress(cells * cfg.trials),
        ..Control::default()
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
    let mut files = vec![("fig2.csv".to_string(), output::csv::fig2(&f))];
    for p in Panel::BOTH {
        files.push((
            format!("fig{}.svg", p.name()),
            output::plot::fig2_panel(&f, p).into_bytes(),
        ));
        files.push((
            format!("fig{}_ratios.svg", p.name()),
            output::plot::ratio_heatmaps(&f, p).into_bytes(),
        ));
    }
    files.push(("report.md".into(), output::report::fig2(&f).into_bytes()));
    files.push((
        "manifest.json".into(),
        (serde_json::to_string_pretty(&manifest)? + "\n").into_bytes(),
    ));
    output::write_all(&out, &files)?;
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

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Fig2 { out, trials, seed } => fig2(out, trials, seed),
        Command::Point {
            lat,
            az,
            config,
            sensor,
            trials,
            seed,
            json,
        } => {
            let file = load(&config)?;
            let spec = apply_sensor_args(file.sensor.clone(), &sensor)
                .validate()
                .map_err(BadInput::from)?;
            let trials = match trials.or(file.trials) {
                Some(0) => 0,
                Some(n) => config::trials("trials", n).map_err(BadInput::from)?,
                None => 100_000,
            };
            let req = point::PointRequest {
                lat: config::latitude("--lat", lat).map_err(BadInput::from)?,
                az_deg: config::azimuth("--az", az).map_err(BadInput::from)?,
                sensor: spec,
                trials,
                seed: seed.or(file.seed).unwrap_or(42),
            };
            let ctl = Control {
                progress: progress(trials),
                ..Control::default()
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
