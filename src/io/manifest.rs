//! The records a run leaves beside its outputs: what ran (version,
//! configuration, seed, trials) and how (threads, wall time), and reading
//! a shard's record back for `merge`.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::engine::CellResult;
use crate::io::ExportError;
use crate::io::study_file::StudyFile;
use crate::studies::spec::MAX_CELLS;
use crate::studies::sweep::{Shard, SlurmTask};

/// The program's name in every manifest.
pub const PROGRAM: &str = "gyrolat";
/// The crate version in every manifest.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A grid run's record (`fig2`): version, configuration, seed, trials,
/// threads, timing.
#[derive(Debug, Serialize)]
pub struct Manifest<'a, C: Serialize> {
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

/// The record of a one-location command (`dwell`, `samples`); written
/// with its keys, and the configuration's, in alphabetical order
/// ([`SmallManifest::to_json`]).
#[derive(Debug, Serialize)]
pub struct SmallManifest<'a> {
    /// `gyrolat`.
    pub program: &'static str,
    /// Crate version.
    pub version: &'static str,
    /// The command.
    pub command: &'a str,
    /// The study as parsed.
    pub config: &'a StudyFile,
    /// The command's own arguments beyond the study (location, target,
    /// rates, lengths), as the run used them.
    pub arguments: serde_json::Value,
    /// Master seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Wall time, seconds.
    pub wall_s: f64,
}

/// What a sweep's `manifest.json` records.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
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
    pub shard: Option<Shard>,
    /// How it ran: not part of the results, so it differs between runs.
    pub run: RunInfo,
}

/// Timing and threads of a run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunInfo {
    /// Worker threads (of the merge, for merged outputs).
    pub threads: usize,
    /// Wall time, seconds (summed over shards for merged outputs).
    pub wall_s: f64,
    /// Trials per second over that time.
    pub trials_per_s: f64,
    /// Number of shards merged, for merged outputs.
    pub merged_shards: Option<u64>,
    /// The Slurm array task a shard ran as, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm_task: Option<SlurmTask>,
}

impl<'a> SmallManifest<'a> {
    /// The manifest of a `command` run of the study `config` with its own
    /// `arguments` and `seed`, on this process's worker threads, that took
    /// `wall_s` seconds.
    pub fn new(
        command: &'a str,
        config: &'a StudyFile,
        arguments: serde_json::Value,
        seed: u64,
        wall_s: f64,
    ) -> Self {
        Self {
            program: PROGRAM,
            version: VERSION,
            command,
            config,
            arguments,
            seed,
            threads: rayon::current_num_threads(),
            wall_s,
        }
    }

    /// Pretty JSON, keys sorted at every level.
    pub fn to_json(&self) -> Result<Vec<u8>, ExportError> {
        to_json(&serde_json::to_value(self)?)
    }
}

/// Pretty JSON with a final newline.
pub fn to_json<T: Serialize>(value: &T) -> Result<Vec<u8>, ExportError> {
    Ok((serde_json::to_string_pretty(value)? + "\n").into_bytes())
}

/// A shard folder that `merge` cannot use (exit status 2).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ShardError {
    /// A file of the shard could not be read.
    #[error("merge: cannot read {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A file of the shard is not what a sweep writes.
    #[error("merge: {path} is not a sweep {what}: {reason}")]
    Format {
        /// The file.
        path: String,
        /// `manifest` or `cells.json`.
        what: &'static str,
        /// The parser's reason.
        reason: String,
    },
    /// The folder holds something other than a shard, or a shard that does
    /// not fit the others.
    #[error("merge: {0}")]
    Mismatch(String),
    /// A shard's cells are not what a run of its study gives.
    #[error("merge: {path} holds results that are not its study's: {reason}")]
    Cells {
        /// The shard folder.
        path: String,
        /// What is wrong, naming the cell.
        reason: String,
    },
}

/// What `cells.json` says about itself, in the file.
pub const CELLS_ABOUT: &str = "Monte Carlo statistics of every cell and estimator, mergeable across shards. \
lat_deg, az_deg and params: the cell's coordinates (params: every swept study key). \
Per estimator: trials run, undefined (trials without a value, left out of the moments), \
moments of the error in radians over the defined trials: n, mean, m2 = sum (x - mean)^2, m3 = sum (x - mean)^3, \
m4 = sum (x - mean)^4 (central moment sums, merged by Pebay's formulas), max_abs = largest |x|; \
noise_free_error: the error on the noise-free readings in radians, or {\"undefined\": reason}.";

/// One cell of `cells.json`: its coordinates beside its statistics.
#[derive(Debug, Serialize)]
struct CellOut<'a> {
    index: u64,
    lat_deg: f64,
    az_deg: f64,
    params: std::collections::BTreeMap<&'static str, f64>,
    estimators: &'a [crate::engine::EstimatorStats],
}

