//! The worker-thread count: `--threads N`, else `RAYON_NUM_THREADS`, else
//! the CPUs this process may run on (at most `SLURM_CPUS_PER_TASK`); one
//! global pool, built once before a command computes.

use crate::error::Error;
use crate::studies::spec::Invalid;

/// Most worker threads a run may ask for: far more than any node has
/// cores, and few enough that spawning them cannot exhaust the system.
pub const MAX_THREADS: usize = 1024;

/// `--threads N`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ThreadsArg {
    /// Worker threads, 1..=1024 (default: the CPUs this process may run on,
    /// at most SLURM_CPUS_PER_TASK; RAYON_NUM_THREADS if set).
    #[arg(long, value_name = "N")]
    pub threads: Option<String>,
}

/// The thread count for `flag` (the `--threads` value, if given) and the
/// environment `var`.
pub fn count(flag: Option<&str>, var: impl Fn(&str) -> Option<String>) -> Result<usize, Invalid> {
    let parse = |v: &str| v.trim().parse::<usize>().ok();
    if let Some(v) = flag {
        return parse(v)
            .filter(|n| (1..=MAX_THREADS).contains(n))
            .ok_or_else(|| {
                Invalid::new(
                    "--threads",
                    v,
                    format!("must be an integer in 1..={MAX_THREADS}"),
                )
            });
    }
    if let Some(v) = var("RAYON_NUM_THREADS").filter(|v| !v.trim().is_empty()) {
        match parse(&v) {
            Some(0) => {} // rayon's meaning: the default
            Some(n) if n <= MAX_THREADS => return Ok(n),
            _ => {
                return Err(Invalid::new(
                    "RAYON_NUM_THREADS",
                    v,
                    format!(
                        "must be an integer in 0..={MAX_THREADS} (0: the default); unset it or give --threads"
                    ),
                ));
            }
        }
    }
    let cpus = std::thread::available_parallelism().map_or(1, usize::from);
    let slurm = var("SLURM_CPUS_PER_TASK")
        .and_then(|v| parse(&v))
        .filter(|&n| n >= 1);
    Ok(slurm.map_or(cpus, |s| s.min(cpus)).min(MAX_THREADS))
}

/// Builds rayon's global pool with `n` threads; once per process, before
/// anything runs on it.
pub fn configure(n: usize) -> Result<(), Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| Error::Failed(format!("cannot start {n} worker threads: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_then_environment_then_cpus() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(
            count(Some("3"), env(&[("RAYON_NUM_THREADS", "5")])).unwrap(),
            3
        );
        assert_eq!(count(None, env(&[("RAYON_NUM_THREADS", "5")])).unwrap(), 5);
        for bad in ["0", "abc", "-1", "100000"] {
            assert!(
                count(Some(bad), env(&[]))
                    .unwrap_err()
                    .to_string()
                    .starts_with("--threads")
            );
        }
        let e = count(None, env(&[("RAYON_NUM_THREADS", "100000")])).unwrap_err();
        assert!(
            e.to_string().starts_with("RAYON_NUM_THREADS = 100000"),
            "{e}"
        );
        let cpus = std::thread::available_parallelism().map_or(1, usize::from);
        assert_eq!(
            count(None, env(&[("RAYON_NUM_THREADS", "0")])).unwrap(),
            cpus
        );
        assert_eq!(
            count(None, env(&[("SLURM_CPUS_PER_TASK", "1")])).unwrap(),
            1
        );
        assert_eq!(
            count(None, env(&[("SLURM_CPUS_PER_TASK", "100000")])).unwrap(),
            cpus
        );
    }
}
