//! `gyrolat sweep`: a trade study, whole or one shard.

use std::path::PathBuf;

use super::Result;

use super::{Files, RunArgs, ThreadsArg, bad, lock_output, memory, progress, signals};
use crate::engine::CellResult;
use crate::io::manifest::{self, RunInfo, SweepManifest};
use crate::io::study_file::StudyFile;
use crate::io::{self};
use crate::studies::spec::Study;
use crate::studies::sweep::{self as study, Plan, Row, Shard, SlurmTask};

/// Arguments of `sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The study file (see `gyrolat example-config`).
    #[arg(long)]
    pub config: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Run shard K of N (1 <= K <= N <= cells); default: the Slurm job array's task, else all cells.
    #[arg(long)]
    pub shard: Option<String>,
    /// Trials per cell and seed, over the study's `trials` and `seed`.
    #[command(flatten)]
    pub run: RunArgs,
    /// Print what the run would take (cells, trials, memory, and time from
    /// the throughput measured on the study's first cell) and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// The files of a sweep's (or merge's) results: `sweep.csv`, `cells.json`,
/// the plots of an unsharded run, and the manifest.
pub fn files(
    file: &StudyFile,
    study: &Study,
    results: &[CellResult],
    rows: &[Row],
    shard: Option<Shard>,
    run: RunInfo,
) -> Result<Files> {
    let mut files = vec![
        ("sweep.csv".to_string(), io::csv::sweep(study, rows)?),
        (
            "cells.json".to_string(),
            manifest::cells_json(study, results)?,
        ),
    ];
    if study.plots() && shard.is_none() {
        let plots = io::plot::sweep_plots(study, rows)?;
        for why in &plots.refused {
            eprintln!("sweep: {why}");
        }
        for (name, svg) in plots.files {
            files.push((name, svg.into_bytes()));
        }
    }
    let m = SweepManifest {
        program: manifest::PROGRAM.into(),
        version: manifest::VERSION.into(),
        command: "sweep".into(),
        config: file.clone(),
        config_hash: file.hash()?,
        seed: study.seed(),
        trials_per_cell: study.trials(),
        cells_total: study.n_cells(),
        cells: results.len() as u64,
        shard,
        run,
    };
    files.push(("manifest.json".into(), manifest::to_json(&m)?));
    Ok(files)
}

/// The plots a sweep owns in its output folder (removed when a rerun makes others).
pub fn is_sweep_plot(name: &str) -> bool {
    name.starts_with("sweep_") && name.ends_with(".svg")
}

/// The plan for `cells` cells of `study`, refused if its memory exceeds
/// what this process may use.
pub fn plan(study: &Study, cells: u64) -> Result<Plan> {
    let threads = rayon::current_num_threads();
    let available = memory::available(threads);
    let plan = Plan::new(study, cells, threads, available);
    if let Some(a) = available.filter(|&a| plan.bytes() > a) {
        return Err(bad(
            "--config",
            format!(
                "a study of about {} of memory",
                memory::show_bytes(plan.bytes())
            ),
            format!(
                "more than the {} this process may use: {} cells x {} estimators of results ({}), {} cell(s) of {} built at a time; run it in shards (--shard K/N), or with fewer cells or estimators",
                memory::show_bytes(a),
                cells,
                study.estimators().len(),
                memory::show_bytes(plan.output_bytes),
                plan.chunk,
                memory::show_bytes(plan.cell_bytes),
            ),
        ));
    }
    Ok(plan)
}

/// Runs `sweep`.
pub fn run(a: Args) -> Result<()> {
    // Validation binds the estimators, a ring's least squares too: stoppable.
    let (a, file, study) = signals::interruptible(move || {
        let mut file = StudyFile::load(&a.config)?;
        a.run.apply(&mut file, None)?;
        let study = a.run.first_order_only(file.study(true)?);
        Ok((a, file, study))
    })?;
    let env = |k: &str| std::env::var(k).ok();
    let (shard, slurm_task) = match a.shard {
        Some(s) => {
            let shard = Shard::parse(&s)?;
            shard.check_split("--shard", s.as_str(), study.n_cells())?;
            (Some(shard), None)
        }
        None => match Shard::from_slurm(env)? {
            Some(shard) => {
                shard.check_split("SLURM_ARRAY_TASK_COUNT", shard.n, study.n_cells())?;
                (Some(shard), SlurmTask::from_env(env))
            }
            None => (None, None),
        },
    };
    let n_run = shard.map_or(study.n_cells(), |s| s.cells_of(study.n_cells()));
    let plan = plan(&study, n_run)?;
    if a.dry_run {
        super::print(&format!("{}\n", dry_run(&study, n_run, &plan)?))?;
        return Ok(());
    }
    let _lock = lock_output(&a.out)?;
    let (ctl, bar) = progress::control(n_run * study.trials());
    let t0 = std::time::Instant::now();
    let swept = {
        let study = study.clone();
        signals::interruptible(move || Ok(study::run(&study, shard, &plan, &ctl)?))?
    };
    let wall = t0.elapsed().as_secs_f64();
    progress::finish(bar);
    let run = RunInfo {
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (n_run * study.trials()) as f64 / wall,
        merged_shards: None,
        slurm_task,
    };
    let files = files(&file, &study, &swept.results, &swept.rows, shard, run)?;
    signals::stop_check()?;
    io::write_all(&a.out, &files, is_sweep_plot)?;
    eprintln!(
        "sweep: {} of {} cells x {} trials in {:.2} s{} -> {}",
        n_run,
        study.n_cells(),
        study.trials(),
        wall,
        shard.map_or(String::new(), |s| format!(" (shard {}/{})", s.k, s.n)),
        a.out.display()
    );
    Ok(())
}

/// What `--dry-run` prints: the run's size, its memory plan, and its time
/// as [`study::estimate`] measures it on this machine (cells across the
/// study built and given their first-order rows together, and its first
/// and last cell probed for their trial rate after a warm-up).
fn dry_run(study: &Study, n_run: u64, plan: &Plan) -> Result<String> {
    let trials = n_run * study.trials();
    let (ctl, _) = progress::control(0);
    let e = study::estimate(study, n_run, &ctl)?;
    Ok(format!(
        "sweep --dry-run: {} cells x {} trials = {} trials, {} estimators; memory about {} ({} of results, {} cell(s) of {} built at a time); \
         about {:.3} s on {} threads (timed on cells of the study); nothing written",
        n_run,
        study.trials(),
        trials,
        study.estimators().len(),
        memory::show_bytes(plan.bytes()),
        memory::show_bytes(plan.output_bytes),
        plan.chunk,
        memory::show_bytes(plan.cell_bytes),
        e.seconds,
        rayon::current_num_threads(),
    ))
}