/// `cells.json` as written.
#[derive(Debug, Serialize)]
struct CellsOut<'a> {
    about: &'static str,
    units: &'static str,
    cells: Vec<CellOut<'a>>,
}

/// `cells.json` as read back: the statistics (coordinates are derived
/// from the study again, never trusted).
#[derive(Debug, Deserialize)]
struct CellsIn {
    cells: Vec<CellResult>,
}

/// `cells.json` of `results` of `study`: a self-describing document
/// ([`CELLS_ABOUT`]) with each cell's coordinates and statistics.
pub fn cells_json(
    study: &crate::studies::spec::Study,
    results: &[CellResult],
) -> Result<Vec<u8>, ExportError> {
    let swept: Vec<_> = study.swept().map(|(p, _)| p).collect();
    let cells = results
        .iter()
        .map(|r| {
            let c = study.cell(r.index);
            CellOut {
                index: r.index,
                lat_deg: c.lat_deg,
                az_deg: c.az_deg,
                params: swept.iter().map(|&p| (p.key(), c[p])).collect(),
                estimators: &r.estimators,
            }
        })
        .collect();
    serde_json::to_vec(&CellsOut {
        about: CELLS_ABOUT,
        units: "rad",
        cells,
    })
    .map_err(ExportError::Json)
}

/// Most bytes of a shard's `manifest.json` (its study file and a few numbers).
const MAX_MANIFEST_BYTES: u64 = 16 << 20;
/// Most bytes of one cell of `cells.json` (every estimator, generously).
const MAX_CELL_BYTES: u64 = 64 << 10;

/// Reads a shard folder's `manifest.json` and `cells.json`.
///
/// Everything read is bounded before it is allocated: the manifest's size,
/// its split (`1 <= K <= N <= cells_total <= MAX_CELLS`, and `cells` the
/// number shard K owns), and `cells.json`'s size by that count.
pub fn read_shard(dir: &Path) -> Result<(SweepManifest, Vec<CellResult>), ShardError> {
    let read = |name: &str, max: u64| {
        let p = dir.join(name);
        let fail = |reason: String| ShardError::Read {
            path: p.display().to_string(),
            reason,
        };
        let len = crate::io::input::size_of(&p).map_err(|e| fail(e.reason))?;
        if len > max {
            return Err(fail(format!(
                "{len} bytes, more than the {max} a shard of it can have"
            )));
        }
        crate::io::input::read_bytes(&p, max).map_err(|e| fail(e.reason))
    };
    let manifest: SweepManifest =
        serde_json::from_slice(&read("manifest.json", MAX_MANIFEST_BYTES)?).map_err(|e| {
            ShardError::Format {
                path: dir.join("manifest.json").display().to_string(),
                what: "manifest",
                reason: e.to_string(),
            }
        })?;
    let Some(shard) = manifest.shard else {
        return Err(ShardError::Mismatch(format!(
            "{} is not a shard (it has no \"shard\")",
            dir.display()
        )));
    };
    if !(1..=MAX_CELLS).contains(&manifest.cells_total) {
        return Err(ShardError::Mismatch(format!(
            "{} has cells_total = {}: a study has 1 to {MAX_CELLS} cells",
            dir.display(),
            manifest.cells_total
        )));
    }
    if shard.k == 0 || shard.k > shard.n || shard.n > manifest.cells_total {
        return Err(ShardError::Mismatch(format!(
            "{} has an invalid shard {}/{} (need 1 <= K <= N <= {} cells)",
            dir.display(),
            shard.k,
            shard.n,
            manifest.cells_total
        )));
    }
    if manifest.cells != shard.cells_of(manifest.cells_total) {
        return Err(ShardError::Mismatch(format!(
            "{} has cells = {}, but shard {}/{} of {} cells holds {}",
            dir.display(),
            manifest.cells,
            shard.k,
            shard.n,
            manifest.cells_total,
            shard.cells_of(manifest.cells_total)
        )));
    }
    if manifest.version != VERSION {
        return Err(ShardError::Mismatch(format!(
            "{} was written by gyrolat {}, this is {}",
            dir.display(),
            manifest.version,
            VERSION
        )));
    }
    let cells: Vec<CellResult> = serde_json::from_slice::<CellsIn>(&read(
        "cells.json",
        manifest.cells * MAX_CELL_BYTES + 4096,
    )?)
    .map_err(|e| ShardError::Format {
        path: dir.join("cells.json").display().to_string(),
        what: "cells.json",
        reason: e.to_string(),
    })?
    .cells;
    if cells.iter().any(|c| !shard.owns(c.index)) || cells.len() as u64 != manifest.cells {
        return Err(ShardError::Mismatch(format!(
            "{} does not hold exactly the cells of shard {}/{}",
            dir.display(),
            shard.k,
            shard.n
        )));
    }
    Ok((manifest, cells))
}
