//! `gyrolat merge`: shard outputs into what one run would have written.

use std::path::PathBuf;

use anyhow::Result;

use super::lock_output;
use super::sweep::{files, is_sweep_plot};
use crate::io::manifest::{self, RunInfo, ShardError, SweepManifest};
use crate::io::{self};
use crate::studies::sweep as study;

/// Arguments of `merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// The shards' output folders.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

/// Runs `merge`.
pub fn run(a: Args) -> Result<()> {
    let mut shards = Vec::new();
    let mut first: Option<SweepManifest> = None;
    let mut wall = 0.0;
    for d in &a.shards {
        let (m, cells) = manifest::read_shard(d)?;
        if let Some(f) = &first
            && (f.config_hash != m.config_hash || f.seed != m.seed || f.config != m.config)
        {
            return Err(ShardError::Mismatch(format!(
                "{} comes from another study (config hash {}, seed {}) than {} (config hash {}, seed {})",
                d.display(),
                m.config_hash,
                m.seed,
                a.shards[0].display(),
                f.config_hash,
                f.seed
            ))
            .into());
        }
        wall += m.run.wall_s;
        let shard = m.shard.expect("read_shard checks that it is a shard");
        shards.push((shard, cells));
        first.get_or_insert(m);
    }
    let m = first.ok_or_else(|| ShardError::Mismatch("no shards given".into()))?;
    let study = m.config.study(true)?;
    let _lock = lock_output(&a.out)?;
    let n_shards = shards.len() as u64;
    let results = study::merge(&study, shards)?;
    let run = RunInfo {
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (study.n_cells() * study.trials) as f64 / wall.max(1e-9),
        merged_shards: Some(n_shards),
    };
    io::write_all(
        &a.out,
        &files(&m.config, &study, &results, None, run)?,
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
