//! The command line: arguments, one file per command, signals and
//! progress, over the library. The library names a refused value by its
//! study or request key; [`flagged`] names it by the flag that gave it, and
//! [`exit_status`] makes the error's kind an exit status: 2 for bad input,
//! 130/143 for a signal, 1 otherwise.

mod allan;
mod dwell;
mod estimate;
mod fig2;
pub mod memory;
mod merge;
mod point;
pub mod progress;
mod reproduce;
mod samples;
mod schemes;
mod shell;
pub mod signals;
mod sweep;
pub mod threads;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::error::{Error, ErrorKind};
use crate::io::study_file::{ConfigError, SensorOverrides, StudyFile};
use crate::studies::spec::{Invalid, Shown, Study};

pub use signals::{interrupted_status, stop_flag};
pub use threads::ThreadsArg;

/// A command's result: the library's [`Error`], whose kind is the exit status.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A flag's value refused: `--flag = value: allowed` (exit status 2).
fn bad(flag: &str, value: impl Shown, allowed: impl Into<String>) -> Error {
    Invalid::new(flag, value, allowed).into()
}

/// Writes `text` to standard output. A failure is an error naming it (a
/// full disk: `writing to standard output: No space left on device`); a
/// closed pipe (`| head -1`) ends the output quietly, which is what the
/// reader asked for.
pub fn print(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(Error::Failed(format!("writing to standard output: {e}")))
        }
        _ => Ok(()),
    }
}

/// The flag of each request key the library names in its errors: what a
/// command was given on its command line, not in a study file.
const FLAGS: &[(&str, &str)] = &[
    ("lat_deg", "--lat"),
    ("az_deg", "--az"),
    ("budget_s", "--budget-s"),
    ("max_budget_s", "--max-budget-s"),
    ("sample_rate_hz", "--sample-rate-hz"),
    ("rate_hz", "--rate-hz"),
    ("hours", "--hours"),
    ("scans", "--scans"),
    ("target_deg", "--target-deg"),
    ("min_dwell_s", "--min-dwell-s"),
    ("max_dwell_s", "--max-dwell-s"),
    ("points", "--points"),
    ("polarity", "--polarity"),
    ("readings", "--readings"),
    ("input", "--input"),
    ("column", "--column"),
    ("bootstrap", "--bootstrap"),
    ("units", "--units"),
    ("shard", "--shard"),
];

/// `e` with a refused request key named by its flag (the `FLAGS` table), and a
/// study key by the flag in `given` that set it (a sensor flag over the
/// config's `[sensor]`), wherever the message names it.
pub fn flagged(mut e: Error, given: &[(&str, &str)]) -> Error {
    if let Some(i) = e.invalid_mut() {
        if let Some((_, flag)) = FLAGS.iter().chain(given).find(|(k, _)| *k == i.key) {
            i.key = (*flag).to_string();
        }
        for (key, flag) in given {
            i.allowed = i.allowed.replace(key, flag);
        }
    }
    e
}

/// Monte Carlo error analysis of scanning one-component analytical gyrocompasses.
#[derive(Debug, Parser)]
#[command(name = "gyrolat", version, about, arg_required_else_help = true)]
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
    /// Angle random walk, °/√h (`sensor.arw_deg_rt_h`; a datasheet's
    /// density in °/s/√Hz is 60 times smaller).
    #[arg(long, allow_negative_numbers = true)]
    pub arw_deg_rt_h: Option<f64>,
    /// A sensor grade's error budget (see `gyrolat presets`).
    #[arg(long)]
    pub preset: Option<String>,
    /// A sensor file (`[sensor]` error keys, e.g. from `gyrolat allan`);
    /// the config's own sensor keys override it.
    #[arg(long = "sensor", value_name = "FILE")]
    pub sensor_file: Option<PathBuf>,
}

/// Where a command evaluates: `--lat` (required) and `--az`.
#[derive(Debug, clap::Args, Clone, Copy)]
pub struct LocationArgs {
    /// True latitude, degrees in [-90, 90].
    #[arg(long, allow_negative_numbers = true)]
    pub lat: f64,
    /// True initial azimuth, degrees (default 30°; any finite value, taken mod 360).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub az: f64,
}

/// The Monte Carlo of a command: `--trials` and `--seed` over the study
/// file's `trials` and `seed`.
#[derive(Debug, clap::Args, Clone, Copy, Default)]
pub struct RunArgs {
    /// Monte Carlo trials per cell (default: the config's, else the
    /// command's; 0: first order only, no Monte Carlo).
    #[arg(long, allow_negative_numbers = true)]
    pub trials: Option<i64>,
    /// Master seed (default: the config's, else 42).
    #[arg(long)]
    pub seed: Option<u64>,
}

