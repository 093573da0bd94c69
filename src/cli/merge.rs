//! `gyrolat merge`: shard outputs into what one run would have written.

use std::path::{Path, PathBuf};

use super::Result;

use super::sweep::{files, is_sweep_plot};
use super::{ThreadsArg, bad, lock_output, signals};
use crate::engine::CellResult;
use crate::io::manifest::{self, RunInfo, ShardError, SweepManifest};
use crate::io::{self};
use crate::studies::spec::Study;
use crate::studies::sweep::{self as study, Shard, SlurmTask};

/// Arguments of `merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder (not one of the shards).
    #[arg(long)]
    pub out: PathBuf,
    /// The shards' output folders.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Refuses an output folder that is one of the inputs: the merge would
/// replace the shard it reads.
fn check_out(out: &Path, shards: &[PathBuf]) -> Result<()> {
    let Ok(o) = out.canonicalize() else {
        return Ok(()); // not there yet: none of the inputs
    };
    for d in shards {
        if d.canonicalize().is_ok_and(|c| c == o) {
            return Err(bad(
                "--out",
                out.display().to_string(),
                "it is one of the shards being merged; merge into another folder",
            ));
        }
    }
    Ok(())
}

/// Checks a shard's manifest and cells against the study of the first
/// shard (`study`, from `first`).
fn check_shard(
    d: &Path,
    m: &SweepManifest,
    cells: &[crate::engine::CellResult],
    first: &SweepManifest,
    study: &Study,
) -> Result<(), ShardError> {
    if first.config_hash != m.config_hash || first.seed != m.seed || first.config != m.config {
        return Err(ShardError::Mismatch(format!(
            "{} comes from another study (config hash {}, seed {}) than the first shard (config hash {}, seed {})",
            d.display(),
            m.config_hash,
            m.seed,
            first.config_hash,
            first.seed
        )));
    }
    let bad = |reason: String| ShardError::Cells {
        path: d.display().to_string(),
        reason,
    };
    let hash = m.config.hash().map_err(|e| bad(e.to_string()))?;
    if hash != m.config_hash {
        return Err(bad(format!(
            "config_hash = {} but its config hashes to {hash}",
            m.config_hash
        )));
    }
    if m.seed != study.seed()
        || m.trials_per_cell != study.trials()
        || m.cells_total != study.n_cells()
    {
        return Err(bad(format!(
            "seed {}, {} trials per cell, {} cells in all, but its config says seed {}, {} trials, {} cells",
            m.seed,
            m.trials_per_cell,
            m.cells_total,
            study.seed(),
            study.trials(),
            study.n_cells()
        )));
    }
    let shard = m.shard.expect("read_shard checks that it is a shard");
    study::check_cells(study, shard, cells).map_err(|e| bad(e.to_string()))
}

/// The error for missing shards, naming each (and its Slurm array task, if
/// the shards ran as one).
fn missing(n: u64, given: &[(Shard, Option<SlurmTask>)]) -> Option<ShardError> {
    let shards: Vec<Shard> = given.iter().map(|g| g.0).collect();
    let ks = study::missing_shards(n, &shards);
    if ks.is_empty() || shards.iter().any(|s| s.n != n) {
        return None;
    }
    let tasks = given.iter().find_map(|g| g.1).map_or(String::new(), |t| {
        let ids: Vec<String> = ks
            .iter()
            .take(20)
            .filter_map(|&k| t.task_of(k))
            .map(|i| i.to_string())
            .collect();
        format!(
            " (Slurm array tasks {}{})",
            ids.join(", "),
            if ks.len() > 20 { ", ..." } else { "" }
        )
    });
    let (what, them) = if ks.len() == 1 {
        ("shard", "it")
    } else {
        ("shards", "each")
    };
    Some(ShardError::Mismatch(format!(
        "{what} {}: missing{tasks}; run {them} (sweep --shard K/{n}, or scontrol requeue of its array task) and merge again",
        study::list_shards(&ks, n)
    )))
}

/// Runs `merge`.
pub fn run(a: Args) -> Result<()> {
    check_out(&a.out, &a.shards)?;
    // Reading and checking the shards validates their study: stoppable.
    let (a, read) = signals::interruptible(move || {
        let read = read_shards(&a)?;
        Ok((a, read))
    })?;
    let Read {
        shards,
        first: m,
        study,
        wall,
    } = read;
    super::sweep::plan(&study, study.n_cells())?;
    let _lock = lock_output(&a.out)?;
    let n_shards = shards.len() as u64;
    let (results, rows, study) = signals::interruptible(move || {
        let results = study::merge(&study, shards)?;
        let rows = study::rows(&study, &results)?;
        Ok((results, rows, study))
    })?;
    let run = RunInfo {
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (study.n_cells() * study.trials()) as f64 / wall.max(1e-9),
        merged_shards: Some(n_shards),
        slurm_task: None,
    };
    signals::stop_check()?;
    io::write_all(
        &a.out,
        &files(&m.config, &study, &results, &rows, None, run)?,
        is_sweep_plot,
    )?;
    eprintln!(
        "merge: {} shards, {} cells -> {}",
        n_shards,
        study.n_cells(),
        a.out.display()
    );
    Ok(())
}

/// The shards of a merge, read and checked.
struct Read {
    /// Each shard and its cells.
    shards: Vec<(Shard, Vec<CellResult>)>,
    /// The first shard's manifest.
    first: SweepManifest,
    /// Its study.
    study: Study,
    /// The shards' wall time, summed.
    wall: f64,
}

/// Every shard of `a`, checked against the first's study, and none missing.
fn read_shards(a: &Args) -> Result<Read> {
    let mut shards = Vec::new();
    let mut given = Vec::new();
    let mut first: Option<(SweepManifest, Study)> = None;
    let mut wall = 0.0;
    for d in &a.shards {
        let (m, cells) = manifest::read_shard(d)?;
        if first.is_none() {
            let s = m.config.study(true)?;
            first = Some((m.clone(), s));
        }
        let (f, s) = first.as_ref().expect("set above");
        check_shard(d, &m, &cells, f, s)?;
        wall += m.run.wall_s;
        let shard = m.shard.expect("read_shard checks that it is a shard");
        given.push((shard, m.run.slurm_task));
        shards.push((shard, cells));
    }
    let (m, study) = first.ok_or_else(|| ShardError::Mismatch("no shards given".into()))?;
    let n = shards[0].0.n;
    if let Some(e) = missing(n, &given) {
        return Err(e.into());
    }
    Ok(Read {
        shards,
        first: m,
        study,
        wall,
    })
}