impl RunArgs {
    /// The study of `file` (one value per parameter) with these flags
    /// over it, and the command's `default` trials where neither gives
    /// them (`None`: the study file's). `--trials 0` is first order only,
    /// as everywhere: the study runs no trial.
    fn one_valued(&self, file: &mut StudyFile, default: Option<i64>) -> Result<Study> {
        self.apply(file, default)?;
        let study = one_valued(file)?;
        Ok(self.first_order_only(study))
    }

    /// Sets `--trials` (at least 1: the file's rule; [`Self::first_order_only`]
    /// makes 0 of it) and `--seed` in `file`.
    fn apply(&self, file: &mut StudyFile, default: Option<i64>) -> Result<()> {
        file.set_run(self.trials, self.seed, default)
            .map_err(|mut e| {
                e.key = "--trials".into();
                e.into()
            })
    }

    /// `study` without Monte Carlo if `--trials 0` was given.
    fn first_order_only(&self, study: Study) -> Study {
        if self.trials == Some(0) {
            study.with_trials(0)
        } else {
            study
        }
    }
}

/// `--estimators`: the estimators to evaluate, over the study file's.
#[derive(Debug, clap::Args, Clone, Default)]
pub struct EstimatorsArg {
    /// Estimators, comma-separated (default: the config's `estimators`,
    /// else the scan's defaults).
    #[arg(long)]
    pub estimators: Option<String>,
}

impl EstimatorsArg {
    /// Sets them in `file`; whether they were given.
    fn apply(&self, file: &mut StudyFile) -> bool {
        if let Some(e) = &self.estimators {
            file.estimators = Some(e.split(',').map(|s| s.trim().to_string()).collect());
        }
        file.estimators.is_some()
    }
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The main job: regenerate everything in `results/` (Fig. 2 and the
    /// sensor studies of a tactical FOG, each in its folder), all or nothing.
    Reproduce(reproduce::Args),
    /// Regenerate Fig. 2 alone: SVG figures, heatmaps, CSV, manifest and report.
    Fig2(fig2::Args),
    /// A trade study over any grid of latitude, azimuth and sensor, calibration and scan parameters.
    Sweep(sweep::Args),
    /// Merge shard outputs into what one unsharded run would have written.
    Merge(merge::Args),
    /// Print a commented study file that `sweep` runs as it is.
    ExampleConfig,
    /// The dwell-time trade-off at one location: σ against the dwell per
    /// position (first order, Monte Carlo at some dwells), its optimum, and
    /// the shortest dwell that meets a target.
    Dwell(dwell::Args),
    /// Sample-level mode for one sensor: a static record's Allan deviation
    /// and the noise coefficients recovered from it, and scans taken sample
    /// by sample against the per-reading model.
    Samples(samples::Args),
    /// Allan analysis of your own static record: the Allan deviation with
    /// confidence intervals, fitted noise coefficients with uncertainties,
    /// and a sensor file any study can use.
    Allan(allan::Args),
    /// Azimuth and latitude from a recorded scan (CSV of samples), with σ
    /// from the record's own noise and a consistency check.
    Estimate(estimate::Args),
    /// Print the sensor presets with the source of every value, or one
    /// preset as a loadable sensor file (`--toml NAME`).
    Presets {
        /// Print this preset as a `[sensor]` table (a sensor file).
        #[arg(long)]
        toml: Option<String>,
    },
    /// One location: every estimator's estimate, error and statistics.
    Point(point::Args),
    /// Which scheme to build: for one sensor and a time budget, every scan
    /// scheme (two-position, maytagging, the paper's, rings, carousel) at its
    /// best split of the budget, ranked, with Monte Carlo at the chosen point.
    Schemes(schemes::Args),
    /// Print a shell completion script: `gyrolat completions bash >
    /// /etc/bash_completion.d/gyrolat` (also zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print a man page (roff): `gyrolat man > gyrolat.1; man ./gyrolat.1`
    /// for the main page, `gyrolat man sweep` for gyrolat-sweep(1), or
    /// `gyrolat man --out DIR` to write every page (gyrolat.1,
    /// gyrolat-sweep.1, …) into DIR.
    Man(shell::ManArgs),
}

/// The example study printed by `example-config`.
pub const EXAMPLE_CONFIG: &str = include_str!("example.toml");

impl SensorArgs {
    /// The study keys these flags set, with the flag: a value they give
    /// that the library refuses is named by the flag.
    fn given(&self) -> Vec<(&'static str, &'static str)> {
        [
            (
                self.bias_deg_h.is_some(),
                "sensor.bias_deg_h",
                "--bias-deg-h",
            ),
            (
                self.scale_factor.is_some(),
                "sensor.scale_factor",
                "--scale-factor",
            ),
            (
                self.noise_deg_h.is_some(),
                "sensor.noise_deg_h",
                "--noise-deg-h",
            ),
            (
                self.arw_deg_rt_h.is_some(),
                "sensor.arw_deg_rt_h",
                "--arw-deg-rt-h",
            ),
            (self.preset.is_some(), "sensor.preset", "--preset"),
        ]
        .into_iter()
        .filter(|g| g.0)
        .map(|(_, k, f)| (k, f))
        .collect()
    }
}

impl Command {
    /// The sensor flags of a command that takes them.
    fn sensor(&self) -> Option<&SensorArgs> {
        match self {
            Command::Dwell(a) => Some(&a.sensor),
            Command::Samples(a) => Some(&a.sensor),
            Command::Point(a) => Some(&a.sensor),
            Command::Schemes(a) => Some(&a.sensor),
            _ => None,
        }
    }

    /// The `--threads` of a command that computes; `None` for the others.
    fn threads(&self) -> Option<&ThreadsArg> {
        match self {
            Command::Reproduce(a) => Some(&a.threads),
            Command::Fig2(a) => Some(&a.threads),
            Command::Sweep(a) => Some(&a.threads),
            Command::Merge(a) => Some(&a.threads),
            Command::Dwell(a) => Some(&a.threads),
            Command::Samples(a) => Some(&a.threads),
            Command::Point(a) => Some(&a.threads),
            Command::Schemes(a) => Some(&a.threads),
            Command::Allan(a) => Some(&a.threads),
            Command::Estimate(a) => Some(&a.threads),
            Command::ExampleConfig
            | Command::Completions { .. }
            | Command::Man(_)
            | Command::Presets { .. } => None,
        }
    }
}

/// Runs the parsed command line: the signal handlers first (so that
/// SIGINT and SIGTERM stop any phase of any command cleanly), the worker
/// pool of a command that computes, then the command.
pub fn run(cli: Cli) -> Result<()> {
    let _ = stop_flag();
    if let Some(t) = cli.command.threads() {
        let n = threads::count(t.threads.as_deref(), |k| std::env::var(k).ok())?;
        threads::configure(n)?;
    }
    let given = cli
        .command
        .sensor()
        .map_or_else(Vec::new, SensorArgs::given);
    dispatch(cli.command).map_err(|e| flagged(e, &given))
}

fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Reproduce(a) => reproduce::run(a),
        Command::Fig2(a) => fig2::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => merge::run(a),
        Command::ExampleConfig => print(EXAMPLE_CONFIG),
        Command::Presets { toml: None } => print(&crate::model::imperfections::presets::to_toml()),
        Command::Presets { toml: Some(name) } => {
            let p = crate::studies::spec::preset(&name)?;
            let terms: Vec<_> = p
                .values
                .iter()
                .filter(|v| v.1 != 0.0)
                .map(|v| (v.0, v.1))
                .collect();
            print(&crate::io::study_file::sensor_toml(
                &terms,
                Some(p.sample_rate_hz.0),
                &[
                    format!("gyrolat preset {}: {}", p.name, p.description),
                    "a sensor file: [sensor] file = \"this.toml\" in a study, or --sensor this.toml".into(),
                ],
            ))
        }
        Command::Allan(a) => allan::run(a),
        Command::Estimate(a) => estimate::run(a),
        Command::Dwell(a) => dwell::run(a),
        Command::Samples(a) => samples::run(a),
        Command::Point(a) => point::run(a),
        Command::Schemes(a) => schemes::run(a),
        Command::Completions { shell } => shell::completions(shell),
        Command::Man(a) => shell::man(a),
    }
}

/// The exit status of a failed command: 2 for bad input (the error names
/// the key, flag or value), 130 or 143 for SIGINT or SIGTERM, 1 otherwise
/// (e.g. an output folder that cannot be written).
pub fn exit_status(e: &Error) -> u8 {
    match e.kind() {
        ErrorKind::Invalid => 2,
        ErrorKind::Interrupted => interrupted_status(),
        ErrorKind::Failed => 1,
    }
}

/// The files of a command: names relative to its output folder, and bytes.
type Files = Vec<(String, Vec<u8>)>;

/// The study file given, or the empty one.
fn load(config: &Option<PathBuf>) -> Result<StudyFile, ConfigError> {
    match config {
        Some(p) => StudyFile::load(p),
        None => Ok(StudyFile::default()),
    }
}

/// The sensor flags over the file's `[sensor]` table, and a `--sensor`
/// file under both (it fills only the terms neither set).
fn apply_sensor_args(f: &mut StudyFile, a: &SensorArgs) -> Result<(), ConfigError> {
    f.apply_sensor(&SensorOverrides {
        bias_deg_h: a.bias_deg_h,
        scale_factor: a.scale_factor,
        noise_deg_h: a.noise_deg_h,
        arw_deg_rt_h: a.arw_deg_rt_h,
        preset: a.preset.clone(),
        sensor_file: a.sensor_file.clone(),
    })
}

/// A study whose parameters have one value each (point, dwell, samples).
fn one_valued(file: &StudyFile) -> Result<Study> {
    Ok(file.one_valued()?)
}

/// Holds the output folder `out` for this run ([`crate::io::OutputLock`]):
/// a second run into it meanwhile is refused.
fn lock_output(out: &Path) -> Result<crate::io::OutputLock> {
    Ok(crate::io::OutputLock::acquire(out)?)
}

/// Writes a command's files and prints its summary.
fn write_and_print((files, text): (Files, String), out: &Path) -> Result<()> {
    write_and_print_with((files, text), out, Vec::new())
}

/// Writes a command's files into `out` and `extra` files at their own
/// paths, all in one staged set (all or none are written), and prints its
/// summary.
fn write_and_print_with(
    (files, text): (Files, String),
    out: &Path,
    extra: Vec<(PathBuf, Vec<u8>)>,
) -> Result<()> {
    signals::stop_check()?;
    crate::io::write_all_with(out, &files, &extra, |_| false)?;
    print(&text)
}

/// Checks, before a command computes, the files it writes outside its
/// `--out` folder (`extra`: each flag and its path, e.g. `--write-record
/// FILE`): each must be a file name in a folder that is, or can be made,
/// a folder, and none may be another of them, a file the command writes
/// into `out` (`names`) or the folder's lock file; a collision is refused
/// naming both.
fn check_extra_outputs(out: &Path, names: &[&str], extra: &[(&str, &Path)]) -> Result<()> {
    use crate::io::input::shown_path;
    use crate::io::{LOCK_FILE, resolved};
    let out_shown = shown_path(out);
    let mut taken: Vec<(PathBuf, String)> = names
        .iter()
        .map(|n| {
            let what = format!("the file {n} this run writes into --out {out_shown}");
            (resolved(&out.join(n)), what)
        })
        .collect();
    taken.push((
        resolved(&out.join(LOCK_FILE)),
        format!("the lock file {LOCK_FILE} this run holds in --out {out_shown}"),
    ));
    for &(flag, path) in extra {
        let shown = shown_path(path);
        if path.file_name().is_none() || path.as_os_str().to_string_lossy().ends_with('/') {
            return Err(bad(flag, shown, "not a file name"));
        }
        if path.is_dir() {
            return Err(bad(flag, shown, "is a folder: give a file name"));
        }
        let mut ancestor = path.parent();
        while let Some(a) = ancestor.filter(|a| !a.as_os_str().is_empty()) {
            if a.exists() {
                if !a.is_dir() {
                    return Err(bad(
                        flag,
                        shown,
                        format!("{} is not a folder", shown_path(a)),
                    ));
                }
                break;
            }
            ancestor = a.parent();
        }
        let r = resolved(path);
        if let Some((_, what)) = taken.iter().find(|(t, _)| *t == r) {
            return Err(bad(flag, shown, format!("is {what}: give another file")));
        }
        taken.push((r, format!("the file of {flag} as well")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::model::imperfections::Term;

    /// `example-config` and `docs/errors.md` document every error term of
    /// the table (a new row that they leave out fails here).
    #[test]
    fn every_error_term_is_documented() {
        let errors_md = include_str!("../../docs/errors.md");
        for t in Term::ALL {
            assert!(
                super::EXAMPLE_CONFIG.contains(&format!("{} = ", t.field())),
                "example-config lacks {}",
                t.key()
            );
            assert!(
                errors_md.contains(t.field()),
                "docs/errors.md lacks {}",
                t.key()
            );
        }
    }
}
